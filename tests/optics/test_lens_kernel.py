"""One ray-surface kernel: the camera's code path and the analysis trace the same rays to the same answer."""

from pathlib import Path

import numpy as np
import pytest

from imageform.cameras import model as camera_model
from imageform.cameras.lens_sensor import camera_region, trace_camera_rays
from imageform.optics import lens
from imageform.optics.lens import kernel as lens_kernel

LENSES = Path(__file__).resolve().parents[2] / "scenes" / "lenses"
MM = 1e-3
RAYS = 10_000
U32 = 2.0 ** -24          # float32 unit roundoff


@pytest.fixture(scope="module")
def setup():
    """The double Gauss focused at 2 m on a 36 x 24 mm film, 10^4 film points and rear-plane samples, and the
    rear-plane points the camera's documented sampling gives them (computed here in numpy, independently)."""
    p = lens.load_prescription(LENSES / "dgauss.50mm.dat")
    film = camera_model.Film(width=36 * MM, height=24 * MM, pixels=(8, 8))
    model = camera_model.CameraModel.lens(p, lens.image_distance(p, 2.0), film)
    rng = np.random.default_rng(17)
    x = film.point(model.film_z, (rng.random(RAYS) - 0.5) * film.width, (rng.random(RAYS) - 0.5) * film.height)
    x[:, 2] = -x[:, 2]                                      # camera frame -> lens frame
    s = rng.random((2, RAYS))
    from imageform.cameras.lens_sensor import pupil_bounds

    _, z_s, r_max, bounds = pupil_bounds(model)
    r = np.hypot(x[:, 0], x[:, 1])
    phi = np.arctan2(x[:, 1], x[:, 0])
    b = bounds[np.minimum((r / r_max * len(bounds)).astype(int), len(bounds) - 1)]
    a = b[:, 0] + s[0] * (b[:, 1] - b[:, 0])
    c = b[:, 2] + s[1] * (b[:, 3] - b[:, 2])
    y = np.stack([a * np.cos(phi) - c * np.sin(phi), a * np.sin(phi) + c * np.cos(phi), np.full(RAYS, z_s)], -1)
    return p, model, x, s, y


def camera_trace(setup, float_type):
    """The camera's own sampling and trace (``trace_camera_rays``, what ``sample_ray`` runs) on ``float_type``."""
    import drjit as dr

    p, model, x, s, _ = setup
    dtype = np.float64 if "64" in float_type.__name__ else np.float32
    xs = tuple(float_type(np.ascontiguousarray(x[:, i], dtype)) for i in range(3))
    sample = (float_type(s[0].astype(dtype)), float_type(s[1].astype(dtype)))
    normal = tuple(float(v) for v in np.asarray(model.film_frame()[3]) * np.array([1.0, 1.0, -1.0]))
    out = trace_camera_rays(p, camera_region(model, float_type), xs, normal, sample,
                            lens_kernel.surface_eta_ratios(p, reverse=True))
    o, d, valid = out.position, out.direction, out.valid
    dr.eval(*o, *d, valid)
    return (np.stack([np.asarray(c, float) for c in o], -1), np.stack([np.asarray(c, float) for c in d], -1),
            np.asarray(valid, bool))


def analysis_trace(setup):
    p, _, x, _, y = setup
    return lens.trace(p, y, y - x, reverse=True, record=True)


def test_double_precision_camera_and_analysis_agree(setup):
    """In double precision (``drjit.llvm.ad.Float64``) the camera's path and ``lens.trace`` give the same rays:
    every ray alive in one is alive in the other, and the points on the front surface and the directions leaving
    it agree to 1e-12 mm (and 1e-12 in direction)."""
    from drjit.llvm.ad import Float64

    o_cam, d_cam, alive_cam = camera_trace(setup, Float64)
    o, d, alive, _ = analysis_trace(setup)
    assert alive.sum() > RAYS // 4                      # most rays pass: the comparison means something
    assert np.array_equal(alive_cam, alive)
    assert np.max(np.abs(o_cam[alive] - o[alive])) <= 1e-12 * MM
    assert np.max(np.abs(d_cam[alive] - d[alive])) <= 1e-12


