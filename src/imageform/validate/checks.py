"""
Validation checks: one claim, its prediction, its measurement, a verdict
========================================================================

A :class:`Check` compares a measured value (with its Monte Carlo standard
error ``stderr``, from independent seeds) with a prediction of
:mod:`imageform.optics`, using the bound ``tolerance = k * stderr +
model_error``, where ``model_error`` is stated by the experiment (pixel size,
source size, finite aperture, ...).

Status (contract):

- ``confirmed``: the printed claim agrees with the measurement within the bound;
- ``erratum``: the printed claim disagrees beyond the bound *and* the corrected
  derivation agrees (both the render and the derivation contradict the print);
- ``approximation``: the printed formula is a stated approximation; the
  measurement agrees with the exact model and shows the size of the
  approximation's error (``approximation_error``, relative);
- ``failed``: the measurement disagrees with the model imageform implements.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

__all__ = ["Check", "K", "judge"]

K = 4.0
"""Multiple of the standard error in every bound (two-sided normal p = 6e-5)."""


@dataclass
class Check:
    id: str
    title: str
    status: str
    predicted: float
    measured: float
    unit: str
    tolerance: float
    stderr: float
    as_printed: str = ""
    correct: str = ""
    evidence: str = ""
    printed_value: float | None = None
    approximation_error: float | None = None
    model_error: float = 0.0
    figure: str = ""
    extra: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        out = asdict(self)
        for key, value in list(out.items()):
            if isinstance(value, float) and not math.isfinite(value):
                out[key] = None if math.isnan(value) else ("inf" if value > 0 else "-inf")
        return out


def judge(id, title, *, measured, stderr, predicted, unit, model_error=0.0, printed_value=None,
          as_printed="", correct="", evidence="", approximation=False, printed_rounding=0.0, k=K,
          **extra) -> Check:
    """Build a :class:`Check` and decide its status.

    Parameters
    ----------
    measured, stderr : float
        The measurement and its standard error.
    predicted : float
        What imageform's (corrected or exact) model predicts.
    printed_value : float, optional
        What the notes' printed formula predicts, when it differs from ``predicted``
        (an erratum candidate or a stated approximation). None: the printed claim
        *is* ``predicted``.
    approximation : bool
        The printed formula is a stated approximation (eqs. 7, 18, 27, ...).
    printed_rounding : float
        Half a unit in the last digit the notes print (worked examples): the
        printed value agrees when within the bound plus this.
    """
    tolerance = k * stderr + model_error
    agrees_model = abs(measured - predicted) <= tolerance
    approximation_error = None
    if printed_value is None:
        status = "confirmed" if agrees_model else "failed"
    else:
        agrees_printed = printed_value is not None and math.isfinite(printed_value) and \
            abs(measured - printed_value) <= tolerance + printed_rounding
        if not agrees_model:
            status = "failed"
        elif approximation:
            status = "approximation" if not agrees_printed else "confirmed"
        else:
            status = "confirmed" if agrees_printed else "erratum"
        if approximation and measured:
            approximation_error = (printed_value - measured) / measured
    return Check(id=id, title=title, status=status, predicted=float(predicted), measured=float(measured), unit=unit,
                 tolerance=float(tolerance), stderr=float(stderr), as_printed=as_printed, correct=correct,
                 evidence=evidence, printed_value=None if printed_value is None else float(printed_value),
                 approximation_error=approximation_error, model_error=float(model_error), extra=extra)
