"""imageform benchmarks: ratios measured side by side in one run.

Writes ``benchmarks/results.md`` and ``benchmarks/results.json``.

1. Camera overhead: each physical camera against Mitsuba's built-in
   ``perspective`` / ``thinlens`` on the same scene, variant, resolution and spp
   (M samples/s for both and their ratio; target >= 0.95).

Usage: ``python benchmarks/run.py [--variant V] [--size N] [--spp N] [--repeats N]``
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "src"))


def _scene(mi, sensor):
    black = {"type": "diffuse", "reflectance": {"type": "uniform", "value": 0.0}}
    wall = mi.ScalarTransform4f().translate([0, 0, 1.0]).rotate([0, 1, 0], 180).scale(2.0)
    spot = mi.ScalarTransform4f().translate([0.05, 0.03, 0.6]).rotate([0, 1, 0], 180).scale(0.02)
    return mi.load_dict({
        "type": "scene", "integrator": {"type": "path", "max_depth": 2}, "sensor": sensor,
        "wall": {"type": "rectangle", "to_world": wall, "bsdf": black,
                 "emitter": {"type": "area", "radiance": {"type": "uniform", "value": 10.0}}},
        "spot": {"type": "disk", "to_world": spot, "bsdf": black,
                 "emitter": {"type": "area", "radiance": {"type": "uniform", "value": 100.0}}},
    })


def _time_render(mi, dr, scene, spp, repeats):
    image = mi.render(scene, spp=spp, seed=0)  # warm-up: JIT compilation, kernel cache
    dr.eval(image)
    dr.sync_thread()
    times = []
    for i in range(repeats):
        start = time.perf_counter()
        image = mi.render(scene, spp=spp, seed=i + 1)
        dr.eval(image)
        dr.sync_thread()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def camera_overhead(mi, dr, size, spp, repeats):
    from imageform.cameras import CameraModel, Film, film_dict, sensor_dict  # noqa: PLC0415

    film = Film(width=0.024, height=0.024, pixels=(size, size))
    s_i, f, d = 0.05, 0.05, 0.05 / 2.8
    fov = math.degrees(2 * math.atan(0.012 / s_i))
    s_i_lens = 1.0 / (1.0 / f - 1.0 / 1.0)
    fov_lens = math.degrees(2 * math.atan(0.012 / s_i_lens))
    model_pinhole = CameraModel.pinhole(0.0, s_i, film)
    builtin_film = film_dict(model_pinhole)
    look = mi.ScalarTransform4f().look_at(origin=[0, 0, 0], target=[0, 0, 1], up=[0, 1, 0])
    cases = [
        ("pinhole (ideal)", sensor_dict(model_pinhole, spp=spp),
         "perspective", {"type": "perspective", "fov": fov, "to_world": look, "film": builtin_film,
                         "sampler": {"type": "independent", "sample_count": spp}}),
        ("pinhole (d = 0.5 mm)", sensor_dict(CameraModel.pinhole(0.5e-3, s_i, film), spp=spp),
         "perspective", {"type": "perspective", "fov": fov, "to_world": look, "film": builtin_film,
                         "sampler": {"type": "independent", "sample_count": spp}}),
    ]
    thinlens = {"type": "thinlens", "fov": fov_lens, "to_world": look, "film": builtin_film,
                "aperture_radius": d / 2, "focus_distance": 1.0,
                "sampler": {"type": "independent", "sample_count": spp}}
    cases += [
        ("thin_lens f/2.8", sensor_dict(CameraModel.thin_lens(f, d, s_i_lens, film), spp=spp), "thinlens", thinlens),
        ("thick_lens f/2.8", sensor_dict(CameraModel.thick_lens(f, d, s_i_lens, 0.01, film), spp=spp),
         "thinlens", thinlens),
        ("compound (2 elements)", sensor_dict(CameraModel.compound(
            [(0.1, 0.0, 0.03), (0.1, 0.01, 0.03)], 0.045, film), spp=spp), "thinlens", thinlens),
    ]
    rows = []
    samples = size * size * spp
    for name, ours, builtin_name, builtin in cases:
        t_ours = _time_render(mi, dr, _scene(mi, ours), spp, repeats)
        t_builtin = _time_render(mi, dr, _scene(mi, builtin), spp, repeats)
        # interleave a second measurement of each to cancel drift
        t_ours = min(t_ours, _time_render(mi, dr, _scene(mi, ours), spp, repeats))
        t_builtin = min(t_builtin, _time_render(mi, dr, _scene(mi, builtin), spp, repeats))
        rows.append({"camera": name, "builtin": builtin_name, "msamples_per_s": samples / t_ours / 1e6,
                     "builtin_msamples_per_s": samples / t_builtin / 1e6, "ratio": t_builtin / t_ours})
    return rows


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--variant", default=None, help="Mitsuba variant (default: imageform's auto choice)")
    parser.add_argument("--size", type=int, default=512)
    parser.add_argument("--spp", type=int, default=16)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", default=str(HERE))
    args = parser.parse_args(argv)

    import drjit as dr  # noqa: PLC0415
    import mitsuba as mi  # noqa: PLC0415

    from imageform.variants import select_variant  # noqa: PLC0415

    variant = args.variant or select_variant("mono")
    mi.set_variant(variant)
    machine = {"cores": os.cpu_count(), "processor": platform.processor() or platform.machine(),
               "variant": variant, "mitsuba": mi.__version__, "drjit": dr.__version__}
    if variant.startswith("cuda"):
        try:
            import subprocess  # noqa: PLC0415

            machine["gpu"] = subprocess.run(["nvidia-smi", "--query-gpu=name", "--format=csv,noheader"],
                                            capture_output=True, text=True).stdout.strip()
        except OSError:
            pass
    overhead = camera_overhead(mi, dr, args.size, args.spp, args.repeats)
    results = {"machine": machine, "settings": {"size": args.size, "spp": args.spp, "repeats": args.repeats},
               "camera_overhead": overhead}
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "results.json").write_text(json.dumps(results, indent=2) + "\n")
    lines = ["# imageform benchmarks", "",
             f"Machine: {machine['cores']} cores, {machine['processor']}, variant `{variant}`"
             + (f", GPU {machine['gpu']}" if machine.get("gpu") else "")
             + f"; mitsuba {machine['mitsuba']}, drjit {machine['drjit']}.", "",
             f"## Camera overhead ({args.size}x{args.size} px, {args.spp} spp, median of {args.repeats})", "",
             "Same scene, variant, resolution and spp, measured side by side. Ratio = built-in time / our time "
             "(target >= 0.95).", "",
             "| camera | M samples/s | built-in | built-in M samples/s | ratio |", "|---|---|---|---|---|"]
    for row in overhead:
        lines.append(f"| {row['camera']} | {row['msamples_per_s']:.1f} | {row['builtin']} | "
                     f"{row['builtin_msamples_per_s']:.1f} | {row['ratio']:.2f} |")
    (out / "results.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
