"""
Mesh objects through the thin lens: image size, illuminance, rotation
=====================================================================

A mesh file is only geometry: once Mitsuba's loader has read it and the
object's ``to_world`` (scale by ``unit``, rotate, move to ``center``) has placed
it, it must image as any other surface of the same shape.

- A square mesh of side ``a`` in focus at ``S_O`` images to a square of side
  ``|M| a`` (``M = S_I / S_O``, notes eq. (4) with the thin lens's S_I from
  eq. (13)); its width is measured as the flux of a band of rows divided by
  the band's interior illuminance and height, so the pixel edges do not
  quantise it.
- Its interior illuminance is the exact on-axis law ``E = pi L sin^2 alpha``
  (``tan alpha = D / 2 S_I``; :func:`~imageform.optics.illuminance.film_illuminance_exact`
  carried over the pixels).
- A marker 1 unit off the file's origin, rotated by ``rotate = [0, 0, 30]``,
  lands at ``|M|`` times the rotated position (camera right is world -x).

References
----------
.. [1] imageform optics notes, eqs. (4), (13), (27) and the exact view factor of a disk
   (``shared/reference/optics-notes.md``; :mod:`imageform.optics.illuminance`).
"""

from __future__ import annotations

import math

import numpy as np

from ... import measure
from ...optics import illuminance, thin_lens
from ...resources import scenes_folder
from ...scene.mesh import rotation_matrix
from .. import bounds
from ..claims import Outcome, claim
from ..harness import Settings, render_batches
from ..registry import experiment
from .common import MM, camera_table, exact_film_pixels

__all__ = ["mesh_square", "mesh_rotation"]

LUMINANCE = 100.0
FOCAL_LENGTH, F_NUMBER, DISTANCE = 50.0, 8.0, 1000.0


def _mesh(name, unit, center, rotate=(0.0, 0.0, 0.0)):
    return {"type": "mesh", "path": str(scenes_folder() / "meshes" / name), "unit": unit, "center": list(center),
            "rotate": list(rotate), "luminance": LUMINANCE}


def _scene(camera, obj):
    return {"render": {"integrator": "path", "max_depth": 2}, "camera": camera, "objects": [obj]}


