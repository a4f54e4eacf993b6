"""
Even aspheres: real rays against optiland, rendered spots, a Cartesian surface
==============================================================================

The ray-surface kernel meets an even asphere by Newton's iteration
(:class:`imageform.optics.lens.surfaces.EvenAsphere`). Three groups of claims:

(a) the real-ray intercepts of a meridional fan through an aspheric singlet against
    optiland's trace, within a bound derived from both programs' convergence criteria
    (:func:`intercept_bound`);
(b) the rendered spot's second-moment diameter at the paraxial focus against
    optiland's spot diagram (uniform pupil grid), within the render's Monte Carlo
    error plus the pixel term;
(c) a Cartesian surface (a plano-convex lens whose rear surface is the hyperboloid of
    conic ``-n^2``), whose rendered spot has only the pixel and source-size terms,
    beside the sphere of the same radius, whose third-order spherical aberration
    (the Seidel sum) is predicted and measured.

References
----------
:cite:`Welford1986` W. T. Welford, *Aberrations of Optical Systems* (1986), ch. 7-8 (the
Seidel sum ``S_I = -A^2 h Delta(u/n)``, transverse ray aberration ``-S_I / (2 n' u')``).
:cite:`Born1999` M. Born, E. Wolf, *Principles of Optics*, 7th ed., sec. 4.2.3 (Cartesian ovals: the
hyperboloid of eccentricity ``n`` images a point at infinity in the glass perfectly).
:cite:`optiland` optiland 0.6 (its Newton-Raphson tolerance ``1e-10`` mm, raised to ``8 eps max(1, |t|)``).
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from ...optics import lens as real_lens
from ...optics.lens import kernel as lens_kernel
from ...optics.lens import surfaces as kernel
from ...optics.lens.aberrations import spherical_aberration_sum
from ...scene.predict import predictions
from ...scene.schema import load_scene
from .. import bounds
from ..claims import Outcome, claim
from ..harness import Settings, measure_spot, point_source, spot_films
from ..outside import optiland_lens, optiland_spot_rms
from ..registry import experiment
from .common import MM

__all__ = ["ASPHERIC_SINGLET", "OPTILAND_TOLERANCE_MM", "intercept_bound", "set_optiland_tolerance",
           "optiland_tolerance", "aspheres",
           "cartesian_singlet", "seidel_spherical_rms"]

ASPHERIC_SINGLET = {"name": "aspheric singlet", "surfaces": [
    {"stop": True, "diameter": 8, "thickness": 2},
    {"radius": 15, "thickness": 5, "n": 1.58, "diameter": 12, "conic": -1.2, "aspheric": [0.0, -2e-5, 1e-7]},
    {"radius": -40, "thickness": 0, "diameter": 12, "conic": 3.0, "aspheric": [0.0, 1e-5]}]}
"""A moulded-style aspheric singlet (mm) behind its stop: a prolate front with r^4 and r^6 terms, an oblate rear
with an r^4 term; f = 19.46 mm, f/2.4."""

OPTILAND_TOLERANCE_MM = 1e-10
"""optiland's Newton-Raphson tolerance on the sag residual ``|F(t)|`` (mm): its geometry class's default. Surfaces
made by ``Optic.add_surface`` (and by its ``.zmx`` reader) get 1e-6 mm from its surface factory instead, so the
rows set this one on every optiland asphere they trace (:func:`set_optiland_tolerance`)."""

_OPTILAND_EPS_MULTIPLIER = 8.0      # optiland raises its tolerance to 8 eps max(1, |t|) (t in mm)


def _trace_with_shift(p, origins, directions, shift=None):
    """Real rays through ``p`` (numpy, SI) with surface ``shift = (k, dz)`` moved along the axis by ``dz`` (m)."""
    import drjit as dr
    from drjit.llvm.ad import Float64

    # every vertex an opaque array (not a literal), so that one compiled kernel serves every shift
    vertices = [dr.opaque(Float64, s.shape.vertex_z + (shift[1] if shift is not None and shift[0] == k else 0.0))
                for k, s in enumerate(p.kernel_surfaces)]
    t = lens_kernel.trace_lens(p, origins, directions,
                               surfaces=lens_kernel.parametrised_surfaces(p.kernel_surfaces, vertices=vertices))
    return t.position, t.direction, t.valid


def set_optiland_tolerance(op):
    """Set :data:`OPTILAND_TOLERANCE_MM` on every Newton-solved surface (those with a ``tol``) of the optiland
    ``Optic`` ``op``; returns ``op``."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for surface in op.surface_group.surfaces:
            if hasattr(surface.geometry, "tol"):
                surface.geometry.tol = OPTILAND_TOLERANCE_MM
    return op


