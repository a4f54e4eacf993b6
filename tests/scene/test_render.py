"""Rendering scene files: every scene renders, determinism, interruption, photometry, patterns."""

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import imageform as imf
from imageform.optics import illuminance
from imageform.scene.render import MAX_SAMPLES_PER_PASS, pass_plan, resolve_integrator

ROOT = Path(__file__).resolve().parents[2]
SCENES = sorted((ROOT / "scenes").glob("*.toml"))


@pytest.fixture(scope="module")
def mono_variant():
    from imageform.variants import select_variant

    return select_variant("mono")


@pytest.fixture
def coarse_textures(monkeypatch):
    """Pattern textures of 256 texels on the longer side instead of TEXTURE_TEXELS (2048): a pattern's
    texture costs 16 x 2048^2 evaluations (5 s for a Siemens star), and the assertions here are of regions
    many texels wide. The full resolution stays covered by the slanted edge and the CLI determinism test."""
    from imageform.scene import builders

    monkeypatch.setattr(builders, "TEXTURE_TEXELS", 256)


class TestEveryScene:
    @pytest.mark.parametrize("path", SCENES, ids=[p.stem for p in SCENES])
    def test_renders_at_low_spp(self, path, mono_variant, coarse_textures):
        scene = imf.load_scene(path)
        image = imf.render(scene, spp=2, seed=1)
        w, h = scene.camera.model.film.pixels
        expected = ("Y",) if scene.sensor is None else ("Y", "DN")
        if scene.sensor is not None and scene.sensor.sensitivity is not None:     # a colour sensor
            expected = ("S.R", "S.G", "S.B", "Y", "DN")
        assert image.data.shape[:2] == (h, w) and image.channels == expected
        assert np.all(np.isfinite(image.data)) and image.channel("Y").max() > 0
        assert image.metadata["imageform:units"] == "lux"


class TestDeterminism:
    def test_cli_same_file_and_seed_bit_identical(self, tmp_path, mono_variant):
        cmd = [sys.executable, "-m", "imageform", "render", str(ROOT / "scenes" / "example2.toml"), "--spp", "4"]
        for name in ("a", "b"):
            subprocess.run(cmd + ["-o", str(tmp_path / f"{name}.exr")], check=True, capture_output=True)
        a, b = (tmp_path / "a.exr").read_bytes(), (tmp_path / "b.exr").read_bytes()
        assert a == b
        assert (tmp_path / "a.json").is_file()

    def test_passes_do_not_change_statistics_of_determinism(self, mono_variant):
        scene = imf.load_scene(ROOT / "scenes" / "example5_lens.toml")
        a = imf.render(scene, spp=8, seed=3).data
        b = imf.render(scene, spp=8, seed=3).data
        assert np.array_equal(a, b)

    def test_pass_plan(self):
        assert pass_plan(1000, 10, 4000) == [4, 4, 2]
        plan = pass_plan(4096 * 4096, 1024)
        assert sum(plan) == 1024 and max(plan) * 4096 * 4096 <= MAX_SAMPLES_PER_PASS
        assert pass_plan(1024 * 1024, 128) == [128]   # the benchmark scene: one pass
        assert pass_plan(10, 5, 4, sampler="multijitter") == [1] * 5


class TestIntegratorRule:
    def test_points_use_light_tracing(self):
        assert resolve_integrator(imf.load_scene(ROOT / "scenes" / "example3.toml")) == "ptracer"

    def test_uniform_light_uses_camera_tracing(self):
        assert resolve_integrator(imf.load_scene(ROOT / "scenes" / "example6.toml")) == "path"

    def test_explicit(self):
        assert resolve_integrator(imf.load_scene(ROOT / "scenes" / "example3.toml"), "path") == "path"


class TestPatterns:
    def test_checker_corner_at_centre(self, mono_variant):
        scene = imf.load_scene(ROOT / "scenes" / "example2.toml")
        image = imf.render(scene, spp=16)
        u, v = image.u, image.v
        uu, vv = np.meshgrid(u, v)
        side = 5 / 3  # mm: 5 mm squares at |M| = 1/3
        first = (uu > 0.2 * side) & (uu < 0.8 * side) & (vv > 0.2 * side) & (vv < 0.8 * side)
        second = (uu < -0.2 * side) & (uu > -0.8 * side) & (vv > 0.2 * side) & (vv < 0.8 * side)
        assert image.data[first].mean() > 5 * image.data[second].mean()  # the square right-up of the centre is high


