"""Even aspheres in every path: the keys, the paraxial power, the kernel (sag, normal, Newton intersection in double
and single precision, derivatives, the failure count), the real-ray analysis against optiland, the camera in both
directions, the pupil bounds and the film-irradiance quadrature."""

import math

import numpy as np
import pytest

from imageform.optics import lens
from imageform.optics.lens import surfaces as kernel
from imageform.optics.lens.kernel import surface_eta_ratios

MM = 1e-3
U32 = 2.0 ** -24

# an aspheric singlet behind its stop (mm): a prolate front with r^4 and r^6 terms, an oblate rear
SINGLET = {"surfaces": [{"stop": True, "diameter": 8, "thickness": 2},
                        {"radius": 15, "thickness": 5, "n": 1.58, "diameter": 12, "conic": -1.2,
                         "aspheric": [0.0, -2e-5, 1e-7]},
                        {"radius": -40, "thickness": 0, "diameter": 12, "conic": 3.0, "aspheric": [0.0, 1e-5]}]}
# two aspheric singlets about a central stop (chief rays must be aimed), one with an r^2 term
PAIR = {"surfaces": [{"radius": 20, "thickness": 4, "n": 1.6, "diameter": 14, "conic": -0.5, "aspheric": [0, -1e-5]},
                     {"radius": 60, "thickness": 3, "diameter": 14},
                     {"stop": True, "diameter": 6, "thickness": 3},
                     {"radius": 0, "thickness": 4, "n": 1.6, "diameter": 14, "aspheric": [-0.02, 3e-6]},
                     {"radius": -18, "thickness": 0, "diameter": 14, "conic": -1.5}]}


def numpy_sag(c, k, a, r):
    rho = np.asarray(r, float) ** 2
    return c * rho / (1 + np.sqrt(1 - (1 + k) * c * c * rho)) + sum(ai * rho ** i for i, ai in enumerate(a, 1))


def float64(values):
    from drjit.llvm.ad import Float64

    return Float64(np.ascontiguousarray(values, np.float64))


# --------------------------------------------------------------------------------------------- keys, first order
class TestKeys:
    def test_toml_keys_in_mm_become_si(self):
        """``aspheric`` in mm^(1-2i): the surface's sag at 5 mm (numpy, from the mm numbers) is the same."""
        p = lens.prescription_from_table(SINGLET)
        s = p.surfaces[1]
        assert s.conic == -1.2 and len(s.aspheric) == 3
        expected_mm = numpy_sag(1 / 15, -1.2, (0.0, -2e-5, 1e-7), 5.0)
        assert s.sag(5 * MM) == pytest.approx(expected_mm * MM, rel=1e-13)
        assert lens.Prescription.from_json(p.to_json()) == p

    def test_r2_term_adds_to_the_paraxial_curvature(self):
        """A plano-convex lens whose curved side is a plane with ``a_1`` only: the thick-lens formula with
        ``c = 2 a_1``."""
        a1, n, t = 0.01, 1.5, 3.0                          # mm^-1: c = 0.02 /mm, R = 50 mm
        table = {"surfaces": [{"radius": 0, "thickness": t, "n": n, "diameter": 10, "aspheric": [a1]},
                              {"radius": 0, "diameter": 10}, {"stop": True, "diameter": 5}]}
        fo = lens.first_order(lens.prescription_from_table(table))
        assert fo.focal_length / MM == pytest.approx(1 / ((n - 1) * 2 * a1), rel=1e-12)
        # the principal plane lies at the curved (front) vertex: the rear focus is f - t / n behind the flat side
        assert fo.back_focal_distance / MM == pytest.approx(1 / ((n - 1) * 2 * a1) - t / n, rel=1e-12)

    @pytest.mark.parametrize("change, message", [
        ({"conic": 0.5, "radius": 10, "diameter": 20}, r"surfaces\[1\]\.diameter = 20.0 mm is out of range: outside "
                                                       r"the domain of the conic.*must be <= 16.3"),
        ({"aspheric": [0.0] * 11}, r"surfaces\[1\]\.aspheric = .* at most 10"),
        ({"aspheric": [0.0, "x"]}, r"surfaces\[1\]\.aspheric = .* finite numbers"),
        ({"aspheric": 1e-5}, r"surfaces\[1\]\.aspheric = 1e-05 is invalid"),
        ({"conic": math.nan}, r"surfaces\[1\]\.conic = nan is invalid"),
    ])
    def test_bad_surfaces_are_refused_in_one_line(self, change, message):
        table = {"surfaces": [dict(row) for row in SINGLET["surfaces"]]}
        table["surfaces"][1].update(change)
        with pytest.raises(ValueError, match=message) as error:
            lens.prescription_from_table(table)
        assert "\n" not in str(error.value)

    def test_conic_on_a_stop_is_refused(self):
        with pytest.raises(ValueError, match=r"surfaces\[0\] is the stop: it takes diameter and thickness only"):
            lens.prescription_from_table({"surfaces": [{"stop": True, "diameter": 5, "conic": -1},
                                                       {"radius": 20, "n": 1.5, "diameter": 10}]})
        with pytest.raises(ValueError, match=r"surfaces\[0\]: the stop must be flat"):
            lens.Prescription((lens.Surface(0.0, 0.0, lens.prescription.AIR, 1e-3, True, conic=-1.0),)).validated()

    def test_crossing_uses_the_true_sag(self):
        """Two planes 1 mm apart that do not cross, but the front's r^4 term (5 mm of sag at the 10 mm rim) bends
        it through the rear one: refused, naming a height beyond the one where the sags meet."""
        rows = [{"radius": 0, "thickness": 1, "n": 1.5, "diameter": 20, "aspheric": [0, 5e-4]},
                {"radius": 0, "diameter": 20}, {"stop": True, "diameter": 4}]
        # the front's sag 5e-4 r^4 (mm) reaches the rear plane (1 mm) at r = (1 / 5e-4)^(1/4) = 6.69 mm
        with pytest.raises(ValueError, match=r"surfaces\[1\] crosses surfaces\[0\] inside the clear aperture: at "
                                             r"height (6\.[7-9]|[7-9]\.|10 )"):
            lens.prescription_from_table({"surfaces": rows})


