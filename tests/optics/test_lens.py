"""Tests of imageform.optics.lens and imageform.optics.glass: prescriptions, first order, real rays."""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from imageform.optics import compound, glass, lens

LENSES = Path(__file__).resolve().parents[2] / "scenes" / "lenses"
MM = 1e-3
KOLB = ["dgauss.50mm.dat", "telephoto.250mm.dat", "fisheye.10mm.dat"]


def singlet(n=1.5, radius=50.0, thickness=5.0, stop_first=False, diameter=20.0, **extra):
    rows = [{"radius": radius, "thickness": thickness, "n": n, "diameter": diameter},
            {"radius": -radius, "diameter": diameter, "thickness": 2.0}, {"stop": True, "diameter": diameter / 2}]
    if stop_first:
        rows = [{"stop": True, "diameter": diameter / 2, "thickness": 2.0}, rows[0],
                {"radius": -radius, "diameter": diameter}]
    return lens.prescription_from_table({"surfaces": rows, **extra})


class TestGlass:
    def test_schott_nbk7_d_line(self):
        # Schott datasheet: n_d = 1.51680, V_d = 64.17
        g = glass.catalogue_glass("N-BK7")
        assert g.n_d == pytest.approx(1.5168, abs=2e-5)
        assert g.abbe_number() == pytest.approx(64.17, abs=0.05)

    def test_catalogue_prefix(self):
        g = glass.catalogue_glass("OHARA:S-LAH66")
        assert g.name == "OHARA:S-LAH66" and g.n_d == pytest.approx(1.7725, abs=1e-4)

    def test_unknown_glass_names_closest(self):
        with pytest.raises(ValueError, match=r"N-BK8.*unknown.*closest: .*N-BK7"):
            glass.catalogue_glass("N-BK8")

    def test_unknown_catalogue(self):
        with pytest.raises(ValueError, match="catalogue 'ACME' is unknown"):
            glass.catalogue_glass("ACME:N-BK7")

    @given(st.floats(1.4, 2.0), st.floats(20, 90))
    def test_abbe_glass_recovers_its_numbers(self, n_d, abbe):
        g = glass.abbe_glass(n_d, abbe)
        assert g.index(glass.D_LINE) == n_d
        assert g.abbe_number() == pytest.approx(abbe, rel=1e-6)

    @pytest.mark.parametrize("n", [1.0, 0.9, math.nan, 7.0])
    def test_bad_index(self, n):
        with pytest.raises(ValueError, match="n = "):
            glass.fixed_index(n)

    def test_wavelength_out_of_table(self):
        with pytest.raises(ValueError, match="wavelength"):
            glass.AIR.index(300e-9)

    def test_table_interpolation_is_accurate(self):
        """The 1 nm table is exact at its nodes (the catalogue formula, to 1e-12) and a cubic spline between them:
        at the midpoints the error is within the cubic bound ``(5/384) h^4 max|n^(4)|`` (h = 1 nm; ``n^(4)`` of the
        catalogue formula by fourth differences), which linear interpolation, erring by ``(h^2 / 8) |n''|``,
        would exceed (checked: the test tells the two apart)."""
        g = glass.catalogue_glass("SF5")
        medium = glass._factory().create_glass("SF5", "Schott")
        nodes = np.array([400.0, 486.0, 555.0, 656.0, 700.0])
        assert np.max(np.abs(g.index(nodes * 1e-9) - medium.calc_rindex(nodes))) < 1e-12
        mid = nodes + 0.5
        n = medium.calc_rindex
        second = n(mid + 1) - 2 * n(mid) + n(mid - 1)
        fourth = n(mid + 2) - 4 * n(mid + 1) + 6 * n(mid) - 4 * n(mid - 1) + n(mid - 2)
        cubic = 5 / 384 * np.abs(fourth) * 1.5 + 1e-14     # 1.5: n^(4) varies over the +-2 nm stencil
        linear = np.abs(second) / 8
        assert np.all(linear > 10 * cubic)
        assert np.all(np.abs(g.index(mid * 1e-9) - n(mid)) <= cubic)