class TestPhotometry:
    """rho = 0.5 under 1000 lux has luminance 500/pi, and Example 6's film illuminance comes out of
    every variant alike (k = 5 SE over 4 seeds, model error: pixel averaging of the view factor, < 1e-4)."""

    VARIANTS = ["mono", "llvm_ad_rgb", "llvm_ad_spectral"]

    @pytest.mark.parametrize("variant", VARIANTS)
    def test_example6_every_variant(self, variant, mono_variant):
        from imageform.variants import probe_report

        if variant != "mono" and not probe_report("rgb" if variant.endswith("rgb") else "spectral")[variant][0]:
            pytest.skip(f"{variant} does not work here")
        scene = imf.load_scene(ROOT / "scenes" / "example6.toml")
        chosen = None if variant == "mono" else variant
        means = []
        for seed in range(4):
            image = imf.render(scene, spp=16, seed=seed, variant=chosen)
            y = image.channel("Y")
            means.append(y[28:36, 28:36].mean())
            if variant != "mono":
                assert image.channels == ("R", "G", "B", "Y")
        mean, se = np.mean(means), np.std(means, ddof=1) / 2
        model = scene.camera.model
        lum = 500 / math.pi
        expected = illuminance.film_illuminance_exact(lum, model.aperture_diameter, model.image_distance)
        assert abs(mean - expected) <= 5 * se + 1e-4 * expected, (mean, expected, se)

    def test_variants_agree_to_1e4(self, mono_variant):
        """mono, rgb and spectral give the same lux to 1e-4, with the power to see 1e-4.

        Example 6, 6 seeds x 256 spp, the central 32 x 32 pixels. Each variant's mean has an SE from
        its 6 seeds; the difference of two is judged at k(t_5, 2 comparisons, family rate 1 %) SE and
        the test first asserts that this bound is below 1e-4 of the value (else it could not see
        the 0.1 % bias that Mitsuba's spectral film had)."""
        from imageform.validate.bounds import k_factor
        from imageform.variants import probe_report

        scene = imf.load_scene(ROOT / "scenes" / "example6.toml")
        means = {}
        for variant in ("llvm_ad_mono", "llvm_ad_rgb", "llvm_ad_spectral"):
            kind = variant.rsplit("_", 1)[1]
            if not probe_report(kind)[variant][0]:
                pytest.skip(f"{variant} does not work here")
            values = [imf.render(scene, spp=256, seed=100 + s, variant=variant).channel("Y")[16:48, 16:48].mean()
                      for s in range(6)]
            means[variant] = (np.mean(values), np.std(values, ddof=1) / math.sqrt(len(values)))
        k = k_factor(6, 2)
        mono, mono_se = means["llvm_ad_mono"]
        for variant in ("llvm_ad_rgb", "llvm_ad_spectral"):
            value, se = means[variant]
            bound = k * math.hypot(se, mono_se)
            assert bound < 1e-4 * mono, (variant, bound / mono)
            assert abs(value - mono) <= bound, (variant, value, mono, bound)

    def test_reflector_luminance(self, mono_variant):
        # an ideal thin lens sees L = rho E / pi through the aperture, so E_film / (pi F_disk) is the plane's
        # luminance; k = 5 SE over 4 seeds plus the pixel averaging of the view factor (1e-4, stated)
        scene = imf.load_scene(ROOT / "scenes" / "example6.toml")
        model = scene.camera.model
        sin2 = illuminance.disk_view_factor(model.aperture_diameter / 2, model.image_distance)
        values = [imf.render(scene, spp=16, seed=9 + k).data[28:36, 28:36].mean() / (math.pi * sin2)
                  for k in range(4)]
        mean, se = np.mean(values), np.std(values, ddof=1) / 2
        expected = 500 / math.pi
        assert abs(mean - expected) <= 5 * se + 1e-4 * expected, (mean, expected, se)


