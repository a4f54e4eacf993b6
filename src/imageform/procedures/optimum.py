"""
Is a reported optimum one? The verification, and the cost of a search, checked in one place
============================================================================================

Every search of :mod:`imageform.procedures` (autofocus, the inverse fit) reports ``converged = True`` only when
:func:`verify_optimum` verified the point it reports: the objective there is better than at the point moved by
the verification step ``h``, on each side (each key, both ways), by more than ``k`` standard errors,

    d_b = f_b(x) - f_b(x +- h)   (maximum; the other sign for a minimum),   mean(d) > k SE(d),

``f_b`` the objective of batch ``b`` (independent seeds, each batch's seed the same at ``x`` and at ``x +- h``:
common random numbers, so the differences are paired), ``SE = sd(d) / sqrt(B)`` and ``k`` the one-sided
Student t quantile with ``B - 1`` degrees of freedom at the family-wise rate :data:`FAMILY_WISE_RATE` shared by
the ``m`` sides (Bonferroni: ``k = t_{1 - rate / m, B - 1}``). A point that fails is reported with
``converged = False`` and the reason, naming the side.

:func:`evaluation_seconds` estimates the seconds of one evaluation at ``spp`` samples per pixel from tiny ones
(a warm-up that compiles the kernels, then 1 spp and more samples until they show in the time): the fixed cost
(scene load, set-up) and the cost per sample, measured here and now, so that a search is refused before work when its
estimate exceeds the time allowed (:func:`check_time`).

References
----------
Student, "The probable error of a mean", Biometrika 6 (1908) 1-25 (the t distribution of a mean over its SE).
O. J. Dunn, "Multiple comparisons among means", J. Am. Stat. Assoc. 56 (1961) 52-64 (the Bonferroni bound).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["FAMILY_WISE_RATE", "VERIFY_BATCHES", "PRIMAL_SHARE", "CALIBRATION_SAMPLES", "DEFAULT_MAX_TIME",
           "Verification", "verify_optimum", "evaluation_seconds", "check_time", "duration_text"]

FAMILY_WISE_RATE = 0.01
"""The probability, under the null hypothesis that the point is no better than its neighbours, that
:func:`verify_optimum` still calls it an optimum (shared by all its sides)."""

VERIFY_BATCHES = 8
"""Independent batches the verification estimates the objective's standard error from (7 degrees of freedom:
``k = 3.50`` for two sides at 1 %), each of the search's own samples per pixel (a batch of fewer samples has
a sharpness dominated by its Monte Carlo noise: on ``focus_thin_lens.toml`` at 16 spp, batches of 2 spp gave
differences of 0.09 and 0.16 against standard errors of 0.06 and 0.08 at one depth of focus from the focus)."""

PRIMAL_SHARE = 0.5
"""A plain render's cost in gradient evaluations, at most: a reverse-mode evaluation renders the film and then at
least as much again for the derivative (:func:`imageform.scene.gradient.reverse`). The cost estimates count the
verification's renders at this share of the measured evaluation."""

CALIBRATION_SAMPLES = 1 << 14
"""Samples of the second tiny evaluation that :func:`evaluation_seconds` times (the first is at 1 spp)."""

DEFAULT_MAX_TIME = 3600.0
"""Seconds a search may be estimated to take before it is refused (``--max-time``, ``max_time``)."""


@dataclass(frozen=True)
class Verification:
    """What :func:`verify_optimum` found: ``converged`` and its ``reason`` ("" when converged), the step ``h``,
    ``k``, and per side the mean difference and its standard error."""

    converged: bool
    reason: str
    step: float
    k: float
    differences: dict = field(default_factory=dict)
    standard_errors: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        return {"step": self.step, "k": self.k, "rate": FAMILY_WISE_RATE,
                "differences": dict(self.differences), "standard_errors": dict(self.standard_errors)}


