"""
The ColorChecker figure: the rendered patches beside the reference ones
=======================================================================

:func:`draw_chart` draws the 24 patches in the chart's layout (4 rows of 6, dark skin top left): each cell's
left half is the colour measured through the camera and its image processing, the right half the patch's
reference colour (both from their L*a*b*, D65 white, shown in sRGB), with the Delta E 2000 between them.
:func:`chart` draws it for the validation report from the ``colour_isp`` experiment's series (``chart.png``).

References
----------
:cite:`IEC61966` IEC 61966-2-1:1999 (sRGB, for display); :cite:`Sharma2005` (CIEDE2000).
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np

from .. import _lazy
from .._atomic import atomic_path
from ..isp.colorchecker import PATCH_NAMES
from ..isp.picture import PICTURE_MARK
from ..isp.pipeline import encode_srgb
from ..spectra import linear_srgb_from_xyz
from .registry import claim_note, figure

__all__ = ["draw_chart", "chart", "display_srgb"]


def display_srgb(lab) -> np.ndarray:
    """sRGB-encoded display colours (in [0, 1]) of L*a*b* rows (D65 white; out-of-gamut colours clipped)."""
    colour = _lazy.colour()
    white = colour.CCS_ILLUMINANTS["CIE 1931 2 Degree Standard Observer"]["D65"]
    xyz = np.asarray(colour.Lab_to_XYZ(np.asarray(lab, float), white), float)
    return encode_srgb(np.clip(linear_srgb_from_xyz(xyz), 0.0, 1.0))


def patch_label(name: str, delta_e: float) -> str:
    """A patch's label under its cell: the whole name (never cut; its density in parentheses on a line of its
    own, a long name wrapped at 14 characters), then its Delta E.

    >>> patch_label("neutral 3.5 (1.05 D)", 0.5).splitlines()[:-1]
    ['neutral 3.5', '(1.05 D)']
    >>> patch_label("black 2 (1.5 D)", 0.5).splitlines()[:-1], patch_label("purplish blue", 1.2).splitlines()[0]
    (['black 2', '(1.5 D)'], 'purplish blue')
    """
    head, paren, tail = name.partition("(")
    lines = textwrap.wrap(head, 14) + ([paren + tail] if paren else [])
    return "\n".join(lines + [f"$\\Delta E_{{00}}$ {delta_e:.2f}"])


def draw_chart(measurement, path, title: str | None = None, claims=None, pdf: bool = False) -> Path:
    """Write the chart figure as a PNG at ``path`` (atomically; with ``pdf``, also as a PDF beside it); returns
    the PNG's path. ``measurement``: a
    :class:`~imageform.procedures.chart.ChartMeasurement` or a dict with ``names``, ``measured_lab``, ``reference_lab``
    and ``delta_e`` (24 each). ``claims``: the validation's claims; the chart's own (``colour_isp_de_*``,
    ``colour_isp_grey_*``) are written under it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if isinstance(measurement, dict):
        measured, reference = measurement["measured_lab"], measurement["reference_lab"]
        delta_e, names = np.asarray(measurement["delta_e"], float), measurement.get("names", PATCH_NAMES)
        illuminant = measurement.get("illuminant", "")
    else:
        measured, reference = measurement.measured_lab, measurement.reference_lab
        delta_e, names, illuminant = measurement.delta_e, PATCH_NAMES, measurement.illuminant
    shown, truth = display_srgb(measured), display_srgb(reference)
    fig, ax = plt.subplots(figsize=(7.2, 6.6))
    for i in range(24):
        row, col = divmod(i, 6)
        x, y = col * 1.1, (3 - row) * 1.65
        ax.add_patch(plt.Rectangle((x, y), 0.5, 1.0, color=shown[i]))
        ax.add_patch(plt.Rectangle((x + 0.5, y), 0.5, 1.0, color=truth[i]))
        ax.text(x + 0.5, y - 0.06, patch_label(names[i], delta_e[i]), ha="center", va="top", fontsize=6)
    ax.set_xlim(-0.1, 6.6)
    ax.set_ylim(-0.7, 6.0)
    ax.set_aspect("equal")
    ax.axis("off")
    ax.set_title(title or f"ColorChecker under {illuminant}: rendered (left) and reference (right) halves; "
                 f"mean $\\Delta E_{{00}}$ {delta_e.mean():.2f}, max {delta_e.max():.2f}", fontsize=8)
    claim_note(fig, claims, "colour_isp_de_*", "colour_isp_grey_*")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path, suffix=".partial.png") as tmp:
        fig.savefig(tmp, dpi=130, bbox_inches="tight", format="png",
                    metadata={PICTURE_MARK: "ColorChecker figure (imageform colorchecker)"})
    if pdf:
        with atomic_path(path.with_suffix(".pdf"), suffix=".partial.pdf") as tmp:
            fig.savefig(tmp, bbox_inches="tight", format="pdf")
    plt.close(fig)
    return path


@figure("chart")
def chart(data: dict, folder, claims=None) -> list[str]:
    """The report's ``chart.png`` and ``chart.pdf`` from the ``colour_isp`` series (``data["chart"]``); nothing
    without them."""
    series = data.get("chart")
    if not series:
        return []
    title = (f"{series.get('camera', '')} under {series.get('illuminant', '')}: rendered (left) beside reference "
             f"(right); mean $\\Delta E_{{00}}$ {np.mean(series['delta_e']):.2f}")
    png = draw_chart(series, Path(folder) / "chart.png", title=title, claims=claims, pdf=True)
    return [str(png), str(png.with_suffix(".pdf"))]
