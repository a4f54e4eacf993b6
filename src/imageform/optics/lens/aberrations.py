"""
Third-order (Seidel) aberration sums of a real lens
===================================================

Seidel's spherical-aberration sum over the surfaces, traced by the paraxial marginal ray ``(y, n u)``
(:func:`~imageform.optics.lens.paraxial.paraxial_ray`):

``S_I = sum_k [ -A_k^2 y_k Delta(u / n)_k  -  8 delta_k y_k^4 (n'_k - n_k) ]``

with the refraction invariant ``A = n (u + y c)`` (``c`` the paraxial curvature), ``Delta`` the change across the
surface, and ``delta`` the surface's fourth-order sag beyond its paraxial sphere (:func:`quartic_departure`): the
even asphere's ``z = c r^2 / (1 + sqrt(1 - (1 + k) c^2 r^2)) + a_1 r^2 + a_2 r^4 + ...`` has the ``r^4``
coefficient ``(1 + k) c^3 / 8 + a_2``, the sphere of the paraxial curvature ``c_p = c + 2 a_1`` has ``c_p^3 / 8``
(for a conic alone, ``delta = k c^3 / 8``). The transverse third-order spherical aberration at the pupil's rim is
``-S_I / (2 n' u')``.

References
----------
:cite:`Welford1986` W. T. Welford, *Aberrations of Optical Systems* (1986), ch. 7-8 (the Seidel sums, the
aspheric surface's contribution, the transverse aberration ``-S_I / (2 n' u')``).
:cite:`Born1999` M. Born, E. Wolf, *Principles of Optics*, 7th ed., sec. 5.5 (the primary aberrations).
"""

from __future__ import annotations

import math

from ..glass import D_LINE
from .paraxial import entrance_pupil, paraxial_ray, surface_data

__all__ = ["quartic_departure", "seidel_spherical", "spherical_aberration_sum"]


def quartic_departure(curvature: float, conic: float = 0.0, aspheric=()) -> float:
    """The ``r^4`` coefficient (1/m^3) of a surface's sag beyond that of its paraxial sphere (module docstring):
    ``(1 + k) c^3 / 8 + a_2 - (c + 2 a_1)^3 / 8``, evaluated as ``k c^3 / 8 + a_2 - ((c + 2 a_1)^3 - c^3) / 8``
    (exact for a conic alone); 0 for a sphere.

    >>> quartic_departure(20.0, -1.0) == -20.0 ** 3 / 8      # a paraboloid: k c^3 / 8
    True
    >>> quartic_departure(20.0)
    0.0
    """
    a1 = aspheric[0] if len(aspheric) > 0 else 0.0
    a2 = aspheric[1] if len(aspheric) > 1 else 0.0
    c = float(curvature)
    cp = c + 2.0 * a1
    return conic * c ** 3 / 8.0 + a2 - (cp ** 3 - c ** 3) / 8.0


def seidel_spherical(curvatures, thicknesses, n_before, n_after, height: float = 1.0, departures=None) -> float:
    """Seidel's spherical-aberration sum ``S_I`` (m, for ``height`` in m; module docstring) of the paraxial marginal
    ray from infinity at ``height``; surfaces as for :func:`~imageform.optics.lens.paraxial.paraxial_ray` (paraxial
    curvatures, air in front), ``departures`` their :func:`quartic_departure` (default 0: spheres).

    >>> s = seidel_spherical([1 / 0.05, -1 / 0.05], [0.0, 0.0], [1.0, 1.5], [1.5, 1.0], 0.005)   # thin, equiconvex
    >>> n, y, phi, q = 1.5, 0.005, 1 / 0.05, 0.0       # Welford's thin-lens form, p = -1
    >>> welford = y**4 * phi**3 / 4 * ((n / (n - 1))**2 + (n + 2) / (n * (n - 1)**2) * q**2 + (3 * n + 2) / n)
    >>> round(s / welford, 12)
    1.0
    """
    heights, slopes = paraxial_ray(curvatures, thicknesses, n_before, n_after, height, 0.0)
    total, nu_before = 0.0, 0.0
    for k, c in enumerate(curvatures):
        y, n, n2 = heights[k], float(n_before[k]), float(n_after[k])
        u, u2 = nu_before / n, slopes[k] / n2
        a = n * (u + y * c)
        total -= a * a * y * (u2 / n2 - u / n)
        if departures is not None and departures[k] != 0:
            total += 8.0 * departures[k] * y ** 4 * (n2 - n)
        nu_before = slopes[k]
    return float(total)


def spherical_aberration_sum(p, wavelength: float = D_LINE) -> float:
    """``S_I`` (m) of the prescription ``p`` for an object at infinity, the marginal ray filling the paraxial
    entrance pupil, with every surface's aspheric departure (:func:`quartic_departure`)."""
    _, diameter = entrance_pupil(p, wavelength)
    if not math.isfinite(diameter):
        raise ValueError(f"prescription {p.name!r}: the stop is imaged to infinity; there is no marginal ray")
    return seidel_spherical(*surface_data(p, wavelength), diameter / 2,
                            [0.0 if s.stop else quartic_departure(s.curvature, s.conic, s.aspheric)
                             for s in p.surfaces])