def float32_bound(p, path, directions_in, m=32):
    """First-order bound on the float32 error of each traced ray, from the ray's own geometry.

    Model (forward error analysis, unit roundoff ``u = 2^-24``): the inputs are rounded, so a ray starts with a
    position error ``u Z`` (``Z`` the largest coordinate, m) and a direction error ``u``. At each surface (traced
    from the rear) the intersection, carried from the vertex's tangent plane, takes at most ``m = 32``
    floating-point operations on any coordinate's data path, each adding ``u`` relative error on quantities no
    larger than ``Z``: ``m u Z`` of new position error; refraction adds ``m u`` of direction error. An error
    ``e_p`` transverse to the ray moves the point where it meets the surface by at most ``e_p / cos_i``
    (``cos_i`` the ray's incidence cosine there) and tilts the normal by ``e_N = |c| e_p / cos_i``. Snell's law in
    angle form, ``sin th_t = eta sin th_i`` (angles to the normal), gives the first-order derivatives exactly: in
    the plane of incidence ``d th_t / d th_i = eta cos_i / cos_t``, out of it ``eta``; a normal tilted by ``e_N``
    turns the refracted ray by ``|1 - eta cos_i / cos_t| e_N`` in the plane and ``|1 - eta| e_N`` out of it. So
    the direction error passes with ``w_d = eta max(1, cos_i / cos_t)`` and the normal's with ``w_N = max(|1 -
    eta cos_i / cos_t|, |1 - eta|)``, from the ray's angles in the double-precision trace. Flight over the
    ray's segment ``L`` to the next surface turns ``e_d`` into ``L e_d`` of position error. Per ray:
    ``e_p <- e_p / cos_i + m u Z``, ``e_d <- w_d e_d + w_N |c| e_p + m u``, ``e_p <- e_p + L e_d``.
    Returns per-ray bounds on the front surface's point (m) and on the direction leaving it.
    """
    z_scale = float(np.max(np.abs(path)))
    before, after = p.media()
    e_p, e_d = U32 * z_scale, U32
    order = list(range(len(p.surfaces) - 1, -1, -1))
    d = directions_in / np.linalg.norm(directions_in, axis=-1, keepdims=True)
    for step, k in enumerate(order):
        s = p.surfaces[k]
        q = path[k]
        normal = np.stack([s.curvature * q[:, 0], s.curvature * q[:, 1],
                           s.curvature * (q[:, 2] - p.vertices[k]) - 1.0], -1)
        cos_i = np.abs(np.einsum("ij,ij->i", normal, d))
        e_p = e_p / cos_i + m * U32 * z_scale
        if not s.stop:
            eta = float(after[k].n_d / before[k].n_d)
            cos_t = np.sqrt(np.maximum(1 - eta ** 2 * (1 - cos_i ** 2), 1e-30))
            w_d = eta * np.maximum(1.0, cos_i / cos_t)
            w_n = np.maximum(np.abs(1 - eta * cos_i / cos_t), abs(1 - eta))
            e_d = w_d * e_d + w_n * abs(s.curvature) * e_p + m * U32
        if step + 1 < len(order):
            seg = path[order[step + 1]] - q
            length = np.linalg.norm(seg, axis=-1)
            e_p = e_p + length * e_d
            d = seg / length[:, None]
    return e_p, e_d


def test_single_precision_camera_within_the_derived_float32_bound(setup):
    """In single precision (``drjit.llvm.ad.Float``, as the ``llvm_ad_*`` variants render) the camera's rays
    differ from the double-precision analysis by no more than :func:`float32_bound` derives; a ray alive in one
    and dead in the other must pass within that bound of a rim. (Measured: at most 9 nm against a median bound
    of 2.7 um. The camera's rays start on the rear plane, millimetres from each surface, so this comparison does
    not exercise the cancellation that the tangent-plane step avoids for distant starts.)"""
    from drjit.llvm.ad import Float

    p, _, x, _, y = setup
    o32, d32, alive32 = camera_trace(setup, Float)
    o, d, alive, path = analysis_trace(setup)
    both = alive & alive32
    e_p, e_d = float32_bound(p, path[:, both], (y - x)[both])
    assert np.all(np.max(np.abs(o32[both] - o[both]), axis=-1) <= e_p)
    assert np.all(np.max(np.abs(d32[both] - d[both]), axis=-1) <= e_d)
    # disagreements only at a rim
    differ = alive != alive32
    radii = np.hypot(path[..., 0], path[..., 1])
    semi = np.array([s.semi_diameter for s in p.surfaces])[:, None]
    e_all, _ = float32_bound(p, path, y - x)
    near_rim = np.any(np.abs(radii - semi) <= e_all, axis=0)
    assert np.all(near_rim[differ])


