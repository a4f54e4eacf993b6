"""
The lens facade: media to eta, parametrised surfaces, one trace result, numpy in and out
========================================================================================

Around the ray-surface kernel (:mod:`~imageform.optics.lens.surfaces`) every caller needs the same few jobs; each
is written here once:

- **media to eta** (:func:`eta_ratios`, :func:`surface_eta_ratios`): the index ratio ``n / n'`` (the medium the
  ray leaves over the one it enters) at every surface in the direction of the trace, 1 at the stop (a plane in
  air, which does not refract), at one wavelength (floats) or one per ray (arrays);
- **parametrised surfaces** (:func:`parametrised_surfaces`): the kernel surfaces rebuilt with new vertex
  curvatures, vertices or conics (floats, or Dr.Jit arrays to differentiate or to keep one compiled kernel for
  every value), each keeping its kind, clear aperture, stop and even-asphere terms;
- **numpy in, numpy out** (:func:`trace_lens`): rays of any shape ``(..., 3)`` through a prescription in
  ``drjit.llvm.ad.Float64``, back as numpy arrays (:class:`LensTrace`).

The trace itself is :func:`~imageform.optics.lens.surfaces.trace` (Dr.Jit in, one
:class:`~imageform.optics.lens.surfaces.Trace` out, the same fields whatever is asked: pbrt-v4's
``RealisticCamera::TraceLensesFromFilm`` returns one optional ray, so does it).

References
----------
:cite:`Pharr2023` M. Pharr, W. Jakob, G. Humphreys, *Physically Based Rendering*, 4th ed., sec. 5.3
(RealisticCamera: one trace for both directions, one result).
:cite:`Smith2008` W. J. Smith, *Modern Optical Engineering*, 4th ed. (2008), ch. 10 (Snell's law ``n sin i = n'
sin i'``, whose ratio ``n / n'`` the vector form takes).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass

import drjit as dr
import numpy as np
from drjit.llvm.ad import Bool, Float64

from ..glass import D_LINE
from .surfaces import EvenAsphere, KernelSurface, Plane, Sphere, trace

__all__ = ["eta_ratios", "surface_eta_ratios", "parametrised_surfaces", "LensTrace", "trace_lens", "to_float64"]


# ============================================================================================ media to eta
def eta_ratios(n_before, n_after, stops, *, reverse: bool = False) -> list:
    """``n_from / n_to`` at every surface in the direction of the trace: ``n_before[k] / n_after[k]`` front to back,
    ``n_after[k] / n_before[k]`` with ``reverse``; 1.0 at a stop (``stops[k]`` true). The indices are floats or
    arrays (numpy, Dr.Jit: generic), the media in front of and behind each surface.

    >>> eta_ratios([1.0, 1.5, 1.0], [1.5, 1.0, 1.0], [False, False, True])
    [0.6666666666666666, 1.5, 1.0]
    >>> eta_ratios([1.0, 1.5, 1.0], [1.5, 1.0, 1.0], [False, False, True], reverse=True)
    [1.5, 0.6666666666666666, 1.0]
    """
    return [1.0 if stop else (na / nb if reverse else nb / na)
            for nb, na, stop in zip(n_before, n_after, stops, strict=True)]


def surface_eta_ratios(p, wavelength=D_LINE, *, reverse: bool = False, index=None) -> list:
    """``n / n'`` at every surface of the prescription ``p`` in the direction of the trace (:func:`eta_ratios`).

    ``wavelength`` (m): one number gives floats; an array (one wavelength per ray) gives ``Float64`` arrays at the
    surfaces with glass on either side (floats where one wavelength is shared, or both sides are air). ``index``:
    ``(medium, wavelength) -> n``, the index to use (default :meth:`~imageform.optics.glass.Medium.index`; a
    camera passes its own table, whose arrays are then returned as they are).
    """
    before, after = p.media()
    stops = [s.stop for s in p.surfaces]
    if index is not None:
        return eta_ratios([index(m, wavelength) for m in before], [index(m, wavelength) for m in after], stops,
                          reverse=reverse)
    lam = np.asarray(wavelength, float)
    values = np.unique(lam)
    if lam.ndim == 0 or len(values) <= 1:
        n_before, n_after = p.indices(float(values[0]) if len(values) else D_LINE)     # kept on the prescription
        return eta_ratios([float(n) for n in n_before], [float(n) for n in n_after], stops, reverse=reverse)
    lam = lam.ravel()
    return [eta if isinstance(eta, float) else to_float64(eta)
            for eta in eta_ratios([1.0 if m.is_air else np.asarray(m.index(lam), float) for m in before],
                                  [1.0 if m.is_air else np.asarray(m.index(lam), float) for m in after], stops,
                                  reverse=reverse)]


# ============================================================================================ parametrised surfaces
def parametrised_surfaces(surfaces, *, curvatures=None, vertices=None, conics=None) -> tuple:
    """The kernel surfaces (:class:`~.surfaces.KernelSurface`, front first) with new vertex ``curvatures`` (1/m),
    ``vertices`` (``z``, m) and ``conics``: each a sequence with one entry per surface (``None`` keeps that
    surface's value), or ``None`` for all. Entries may be Dr.Jit arrays (a derivative, or an opaque input that one
    compiled kernel serves for every value).

    A surface keeps its kind, clear aperture, stop and polynomial terms (and an even asphere its convergence
    criteria); a plane given a curvature becomes a sphere, a sphere given a conic an even asphere (with the
    criteria of its prescribed shape: build it with :meth:`~.surfaces.EvenAsphere.for_aperture` first where they
    matter). A stop is not reshaped (it stays a plane), but moves.
    """
    out = []
    for k, s in enumerate(surfaces):
        c = None if curvatures is None else curvatures[k]
        z = s.shape.vertex_z if vertices is None or vertices[k] is None else vertices[k]
        kappa = None if conics is None else conics[k]
        shape = s.shape
        if s.stop:
            shape = Plane(z)
        elif isinstance(shape, EvenAsphere):
            shape = dataclasses.replace(shape, vertex_z=z, **({} if c is None else {"curvature": c}),
                                        **({} if kappa is None else {"conic": kappa}))
        elif kappa is not None:
            shape = EvenAsphere(shape.curvature if c is None else c, kappa, (), z)
        elif isinstance(shape, Sphere) or c is not None:
            shape = Sphere(shape.curvature if c is None else c, z)
        else:
            shape = Plane(z)
        out.append(KernelSurface(shape, s.semi_diameter, s.stop, s.blades))
    return tuple(out)


# ============================================================================================ numpy in and out
def to_float64(values) -> Float64:
    """A numpy array (or anything ``np.asarray`` takes) as a ``drjit.llvm.ad.Float64`` array (flattened)."""
    return Float64(np.ascontiguousarray(np.ravel(values), dtype=np.float64))


@dataclass(frozen=True)
class LensTrace:
    """Rays traced by :func:`trace_lens` (numpy, lens frame, m), for rays of shape ``(..., 3)``:

    ``position`` and ``direction`` ``(..., 3)``: where each ray leaves the last surface traced and its direction;
    ``valid`` ``(...)``: whether it passed every test (the numbers of a dead ray are not meaningful);
    ``unconverged`` ``(...)``: whether an even asphere's Newton iteration failed for it (it is not valid);
    ``path`` ``(n_surfaces, ..., 3)``: the point on every surface traced, front first, or on the surfaces asked for
    (``None`` unless recorded).

    The fields are copied out of the evaluated Dr.Jit arrays when first read (a caller that reads ``valid`` alone
    copies one array).
    """

    arrays: tuple
    """The evaluated arrays (Dr.Jit, or numpy for no rays): the position's and the direction's three components,
    ``valid``, ``unconverged``, then three per recorded surface."""
    shape: tuple
    """The rays' shape ``(..., 3)``."""
    recorded: bool = False

    def _flat(self, i, dtype=float) -> np.ndarray:
        return np.broadcast_to(np.asarray(self.arrays[i], dtype), (math.prod(self.shape[:-1]),))

    def _points(self, i) -> np.ndarray:
        return np.stack([self._flat(j) for j in range(i, i + 3)], axis=-1).reshape(self.shape)

    @functools.cached_property
    def position(self) -> np.ndarray:
        return self._points(0)

    @functools.cached_property
    def direction(self) -> np.ndarray:
        return self._points(3)

    @functools.cached_property
    def valid(self) -> np.ndarray:
        return self._flat(6, bool).reshape(self.shape[:-1])

    @functools.cached_property
    def unconverged(self) -> np.ndarray:
        return self._flat(7, bool).reshape(self.shape[:-1])

    @functools.cached_property
    def path(self) -> np.ndarray | None:
        if not self.recorded:
            return None
        return np.stack([self._points(i) for i in range(8, len(self.arrays), 3)]).reshape(
            ((len(self.arrays) - 8) // 3,) + tuple(self.shape))


def trace_lens(p, origins, directions, wavelength=D_LINE, *, surfaces=None, reverse: bool = False, clip: bool = True,
               record=False, at_stop=None) -> LensTrace:
    """Trace numpy rays through the prescription ``p`` on the ray-surface kernel (:func:`~.surfaces.trace`) in
    ``drjit.llvm.ad.Float64``.

    ``origins``, ``directions`` broadcast to ``(..., 3)`` (directions normalised here); ``wavelength`` (m) one
    number or one per ray (:func:`surface_eta_ratios`); ``surfaces``: the kernel surfaces to trace (default
    ``p.kernel_surfaces``; the first ``k`` of them to stop early, or :func:`parametrised_surfaces` of them);
    ``reverse``, ``clip`` and ``at_stop`` as for :func:`~.surfaces.trace`; ``record``: also return the points on
    every surface (``True``), or on the surfaces of these indices only (a sequence: ``path[j]`` is then the point
    on surface ``record[j]``; only what is returned is computed and copied).
    """
    surfaces = p.kernel_surfaces if surfaces is None else tuple(surfaces)
    pts = np.asarray(origins, float)
    d = np.asarray(directions, float)
    shape = np.broadcast_shapes(pts.shape, d.shape)
    pts = np.broadcast_to(pts, shape).reshape(-1, 3)
    d = np.broadcast_to(d, shape).reshape(-1, 3)
    d = d / np.linalg.norm(d, axis=-1, keepdims=True)
    n = len(pts)
    recorded = () if record is False else range(len(surfaces)) if record is True else tuple(record)
    if n == 0:
        return LensTrace((np.zeros(0),) * (8 + 3 * len(recorded)), shape, record is not False)
    origin = tuple(to_float64(pts[:, i]) for i in range(3))
    direction = tuple(to_float64(d[:, i]) for i in range(3))
    lam = wavelength if np.ndim(wavelength) == 0 else np.broadcast_to(np.asarray(wavelength, float), shape[:-1])
    etas = surface_eta_ratios(p, lam, reverse=reverse)[:len(surfaces)]
    t = trace(surfaces, origin, direction, etas, reverse=reverse, clip=clip, at_stop=at_stop)
    valid = t.valid | Bool(False)       # a full-size mask even when every test was a constant
    failed = t.unconverged | Bool(False)
    arrays = [*t.position, *t.direction, valid, failed] + [c for k in recorded for c in t.path[k]]
    arrays = [a + 0.0 * origin[0] if isinstance(a, float) else a for a in arrays]
    dr.eval(*arrays)
    return LensTrace(tuple(arrays), shape, record is not False)
