"""Lens optimisation (optics.lens.optimize): Dr.Jit gradients of the real-ray merit against finite differences,
the focal-length solve, the pupil quadrature, the one-line refusals, the TOML round trip, and (slow) optima."""

import dataclasses
import math
import tomllib

import numpy as np
import pytest

from imageform import resources
from imageform.optics.glass import C_LINE, D_LINE, F_LINE
from imageform.optics.lens import first_order, load_prescription, prescription_from_table
from imageform.optics.lens.optimize import (
    SpotMerit,
    optimization,
    parse_variables,
    pupil_samples,
    shape_factor,
)
from imageform.optics.lens.paraxial import solve_last_curvature
from imageform.optics.lens.prescription import TOML_HEADER, prescription_to_toml, write_prescription
from imageform.outputs import OutputError
from imageform.units import MM

ROUNDING = 1e-13
"""Relative rounding of the merit (Float64, spot about the paraxial focus): measured about 2e-14."""


def singlet_with_rear_stop():
    """A dispersive singlet with the stop behind it (the entrance pupil is the stop's image through the lens)."""
    return prescription_from_table({"name": "test", "surfaces": [
        {"radius": 40.0, "thickness": 3.0, "n": 1.62, "abbe": 60.0, "diameter": 16.0},
        {"radius": -120.0, "thickness": 5.0, "diameter": 16.0},
        {"stop": True, "diameter": 8.0}]})


def singlet(r1=60.0, r2=-300.0):
    """A 2 mm singlet of N-BK7's d-line index (no catalogue to load), stop at the front vertex."""
    return prescription_from_table({"name": "singlet", "surfaces": [
        {"stop": True, "diameter": 10.0},
        {"radius": r1, "thickness": 2.0, "n": 1.5168, "diameter": 12.0},
        {"radius": r2, "diameter": 12.0}]})


def central_difference_check(m, keys):
    """Reverse-mode gradient against central differences at two steps (see the callers for the bound)."""
    value, grad = m.evaluate(m.x0)
    assert value > 0 and grad.shape == (len(keys),)
    h = 1e-4
    for j in range(len(keys)):
        e = np.zeros(len(keys))
        e[j] = 1.0

        def central(step, e=e):
            return (m.evaluate(m.x0 + step * e, False)[0] - m.evaluate(m.x0 - step * e, False)[0]) / (2 * step)

        fd1, fd2 = central(h), central(2 * h)
        bound = 2 * abs(fd2 - fd1) / 3 + 2 * ROUNDING * value / h
        assert abs(grad[j] - fd1) <= bound, (keys[j], grad[j], fd1, bound)
        assert abs(grad[j]) > 10 * bound      # the comparison means something


def test_gradient_of_a_bending_matches_central_differences():
    """The singlet's bending with f held: d(RMS)/d(c_1 f) by Dr.Jit's reverse mode against central differences.

    Bound: FD(h) = g + c h^2 + O(h^4), so its truncation is (FD(2h) - FD(h)) / 3, taken twice; plus the rounding
    of the merit, 2 ROUNDING M / (2h) per difference (both ends)."""
    central_difference_check(SpotMerit(singlet(), ["surfaces.1.radius"], focal_length=0.1, f_number=10),
                             ["surfaces.1.radius"])


@pytest.mark.slow
def test_gradient_matches_central_differences():
    """Reverse-mode Dr.Jit gradient of the merit against central differences at two steps, for a curvature and
    thicknesses in front of the stop (they move the entrance pupil), two fields, two wavelengths, f held (the rear
    radius solved) and the f-number set; the bound as in the fast test."""
    p = singlet_with_rear_stop()
    keys = ["surfaces.0.radius", "surfaces.0.thickness", "surfaces.1.thickness"]
    m = SpotMerit(p, keys, fields=(0.0, math.radians(3.0)), wavelengths=(F_LINE, C_LINE), focal_length=0.08,
                  f_number=6.0)
    central_difference_check(m, keys)


