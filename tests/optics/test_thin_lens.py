"""Tests of imageform.optics.thin_lens: eqs. (11)-(16), Examples 1-2."""

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from imageform.optics import thin_lens

focal = st.floats(1e-3, 1.0)


class TestRefract:
    def test_chief_ray_undeviated(self):
        assert thin_lens.refract(0.0, 0.3, 0.05) == 0.3

    def test_parallel_ray_through_focus(self):
        h, f = 0.01, 0.05
        slope = thin_lens.refract(h, 0.0, f)
        assert h + slope * f == pytest.approx(0.0, abs=1e-17)

    def test_diverging_lens(self):
        assert thin_lens.refract(0.01, 0.0, -0.05) > 0

    def test_superposition(self):
        # eqs. (12)-(13) are linear: refracting a sum of rays gives the sum of the refracted rays
        f = 0.07
        a = thin_lens.refract(0.01, 0.1, f)
        b = thin_lens.refract(-0.003, -0.2, f)
        assert thin_lens.refract(0.007, -0.1, f) == pytest.approx(a + b)

    def test_skew_rays_focus(self):
        # rays from one object point with (x, y) heights over the whole aperture meet at the image point
        f, s_o = 0.05, 0.3
        obj = np.array([0.02, -0.01])
        heights = np.random.default_rng(1).uniform(-0.01, 0.01, (50, 2))
        slopes = (heights - obj) / s_o
        out = thin_lens.refract(heights, slopes, f)
        s_i = thin_lens.image_distance(f, s_o)
        hits = heights + out * s_i
        assert np.ptp(hits, axis=0) == pytest.approx([0, 0], abs=1e-15)
        assert hits[0] == pytest.approx(-obj * s_i / s_o)

    def test_zero_focal_length(self):
        with pytest.raises(ValueError, match=r"focal_length = 0.0 is out of range: must be non-zero"):
            thin_lens.refract(0.01, 0.0, 0.0)


class TestFocalPlane:
    def test_example1_bundle(self):
        f, phi = 0.05, np.radians(12)
        h = np.linspace(-0.02, 0.02, 9)
        at_focus = h + thin_lens.refract(h, np.tan(phi), f) * f
        assert at_focus == pytest.approx(np.full(9, thin_lens.focal_plane_radius(f, phi)))


class TestLensEquation:
    GOLDEN = [  # f, S_O, S_I
        (0.025, 0.1, 1 / 30), (0.05, 0.55, 0.055), (0.05, np.inf, 0.05), (0.05, 0.05, np.inf),
        (0.05, 0.025, -0.05), (-0.05, 0.05, -0.025), (0.05, -0.05, 0.025),
    ]

    @pytest.mark.parametrize("f, s_o, s_i", GOLDEN)
    def test_golden(self, f, s_o, s_i):
        assert thin_lens.image_distance(f, s_o) == pytest.approx(s_i)

    @given(focal, st.floats(1e-3, 1e3))
    def test_object_image_exchange(self, f, s_o):
        s_i = thin_lens.image_distance(f, s_o)
        assume(np.isfinite(s_i) and abs(s_i) < 1e6 and s_o != f)
        assert thin_lens.object_distance(f, s_i) == pytest.approx(s_o, rel=1e-6)

    def test_focal_plane_object_refused_when_finite_needed(self):
        with pytest.raises(ValueError, match=r"object_distance = 0.05 .*finite conjugate"):
            thin_lens.image_distance(0.05, 0.05, allow_infinite=False)

    def test_no_division_warning(self):
        with np.errstate(all="raise"):
            assert thin_lens.image_distance(0.05, 0.05) == np.inf

    @pytest.mark.parametrize("bad", [0.0, np.nan])
    def test_invalid_object_distance(self, bad):
        with pytest.raises(ValueError, match="object_distance"):
            thin_lens.image_distance(0.05, bad)


class TestMagnification:
    @given(focal, st.floats(1e-3, 1e3))
    def test_equals_minus_si_over_so(self, f, s_o):
        assume(abs(s_o - f) > 1e-6 * f)
        s_i = thin_lens.image_distance(f, s_o)
        assert thin_lens.magnification(f, s_o) == pytest.approx(-s_i / s_o, rel=1e-9)
        assert thin_lens.magnification_from_image_distance(f, s_i) == pytest.approx(-s_i / s_o, rel=1e-6)

    def test_example2(self):
        assert thin_lens.magnification(0.025, 0.1) == pytest.approx(-1 / 3)

    def test_as_printed_sign(self):
        assert thin_lens.magnification_as_printed(0.025, 0.1) == pytest.approx(1 / 3)

    def test_infinity(self):
        assert thin_lens.magnification(0.05, np.inf) == 0.0

    def test_focal_plane_rejected(self):
        with pytest.raises(ValueError, match="unbounded magnification"):
            thin_lens.magnification(0.05, 0.05)

    @given(focal, st.floats(-10, -1e-3))
    def test_magnification_roundtrip(self, f, m):
        s_o = thin_lens.object_distance_for_magnification(f, m)
        assert thin_lens.magnification(f, s_o) == pytest.approx(m, rel=1e-9)
        assert thin_lens.image_distance(f, s_o) == pytest.approx(thin_lens.image_distance_for_magnification(f, m))


class TestFNumber:
    def test_standard(self):
        assert thin_lens.aperture_diameter(0.05, 2.8) == pytest.approx(0.017857142857)
        assert thin_lens.f_number(0.05, 0.025) == pytest.approx(2.0)

    def test_notes_convention(self):
        assert thin_lens.notes_f_number(5.6) == pytest.approx(0.1786, abs=1e-4)
        assert thin_lens.f_number_from_notes(thin_lens.notes_f_number(2.8)) == pytest.approx(2.8)

    @pytest.mark.parametrize("bad", [0.0, -2.8, np.nan, np.inf])
    def test_invalid(self, bad):
        with pytest.raises(ValueError, match="f_number"):
            thin_lens.aperture_diameter(0.05, bad)