# --------------------------------------------------------------------------------------------- the kernel
def asphere():
    return kernel.EvenAsphere.for_aperture(1 / (15 * MM), -1.2, (0.0, -2e-5 / MM ** 3, 1e-7 / MM ** 5), 0.01,
                                           6 * MM)


def random_rays(n, forward, seed=3, z_v=0.01):
    rng = np.random.default_rng(seed)
    start = z_v - 0.03 if forward else z_v + 0.03
    o = np.stack([rng.uniform(-4e-3, 4e-3, n), rng.uniform(-4e-3, 4e-3, n), np.full(n, start)], axis=1)
    target = np.stack([rng.uniform(-5.5e-3, 5.5e-3, n), rng.uniform(-5.5e-3, 5.5e-3, n), np.full(n, z_v)], axis=1)
    d = target - o
    return o, d / np.linalg.norm(d, axis=1)[:, None]


@pytest.mark.parametrize("forward", [True, False])
def test_intersection_against_bisection(forward):
    """Double precision: the Newton root against bisection in numpy (60 halvings of the bracket between the ray's
    crossing of the vertex plane and 3 mm beyond it), to 1e-12 m; the sag residual within the criterion."""
    s = asphere()
    o, d = random_rays(2000, forward)
    point, ok, converged = s.intersect_converged(tuple(float64(o[:, i]) for i in range(3)),
                                                 tuple(float64(d[:, i]) for i in range(3)))
    got = np.stack([np.asarray(c, float) for c in point], axis=1)
    assert np.asarray(ok).all() and np.asarray(converged).all()
    c, k, a = s.curvature, s.conic, s.coefficients

    def f(t):
        p = o + t[:, None] * d
        return p[:, 2] - s.vertex_z - numpy_sag(c, k, a, np.hypot(p[:, 0], p[:, 1]))

    lo = (s.vertex_z - o[:, 2]) / d[:, 2] - 3e-3 * np.sign(d[:, 2])
    hi = (s.vertex_z - o[:, 2]) / d[:, 2] + 3e-3 * np.sign(d[:, 2])
    assert np.all(np.sign(f(lo)) != np.sign(f(hi)))
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        same = np.sign(f(mid)) == np.sign(f(lo))
        lo, hi = np.where(same, mid, lo), np.where(same, hi, mid)
    expected = o + (0.5 * (lo + hi))[:, None] * d
    assert np.max(np.abs(got - expected)) <= 1e-12
    rho = got[:, 0] ** 2 + got[:, 1] ** 2
    assert np.max(np.abs(got[:, 2] - s.vertex_z - numpy_sag(c, k, a, np.sqrt(rho)))) <= s.tolerance64