def test_focal_length_solve_holds_the_efl():
    """The solved last curvature gives the prescribed focal length in the paraxial engine's first-order data."""
    p = singlet(50.0, -400.0)
    nb, na = p.indices(D_LINE)
    curv = [s.curvature for s in p.surfaces]
    thick = [s.thickness for s in p.surfaces]
    c = solve_last_curvature(curv, thick, list(nb), list(na), 2, 1 / 0.09)
    solved = singlet(50.0, 1 / c / MM)
    assert first_order(solved).focal_length == pytest.approx(0.09, rel=1e-12)


def hyperbolic_singlet(conic, n=1.5):
    """A flat front and a rear of R = -25 mm and ``conic`` behind a front stop: with ``conic = -n^2`` the rear is
    the Cartesian hyperboloid that brings the parallel rays in the glass to one point (Descartes; the
    hyperbola's eccentricity is n), so its spot is rounding only."""
    return prescription_from_table({"surfaces": [
        {"stop": True, "diameter": 16, "thickness": 1}, {"radius": 0, "thickness": 4, "n": n, "diameter": 18},
        {"radius": -25, "diameter": 18, "conic": conic}]})


def test_an_aspheres_merit_is_not_its_vertex_spheres():
    """The merit traces the kernel's own shapes: the Cartesian hyperboloid's RMS spot is rounding only (below
    ROUNDING of f, the merit's relative rounding times the spot's scale), its vertex sphere's is not (third-order
    spherical aberration of a 16 mm beam at f = 50 mm: tens of micrometres, > 1e-4 of f)."""
    f = first_order(hyperbolic_singlet(0.0)).focal_length
    merits = {k: SpotMerit(hyperbolic_singlet(k), ["surfaces.2.radius"]) for k in (0.0, -2.25)}
    merit = {k: m.evaluate(m.x0, False)[0] for k, m in merits.items()}
    assert merit[-2.25] < ROUNDING * f
    assert merit[0.0] > 1e-4 * f


@pytest.mark.slow
def test_the_shipped_aspheres_merit_is_not_its_vertex_spheres():
    """The shipped AL50100 (conic and r^4..r^8 terms; the review's case, where the merit ignored them) at its
    stop: its spot is under 1/100 of its vertex sphere's (the design corrects spherical aberration;
    test_zemax.py checks the same at the design index). Slow: N-BK7's catalogue and the asphere kernel (5 s)."""
    asphere = load_prescription(resources.lens_path("al50100.zmx"))
    sphere = dataclasses.replace(asphere, surfaces=tuple(dataclasses.replace(s, conic=0.0, aspheric=())
                                                         for s in asphere.surfaces))
    rms = [m.evaluate(m.x0, False)[0] for m in (SpotMerit(q, ["surfaces.1.radius"]) for q in (asphere, sphere))]
    assert rms[0] < 0.01 * rms[1], rms


@pytest.mark.slow
def test_gradient_through_an_asphere_matches_central_differences():
    """Dr.Jit's gradient through the even asphere's Newton intersection (its last step carries the implicit
    derivative) with respect to the conic and the vertex curvature, against central differences (the bound of
    central_difference_check), at k = -1, away from the optimum."""
    keys = ["surfaces.2.radius", "surfaces.2.conic"]
    central_difference_check(SpotMerit(hyperbolic_singlet(-1.0), keys, rings=4, azimuths=4), keys)


def test_optimising_a_conic_finds_the_cartesian_hyperboloid():
    """From the sphere (k = 0), L-BFGS-B on the rear conic alone reaches -n^2 within twice its remaining Newton
    step plus the merit's rounding in k (the merit is quadratic in k - k* about its zero, so the rounding floor of
    the mean square, ROUNDING^2 of the start's, bounds |k - k*| by ROUNDING / |d rms / dk| at the start: far below
    1e-6), and the spot falls below 1e-6 of its start. On axis the spot is symmetric: 4 rings of 4 azimuths."""
    n = 1.5
    result = optimization(hyperbolic_singlet(0.0, n), ["surfaces.2.conic"], rings=4, azimuths=4)
    k = result.values["surfaces.2.conic"]
    assert result.converged, result.message
    assert abs(k + n * n) <= 2 * result.remaining["surfaces.2.conic"] + 1e-6, (k, result.remaining)
    assert result.merit < 1e-6 * result.initial_merit
    assert result.prescription.surfaces[2].conic == k


