"""
The validation report as a page: ``report.html``
================================================

:func:`validation_page` turns a report (``report.json``'s dict) into the :class:`~imageform.figures.page.Page`
that ``imageform validate`` writes beside ``report.md`` (:func:`write_validation_page`): the summary; the claims
table, sortable by every column and filtered by status and evidence, each claim with its predicted, printed and
measured +- SE values and its figure inline (the figure that shows it, :mod:`imageform.figures.registry`); each
erratum of ``docs/errata.md`` with its derivation, linked from the claims it judges; the skipped rows with their
reasons; every figure at full size with the claims it shows.
"""

from __future__ import annotations

import fnmatch
import re
from html import escape
from pathlib import Path

from ..figures.page import Cell, Column, Page, Row, Section, Table, figure_source, markdown_html, number_text
from ..figures.page import write_page as _write_page

__all__ = ["ERRATA_FILE", "errata_entries", "errata_checks", "validation_page", "write_validation_page"]

ERRATA_FILE = Path(__file__).resolve().parents[3] / "docs" / "errata.md"
"""The errata with their derivations, in a source checkout (an installed wheel has no docs: the page says so)."""

COLUMNS = [Column("id", "id"), Column("claim", "claim"), Column("predicted", "predicted", numeric=True),
           Column("printed", "printed", numeric=True), Column("measured", "measured ± SE", numeric=True),
           Column("unit", "unit"), Column("status", "status", filter=True),
           Column("evidence", "evidence", filter=True)]
"""The claims table's columns (status and evidence filtered by drop-downs)."""

_HEADING = re.compile(r"^## (?P<id>[EA]\d+)\s*[—-]+\s*(?P<title>.*)$", re.MULTILINE)
_TABLE_ROW = re.compile(r"^\|\s*(?P<id>[EA]\d+)\s*\|[^|]*\|[^|]*\|(?P<checks>[^|]*)\|\s*$", re.MULTILINE)


def errata_entries(text: str) -> list[tuple[str, str, str]]:
    """The entries of an errata file: ``(id, title, body)``, the body in Markdown (up to the next ``##``).

    >>> errata_entries("# Errata\\n\\n## E1 — a typo\\n\\nPrinted x.\\n\\n## A1 — small apertures\\n\\nSo.\\n")
    [('E1', 'a typo', 'Printed x.'), ('A1', 'small apertures', 'So.')]
    """
    heads = list(_HEADING.finditer(text))
    entries = []
    for k, head in enumerate(heads):
        end = heads[k + 1].start() if k + 1 < len(heads) else len(text)
        body = text[head.end():end]
        body = body.split("\n## ", 1)[0]          # a following section that is not an entry ends it too
        entries.append((head["id"], head["title"].strip(), body.strip()))
    return entries


def errata_checks(text: str) -> dict[str, list[str]]:
    """Erratum id -> the check ids (shell patterns, ``eq27_f*``) its row of the errata table names.

    >>> errata_checks("| E3 | eq. (9) | erratum | `eq9`, `eq29a` |\\n| E1 | x | typo | – |\\n")
    {'E3': ['eq9', 'eq29a'], 'E1': []}
    """
    return {row["id"]: re.findall(r"`([^`]+)`", row["checks"]) for row in _TABLE_ROW.finditer(text)}


def _erratum_of(claim_id: str, checks: dict[str, list[str]]) -> list[str]:
    return [e for e, patterns in checks.items() if any(fnmatch.fnmatchcase(claim_id, p) for p in patterns)]


def _detail(check: dict, errata: list[str]) -> str:


    parts = []
    for key, label in (("as_printed", "printed form"), ("correct", "correct form"), ("evidence_note", "evidence")):
        if check.get(key):
            parts.append(f"<p><b>{label}:</b> {escape(str(check[key]))}</p>")
    numbers = [("tolerance", "bound"), ("model_error", "model error"), ("k", "k"),
               ("approximation_error", "approximation error")]
    shown = ", ".join(f"{label} {escape(number_text(check.get(key)))}" for key, label in numbers
                      if check.get(key) is not None)
    if shown:
        parts.append(f"<p>{shown}</p>")
    if errata:
        links = ", ".join(f'<a href="#erratum-{e}">{e}</a>' for e in errata)
        parts.append(f"<p><b>erratum:</b> {links} (derivation below)</p>")
    return "".join(parts)


