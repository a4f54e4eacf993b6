"""
Autofocus by gradient: the thin-lens image and a real lens's through-focus optimum
==================================================================================

:func:`imageform.focus` moves ``camera.image_distance`` to the maximum of the film's
sharpness (the mean squared image gradient), by reverse-mode derivatives of the
render (:func:`imageform.gradient`). The chart is a Siemens star picture looked up
with ``filter = "bilinear"`` (continuous, so the derivative is exact), 500 mm or 2 m
in front of the camera; the film starts a few depths of focus away.

- **thin lens** (50 mm f/2.8, star at 500 mm): the sharpest film is the image the
  thin-lens equation gives (notes eq. 13): every point of the chart plane focuses
  there, and the blur disk grows alike on both sides. The claim is the notes'
  tolerance in the issue's words: within a tenth of the depth of focus for a circle of
  one pixel, ``2 S_I p / D`` (:func:`imageform.optics.depth_of_field.depth_of_focus`), each run
  and on average.
- **double Gauss** (Kolb 50 mm at f/4, star at 2 m): the optimum of the same metric
  found by a scan of plain renders (the same seed, a parabola through five films
  within 0.3 depths of focus of the optimum) against the gradient's. Spherical
  aberration makes the focus curve asymmetric, so the sharpest film is not the
  paraxial image: the difference is stated (``extra``).

Few seeds in quick mode: the standard error from ``n`` runs is scaled by
``k(n) / k(batches)`` (the t quantiles at the per-check rate of a 200-check report,
more checks than the report has: conservative), so that the harness's ``k`` for
``batches`` batches gives the bound ``n`` runs need.

References
----------
:cite:`Notes` Optics notes, eq. (13) (thin-lens equation), eq. (17) (blur circle).
:mod:`imageform.procedures.focus` (the metric and the search).
"""

from __future__ import annotations

import math

import numpy as np

from ... import resources
from ...optics import lens as real_lens
from ...optics import thin_lens
from ...optics.depth_of_field import depth_of_focus
from ...procedures.focus import DEFAULT_KEY, focus, parabola_vertex, scene_with, through_focus
from ...scene.schema import load_scene
from ..bounds import k_factor
from ..claims import Outcome, claim
from ..harness import Settings
from ..registry import experiment
from .common import MM

__all__ = ["autofocus", "autofocus_lens", "scaled_stderr", "NOMINAL_CHECKS"]

NOMINAL_CHECKS = 200
"""Checks assumed in the family when scaling a standard error from few runs (more than a report holds)."""

QUICK_RUNS = 4
"""Runs (seeds) of the quick tier: with fewer, t's quantile for n - 1 degrees of freedom explodes (t_1, t_2: 25x and
more the bound of 16 batches); four cost a factor of about 4."""

SCAN_OFFSETS = (-0.3, -0.15, 0.0, 0.15, 0.3)
"""Film offsets of the through-focus scan about the gradient's optimum, in depths of focus."""


def scaled_stderr(values, settings: Settings) -> tuple[float, float]:
    """``(mean, SE)`` of ``n`` runs, the SE scaled by ``k(n) / k(settings.batches)`` (see the module docstring).

    >>> s = Settings(batches=16)
    >>> mean, se = scaled_stderr([1.0, 2.0, 3.0, 4.0] * 4, s)      # 16 runs: no scaling
    >>> round(se, 12) == round(float(np.std([1.0, 2.0, 3.0, 4.0] * 4, ddof=1) / 4), 12)
    True
    """
    values = np.asarray(values, float)
    n = values.size
    if n < 2:
        raise ValueError(f"values has {n} runs: at least 2 are needed for a standard error")
    se = float(values.std(ddof=1) / math.sqrt(n))
    if n != settings.batches:
        se *= k_factor(n, NOMINAL_CHECKS) / k_factor(settings.batches, NOMINAL_CHECKS)
    return float(values.mean()), se


def _runs(s: Settings, quick: int) -> int:
    return quick if s.quick else s.batches


def _pitch(scene) -> float:
    film = scene.camera.model.film
    return film.width / film.pixels[0]