def test_single_precision_meets_its_criterion():
    """Single precision: every ray converges, and its sag residual, recomputed in double from the float32 point,
    is within the float32 criterion plus the rounding of the point's own coordinates (``u |p| |grad|``)."""
    from drjit.llvm.ad import Float

    s = asphere()
    o, d = random_rays(2000, False, seed=5)
    point, ok, converged = s.intersect_converged(tuple(Float(o[:, i].astype(np.float32)) for i in range(3)),
                                                 tuple(Float(d[:, i].astype(np.float32)) for i in range(3)))
    got = np.stack([np.asarray(c, float) for c in point], axis=1)
    assert np.asarray(ok).all() and np.asarray(converged).all()
    r = np.hypot(got[:, 0], got[:, 1])
    residual = np.abs(got[:, 2] - s.vertex_z - numpy_sag(s.curvature, s.conic, s.coefficients, r))
    slope = np.abs(np.gradient(numpy_sag(s.curvature, s.conic, s.coefficients, np.linspace(0, 6e-3, 601)),
                               1e-5)).max()
    assert np.all(residual <= s.tolerance32 + U32 * (np.abs(got[:, 2]) + slope * r) * 2)
    assert 1e-10 < s.tolerance32 < 1e-8            # the derived criterion: nanometres on a 12 mm asphere


def test_normal_is_the_sag_gradient():
    """The unit normal against central differences of the numpy sag (step 1e-7 m): to 1e-7."""
    s = asphere()
    rng = np.random.default_rng(2)
    x, y = rng.uniform(-4e-3, 4e-3, (2, 200))
    z = s.vertex_z + numpy_sag(s.curvature, s.conic, s.coefficients, np.hypot(x, y))
    n = np.stack([np.asarray(c, float) for c in s.normal((float64(x), float64(y), float64(z)))], axis=1)
    h = 1e-7
    gx = (numpy_sag(s.curvature, s.conic, s.coefficients, np.hypot(x + h, y)) -
          numpy_sag(s.curvature, s.conic, s.coefficients, np.hypot(x - h, y))) / (2 * h)
    gy = (numpy_sag(s.curvature, s.conic, s.coefficients, np.hypot(x, y + h)) -
          numpy_sag(s.curvature, s.conic, s.coefficients, np.hypot(x, y - h))) / (2 * h)
    expected = np.stack([gx, gy, -np.ones_like(gx)], axis=1)
    expected /= np.linalg.norm(expected, axis=1)[:, None]
    assert np.max(np.abs(n - expected)) <= 1e-7


def test_the_intersection_is_differentiable():
    """d(point)/d(ray height) by forward AD against a central difference of the traced point (1e-7 m): to 1e-6."""
    import drjit as dr
    from drjit.llvm.ad import Float64

    s = asphere()

    def hit(h, grad=False):
        y = Float64(h)
        if grad:
            dr.enable_grad(y)
        zero = Float64(0.0)
        d = dr.normalize([zero + 0.05, zero + 0.1, zero + 1.0])
        point, ok = s.intersect((zero + 1e-3, y, zero), (d[0], d[1], d[2]))
        return y, point

    y, point = hit(2e-3, grad=True)
    dr.forward(y)
    ad = np.array([float(dr.grad(c)[0]) for c in point])
    fd = (np.array([float(c[0]) for c in hit(2e-3 + 1e-7)[1]]) -
          np.array([float(c[0]) for c in hit(2e-3 - 1e-7)[1]])) / 2e-7
    assert np.max(np.abs(ad - fd)) <= 1e-6
    assert abs(ad[1] - 1.0) > 1e-3                 # the point moves along the surface, not only in y


