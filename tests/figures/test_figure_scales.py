"""Figures a reader can trust: the EMVA SNR plot's scale leaves saturated points out."""

from types import SimpleNamespace

import numpy as np

from imageform.figures import sensor as sensor_figures


class _Results(dict):
    def __init__(self, values, **attributes):
        super().__init__(values)
        self.__dict__.update(attributes)


def test_saturated_points_set_no_part_of_the_snr_scale(tmp_path, monkeypatch):
    """A series whose last 5 steps are saturated (variance ~0: SNR ~1e9): the SNR axis ends near the largest
    unsaturated SNR (sqrt(10^4) = 100 at 10^4 e-), not at 1e9."""
    photons = np.geomspace(10, 2e4, 30)
    electrons = np.minimum(0.5 * photons, 1e4 * np.ones(30))
    gain = 0.25
    mean = gain * electrons + 64
    variance = gain**2 * (electrons + 36)
    saturation_step = 24
    variance[saturation_step + 1:] = 1e-12
    data = SimpleNamespace(photons=photons, mean=mean, mean_dark=np.full(30, 64.0), variance=variance,
                           variance_dark=np.full(30, gain**2 * 36))
    results = _Results({"K": gain, "QE": 50.0, "sigma_y_dark": 6 * gain}, fit_ranges={"sensitivity": (0, 20)},
                       saturation_step=saturation_step)
    limits = {}
    real_save = sensor_figures.save_figure

    def record(fig, folder, name):
        limits[name] = fig.axes[0].get_ylim()
        return real_save(fig, folder, name)

    monkeypatch.setattr(sensor_figures, "save_figure", record)
    sensor_figures.photon_transfer_figures(data, results, tmp_path)
    top = limits["snr"][1]
    unsaturated = (mean - 64)[: saturation_step + 1] / np.sqrt(variance[: saturation_step + 1])
    assert unsaturated.max() < top < 10 * unsaturated.max()
