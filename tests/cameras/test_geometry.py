"""Deterministic geometry of the sensors: hand-picked samples, no noise.

Every expected value comes from imageform.optics (conjugates, the 3-D map, the
Scheimpflug construction, the paraxial ray-transfer model) or from the contract.
Mitsuba computes in single precision: tolerances are a few float32 ulps of the
lengths involved.
"""

import math

import numpy as np
import pytest

from imageform.cameras import CameraModel, Film, sensor_dict
from imageform.optics import compound, imaging_3d, tilted_planes

FILM = Film(width=0.012, height=0.008, pixels=(12, 8))
TOL = 8 * 0.55 * 2.0**-24  # m: 8 float32 ulps of the 0.55 m object distances (observed: 7.5e-8 m)
SAMPLES_AP = [(0.5, 0.5), (0.1, 0.2), (0.9, 0.5), (0.3, 0.85), (0.75, 0.05)]


def load(mi, model, pose=((0, 0, 0), (0, 0, 1), (0, 1, 0))):
    return mi.load_dict(sensor_dict(model, *pose))


def trace(mi, sensor, film_samples, aperture_samples):
    """Rays for every (film sample, aperture sample) pair: origins, directions (N x 3), weights."""
    pairs = [(f, a) for f in film_samples for a in aperture_samples]
    fs = mi.Point2f([p[0][0] for p in pairs], [p[0][1] for p in pairs])
    aps = mi.Point2f([p[1][0] for p in pairs], [p[1][1] for p in pairs])
    ray, weight = sensor.sample_ray(0.0, 0.5, fs, aps)
    return np.array(ray.o).T, np.array(ray.d).T, np.array(weight).ravel()


def film_point_camera(model, sample):
    """Camera-frame film point for a position sample (contract's pixel formula, continuous)."""
    film = model.film
    u = sample[0] * film.width - film.width / 2 + film.shift[0]
    v = film.height / 2 - sample[1] * film.height + film.shift[1]
    return film.point(model.film_z, u, v)


def camera_to_world_default(p):
    """Default pose (look along +z, up +y): right = forward x up = -x."""
    return np.array([-p[0], p[1], p[2]])


def distance_to_rays(point, origins, directions):
    d = directions / np.linalg.norm(directions, axis=1, keepdims=True)
    w = point - origins
    return np.linalg.norm(w - (w * d).sum(1, keepdims=True) * d, axis=1)


class TestPinhole:
    def test_chief_ray_through_aperture_centre(self, mono):
        model = CameraModel.pinhole(0.002, 0.05, FILM)
        o, d, w = trace(mono, load(mono, model), [(0.5, 0.5)], [(0.5, 0.5)])
        assert o[0] == pytest.approx([0, 0, 0], abs=1e-9)
        assert d[0] == pytest.approx([0, 0, 1], abs=1e-7)
        assert w[0] == pytest.approx(math.pi * 0.001**2 / 0.05**2, rel=1e-6)

    def test_corner_directions(self, mono):
        # top-left of the upright image looks at the top-left of the scene (as seen from the camera)
        model = CameraModel.pinhole(0.002, 0.05, FILM)
        _, d, _ = trace(mono, load(mono, model), [(0.0, 0.0), (1.0, 1.0)], [(0.5, 0.5)])
        right, up = np.array([-1.0, 0, 0]), np.array([0, 1.0, 0])
        top_left, bottom_right = d
        assert top_left @ right / top_left[2] == pytest.approx(-0.006 / 0.05, rel=1e-6)
        assert top_left @ up / top_left[2] == pytest.approx(0.004 / 0.05, rel=1e-6)
        assert bottom_right @ right / bottom_right[2] == pytest.approx(0.006 / 0.05, rel=1e-6)

    def test_as_formed_corner(self, mono):
        film = Film(width=0.012, height=0.008, pixels=(12, 8), readout="as_formed")
        model = CameraModel.pinhole(0.002, 0.05, film)
        _, d, _ = trace(mono, load(mono, model), [(0.0, 0.0)], [(0.5, 0.5)])
        assert d[0] @ np.array([-1.0, 0, 0]) > 0 and d[0][1] < 0  # inverted: looks right and down

    def test_rays_pass_through_hole(self, mono):
        model = CameraModel.pinhole(0.002, 0.05, FILM)
        o, d, _ = trace(mono, load(mono, model), [(0.2, 0.7)], SAMPLES_AP)
        assert np.all(np.hypot(o[:, 0], o[:, 1]) <= 0.001 + 1e-9)
        assert np.all(o[:, 2] == pytest.approx(0.0, abs=1e-9))
        # and they come from the film point in a straight line
        x = camera_to_world_default(film_point_camera(model, (0.2, 0.7)))
        assert distance_to_rays(x, o, d).max() < TOL

    def test_weight_is_cos4_over_distance(self, mono):
        model = CameraModel.pinhole(0.0, 0.05, FILM)  # ideal: weight = cos^2 / r^2 per unit hole area
        _, d, w = trace(mono, load(mono, model), [(0.0, 0.0)], [(0.5, 0.5)])
        cos = d[0][2]
        assert w[0] == pytest.approx(cos**4 / 0.05**2, rel=1e-5)

    def test_shifted_film_centre(self, mono):
        film = Film(width=0.012, height=0.008, pixels=(12, 8), shift=(0.005, 0.0))
        model = CameraModel.pinhole(0.0, 0.05, film)
        _, d, _ = trace(mono, load(mono, model), [(0.5, 0.5)], [(0.5, 0.5)])
        # the image centre shows what lies right of the axis, at tan = 5/50
        assert d[0] @ np.array([-1.0, 0, 0]) / d[0][2] == pytest.approx(0.1, rel=1e-6)


