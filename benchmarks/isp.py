"""The image processing against the render it processes: ``python benchmarks/isp.py [REPEATS]``.

The shipped ``scenes/colour_camera.toml`` (double Gauss, Nikon 5100 RGGB sensor, its ``[isp]``) at 4096 x 3000
pixels and 16 spp is rendered once (the render's own timing: the Mitsuba passes and the sensor's exposure); the
image processing of its DN (:func:`imageform.isp.pipeline.process_image`: black level, white balance, each
demosaicing algorithm, the CCM, exposure, sRGB) is then timed ``REPEATS`` times (median), and the 8-bit PNG
encoding of the picture once. Target: the ISP under 10 % of the render. Prints one JSON line.
"""

import json
import statistics
import sys
import time
from dataclasses import replace

import numpy as np


def main(repeats: int = 3) -> dict:
    from imageform.isp.picture import quantise
    from imageform.isp.pipeline import process_image
    from imageform.resources import lens_path, scene_path
    from imageform.scene import load_scene
    from imageform.scene.render import render

    scene = load_scene(scene_path("colour_camera.toml"))
    raw = dict(scene.raw)
    raw["camera"] = {**raw["camera"], "film": {**raw["camera"]["film"], "pixels": [4096, 3000],
                                               "width": 24.0, "height": 24.0 * 3000 / 4096}}
    raw["camera"]["prescription"] = str(lens_path("dgauss.50mm.dat"))
    scene = load_scene(raw, name="colour_camera_4096")
    start = time.perf_counter()
    image = render(scene, spp=16, progress=False)
    render_seconds = time.perf_counter() - start
    out = {"pixels": [4096, 3000], "spp": 16, "variant": image.metadata["imageform:variant"],
           "render_s": render_seconds, "render_passes_s": image.info["seconds"]}
    for method in ("bilinear", "malvar2004", "menon2007"):
        settings = replace(scene.isp, demosaic=method)
        times = []
        for _ in range(repeats):
            t = time.perf_counter()
            result = process_image(image, scene.sensor, settings)
            times.append(time.perf_counter() - t)
        out[f"isp_{method}_s"] = statistics.median(times)
        out[f"isp_{method}_over_render"] = statistics.median(times) / render_seconds
    t = time.perf_counter()
    quantise(result.picture, 8)
    out["quantise_s"] = time.perf_counter() - t
    out["picture_mean"] = float(np.mean(result.picture))
    return out


if __name__ == "__main__":
    print(json.dumps(main(int(sys.argv[1]) if len(sys.argv) > 1 else 3)))
