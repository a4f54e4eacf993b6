"""Tests of imageform.measure on synthetic films with known answers (no rendering)."""

import math

import numpy as np
import pytest

from imageform import measure

N = 201
U = (np.arange(N) - N // 2) * 0.01  # mm, pitch 0.01
V = -U.copy()


def disk(diameter, centre=(0.0, 0.0), sub=8):
    """Box-filtered (pixel-averaged) uniform disk, as a render would give."""
    offsets = (np.arange(sub) + 0.5) / sub - 0.5
    uu = U[None, :, None, None] + offsets[None, None, :, None] * 0.01
    vv = V[:, None, None, None] + offsets[None, None, None, :] * 0.01
    inside = (uu - centre[0]) ** 2 + (vv - centre[1]) ** 2 <= (diameter / 2) ** 2
    return inside.mean(axis=(2, 3))


class TestCombineBatches:
    def test_mean_and_se(self):
        m = measure.combine_batches([1.0, 2.0, 3.0, 4.0])
        assert m.value == 2.5 and m.stderr == pytest.approx(np.std([1, 2, 3, 4], ddof=1) / 2)

    def test_needs_two(self):
        with pytest.raises(ValueError, match="at least 2"):
            measure.combine_batches([1.0])


class TestCentroid:
    def test_disk_centre(self):
        assert measure.centroid(disk(0.5, (0.123, -0.211)), U, V) == pytest.approx((0.123, -0.211), abs=2e-5)

    def test_empty(self):
        with pytest.raises(ValueError, match="no flux"):
            measure.centroid(np.zeros((N, N)), U, V)


class TestSecondMomentDiameter:
    @pytest.mark.parametrize("diameter", [0.3, 0.8, 1.5])
    def test_uniform_disk(self, diameter):
        assert measure.second_moment_diameter(disk(diameter), U, V) == pytest.approx(diameter, rel=2e-3)

    def test_background_subtracted(self):
        film = disk(0.8) + 0.0
        assert measure.second_moment_diameter(film + 0.5, U, V, background=0.5) == pytest.approx(0.8, rel=2e-3)


class TestSpotEllipse:
    def test_ellipse_axes_and_angle(self):
        uu, vv = np.meshgrid(U, V)
        a, b, t = 0.8, 0.4, math.radians(30)
        x = uu * math.cos(t) + vv * math.sin(t)
        y = -uu * math.sin(t) + vv * math.cos(t)
        film = ((x / (a / 2)) ** 2 + (y / (b / 2)) ** 2 <= 1).astype(float)
        major, minor, angle = measure.spot_ellipse(film, U, V)
        assert major == pytest.approx(a, rel=0.01) and minor == pytest.approx(b, rel=0.02)
        assert math.degrees(angle) % 180 == pytest.approx(30, abs=1.0)


class TestEncircledEnergy:
    @pytest.mark.parametrize("fraction", [0.5, 0.84])
    def test_uniform_disk(self, fraction):
        d = measure.encircled_energy_diameter(disk(1.0), U, V, fraction)
        assert d == pytest.approx(math.sqrt(fraction), abs=0.01)

    def test_full_energy_within_pixel_footprint(self):
        d = measure.encircled_energy_diameter(disk(1.0), U, V, 1.0)
        assert 1.0 <= d <= 1.0 + 2 * 0.875 * math.sqrt(2) * 0.01

    def test_invalid_fraction(self):
        with pytest.raises(ValueError, match="fraction = 0"):
            measure.encircled_energy_diameter(disk(1.0), U, V, 0)


class TestRegionMean:
    def test_mask(self):
        films = np.stack([np.full((N, N), 2.0), np.full((N, N), 4.0)])
        mask = measure.region_mask(U, V, (-0.1, 0.1), (-0.1, 0.1))
        m = measure.region_mean(films, mask)
        assert m.value == 3.0 and m.stderr == pytest.approx(1.0)
        assert mask.sum() == 21 * 21


class TestFalloffExponent:
    @pytest.mark.parametrize("n", [3.0, 4.0])
    def test_synthetic(self, n):
        uu, vv = np.meshgrid(U * 20, V * 20)
        phi = np.arctan(np.hypot(uu, vv) / 25.0)
        films = np.stack([np.cos(phi) ** n * 7.0] * 2)
        assert measure.falloff_exponent(films, U * 20, V * 20, 25.0).value == pytest.approx(n, abs=1e-9)


class TestRadialProfile:
    def test_constant(self):
        r, means = measure.radial_profile(np.ones((N, N)), U, V, np.linspace(0, 1, 5))
        assert np.allclose(means, 1.0) and len(r) == 4


class TestAxisVariances:
    def test_disk(self):
        var_u, var_v = measure.axis_variances(disk(0.8), U, V)
        assert var_u == pytest.approx(0.8**2 / 16, rel=5e-3) and var_v == pytest.approx(0.8**2 / 16, rel=5e-3)


class TestEdgeBlurDiameter:
    def test_synthetic_slanted_edge(self):
        uu, vv = np.meshgrid(U, V)
        angle = math.radians(5)
        x = uu * math.cos(angle) - vv * math.sin(angle)
        film = measure.disk_edge_spread(x, 0.0, 0.3, 10.0, 100.0)
        assert measure.edge_blur_diameter(film, U, V, angle) == pytest.approx(0.6, rel=5e-3)

    def test_spread_limits(self):
        assert measure.disk_edge_spread(-1.0, 0.0, 0.5, 1.0, 3.0) == 1.0
        assert measure.disk_edge_spread(0.0, 0.0, 0.5, 1.0, 3.0) == pytest.approx(2.0)


class TestPixelSamplingBound:
    """The stated bound of the validation's spot checks: after the pitch^2/12 correction, the variance of a
    box-filtered disk of >= 3.6 pixels is within 0.05 pitch^2 wherever its centre falls."""

    def test_random_positions(self):
        rng = np.random.default_rng(3)
        sub = (np.arange(32) + 0.5) / 32 - 0.5
        for diameter in (3.6, 6.0, 12.0):
            n = int(diameter) + 6
            u = np.arange(-n, n + 1).astype(float)
            v = -u
            uu = u[None, :, None, None] + sub[None, None, :, None]
            vv = v[:, None, None, None] + sub[None, None, None, :]
            for _ in range(10):
                c = rng.uniform(-0.5, 0.5, 2)
                inside = ((uu - c[0]) ** 2 + (vv - c[1]) ** 2) <= (diameter / 2) ** 2
                film = inside.mean(axis=(2, 3))
                reference = (inside * (uu - c[0]) ** 2).sum() / inside.sum()
                var_u, _ = measure.axis_variances(film, u, v)
                assert abs(var_u - reference) <= 0.05


class TestBandLimits:
    def test_v_shape(self):
        x = np.array([540.0, 545.0, 550.0, 555.0, 560.0])
        y = np.abs(x - 550.0) * 0.004
        near, far = measure.band_limits(x, y, 0.02)
        assert near == pytest.approx(545.0) and far == pytest.approx(555.0)

    def test_not_crossed(self):
        with pytest.raises(ValueError, match="not crossed"):
            measure.band_limits([1.0, 2.0, 3.0], [0.5, 0.1, 0.5], 1.0)
