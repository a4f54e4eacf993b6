"""Tests of imageform.optics.depth_of_field: eqs. (17)-(19), Example 3."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from imageform.optics import depth_of_field as dof
from imageform.optics import thin_lens

F, D, S_O, C = 0.05, 0.05 / 2.8, 0.55, 20e-6  # Example 3


class TestBlurCircle:
    def test_cone_geometry(self):
        assert dof.blur_circle_diameter(0.02, 0.05, 0.1) == pytest.approx(0.01)
        assert dof.blur_circle_diameter(0.02, 0.1, 0.05) == pytest.approx(0.02)

    def test_front_focal_plane_point(self):
        assert dof.blur_circle_diameter(0.02, 0.05, np.inf) == pytest.approx(0.02)

    def test_in_focus(self):
        assert dof.defocus_blur_diameter(F, D, S_O, S_O) == pytest.approx(0.0, abs=1e-18)

    def test_by_ray_tracing(self):
        # Independent: trace the marginal ray from the defocused point through the lens rim.
        s_op = 0.4
        s_i = thin_lens.image_distance(F, S_O)
        slope = thin_lens.refract(D / 2, (D / 2) / s_op, F)
        radius_at_film = D / 2 + slope * s_i
        assert dof.defocus_blur_diameter(F, D, S_O, s_op) == pytest.approx(2 * abs(radius_at_film), rel=1e-12)

    def test_invalid(self):
        with pytest.raises(ValueError, match="point_image_distance = 0.0"):
            dof.blur_circle_diameter(0.02, 0.05, 0.0)
        with pytest.raises(ValueError, match="focus_distance"):
            dof.defocus_blur_diameter(F, D, 0.04, 1.0)


class TestLimits:
    def test_exact_limits_have_blur_c(self):
        near, far = dof.depth_of_field_limits_exact(F, D, S_O, C)
        assert dof.defocus_blur_diameter(F, D, S_O, near) == pytest.approx(C, rel=1e-9)
        assert dof.defocus_blur_diameter(F, D, S_O, far) == pytest.approx(C, rel=1e-9)

    @given(st.floats(0.08, 50.0), st.floats(1.0, 16.0), st.floats(5e-6, 1e-4))
    def test_exact_limits_property(self, s_o, f_number, c):
        d = F / f_number
        near, far = dof.depth_of_field_limits_exact(F, d, s_o, c)
        assert near < s_o
        assert dof.defocus_blur_diameter(F, d, s_o, near) == pytest.approx(c, rel=1e-6)
        if np.isfinite(far):
            assert dof.defocus_blur_diameter(F, d, s_o, far) == pytest.approx(c, rel=1e-6)

    def test_textbook_formula(self):
        near, far = dof.depth_of_field_limits_exact(F, D, S_O, C)
        n = F / D
        assert near == pytest.approx(S_O * F**2 / (F**2 + n * C * (S_O - F)))
        assert far == pytest.approx(S_O * F**2 / (F**2 - n * C * (S_O - F)))

    def test_example3_approximate(self):
        near, far = dof.depth_of_field_limits_approximate(F, D, S_O, C)
        assert (far - near) / 2 == pytest.approx(6.2e-3, abs=0.05e-3)

    def test_approximation_error_is_second_order(self):
        near, far = dof.depth_of_field_limits_exact(F, D, S_O, C)
        a_near, a_far = dof.depth_of_field_limits_approximate(F, D, S_O, C)
        delta = (a_far - a_near) / 2
        assert abs(near - a_near) / delta < 0.02 and abs(far - a_far) / delta < 0.02

    def test_printed_18b_is_off_by_m(self):
        ratio = dof.object_distance_tolerance_as_printed(F, D, S_O, C) / dof.object_distance_tolerance(F, D, S_O, C)
        assert ratio == pytest.approx(0.1)  # |M| = 0.1

    def test_printed_17_swaps_sides(self):
        s_i = thin_lens.image_distance(F, S_O)
        near_image = dof.image_distance_at_blur_limit(s_i, C, D, -1)
        assert near_image > s_i
        assert dof.image_distance_at_blur_limit_as_printed(s_i, C, D, -1) < s_i

    def test_printed_19a_negative(self):
        assert dof.depth_of_field_limit_as_printed(F, D, S_O, C, 1) < 0

    def test_beyond_hyperfocal(self):
        h = dof.hyperfocal_distance(F, 2.8, C)
        near, far = dof.depth_of_field_limits_exact(F, D, h * 1.01, C)
        assert far == np.inf
        assert dof.depth_of_field(F, D, h * 1.01, C) == np.inf

    def test_invalid_side(self):
        with pytest.raises(ValueError, match=r"side = 0.0 .*-1 \(near limit\) or \+1"):
            dof.image_distance_at_blur_limit(0.05, C, D, 0)


class TestHyperfocal:
    GOLDEN = [(0.05, 2.8, 30e-6, 0.05 + 0.05**2 / (2.8 * 30e-6)), (0.025, 8.0, 20e-6, 0.025 + 0.025**2 / 160e-6)]

    @pytest.mark.parametrize("f, n, c, h", GOLDEN)
    def test_golden(self, f, n, c, h):
        assert dof.hyperfocal_distance(f, n, c) == pytest.approx(h)

    def test_near_limit_half(self):
        h = dof.hyperfocal_distance(F, 2.8, C)
        near, far = dof.depth_of_field_limits_exact(F, F / 2.8, h, C)
        assert near == pytest.approx(h / 2) and far == np.inf

    def test_infinity_has_blur_c(self):
        h = dof.hyperfocal_distance(F, 2.8, C)
        assert dof.defocus_blur_diameter(F, F / 2.8, h, np.inf) == pytest.approx(C)

    @pytest.mark.parametrize("bad", [0.0, -1.0, np.nan])
    def test_invalid(self, bad):
        with pytest.raises(ValueError, match="blur_diameter"):
            dof.hyperfocal_distance(F, 2.8, bad)


class TestBlurSpotRmsDiameter:
    def test_against_quadrature(self):
        # second moment of the cos^4-weighted disk by direct quadrature (independent check)
        d, s_i, s_ip = 0.05 / 1.4, 0.055, 0.06
        c = dof.blur_circle_diameter(d, s_i, s_ip)
        rho = (np.arange(20000) + 0.5) / 20000
        w = 1 / (1 + (rho * d / 2 / s_ip) ** 2) ** 2
        r2 = (rho**3 * w).sum() / (rho * w).sum() * (c / 2) ** 2
        assert dof.blur_spot_rms_diameter(d, s_i, s_ip) == pytest.approx(np.sqrt(8 * r2), rel=1e-7)

    def test_small_aperture_limit(self):
        assert dof.blur_spot_rms_diameter(1e-5, 0.05, 0.06) == pytest.approx(dof.blur_circle_diameter(1e-5, 0.05, 0.06),
                                                                          rel=1e-9)

    def test_parallel_beam(self):
        assert dof.blur_spot_rms_diameter(0.02, 0.05, np.inf) == pytest.approx(0.02)