@experiment(claims=("autofocus_thin_lens", "autofocus_thin_lens_each"))
def autofocus(s: Settings):
    """Thin lens: the gradient autofocus finds the thin-lens image within a tenth of the depth of focus."""
    scene = load_scene(resources.scenes_folder() / "focus_thin_lens.toml")
    model = scene.camera.model
    f, z = model.focal_length, scene.objects[0].center[2]
    s_i = float(thin_lens.image_distance(f, z)) / MM
    band = depth_of_focus(s_i * MM, model.aperture_diameter, _pitch(scene)) / MM
    start = s_i + 3.0 * band                                 # three depths of focus behind the image
    found, evaluations, tolerance = [], [], None
    for b in range(_runs(s, QUICK_RUNS)):
        result = focus(scene, start=start, seed=s.seed + 7 * b, spp=16 * s.spp_scale)
        found.append(result.value)
        evaluations.append(result.evaluations)
    tolerance = 0.02 * band                                  # the search's convergence step (DEFAULT_TOLERANCE_DOF)
    mean, se = scaled_stderr(found, s)
    worst = float(np.max(np.abs(np.asarray(found) - s_i)))
    note = (f"{len(found)} runs (seeds), each from {start:.4f} mm (3 depths of focus behind the image), 96 x 96 px "
            f"of 10 um, {16 * s.spp_scale} spp, {min(evaluations)}-{max(evaluations)} gradient evaluations; depth "
            f"of focus 2 S_I p / D = {band * 1e3:.2f} um")
    rows = [
        claim("autofocus_thin_lens", "thin lens 50 mm f/2.8, star at 500 mm: the gradient autofocus finds the "
              f"thin-lens image distance {s_i:.4f} mm (within a tenth of the depth of focus, {band * 100:.2f} um)",
              measured=mean, stderr=se, predicted=s_i, unit="mm", model_error=tolerance,
              evidence_note=note + "; model error: the search's convergence step (0.02 depths of focus)",
              depth_of_focus_mm=band, runs=found),
        claim("autofocus_thin_lens_each", "thin lens: every autofocus run lands within a tenth of the depth of "
              "focus of the thin-lens image", measured=worst, stderr=0.0, predicted=0.0, unit="mm",
              model_error=0.1 * band, measurement="autofocus_thin_lens_worst",
              evidence_note="largest |found - S_I| over the runs against the tenth of the depth of focus (the "
                            "issue's tolerance, no standard error: every run must meet it)"),
    ]
    return Outcome(rows, {"autofocus": {"thin_lens_found_mm": found, "thin_lens_image_mm": s_i,
                                        "thin_lens_depth_of_focus_mm": band}})


@experiment(claims=("autofocus_dgauss50",))
def autofocus_lens(s: Settings):
    """Double Gauss f/4: the gradient autofocus against the through-focus optimum of the same metric."""
    scene = load_scene(resources.scenes_folder() / "focus_dgauss.toml")
    model = scene.camera.model
    z = scene.objects[0].center[2]
    paraxial = real_lens.image_distance(model.prescription, z) / MM
    # depth of focus 2 N p: the image-side cone of a lens focused at infinity, f / D_EP (2 m away the working
    # f-number is 2.6 % larger: a scale for the scan, not a claim)
    band = depth_of_focus(model.focal_length, model.aperture_diameter, _pitch(scene)) / MM
    offsets = np.asarray(SCAN_OFFSETS) * band
    found, vertex, fit_error = [], [], []
    spp = 16 * s.spp_scale
    for b in range(_runs(s, QUICK_RUNS)):
        seed = s.seed + 11 * b
        result = focus(scene, start=paraxial + 1.5 * band, seed=seed, spp=spp)
        found.append(result.value)
        centre = result.value
        xs = centre + offsets
        sharp = through_focus(scene_with(scene, DEFAULT_KEY, centre), DEFAULT_KEY, xs, spp=spp, seed=seed)
        five = parabola_vertex(xs, sharp)
        three = parabola_vertex(xs[1:4], sharp[1:4])
        vertex.append(five)
        fit_error.append(abs(five - three))          # the parabola's truncation: two windows
    diffs = np.asarray(found) - np.asarray(vertex)
    mean, se = scaled_stderr(diffs, s)
    shift = float(np.mean(found)) - paraxial
    tolerance = 0.02 * band
    rows = [claim("autofocus_dgauss50", "double Gauss f/4, star at 2 m: the gradient autofocus finds the optimum "
                  "of the through-focus scan of the same sharpness", measured=mean, stderr=se, predicted=0.0,
                  unit="mm", model_error=float(max(fit_error)) + tolerance,
                  evidence_note=f"{len(found)} runs; found minus the vertex of a parabola through 5 plain renders "
                                f"(same seed, +-0.3 depths of focus = +-{0.3 * band * 1e3:.1f} um); model error: the "
                                "vertex's change from 5 to the central 3 films, plus the search's step. The "
                                f"sharpest film lies {shift * 1e3:+.1f} um from the paraxial image {paraxial:.4f} mm "
                                f"({shift / band:+.2f} depths of focus): the lens's residual aberrations",
                  paraxial_mm=paraxial, found_mm=found, scan_vertex_mm=vertex, shift_from_paraxial_mm=shift)]
    return Outcome(rows, {"autofocus": {"dgauss_found_mm": found, "dgauss_scan_vertex_mm": vertex,
                                        "dgauss_paraxial_mm": paraxial}})
