"""
Validation claims: data, judged by one loop
===========================================

An experiment renders, measures and returns :class:`Claim` rows: what was
measured (value, standard error from independent batches, unit, the name of
the measurement), what imageform's model predicts, what the notes' printed
formula predicts for **the same quantity** (``printed_value``), the stated
model error, and the kind of evidence. It decides nothing. :func:`judge_all`
turns every claim into a :class:`Check` with the bound
``tolerance = k * stderr + model_error``, with ``k`` from
:func:`~imageform.validate.bounds.k_factor` (Student t for the batches, Šidák
across all the claims of the run), in one loop.

Status (contract):

- ``confirmed``: the printed claim (``printed_value``, or the model where the
  notes print the very formula the model implements) agrees with the
  measurement within the bound;
- ``erratum``: the model agrees and the printed form does not. With
  ``evidence = "render"`` the printed form's finite ``printed_value`` disagrees
  beyond the bound; with ``evidence = "derivation"`` the printed form predicts
  nothing that can be rendered (a negative distance, a division by zero) and
  ``evidence_note`` says why: the render then confirms only the corrected form;
- ``approximation``: the printed formula is a stated approximation; the model
  agrees, the printed value is off by ``approximation_error`` (relative);
- ``failed``: the measurement disagrees with the model imageform implements;
- ``skipped``: the experiment could not run here, because an optional outside reference
  (:data:`OPTIONAL_MODULES`: optiland, OpenCV, prysm, the ``test`` extra) is not installed; the reason is in
  ``evidence_note``. A skipped row is never a pass: the summary counts it apart, and it takes no part in ``k``.

A claim whose printed form disagrees but which carries no finite
``printed_value`` and no derivation is refused (``ValueError``): a missing
number is no evidence.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

from .bounds import FAMILYWISE_RATE, k_factor

__all__ = ["Claim", "Check", "Outcome", "Skip", "claim", "judge", "judge_all", "skipped_check", "missing_optional",
           "EVIDENCE", "STATUSES", "OPTIONAL_MODULES"]

EVIDENCE = ("render", "derivation", "outside")
"""``outside``: an independent program (optiland) computed the "measured" value; no render is involved."""

STATUSES = ("confirmed", "erratum", "approximation", "failed", "skipped")
"""Every status a report row can have (the contract's list)."""

OPTIONAL_MODULES = {"optiland": "optiland", "cv2": "opencv-python-headless", "prysm": "prysm"}
"""Modules of the ``test`` extra that experiments use as outside references (module name: package to install).
An experiment that needs one that is missing is reported as ``skipped``; any other missing module is an error."""


@dataclass(frozen=True)
class Claim:
    """One claim of the notes with its measurement and predictions (nothing judged)."""

    id: str
    title: str
    measured: float
    stderr: float
    predicted: float
    unit: str
    model_error: float = 0.0
    printed_value: float | None = None
    approximation: bool = False
    printed_rounding: float = 0.0
    evidence: str = "render"
    evidence_note: str = ""
    as_printed: str = ""
    correct: str = ""
    measurement: str = ""
    extra: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.evidence not in EVIDENCE:
            raise ValueError(f"claim {self.id}: evidence = {self.evidence!r} is invalid: must be one of {EVIDENCE}")
        for name in ("measured", "stderr", "predicted", "model_error"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value)):
                raise ValueError(f"claim {self.id}: {name} = {value!r} is invalid: must be a finite number")
        if self.stderr < 0 or self.model_error < 0:
            raise ValueError(f"claim {self.id}: stderr and model_error must be >= 0")
        if self.printed_value is not None and not math.isfinite(self.printed_value):
            raise ValueError(f"claim {self.id}: printed_value = {self.printed_value!r} is invalid: a printed form "
                             "that predicts nothing finite is evidence = 'derivation' with printed_value = None")
        if self.evidence == "derivation" and not (self.correct and self.evidence_note):
            raise ValueError(f"claim {self.id}: a derivation needs `correct` and an `evidence_note` saying why the "
                             "printed form predicts nothing that can be rendered")


@dataclass
class Check:
    """A judged claim: the contract's report row."""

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
    printed_value: float | None = None
    evidence: str = "render"
    evidence_note: str = ""
    approximation_error: float | None = None
    model_error: float = 0.0
    k: float = 0.0
    measurement: str = ""
    figure: str = ""
    extra: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        out = asdict(self)
        for key, value in list(out.items()):
            if isinstance(value, float) and not math.isfinite(value):
                out[key] = None if math.isnan(value) else ("inf" if value > 0 else "-inf")
        return out


