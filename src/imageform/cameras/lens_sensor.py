"""
The ``lens`` camera's sampling and trace, generic over the Dr.Jit array type
============================================================================

What the ``lens`` camera plugin (:mod:`imageform.cameras.plugins.lens`, its estimator documented there) and the
analysis share: the exit-pupil sampling region (:func:`pupil_bounds`, :func:`camera_region`,
:func:`rear_point`), the camera rays' sampling and trace through the one ray-surface kernel
(:func:`trace_camera_rays`, :mod:`imageform.optics.lens.surfaces`), the surfaces' index ratios at the d line
(:func:`imageform.optics.lens.kernel.surface_eta_ratios`) and the counts of rays that pass (:func:`sampling_efficiency`,
:func:`unconverged_fraction`). Lens frame (``z`` towards the film), SI.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ..optics import lens as real_lens
from ..optics.lens.kernel import surface_eta_ratios
from ..optics.lens.surfaces import trace

__all__ = ["pupil_bounds", "sampling_efficiency", "unconverged_fraction", "CameraRegion",
           "camera_region", "trace_camera_rays", "rear_point", "clear_bounds_cache"]


@functools.lru_cache(maxsize=32)
def _bounds_cached(prescription: real_lens.Prescription, film_z_lens: float, max_radius: float):
    """Exit-pupil bounds, cached by the (frozen, hashable) prescription itself."""
    return real_lens.exit_pupil_bounds(prescription, film_z_lens, max_radius)


def clear_bounds_cache():
    """Forget the cached exit-pupil bounds (for timing their construction)."""
    _bounds_cached.cache_clear()


def _film_corners_lens(model):
    """Lens-frame positions of the film's corners and centre (m)."""
    film = model.film
    us = [-film.width / 2 + film.shift[0], film.width / 2 + film.shift[0]]
    vs = [-film.height / 2 + film.shift[1], film.height / 2 + film.shift[1]]
    pts = [film.point(model.film_z, u, v) for u in us for v in vs]
    pts.append(film.point(model.film_z, film.shift[0], film.shift[1]))
    out = np.array(pts, float)
    out[:, 2] = -out[:, 2]
    return out


def pupil_bounds(model):
    """The camera's sampling region: ``("radial", z_plane, max_radius, bounds)`` for an untilted film, or
    ``("square", z_plane, half_size)`` for a tilted one (lens frame, m)."""
    p = model.prescription
    corners = _film_corners_lens(model)
    max_radius = float(np.max(np.hypot(corners[:, 0], corners[:, 1]))) * (1 + 1e-9) + 1e-12
    z_plane = real_lens.rear_plane_z(p)
    if not any(model.film.tilt):
        z_s, bounds = _bounds_cached(p, float(-model.film_z), max_radius)
        return ("radial", z_s, max_radius, bounds)
    last = p.surfaces[-1]
    sag = last.sag_extent[1] - last.sag_extent[0]
    nearest = float(np.min(corners[:, 2] - z_plane))
    if not nearest > 0:
        raise ValueError("the tilted film reaches the lens's last surface: increase image_distance or reduce the "
                         "tilt")
    half = last.semi_diameter + sag / nearest * (max_radius + last.semi_diameter)
    return ("square", z_plane, half)


@dataclass(frozen=True)
class CameraRegion:
    """The camera-ray sampling region in the kernel's array types: ``kind`` ``"radial"`` (per-bin rectangles
    ``bounds``, an array of 4 floats per bin, rotated to the film point's azimuth) or ``"square"`` (``half``)."""

    kind: str
    rear_z: float
    r_max: float = 0.0
    bins: int = 0
    bounds: object = None
    half: float = 0.0


def camera_region(model, float_type) -> CameraRegion:
    """:func:`pupil_bounds` as the camera samples it, with the bounds in a ``float_type`` array."""
    region = pupil_bounds(model)
    if region[0] == "radial":
        _, z_s, r_max, bounds = region
        return CameraRegion("radial", float(z_s), float(r_max), len(bounds),
                            float_type(np.ascontiguousarray(bounds, np.float64).ravel()))
    return CameraRegion("square", float(region[1]), half=float(region[2]))