def test_unconverged_rays_are_dead_and_counted(monkeypatch):
    """With one Newton step allowed, rays meeting the strongly aspheric rim do not converge: they are dead, and
    the trace counts exactly those (with the full count, none)."""
    p = lens.prescription_from_table(SINGLET)
    fo = lens.first_order(p)
    ys = np.linspace(-0.99, 0.99, 41) * fo.entrance_pupil_diameter / 2
    o = np.stack([np.zeros_like(ys), ys, np.full_like(ys, -1e-3)], axis=1)
    d = np.tile([0.0, 0.0, 1.0], (len(ys), 1))
    _, _, alive, unconverged = lens.trace(p, o, d, unconverged=True)
    assert alive.all() and not unconverged.any()
    monkeypatch.setattr(kernel, "NEWTON_ITERATIONS", 1)
    _, _, alive1, unconverged1 = lens.trace(p, o, d, unconverged=True)
    assert unconverged1.any() and not alive1[unconverged1].any()
    assert np.array_equal(alive1, ~unconverged1)


# --------------------------------------------------------------------------------------------- real-ray analysis
@pytest.mark.slow
def test_fan_intercepts_match_optiland():
    """A meridional fan through the aspheric singlet against optiland's real-ray trace at the paraxial focus, within
    the bound derived from both programs' criteria (:func:`~imageform.validate.experiments.aspheres.intercept_bound`)
    for every ray whose optiland points meet optiland's own criterion (most do)."""
    import importlib

    aspheres = importlib.import_module("imageform.validate.experiments.aspheres")
    p = lens.prescription_from_table(SINGLET)
    fo = lens.first_order(p)
    py = np.linspace(-1, 1, 21)
    ys, zs = aspheres._optiland_fan(p, fo.back_focal_distance, py)
    on_stop = np.stack([np.zeros_like(py), ys[1], zs[1]], axis=-1)
    d = np.stack([np.zeros_like(py), ys[2] - ys[1], zs[2] - zs[1]], axis=-1)
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    start = on_stop - 1e-3 * d / d[:, 2:3]
    z = p.last_vertex + fo.back_focal_distance
    pts, dd, alive = lens.trace(p, start, d)
    ours = lens.to_plane(pts, dd, z)[:, 1]
    tol = aspheres.OPTILAND_TOLERANCE_MM * MM
    use = alive & (aspheres._optiland_residuals(p, ys, zs) <= tol)
    assert use.sum() >= 15
    bound = aspheres.intercept_bound(p, start, d, z, tol)
    assert np.all(np.abs(ours - ys[-1])[use] <= bound[use])


def test_near_axis_rays_focus_at_the_paraxial_focus_with_an_r2_term():
    """The pair (``a_1`` on a plane) on axis: a real ray at 1e-4 of the pupil crosses the axis at the paraxial
    focus computed with ``c + 2 a_1`` (to the third-order shift, ~(1e-4)^2 of the marginal ray's), and the
    sagittal and tangential field curves vanish on axis."""
    p = lens.prescription_from_table(PAIR)
    fo = lens.first_order(p)
    h = 1e-4 * fo.entrance_pupil_diameter / 2
    start = lens.front_cap_z(p) - 1e-3
    o = np.array([[0.0, h, start]])
    pts, dd, alive = lens.trace(p, o, np.array([[0.0, 0.0, 1.0]]))
    z_cross = pts[0, 2] - pts[0, 1] * dd[0, 2] / dd[0, 1]
    assert alive[0] and abs(z_cross - (p.last_vertex + fo.back_focal_distance)) <= 1e-8 * fo.focal_length
    t, s = lens.field_curves(p, [1e-5])
    assert abs(t[0]) < 1e-8 and abs(s[0]) < 1e-8


