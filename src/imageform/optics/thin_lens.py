"""
Thin lens
=========

Refraction of rays, the lens equation in both directions, magnification,
focal-plane geometry and f-numbers of an ideal thin lens.

Conventions (``docs/conventions.md``): the lens's principal plane is ``z = 0``;
object space is ``z < 0``, image space ``z > 0``. The object distance ``S_O``
is positive for a real object in front of the lens, the image distance
``S_I`` positive for a real image behind it; ``M = -S_I / S_O``. A ray is
``r(z) = A + B z`` (height ``A`` at the lens, slope ``B``). Focal lengths are
positive for converging lenses.

Infinite conjugates are explicit: ``object_distance = inf`` gives
``S_I = f`` and ``M = 0``; an object in the focal plane gives ``S_I = inf``
(parallel rays), not a division error. Functions that need a finite image
raise ``ValueError`` instead.

**F-numbers.** imageform uses the standard ``f_number = f / D`` everywhere. The
notes call ``N = D / f`` the "F number"; :func:`notes_f_number` and
:func:`f_number_from_notes` are the one place where the two meet.

References
----------
:cite:`Notes` Optics notes, "Thin Lens Optics", eqs. (11)-(16), Examples 1-2.
"""

from __future__ import annotations

import numpy as np

from . import ray_transfer
from ._validation import as_float_array, check, finite, nonzero, positive, result

__all__ = [
    "refract",
    "focal_plane_radius",
    "image_distance",
    "object_distance",
    "magnification",
    "magnification_as_printed",
    "magnification_from_image_distance",
    "image_distance_for_magnification",
    "object_distance_for_magnification",
    "aperture_diameter",
    "f_number",
    "notes_f_number",
    "f_number_from_notes",
]


def refract(height, slope, focal_length):
    """Slope of a ray after an ideal thin lens.

    Notes eqs. (11) and (13): the ray is continuous at the lens (``A_I = A_O``)
    and its slope changes by ``Delta r' = -r / f``, so ``B_I = B_O - A_O / f``.
    Linear in the ray, so it applies per component to skew rays: pass ``(x,
    y)`` heights and slopes as arrays with a trailing axis of length 2.

    Parameters
    ----------
    height : array_like
        Ray height ``A_O`` at the lens (m).
    slope : array_like
        Incoming slope ``B_O`` (dimensionless).
    focal_length : array_like
        ``f`` != 0 (m).

    Returns
    -------
    float or ndarray
        Outgoing slope ``B_I``.

    Examples
    --------
    >>> round(refract(0.01, 0.0, 0.05), 12)
    -0.2
    >>> np.round(refract([0.01, -0.02], [0.1, 0.1], 0.1), 12).tolist()
    [0.0, 0.3]
    """
    a = finite(height, "height")
    b = finite(slope, "slope")
    f = nonzero(focal_length, "focal_length")
    return result(ray_transfer.refract(a, b, 1.0 / f)[1])            # the one refraction of the paraxial engine


def focal_plane_radius(focal_length, field_angle):
    """Where parallel rays at angle ``phi`` meet the focal plane: ``r = f tan(phi)``.

    Notes Example 1 (the undeviated central ray reaches ``z = f`` at ``f
    tan(phi)``; every other ray of the bundle is that ray plus a principal
    ray through the focus, which adds nothing at ``z = f``).

    Parameters
    ----------
    focal_length : array_like
        ``f`` != 0 (m).
    field_angle : array_like
        ``phi`` (rad), ``|phi| < pi/2``.

    Examples
    --------
    >>> round(focal_plane_radius(0.05, np.pi / 4), 12)
    0.05
    """
    f = nonzero(focal_length, "focal_length")
    phi = finite(field_angle, "field_angle")
    check(phi, np.abs(phi) < np.pi / 2, "field_angle", "in (-pi/2, pi/2) rad")
    return result(f * np.tan(phi))


def _conjugate(focal_length, distance, name, allow_infinite):
    """``1 / (1/f - 1/s)``: the lens equation solved for the other conjugate."""
    f = nonzero(focal_length, "focal_length")
    s = as_float_array(distance, name)
    check(s, s != 0, name, "non-zero (+-inf allowed: an infinite conjugate)")
    inverse = 1.0 / f - 1.0 / s  # 1/inf == 0 exactly: the infinite conjugate needs no special case
    if not allow_infinite:
        check(s, inverse != 0, name,
              f"!= focal_length ({float(np.max(f))!r} m) when a finite conjugate is required "
              "(an object in the focal plane is imaged at infinity)")
    with np.errstate(divide="ignore"):
        other = 1.0 / inverse
    # 1/(+0.0) = +inf; an exact focal-plane object yields +inf (rays leave parallel).
    return result(np.where(inverse == 0, np.inf, other))


def image_distance(focal_length, object_distance, *, allow_infinite=True):
    """Image distance from the lens equation, Notes eq. (15): ``1/f = 1/S_O + 1/S_I``.

    Parameters
    ----------
    focal_length : array_like
        ``f`` != 0 (m).
    object_distance : array_like
        ``S_O`` != 0 (m); ``+inf`` for an object at infinity; negative for a
        virtual object (converging light from an earlier element).
    allow_infinite : bool, optional
        If False, an object in the focal plane (image at infinity) raises
        ``ValueError``.

    Returns
    -------
    float or ndarray
        ``S_I`` (m): positive real image, negative virtual image, ``inf`` for an
        object in the focal plane.

    Examples
    --------
    >>> round(image_distance(0.025, 0.1), 6)  # Example 2
    0.033333
    >>> image_distance(0.025, float("inf"))
    0.025
    >>> image_distance(0.025, 0.025)
    inf
    """
    return _conjugate(focal_length, object_distance, "object_distance", allow_infinite)