@dataclass
class Outcome:
    """What an experiment returns: its claims and the measured series for its figures."""

    claims: list
    figures: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Skip:
    """An experiment that could not run here: its name and why (an optional dependency missing)."""

    id: str
    title: str
    reason: str


def missing_optional(error: BaseException) -> str | None:
    """The skip reason for ``error`` if it is a missing optional module (:data:`OPTIONAL_MODULES`), else None.

    Examples
    --------
    >>> missing_optional(ModuleNotFoundError("No module named 'cv2'", name="cv2"))
    "needs OpenCV's module cv2 (pip install opencv-python-headless, or imageform's test extra: pip install \
'imageform[test]')"
    >>> missing_optional(ModuleNotFoundError("No module named 'numpy'", name="numpy")) is None
    True
    """
    if not isinstance(error, ModuleNotFoundError) or not error.name:
        return None
    top = error.name.split(".")[0]
    if top not in OPTIONAL_MODULES:
        return None
    package = OPTIONAL_MODULES[top]
    what = "OpenCV's module cv2" if top == "cv2" else top
    return f"needs {what} (pip install {package}, or imageform's test extra: pip install 'imageform[test]')"


def skipped_check(skip: Skip) -> Check:
    """The report row of an experiment that could not run: status ``skipped``, no numbers, the reason in
    ``evidence_note``."""
    nan = float("nan")
    return Check(id=skip.id, title=skip.title, status="skipped", predicted=nan, measured=nan, unit="",
                 tolerance=nan, stderr=nan, evidence="outside", evidence_note=skip.reason,
                 measurement="")


def claim(id, title, *, measured, stderr, predicted, unit, **fields) -> Claim:
    """Build a :class:`Claim`: keyword fields as in the class; any other keyword goes into ``extra``."""
    known = set(Claim.__dataclass_fields__)
    extra = dict(fields.pop("extra", {})) | {k: fields.pop(k) for k in list(fields) if k not in known}
    return Claim(id=id, title=title, measured=float(measured), stderr=float(stderr), predicted=float(predicted),
                 unit=unit, extra=extra, **fields)


def judge(c: Claim, k: float) -> Check:
    """The verdict on one claim at ``k`` standard errors (see the module docstring)."""
    tolerance = k * c.stderr + c.model_error
    agrees_model = abs(c.measured - c.predicted) <= tolerance
    approximation_error = None
    if c.printed_value is None:
        if not agrees_model:
            status = "failed"
        elif c.evidence == "derivation":
            status = "erratum"
        elif c.correct:
            raise ValueError(f"claim {c.id}: a corrected form without a printed_value or a derivation: "
                             "a missing number is no evidence")
        else:
            status = "confirmed"
    else:
        agrees_printed = abs(c.measured - c.printed_value) <= tolerance + c.printed_rounding
        if not agrees_model:
            status = "failed"
        elif c.approximation:
            status = "confirmed" if agrees_printed else "approximation"
        else:
            status = "confirmed" if agrees_printed else "erratum"
        if c.approximation and c.measured:
            approximation_error = (c.printed_value - c.measured) / c.measured
    return Check(id=c.id, title=c.title, status=status, predicted=c.predicted, measured=c.measured, unit=c.unit,
                 tolerance=float(tolerance), stderr=c.stderr, as_printed=c.as_printed, correct=c.correct,
                 printed_value=c.printed_value, evidence=c.evidence, evidence_note=c.evidence_note,
                 approximation_error=approximation_error, model_error=c.model_error, k=float(k),
                 measurement=c.measurement, extra=dict(c.extra))


def measurement_names(claims) -> list[str]:
    """The measurement behind each claim: its ``measurement`` name, else the ``(value, SE, unit)`` it shares
    with other claims (claims of one render and one estimator carry bit-identical numbers)."""
    names, seen = [], {}
    for c in claims:
        if c.measurement:
            names.append(c.measurement)
            continue
        key = (c.measured, c.stderr, c.unit)
        names.append(seen.setdefault(key, c.id))
    return names


def judge_all(claims, batches: int, family_rate: float = FAMILYWISE_RATE, skipped=()) -> list[Check]:
    """Judge every claim of a run: ``k`` for ``batches`` and all the claims together (one loop).

    ``skipped``: :class:`Skip` rows of experiments that could not run; they follow the judged rows as
    ``skipped`` checks and do not count in the family of ``k``.
    """
    claims = list(claims)
    k = k_factor(batches, max(1, len(claims)), family_rate)
    checks = []
    for c, name in zip(claims, measurement_names(claims), strict=True):
        check = judge(c, k)
        check.measurement = name
        checks.append(check)
    return checks + [skipped_check(s) for s in skipped]
