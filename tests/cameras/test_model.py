"""Tests of imageform.cameras.model: parameters, film frame, predictions (no Mitsuba)."""

import math

import numpy as np
import pytest

from imageform.cameras import PLUGINS
from imageform.cameras.model import CameraModel, Film
from imageform.optics import compound, thin_lens

FILM = Film(width=0.008, height=0.006, pixels=(40, 30))


class TestFilm:
    def test_pixel_centres_contract(self):
        film = Film(width=0.008, height=0.006, pixels=(4, 3), shift=(0.001, -0.002))
        u, v = film.pixel_centres()
        assert u == pytest.approx([-0.003 + 0.001, -0.001 + 0.001, 0.001 + 0.001, 0.003 + 0.001])
        assert v == pytest.approx([0.002 - 0.002, 0.0 - 0.002, -0.002 - 0.002])

    def test_untilted_frame_is_rotated_by_180(self):
        centre, e_a, e_b, n = FILM.frame(-0.05)
        assert centre == pytest.approx([0, 0, -0.05])
        assert e_a == pytest.approx([-1, 0, 0]) and e_b == pytest.approx([0, -1, 0]) and n == pytest.approx([0, 0, 1])

    def test_as_formed_frame(self):
        film = Film(width=0.008, height=0.006, pixels=(4, 3), readout="as_formed", shift=(0.001, 0.0))
        p = film.point(-0.05, 0.002, 0.001)
        assert p == pytest.approx([0.002, 0.001, -0.05])

    def test_upright_shift(self):
        film = Film(width=0.008, height=0.006, pixels=(4, 3), shift=(0.001, 0.002))
        assert film.point(-0.05, 0.001, 0.002) == pytest.approx([-0.001, -0.002, -0.05])

    def test_tilt0_moves_top_edge_towards_lens(self):
        film = Film(width=0.008, height=0.006, pixels=(4, 3), tilt=(math.radians(10), 0.0))
        top = film.point(-0.05, 0.0, 0.003)
        bottom = film.point(-0.05, 0.0, -0.003)
        assert top[2] > -0.05 > bottom[2]

    def test_tilt1_moves_right_edge_towards_lens(self):
        film = Film(width=0.008, height=0.006, pixels=(4, 3), tilt=(0.0, math.radians(10)))
        right = film.point(-0.05, 0.004, 0.0)
        assert right[2] > -0.05

    def test_tilt_frame_orthonormal(self):
        film = Film(width=0.008, height=0.006, pixels=(4, 3), tilt=(0.3, -0.5))
        _, e_a, e_b, n = film.frame(-0.05)
        basis = np.array([e_a, e_b, n])
        assert basis @ basis.T == pytest.approx(np.eye(3))

    @pytest.mark.parametrize("kwargs, match", [
        ({"width": 0.0}, "film.width = 0.0"), ({"height": -1.0}, "film.height = -1.0"),
        ({"pixels": (0, 3)}, r"film.pixels\[0\] = 0"), ({"pixels": (4, 2.5)}, r"film.pixels\[1\] = 2.5"),
        ({"tilt": (math.pi / 2, 0.0)}, r"film.tilt\[0\] = 90.0 deg"), ({"shift": (math.nan, 0.0)}, "NaN"),
        ({"readout": "mirrored"}, "film.readout = 'mirrored'"),
    ])
    def test_invalid(self, kwargs, match):
        args = {"width": 0.008, "height": 0.006, "pixels": (4, 3)} | kwargs
        with pytest.raises(ValueError, match=match):
            Film(**args)