def optiland_tolerance(zs) -> float:
    """The sag-residual criterion (m) optiland works to (:func:`set_optiland_tolerance`) on rays whose points on its
    surfaces have the axial positions ``zs`` (m, surfaces by rays): ``max(tol, 8 eps max(1, |t|))`` with ``t``
    (mm) the longest step between surfaces (optiland raises its tolerance to the round-off floor of ``t``)."""
    zs = np.asarray(zs, float)
    t_max = float(np.max(np.abs(zs[1:] - zs[:-1]))) / MM if np.all(np.isfinite(zs[1:])) else 1.0
    return max(OPTILAND_TOLERANCE_MM, _OPTILAND_EPS_MULTIPLIER * kernel.UNIT_ROUNDOFF[64] * 2 * max(1, t_max)) * MM


def intercept_bound(p, origins, directions, image_z, other_tolerance):
    """Per ray, the bound (m) on the difference of two programs' intercepts ``y`` on the plane ``z = image_z``.

    Each program stops its intersection with a surface at a sag residual ``tau`` (ours: the surface's
    ``tolerance64``, 0 for a sphere or a plane, solved in closed form; the other's: ``other_tolerance``, m): the
    point it finds lies on the surface moved along the axis by up to ``tau``. So to first order the intercept moves
    by ``tau |dy / dz_s|``, the ray's sensitivity to an axial shift of surface ``s``, found here by central
    differences (shifts of 1e-7 m, whose own error is second order: ``(1e-7)^2 |d^2 y / dz^2|``, far below). The
    bound is ``sum_s (tau_ours + tau_other) |dy/dz_s|`` plus the rounding of two double-precision traces, 64 ulp
    of the largest coordinate per surface. ``other_tolerance``: one number for every surface, or one per surface
    of ``p`` (0 where the other program meets the surface in closed form).
    """
    o, d = np.asarray(origins, float), np.asarray(directions, float)
    d = d / np.linalg.norm(d, axis=-1, keepdims=True)
    step = 1e-7
    total = np.zeros(len(o))
    for k, s in enumerate(p.kernel_surfaces):
        if s.stop:
            continue
        ours = s.shape.tolerance64 if isinstance(s.shape, kernel.EvenAsphere) else 0.0
        other = other_tolerance[k] if np.ndim(other_tolerance) else other_tolerance
        hits = []
        for dz in (step, -step):
            pts, dd, _ = _trace_with_shift(p, o, d, (k, dz))
            hits.append(real_lens.to_plane(pts, dd, image_z)[:, 1])
        total += (ours + other) * np.abs(hits[0] - hits[1]) / (2 * step)
    scale = max(abs(image_z), float(np.max(np.abs(o))))
    return total + 64 * kernel.UNIT_ROUNDOFF[64] * scale * len(p.surfaces)


