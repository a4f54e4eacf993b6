"""Tests of imageform.optics.tilted_planes: Scheimpflug, Example 4, eqs. (23)-(26)."""

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from imageform.optics import imaging_3d, tilted_planes

F = 0.05
points = st.tuples(st.floats(-0.3, 0.3), st.floats(-0.3, 0.3), st.floats(-2.0, -0.2))


def _non_degenerate(a, b, c):
    a, b, c = map(np.asarray, (a, b, c))
    n = np.cross(b - a, c - a)
    if np.linalg.norm(n) < 1e-3 or abs(n[2]) < 0.05 * np.linalg.norm(n):
        return False
    z_o = np.dot(a, n) / n[2]
    return -50 < z_o < -0.1  # crosses the axis well in front of the focal point


class TestThreePointConstruction:
    @given(points, points, points)
    def test_images_lie_on_image_plane(self, a, b, c):
        assume(_non_degenerate(a, b, c))
        sol = tilted_planes.scheimpflug_from_points(F, a, b, c)
        for p in (a, b, c):
            q = imaging_3d.image_point(F, p)
            assert np.dot(q - sol.image_point, sol.image_normal) == pytest.approx(0, abs=1e-9 * (1 + np.linalg.norm(q)))

    @given(points, points, points)
    def test_hinge_line_common_to_three_planes(self, a, b, c):
        assume(_non_degenerate(a, b, c))
        sol = tilted_planes.scheimpflug_from_points(F, a, b, c)
        assume(np.isfinite(sol.hinge_height) and abs(sol.hinge_height) < 100)
        r = sol.meridional_from_world
        for x in (-1.0, 0.0, 2.0):
            hinge_point = r.T @ np.array([x, sol.hinge_height, 0.0])
            assert np.dot(hinge_point - np.asarray(a), sol.object_normal) == pytest.approx(0, abs=1e-9)
            assert np.dot(hinge_point - sol.image_point, sol.image_normal) == pytest.approx(0, abs=1e-9)

    def test_independent_image_plane_from_mapped_points(self):
        # Second method: map three object points through the 3-D lens map and fit the plane.
        a, b, c = np.array([0.0, -0.1, -0.5]), np.array([0.15, -0.1, -0.5]), np.array([0.0, -0.06, -0.9])
        images = imaging_3d.image_point(F, np.array([a, b, c]))
        normal = np.cross(images[1] - images[0], images[2] - images[0])
        normal = normal / np.linalg.norm(normal) * np.sign(normal[2])
        sol = tilted_planes.scheimpflug_from_points(F, a, b, c)
        assert sol.image_normal == pytest.approx(normal, abs=1e-12)

    def test_parallel_planes(self):
        sol = tilted_planes.scheimpflug_image_plane(F, [0, 0, -0.55], [0, 0, -1])
        assert sol.hinge_height == np.inf
        assert sol.image_normal == pytest.approx([0, 0, 1])
        assert sol.image_distance == pytest.approx(0.055)

    def test_tilt_relation(self):
        theta = np.radians(50)
        sol = tilted_planes.scheimpflug_image_plane(F, [0, 0, -0.55], [0, np.sin(theta), np.cos(theta)])
        assert sol.image_tilt == pytest.approx(abs(tilted_planes.image_plane_tilt(0.55, sol.image_distance, theta)))

    def test_plane_normal_equals_cross_of_differences(self):
        a, b, c = np.array([1.0, 2, -3]), np.array([0.5, -1, -2]), np.array([2.0, 0, -4])
        assert tilted_planes.plane_normal_from_points(a, b, c) == pytest.approx(np.cross(b - a, c - a))

    def test_collinear_rejected(self):
        with pytest.raises(ValueError, match="not collinear"):
            tilted_planes.plane_normal_from_points([0, 0, -1], [0, 0, -2], [0, 0, -3])

    def test_plane_containing_axis_rejected(self):
        with pytest.raises(ValueError, match="plane_normal"):
            tilted_planes.scheimpflug_image_plane(F, [0, 0, -1], [1, 0, 0])


