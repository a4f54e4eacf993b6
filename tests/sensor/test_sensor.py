"""The sensor model (EMVA 1288 linear camera): validation, noise statistics, mosaics, raw files, renders."""

import math
from pathlib import Path

import numpy as np
import pytest

import imageform as imf
from imageform import sensor as sm
from imageform.image import Image
from imageform.sensor import model as sensor_model
from imageform.sensor.emva1288 import dn_moments
from imageform.sensor.rawfile import read_raw, write_raw
from imageform.validate.bounds import k_factor

ROOT = Path(__file__).resolve().parents[2]
SCENE = str(ROOT / "scenes" / "sensor_example6.toml")
BASE = dict(exposure_time=1e-3, quantum_efficiency=0.6, gain=0.25, dark_noise=6.0, full_well=10000, bits=12,
            black_level=40)


def uniform_image(value, shape=(128, 128), channels=("Y",), pitch_mm=0.005):
    h, w = shape
    data = np.full(shape + ((len(channels),) if len(channels) > 1 else ()), value, np.float32)
    u = (np.arange(w) + 0.5) * pitch_mm
    v = -(np.arange(h) + 0.5) * pitch_mm
    return Image(data, channels, u, v, {"imageform:quantity": "illuminance"})


class TestSensor:
    @pytest.mark.parametrize("key, value, match", [
        ("gain", -1.0, "sensor.gain = -1.0 is out of range: must be > 0"),
        ("gain", float("nan"), "sensor.gain = nan"),
        ("dark_noise", -0.1, "sensor.dark_noise"),
        ("quantum_efficiency", 1.2, "sensor.quantum_efficiency = 1.2 is out of range"),
        ("quantum_efficiency", [[500, 0.5], [400, 0.6]], "wavelengths must increase"),
        ("quantum_efficiency", [[400, 0.5], [500, 1.5]], r"quantum_efficiency\[1\]\[1\]"),
        ("bits", 17, "sensor.bits = 17 is out of range"),
        ("bits", 0, "sensor.bits"),
        ("bits", 8.5, "must be an integer"),
        ("black_level", 5000, "sensor.black_level = 5000 is out of range: must be <= 4095"),
        ("exposure_time", 0.0, "sensor.exposure_time"),
        ("cfa", "RGBW", "sensor.cfa = 'RGBW' is invalid"),
        ("full_well", float("inf"), "must be finite")])
    def test_invalid(self, key, value, match):
        with pytest.raises(ValueError, match=match):
            sm.Sensor(**{**BASE, key: value})

    def test_scene_table_errors_name_the_key(self):
        scene = {"camera": {"type": "pinhole", "aperture_diameter": 0.5, "image_distance": 50,
                            "film": {"width": 1, "height": 1, "pixels": [4, 4]}},
                 "objects": [{"type": "plane", "center": [0, 0, 500], "size": [100, 100], "luminance": 1}]}
        with pytest.raises(imf.SceneError, match="sensor.gain is missing"):
            imf.load_scene({**scene, "sensor": {"exposure_time": 1, "quantum_efficiency": 0.5, "dark_noise": 2}})
        with pytest.raises(imf.SceneError, match="sensor.colour is not a valid key"):
            imf.load_scene({**scene, "sensor": {**{k: 1 for k in ("exposure_time", "gain", "dark_noise")},
                                                "quantum_efficiency": 0.5, "colour": 1}})
        with pytest.raises(imf.SceneError, match="render.white = 'Z9' is invalid"):
            imf.load_scene({**scene, "render": {"white": "Z9"}})

    def test_quantum_efficiency_table_weighted_by_the_white(self):
        flat = sm.Sensor(**{**BASE, "quantum_efficiency": [[360, 0.5], [830, 0.5]]})
        assert flat.effective_quantum_efficiency == pytest.approx(0.5, rel=1e-12)
        # a table that is 0.8 at 360 nm falling linearly to 0 at 830 nm, under equal-energy light: the photon-
        # weighted mean of 0.8 (830 - l)/470 with weight l is 0.8 (830 x 595 - (830^3 - 360^3)/3/470...)
        ramp = sm.Sensor(**{**BASE, "quantum_efficiency": [[360, 0.8], [830, 0.0]]})
        lam = np.linspace(360, 830, 100001)
        expected = np.trapezoid(0.8 * (830 - lam) / 470 * lam, lam) / np.trapezoid(lam, lam)
        assert ramp.effective_quantum_efficiency == pytest.approx(expected, rel=1e-5)


