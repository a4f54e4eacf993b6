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


def _chart_series():
    from imageform.isp.colorchecker import PATCH_NAMES

    lab = [[50.0, 0.0, 0.0]] * 24
    return {"names": list(PATCH_NAMES), "measured_lab": lab, "reference_lab": lab, "delta_e": [0.5] * 24,
            "illuminant": "D65", "camera": "test"}


def test_colorchecker_labels_are_whole_names():
    """'neutral 3.5 (1.05 D)' was cut to 'neutral 3.5 (1' (14 characters)."""
    from imageform.figures.colorchecker import patch_label
    from imageform.isp.colorchecker import PATCH_NAMES

    for name in PATCH_NAMES:
        lines = patch_label(name, 1.0).splitlines()
        assert " ".join(lines[:-1]) == name and all(len(x) <= 14 for x in lines[:-1])


def test_the_chart_figure_is_png_and_pdf(tmp_path):
    from imageform.figures.colorchecker import chart

    paths = chart({"chart": _chart_series()}, tmp_path)
    assert sorted(p[-3:] for p in paths) == ["pdf", "png"]
    assert (tmp_path / "chart.pdf").read_bytes().startswith(b"%PDF")


def test_the_wave_psf_figure_is_png_and_pdf_with_a_colour_bar(tmp_path, monkeypatch):
    from imageform.figures import wave_psf as module

    series = {"f/4": {"wave_film": np.eye(9) + 1e-3, "half_width_um": 5.0, "radii_airy": [0.5, 1.0, 2.0],
                      "wave": [0.3, 0.8, 0.9], "deflection_model": [0.3, 0.8, 0.9], "render": [0.3, 0.8, 0.9]}}
    seen = {}
    real_save = module.save_figure

    def record(fig, folder, name):
        seen[name] = [ax.get_label() for ax in fig.axes]
        return real_save(fig, folder, name)

    monkeypatch.setattr(module, "save_figure", record)
    paths = module.wave_psf({"wave_psf": series}, tmp_path)
    assert sorted(p[-3:] for p in paths) == ["pdf", "png"]
    assert "<colorbar>" in seen["wave_psf"]