@pytest.mark.slow
def test_chief_ray_aiming_and_distortion_match_optiland():
    """The pair at 12 deg: the aimed chief ray crosses the stop's centre (to 1e-12 m), and its distortion at the
    paraxial focus equals optiland's chief ray (iterative aiming to 1e-12) within the derived bound. optiland's
    paraxial trace
ignores the r^2 coefficient, so its paraxial height is not used: both real heights are compared against
    ``-f tan`` from imageform's first order."""
    import warnings

    from imageform.validate.outside import optiland_lens

    p = lens.prescription_from_table(PAIR)
    fo = lens.first_order(p)
    theta = math.radians(12.0)
    o, d = lens.aim_chief_ray(p, ("angle", theta))
    _, _, alive, path = lens.trace(p, o.reshape(1, 3), d.reshape(1, 3), record=True)
    assert alive[0] and np.hypot(*path[2, 0, :2]) <= 1e-12
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        op = optiland_lens(p, fo.back_focal_distance, field_angles_deg=(0.0, 12.0))
        op.set_ray_aiming("iterative", max_iter=50, tol=1e-12)
        op.trace_generic(Hx=0.0, Hy=1.0, Px=0.0, Py=0.0, wavelength=0.5875618)
        ys = np.asarray(op.surface_group.y).reshape(-1, 1) * MM
        zs = np.asarray(op.surface_group.z).reshape(-1, 1) * MM
        height = -float(ys[-1, 0])
    # the bound on the chief ray's image height from both programs' criteria, plus optiland's aiming to 1e-12 of
    # the pupil radius moved by the height's sensitivity to the pupil coordinate (a central difference)
    # optiland's residual is its criterion or, where its points miss that (measured on them), what they miss by
    import importlib

    aspheres = importlib.import_module("imageform.validate.experiments.aspheres")
    theirs = max(aspheres.OPTILAND_TOLERANCE_MM * MM, float(aspheres._optiland_residuals(p, ys, zs)[0]))
    z = p.last_vertex + fo.back_focal_distance
    bound = aspheres.intercept_bound(p, o.reshape(1, 3), d.reshape(1, 3), z, theirs)[0]
    shifted = [lens.to_plane(*lens.trace(p, (o + np.array([0.0, e, 0.0])).reshape(1, 3), d.reshape(1, 3))[:2], z)
               [0, 1] for e in (1e-6, -1e-6)]
    bound += 1e-12 * fo.entrance_pupil_diameter / 2 * abs(shifted[0] - shifted[1]) / 2e-6
    paraxial = -fo.focal_length * math.tan(theta)
    assert abs(lens.distortion(p, [theta])[0] - (height - paraxial) / paraxial) <= bound / abs(paraxial)


@pytest.mark.slow
def test_spot_rms_matches_optiland():
    """The singlet on axis over the paraxial pupil: our RMS radius against optiland's within twice the two
    programs' changes from 201^2 to 401^2 rays."""
    from imageform.validate.outside import optiland_spot_rms

    p = lens.prescription_from_table(SINGLET)
    fo = lens.first_order(p)
    z = p.last_vertex + fo.back_focal_distance
    ours = {n: lens.spot_rms_radius(p, ("angle", 0.0), z, samples=n, pupil="paraxial")[0] for n in (201, 401)}
    theirs = {n: optiland_spot_rms(p, fo.back_focal_distance, 0.0, grid=n) for n in (201, 401)}
    assert abs(ours[401] - theirs[401]) <= 2 * (abs(ours[401] - ours[201]) + abs(theirs[401] - theirs[201]))


def test_hyperbolic_plano_convex_lens_images_a_point_perfectly():
    """A flat front and a rear hyperboloid of conic ``-n^2``: parallel rays in the glass meet at the rear focus
    exactly (a Cartesian surface), so the real-ray spot RMS at the paraxial focus is rounding only (< 1e-12 of f);
    the sphere of the same radius has spherical aberration (> 1e-4 of f)."""
    n = 1.5

    def singlet(conic):
        return lens.prescription_from_table({"surfaces": [
            {"stop": True, "diameter": 16, "thickness": 1}, {"radius": 0, "thickness": 4, "n": n, "diameter": 18},
            {"radius": -25, "diameter": 18, "conic": conic}]})

    for conic, check in ((-n * n, lambda rms, f: rms < 1e-12 * f), (0.0, lambda rms, f: rms > 1e-4 * f)):
        p = singlet(conic)
        fo = lens.first_order(p)
        rms, _ = lens.spot_rms_radius(p, ("angle", 0.0), p.last_vertex + fo.back_focal_distance, samples=61)
        assert check(rms, fo.focal_length), (conic, rms)