@experiment(claims=("mesh_square_illuminance", "mesh_square_width"))
def mesh_square(s: Settings):
    """A 40 mm mesh square through the thin lens: image width |M| a, exact on-axis illuminance."""
    side = 40.0
    camera = camera_table("thin_lens", 3.0, 3.0, (48, 48), focal_length=FOCAL_LENGTH, f_number=F_NUMBER,
                          focus_distance=DISTANCE)
    films, u, v, scene = render_batches(s, _scene(camera, _mesh("square.ply", side, (0, 0, DISTANCE))), 64, "path",
                                        salt=400)
    model = scene.camera.model
    s_i = model.image_distance / MM
    m = float(thin_lens.magnification(FOCAL_LENGTH * MM, DISTANCE * MM))
    width = abs(m) * side
    pitch = abs(u[1] - u[0])
    exact = exact_film_pixels(LUMINANCE, model.aperture_diameter, model.image_distance, u, v)
    inner = measure.region_mask(u, v, (-0.25 * width, 0.25 * width), (-0.25 * width, 0.25 * width))
    level = measure.region_mean(films, inner)
    predicted = float(np.mean(exact[inner]))
    rows = [claim("mesh_square_illuminance", "mesh square: on-axis film illuminance pi L sin^2(alpha)",
                  measured=level.value, stderr=level.stderr, predicted=predicted, unit="lux",
                  model_error=bounds.float32_film_error(predicted, 64 * s.spp_scale),
                  as_printed="E = pi L sin^2(alpha), tan(alpha) = D / (2 S_I)",
                  evidence_note=f"square.ply x {side:g} mm at {DISTANCE:g} mm, f = {FOCAL_LENGTH:g} mm f/{F_NUMBER:g} "
                                f"in focus; the central {0.5 * width:.2f} mm square of its image")]
    # width: flux of a band of rows / (band height x interior level), per batch; the band is whole pixels
    band = measure.region_mask(u, v, (-np.inf, np.inf), (-0.25 * width, 0.25 * width))
    rows_in = np.unique(np.nonzero(band)[0])
    widths = [film[rows_in].sum(axis=1).mean() * pitch / film[inner].mean() for film in films]
    measured = measure.combine_batches(widths)
    # model error: the exact profile falls off towards the image's rim (view factor), so the band's flux over
    # its interior level is short of the width by the profile's own shortfall, computed on the exact pixels
    rim = (np.abs(u) <= width / 2)[None, :] & np.isin(np.arange(len(v)), rows_in)[:, None]
    profile_shortfall = width * (1 - float(np.mean(exact[rim])) / predicted)
    rows.append(claim("mesh_square_width", "mesh square: image width |M| a (a = 40 mm, M = S_I / S_O)",
                      measured=measured.value, stderr=measured.stderr, predicted=width, unit="mm",
                      model_error=abs(profile_shortfall) + bounds.float32_film_error(width, 64 * s.spp_scale),
                      as_printed="h_I = M h_O, M = S_I / S_O",
                      evidence_note=f"band flux over interior level; S_I = {s_i:.4f} mm, |M| = {abs(m):.5f}, "
                                    f"pitch {pitch * 1e3:.1f} um"))
    figures = {"mesh_square": {"u_mm": list(map(float, u)), "profile_lux": films.mean(axis=0)[len(v) // 2].tolist(),
                               "predicted_width_mm": width}}
    return Outcome(rows, figures)


@experiment(claims=("mesh_rotation_u", "mesh_rotation_v"))
def mesh_rotation(s: Settings):
    """A marker mesh rotated by rotate = [0, 0, 30] lands at |M| times its rotated position."""
    unit, angle = 50.0, 30.0
    camera = camera_table("thin_lens", 8.0, 8.0, (64, 64), focal_length=FOCAL_LENGTH, f_number=F_NUMBER,
                          focus_distance=DISTANCE)
    rotate = (0.0, 0.0, angle)
    films, u, v, scene = render_batches(s, _scene(camera, _mesh("marker.ply", unit, (0, 0, DISTANCE), rotate)),
                                        32, "path", salt=410)
    m = abs(float(thin_lens.magnification(FOCAL_LENGTH * MM, DISTANCE * MM)))
    world = rotation_matrix([math.radians(a) for a in rotate]) @ np.array([unit, 0.0, 0.0])
    predicted = (-m * world[0], m * world[1])          # upright image: camera right is world -x, up is +y
    centres = np.array([measure.centroid(film, u, v) for film in films])
    # model error: the falloff of the exact profile across the marker (relative slope g = -dE/dr / E) moves its
    # centroid towards the axis by var * g, var = (marker image side)^2 / 12 of a uniform square
    model = scene.camera.model
    r = math.hypot(*predicted)
    step = 1e-3
    e0, e1 = (float(illuminance.film_illuminance_exact(1.0, model.aperture_diameter, model.image_distance,
                                                       x * MM)) for x in (r, r + step))
    slope = (e0 - e1) / (e0 * step)
    side = 0.2 * unit * m
    shift = side**2 / 12 * slope
    pitch = abs(u[1] - u[0])
    rows = []
    for axis, name in ((0, "u"), (1, "v")):
        value = measure.combine_batches(centres[:, axis])
        rows.append(claim(f"mesh_rotation_{name}", f"mesh rotated by [0, 0, {angle:g}] deg: image centroid {name}",
                          measured=value.value, stderr=value.stderr, predicted=predicted[axis], unit="mm",
                          model_error=abs(shift) + 0.01 * pitch,
                          as_printed="x_w = R_z R_y R_x (unit x_file) + center; u = -M x_w, v = M y_w",
                          evidence_note=f"marker.ply (0.2-unit square at file (1, 0, 0)), unit = {unit:g} mm, "
                                        f"{DISTANCE:g} mm away in focus; falloff shift bound {abs(shift) * 1e3:.3f} um "
                                        f"+ 1 % of a pixel"))
    return Outcome(rows, {})
