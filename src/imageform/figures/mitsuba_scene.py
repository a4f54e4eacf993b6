"""
A Mitsuba scene file through Mitsuba's own cameras and imageform's
==================================================================

Draws the figure of the validation rows ``mitsuba_scene_perspective`` and
``mitsuba_scene_thinlens`` (:mod:`imageform.validate.experiments.mitsuba_scene`):
for each camera pair, Mitsuba's picture (radiance times the predicted factor,
in lux), imageform's film illuminance (lux) side by side, and the map of their
ratio, which is 1 up to Monte Carlo noise.
"""

from __future__ import annotations

import numpy as np

from . import save_figure
from .registry import claim_note, figure

__all__ = ["camera_comparison"]


@figure("mitsuba_scene")
def camera_comparison(data, folder, claims=None) -> list[str]:
    """The figure from ``data["mitsuba_scene"]`` (``{pair: {"builtin", "physical", "u", "v", "title"}}``);
    nothing when the rows did not run."""
    pairs = data.get("mitsuba_scene")
    if not pairs:
        return []
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(pairs), 3, figsize=(12, 2.9 * len(pairs)), squeeze=False)
    for row, (name, d) in zip(axes, sorted(pairs.items()), strict=True):
        builtin, physical = np.asarray(d["builtin"], float), np.asarray(d["physical"], float)
        u, v = np.asarray(d["u"], float), np.asarray(d["v"], float)
        extent = (u[0] - (u[1] - u[0]) / 2, u[-1] + (u[1] - u[0]) / 2, v[-1] - (v[0] - v[1]) / 2,
                  v[0] + (v[0] - v[1]) / 2)
        top = float(np.percentile(physical, 99.5))
        for ax, image, title in ((row[0], builtin, f"Mitsuba {d['builtin_name']} x factor"),
                                 (row[1], physical, f"imageform {name}")):
            shown = ax.imshow(image, extent=extent, vmin=0, vmax=top, cmap="gray")
            ax.set_title(title, fontsize=9)
            fig.colorbar(shown, ax=ax, label="lux")
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(builtin > 0, physical / builtin, np.nan)
        shown = row[2].imshow(ratio, extent=extent, vmin=0.8, vmax=1.2, cmap="coolwarm")
        row[2].set_title(f"ratio (mean of sums {d['ratio']:.4f} +- {d['stderr']:.4f})", fontsize=9)
        fig.colorbar(shown, ax=row[2])
        for ax in row:
            ax.set_xlabel("u (mm)")
        row[0].set_ylabel("v (mm)")
    fig.suptitle("scenes/room.xml through Mitsuba's cameras and imageform's", fontsize=10)
    claim_note(fig, claims, "mitsuba_scene_*")
    return save_figure(fig, folder, "mitsuba_scene")
