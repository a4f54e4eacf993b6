"""Defects of the real-lens analysis, each with a test that failed before its fix, and the behaviours of the lens
package that had no test."""

import json
import math
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

from imageform import jsonio
from imageform.optics import lens

LENSES = Path(__file__).resolve().parents[2] / "scenes" / "lenses"
MM = 1e-3


@pytest.fixture(scope="module")
def dgauss():
    return lens.load_prescription(LENSES / "dgauss.50mm.dat")


class TestFieldCurves:
    def test_rays_that_die_at_a_rim_give_no_focus(self, dgauss):
        """At 20 deg the tangential pair a full pupil radius either side of the chief ray loses a ray to a rim
        (checked here by tracing the pair): that field's tangential focus is unknown (NaN), not a crossing of a
        dead ray's line. The sagittal pair of the same field and a small step on axis still give finite foci."""
        theta = math.radians(20)
        fo = lens.first_order(dgauss)
        field = lens.object_field(math.inf, theta)
        o_c, d_c = lens.aim_chief_ray(dgauss, field)
        centre = lens.to_plane(o_c, d_c, fo.entrance_pupil_position).reshape(3)[:2]
        eps = fo.entrance_pupil_diameter / 2
        xy = np.array([centre + (0.0, eps), centre - (0.0, eps)])
        o, d = lens.object_rays(dgauss, field, xy, fo.entrance_pupil_position, lens.front_cap_z(dgauss) - 1e-3)
        _, _, alive = lens.trace(dgauss, o, d)
        assert not alive.all()                              # the premise: a ray of the pair is vignetted
        t, _ = lens.field_curves(dgauss, [theta], step=1.0)
        assert math.isnan(t[0])
        t0, s0 = lens.field_curves(dgauss, [1e-4])
        assert math.isfinite(t0[0]) and math.isfinite(s0[0])


class TestDistantObjects:
    @pytest.mark.parametrize("distance_m, degrees", [(200.0, 5.0), (20.0, 15.0), (2.0, 5.0)])
    def test_chief_ray_of_a_distant_point_passes_the_stop_centre(self, dgauss, distance_m, degrees):
        """A point 200 m away at 5 deg, or 20 m at 15 deg, must not be refused ("no real chief ray reaches
        the stop"): aimed in direction space, its chief ray crosses the stop plane within 1 nm of the axis, and
        its spot is predicted."""
        h = distance_m * math.tan(math.radians(degrees))
        field = ("point", (0.0, h, -distance_m))
        o, d = lens.aim_chief_ray(dgauss, field)
        _, _, alive, path = lens.trace(dgauss, o.reshape(1, 3), d.reshape(1, 3), record=True)
        assert alive.all()
        assert abs(path[dgauss.stop_index, 0, 1]) < 1e-9
        z_film = dgauss.last_vertex + lens.image_distance(dgauss, distance_m)
        rms, _ = lens.spot_rms_radius(dgauss, field, z_film, samples=41)
        assert 0 < rms < 1 * MM

    def test_a_field_no_ray_passes_raises_the_documented_error(self, dgauss):
        """A prediction that cannot be made raises RayAimingError (a ValueError), which callers report missing."""
        with pytest.raises(lens.RayAimingError):
            lens.spot_rms_radius(dgauss, ("angle", math.radians(80)), dgauss.last_vertex + 0.04, samples=21)
        assert issubclass(lens.RayAimingError, ValueError)


def dgauss_text(stop_diameter_mm=None, rows=None):
    text = (LENSES / "dgauss.50mm.dat").read_text()
    if stop_diameter_mm is None:
        return text
    lines = []
    for line in text.splitlines():
        fields = line.split("#", 1)[0].split()
        if len(fields) == 4 and float(fields[0]) == 0 and float(fields[2]) == 0:
            line = f"{fields[0]} {fields[1]} {fields[2]} {stop_diameter_mm}"
        lines.append(line)
    return "\n".join(lines)


