"""imageform benchmarks: ratios measured side by side in one run.

Writes ``benchmarks/results.md`` and ``benchmarks/results.json``.

1. Camera overhead: each physical camera against Mitsuba's built-in
   ``perspective`` / ``thinlens`` on the same scene, variant, resolution and spp
   (M samples/s for both and their ratio; target >= 0.95).
2. Time to a stated accuracy: the blur diameter of a point source to 1 % SE by
   camera tracing (``path``) and by light tracing (``ptracer``); target: light
   tracing >= 100x faster.
3. Falloff to 0.1 % rms: Mitsuba's independent, stratified, multijitter,
   orthogonal and ldsampler samplers: rms error of the film against the exact
   profile as a function of spp (the slope) and the time to 0.1 %.
4. Scaling: time against pixels and against spp, and peak memory (each case in
   its own process), with the bounded-memory passes of ``imageform.render``.
5. Validation time: ``imageform validate --quick`` (and the full suite with
   ``--full``).

Usage: ``python benchmarks/run.py [--variant V] [--size N] [--spp N] [--repeats N] [--full] [--only A B]``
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
    from imageform.cameras import CameraModel, Film, film_dict, sensor_dict
    from imageform.optics import thin_lens

    film = Film(width=0.024, height=0.024, pixels=(size, size))
    s_i, f, d = 0.05, 0.05, 0.05 / 2.8
    fov = math.degrees(2 * math.atan(0.012 / s_i))
    s_i_lens = float(thin_lens.image_distance(f, 1.0))        # focused at 1 m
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


def _spot_scene(integrator, spp, seed):
    import imageform as imf

    scene = imf.load_scene({
        "render": {"integrator": integrator, "sampler": "independent"},
        "camera": {"type": "thin_lens", "focal_length": 50, "f_number": 2.8, "focus_distance": 550,
                   "film": {"width": 1.0, "height": 1.0, "pixels": [64, 64]}},
        "objects": [{"type": "point", "center": [0, 0, 400], "radius": 0.05, "luminance": 1e8}]})
    return scene


def time_to_accuracy(mi, dr, repeats, variant):
    """Seconds to the blur diameter at 1 % SE, camera against light tracing (extrapolated as SE ~ 1/sqrt(t)),
    both in `variant`."""
    import numpy as np

    import imageform as imf
    from imageform import measure

    rows = []
    for integrator, spp in (("ptracer", 64), ("path", 4096)):
        scene = _spot_scene(integrator, spp, 0)
        imf.render(scene, spp=spp, seed=99, integrator=integrator, variant=variant)  # warm-up (JIT)
        diameters, seconds = [], 0.0
        for seed in range(8):
            start = time.perf_counter()
            image = imf.render(scene, spp=spp, seed=seed, integrator=integrator, variant=variant)
            seconds += time.perf_counter() - start
            film = image.data.astype(np.float64)
            diameters.append(measure.second_moment_diameter(film, image.u, image.v) if film.sum() > 0 else np.nan)
        diameters = np.array(diameters)
        hits = np.isfinite(diameters)
        if hits.sum() >= 2:
            m = measure.combine_batches(diameters[hits])
            relative_se = m.stderr / m.value
            # one batch's SE is sqrt(8) times the mean's; time per batch scales as SE^-2
            per_batch = seconds / 8
            t_target = per_batch * (relative_se * math.sqrt(8) / 0.01) ** 2
        else:
            m, relative_se, t_target = None, float("inf"), float("inf")
        rows.append({"integrator": integrator, "spp": spp, "seconds_for_8_batches": seconds,
                     "relative_se": relative_se, "seconds_to_1_percent": t_target,
                     "diameter_mm": None if m is None else m.value})
    ratio = rows[1]["seconds_to_1_percent"] / rows[0]["seconds_to_1_percent"]
    return {"rows": rows, "light_over_camera_speedup": ratio}


def sampler_convergence(mi, dr):
    """rms error of the falloff profile against the exact view factor, by sampler and spp."""
    import numpy as np

    from imageform.cameras import CameraModel, Film
    from imageform.cameras.render import render_film
    from imageform.optics import illuminance

    film = Film(width=0.03, height=0.03, pixels=(32, 32))
    model = CameraModel.pinhole(2e-3, 0.02, film)
    u, v = film.pixel_centres()
    sub = (np.arange(4) + 0.5) / 4 - 0.5
    pitch = film.width / 32
    uu = (u[:, None] + sub[None, :] * pitch).ravel()
    vv = (v[:, None] + sub[None, :] * pitch).ravel()
    exact = illuminance.film_illuminance_exact(100.0, 2e-3, 0.02, np.hypot(uu[None, :], vv[:, None]))
    exact = exact.reshape(32, 4, 32, 4).mean(axis=(1, 3))
    black = {"type": "diffuse", "reflectance": {"type": "uniform", "value": 0.0}}
    wall = {"wall": {"type": "rectangle", "bsdf": black,
                     "to_world": mi.ScalarTransform4f().translate([0, 0, 0.3]).rotate([0, 1, 0], 180).scale(5),
                     "emitter": {"type": "area", "radiance": {"type": "uniform", "value": 100.0}}}}
    out = {}
    for sampler in ("independent", "stratified", "multijitter", "orthogonal", "ldsampler"):
        points = []
        for spp in ((4, 9, 25, 49) if sampler == "orthogonal" else (4, 16, 64, 256)):
            render_film(model, wall, spp=spp, seed=1, sampler=sampler)  # warm-up
            errors, seconds = [], 0.0
            for seed in range(4):
                start = time.perf_counter()
                img = render_film(model, wall, spp=spp, seed=seed + 10, sampler=sampler)
                seconds += time.perf_counter() - start
                errors.append(float(np.sqrt(np.mean((img / exact - 1) ** 2))))
            points.append({"spp": spp, "rms_error": float(np.mean(errors)), "seconds": seconds / 4})
        spp = np.array([p["spp"] for p in points], float)
        err = np.array([p["rms_error"] for p in points])
        slope = float(np.polyfit(np.log(spp), np.log(err), 1)[0])
        # time to 0.1 % from the last point along the fitted slope
        last = points[-1]
        spp_needed = last["spp"] * (0.001 / last["rms_error"]) ** (1 / slope)
        t_needed = last["seconds"] * spp_needed / last["spp"]
        out[sampler] = {"points": points, "slope": slope, "spp_to_0.1_percent": float(spp_needed),
                        "seconds_to_0.1_percent": float(t_needed)}
    return out


_SCALING_CHILD = r"""
import json, resource, sys, time
sys.path.insert(0, sys.argv[1])
import mitsuba as mi
mi.set_variant(sys.argv[2])
import imageform as imf
size, spp = int(sys.argv[3]), int(sys.argv[4])
scene = imf.load_scene({"render": {"integrator": "path"},
    "camera": {"type": "thin_lens", "focal_length": 50, "f_number": 2.8, "focus_distance": 1000,
               "film": {"width": 24, "height": 24, "pixels": [size, size]}},
    "objects": [{"type": "plane", "center": [0, 0, 1000], "size": [2000, 2000], "luminance": 100}]})
