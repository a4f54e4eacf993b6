"""
Film illuminance
================

Illuminance of the film behind a circular aperture (pinhole or ideal lens),
exact and paraxial, on and off axis, and the Lambertian relations.

An ideal (aberration-free, lossless) lens carries radiance unchanged along
every ray, so a film point that looks through an aperture of radius ``a`` at a
scene of constant luminance ``L`` receives ``E = pi L F``, where ``F`` is the
view factor of the aperture disk from the film point. This is the exact law
used by the validation suite; the notes' eqs. (7), (10), (27)-(30) are its
small-aperture forms.

F-numbers here are the standard ones, ``f_number = f / D``; the notes' ``N =
D / f`` enters only through :func:`imageform.optics.thin_lens.notes_f_number`.

References
----------
:cite:`Notes` Optics notes, sections "Pinhole Optics Illuminance" and "Thin
Lens Illuminance", eqs. (6)-(10), (27)-(30), Example 6.

:cite:`Howell` J. R. Howell, *A Catalog of Radiation Heat Transfer
Configuration Factors*, factor B-13 (differential planar element to a parallel
disk).
"""

from __future__ import annotations

import math

import numpy as np

from ._validation import as_float_array, check, finite, positive, result

__all__ = [
    "disk_view_factor",
    "film_illuminance_exact",
    "on_axis_illuminance_exact",
    "cone_half_angle",
    "lens_illuminance_paraxial",
    "lens_illuminance_f_number",
    "lens_illuminance_off_axis",
    "lens_illuminance_off_axis_as_printed",
    "lens_illuminance_distant_object",
    "lens_illuminance_distant_object_exitance",
    "relative_illuminance_cos4",
    "relative_illuminance_cos3",
    "exitance_from_luminance",
    "luminance_from_exitance",
    "lambertian_reflector_luminance",
]


def _luminance(value, name="luminance"):
    array = as_float_array(value, name)
    return check(array, (array >= 0) & np.isfinite(array), name, ">= 0 and finite")


def disk_view_factor(disk_radius, distance, offset=0.0):
    """View factor from a small planar element to a parallel coaxial-offset disk.

    The fraction of the (cosine-weighted) hemisphere of a surface element that
    is filled by a disk of radius ``a`` lying in a parallel plane a distance
    ``h`` away, the element's foot point being a distance ``r`` from the disk
    centre (Howell B-13)::

        F = 1/2 (1 - (h^2 + r^2 - a^2) / sqrt((h^2 + r^2 + a^2)^2 - 4 r^2 a^2))

    On axis (``r = 0``) ``F = a^2 / (a^2 + h^2) = sin^2(alpha)``, and for a small
    disk ``F -> (a^2 / h^2) cos^4(phi)`` with ``tan(phi) = r / h``.

    Parameters
    ----------
    disk_radius : array_like
        ``a`` > 0 (m).
    distance : array_like
        ``h`` > 0 (m), between the planes.
    offset : array_like, optional
        ``r`` >= 0 (m), radial offset of the element from the disk axis.

    Returns
    -------
    float or ndarray
        View factor in [0, 1].

    Examples
    --------
    >>> disk_view_factor(1.0, 1.0)
    0.5
    >>> round(disk_view_factor(1e-4, 1.0, 1.0) / (1e-8 * 0.25), 6)
    1.0
    """
    a = positive(disk_radius, "disk_radius")
    h = positive(distance, "distance")
    r = as_float_array(offset, "offset")
    check(r, (r >= 0) & np.isfinite(r), "offset", ">= 0 and finite")
    sum_sq = h**2 + r**2 + a**2
    # (h^2 + r^2 + a^2)^2 - 4 r^2 a^2 = (h^2 + (r - a)^2)(h^2 + (r + a)^2): no cancellation.
    root = np.sqrt((h**2 + (r - a) ** 2) * (h**2 + (r + a) ** 2))
    # 1 - (sum_sq - 2a^2)/root = (root - sum_sq + 2 a^2) / root; rewrite to keep precision
    # for small apertures: root - sum_sq = (root^2 - sum_sq^2)/(root + sum_sq) = -4 r^2 a^2/(root + sum_sq)
    numerator = 2.0 * a**2 - 4.0 * r**2 * a**2 / (root + sum_sq)
    return result(0.5 * numerator / root)


