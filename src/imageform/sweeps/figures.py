"""A sweep's figures and its page: each measurement against the swept key that varies most, the predictions
beside it; ``report.html``, the table of cases with their previews and the figures.

The x axis is the swept key with the most distinct values (a numeric key before a categorical one); every other
key makes one series, labelled in a legend beside the axes, never over the data. A key whose values are not
numbers (a list such as ``camera.film.pixels``, a string) is drawn on a categorical axis, its values in the
sweep's order. Axis labels carry the file's units (mm, degrees) where the key's name says which.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..figures import save_figure
from ..figures.page import Cell, Column, Page, Row, Table, figure_source, number_text, write_page

__all__ = ["PREDICTION_OF", "UNIT_OF", "key_unit", "x_key", "write_figures", "write_sweep_page"]

UNIT_OF = {"spot.diameter": "mm", "spot.u": "mm", "spot.v": "mm", "spot.flux": "film units x mm^2",
           "mean.value": "film units", "edge.diameter": "mm"}
"""The unit of each measurement column (the film's: lux or W/m^2, by the scene's quantity)."""

_MM_WORDS = ("length", "distance", "diameter", "width", "height", "radius", "center", "size", "position",
             "shift", "period", "thickness", "pitch")
_DEGREE_WORDS = ("angle", "tilt", "rotate", "field")

PREDICTION_OF = {"spot.diameter": "pred.objects.0.spot_rms_diameter_mm", "spot.u": None, "spot.v": None,
                 "spot.flux": None, "mean.value": "pred.objects.0.on_axis_illuminance_exact",
                 "edge.diameter": "pred.objects.0.blur_circle_diameter_mm"}
"""Each measurement column and the prediction drawn beside it (``None``: none)."""


def _numeric(column) -> bool:
    return all(isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool) for v in column)


def key_unit(key: str) -> str:
    """The file unit of a dotted scene key by its last name (mm for lengths, deg for angles; ``""`` unknown).

    >>> key_unit("camera.focus_distance"), key_unit("camera.film.tilt_0"), key_unit("camera.f_number")
    ('mm', 'deg', '')
    """
    name = key.split(".")[-1].lower()
    if any(w in name for w in _DEGREE_WORDS):
        return "deg"
    if name.startswith("f_number") or name in ("spp", "seed", "batches"):
        return ""
    return "mm" if any(w in name for w in _MM_WORDS) else ""


def _label(key: str, unit: str) -> str:
    return f"{key} ({unit})" if unit else key


def x_key(frame, keys) -> str:
    """The swept key drawn on the x axis: the one with the most distinct values, a numeric key before a
    categorical one, the sweep's first on a tie."""
    def rank(ik):
        i, key = ik
        column = frame[key] if key in frame else []
        return (-len({str(v) for v in column}), 0 if len(column) and _numeric(column) else 1, i)

    return min(enumerate(keys), key=rank)[1]


def write_figures(frame, plan, folder: Path) -> list[str]:
    """Draw the figures of ``frame`` (the sweep's table) into ``folder/figures`` and write the sweep's page
    ``folder/report.html`` (:func:`write_sweep_page`); returns the figure paths written."""
    paths = _draw(frame, plan, folder)
    write_sweep_page(frame, plan, folder, paths)
    return paths


