"""The EMVA 1288 measurement: imageform's analysis recovers the configured sensors within derived bounds, flags what
it cannot measure, writes its folder as a unit, and the EMVA 1288 reference implementation, run on imageform's
descriptor, finds the same values."""

import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import imageform as imf
from imageform.procedures import emva1288 as emva_run
from imageform.sensor import Sensor
from imageform.sensor import emva1288 as pt
from imageform.validate.bounds import k_factor

from .helpers import (
    expected_series,
    reference_python,
    reference_results,
    saturation_model_error,
    standard_errors,
)

ROOT = Path(__file__).resolve().parents[2]

SENSORS = {
    # a 12-bit machine-vision sensor: the full well (2564 DN) saturates first
    "mv12": Sensor(exposure_time=1e-3, quantum_efficiency=0.6, gain=0.25, dark_noise=6.0, full_well=10000, bits=12,
                   black_level=20),
    # a 10-bit small-pixel sensor with high dark noise
    "small10": Sensor(exposure_time=1e-3, quantum_efficiency=0.5, gain=0.15, dark_noise=20.0, full_well=6000,
                      bits=10, black_level=30),
    # an 8-bit sensor whose ADC saturates (at 4940 e-) before its full well (10000 e-)
    "adc8": Sensor(exposure_time=1e-3, quantum_efficiency=0.7, gain=0.05, dark_noise=30.0, full_well=10000, bits=8,
                   black_level=8),
}
RATE = 1e6          # photons per pixel per second
SHAPE = (64, 64)
STEPS = 50


@pytest.fixture(scope="module", params=sorted(SENSORS))
def measured(request):
    sensor = SENSORS[request.param]
    expected = expected_series(RATE, sensor, STEPS)
    got = pt.analyse(pt.simulate_series(RATE, SHAPE, sensor, STEPS, seed=11))
    return request.param, sensor, got, standard_errors(expected, sensor, SHAPE[0] * SHAPE[1])


class TestDnMoments:
    def test_against_simulation(self):
        sensor = SENSORS["mv12"]
        for electrons in (0.0, 500.0, 9800.0, 20000.0):
            mean, var = pt.dn_moments(electrons, sensor)
            dn = pt.expose_uniform(electrons, (256, 256), sensor, seed=2, frame=0).astype(float)
            n = dn.size
            assert abs(dn.mean() - mean) <= 5 * math.sqrt(var / n) + 1e-9, electrons
            assert abs(dn.var(ddof=1) - var) <= 5 * var * math.sqrt(2 / n) + 1e-9, electrons

    def test_linear_regime_is_the_emva_model(self):
        sensor = SENSORS["mv12"]
        mean, var = pt.dn_moments(2000.0, sensor)
        assert mean == pytest.approx(0.25 * 2000 + 20, abs=1e-6)
        assert var == pytest.approx(0.25**2 * (36 + 2000) + 1 / 12, rel=2e-4)


class TestRecovery:
    """The measurement of 50 steps of 64 x 64 pixels finds the configured sensor (its parameters, not the
    analysis of anything) within k SE plus the method's own error: zero for K, QE and sigma_d (away from clipping,
    sigma_y.dark >= 1.5 DN keeps the 1/12 quantisation term exact to e^-(2 pi^2 1.5^2)), and for the saturation
    capacity the distance from the variance's peak to the capacity (:func:`saturation_model_error`). The SE are
    propagated from the model's variances (tests/sensor/helpers.py). k for 4 quantities x 3 sensors at a
    family-wise rate of 1 %."""

    K = k_factor(10**6, 12)

    @pytest.mark.parametrize("key", ["K", "QE", "sigma_d"])
    def test_within_derived_bounds(self, measured, key):
        name, sensor, got, se = measured
        conf = pt.configured(sensor)[key]
        assert got.valid(key), (name, key, got.invalid.get(key))
        assert abs(got[key] - conf) <= self.K * se[key], (name, key, got[key], conf, se[key])

    def test_saturation_capacity(self, measured):
        name, sensor, got, se = measured
        conf = pt.configured(sensor)["saturation_capacity"]
        below = conf - got["saturation_capacity"]
        bound = saturation_model_error(sensor, STEPS) + self.K * se["saturation_capacity"]
        assert -self.K * se["saturation_capacity"] <= below <= bound, (name, got["saturation_capacity"], conf, bound)

    def test_adc_saturates_first(self):
        conf = pt.configured(SENSORS["adc8"])
        assert conf["saturation_capacity"] == pytest.approx((255 - 8) / 0.05)