def coaxial_disks_etendue(radius_a, radius_b, distance):
    """Etendue ``G = int int cos cos dA dA / r^2`` (m^2 sr) between two coaxial parallel disks.

    ``G = pi A_a F_ab`` with the disk-to-disk view factor (Howell C-41), written without cancellation::

        G = 2 pi^2 a^2 b^2 / (S + sqrt(S^2 - 4 a^2 b^2)),   S = h^2 + a^2 + b^2

    A Lambertian disk of luminance ``L`` sends the flux ``L G`` (lm) through the other disk.

    >>> round(coaxial_disks_etendue(1e-3, 1e-3, 1.0) / (math.pi * 1e-6 * math.pi * 1e-6), 9)  # 1 - (a^2 + b^2)/h^2
    0.999998
    """
    a = positive(radius_a, "radius_a")
    b = positive(radius_b, "radius_b")
    h = positive(distance, "distance")
    total = h**2 + a**2 + b**2
    return result(2 * math.pi**2 * a**2 * b**2 / (total + np.sqrt((h**2 + (a - b) ** 2) * (h**2 + (a + b) ** 2))))


def film_illuminance_exact(luminance, aperture_diameter, image_distance, film_radius=0.0):
    """Exact illuminance of a film point looking through a circular aperture.

    ``E = pi L F(a = D/2, h = S_I, r)``: valid for a pinhole and for an ideal
    thin lens (radiance is conserved through it) when every ray through the
    aperture meets scene luminance ``L``; see :func:`disk_view_factor`.

    Parameters
    ----------
    luminance : array_like
        ``L`` >= 0 (cd/m^2 or W m^-2 sr^-1).
    aperture_diameter : array_like
        ``D`` or ``d`` > 0 (m).
    image_distance : array_like
        ``S_I`` > 0 (m), aperture to film.
    film_radius : array_like, optional
        Distance ``r`` of the film point from the axis (m).

    Returns
    -------
    float or ndarray
        Illuminance (lux or W/m^2).

    Examples
    --------
    >>> round(film_illuminance_exact(1.0, 2.0, 1.0) / np.pi, 12)
    0.5
    """
    lum = _luminance(luminance)
    d = positive(aperture_diameter, "aperture_diameter")
    s_i = positive(image_distance, "image_distance")
    return result(np.pi * lum * disk_view_factor(d / 2.0, s_i, film_radius))


def cone_half_angle(aperture_diameter, image_distance):
    """Half-angle ``alpha`` of the image-side cone: ``atan(D / (2 S_I))`` (rad).

    Examples
    --------
    >>> round(float(np.degrees(cone_half_angle(2.0, 1.0))), 9)
    45.0
    """
    d = positive(aperture_diameter, "aperture_diameter")
    s_i = positive(image_distance, "image_distance")
    return result(np.arctan2(d / 2.0, s_i))


def on_axis_illuminance_exact(luminance, aperture_diameter, image_distance):
    """``E = pi L sin^2(alpha)``, the exact on-axis film illuminance.

    Examples
    --------
    >>> round(on_axis_illuminance_exact(1.0, 2.0, 1.0) / np.pi, 12)
    0.5
    """
    return film_illuminance_exact(luminance, aperture_diameter, image_distance)


def lens_illuminance_paraxial(luminance, aperture_diameter, image_distance):
    """Notes eq. (27): ``E_I = pi D^2 L_O / (4 S_I^2)`` (small aperture).

    The first-order form of :func:`on_axis_illuminance_exact`; its relative
    error is ``(D / 2 S_I)^2`` to first order.

    Examples
    --------
    >>> round(lens_illuminance_paraxial(1.0, 2.0, 1.0) / np.pi, 12)
    1.0
    """
    lum = _luminance(luminance)
    d = positive(aperture_diameter, "aperture_diameter")
    s_i = positive(image_distance, "image_distance")
    return result(np.pi * d**2 * lum / (4.0 * s_i**2))


def lens_illuminance_f_number(luminance, f_number, magnification=0.0):
    """Notes eq. (28) with the standard f-number ``F = f / D``.

    Printed: ``E_I = pi N^2 L_O / (4 (1 - M)^2)`` with the notes' ``N = D / f``;
    with ``F = 1/N`` this is ``pi L_O / (4 F^2 (1 - M)^2)``, using ``S_I = f(1 - M)``.

    Parameters
    ----------
    luminance : array_like
        ``L_O`` >= 0 (cd/m^2).
    f_number : array_like
        Standard f-number ``F`` > 0 (f/2.8 -> 2.8).
    magnification : array_like, optional
        ``M`` <= 0 for a real image (0: object at infinity), ``M != 1``.

    Examples
    --------
    >>> round(lens_illuminance_f_number(500 / np.pi, 2.8), 2)
    15.94
    """
    lum = _luminance(luminance)
    f_no = positive(f_number, "f_number")
    m = finite(magnification, "magnification")
    check(m, m != 1.0, "magnification", "!= 1")
    return result(np.pi * lum / (4.0 * f_no**2 * (1.0 - m) ** 2))


