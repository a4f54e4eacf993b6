"""
Paraxial (first-order) optics of a real lens: one engine
========================================================

Paraxial rays are ``(y, n u)`` (height, reduced slope), carried by the ray-transfer engine of
:mod:`~imageform.optics.ray_transfer` (the one that thin-lens systems use too): each surface is an element of
power ``phi = c (n' - n)`` (``c`` the paraxial curvature, ``1/radius + 2 a_1`` for an even asphere whose r^2
coefficient is ``a_1``: :attr:`~.prescription.Surface.paraxial_curvature`), refracting by ``[[1, 0], [-phi, 1]]``,
followed by the transfer ``[[1, t/n'], [0, 1]]`` (unit determinant; :func:`surface_powers`). With
the system matrix ``M = [[A, B], [C, D]]`` from the front vertex (in air) to the last vertex (in air), a ray from
infinity ``(1, 0)`` leaves as ``(A, C)``: ``f = -1/C``, the rear focal point lies ``-A/C`` behind the last vertex
and the rear principal plane ``f`` in front of it. A ray leaving parallel came through the front focal point at ``z
= D/C``. An object ``s`` in front of the front vertex images ``-(A s + B)/(C s + D)`` behind the last vertex with
magnification ``1/(C s + D)``. The entrance pupil is the stop imaged back through the surfaces in front of it
(``[[A1, B1], ...]`` up to the stop: ``z_EP = B1/A1``, diameter ``D_stop/|A1|``); the exit pupil the stop imaged
through those behind it (``[[A2, B2], [C2, D2]]``: ``z_XP = z_last - B2/D2``, diameter ``D_stop/|D2|``).

The *marginal ray* leaves the axial object point and fills the entrance pupil; the *chief ray* leaves the edge
of the field and passes the centre of the stop. For any two paraxial rays ``(y, nu)`` and ``(y_bar, nu_bar)``
the Lagrange invariant ``H = nu_bar y - nu y_bar`` is the same at every surface (both refract with the same
power and transfer with the same ``t/n``); for the marginal and chief rays it sets the image height.

References
----------
:cite:`Smith2008` W. J. Smith, *Modern Optical Engineering*, 4th ed. (2008), ch. 2-4 (paraxial ray trace,
cardinal points, pupils, the Lagrange invariant), ch. 13 (the focal-length solve).
:cite:`Notes` Optics notes, eqs. (11)-(16), (31)-(35): the thin- and thick-lens limits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...units import MM
from ..glass import D_LINE
from ..ray_transfer import ray, step_matrix, system_matrix, transfer

__all__ = ["FirstOrder", "first_order", "system_power", "entrance_pupil", "image_distance",
           "focus_image_distance", "magnification", "working_f_number", "marginal_ray",
           "chief_ray", "lagrange_invariant", "source_image_diameter", "paraxial_ray", "paraxial_back_focus",
           "solve_last_curvature", "entrance_pupil_from",
           "surface_powers", "surface_data"]


def surface_powers(curvatures, thicknesses, n_before, n_after):
    """The surfaces as elements of the ray-transfer engine (:mod:`~imageform.optics.ray_transfer`): powers ``phi =
    c (n' - n)`` and reduced gaps ``t / n'`` (``c`` the paraxial curvatures). Generic over floats and Dr.Jit
    arrays.

    >>> surface_powers([20.0, -20.0], [0.005, 0.0], [1.0, 1.5], [1.5, 1.0])
    ([10.0, 10.0], [0.0033333333333333335, 0.0])
    """
    powers = [c * (na - nb) for c, nb, na in zip(curvatures, n_before, n_after, strict=True)]
    return powers, [t / na for t, na in zip(thicknesses, n_after, strict=True)]


def surface_data(p, wavelength=D_LINE):
    """The prescription ``p`` as the generic functions here take it: paraxial curvatures (1/m), thicknesses (m)
    and the indices in front of and behind every surface at ``wavelength`` (m)."""
    n_before, n_after = p.indices(wavelength)
    return [s.paraxial_curvature for s in p.surfaces], [s.thickness for s in p.surfaces], n_before, n_after


def _elements(p, wavelength):
    return surface_powers(*surface_data(p, wavelength))


def _matrix(p, first: int, last: int, wavelength) -> np.ndarray:
    """System matrix from just before surface ``first`` to just after surface ``last`` (``(y, n u)``), computed
    once per prescription, surface range and wavelength (read-only)."""
    def compute():
        m = system_matrix(*_elements(p, wavelength), first, last)
        m.flags.writeable = False
        return m

    return p.cached(("paraxial_matrix", first, last, float(wavelength)), compute)


@dataclass(frozen=True)
class FirstOrder:
    """Paraxial (first-order) data of a lens (m); see the module docstring for the conventions."""

    focal_length: float
    back_focal_distance: float
    front_focal_distance: float
    front_principal_plane: float
    rear_principal_plane: float
    entrance_pupil_position: float
    entrance_pupil_diameter: float
    exit_pupil_position: float
    exit_pupil_diameter: float
    last_vertex: float

    @property
    def f_number(self) -> float:
        """``focal_length / entrance-pupil diameter``."""
        return self.focal_length / self.entrance_pupil_diameter

    def as_mm(self) -> dict:
        """The contract's keys (mm): focal_length, back/front_focal_distance, principal planes, pupils, f_number."""
        return _plain_floats({
                "focal_length": self.focal_length / MM, "back_focal_distance": self.back_focal_distance / MM,
                "front_focal_distance": self.front_focal_distance / MM,
                "front_principal_plane": self.front_principal_plane / MM,
                "rear_principal_plane": self.rear_principal_plane / MM,
                "entrance_pupil": {"position": self.entrance_pupil_position / MM,
                                   "diameter": self.entrance_pupil_diameter / MM},
                "exit_pupil": {"position": self.exit_pupil_position / MM, "diameter": self.exit_pupil_diameter / MM},
                "f_number": self.f_number})


def _plain_floats(value):
    if isinstance(value, dict):
        return {k: _plain_floats(v) for k, v in value.items()}
    return float(value)


def system_power(p, wavelength: float = D_LINE) -> float:
    """Power ``-C`` (1/m) of the system matrix; refuses an afocal lens (zero power) with a one-line error."""
    c = float(_matrix(p, 0, len(p.surfaces) - 1, wavelength)[1, 0])
    if c == 0:
        raise ValueError(f"prescription {p.name!r} is afocal (zero power): it has no focal length")
    return -c


def entrance_pupil(p, wavelength: float = D_LINE) -> tuple[float, float]:
    """Entrance pupil ``(position z, diameter)`` (m): the stop imaged through the surfaces in front of it (needs
    no system power, so it exists for an afocal lens too; :func:`entrance_pupil_from`)."""
    def compute():
        return entrance_pupil_from(*surface_data(p, wavelength), p.stop_index,
                                   2 * p.surfaces[p.stop_index].semi_diameter)

    return p.cached(("entrance_pupil", float(wavelength)), compute)


def entrance_pupil_from(curvatures, thicknesses, n_before, n_after, stop: int, stop_diameter):
    """Entrance pupil ``(z_EP, D_EP)`` (m) of the stop, surface ``stop`` (a plane in air), imaged through the
    surfaces in front of it: with ``A_1`` and ``B_1`` the heights at the stop of the paraxial rays ``(1, 0)`` and
    ``(0, 1)`` from the front vertex, ``z_EP = B_1 / A_1`` and ``D_EP = D_stop / |A_1|`` (module docstring).
    Surfaces as for :func:`paraxial_ray` (paraxial curvatures; only those up to the stop are read). Generic over
    floats and Dr.Jit arrays; a float ``A_1 = 0`` (a stop imaged to infinity) gives ``(inf, inf)``.

    A thin lens of power ``phi = 20 /m`` with the stop ``d = 10 mm`` behind it: the stop's image lies at ``d / (1 -
    d phi)`` with magnification ``1 / (1 - d phi)`` (Newton's lens equation):

    >>> z, d = entrance_pupil_from([20.0, -20.0, 0.0], [0.0, 0.01, 0.0], [1.0, 1.5, 1.0], [1.5, 1.0, 1.0], 2, 0.01)
    >>> round(z, 12), round(d, 12)      # 0.01 / 0.8 both
    (0.0125, 0.0125)
    """
    k = int(stop)
    args = (curvatures[:k + 1], thicknesses[:k + 1], n_before[:k + 1], n_after[:k + 1])
    a1 = paraxial_ray(*args, 1.0, 0.0)[0][k]
    b1 = paraxial_ray(*args, 0.0, 1.0)[0][k]
    if isinstance(a1, (int, float, np.floating)) and a1 == 0:
        return math.inf, math.inf
    return b1 / a1, stop_diameter / abs(a1)


def paraxial_back_focus(curvatures, thicknesses, n_before, n_after):
    """Back focal distance (m, from the last vertex): where the paraxial ray ``(1, 0)`` from infinity crosses the
    axis, ``-y / nu`` after the last surface (the module docstring's ``-A / C``). Generic over floats and Dr.Jit
    arrays.

    >>> round(paraxial_back_focus([20.0, -20.0], [0.005, 0.0], [1.0, 1.5], [1.5, 1.0]), 9)   # f - f (n-1) t / (n R1)
    0.049152542
    """
    heights, slopes = paraxial_ray(curvatures, thicknesses, n_before, n_after, 1.0, 0.0)
    return -heights[-1] / slopes[-1]


def solve_last_curvature(curvatures, thicknesses, n_before, n_after, last: int, power):
    """Paraxial curvature (1/m) of surface ``last`` that gives the system ``power`` (1/m), when every surface
    after it is a plane in air (a stop: they leave ``nu`` alone). The ray ``(1, 0)`` from infinity reaches it at
    ``(y_L, nu_L)`` and leaves with ``nu' = nu_L - y_L c_L (n'_L - n_L)``, and ``f = -1 / nu'`` is held when ``c_L
    = (nu_L + power) / (y_L (n'_L - n_L))``: exact and linear in ``c_L`` (Smith ch. 13's solve). Generic over
    floats and Dr.Jit arrays (``curvatures[last]`` is not read), so differentiable through the paraxial trace.

    >>> c = solve_last_curvature([20.0, 0.0], [0.005, 0.0], [1.0, 1.5], [1.5, 1.0], 1, 1 / 0.050847457627)
    >>> round(c, 6)     # the +-50 mm, 5 mm thick lens of n = 1.5 (f = 50.847458 mm)
    -20.0
    """
    curv = list(curvatures[:last]) + [0.0]
    heights, slopes = paraxial_ray(curv, thicknesses[:last + 1], n_before[:last + 1], n_after[:last + 1], 1.0, 0.0)
    return (slopes[last] + power) / (heights[last] * (float(n_after[last]) - float(n_before[last])))


def first_order(p, wavelength: float = D_LINE) -> FirstOrder:
    """First-order data of ``p`` at ``wavelength`` (m).

    >>> from imageform.optics.lens import prescription_from_table
    >>> lens = prescription_from_table({"surfaces": [{"radius": 50, "thickness": 5, "n": 1.5, "diameter": 20},
    ...     {"radius": -50, "diameter": 20}, {"stop": True, "diameter": 10}]})
    >>> round(float(first_order(lens).focal_length) / MM, 6)   # thick-lens formula: 1/f = (n-1)(2/R - (n-1) t/(n R^2))
    50.847458
    """
    return p.cached(("first_order", float(wavelength)), lambda: _first_order(p, wavelength))


def _first_order(p, wavelength):
    system_power(p, wavelength)
    _, _, c, d = (float(v) for v in _matrix(p, 0, len(p.surfaces) - 1, wavelength).ravel())
    z_last = p.last_vertex
    f = -1.0 / c
    ffd = -d / c      # the front focal point lies at z = d/c, i.e. -d/c in front of the front vertex
    k = p.stop_index
    r_stop = p.surfaces[k].semi_diameter
    ep_z, ep_d = entrance_pupil(p, wavelength)
    bfd = paraxial_back_focus(*surface_data(p, wavelength))
    if k == len(p.surfaces) - 1:
        xp_z, xp_d = z_last, 2 * r_stop
    else:
        m2 = _matrix(p, k + 1, len(p.surfaces) - 1, wavelength) @ step_matrix(transfer, p.surfaces[k].thickness)
        _, b2, _, d2 = (float(v) for v in m2.ravel())
        xp_z = math.inf if d2 == 0 else z_last - b2 / d2
        xp_d = math.inf if d2 == 0 else 2 * r_stop / abs(d2)
    return FirstOrder(focal_length=f, back_focal_distance=bfd, front_focal_distance=ffd,
                      front_principal_plane=ffd * -1.0 + f, rear_principal_plane=z_last + bfd - f,
                      entrance_pupil_position=ep_z, entrance_pupil_diameter=ep_d,
                      exit_pupil_position=xp_z, exit_pupil_diameter=xp_d, last_vertex=z_last)


def _conjugate(p, object_distance, wavelength):
    system_power(p, wavelength)
    a, b, c, d = (float(v) for v in _matrix(p, 0, len(p.surfaces) - 1, wavelength).ravel())
    s = float(object_distance)
    if math.isinf(s):
        return -a / c, 0.0, c
    denom = c * s + d
    return (math.inf if denom == 0 else -(a * s + b) / denom), (math.inf if denom == 0 else 1.0 / denom), denom


def image_distance(p, object_distance: float, wavelength: float = D_LINE) -> float:
    """Paraxial image of an object ``object_distance`` in front of the front vertex (``inf`` allowed): its distance
    behind the last vertex (m; negative: inside or in front of the last surface)."""
    return _conjugate(p, object_distance, wavelength)[0]


def focus_image_distance(p, object_distance: float, wavelength: float = D_LINE) -> float:
    """As :func:`image_distance`, refusing an object the lens forms no real image of behind its last surface."""
    s = float(object_distance)
    if not s > 0:
        raise ValueError(f"focus_distance = {s / MM!r} mm is out of range: must be > 0 (in front of the lens)")
    d_img, _, denom = _conjugate(p, s, wavelength)
    fo = first_order(p, wavelength)
    if not math.isinf(s) and denom >= 0 and fo.focal_length > 0:
        raise ValueError(f"focus_distance = {s / MM:.6g} mm is out of range: the lens forms no real image of it "
                         f"(inside its front focal distance); must be > {fo.front_focal_distance / MM:.6g} mm")
    if not (math.isfinite(d_img) and d_img > 0):
        raise ValueError(f"focus_distance = {s / MM:.6g} mm is out of range: its image would lie "
                         f"{d_img / MM:.4g} mm behind the last surface (a real image behind the lens is needed)")
    return d_img


def magnification(p, object_distance: float, wavelength: float = D_LINE) -> float:
    """Paraxial transverse magnification ``1/(C s + D)`` for an object ``s`` in front of the front vertex."""
    return _conjugate(p, object_distance, wavelength)[1]


def paraxial_ray(curvatures, thicknesses, n_before, n_after, y, nu):
    """Heights at every surface and reduced slopes after it of the paraxial ray ``(y, nu)`` at the front vertex.

    The ray-transfer engine (:func:`~imageform.optics.ray_transfer.ray`) on the surfaces' powers and reduced gaps
    (:func:`surface_powers`), surface by surface. Generic over the numbers it is given (floats, numpy or Dr.Jit
    arrays: differentiable, so :mod:`~imageform.optics.lens.optimize` differentiates first-order data with it).
    Returns two lists.

    A thick lens (``R = +-50 mm``, ``t = 5 mm``, ``n = 1.5``): the ray from infinity leaves with slope ``-1/f``,
    ``1/f = (n-1)(c_1 - c_2) + (n-1)^2 t c_1 c_2 / n``:

    >>> round(-paraxial_ray([20.0, -20.0], [0.005, 0.0], [1.0, 1.5], [1.5, 1.0], 1.0, 0.0)[1][-1], 9)
    19.666666667
    """
    return ray(*surface_powers(curvatures, thicknesses, n_before, n_after), y, nu)


def _trace_paraxial(p, y, nu, wavelength):
    """Heights at every surface and reduced slopes after it of the paraxial ray ``(y, nu)`` at the front vertex."""
    heights, slopes = paraxial_ray(*surface_data(p, wavelength), y, nu)
    return np.array(heights, float), np.array(slopes, float)


def marginal_ray(p, object_distance: float = math.inf, wavelength: float = D_LINE):
    """The paraxial marginal ray: from the axial object point (``object_distance`` in front of the front vertex,
    m; ``inf`` allowed) to the rim of the entrance pupil. Returns ``(heights, reduced slopes)`` at every surface
    (the slope after refraction; the last one is the image-space slope ``n' u'``)."""
    ep_z, ep_d = entrance_pupil(p, wavelength)
    r = ep_d / 2
    s = float(object_distance)
    if math.isinf(s):
        return _trace_paraxial(p, r, 0.0, wavelength)
    u = r / (s + ep_z)       # slope from the axial object to the EP rim
    return _trace_paraxial(p, u * s, u, wavelength)


def chief_ray(p, field_angle: float, object_distance: float = math.inf, wavelength: float = D_LINE):
    """The paraxial chief ray: from the edge of the field through the centre of the entrance pupil (so of the
    stop). ``field_angle`` (radians) is the object's angle above the axis seen from the entrance pupil (the ray
    runs towards ``-y``, as :func:`~imageform.optics.lens.rays.aim_chief_ray`'s); the slope is ``-tan`` of it.
    Returns ``(heights, reduced slopes)`` at every surface, as :func:`marginal_ray`."""
    ep_z, _ = entrance_pupil(p, wavelength)
    u = -math.tan(float(field_angle))
    return _trace_paraxial(p, -u * ep_z, u, wavelength)


def lagrange_invariant(p, field_angle: float, object_distance: float = math.inf,
                       wavelength: float = D_LINE) -> float:
    """The Lagrange invariant ``H = nu_bar y - nu y_bar`` (m) of the marginal and chief rays, at the front surface
    (it is the same at every surface). In the image plane the marginal ray's height is 0, so ``H = -n' u' h'``: with
    the marginal ray's image-space slope ``n' u'`` it gives the paraxial image height ``h'``."""
    y, nu_before = marginal_ray(p, object_distance, wavelength)[0][0], _object_slope(p, object_distance, wavelength)
    y_bar = chief_ray(p, field_angle, object_distance, wavelength)[0][0]
    return float(-math.tan(float(field_angle)) * y - nu_before * y_bar)


def _object_slope(p, object_distance, wavelength):
    """The marginal ray's slope in object space (air)."""
    s = float(object_distance)
    if math.isinf(s):
        return 0.0
    ep_z, ep_d = entrance_pupil(p, wavelength)
    return ep_d / 2 / (s + ep_z)


def working_f_number(p, object_distance: float = math.inf, wavelength: float = D_LINE) -> float:
    """Paraxial working f-number ``1 / (2 n' |u'|)`` of the axial marginal ray in image space (air, ``n' = 1``);
    ``object_distance`` (m) in front of the front vertex. For a thin lens with the stop at it, ``S_I / D``."""
    system_power(p, wavelength)
    return 1.0 / (2.0 * abs(float(marginal_ray(p, object_distance, wavelength)[1][-1])))


def source_image_diameter(p, source_diameter: float, object_distance: float, wavelength: float = D_LINE) -> float:
    """Diameter (m) of the paraxial image of a source disk of ``source_diameter`` (m) at ``object_distance`` in
    front of the front vertex: ``|m| D`` (the geometric image a finite source adds to a point's spot)."""
    return float(source_diameter) * abs(magnification(p, object_distance, wavelength))