class TestSaturationStep:
    def test_an_early_noisy_step_does_not_win(self):
        """A short exposure with a noisy image (variance 3x the true peak) is not the saturation: argmax takes
        it, the standard's scan from the top does not."""
        variance = np.concatenate([np.linspace(1, 40, 41), [5.0, 0.2, 0.0, 0.0, 0.0]])
        variance[3] = 120.0
        assert pt.saturation_step(variance) == 40
        steps = len(variance)
        t = np.arange(1, steps + 1) * 1e-3
        mean = np.concatenate([np.linspace(10, 410, 41), [420, 425, 425, 425, 425]])
        data = pt.SeriesData(exposure_s=t, photons=t * 1e5, mean=mean + 20, variance=variance,
                             mean_dark=np.full(steps, 20.0), variance_dark=np.full(steps, 1.0), pixels=100)
        got = pt.analyse(data)
        assert got.saturation_step == 40
        assert got["saturation_photons"] == pytest.approx(1e5 * t[40])

    def test_plateau_and_descent(self):
        assert pt.saturation_step([1, 2, 3, 4, 3.5, 4.1, 2, 0]) == 5   # one lower step does not stop the scan
        assert pt.saturation_step([1, 2, 3, 4, 5]) == 4                # never saturated: the top step


class TestDarkCurrent:
    def test_measured_from_the_dark_mean_and_variance(self):
        """2e4 e-/s over exposures up to 22 ms: 433 dark electrons at the longest. Both slopes within k SE
        (2 quantities, family-wise 1 %) of the configured dark current; the method's error is zero (a linear
        mean and a linear variance in t, no clipping: the dark signal stays 30 sigma above 0 DN)."""
        sensor = Sensor(exposure_time=1e-3, quantum_efficiency=0.6, gain=0.25, dark_noise=6.0, full_well=10000,
                        bits=12, black_level=40, dark_current=2e4)
        got = pt.analyse(pt.simulate_series(RATE, SHAPE, sensor, STEPS, seed=5))
        se = standard_errors(expected_series(RATE, sensor, STEPS), sensor, SHAPE[0] * SHAPE[1])
        k = k_factor(10**6, 2)
        for key in ("dark_current_mean", "dark_current_variance"):
            assert got.valid(key), got.invalid.get(key)
            assert abs(got[key] - 2e4) <= k * se[key], (key, got[key], se[key])


class TestSpatial:
    def test_dsnu_and_prnu(self):
        sensor = Sensor(exposure_time=1e-3, quantum_efficiency=0.6, gain=0.25, dark_noise=6.0, full_well=10000,
                        bits=12, black_level=40, dsnu=4.0, prnu=0.01)
        got = pt.analyse(pt.simulate_series(RATE, (128, 128), sensor, 50, seed=3))
        # a spatial standard deviation over N = 16384 pixels has relative SE 1/sqrt(2N) (0.55 %); the DSNU's
        # estimate also carries the fixed pattern's own sample variance (the same order): 5 x 0.55 % x 2
        assert got["dsnu"] == pytest.approx(4.0, rel=0.055)
        assert got["prnu"] == pytest.approx(1.0, rel=0.055)


class TestInvalid:
    """Degenerate sensors: the results the measurement cannot stand behind are marked invalid, with the reason,
    instead of being reported as numbers."""

    BASE = dict(exposure_time=1e-3, quantum_efficiency=0.6, gain=0.25, dark_noise=6.0, full_well=10000, bits=12,
                black_level=40)

    def analyse(self, **change):
        return pt.analyse(pt.simulate_series(RATE, (32, 32), Sensor(**{**self.BASE, **change}), 50, seed=1))

    def test_one_bit(self):
        got = self.analyse(bits=1, black_level=0)
        assert not got.valid("K") and "clipped" in got.invalid["K"]

    def test_huge_gain(self):
        got = self.analyse(gain=100.0)
        assert not got.valid("K") and not got.valid("QE") and "clipped" in got.invalid["K"]

    def test_no_dark_noise(self):
        got = self.analyse(dark_noise=0.0)
        assert not got.valid("sigma_d") and "0.24 DN^2" in got.invalid["sigma_d"]
        assert not got.valid("prnu")             # configured 0: below what the pixels resolve, not NaN unexplained
        assert got.valid("K")

    def test_black_level_zero_clips_the_dark_signal(self):
        got = self.analyse(black_level=0)
        assert not got.valid("sigma_d") and "raise black_level" in got.invalid["sigma_d"]

    def test_tiny_full_well_is_marked_not_raised(self):
        got = self.analyse(full_well=1.0)
        assert not got.valid("K") and got.invalid["K"]
        assert all(not got.valid(k) for k in ("linearity_error_min", "QE"))

    def test_a_good_sensor_has_no_flags(self):
        got = self.analyse(dsnu=2.0, prnu=0.02, dark_current=1e4)
        assert got.invalid == {}