class TestExpose:
    def test_same_seed_same_dn(self):
        image = uniform_image(10.0)
        s = sm.Sensor(**BASE, prnu=0.01, dsnu=2.0)
        a, b = sm.expose(image, s, seed=3)["DN"], sm.expose(image, s, seed=3)["DN"]
        assert np.array_equal(a, b)
        assert not np.array_equal(a, sm.expose(image, s, seed=3, frame=1)["DN"])
        assert a.dtype == np.float32 and np.all(a == np.rint(a))

    def test_independent_of_the_thread_count(self, monkeypatch):
        import os

        s = sm.Sensor(**BASE, prnu=0.01, dsnu=2.0)
        image = uniform_image(10.0, (600, 40))          # three blocks of rows
        many = sm.expose(image, s, seed=9)["DN"]
        sensor_model._PATTERNS.clear()
        monkeypatch.setattr(os, "cpu_count", lambda: 1)
        assert np.array_equal(sm.expose(image, s, seed=9)["DN"], many)

    def test_fixed_patterns_are_fixed_per_seed(self):
        s = sm.Sensor(**{**BASE, "dark_noise": 0.0}, dsnu=5.0)
        dark = uniform_image(0.0)
        frames = [sm.expose(dark, s, seed=1, frame=f)["DN"] for f in range(2)]
        assert np.array_equal(*frames)            # no temporal noise: the DSNU pattern alone, frame after frame
        assert not np.array_equal(frames[0], sm.expose(dark, s, seed=2)["DN"])

    def test_photon_noise_variance(self):
        """DN variance of a uniformly lit film = K^2 sigma_d^2 + K (mu_y - mu_dark) + 1/12, within k SE.

        128 x 128 pixels of one frame; the variance of a sample variance of N near-normal values is
        2 sigma^4 / (N - 1); k for 3 levels at a family-wise rate of 1 % (normal: 30 batches stand in)."""
        s = sm.Sensor(**BASE)
        dark = sm.expose(uniform_image(0.0), s, seed=5)["DN"].astype(float)
        k = k_factor(10**6, 3)
        for lux in (2.0, 8.0, 20.0):
            dn = sm.expose(uniform_image(lux), s, seed=5, frame=1)["DN"].astype(float)
            expected = s.gain**2 * s.dark_noise**2 + s.gain * (dn.mean() - dark.mean()) + 1 / 12
            se = expected * math.sqrt(2 / (dn.size - 1))
            assert abs(dn.var(ddof=1) - expected) <= k * se, (lux, dn.var(ddof=1), expected, se)

    def test_mean_dn_is_the_model(self):
        s = sm.Sensor(**BASE, dark_current=2000.0)
        image = uniform_image(10.0)
        dn = sm.expose(image, s, seed=1)["DN"].astype(float)
        photons = sm.photons_per_pixel(10.0, "illuminance", (0.005e-3) ** 2, s)
        mean, variance = dn_moments(s.effective_quantum_efficiency * photons, s)
        assert mean == pytest.approx(float(sm.mean_dn(photons, s)), abs=0.02)   # exact model vs linear
        assert abs(dn.mean() - mean) <= 4 * math.sqrt(variance / dn.size)

    def test_saturates_at_the_full_well_or_the_adc(self):
        well = sm.Sensor(**BASE)
        bright = uniform_image(1e4)
        assert np.all(sm.expose(bright, well)["DN"] == np.rint(well.gain * well.full_well + well.black_level))
        adc = sm.Sensor(**{**BASE, "bits": 8, "black_level": 4})
        assert np.all(sm.expose(bright, adc)["DN"] == 255)

    def test_mosaic(self):
        s = sm.Sensor(**{**BASE, "dark_noise": 0.0, "cfa": "RGGB"})
        image = uniform_image(0.0, (4, 4), ("R", "G", "B", "Y"))
        image.data[..., 0], image.data[..., 1], image.data[..., 2] = 1.0, 2.0, 4.0
        dn = sm.expose(image, s)["DN"]
        plain = sm.Sensor(**{**BASE, "dark_noise": 0.0})
        level = {c: float(sm.mean_dn(sm.photons_per_pixel(v, "illuminance", (0.005e-3) ** 2, plain), plain))
                 for c, v in zip("RGB", (1, 2, 4), strict=True)}
        assert dn.shape == (4, 4)
        # the DN noise is K sqrt(electrons): 5 of it
        for (i, j), c in (((0, 0), "R"), ((0, 1), "G"), ((1, 0), "G"), ((1, 1), "B")):
            assert abs(dn[i, j] - level[c]) < 5 * math.sqrt(plain.gain * (level[c] - plain.black_level)), (c, dn[i, j])
        assert sm.cfa_channels("GBRG", (2, 2)).tolist() == [[1, 2], [0, 1]]

    def test_colour_without_mosaic_and_mono_refusal(self):
        s = sm.Sensor(**BASE)
        out = sm.expose(uniform_image(1.0, (4, 4), ("R", "G", "B", "Y")), s)
        assert set(out) == {"DN.R", "DN.G", "DN.B"}
        with pytest.raises(ValueError, match="sensor.cfa = 'RGGB' needs a colour image"):
            sm.expose(uniform_image(1.0), sm.Sensor(**BASE, cfa="RGGB"))

    @pytest.mark.parametrize("value", [-1.0, float("nan")])
    def test_invalid_image(self, value):
        with pytest.raises(ValueError, match="finite and >= 0"):
            sm.expose(uniform_image(value), sm.Sensor(**BASE))

    def test_invalid_seed(self):
        with pytest.raises(ValueError, match="seed = -1"):
            sm.expose(uniform_image(1.0), sm.Sensor(**BASE), seed=-1)