class TestThinLens:
    F, SI = 0.05, 0.055

    def conjugate_world(self, model, sample):
        x = film_point_camera(model, sample)
        notes = np.array([x[0], x[1], -x[2]])  # notes frame: image space z > 0
        obj = imaging_3d.object_point(model.focal_length, notes)
        return camera_to_world_default(np.array([obj[0], obj[1], -obj[2]]))

    @pytest.mark.parametrize("sample", [(0.5, 0.5), (0.0, 0.0), (0.9, 0.3)])
    def test_rays_meet_at_conjugate(self, mono, sample):
        model = CameraModel.thin_lens(self.F, self.F / 2.8, self.SI, FILM)
        o, d, _ = trace(mono, load(mono, model), [sample], SAMPLES_AP)
        target = self.conjugate_world(model, sample)
        assert target[2] == pytest.approx(0.55, rel=1e-12)
        assert distance_to_rays(target, o, d).max() < TOL

    def test_film_in_focal_plane_gives_parallel_rays(self, mono):
        model = CameraModel.thin_lens(self.F, self.F / 2.8, self.F, FILM)
        _, d, _ = trace(mono, load(mono, model), [(0.2, 0.4)], SAMPLES_AP)
        assert np.ptp(d, axis=0) == pytest.approx([0, 0, 0], abs=1e-6)

    def test_film_inside_focal_length_virtual_conjugate(self, mono):
        model = CameraModel.thin_lens(self.F, self.F / 2.8, 0.04, FILM)
        o, d, _ = trace(mono, load(mono, model), [(0.8, 0.1)], SAMPLES_AP)
        target = self.conjugate_world(model, (0.8, 0.1))
        assert target[2] < 0  # virtual: behind the lens
        assert distance_to_rays(target, o, d).max() < TOL

    def test_tilted_film_conjugates_on_scheimpflug_plane(self, mono):
        film = Film(width=0.012, height=0.008, pixels=(12, 8), tilt=(math.radians(8), math.radians(-5)))
        model = CameraModel.thin_lens(self.F, self.F / 2.8, self.SI, film)
        sensor = load(mono, model)
        samples = [(0.1, 0.1), (0.9, 0.2), (0.5, 0.9), (0.3, 0.6)]
        conj = []
        for s in samples:
            o, d, _ = trace(mono, sensor, [s], SAMPLES_AP)
            target = self.conjugate_world(model, s)
            assert distance_to_rays(target, o, d).max() < TOL
            conj.append(target)
        conj = np.array(conj)
        normal = np.cross(conj[1] - conj[0], conj[2] - conj[0])
        assert abs(np.dot(conj[3] - conj[0], normal / np.linalg.norm(normal))) < 1e-9
        # the Scheimpflug construction on that object plane gives back the film plane
        to_notes = np.diag([-1.0, 1.0, -1.0])  # world (default pose) -> notes frame
        sol = tilted_planes.scheimpflug_image_plane(self.F, to_notes @ conj[0], to_notes @ normal)
        _, _, _, film_normal = model.film_frame()
        film_normal_notes = np.array([film_normal[0], film_normal[1], -film_normal[2]])
        film_normal_notes *= np.sign(film_normal_notes[2])
        assert sol.image_normal == pytest.approx(film_normal_notes, abs=1e-9)


class TestThickLens:
    @pytest.mark.parametrize("delta", [0.012, -0.008])
    def test_conjugate_from_principal_planes(self, mono, delta):
        model = CameraModel.thick_lens(0.05, 0.02, 0.055, delta, FILM)
        o, d, _ = trace(mono, load(mono, model), [(0.3, 0.6)], SAMPLES_AP)
        x = film_point_camera(model, (0.3, 0.6))
        # relative to the rear plane the film point is at S_I; its conjugate is 0.55 in front of the front plane
        notes = np.array([x[0], x[1], -(x[2] - model.elements[0].z_back)])
        obj = imaging_3d.object_point(0.05, notes)
        target = camera_to_world_default(np.array([obj[0], obj[1], -obj[2]]))
        assert target[2] == pytest.approx(0.55)
        assert distance_to_rays(target, o, d).max() < TOL
        assert np.all(np.abs(o[:, 2]) < 1e-9)  # rays leave from the front principal plane


