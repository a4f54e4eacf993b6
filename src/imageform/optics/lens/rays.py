"""
Real rays through a lens: the trace, chief-ray aiming, spots, distortion, field curves, colour
==============================================================================================

The trace is the ray-surface kernel of :mod:`~imageform.optics.lens.surfaces` (plain Dr.Jit, the routine the
``lens`` camera renders with), run on ``drjit.llvm.ad.Float64`` arrays by
:func:`~imageform.optics.lens.kernel.trace_lens`: numpy in, numpy out. Fields are
``("angle", theta)`` (radians, an object at infinity above the axis, rays running towards ``-y``) or ``("point",
(x, y, z))`` (lens frame, m; :func:`object_field` builds both). Chief rays are aimed at the centre of the stop
in direction space: the search window on the entrance-pupil plane depends on the angle at which the object is
seen, so a distant point source aims as its field angle does.

References
----------
:cite:`Smith2008` W. J. Smith, *Modern Optical Engineering*, 4th ed. (2008), ch. 10 (real ray trace), ch. 11
(spot diagrams, field curves).
"""

from __future__ import annotations

import math

import numpy as np

from ...units import MM
from ..glass import C_LINE, D_LINE, F_LINE
from .kernel import trace_lens
from .paraxial import first_order, image_distance, magnification
from .prescription import Prescription

__all__ = ["RayAimingError", "front_cap_z", "rear_plane_z", "trace", "to_plane", "object_rays", "object_field",
           "aim_chief_ray", "pupil_rays", "spot_diagram", "spot_rms_radius", "disk_diameter_from_rms",
           "chief_ray_height", "distortion", "field_curves", "longitudinal_colour", "describe_field",
           "FIELD_FORMS", "check_field"]


class RayAimingError(ValueError):
    """No real ray of a field can be aimed through the lens (no chief ray reaches the stop, or no ray passes):
    the real-ray prediction for that field cannot be made. Callers that predict report it missing."""



FIELD_FORMS = ('("angle", theta) (radians, an object at infinity, |theta| < pi/2) or ("point", (x, y, z)) (the '
               'object point, lens frame, m)')
"""What a field is, in the words of a refusal."""


def check_field(field) -> tuple:
    """``field`` as ``("angle", theta)`` or ``("point", (x, y, z))`` of floats, or a one-line ``ValueError`` saying
    what a field is (:data:`FIELD_FORMS`).

    >>> check_field(["angle", 0])
    ('angle', 0.0)
    >>> check_field(0.01)
    Traceback (most recent call last):
    ...
    ValueError: field = 0.01 is invalid: a field is ("angle", theta) (radians, an object at infinity, |theta| < pi/2) \
or ("point", (x, y, z)) (the object point, lens frame, m); for a field angle write ("angle", 0.01)
    """
    def refuse(why=""):
        raise ValueError(f"field = {field!r} is invalid: a field is {FIELD_FORMS}{why}")

    if isinstance(field, (int, float, np.number)) and not isinstance(field, bool):
        refuse(f'; for a field angle write ("angle", {field!r})')
    if isinstance(field, (str, bytes)) or not hasattr(field, "__len__") or len(field) != 2:
        refuse()
    kind, value = field
    if kind == "angle":
        if isinstance(value, bool) or not isinstance(value, (int, float, np.number)):
            refuse()
        theta = float(value)
        if not (math.isfinite(theta) and abs(theta) < math.pi / 2):
            raise ValueError(f"field = {field!r} is out of range: the angle must be finite, |theta| < pi/2 (radians)")
        return ("angle", theta)
    if kind == "point":
        try:
            point = np.asarray(value, float)
        except (TypeError, ValueError):
            refuse()
        if point.shape != (3,):
            refuse()
        if not np.all(np.isfinite(point)):
            raise ValueError(f"field = {field!r} is out of range: the point's coordinates must be finite (m)")
        return ("point", tuple(float(c) for c in point))
    refuse()