def test_the_focal_length_solve_sees_the_r2_term():
    """An r^2 term on the solved surface adds 2 a_1 to its paraxial curvature: the optimised lens (first_order
    reads Surface.paraxial_curvature) keeps f, and its vertex radius is not the sphere's solution."""
    table = {"surfaces": [{"stop": True, "diameter": 10.0},
                          {"radius": 60.0, "thickness": 2.0, "n": 1.5168, "diameter": 12.0},
                          {"radius": -300.0, "diameter": 12.0, "aspheric": [1e-3]}]}
    p = prescription_from_table(table)
    m = SpotMerit(p, ["surfaces.1.radius"], focal_length=0.09)
    lens = m.prescription(m.x0)
    assert first_order(lens).focal_length == pytest.approx(0.09, rel=1e-12)
    sphere = SpotMerit(prescription_from_table({"surfaces": [dict(r) for r in table["surfaces"][:2]] + [
        {"radius": -300.0, "diameter": 12.0}]}), ["surfaces.1.radius"], focal_length=0.09)
    # 2 a_1 = 2e-3 /mm = 2 /m: the vertex curvatures differ by it
    assert 1 / sphere.prescription(sphere.x0).surfaces[2].radius - 1 / lens.surfaces[2].radius == \
        pytest.approx(2.0, rel=1e-9)


def test_pupil_samples_integrate_the_disk():
    """Gauss rings in rho^2 with equal azimuths: <rho^2k> = 1/(k+1) exact for 2k <= 2 (2 rings - 1), and
    <x^4> = <rho^4> <cos^4> = (1/3)(3/8) with enough azimuths."""
    xy, w = pupil_samples(4, 8)
    assert w.sum() == pytest.approx(1.0, abs=1e-15)
    r2 = np.sum(xy**2, axis=1)
    for k in range(1, 8):
        assert np.sum(w * r2**k) == pytest.approx(1 / (k + 1), abs=1e-14)
    assert np.sum(w * xy[:, 0] ** 4) == pytest.approx(1 / 8, abs=1e-14)
    assert np.sum(w * r2**8) != pytest.approx(1 / 9, abs=1e-6)     # beyond degree 7 the rule is not exact


def test_hexapolar_pattern_is_optilands():
    """The hexapolar pattern against optiland's own ``"hexapolar"`` distribution: the same points in the same
    order, to the rounding of the two programs' angles and radii (``2 pi m / (6 i)`` against ``linspace(0, 2 pi,
    6 i + 1)``: a few ulp of 2 pi, times a radius <= 1, so 8 ulp of 2 pi bound it), with equal weights."""
    import warnings

    from optiland.distribution import create_distribution

    from imageform.optics.lens.optimize import hexapolar_samples

    for rings in (1, 3, 6):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            theirs = create_distribution("hexapolar")
            theirs.generate_points(num_rings=rings)
        xy, w = hexapolar_samples(rings)
        assert xy.shape == (len(np.asarray(theirs.x)), 2)
        bound = 8 * 2 * math.pi * 2.0 ** -53
        assert np.max(np.abs(xy[:, 0] - np.asarray(theirs.x, float))) <= bound
        assert np.max(np.abs(xy[:, 1] - np.asarray(theirs.y, float))) <= bound
        assert np.all(w == w[0]) and w.sum() == pytest.approx(1.0, abs=1e-15)


@pytest.mark.parametrize("keys, text", [
    (["surfaces.0.radius"], "surface 0 is the stop"),
    (["surfaces.9.radius"], "out of range: the lens has surfaces 0..2"),
    (["surfaces.1.bend"], "must be \"surfaces.<i>.radius\", "),
    (["surfaces.0.conic"], "surface 0 is the stop"),
    (["surfaces.1.radius", "surfaces.1.radius"], "is given twice"),
    (["surfaces.2.thickness"], "the last thickness is not part of the lens"),
    ([], "name at least one key"),
    ("surfaces.1.radius", "must be a list of keys"),
])
def test_bad_variables_are_refused_in_one_line(keys, text):
    with pytest.raises(ValueError, match=text) as error:
        parse_variables(singlet(), keys)
    assert "\n" not in str(error.value)