def test_the_kernel_is_differentiable():
    """d(height on the film)/d(entrance height) of a paraxial ray through the double Gauss by Dr.Jit's forward
    AD equals the paraxial ray-transfer element A (the ratio of heights at the back focal plane is 0 for a ray
    from infinity, so take the last vertex): the kernel carries derivatives."""
    import drjit as dr
    from drjit.llvm.ad import Float64

    p = lens.load_prescription(LENSES / "dgauss.50mm.dat")
    h = Float64(1e-7)
    dr.enable_grad(h)
    zero = Float64(0.0)
    t = lens.surfaces.trace(p.kernel_surfaces, (zero, h, zero - 1e-3), (zero, zero, zero + 1.0),
                            lens_kernel.surface_eta_ratios(p))
    o, d = t.position, t.direction
    height_at_last = o[1] + (p.last_vertex - o[2]) * d[1] / d[2]
    dr.forward(h)
    derivative = float(dr.grad(height_at_last)[0])
    heights, _ = lens.marginal_ray(p)
    assert derivative == pytest.approx(heights[-1] / heights[0], rel=1e-6)
    assert bool(t.valid[0])


@pytest.mark.parametrize("shape", [lens.surfaces.Plane(0.01), lens.surfaces.Sphere(25.0, 0.01)])
def test_rays_may_start_up_to_the_tolerance_behind_a_surface(shape):
    """A ray starting on the axis a little behind a surface (towards the film) still meets it within
    RAY_TOLERANCE (the kernel's one tolerance, which the camera's rear-plane samples need), and not beyond."""
    from drjit.llvm.ad import Float64

    for behind, meets in ((0.5, True), (2.0, False)):
        z = Float64(0.01 + behind * lens.RAY_TOLERANCE)
        _, ok = shape.intersect((Float64(0.0), Float64(0.0), z), (Float64(0.0), Float64(0.0), Float64(1.0)))
        assert bool(ok[0]) is meets, behind


# ------------------------------------------------------------------------------------------ the facade
def test_eta_ratios_per_ray_are_the_media_indices():
    """One wavelength per ray gives per-ray n / n' at every surface equal to the media's own indices at that
    wavelength, 1 at the stop; one shared wavelength gives floats; reversed, the reciprocals."""
    p = lens.load_prescription(LENSES / "dgauss.50mm.dat")
    lams = np.array([450e-9, 587.5618e-9, 650e-9])
    per_ray = lens_kernel.surface_eta_ratios(p, lams)
    before, after = p.media()
    for k, s in enumerate(p.surfaces):
        for j, lam in enumerate(lams):
            expected = 1.0 if s.stop else before[k].index(lam) / after[k].index(lam)
            value = per_ray[k] if isinstance(per_ray[k], float) else np.asarray(per_ray[k])[j]
            assert value == pytest.approx(float(expected), rel=1e-15)
        shared = lens_kernel.surface_eta_ratios(p, lams[1])[k]
        assert isinstance(shared, float) and shared == pytest.approx(
            1.0 if s.stop else before[k].n_d / after[k].n_d, rel=1e-15)
        assert lens_kernel.surface_eta_ratios(p, lams[1], reverse=True)[k] == pytest.approx(1 / shared, rel=1e-15)


def test_parametrised_surfaces_trace_as_the_changed_prescription():
    """The kernel surfaces rebuilt with the vertices and curvatures of a lens whose thickness and radius changed
    trace rays exactly as that lens's own kernel surfaces."""
    import dataclasses

    p = lens.load_prescription(LENSES / "dgauss.50mm.dat")
    surfaces = list(p.surfaces)
    surfaces[2] = dataclasses.replace(surfaces[2], thickness=surfaces[2].thickness + 2e-4)
    surfaces[3] = dataclasses.replace(surfaces[3], radius=surfaces[3].radius * 1.01)
    q = dataclasses.replace(p, surfaces=tuple(surfaces))
    moved = lens_kernel.parametrised_surfaces(p.kernel_surfaces, vertices=list(q.vertices),
                                              curvatures=[s.shape.curvature for s in q.kernel_surfaces])
    heights = np.linspace(-8e-3, 8e-3, 33)
    o = np.stack([np.zeros_like(heights), heights, np.full_like(heights, -1e-3)], -1)
    d = np.array([0.0, -0.1, 1.0])
    ours, theirs = lens_kernel.trace_lens(p, o, d, surfaces=moved), lens_kernel.trace_lens(q, o, d)
    assert theirs.valid.sum() > 10 and np.array_equal(ours.valid, theirs.valid)
    assert np.array_equal(ours.position[ours.valid], theirs.position[theirs.valid])
    assert not np.array_equal(theirs.position[theirs.valid], lens_kernel.trace_lens(p, o, d).position[theirs.valid])


