"""
Three-dimensional imaging by a thin lens
========================================

The point-to-point map from object space to image space and its
homogeneous 4x4 matrix.

Frame (the notes' own, section "Three Dimensional Objects and Images"):
cartesian, origin at the centre of the principal plane, *z* along the optical
axis, **object space z < 0**, image space z > 0. Points are arrays with a
trailing axis of length 3.

Derivation. The chief ray through the lens centre is undeviated (eq. 11 with
``r = 0``), so an image point lies on the line through the origin and its
object point: ``P_I = M(z) P_O``. Its depth follows from the lens equation
with ``S_O = -z`` and ``S_I = z_I``: ``1/f = -1/z + 1/z_I``, hence
``z_I = f z / (f + z)`` and ``M(z) = f / (f + z)``. In homogeneous
coordinates ``P_I ~ T P_O`` with ``w = 1 + z/f``.

The printed eq. (21), ``M = f/(z - f)``, and eq. (22b) (``w = z/f - 1``) hold
only if object-space *z* is counted positive towards the object; in the
stated frame they image an object at ``z = -S_O`` to ``f S_O / (S_O + f)``,
not to ``S_I`` (erratum E8). The correct ``T`` is not its own inverse.

References
----------
:cite:`Notes` Optics notes, eqs. (20)-(22).
"""

from __future__ import annotations

import numpy as np

from ._validation import check, finite, nonzero, result, vectors

__all__ = [
    "point_magnification",
    "point_magnification_as_printed",
    "image_point",
    "object_point",
    "point_map_matrix",
    "inverse_point_map_matrix",
    "point_map_matrix_as_printed",
    "apply_homogeneous",
    "chief_ray_intersection",
    "disk_image_axes",
]


def _points(value, name):
    return vectors(value, name, 3)


def point_magnification(focal_length, z):
    """Magnification ``M(z) = f / (f + z)`` of a point at depth ``z`` (corrected eq. 21, E8).

    Parameters
    ----------
    focal_length : array_like
        ``f`` != 0 (m).
    z : array_like
        Object depth (m), negative in object space; ``z = -f`` (front focal
        plane, image at infinity) raises.

    Examples
    --------
    >>> round(point_magnification(0.05, -0.55), 12)
    -0.1
    """
    f = nonzero(focal_length, "focal_length")
    z = finite(z, "z")
    check(z, f + z != 0, "z", "!= -focal_length (a point in the front focal plane is imaged at infinity)")
    return result(f / (f + z))


def point_magnification_as_printed(focal_length, z):
    """Eq. (21) as printed: ``M = f / (z - f)`` (E8).

    Examples
    --------
    >>> round(point_magnification_as_printed(0.05, -0.55), 12)
    -0.083333333333
    """
    f = nonzero(focal_length, "focal_length")
    z = finite(z, "z")
    check(z, z - f != 0, "z", "!= focal_length")
    return result(f / (z - f))


def image_point(focal_length, object_point):
    """Sharp image ``P_I = M(z) P_O`` of an object point (eq. 20b, corrected M).

    Parameters
    ----------
    focal_length : array_like
        ``f`` != 0 (m).
    object_point : array_like
        ``(..., 3)`` points (m), ``z < 0`` for real objects.

    Examples
    --------
    >>> np.round(image_point(0.05, [0.01, 0.02, -0.55]), 12).tolist()
    [-0.001, -0.002, 0.055]
    """
    p = _points(object_point, "object_point")
    m = np.asarray(point_magnification(focal_length, p[..., 2]))
    return m[..., None] * p


def object_point(focal_length, image_point):
    """Inverse map: ``P_O = P_I f / (f - z_I)``.

    Examples
    --------
    >>> np.round(object_point(0.05, [-0.001, -0.002, 0.055]), 12).tolist()
    [0.01, 0.02, -0.55]
    """
    f = nonzero(focal_length, "focal_length")
    p = _points(image_point, "image_point")
    check(p[..., 2], f - p[..., 2] != 0, "image_point z",
          "!= focal_length (a point in the rear focal plane comes from infinity)")
    return (f / (f - p[..., 2]))[..., None] * p


def point_map_matrix(focal_length):
    """Homogeneous matrix ``T`` with ``P_I ~ T P_O`` (corrected eq. 22b, E8).

    ``T = [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,1/f,1]]``.

    Examples
    --------
    >>> point_map_matrix(0.5)[3].tolist()
    [0.0, 0.0, 2.0, 1.0]
    """
    f = float(nonzero(focal_length, "focal_length"))
    matrix = np.eye(4)
    matrix[3, 2] = 1.0 / f
    return matrix