def tiny_scene(**sensor):
    """sensor_example6.toml on 8 x 8 pixels of the same pitch, 4 spp: the run is seconds."""
    raw = imf.load_scene(ROOT / "scenes" / "sensor_example6.toml").raw
    film = {"width": 0.0276, "height": 0.0276, "pixels": [8, 8]}
    return imf.load_scene({**raw, "camera": {**raw["camera"], "film": film}, "render": {**raw["render"], "spp": 4},
                           "sensor": {**raw["sensor"], **sensor}})


@pytest.fixture
def placeholder_figures(monkeypatch):
    """The run's three figures as empty files of the same names: for tests of the folder (reruns, --force),
    which drawing them (5 of a tiny run's 7 s) does not change. ``first_run`` draws them."""
    from imageform.figures import sensor as sensor_figures

    def placeholders(data, results, folder):
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        paths = [folder / f"{stem}.{ext}" for stem in ("photon_transfer", "snr", "linearity") for ext in ("png", "pdf")]
        for path in paths:
            path.write_bytes(b"")
        return [str(path) for path in paths]

    monkeypatch.setattr(sensor_figures, "photon_transfer_figures", placeholders)


@pytest.fixture(scope="module")
def first_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("emva") / "run"
    report = emva_run.run(tiny_scene(), folder, steps=60, progress=None)
    return folder, report