def describe_field(field) -> str:
    """A field in a user's words: ``("angle", theta)`` as degrees, ``("point", (x, y, z))`` in mm.

    >>> describe_field(("angle", 0.7766715171374766))
    'the field at 44.5 deg'
    >>> describe_field(("point", (0.0, 0.01, -2.0)))
    'the object point (0, 10, -2000) mm'
    """
    kind, value = field
    if kind == "angle":
        return f"the field at {math.degrees(value):.4g} deg"
    return "the object point (" + ", ".join(f"{x / MM:.6g}" for x in value) + ") mm"

def front_cap_z(p: Prescription) -> float:
    """The frontmost ``z`` of the first surface within its clear aperture (m): a plane in front of all glass."""
    return p.surfaces[0].sag_extent[0]


def rear_plane_z(p: Prescription) -> float:
    """The rearmost ``z`` of the last surface within its clear aperture (m; an asphere's may lie inside its rim):
    the plane camera rays are sampled on."""
    return float(p.last_vertex + p.surfaces[-1].sag_extent[1])


def trace(p: Prescription, origins, directions, wavelength=D_LINE, *, reverse=False, record=False, clip=True,
          unconverged=False):
    """Trace real rays through every surface: the ray-surface kernel (:func:`.surfaces.trace`, the one the
    ``lens`` camera renders with) on ``drjit.llvm.ad.Float64`` arrays (:func:`.kernel.trace_lens`).

    Parameters
    ----------
    origins, directions : array_like, (..., 3)
        Start points (m, in air in front of the first surface, or behind the last one with ``reverse``) and
        directions (normalised here).
    wavelength : float or array_like
        m; one per ray allowed.
    reverse : bool
        Trace from the image side to the object side (surfaces last to first).
    record : bool
        Also return the points on every surface, ``(n_surfaces, ..., 3)``.
    clip : bool
        Apply the clear apertures and the stop (``False``: every surface extends over its vertex hemisphere).
    unconverged : bool
        Also return, per ray, whether an even asphere's Newton iteration did not converge for it (such a ray is
        dead; :data:`~.surfaces.NEWTON_ITERATIONS`), so that a caller can report the count.

    Returns
    -------
    points, directions, alive[, path][, unconverged]
        Where each ray leaves the last surface traced, its direction, and whether it passed every test (a ray
        that misses a surface, meets it from behind or is totally reflected is dead; its numbers are not
        meaningful).
    """
    t = trace_lens(p, origins, directions, wavelength, reverse=reverse, record=record, clip=clip)
    return (t.position, t.direction, t.valid) + ((t.path,) if record else ()) + \
        ((t.unconverged,) if unconverged else ())


def to_plane(points, directions, z):
    """Where rays meet the plane ``z = const`` (m)."""
    t = (z - points[..., 2]) / directions[..., 2]
    return points + t[..., None] * directions


def object_rays(p, field, pupil_xy, pupil_z, start_z):
    """Rays from an object through points ``(x, y)`` of the plane ``z = pupil_z`` (object space, straight lines).

    ``field`` is ``("angle", theta)`` (radians, object at infinity, tilted towards +y) or ``("point", (x, y, z))``.
    Returns origins on ``z = start_z`` (or the object point) and directions.
    """
    kind, value = field
    target = np.concatenate([pupil_xy, np.full(pupil_xy.shape[:-1] + (1,), pupil_z)], axis=-1)
    if kind == "angle":
        d = np.broadcast_to(np.array([0.0, -math.sin(value), math.cos(value)]), target.shape).copy()
        origins = to_plane(target, d, start_z)
        return origins, d
    obj = np.broadcast_to(np.asarray(value, float), target.shape)
    d = target - obj
    return obj.copy(), d / np.linalg.norm(d, axis=-1, keepdims=True)


def object_field(object_distance, field_angle=None, height=None):
    if math.isinf(object_distance):
        if height is not None:
            raise ValueError("an object at infinity is given by its field angle, not a height")
        return ("angle", float(field_angle or 0.0))
    if height is None:
        height = object_distance * math.tan(float(field_angle or 0.0))
    return ("point", (0.0, float(height), -float(object_distance)))


