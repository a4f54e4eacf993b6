"""Tests of imageform.optics.pinhole: eqs. (1)-(10)."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from imageform.optics import illuminance, pinhole

distances = st.floats(1e-3, 1e3)
radii = st.floats(-1.0, 1.0)


class TestRayGeometry:
    # (R_O, S_O, S_I) -> R_I, hand-computed: eq. (3)
    GOLDEN = [(0.1, 0.5, 0.05, -0.01), (-0.2, 1.0, 0.1, 0.02), (0.0, 2.0, 1.0, 0.0), (0.04, 0.55, 0.055, -0.004)]

    @pytest.mark.parametrize("r_o, s_o, s_i, r_i", GOLDEN)
    def test_image_radius_golden(self, r_o, s_o, s_i, r_i):
        assert pinhole.image_radius(r_o, s_o, s_i) == pytest.approx(r_i, abs=1e-15)

    def test_ray_passes_through_pinhole(self):
        assert pinhole.ray_radius(0.0, 0.3, 2.0) == 0.0

    def test_ray_starts_at_object(self):
        assert pinhole.ray_radius(-2.0, 0.3, 2.0) == pytest.approx(0.3)

    @given(radii, distances, distances)
    def test_ray_equation_reaches_image_radius(self, r_o, s_o, s_i):
        assert pinhole.ray_radius(s_i, r_o, s_o) == pytest.approx(pinhole.image_radius(r_o, s_o, s_i), abs=1e-12)

    def test_vectorised(self):
        out = pinhole.image_radius(np.array([0.1, 0.2]), 1.0, np.array([[0.1], [0.2]]))
        assert out.shape == (2, 2)

    @pytest.mark.parametrize("bad", [0.0, -1.0, np.nan, np.inf])
    def test_invalid_object_distance(self, bad):
        with pytest.raises(ValueError, match="object_distance"):
            pinhole.ray_slope(0.1, bad)

    def test_nan_radius(self):
        with pytest.raises(ValueError, match=r"object_radius = nan .*NaN"):
            pinhole.ray_slope(np.nan, 1.0)


class TestMagnification:
    @given(distances, distances)
    def test_similar_triangles(self, s_o, s_i):
        r_o = 0.01
        assert pinhole.magnification(s_o, s_i) == pytest.approx(pinhole.image_radius(r_o, s_o, s_i) / r_o)

    def test_inverted(self):
        assert pinhole.magnification(1.0, 0.1) < 0

    def test_invalid(self):
        with pytest.raises(ValueError, match=r"image_distance = 0.0 is out of range: must be > 0"):
            pinhole.magnification(1.0, 0.0)


class TestBlurCircleDiameter:
    GOLDEN = [(1e-3, 1.0, 1.0, 2e-3), (0.2e-3, 0.55, 0.055, 0.22e-3), (1e-3, np.inf, 0.05, 1e-3)]

    @pytest.mark.parametrize("d, s_o, s_i, d_b", GOLDEN)
    def test_golden(self, d, s_o, s_i, d_b):
        assert pinhole.blur_circle_diameter(d, s_o, s_i) == pytest.approx(d_b)

    @given(st.floats(1e-6, 1e-2), distances, distances)
    def test_one_minus_m(self, d, s_o, s_i):
        m = pinhole.magnification(s_o, s_i)
        assert pinhole.blur_circle_diameter(d, s_o, s_i) == pytest.approx(d * (1 - m))

    @given(st.floats(1e-6, 1e-2), distances, distances)
    def test_never_smaller_than_hole(self, d, s_o, s_i):
        assert pinhole.blur_circle_diameter(d, s_o, s_i) >= d

    @pytest.mark.parametrize("bad", [0.0, -1e-3, np.nan])
    def test_invalid_diameter(self, bad):
        with pytest.raises(ValueError, match="pinhole_diameter"):
            pinhole.blur_circle_diameter(bad, 1.0, 1.0)


class TestOffAxisBlur:
    def test_circle_on_parallel_film(self):
        major, minor = pinhole.off_axis_blur_axes(1e-3, 1.0, 0.5, np.radians(30))
        assert major == minor == pytest.approx(1.5e-3)

    def test_shadow_of_rim_by_projection(self):
        # Project rim points of the hole from an off-axis object point onto the film: the
        # shadow is a circle of diameter d(1-M) (deterministic geometry, no noise).
        d, s_o, s_i = 2e-3, 0.4, 0.1
        obj = np.array([0.15, 0.05, -s_o])
        angles = np.linspace(0, 2 * np.pi, 64, endpoint=False)
        rim = np.stack([d / 2 * np.cos(angles), d / 2 * np.sin(angles), np.zeros_like(angles)], -1)
        t = (s_i - obj[2]) / (rim[:, 2] - obj[2])
        hits = obj + (rim - obj) * t[:, None]
        centre = hits[:, :2].mean(0)
        radii = np.linalg.norm(hits[:, :2] - centre, axis=1)
        assert np.ptp(radii) < 1e-15
        assert 2 * radii.mean() == pytest.approx(pinhole.blur_circle_diameter(d, s_o, s_i), rel=1e-12)

    def test_as_printed_is_elliptical(self):
        major, minor = pinhole.off_axis_blur_axes_as_printed(1e-3, 1.0, 1.0, np.radians(60))
        assert minor == pytest.approx(major / 2)

    def test_invalid_angle(self):
        with pytest.raises(ValueError, match="field_angle"):
            pinhole.off_axis_blur_axes(1e-3, 1.0, 1.0, np.pi / 2)


class TestIlluminanceAreas:
    def test_eq7_from_eq6(self):
        d, s_o, s_i, lum = 0.3e-3, 0.8, 0.07, 123.0
        a_i = pinhole.blur_circle_area(d, s_o, s_i)
        a_o = pinhole.emitting_object_area(d, s_o, s_i)
        omega = pinhole.pinhole_solid_angle(d, s_o)
        assert lum * a_o * omega / a_i == pytest.approx(pinhole.illuminance_on_axis(lum, d, s_i))

    def test_solid_angle_off_axis_cos3(self):
        assert pinhole.pinhole_solid_angle(1e-3, 1.0, np.pi / 3) == pytest.approx(
            pinhole.pinhole_solid_angle(1e-3, 1.0) / 8)

    def test_example5_pinhole(self):
        assert pinhole.illuminance_on_axis(1.0, 20e-6, 0.055) == pytest.approx(1.04e-7, rel=5e-3)

    def test_negative_luminance(self):
        with pytest.raises(ValueError, match="luminance = -1.0"):
            pinhole.illuminance_on_axis(-1.0, 1e-3, 0.05)


class TestOffAxisIlluminance:
    @pytest.mark.parametrize("degrees, relative", [(0, 1.0), (45, 0.25), (60, 0.0625)])
    def test_cos4_golden(self, degrees, relative):
        # cos^4 at 45 and 60 degrees is 1/4 and 1/16: golden numbers, not the formula again
        e0 = pinhole.illuminance_on_axis(1.0, 1e-4, 0.05)
        assert pinhole.illuminance_off_axis(1.0, 1e-4, 0.05, np.radians(degrees)) == pytest.approx(e0 * relative)

    def test_small_hole_limit_of_exact(self):
        # The exact view-factor illuminance tends to eq. (10) as d -> 0, at every field angle.
        s_i = 0.05
        for phi in np.radians([0, 20, 40, 60]):
            r = s_i * np.tan(phi)
            exact = pinhole.illuminance_exact(1.0, 1e-5, s_i, r)
            assert exact == pytest.approx(pinhole.illuminance_off_axis(1.0, 1e-5, s_i, phi), rel=1e-7)

    def test_as_printed_differs_by_cos(self):
        phi = np.radians(40)
        ratio = pinhole.illuminance_off_axis_as_printed(1.0, 1e-4, 0.05, phi) / pinhole.illuminance_off_axis(
            1.0, 1e-4, 0.05, phi)
        assert ratio == pytest.approx(1 / np.cos(phi))

    def test_field_angle(self):
        assert pinhole.field_angle(0.05, 0.05) == pytest.approx(np.pi / 4)


class TestIlluminanceExact:
    def test_equals_pi_l_sin2(self):
        assert pinhole.illuminance_exact(2.0, 0.02, 0.05) == pytest.approx(
            illuminance.on_axis_illuminance_exact(2.0, 0.02, 0.05))
