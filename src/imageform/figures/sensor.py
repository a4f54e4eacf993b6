"""
The EMVA 1288 figures of a photon transfer series
=================================================

:func:`photon_transfer_figures` draws the standard's three plots of a series
(:class:`imageform.sensor.emva1288.SeriesData`) and its analysis
(:class:`imageform.sensor.emva1288.Measurement`): the photon transfer curve with
the fitted gain, the signal-to-noise ratio against the linear model, and the
linearity of the mean signal. The sensitivity fit range is marked.

References
----------
:cite:`EMVA1288` EMVA Standard 1288, release 4.0 (2021), section 6 (figures of the photon transfer and SNR).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import save_figure

__all__ = ["photon_transfer_figures"]


def photon_transfer_figures(data, results, folder) -> list[str]:
    """Draw ``photon_transfer``, ``snr`` and ``linearity`` (PNG and PDF) into ``folder``; returns the paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder = Path(folder)
    paths = []
    y = data.mean - data.mean_dark
    s2 = data.variance - data.variance_dark
    first, last = results.fit_ranges["sensitivity"]
    fit = slice(first, last + 1)
    k_gain = results["K"]
    fig, ax = plt.subplots(figsize=(5, 3.6))
    ax.plot(y, s2, "o", ms=3, label="measured")
    ax.plot(y[fit], s2[fit], "o", ms=3, label="sensitivity fit range")
    if np.isfinite(k_gain):
        xs = np.linspace(0, max(float(y.max()), 0.0), 50)
        ax.plot(xs, k_gain * xs, "-", label=f"K = {k_gain:.4g} DN/e-")
    ax.set(xlabel="mu_y - mu_y.dark (DN)", ylabel="sigma_y^2 - sigma_y.dark^2 (DN^2)", title="photon transfer")
    ax.legend()
    paths += save_figure(fig, folder, "photon_transfer")
    fig, ax = plt.subplots(figsize=(5, 3.6))
    snr = y / np.sqrt(np.maximum(data.variance, 1e-12))
    # beyond the saturation step the variance collapses and the SNR runs to ~1e9: those points are drawn
    # (as crosses, at the top edge) but set no part of the scale (EMVA 1288 plots the SNR up to saturation)
    upto = np.arange(len(snr)) <= results.saturation_step
    ax.loglog(data.photons[upto], np.maximum(snr[upto], 1e-3), "o", ms=3, label="measured")
    eta = results["QE"] / 100
    if np.isfinite(eta) and np.isfinite(k_gain) and eta > 0:
        model = eta * data.photons / np.sqrt(results["sigma_y_dark"] ** 2 / k_gain**2 + eta * data.photons)
        ax.loglog(data.photons[upto], model[upto], "-", label="linear model")
    if (~upto).any():
        bottom, top = ax.get_ylim()
        ax.set_ylim(bottom, top)
        ax.loglog(data.photons[~upto], np.full(int((~upto).sum()), top), "x", ms=4, color="0.5", clip_on=False,
                  label=f"saturated ({int((~upto).sum())} steps, off scale)")
    ax.set(xlabel="mu_p (photons)", ylabel="SNR", title="signal-to-noise ratio")
    ax.legend(fontsize=7)
    paths += save_figure(fig, folder, "snr")
    fig, ax = plt.subplots(figsize=(5, 3.6))
    ax.plot(data.photons, y, "o", ms=3)
    ax.set(xlabel="mu_p (photons)", ylabel="mu_y - mu_y.dark (DN)", title="linearity")
    paths += save_figure(fig, folder, "linearity")
    return paths
