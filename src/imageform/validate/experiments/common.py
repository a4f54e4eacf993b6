"""
Helpers shared by the experiments: exact pixel-averaged films and falloff series
================================================================================
"""

from __future__ import annotations

import math

import numpy as np

from ... import measure
from ...optics import illuminance, imaging_3d, pinhole

__all__ = ["MM", "camera_table", "oblique_source_image", "exact_film_pixels", "exact_film_average",
           "exact_falloff_exponent", "law_exponent", "falloff_series"]

from ...units import MM


def camera_table(kind, film_w=8.0, film_h=8.0, pixels=(64, 64), **params):
    return {"type": kind, **params, "film": {"width": film_w, "height": film_h, "pixels": list(pixels)}}


def oblique_source_image(radius, image_distance, distance, field_angle):
    """Uniform-disk-equivalent (second-moment) diameter of a source disk's image: the quadratic mean of
    the ellipse axes of :func:`imaging_3d.disk_image_axes` (``distance`` is along the line of sight)."""
    tangential, radial = imaging_3d.disk_image_axes(radius, image_distance, distance * math.cos(field_angle),
                                                    field_angle)
    return math.sqrt((tangential**2 + radial**2) / 2)




def exact_film_pixels(luminance, aperture, image_distance, u, v, sub=4):
    """Exact illuminance (view factor of the aperture) of each pixel, averaged over its area by a
    ``sub x sub`` midpoint rule (u, v in mm; H x W)."""
    du, dv = abs(u[1] - u[0]) if len(u) > 1 else 0.0, abs(v[1] - v[0]) if len(v) > 1 else 0.0
    offsets = (np.arange(sub) + 0.5) / sub - 0.5
    uu = (np.asarray(u)[:, None] + offsets[None, :] * du).ravel()
    vv = (np.asarray(v)[:, None] + offsets[None, :] * dv).ravel()
    r = np.hypot(uu[None, :], vv[:, None]) * MM
    values = illuminance.film_illuminance_exact(luminance, aperture, image_distance, r)
    return values.reshape(len(v), sub, len(u), sub).mean(axis=(1, 3))


def exact_film_average(luminance, aperture, image_distance, u, v, sub=4):
    """Exact illuminance averaged over all the pixels' areas (see :func:`_exact_film_pixels`)."""
    return float(np.mean(exact_film_pixels(luminance, aperture, image_distance, u, v, sub)))


def exact_falloff_exponent(luminance, aperture, image_distance_mm, u, v):
    """cos^n exponent of the exact, pixel-averaged profile fitted like the renders, and its quadrature error
    (8 x 8 against 4 x 4 sub-pixels), which is the stated model error of the falloff checks."""
    fits = []
    for sub in (4, 8):
        exact = exact_film_pixels(luminance, aperture, image_distance_mm * MM, u, v, sub)
        fits.append(measure.falloff_exponent(np.stack([exact, exact]), u, v, image_distance_mm).value)
    return fits[1], abs(fits[1] - fits[0]), exact_film_pixels(luminance, aperture, image_distance_mm * MM, u, v, 8)


def law_exponent(power, image_distance_mm, u, v, sub=8):
    """The cos^n exponent that the film's pixel averaging makes of an exact cos^power law (fitted like the
    renders): what a printed cos^4 or cos^3 law predicts for the measured exponent."""
    du, dv = abs(u[1] - u[0]), abs(v[1] - v[0])
    offsets = (np.arange(sub) + 0.5) / sub - 0.5
    uu = (np.asarray(u)[:, None] + offsets[None, :] * du).ravel()
    vv = (np.asarray(v)[:, None] + offsets[None, :] * dv).ravel()
    phi = pinhole.field_angle(np.hypot(uu[None, :], vv[:, None]), image_distance_mm)
    law = (np.cos(phi) ** power).reshape(len(v), sub, len(u), sub).mean(axis=(1, 3))
    return measure.falloff_exponent(np.stack([law, law]), u, v, image_distance_mm).value






def falloff_series(films, u, v, image_distance_mm, exact):
    """Relative illuminance against field angle (batch means and SE in rings) for the falloff figure."""
    uu, vv = np.meshgrid(u, v)
    phi = np.degrees(pinhole.field_angle(np.hypot(uu, vv), image_distance_mm))
    bins = np.linspace(0, phi.max() + 1e-9, 13)
    index = np.digitize(phi, bins) - 1
    centre = films[:, index == 0].mean(axis=1)
    angles, means, errors, exact_rel = [], [], [], []
    for k in range(len(bins) - 1):
        sel = index == k
        if not sel.any():
            continue
        per_batch = films[:, sel].mean(axis=1) / centre
        angles.append(float(phi[sel].mean()))
        means.append(float(per_batch.mean()))
        errors.append(float(per_batch.std(ddof=1) / np.sqrt(len(per_batch))))
        exact_rel.append(float(exact[sel].mean() / exact[index == 0].mean()))
    return {"angle_deg": angles, "relative": means, "stderr": errors, "exact": exact_rel}