class TestRawFiles:
    @pytest.mark.parametrize("suffix", [".png", ".tiff"])
    @pytest.mark.parametrize("shape", [(6, 5), (6, 5, 3)])
    def test_round_trip_exact_and_opencv(self, tmp_path, suffix, shape):
        """Grey and 16-bit RGB, PNG and TIFF: read back exactly (the full 16-bit range, 4084 included, which the
        Pillow reader returned as 15), and OpenCV reads the same numbers (colour in its B, G, R order)."""
        import cv2

        dn = np.random.default_rng(0).integers(0, 65536, shape).astype(np.float32)
        dn.flat[0], dn.flat[1] = 4084, 65535
        path = write_raw(tmp_path / f"r{suffix}", dn)
        back = read_raw(path)
        assert back.dtype == np.uint16 and back.shape == shape and np.array_equal(back, dn)
        other = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        assert other.dtype == np.uint16
        assert np.array_equal(other[..., ::-1] if len(shape) == 3 else other, dn)

    def test_png_goes_through_the_one_encoder(self, tmp_path):
        """The raw PNG is the project's one PNG encoder's file (``image.png_bytes``), text chunks included."""
        from imageform.image import png_bytes
        from imageform.sensor import rawfile

        dn = np.arange(30, dtype=np.uint16).reshape(2, 5, 3) * 2000
        path = write_raw(tmp_path / "r.png", dn, {"imageform:quantity": "DN"})
        assert path.read_bytes() == png_bytes(dn, {"imageform:quantity": "DN"})
        assert not hasattr(rawfile, "png16")

    def test_rgb_tiff_is_a_baseline_rgb_tiff(self, tmp_path):
        import tifffile

        path = write_raw(tmp_path / "r.tif", np.zeros((4, 3, 3)))
        with tifffile.TiffFile(path) as tif:
            page = tif.pages[0]
            assert page.photometric == tifffile.PHOTOMETRIC.RGB and page.bitspersample == 16
            assert page.samplesperpixel == 3

    def test_refuses_what_it_cannot_store(self, tmp_path):
        with pytest.raises(ValueError, match="integers in"):
            write_raw(tmp_path / "r.png", np.full((2, 2), 70000.0))
        with pytest.raises(ValueError, match=r"shape \(2, 2, 4\) cannot be stored"):
            write_raw(tmp_path / "r.tiff", np.zeros((2, 2, 4)))
        with pytest.raises(ValueError, match="must end in"):
            write_raw(tmp_path / "r.jpg", np.zeros((2, 2)))
        assert list(tmp_path.iterdir()) == []


