"""
Surface geometry and the ray-surface kernel, in plain Dr.Jit
=============================================================

One definition of every surface operation a real lens needs, used by the ``lens`` camera (inside Mitsuba, on
``mi.Float``) and by the analysis (:mod:`~imageform.optics.lens.rays`, on ``drjit.llvm.ad.Float64``): the
surface classes (:class:`Plane`, :class:`Sphere`, :class:`EvenAsphere`: ``sag``, ``normal``, ``intersect``), Snell's law
(:func:`refract`), the Fresnel transmittance, the rim test and the stop test (circle or regular polygon), and
:func:`trace`, the one routine that carries rays through the surfaces in either direction (one :class:`Trace` out).

Every function takes and returns tuples ``(x, y, z)`` of Dr.Jit arrays (or Python floats) and uses ``dr.*``
operations only, so it is generic over the array type it is given (single or double precision, scalar or
vectorised, with or without AD) and differentiable: there is no numpy and no cast inside. Lens-frame
conventions (SI, ``z`` towards the film, the front vertex at ``z = 0``) are those of
:mod:`imageform.optics.lens`.

Intersection
------------
A sphere of curvature ``c`` with its vertex at ``z_v`` is ``c |q|^2 - 2 q_z = 0``, ``q = p - (0, 0, z_v)``. The
ray is first carried to the vertex's tangent plane, ``t_0 = -q_z / d_z`` (no cancellation: from a distant start
``b^2 - c g`` cancels, catastrophically in single precision), and the sphere is met from there: with ``q_0`` on
the plane, ``c t^2 + 2 b t + g = 0`` with ``b = c q_0.d - d_z`` and ``g = c |q_0|^2`` has the roots ``g / Q``
and ``Q / c``, ``Q = -b + sign(-b) sqrt(b^2 - c g)`` (stable as ``c -> 0``). ``g / Q``, continuous with the
plane's ``t = 0``, is the vertex cap's crossing and must lie on the vertex hemisphere (``c z < 1``) no further
than :data:`RAY_TOLERANCE` behind the start; ``Q / c`` is the far side of the sphere. The unit normal
``(c x, c y, c q_z - 1)`` faces the scene. The kernel carries ``q_0``, ``b`` and ``b^2 - c g`` multiplied by
``d_z`` (``d_z^2``), so that ``t_0`` and ``g / Q`` share one reciprocal, ``1 / (d_z Q d_z)``: one division per
sphere instead of two (the same roots; float32 results agree to rounding, ``test_lens_kernel.py``).

Even aspheres
-------------
``z(r) = c r^2 / (1 + sqrt(1 - (1 + k) c^2 r^2)) + sum_i a_i r^(2i)``. The conic alone is a quadric, ``c rho + c
(1 + k) z^2 - 2 z = 0`` (``rho = x^2 + y^2``), met in closed form from the tangent plane as the sphere is (``A =
c (1 + k d_z^2)`` replaces ``c`` as the quadratic's leading coefficient), on the vertex sheet (``(1 + k) c z <
1``; elsewhere the start is the plane's point). Newton's iteration on the sag residual ``f(t) = z(t) - z(rho(t))``
then adds the polynomial terms: at most :data:`NEWTON_ITERATIONS` steps in double precision and
:data:`NEWTON_ITERATIONS_SINGLE` in single, unrolled (a fixed count with a convergence mask: the kernel stays one
block of vectorised code per surface, inside Mitsuba's symbolic loops too), until ``|f|`` meets the criterion of
the array's precision (:meth:`EvenAsphere.for_aperture`: ``1e-13`` of the clear aperture in double, the derived
float32 rounding floor of the sag near the rim in single). The steps run without derivatives; one last step with
them gives the implicit function's derivative at the root. A ray that has not converged is not valid, and
:func:`trace` counts it (:attr:`Trace.unconverged`).

References
----------
:cite:`Pharr2023` M. Pharr, W. Jakob, G. Humphreys, *Physically Based Rendering*, 4th ed., sec. 5.3
(RealisticCamera: one intersection routine and one refraction for both trace directions).
:cite:`Smith2008` W. J. Smith, *Modern Optical Engineering*, 4th ed. (2008), ch. 10 (real ray trace).
:cite:`Hecht2017` E. Hecht, *Optics*, 5th ed. (2017), sec. 4.6 (Fresnel equations).
:cite:`Forbes2007` G. W. Forbes, *Shape specification for axially symmetric optical surfaces*, Opt. Express 15
(2007) 5218 (the even-asphere sag and its conic term).
:cite:`Higham2002` N. J. Higham, *Accuracy and Stability of Numerical Algorithms*, 2nd ed. (2002), ch. 2-5 (the
rounding of sums, square roots and Horner's rule behind the float32 criterion).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import drjit as dr

__all__ = ["RAY_TOLERANCE", "UNIT_ROUNDOFF", "NEWTON_ITERATIONS", "NEWTON_ITERATIONS_SINGLE",
           "NEWTON_LOOP", "DOUBLE_RELATIVE_TOLERANCE", "ROUNDING_SAFETY", "Plane", "Sphere", "EvenAsphere",
           "KernelSurface", "refract", "fresnel_transmittance", "inside_rim", "inside_stop", "Trace", "trace"]

RAY_TOLERANCE = 1e-9
"""How far (m) behind its start a ray may meet a surface and still count as meeting it: the one tolerance of the
kernel, in the camera and in the analysis (a ray sampled on the rear plane starts on the rim of the last
surface; single-precision rounding of positions near 5 cm is about 4e-9 m)."""


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@dataclass(frozen=True)
class Plane:
    """A plane ``z = vertex_z`` (m), normal to the axis."""

    vertex_z: float

    curvature = 0.0

    def sag(self, h):
        """``z`` of the surface at height ``h`` relative to its vertex (m): 0."""
        return h * 0.0

    def normal(self, point):
        """Unit normal at ``point``, facing the scene (``-z``)."""
        return (0.0, 0.0, -1.0)

    def intersect(self, origin, direction):
        """Where the ray ``origin + t direction`` meets the plane, and whether it does (ahead of the start).

        A ray parallel to the plane gives inf or NaN, which fails the test: it does not meet it.
        """
        t = (self.vertex_z - origin[2]) / direction[2]
        point = (origin[0] + t * direction[0], origin[1] + t * direction[1], self.vertex_z + 0.0 * t)
        return point, t > -RAY_TOLERANCE


@dataclass(frozen=True)
class Sphere:
    """A sphere of signed ``curvature`` (1/m, ``> 0``: centre behind the vertex) with its vertex at ``vertex_z``."""

    curvature: float
    vertex_z: float

    def sag(self, h):
        """``z`` of the surface at height ``h`` relative to its vertex (m): ``c h^2 / (1 + sqrt(1 - c^2 h^2))``."""
        c = self.curvature
        return c * h * h / (1.0 + dr.sqrt(dr.maximum(1.0 - c * c * h * h, 0.0)))

    def normal(self, point):
        """Unit normal ``(c x, c y, c q_z - 1)`` at a ``point`` on the sphere, facing the scene."""
        c = self.curvature
        return (c * point[0], c * point[1], c * (point[2] - self.vertex_z) - 1.0)

    def intersect(self, origin, direction):
        """Where the ray meets the vertex cap, from the vertex's tangent plane (module docstring), and whether it
        does."""
        c = self.curvature
        dx, dy, dz = direction
        # the module docstring's q_0, b and b^2 - c g, each times d_z (d_z^2 for the square), so that the two
        # divisions (t_0 = -q_z / d_z and g / Q) become one reciprocal, 1 / (d_z Q d_z)
        n0 = self.vertex_z - origin[2]                      # t_0 d_z
        qx = dr.fma(origin[0], dz, n0 * dx)                 # q_0 d_z
        qy = dr.fma(origin[1], dz, n0 * dy)
        r2 = dr.fma(qx, qx, qy * qy)                        # |q_0|^2 d_z^2
        b = dr.fma(c, dr.fma(qx, dx, qy * dy), -(dz * dz))  # b d_z
        disc = dr.fma(b, b, -(c * c) * r2)                  # (b^2 - c g) d_z^2
        q = dr.copysign(dr.safe_sqrt(disc), -b) - b         # Q d_z
        inv = dr.rcp(dz * q)
        t = (c * r2) * inv                                  # g / Q
        inv_dz = q * inv                                    # 1 / d_z
        tz = t * dz
        ok = (disc >= 0) & (c * tz < 1.0) & (dr.fma(n0, inv_dz, t) > -RAY_TOLERANCE)
        return (dr.fma(qx, inv_dz, t * dx), dr.fma(qy, inv_dz, t * dy), self.vertex_z + tz), ok


UNIT_ROUNDOFF = {32: 2.0 ** -24, 64: 2.0 ** -53}
"""Unit roundoff ``u`` of IEEE single and double precision (half an ulp of 1)."""

NEWTON_ITERATIONS = 8
"""The most Newton steps an even asphere's intersection takes in double precision (the bound of the iteration).
From the conic's own root the polynomial terms of a published asphere are met to 1e-13 relative in 2-4 steps (a
pure conic in 1); a ray that has not converged after these many carries nothing and is counted."""

NEWTON_ITERATIONS_SINGLE = 3
"""The same bound in single precision (the camera), whose criterion (:meth:`EvenAsphere.for_aperture`) is met in
1-2 steps from the conic's root (quadratic convergence from a start within the polynomial terms' sag); every step
costs the camera time on every ray (the iteration is unrolled), so the bound is tight and the count is measured
(``tests/optics/test_asphere.py``)."""

NEWTON_LOOP = "unrolled"
"""How the Newton steps run: ``"unrolled"`` (a fixed count of steps with a convergence mask: straight-line code,
the faster in the camera, ``benchmarks/asphere.py``) or ``"while"`` (``drjit.while_loop``, which stops when every
ray has converged)."""

DOUBLE_RELATIVE_TOLERANCE = 1e-13
"""Double precision's convergence criterion for the even-asphere intersection: the sag residual ``|z - z(r)|`` at
most this times the surface's clear-aperture radius (m), unless the rounding floor of the residual's evaluation
(:meth:`EvenAsphere.for_aperture`) is larger."""

ROUNDING_SAFETY = 4.0
"""The factor on the derived rounding bound of the sag residual that the convergence criterion allows (the
bound is a worst case of first-order error terms; 4 leaves room for the terms of second order)."""


def _single(a) -> bool:
    """Whether ``a`` is a single- (or half-) precision Dr.Jit array (Python floats count as double)."""
    return dr.is_array_v(a) and dr.type_v(a) in (dr.VarType.Float32, dr.VarType.Float16)


@dataclass(frozen=True)
class EvenAsphere:
    """An even asphere: ``z(r) = c r^2 / (1 + sqrt(1 - (1 + k) c^2 r^2)) + sum_i a_i r^(2i)`` about its vertex
    at ``vertex_z`` (SI; ``coefficients`` are ``a_1, a_2, ...`` of ``r^2, r^4, ...`` in m^(1-2i)).

    ``tolerance32`` and ``tolerance64`` are the convergence criteria (m, on the sag residual) in single and double
    precision; :meth:`for_aperture` derives them for a clear aperture.
    """

    curvature: float
    conic: float
    coefficients: tuple
    vertex_z: float
    tolerance32: float = 1e-9
    tolerance64: float = 1e-15

    @classmethod
    def for_aperture(cls, curvature, conic, coefficients, vertex_z, semi_diameter) -> "EvenAsphere":
        """The asphere with the convergence criteria derived for a clear aperture of ``semi_diameter`` (m).

        The residual ``f = z - z(rho)``, ``rho = x^2 + y^2``, evaluated in precision ``u`` carries a rounding error
        of at most about ``u E`` with (first order, every term at its largest over ``0 <= r <= semi_diameter``)
        ``E = |z| + 4 |z_conic| + 2 n sum_i |a_i| rho^i + 1.5 r |dz/dr|``: the point's ``z``; the conic term's four
        operations (``rho``, the square root, the sum and the division); Horner's rule on ``n`` coefficients (two
        operations each, on the absolute terms); and ``rho``'s own three roundings (``3 u rho``), which move the
        sag by ``dz/drho 3 u rho = 1.5 u r dz/dr``. Newton's iteration cannot settle the residual below that floor,
        so single precision takes ``ROUNDING_SAFETY u_32 E`` as its criterion (float32 rounding of the sag near the
        aperture: about 5e-9 m on a 10 mm aperture with a 2 mm sag); double precision takes
        ``DOUBLE_RELATIVE_TOLERANCE semi_diameter``, or its own floor ``ROUNDING_SAFETY u_64 E`` where that is larger.
        """
        c, k, a = float(curvature), float(conic), tuple(float(x) for x in coefficients)
        r = [float(semi_diameter) * j / 256 for j in range(257)]
        worst = 0.0
        for h in r:
            rho = h * h
            w = math.sqrt(max(1.0 - (1.0 + k) * c * c * rho, 0.0))
            z_conic = c * rho / (1.0 + w)
            poly = sum(abs(ai) * rho ** i for i, ai in enumerate(a, 1))
            z = abs(z_conic + sum(ai * rho ** i for i, ai in enumerate(a, 1)))
            slope = abs(c * h / max(w, 1e-300) + sum(2 * i * ai * h ** (2 * i - 1) for i, ai in enumerate(a, 1)))
            worst = max(worst, z + 4 * abs(z_conic) + 2 * len(a) * poly + 1.5 * h * slope)
        tol32 = ROUNDING_SAFETY * UNIT_ROUNDOFF[32] * worst
        tol64 = max(DOUBLE_RELATIVE_TOLERANCE * float(semi_diameter), ROUNDING_SAFETY * UNIT_ROUNDOFF[64] * worst)
        return cls(c, k, a, float(vertex_z), tol32, tol64)

    def _sag_slope(self, rho):
        """``z(rho)``, ``dz/drho`` and ``1 - (1 + k) c^2 rho`` (the conic's domain: ``>= 0``) at ``rho = r^2``.

        ``dz/drho`` of the conic term is ``c / (2 sqrt(1 - (1 + k) c^2 rho))`` (its ``dz/dr = c r / sqrt(...)``
        over ``2 r``): finite on the axis, no division by ``r``."""
        c, k = self.curvature, self.conic
        w2 = 1.0 - (1.0 + k) * (c * c) * rho
        inv_w = dr.rsqrt(dr.maximum(w2, 1e-30))           # one reciprocal square root serves w and dz/drho
        w = dr.maximum(w2, 0.0) * inv_w
        z = c * rho / (1.0 + w)
        dz = (0.5 * c) * inv_w
        if self.coefficients:
            poly = rho * 0.0 + self.coefficients[-1]          # Horner: sum a_i rho^(i-1) and its derivative
            dpoly = rho * 0.0
            for ai in self.coefficients[-2::-1]:
                dpoly = dr.fma(dpoly, rho, poly)
                poly = dr.fma(poly, rho, ai)
            z = dr.fma(poly, rho, z)                           # + sum a_i rho^i
            dz = dz + dr.fma(dpoly, rho, poly)                 # + sum i a_i rho^(i-1)
        return z, dz, w2

    def sag(self, h):
        """``z`` of the surface at height ``h`` relative to its vertex (m)."""
        return self._sag_slope(h * h)[0]

    def normal(self, point):
        """Unit normal at ``point``, facing the scene: ``(g x, g y, -1) / sqrt(1 + g^2 rho)``, ``g = 2 dz/drho``
        (the gradient of ``z(rho) - z``)."""
        x, y = point[0], point[1]
        rho = dr.fma(x, x, y * y)
        g = 2.0 * self._sag_slope(rho)[1]
        inv = dr.rsqrt(dr.fma(g * g, rho, 1.0))
        return (g * x * inv, g * y * inv, -inv)

    def intersect(self, origin, direction):
        """Where the ray meets the surface and whether it does (:meth:`intersect_converged` without the count)."""
        point, ok, _ = self.intersect_converged(origin, direction)
        return point, ok

    def intersect_converged(self, origin, direction):
        """Where the ray meets the surface, whether it does, and whether Newton's iteration converged.

        The ray is carried to the vertex's tangent plane (``q_0``, as for :class:`Sphere`), then to the conic's own
        root, then refined by at most :data:`NEWTON_ITERATIONS` Newton steps on ``f(t) = t d_z - z(rho(t))``,
        ``f' = d_z - 2 dz/drho (x d_x + y d_y)``, until ``|f|`` is within the criterion of the array's precision
        (:meth:`for_aperture`). The steps run without derivatives and one last step carries them: at the root
        that step's derivative is the implicit function's, ``dt = -df / f'`` (exact, and cheaper than
        differentiating every step). A ray that does not converge, meets the surface outside the conic's domain
        or behind its start is not ok.
        """
        c, k = self.curvature, self.conic
        dx, dy, dz = direction
        t0 = (self.vertex_z - origin[2]) / dz
        qx = dr.fma(t0, dx, origin[0])
        qy = dr.fma(t0, dy, origin[1])
        # the conic's root from q_0: c rho + c (1 + k) z^2 - 2 z = 0 along q_0 + t d is A t^2 + 2 B t + G = 0 with
        # A = c (1 + k d_z^2), B = c q_0.d - d_z, G = c |q_0|^2; the root continuous with t = 0 is G / Q,
        # Q = -B - sign(B) sqrt(B^2 - A G); on the vertex sheet 1 - (1 + k) c z > 0; elsewhere start on the plane
        b = dr.fma(c, dr.fma(qx, dx, qy * dy), -dz)
        g = c * dr.fma(qx, qx, qy * qy)
        disc = dr.fma(b, b, -(c * dr.fma(k, dz * dz, 1.0)) * g)
        q = dr.copysign(dr.safe_sqrt(disc), -b) - b
        t_start = g / q
        start_ok = (disc >= 0) & ((1.0 + k) * c * t_start * dz < 1.0) & dr.isfinite(t_start)
        t = dr.select(start_ok, t_start, 0.0 * t_start)
        tol = self.tolerance32 if _single(t) else self.tolerance64

        def residual(t):
            x = dr.fma(t, dx, qx)
            y = dr.fma(t, dy, qy)
            z, dzdrho, w2 = self._sag_slope(dr.fma(x, x, y * y))
            f = dr.fma(t, dz, -z)
            fp = dz - 2.0 * dzdrho * dr.fma(x, dx, y * dy)
            return f, fp, w2

        steps = (NEWTON_ITERATIONS_SINGLE if _single(t) else NEWTON_ITERATIONS) - 1
        with dr.suspend_grad():
            t = dr.detach(t)
            converged = t < t                                  # false, of the array's shape
            if NEWTON_LOOP == "while" and dr.is_array_v(t):
                def cond(t, i, converged):
                    return (i < steps) & ~converged

                def body(t, i, converged):
                    f, fp, _ = residual(t)
                    converged = converged | (dr.abs(f) <= tol)
                    return dr.select(converged, t, t - f / fp), i + 1, converged

                i = dr.zeros(dr.uint32_array_t(type(t)), dr.width(t))
                t, _, converged = dr.while_loop((t, i, converged), cond, body)
            else:
                for _ in range(steps):
                    f, fp, _ = residual(t)
                    converged = converged | (dr.abs(f) <= tol)
                    t = dr.select(converged, t, t - f / fp)
        f, fp, w2 = residual(t)
        converged = converged | (dr.abs(f) <= tol)
        t = t - f / fp                                         # the last step, with derivatives
        x, y = dr.fma(t, dx, qx), dr.fma(t, dy, qy)
        ok = converged & (w2 >= 0) & (t0 + t > -RAY_TOLERANCE) & dr.isfinite(t)
        return (x, y, self.vertex_z + t * dz), ok, converged


@dataclass(frozen=True)
class KernelSurface:
    """One surface as the kernel sees it: its ``shape`` (:class:`Plane`, :class:`Sphere` or :class:`EvenAsphere`),
    its clear aperture's ``semi_diameter`` (m), and whether it is the aperture stop (then ``blades``: 0 circular,
    ``>= 3`` a regular polygon with a vertex on ``+y``)."""

    shape: Plane | Sphere | EvenAsphere
    semi_diameter: float
    stop: bool = False
    blades: int = 0


def refract(direction, normal, eta):
    """Snell's law in vector form, ``t = eta d + (eta cos_i - cos_t) N`` (unit when ``d`` and ``N`` are).

    ``normal`` must face against ``direction``; ``eta = n / n'``. Returns ``(t, cos_i, cos_t, ok)``: ``ok`` is
    false for total internal reflection (``cos_t^2 < 0``) and for a ray meeting the surface from behind
    (``cos_i <= 0``, not a ray of the system).
    """
    cos_i = -_dot(normal, direction)
    cos_t2 = 1.0 - eta * eta * dr.fma(-cos_i, cos_i, 1.0)
    cos_t = dr.safe_sqrt(cos_t2)
    k = dr.fma(eta, cos_i, -cos_t)
    out = tuple(dr.fma(k, normal[i], eta * direction[i]) for i in range(3))
    return out, cos_i, cos_t, (cos_i > 0) & (cos_t2 >= 0)


def fresnel_transmittance(eta, cos_i, cos_t):
    """Unpolarised Fresnel power transmittance ``1 - (r_s^2 + r_p^2) / 2`` (Hecht sec. 4.6), ``eta = n / n'``."""
    rs = (eta * cos_i - cos_t) / (eta * cos_i + cos_t)
    rp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t)
    return 1.0 - 0.5 * (rs * rs + rp * rp)


