"""
Diffraction: the Airy pattern of a focused point at f/8 and f/16
================================================================
"""

from __future__ import annotations

import math

import numpy as np

from ... import measure
from ...optics import diffraction
from ..claims import Outcome, claim
from ..harness import Settings, render_batches
from .common import MM

__all__ = ["airy_pattern"]

LAMBDA_NM = 550.0


def _ring_estimator(film, u, v, centre, r_guess):
    """The first dark ring's radius: the minimum of the azimuthally averaged profile (bins of a third of a
    pixel) near ``r_guess``, by a parabola through the lowest bin and its neighbours."""
    uu, vv = np.meshgrid(u, v)
    rr = np.hypot(uu - centre[0], vv - centre[1])
    pitch = abs(u[1] - u[0])
    edges = np.arange(0.5 * r_guess, 1.5 * r_guess, pitch / 3)
    index = np.digitize(rr, edges)
    profile = np.array([film[index == k].mean() if np.any(index == k) else np.nan for k in range(1, len(edges))])
    centres = 0.5 * (edges[1:] + edges[:-1])
    k = int(np.nanargmin(profile))
    k = min(max(k, 1), len(profile) - 2)
    y0, y1, y2 = profile[k - 1:k + 2]
    shift = 0.5 * (y0 - y2) / (y0 - 2 * y1 + y2) if (y0 - 2 * y1 + y2) > 0 else 0.0
    return float(centres[k] + shift * (centres[1] - centres[0]))


def _exact_film(u, v, n_w, sub=6):
    """The Airy pattern averaged over each pixel (``sub x sub`` midpoint rule), in mm units."""
    du, dv = abs(u[1] - u[0]), abs(v[1] - v[0])
    offsets = (np.arange(sub) + 0.5) / sub - 0.5
    uu = (np.asarray(u)[:, None] + offsets[None, :] * du).ravel()
    vv = (np.asarray(v)[:, None] + offsets[None, :] * dv).ravel()
    r = np.hypot(uu[None, :], vv[:, None]) * MM
    psf = diffraction.airy_intensity(r, LAMBDA_NM * 1e-9, n_w)
    return psf.reshape(len(v), sub, len(u), sub).mean(axis=(1, 3)) * MM**2   # power per pixel / pixel-area-mm^2


def airy_pattern(s: Settings):
    """A distant point focused by a 50 mm lens at f/8 and f/16 with ``camera.diffraction``: the first dark
    ring's radius and the encircled energy inside it, against the Airy pattern (Born & Wolf 8.5.2)."""
    rows, figures = [], {"airy": {}}
    f = 50.0
    for k, n in enumerate((8.0, 16.0)):
        r1 = float(diffraction.airy_first_zero_radius(LAMBDA_NM * 1e-9, n)) / MM       # mm
        window = 6 * r1
        camera = {"type": "thin_lens", "focal_length": f, "f_number": n, "image_distance": f, "diffraction": True,
                  "wavelength": LAMBDA_NM, "film": {"width": window, "height": window, "pixels": [96, 96]}}
        source = {"type": "point", "center": [0, 0, 1e7], "radius": 1.0, "luminance": 1e10}
        scene = {"render": {"integrator": "ptracer", "max_depth": 2}, "camera": camera, "objects": [source]}
        films, u, v, _ = render_batches(s, scene, 64, "ptracer", salt=400 + k)
        geometric = {**scene, "camera": {**camera, "diffraction": False}}
        geometric["camera"].pop("wavelength")
        flux_films, _, _, _ = render_batches(s, geometric, 16, "ptracer", salt=410 + k)
        pitch = abs(u[1] - u[0])
        uu, vv = np.meshgrid(u, v)
        radii, energies = [], []
        for film, ref in zip(films, flux_films):
            c = measure.centroid(film, u, v)
            radii.append(_ring_estimator(film, u, v, c, r1))
            inside = np.hypot(uu - c[0], vv - c[1]) <= r1
            energies.append(float(film[inside].sum() / ref.sum()))
        ring, energy = measure.combine_batches(radii), measure.combine_batches(energies)
        exact = _exact_film(u, v, n)
        exact_ring = _ring_estimator(exact, u, v, (0.0, 0.0), r1)
        exact_inside = float(exact[np.hypot(uu, vv) <= r1].sum() * pitch**2)
        # the 6 x 6 midpoint rule of the pixel averages: its change from 3 x 3 bounds its error
        coarse = _exact_film(u, v, n, sub=3)
        quadrature = abs(float(coarse[np.hypot(uu, vv) <= r1].sum() * pitch**2) - exact_inside)
        ring_quadrature = abs(_ring_estimator(coarse, u, v, (0.0, 0.0), r1) - exact_ring)
        table_omission = diffraction.fraunhofer_angle_quantiles()[1]     # power beyond the sampling table
        rows.append(claim(f"airy_ring_f{n:g}", f"first dark ring of a focused point at f/{n:g}: radius 1.22 lambda N_w",
                          measured=ring.value, stderr=ring.stderr, predicted=exact_ring, unit="mm",
                          model_error=ring_quadrature, printed_value=None,
                          as_printed="(the notes' ray optics: a point images to a point)",
                          evidence_note=f"minimum of the azimuthal profile of {len(films)} light-traced films "
                                        f"({pitch * 1e3:.3f} um pixels) against the same estimator on the "
                                        f"pixel-averaged Airy pattern; 1.22 lambda N_w = {r1 * 1e3:.4f} um at "
                                        f"{LAMBDA_NM:g} nm (the estimator on exact pixels: {exact_ring * 1e3:.4f} um; "
                                        f"{100 * (ring.value / r1 - 1):+.2f} % from 1.22 lambda N_w)"))
        rows.append(claim(f"airy_energy_f{n:g}", f"encircled energy inside the first dark ring at f/{n:g} (83.8 %)",
                          measured=energy.value, stderr=energy.stderr, predicted=exact_inside, unit="",
                          model_error=quadrature + table_omission,
                          as_printed="(the notes' ray optics: all the energy in the point image)",
                          evidence_note="film flux within r_1 of the centroid over the flux of the same scene "
                                        "without diffraction; predicted: the pixels within r_1 of the "
                                        f"pixel-averaged Airy pattern ({exact_inside:.4f}; the continuous disk holds "
                                        f"{float(diffraction.airy_encircled_energy(r1 * MM, LAMBDA_NM * 1e-9, n)):.4f}); "
                                        "model error: pixel quadrature and the power beyond the sampling table"))
        figures["airy"][f"f/{n:g}"] = {"radius_mm": [float(x) for x in np.linspace(0, 3 * r1, 60)],
                                       "ring_mm": ring.value, "r1_mm": r1}
    return Outcome(rows, figures)