def rear_point(region: CameraRegion, x, sample, valid=True, rear_z=None):
    """The camera's rear-plane point for film points ``x`` (lens frame) and two uniform samples: ``(y, area,
    valid)``, ``y`` uniform by area on the film point's rectangle of the sampling region (:func:`camera_region`),
    ``area`` that rectangle's, ``valid`` false where the film point's bin has none. ``rear_z`` replaces the
    region's plane (derivatives)."""
    import drjit as dr

    float_type = type(x[0])
    valid = valid & (x[0] == x[0])
    rear = region.rear_z if rear_z is None else rear_z
    if region.kind == "radial":
        r2 = dr.fma(x[0], x[0], x[1] * x[1])
        has_r = r2 > 0
        inv_r = dr.select(has_r, dr.rsqrt(r2), 0.0)
        cos_phi = dr.select(has_r, x[0] * inv_r, 1.0)
        sin_phi = x[1] * inv_r                      # 0 on the axis (inv_r = 0 there)
        bins_per_metre = region.bins / region.r_max    # a literal in the kernel
        i = dr.uint32_array_t(float_type)(dr.minimum(dr.floor(r2 * inv_r * bins_per_metre), region.bins - 1))
        x_lo, x_hi, y_lo, y_hi = (dr.gather(float_type, region.bounds, 4 * i + j) for j in range(4))
        valid = valid & (x_lo <= x_hi)
        a = dr.lerp(x_lo, x_hi, sample[0])
        b = dr.lerp(y_lo, y_hi, sample[1])
        y = (a * cos_phi - b * sin_phi, a * sin_phi + b * cos_phi, rear + 0.0 * a)
        area = (x_hi - x_lo) * (y_hi - y_lo)
    else:
        h = region.half
        y = ((2.0 * sample[0] - 1.0) * h, (2.0 * sample[1] - 1.0) * h, rear + 0.0 * sample[0])
        area = 4.0 * h * h
    return y, area, valid


def trace_camera_rays(p, region: CameraRegion, x, film_normal, sample, etas, *, fresnel=False, at_stop=None,
                      valid=True, pupil_z=None, surfaces=None, rear_z=None, pupil_scale=None):
    """The camera's ray sampling and trace (``sample_ray``), generic over the Dr.Jit array type.

    ``x``: film points (lens frame, a tuple of three arrays); ``film_normal``: the film's unit normal (three
    floats); ``sample``: two uniform arrays for the rear plane; ``etas``: ``n_from / n_to`` per surface for a
    reversed trace. A point ``y`` uniform on the film point's rectangle of the rear plane is joined to ``x`` and
    traced through the kernel to the scene. Returns the kernel's :class:`~imageform.optics.lens.surfaces.Trace`
    in the lens frame: ``position``, ``direction``, ``valid``, ``throughput`` (the weight ``A_rect cos(th_film)
    cos(th_y) / |x - y|^2`` times the Fresnel transmittances) and ``unconverged`` (the rays an even asphere's
    Newton iteration failed for).

    ``pupil_z`` (derivatives only, :mod:`imageform.scene.gradient`): the sample is held fixed on the plane
    ``z = pupil_z`` (the paraxial exit pupil) instead of the rear plane, so that a moving film point ``x`` carries
    ``y`` with it, ``y = x + (e - x) k``, ``k = (z_rear - x_z) / (z_pupil - x_z)``, with the Jacobian ``(k /
    k_0)^2``; the values are unchanged, and the stop's rim (paraxially) no longer moves in sample space, so its
    boundary term vanishes. ``surfaces``: kernel surfaces to trace instead of ``p``'s (derivatives: their
    curvatures and vertices attached to the AD graph); ``rear_z``: the rear sampling plane's ``z`` instead of the
    region's (derivatives: it moves with the rear surfaces); ``pupil_scale``: the exit pupil's diameter over its
    value (derivatives: the held sample scales with the pupil, Jacobian ``pupil_scale^2``, so that the paraxial
    rim stays put when a surface changes).
    """
    import drjit as dr

    y, area, valid = rear_point(region, x, sample, valid, rear_z)
    jacobian = 1.0
    if pupil_z is not None:
        x0 = tuple(dr.detach(c) for c in x)
        k0 = (region.rear_z - x0[2]) / (dr.detach(pupil_z) - x0[2])
        k = (y[2] - x[2]) / (pupil_z - x[2])
        scale = 1.0 if pupil_scale is None else pupil_scale
        e = tuple((x0[i] + (y[i] - x0[i]) / k0) * scale for i in range(2))
        y = (x[0] + (e[0] - x[0]) * k, x[1] + (e[1] - x[1]) * k, y[2])
        jacobian = dr.square(k / k0 * scale)
    seg = (y[0] - x[0], y[1] - x[1], y[2] - x[2])
    dist2 = seg[0] * seg[0] + seg[1] * seg[1] + seg[2] * seg[2]
    inv_dist = dr.rsqrt(dist2)
    d = (seg[0] * inv_dist, seg[1] * inv_dist, seg[2] * inv_dist)
    cos_film = dr.abs(d[0] * film_normal[0] + d[1] * film_normal[1] + d[2] * film_normal[2])
    weight = area * jacobian * cos_film * dr.abs(d[2]) * (inv_dist * inv_dist)
    valid = valid & (seg[2] < 0)
    surfaces = p.kernel_surfaces if surfaces is None else surfaces
    return trace(surfaces, y, d, etas, valid=valid, reverse=True, throughput=weight, fresnel=fresnel,
                 at_stop=at_stop)



