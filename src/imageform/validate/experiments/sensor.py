"""
The sensor: Example 6's film illuminance recorded as digital numbers
====================================================================
"""

from __future__ import annotations

from ... import measure, resources
from ...image import Image
from ...optics import illuminance
from ...scene import load_scene
from ...sensor.emva1288 import dn_moments
from ...sensor.model import electrons_per_pixel, expose, photons_per_pixel
from ..claims import Outcome, claim
from ..harness import Settings, render_batches
from ..registry import experiment

__all__ = ["sensor_example6"]


@experiment(claims=("sensor_example6",))
def sensor_example6(s: Settings):
    """Example 6's scene on the 12-bit sensor of ``scenes/sensor_example6.toml``: the mean DN of each seed's
    exposure against the EMVA 1288 model's mean DN at the exact film illuminance."""
    scene_file = resources.scene_path("sensor_example6.toml")
    scene = load_scene(scene_file)
    raw = {k: v for k, v in scene.raw.items() if k != "sensor"}
    films, u, v, resolved = render_batches(s, raw, 256, "path", salt=300)
    sensor = scene.sensor
    model = scene.camera.model
    means = []
    for b, film in enumerate(films):
        image = Image(film.astype("float32"), ("Y",), u, v, {"imageform:quantity": "illuminance"})
        means.append(float(expose(image, sensor, seed=s.seed + b, pixel_area=model.film.pixel_area)["DN"].mean()))
    m = measure.combine_batches(means)

    lum = float(illuminance.lambertian_reflector_luminance(0.5, 1000.0))
    film_lux = model.on_axis_illuminance(lum)
    photons = float(photons_per_pixel(film_lux, "illuminance", model.film.pixel_area, sensor))
    electrons = float(electrons_per_pixel(film_lux, "illuminance", model.film.pixel_area, sensor))
    predicted, variance = dn_moments(electrons, sensor)
    # the 0.22 mm film reaches 0.13 deg off axis: its illuminance falls by 2 (r/S_I)^2 < 1e-5 at the corners
    model_error = 1e-5 * (predicted - sensor.black_level)
    return Outcome([claim("sensor_example6", "Example 6 on a 12-bit sensor (2 ms, eta 0.6, K 0.25): mean DN",
                          measured=m.value, stderr=m.stderr, predicted=predicted, unit="DN", model_error=model_error,
                          as_printed="(the notes stop at film illuminance)",
                          evidence_note=f"{len(films)} seeds, each rendered and exposed once (64 x 64 pixels of "
                                        f"3.45 um); the EMVA 1288 model at the exact film illuminance "
                                        f"{film_lux:.4f} lux, {photons:.1f} photons per pixel, rounding and the "
                                        "dark current included (sensor.emva1288.dn_moments)")])