class TestPrescriptionFiles:
    @pytest.mark.parametrize("name", KOLB)
    def test_kolb_files_load_as_they_are(self, name):
        p = lens.load_prescription(LENSES / name)
        assert sum(s.stop for s in p.surfaces) == 1
        assert p.surfaces[-1].medium.is_air

    def test_dgauss_golden(self):
        # Kolb's double Gauss, scaled to 50 mm: f = 50.358 mm, f/2.03 with the prescribed 17.1 mm stop
        fo = lens.first_order(lens.load_prescription(LENSES / "dgauss.50mm.dat"))
        assert fo.focal_length / MM == pytest.approx(50.358167, abs=1e-6)
        assert fo.back_focal_distance / MM == pytest.approx(36.105905, abs=1e-6)
        assert fo.f_number == pytest.approx(2.030153, abs=1e-6)

    def test_achromat_matches_the_catalogue_data_sheet(self):
        # Thorlabs AC254-100-A: EFL 100.0 mm, BFL 97.1 mm
        fo = lens.first_order(lens.load_prescription(LENSES / "achromat100.toml"))
        assert fo.focal_length / MM == pytest.approx(100.0, abs=0.2)
        assert fo.back_focal_distance / MM == pytest.approx(97.1, abs=0.1)

    def test_achromat_is_achromatic(self):
        p = lens.load_prescription(LENSES / "achromat100.toml")
        f_minus_c = np.ptp(lens.longitudinal_colour(p)[[0, 2]])
        # an N-BK7 singlet of the same focal length shifts by about f / V_d = 1.56 mm
        single = singlet_bk7(radius=103.4)
        assert lens.first_order(single).focal_length == pytest.approx(0.1, rel=0.01)
        singlet_shift = abs(np.diff(lens.longitudinal_colour(single)[[0, 2]])[0])
        assert singlet_shift == pytest.approx(0.1 / 64.17, rel=0.05)
        assert f_minus_c < 0.1 * singlet_shift

    def test_dat_bad_row(self, tmp_path):
        f = tmp_path / "bad.dat"
        f.write_text("29.475 3.76 1.67\n")
        with pytest.raises(ValueError, match="line 1: .* 4 numbers"):
            lens.load_prescription(f)

    def test_unknown_extension(self, tmp_path):
        f = tmp_path / "lens.txt"
        f.write_text("x")
        with pytest.raises(ValueError, match=r"\.toml .* \.dat"):
            lens.load_prescription(f)


def singlet_bk7(radius=51.68):
    return lens.prescription_from_table({"surfaces": [
        {"stop": True, "diameter": 5, "thickness": 2.0},
        {"radius": radius, "thickness": 4.0, "material": "N-BK7", "diameter": 25.0},
        {"radius": -radius, "diameter": 25.0}]})


class TestBadPrescriptions:
    def test_negative_thickness(self):
        with pytest.raises(ValueError, match=r"surfaces\[0\]\.thickness = -1.0 mm is out of range"):
            lens.prescription_from_table({"surfaces": [{"radius": 50, "thickness": -1, "n": 1.5, "diameter": 10},
                                                       {"radius": -50, "diameter": 10}, {"stop": True,
                                                                                         "diameter": 5}]})

    def test_crossing_surfaces(self):
        with pytest.raises(ValueError, match=r"surfaces\[1\] crosses surfaces\[0\] inside the clear aperture"):
            lens.prescription_from_table({"surfaces": [{"radius": 20, "thickness": 1, "n": 1.5, "diameter": 30},
                                                       {"radius": -20, "diameter": 30, "thickness": 2},
                                                       {"stop": True, "diameter": 5}]})

    def test_aperture_larger_than_sphere(self):
        with pytest.raises(ValueError, match=r"surfaces\[0\]\.diameter = 30.0 mm .* larger than the sphere"):
            lens.prescription_from_table({"surfaces": [{"radius": 10, "thickness": 5, "n": 1.5, "diameter": 30},
                                                       {"stop": True, "diameter": 5}]})

    def test_no_stop(self):
        with pytest.raises(ValueError, match="no stop"):
            lens.prescription_from_table({"surfaces": [{"radius": 50, "thickness": 5, "n": 1.5, "diameter": 10},
                                                       {"radius": -50, "diameter": 10}]})

    def test_two_stops(self):
        with pytest.raises(ValueError, match=r"surfaces \[0, 2\] are all stops"):
            lens.prescription_from_table({"surfaces": [{"stop": True, "diameter": 5, "thickness": 1},
                                                       {"radius": 50, "thickness": 5, "n": 1.5, "diameter": 10},
                                                       {"stop": True, "diameter": 5}]})

    def test_unknown_glass(self):
        with pytest.raises(ValueError, match=r"surfaces\[0\]\.material = 'N-BK77' is unknown.*closest"):
            lens.prescription_from_table({"surfaces": [{"radius": 50, "thickness": 5, "material": "N-BK77",
                                                        "diameter": 10}, {"radius": -50, "diameter": 10},
                                                       {"stop": True, "diameter": 5}]})

    def test_index_not_above_one(self):
        with pytest.raises(ValueError, match=r"surfaces\[0\]\.n = 0.9 is out of range"):
            lens.prescription_from_table({"surfaces": [{"radius": 50, "thickness": 5, "n": 0.9, "diameter": 10},
                                                       {"radius": -50, "diameter": 10}, {"stop": True,
                                                                                         "diameter": 5}]})

    def test_stop_in_glass(self):
        with pytest.raises(ValueError, match="the stop must lie in air"):
            lens.prescription_from_table({"surfaces": [{"radius": 50, "thickness": 5, "n": 1.5, "diameter": 10},
                                                       {"stop": True, "diameter": 5, "thickness": 1},
                                                       {"radius": -50, "diameter": 10}]})

    def test_glass_behind_the_last_surface(self):
        with pytest.raises(ValueError, match="last surface must have air behind it"):
            lens.prescription_from_table({"surfaces": [{"stop": True, "diameter": 5, "thickness": 1},
                                                       {"radius": 50, "thickness": 5, "n": 1.5, "diameter": 10}]})

    def test_unimageable_focus(self):
        p = singlet()
        fo = lens.first_order(p)
        with pytest.raises(ValueError, match="focus_distance = .* forms no real image"):
            lens.focus_image_distance(p, 0.5 * fo.front_focal_distance)

    def test_f_number_beyond_the_rims(self):
        p = lens.load_prescription(LENSES / "dgauss.50mm.dat")
        with pytest.raises(ValueError,
                           match=r"f_number = 1 is out of range: a rim would clip the axial beam.*at most 16\.99 mm"):
            lens.stop_diameter_for_f_number(p, 1.0)


