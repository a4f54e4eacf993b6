"""
Lens optimisation by gradients of the real-ray trace
====================================================

:func:`optimize` changes chosen radii, thicknesses and conics of a prescription so that the RMS spot radius of
real rays, over fields and wavelengths, is smallest: the rays are traced by the ray-surface kernel the ``lens`` camera
renders with (:func:`~imageform.optics.lens.surfaces.trace`) in ``drjit.llvm.ad.Float64``, and Dr.Jit's
reverse mode gives the merit's gradient, which drives scipy's L-BFGS-B. SI throughout (radii, thicknesses, focal
length and wavelengths in m, fields in radians, objects at infinity).

The merit (``merit = "spot_rms"``)
-----------------------------------
- **Pupil sampling** (deterministic): per field and wavelength, ``rings`` rings at the Gauss-Legendre nodes of
  ``u = rho^2`` on ``[0, 1]`` (the pupil's area coordinate: ring ``j`` has weight ``w_j / 2``), each with
  ``azimuths`` rays at ``phi_m = 2 pi (m + 1/2) / azimuths``, on the paraxial entrance pupil (radius ``r_EP``,
  plane ``z_EP``; rims are not applied, the convention of lens-design programs). For a transverse aberration that
  is a polynomial in ``u`` and a trigonometric polynomial in ``phi`` the mean squares are exact up to degree
  ``2 rings - 1`` in ``u`` and ``azimuths - 1`` in ``phi`` (third-order spherical aberration's squared spot is
  ``u^3``).
- **Spot**: per field, the rays of every wavelength (equal weight per wavelength) about their common flux-weighted
  centroid (lateral colour counts); the merit is the root of the fields' mean square radius.
- **Focus**: the best focus, solved in closed form at every evaluation: with a ray's position ``p`` on the plane
  of the paraxial focus (d line; near the spot, so that nothing cancels) and its slope ``s = (d_x, d_y) / d_z``,
  the spot on the plane ``delta`` behind it has the mean square ``A + 2 B delta + C delta^2`` (``A = <|p -
  <p>|^2>``, ``B = <(p - <p>).(s - <s>)>``,
  ``C = <|s - <s>|^2>``, summed over fields), smallest at ``delta = -B / C`` with the value ``A - B^2 / C``: one
  film plane for every field and wavelength (:attr:`Optimization.image_distance`).
- **Surfaces**: every surface is traced as the kernel's own shape (:attr:`~.prescription.Prescription
  .kernel_surfaces`: spheres, planes, even aspheres with their conic and polynomial terms), its vertex curvature,
  conic and vertex position set by the variables; the paraxial data use the paraxial curvature ``c + 2 a_1``
  (:attr:`~.prescription.Surface.paraxial_curvature`).
- **Focal length** (``focal_length``): held by solving the last refracting surface's paraxial curvature at every
  evaluation (d line; :func:`~imageform.optics.lens.paraxial.solve_last_curvature`, exact and linear in it, and
  differentiable through the paraxial trace, so the gradient is that of the constrained problem); its vertex
  curvature is that minus ``2 a_1``.
- **Aperture** (``f_number``): the entrance pupil's radius is ``f / (2 N)`` at every evaluation (``f`` held or
  the current EFL), and the returned prescription's stop is sized for it
  (:func:`~imageform.optics.lens.prescription.stop_diameter_for_f_number`); without it the prescribed stop, imaged
  through the surfaces in front of it (:func:`~imageform.optics.lens.paraxial.entrance_pupil_from`).

Variables are keys ``"surfaces.<i>.radius"``, ``"surfaces.<i>.thickness"`` and ``"surfaces.<i>.conic"``
(indexing the prescription's surfaces). A radius is optimised as its curvature ``c = 1/R`` (scaled by the focal
length), which passes smoothly through a plane (``c = 0``) and on which the aberrations depend polynomially; a
thickness as itself (scaled by the focal length); a conic as itself (the surface becomes an even asphere, whose
Newton criteria are those of its starting shape).

The physical domain
-------------------
The optimiser stays where the lens is physical: every clear aperture lies on its surface (``|c| <= 1 /
semi_diameter`` for a sphere, ``(1 + k) c^2 r^2 <= 1`` for a conic, the solved radius too) and no two neighbouring
surfaces cross inside their common clear aperture (the edge and every height between: gap ``>= 0``). What is linear
in one variable is an L-BFGS-B bound (a curvature's ``|c| <= 1 / semi_diameter``; a thickness between surfaces
whose shapes are fixed: at least the largest sag difference); the rest (a solved radius, a gap between surfaces
whose curvature is free) is a wall: a point outside the domain has an infinite merit, and the line search steps
back from it, as from a ray that misses a surface (:meth:`SpotMerit.outside` names the variables that would leave
it). A start outside the domain, or one whose rays are lost, is refused before work, naming the input (the
variable, ``focal_length`` or ``f_number``) and its unit.

Convergence is verified, not assumed
------------------------------------
``converged = True`` means that L-BFGS-B stopped before its iteration limit (by its convergence test, or with a line
search that stalled) *and* the result was verified a local optimum: the merit at each variable's value
plus and minus its final step is worse by more than the merit's rounding (:data:`MERIT_ROUNDING`, relative); a
probe outside the domain or its bounds counts as worse (an optimum on the domain's edge), and the Hessian of the
variables not at an edge must be positive definite (no saddle). Where the final step is too short for its rise to
be resolved, the probe is the shortest step whose quadratic rise is :data:`RESOLVED_RISE` roundings (from the
Hessian's diagonal). Otherwise ``converged = False``, and :attr:`Optimization.reason` says why.

Third-order references
----------------------
The optima are checked (:mod:`imageform.validate.experiments.lens_optimize`) against third-order theory:

- a thin singlet, object at infinity, stop at the lens: Seidel's ``S_I`` as a function of the shape factor
  ``q = (c_1 + c_2) / (c_1 - c_2)`` (Coddington's; Welford's ``B``) and the conjugate factor ``p`` (``-1`` for an
  object at infinity) is the quadratic ``(y^4 phi^3 / 4) [(n / (n - 1))^2 + b q^2 + c q p + (3 n + 2) p^2 / n]``,
  ``b = (n + 2) / (n (n - 1)^2)``, ``c = 4 (n + 1) / (n (n - 1))`` (Welford ch. 7), so ``dS_I / dq = 0`` at
  ``q_min = -2 (n^2 - 1) p / (n + 2)`` (:func:`minimum_spherical_shape`); since a singlet's ``S_I`` never
  vanishes, this also minimises the RMS spot at best focus (which is proportional to ``|S_I|`` in third order);
- a thick lens: Seidel's sum ``S_I = -sum A^2 y Delta(u / n)`` with the refraction invariant ``A = n (u + y c)``
  over the paraxial marginal ray (:func:`~imageform.optics.lens.aberrations.seidel_spherical`, with the aspheric
  terms; the merit itself is the real rays' spot, which traces every aspheric term);
- a thin cemented achromat of power ``phi``: the F and C foci coincide when ``phi_1 / V_1 + phi_2 / V_2 = 0``, so
  ``phi_1 = phi V_1 / (V_1 - V_2)`` and ``phi_2 = -phi V_2 / (V_1 - V_2)`` (:func:`achromat_powers`).

Writing the result
------------------
:func:`~imageform.optics.lens.prescription.prescription_to_toml` and
:func:`~imageform.optics.lens.prescription.write_prescription` (beside the reader) write the optimised lens.

References
----------
:cite:`Welford1986` W. T. Welford, *Aberrations of Optical Systems* (1986), ch. 7-8 (Seidel sums, thin-lens
aberrations: the bending and conjugate variables ``B``, ``C``).
:cite:`Kingslake2010` R. Kingslake, R. B. Johnson, *Lens Design Fundamentals*, 2nd ed. (2010), ch. 4-5 (the
minimum-aberration singlet, the thin achromat).
:cite:`Smith2008` W. J. Smith, *Modern Optical Engineering*, 4th ed. (2008), ch. 5 and 13 (the achromat
condition ``phi_1 / V_1 + phi_2 / V_2 = 0``; damped least squares, the focal-length solve).
:cite:`Nocedal2006` J. Nocedal, S. J. Wright, *Numerical Optimization*, 2nd ed. (2006), ch. 7 (L-BFGS-B).
"""

