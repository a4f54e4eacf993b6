"""
Pinhole optics
==============

Ray geometry, magnification, blur and illuminance of a pinhole camera.

Conventions (as in the notes and ``docs/conventions.md``): the pinhole is at
the origin, the optical axis is *z*, the object plane is at ``z = -S_O`` and the
film (image plane) at ``z = +S_I``, both distances positive. Radii are signed
coordinates in one meridional plane, so the image of a point above the axis has
a negative radius (the image is inverted, ``M < 0``). SI units throughout.

References
----------
:cite:`Notes` Optics notes, section "Pinhole Optics", equations (1)-(10),
the reference optics notes.

Examples
--------
>>> round(magnification(0.55, 0.055), 12)
-0.1
>>> round(blur_circle_diameter(20e-6, 0.55, 0.055) * 1e6, 6)
22.0
"""

from __future__ import annotations

import numpy as np

from ._validation import as_float_array, check, finite, positive, result
from .illuminance import film_illuminance_exact

__all__ = [
    "ray_slope",
    "ray_radius",
    "image_radius",
    "magnification",
    "blur_circle_diameter",
    "off_axis_blur_axes",
    "off_axis_blur_axes_as_printed",
    "off_axis_spot_centroid_shift",
    "blur_circle_area",
    "emitting_object_area",
    "pinhole_solid_angle",
    "pinhole_solid_angle_exact",
    "illuminance_on_axis",
    "illuminance_off_axis",
    "illuminance_off_axis_as_printed",
    "illuminance_exact",
    "field_angle",
]


def ray_slope(object_radius, object_distance):
    """Slope ``dr/dz`` of the ray from an object point through the pinhole.

    Notes eq. (1): ``r' = -R_O / S_O``.

    Parameters
    ----------
    object_radius : array_like
        Signed radius ``R_O`` of the object point (m).
    object_distance : array_like
        Object distance ``S_O`` > 0 (m).

    Returns
    -------
    float or ndarray
        Slope (dimensionless).

    Examples
    --------
    >>> ray_slope(0.1, 0.5)
    -0.2
    """
    radius = finite(object_radius, "object_radius")
    distance = positive(object_distance, "object_distance")
    return result(-radius / distance)


def ray_radius(z, object_radius, object_distance):
    """Radius of the ray through the pinhole at axial position ``z``.

    Notes eq. (2): ``r(z) = -(R_O / S_O) z`` (the constant of integration is 0
    because the ray passes through the pinhole at ``r = z = 0``).

    Parameters
    ----------
    z : array_like
        Axial coordinate (m), negative in object space.
    object_radius, object_distance : array_like
        As in :func:`ray_slope` (m).

    Examples
    --------
    >>> ray_radius(-0.5, 0.1, 0.5)
    0.1
    """
    z = finite(z, "z")
    return result(ray_slope(object_radius, object_distance) * z)


def image_radius(object_radius, object_distance, image_distance):
    """Radius at which the chief ray meets the film.

    Notes eq. (3): ``R_I = -(R_O / S_O) S_I``.

    Parameters
    ----------
    object_radius : array_like
        Signed object radius ``R_O`` (m).
    object_distance : array_like
        ``S_O`` > 0 (m).
    image_distance : array_like
        Film distance ``S_I`` > 0 (m).

    Examples
    --------
    >>> round(image_radius(0.04, 0.55, 0.055), 12)
    -0.004
    """
    distance = positive(image_distance, "image_distance")
    return result(ray_slope(object_radius, object_distance) * distance)


def magnification(object_distance, image_distance):
    """Linear magnification of a pinhole camera.

    Notes eq. (4): ``M = R_I / R_O = -S_I / S_O`` (negative: inverted image).

    Parameters
    ----------
    object_distance, image_distance : array_like
        ``S_O`` > 0 and ``S_I`` > 0 (m).

    Examples
    --------
    >>> magnification(1.0, 0.05)
    -0.05
    """
    s_o = positive(object_distance, "object_distance")
    s_i = positive(image_distance, "image_distance")
    return result(-s_i / s_o)