class TestStopAgainstTheRims:
    def test_a_prescribed_stop_wider_than_the_rims_is_refused(self):
        """The double Gauss with a 40 mm stop must not be accepted (f/0.868). The largest stop whose axial
        beam passes every rim is 16.99 mm (real rays; independently, the axial rays 1 um inside and outside that
        height at the stop are traced below), and the message names it."""
        with pytest.raises(ValueError, match=r"out of range: a rim would clip the axial beam.*at most 16\.99 mm"):
            lens.prescription_from_dat(dgauss_text(40.0))
        with pytest.raises(ValueError, match=r"stop_diameter = 40 mm is out of range.*at most 16\.99 mm"):
            lens.load_prescription(LENSES / "dgauss.50mm.dat").with_stop(40 * MM)

    def test_the_largest_stop_is_where_axial_rays_start_to_die(self, dgauss):
        """Independent of the bisection: axial rays from infinity through a wide-open stop, traced by the public
        trace, pass below the largest stop's height and die just above it."""
        largest = lens.largest_stop_diameter(dgauss)
        opened = lens.prescription_from_dat(dgauss_text(16.0))      # any stop the rims pass
        heights = np.linspace(0.5, 16.0, 8000) * MM
        o = np.stack([np.zeros_like(heights), heights, np.full_like(heights, -1e-3)], -1)
        _, _, alive_unclipped, path = lens.trace(opened, o, np.array([0.0, 0.0, 1.0]), record=True, clip=False)
        at_stop = np.abs(path[opened.stop_index, :, 1])
        rims_pass = alive_unclipped.copy()                          # met every surface's vertex hemisphere
        for k, s in enumerate(opened.surfaces):
            if not s.stop:
                rims_pass &= np.hypot(path[k, :, 0], path[k, :, 1]) <= s.semi_diameter
        assert rims_pass[0] and not rims_pass[-1]
        edge = at_stop[np.argmin(rims_pass)]                       # the first ray a rim stops
        assert 2 * edge == pytest.approx(largest, abs=2 * (at_stop[1] - at_stop[0]) + 1e-9)

    def test_the_shipped_lenses_pass(self):
        for name in ("dgauss.50mm.dat", "telephoto.250mm.dat", "fisheye.10mm.dat", "achromat100.toml"):
            lens.load_prescription(LENSES / name)


class TestSurfaceLimit:
    def test_a_million_rows_are_refused_before_work(self):
        """A 10^6-row lens file must not run for minutes: It is refused at row MAX_SURFACES + 1, at once."""
        row = "50.0 5.0 1.5 20.0\n-50.0 5.0 1.0 20.0\n"
        text = "0 1.0 0 5.0\n" + row * 500_000
        start = time.perf_counter()
        with pytest.raises(ValueError, match=rf"more than {lens.MAX_SURFACES} surface rows.*at most "
                                             rf"{lens.MAX_SURFACES}"):
            lens.prescription_from_dat(text)
        assert time.perf_counter() - start < 2.0

    def test_table_rows_are_limited_too(self):
        rows = [{"radius": 0, "thickness": 1, "diameter": 10}] * (lens.MAX_SURFACES + 1)
        with pytest.raises(ValueError, match=rf"at most {lens.MAX_SURFACES}"):
            lens.prescription_from_table({"surfaces": rows})

    @pytest.mark.slow
    def test_bounds_of_the_longest_lens_build(self):
        """A lens as long as allowed (the stop and MAX_SURFACES - 2 surfaces of glass and air) builds its
        exit-pupil bounds within a minute (compiling the unrolled kernel is most of it), in kernel calls between
        which Python can be interrupted."""
        rows = [{"stop": True, "diameter": 10, "thickness": 1}]
        # thin lenses of alternating sign (R = +-5 m), glass and air 0.5 mm thick
        rows += [{"radius": 5000.0 * (1 if i % 4 in (0, 3) else -1), "thickness": 0.5,
                  "n": 1.5 if i % 2 == 0 else 1.0, "diameter": 30} for i in range(lens.MAX_SURFACES - 2)]
        rows = [{k: v for k, v in r.items() if not (k == "n" and v == 1.0)} for r in rows]
        p = lens.prescription_from_table({"surfaces": rows})
        start = time.perf_counter()
        z = p.last_vertex + 0.05
        _, bounds = lens.exit_pupil_bounds(p, z, 0.005, bins=4, grid=16)
        assert time.perf_counter() - start < 60.0 and np.all(bounds[:, 0] < bounds[:, 1])


class TestAfocal:
    def test_an_afocal_lens_gives_its_error_without_a_warning(self, tmp_path, capsys):
        """A glass plate (zero power) is refused in one line, with no numpy "divide by zero" printed before it."""
        from imageform.cli import main

        path = tmp_path / "plate.toml"
        path.write_text('[[surfaces]]\nstop = true\ndiameter = 10\nthickness = 2\n[[surfaces]]\nradius = 0\n'
                        'thickness = 5\nn = 1.5\ndiameter = 20\n[[surfaces]]\nradius = 0\ndiameter = 20\n')
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            assert main(["lens", str(path), "-o", str(tmp_path / "out")]) == 2
            p = lens.load_prescription(path)
            for function in (lens.image_distance, lens.magnification, lens.working_f_number):
                with pytest.raises(ValueError, match="afocal"):
                    function(p, 1.0)
        err = capsys.readouterr().err
        assert "afocal" in err and "divide" not in err