class TestCommand:
    def test_writes_descriptor_images_and_report(self, first_run):
        folder, report = first_run
        lines = (folder / "EMVA1288descriptor.txt").read_text().splitlines()
        assert lines[0] == "v 4.0" and lines[1] == "n 12 8 8"
        images = [line.split(" ", 1)[1] for line in lines if line.startswith("i ")]
        assert len(images) == 60 * 4 + 2 * pt.SPATIAL_FRAMES and all((folder / p).is_file() for p in images)
        assert sum(line.startswith("b ") for line in lines) == 61 and sum(line.startswith("d ") for line in lines) == 61
        data = json.loads((folder / "report.json").read_text())
        assert data["generator"] == "imageform emva1288"
        for key in ("K", "QE", "sigma_d", "saturation_capacity", "SNR_max", "dynamic_range", "linearity_error_min",
                    "linearity_error_max", "dark_current_mean", "dark_current_variance", "dsnu", "prnu"):
            row = data["measured"][key]
            assert {"value", "symbol", "unit", "section", "valid", "reason"} <= set(row), key
        assert data["measured"]["K"]["unit"] == "DN/e-" and data["measured"]["dsnu"]["section"] == "spatial"
        assert set(data["fit_ranges"]) == {"sensitivity", "linearity", "dark"}
        assert {Path(p).stem for p in data["figures"]} >= {"photon_transfer", "snr", "linearity"}
        on_disk = {str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file()}
        assert on_disk == set(data["files"])                      # the manifest is the folder
        assert "## sensitivity" in (folder / "report.md").read_text()
        assert not [p for p in folder.parent.iterdir() if p.name.startswith(".")]   # no staging left
        from imageform._atomic import default_folder_mode
        assert folder.stat().st_mode & 0o777 == default_folder_mode()           # not mkdtemp's 0700

    def test_foreign_descriptor_and_image_are_not_replaced(self, tmp_path):
        """A foreign EMVA1288descriptor.txt or a colliding image needs --force."""
        for name in ("EMVA1288descriptor.txt", "images/step000_bright_00.tif"):
            folder = tmp_path / name.replace("/", "_")
            (folder / name).parent.mkdir(parents=True)
            (folder / name).write_text("someone else's\n")
            with pytest.raises(ValueError, match="not written by imageform"):
                emva_run.run(tiny_scene(), folder, steps=50, progress=None)
            assert (folder / name).read_text() == "someone else's\n"

    def test_interrupted_rerun_keeps_the_previous_run_whole(self, first_run, monkeypatch, tmp_path):
        """A rerun that fails part-way through the images leaves the previous run as it was."""
        import shutil

        from imageform.sensor import rawfile

        folder = tmp_path / "run"
        shutil.copytree(first_run[0], folder)
        before = {p: p.read_bytes() for p in folder.rglob("*") if p.is_file()}
        written = []
        original = rawfile.write_raw

        def failing(path, planes, text=None):
            if len(written) == 30:
                raise OSError("disk full (simulated)")
            written.append(path)
            return original(path, planes, text)

        monkeypatch.setattr(pt, "write_raw", failing)          # the series writes its images through it
        with pytest.raises(OSError, match="simulated"):
            emva_run.run(tiny_scene(), folder, steps=50, seed=9, progress=None)
        after = {p: p.read_bytes() for p in folder.rglob("*") if p.is_file()}
        assert after == before
        assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]          # no staging folder left

    def test_rerun_with_fewer_steps_leaves_no_stale_image(self, first_run, tmp_path, placeholder_figures):
        import shutil

        folder = tmp_path / "run"
        shutil.copytree(first_run[0], folder)
        (folder / "notes.txt").write_text("mine\n")              # a file of the user's beside the run is kept
        emva_run.run(tiny_scene(), folder, steps=50, progress=None)
        images = sorted(p.name for p in (folder / "images").iterdir())
        assert len(images) == 50 * 4 + 2 * pt.SPATIAL_FRAMES and "step059_dark_01.tif" not in images
        listed = {line.split(" ", 1)[1] for line in (folder / "EMVA1288descriptor.txt").read_text().splitlines()
                  if line.startswith("i ")}
        assert listed == {f"images/{n}" for n in images}
        assert (folder / "notes.txt").read_text() == "mine\n"

    def test_memory_and_disk_are_estimated_before_work(self, tmp_path, monkeypatch):
        """The series' own memory (SERIES_BYTES_PER_PIXEL, measured) and disk, before any work."""
        calls = []
        monkeypatch.setattr(emva_run, "render", lambda *a, **k: calls.append(1))
        monkeypatch.setattr(emva_run, "available_memory", lambda: 1e3)
        with pytest.raises(ValueError, match=r"needs about .* GB of memory \(150 B per pixel\)"):
            emva_run.run(tiny_scene(), tmp_path / "m", steps=50, progress=None)
        monkeypatch.setattr(emva_run, "available_memory", lambda: 1e12)
        free = pt.series_disk((8, 8), 50) - 1
        monkeypatch.setattr(emva_run.shutil, "disk_usage", lambda _p: type("U", (), {"free": free})())
        with pytest.raises(ValueError, match="the series writes about"):
            emva_run.run(tiny_scene(), tmp_path / "d", steps=50, progress=None)
        assert calls == [] and list(tmp_path.iterdir()) == []

    def test_disk_estimate_is_what_is_written(self, first_run):
        folder, _ = first_run
        images = sum(p.stat().st_size for p in (folder / "images").iterdir())
        estimate = pt.series_disk((8, 8), 60) - 1e6
        assert images <= estimate <= 2 * images + 1e6

    def test_black_level_at_the_adc_maximum_names_the_black_level(self, tmp_path):
        """The message names sensor.black_level, the key the user gave (not sensor.exposure_time)."""
        with pytest.raises(ValueError, match=r"^sensor.black_level = 4095\.0 is out of range for EMVA 1288"):
            emva_run.run(tiny_scene(black_level=4095), tmp_path / "o", steps=50, progress=None)
        assert not (tmp_path / "o").exists()

    def test_dark_current_beyond_the_poisson_limit_is_refused_at_load(self):
        """Refused before any work, with the valid range."""
        with pytest.raises(imf.SceneError, match=r"sensor.dark_current = 1e\+30 is out of range: .* must be <= "):
            tiny_scene(dark_current=1e30)

    def test_dark_current_that_fills_the_well_is_refused_before_images(self, tmp_path):
        with pytest.raises(ValueError, match="sensor.dark_current = 1e\\+09 e-/s is out of range for EMVA 1288"):
            emva_run.run(tiny_scene(dark_current=1e9), tmp_path / "o", steps=50, progress=None)
        assert not (tmp_path / "o").exists()

    @pytest.mark.parametrize("args, match", [(["--steps", "10"], "steps = 10 is out of range"),
                                             ([], "no \\[sensor\\] table")])
    def test_bad_input(self, tmp_path, args, match):
        scene = ROOT / "scenes" / ("sensor_example6.toml" if args else "example6.toml")
        result = subprocess.run([sys.executable, "-m", "imageform", "emva1288", str(scene), "-o", str(tmp_path / "o"),
                                 *args], capture_output=True, text=True)
        assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1
        assert re.search(match, result.stderr), result.stderr
        assert not (tmp_path / "o").exists() or not any((tmp_path / "o").iterdir())