def validation_page(report: dict, folder, errata_text: str | None = None, embed: bool = False) -> Page:
    """The page of ``report`` (``report.json``'s dict) written into ``folder`` (its figures under
    ``folder/figures``); ``errata_text``: ``docs/errata.md``'s text (None: the page says it is missing)."""
    folder = Path(folder)
    checks = report["checks"]
    summary = report["summary"]
    statuses = ", ".join(f"{n} {s}" for s, n in sorted(summary.get("statuses", {}).items()) if s != "skipped")
    lines = [f"imageform {report.get('version', '?')}, {'quick' if report.get('quick') else 'full'} validation, "
             f"{report.get('seconds', 0):.0f} s",
             f"{summary.get('claims', 0)} claims on {summary.get('measurements', 0)} measurements: {statuses}"]
    if summary.get("errata_by_evidence"):
        lines.append("errata by evidence: " + ", ".join(f"{n} by {e}" for e, n in
                                                          sorted(summary["errata_by_evidence"].items())))
    if summary.get("k"):
        lines.append(f"bound = k SE + the stated model error, k = {summary['k']:.3f} (family-wise false-failure "
                     f"rate {summary.get('family_rate', 0):g}, Šidák)")
    if summary.get("skipped"):
        lines.append(f"{summary['skipped']} experiments skipped (an optional outside reference missing: see "
                     "below); a skipped row is never a pass")
    erratum_checks = errata_checks(errata_text) if errata_text else {}
    rows, shown_by = [], {}
    for check in checks:
        figure = check.get("figure") or ""
        sources = []
        if figure and (folder / figure).is_file():
            sources.append(figure_source(folder / figure, folder, embed))
            shown_by.setdefault(figure, []).append(check["id"])
        skipped = check["status"] == "skipped"
        measured = "-" if skipped else f"{number_text(check.get('measured'))} ± {number_text(check.get('stderr'))}"
        cells = {
            "id": Cell(check["id"], html=f'<a href="#claim-{check["id"]}"><code>{_escape(check["id"])}</code></a>'),
            "claim": Cell(check.get("title", "")),
            "predicted": Cell("-" if skipped else number_text(check.get("predicted")), sort=check.get("predicted")),
            "printed": Cell(number_text(check.get("printed_value")), sort=check.get("printed_value")),
            "measured": Cell(measured, sort=None if skipped else check.get("measured")),
            "unit": Cell(check.get("unit", "")),
            "status": Cell(check["status"], css=f"status-{check['status']}"),
            "evidence": Cell(check.get("evidence", "")),
        }
        rows.append(Row(cells, sources, _detail(check, _erratum_of(check["id"], erratum_checks)),
                        anchor=f"claim-{check['id']}"))
    sections = []
    if errata_text:
        body = []
        for eid, title, text in errata_entries(errata_text):
            judged = [c["id"] for c in checks if eid in _erratum_of(c["id"], erratum_checks)]
            claims = (" — claims " + ", ".join(f'<a href="#claim-{i}"><code>{i}</code></a>' for i in judged)
                      if judged else "")
            body.append(f'<h3 id="erratum-{eid}">{eid}: {_escape(title)}</h3><p><small>{claims}</small></p>'
                        f"{markdown_html(text)}")
        sections.append(Section("Errata and approximations, with their derivations", "".join(body), "errata"))
    else:
        sections.append(Section("Errata and approximations", "<p>docs/errata.md is not in this installation (it "
                                "is in the source checkout): the derivations are there.</p>", "errata"))
    skipped_rows = [c for c in checks if c["status"] == "skipped"]
    items = "".join(f"<li><code>{_escape(c['id'])}</code> {_escape(c.get('title', ''))}: "
                    f"{_escape(c.get('evidence_note', ''))}</li>" for c in skipped_rows)
    sections.append(Section("Skipped", f"<ul>{items}</ul>" if items else "<p>No experiment was skipped.</p>",
                            "skipped"))
    figures = [(Path(f).stem, figure_source(folder / f, folder, embed), "shows " + ", ".join(ids))
               for f, ids in shown_by.items()]
    return Page(title=f"imageform validation report ({'quick' if report.get('quick') else 'full'})",
                summary=lines, table=Table(COLUMNS, rows, caption="Claims"), sections=sections, figures=figures,
                footer="Each claim renders a scene through a physical camera, measures the film and compares the "
                       "measurement with imageform.optics; report.json holds every number.")


def _escape(text) -> str:


    return escape(str(text))


def write_validation_page(report: dict, folder, errata_file=ERRATA_FILE, embed: bool = False) -> Path:
    """Write ``folder/report.html`` (:func:`validation_page`); returns its path."""
    errata_file = Path(errata_file) if errata_file else None
    text = errata_file.read_text(encoding="utf-8") if errata_file and errata_file.is_file() else None
    return _write_page(validation_page(report, folder, text, embed), Path(folder) / "report.html")