def object_distance(focal_length, image_distance, *, allow_infinite=True):
    """Object distance in focus for a film at ``S_I``: Notes eq. (15) solved for ``S_O``.

    The lens equation is symmetric in ``S_O`` and ``S_I`` (object and image are
    interchangeable), so this is :func:`image_distance` with the roles swapped.

    Examples
    --------
    >>> round(object_distance(0.05, 0.055), 9)
    0.55
    >>> object_distance(0.05, 0.05)
    inf
    """
    return _conjugate(focal_length, image_distance, "image_distance", allow_infinite)


def magnification(focal_length, object_distance):
    """Linear magnification ``M = -S_I / S_O = f / (f - S_O)``.

    Notes eq. (14) prints ``M = f / (S_O - f) = (S_I - f) / f``, which has the
    wrong sign for the notes' own convention ``M = -S_I/S_O`` of eq. (4) and of
    Example 2 (``M = -0.33``); see ``docs/errata.md``, E4, and
    :func:`magnification_as_printed`.

    Parameters
    ----------
    focal_length : array_like
        ``f`` != 0 (m).
    object_distance : array_like
        ``S_O`` != 0 (m), ``+inf`` allowed (``M = 0``); ``S_O = f`` raises
        (the image is at infinity and M is unbounded).

    Examples
    --------
    >>> round(magnification(0.025, 0.1), 6)
    -0.333333
    >>> magnification(0.025, float("inf"))
    -0.0
    """
    f = nonzero(focal_length, "focal_length")
    s_o = as_float_array(object_distance, "object_distance")
    check(s_o, s_o != 0, "object_distance", "non-zero (+-inf allowed)")
    check(s_o, s_o != f, "object_distance",
          "!= focal_length (an object in the focal plane has unbounded magnification)")
    # f/(f - S_O) written as (f/S_O)/(f/S_O - 1) so that S_O = inf gives -0.0 exactly.
    ratio = f / s_o
    return result(ratio / (ratio - 1.0))


def magnification_as_printed(focal_length, object_distance):
    """Notes eq. (14) as printed: ``M = f / (S_O - f)`` (sign erratum E4).

    Examples
    --------
    >>> round(magnification_as_printed(0.025, 0.1), 6)
    0.333333
    """
    return result(-np.asarray(magnification(focal_length, object_distance)))


def magnification_from_image_distance(focal_length, image_distance):
    """``M = (f - S_I) / f`` (the second form of eq. (14), sign corrected, E4).

    Examples
    --------
    >>> round(magnification_from_image_distance(0.05, 0.055), 12)
    -0.1
    """
    f = nonzero(focal_length, "focal_length")
    s_i = finite(image_distance, "image_distance")
    return result((f - s_i) / f)


def image_distance_for_magnification(focal_length, magnification):
    """``S_I = f (1 - M)`` (from ``M = (f - S_I)/f``).

    Examples
    --------
    >>> round(image_distance_for_magnification(0.05, -0.1), 12)
    0.055
    """
    f = nonzero(focal_length, "focal_length")
    m = finite(magnification, "magnification")
    return result(f * (1.0 - m))


def object_distance_for_magnification(focal_length, magnification):
    """``S_O = f (M - 1) / M`` (Example 3's ``f((M-1)/M)``); ``M = 0`` gives ``inf``.

    Examples
    --------
    >>> round(object_distance_for_magnification(0.05, -0.1), 12)
    0.55
    """
    f = nonzero(focal_length, "focal_length")
    m = finite(magnification, "magnification")
    with np.errstate(divide="ignore"):
        s_o = f * (m - 1.0) / m
    return result(np.where(m == 0, np.inf, s_o))


def aperture_diameter(focal_length, f_number):
    """Aperture diameter ``D = f / F`` from the standard f-number ``F``.

    Parameters
    ----------
    focal_length : array_like
        ``f`` > 0 (m).
    f_number : array_like
        Standard f-number ``F`` > 0 (f/2.8 -> 2.8).

    Examples
    --------
    >>> round(aperture_diameter(0.05, 2.8) * 1e3, 3)
    17.857
    """
    f = positive(focal_length, "focal_length")
    f_no = positive(f_number, "f_number")
    return result(f / f_no)


def f_number(focal_length, aperture_diameter):
    """Standard f-number ``F = f / D``.

    Examples
    --------
    >>> round(f_number(0.05, 0.05 / 2.8), 12)
    2.8
    """
    f = positive(focal_length, "focal_length")
    d = positive(aperture_diameter, "aperture_diameter")
    return result(f / d)


def notes_f_number(f_number):
    """The notes' "F number" ``N = D / f = 1 / F`` (eq. 16) from the standard ``F``.

    This and :func:`f_number_from_notes` are the only places where the notes'
    inverse convention is handled.

    Examples
    --------
    >>> round(notes_f_number(5.6), 3)  # "f/5.6 has F number N = 1/5.6 = 0.179"
    0.179
    """
    return result(1.0 / positive(f_number, "f_number"))


def f_number_from_notes(notes_n):
    """Standard f-number ``F = 1 / N`` from the notes' ``N = D / f``.

    Examples
    --------
    >>> round(f_number_from_notes(1 / 2.8), 12)
    2.8
    """
    return result(1.0 / positive(notes_n, "notes_n"))