def _reference_or_skip():
    try:
        return reference_python()
    except subprocess.CalledProcessError as error:
        pytest.skip(f"the reference implementation could not be installed (pip could not reach an index): {error}")


def test_reference_implementation_agrees_small(tmp_path):
    """Fast tier: 32 x 32 pixels, 50 steps, with DSNU, PRNU and dark current; the reference implementation reads
    imageform's descriptor and images and finds the same values, to the descriptor's printed precision (photons to
    1e-6)."""
    _reference_or_skip()
    sensor = Sensor(exposure_time=1e-3, quantum_efficiency=0.6, gain=0.25, dark_noise=6.0, full_well=10000, bits=12,
                    black_level=40, dsnu=3.0, prnu=0.02, dark_current=2e4)
    data, _ = pt.write_series(tmp_path, RATE, (32, 32), sensor, 50, seed=4)
    ours = pt.analyse(data)
    theirs = reference_results(tmp_path / "EMVA1288descriptor.txt")
    assert theirs["saturation_step"] == ours.saturation_step
    for key in ("K", "QE", "sigma_d", "saturation_capacity", "SNR_max", "dynamic_range", "dsnu", "prnu",
                "dark_current_mean", "dark_current_variance", "linearity_error_min", "linearity_error_max"):
        assert theirs[key] == pytest.approx(ours[key], rel=1e-6, abs=1e-9), (key, theirs[key], ours[key])


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(SENSORS))
def test_reference_implementation_agrees(tmp_path, name):
    _reference_or_skip()
    data, _ = pt.write_series(tmp_path, RATE, SHAPE, SENSORS[name], 50, seed=4)
    ours = pt.analyse(data)
    theirs = reference_results(tmp_path / "EMVA1288descriptor.txt")
    # same images, same procedure: agreement to the descriptor's printed precision (photons to 1e-6)
    for key in ("K", "QE", "sigma_d", "saturation_capacity", "SNR_max", "dynamic_range", "dsnu"):
        assert theirs[key] == pytest.approx(ours[key], rel=1e-6), (name, key, theirs[key], ours[key])


def test_cli_refuses_a_foreign_descriptor_before_rendering(tmp_path):
    folder = tmp_path / "o"
    folder.mkdir()
    (folder / "EMVA1288descriptor.txt").write_text("v 4.0\n")
    scene = str(ROOT / "scenes" / "sensor_example6.toml")
    result = subprocess.run([sys.executable, "-m", "imageform", "emva1288", scene, "-o", str(folder)],
                            capture_output=True, text=True)
    assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1, result.stderr
    assert "EMVA1288descriptor.txt' exists and was not written by imageform" in result.stderr
    assert "--force" in result.stderr
    assert sorted(p.name for p in folder.iterdir()) == ["EMVA1288descriptor.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o"]


def test_force_replaces_a_foreign_entry_and_keeps_the_rest(tmp_path, placeholder_figures):
    folder = tmp_path / "o"
    (folder / "images").mkdir(parents=True)
    (folder / "EMVA1288descriptor.txt").write_text("v 4.0\n")
    (folder / "images" / "old.tif").write_text("x\n")
    with pytest.raises(ValueError, match="EMVA1288descriptor.txt' exists and was not written by imageform"):
        emva_run.run(tiny_scene(), folder, steps=50, progress=None, force=False)
    (folder / "EMVA1288descriptor.txt").unlink()
    with pytest.raises(ValueError, match="old.tif' exists and was not written by imageform"):
        emva_run.run(tiny_scene(), folder, steps=50, progress=None)
    (folder / "mine.txt").write_text("kept\n")
    emva_run.run(tiny_scene(), folder, steps=50, progress=None, force=True)
    assert (folder / "mine.txt").read_text() == "kept\n"
    assert not (folder / "images" / "old.tif").exists()
    assert json.loads((folder / "report.json").read_text())["generator"] == "imageform emva1288"
