"""Every clipping of the sensor is counted where it happens (the well, the ADC's maximum, its zero), reported in
the render's sidecar and warned about in one line."""

import json
import math
import warnings
from pathlib import Path

import numpy as np
import pytest

import imageform as imf
from imageform import sensor as sm
from imageform.image import Image

ROOT = Path(__file__).resolve().parents[2]
SCENE = ROOT / "scenes" / "sensor_example6.toml"
BASE = dict(exposure_time=1e-3, quantum_efficiency=0.6, gain=0.25, dark_noise=6.0, full_well=10000, bits=12,
            black_level=40)
PITCH = 0.005e-3


def film(values):
    h, w = values.shape
    return Image(values.astype(np.float32), ("Y",), (np.arange(w) + 0.5) * PITCH * 1e3,
                 -(np.arange(h) + 0.5) * PITCH * 1e3, {"imageform:quantity": "illuminance"})


def mean_electrons(lux, sensor):
    return sensor.effective_quantum_efficiency * sm.photons_per_pixel(lux, "illuminance", PITCH**2, sensor)


def exposed(values, sensor, seed=0):
    counts = {}
    sm.expose(film(values), sensor, seed=seed, clipped=counts)
    return sm.clipping_record(counts)


def test_every_pixel_past_the_full_well():
    sensor = sm.Sensor(**BASE)
    assert mean_electrons(1e4, sensor) > 100 * sensor.full_well       # far past it: no pixel's noise gets back
    record = exposed(np.full((32, 32), 1e4), sensor)
    assert record["pixels"] == 32 * 32
    assert record["full_well_fraction"] == 1.0 and record["adc_max_fraction"] == 0.0
    # 8 bits: K full_well + black level = 2540 DN is past 255, so the ADC clips every pixel too
    assert sensor.gain * sensor.full_well + 4 > 255
    assert exposed(np.full((32, 32), 1e4), sm.Sensor(**{**BASE, "bits": 8, "black_level": 4}))[
        "adc_max_fraction"] == 1.0


def test_half_the_film_past_the_full_well():
    sensor = sm.Sensor(**BASE)
    values = np.full((32, 32), 10.0)
    values[:, :16] = 1e4
    electrons = mean_electrons(values, sensor)
    dim = mean_electrons(10.0, sensor)
    assert dim + 20 * math.sqrt(dim) + 10 * sensor.dark_noise < sensor.full_well   # the dim half never reaches it
    expected = float(np.mean(electrons > sensor.full_well))
    assert expected == 0.5
    assert exposed(values, sensor)["full_well_fraction"] == expected


def test_below_the_black_level_clips_at_zero():
    """No light and no black level: DN = round(K s) with s ~ N(0, sigma_d) is clipped at 0 where K s < -0.5."""
    sensor = sm.Sensor(**{**BASE, "black_level": 0})
    record = exposed(np.zeros((64, 64)), sensor)
    p = 0.5 * math.erfc(0.5 / sensor.gain / sensor.dark_noise / math.sqrt(2))
    assert abs(record["zero_fraction"] - p) <= 4 * math.sqrt(p * (1 - p) / 64**2)
    assert record["full_well_fraction"] == 0.0 and record["adc_max_fraction"] == 0.0


def test_one_warning_line_only_when_something_clipped():
    assert sm.clipping_warning(sm.clipping_record({"pixels": 4})) is None
    line = sm.clipping_warning(sm.clipping_record({"pixels": 4, "full_well": 1}))
    assert "\n" not in line and "25 % at full well" in line


def bright_scene(tmp_path):
    """Example 6's scene at 32 x 32 px and 10 times its exposure: 4.3e4 electrons a pixel, past the full well."""
    text = SCENE.read_text().replace("pixels = [64, 64]", "pixels = [32, 32]").replace(
        "exposure_time = 2 ", "exposure_time = 20 ")
    assert "exposure_time = 20 " in text and "[32, 32]" in text
    path = tmp_path / "bright.toml"
    path.write_text(text)
    return path


def test_a_sensor_render_reports_its_clipping(tmp_path):
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        image = imf.render(bright_scene(tmp_path), spp=4)
    assert image.info["clipping"]["full_well_fraction"] == 1.0
    lines = [w for w in seen if "the sensor clipped" in str(w.message)]
    assert len(lines) == 1 and "\n" not in str(lines[0].message)


def test_the_sidecar_holds_the_clipping_without_isp(tmp_path, cli_in_process):
    out = tmp_path / "s.exr"
    result = cli_in_process("render", bright_scene(tmp_path), "-o", out, "--spp", "4")
    assert result.returncode == 0, result.stderr
    assert result.stderr.count("the sensor clipped") == 1
    sidecar = json.loads(next(p for p in tmp_path.glob("*.json")).read_text())
    assert sidecar["sensor"]["clipping"] == {"pixels": 32 * 32, "full_well_fraction": 1.0,
                                             "adc_max_fraction": 0.0, "zero_fraction": 0.0}
    assert "isp" not in sidecar


@pytest.mark.parametrize("bits, level", [(12, 2564.0), (8, 255.0)])
def test_saturation_dn_is_the_full_well_or_the_adc(bits, level):
    assert sm.saturation_dn(sm.Sensor(**{**BASE, "bits": bits, "black_level": 64})) == level
