"""
``imageform validate``: run the experiments, write the report
=============================================================

Writes ``renders/validation/report.json`` (the contract's format),
``report.md`` (a table of id, claim, predicted, measured +- SE, status and
figure), ``report.html`` (the same as a page, :mod:`imageform.validate.page`),
``figure_data.json`` (the measured series) and the figures. A check's
figure is the one that shows it (:func:`draw_figures`).
"""

from __future__ import annotations

import time
from pathlib import Path

from .._atomic import write_text_atomic
from .._version import __version__
from ..figures import measured, raydiagrams
from ..figures.page import number_text
from ..figures.registry import ClaimReads
from ..jsonio import write_json_atomic
from .bounds import FAMILYWISE_RATE
from .experiments import run_all
from .page import write_validation_page

__all__ = ["validate", "write_report", "draw_figures", "markdown_table", "summary", "summary_text"]

def draw_figures(checks, figure_data, folder) -> dict[str, list[str]]:
    """Draw the report's figures into ``folder`` and link each check to the first figure that shows it.

    A figure shows the claims it reads and writes under itself (:mod:`imageform.figures.registry`); a check no
    drawn figure shows gets none. Returns figure name -> the ids of the claims it shows (drawn figures only).
    """
    reads = ClaimReads(checks)
    measured.draw_all(figure_data, folder, reads)
    raydiagrams.draw_all(folder, reads)
    first = {}
    for name, ids in reads.shown.items():
        for i in ids:
            first.setdefault(i, name)
    for c in checks:
        if c.id in first:
            c.figure = f"figures/{first[c.id]}.png"
    return dict(reads.shown)



def markdown_table(checks, figure_folder="figures") -> str:
    lines = ["| id | claim | predicted | printed | measured +- SE | unit | status | evidence | figure |",
             "|---|---|---|---|---|---|---|---|---|"]
    for c in checks:
        name = Path(c.figure).stem if c.figure else ""
        figure = f"[{name}]({figure_folder}/{name}.png)" if name else ""
        title = c.title.replace("|", chr(92) + "|")
        if c.status == "skipped":
            lines.append(f"| `{c.id}` | {title} | - | - | - | | **skipped**: {c.evidence_note} | | |")
            continue
        lines.append(f"| `{c.id}` | {title} | {number_text(c.predicted)} | {number_text(c.printed_value)} | "
                     f"{number_text(c.measured)} +- {number_text(c.stderr)} | {c.unit} | **{c.status}** | "
                     f"{c.evidence} | {figure} |")
    return "\n".join(lines)


def summary(checks) -> dict:
    """Counts of the report: claims, distinct measurements, statuses, errata by evidence."""
    statuses, errata = {}, {}
    judged = [c for c in checks if c.status != "skipped"]
    for c in checks:
        statuses[c.status] = statuses.get(c.status, 0) + 1
        if c.status == "erratum":
            errata[c.evidence] = errata.get(c.evidence, 0) + 1
    return {"claims": len(judged), "measurements": len({c.measurement for c in judged}), "statuses": statuses,
            "skipped": len(checks) - len(judged), "errata_by_evidence": errata,
            "k": judged[0].k if judged else None, "family_rate": FAMILYWISE_RATE}


def summary_text(counts: dict) -> str:
    statuses = ", ".join(f"{n} {s}" for s, n in sorted(counts["statuses"].items()) if s != "skipped")
    errata = ", ".join(f"{n} by {e}" for e, n in sorted(counts["errata_by_evidence"].items()))
    skipped = counts.get("skipped", 0)
    return (f"{counts['claims']} claims on {counts['measurements']} measurements: {statuses}"
            + (f" (errata: {errata})" if errata else "")
            + (f"; {skipped} experiments skipped (an optional dependency missing: see report.md)" if skipped else ""))


def write_report(checks, figure_data, seconds: float, folder, quick: bool) -> dict:
    folder = Path(folder)
    draw_figures(checks, figure_data, folder / "figures")
    counts = summary(checks)
    report = {"version": __version__, "seconds": round(seconds, 2), "quick": quick, "summary": counts,
              "checks": [c.to_json() for c in checks]}
    write_json_atomic(folder / "report.json", report)
    write_json_atomic(folder / "figure_data.json", figure_data)
    k = counts["k"] or float("nan")
    text = [f"# imageform validation report ({'quick' if quick else 'full'})", "",
            f"imageform {__version__}; {summary_text(counts)}; {seconds:.0f} s.", "",
            "Each claim renders a scene through a physical camera, measures the film, and compares the measurement "
            f"with imageform.optics. Bound = k SE + the stated model error, k = {k:.3f}: Student t for 16 "
            f"independent seeds and a family-wise false-failure rate of {FAMILYWISE_RATE:g} over all "
            f"{counts['claims']} claims (Šidák). Several claims can rest on one measurement. "
            "`erratum`: the model agrees and the printed form does not: `render` evidence measures the printed "
            "form's prediction of the same quantity, `derivation` where the printed form predicts nothing that "
            "can be rendered (see `docs/errata.md`); `approximation`: a stated approximation, its measured error "
            "is in report.json (`approximation_error`). `outside` evidence: an independent program (optiland) "
            "computed the measured value (the `lens_*` first-order and spot rows); the other `lens_*` rows check "
            "imageform's own real-lens models against renders. `skipped`: an experiment that could not run here "
            "(an optional outside reference missing; the row says which); it is never a pass.", "",
            markdown_table(checks, "figures"), ""]
    write_text_atomic(folder / "report.md", "\n".join(text))
    write_validation_page(report, folder)
    return report


def validate(quick: bool = True, folder="renders/validation", only=None, progress=print, seed=None) -> dict:
    """Run the validation experiments and write the report; returns the report dict."""
    start = time.perf_counter()
    checks, figure_data = run_all(quick=quick, only=only, progress=progress, seed=seed)
    seconds = time.perf_counter() - start
    return write_report(checks, figure_data, seconds, folder, quick)