class TestVarianceModel:
    def test_dn_variance_against_many_pixels(self):
        """The spatial DN variance of one frame of 256 x 256 uniformly lit pixels with PRNU, DSNU and a dark current
        five times the photo-signal: ``dn_variance(spatial=True)`` against the sample variance, within k SE (the
        variance of a sample variance of N near-normal values is 2 sigma^4 / (N - 1); k for 2 checks at a
        family-wise rate of 1 %). Model error: the Poisson charge's excess kurtosis 1/mu adds mu^-1 sigma^4 / N to
        that variance (below 0.1 % of it here), and the max(1 + prnu P, 0) clip is 25 sigma away: both neglected.
        PRNU applied to the dark charge too (a wrong model) would add K^2 prnu^2 (2 mu_e mu_d + mu_d^2): 30 SE here."""
        s = sm.Sensor(exposure_time=1.0, quantum_efficiency=1.0, gain=0.5, dark_noise=4.0, dark_current=5000.0,
                      full_well=1e6, bits=16, black_level=100, prnu=0.04, dsnu=3.0)
        mu_e = 1000.0
        k = k_factor(10**6, 2)
        dn = sensor_model.digitise(np.full((256, 256), mu_e), s, seed=4, frame=0).astype(float)
        n = dn.size
        expected = float(sm.dn_variance(mu_e, s, spatial=True))
        assert abs(dn.var(ddof=1) - expected) <= k * expected * math.sqrt(2 / (n - 1)), (dn.var(ddof=1), expected)
        # temporal: the difference of two frames (same fixed patterns) has twice the temporal variance
        other = sensor_model.digitise(np.full((256, 256), mu_e), s, seed=4, frame=1).astype(float)
        temporal = float(sm.dn_variance(mu_e, s))
        assert abs(np.var(dn - other, ddof=1) / 2 - temporal) <= k * temporal * math.sqrt(2 / (n - 1))

    def test_electrons_per_pixel_is_eta_times_photons(self):
        s = sm.Sensor(**{**BASE, "quantum_efficiency": [[400, 0.2], [700, 0.8]]})
        photons = sm.photons_per_pixel(12.0, "illuminance", 1e-11, s)
        electrons = sm.electrons_per_pixel(12.0, "illuminance", 1e-11, s)
        assert electrons == pytest.approx(s.effective_quantum_efficiency * photons, rel=1e-12)
        dn = sm.expose(uniform_image(12.0, (64, 64), pitch_mm=math.sqrt(1e-11) * 1e3), s, seed=1)["DN"]
        mean, variance = dn_moments(float(electrons), s)
        assert abs(dn.mean() - mean) <= 5 * math.sqrt(variance / dn.size)