def aim_chief_ray(p: Prescription, field, wavelength=D_LINE):
    """The real chief ray of a field: the ray through the centre of the stop. Returns ``(origin, direction)``.

    Solved in the meridional plane by Brent's method on the ray's crossing of the paraxial entrance-pupil plane.
    """
    from scipy.optimize import brentq

    field = check_field(field)
    fo = first_order(p, wavelength)
    k = p.stop_index
    start = front_cap_z(p) - 1e-3
    ep_z = fo.entrance_pupil_position
    z_stop = p.vertices[k]

    def stop_heights(ys):
        ys = np.atleast_1d(np.asarray(ys, float))
        xy = np.stack([np.zeros_like(ys), ys], axis=-1)
        o, d = object_rays(p, field, xy, ep_z, start)
        if k == 0:
            return to_plane(o, d, z_stop)[:, 1]
        pts, dd = _trace_unclipped(p, o, d, wavelength, upto=k)
        return to_plane(pts, dd, z_stop)[:, 1]

    def stop_height(y):
        return float(stop_heights([y])[0])

    # bracket the root: scan the entrance-pupil plane's meridian (the paraxial guess 0 is poor for wide angles,
    # where pupil aberration is large and many rays miss a surface), then refine the sign change nearest to 0
    # in direction space: the window depends on the angle at which the object is seen from the entrance pupil,
    # not on the object's height (a point 200 m away at 5 deg needs the window of a 5 deg field, not +-17 m)
    if field[0] == "angle":
        slope = math.tan(field[1])
    else:
        obj = np.asarray(field[1], float)
        slope = math.hypot(obj[0], obj[1]) / max(abs(ep_z - obj[2]), 1e-12)
    reach = abs(slope) * (abs(ep_z - start) + 1e-3) + 2 * p.surfaces[0].semi_diameter
    if field[0] != "angle" and obj[2] > start:
        # the object lies inside the lens's front: the pupil plane's window follows the object's height
        reach += math.hypot(obj[0], obj[1])
    ys = np.linspace(-reach, reach, 801)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        values = stop_heights(ys)
    finite = np.isfinite(values)
    change = np.nonzero(finite[:-1] & finite[1:] & (np.sign(values[:-1]) != np.sign(values[1:])))[0]
    exact = np.nonzero(finite & (values == 0))[0]
    if len(exact):
        lo = hi = float(ys[exact[np.argmin(np.abs(ys[exact]))]])
    elif len(change):
        i = change[np.argmin(np.abs(ys[change]))]
        lo, hi = float(ys[i]), float(ys[i + 1])
    else:
        raise RayAimingError(f"no real chief ray reaches the stop for field {field}")
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        y0 = lo if lo == hi else brentq(stop_height, lo, hi, xtol=1e-15, rtol=1e-15, maxiter=200)
    o, d = object_rays(p, field, np.array([0.0, y0]), ep_z, start)
    return o, d


def _trace_unclipped(p, origins, directions, wavelength, upto):
    """Trace through surfaces ``0..upto-1`` ignoring apertures (for ray aiming; a ray that misses gives NaN)."""
    t = trace_lens(p, origins, directions, wavelength, clip=False, surfaces=p.kernel_surfaces[:upto])
    return np.where(t.valid[..., None], t.position, np.nan), np.where(t.valid[..., None], t.direction, np.nan)


