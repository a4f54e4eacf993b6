"""
Bounds of the validation: k from the t distribution, Šidák across checks, model errors
======================================================================================

Every check compares a measurement with a prediction using the bound
``k * SE + model_error``. ``SE`` comes from ``B`` independent batches (seeds),
so ``(measured - predicted) / SE`` of a correct model follows Student's t with
``B - 1`` degrees of freedom (model error aside). A report of ``m`` checks
should fail a correct model on a fresh set of seeds with probability at most
``alpha_family``; with independent checks this needs a per-check rate
``alpha = 1 - (1 - alpha_family)^(1/m)`` (Šidák), and
``k = t_{B-1}^{-1}(1 - alpha / 2)``.

References
----------
Z. Šidák, "Rectangular confidence regions for the means of multivariate normal
distributions", J. Am. Stat. Assoc. 62 (1967) 626-633.
"""

from __future__ import annotations

import math

__all__ = ["FAMILYWISE_RATE", "sidak_rate", "k_factor", "spot_sampling_error", "float32_film_error",
           "obliquity_centroid_error"]

FAMILYWISE_RATE = 0.01
"""Probability that a correct model fails at least one check of a whole run (fresh seeds)."""


def sidak_rate(family_rate: float, checks: int) -> float:
    """Per-check false-failure rate that gives ``family_rate`` over ``checks`` independent checks.

    >>> round(sidak_rate(0.01, 1), 12)
    0.01
    >>> round(sidak_rate(0.01, 100), 7)
    0.0001005
    """
    if not (isinstance(family_rate, (int, float)) and 0 < family_rate < 1):
        raise ValueError(f"family_rate = {family_rate!r} is out of range: must be in (0, 1)")
    if isinstance(checks, bool) or not isinstance(checks, int) or checks < 1:
        raise ValueError(f"checks = {checks!r} is out of range: must be an integer >= 1")
    return -math.expm1(math.log1p(-family_rate) / checks)


def k_factor(batches: int, checks: int = 1, family_rate: float = FAMILYWISE_RATE) -> float:
    """Multiple of the standard error for ``batches`` independent batches and ``checks`` checks.

    Parameters
    ----------
    batches : int
        Independent batches behind each standard error (>= 2); ``batches - 1`` degrees of freedom.
    checks : int
        Checks in the family judged together.
    family_rate : float
        Family-wise false-failure rate.

    >>> round(k_factor(16, 1, 0.05), 4)   # t_15 two-sided 95 %
    2.1314
    >>> round(k_factor(16, 100), 3)
    5.236
    """
    from scipy import stats

    if isinstance(batches, bool) or not isinstance(batches, int) or batches < 2:
        raise ValueError(f"batches = {batches!r} is out of range: must be an integer >= 2")
    alpha = sidak_rate(family_rate, checks)
    return float(stats.t.ppf(1 - alpha / 2, batches - 1))


# ------------------------------------------------------------------ model-error terms of the experiments
def obliquity_centroid_error(blur, field_angle, aperture, image_distance):
    """Bound on the centroid shift of a defocused off-axis spot: the film weight cos(th_x)cos(th_y)/r^2
    varies across the aperture by about 4 tan(phi) D / (2 S_I) (relative), a linear gradient g over the blur
    disk of radius C/2 moves its centroid by g C / 8."""
    gradient = 4 * math.tan(abs(field_angle)) * aperture / (2 * image_distance)
    return gradient * blur / 8


def float32_film_error(value, spp):
    """Systematic rounding of Mitsuba's float32 film sums: ``spp`` near-equal values per pixel can
    accumulate up to ``spp * 2^-24 / 2`` relative error in the same direction (stated model error)."""
    return abs(value) * spp * 2.0**-24 / 2


def spot_sampling_error(pitch, diameter=None):
    """Stated bound on a second-moment diameter from pixel sampling.

    After removing the box pixel's ``pitch^2/12`` the variance along each axis is still off by up to
    ``0.05 pitch^2``, depending on where a sharp-edged spot's rim falls within the pixels (synthetic
    box-filtered disks of 3.6-24 pixels at random sub-pixel positions: at most 0.040 pitch^2);
    ``D^2 = 8 (var_u + var_v)`` then moves by up to ``0.8 pitch^2``, i.e. ``D`` by ``0.4 pitch^2 / D``.
    Plus 5 % of a pixel for the centring of the window.
    """
    bound = 0.05 * pitch
    if diameter:
        bound += 0.4 * pitch**2 / diameter
    return bound