from __future__ import annotations

import dataclasses
import math
import re
import time
from dataclasses import dataclass, replace

import drjit as dr
import numpy as np

from ...units import MM
from ..glass import D_LINE, TABLE_WAVELENGTHS_NM
from .aberrations import seidel_spherical
from .kernel import eta_ratios, parametrised_surfaces, to_float64
from .paraxial import entrance_pupil_from, first_order, paraxial_back_focus, paraxial_ray, solve_last_curvature
from .prescription import Prescription, stop_diameter_for_f_number
from .surfaces import EvenAsphere, KernelSurface, Plane, trace

__all__ = ["PUPILS", "MERITS", "DEFAULT_RINGS", "DEFAULT_AZIMUTHS", "START_GAP", "GRADIENT_TOLERANCE",
           "FUNCTION_TOLERANCE", "MAX_ITERATIONS", "NEWTON_STEP", "MERIT_ROUNDING",
           "RESOLVED_RISE", "FOCAL_LENGTH_RATIO", "Variable", "Optimization",
           "SpotMerit", "parse_variables", "pupil_samples", "hexapolar_samples", "optimize", "optimization",
           "minimise", "shape_factor", "minimum_spherical_shape", "seidel_spherical", "achromat_powers"]

PUPILS = ("gauss", "hexapolar")
"""Pupil samplings of the merit: Gauss rings (:func:`pupil_samples`, the default) or the hexapolar pattern of
lens-design programs (:func:`hexapolar_samples`, for comparisons with them)."""

MERITS = ("spot_rms",)
"""The merits :func:`optimize` knows: ``"spot_rms"``, the RMS spot radius at the best focus (module docstring)."""

DEFAULT_RINGS = 8
"""Gauss-Legendre rings of the pupil (in ``rho^2``): exact mean squares up to degree 15 in ``rho^2``."""

DEFAULT_AZIMUTHS = 12
"""Rays per ring: exact azimuthal means of trigonometric polynomials up to degree 11 (third-order coma's squared
spot has degree 4)."""

START_GAP = 1e-3
"""Rays start this far (m) in front of the front surface's largest possible sag (its semi-diameter)."""

GRADIENT_TOLERANCE = 1e-9
"""L-BFGS-B's projected-gradient tolerance on the scaled problem (merit relative to its start)."""

FUNCTION_TOLERANCE = 1e-13
"""L-BFGS-B's relative-decrease tolerance (``ftol``) on the scaled problem."""

MAX_ITERATIONS = 500
"""L-BFGS-B's iteration limit."""

MERIT_ROUNDING = 1e-12
"""The merit's relative rounding the convergence check allows (measured about 2e-14 for the mean square, Float64)."""

RESOLVED_RISE = 16.0
"""The convergence check probes at least where the quadratic rise of the merit is this many roundings."""

FOCAL_LENGTH_RATIO = 100.0
"""A ``focal_length`` more than this many times the starting lens's (or less than its inverse) is refused: no
solve of one radius makes such a lens of this one (the usual cause is millimetres where metres are expected)."""

_HEIGHTS = 33         # heights at which the physical domain's gaps are checked, rim included

_KEY = re.compile(r"^surfaces\.(\d+)\.(radius|thickness|conic)$")


# ============================================================================================ variables
@dataclass(frozen=True)
class Variable:
    """One free parameter: ``surface`` (index) and ``kind`` (``"radius"``, optimised as its curvature,
    ``"thickness"`` or ``"conic"``), named by ``key``."""

    key: str
    surface: int
    kind: str


def _refracting(p) -> list[int]:
    return [k for k, s in enumerate(p.surfaces) if not s.stop]


