"""Autofocus cost: ``imageform focus`` against one render, in renders' worth of time.

``python benchmarks/focus.py [REPEATS] [SCENE ...]`` (default 3 repeats, the shipped ``focus_thin_lens`` and
``focus_dgauss`` scenes). In one process, after a warm-up render (the variant, Mitsuba's plugins):

- ``render_s``: median time of ``imf.render`` of the scene at its spp, each repeat at another film distance (a
  new camera, as a through-focus scan or a user's next shot renders it: Dr.Jit compiles its kernels anew);
- ``focus_s``: median time of ``imf.focus`` from the scene's start, each repeat with another seed;
- ``renders_worth = focus_s / render_s`` (target: at most 20), with the evaluations (reverse-mode gradients)
  the search took and the time of one evaluation in renders.

Prints one JSON line per scene. Timings on a shared machine vary: compare ratios from the same run.
"""

from __future__ import annotations

import json
import statistics
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "src"))

TARGET = 20.0
"""``imageform focus`` converges in at most this many renders' worth of time."""


def measure(path, repeats: int) -> dict:
    import imageform as imf
    from imageform.procedures.focus import DEFAULT_KEY, default_step, key_value, scene_with

    scene = imf.load_scene(path)
    x0, step = key_value(scene, DEFAULT_KEY), default_step(scene, DEFAULT_KEY)
    imf.render(scene, progress=False)                             # warm-up: variant, plugins
    renders = []
    for k in range(repeats):
        moved = scene_with(scene, DEFAULT_KEY, x0 + (k + 1) * 0.37 * step)
        start = time.perf_counter()
        imf.render(moved, seed=k, progress=False)
        renders.append(time.perf_counter() - start)
    focuses, evaluations = [], []
    for k in range(repeats):
        start = time.perf_counter()
        result = imf.focus(scene, seed=k)
        focuses.append(time.perf_counter() - start)
        evaluations.append(result.evaluations)
    render_s, focus_s = statistics.median(renders), statistics.median(focuses)
    per_evaluation = statistics.median(t / n for t, n in zip(focuses, evaluations, strict=True))
    return {"scene": Path(path).name, "camera": scene.camera.model.kind, "pixels": list(scene.camera.model.film.pixels),
            "spp": scene.render.spp, "render_s": render_s, "focus_s": focus_s, "renders_worth": focus_s / render_s,
            "target": TARGET, "evaluations": evaluations, "evaluation_in_renders": per_evaluation / render_s,
            "repeats": repeats}


def main(argv) -> None:
    from imageform import resources

    repeats = int(argv[0]) if argv else 3
    scenes = argv[1:] or [str(resources.scenes_folder() / n) for n in ("focus_thin_lens.toml", "focus_dgauss.toml")]
    for path in scenes:
        print(json.dumps(measure(path, repeats)), flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
