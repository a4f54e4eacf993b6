"""
The wave PSF figure: the renders' diffraction against the wave-optics PSF of the double Gauss
=============================================================================================

:func:`wave_psf` draws, for each f-number of the ``wave_psf_renders`` experiment, the wave PSF of an axial point
(from the exit-pupil wavefront of real rays, :func:`imageform.optics.lens.psf`, averaged over the film's pixels;
log scale) and the encircled energy against the radius in Airy radii (1.22 lambda N_w) of three sources: the
light-traced render with ``camera.diffraction = true`` (the deflection at the stop), the deflection model by
Monte Carlo on the kernel, and the wave PSF (``wave_psf.png`` and ``.pdf``; the PSF with its colour bar).

References
----------
:cite:`BornWolf1999` M. Born, E. Wolf, *Principles of Optics*, 7th ed. (1999), sec. 9.1 (the diffraction
integral of an aberrated pupil).
"""

from __future__ import annotations

import numpy as np

from . import save_figure
from .registry import claim_note, figure

__all__ = ["wave_psf"]


@figure("wave_psf")
def wave_psf(data: dict, folder, claims=None) -> list[str]:
    """The report's ``wave_psf.png`` from ``data["wave_psf"]``; nothing without it."""
    series = data.get("wave_psf")
    if not series:
        return []
    import matplotlib.pyplot as plt

    labels = list(series)
    fig, axes = plt.subplots(2, len(labels), figsize=(5.2 * len(labels), 9.0), squeeze=False)
    for j, label in enumerate(labels):
        item = series[label]
        image = np.asarray(item["wave_film"], float)
        half = float(item["half_width_um"])
        ax = axes[0, j]
        shown = ax.imshow(np.log10(np.maximum(image, 1e-5)), extent=(-half, half, -half, half), origin="lower",
                          cmap="magma", vmin=-5, vmax=0)
        fig.colorbar(shown, ax=ax, shrink=0.85, label="log10 intensity (peak 1)")
        ax.set_title(f"double Gauss {label}: wave PSF (log10, peak 1)")
        ax.set_xlabel("u (um)")
        ax.set_ylabel("v (um)")
        ax = axes[1, j]
        r = np.asarray(item["radii_airy"], float)
        ax.plot(r, item["wave"], "k-", label="wave PSF (exit-pupil wavefront)")
        ax.plot(r, item["deflection_model"], "b--", label="deflection model (Monte Carlo)")
        ax.plot(r, item["render"], "r.", label="render, camera.diffraction = true")
        ax.set_xlabel("radius (Airy radii, 1.22 lambda N_w)")
        ax.set_ylabel("encircled energy (share of the window)")
        ax.set_ylim(0, 1.02)
        ax.grid(alpha=0.3)
        ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    claim_note(fig, claims, "wave_psf_render_*")
    return save_figure(fig, folder, "wave_psf")
