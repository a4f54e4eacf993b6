"""Tests of imageform.optics.compound: eqs. (31)-(35), thick lens, ray transfer."""

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from imageform.optics import compound, thin_lens

lens_f = st.one_of(st.floats(0.01, 0.5), st.floats(-0.5, -0.01))


class TestTwoLensFocalLength:
    GOLDEN = [(0.1, 0.1, 0.0, 0.05), (0.1, 0.1, 0.05, 1 / 15), (0.1, 0.1, 0.3, -0.1), (0.1, -0.05, 0.05, np.inf),
              (0.1, -0.05, 0.1, 0.1), (0.2, 0.1, 0.1, 0.1)]

    @pytest.mark.parametrize("f1, f2, length, f", GOLDEN)
    def test_golden(self, f1, f2, length, f):
        assert compound.two_lens_focal_length(f1, f2, length) == pytest.approx(f)

    @given(lens_f, lens_f)
    def test_zero_separation_adds_powers(self, f1, f2):
        assume(abs(1 / f1 + 1 / f2) > 1e-6)
        assert 1 / compound.two_lens_focal_length(f1, f2, 0.0) == pytest.approx(1 / f1 + 1 / f2, rel=1e-9)

    @given(lens_f, lens_f, st.floats(0, 1.0))
    def test_agrees_with_ray_transfer(self, f1, f2, length):
        f = compound.two_lens_focal_length(f1, f2, length)
        assume(np.isfinite(f) and abs(f) < 1e4)
        assert compound.ThinLensSystem([f1, f2], [0.0, length]).focal_length == pytest.approx(f, rel=1e-6)

    @given(st.floats(0.01, 0.5), st.floats(0.01, 0.5), st.floats(0, 1.0))
    def test_notes_ray_construction(self, f1, f2, length):
        f = compound.two_lens_focal_length(f1, f2, length)
        assume(np.isfinite(f) and abs(f) < 1e4 and abs(length - f1) > 1e-9)
        assert compound.two_lens_focal_length_by_ray(f1, f2, length) == pytest.approx(f, rel=1e-6)

    def test_ray_construction_at_l_equal_f1(self):
        assert compound.two_lens_focal_length_by_ray(0.1, 0.2, 0.1) == pytest.approx(
            compound.two_lens_focal_length(0.1, 0.2, 0.1))

    def test_large_separation_diverges(self):
        assert compound.two_lens_focal_length(0.1, 0.05, 0.2) < 0

    def test_invalid(self):
        with pytest.raises(ValueError, match="separation = -0.1"):
            compound.two_lens_focal_length(0.1, 0.1, -0.1)
        with pytest.raises(ValueError, match="focal_length_2 = 0.0"):
            compound.two_lens_focal_length(0.1, 0.0, 0.1)


class TestCardinalPoints:
    @given(st.floats(0.02, 0.5), st.floats(0.02, 0.5), st.floats(0, 0.5))
    def test_two_lens_formulas(self, f1, f2, length):
        f = compound.two_lens_focal_length(f1, f2, length)
        assume(np.isfinite(f) and abs(f) < 100)
        system = compound.ThinLensSystem([f1, f2], [0.0, length])
        assert system.back_focal_distance == pytest.approx(compound.two_lens_back_focal_distance(f1, f2, length),
                                                           rel=1e-6, abs=1e-12)
        assert system.principal_plane_separation == pytest.approx(
            compound.two_lens_principal_plane_separation(f1, f2, length), rel=1e-6, abs=1e-12)

    def test_single_lens(self):
        system = compound.ThinLensSystem([0.05], [0.0])
        assert system.focal_length == pytest.approx(0.05)
        assert system.principal_plane_separation == pytest.approx(0.0)
        assert system.back_focal_distance == pytest.approx(0.05)

    def test_thick_lens_imaging_from_principal_planes(self):
        # A compound lens images like a thick lens: S_O from the front plane, S_I from the rear plane.
        system = compound.ThinLensSystem([0.1, -0.15, 0.08], [0.0, 0.02, 0.05])
        for s_o_front in (0.3, 1.0, 5.0):
            object_distance = s_o_front - system.front_principal_plane  # measured from the first element (at 0)
            image = system.image_distance(object_distance)
            s_i_rear = image + system.positions[-1] - system.rear_principal_plane
            assert s_i_rear == pytest.approx(compound.thick_lens_image_distance(system.focal_length, s_o_front),
                                             rel=1e-9)

    def test_parallel_ray_crosses_at_back_focus(self):
        system = compound.ThinLensSystem([0.1, 0.1], [0.0, 0.05])
        heights, slopes = system.trace(0.01, 0.0)
        assert heights[-1] + slopes[-1] * system.back_focal_distance == pytest.approx(0, abs=1e-15)
        # effective focal length = entry height / exit slope (eq. 34)
        assert -0.01 / slopes[-1] == pytest.approx(system.focal_length)

    def test_afocal_raises(self):
        with pytest.raises(ValueError, match="afocal"):
            _ = compound.ThinLensSystem([0.1, 0.05], [0.0, 0.15 + 1e-17]).focal_length

    def test_out_of_order(self):
        with pytest.raises(ValueError, match="positions .*non-decreasing"):
            compound.ThinLensSystem([0.1, 0.1], [0.05, 0.0])

    def test_crossed_principal_planes(self):
        assert compound.ThinLensSystem([0.1, 0.1], [0.0, 0.05]).principal_plane_separation < 0

    def test_thick_focal_plane_separation(self):
        assert compound.thick_lens_focal_plane_separation(0.05, 0.0) == pytest.approx(0.1)

    def test_image_distance_infinity(self):
        system = compound.ThinLensSystem([0.1, 0.1], [0.0, 0.05])
        assert system.image_distance(np.inf) == pytest.approx(system.back_focal_distance)
        assert thin_lens.image_distance(0.05, 0.05) == np.inf