def inside_rim(point, semi_diameter):
    """Whether ``point`` lies within a clear aperture of ``semi_diameter`` (m) about the axis."""
    return point[0] * point[0] + point[1] * point[1] <= semi_diameter * semi_diameter


def inside_stop(point, semi_diameter, blades):
    """Whether ``point`` passes the stop: a circle of ``semi_diameter`` (``blades`` 0), or the regular polygon of
    ``blades >= 3`` sides inscribed in it with a vertex on ``+y`` (its apothem is ``R cos(pi / blades)``)."""
    if blades < 3:
        return inside_rim(point, semi_diameter)
    x, y = point[0], point[1]
    sector = 2.0 * math.pi / blades
    psi = dr.atan2(x, y)
    psi = psi - sector * dr.floor(psi / sector) - 0.5 * sector
    return dr.sqrt(x * x + y * y) * dr.cos(psi) <= semi_diameter * math.cos(math.pi / blades)


class Trace(NamedTuple):
    """What :func:`trace` returns, the same fields whatever it is asked (Dr.Jit arrays, lens frame, m):

    ``position`` and ``direction``: the point on the last surface traced and the direction leaving it (tuples of
    three arrays); ``valid``: whether the ray passed every test; ``throughput``: the weight it started with, times
    the Fresnel transmittance of every refraction with ``fresnel``; ``unconverged``: whether an even asphere's
    Newton iteration failed for it (a ray alive until then; it is not valid); ``path``: the point on every surface
    traced, front first (Dr.Jit evaluates only what is used, so an unused path costs nothing)."""

    position: tuple
    direction: tuple
    valid: object
    throughput: object
    unconverged: object
    path: tuple