def pupil_rays(p: Prescription, field, wavelength=D_LINE, *, samples=201, pupil="real"):
    """Rays of one field filling the entrance pupil, equally spaced on the paraxial entrance-pupil plane.

    ``pupil="real"``: a coarse grid first finds the region of the plane whose rays pass every aperture (the real,
    vignetted pupil, what a camera records); a ``samples x samples`` grid then covers its bounding box.
    ``pupil="paraxial"``: the grid covers the paraxial entrance pupil's disk (on the axis, diameter ``D_EP``) and
    no aperture clips (the convention of lens-design programs with paraxial ray aiming, such as optiland's).
    Returns ``(origins, directions, weights, pupil_xy)`` of the rays that pass: ``weights`` are the flux each ray
    carries (uniform for an object at infinity, ``cos / r^2`` of the grid cell's solid angle for a near object).
    """
    fo = first_order(p, wavelength)
    ep_z = fo.entrance_pupil_position
    start = front_cap_z(p) - 1e-3
    if pupil == "paraxial":
        radius = fo.entrance_pupil_diameter / 2
        xs = ((np.arange(samples) + 0.5) / samples * 2 - 1) * radius
        gx, gy = np.meshgrid(xs, xs)
        inside = gx ** 2 + gy ** 2 <= radius ** 2
        xy = np.stack([gx[inside], gy[inside]], axis=-1)
        o, d = object_rays(p, field, xy, ep_z, start)
        _, _, alive = trace(p, o, d, wavelength, clip=False)
        return o[alive], d[alive], _ray_weights(field, xy, ep_z)[alive], xy[alive]
    if pupil != "real":
        raise ValueError(f"pupil = {pupil!r} is invalid: must be 'real' or 'paraxial'")
    o_c, d_c = aim_chief_ray(p, field, wavelength)
    centre = to_plane(o_c, d_c, ep_z)[..., :2].reshape(2)
    radius = 2.0 * fo.entrance_pupil_diameter + abs(centre[1])

    def grid(x0, x1, y0, y1, n):
        xs = x0 + (np.arange(n) + 0.5) * (x1 - x0) / n
        ys = y0 + (np.arange(n) + 0.5) * (y1 - y0) / n
        gx, gy = np.meshgrid(xs, ys)
        return np.stack([gx.ravel(), gy.ravel()], axis=-1), (x1 - x0) / n, (y1 - y0) / n

    xy, hx, hy = grid(centre[0] - radius, centre[0] + radius, centre[1] - radius, centre[1] + radius, 161)
    o, d = object_rays(p, field, xy, ep_z, start)
    _, _, alive = trace(p, o, d, wavelength)
    if not alive.any():
        raise RayAimingError(f"no ray of {describe_field(field)} passes the lens")
    sel = xy[alive]
    x0, y0 = sel.min(axis=0) - np.array([hx, hy])
    x1, y1 = sel.max(axis=0) + np.array([hx, hy])
    xy, hx, hy = grid(x0, x1, y0, y1, samples)
    o, d = object_rays(p, field, xy, ep_z, start)
    _, _, alive = trace(p, o, d, wavelength)
    return o[alive], d[alive], _ray_weights(field, xy, ep_z)[alive], xy[alive]


def _ray_weights(field, xy, ep_z):
    """Flux per grid cell of the entrance-pupil plane: 1 for a distant object, ``cos / r^2`` for a near one."""
    if field[0] == "angle":
        return np.ones(len(xy))
    rel = np.concatenate([xy, np.full((len(xy), 1), ep_z)], axis=-1) - np.asarray(field[1])
    r2 = np.einsum("ij,ij->i", rel, rel)
    return rel[:, 2] / np.sqrt(r2) / r2


def spot_diagram(p: Prescription, field, image_plane_z, wavelength=D_LINE, *, samples=201, pupil="real"):
    """Points ``(x, y)`` (m) where the rays of :func:`pupil_rays` meet the plane ``z = image_plane_z``, and their
    flux weights."""
    o, d, w, _ = pupil_rays(p, field, wavelength, samples=samples, pupil=pupil)
    pts, dd, alive = trace(p, o, d, wavelength, clip=(pupil == "real"))
    hit = to_plane(pts, dd, image_plane_z)
    return hit[:, :2], w


def disk_diameter_from_rms(rms_radius):
    """Diameter of the uniform disk whose RMS radius is ``rms_radius``: ``2 sqrt(2) rms`` (a uniform disk of
    radius ``R`` has RMS radius ``R / sqrt 2``). The spot diameter the predictions and ``spot.diameter`` quote.

    >>> disk_diameter_from_rms(1.0 / math.sqrt(2.0)) == 2.0
    True
    """
    return 2.0 * math.sqrt(2.0) * rms_radius