@pytest.mark.parametrize("kwargs, text", [
    ({"focal_length": -0.1}, "focal_length = -0.1 is out of range"),
    ({"f_number": 0}, "f_number = 0 is out of range"),
    ({"fields": (2.0,)}, "fields = .* is out of range"),
    ({"wavelengths": (1e-6,)}, "wavelengths = .* is out of range"),
    ({"focal_length": 0.1, "variables": ["surfaces.2.radius"]}, "focal_length is held by solving this radius"),
])
def test_bad_settings_are_refused_in_one_line(kwargs, text):
    keys = kwargs.pop("variables", ["surfaces.1.radius"])
    with pytest.raises(ValueError, match=text) as error:
        SpotMerit(singlet(), keys, **kwargs)
    assert "\n" not in str(error.value)
    with pytest.raises(ValueError, match="merit = 'wavefront' is invalid"):
        optimization(singlet(), keys, merit="wavefront")


def test_toml_round_trip(tmp_path):
    """A prescription written as TOML reads back to the same lens: catalogue, n-V and fixed-index media, the stop."""
    p = prescription_from_table({"name": "mixed \"lens\"", "fresnel": True, "surfaces": [
        {"radius": 41.234567890123, "thickness": 3.1, "material": "N-BK7", "diameter": 16.0},
        {"radius": -120.0, "thickness": 2.0, "n": 1.6204, "abbe": 60.32, "diameter": 16.0},
        {"radius": 0.0, "thickness": 1.0, "n": 1.5, "diameter": 16.0},
        {"radius": -300.0, "thickness": 1.0, "diameter": 16.0},
        {"stop": True, "thickness": 2.0, "diameter": 8.0},
        {"radius": -60.0, "thickness": 1.5, "material": "SCHOTT:N-F2", "diameter": 14.0},
        {"radius": -200.0, "diameter": 14.0}]})
    text = prescription_to_toml(p)
    assert text.startswith(TOML_HEADER + "\n")
    assert prescription_from_table(tomllib.loads(text)) == p
    path = write_prescription(p, tmp_path / "lens.toml")
    back = load_prescription(path)
    assert back == p
    write_prescription(p, path)                       # a file imageform wrote is replaced
    foreign = tmp_path / "mine.toml"
    foreign.write_text("# my notes\n")
    with pytest.raises(OutputError, match="exists and was not written by imageform"):
        write_prescription(p, foreign)
    assert foreign.read_text() == "# my notes\n"
    with pytest.raises(ValueError, match="must end in .toml"):
        write_prescription(p, tmp_path / "lens.dat")


def test_toml_round_trip_of_aspheres():
    """Conic and aspheric terms are written (mm^(1-2i)) and read back to the same surfaces: the coefficients to a
    few ulps (SI to mm and back is two roundings each way), everything else exactly; the text holds the mm
    values the reader was given."""
    p = prescription_from_table({"surfaces": [
        {"radius": 20, "thickness": 4, "n": 1.6, "diameter": 14, "conic": -0.5, "aspheric": [0, -1e-5, 3.3e-8]},
        {"radius": 60, "thickness": 3, "diameter": 14},
        {"stop": True, "diameter": 6, "thickness": 3},
        {"radius": 0, "thickness": 4, "n": 1.6, "diameter": 14, "aspheric": [-0.02, 3e-6]},
        {"radius": -18, "thickness": 0, "diameter": 14, "conic": -1.5}]})
    text = prescription_to_toml(p)
    assert "conic = -0.5" in text and "conic = -1.5" in text
    back = prescription_from_table(tomllib.loads(text))
    for a, b in zip(p.surfaces, back.surfaces, strict=True):
        assert (a.radius, a.thickness, a.semi_diameter, a.conic, a.medium) == \
            (b.radius, b.thickness, b.semi_diameter, b.conic, b.medium)
        assert len(a.aspheric) == len(b.aspheric)
        assert np.allclose(a.aspheric, b.aspheric, rtol=4 * 2.0 ** -52, atol=0)
    assert [s.aspheric[:1] for s in back.surfaces][3] == (-0.02 * MM ** -1,)


