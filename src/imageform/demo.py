"""What ``make demo`` runs: render the shipped ``scenes/default.toml`` and print measured against predicted, then
render the shipped colour camera (``scenes/colour_camera.toml``) and write its processed picture
(:mod:`imageform.isp`), a PNG whose path is the last line printed: a new user looks at a picture first."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from . import measure
from .isp.output import IspOutput
from .optics import illuminance
from .resources import scene_path
from .scene import load_scene
from .scene.errors import SceneWarning
from .scene.output import check_output, render_to_files
from .scene.predict import object_depth

__all__ = ["main", "SCENE_NAME", "COLOUR_SCENE_NAME", "colour_picture"]

SCENE_NAME = "default.toml"
"""The shipped scene the demo renders (:func:`imageform.resources.scene_path`)."""
COLOUR_SCENE_NAME = "colour_camera.toml"
"""The shipped colour scene whose processed picture ends the demo."""


def main(args=None) -> int:
    scene_file = scene_path(SCENE_NAME)
    scene = load_scene(scene_file)
    spp = getattr(args, "spp", None)
    exr, side, image, sidecar = render_to_files(scene, spp=spp, preview=True)
    meta = image.metadata
    film = image.channel("Y")
    u, v = image.u, image.v
    model = scene.camera.model
    pred = sidecar["predictions"]
    print(f"imageform demo: rendered {scene_file.name} -> {exr}")
    print(f"  sidecar {side}, preview {exr.with_suffix('.png')}")
    print(f"  {film.shape[1]}x{film.shape[0]} px, {meta['imageform:spp']} spp, variant {meta['imageform:variant']}, "
          f"integrator {meta['imageform:integrator']}, {image.info['seconds']:.1f} s\n")
    print(f"camera: thin lens f = {pred['focal_length_mm']:.1f} mm, f/{pred['f_number']:.1f}, focused at "
          f"{pred['focus_distance_mm']:.0f} mm, S_I = {pred['image_distance_mm']:.3f} mm, "
          f"field of view {pred['field_of_view_deg'][0]:.1f} x {pred['field_of_view_deg'][1]:.1f} deg\n")

    # the chart: a bright square next to the axis (plane coordinates 0..50 mm right and up)
    chart = scene.objects[0]
    m = abs(pred["objects"][0]["magnification"])
    period = chart.pattern["period"] * 1e3
    lo, hi = 0.15 * period * m, 0.85 * period * m
    mask = measure.region_mask(u, v, (lo, hi), (lo, hi))
    uu, vv = np.meshgrid(u, v)
    exact = illuminance.film_illuminance_exact(chart.pattern["high"], model.aperture_diameter, model.image_distance,
                                               np.hypot(uu[mask], vv[mask]) * 1e-3).mean()
    paraxial = illuminance.lens_illuminance_paraxial(chart.pattern["high"], model.aperture_diameter,
                                                     model.image_distance)
    print(f"chart square near the axis (L = {chart.pattern['high']:g} cd/m^2):")
    print(f"  measured illuminance {film[mask].mean():.4f} lux (pixel spread {film[mask].std():.4f})")
    print(f"  predicted exact      {exact:.4f} lux  (pi L x view factor of the aperture)")
    print(f"  predicted paraxial   {paraxial:.4f} lux  (notes eq. 27/28)\n")

    print("point sources (upright image coordinates in mm):")
    print(f"  {'depth':>7}  {'predicted (u, v)':>18}  {'measured (u, v)':>18}  {'blur pred':>9}  {'blur meas':>9}")
    pitch = abs(u[1] - u[0])
    forward_right = np.array([-1.0, 0.0, 0.0])  # camera right for the default pose (contract: forward x up)
    for spec, entry in zip(scene.objects[1:], pred["objects"][1:], strict=True):
        depth = object_depth(scene, spec.center)
        x_right = float(np.dot(np.asarray(spec.center), forward_right))
        y_up = spec.center[1]
        expected = (abs(entry["magnification"]) * x_right * 1e3, abs(entry["magnification"]) * y_up * 1e3)
        blur = max(entry["blur_circle_diameter_mm"], entry["geometric_image_diameter_mm"])
        window = measure.window_mask(u, v, expected, blur / 2 + 3 * pitch)
        ring = measure.window_mask(u, v, expected, blur / 2 + 6 * pitch) & ~window
        background = float(np.median(film[ring]))
        local = np.where(window, np.maximum(film - background, 0.0), 0.0)
        centre = measure.centroid(local, u, v)
        size = measure.second_moment_diameter(local, u, v)
        print(f"  {depth * 1e3:5.0f}mm  ({expected[0]:7.3f}, {expected[1]:7.3f})  ({centre[0]:7.3f}, {centre[1]:7.3f})"
              f"  {entry['blur_circle_diameter_mm']:7.3f}mm  {size:7.3f}mm")
    print(f"\n(pixel pitch {pitch * 1e3:.1f} um; the blur of the in-focus source is below a pixel, so its measured "
          "size is the pixel's)")

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", SceneWarning)
        picture = colour_picture(spp)
    monte_carlo = [w for w in caught if "Monte Carlo noise" in str(w.message)]
    for w in caught:
        if w not in monte_carlo:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    print(f"\nthe colour camera ({COLOUR_SCENE_NAME}: double Gauss, Nikon 5100 RGGB sensor, [isp]) took this picture"
          + (" (its grain is the render's Monte Carlo noise at this spp, not the sensor's photon noise)"
             if monte_carlo else "") + ":")
    print(picture)
    return 0


def colour_picture(spp=None, folder="renders"):
    """Render the shipped colour scene to ``folder/colour_camera.exr`` and write its processed picture
    ``folder/colour_camera.png`` (the scene's [isp]); returns the picture's path."""
    scene_file = scene_path(COLOUR_SCENE_NAME)
    scene = load_scene(scene_file)
    exr = Path(folder) / f"{scene.name}.exr"
    isp = IspOutput(exr.with_suffix(".png"), scene, option="picture")
    check_output(exr, scene_file, inputs=scene.input_files, extra=(isp.planned(),))
    render_to_files(scene, exr, spp=spp, scene_path=scene_file, process=isp.run)
    return isp.write()
