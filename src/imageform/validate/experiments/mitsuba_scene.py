"""
A Mitsuba 3 scene file through imageform's pinhole and Mitsuba's own camera
===========================================================================

The shipped XML room (``scenes/room.xml``, loaded through ``[mitsuba]``) seen
from the same pose by Mitsuba's ``perspective`` camera (pixel values:
radiance, box-filtered over the pixel) and by imageform's pinhole of the same
field of view (pixel values: film illuminance). A pinhole of diameter ``d`` at
``S_I`` from the film gives ``E = pi L F(d/2, S_I, r)`` (the view factor of the
hole, :func:`imageform.optics.illuminance.film_illuminance_exact`), which tends
to ``L cos^4(phi) pi (d/2)^2 / S_I^2`` for a small hole, so

    sum(E) / sum(L cos^4 phi) = pi (d/2)^2 / S_I^2,

for any scene and any BSDF. Two departures bound the model error: the exact
view factor against its small-hole limit (computed), and the hole's blur: a
film point sees the scene through a disk of radius ``rho = (d/2)(1 + S_I/D)``
(``D`` the nearest surface), which moves flux across the film's border; the
net change of the film's sum is at most ``P * (4 rho / 3 pi) * E_border``
(``P`` the perimeter, ``4 rho / 3 pi`` a uniform disk's mean offset along a
direction, ``E_border`` the largest border pixel).

References
----------
Mitsuba 3 plugin reference, ``perspective``; notes, "Pinhole camera"
(the cos^4 law and ``E = pi L (d/2)^2 / S_I^2``).
"""

from __future__ import annotations

import math

import numpy as np

from ... import resources
from ...optics import illuminance, thin_lens
from ...scene.mitsuba_file import mitsuba_entries
from ..claims import Outcome, claim
from ..harness import Settings, mitsuba_variant, render_batches
from ..registry import experiment

__all__ = ["mitsuba_scene_perspective", "mitsuba_scene_thinlens"]

FILM = (36.0, 24.0, 72, 48)          # mm, mm, pixels
IMAGE_DISTANCE = 50.0                # mm
HOLE = 0.02                          # mm
NEAREST_SURFACE = 2000.0             # mm: the room's walls from (0, 1000, -2000) mm (front of the room at z = 0)


def _figure_data(builtin, physical, u, v, builtin_name, ratio, stderr) -> dict:
    """The figure's series (JSON lists): Mitsuba's picture x factor and imageform's, both in lux."""
    return {"builtin": [[float(f"{x:.5g}") for x in row] for row in np.asarray(builtin, float)],
            "physical": [[float(f"{x:.5g}") for x in row] for row in np.asarray(physical, float)],
            "u": [float(x) for x in u], "v": [float(x) for x in v],
            "builtin_name": builtin_name, "ratio": float(ratio), "stderr": float(stderr)}


def _builtin_films(s: Settings, resolved, sensor: dict, image_distance: float, spp: int):
    """Batches of Mitsuba's own camera (``sensor``'s type and keys) on the film and pose of FILM, radiance."""
    width, _, nx, ny = FILM
    with mitsuba_variant("mono") as variant:
        import mitsuba as mi

        fov = math.degrees(2 * math.atan(width / 2 / image_distance))
        sensor = {**sensor, "fov": fov, "fov_axis": "x",
                  "to_world": mi.ScalarTransform4f().look_at(origin=[0, 1, -2], target=[0, 1, 0], up=[0, 1, 0]),
                  "sampler": {"type": "multijitter", "sample_count": spp * s.spp_scale},
                  "film": {"type": "hdrfilm", "width": nx, "height": ny, "rfilter": {"type": "box"},
                           "pixel_format": "luminance"}}
        builtin = mi.load_dict({"type": "scene", "integrator": {"type": "path", "max_depth": 3}, "sensor": sensor,
                                **mitsuba_entries(mi, resolved.mitsuba, variant)})
        return np.stack([np.array(mi.render(builtin, seed=s.seed + 7919 + b), dtype=np.float64)[..., 0]
                         for b in range(s.batches)])


@experiment(claims=("mitsuba_scene_perspective",),
            figures=("mitsuba_scene",))