def test_one_trace_result_in_both_directions():
    """The trace returns the same fields whatever it is asked: a ray traced forwards and back (reversed, from
    where it left) returns to its start, its path holds a point per surface front first in both directions, and
    the Fresnel throughput is below 1 for glass and 1 without Fresnel."""
    from drjit.llvm.ad import Float64

    p = lens.load_prescription(LENSES / "dgauss.50mm.dat")
    f = [Float64(v) for v in (0.0, 2e-3, -1e-3)]
    d = [Float64(v) for v in (0.0, 0.0, 1.0)]
    fwd = lens.surfaces.trace(p.kernel_surfaces, tuple(f), tuple(d), lens_kernel.surface_eta_ratios(p),
                              fresnel=True)
    assert len(fwd.path) == len(p.surfaces) and bool(fwd.valid[0]) and not bool(fwd.unconverged[0])
    assert 0.5 < float(fwd.throughput[0]) < 1.0
    start = tuple(c + 1e-3 * e for c, e in zip(fwd.position, fwd.direction, strict=True))
    back = lens.surfaces.trace(p.kernel_surfaces, start, tuple(-c for c in fwd.direction),
                               lens_kernel.surface_eta_ratios(p, reverse=True), reverse=True)
    assert back.throughput == 1.0 and bool(back.valid[0])
    for k in range(len(p.surfaces)):
        assert np.allclose([float(c[0]) for c in back.path[k]], [float(c[0]) for c in fwd.path[k]], atol=1e-12)


@pytest.mark.parametrize("forward", [True, False])
@pytest.mark.parametrize("curvature", [25.0, -40.0, 1e-3])
def test_sphere_intersection_against_the_centre_form(forward, curvature):
    """``Sphere.intersect`` (one reciprocal per surface) against the textbook form, solved here
    independently in numpy: the centre ``C = (0, 0, z_v + 1/c)``, ``|o + t d - C|^2 = 1/c^2``, the root on the
    vertex cap (``t`` of the smaller ``|z - z_v|``). Double precision: the two agree to 1e-12 m."""
    from drjit.llvm.ad import Float64

    from imageform.optics.lens.surfaces import Sphere

    rng = np.random.default_rng(3)
    n, z_v = 2000, 0.01
    start = z_v - 0.02 if forward else z_v + 0.02
    o = np.stack([rng.uniform(-4e-3, 4e-3, n), rng.uniform(-4e-3, 4e-3, n), np.full(n, start)], axis=1)
    target = np.stack([rng.uniform(-5e-3, 5e-3, n), rng.uniform(-5e-3, 5e-3, n), np.full(n, z_v)], axis=1)
    d = target - o
    d /= np.linalg.norm(d, axis=1)[:, None]
    point, ok = Sphere(curvature, z_v).intersect(tuple(Float64(o[:, i]) for i in range(3)),
                                                 tuple(Float64(d[:, i]) for i in range(3)))
    got = np.stack([np.asarray(c, float) for c in point], axis=1)
    ok = np.asarray(ok, bool)
    radius = 1.0 / curvature
    oc = o - np.array([0.0, 0.0, z_v + radius])
    b = np.einsum("ij,ij->i", oc, d)
    disc = b * b - (np.einsum("ij,ij->i", oc, oc) - radius * radius)
    roots = -b[:, None] + np.array([-1.0, 1.0])[None, :] * np.sqrt(disc)[:, None]
    hits = o[:, None, :] + roots[..., None] * d[:, None, :]
    cap = np.argmin(np.abs(hits[..., 2] - z_v), axis=1)
    expected = hits[np.arange(n), cap]
    assert ok.all() and (disc > 0).all()
    assert np.max(np.abs(got - expected)) < 1e-12