class TestEveryPattern:
    """Each pattern renders with its low and high levels where its geometry puts them (M = -1/3)."""

    def render(self, pattern, size=(30.0, 30.0)):
        scene = imf.load_scene({
            "render": {"integrator": "path"},
            "camera": {"type": "thin_lens", "focal_length": 25, "f_number": 8, "focus_distance": 100,
                       "film": {"width": 8, "height": 8, "pixels": [128, 128]}},
            "objects": [{"type": "plane", "center": [0, 0, 100], "size": list(size), "pattern": pattern,
                         "emissive": True}]})
        image = imf.render(scene, spp=16, seed=2)
        return image.data, np.meshgrid(image.u, image.v)

    def test_slanted_edge(self, mono_variant):
        film, (uu, vv) = self.render({"type": "slanted_edge", "angle": 10, "low": 10, "high": 100})
        x = uu * math.cos(math.radians(10)) - vv * math.sin(math.radians(10))
        assert film[x > 0.3].mean() > 8 * film[x < -0.3].mean()

    def test_siemens_star(self, mono_variant, coarse_textures):
        film, (uu, vv) = self.render({"type": "siemens_star", "spokes": 8, "low": 10, "high": 100})
        theta = np.arctan2(vv, uu)
        r = np.hypot(uu, vv)
        first = (theta > 0.05) & (theta < np.pi / 8 - 0.05) & (r > 1) & (r < 3.5)   # spoke 0: high
        second = (theta > np.pi / 8 + 0.05) & (theta < np.pi / 4 - 0.05) & (r > 1) & (r < 3.5)
        assert film[first].mean() > 5 * film[second].mean()

    def test_grid_and_dots(self, mono_variant, coarse_textures):
        film, (uu, vv) = self.render({"type": "grid", "period": 6, "line_width": 1.5, "low": 10, "high": 100})
        assert film[(np.abs(uu) < 0.15) & (np.abs(vv - 1.0) < 0.2)].mean() > 5 * film[
            (np.abs(uu - 1.0) < 0.2) & (np.abs(vv - 1.0) < 0.2)].mean()
        film, (uu, vv) = self.render({"type": "dots", "period": 6, "dot_radius": 1.5, "low": 10, "high": 100})
        assert film[np.hypot(uu, vv) < 0.3].mean() > 5 * film[np.hypot(uu - 1.0, vv - 1.0) < 0.2].mean()

    def test_image(self, mono_variant, tmp_path):
        import matplotlib.image

        pixels = np.zeros((16, 16))
        pixels[:8, :] = 1.0  # top half white
        path = tmp_path / "half.png"
        matplotlib.image.imsave(path, pixels, cmap="gray", vmin=0, vmax=1)
        film, (uu, vv) = self.render({"type": "image", "path": str(path), "low": 10, "high": 100})
        assert film[vv > 1].mean() > 5 * film[vv < -1].mean()


class TestIrradianceScenes:
    def test_units_and_values(self, mono_variant):
        import tomllib

        data = tomllib.loads((ROOT / "scenes" / "example5_lens.toml").read_text())
        lux = imf.render(imf.load_scene(data), spp=8, seed=4)
        data["render"]["quantity"] = "irradiance"  # the same numbers, read as W m^-2 sr^-1 -> W/m^2
        watts = imf.render(imf.load_scene(data), spp=8, seed=4)
        assert lux.metadata["imageform:units"] == "lux" and watts.metadata["imageform:units"] == "W/m^2"
        assert watts.metadata["imageform:quantity"] == "irradiance"
        assert np.array_equal(lux.data, watts.data)


class TestMonteCarloAdvice:
    """The advice asks for a reachable spp (at most the 2^24 a render takes), or says what to do instead."""

    def test_reachable(self):
        from imageform.scene.render import monte_carlo_advice

        # the standard error falls as 1/sqrt(spp): from 0.2 to the limit 0.1 takes 4x the 64 spp
        assert monte_carlo_advice(0.2, 64, 4e3).endswith("render with at least 256 spp")

    def test_beyond_the_limit_says_what_to_do_instead(self):
        from imageform.scene.render import monte_carlo_advice

        text = monte_carlo_advice(8e5, 64, 1e9)          # 64 (8e6)^2 = 4.1e15 spp
        assert "render with at least" not in text
        assert "beyond the limit of 2^24 = 16777216 spp" in text and "sensor.exposure_time" in text