def inverse_point_map_matrix(focal_length):
    """``T^-1 = [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,-1/f,1]]``.

    Examples
    --------
    >>> bool(np.allclose(inverse_point_map_matrix(0.5) @ point_map_matrix(0.5), np.eye(4)))
    True
    """
    f = float(nonzero(focal_length, "focal_length"))
    matrix = np.eye(4)
    matrix[3, 2] = -1.0 / f
    return matrix


def point_map_matrix_as_printed(focal_length):
    """Eq. (22b) as printed: ``[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,1/f,-1]]`` (an involution).

    Examples
    --------
    >>> t = point_map_matrix_as_printed(0.5)
    >>> bool(np.allclose(t @ t, np.eye(4)))
    True
    """
    matrix = point_map_matrix(focal_length)
    matrix[3, 3] = -1.0
    return matrix


def apply_homogeneous(matrix, points):
    """Apply a 4x4 projective matrix to ``(..., 3)`` points and dehomogenise.

    Examples
    --------
    >>> np.round(apply_homogeneous(point_map_matrix(0.05), [0.01, 0.02, -0.55]), 12).tolist()
    [-0.001, -0.002, 0.055]
    """
    m = finite(matrix, "matrix")
    if m.shape != (4, 4):
        raise ValueError(f"matrix has shape {m.shape}: must be a 4x4 array")
    p = _points(points, "points")
    homogeneous = np.concatenate([p, np.ones(p.shape[:-1] + (1,))], axis=-1) @ m.T
    w = homogeneous[..., 3:]
    check(w, w != 0, "points", "not mapped to infinity (w != 0)")
    return homogeneous[..., :3] / w


def chief_ray_intersection(points, plane_point, plane_normal):
    """Where the chief rays of ``points`` (through the lens centre at the origin) meet a plane.

    The chief ray is undeviated (eq. 11 with ``r = 0``), so a point ``P`` images
    along the line ``t P``; the plane ``n . (Q - C) = 0`` is met at
    ``t = (n . C) / (n . P)``. Frame-agnostic (any frame with the lens centre at
    the origin); the sharp image of a point lies on this line wherever the film is.

    Parameters
    ----------
    points : array_like
        ``(..., 3)`` object points (m).
    plane_point, plane_normal : array_like
        A point of the plane and its normal (m).

    Returns
    -------
    ndarray
        ``(..., 3)`` intersection points (m).

    Examples
    --------
    >>> np.round(chief_ray_intersection([0.1, 0.0, -1.0], [0, 0, 0.05], [0, 0, 1]), 12).tolist()
    [-0.005, -0.0, 0.05]
    """
    p = vectors(points, "points", 3)
    c = vectors(plane_point, "plane_point", 3)
    n = vectors(plane_normal, "plane_normal", 3)
    denominator = p @ n
    check(denominator, denominator != 0, "points", "not parallel to the plane (chief ray never meets it)")
    t = (c @ n) / denominator
    return t[..., None] * p


def disk_image_axes(radius, image_distance, object_distance, field_angle):
    """Full axes (tangential, radial) of the chief-ray image of a small disk facing the lens (m).

    A disk of radius ``r`` at depth ``S_O``, seen at field angle ``phi`` (distance
    ``S_O / cos(phi)``, angular radius ``rho = r cos(phi) / S_O``), lands on a film
    parallel to the lens at ``S_I``: an angular offset maps to ``(S_I / cos(phi))``
    tangentially and ``(S_I / cos^2(phi))`` radially, so the axes are
    ``2 r S_I / S_O`` and ``2 r S_I / (S_O cos(phi))``. First order in ``rho``.

    Examples
    --------
    >>> [round(x * 1e3, 6) for x in disk_image_axes(1e-3, 0.05, 1.0, 0.0)]
    [0.1, 0.1]
    """
    r = finite(radius, "radius")
    s_i = finite(image_distance, "image_distance")
    s_o = finite(object_distance, "object_distance")
    check(s_o, s_o > 0, "object_distance", "> 0")
    phi = finite(field_angle, "field_angle")
    check(phi, np.abs(phi) < np.pi / 2, "field_angle", "in (-pi/2, pi/2) rad")
    tangential = 2 * r * s_i / s_o
    return result(tangential), result(tangential / np.cos(phi))