def shape(values):
    return shape_factor(1 / values["surfaces.1.radius"], 1 / values["surfaces.2.radius"])


def shape_uncertainty(result):
    """How far q moves when each radius moves by the optimiser's remaining Newton step. The step is exact for a
    quadratic merit; the bounds allow it a factor 2 (the merit's cubic term over the step)."""
    moved = [shape(result.values | {key: result.values[key] + step}) for key, step in result.remaining.items()]
    return sum(abs(m - shape(result.values)) for m in moved)


@pytest.mark.slow
def test_singlet_optimum_is_found_from_either_side():
    """The bending optimum does not depend on the start (within the optimisers' remaining steps), holds f, sizes the
    stop for the f-number, and does not move with a finer pupil quadrature (12 rings x 16 azimuths)."""
    results = [optimization(singlet(r1, r2), ["surfaces.1.radius"], focal_length=0.1, f_number=10)
               for r1, r2 in ((100.0, -100.0), (45.0, 600.0))]
    q = [shape(r.values) for r in results]
    tolerance = sum(shape_uncertainty(r) for r in results)
    assert abs(q[0] - q[1]) <= 2 * tolerance
    for r in results:
        assert r.converged and r.merit < r.initial_merit
        fo = first_order(r.prescription)
        assert fo.focal_length == pytest.approx(0.1, rel=1e-12)
        assert fo.f_number == pytest.approx(10.0, rel=1e-12)
        assert 0.09 < r.image_distance < 0.1
    fine = optimization(singlet(100.0, -100.0), ["surfaces.1.radius"], focal_length=0.1, f_number=10, rings=12,
                        azimuths=16)
    assert abs(shape(fine.values) - q[0]) <= 2 * (shape_uncertainty(fine) + shape_uncertainty(results[0]))


def test_seidel_sum_of_a_thin_lens_is_welfords_quadratic():
    """For a thin lens (t = 0) at infinity the Seidel sum on the paraxial marginal ray equals Welford's thin-lens
    form at every bending, so its minimum is q_min = 2 (n^2 - 1) / (n + 2) (an independent check of both)."""
    from imageform.optics.lens.optimize import minimum_spherical_shape, seidel_spherical

    n, y, phi = 1.6, 0.004, 1 / 0.08
    for q in (-1.5, -0.3, 0.0, 0.7, 2.0):
        # c1 - c2 = phi / (n - 1), c1 + c2 = q (c1 - c2)
        d = phi / (n - 1)
        c1, c2 = (q + 1) * d / 2, (q - 1) * d / 2
        s = seidel_spherical([c1, c2], [0.0, 0.0], [1.0, n], [n, 1.0], y)
        welford = y**4 * phi**3 / 4 * ((n / (n - 1))**2 + (n + 2) / (n * (n - 1)**2) * q**2
                                       - 4 * (n + 1) / (n * (n - 1)) * q + (3 * n + 2) / n)
        assert s == pytest.approx(welford, rel=1e-12)
    q_min = minimum_spherical_shape(n)
    assert q_min == pytest.approx(2 * (n + 1) * (n - 1) / (n + 2), rel=1e-15)
    # the quadratic's vertex: b q^2 - c q, b = (n+2)/(n(n-1)^2), c = 4(n+1)/(n(n-1))
    assert q_min == pytest.approx(4 * (n + 1) / (n * (n - 1)) / (2 * (n + 2) / (n * (n - 1) ** 2)), rel=1e-12)


def test_a_radius_that_starts_out_of_range_is_refused_with_its_value_and_range():
    """A paraboloid front (R = 10 mm, k = -1) of 24 mm: a valid lens whose curvature, 100 /m, lies beyond the
    optimiser's bound 1 / semi_diameter = 83.3 /m (the rim on the vertex sphere)."""
    p = prescription_from_table({"surfaces": [
        {"radius": 10, "thickness": 9, "n": 1.5, "diameter": 24, "conic": -1.0},
        {"radius": 0, "thickness": 1, "diameter": 24}, {"stop": True, "diameter": 8}]})
    with pytest.raises(ValueError, match=r"'surfaces.0.radius' starts out of range: its curvature 100 /m must lie "
                                         r"in \[-83.3333, 83.3333\] /m") as error:
        SpotMerit(p, ["surfaces.0.radius"])
    assert "\n" not in str(error.value)