class TestFirstOrder:
    def test_thick_lens_formula(self):
        # Smith (2008) eq. 3.19: phi = (n-1)(c1 - c2) + (n-1)^2 t c1 c2 / n
        n, r, t = 1.5, 0.05, 0.005
        phi = (n - 1) * (2 / r) - (n - 1) ** 2 * t / (n * r * r)
        fo = lens.first_order(singlet(n, r / MM, t / MM))
        assert fo.focal_length == pytest.approx(1 / phi, rel=1e-12)

    def test_thin_limit_is_the_thin_lens(self):
        # thickness -> 0: the principal planes meet at the vertex and f is the lensmaker's
        p = singlet(1.5, 50.0, 1e-6, diameter=0.01)
        fo = lens.first_order(p)
        assert fo.focal_length == pytest.approx(0.05, rel=1e-6)
        assert fo.front_principal_plane == pytest.approx(0.0, abs=1e-8)

    @pytest.mark.parametrize("name", KOLB + ["achromat100.toml"])
    def test_against_optiland(self, name):
        from imageform.validate.outside import optiland_first_order

        p = lens.load_prescription(LENSES / name)
        ours = lens.first_order(p)
        theirs = optiland_first_order(p)
        for key, value in theirs.items():
            assert getattr(ours, key) == pytest.approx(value, rel=1e-9, abs=1e-12), key

    def test_gaussian_imaging_from_the_principal_planes(self):
        # image distance from the matrix == Gauss's formula between the principal planes
        p = lens.load_prescription(LENSES / "dgauss.50mm.dat")
        fo = lens.first_order(p)
        for s in (0.5, 2.0, 10.0):
            s_from_p = s + fo.front_principal_plane
            s_i = 1 / (1 / fo.focal_length - 1 / s_from_p)
            assert lens.image_distance(p, s) == pytest.approx(fo.rear_principal_plane + s_i - p.last_vertex,
                                                              rel=1e-12)
            assert lens.magnification(p, s) == pytest.approx(-s_i / s_from_p, rel=1e-12)

    def test_two_thin_lenses_limit(self):
        # two nearly thin singlets 50 mm apart: the compound model's focal length (eq. 35)
        rows = []
        for behind in (0.0, 0.05):
            rows.append({"radius": 100.0, "thickness": 1e-6, "n": 1.5, "diameter": 0.02})
            rows.append({"radius": -100.0, "thickness": (50.0 - 1e-6) if behind == 0 else 1.0, "diameter": 0.02})
        rows.append({"stop": True, "diameter": 0.01})
        fo = lens.first_order(lens.prescription_from_table({"surfaces": rows}))
        expected = compound.ThinLensSystem([0.1, 0.1], [0.0, 0.05]).focal_length
        assert fo.focal_length == pytest.approx(expected, rel=1e-6)

    def test_f_number_resizes_the_stop(self):
        p = lens.load_prescription(LENSES / "dgauss.50mm.dat")
        q = p.with_stop(lens.stop_diameter_for_f_number(p, 4.0))
        assert lens.first_order(q).f_number == pytest.approx(4.0, rel=1e-12)