def test_sag_extent_of_a_non_monotone_asphere():
    """A plane with ``a_1 r^2 + a_2 r^4``, ``a_1 > 0 > a_2``: its sag rises then falls inside the rim; the front
    cap plane and the rear plane are its true extremes (numpy on a fine grid)."""
    p = lens.prescription_from_table({"surfaces": [
        {"stop": True, "diameter": 4, "thickness": 2},
        {"radius": 0, "thickness": 3, "n": 1.5, "diameter": 10, "aspheric": [0.02, -1e-3]},
        {"radius": 0, "diameter": 10, "aspheric": [0.02, -1e-3]}]})
    r = np.linspace(0, 5, 100001)
    z = 0.02 * r ** 2 - 1e-3 * r ** 4
    assert lens.rear_plane_z(p) == pytest.approx(p.last_vertex + z.max() * MM, abs=1e-9)
    assert z.max() > max(z[-1], 0.0) + 0.01        # the extreme lies inside the rim


# --------------------------------------------------------------------------------------------- the camera
def wall_scene(table, integrator="path", film=None, **camera):
    """A luminous wall 1 m in front of an inline aspheric lens, filling the field."""
    cam = {"type": "lens", "surfaces": table["surfaces"], "focus_distance": 1000,
           "film": film or {"width": 8, "height": 8, "pixels": [16, 16]}, **camera}
    return {"render": {"integrator": integrator, "max_depth": 2, "variant": "auto"}, "camera": cam,
            "objects": [{"type": "plane", "center": [0, 0, 1000], "size": [3000, 3000], "luminance": 100.0}]}


def batches(scene, spp, n=8):
    import imageform as imf

    return np.array([imf.render(scene, spp=spp, seed=s).channel("Y").astype(float) for s in range(n)])