def parse_variables(p: Prescription, variables, *, solved: int | None = None) -> tuple:
    """The :class:`Variable` rows of ``variables`` (keys ``"surfaces.<i>.radius"``, ``"surfaces.<i>.thickness"``,
    ``"surfaces.<i>.conic"``), refusing a bad one with a one-line error; ``solved``: the surface whose radius the
    focal-length solve sets.

    >>> from imageform.optics.lens import prescription_from_table
    >>> lens = prescription_from_table({"surfaces": [{"stop": True, "diameter": 10},
    ...     {"radius": 60, "thickness": 2, "material": "N-BK7", "diameter": 12}, {"radius": -300, "diameter": 12}]})
    >>> parse_variables(lens, ["surfaces.1.radius"])
    (Variable(key='surfaces.1.radius', surface=1, kind='radius'),)
    >>> parse_variables(lens, ["surfaces.0.radius"])
    Traceback (most recent call last):
    ...
    ValueError: variables: 'surfaces.0.radius' is invalid: surface 0 is the stop (a plane), its radius is not free
    """
    if isinstance(variables, str) or not hasattr(variables, "__iter__"):
        raise ValueError(f"variables = {variables!r} is invalid: must be a list of keys such as "
                         "\"surfaces.0.radius\"")
    keys = list(variables)
    if not keys:
        raise ValueError("variables = [] is invalid: name at least one key such as \"surfaces.0.radius\"")
    last = len(p.surfaces) - 1
    out, seen = [], set()
    for key in keys:
        match = _KEY.match(key) if isinstance(key, str) else None
        if match is None:
            raise ValueError(f"variables: {key!r} is invalid: must be \"surfaces.<i>.radius\", "
                             "\"surfaces.<i>.thickness\" or \"surfaces.<i>.conic\"")
        k, kind = int(match.group(1)), match.group(2)
        if k > last:
            raise ValueError(f"variables: {key!r} is out of range: the lens has surfaces 0..{last}")
        if key in seen:
            raise ValueError(f"variables: {key!r} is given twice")
        if kind in ("radius", "conic") and p.surfaces[k].stop:
            raise ValueError(f"variables: {key!r} is invalid: surface {k} is the stop (a plane), its {kind} is not "
                             "free")
        if kind == "conic" and p.surfaces[k].radius == 0 and f"surfaces.{k}.radius" not in keys and k != solved:
            raise ValueError(f"variables: {key!r} is invalid: surface {k} is a plane with a fixed radius, on which "
                             "the conic has no effect")
        if kind == "radius" and k == solved:
            raise ValueError(f"variables: {key!r} is invalid: focal_length is held by solving this radius (the "
                             "last refracting surface's); leave it out")
        if kind == "thickness" and k == last:
            raise ValueError(f"variables: {key!r} is invalid: the last thickness is not part of the lens (the "
                             "image distance is the best focus, solved at every step)")
        seen.add(key)
        out.append(Variable(key, k, kind))
    return tuple(out)


def pupil_samples(rings: int = DEFAULT_RINGS, azimuths: int = DEFAULT_AZIMUTHS):
    """Unit-pupil points ``(x, y)`` and weights (summing to 1) of the merit's sampling: Gauss-Legendre rings in
    ``rho^2``, equally spaced azimuths (module docstring).

    >>> xy, w = pupil_samples(4, 8)
    >>> round(float(np.sum(w * np.sum(xy**2, axis=1)**3)), 12)    # <rho^6> over the unit disk = 1/4
    0.25
    """
    for name, value, low in (("rings", rings, 1), ("azimuths", azimuths, 1)):
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise ValueError(f"{name} = {value!r} is out of range: must be an integer >= {low}")
    nodes, weights = np.polynomial.legendre.leggauss(rings)
    rho = np.sqrt((nodes + 1.0) / 2.0)
    phi = 2.0 * math.pi * (np.arange(azimuths) + 0.5) / azimuths
    r, a = np.meshgrid(rho, phi, indexing="ij")
    w = np.repeat(weights / 2.0 / azimuths, azimuths)
    return np.stack([(r * np.cos(a)).ravel(), (r * np.sin(a)).ravel()], axis=-1), w


def hexapolar_samples(rings: int):
    """The hexapolar pattern of lens-design programs (optiland's ``"hexapolar"`` distribution, Zemax's): the centre
    and rings ``i = 1..rings`` at ``rho = i / rings`` with ``6 i`` equally spaced points (the first at ``phi =
    0``), all of equal weight: ``1 + 3 rings (rings + 1)`` points. Its mean squares are not exact (the rim ring
    weighs as much as an inner one: a bias of order ``1 / rings``); :func:`optimization` takes it
    (``pupil="hexapolar"``) to compare with such a program on its own sampling.

    >>> xy, w = hexapolar_samples(2)      # 1 + 6 + 12 points; <rho^2> = (6 / 4 + 12) / 19
    >>> len(w), round(float(np.sum(w * np.sum(xy**2, axis=1))), 6), round(13.5 / 19, 6)
    (19, 0.710526, 0.710526)
    """
    if isinstance(rings, bool) or not isinstance(rings, int) or rings < 1:
        raise ValueError(f"rings = {rings!r} is out of range: must be an integer >= 1")
    points = [np.zeros((1, 2))]
    for i in range(1, rings + 1):
        phi = 2.0 * math.pi * np.arange(6 * i) / (6 * i)
        points.append(i / rings * np.stack([np.cos(phi), np.sin(phi)], axis=-1))
    xy = np.concatenate(points)
    return xy, np.full(len(xy), 1.0 / len(xy))


# ============================================================================================ the merit
def _sag(shape, h) -> np.ndarray:
    """A kernel shape's sag (m, from its vertex) at the heights ``h`` (numpy): the shape's own formula on Python
    floats (a few dozen heights: cheaper than a Dr.Jit launch at every evaluation)."""
    return np.array([float(shape.sag(float(r))) for r in np.ravel(h)])


def _scalar(value) -> float:
    """A Python float of a float or a one-entry Dr.Jit array."""
    return float(value[0]) if hasattr(value, "__getitem__") else float(value)


def _check_focal_length(focal_length, efl):
    """Refuse a ``focal_length`` (m) that no solve of one radius makes of a lens of focal length ``efl`` (m):
    more than :data:`FOCAL_LENGTH_RATIO` times it or less than its inverse, naming the unit and, where the number
    reads as millimetres, the value meant."""
    f = float(focal_length)
    ratio = f / abs(efl)
    if 1.0 / FOCAL_LENGTH_RATIO <= ratio <= FOCAL_LENGTH_RATIO:
        return
    meant = f * 1e-3
    hint = (f": focal_length is in metres: did you mean {meant:.6g} m ({f:.6g} mm)?"
            if 0.1 <= meant / abs(efl) <= 10.0 else " (focal_length is in metres)")
    raise ValueError(f"focal_length = {focal_length!r} m is out of range for this lens: {ratio:.4g} times its focal "
                     f"length {abs(efl):.6g} m ({abs(efl) / MM:.6g} mm); must be within a factor of "
                     f"{FOCAL_LENGTH_RATIO:g} of it{hint}")


def _floats(values) -> np.ndarray:
    """``values`` as a 1-D float array, or ``[nan]`` (refused by the caller's range check) when they are not
    numbers."""
    if isinstance(values, (str, bytes)):
        return np.array([math.nan])
    try:
        return np.atleast_1d(np.asarray(values, float))
    except (TypeError, ValueError):
        return np.array([math.nan])


