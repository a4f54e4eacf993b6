"""A sweep's figures: each measurement against the first swept key, the predictions beside it.

A key whose values are not numbers (a list such as ``camera.film.pixels``, a string) is drawn on a
categorical axis, its values in the sweep's order.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["PREDICTION_OF", "write_figures"]

PREDICTION_OF = {"spot.diameter": "pred.objects.0.spot_rms_diameter_mm", "spot.u": None, "spot.v": None,
                 "spot.flux": None, "mean.value": "pred.objects.0.on_axis_illuminance_exact",
                 "edge.diameter": "pred.objects.0.blur_circle_diameter_mm"}
"""Each measurement column and the prediction drawn beside it (``None``: none)."""


def _numeric(column) -> bool:
    return all(isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool) for v in column)


def write_figures(frame, plan, folder: Path) -> list[str]:
    """Draw the figures of ``frame`` (the sweep's table) into ``folder/figures``; returns the paths written."""
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    from ..figures import save_figure  # noqa: PLC0415

    if not plan.keys:
        return []
    x_key, others = plan.keys[0], list(plan.keys[1:])
    ok = frame[~frame["error"].astype(bool)] if "error" in frame else frame
    if x_key not in ok or not len(ok):
        return []
    numeric = _numeric(ok[x_key])
    order = list(dict.fromkeys(str(v) for v in ok[x_key]))
    paths = []
    for column, prediction in PREDICTION_OF.items():
        if column not in ok:
            continue
        fig, ax = plt.subplots(figsize=(5.5, 3.8))
        groups = ok.groupby([ok[k].astype(str) for k in others], sort=False) if others else [("", ok)]
        for label, group in groups:
            if numeric:
                group = group.sort_values(x_key)
                x = group[x_key].to_numpy(dtype=float)
            else:
                x = np.array([order.index(str(v)) for v in group[x_key]], dtype=float)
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
        ax.set(xlabel=x_key, ylabel=column, title=f"{plan.name}: {column}" + (
            " (lines: predicted)" if prediction and prediction in ok else ""))
        if others:
            ax.legend(fontsize=7)
        paths += save_figure(fig, folder / "figures", column.replace(".", "_"))
    return paths