def trace(surfaces, origin, direction, etas, *, valid=True, reverse=False, clip=True, start_on_first=False,
          throughput=1.0, fresnel=False, at_stop=None) -> Trace:
    """Carry rays through ``surfaces`` (front first), front to back or (``reverse``) back to front.

    Parameters
    ----------
    surfaces : sequence of KernelSurface
    origin, direction : tuple of three arrays
        Lens frame (m); ``direction`` unit, pointing along the trace (``+z`` forwards, ``-z`` with ``reverse``).
    etas : sequence
        ``n_from / n_to`` at each surface in the direction of the trace (floats, or arrays per ray:
        :func:`~imageform.optics.lens.kernel.surface_eta_ratios`).
    valid : bool or bool array
        Rays already dead stay dead.
    clip : bool
        Apply the clear apertures and the stop (``False``: each surface extends over its vertex hemisphere).
    start_on_first : bool
        ``origin`` already lies on the first surface traced (no intersection there).
    throughput, fresnel :
        With ``fresnel``, ``throughput`` is multiplied by the Fresnel transmittance of every refraction.
    at_stop : callable or None
        ``direction -> direction`` applied where the ray crosses the stop (diffraction).

    Returns
    -------
    Trace
    """
    order = range(len(surfaces) - 1, -1, -1) if reverse else range(len(surfaces))
    path = []
    if valid is True and dr.is_array_v(origin[2]):
        valid = dr.mask_t(origin[2])(True)
    failed = valid & False
    for step, k in enumerate(order):
        s = surfaces[k]
        if not (start_on_first and step == 0):
            if isinstance(s.shape, EvenAsphere):
                origin, ok, converged = s.shape.intersect_converged(origin, direction)
                failed = failed | (valid & ~converged)
            else:
                origin, ok = s.shape.intersect(origin, direction)
            valid = valid & ok
        if s.stop:
            if clip:
                valid = valid & inside_stop(origin, s.semi_diameter, s.blades)
            if at_stop is not None:
                direction = at_stop(direction)
        else:
            if clip:
                valid = valid & inside_rim(origin, s.semi_diameter)
            normal = s.shape.normal(origin)
            if reverse:        # the normal faces the scene; a reversed ray runs towards it
                normal = (-normal[0], -normal[1], -normal[2])
            direction, cos_i, cos_t, ok = refract(direction, normal, etas[k])
            valid = valid & ok
            if fresnel:
                throughput = throughput * fresnel_transmittance(etas[k], cos_i, cos_t)
        path.append(origin)
    if reverse:
        path = path[::-1]
    return Trace(origin, direction, valid, throughput, failed, tuple(path))