class TestRealRays:
    @settings(max_examples=30, deadline=None)
    @given(st.floats(0.0, 0.9), st.floats(1.3, 1.9))
    def test_snell_at_a_flat_interface(self, sin_in, n):
        p = lens.prescription_from_table({"surfaces": [{"stop": True, "diameter": 50, "thickness": 1},
                                                       {"radius": 0, "thickness": 5, "n": n, "diameter": 50},
                                                       {"radius": 0, "diameter": 50}]})
        d = np.array([[0.0, sin_in, math.sqrt(1 - sin_in**2)]])
        pts, dd, alive, path = lens.trace(p, np.array([[0.0, 0.0, -1e-3]]), d, record=True)
        assert alive[0]
        # inside the glass: n sin = sin_in; out again in air: the direction is restored
        inside = (path[2, 0] - path[1, 0])
        inside /= np.linalg.norm(inside)
        assert n * inside[1] == pytest.approx(sin_in, abs=1e-12)
        assert dd[0] == pytest.approx(d[0], abs=1e-12)

    def test_total_internal_reflection_kills_the_ray(self):
        # leaving glass (n = 1.5) at 45 deg: n sin = 1.06 > 1, and at 40 deg (0.96) it passes
        d = np.array([[0.0, math.sin(math.radians(45)), math.cos(math.radians(45))],
                      [0.0, math.sin(math.radians(40)), math.cos(math.radians(40))]])
        from drjit.llvm.ad import Float64

        from imageform.optics.lens.surfaces import refract

        out, _, _, ok = refract(tuple(Float64(d[:, i]) for i in range(3)), (0.0, 0.0, -1.0), 1.5)
        assert list(np.asarray(ok)) == [False, True]
        assert np.asarray(out[1])[1] == pytest.approx(1.5 * math.sin(math.radians(40)), abs=1e-12)

    def test_paraxial_limit(self):
        # a marginal ray 1 um high from infinity crosses the axis at the back focal distance
        p = lens.load_prescription(LENSES / "dgauss.50mm.dat")
        fo = lens.first_order(p)
        pts, d, alive = lens.trace(p, np.array([[0.0, 1e-6, -1e-3]]), np.array([[0.0, 0.0, 1.0]]))
        crossing = pts[0, 2] - pts[0, 1] / d[0, 1] * d[0, 2]
        assert crossing - p.last_vertex == pytest.approx(fo.back_focal_distance, rel=1e-7)

    def test_reverse_trace_retraces(self):
        p = lens.load_prescription(LENSES / "dgauss.50mm.dat")
        o = np.array([[0.0, 3e-3, -1e-3], [1e-3, -2e-3, -1e-3]])
        d = np.array([[0.0, -0.05, 1.0], [0.01, 0.02, 1.0]])
        pts, dd, alive = lens.trace(p, o, d)
        back, db, alive_b = lens.trace(p, pts + 1e-3 * dd, -dd, reverse=True)
        assert alive.all() and alive_b.all()
        assert lens.to_plane(back, db, -1e-3) == pytest.approx(o, abs=1e-12)

    def test_far_side_of_a_sphere_is_not_the_surface(self):
        # a long air gap before a strongly curved surface: the ray must meet the vertex cap, not the far side
        p = lens.load_prescription(LENSES / "telephoto.250mm.dat")
        _, _, alive, path = lens.trace(p, np.array([[0.0, 1e-3, -1e-3]]), np.array([[0.0, 0.0, 1.0]]), clip=False,
                                       record=True)
        assert alive[0]
        assert path[4, 0, 2] == pytest.approx(p.vertices[4], abs=1e-4)

    def test_spot_matches_optiland_in_its_convention(self):
        """The achromat on axis: our RMS radius over the paraxial pupil against optiland's, within twice the two
        programs' changes from 201^2 to 401^2 rays."""
        from imageform.validate.outside import optiland_spot_rms

        p = lens.load_prescription(LENSES / "achromat100.toml")
        fo = lens.first_order(p)
        z = p.last_vertex + fo.back_focal_distance
        ours = {n: lens.spot_rms_radius(p, ("angle", 0.0), z, samples=n, pupil="paraxial")[0] for n in (201, 401)}
        theirs = {n: optiland_spot_rms(p, fo.back_focal_distance, 0.0, grid=n) for n in (201, 401)}
        bound = 2 * (abs(ours[401] - ours[201]) + abs(theirs[401] - theirs[201]))
        assert abs(ours[401] - theirs[401]) <= bound

    @pytest.mark.parametrize("name, degrees", [("dgauss.50mm.dat", 10.0), ("dgauss.50mm.dat", 20.0),
                                               ("fisheye.10mm.dat", 60.0)])
    def test_distortion_matches_optiland(self, name, degrees):
        """Chief-ray distortion at the paraxial focus against optiland's chief ray with iterative (real) ray
        aiming to 1e-12 of the pupil, converted to optiland's +y field: equal to 1e-9 (the two aiming
        tolerances, moved through the lens, are far below it)."""
        import warnings

        from imageform.validate.outside import optiland_lens

        p = lens.load_prescription(LENSES / name)
        fo = lens.first_order(p)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            op = optiland_lens(p, fo.back_focal_distance, field_angles_deg=(0.0, degrees))
            op.set_ray_aiming("iterative", max_iter=50, tol=1e-12)
            op.trace_generic(Hx=0.0, Hy=1.0, Px=0.0, Py=0.0, wavelength=0.5875618)
            height = -float(np.asarray(op.surface_group.y)[-1].ravel()[0]) * MM
        paraxial = -fo.focal_length * math.tan(math.radians(degrees))
        ours = lens.distortion(p, [math.radians(degrees)])[0]
        assert ours == pytest.approx((height - paraxial) / paraxial, abs=1e-9)

    def test_field_curves_vanish_on_axis(self):
        p = lens.load_prescription(LENSES / "dgauss.50mm.dat")
        t, s = lens.field_curves(p, [1e-4])
        assert abs(t[0]) < 1e-9 and abs(s[0]) < 1e-9

    def test_relative_illumination_of_a_thin_singlet_is_the_disk_view_factor(self):
        """A thin singlet with its stop at the lens: the quadrature over the real exit pupil equals the exact view
        factor of the exit pupil's disk (illuminance.film_illuminance_exact), within twice its grid change."""
        from imageform.optics import illuminance

        p = lens.prescription_from_table({"surfaces": [{"stop": True, "diameter": 0.5, "thickness": 1e-3},
                                                       {"radius": 1e4, "thickness": 0.1, "n": 1.5, "diameter": 40},
                                                       {"radius": -1e4, "diameter": 40}]})
        fo = lens.first_order(p)
        z = p.last_vertex + lens.image_distance(p, math.inf)
        r = 0.5 * fo.focal_length
        fine, _ = lens.relative_illumination(p, [r], z, grid=400)
        coarse, _ = lens.relative_illumination(p, [r], z, grid=200)
        d = z - fo.exit_pupil_position
        exact = illuminance.film_illuminance_exact(1.0, fo.exit_pupil_diameter, d, r) / \
            illuminance.film_illuminance_exact(1.0, fo.exit_pupil_diameter, d, 0.0)
        assert abs(fine[0] - exact) <= 2 * abs(fine[0] - coarse[0])

    def test_small_pupils_are_found(self):
        """At f/22 on axis the film irradiance of a uniform scene is ``pi L sin^2(theta)`` (a cone, by symmetry),
        with ``theta`` the widest angle from the film point whose reversed ray passes the lens, found here by
        bisection on single traced rays; the quadrature (its pupil region seeded by the paraxial exit pupil, so
        a pupil smaller than a coarse cell is not missed) agrees within the midpoint rule's rim error."""
        p = lens.load_prescription(LENSES / "dgauss.50mm.dat")
        p = p.with_stop(lens.stop_diameter_for_f_number(p, 22.0))
        z = p.last_vertex + lens.image_distance(p, math.inf)
        film = np.array([[0.0, 0.0, z]])

        def passes(theta):
            d = np.array([[0.0, math.sin(theta), -math.cos(theta)]])
            return bool(lens.trace(p, film, d, reverse=True)[2][0])

        lo, hi = 0.0, 0.2
        assert passes(lo) and not passes(hi)
        for _ in range(50):
            lo, hi = ((lo + hi) / 2, hi) if passes((lo + hi) / 2) else (lo, (lo + hi) / 2)
        exact = math.pi * math.sin(lo) ** 2
        grid = 400
        e = lens.film_irradiance(p, (0.0, 0.0, z), grid=grid)
        # the midpoint rule errs only in the cells the pupil's rim cuts: a circle of radius rho meets at most
        # 4 (2 pi rho / h + 1) cells of side h, each off by at most h^2 w_max (w = cos^2 / r^2 <= 1 / dist^2)
        x0, x1, _, _ = lens.pupil_region(p, (0.0, 0.0, z))
        h = (x1 - x0) / grid
        dist = z - lens.rear_plane_z(p)
        rho = dist * math.tan(lo)
        assert abs(e - exact) <= 4 * (2 * math.pi * rho / h + 1) * h * h / dist ** 2

    def test_exit_pupil_bounds_hold_every_passing_ray(self):
        # every ray through the real pupil from a film point lies inside the rectangle of its bin
        p = lens.load_prescription(LENSES / "dgauss.50mm.dat")
        fo = lens.first_order(p)
        z_film = p.last_vertex + fo.back_focal_distance
        z_s, bounds = lens.exit_pupil_bounds(p, z_film, 0.022, bins=16, grid=64)
        rng = np.random.default_rng(3)
        for r in rng.uniform(0, 0.022, 12):
            # a square twice the rear element's clear aperture, on the rear plane
            half = 2 * p.surfaces[-1].semi_diameter
            gx, gy = np.meshgrid(np.linspace(-half, half, 300), np.linspace(-half, half, 300))
            pts = np.stack([gx.ravel(), gy.ravel(), np.full(gx.size, lens.rear_plane_z(p))], axis=-1)
            _, _, alive = lens.trace(p, pts, pts - np.array([r, 0.0, z_film]), reverse=True)
            b = bounds[min(int(r / 0.022 * 16), 15)]
            inside = (pts[:, 0] >= b[0]) & (pts[:, 0] <= b[1]) & (pts[:, 1] >= b[2]) & (pts[:, 1] <= b[3])
            assert alive.any() and np.all(inside[alive])