def test_a_focal_length_in_mm_is_refused_naming_its_unit_and_the_value_meant():
    # 100 where 0.1 m (100 mm) was meant: the entrance pupil of f/10 would be 10 m wide; refused before any work,
    # naming the key, its unit and the plausible intended value
    with pytest.raises(ValueError, match=r"^focal_length = 100 m ") as error:
        optimization(singlet(), ["surfaces.1.radius"], focal_length=100, f_number=10)
    message = str(error.value)
    assert "0.1 m (100 mm)" in message and "\n" not in message
    with pytest.raises(ValueError, match=r"^focal_length = 100 m "):
        optimization(singlet(), ["surfaces.1.radius"], focal_length=100)


def test_an_f_number_that_loses_the_rays_is_named():
    # f/0.6 at f = 100 mm: an entrance pupil of 83 mm on a 12 mm lens: the rays miss it
    with pytest.raises(ValueError, match=r"^f_number = 0.6 .* entrance pupil") as error:
        optimization(singlet(), ["surfaces.1.radius"], focal_length=0.1, f_number=0.6)
    assert "\n" not in str(error.value)


def _gaps(p):
    """The least axial gap (m) between neighbouring surfaces over their common clear aperture, and the least
    ``|R| - semi_diameter`` of the curved surfaces: both >= 0 for a physical lens."""
    z = p.vertices
    gap = min(float(np.min(z[i + 1] + b.sag(h) - z[i] - a.sag(h)))
              for i, (a, b) in enumerate(zip(p.surfaces[:-1], p.surfaces[1:], strict=True))
              for h in [np.linspace(0.0, min(a.semi_diameter, b.semi_diameter), 101)])
    rim = min(abs(s.radius) - s.semi_diameter for s in p.surfaces if s.radius != 0)
    return gap, rim


def test_the_optimiser_stays_inside_the_physical_domain():
    # a thickness and a radius free, the focal length held by the last radius: the merit falls as the lens thins,
    # towards a lens whose surfaces cross (and whose solved radius gets smaller than its rim). The optimiser must
    # stay where every clear aperture fits and the edge is not negative, and say whether it converged
    result = optimization(singlet(), ["surfaces.1.thickness", "surfaces.1.radius"], focal_length=0.1, f_number=10)
    gap, rim = _gaps(result.prescription)
    assert gap >= -1e-12 and rim >= 0
    assert result.merit <= result.initial_merit
    assert isinstance(result.reason, str) and result.reason and "\n" not in result.reason
    if result.converged:
        assert "verified" in result.reason


def test_converged_means_a_verified_local_optimum():
    # one iteration is not an optimum: converged is False and the reason says why; a full run is verified: the
    # merit at each value +- the final step is worse, by more than the merit's rounding
    short = optimization(singlet(), ["surfaces.1.radius"], focal_length=0.1, f_number=10, max_iterations=1)
    assert not short.converged and short.reason
    full = optimization(singlet(), ["surfaces.1.radius"], focal_length=0.1, f_number=10)
    assert full.converged, full.reason
    m = SpotMerit(singlet(), ["surfaces.1.radius"], focal_length=0.1, f_number=10)
    c = 1.0 / full.values["surfaces.1.radius"]
    x = c * m.scale
    h = full.steps["surfaces.1.radius"] * m.scale
    assert h > 0
    centre = m.evaluate([x], False)[0]
    for side in (-1, 1):
        assert m.evaluate([x + side * h], False)[0] > centre * (1 + ROUNDING)


def test_a_start_outside_the_physical_domain_names_what_put_it_there():
    # f = 8 mm from a 97 mm singlet: the solve bends the rear surface to a radius (4.4 mm) smaller than its 6 mm rim
    with pytest.raises(ValueError, match=r"not physical: focal_length = 0.008 m \(which sets surfaces.2.radius\) "
                                         r"would make surfaces.2 .* smaller than its clear aperture") as error:
        optimization(singlet(), ["surfaces.1.radius"], focal_length=0.008, f_number=10)
    assert "\n" not in str(error.value)