def _optiland_fan(p, image_distance, py, field_deg=0.0):
    """optiland's points of a meridional fan (normalised pupil ``py``) on every surface, SI: ``(y, z)`` per surface
    (its surface 0 is the object, the last the image plane; z from the first lens surface)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        op = optiland_lens(p, image_distance, field_angles_deg=(field_deg,))
        set_optiland_tolerance(op)                    # the tolerance the bound assumes
        op.trace_generic(Hx=0.0, Hy=0.0 if field_deg == 0 else 1.0, Px=np.zeros_like(py), Py=py,
                         wavelength=0.5875618)
        group = op.surface_group
        return np.asarray(group.y) * MM, np.asarray(group.z) * MM


def _optiland_residuals(p, ys, zs):
    """optiland's sag residual (m) at each of its points on each lens surface, from our numpy-free sag: per ray the
    largest over the surfaces."""
    worst = np.zeros(ys.shape[1])
    for k, s in enumerate(p.surfaces):
        if s.stop:
            continue
        y, z = ys[k + 1], zs[k + 1] - p.vertices[k]
        worst = np.maximum(worst, np.abs(z - s.sag(np.abs(y))))
    return worst


def cartesian_singlet(conic: float, n: float = 1.5, stop_mm: float = 8.0) -> real_lens.Prescription:
    """A plano-convex singlet (mm: a flat front, 4 mm of glass of index ``n``, a rear surface of radius -25 mm and
    ``conic``) behind a stop of ``stop_mm``; ``conic = -n^2`` is the Cartesian hyperboloid."""
    return real_lens.prescription_from_table({"name": f"plano-convex, rear conic {conic:g}", "surfaces": [
        {"stop": True, "diameter": stop_mm, "thickness": 1}, {"radius": 0, "thickness": 4, "n": n, "diameter": 18},
        {"radius": -25, "diameter": 18, "conic": conic}]})


def seidel_spherical_rms(p) -> float:
    """Third-order RMS spot radius (m) at the paraxial focus of an object at infinity, from the Seidel sum.

    ``S_I`` (:func:`~imageform.optics.lens.aberrations.spherical_aberration_sum`: Welford ch. 7, with the aspheric
    term ``-8 delta h^4 (n' - n)`` of the figure's fourth-order sag ``delta r^4`` beyond the paraxial sphere, ``k c^3 /
    8`` for a conic). The transverse aberration at the pupil's rim is
    ``eps = -S_I / (2 n' u')`` and grows as ``rho^3``; over a uniformly filled pupil ``<rho^6> = 1/4``, so the RMS
    radius about the axis (the centroid, by symmetry) is ``|eps| / 2``.
    """
    n_image = p.indices()[1][-1]
    u = real_lens.marginal_ray(p)[1][-1] / n_image
    eps = -spherical_aberration_sum(p) / (2 * n_image * u)
    return abs(eps) / 2


@experiment(claims=("asphere_fan_optiland_0deg", "asphere_fan_optiland_8deg", "asphere_spot_optiland",
                    "asphere_cartesian_hyperboloid", "asphere_cartesian_sphere", "asphere_sphere_seidel"))
def aspheres(s: Settings):
    """Even aspheres: the fan against optiland, the rendered spot against optiland's, and a Cartesian surface."""
    rows = []
    p = real_lens.prescription_from_table(ASPHERIC_SINGLET)
    fo = real_lens.first_order(p)
    z_img = p.last_vertex + fo.back_focal_distance

    # (a) the fan's intercepts at the paraxial focus
    for field_deg in (0.0, 8.0):
        py = np.linspace(-1.0, 1.0, 41)
        ys, zs = _optiland_fan(p, fo.back_focal_distance, py, field_deg)
        # ours are optiland's rays: the straight line in air from its point on the stop to its point on the first
        # lens surface, started 1 mm in front of the stop
        on_stop = np.stack([np.zeros_like(py), ys[1], zs[1]], axis=-1)
        d = np.stack([np.zeros_like(py), ys[2] - ys[1], zs[2] - zs[1]], axis=-1)
        d /= np.linalg.norm(d, axis=-1, keepdims=True)
        start = on_stop - 1e-3 * d / d[:, 2:3]
        pts, dd, alive, unconverged = real_lens.trace(p, start, d, unconverged=True)
        ours = real_lens.to_plane(pts, dd, z_img)[:, 1]
        theirs = ys[-1]
        other = optiland_tolerance(zs)
        bound = intercept_bound(p, start, d, z_img, other)
        # optiland's own points that miss its criterion (their sag residual, ours computed in numpy on its points)
        theirs_off = _optiland_residuals(p, ys, zs) > other
        use = alive & ~theirs_off
        ratio = np.abs(ours - theirs)[use] / bound[use]
        worst = int(np.argmax(ratio))
        rows.append(claim(f"asphere_fan_optiland_{field_deg:g}deg", f"aspheric singlet, {field_deg:g} deg: the "
                          "real-ray intercepts of a 41-ray meridional fan at the paraxial focus against optiland's",
                          measured=float(np.abs(ours - theirs)[use][worst]) / MM, stderr=0.0, predicted=0.0,
                          unit="mm", model_error=float(bound[use][worst]) / MM, evidence="outside",
                          evidence_note=f"the ray nearest its bound; the bound sums both programs' sag-residual "
                                        f"criteria (ours {p.kernel_surfaces[1].shape.tolerance64:.1e} m, optiland's "
                                        f"{other:.1e} m) times the intercept's sensitivity to an axial shift of each "
                                        f"surface; {int(np.sum(unconverged))} of our rays unconverged, "
                                        f"{int(np.sum(theirs_off))} of optiland's points off its own criterion "
                                        "(left out)",
                          optiland_off_criterion=int(np.sum(theirs_off)), unconverged=int(np.sum(unconverged))))

    # (b) the rendered spot at the paraxial focus of a point at 10 m, against optiland's spot diagram (at infinity)
    z_obj, radius = 10000.0, 0.05
    s_i = real_lens.image_distance(p, z_obj * MM) / MM
    camera = {"type": "lens", "surfaces": ASPHERIC_SINGLET["surfaces"], "image_distance": s_i}
    theirs = {n: optiland_spot_rms(p, fo.back_focal_distance, 0.0, grid=n) for n in (101, 201)}
    ours_inf = real_lens.spot_rms_radius(p, ("angle", 0.0), z_img, samples=201, pupil="paraxial")[0]
    ours_obj = real_lens.spot_rms_radius(p, ("point", (0.0, 0.0, -z_obj * MM)), p.last_vertex + s_i * MM,
                                         samples=201)[0]
    a = real_lens.source_image_diameter(p, 2 * radius * MM, z_obj * MM) / MM
    rr = real_lens.disk_diameter_from_rms(theirs[201]) / MM
    predicted = math.hypot(rr, a)
    source = point_source(0, 0, z_obj, radius)
    films, u, v, _ = spot_films(s, camera, source, (0.0, 0.0), 6 * predicted, 32, 16, salt=2101)
    sp = measure_spot(films, u, v)
    object_term = real_lens.disk_diameter_from_rms(abs(ours_obj - ours_inf)) / MM
    grid_term = real_lens.disk_diameter_from_rms(abs(theirs[201] - theirs[101])) / MM
    rows.append(claim("asphere_spot_optiland", "aspheric singlet at its paraxial focus: the rendered spot's "
                      "second-moment diameter against optiland's spot diagram", measured=sp.diameter.value,
                      stderr=sp.diameter.stderr, predicted=predicted, unit="mm",
                      model_error=bounds.spot_sampling_error(sp.pitch, predicted) + object_term + grid_term,
                      evidence="outside",
                      evidence_note=f"optiland's RMS radius {theirs[201] * 1e6:.3f} um (uniform 201-ring grid, object "
                                    f"at infinity) as 2 sqrt2 RMS, with the source's image {a * 1e3:.2f} um in "
                                    f"quadrature; model error: the pixel term, the 10 m object's change of the "
                                    f"real-ray spot ({object_term * 1e3:.3f} um) and optiland's 101 -> 201 change"))

    # (c) the Cartesian hyperboloid and the sphere of the same radius, rendered
    for name, conic in (("hyperboloid", -1.5 ** 2), ("sphere", 0.0)):
        q = cartesian_singlet(conic)
        z_far, r_src = 100000.0, 50.0
        s_i = real_lens.image_distance(q, z_far * MM) / MM
        surfaces = [{"stop": True, "diameter": 8.0, "thickness": 1}, {"radius": 0, "thickness": 4, "n": 1.5,
                    "diameter": 18}, {"radius": -25, "diameter": 18, "conic": conic}]
        camera = {"type": "lens", "surfaces": surfaces, "image_distance": s_i}
        source = point_source(0, 0, z_far, r_src)
        probe = load_scene({"camera": {**camera, "film": {"width": 1, "height": 1, "pixels": [1, 1]}},
                            "objects": [source]})
        pred = predictions(probe)["objects"][0]
        real = pred["real_ray_spot_rms_diameter_mm"]
        a = real_lens.source_image_diameter(q, 2 * r_src * MM, z_far * MM) / MM
        predicted = math.hypot(real, a)
        films, u, v, _ = spot_films(s, camera, source, (0.0, 0.0), 6 * predicted, 32, 16, salt=2102 + len(rows))
        sp = measure_spot(films, u, v)
        note = (f"point at 100 m (its image {a * 1e3:.2f} um); real-ray spot {real * 1e3:.4f} um"
                + (" (Cartesian for an object at infinity; this is the 100 m object's residue)" if conic else ""))
        fq = real_lens.first_order(q)
        rows.append(claim(f"asphere_cartesian_{name}", f"plano-convex f = {fq.focal_length / MM:.2f} mm "
                          f"f/{fq.f_number:.2f}, rear {name}: rendered spot at the "
                          "paraxial focus (only the pixel and source-size terms for the hyperboloid)",
                          measured=sp.diameter.value, stderr=sp.diameter.stderr, predicted=predicted, unit="mm",
                          model_error=bounds.spot_sampling_error(sp.pitch, predicted), evidence_note=note))
        if conic == 0.0:
            # the sphere's spherical aberration: third order (Seidel) against the real rays (object at infinity);
            # the fifth order is the model error, estimated from the real rays at half the aperture, where the
            # third-order part is 1/8 and the fifth 1/32 of the full aperture's
            full = real_lens.spot_rms_radius(q, ("angle", 0.0), q.last_vertex + real_lens.first_order(q)
                                             .back_focal_distance, samples=201)[0]
            half_q = cartesian_singlet(0.0, stop_mm=4.0)
            half = real_lens.spot_rms_radius(half_q, ("angle", 0.0), half_q.last_vertex +
                                             real_lens.first_order(half_q).back_focal_distance, samples=201)[0]
            seidel = seidel_spherical_rms(q)
            # full = S3 + F5 and half = S3 / 8 + F5 / 32 (RMS of a rho^3 and a rho^5 term of the same sign, to
            # first order in F5): F5 = (8 half - full) / (8 / 32 - 1) * -1
            fifth = abs((full - 8 * half) / (1 - 8 / 32))
            rows.append(claim("asphere_sphere_seidel", "plano-convex, rear sphere: the third-order (Seidel) "
                              "spherical aberration's RMS spot radius against the real rays", measured=full / MM,
                              stderr=0.0, predicted=seidel / MM, unit="mm", model_error=1.5 * fifth / MM,
                              evidence_note=f"Seidel S_I with the conic term, RMS |eps| / 2; real rays 201^2 over "
                                            f"the pupil; model error 1.5x the fifth-order part ({fifth * 1e6:.3f} um) "
                                            "from the half-aperture trace"))
    return Outcome(rows, {})