def blur_circle_diameter(pinhole_diameter, object_distance, image_distance):
    """Diameter of the geometric blur circle of a point object.

    Notes eq. (5): ``d_b = d (S_O + S_I) / S_O = d (1 - M)``.

    Exact in geometric optics (no small-angle assumption): central projection
    of the hole's rim from the object point onto a film parallel to the hole is
    a homothety of ratio ``(S_O + S_I)/S_O``. The same holds for off-axis points
    (see :func:`off_axis_blur_axes`). Diffraction is not modelled.

    Parameters
    ----------
    pinhole_diameter : array_like
        Hole diameter ``d`` > 0 (m).
    object_distance, image_distance : array_like
        ``S_O`` > 0 (+inf allowed: a star gives ``d_b = d``) and ``S_I`` > 0 (m).

    Examples
    --------
    >>> blur_circle_diameter(1e-3, 1.0, 1.0)
    0.002
    >>> blur_circle_diameter(1e-3, float("inf"), 0.05)
    0.001
    """
    d = positive(pinhole_diameter, "pinhole_diameter")
    s_o = as_float_array(object_distance, "object_distance")
    check(s_o, s_o > 0, "object_distance", "> 0 (+inf allowed)")
    s_i = positive(image_distance, "image_distance")
    return result(d * (1.0 + s_i / s_o))


def off_axis_blur_axes(pinhole_diameter, object_distance, image_distance, field_angle):
    """Axes (major, minor) of the blur spot of an off-axis point on the film.

    Derivation (replaces the printed ellipse, see ``docs/errata.md``, E2): the
    blur spot is the shadow of the hole's rim cast from the object point onto
    the film. The hole and the film are parallel planes, and a central
    projection between parallel planes is a similarity (every ray from the
    object point is scaled by ``(S_O + S_I)/S_O`` between the two planes,
    whatever its direction). So on a film parallel to the pinhole the blur
    spot of *any* point of the object plane is a circle of diameter
    ``d (1 - M)``, centred on the chief ray. It is elongated only when measured
    on a surface that is not parallel to the hole.

    Parameters
    ----------
    pinhole_diameter, object_distance, image_distance : array_like
        ``d``, ``S_O`` and ``S_I`` > 0 (m).
    field_angle : array_like
        Angle ``phi`` of the chief ray to the axis (rad), ``|phi| < pi/2``.

    Returns
    -------
    tuple of (float or ndarray)
        ``(major, minor)`` full axes (m); equal.

    Examples
    --------
    >>> off_axis_blur_axes(1e-3, 1.0, 1.0, 0.5)
    (0.002, 0.002)
    """
    angle = finite(field_angle, "field_angle")
    check(angle, np.abs(angle) < np.pi / 2, "field_angle", "in (-pi/2, pi/2) rad")
    diameter = as_float_array(blur_circle_diameter(pinhole_diameter, object_distance, image_distance), "d_b")
    diameter = diameter * np.ones_like(angle)
    return result(diameter), result(diameter.copy())


def off_axis_blur_axes_as_printed(pinhole_diameter, object_distance, image_distance, field_angle):
    """The notes' off-axis blur ellipse, as printed (after eq. 5).

    As printed: "major axis ``d(1-M)`` and minor axis ``d(1-M) cos(theta)``".
    This is the spot's projection onto a plane perpendicular to the chief ray,
    not the spot on the film (erratum E2).

    Examples
    --------
    >>> major, minor = off_axis_blur_axes_as_printed(1e-3, 1.0, 1.0, 0.0)
    >>> major == minor
    True
    """
    major, _ = off_axis_blur_axes(pinhole_diameter, object_distance, image_distance, field_angle)
    return major, result(np.asarray(major) * np.cos(np.asarray(field_angle, dtype=float)))