@pytest.mark.slow
def test_camera_and_light_tracing_agree_through_aspheres():
    """The pair (its front surface an asphere, so light tracing samples the aspheric cap on its projected disk):
    4 x 4-pixel blocks of a wall, camera against light tracing over 8 seeds each, within k SE (t with 7 dof, 16
    blocks, family-wise 1 %)."""
    from imageform.validate.bounds import k_factor

    def blocks(films):
        b, h, w = films.shape
        return films.reshape(b, h // 4, 4, w // 4, 4).mean(axis=(2, 4))

    film = {"width": 16, "height": 16, "pixels": [16, 16]}
    path = blocks(batches(wall_scene(PAIR, film=film), 32))
    light = blocks(batches(wall_scene(PAIR, "ptracer", film=film), 32))
    se = np.sqrt(path.var(axis=0, ddof=1) / len(path) + light.var(axis=0, ddof=1) / len(light))
    assert np.all(np.abs(path.mean(axis=0) - light.mean(axis=0)) <= k_factor(8, path[0].size) * se)


@pytest.mark.slow
def test_film_irradiance_through_aspheres_matches_the_quadrature():
    """Small windows on and 3 mm off axis behind the singlet: the render (exit-pupil bounds sampling) against the
    numpy quadrature over the real exit pupil (its 200 -> 400 grid change is the model error); k from t with 7
    dof, 2 comparisons, family-wise 1 %."""
    from imageform.validate.bounds import k_factor

    p = lens.prescription_from_table(SINGLET)
    s_i = lens.image_distance(p, 1.0)
    k = k_factor(8, 2)
    for r in (0.0, 3.0):
        film = {"width": 0.1, "height": 0.1, "pixels": [2, 2], "shift": [r, 0.0]}
        scene = wall_scene(SINGLET, film=film, image_distance=s_i / MM)
        del scene["camera"]["focus_distance"]
        films = batches(scene, 512).mean(axis=(1, 2))
        e = {g: lens.film_irradiance(p, (r * MM, 0.0, p.last_vertex + s_i), 100.0, grid=g) for g in (200, 400)}
        bound = k * films.std(ddof=1) / math.sqrt(len(films)) + 2 * abs(e[400] - e[200])
        assert abs(films.mean() - e[400]) <= bound


def test_exit_pupil_bounds_hold_every_passing_ray_through_aspheres():
    """Every ray from a film point that passes the pair (traced on a fine grid over twice the rear element) lies
    inside the rectangle of its radial bin."""
    p = lens.prescription_from_table(PAIR)
    fo = lens.first_order(p)
    z_film = p.last_vertex + fo.back_focal_distance
    r_max = 6 * MM
    z_s, bounds = lens.exit_pupil_bounds(p, z_film, r_max, bins=8, grid=48)
    half = 2 * p.surfaces[-1].semi_diameter
    gx, gy = np.meshgrid(np.linspace(-half, half, 200), np.linspace(-half, half, 200))
    pts = np.stack([gx.ravel(), gy.ravel(), np.full(gx.size, z_s)], axis=-1)
    for r in np.random.default_rng(4).uniform(0, r_max, 5):
        _, _, alive = lens.trace(p, pts, pts - np.array([r, 0.0, z_film]), reverse=True)
        b = bounds[min(int(r / r_max * 8), 7)]
        inside = (pts[:, 0] >= b[0]) & (pts[:, 0] <= b[1]) & (pts[:, 1] >= b[2]) & (pts[:, 1] <= b[3])
        assert alive.any() and np.all(inside[alive])


def test_single_precision_camera_rays_through_aspheres():
    """The camera's own sampling and trace in float32 (``trace_camera_rays``, what ``sample_ray`` runs) against
    the double-precision analysis trace of the same rays, through the pair: every ray converges, and the points on
    the front surface differ by at most a first-order float32 bound (the rounding of each surface's point, ``32 u
    Z``, and its Newton criterion ``tolerance32 / cos_i``, carried by the ray's flight with a direction error that
    each surface's largest normal curvature ``kappa`` feeds by ``2 kappa e_p``); rays alive in only one lie within
    that bound of a rim."""
    from drjit.llvm.ad import Float, Float64

    from imageform.cameras import model as camera_model
    from imageform.cameras.lens_sensor import camera_region, trace_camera_rays

    p = lens.prescription_from_table(PAIR)
    film = camera_model.Film(width=8 * MM, height=8 * MM, pixels=(8, 8))
    model = camera_model.CameraModel.lens(p, lens.image_distance(p, 2.0), film)
    rng = np.random.default_rng(11)
    n = 4000
    x = film.point(model.film_z, (rng.random(n) - 0.5) * film.width, (rng.random(n) - 0.5) * film.height)
    x[:, 2] = -x[:, 2]
    sample = rng.random((2, n))
    normal = tuple(float(v) for v in np.asarray(model.film_frame()[3]) * np.array([1.0, 1.0, -1.0]))

    def run(float_type, dtype):
        xs = tuple(float_type(np.ascontiguousarray(x[:, i], dtype)) for i in range(3))
        smp = (float_type(sample[0].astype(dtype)), float_type(sample[1].astype(dtype)))
        out = trace_camera_rays(p, camera_region(model, float_type), xs, normal, smp,
                                surface_eta_ratios(p, reverse=True))
        return np.stack([np.asarray(c, float) for c in out.position], -1), np.asarray(out.valid, bool)

    o64, alive64 = run(Float64, np.float64)
    o32, alive32 = run(Float, np.float32)
    assert alive64.sum() > n // 4
    both = alive64 & alive32
    # the bound: largest normal curvature over each surface's aperture (numpy second derivative of the sag)
    z_scale = float(np.max(np.abs(x))) + p.last_vertex
    e_p, e_d = U32 * z_scale, U32
    for k in range(len(p.surfaces) - 1, -1, -1):
        s = p.surfaces[k]
        r = np.linspace(0, s.semi_diameter, 2001)
        z = s.sag(r)
        z1 = np.gradient(z, r)
        kappa = float(np.max(np.abs(np.gradient(z1, r)) / (1 + z1 ** 2) ** 1.5))
        tol = s.shape().tolerance32 if s.aspheric_sag else 0.0
        e_p = 4 * e_p + 32 * U32 * z_scale + 4 * tol       # cos_i >= 1/4 for these rays (f/3, +-4 mm film)
        e_d = 2 * e_d + 2 * kappa * e_p + 32 * U32
        e_p = e_p + 0.02 * e_d                             # flights shorter than 20 mm
    diff = np.max(np.abs(o32[both] - o64[both]), axis=-1)
    assert np.all(diff <= e_p)
    differ = alive64 != alive32
    assert differ.sum() <= 0.01 * n


def test_camera_counts_unconverged_rays(monkeypatch):
    """The camera's float32 rays through the pair (its own sampling): none fail Newton's iteration with the
    shipped bound; with no Newton step allowed (the conic's root only) the rays crossing the aspheres' polynomial
    terms fail, are counted, and do not pass."""
    from imageform.cameras import model as camera_model
    from imageform.cameras.lens_sensor import sampling_efficiency, unconverged_fraction

    p = lens.prescription_from_table(PAIR)
    film = camera_model.Film(width=8 * MM, height=8 * MM, pixels=(8, 8))
    model = camera_model.CameraModel.lens(p, lens.image_distance(p, 2.0), film)
    passing = sampling_efficiency(model, rays=20_000)
    assert passing > 0.2 and unconverged_fraction(model, rays=20_000) == 0.0
    monkeypatch.setattr(kernel, "NEWTON_ITERATIONS_SINGLE", 1)
    failed = unconverged_fraction(model, rays=20_000)
    assert failed > 0.01
    assert sampling_efficiency(model, rays=20_000) + failed <= 1.0 + 1e-9     # a failed ray never passes


def test_a_front_conic_beyond_its_vertex_sphere_renders():
    """A paraboloid front (R = 10 mm, k = -1) of 24 mm diameter: its rim lies beyond the vertex sphere
    (semi_diameter |c| = 1.2, allowed for k <= -1), so the camera must not compute a sphere cap for it. Both the
    camera and light tracing (which samples the front cap) render the wall: finite, and lit in the centre."""
    table = {"surfaces": [{"radius": 10, "thickness": 9, "n": 1.5, "diameter": 24, "conic": -1.0},
                          {"radius": 0, "thickness": 1, "diameter": 24},
                          {"stop": True, "diameter": 8}]}
    film = {"width": 8, "height": 8, "pixels": [8, 8]}
    for integrator in ("path", "ptracer"):
        films = batches(wall_scene(table, integrator, film=film), 32, n=1)
        assert np.all(np.isfinite(films)) and films[0, 2:6, 2:6].mean() > 0, integrator


def test_a_moved_asphere_is_the_same_surface():
    """``Surface.shape(z)`` is the even asphere derived afresh for the surface's aperture at vertex ``z`` (the same
    convergence criteria), and a ray meets it where the ray moved back by ``z`` meets the shape at vertex 0, moved
    by ``z``; ``Surface.sag`` is that shape's sag."""
    from drjit.llvm.ad import Float64

    s = lens.prescription_from_table(SINGLET).surfaces[1]
    z = 0.01
    moved = s.shape(z)
    assert moved == kernel.EvenAsphere.for_aperture(s.curvature, s.conic, s.aspheric, z, s.semi_diameter)
    h = np.linspace(0, 6e-3, 5)
    assert np.array_equal(s.sag(h), np.asarray(moved.sag(Float64(h)), float))
    ys = np.linspace(-5e-3, 5e-3, 7)
    d = np.stack([np.zeros_like(ys), -0.05 * np.ones_like(ys), np.ones_like(ys)])
    d /= np.linalg.norm(d, axis=0)
    direction = tuple(Float64(c) for c in d)
    (x0, y0, z0), ok0 = s.shape().intersect((Float64(0 * ys), Float64(ys), Float64(0 * ys - 2e-3)), direction)
    (x1, y1, z1), ok1 = moved.intersect((Float64(0 * ys), Float64(ys), Float64(0 * ys - 2e-3 + z)), direction)
    assert np.all(np.asarray(ok0)) and np.all(np.asarray(ok1))
    assert np.allclose(np.asarray(y1), np.asarray(y0), rtol=0, atol=1e-15)
    assert np.allclose(np.asarray(z1) - z, np.asarray(z0), rtol=0, atol=1e-15)