def _field_angle(field_angle):
    """The checked field angle ``phi`` of the off-axis factors (rad, ``|phi| < pi/2``)."""
    phi = finite(field_angle, "field_angle")
    check(phi, np.abs(phi) < np.pi / 2, "field_angle", "in (-pi/2, pi/2) rad")
    return phi


def relative_illuminance_cos4(field_angle):
    """``cos^4(phi)``: the off-axis factor for a Lambertian scene (eqs. 10, 29b).

    Examples
    --------
    >>> round(relative_illuminance_cos4(np.pi / 3), 12)
    0.0625
    """
    return result(np.cos(_field_angle(field_angle)) ** 4)


def relative_illuminance_cos3(field_angle):
    """``cos^3(phi)``: the notes' printed factor of eqs. (9), (29a), (30a) (erratum E3).

    Examples
    --------
    >>> round(relative_illuminance_cos3(np.pi / 3), 12)
    0.125
    """
    return result(np.cos(_field_angle(field_angle)) ** 3)


def lens_illuminance_off_axis(luminance, f_number, field_angle, magnification=0.0):
    """Notes eq. (29b): ``E_I = pi L cos^4(phi) / (4 F^2 (1 - M)^2)`` (standard F).

    ``L`` is the luminance towards the lens; for a Lambertian object the
    constant ``L_O``. Small-aperture form (see ``docs/errata.md``, E3).

    Examples
    --------
    >>> round(lens_illuminance_off_axis(1.0, 2.0, 0.0) * 16 / np.pi, 12)
    1.0
    """
    return result(np.asarray(lens_illuminance_f_number(luminance, f_number, magnification))
                  * relative_illuminance_cos4(field_angle))


def lens_illuminance_off_axis_as_printed(luminance_towards_lens, f_number, field_angle, magnification=0.0):
    """Notes eq. (29a) as printed: ``pi N^2 L(phi) cos^3(phi) / (4 (1 - M)^2)`` (erratum E3).

    Examples
    --------
    >>> round(lens_illuminance_off_axis_as_printed(1.0, 2.0, np.pi / 3) * 16 / np.pi, 12)
    0.125
    """
    return result(np.asarray(lens_illuminance_f_number(luminance_towards_lens, f_number, magnification))
                  * relative_illuminance_cos3(field_angle))


def lens_illuminance_distant_object(luminance, f_number, field_angle=0.0):
    """Notes eq. (30a) with ``cos^4`` (corrected, E3) and ``M = 0``: ``pi L cos^4 / (4 F^2)``.

    Examples
    --------
    >>> round(lens_illuminance_distant_object(500 / np.pi, 2.8), 2)
    15.94
    """
    return lens_illuminance_off_axis(luminance, f_number, field_angle, 0.0)


def lens_illuminance_distant_object_exitance(exitance, f_number, field_angle=0.0):
    """Notes eq. (30b): ``E_I = E_O cos^4(phi) / (4 F^2)`` for a diffuse object.

    ``E_O = pi L_O`` is the object's luminous exitance (lm/m^2, "lux" in the
    notes), not its luminance.

    Examples
    --------
    >>> round(lens_illuminance_distant_object_exitance(500.0, 2.8), 2)
    15.94
    """
    e_o = _luminance(exitance, "exitance")
    return lens_illuminance_distant_object(luminance_from_exitance(e_o), f_number, field_angle)


def exitance_from_luminance(luminance):
    """Lambertian surface: exitance ``M = pi L`` (lm/m^2 from cd/m^2).

    Examples
    --------
    >>> round(exitance_from_luminance(1 / np.pi), 12)
    1.0
    """
    return result(np.pi * _luminance(luminance))


def luminance_from_exitance(exitance):
    """Lambertian surface: ``L = M / pi`` (cd/m^2 from lm/m^2).

    Examples
    --------
    >>> round(luminance_from_exitance(np.pi), 12)
    1.0
    """
    return result(_luminance(exitance, "exitance") / np.pi)


def lambertian_reflector_luminance(reflectance, illuminance):
    """Luminance of a Lambertian reflector: ``L = rho E / pi``.

    Parameters
    ----------
    reflectance : array_like
        ``rho`` in [0, 1].
    illuminance : array_like
        Incident illuminance ``E`` >= 0 (lux).

    Examples
    --------
    >>> round(lambertian_reflector_luminance(0.5, 1000.0) * np.pi, 9)
    500.0
    """
    rho = as_float_array(reflectance, "reflectance")
    check(rho, (rho >= 0) & (rho <= 1), "reflectance", "in [0, 1]")
    e = _luminance(illuminance, "illuminance")
    return result(rho * e / np.pi)
