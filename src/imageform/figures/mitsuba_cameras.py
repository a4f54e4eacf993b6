"""
Mitsuba's own cameras against imageform's, side by side
=======================================================

:func:`mitsuba_cameras` draws the figure of the ``mitsuba_*`` validation rows
(:mod:`imageform.validate.experiments.mitsuba_cameras`): for ``perspective`` against ``imageform_pinhole``
and ``thinlens`` against ``imageform_thin_lens``, the built-in's radiance picture, imageform's film
irradiance and the ratio map (sr): for the pinhole imageform's pixel over the built-in's times
``cos^4 phi``, predicted the constant ``pi (d/2)^2 / S_I^2``; for the thin lens imageform's pixel over the
built-in's, predicted the exact view factor ``pi F(D/2, S_I, r)`` of the aperture, which is not a constant.
"""

from __future__ import annotations

import numpy as np

from . import save_figure
from .registry import claim_note, figure

__all__ = ["mitsuba_cameras"]


@figure("mitsuba_cameras")
def mitsuba_cameras(data, folder, claims=None) -> list[str]:
    """Draw ``mitsuba_cameras`` (PNG and PDF) from ``data["mitsuba_cameras"]``; returns the paths ([] if absent).

    ``data["mitsuba_cameras"]`` maps ``"perspective"`` and/or ``"thinlens"`` to ``builtin`` (radiance, the
    built-in's fine film), ``imageform`` (W/m^2) and ``ratio`` (sr: imageform over the built-in's pixel mean).
    """
    series = data.get("mitsuba_cameras") or {}
    rows = [name for name in ("perspective", "thinlens") if name in series]
    if not rows:
        return []
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = {"perspective": ("Mitsuba perspective", "imageform_pinhole"),
              "thinlens": ("Mitsuba thinlens", "imageform_thin_lens")}
    fig, axes = plt.subplots(len(rows), 3, figsize=(11, 2.6 * len(rows)), squeeze=False)
    for row, name in zip(axes, rows, strict=True):
        entry = series[name]
        builtin, ours, ratio = (np.asarray(entry[k], float) for k in ("builtin", "imageform", "ratio"))
        theirs_label, ours_label = labels[name]
        for ax, image, title, unit in ((row[0], builtin, theirs_label, "W m^-2 sr^-1"),
                                       (row[1], ours, ours_label, "W m^-2"),
                                       (row[2], ratio, "ratio imageform / built-in", "sr")):
            picture = ax is not row[2]           # pictures: clipped at their 98th percentile (the lamp is bright)
            top = float(np.nanpercentile(image, 98)) if picture else None
            shown = ax.imshow(image, cmap="gray" if picture else "viridis", interpolation="nearest", vmin=0 if
                              picture else None, vmax=top)
            ax.set(title=title, xticks=[], yticks=[])
            fig.colorbar(shown, ax=ax, shrink=0.8, label=unit)
        if "predicted" in entry:
            row[2].set_title(f"imageform / (built-in cos^4 phi)\npredicted {entry['predicted']:.4g} sr", fontsize=9)
        elif "predicted_axis" in entry:
            row[2].set_title(f"imageform / built-in\npredicted pi F(r), {entry['predicted_axis']:.4g} sr on axis",
                             fontsize=9)
    fig.tight_layout()
    claim_note(fig, claims, "mitsuba_perspective_*", "mitsuba_thinlens_*")
    return save_figure(fig, folder, "mitsuba_cameras")