class TestFirstOrderCache:
    """First-order data, index tables and the on-axis quadrature are computed once per prescription (the
    sidecar would otherwise rebuild the paraxial matrices about 1,100 times per render)."""

    def test_first_order_computed_once(self, monkeypatch):
        # a new value of the loaded lens: its store is empty (the reader's checks filled the loaded one's)
        p = dataclasses.replace(lens.load_prescription(LENSES / "dgauss.50mm.dat"))
        calls = []
        original = glass.Medium.index
        monkeypatch.setattr(glass.Medium, "index", lambda self, w: calls.append(1) or original(self, w))
        first = lens.first_order(p)
        n = len(calls)
        assert n > 0
        for _ in range(5):
            assert lens.first_order(p) is first
            lens.working_f_number(p, 1.0)
            lens.image_distance(p, 1.0)
        assert len(calls) == n      # no index looked up again, no matrix rebuilt

    def test_cache_follows_the_prescription(self):
        p = lens.load_prescription(LENSES / "dgauss.50mm.dat")
        fo = lens.first_order(p)
        stopped = p.with_stop(lens.stop_diameter_for_f_number(p, 8))
        # a new stop: a new entrance pupil (f/2.03 -> f/8), the same focal length
        assert lens.first_order(stopped).f_number == pytest.approx(8, rel=1e-9)
        assert fo.f_number == pytest.approx(2.03, abs=0.01)
        assert lens.first_order(stopped).focal_length == pytest.approx(fo.focal_length, rel=1e-12)
        # another wavelength is another entry: N-BK7's dispersion shortens the F-line focal length
        bk7 = singlet_bk7()
        assert lens.first_order(bk7, 486.1e-9).focal_length < lens.first_order(bk7).focal_length

    def test_cached_arrays_are_read_only(self):
        p = lens.load_prescription(LENSES / "dgauss.50mm.dat")
        n_before, _ = p.indices()
        with pytest.raises(ValueError, match="read-only"):
            n_before[0] = 2.0

    def test_film_irradiance_quadrature_once_and_linear(self, monkeypatch):
        from imageform.optics.lens import pupils

        p = lens.load_prescription(LENSES / "dgauss.50mm.dat")
        point = (0.0, 0.0, p.last_vertex + lens.image_distance(p, 1.0))
        one = lens.film_irradiance(p, point, 1.0, grid=64)
        traced = []
        monkeypatch.setattr(pupils, "trace", lambda *a, **k: traced.append(1))
        assert lens.film_irradiance(p, point, 250.0, grid=64) == 250.0 * one
        assert traced == []