def sampling_efficiency(model, rays: int = 200_000, seed: int = 1) -> float:
    """Fraction of camera rays that pass the lens, counted by the camera's own sampling and trace
    (:func:`trace_camera_rays`, the code ``sample_ray`` runs) in single precision (``drjit.llvm.ad.Float``, as
    the ``llvm_ad_*`` variants render), at the d line; ``rays`` film points uniform on the film."""
    return _camera_ray_counts(model, rays, seed)[0]


def unconverged_fraction(model, rays: int = 200_000, seed: int = 1) -> float:
    """Fraction of camera rays (sampled and traced as :func:`sampling_efficiency`'s, in single precision) that
    an even asphere's Newton iteration did not converge for: they carry nothing in the render (0 for a lens
    without aspheres)."""
    return _camera_ray_counts(model, rays, seed)[1]


def _camera_ray_counts(model, rays, seed):
    """``(passing, unconverged)`` fractions of ``rays`` camera rays (see :func:`sampling_efficiency`)."""
    import drjit as dr
    from drjit.llvm.ad import Float

    rays = int(rays)
    if not 1 <= rays <= 10_000_000:
        raise ValueError(f"rays = {rays!r} is out of range: must be 1..10000000")
    rng = np.random.default_rng(seed)
    film = model.film
    u = (rng.random(rays) - 0.5) * film.width + film.shift[0]
    v = (rng.random(rays) - 0.5) * film.height + film.shift[1]
    x = film.point(model.film_z, u, v)
    x[:, 2] = -x[:, 2]
    normal = np.asarray(model.film_frame()[3], float) * np.array([1.0, 1.0, -1.0])
    region = camera_region(model, Float)
    s = rng.random((2, rays))
    xs = tuple(Float(np.ascontiguousarray(x[:, i], np.float32)) for i in range(3))
    sample = (Float(s[0].astype(np.float32)), Float(s[1].astype(np.float32)))
    out = trace_camera_rays(model.prescription, region, xs, tuple(float(c) for c in normal), sample,
                            surface_eta_ratios(model.prescription, reverse=True))
    valid, failed = out.valid, out.unconverged | (out.valid & False)
    return float(dr.count(valid)[0]) / rays, float(dr.count(failed)[0]) / rays