imf.render(scene, spp=1, seed=0, variant=sys.argv[2])
start = time.perf_counter()
image = imf.render(scene, spp=spp, seed=1, variant=sys.argv[2])
seconds = time.perf_counter() - start
print(json.dumps({"seconds": seconds, "passes": image.info["passes"],
                  "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


def scaling(variant):
    import subprocess

    rows = []
    for size, spp in ((128, 64), (256, 64), (512, 64), (256, 16), (256, 256), (2048, 16), (2048, 64)):
        done = subprocess.run([sys.executable, "-c", _SCALING_CHILD, str(HERE.parent / "src"), variant, str(size),
                               str(spp)], capture_output=True, text=True, timeout=900)
        result = json.loads(done.stdout.strip().splitlines()[-1])
        rows.append({"pixels": size * size, "size": size, "spp": spp, **result,
                     "msamples_per_s": size * size * spp / result["seconds"] / 1e6})
    return rows


_SIMULATE_CHILD = r"""
import json, resource, sys, time
sys.path.insert(0, sys.argv[1])
from imageform.procedures.simulate import simulate_to_files
camera = {"render": {"spp": 16, "variant": sys.argv[2]},
          "camera": {"type": "thin_lens", "focal_length": 50, "f_number": 4, "focus_distance": 2000,
                     "film": {"width": 36, "height": 24, "pixels": [1200, 800]}}}
start = time.perf_counter()
simulate_to_files(sys.argv[3], camera, sys.argv[5], depth=sys.argv[4] if sys.argv[4] != "-" else None, force=True)
print(json.dumps({"seconds": time.perf_counter() - start,
                  "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


def simulate_cost(variant):
    """``simulate`` of a 12-megapixel picture (4000 x 3000, colour PNG) through the thin lens onto a 1200 x 800
    film at 16 spp, flat and as an RGB-D mesh (two depths), each in its own process: time and peak RSS."""
    import subprocess
    import tempfile

    import cv2
    import numpy as np
    import OpenEXR

    rows = []
    with tempfile.TemporaryDirectory() as folder:
        w, h = 4000, 3000
        y, x = np.mgrid[0:h, 0:w]
        grey = ((np.sin(x / 37.0) * np.cos(y / 23.0) * 0.5 + 0.5) * 255).astype(np.uint8)
        picture, depth = f"{folder}/picture.png", f"{folder}/depth.exr"
        cv2.imwrite(picture, np.stack([grey, grey[::-1], 255 - grey], -1))
        OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage},
                     {"Z": (1500 + 500 * (x > w // 2)).astype(np.float32)}).write(depth)
        del x, y, grey
        for name, depth_arg in (("flat", "-"), ("rgbd", depth)):
            done = subprocess.run([sys.executable, "-c", _SIMULATE_CHILD, str(HERE.parent / "src"), variant,
                                   picture, depth_arg, f"{folder}/{name}.exr"], capture_output=True, text=True,
                                  timeout=1800)
            result = json.loads(done.stdout.strip().splitlines()[-1])
            rows.append({"case": name, "picture_pixels": w * h, **result})
    return rows


def validation_time(full):
    import subprocess

    out = {}
    for name, args in (("quick", ["--quick"]), ("full", [])):
        if name == "full" and not full:
            continue
        folder = Path("/tmp") / f"imageform-bench-validation-{name}"
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "imageform", "validate", *args, "--output", str(folder)],
                       capture_output=True, text=True, cwd=HERE.parent)
        out[name] = time.perf_counter() - start
    return out


def whole_process(repeats, variant):
    """`imageform render --variant V` of scenes/bench_thin_lens.toml against a plain Mitsuba script with the
    built-in `thinlens` (benchmarks/builtin_thinlens.py) in the same variant V, whole process (start-up, imports,
    render, EXR), alternating,
    each 2 x repeats times; and `imageform --help`. Medians; ratio = ours / built-in (target <= 1.05)."""
    import statistics
    import subprocess
    import tempfile
    import time

    scene = HERE.parent / "scenes" / "bench_thin_lens.toml"
    ours, builtin = [], []
    with tempfile.TemporaryDirectory() as folder:
        commands = {
            "ours": [sys.executable, "-m", "imageform", "render", str(scene), "-o", f"{folder}/ours.exr",
                     "--variant", variant],
            "builtin": [sys.executable, str(HERE / "builtin_thinlens.py"), f"{folder}/builtin.exr", variant]}
        for _ in range(2 * repeats):
            for name, times in (("ours", ours), ("builtin", builtin)):
                start = time.perf_counter()
                subprocess.run(commands[name], check=True, capture_output=True)
                times.append(time.perf_counter() - start)
        helps = []
        for _ in range(5):
            start = time.perf_counter()
            subprocess.run([sys.executable, "-m", "imageform", "--help"], check=True, capture_output=True)
            helps.append(time.perf_counter() - start)
    return {"ours_s": statistics.median(ours), "builtin_s": statistics.median(builtin),
            "ratio": statistics.median(ours) / statistics.median(builtin), "help_s": statistics.median(helps),
            "runs": 2 * repeats, "variant": variant}


def deterministic_cost(repeats, variant):
    """Light tracing (scenes/example3.toml, 512 spp, `variant`) three ways, interleaved, medians of 2 x repeats:
    `render.deterministic = true` (every core, splats summed in a fixed order: scene/lighttrace.py), `false`
    (Mitsuba's ptracer on every core, atomic float adds) and `false` on one thread (what `true` cost before).
    Also checks that `true` gives the same bits on 1 and on every thread. The load average is recorded: the
    machine may be shared; so is each mode's CPU time (all threads), which other processes disturb less."""
    import statistics
    import time

    import drjit as dr

    import imageform as imf

    raw = imf.load_scene(HERE.parent / "scenes" / "example3.toml").raw
    scenes = {flag: imf.load_scene({**raw, "render": {**raw.get("render", {}), "deterministic": flag}})
              for flag in (True, False)}
    threads = dr.thread_count()
    modes = {"fixed_order": (scenes[True], threads), "every_core": (scenes[False], threads),
             "one_thread": (scenes[False], 1)}
    for scene in scenes.values():
        imf.render(scene, spp=8, variant=variant)  # compile the kernels once
    times = {name: [] for name in modes}
    cpu = {name: [] for name in modes}
    load_before = os.getloadavg()[0]
    try:
        for _ in range(2 * repeats):
            for name, (scene, count) in modes.items():
                dr.set_thread_count(count)
                start, start_cpu = time.perf_counter(), time.process_time()
                imf.render(scene, variant=variant)
                times[name].append(time.perf_counter() - start)
                cpu[name].append(time.process_time() - start_cpu)
        dr.set_thread_count(1)
        one = imf.render(scenes[True], variant=variant).data
    finally:
        dr.set_thread_count(threads)
    every = imf.render(scenes[True], variant=variant).data
    t = {name: statistics.median(v) for name, v in times.items()}
    c = {name: statistics.median(v) for name, v in cpu.items()}
    fastest = {name: min(v) for name, v in times.items()}     # the least disturbed run of each mode
    return {"cpu_s": c, "cpu_ratio": c["fixed_order"] / c["every_core"], "fastest_s": fastest,
            "fastest_ratio": fastest["fixed_order"] / fastest["every_core"],
            "fastest_one_thread_ratio": fastest["one_thread"] / fastest["every_core"],
            "deterministic_s": t["fixed_order"], "parallel_s": t["every_core"], "one_thread_s": t["one_thread"],
            "ratio": t["fixed_order"] / t["every_core"], "one_thread_ratio": t["one_thread"] / t["every_core"],
            "bit_identical_1_and_all_threads": one.tobytes() == every.tobytes(),
            "threads": threads, "runs": 2 * repeats, "variant": variant,
            "load_average": [load_before, os.getloadavg()[0]]}


def sensor_cost(repeats, variant):
    """The sensor model on a 4096 x 3000 film against rendering that film at 16 spp (scenes/bench_thin_lens.toml
    with that film and scenes/sensor_example6.toml's sensor), side by side, medians of `repeats`. An exposure is
    timed as one frame of a series (the fixed patterns of the seed drawn at its first frame, which is timed
    apart)."""
    import statistics
    import time

    import imageform as imf
    from imageform.sensor import expose

    raw = imf.load_scene(HERE.parent / "scenes" / "bench_thin_lens.toml").raw
    raw = {**raw, "camera": {**raw["camera"], "film": {"width": 14.13, "height": 10.35, "pixels": [4096, 3000]}}}
    scene = imf.load_scene(raw)
    sensor = imf.load_scene(HERE.parent / "scenes" / "sensor_example6.toml").sensor
    render_s, sensor_s, first_s = [], [], []
    for k in range(repeats):
        start = time.perf_counter()
        image = imf.render(scene, spp=16, variant=variant)
        render_s.append(time.perf_counter() - start)
        start = time.perf_counter()
        expose(image, sensor, seed=100 + k, frame=0)       # a new seed: its fixed patterns are drawn
        first_s.append(time.perf_counter() - start)
        start = time.perf_counter()
        expose(image, sensor, seed=100 + k, frame=1)
        sensor_s.append(time.perf_counter() - start)
    r, e, f = statistics.median(render_s), statistics.median(sensor_s), statistics.median(first_s)
    return {"render_s": r, "sensor_s": e, "first_frame_s": f, "ratio": e / r, "first_frame_ratio": f / r}


def sweep_overhead(variant, cases=64):
    """A `cases`-case sweep serially (one process, a loop of imf.render of the resolved cases) against the
    embedded cluster with 2 workers, in one run. Each case is a path-traced 256 x 256 film at a spp that takes
    about 2 s on one core. Overhead per case = (cluster wall time x workers - serial core time) / cases, the
    extra core-seconds Dask spends on a case."""
    import tempfile
    import time

    import drjit as dr

    import imageform as imf
    from imageform import sweeps

    scene = {"render": {"spp": 768, "integrator": "path", "sampler": "independent", "variant": variant},
             "camera": {"type": "thin_lens", "focal_length": 50, "f_number": 2.8, "focus_distance": 600,
                        "film": {"width": 8, "height": 8, "pixels": [256, 256]}},
             "objects": [{"type": "plane", "center": [0, 0, 600], "size": [400, 400], "luminance": 100}]}
    plan = {"scene": scene, "measure": ["mean"],
            "grid": {"objects.0.center.2": {"from": 500.0, "to": 700.0, "steps": cases}}}
    resolved = sweeps.load_sweep(plan).resolved
    threads = dr.thread_count()
    dr.set_thread_count(1)          # serial on one core, as each worker
    try:
        imf.render(resolved[0][1])  # compile once
        start = time.perf_counter()
        for _, raw in resolved:
            imf.render(raw)
        serial = time.perf_counter() - start
    finally:
        dr.set_thread_count(threads)
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        frame = sweeps.sweep(plan, folder, workers=2, progress=False, figures=False)
        parallel = time.perf_counter() - start
    case_s = serial / cases
    overhead = (parallel * 2 - serial) / cases
    return {"cases": cases, "serial_s": serial, "cluster_s": parallel, "speedup": serial / parallel,
            "case_s": case_s, "overhead_per_case_s": overhead, "overhead_fraction": overhead / case_s,
            "errors": int(frame.attrs["errors"])}


def diffraction_cost(repeats, variant):
    """scenes/bench_thin_lens.toml (camera tracing) and scenes/example3.toml (light tracing) with
    camera.diffraction true and false, side by side, medians of 2 x repeats."""
    import statistics
    import time

    import imageform as imf

    out = {}
    for name, spp in (("bench_thin_lens", 32), ("example3", 512)):
        raw = imf.load_scene(HERE.parent / "scenes" / f"{name}.toml").raw
        scenes = {flag: imf.load_scene({**raw, "camera": {**raw["camera"], "diffraction": flag}})
                  for flag in (False, True)}
        for scene in scenes.values():
            imf.render(scene, spp=2, variant=variant)
        times = {False: [], True: []}
        for _ in range(2 * repeats):
            for flag, scene in scenes.items():
                start = time.perf_counter()
                imf.render(scene, spp=spp, variant=variant)
                times[flag].append(time.perf_counter() - start)
        off, on = statistics.median(times[False]), statistics.median(times[True])
        out[name] = {"geometric_s": off, "diffraction_s": on, "extra": on / off - 1}
    return out


def _time_pair(mi, dr, scenes, spp, repeats):
    """Render each scene of ``scenes`` (name -> scene) once to compile, then alternately ``repeats`` times; per
    name the median wall and process-CPU seconds (CPU time is steadier on a shared machine), and the spread
    (max / min of the per-repeat wall-time ratios of the first name over the second)."""
    for scene in scenes.values():
        dr.eval(mi.render(scene, spp=spp, seed=0))
        dr.sync_thread()
    wall = {name: [] for name in scenes}
    cpu = {name: [] for name in scenes}
    for i in range(repeats):
        for name, scene in scenes.items():
            start, start_cpu = time.perf_counter(), time.process_time()
            dr.eval(mi.render(scene, spp=spp, seed=i + 1))
            dr.sync_thread()
            wall[name].append(time.perf_counter() - start)
            cpu[name].append(time.process_time() - start_cpu)
    first, second = list(scenes)
    ratios = [b / a for a, b in zip(wall[first], wall[second], strict=True)]
    return ({name: statistics.median(v) for name, v in wall.items()},
            {name: statistics.median(v) for name, v in cpu.items()}, (min(ratios), max(ratios)))


def _lens_setup(mi, size, spp):
    """The double Gauss at f/2.03 (as prescribed) and f/8 focused at 1 m, with the built-in ``thinlens`` of the
    same focal length, entrance pupil and focus: (name, model, ours, builtin) per f-number."""
    from imageform.cameras import CameraModel, Film, film_dict, sensor_dict
    from imageform.optics import lens, thin_lens

    base = lens.load_prescription(HERE.parent / "scenes" / "lenses" / "dgauss.50mm.dat")
    film = Film(width=0.036, height=0.024, pixels=(size, size * 2 // 3))
    look = mi.ScalarTransform4f().look_at(origin=[0, 0, 0], target=[0, 0, 1], up=[0, 1, 0])
    out = []
    for name, p in (("f/2.03 (prescribed)", base), ("f/8", base.with_stop(lens.stop_diameter_for_f_number(base, 8)))):
        fo = lens.first_order(p)
        model = CameraModel.lens(p, lens.image_distance(p, 1.0), film)
        s_i = float(thin_lens.image_distance(fo.focal_length, 1.0 + fo.front_principal_plane))
        builtin = {"type": "thinlens", "fov": math.degrees(2 * math.atan(0.018 / s_i)), "fov_axis": "x",
                   "to_world": look, "film": film_dict(model), "aperture_radius": fo.entrance_pupil_diameter / 2,
                   "focus_distance": 1.0, "sampler": {"type": "independent", "sample_count": spp}}
        out.append((name, model, sensor_dict(model, spp=spp), builtin))
    return out


def lens_cost(mi, dr, size, spp, repeats):
    """The Kolb double Gauss (scenes/lenses/dgauss.50mm.dat) at its prescribed f/2.03 and at f/8, next to the
    built-in `thinlens` with the same focal length, entrance-pupil diameter and focus, on the same scene (a wall
    and a spot, camera tracing, path integrator), the two renders alternating in one process. Also the share of
    camera rays that reach the scene (pupil-bounded sampling, counted by the camera's kernel)."""
    from imageform.cameras.lens_sensor import sampling_efficiency

    spp, repeats = 4 * spp, max(repeats, 5)      # renders of about a second: steadier timings
    samples = size * (size * 2 // 3) * spp
    rows = []
    for name, model, ours, builtin in _lens_setup(mi, size, spp):
        wall, cpu, spread = _time_pair(mi, dr, {"ours": _scene(mi, ours), "builtin": _scene(mi, builtin)}, spp,
                                       repeats)
        rows.append({"lens": name, "spp": spp, "msamples_per_s": samples / wall["ours"] / 1e6,
                     "builtin_msamples_per_s": samples / wall["builtin"] / 1e6,
                     "ratio": wall["builtin"] / wall["ours"], "ratio_cpu": cpu["builtin"] / cpu["ours"],
                     "ratio_spread": spread, "repeats": repeats, "rays_reaching_scene": sampling_efficiency(model)})
    return rows


def lens_hidden_costs(repeats):
    """The set-up a lens render pays before and after its samples, each timed alone (median of ``repeats``, after
    one call that compiles the kernels): reading and validating the prescription (the stop checked against the
    rims by real rays), the exit-pupil bounds (cache cleared), the sidecar's ray efficiency (200 000 rays), and
    the whole sidecar's predictions."""
    from imageform.cameras import lens_sensor
    from imageform.cameras.model import CameraModel, Film
    from imageform.optics import lens

    path = HERE.parent / "scenes" / "lenses" / "dgauss.50mm.dat"
    p = lens.load_prescription(path)
    model = CameraModel.lens(p, lens.image_distance(p, 1.0), Film(width=0.036, height=0.024, pixels=(512, 341)))

    def bounds():
        lens_sensor.clear_bounds_cache()
        lens_sensor.pupil_bounds(model)

    out = {}
    for name, job in (("load_prescription", lambda: lens.load_prescription(path)), ("pupil_bounds", bounds),
                      ("sampling_efficiency", lambda: lens_sensor.sampling_efficiency(model))):
        job()
        times = []
        for _ in range(repeats):
            start = time.perf_counter()
            job()
            times.append(time.perf_counter() - start)
        out[name] = statistics.median(times)
    return out


def lens_whole_process(size, spp, repeats, variant="llvm_ad_rgb"):
    """`imageform render` of a lens scene (the double Gauss at f/2.03 focused at 1 m, the wall and spot of the
    in-process benchmark) against a plain Mitsuba script rendering the same scene with the built-in `thinlens`
    (same focal length, entrance pupil, focus, film, spp, integrator), whole process (start-up, imports, pupil
    bounds and sidecar for ours, render, EXR), alternating; medians, ratio = built-in / ours; both in ``variant``
    with the independent sampler (an RGB variant also pays the luminance channel's colour-science import)."""
    import subprocess
    import tempfile

    from imageform.optics import lens

    p = lens.load_prescription(HERE.parent / "scenes" / "lenses" / "dgauss.50mm.dat")
    fo = lens.first_order(p)
    s_i = 1.0 / (1.0 / fo.focal_length - 1.0 / (1.0 + fo.front_principal_plane))
    height = size * 2 // 3
    scene_toml = f"""[render]
integrator = "path"
max_depth = 2
spp = {spp}
variant = "{variant}"
sampler = "independent"
[camera]
type = "lens"
prescription = "{HERE.parent / 'scenes' / 'lenses' / 'dgauss.50mm.dat'}"
focus_distance = 1000
[camera.film]
width = 36
height = 24
pixels = [{size}, {height}]
[[objects]]
type = "plane"
center = [0, 0, 1000]
size = [4000, 4000]
luminance = 10.0
[[objects]]
type = "disk"
center = [-50, 30, 600]
radius = 20
luminance = 100.0
"""
    builtin = f"""import sys, mitsuba as mi
mi.set_variant("{variant}")
black = {{"type": "diffuse", "reflectance": {{"type": "uniform", "value": 0.0}}}}
T = mi.ScalarTransform4f
scene = mi.load_dict({{"type": "scene", "integrator": {{"type": "path", "max_depth": 2}},
    "sensor": {{"type": "thinlens", "fov": {math.degrees(2 * math.atan(0.018 / s_i))!r}, "fov_axis": "x",
        "aperture_radius": {fo.entrance_pupil_diameter / 2!r}, "focus_distance": 1.0,
        "to_world": T().look_at(origin=[0, 0, 0], target=[0, 0, 1], up=[0, 1, 0]),
        "film": {{"type": "hdrfilm", "width": {size}, "height": {height}, "rfilter": {{"type": "box"}}}},
        "sampler": {{"type": "independent", "sample_count": {spp}}}}},
    "wall": {{"type": "rectangle", "to_world": T().translate([0, 0, 1.0]).rotate([0, 1, 0], 180).scale(2.0),
        "bsdf": black, "emitter": {{"type": "area", "radiance": {{"type": "uniform", "value": 10.0}}}}}},
    "spot": {{"type": "disk", "to_world": T().translate([0.05, 0.03, 0.6]).rotate([0, 1, 0], 180).scale(0.02),
        "bsdf": black, "emitter": {{"type": "area", "radiance": {{"type": "uniform", "value": 100.0}}}}}}}})
mi.util.write_bitmap(sys.argv[1], mi.render(scene))
"""
    import resource

    times = {"ours": [], "builtin": []}
    cpu = {"ours": [], "builtin": []}
    with tempfile.TemporaryDirectory() as folder:
        (Path(folder) / "lens.toml").write_text(scene_toml)
        (Path(folder) / "builtin.py").write_text(builtin)
        commands = {"ours": [sys.executable, "-m", "imageform", "render", f"{folder}/lens.toml", "-o",
                             f"{folder}/ours.exr", "--force"],
                    "builtin": [sys.executable, f"{folder}/builtin.py", f"{folder}/builtin.exr"]}
        for _ in range(max(repeats, 3)):
            for name, command in commands.items():
                start, before = time.perf_counter(), resource.getrusage(resource.RUSAGE_CHILDREN)
                subprocess.run(command, check=True, capture_output=True)
                after = resource.getrusage(resource.RUSAGE_CHILDREN)
                times[name].append(time.perf_counter() - start)
                cpu[name].append(after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime)
    ours, theirs = statistics.median(times["ours"]), statistics.median(times["builtin"])
    ratios = [b / a for a, b in zip(times["ours"], times["builtin"], strict=True)]
    return {"ours_s": ours, "builtin_s": theirs, "ratio": theirs / ours, "ratio_spread": (min(ratios), max(ratios)),
            "ours_cpu_s": statistics.median(cpu["ours"]), "builtin_cpu_s": statistics.median(cpu["builtin"]),
            "ratio_cpu": statistics.median(cpu["builtin"]) / statistics.median(cpu["ours"]),
            "runs": len(times["ours"]), "size": size, "spp": spp, "variant": variant,
            "sampler": "independent"}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--variant", default=None, help="Mitsuba variant (default: imageform's auto choice)")
    parser.add_argument("--size", type=int, default=512)
    parser.add_argument("--spp", type=int, default=16)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", default=str(HERE))
    parser.add_argument("--full", action="store_true", help="also time the full validation suite")
    parser.add_argument("--only", nargs="*", default=None,
                        help="sections: overhead lens process sensor sweep diffraction accuracy samplers scaling "
                             "simulate validation")
    args = parser.parse_args(argv)

    import drjit as dr
    import mitsuba as mi

    from imageform.variants import select_variant

    variant = args.variant or select_variant("mono")
    mi.set_variant(variant)
    machine = {"cores": os.cpu_count(), "processor": platform.processor() or platform.machine(),
               "variant": variant, "mitsuba": mi.__version__, "drjit": dr.__version__}
    if variant.startswith("cuda"):
        try:
            import subprocess

            machine["gpu"] = subprocess.run(["nvidia-smi", "--query-gpu=name", "--format=csv,noheader"],
                                            capture_output=True, text=True).stdout.strip()
        except OSError:
            pass
    sections = set(args.only or ["overhead", "lens", "process", "sensor", "sweep", "diffraction", "accuracy",
                                 "samplers",
                                 "scaling", "simulate", "validation"])
    results = {"machine": machine, "settings": {"size": args.size, "spp": args.spp, "repeats": args.repeats}}
    previous = Path(args.out) / "results.json"
    if args.only and previous.is_file():  # a partial run keeps the other sections of the last full one
        old = json.loads(previous.read_text())
        if old.get("machine") == machine:
            results = old | {"machine": machine}
    if "overhead" in sections:
        results["camera_overhead"] = camera_overhead(mi, dr, args.size, args.spp, args.repeats)
    overhead = results.get("camera_overhead", [])
    if "lens" in sections:
        results["lens_cost"] = lens_cost(mi, dr, args.size, args.spp, args.repeats)
        results["lens_hidden_costs"] = lens_hidden_costs(max(args.repeats, 5))
        results["lens_whole_process"] = lens_whole_process(args.size, 4 * args.spp, args.repeats)
        if variant != "llvm_ad_rgb":
            results["lens_whole_process_variant"] = lens_whole_process(args.size, 4 * args.spp, args.repeats, variant)
    if "process" in sections:
        results["whole_process"] = whole_process(args.repeats, variant)
        results["deterministic_cost"] = deterministic_cost(args.repeats, variant)
    if "sensor" in sections:
        results["sensor_cost"] = sensor_cost(args.repeats, variant)
    if "sweep" in sections:
        results["sweep"] = sweep_overhead(variant)
    if "diffraction" in sections:
        results["diffraction_cost"] = diffraction_cost(args.repeats, variant)
    if "accuracy" in sections:
        results["time_to_accuracy"] = time_to_accuracy(mi, dr, args.repeats, variant)
    if "samplers" in sections:
        results["samplers"] = sampler_convergence(mi, dr)
    if "scaling" in sections:
        results["scaling"] = scaling(variant)
    if "simulate" in sections:
        results["simulate"] = simulate_cost(variant)
    if "validation" in sections:
        results["validation_seconds"] = validation_time(args.full)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    from imageform.jsonio import write_json_atomic  # strict JSON, written atomically

    write_json_atomic(out / "results.json", results)
    lines = ["# imageform benchmarks", "",
             f"Machine: {machine['cores']} cores, {machine['processor']}, variant `{variant}`"
             + (f", GPU {machine['gpu']}" if machine.get("gpu") else "")
             + f"; mitsuba {machine['mitsuba']}, drjit {machine['drjit']}. Every render below runs in `{variant}`, "
             "ours and the built-in alike (imageform's are given it: `--variant`, `imf.render(variant=...)`).", "",
             f"## Camera overhead ({args.size}x{args.size} px, {args.spp} spp, median of {args.repeats})", "",
             "Same scene, variant, resolution and spp, measured side by side. Ratio = built-in time / our time "
             "(target >= 0.95).", "",
             "| camera | M samples/s | built-in | built-in M samples/s | ratio |", "|---|---|---|---|---|"]
    for row in overhead:
        lines.append(f"| {row['camera']} | {row['msamples_per_s']:.1f} | {row['builtin']} | "
                     f"{row['builtin_msamples_per_s']:.1f} | {row['ratio']:.2f} |")
    if "lens_cost" in results:
        lens_rows = results["lens_cost"]
        lines += ["", f"## Real lens: the double Gauss against the built-in `thinlens` ({args.size} px wide, "
                      f"{lens_rows[0].get('spp', args.spp)} spp)", "",
                  "Same scene, variant and spp, the two renders alternating in one process "
                  f"({lens_rows[0].get('repeats', args.repeats)} repeats); the built-in has the same focal length, "
                  "entrance pupil and focus. Ratio = built-in time / our time (target >= 0.85 at f/2), by wall "
                  "time and by process CPU time; spread: the lowest and highest wall-time ratio of one repeat.", "",
                  "| lens | M samples/s | built-in M samples/s | ratio | ratio (CPU) | spread | camera rays reaching "
                  "the scene |", "|---|---|---|---|---|---|---|"]
        for row in lens_rows:
            lo, hi = row.get("ratio_spread", (row["ratio"], row["ratio"]))
            lines.append(f"| {row['lens']} | {row['msamples_per_s']:.1f} | {row['builtin_msamples_per_s']:.1f} | "
                         f"{row['ratio']:.2f} | {row.get('ratio_cpu', math.nan):.2f} | {lo:.2f}-{hi:.2f} | "
                         f"{100 * row['rays_reaching_scene']:.0f} % |")
    if "lens_hidden_costs" in results:
        h = results["lens_hidden_costs"]
        lines += ["", "Set-up a lens render pays (double Gauss, 36 x 24 mm film, median after a compiling call): "
                      f"reading and validating the prescription {h['load_prescription']:.3f} s, exit-pupil bounds "
                      f"{h['pupil_bounds']:.3f} s, the sidecar's camera_ray_efficiency (200 000 rays through the "
                      f"camera's kernel) {h['sampling_efficiency']:.3f} s."]
    for key in ("lens_whole_process", "lens_whole_process_variant"):
        if key not in results:
            continue
        w = results[key]
        lo, hi = w["ratio_spread"]
        lines += ["", f"Whole process ({w['size']} px wide, {w['spp']} spp, alternating, median of {w['runs']}): "
                      f"`imageform render` of the double Gauss at f/2.03 {w['ours_s']:.2f} s against a Mitsuba "
                      f"script with the equivalent built-in `thinlens` {w['builtin_s']:.2f} s: ratio (built-in / "
                      f"ours) {w['ratio']:.2f} (spread {lo:.2f}-{hi:.2f}; target >= 0.85)"
                      + (f"; CPU {w['ours_cpu_s']:.2f} s against {w['builtin_cpu_s']:.2f} s, ratio "
                         f"{w['ratio_cpu']:.2f}; both `{w['variant']}`, `{w['sampler']}` sampler" if "ratio_cpu" in w
                         else "") + "."]
    if "whole_process" in results:
        w = results["whole_process"]
        lines += ["", "## Whole process: `imageform render` against a Mitsuba script with the built-in `thinlens`", "",
                  f"Both in variant `{w.get('variant', variant)}` (`imageform render --variant`, the script's "
                  "argument).",
                  "",
                  "scenes/bench_thin_lens.toml (1024 x 1024 px, 128 spp, 50 mm f/2.8, camera tracing, independent "
                  "sampler) against benchmarks/builtin_thinlens.py (the same film, aperture, focus, spp and "
                  f"integrator); process start to EXR on disk, alternating, median of {w['runs']}.", "",
                  "| imageform render (s) | built-in script (s) | ratio (target <= 1.05) | `imageform --help` (s, "
                  "target < 0.5) |", "|---|---|---|---|",
                  f"| {w['ours_s']:.2f} | {w['builtin_s']:.2f} | {w['ratio']:.3f} | {w['help_s']:.2f} |"]
    if "deterministic_cost" in results:
        d = results["deterministic_cost"]
        lines += ["", "## Bit-identical light tracing", "",
                  f"scenes/example3.toml (light tracing, 512 spp, variant `{d.get('variant', variant)}`), three ways "
                  f"interleaved in one run, median of {d.get('runs', 2 * args.repeats)}: `render.deterministic = true` "
                  f"(traced on every core, {d.get('threads', '?')} threads, splats summed in a fixed order), `false` "
                  "(Mitsuba's ptracer on every core, atomic float adds) and `false` on one thread (what `true` cost "
                  "before). Load average of the machine before and after: "
                  + " / ".join(f"{x:.2f}" for x in d.get("load_average", [])) + ".", "",
                  "| run | deterministic (s) | every core (s) | ratio (target <= 1.25) | one thread (s) | ratio | "
                  "same bits on 1 and all threads |", "|---|---|---|---|---|---|---|",
                  f"| median | {d['deterministic_s']:.3f} | {d['parallel_s']:.3f} | {d['ratio']:.2f} | "
                  f"{d.get('one_thread_s', float('nan')):.3f} | {d.get('one_thread_ratio', float('nan')):.2f} | "
                  f"{'yes' if d.get('bit_identical_1_and_all_threads') else 'NO'} |"]
        if "fastest_s" in d:
            f = d["fastest_s"]
            lines.append(f"| fastest | {f['fixed_order']:.3f} | {f['every_core']:.3f} | {d['fastest_ratio']:.2f} | "
                         f"{f['one_thread']:.3f} | {d['fastest_one_thread_ratio']:.2f} | |")
        if "cpu_s" in d:
            cs = d["cpu_s"]
            lines += ["", "CPU seconds of the process (all threads), medians: deterministic "
                      f"{cs['fixed_order']:.3f}, every core {cs['every_core']:.3f} (ratio {d['cpu_ratio']:.2f}), "
                      f"one thread {cs['one_thread']:.3f}. The one-thread ratio shows how many cores were free: "
                      "about 2 on an idle 2-core machine (1.94 measured before), near 1 when other work fills "
                      "them."]
    if "sensor_cost" in results:
        c = results["sensor_cost"]
        lines += ["", "## The sensor model against rendering", "",
                  "A 4096 x 3000 film (3.45 um pixels) rendered at 16 spp (bench_thin_lens.toml's camera), then "
                  "exposed "
                  "through sensor_example6.toml's sensor (Poisson, PRNU, DSNU, read noise, ADC), side by side:", "",
                  "| render (s) | sensor, a frame (s) | ratio (target < 0.10) | first frame of a seed (s) | ratio |",
                  "|---|---|---|---|---|",
                  f"| {c['render_s']:.2f} | {c['sensor_s']:.2f} | {c['ratio']:.3f} | {c['first_frame_s']:.2f} | "
                  f"{c['first_frame_ratio']:.3f} |"]
    if "sweep" in results:
        w = results["sweep"]
        lines += ["", "## Sweeps: Dask against a serial loop", "",
                  f"{w['cases']} cases (a 256 x 256 path-traced film, about {w['case_s']:.1f} s on one core each) in "
                  "a loop of `imf.render` on one core, and by `imf.sweep` on the embedded cluster with 2 workers "
                  "(one core each; EXR, sidecar and measurement included), in one run:", "",
                  "| serial (s) | cluster (s) | speed-up | overhead per case (s) | overhead / case (target < 5 %) |",
                  "|---|---|---|---|---|",
                  f"| {w['serial_s']:.1f} | {w['cluster_s']:.1f} | {w['speedup']:.2f} | "
                  f"{w['overhead_per_case_s']:.3f} | "
                  f"{100 * w['overhead_fraction']:.1f} % |"]
    if "diffraction_cost" in results:
        lines += ["", "## Diffraction sampling", "",
                  "The same scene with `camera.diffraction` false and true, side by side (camera tracing: "
                  "bench_thin_lens.toml at 32 spp; light tracing: example3.toml at 512 spp):", "",
                  "| scene | geometric (s) | diffraction (s) | extra (target < 10 %) |", "|---|---|---|---|"]
        for name, d in results["diffraction_cost"].items():
            lines.append(f"| {name} | {d['geometric_s']:.3f} | {d['diffraction_s']:.3f} | {100 * d['extra']:.1f} % |")
    if "time_to_accuracy" in results:
        t = results["time_to_accuracy"]
        lines += ["", "## Time to 1 % SE of a point source's blur diameter", "",
                  "A 0.1 mm source at 400 mm, 50 mm f/2.8 lens focused at 550 mm (blur 0.67 mm), 64 x 64 film window; "
                  "8 seeds each, independent sampler (so that SE ~ t^-1/2 holds); "
                  "time extrapolated as SE^-2.", "",
                  "| integrator | spp | s for 8 batches | relative SE | s to 1 % SE |", "|---|---|---|---|---|"]
        for row in t["rows"]:
            lines.append(f"| {row['integrator']} | {row['spp']} | {row['seconds_for_8_batches']:.2f} | "
                         f"{row['relative_se']:.2e} | {row['seconds_to_1_percent']:.3g} |")
        lines += ["", f"Light tracing is **{t['light_over_camera_speedup']:.3g}x** faster to the same accuracy "
                      "(target >= 100)."]
    if "samplers" in results:
        lines += ["", "## Falloff to 0.1 % rms, by sampler", "",
                  "Pinhole d = 2 mm, S_I = 20 mm, 32 x 32 film to 37 deg, uniform wall; rms of film / exact - 1.", "",
                  "| sampler | rms error at spp (4 / 16 / 64 / 256) | slope | spp to 0.1 % | s to 0.1 % |",
                  "|---|---|---|---|---|"]
        best = min(results["samplers"], key=lambda k: results["samplers"][k]["seconds_to_0.1_percent"])
        for name, r in results["samplers"].items():
            errs = " / ".join(f"{p['rms_error']:.2e} ({p['spp']})" for p in r["points"])
            lines.append(f"| {name}{' (best)' if name == best else ''} | {errs} | {r['slope']:.2f} | "
                         f"{r['spp_to_0.1_percent']:.3g} | {r['seconds_to_0.1_percent']:.3g} |")
    if "scaling" in results:
        lines += ["", "## Scaling and memory (imageform.render, passes of at most 2^28 samples)", "",
                  "Each case in its own process; peak RSS includes Python, Mitsuba and the film. The peak does not "
                  "grow with spp: in symbolic loops no wavefront is kept, memory is set by the film.", "",
                  "| pixels | spp | passes | s | M samples/s | peak RSS (MB) |", "|---|---|---|---|---|---|"]
        for r in results["scaling"]:
            lines.append(f"| {r['size']}x{r['size']} | {r['spp']} | {r['passes']} | {r['seconds']:.2f} | "
                         f"{r['msamples_per_s']:.1f} | {r['peak_rss_mb']:.0f} |")
    if "simulate" in results:
        lines += ["", "## simulate: a 12-megapixel picture through the thin lens", "",
                  "`simulate_to_files` of a 4000 x 3000 colour PNG onto a 1200 x 800 film at 16 spp, f/4 thin lens, "
                  "each case in its own process (whole call: decoding, mesh, render, EXR). The memory "
                  "estimate that refuses what cannot fit is 80 bytes per picture pixel (flat) and 480 (RGB-D "
                  "mesh) beside the film's (imageform.procedures.simulate).", "",
                  "| case | s | peak RSS (MB) | MB per megapixel |", "|---|---|---|---|"]
        for r in results["simulate"]:
            lines.append(f"| {r['case']} | {r['seconds']:.1f} | {r['peak_rss_mb']:.0f} | "
                         f"{r['peak_rss_mb'] / (r['picture_pixels'] / 1e6):.0f} |")
    if "validation_seconds" in results:
        lines += ["", "## Validation time", ""] + [f"- `validate {'--quick' if k == 'quick' else '(full)'}`: "
                                                  f"{v:.0f} s" for k, v in results["validation_seconds"].items()]
    (out / "results.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