class TestCameraModel:
    def test_thin_lens_predictions(self):
        model = CameraModel.thin_lens(0.05, 0.05 / 2.8, 0.055, FILM)
        assert model.focal_length == pytest.approx(0.05)
        assert model.f_number() == pytest.approx(2.8)
        assert model.focus_distance_from_front_principal_plane() == pytest.approx(0.55)
        assert model.film_z == pytest.approx(-0.055)

    def test_focus_at_infinity(self):
        assert CameraModel.thin_lens(0.05, 0.01, 0.05, FILM).focus_distance_from_front_principal_plane() == math.inf

    def test_thick_lens_planes(self):
        model = CameraModel.thick_lens(0.05, 0.02, 0.055, 0.01, FILM)
        assert model.principal_planes() == pytest.approx((0.0, -0.01))
        assert model.film_z == pytest.approx(-0.065)
        assert model.focus_distance_from_front_principal_plane() == pytest.approx(0.55)

    def test_compound_reports_optics(self):
        model = CameraModel.compound([(0.1, 0.0, 0.025), (-0.05, 0.06, 0.02)], 0.08, FILM)
        system = compound.ThinLensSystem([0.1, -0.05], [0.0, 0.06])
        assert model.focal_length == pytest.approx(system.focal_length)
        front, rear = model.principal_planes()
        assert front == pytest.approx(-system.front_principal_plane)
        assert rear == pytest.approx(-system.rear_principal_plane)
        assert model.focus_distance_from_front_principal_plane() == pytest.approx(
            thin_lens.object_distance(system.focal_length, model.rear_image_distance()))

    @pytest.mark.parametrize("build, match", [
        (lambda: CameraModel.pinhole(-1e-3, 0.05, FILM), "aperture_diameter = -0.001"),
        (lambda: CameraModel.pinhole(1e-3, 0.0, FILM), "image_distance = 0.0"),
        (lambda: CameraModel.thin_lens(0.0, 0.01, 0.05, FILM), "focal_length = 0.0"),
        (lambda: CameraModel.thin_lens(0.05, math.nan, 0.05, FILM), "NaN"),
        (lambda: CameraModel.thin_lens(0.05, 0.01, -0.05, FILM), "image_distance = -0.05"),
        (lambda: CameraModel.thick_lens(0.05, 0.01, 0.05, math.inf, FILM), "principal_plane_separation = inf"),
        (lambda: CameraModel.compound([], 0.05, FILM), r"elements = \[\]"),
        (lambda: CameraModel.compound([(0.1, 0.01, 0.02)], 0.05, FILM), r"elements\[0\].behind"),
        (lambda: CameraModel.compound([(0.1, 0.0, 0.02), (0.1, 0.0, 0.02)], 0.05, FILM),
         r"elements\[1\].behind = 0.0 .*no overlap"),
        (lambda: CameraModel.compound([(0.1, 0.0, 0.02), (0.1, 0.03, 0.02), (0.1, 0.02, 0.02)], 0.05, FILM),
         r"elements\[2\].behind = 0.02"),
        (lambda: CameraModel.compound([(0.1, 0.0, 0.0)], 0.05, FILM), r"elements\[0\].diameter = 0.0"),
        (lambda: CameraModel.compound([(0.1, 0.0)], 0.05, FILM), r"elements\[0\] = \(0.1, 0.0\)"),
    ])
    def test_invalid(self, build, match):
        with pytest.raises(ValueError, match=match):
            build()

    def test_ideal_pinhole(self):
        model = CameraModel.pinhole(0.0, 0.05, FILM)
        assert model.ideal
        with pytest.raises(ValueError, match="ideal pinhole"):
            model.on_axis_illuminance(1.0)


class TestPluginValidation:
    """Bad parameters given straight to the Mitsuba plugin fail with the parameter's name."""

    def test_negative_diameter(self, mi):
        with pytest.raises(Exception, match=r"aperture_diameter = -1.0 is out of range"):
            mi.load_dict({"type": PLUGINS["pinhole"], "aperture_diameter": -1.0, "image_distance": 0.05,
                          "film_width": 0.01, "film_height": 0.01,
                          "film": {"type": "hdrfilm", "width": 4, "height": 4, "pixel_format": "luminance"}})

    def test_missing_parameter(self, mi):
        with pytest.raises(Exception, match=r"required parameter 'focal_length' is missing"):
            mi.load_dict({"type": PLUGINS["thin_lens"], "aperture_diameter": 0.01, "image_distance": 0.05,
                          "film_width": 0.01, "film_height": 0.01,
                          "film": {"type": "hdrfilm", "width": 4, "height": 4, "pixel_format": "luminance"}})


class TestFilmInsideTheGlass:
    """A film inside the rear surface's sag is refused in one line (it would render all zeros)."""

    def prescription(self):
        from imageform.optics import lens as real_lens

        return real_lens.prescription_from_table({"surfaces": [
            {"stop": True, "diameter": 14, "thickness": 1},      # the rims pass 15.29 mm
            {"radius": -50, "thickness": 5, "n": 1.5, "diameter": 16},
            {"radius": 25, "thickness": 0, "diameter": 16}]})

    def test_refused_with_the_reach_of_the_glass(self):
        """The rear surface (R = 25 mm, 16 mm clear aperture) reaches 25 - sqrt(25^2 - 8^2) = 1.31456 mm behind
        its vertex: a film 0.5 mm behind the vertex would cut it."""
        film = Film(0.004, 0.004, (4, 4))
        with pytest.raises(ValueError, match=r"image_distance = 0\.5 mm is out of range: the film would cut the "
                                             r"glass .*must be > 1\.31456 mm"):
            CameraModel.lens(self.prescription(), 0.5e-3, film)
        assert CameraModel.lens(self.prescription(), 1.4e-3, film).image_distance == 1.4e-3