class SpotMerit:
    """The RMS spot merit of a prescription as a function of its :class:`Variable` values (module docstring).

    ``x`` is the scaled vector (curvature times ``scale``, thickness over ``scale``; ``scale`` the focal length
    held, or the starting EFL); :meth:`evaluate` gives the RMS radius (m) and its gradient with respect to ``x``
    from one vectorised trace of every ray (all fields and wavelengths at once; the per-field centroid sums and the
    reverse pass add a few small kernels); :meth:`prescription` builds the
    lens at ``x``.
    """

    def __init__(self, prescription: Prescription, variables, *, fields=(0.0,), f_number=None, focal_length=None,
                 wavelengths=None, rings: int = DEFAULT_RINGS, azimuths: int = DEFAULT_AZIMUTHS,
                 pupil: str = "gauss"):
        p = prescription
        if not isinstance(p, Prescription):
            raise ValueError(f"prescription = {p!r} is invalid: must be a Prescription (load_prescription)")
        refracting = _refracting(p)
        if not refracting:
            raise ValueError("prescription has no refracting surface: nothing to optimise")
        self.solved = None
        if focal_length is not None:
            f = float(focal_length)
            if isinstance(focal_length, bool) or not (math.isfinite(f) and f > 0):
                raise ValueError(f"focal_length = {focal_length!r} is out of range: must be a finite length > 0 (m)")
            self.solved = refracting[-1]
            before, after = p.media()
            if before[self.solved].n_d == after[self.solved].n_d:
                raise ValueError(f"focal_length: surface {self.solved} (the last refracting one, whose radius the "
                                 "solve sets) has the same index on both sides: it has no power")
        self.focal_length = None if focal_length is None else float(focal_length)
        self.variables = parse_variables(p, variables, solved=self.solved)
        self.f_number = None
        fields = _floats(fields)
        if fields.ndim != 1 or not len(fields) or not np.all(np.isfinite(fields)) or \
                np.any(np.abs(fields) >= math.pi / 2):
            raise ValueError(f"fields = {fields!r} is out of range: must be field angles in radians, |angle| < pi/2")
        self.fields = tuple(float(a) for a in fields)
        if wavelengths is None:
            wavelengths = (D_LINE,)
        lams = _floats(wavelengths)
        lo, hi = TABLE_WAVELENGTHS_NM[0] * 1e-9, TABLE_WAVELENGTHS_NM[-1] * 1e-9
        if lams.ndim != 1 or not len(lams) or not np.all(np.isfinite(lams)) or np.any((lams < lo) | (lams > hi)):
            raise ValueError(f"wavelengths = {wavelengths!r} is out of range: must be in [{lo:.3g}, {hi:.3g}] m")
        self.wavelengths = tuple(float(x) for x in lams)
        self.prescription_in = p
        try:
            efl = first_order(p).focal_length
        except ValueError:
            efl = math.nan
        scale = self.focal_length or abs(efl)
        if not (math.isfinite(scale) and scale > 0):
            raise ValueError(f"prescription {p.name!r} is afocal: give focal_length")
        if self.focal_length is not None and math.isfinite(efl) and efl != 0:
            _check_focal_length(focal_length, efl)
        self.scale = float(scale)
        self.curvatures = [float(s.curvature) for s in p.surfaces]       # vertex curvatures
        self.thicknesses = [float(s.thickness) for s in p.surfaces]
        self.conics = [float(s.conic) for s in p.surfaces]
        # the r^2 terms: the paraxial curvature is c + 2 a_1 (Surface.paraxial_curvature)
        self.r2_terms = [float(s.aspheric[0]) if s.aspheric else 0.0 for s in p.surfaces]
        # the kernel's surfaces (their aspheric terms and convergence criteria), whose curvature, conic and vertex
        # _surfaces sets at every evaluation; a surface whose conic is free is an even asphere
        self._base = tuple(KernelSurface(self._base_shape(k), float(s.semi_diameter), bool(s.stop), 0)
                           for k, s in enumerate(p.surfaces))
        self.x0 = np.array([self._start_value(v) for v in self.variables])
        self.bounds = [self._bound(v) for v in self.variables]
        for v, x, (low, high) in zip(self.variables, self.x0, self.bounds, strict=True):
            if (low is not None and x < low) or (high is not None and x > high):
                what = (f"its curvature {x / self.scale:.6g} /m must lie in [{low / self.scale:.6g}, "
                        f"{high / self.scale:.6g}] /m (|curvature| <= 1 / semi_diameter)") if v.kind == "radius" \
                    else f"its thickness {x * self.scale:.6g} m must be >= {low * self.scale:.6g} m (the edge >= 0)"
                raise ValueError(f"variables: {v.key!r} starts out of range: {what}")
        if pupil not in PUPILS:
            raise ValueError(f"pupil = {pupil!r} is invalid: must be one of {list(PUPILS)}")
        self.rings, self.azimuths, self.pupil = int(rings), int(azimuths), pupil
        self._setup_rays()
        self.evaluations = 0
        self._aperture = None
        if f_number is not None:
            self.set_f_number(f_number)

    def _base_shape(self, k):
        """The kernel's shape of surface ``k`` (its aspheric terms and convergence criteria), whose curvature and
        vertex :meth:`_surfaces` replace at every evaluation; a surface whose conic is free is an even asphere."""
        s = self.prescription_in.surfaces[k]
        shape = self.prescription_in.kernel_surfaces[k].shape
        if any(v.surface == k and v.kind == "conic" for v in self.variables) and not isinstance(shape, EvenAsphere):
            shape = EvenAsphere.for_aperture(s.curvature, s.conic, tuple(float(a) for a in s.aspheric), 0.0,
                                             s.semi_diameter)
        return shape

    def _start_value(self, v):
        if v.kind == "radius":
            return self.curvatures[v.surface] * self.scale
        if v.kind == "conic":
            return self.conics[v.surface]
        return self.thicknesses[v.surface] / self.scale

    def _bound(self, v):
        """L-BFGS-B's bound on the scaled variable: what of the physical domain is linear in it alone."""
        if v.kind == "radius":
            limit = self.scale / self.prescription_in.surfaces[v.surface].semi_diameter
            return (-limit, limit)
        if v.kind == "conic":
            return (None, None)
        k = v.surface
        if self._reshaped & {k, k + 1}:
            return (0.0, None)         # a wall (outside): the gap depends on a free curvature too
        a, b = self._base[k], self._base[k + 1]
        h = np.linspace(0.0, min(a.semi_diameter, b.semi_diameter), _HEIGHTS)
        least = max(0.0, float(np.max(_sag(a.shape, h) - _sag(b.shape, h))))
        return (least / self.scale, None)

    @property
    def _reshaped(self) -> set:
        """The surfaces whose shape the variables or the focal-length solve change."""
        out = {v.surface for v in self.variables if v.kind in ("radius", "conic")}
        return out | ({self.solved} if self.solved is not None else set())

    def outside(self, x) -> str:
        """Why the lens at the scaled ``x`` is outside the physical domain (module docstring), naming the variables
        (and the focal-length solve) that put it there; the empty string inside it."""
        curv, thick, conic = self._values_at(x)
        surfaces, _ = self._surfaces(curv, thick, conic)
        reshaped = self._reshaped

        def names(k):
            own = [v.key for v in self.variables if v.surface == k and v.kind in ("radius", "conic")]
            if k == self.solved:
                own.append(f"focal_length = {self.focal_length!r} m (which sets surfaces.{k}.radius)")
            return own

        for k in sorted(reshaped):
            c, kappa, r = curv[k], conic[k], self._base[k].semi_diameter
            if (1.0 + kappa) * c * c * r * r > 1.0:
                radius = "plane" if c == 0 else f"{1e3 / c:.6g} mm"
                return (f"{' and '.join(names(k))} would make surfaces.{k} (radius {radius}, conic {kappa:.6g}) "
                        f"smaller than its clear aperture ({2 * r / MM:.6g} mm across)")
        for k in range(len(surfaces) - 1):
            if not ({k, k + 1} & reshaped or any(v.kind == "thickness" and v.surface == k for v in self.variables)):
                continue
            a, b = surfaces[k], surfaces[k + 1]
            h = np.linspace(0.0, min(a.semi_diameter, b.semi_diameter), _HEIGHTS)
            gap = thick[k] + _sag(b.shape, h) - _sag(a.shape, h)
            if np.min(gap) < -1e-12:
                j = int(np.argmin(gap))
                who = [v.key for v in self.variables if v.kind == "thickness" and v.surface == k] + names(k) + \
                    names(k + 1)
                return (f"{' and '.join(who)} would make surfaces.{k + 1} cross surfaces.{k} at height "
                        f"{h[j] / MM:.4g} mm (by {-gap[j] / MM:.4g} mm)")
        return ""

    def _values_at(self, x):
        """Vertex curvatures, thicknesses and conics at the scaled ``x`` as Python floats."""
        curv, thick, conic = self._state(to_float64(x))[:3]
        return [[_scalar(v) for v in values] for values in (curv, thick, conic)]

    def set_f_number(self, f_number):
        """Size the entrance pupil as ``f / (2 N)`` from now on. The number is a kernel input (not a constant), so a
        merit asked at several f-numbers compiles its kernels once."""
        from drjit.llvm.ad import Float64

        n = float(f_number) if isinstance(f_number, (int, float)) and not isinstance(f_number, bool) else math.nan
        if not (math.isfinite(n) and n > 0):
            raise ValueError(f"f_number = {f_number!r} is out of range: must be a finite number > 0")
        self.f_number = n
        self._aperture = dr.copy(Float64([0.5 / n]))
        dr.make_opaque(self._aperture)

    @property
    def rays(self) -> int:
        """Rays traced per evaluation (fields x wavelengths x pupil samples)."""
        return len(self.fields) * self.block

    # ---------------------------------------------------------------- fixed arrays (built once)
    def _setup_rays(self):
        from drjit.llvm.ad import Float64, UInt32

        def owned(kind, values):
            # a copy in Dr.Jit's own (aligned) memory: an array over numpy's buffer compiles with that buffer's
            # alignment, so every new merit would compile its kernels again
            out = dr.copy(kind(np.ascontiguousarray(values)))
            dr.eval(out)
            return out

        p = self.prescription_in
        xy, w = pupil_samples(self.rings, self.azimuths) if self.pupil == "gauss" else hexapolar_samples(self.rings)
        n_f, n_l, n_r = len(self.fields), len(self.wavelengths), len(w)
        self.block = n_l * n_r                             # rays per field: wavelengths x pupil samples
        px = np.tile(xy[:, 0], n_f * n_l)
        py = np.tile(xy[:, 1], n_f * n_l)
        weight = np.tile(w / n_l, n_f * n_l)
        theta = np.repeat(np.array(self.fields), n_l * n_r)
        lam = np.tile(np.repeat(np.array(self.wavelengths), n_r), n_f)
        self._pupil = (owned(Float64, px), owned(Float64, py))
        self._weight = owned(Float64, weight)
        self._dir = (owned(Float64, np.zeros_like(theta)), owned(Float64, -np.sin(theta)),
                     owned(Float64, np.cos(theta)))
        self._field_index = owned(UInt32, (np.arange(len(px)) // self.block).astype(np.uint32))
        before, after = p.media()
        etas = eta_ratios([m.index(lam) for m in before], [m.index(lam) for m in after], [s.stop for s in p.surfaces])
        # per ray (one wavelength each), 1 where the ray does not refract
        self._etas = [1.0 if s.stop or (before[k].is_air and after[k].is_air) else owned(Float64, etas[k])
                      for k, s in enumerate(p.surfaces)]
        # Python floats: a numpy scalar times a Dr.Jit array would become a numpy array
        self._indices_d = tuple([float(n) for n in a] for a in p.indices(D_LINE))
        # in front of the front surface: of its sphere at any curvature (|c| <= 1 / semi_diameter) and of its sag
        self._start_z = min(-p.surfaces[0].semi_diameter, p.surfaces[0].sag_extent[0]) - START_GAP

    # ---------------------------------------------------------------- one evaluation
    def _state(self, x):
        """Vertex curvatures, thicknesses and conics (Dr.Jit scalars where they depend on ``x``) and the paraxial
        data (from the paraxial curvatures ``c + 2 a_1``: :mod:`~imageform.optics.lens.paraxial`)."""
        from drjit.llvm.ad import Float64, UInt32

        curv = list(self.curvatures)
        thick = list(self.thicknesses)
        conic = list(self.conics)
        for j, v in enumerate(self.variables):
            xj = dr.gather(Float64, x, UInt32(j))
            if v.kind == "radius":
                curv[v.surface] = xj / self.scale
            elif v.kind == "conic":
                conic[v.surface] = xj
            else:
                thick[v.surface] = xj * self.scale
        nb, na = self._indices_d
        par = [c + 2.0 * a1 for c, a1 in zip(curv, self.r2_terms, strict=True)]
        if self.solved is not None:
            par[self.solved] = solve_last_curvature(par, thick, nb, na, self.solved, 1.0 / self.focal_length)
            curv[self.solved] = par[self.solved] - 2.0 * self.r2_terms[self.solved]
            efl = self.focal_length
        else:
            efl = -1.0 / paraxial_ray(par, thick, nb, na, 1.0, 0.0)[1][-1]
        k = self.prescription_in.stop_index
        z_ep, d_ep = entrance_pupil_from(par, thick, nb, na, k, 2.0 * self.prescription_in.surfaces[k].semi_diameter)
        r_ep = efl * self._aperture if self.f_number is not None else 0.5 * d_ep
        return curv, thick, conic, z_ep, r_ep, paraxial_back_focus(par, thick, nb, na)

    def _surfaces(self, curv, thick, conic):
        """The kernel surfaces at the current values: every surface's own shape (:attr:`Prescription.kernel_surfaces`,
        so conic and aspheric terms are traced) with its curvature, conic and vertex replaced; a plane whose radius
        is free becomes a sphere."""
        free = {v.surface for v in self.variables if v.kind == "radius"} | {self.solved}
        z, vertices = 0.0, []
        for k in range(len(self._base)):
            if k:
                z = z + thick[k - 1]
            vertices.append(z)
        shapes = [s.shape for s in self._base]
        curvatures = [None if isinstance(shape, Plane) and k not in free else curv[k] for k, shape in enumerate(shapes)]
        conics = [conic[k] if isinstance(shape, EvenAsphere) else None for k, shape in enumerate(shapes)]
        return parametrised_surfaces(self._base, curvatures=curvatures, vertices=vertices, conics=conics), z

    def _trace(self, x):
        """Mean-square spot radius at the best focus (Dr.Jit), the best focus behind the last vertex, the rays'
        validity."""
        from drjit.llvm.ad import Bool, Float64

        curv, thick, conic, z_ep, r_ep, bfd = self._state(x)
        surfaces, z_last = self._surfaces(curv, thick, conic)
        dx, dy, dz = self._dir
        tx, ty = self._pupil[0] * r_ep, self._pupil[1] * r_ep
        back = (z_ep - self._start_z) / dz             # from the start plane to the pupil point, along the ray
        origin = (tx - back * dx, ty - back * dy, Float64(self._start_z) + 0.0 * tx)
        o, d, valid = trace(surfaces, origin, (dx, dy, dz), self._etas, valid=Bool(True), clip=False)[:3]
        # the reference plane: the paraxial focus, where the spot is small (A - B^2 / C does not cancel)
        z_ref = z_last + bfd
        t = (z_ref - o[2]) / d[2]
        px, py = o[0] + t * d[0], o[1] + t * d[1]
        sx, sy = d[0] / d[2], d[1] / d[2]
        w = self._weight
        index = self._field_index

        def centred(a):      # minus the flux-weighted mean over each field's block
            return a - dr.gather(Float64, dr.block_sum(w * a, self.block), index)

        px, py, sx, sy = centred(px), centred(py), centred(sx), centred(sy)
        n_f = len(self.fields)
        a = dr.sum(w * (px * px + py * py)) / n_f
        b = dr.sum(w * (px * sx + py * sy)) / n_f
        c = dr.sum(w * (sx * sx + sy * sy)) / n_f
        return a - b * b / c, bfd - b / c, valid, z_last

    def evaluate(self, x, gradient: bool = True):
        """``(rms, d rms / dx)`` at the scaled ``x`` (RMS radius in m; the gradient ``None`` without ``gradient``).
        A ray that fails (misses a surface's hemisphere, total internal reflection), or a lens outside the physical
        domain (:meth:`outside`), gives ``(inf, None)``."""
        from drjit.llvm.ad import Bool, Float64

        self.evaluations += 1
        if self.outside(x):
            return math.inf, None
        xs = dr.copy(Float64(np.array(x, float)))
        dr.make_opaque(xs)        # a kernel input, not a constant: one compiled kernel serves every x
        if gradient:
            dr.enable_grad(xs)
        ms, _, valid, _ = self._trace(xs)
        rms = dr.sqrt(ms)
        valid = valid | Bool(False)       # a full-size mask even when every test was a constant
        dr.eval(rms, valid)
        if not np.all(np.asarray(valid, bool)):
            return math.inf, None
        value = float(rms[0])
        if not gradient:
            return value, None
        dr.backward(rms)
        return value, np.asarray(dr.grad(xs), float).copy()

    def image_distance(self, x) -> float:
        """The best focus (m) behind the last vertex at ``x``."""
        from drjit.llvm.ad import Float64

        _, delta, _, _ = self._trace(Float64(np.asarray(x, float)))
        return float(delta[0])

    def values(self, x) -> dict:
        """The SI value of every variable at ``x`` (radii and thicknesses in m, a radius 0 for a plane; conics as
        they are), and the solved radius."""
        out = {}
        for v, xi in zip(self.variables, np.asarray(x, float), strict=True):
            if v.kind == "radius":
                out[v.key] = 0.0 if xi == 0 else self.scale / float(xi)
            else:
                out[v.key] = float(xi) if v.kind == "conic" else float(xi) * self.scale
        if self.solved is not None:
            c = float(self._solved_curvature(x))
            out[f"surfaces.{self.solved}.radius"] = 0.0 if c == 0 else 1.0 / c
        return out

    def _solved_curvature(self, x):
        from drjit.llvm.ad import Float64

        curv = self._state(Float64(np.asarray(x, float)))
        value = curv[0][self.solved]
        return float(value[0]) if hasattr(value, "__getitem__") else float(value)

    def prescription(self, x) -> Prescription:
        """The lens at ``x``: the variables and the solved radius set, the stop sized for ``f_number``; a lens that
        is not physical (a rim larger than its sphere, surfaces crossing) is refused with the prescription's
        one-line error."""
        p = self.prescription_in
        surfaces = list(p.surfaces)
        for key, value in self.values(x).items():
            k, kind = _KEY.match(key).groups()
            surfaces[int(k)] = replace(surfaces[int(k)], **{kind: value})
        try:
            out = replace(p, surfaces=tuple(surfaces)).validated()
        except ValueError as error:
            raise ValueError(f"the optimised lens is not physical: {error}") from None
        if self.f_number is not None:
            out = out.with_stop(stop_diameter_for_f_number(out, self.f_number))
        return out


# ============================================================================================ the optimiser
@dataclass(frozen=True)
class Optimization:
    """The result of :func:`optimization`: the optimised ``prescription``, its best focus ``image_distance`` behind
    the last vertex (m), the RMS spot radius (m) at the start and at the end, the variables' SI values (with the
    solved radius), and the optimiser's ``evaluations`` (each one Dr.Jit trace of every ray with its gradient),
    ``iterations``, wall-clock ``seconds``, ``converged`` (a verified local optimum: module docstring), ``reason``
    (why it is or is not one) and L-BFGS-B's ``message``."""

    prescription: Prescription
    image_distance: float
    initial_merit: float
    merit: float
    values: dict
    evaluations: int
    iterations: int
    seconds: float
    converged: bool
    message: str
    remaining: dict
    """Per key (with the solved radius), the SI change of a last Newton step ``-H^-1 g`` (the Hessian by central
    differences of the Dr.Jit gradient): how far the result may still lie from the exact optimum."""
    reason: str = ""
    """Why the result is a verified local optimum (the probes' rises), or why it is not."""
    steps: dict = dataclasses.field(default_factory=dict)
    """Per variable key, the step of the convergence check in the optimised quantity (a radius's curvature in 1/m,
    a thickness in m, a conic as it is)."""

    @property
    def valid(self) -> bool:
        """An optimisation's result is valid when it converged (:attr:`converged`)."""
        return self.converged


def optimization(prescription: Prescription, variables, *, merit: str = "spot_rms", fields=(0.0,), f_number=None,
                 focal_length=None, wavelengths=None, rings: int = DEFAULT_RINGS, azimuths: int = DEFAULT_AZIMUTHS,
                 pupil: str = "gauss", max_iterations: int = MAX_ITERATIONS) -> Optimization:
    """:func:`optimize` with the whole result (:class:`Optimization`); same arguments, plus the pupil sampling
    (``rings``, ``azimuths``, ``pupil``: :data:`PUPILS`) and L-BFGS-B's iteration limit."""
    if merit not in MERITS:
        raise ValueError(f"merit = {merit!r} is invalid: must be one of {list(MERITS)}")
    start = time.perf_counter()
    m = SpotMerit(prescription, variables, fields=fields, f_number=f_number, focal_length=focal_length,
                  wavelengths=wavelengths, rings=rings, azimuths=azimuths, pupil=pupil)
    return minimise(m, max_iterations=max_iterations, start=start)


NEWTON_STEP = 1e-4
"""Central-difference step (scaled variables) of the Hessian behind :attr:`Optimization.remaining`."""


def minimise(m: SpotMerit, *, max_iterations: int = MAX_ITERATIONS, x0=None, start=None) -> Optimization:
    """Minimise a :class:`SpotMerit` by L-BFGS-B from ``x0`` (default its prescription's values); the result as
    :class:`Optimization` (``start``: the ``time.perf_counter()`` the timing counts from)."""
    from scipy.optimize import minimize

    if isinstance(max_iterations, bool) or not isinstance(max_iterations, int) or max_iterations < 1:
        raise ValueError(f"max_iterations = {max_iterations!r} is out of range: must be an integer >= 1")
    start = time.perf_counter() if start is None else start
    evaluations0 = m.evaluations
    prescription = m.prescription_in
    x_start = m.x0 if x0 is None else np.asarray(x0, float)
    why = m.outside(x_start)
    if why:
        raise ValueError(f"prescription {prescription.name!r}: the starting lens is not physical: {why}")
    rms0, _ = m.evaluate(x_start, gradient=False)
    if not math.isfinite(rms0):
        raise ValueError(_lost_rays(m, x_start))
    if rms0 == 0:
        raise ValueError(f"prescription {prescription.name!r}: the starting lens forms a perfect image (RMS spot 0 "
                         "over the merit's rays): nothing to optimise")
    ms0 = rms0 * rms0

    def fun(x):
        value, grad = m.evaluate(x)
        if grad is None:            # a failing ray, or outside the physical domain: the line search steps back
            return math.inf, np.zeros_like(x)
        # the mean square relative to the start: O(1), so L-BFGS-B's tolerances are relative
        return value * value / ms0, 2.0 * value * grad / ms0

    iterates = [np.array(x_start, float)]
    result = minimize(fun, x_start, jac=True, method="L-BFGS-B", bounds=m.bounds,
                      callback=lambda xk: iterates.append(np.array(xk, float)),
                      options={"maxiter": max_iterations, "ftol": FUNCTION_TOLERANCE, "gtol": GRADIENT_TOLERANCE,
                               "maxcor": 20})
    x = np.asarray(result.x, float)
    rms, _ = m.evaluate(x, gradient=False)
    seconds = time.perf_counter() - start
    evaluations = m.evaluations - evaluations0        # the optimiser's, not the checks' below
    out = m.prescription(x)
    hessian = _hessian(fun, x)
    remaining = _remaining(m, x, fun, hessian)
    previous = next((y for y in reversed(iterates) if np.any(y != x)), x)
    verified, reason, steps = _verify(m, x, fun, x - previous, hessian)
    message = str(result.message)
    converged = verified and "LIMIT" not in message.upper()
    if verified and not converged:
        reason = f"L-BFGS-B stopped at its limit (max_iterations = {max_iterations}: {message}); {reason}"
    return Optimization(prescription=out, image_distance=m.image_distance(x), initial_merit=rms0, merit=rms,
                        values=m.values(x), evaluations=evaluations, iterations=int(result.nit),
                        seconds=seconds, converged=converged, message=message, remaining=remaining, reason=reason,
                        steps=steps)


def _lost_rays(m, x) -> str:
    """The refusal of a start whose rays are lost, naming the input that loses them: ``f_number`` (the entrance
    pupil), ``focal_length`` (the radius its solve sets) or the lens and its fields."""
    p = m.prescription_in
    _, _, _, _, r_ep, _ = m._state(to_float64(x))
    diameter = 2.0 * _scalar(r_ep)
    front = 2.0 * min(s.semi_diameter for s in p.surfaces)
    if m.f_number is not None:
        n = m.f_number
        m.set_f_number(1e3 * n)
        try:
            smaller = m.evaluate(x, gradient=False)[0]
        finally:
            m.set_f_number(n)
        if math.isfinite(smaller):
            return (f"f_number = {n:g} is out of range for this lens: its entrance pupil would be "
                    f"{diameter / MM:.6g} mm across (f / N), and rays of the merit miss a surface or are totally "
                    f"reflected (the smallest clear aperture is {front / MM:.6g} mm); a larger f_number would work")
    if m.solved is not None:
        radius = m.values(x)[f"surfaces.{m.solved}.radius"]
        return (f"focal_length = {m.focal_length!r} m is out of range for this lens: holding it sets "
                f"surfaces.{m.solved}.radius to {radius / MM:.6g} mm, and rays of the merit then miss a surface or are "
                "totally reflected")
    return (f"prescription {p.name!r}: the starting lens loses rays of the merit (a ray misses a surface or is "
            f"totally reflected) at fields = {list(m.fields)} rad ({[round(math.degrees(a), 4) for a in m.fields]} "
            f"deg) with an entrance pupil {diameter / MM:.6g} mm across")


def _hessian(fun, x) -> np.ndarray:
    """The Hessian of the scaled merit at ``x`` by central differences of its gradient (:data:`NEWTON_STEP`);
    ``nan`` in the columns where a difference leaves the domain."""
    n = len(x)
    hessian = np.zeros((n, n))
    for j in range(n):
        e = np.zeros(n)
        e[j] = NEWTON_STEP
        (fp, gp), (fm, gm) = fun(x + e), fun(x - e)
        hessian[:, j] = (gp - gm) / (2 * NEWTON_STEP) if math.isfinite(fp) and math.isfinite(fm) else math.nan
    return 0.5 * (hessian + hessian.T)


def _remaining(m, x, fun, hessian) -> dict:
    """The SI change of each value under the Newton step ``-H^-1 g`` at ``x`` (:attr:`Optimization.remaining`)."""
    _, g = fun(x)
    try:
        if not np.all(np.isfinite(hessian)):
            raise np.linalg.LinAlgError
        step = -np.linalg.solve(hessian, g)
    except np.linalg.LinAlgError:
        return {key: math.inf for key in m.values(x)}
    now, after = m.values(x), m.values(x + step)
    return {key: abs(after[key] - now[key]) for key in now}


def _verify(m, x, fun, step, hessian):
    """``(verified, reason, steps)``: whether the scaled merit at ``x`` +- each variable's final ``step`` is worse by
    more than its rounding, a probe outside the domain or the bounds counting as worse (module docstring), with
    the probes' steps per key in the optimised quantity."""
    f_x = fun(x)[0]
    rounding = MERIT_ROUNDING * f_x
    units = {"radius": " /m (its curvature)", "thickness": " m", "conic": ""}
    steps, rises, edge = {}, [], []
    for j, v in enumerate(m.variables):
        curvature = hessian[j, j]
        resolved = math.sqrt(2.0 * RESOLVED_RISE * rounding / curvature) if curvature > 0 else 0.0
        h = max(abs(float(step[j])), resolved)
        steps[v.key] = h / m.scale if v.kind == "radius" else h * m.scale if v.kind == "thickness" else h
        if h == 0:
            return False, f"not verified: the merit does not rise along {v.key} (no step resolves its rounding)", steps
        low, high = m.bounds[j]
        for side in (-1.0, 1.0):
            y = np.array(x, float)
            y[j] += side * h
            beyond = (low is not None and y[j] < low) or (high is not None and y[j] > high)
            value = math.inf if beyond else fun(y)[0]
            if not math.isfinite(value):
                edge.append(j)
                continue
            if value - f_x <= rounding:
                sign = "+" if side > 0 else "-"
                return (False, f"not a local optimum: the merit at {v.key} {sign} {steps[v.key]:.3g}"
                               f"{units[v.kind]} is "
                               f"{'lower' if value < f_x else 'not higher by more than its rounding'} "
                               f"({(value - f_x) / f_x if f_x > 0 else math.inf:+.3g} relative)", steps)
            rises.append((value - f_x) / f_x if f_x > 0 else math.inf)
    free = [j for j in range(len(x)) if j not in edge]
    if free:
        sub = hessian[np.ix_(free, free)]
        if not np.all(np.isfinite(sub)):
            return False, "not verified: the merit's Hessian cannot be formed there (a difference leaves the domain)", \
                steps
        if np.min(np.linalg.eigvalsh(sub)) <= 0:
            return False, "not verified: the merit's Hessian is not positive definite there (a saddle)", steps
    where = f", on the physical domain's edge along {[m.variables[j].key for j in sorted(set(edge))]}" if edge else ""
    least = min(rises) if rises else math.inf
    return (True, f"verified: the merit at each value +- its final step is worse, by at least {least:.3g} relative "
                  f"(rounding {MERIT_ROUNDING:g}){where}", steps)


def optimize(prescription: Prescription, variables, *, merit: str = "spot_rms", fields=(0.0,), f_number=None,
             focal_length=None, wavelengths=None) -> Prescription:
    """The prescription whose ``variables`` minimise the RMS spot radius of real rays (module docstring).

    Parameters
    ----------
    prescription : Prescription
        The starting lens.
    variables : sequence of str
        Keys ``"surfaces.<i>.radius"`` (optimised as the curvature) and ``"surfaces.<i>.thickness"``.
    merit : {"spot_rms"}
        RMS spot radius over ``fields`` and ``wavelengths`` at the best focus.
    fields : sequence of float
        Field angles (radians) of objects at infinity.
    f_number : float, optional
        Sizes the entrance pupil as ``f / (2 N)``; the result's stop is sized for it.
    focal_length : float, optional
        EFL (m, d line) held by solving the last refracting surface's radius at every step; within a factor of
        :data:`FOCAL_LENGTH_RATIO` of the starting lens's.
    wavelengths : sequence of float, optional
        Wavelengths (m), equally weighted; default the d line.

    Returns
    -------
    Prescription
        A new lens (the input is unchanged); :func:`optimization` also gives the best focus and the merit.

    Examples
    --------
    >>> from imageform.optics.lens import prescription_from_table
    >>> lens = prescription_from_table({"surfaces": [{"stop": True, "diameter": 10},
    ...     {"radius": 100, "thickness": 2, "material": "N-BK7", "diameter": 12}, {"radius": -100, "diameter": 12}]})
    >>> best = optimize(lens, ["surfaces.1.radius"], focal_length=0.1, f_number=10)  # doctest: +SKIP
    >>> round(shape_factor(best.surfaces[1].curvature, best.surfaces[2].curvature), 3)  # doctest: +SKIP
    0.733
    """
    return optimization(prescription, variables, merit=merit, fields=fields, f_number=f_number,
                        focal_length=focal_length, wavelengths=wavelengths).prescription


# ============================================================================================ third-order references
def shape_factor(c1: float, c2: float) -> float:
    """Coddington's shape factor ``q = (R_2 + R_1) / (R_2 - R_1) = (c_1 + c_2) / (c_1 - c_2)`` (Welford's ``B``).

    >>> shape_factor(1 / 0.05, -1 / 0.05)     # equiconvex
    0.0
    """
    return (c1 + c2) / (c1 - c2)


def minimum_spherical_shape(n: float, position_factor: float = -1.0) -> float:
    """The thin singlet's shape factor of least third-order spherical aberration, ``q = -2 (n^2 - 1) p / (n + 2)``
    (module docstring; Welford ch. 7, Kingslake ch. 4); ``p = -1`` for an object at infinity.

    >>> round(minimum_spherical_shape(1.5), 4)     # the classic n = 1.5 result: R_2 = -6 R_1
    0.7143
    """
    return -2.0 * (n * n - 1.0) * position_factor / (n + 2.0)


def achromat_powers(power: float, abbe_1: float, abbe_2: float) -> tuple[float, float]:
    """The powers ``(phi_1, phi_2)`` (1/m) of a thin achromat of ``power`` whose F and C foci coincide:
    ``phi_1 / V_1 + phi_2 / V_2 = 0`` with ``phi_1 + phi_2 = phi`` (Smith ch. 5).

    >>> [round(x, 6) for x in achromat_powers(10.0, 64.17, 36.37)]
    [23.082734, -13.082734]
    """
    if abbe_1 == abbe_2:
        raise ValueError(f"abbe_1 = abbe_2 = {abbe_1!r} is invalid: glasses of one Abbe number make no achromat")
    return power * abbe_1 / (abbe_1 - abbe_2), -power * abbe_2 / (abbe_1 - abbe_2)