class TestPrintedConstruction:
    def test_printed_rotation_zeroes_y_component(self):
        n = np.array([0.3, 0.7, 0.6])
        rotated = tilted_planes.rotation_as_printed(tilted_planes.meridional_angle_as_printed(n)) @ n
        assert rotated[1] == pytest.approx(0, abs=1e-15)

    def test_corrected_rotation_zeroes_x_component(self):
        n = np.array([0.3, 0.7, 0.6])
        rotated = tilted_planes.meridional_rotation(n) @ n
        assert rotated[0] == pytest.approx(0, abs=1e-15) and rotated[1] > 0

    def test_printed_25e_returns_hinge(self):
        a, b, c = [0, 0, -1], [1, 0, -1], [0, 1, -2]
        assert tilted_planes.axial_object_depth_as_printed(a, b, c) == pytest.approx(tilted_planes.hinge_height(a, b,
                                                                                                                c))
        assert tilted_planes.axial_object_depth(a, b, c) == pytest.approx(-1.0)

    def test_printed_26_misses_image_plane(self):
        p = tilted_planes.tilted_plane_map_as_printed(F, 0.55, 0.55, 0.055, 0.0, 0.0)
        assert abs(p[2]) > 1e-3


class TestHomography:
    def _solution(self):
        theta = np.radians(40)
        return tilted_planes.scheimpflug_image_plane(F, [0, 0, -0.6], [0, np.sin(theta), np.cos(theta)])

    def test_matches_point_map(self):
        """The homography against the 3-D point map, with the plane frames built here from the documented
        convention (s, u along the hinge direction x; t, v in the plane with increasing y), not the module's."""
        sol = self._solution()
        h = tilted_planes.tilted_plane_homography(sol)

        def frame(normal):
            n = np.asarray(normal, float) / np.linalg.norm(normal)
            e_1 = np.array([1.0, 0.0, 0.0])            # the meridional rotation is the identity here
            e_2 = np.cross(n, e_1)
            return e_1, (e_2 if e_2[1] >= 0 else -e_2), n

        e_s, e_t, _ = frame(sol.object_normal)
        e_u, e_v, n_i = frame(sol.image_normal)
        st_points = np.array([[0.0, 0.0], [0.05, 0.02], [-0.1, 0.08], [0.03, -0.07]])
        for s, t in st_points:
            world = np.asarray(sol.object_point) + s * e_s + t * e_t
            image = imaging_3d.image_point(F, world) - np.asarray(sol.image_point)
            assert image @ n_i == pytest.approx(0, abs=1e-12)               # on the image plane
            assert tilted_planes.apply_homography(h, [s, t]) == pytest.approx([image @ e_u, image @ e_v], abs=1e-12)

    def test_tilted_map_not_affine(self):
        h = tilted_planes.tilted_plane_homography(self._solution())
        assert abs(h[2, 1] / h[2, 2]) > 1e-3  # projective term: not similar, not affine

    def test_lines_map_to_lines(self):
        h = tilted_planes.tilted_plane_homography(self._solution())
        line = np.stack([np.linspace(-0.1, 0.1, 9), 0.3 * np.linspace(-0.1, 0.1, 9) + 0.01], -1)
        images = tilted_planes.apply_homography(h, line)
        d = images - images[0]
        assert np.abs(d[1, 0] * d[2:, 1] - d[1, 1] * d[2:, 0]).max() < 1e-15

    def test_equal_lengths_not_equal_images(self):
        h = tilted_planes.tilted_plane_homography(self._solution())
        a = tilted_planes.apply_homography(h, np.array([[0, 0.0], [0, 0.05], [0, 0.1]]))
        assert np.linalg.norm(a[1] - a[0]) != pytest.approx(np.linalg.norm(a[2] - a[1]), rel=1e-3)