def _draw(frame, plan, folder: Path) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not plan.keys:
        return []
    ok = frame[~frame["error"].astype(bool)] if "error" in frame else frame
    if not len(ok):
        return []
    along = x_key(ok, plan.keys)
    others = [k for k in plan.keys if k != along]
    if along not in ok:
        return []
    numeric = _numeric(ok[along])
    order = list(dict.fromkeys(str(v) for v in ok[along]))
    paths = []
    for column, prediction in PREDICTION_OF.items():
        if column not in ok:
            continue
        fig, ax = plt.subplots(figsize=(5.5, 3.8))
        groups = ok.groupby([ok[k].astype(str) for k in others], sort=False) if others else [("", ok)]
        for label, group in groups:
            if numeric:
                group = group.sort_values(along)
                x = group[along].to_numpy(dtype=float)
            else:
                x = np.array([order.index(str(v)) for v in group[along]], dtype=float)
                group = group.iloc[np.argsort(x, kind="stable")]
                x = np.sort(x)
            values = label if isinstance(label, tuple) else (label,)
            label = ", ".join(f"{k} = {v}" for k, v in zip(others, values, strict=False))
            se = group[column + ".se"] if column + ".se" in group else None
            bars = ax.errorbar(x, group[column], yerr=se, fmt="o", ms=3, capsize=2, label=label or "measured")
            if prediction and prediction in group:
                ax.plot(x, group[prediction], "-", lw=1, color=bars.lines[0].get_color())
        if not numeric:
            ax.set_xticks(range(len(order)), order, rotation=30 if len(order) > 4 else 0, fontsize=7)
        ax.set(xlabel=_label(along, key_unit(along)), ylabel=_label(column, UNIT_OF.get(column, "")),
               title=f"{plan.name}: {column}" + (" (lines: predicted)" if prediction and prediction in ok else ""))
        if others:                  # beside the axes: a legend never covers a point
            ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, frameon=False)
        paths += save_figure(fig, folder / "figures", column.replace(".", "_"))
    return paths


def write_sweep_page(frame, plan, folder: Path, figures=()) -> Path:
    """Write ``folder/report.html``: the sweep's summary, its cases (parameters, measurements +- SE, the
    predictions, seconds, error; sortable, filtered by status), each with its preview inline, and the figures."""
    folder = Path(folder)
    keys = [k for k in plan.keys if k in frame]
    measured = [c for c in UNIT_OF if c in frame]
    predicted = [c for c in PREDICTION_OF.values() if c and c in frame]
    columns = ([Column("case", "case"), Column("status", "status", filter=True)]
               + [Column(f"k{i}", _label(k, key_unit(k)), numeric=_numeric(frame[k])) for i, k in enumerate(keys)]
               + [Column(f"m{i}", _label(c, UNIT_OF[c]) + " ± SE", numeric=True) for i, c in enumerate(measured)]
               + [Column(f"p{i}", c, numeric=True) for i, c in enumerate(predicted)]
               + [Column("seconds", "s", numeric=True), Column("error", "error")])
    rows = []
    for record in frame.to_dict("records"):
        error = str(record.get("error") or "")
        cells = {"case": Cell(str(record["case"])), "status": Cell("failed" if error else "ok",
                                                                   css="status-failed" if error else ""),
                 "seconds": Cell(number_text(_float(record.get("seconds"))), sort=_float(record.get("seconds"))),
                 "error": Cell(error)}
        for i, k in enumerate(keys):
            value = record[k]
            cells[f"k{i}"] = Cell(str(value), sort=_float(value) if _numeric([value]) else str(value))
        for i, c in enumerate(measured):
            value, se = _float(record.get(c)), _float(record.get(c + ".se"))
            cells[f"m{i}"] = Cell(f"{number_text(value)} ± {number_text(se)}", sort=value)
        for i, c in enumerate(predicted):
            cells[f"p{i}"] = Cell(number_text(_float(record.get(c))), sort=_float(record.get(c)))
        preview = Path(str(record.get("exr", ""))).with_suffix(".png")
        if not preview.is_absolute():
            preview = folder / "cases" / preview.name
        sources = [figure_source(preview, folder)] if preview.is_file() else []
        rows.append(Row(cells, sources, anchor=f"case-{record['case']}"))
    failed = sum(1 for r in rows if r.cells["status"].text == "failed")
    summary = [f"sweep {plan.name}: {len(rows)} cases, {failed} failed",
               "swept: " + (", ".join(_label(k, key_unit(k)) for k in plan.keys) or "nothing"),
               "table: results.parquet (one row per case); manifest: sweep.json; each case's EXR, sidecar and "
               "preview under cases/"]
    shown = [(Path(p).stem, figure_source(p, folder), "") for p in figures if str(p).endswith(".png")]
    page = Page(title=f"imageform sweep {plan.name}", summary=summary, table=Table(columns, rows, caption="Cases"),
                figures=shown)
    return write_page(page, folder / "report.html")


def _float(value):
    try:
        x = float(value)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None
