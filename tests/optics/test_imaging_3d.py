"""Tests of imageform.optics.imaging_3d: eqs. (20)-(22)."""

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from imageform.optics import imaging_3d, thin_lens

coords = st.floats(-0.5, 0.5)
depths = st.floats(-5.0, -0.06)


class TestPointMap:
    @given(coords, coords, depths)
    def test_matches_lens_equation(self, x, y, z):
        f = 0.05
        p = imaging_3d.image_point(f, [x, y, z])
        assert p[2] == pytest.approx(thin_lens.image_distance(f, -z), rel=1e-12)
        m = thin_lens.magnification(f, -z)
        assert p[:2] == pytest.approx([m * x, m * y], rel=1e-12, abs=1e-15)

    @given(coords, coords, depths)
    def test_inverse_roundtrip(self, x, y, z):
        f = 0.05
        p = np.array([x, y, z])
        assert imaging_3d.object_point(f, imaging_3d.image_point(f, p)) == pytest.approx(p, rel=1e-9, abs=1e-12)

    @given(coords, coords, depths)
    def test_matrix_composed_with_inverse(self, x, y, z):
        f = 0.05
        p = np.array([x, y, z])
        t, t_inv = imaging_3d.point_map_matrix(f), imaging_3d.inverse_point_map_matrix(f)
        image = imaging_3d.apply_homogeneous(t, p)
        assert image == pytest.approx(imaging_3d.image_point(f, p), rel=1e-12, abs=1e-15)
        assert imaging_3d.apply_homogeneous(t_inv, image) == pytest.approx(p, rel=1e-9, abs=1e-12)
        assert t_inv @ t == pytest.approx(np.eye(4))

    def test_printed_matrix_is_wrong_in_stated_frame(self):
        f, s_o = 0.05, 0.55
        printed = imaging_3d.apply_homogeneous(imaging_3d.point_map_matrix_as_printed(f), [0, 0, -s_o])
        assert printed[2] == pytest.approx(f * s_o / (s_o + f))
        assert printed[2] != pytest.approx(thin_lens.image_distance(f, s_o))

    def test_printed_matrix_involution(self):
        t = imaging_3d.point_map_matrix_as_printed(0.1)
        assert t @ t == pytest.approx(np.eye(4))

    def test_correct_matrix_not_involution(self):
        t = imaging_3d.point_map_matrix(0.1)
        assert not np.allclose(t @ t, np.eye(4))

    def test_chief_ray_collinear(self):
        p = np.array([0.1, -0.2, -1.0])
        q = imaging_3d.image_point(0.05, p)
        assert np.linalg.norm(np.cross(p, q)) == pytest.approx(0, abs=1e-15)

    def test_lines_map_to_lines(self):
        f = 0.05
        a, b = np.array([0.1, 0.2, -0.4]), np.array([-0.2, 0.05, -1.3])
        t = np.linspace(0, 1, 7)[:, None]
        images = imaging_3d.image_point(f, a + t * (b - a))
        d = images - images[0]
        assert np.linalg.matrix_rank(d, tol=1e-12) == 1

    def test_front_focal_plane_rejected(self):
        with pytest.raises(ValueError, match=r"z = -0.05 .*imaged at infinity"):
            imaging_3d.point_magnification(0.05, -0.05)

    def test_bad_shape(self):
        with pytest.raises(ValueError, match="3-vectors"):
            imaging_3d.image_point(0.05, [1.0, 2.0])

    def test_nan(self):
        with pytest.raises(ValueError, match="NaN"):
            imaging_3d.image_point(0.05, [np.nan, 0, -1])

    @given(st.floats(-0.04, 0.04))
    def test_virtual_inside_focal_length(self, z):
        assume(abs(z) > 1e-4)
        p = imaging_3d.image_point(0.05, [0.0, 0.01, -abs(z)])
        assert p[2] < 0  # virtual image on the object side


class TestChiefRayIntersection:
    @given(coords, coords, depths)
    def test_sharp_image_lies_on_the_chief_ray(self, x, y, z):
        f = 0.05
        p = np.array([x, y, z])
        image = imaging_3d.image_point(f, p)
        q = imaging_3d.chief_ray_intersection(p, image, [0.0, 0.3, 1.0])
        assert q == pytest.approx(image, rel=1e-9, abs=1e-12)

    def test_parallel_rejected(self):
        with pytest.raises(ValueError, match="never meets"):
            imaging_3d.chief_ray_intersection([1.0, 0.0, 0.0], [0, 0, 0.05], [0, 0, 1])


class TestDiskImageAxes:
    def test_projection(self):
        # project the rim of a disk facing the lens through the lens centre onto z = S_I (independent check)
        r, s_i, s_o, phi = 1e-3, 0.05, 0.5, np.radians(20)
        centre = np.array([s_o * np.tan(phi), 0.0, -s_o])
        axis = centre / np.linalg.norm(centre)
        e1 = np.cross(axis, [0.0, 1.0, 0.0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(axis, e1)
        angles = np.linspace(0, 2 * np.pi, 400, endpoint=False)
        rim = centre + r * (np.cos(angles)[:, None] * e1 + np.sin(angles)[:, None] * e2)
        img = imaging_3d.chief_ray_intersection(rim, [0, 0, s_i], [0, 0, 1])
        radial = np.ptp(img[:, 0])
        tangential = np.ptp(img[:, 1])
        t, rad = imaging_3d.disk_image_axes(r, s_i, s_o, phi)
        assert tangential == pytest.approx(t, rel=1e-3) and radial == pytest.approx(rad, rel=1e-3)