def mitsuba_scene_perspective(s: Settings):
    """A Mitsuba XML scene through imageform's pinhole and Mitsuba's perspective camera: the ratio of film
    illuminance to radiance x cos^4 is pi (d/2)^2 / S_I^2."""
    width, height, nx, ny = FILM
    xml = resources.scenes_folder() / "room.xml"
    scene = {"render": {"integrator": "path", "max_depth": 3},
             "camera": {"type": "pinhole", "aperture_diameter": HOLE, "image_distance": IMAGE_DISTANCE,
                        "position": [0, 1000, -2000], "look_at": [0, 1000, 0], "up": [0, 1, 0],
                        "film": {"width": width, "height": height, "pixels": [nx, ny]}},
             "mitsuba": {"file": str(xml), "unit": 1000}}
    spp = 16
    films, u, v, resolved = render_batches(s, scene, spp, "path", salt=510)
    radiance = _builtin_films(s, resolved, {"type": "perspective"}, IMAGE_DISTANCE, spp)
    uu, vv = np.meshgrid(u, v)
    r = np.hypot(uu, vv)
    cos4 = (IMAGE_DISTANCE / np.hypot(IMAGE_DISTANCE, r)) ** 4
    constant = math.pi * (HOLE / 2) ** 2 / IMAGE_DISTANCE ** 2
    ratios = films.sum(axis=(1, 2)) / (radiance * cos4).sum(axis=(1, 2))
    value = float(ratios.mean())
    stderr = float(ratios.std(ddof=1) / math.sqrt(len(ratios)))
    # model error: the exact view factor against its small-hole limit, and the blur's flux across the border
    exact = illuminance.film_illuminance_exact(1.0, HOLE * 1e-3, IMAGE_DISTANCE * 1e-3, r * 1e-3)
    hole_error = float(np.max(np.abs(exact / cos4 - constant)))
    rho = HOLE / 2 * (1 + IMAGE_DISTANCE / NEAREST_SURFACE)
    mean_film = films.mean(axis=0)
    border = max(mean_film[0].max(), mean_film[-1].max(), mean_film[:, 0].max(), mean_film[:, -1].max())
    pixel_area = (width / nx) * (height / ny)
    leak = 2 * (width + height) * (4 * rho / (3 * math.pi)) * border / (mean_film.sum() * pixel_area)
    model_error = hole_error + leak * value
    pixel_ratio = mean_film / (radiance.mean(axis=0) * cos4) / constant
    micro = 1e6
    figure = _figure_data(radiance.mean(axis=0) * cos4 * constant, mean_film, u, v, "perspective",
                          value / constant, stderr / constant)
    return Outcome([claim(
        "mitsuba_scene_perspective",
        "a Mitsuba XML scene through the pinhole and Mitsuba's perspective camera: E / (L cos^4) = pi (d/2)^2 / S_I^2",
        measured=value * micro, stderr=stderr * micro, predicted=constant * micro, unit="usr",
        model_error=float(model_error) * micro, as_printed="E = pi L (d/2)^2 cos^4(phi) / S_I^2",
        figure="mitsuba_scene",
        evidence_note=f"scenes/room.xml ([mitsuba], unit 1000: diffuse walls, a rough metal sphere, a box, an area "
                      f"light) from (0, 1000, -2000) mm, d = {HOLE} mm, S_I = {IMAGE_DISTANCE} mm, {nx} x {ny} px, "
                      f"{spp * s.spp_scale} spp x {s.batches} batches per camera; ratio of the film sums per batch "
                      f"pair; model error: exact view factor {hole_error / constant:.1e} and the hole's blur across "
                      f"the border {leak:.1e} (relative); per-pixel ratio / constant: median "
                      f"{float(np.median(pixel_ratio)):.4f}, 5-95 % {float(np.percentile(pixel_ratio, 5)):.3f} to "
                      f"{float(np.percentile(pixel_ratio, 95)):.3f} (Monte Carlo noise of both cameras)")],
                   {"mitsuba_scene": {"pinhole": figure}})


FOCAL_LENGTH, F_NUMBER, FOCUS = 50.0, 4.0, 3800.0          # mm; focus on the sphere


@experiment(claims=("mitsuba_scene_thinlens",),
            figures=("mitsuba_scene",))