def verify_optimum(centre, sides: dict, *, step: float, maximum: bool = True, rate: float = FAMILY_WISE_RATE,
                   what: str = "the objective") -> Verification:
    """Verify that the point whose batch values are ``centre`` (B,) is an optimum against ``sides``
    ({label: (B,) batch values at the point moved by ``step``}, the same batches' seeds).

    >>> v = verify_optimum([1.0, 1.1, 0.9], {"x-h": [0.5, 0.6, 0.4], "x+h": [0.6, 0.6, 0.5]}, step=0.1)
    >>> v.converged, round(v.k, 3)
    (True, 9.925)
    """
    centre = np.asarray(centre, float)
    batches = len(centre)
    sense = "maximum" if maximum else "minimum"
    if batches < 2 or not sides:
        return Verification(False, f"not a verified {sense}: {batches} batch(es) give no standard error", step,
                            math.nan)
    from scipy import special  # lazy: scipy.special costs 0.4 s; only a finished search needs it

    k = float(special.stdtrit(batches - 1, 1.0 - rate / len(sides)))
    means, errors, failed = {}, {}, []
    for label, values in sides.items():
        values = np.asarray(values, float)
        if values.shape != centre.shape:
            raise ValueError(f"side {label!r} has {values.shape} batch values: must be {centre.shape} as the centre")
        d = centre - values if maximum else values - centre
        means[label] = float(np.mean(d))
        errors[label] = float(np.std(d, ddof=1) / math.sqrt(batches))
        if not means[label] > k * errors[label]:
            failed.append(label)
    if not failed:
        return Verification(True, "", step, k, means, errors)
    label = failed[0]
    reason = (f"not a verified {sense}: {what} at {label} is {'lower' if maximum else 'higher'} than at the value "
              f"by {means[label]:.3g}, not by more than k SE = {k:.3g} x {errors[label]:.3g} ({batches} batches, "
              f"family-wise rate {rate:g})")
    return Verification(False, reason, step, k, means, errors)


def evaluation_seconds(timed, spp: int, pixels: int) -> float:
    """Estimated seconds of one evaluation at ``spp`` samples per pixel on a film of ``pixels`` pixels, from
    ``timed(n)`` (the seconds of one evaluation at ``n`` spp): a warm-up at 1 spp (it compiles the kernels;
    its time is not used), then ``t1`` at 1 spp and ``t(n)`` at ``n`` spp from about :data:`CALIBRATION_SAMPLES`
    samples up, four times more each time, until the samples at least double the time of 1 spp (then the cost
    per sample stands out of the fixed cost and the timer's noise) or ``n`` reaches ``spp`` (then that is the
    evaluation, timed). The estimate is the line ``a + b spp`` through ``(1, t1)`` and ``(n, t(n))``: ``a`` the
    fixed cost of an evaluation (scene load, set-up), ``b`` the cost per spp."""
    timed(1)
    t1 = timed(1)
    if spp <= 1:
        return t1
    n = max(2, math.ceil(CALIBRATION_SAMPLES / max(1, pixels)))
    while n < spp:
        t = timed(n)
        if t >= 2 * t1:
            per_spp = (t - t1) / (n - 1)
            return max(t1 - per_spp, 0.0) + per_spp * spp
        n *= 4
    return timed(spp)


def duration_text(seconds: float) -> str:
    """``seconds`` for a message: seconds, minutes, hours, days or years (3 significant figures).

    >>> duration_text(42.0), duration_text(5400), duration_text(3.2e9)
    ('42 s', '1.5 h', '101 years')
    """
    for unit, size in (("years", 365.25 * 86400), ("days", 86400), ("h", 3600), ("min", 60)):
        if seconds >= 2 * size if unit in ("years", "days") else seconds >= size:
            return f"{seconds / size:.3g} {unit}"
    return f"{seconds:.3g} s"


def check_time(max_time) -> float:
    """``max_time`` (seconds) as a float; a one-line ``ValueError`` unless finite and > 0."""
    if isinstance(max_time, bool) or not isinstance(max_time, (int, float)) or not math.isfinite(max_time) \
            or not max_time > 0:
        raise ValueError(f"max_time = {max_time!r} is out of range: must be a number of seconds > 0 (--max-time)")
    return float(max_time)
