"""
imageform.figures: the notes' ray diagrams and the measured-against-predicted plots
===================================================================================

- :mod:`~imageform.figures.raydiagrams`: Figures 3, 4, 7, 9-13, 15, 19 drawn from the model;
- :mod:`~imageform.figures.measured`: validation series against :mod:`imageform.optics` curves;
- :mod:`~imageform.figures.registry`: the validation report's figures, each registered where it is defined,
  and the claims each one shows (learnt from the claims it reads).

Each module is imported on use (matplotlib is slow to import). The package
itself holds :func:`save_figure`, the one writer of figure files (PNG and PDF,
each written atomically).
"""

from __future__ import annotations

from pathlib import Path

from .._atomic import atomic_path

__all__ = ["save_figure"]


def save_figure(fig, folder, name) -> list[str]:
    """Write ``fig`` as PNG and PDF into ``folder`` and close it; returns the paths."""
    import matplotlib.pyplot as plt

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for ext in ("png", "pdf"):
        path = folder / f"{name}.{ext}"
        with atomic_path(path, suffix=f".partial.{ext}") as tmp:
            fig.savefig(tmp, dpi=130, bbox_inches="tight", format=ext)
        paths.append(str(path))
    plt.close(fig)
    return paths
