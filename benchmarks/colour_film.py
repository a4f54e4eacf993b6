"""The colour sensor's film: ``python benchmarks/colour_film.py [REPEATS] [PIXELS] [SPP]``.

Two scenes, each at one spp in ``llvm_ad_spectral``, rendered side by side (alternating, medians of REPEATS,
after one warm-up each): ``chart``, a ColorChecker and a grey wall under D65 through a thin lens (f = 50 mm
f/8 focused at 1 m; PIXELS square, SPP), the cheapest paths, where the film's share is largest; and
``shipped``, ``scenes/colour_camera.toml`` as shipped (the double Gauss, 480 x 320 px, 16 spp). Each through

- the spectral mono film: ``hdrfilm`` with ``pixel_format = "luminance"``;
- the spectral XYZ film imageform uses for colour scenes without a colour sensor (``pixel_format = "xyz"``);
- the colour sensor's film: ``specfilm`` with the four bands of :func:`imageform.scene.render.colour_film_bands`
  (the Nikon 5100 curves per photon, and y_bar).

Only ``mi.render`` is timed (``dr.sync_thread`` after it), not the scene load. Prints one JSON line with the
median and the minimum wall seconds, the median CPU seconds of the process (all its threads: the steadier
measure on a shared machine, where waiting for a core adds wall time but no CPU time) and the ratios
colour / mono (target < 1.3).
"""

import json
import statistics
import sys
import time


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    repeats = int(argv[0]) if argv else 5
    pixels = int(argv[1]) if len(argv) > 1 else 512
    spp = int(argv[2]) if len(argv) > 2 else 16
    import drjit as dr
    import mitsuba as mi

    mi.set_variant("llvm_ad_spectral")
    import imageform as imf
    from imageform.resources import scenes_folder

    chart = imf.load_scene({
        "render": {"white": "D65"},
        "camera": {"type": "thin_lens", "focal_length": 50, "f_number": 8, "focus_distance": 1000,
                   "film": {"width": 16, "height": 16, "pixels": [pixels, pixels]}},
        "objects": [{"type": "colorchecker", "center": [0, 0, 1000], "size": [279, 190]},
                    {"type": "plane", "center": [0, 0, 1500], "size": [3000, 3000], "reflectance": 0.3}],
        "lights": [{"type": "uniform", "illuminance": 1000, "spectrum": "D65"}]})
    shipped = imf.load_scene(scenes_folder() / "colour_camera.toml")
    out = {"benchmark": "colour_film", "variant": "llvm_ad_spectral", "repeats": repeats}
    for label, scene, n in (("chart", chart, spp), ("shipped", shipped, shipped.render.spp)):
        out[label] = _compare(mi, dr, scene, n, repeats)
    print(json.dumps(out))


def _compare(mi, dr, scene, spp, repeats):
    """The three films on one scene: medians and minima of the wall seconds, medians of the CPU seconds."""
    from imageform.cameras import sensor_dict
    from imageform.scene.builders import scene_entries
    from imageform.scene.render import colour_film_bands
    from imageform.sensor.spectral import load_sensitivity

    entries = scene_entries(mi, scene)
    model = scene.camera.model
    bands = colour_film_bands(load_sensitivity("Nikon 5100 (NPL)", 0.6))

    def load(**film):
        sensor = sensor_dict(model, scene.camera.position, scene.camera.look_at, scene.camera.up, spp=spp,
                             sampler="independent", **film)
        return mi.load_dict({"type": "scene", "integrator": {"type": "path", "max_depth": scene.render.max_depth},
                             "sensor": sensor, **entries})

    scenes = {"mono": load(pixel_format="luminance"), "xyz": load(pixel_format="xyz"),
              "colour": load(pixel_format="colour", bands=bands)}
    times = {name: [] for name in scenes}
    cpu = {name: [] for name in scenes}
    for round_ in range(repeats + 1):
        for name, mi_scene in scenes.items():
            start, start_cpu = time.perf_counter(), time.process_time()
            image = mi.render(mi_scene, seed=round_, spp=spp)
            dr.sync_thread()
            elapsed, used = time.perf_counter() - start, time.process_time() - start_cpu
            del image
            if round_:                          # round 0 warms up (kernel compilation)
                times[name].append(elapsed)
                cpu[name].append(used)
    medians = {name: statistics.median(t) for name, t in times.items()}
    minima = {name: min(t) for name, t in times.items()}
    cpu_medians = {name: statistics.median(t) for name, t in cpu.items()}
    return {"pixels": list(model.film.pixels), "spp": spp, "seconds": medians, "seconds_min": minima,
            "ratio_colour_over_mono": medians["colour"] / medians["mono"],
            "ratio_xyz_over_mono": medians["xyz"] / medians["mono"],
            "ratio_colour_over_mono_min": minima["colour"] / minima["mono"],
            "cpu_seconds": cpu_medians,
            "ratio_colour_over_mono_cpu": cpu_medians["colour"] / cpu_medians["mono"]}


if __name__ == "__main__":
    main()