def off_axis_spot_centroid_shift(pinhole_diameter, object_distance, image_distance, field_angle):
    """Radial offset of the flux centroid of an off-axis point's blur spot from the chief ray (m).

    Derivation (not in the notes): a point source of intensity ``I`` lights the
    film through the hole with ``E = I cos(theta) / r^2``, ``r`` the source-film
    distance and ``theta`` the incidence angle. Across the spot, radial film
    coordinate ``x`` (outwards), ``d ln r / dx = sin(phi) / r_0`` and
    ``d ln cos(theta) / dx = -sin(phi) / r_0`` with ``r_0 = (S_O + S_I) / cos(phi)``,
    so ``E`` falls linearly by ``3 sin(phi) x / r_0``. A uniform disk of radius
    ``R = d_b / 2`` weighted so has its centroid at ``-3 sin(phi) R^2 / (4 r_0)``:
    towards the axis. (The blur circle's *outline* is still the circle of
    :func:`off_axis_blur_axes`.)

    Parameters
    ----------
    pinhole_diameter, object_distance, image_distance : array_like
        ``d``, ``S_O`` and ``S_I`` > 0 (m).
    field_angle : array_like
        ``phi`` (rad), ``|phi| < pi/2``.

    Returns
    -------
    float or ndarray
        Signed radial offset (m), negative: towards the axis.

    Examples
    --------
    >>> round(off_axis_spot_centroid_shift(0.5e-3, 0.2, 0.05, np.pi / 6) * 1e6, 4)  # um
    -0.1269
    """
    phi = finite(field_angle, "field_angle")
    check(phi, np.abs(phi) < np.pi / 2, "field_angle", "in (-pi/2, pi/2) rad")
    radius = np.asarray(blur_circle_diameter(pinhole_diameter, object_distance, image_distance)) / 2
    r_0 = (np.asarray(object_distance, float) + np.asarray(image_distance, float)) / np.cos(phi)
    return result(-3.0 * np.sin(phi) * radius**2 / (4.0 * r_0))


def blur_circle_area(pinhole_diameter, object_distance, image_distance):
    """Area of the blur circle on the film.

    Notes eq. (6a): ``A_I = pi d^2 (S_O + S_I)^2 / (4 S_O^2)``.

    Examples
    --------
    >>> round(blur_circle_area(2e-3, 1.0, 1.0) / np.pi * 1e6, 9)
    4.0
    """
    d_b = np.asarray(blur_circle_diameter(pinhole_diameter, object_distance, image_distance))
    return result(np.pi * d_b**2 / 4.0)


def emitting_object_area(pinhole_diameter, object_distance, image_distance):
    """Area of the object that sends light through the hole to one film point.

    Notes eq. (6b): ``A_O = pi d^2 (S_O + S_I)^2 / (4 S_I^2)`` (object and image
    exchanged in eq. 6a).

    Examples
    --------
    >>> round(emitting_object_area(2e-3, 1.0, 1.0) / np.pi * 1e6, 9)
    4.0
    """
    return blur_circle_area(pinhole_diameter, image_distance, object_distance)


def pinhole_solid_angle(pinhole_diameter, object_distance, field_angle=0.0):
    """Solid angle of the hole seen from an object point (small hole).

    Notes eq. (6c) on axis, ``pi d^2 / (4 S_O^2)``, and eq. (8) off axis,
    ``pi d^2 cos(phi) / (4 (S_O / cos(phi))^2) = pi d^2 cos^3(phi) / (4 S_O^2)``:
    the projected hole area over the squared distance. First order in
    ``(d / S_O)^2``.

    Parameters
    ----------
    pinhole_diameter, object_distance : array_like
        ``d`` and ``S_O`` > 0 (m).
    field_angle : array_like, optional
        ``phi`` (rad), ``|phi| < pi/2``.

    Examples
    --------
    >>> round(pinhole_solid_angle(2e-3, 1.0) / np.pi * 1e6, 9)
    1.0
    """
    d = positive(pinhole_diameter, "pinhole_diameter")
    s_o = positive(object_distance, "object_distance")
    phi = finite(field_angle, "field_angle")
    check(phi, np.abs(phi) < np.pi / 2, "field_angle", "in (-pi/2, pi/2) rad")
    return result(np.pi * d**2 * np.cos(phi) ** 3 / (4.0 * s_o**2))


