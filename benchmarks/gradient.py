"""Gradient benchmarks, in one process, warm, alternating, medians:
``python benchmarks/gradient.py [REPEATS] [PIXELS] [SPP]``.

For two scenes through the thin lens (f = 50 mm f/2.8, ``PIXELS`` square, ``SPP`` samples per pixel, llvm_ad_mono):
a smooth one (a diffuse disk lit by two point sources) and a hard-edged one (a slanted-edge chart, whose
derivative includes the edge term), and the chart through the double Gauss at f/4 (``lens_edge``: the image
distance by the flux of landing points; its keys are the image distance and the chart's distance), each loaded
once (:class:`imageform.scene.gradient.GradientSetup`), the times of

- a render of the same loaded scene (the image ``imf.gradient`` differentiates: ``primal``);
- a forward-mode gradient of one key (``camera.image_distance``; ``forward_films``: targets <= 3x the render);
- a reverse-mode gradient of a loss (the mean squared difference from a target image) with respect to one key
  (``reverse_1``: target <= 4x the render; for one key :func:`~imageform.scene.gradient.reverse` contracts the
  image gradient with a forward-mode film) and to three keys (``reverse_3``: Mitsuba's backward pass).

Prints one JSON line: the medians (s) and the ratios to the render.
"""

import json
import statistics
import sys
import time

import numpy as np


def _scenes(pixels):
    from imageform.validate.experiments.derivatives import edge_scene, smooth_scene

    thin = {"type": "thin_lens", "focal_length": 50.0, "f_number": 2.8, "image_distance": 53.0}
    film = {"width": 8.0, "height": 8.0, "pixels": [pixels, pixels]}
    from imageform.resources import scenes_folder
    from imageform.validate.experiments.derivatives import LENS_FILE

    lens = {"type": "lens", "prescription": str(scenes_folder() / LENS_FILE), "f_number": 4.0, "image_distance": 40.0}
    out = {}
    for name, make, camera in (("smooth", smooth_scene, thin), ("edge", edge_scene, thin),
                               ("lens_edge", edge_scene, lens)):
        raw = make(camera)
        raw["camera"]["film"] = film
        raw["render"]["variant"] = "llvm_ad_mono"
        out[name] = raw
    return out


def bench(repeats=5, pixels=128, spp=16):
    import drjit as dr

    from imageform.scene.gradient import GradientSetup, forward_films, primal, reverse
    from imageform.scene.schema import load_scene

    result = {"pixels": pixels, "spp": spp, "repeats": repeats}
    for name, raw in _scenes(pixels).items():
        keys = ["camera.image_distance", "objects.0.center.2"] if name == "lens_edge" else \
            ["camera.image_distance", "camera.f_number", "objects.0.center.2"]
        setup = GradientSetup(load_scene(raw), keys, spp, 0)
        target = primal(None, setup=setup)
        goal = setup.mi.TensorXf((target * 0.9)[..., None].astype(np.float32))

        def loss(image, goal=goal):
            return dr.mean(dr.square(image - goal), axis=None)

        tasks = {"render": lambda setup=setup: primal(None, setup=setup),
                 "forward": lambda setup=setup, keys=keys: forward_films(setup, keys[:1]),
                 "reverse_1": lambda setup=setup, loss=loss, keys=keys: reverse(setup, keys[:1], loss),
                 "reverse_3": lambda setup=setup, loss=loss, keys=keys: reverse(setup, keys, loss)}
        for task in tasks.values():            # compile every kernel once
            task()
        times = {k: [] for k in tasks}
        for r in range(repeats):
            for k, task in tasks.items():      # alternating: drifts of the machine hit all three alike
                setup.seed = r + 1
                start = time.perf_counter()
                task()
                times[k].append(time.perf_counter() - start)
        med = {k: statistics.median(v) for k, v in times.items()}
        result[name] = {**{f"{k}_s": round(v, 4) for k, v in med.items()},
                        "forward_over_render": round(med["forward"] / med["render"], 2),
                        "reverse_1_over_render": round(med["reverse_1"] / med["render"], 2),
                        "reverse_3_over_render": round(med["reverse_3"] / med["render"], 2)}
    return result


if __name__ == "__main__":
    args = [int(a) for a in sys.argv[1:]]
    print(json.dumps(bench(*args)))
