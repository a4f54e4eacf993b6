"""Even-asphere benchmark: ``python benchmarks/asphere.py [REPEATS] [PIXELS] [SPP]``.

The ``lens`` camera with the aspheric singlet of the ``aspheres`` experiment (two even aspheres: Newton's
iteration at each) against the same lens with its conic and aspheric terms removed (two spheres, solved in
closed form): a luminous wall 1 m away, the same film, spp and integrator (``path``, llvm_ad_mono), rendered in
one process, alternating, after one warm-up render each (the kernels' compilation); medians of the wall times.
The aspheric lens is timed twice, with the Newton steps unrolled (the default) and in a ``drjit.while_loop``
(``imageform.optics.lens.surfaces.NEWTON_LOOP``). Prints one JSON line with the medians and the ratios to the
spherical lens (target <= 1.3).
"""

import json
import statistics
import sys
import time


def scene(surfaces, pixels):
    return {"render": {"integrator": "path", "max_depth": 2, "variant": "llvm_ad_mono"},
            "camera": {"type": "lens", "surfaces": surfaces, "focus_distance": 1000,
                       "film": {"width": 6, "height": 6, "pixels": [pixels, pixels]}},
            "objects": [{"type": "plane", "center": [0, 0, 1000], "size": [1500, 1500], "luminance": 100.0}]}


def main(repeats=5, pixels=256, spp=64):
    import imageform as imf
    from imageform.optics.lens import surfaces as kernel
    from imageform.validate.experiments.aspheres import ASPHERIC_SINGLET

    aspheric = [dict(row) for row in ASPHERIC_SINGLET["surfaces"]]
    spherical = [{k: v for k, v in row.items() if k not in ("conic", "aspheric")} for row in aspheric]
    asph = imf.load_scene(scene(aspheric, pixels))
    # (scene, Newton loop): the unrolled steps (the default) and drjit.while_loop, on the same aspheric scene
    cases = {"aspheric": (asph, "unrolled"), "aspheric_while": (asph, "while"),
             "spherical": (imf.load_scene(scene(spherical, pixels)), "unrolled")}
    times = {name: [] for name in cases}
    try:
        for resolved, loop in cases.values():            # warm-up: compile each kernel once
            kernel.NEWTON_LOOP = loop
            imf.render(resolved, spp=spp, seed=0)
        for r in range(repeats):
            for name, (resolved, loop) in cases.items():
                kernel.NEWTON_LOOP = loop
                t0 = time.perf_counter()
                imf.render(resolved, spp=spp, seed=r + 1)
                times[name].append(time.perf_counter() - t0)
    finally:
        kernel.NEWTON_LOOP = "unrolled"
    med = {name: statistics.median(v) for name, v in times.items()}
    print(json.dumps({"benchmark": "asphere", "pixels": pixels, "spp": spp, "repeats": repeats,
                      **{f"{name}_s": v for name, v in med.items()},
                      "ratio": med["aspheric"] / med["spherical"],
                      "ratio_while": med["aspheric_while"] / med["spherical"]}))


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:4]))