class TestValues:
    def test_prescription_json_round_trip(self):
        """Through the project's strict JSON writer and back: the same (equal, hashable) prescription."""
        for name in ("achromat100.toml", "dgauss.50mm.dat"):
            p = lens.load_prescription(LENSES / name).with_stop(blades=6)
            back = lens.Prescription.from_json(json.loads(jsonio.json_text(p.to_json())))
            assert back == p and hash(back) == hash(p)

    def test_working_f_number_against_the_pupil_magnification_form(self, dgauss):
        """Smith (2008) sec. 6.3: ``N_w = N (1 - m / m_p)`` with ``N = f / D_EP``, ``m`` the magnification and
        ``m_p = D_XP / D_EP`` the pupil magnification (a different route from the marginal ray's slope), at
        infinity (``N_w = N``) and at 2 m and 0.5 m."""
        fo = lens.first_order(dgauss)
        m_p = fo.exit_pupil_diameter / fo.entrance_pupil_diameter
        assert lens.working_f_number(dgauss) == pytest.approx(fo.f_number, rel=1e-12)
        for s in (2.0, 0.5):
            m = lens.magnification(dgauss, s)
            assert lens.working_f_number(dgauss, s) == pytest.approx(fo.f_number * (1 - m / m_p), rel=1e-9)

    def test_entrance_pupil_solid_angle_of_a_bare_stop_is_the_disk_formula(self):
        """A stop in front of a weak lens of wide rims: the entrance pupil is the stop (radius a), and its solid
        angle from an axial point at distance d is ``2 pi (1 - d / sqrt(d^2 + a^2))``. The midpoint quadrature errs
        only in the cells the rim cuts: at most ``4 pi a h w_max`` (perimeter / h cells of area h^2, integrand at
        most ``w_max = 1 / d^2``) for cell size h."""
        a, d = 5 * MM, 0.1
        p = lens.prescription_from_table({"surfaces": [{"stop": True, "diameter": 2 * a / MM, "thickness": 1},
                                                       {"radius": 1e4, "thickness": 2, "n": 1.5, "diameter": 100},
                                                       {"radius": -1e4, "diameter": 100}]})
        samples = 201
        omega = lens.entrance_pupil_solid_angle(p, (0.0, 0.0, -d), samples=samples)
        exact = 2 * math.pi * (1 - d / math.hypot(d, a))
        _, _, _, xy = lens.pupil_rays(p, ("point", (0.0, 0.0, -d)), samples=samples)
        h = float(np.min(np.diff(np.unique(xy[:, 0]))))
        assert abs(omega - exact) <= 4 * math.pi * a * h / d ** 2

    def test_paraxial_chief_ray_and_lagrange_invariant(self, dgauss):
        """The paraxial chief ray crosses the stop's centre; the Lagrange invariant H = nu_bar y - nu y_bar is the
        same at every surface, and in the image plane ``-H / (n' u')`` is the paraxial image height
        ``-f tan(theta)``."""
        theta = math.radians(3)
        y_bar, nu_bar = lens.chief_ray(dgauss, theta)
        y, nu = lens.marginal_ray(dgauss)
        k = dgauss.stop_index
        assert abs(y_bar[k]) < 1e-15
        h = lens.lagrange_invariant(dgauss, theta)
        after = nu_bar * y - nu * y_bar                     # at every surface, after refraction
        assert np.allclose(after, h, rtol=1e-10, atol=0)
        fo = lens.first_order(dgauss)
        # the marginal ray crosses the axis in the image plane: there H = -n' u' h'
        assert -h / nu[-1] == pytest.approx(-fo.focal_length * math.tan(theta), rel=1e-9)

    def test_disk_diameter_from_rms(self):
        """A sampled uniform disk of radius 1: its RMS radius gives back the diameter 2."""
        rng = np.random.default_rng(0)
        r = np.sqrt(rng.random(200_000))
        rms = math.sqrt(np.mean(r ** 2))
        assert lens.disk_diameter_from_rms(rms) == pytest.approx(2.0, rel=3 * 0.5 / math.sqrt(200_000) * 2)
