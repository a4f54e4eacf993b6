"""
``imageform validate``: run the experiments, write the report
=============================================================

Writes ``renders/validation/report.json`` (the contract's format),
``report.md`` (a table of id, claim, predicted, measured +- SE, status and
figure), ``figure_data.json`` (the measured series) and the figures.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

from .. import __version__
from ..scene.output import write_json_atomic
from .experiments import run_all
from .harness import FIGURE_DATA

__all__ = ["validate", "write_report", "markdown_table", "FIGURE_FOR"]

# which figure documents which checks (prefix match on the id)
FIGURE_FOR = {
    "eq9": "falloff", "eq10": "falloff", "eq29": "falloff", "eq30": "falloff", "falloff": "falloff",
    "eq5": "blur_vs_distance", "pinhole_blur": "blur_vs_distance", "eq17": "blur_vs_distance",
    "eq18": "depth_of_field", "eq19": "depth_of_field", "example3": "depth_of_field",
    "eq27": "illuminance_f_number", "eq28": "illuminance_f_number", "eq16": "illuminance_f_number",
    "scheimpflug": "scheimpflug_sharpness", "example4": "scheimpflug_sharpness", "eq23": "scheimpflug_sharpness",
    "eq25": "scheimpflug_sharpness", "eq26": "scheimpflug_sharpness",
    "eq35": "compound_focal_length", "compound": "compound_focal_length", "eq3": "figure03", "eq4": "figure04",
    "eq1": "figure03", "eq2": "figure03", "offaxis": "figure07", "eq11": "figure10", "example1": "figure10",
    "eq14": "figure11", "eq15": "figure11", "eq31": "figure19", "eq32": "figure19", "eq33": "figure19",
    "eq34": "figure19",
}


def _figure(check_id: str) -> str:
    for prefix, name in sorted(FIGURE_FOR.items(), key=lambda kv: -len(kv[0])):
        if check_id.startswith(prefix):
            return name
    return ""


def _fmt(x) -> str:
    if x is None:
        return "-"
    if isinstance(x, str):
        return x
    if not math.isfinite(x):
        return "n/a"
    if x == 0:
        return "0"
    return f"{x:.5g}" if 1e-3 <= abs(x) < 1e5 else f"{x:.3e}"


def markdown_table(checks, figure_folder="figures") -> str:
    lines = ["| id | claim | predicted | printed | measured +- SE | unit | status | figure |",
             "|---|---|---|---|---|---|---|---|"]
    for c in checks:
        figure = f"[{c.figure}]({figure_folder}/{c.figure}.png)" if c.figure else ""
        lines.append(f"| `{c.id}` | {c.title.replace('|', chr(92) + '|')} | {_fmt(c.predicted)} | {_fmt(c.printed_value)} | "
                     f"{_fmt(c.measured)} +- {_fmt(c.stderr)} | {c.unit} | **{c.status}** | {figure} |")
    return "\n".join(lines)


def write_report(checks, seconds: float, folder, quick: bool) -> dict:
    from ..figures import measured, raydiagrams  # noqa: PLC0415

    folder = Path(folder)
    figures = folder / "figures"
    drawn = measured.draw_all(FIGURE_DATA, figures) | raydiagrams.draw_all(figures)
    for c in checks:
        name = _figure(c.id)
        if name in drawn and drawn[name]:
            c.figure = name
    report = {"version": __version__, "seconds": round(seconds, 2), "quick": quick,
              "checks": [c.to_json() | {"evidence": c.evidence + (f" Figure: figures/{c.figure}.png" if c.figure
                                                                   else "")} for c in checks]}
    write_json_atomic(folder / "report.json", report)
    write_json_atomic(folder / "figure_data.json", FIGURE_DATA)
    counts = {}
    for c in checks:
        counts[c.status] = counts.get(c.status, 0) + 1
    summary = ", ".join(f"{n} {s}" for s, n in sorted(counts.items()))
    text = [f"# imageform validation report ({'quick' if quick else 'full'})", "",
            f"imageform {__version__}; {len(checks)} checks in {seconds:.0f} s: {summary}.", "",
            "Each check renders a scene through a physical camera, measures the film, and compares the measurement "
            "with imageform.optics. Bound = 4 SE (from 16 independent seeds) + the stated model error. "
            "`erratum`: the render and a derivation both contradict the printed formula (see `docs/errata.md`); "
            "`approximation`: a stated approximation, its measured error is in report.json "
            "(`approximation_error`).", "", markdown_table(checks), ""]
    tmp = folder / "report.md.partial"
    tmp.write_text("\n".join(text))
    tmp.replace(folder / "report.md")
    return report


def validate(quick: bool = True, folder="renders/validation", only=None, progress=print) -> dict:
    """Run the validation experiments and write the report; returns the report dict."""
    FIGURE_DATA.clear()
    start = time.perf_counter()
    checks = run_all(quick=quick, only=only, progress=progress)
    seconds = time.perf_counter() - start
    return write_report(checks, seconds, folder, quick)