def pinhole_solid_angle_exact(pinhole_diameter, object_distance, field_angle=0.0, nodes=64):
    """Solid angle of a round hole seen from an object point, exactly (quadrature).

    ``Omega = int_hole (n . (x - p)) / |x - p|^3 dA`` for a point ``p`` at axial
    distance ``S_O`` and field angle ``phi`` (distance ``S_O / cos(phi)`` to the
    hole's centre): Gauss-Legendre in the radius (``nodes`` points) and the
    trapezoidal rule in azimuth (``2 nodes``, exact for the smooth periodic
    integrand). Eq. (8), :func:`pinhole_solid_angle`, is its first-order limit in
    ``(d / S_O)^2``.

    Examples
    --------
    >>> exact = pinhole_solid_angle_exact(2e-3, 1.0)          # on axis: 2 pi (1 - cos(alpha))
    >>> round(float(exact / (2 * np.pi * (1 - 1 / np.sqrt(1 + 1e-6)))), 9)
    1.0
    >>> small = pinhole_solid_angle(0.5e-3, 0.2, np.radians(30))
    >>> bool(abs(pinhole_solid_angle_exact(0.5e-3, 0.2, np.radians(30)) / small - 1) < 1e-5)
    True
    """
    d = float(positive(pinhole_diameter, "pinhole_diameter"))
    s_o = float(positive(object_distance, "object_distance"))
    phi = float(finite(field_angle, "field_angle"))
    check(phi, abs(phi) < np.pi / 2, "field_angle", "in (-pi/2, pi/2) rad")
    radius = d / 2
    x, w = np.polynomial.legendre.leggauss(int(nodes))
    r = radius * (x + 1) / 2
    wr = w * radius / 2
    azimuth = np.arange(2 * int(nodes)) * (np.pi / int(nodes))
    rr, aa = np.meshgrid(r, azimuth, indexing="ij")
    # hole in the plane z = 0, point at (s_o tan(phi), 0, -s_o); n = +z
    px, pz = s_o * np.tan(phi), -s_o
    dx, dy, dz = rr * np.cos(aa) - px, rr * np.sin(aa), -pz
    integrand = dz / (dx**2 + dy**2 + dz**2) ** 1.5 * rr
    return float(np.sum(integrand * wr[:, None]) * (np.pi / int(nodes)))


def illuminance_on_axis(luminance, pinhole_diameter, image_distance):
    """On-axis film illuminance of a pinhole camera (small hole).

    Notes eq. (7): ``E_I = L_O A_O Omega_P / A_I = pi d^2 L_O / (4 S_I^2)``.

    The exact value for a hole of finite size is :func:`illuminance_exact`,
    ``pi L sin^2(alpha)``; eq. (7) is its first order in ``(d / 2 S_I)^2``.

    Parameters
    ----------
    luminance : array_like
        Object luminance ``L_O`` >= 0 (cd/m^2, or W m^-2 sr^-1).
    pinhole_diameter, image_distance : array_like
        ``d`` and ``S_I`` > 0 (m).

    Returns
    -------
    float or ndarray
        Illuminance (lux, or W/m^2).

    Examples
    --------
    >>> print(f"{illuminance_on_axis(1.0, 20e-6, 0.055):.3g}")
    1.04e-07
    """
    lum = as_float_array(luminance, "luminance")
    check(lum, (lum >= 0) & np.isfinite(lum), "luminance", ">= 0 and finite")
    d = positive(pinhole_diameter, "pinhole_diameter")
    s_i = positive(image_distance, "image_distance")
    return result(np.pi * d**2 * lum / (4.0 * s_i**2))


def field_angle(film_radius, image_distance):
    """Angle of the chief ray to a film point at radius ``r``: ``atan(r / S_I)``.

    Examples
    --------
    >>> round(float(np.degrees(field_angle(0.05, 0.05))), 9)
    45.0
    """
    r = finite(film_radius, "film_radius")
    s_i = positive(image_distance, "image_distance")
    return result(np.arctan2(np.abs(r), s_i))