def mitsuba_scene_thinlens(s: Settings):
    """A Mitsuba XML scene through imageform's thin lens and Mitsuba's thinlens camera (same focus and
    aperture): the same picture, defocus included, up to the exact view factor of the aperture."""
    width, height, nx, ny = FILM
    xml = resources.scenes_folder() / "room.xml"
    scene = {"render": {"integrator": "path", "max_depth": 3},
             "camera": {"type": "thin_lens", "focal_length": FOCAL_LENGTH, "f_number": F_NUMBER,
                        "focus_distance": FOCUS, "position": [0, 1000, -2000], "look_at": [0, 1000, 0],
                        "up": [0, 1, 0], "film": {"width": width, "height": height, "pixels": [nx, ny]}},
             "mitsuba": {"file": str(xml), "unit": 1000}}
    spp = 16
    films, u, v, resolved = render_batches(s, scene, spp, "path", salt=520)
    image_distance = float(thin_lens.image_distance(FOCAL_LENGTH * 1e-3, FOCUS * 1e-3)) * 1e3
    aperture = FOCAL_LENGTH / F_NUMBER
    radiance = _builtin_films(s, resolved, {"type": "thinlens", "aperture_radius": aperture / 2e3,
                                            "focus_distance": FOCUS * 1e-3}, image_distance, spp)
    uu, vv = np.meshgrid(u, v)
    r = np.hypot(uu, vv)
    factor = illuminance.film_illuminance_exact(1.0, aperture * 1e-3, image_distance * 1e-3, r * 1e-3)
    ratios = films.sum(axis=(1, 2)) / (radiance * factor).sum(axis=(1, 2))
    value = float(ratios.mean())
    stderr = float(ratios.std(ddof=1) / math.sqrt(len(ratios)))
    # the blur moves flux across the film's border: blur circle C = D |S_I - S_I'| / S_I' of the nearest
    # and farthest surfaces (2 m and the back wall, 5 m), radius C / 2, mean offset 4 rho / 3 pi
    blur = max(aperture * abs(image_distance - float(thin_lens.image_distance(FOCAL_LENGTH * 1e-3, z * 1e-3)) * 1e3)
               / (float(thin_lens.image_distance(FOCAL_LENGTH * 1e-3, z * 1e-3)) * 1e3) for z in (2000.0, 5000.0))
    rho = blur / 2
    mean_film = films.mean(axis=0)
    border = max(mean_film[0].max(), mean_film[-1].max(), mean_film[:, 0].max(), mean_film[:, -1].max())
    pixel_area = (width / nx) * (height / ny)
    leak = 2 * (width + height) * (4 * rho / (3 * math.pi)) * border / (mean_film.sum() * pixel_area)
    cos4 = (image_distance / np.hypot(image_distance, r)) ** 4
    constant = math.pi / (4 * F_NUMBER ** 2) * (FOCAL_LENGTH / image_distance) ** 2
    spread = float(np.max(np.abs(factor / (constant * cos4) - 1)))
    pixel_ratio = mean_film / (radiance.mean(axis=0) * factor)
    figure = _figure_data(radiance.mean(axis=0) * factor, mean_film, u, v, "thinlens", value, stderr)
    return Outcome([claim(
        "mitsuba_scene_thinlens",
        "a Mitsuba XML scene through the thin lens and Mitsuba's thinlens: E / (L pi F) = 1 (F the aperture's "
        "exact view factor)",
        measured=value, stderr=stderr, predicted=1.0, unit="1", model_error=float(leak), figure="mitsuba_scene",
        as_printed="E = pi L F(D/2, S_I, r)",
        evidence_note=f"scenes/room.xml from (0, 1000, -2000) mm, f = {FOCAL_LENGTH} mm, N = {F_NUMBER}, focus "
                      f"{FOCUS} mm (S_I = {image_distance:.3f} mm), {nx} x {ny} px, {spp * s.spp_scale} spp x "
                      f"{s.batches} batches per camera; the factor pi F is not the constant pi/(4 N^2) (f/S_I)^2 "
                      f"cos^4: it departs from it by up to {spread:.1e} on this film; model error: the blur "
                      f"({blur:.3f} mm at most) across the border {leak:.1e}; per-pixel ratio: median "
                      f"{float(np.median(pixel_ratio)):.4f}, 5-95 % {float(np.percentile(pixel_ratio, 5)):.3f} to "
                      f"{float(np.percentile(pixel_ratio, 95)):.3f}")],
                   {"mitsuba_scene": {"thin_lens": figure}})