class TestPoissonLimit:
    def test_the_limit_is_numpy_s(self):
        """MAX_MEAN_ELECTRONS is the largest mean numpy's Poisson sampler takes: it draws there and refuses 1 %
        above."""
        rng = np.random.default_rng(0)
        assert rng.poisson(sm.MAX_MEAN_ELECTRONS) > 0
        with pytest.raises(ValueError, match="lam value too large"):
            rng.poisson(sm.MAX_MEAN_ELECTRONS * 1.01)

    def test_dark_charge_refused_when_made(self):
        with pytest.raises(ValueError, match=r"sensor.dark_current = 1e\+30 is out of range: .* must be <= 9.2"):
            sm.Sensor(**BASE, dark_current=1e30)

    def test_exposure_refused_before_any_noise(self, monkeypatch):
        """``expose`` with 1e20 s names the exposure time and the longest that fits."""
        drawn = []
        monkeypatch.setattr(sensor_model, "_digitise_block", lambda *a: drawn.append(1))
        s = sm.Sensor(**{**BASE, "exposure_time": 1e20})
        with pytest.raises(ValueError, match=r"sensor.exposure_time = 1e\+20 s is out of range .* must be <= "):
            sm.expose(uniform_image(10.0), s)
        assert drawn == []


class TestRenderWithSensor:
    def test_scene_renders_dn_and_raw(self, tmp_path, cli_in_process):
        out = tmp_path / "s.exr"
        result = cli_in_process("render", SCENE, "-o", out, "--spp", "64", "--raw", tmp_path / "s.tiff")
        assert result.returncode == 0, result.stderr
        assert "Monte Carlo noise" in result.stderr          # 64 spp is too few: the warning says so
        image = imf.read_exr(out)
        assert image.channels == ("Y", "DN")
        assert np.array_equal(read_raw(tmp_path / "s.tiff"), image.channel("DN"))
        assert "imageform:sensor" in image.metadata

    def test_raw_tiff_holds_three_channels(self, tmp_path, cli_in_process):
        """A colour render without a mosaic writes its DN.R, DN.G, DN.B as a 16-bit RGB TIFF (it was refused)."""
        out = tmp_path / "s.exr"
        result = cli_in_process("render", SCENE, "-o", out, "--variant", "llvm_ad_rgb", "--spp", "4", "--raw",
                                tmp_path / "s.tiff")
        assert result.returncode == 0, result.stderr
        image = imf.read_exr(out)
        planes = np.stack([image.channel(c) for c in ("DN.R", "DN.G", "DN.B")], axis=-1)
        assert np.array_equal(read_raw(tmp_path / "s.tiff"), planes)

    def test_raw_is_checked_before_rendering(self, tmp_path):
        import subprocess
        import sys

        foreign = tmp_path / "s.tiff"
        foreign.write_text("not mine\n")
        result = subprocess.run([sys.executable, "-m", "imageform", "render", SCENE,
                                 "-o", str(tmp_path / "s.exr"), "--raw", str(foreign)], capture_output=True, text=True)
        assert result.returncode == 2 and "--raw" in result.stderr and "not written by imageform" in result.stderr
        assert sorted(p.name for p in tmp_path.iterdir()) == ["s.tiff"] and foreign.read_text() == "not mine\n"

    def test_enough_samples_no_warning(self, recwarn):
        image = imf.render(ROOT / "scenes" / "sensor_example6.toml", spp=1024)
        assert image.info["monte_carlo_over_photon_noise"] < sm.MC_NOISE_FRACTION
        assert not [w for w in recwarn if "Monte Carlo" in str(w.message)]

    def test_cfa_in_a_mono_variant(self):
        scene = imf.load_scene(ROOT / "scenes" / "sensor_example6.toml").raw
        scene = {**scene, "sensor": {**scene["sensor"], "cfa": "RGGB"}, "render": {**scene["render"],
                                                                                 "variant": "llvm_ad_mono"}}
        with pytest.raises(ValueError, match="sensor.cfa = 'RGGB' needs a colour variant"):
            imf.render(scene, spp=2)
