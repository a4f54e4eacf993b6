"""
Inverse rendering: a chart photo's image distance, f-number and chart distance recovered
========================================================================================

A "photo" (``scenes/focus_chart.toml``: a checkerboard chart of 1 mm squares 500 mm in front
of a 50 mm thin lens at f/4, the film at 55.8 mm, 0.24 mm behind the chart's image) is rendered with
one seed; :func:`imageform.procedures.inverse.fit` starts 2 % long in image distance, 5 % slow in
f-number and 3 % short in chart distance and descends on the image difference with
reverse-mode gradients (other seeds). The recovered values are compared with the truth;
their standard error is the spread over runs (fresh photo and fit seeds each), scaled for
few runs as in :mod:`.autofocus`.

What separates the three (:mod:`imageform.procedures.inverse`): every edge's position fixes the
magnification ``S_I / S_O``, the known luminance the brightness ``~ (f / (N S_I))^2``, the
5-pixel blur disk on 11-pixel squares the defocus. The magnification has a row of its own.

Model error: the descent's convergence step (:data:`~imageform.procedures.inverse.RELATIVE_TOLERANCE`
of each value) - the rest of the error is the spread.

References
----------
:cite:`Notes` Optics notes, eqs. (4), (13), (17).
"""

from __future__ import annotations

import numpy as np

from ... import resources
from ...optics import thin_lens
from ...procedures.inverse import RELATIVE_TOLERANCE, fit
from ...scene.render import render
from ...scene.schema import load_scene
from ..claims import Outcome, claim
from ..harness import Settings
from ..registry import experiment
from .autofocus import scaled_stderr
from .common import MM

__all__ = ["inverse_chart", "KEYS", "START_FACTORS"]

KEYS = ("camera.image_distance", "camera.f_number", "objects.0.center.2")
START_FACTORS = (1.02, 1.05, 0.97)
"""Where the fit starts: the truth times these (2 % long, 5 % slow, 3 % short). (With the chart 3 % far instead,
every run stalled in the valley along which image and chart distance trade magnification: 57.17 mm, f/3.87,
518 mm.)"""

QUICK_RUNS = 5
"""Fits of the quick tier: a run that ends on the mirror side is left out, and at least four should remain for a
bound that t's quantile does not dominate (see :mod:`.autofocus`)."""

_NAMES = {"camera.image_distance": ("image_distance", "mm"), "camera.f_number": ("f_number", ""),
          "objects.0.center.2": ("chart_distance", "mm")}


# the full run only: the fits take 270-440 s in quick settings (every evaluation builds a camera whose kernels
# Dr.Jit compiles anew), beyond the quick tier's few minutes; --only runs them in quick settings too
@experiment(claims=("inverse_chart_image_distance", "inverse_chart_f_number", "inverse_chart_chart_distance",
                    "inverse_chart_magnification"),
            tier="full")
def inverse_chart(s: Settings):
    """Inverse rendering: image distance, f-number and chart distance of a chart photo recovered by gradients."""
    scene = load_scene(resources.scenes_folder() / "focus_chart.toml")
    truth = {"camera.image_distance": float(scene.camera.table["image_distance"]),
             "camera.f_number": float(scene.camera.table["f_number"]),
             "objects.0.center.2": float(scene.raw["objects"][0]["center"][2])}
    spp, fit_spp = 16 * s.spp_scale, 32 * s.spp_scale       # the photo's; the fit's (its gradients steer BFGS)
    runs, evaluations = [], []
    for b in range(QUICK_RUNS if s.quick else s.batches):
        photo = render(scene, spp=spp, seed=s.seed + 13 * b, progress=False).channel("Y")
        start = {k: truth[k] * f for k, f in zip(KEYS, START_FACTORS, strict=True)}
        result = fit(photo, scene, list(KEYS), start=start, spp=fit_spp, seed=s.seed + 13 * b + 1)
        runs.append([result.values[k] for k in KEYS])
        evaluations.append(result.evaluations)
    runs = np.asarray(runs)
    # the photo's film lies behind the chart's sharp image; a fit in front of it found the mirror solution
    focal_length = scene.camera.model.focal_length / MM
    side = np.sign(runs[:, 0] - np.asarray(thin_lens.image_distance(focal_length, runs[:, 2]), float))
    mirrors = int(np.sum(side < 0))
    if len(runs) - mirrors >= 2:
        runs = runs[side > 0]
    mirror_note = (f"; {mirrors} run(s) found the mirror solution (the film as far in front of the chart's image) "
                   "and are left out: the photo cannot tell the sides apart" if mirrors else
                   "; no run found the mirror solution (the film in front of the chart's image)")
    rows = []
    for i, key in enumerate(KEYS):
        name, unit = _NAMES[key]
        mean, se = scaled_stderr(runs[:, i], s)
        spread = float(runs[:, i].std(ddof=1) / truth[key])
        rows.append(claim(f"inverse_chart_{name}", f"inverse rendering of a chart photo: {key} recovered from "
                          f"{(START_FACTORS[i] - 1) * 100:+.0f} % off (truth {truth[key]:g} {unit})".rstrip(),
                          measured=mean, stderr=se, predicted=truth[key], unit=unit or "1",
                          model_error=RELATIVE_TOLERANCE * truth[key],
                          evidence_note=f"{len(runs)} runs (photo and fit seeds), photo {spp} spp, fit {fit_spp} "
                                        f"spp, 96 x 96 px; {min(evaluations)}-{max(evaluations)} gradient evaluations "
                                        f"each; spread (SD) {spread * 100:.3f} % of the truth; model error: the "
                                        "descent's convergence step" + mirror_note, runs=runs[:, i].tolist()))
    m_truth = truth[KEYS[0]] / truth[KEYS[2]]
    m_runs = runs[:, 0] / runs[:, 2]
    mean, se = scaled_stderr(m_runs, s)
    rows.append(claim("inverse_chart_magnification", "inverse rendering: the recovered image over chart distance is "
                      f"the photo's magnification {m_truth:.6f}", measured=mean, stderr=se, predicted=m_truth,
                      unit="1", model_error=2 * RELATIVE_TOLERANCE * m_truth,
                      evidence_note=f"the combination every edge of the chart fixes: spread (SD) "
                                    f"{float(m_runs.std(ddof=1) / m_truth) * 100:.4f} %, against "
                                    f"{float(runs[:, 2].std(ddof=1) / truth[KEYS[2]]) * 100:.3f} % for the chart "
                                    "distance alone"))
    return Outcome(rows, {"inverse_chart": {"keys": list(KEYS), "truth": [truth[k] for k in KEYS],
                                            "runs": runs.tolist()}})
