"""
Tilted object and image planes: the Scheimpflug condition
=========================================================

The image of a tilted object plane through a thin lens, Example 4's
three-point construction, and the projective map between the two planes.

Frame: the notes' 3-D frame (:mod:`imageform.optics.imaging_3d`): origin at
the lens centre, *z* the optical axis, object space ``z < 0``. The
*meridional frame* is the world frame rotated about *z* so that the object
plane's normal has no *x* component (it lies in the *y-z* plane, with
``n_y >= 0``); the object, lens and image planes then meet in a line parallel to
*x* at height ``y_P`` (the hinge line).

Derivation. The thin-lens point map (eq. 20, corrected eq. 21) is a
projective transformation, so it maps planes to planes and lines to lines.
Every point of the hinge line lies in the lens plane (``z = 0``) where ``M =
1``, so it is its own image: the image plane contains the hinge line. It also
contains the image ``(0, 0, S_I)`` of the axial object point. Two conditions
fix the plane: the Scheimpflug condition. The map between the planes is a
homography, not a similarity (nor, in general, an affine map).

References
----------
:cite:`Notes` Optics notes, "Parallel and Tilted Object and Image Planes" and
Example 4, eqs. (23a)-(26c). Errata E9-E12 in ``docs/errata.md``.

:cite:`Scheimpflug1904` T. Scheimpflug, GB patent 1196 (1904).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import imaging_3d, thin_lens
from ._validation import check, finite, nonzero, result, vectors

__all__ = [
    "plane_normal_from_points",
    "meridional_rotation",
    "meridional_angle_as_printed",
    "rotation_as_printed",
    "hinge_height",
    "axial_object_depth",
    "axial_object_depth_as_printed",
    "ScheimpflugSolution",
    "scheimpflug_from_points",
    "scheimpflug_image_plane",
    "image_plane_tilt",
    "tilted_plane_homography",
    "apply_homography",
    "tilted_plane_map_as_printed",
]


def plane_normal_from_points(a, b, c):
    """Normal of the plane through three points, eq. (23a).

    ``N_O = A x B + B x C + C x A``, which equals ``(B - A) x (C - A)`` (not
    normalised). Collinear points raise.

    Examples
    --------
    >>> plane_normal_from_points([0, 0, -1], [1, 0, -1], [0, 1, -1]).tolist()
    [0.0, 0.0, 1.0]
    """
    a = vectors(a, "a", 3)
    b = vectors(b, "b", 3)
    c = vectors(c, "c", 3)
    normal = np.cross(a, b) + np.cross(b, c) + np.cross(c, a)
    length = np.linalg.norm(normal, axis=-1)
    scale = np.maximum(np.linalg.norm(b - a, axis=-1) * np.linalg.norm(c - a, axis=-1), np.finfo(float).tiny)
    check(length, length > 1e-12 * scale, "a, b, c", "three points that are not collinear")
    return normal


def meridional_rotation(normal):
    """Rotation about *z* that puts ``normal`` in the *y-z* plane with ``n_y >= 0``.

    ``R_z(pi/2 - theta_z)`` with ``theta_z = atan2(n_y, n_x)``. The printed eq.
    (23c), ``R_z(-theta_z)``, puts the normal along *x* instead, after which the
    ``y . N_O`` of eqs. (25a) and (25e) is zero (erratum E9). A normal along
    the axis (planes parallel to the lens) gives the identity.

    Returns
    -------
    ndarray
        3x3 ``meridional_from_world``.

    Examples
    --------
    >>> r = meridional_rotation([1.0, 0.0, 1.0])
    >>> np.round(r @ [1.0, 0.0, 1.0], 12).tolist()
    [0.0, 1.0, 1.0]
    """
    n = vectors(normal, "normal", 3)
    if n.ndim != 1:
        raise ValueError(f"normal has shape {n.shape}: must be a single 3-vector")
    if np.hypot(n[0], n[1]) <= 1e-15 * np.linalg.norm(n):
        return np.eye(3)
    beta = np.pi / 2 - np.arctan2(n[1], n[0])
    c, s = np.cos(beta), np.sin(beta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def meridional_angle_as_printed(normal):
    """Eq. (23b): ``theta_z = atan(N.y / N.x)``, four-quadrant, in ``[0, 2 pi)``.

    Examples
    --------
    >>> round(meridional_angle_as_printed([0.0, 1.0, 1.0]), 12)
    1.570796326795
    """
    n = vectors(normal, "normal", 3)
    return result(np.mod(np.arctan2(n[..., 1], n[..., 0]), 2 * np.pi))


def rotation_as_printed(theta_z):
    """Eq. (23c): ``R_z(-theta_z)`` (3x3 part of the printed 4x4 matrix).

    Examples
    --------
    >>> n = np.array([0.0, 1.0, 1.0])
    >>> np.round(rotation_as_printed(meridional_angle_as_printed(n)) @ n, 12).tolist()
    [1.0, 0.0, 1.0]
    """
    theta = float(finite(theta_z, "theta_z"))
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


def _plane_points(a, b, c):
    """The checked points ``A, B, C`` of an object plane (3-vectors, m) and its normal (eq. 23a)."""
    a, b, c = (vectors(p, name, 3) for p, name in ((a, "a"), (b, "b"), (c, "c")))
    return a, b, c, plane_normal_from_points(a, b, c)


def hinge_height(a, b, c):
    """Height ``y_P`` of the hinge line in the meridional frame, eq. (25a).

    ``y_P = A . (B x C) / (y . N_O)`` with the corrected rotation; ``inf`` when
    the object plane is parallel to the lens (no hinge line).

    Examples
    --------
    >>> round(hinge_height([0, 0, -1], [1, 0, -1], [0, 1, -2]), 12)
    -1.0
    """
    a, b, c, normal = _plane_points(a, b, c)
    rotation = meridional_rotation(normal)
    n_m = rotation @ normal
    volume = float(np.dot(a, np.cross(b, c)))  # = A . N_O, invariant under the rotation
    if n_m[1] <= 1e-15 * np.linalg.norm(n_m):
        return np.inf
    return float(volume / n_m[1])


def axial_object_depth(a, b, c):
    """Depth ``z_O`` where the object plane meets the axis (corrected eq. 25e, E10).

    The axial point ``(0, 0, z)`` lies in the plane when ``z N_z = A . N_O``, so
    ``z_O = A . N_O / (z . N_O)``; the object distance is ``S_O = -z_O``.

    Examples
    --------
    >>> round(axial_object_depth([0, 0, -1], [1, 0, -1], [0, 1, -2]), 12)
    -1.0
    """
    a, b, c, normal = _plane_points(a, b, c)
    check(normal[2], abs(normal[2]) > 1e-15 * np.linalg.norm(normal), "a, b, c",
          "points of a plane that crosses the optical axis (not containing it)")
    return float(np.dot(a, normal) / normal[2])


def axial_object_depth_as_printed(a, b, c):
    """Eq. (25e) as printed: ``S_O = A . N_O / (y . N_O)`` (E10: should be ``z . N_O``).

    Evaluated in the meridional frame of the corrected rotation (with the
    printed rotation ``y . N_O`` is zero). For a plane through ``(0, 0, -1)`` with
    hinge at ``y = -1`` this returns the hinge height, not the axial depth.

    Examples
    --------
    >>> round(axial_object_depth_as_printed([0, 0, -1], [1, 0, -1], [0, 1, -2]), 12)
    -1.0
    """
    return hinge_height(a, b, c)


@dataclass(frozen=True)
class ScheimpflugSolution:
    """The sharply imaged plane of a tilted object plane (all lengths in m).

    Attributes
    ----------
    focal_length : float
        ``f`` of the thin lens.
    object_normal : ndarray
        Unit normal of the object plane (world frame), oriented ``n_z > 0``.
    meridional_from_world : ndarray
        3x3 rotation about *z* into the meridional frame.
    hinge_height : float
        ``y_P`` (meridional frame), ``inf`` for planes parallel to the lens.
    object_distance : float
        ``S_O = -z_O`` of the axial object point.
    image_distance : float
        ``S_I``, from the lens equation.
    image_normal : ndarray
        Unit normal of the image plane (world frame), ``n_z > 0``.
    object_tilt, image_tilt : float
        Angles (rad) of the object and image planes to the lens plane.
    """

    focal_length: float
    object_normal: np.ndarray
    meridional_from_world: np.ndarray
    hinge_height: float
    object_distance: float
    image_distance: float
    image_normal: np.ndarray
    object_tilt: float
    image_tilt: float

    @property
    def object_point(self) -> np.ndarray:
        """Axial object point ``(0, 0, -S_O)``."""
        return np.array([0.0, 0.0, -self.object_distance])

    @property
    def image_point(self) -> np.ndarray:
        """Axial image point ``(0, 0, S_I)``, eq. (25d)."""
        return np.array([0.0, 0.0, self.image_distance])


def _unit(v):
    v = np.asarray(v, dtype=float)
    v = v / np.linalg.norm(v)
    return -v if v[2] < 0 else v


def scheimpflug_image_plane(focal_length, plane_point, plane_normal):
    """Image plane of the object plane through ``plane_point`` with ``plane_normal``.

    Builds the meridional frame (corrected eq. 23c), the hinge line (eq. 25a),
    the axial conjugates (corrected eq. 25e and eq. 15) and the image plane
    through the hinge line and ``(0, 0, S_I)``: in the meridional frame its
    normal is ``(0, S_I, y_P)`` normalised.

    Parameters
    ----------
    focal_length : float
        ``f`` > 0 (m).
    plane_point : array_like
        Any point of the object plane (m), world frame.
    plane_normal : array_like
        Its normal (any length, either orientation).

    Returns
    -------
    ScheimpflugSolution

    Examples
    --------
    >>> sol = scheimpflug_image_plane(0.05, [0, 0, -0.55], [0, 1, 1])
    >>> round(sol.image_distance, 12), round(float(np.degrees(sol.image_tilt)), 4)
    (0.055, 5.7106)
    """
    f = float(nonzero(focal_length, "focal_length"))
    point = vectors(plane_point, "plane_point", 3)
    normal = vectors(plane_normal, "plane_normal", 3)
    length = np.linalg.norm(normal)
    check(np.asarray(length), np.asarray(length > 0), "plane_normal", "a non-zero vector")
    normal = _unit(normal)
    check(np.asarray(normal[2]), np.asarray(normal[2] > 1e-12), "plane_normal",
          "not perpendicular to the optical axis (the plane must cross the axis)")
    z_o = float(np.dot(point, normal) / normal[2])
    check(np.asarray(z_o), np.asarray(z_o < 0), "plane_point",
          "on a plane that crosses the axis in object space (z < 0)")
    s_o = -z_o
    s_i = float(thin_lens.image_distance(f, s_o, allow_infinite=False))
    rotation = meridional_rotation(normal)
    n_m = rotation @ normal
    if n_m[1] <= 1e-15:
        y_p = np.inf
        image_normal_m = np.array([0.0, 0.0, 1.0])
    else:
        y_p = float(np.dot(point, normal) / n_m[1])  # eq. (25a): y_P (y . N) = A . N
        image_normal_m = _unit(np.array([0.0, s_i, y_p]))
    image_normal = rotation.T @ image_normal_m
    return ScheimpflugSolution(
        focal_length=f,
        object_normal=normal,
        meridional_from_world=rotation,
        hinge_height=y_p,
        object_distance=s_o,
        image_distance=s_i,
        image_normal=image_normal,
        object_tilt=float(np.arccos(np.clip(normal[2], -1.0, 1.0))),
        image_tilt=float(np.arccos(np.clip(image_normal[2], -1.0, 1.0))),
    )


def scheimpflug_from_points(focal_length, a, b, c):
    """Example 4: the sharp image plane for three object points ``A, B, C``.

    Examples
    --------
    >>> sol = scheimpflug_from_points(0.05, [0, 0, -0.55], [0.1, 0, -0.55], [0, 0.1, -0.45])
    >>> round(sol.hinge_height, 12)  # meridional frame: rotated 180 deg about z here
    -0.55
    """
    normal = plane_normal_from_points(a, b, c)
    return scheimpflug_image_plane(focal_length, a, normal)


def image_plane_tilt(object_distance, image_distance, object_tilt):
    """Tilt of the image plane: ``tan(theta_I) = (S_I / S_O) tan(theta_O)``.

    Both planes contain the hinge line at ``y_P = S_O / tan(theta_O)`` (object
    plane through ``(0, 0, -S_O)``) and the image plane passes through ``(0, 0,
    S_I)``, so ``tan(theta_I) = S_I / y_P``.

    Parameters
    ----------
    object_distance, image_distance : array_like
        ``S_O``, ``S_I`` > 0 (m).
    object_tilt : array_like
        ``theta_O`` (rad), ``|theta_O| < pi/2``.

    Examples
    --------
    >>> round(float(np.degrees(image_plane_tilt(0.55, 0.055, np.pi / 4))), 4)
    5.7106
    """
    s_o = finite(object_distance, "object_distance")
    check(s_o, s_o > 0, "object_distance", "> 0")
    s_i = finite(image_distance, "image_distance")
    check(s_i, s_i > 0, "image_distance", "> 0")
    theta = finite(object_tilt, "object_tilt")
    check(theta, np.abs(theta) < np.pi / 2, "object_tilt", "in (-pi/2, pi/2) rad")
    return result(np.arctan(s_i / s_o * np.tan(theta)))


def _plane_frame(origin, normal, rotation):
    """4x4 ``world_from_plane``: x along meridional x, y in-plane with meridional y >= 0."""
    e_x = rotation.T @ np.array([1.0, 0.0, 0.0])
    e_y = np.cross(normal, e_x)
    if (rotation @ e_y)[1] < 0:
        e_y = -e_y
    frame = np.eye(4)
    frame[:3, 0] = e_x
    frame[:3, 1] = e_y
    frame[:3, 2] = np.cross(e_x, e_y)
    frame[:3, 3] = origin
    return frame


def tilted_plane_homography(solution: ScheimpflugSolution):
    """3x3 homography ``H`` with ``(u, v, 1) ~ H (s, t, 1)`` between the planes.

    ``(s, t)``: object-plane coordinates, origin at the axial object point,
    ``s`` along the hinge direction (meridional *x*), ``t`` in the plane with
    increasing meridional *y*. ``(u, v)``: image-plane coordinates likewise,
    origin at ``(0, 0, S_I)``. Built as ``image_from_world T world_from_object``
    with the corrected ``T`` of eq. (22b); the correct counterpart of eq. (26c).

    Examples
    --------
    >>> sol = scheimpflug_image_plane(0.05, [0, 0, -0.55], [0, 0, 1])
    >>> np.round(tilted_plane_homography(sol) / tilted_plane_homography(sol)[2, 2], 12).__add__(0.0).tolist()
    [[-0.1, 0.0, 0.0], [0.0, -0.1, 0.0], [0.0, 0.0, 1.0]]
    """
    world_from_object = _plane_frame(solution.object_point, solution.object_normal, solution.meridional_from_world)
    world_from_image = _plane_frame(solution.image_point, solution.image_normal, solution.meridional_from_world)
    full = np.linalg.inv(world_from_image) @ imaging_3d.point_map_matrix(solution.focal_length) @ world_from_object
    return full[np.ix_([0, 1, 3], [0, 1, 3])]


def apply_homography(homography, points):
    """Apply a 3x3 homography to ``(..., 2)`` points.

    Examples
    --------
    >>> apply_homography(np.diag([2.0, 2.0, 1.0]), [1.0, 3.0]).tolist()
    [2.0, 6.0]
    """
    h = finite(homography, "homography")
    if h.shape != (3, 3):
        raise ValueError(f"homography has shape {h.shape}: must be 3x3")
    p = vectors(points, "points", 2)
    q = np.concatenate([p, np.ones(p.shape[:-1] + (1,))], axis=-1) @ h.T
    check(q[..., 2], q[..., 2] != 0, "points", "not mapped to infinity")
    return q[..., :2] / q[..., 2:]


def tilted_plane_map_as_printed(focal_length, hinge_height, object_distance, image_distance, s, t):
    """Eqs. (26a)-(26c) as printed: ``P_I = T_I T T_O P_O`` with ``P_O = (s, t, 0, 1)``.

    ``T_O = R_x(atan(y_P / S_O)) S_z(S_O)``, ``T_I = S_z(-S_I) R_x(atan(-y_P / S_I))``
    with the printed matrices, and ``T`` the printed eq. (22b). Returns the
    dehomogenised 3-vector ``(u, v, w)``; on the image plane ``w`` would be 0.
    E11: ``T_O`` rotates about the lens centre after translating, so its image
    is not the object plane (it misses the axial point), and ``w != 0``.

    Examples
    --------
    >>> p = tilted_plane_map_as_printed(0.05, 0.55, 0.55, 0.055, 0.0, 0.0)
    >>> bool(abs(p[2]) > 1e-3)
    True
    """
    f = float(nonzero(focal_length, "focal_length"))
    y_p = float(finite(hinge_height, "hinge_height"))
    s_o = float(finite(object_distance, "object_distance"))
    s_i = float(finite(image_distance, "image_distance"))
    rho_o = np.hypot(y_p, s_o)
    rho_i = np.hypot(y_p, s_i)
    t_o = np.array([[1, 0, 0, 0], [0, s_o / rho_o, -y_p / rho_o, 0], [0, y_p / rho_o, s_o / rho_o, 0],
                    [0, 0, 0, 1]]) @ \
        np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, s_o], [0, 0, 0, 1]])
    t_i = np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, -s_i], [0, 0, 0, 1]]) @ \
        np.array([[1, 0, 0, 0], [0, -s_i / rho_i, y_p / rho_i, 0], [0, -y_p / rho_i, -s_i / rho_i, 0], [0, 0, 0, 1]])
    p = t_i @ imaging_3d.point_map_matrix_as_printed(f) @ t_o @ np.array([float(s), float(t), 0.0, 1.0])
    return p[:3] / p[3]