class TestCompound:
    ELEMENTS = [(0.1, 0.0, 0.03), (-0.08, 0.02, 0.025), (0.06, 0.04, 0.03)]

    def test_ray_agrees_with_ray_transfer(self, mono):
        model = CameraModel.compound(self.ELEMENTS, 0.07, FILM)
        o, d, w = trace(mono, load(mono, model), [(0.3, 0.2), (0.6, 0.9)], SAMPLES_AP)
        system = compound.ThinLensSystem([e[0] for e in self.ELEMENTS], [e[1] for e in self.ELEMENTS])
        film_points = [film_point_camera(model, s) for s in [(0.3, 0.2), (0.6, 0.9)] for _ in SAMPLES_AP]
        for origin, direction, weight, xfilm in zip(o, d, w, film_points, strict=True):
            if weight == 0:
                continue
            origin_cam = camera_to_world_default(origin)
            dir_cam = camera_to_world_default(direction)
            # optics frame: z towards the film; slope dr/dz_optics = -dr/dz_camera
            heights, slopes = system.trace(origin_cam[:2], -dir_cam[:2] / dir_cam[2])
            at_film = heights[-1] + slopes[-1] * 0.07
            assert at_film == pytest.approx(xfilm[:2], abs=TOL)

    def test_vignetting_stops_rays(self, mono):
        tight = [(0.1, 0.0, 0.03), (0.1, 0.03, 0.002)]
        model = CameraModel.compound(tight, 0.04, FILM)
        _, _, w = trace(mono, load(mono, model), [(0.0, 0.0)], [(0.5, 0.5), (0.05, 0.05), (0.95, 0.5)])
        # the rear element is 2 mm wide: the samples are on it, but the front element stops none of
        # the chief-ray bundle near the axis; the corner bundle is cut by the front rim
        model_wide = CameraModel.compound([(0.1, 0.0, 0.003), (0.1, 0.03, 0.03)], 0.04, FILM)
        _, _, w2 = trace(mono, load(mono, model_wide), [(0.0, 0.0)], [(0.05, 0.05), (0.95, 0.5)])
        assert np.all(w > 0)
        assert np.all(w2 == 0)


ROUND_TRIP = {
    "pinhole": lambda: CameraModel.pinhole(0.002, 0.05, FILM),
    "thin_lens": lambda: CameraModel.thin_lens(0.05, 0.02, 0.06, FILM),
    "thick_lens": lambda: CameraModel.thick_lens(0.05, 0.02, 0.055, -0.01, FILM),
    "compound": lambda: CameraModel.compound(TestCompound.ELEMENTS, 0.07, FILM),
    "tilted_shifted": lambda: CameraModel.thin_lens(0.05, 0.02, 0.055, Film(
        width=0.012, height=0.008, pixels=(12, 8), shift=(0.002, -0.001), tilt=(math.radians(9), math.radians(4)),
        readout="as_formed")),
}


class TestCameraLightRoundTrip:
    """A camera ray hits a scene point p; light tracing from p through the same front-element point
    lands on the film point the camera ray started from (the weights are checked statistically in
    test_radiometry)."""

    @pytest.mark.parametrize("name", sorted(ROUND_TRIP))
    def test_round_trip(self, mono, name):
        mi = mono
        model = ROUND_TRIP[name]()
        sensor = load(mi, model)
        film_samples = [(0.21, 0.33), (0.8, 0.7), (0.5, 0.5), (0.05, 0.95)]
        o, d, w = trace(mi, sensor, film_samples, [(0.4, 0.6), (0.7, 0.3)])
        keep = w > 0
        assert keep.sum() >= 4
        o, d = o[keep], d[keep]
        expected_uv = np.array([(s[0] * 12, s[1] * 8) for s in film_samples for _ in range(2)])[keep]
        t = (0.7 - o[:, 2]) / d[:, 2]                    # hit the plane z = 0.7
        p = o + d * t[:, None]
        # aperture sample that reproduces the front-element point o
        radius0 = model.elements[0].radius
        o_cam = np.array([camera_to_world_default(x) for x in o])
        sq = mi.warp.uniform_disk_to_square_concentric(mi.Point2f(o_cam[:, 0] / radius0, o_cam[:, 1] / radius0))
        it = mi.Interaction3f()
        it.p = mi.Point3f(p[:, 0], p[:, 1], p[:, 2])
        it.time = 0.0
        ds, weight = sensor.sample_direction(it, sq)
        uv = np.array(ds.uv).T
        assert uv == pytest.approx(expected_uv, abs=2e-3)   # pixels (float32 through a chain)
        assert np.all(np.array(ds.pdf) > 0) and np.all(np.array(weight).ravel() > 0)
        assert np.array(ds.p).T == pytest.approx(o, abs=1e-6)