def _off_axis_inputs(luminance, pinhole_diameter, image_distance, field_angle):
    """The checked field angle of eqs. (9) and (10) and the on-axis illuminance they scale: ``(phi, E_axis)``."""
    phi = finite(field_angle, "field_angle")
    check(phi, np.abs(phi) < np.pi / 2, "field_angle", "in (-pi/2, pi/2) rad")
    return phi, np.asarray(illuminance_on_axis(luminance, pinhole_diameter, image_distance))


def illuminance_off_axis(luminance, pinhole_diameter, image_distance, field_angle):
    """Off-axis film illuminance of a Lambertian object through a small hole.

    Notes eq. (10): ``E_I = pi d^2 L_O cos^4(phi) / (4 S_I^2)``.

    Derivation (``docs/errata.md``, E3): the hole, area ``A``, is seen from the
    film point at distance ``S_I / cos(phi)`` and at angle ``phi`` both from the
    film normal and from the hole normal, and radiance ``L`` is unchanged along
    the ray, so ``E = L A cos(phi) cos(phi) / (S_I / cos(phi))^2``. Here ``L`` is
    the object's luminance *in the direction of the hole*; for a Lambertian
    (diffuse) object it is the same constant ``L_O`` in every direction.

    Parameters
    ----------
    luminance : array_like
        Luminance towards the hole (cd/m^2), >= 0.
    pinhole_diameter, image_distance : array_like
        ``d``, ``S_I`` > 0 (m).
    field_angle : array_like
        ``phi`` (rad), ``|phi| < pi/2``.

    Examples
    --------
    >>> e0 = illuminance_on_axis(1.0, 1e-3, 0.05)
    >>> round(illuminance_off_axis(1.0, 1e-3, 0.05, np.pi / 3) / e0, 12)
    0.0625
    """
    phi, e_axis = _off_axis_inputs(luminance, pinhole_diameter, image_distance, field_angle)
    return result(e_axis * np.cos(phi) ** 4)


def illuminance_off_axis_as_printed(luminance_towards_hole, pinhole_diameter, image_distance, field_angle):
    """Notes eq. (9) as printed: ``E_I = pi d^2 L(phi) cos^3(phi) / (4 S_I^2)``.

    Off by a factor ``cos(phi)``: the projected area of the emitting object
    patch is missing from the flux (erratum E3). Paired with the notes'
    statement of Lambert's law as ``L(phi) = L_O cos(phi)`` (which is the
    law for *intensity*, not luminance) it gives the right eq. (10).

    Examples
    --------
    >>> e0 = illuminance_on_axis(1.0, 1e-3, 0.05)
    >>> round(illuminance_off_axis_as_printed(1.0, 1e-3, 0.05, np.pi / 3) / e0, 12)
    0.125
    """
    phi, e_axis = _off_axis_inputs(luminance_towards_hole, pinhole_diameter, image_distance, field_angle)
    return result(e_axis * np.cos(phi) ** 3)


def illuminance_exact(luminance, pinhole_diameter, image_distance, film_radius=0.0):
    """Exact film illuminance behind a circular hole facing a uniform scene.

    Every direction from the film point through the hole meets an object of
    constant luminance ``L`` (a Lambertian wall filling the view), and radiance
    is unchanged along rays, so ``E = pi L F`` with ``F`` the view factor of the
    hole's disk from the film point (:func:`imageform.optics.illuminance.
    disk_view_factor`). On axis this is ``pi L sin^2(alpha)``.

    Parameters
    ----------
    luminance : array_like
        ``L`` >= 0 (cd/m^2).
    pinhole_diameter, image_distance : array_like
        ``d``, ``S_I`` > 0 (m).
    film_radius : array_like, optional
        Distance of the film point from the axis (m).

    Examples
    --------
    >>> round(illuminance_exact(1.0, 2.0, 1.0) / np.pi, 12)
    0.5
    """
    return film_illuminance_exact(luminance, pinhole_diameter, image_distance, film_radius)