def spot_rms_radius(p: Prescription, field, image_plane_z, wavelength=D_LINE, *, samples=201, pupil="real"):
    """RMS radius (m) of the spot about its flux-weighted centroid, and the centroid ``(x, y)`` (m)."""
    xy, w = spot_diagram(p, field, image_plane_z, wavelength, samples=samples, pupil=pupil)
    if not len(w) or not np.sum(w) > 0:
        raise RayAimingError(f"no ray of {describe_field(field)} reaches the image plane")
    centroid = np.average(xy, axis=0, weights=w)
    r2 = np.sum((xy - centroid) ** 2, axis=1)
    return float(math.sqrt(np.average(r2, weights=w))), centroid


def chief_ray_height(p: Prescription, field, image_plane_z, wavelength=D_LINE) -> float:
    """Height (m, along ``y``) where the real chief ray meets the plane ``z = image_plane_z``."""
    o, d = aim_chief_ray(p, field, wavelength)
    pts, dd, alive = trace(p, o, d, wavelength)
    return float(to_plane(pts, dd, image_plane_z).reshape(3)[1])


def distortion(p: Prescription, field_angles, object_distance=math.inf, wavelength=D_LINE):
    """Relative chief-ray distortion ``(y_real - y_paraxial) / y_paraxial`` at the paraxial image plane.

    ``y_paraxial`` is ``-f tan(theta)`` for an object at infinity and ``m h`` for an object at ``object_distance``
    (m) with height ``h = s tan(theta)``. Returns an array over ``field_angles`` (radians, non-zero).
    """
    fo = first_order(p, wavelength)
    z_img = fo.last_vertex + image_distance(p, object_distance, wavelength)
    out = []
    for theta in np.atleast_1d(np.asarray(field_angles, float)):
        field = object_field(object_distance, theta)
        real = chief_ray_height(p, field, z_img, wavelength)
        if math.isinf(object_distance):
            parax = -fo.focal_length * math.tan(theta)
        else:
            parax = magnification(p, object_distance, wavelength) * field[1][1]
        out.append((real - parax) / parax)
    return np.array(out)


def field_curves(p: Prescription, field_angles, object_distance=math.inf, wavelength=D_LINE, *, step=1e-3):
    """Tangential and sagittal focus shifts (m, along the axis from the paraxial image plane) over the field.

    Each focus is where two rays a small step (``step`` of the entrance-pupil radius) either side of the chief ray,
    in the meridional (tangential) or sagittal direction, cross in image space. Returns ``(dz_t, dz_s)`` arrays.
    """
    fo = first_order(p, wavelength)
    z_img = fo.last_vertex + image_distance(p, object_distance, wavelength)
    start = front_cap_z(p) - 1e-3
    eps = step * fo.entrance_pupil_diameter / 2
    tang, sag = [], []
    for theta in np.atleast_1d(np.asarray(field_angles, float)):
        field = object_field(object_distance, theta)
        o_c, d_c = aim_chief_ray(p, field, wavelength)
        centre = to_plane(o_c, d_c, fo.entrance_pupil_position).reshape(3)[:2]
        for offsets, out, axis in (((0.0, eps), tang, 1), ((eps, 0.0), sag, 0)):
            xy = np.array([centre + offsets, centre - np.array(offsets)])
            o, d = object_rays(p, field, xy, fo.entrance_pupil_position, start)
            pts, dd, alive = trace(p, o, d, wavelength)
            if not alive.all():
                # a ray that died at a rim has no image-space line: the focus of this field is unknown
                out.append(math.nan)
                continue
            # the z where the two rays' separation along `axis` vanishes (transverse crossing)
            a0, a1 = pts[0, axis], pts[1, axis]
            s0, s1 = dd[0, axis] / dd[0, 2], dd[1, axis] / dd[1, 2]
            z0, z1 = pts[0, 2], pts[1, 2]
            # x_i(z) = a_i + s_i (z - z_i)
            z = ((a1 - s1 * z1) - (a0 - s0 * z0)) / (s0 - s1)
            out.append(z - z_img)
    return np.array(tang), np.array(sag)


def longitudinal_colour(p: Prescription, object_distance=math.inf, wavelengths=(F_LINE, D_LINE, C_LINE)):
    """Paraxial image distances behind the last vertex (m) at each wavelength (default F, d, C lines)."""
    return np.array([image_distance(p, object_distance, lam) for lam in wavelengths])


