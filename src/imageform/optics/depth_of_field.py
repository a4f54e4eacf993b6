"""
Depth of field of a thin lens
=============================

Blur circle of an object off the focused plane, the object-distance band in
which the blur stays below a circle of confusion ``C`` (approximate and
exact), and the hyperfocal distance.

Conventions as in :mod:`imageform.optics.thin_lens`: the film is at ``S_I``
(conjugate to the focused object distance ``S_O``); a point at ``S_O'`` is
imaged at ``S_I'``. ``D`` is the aperture diameter; the standard f-number is
``F = f / D``. ``side = -1`` denotes the near limit (object too close,
``S_I' > S_I``), ``side = +1`` the far limit.

Geometry used throughout (exact in geometric optics): the rays from an axial
point fill a cone with base ``D`` at the lens and apex at ``S_I'``, so on the
film its diameter is ``C = D |1 - S_I / S_I'|`` (notes eq. 17 before
combination). Then ``S_I = S_I' (1 - C/D)`` for the near limit and
``S_I' (1 + C/D)`` for the far limit.

References
----------
:cite:`Notes` Optics notes, "Thin Lens Depth of Field", eqs. (17)-(19),
Example 3. Errata E5-E7 in ``docs/errata.md``.
"""

from __future__ import annotations

import math

import numpy as np

from . import thin_lens
from ._validation import as_float_array, check, positive, result

__all__ = [
    "blur_circle_diameter",
    "depth_of_focus",
    "blur_spot_rms_diameter",
    "defocus_blur_diameter",
    "image_distance_at_blur_limit",
    "image_distance_at_blur_limit_as_printed",
    "object_distance_tolerance",
    "object_distance_tolerance_as_printed",
    "depth_of_field_limits_approximate",
    "depth_of_field_limits_exact",
    "depth_of_field_limit_as_printed",
    "depth_of_field",
    "hyperfocal_distance",
]


def _side(side):
    s = as_float_array(side, "side")
    return check(s, (s == -1) | (s == 1), "side", "-1 (near limit) or +1 (far limit)")


def _positive_or_infinite(value, name):
    array = as_float_array(value, name)
    return check(array, array > 0, name, "> 0 (+inf allowed)")


def blur_circle_diameter(aperture_diameter, film_distance, point_image_distance):
    """Diameter of the blur circle on the film of a point imaged at ``S_I'``.

    Similar triangles (notes, the two forms above eq. 17):
    ``C = D |S_I' - S_I| / S_I' = D |1 - S_I / S_I'|``. ``S_I' = inf`` (a point in
    the front focal plane) gives ``C = D``; a negative ``S_I'`` (virtual image of
    a point inside the focal length) gives ``D (1 + S_I / |S_I'|)``.

    Parameters
    ----------
    aperture_diameter : array_like
        ``D`` > 0 (m).
    film_distance : array_like
        ``S_I`` > 0 (m), lens to film.
    point_image_distance : array_like
        ``S_I'`` != 0 (m), where the point's rays converge; ``+-inf`` allowed.

    Returns
    -------
    float or ndarray
        ``C`` (m).

    Examples
    --------
    >>> round(blur_circle_diameter(0.02, 0.05, 0.1), 12)
    0.01
    >>> blur_circle_diameter(0.02, 0.05, float("inf"))
    0.02
    """
    d = positive(aperture_diameter, "aperture_diameter")
    s_i = positive(film_distance, "film_distance")
    s_ip = as_float_array(point_image_distance, "point_image_distance")
    check(s_ip, s_ip != 0, "point_image_distance", "non-zero (+-inf allowed)")
    return result(d * np.abs(1.0 - s_i / s_ip))


def blur_spot_rms_diameter(aperture_diameter, film_distance, point_image_distance):
    """Second-moment diameter of the defocus spot of an axial point, with the film's obliquity weighting.

    The blur circle (:func:`blur_circle_diameter`, diameter ``C``) is not lit
    uniformly: the film point at normalised radius ``rho`` of the spot receives
    the ray from the aperture point at the same ``rho``, inclined by ``theta``
    with ``tan(theta) = rho (D/2) / |S_I'|`` (it heads for the image point), and
    the film measures ``cos(th_x) cos(th_y) / r^2``, so the irradiance is
    ``proportional to cos^4(theta) = 1 / (1 + k rho^2)^2``, ``k = (D / 2 S_I')^2``.
    The uniform-disk-equivalent diameter ``sqrt(8 <r^2>)`` is then

        C sqrt( 2 (1 + k) / k^2 * (ln(1 + k) - k / (1 + k)) ),

    which tends to ``C`` as ``k -> 0`` (0.4 % less at f/2.8 and M = -0.1). This is
    the size :func:`imageform.measure.second_moment_diameter` measures.

    Parameters
    ----------
    aperture_diameter, film_distance, point_image_distance : array_like
        ``D``, ``S_I`` > 0 and ``S_I'`` != 0 (m), as in :func:`blur_circle_diameter`.

    Examples
    --------
    >>> c = blur_circle_diameter(0.02, 0.05, 0.1)
    >>> round(blur_spot_rms_diameter(0.02, 0.05, 0.1) / c, 5)
    0.99834
    """
    c = np.asarray(blur_circle_diameter(aperture_diameter, film_distance, point_image_distance))
    k = (np.asarray(aperture_diameter, float) / (2.0 * np.abs(np.asarray(point_image_distance, float)))) ** 2
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = 2.0 * (1.0 + k) / k**2 * (np.log1p(k) - k / (1.0 + k))
    # series for small k (cancellation): 1 - k/3 + k^2/6 ... from the expansion of the closed form
    ratio = np.where(k < 1e-4, 1.0 - k / 3.0 + k**2 / 6.0, ratio)
    return result(c * np.sqrt(ratio))


def defocus_blur_diameter(focal_length, aperture_diameter, focus_distance, object_distance):
    """Blur circle of an axial point at ``S_O'`` when the lens is focused at ``S_O``.

    The film sits at ``S_I = image_distance(f, S_O)``; the point is imaged at
    ``S_I' = image_distance(f, S_O')``; then :func:`blur_circle_diameter`.

    Parameters
    ----------
    focal_length : array_like
        ``f`` > 0 (m).
    aperture_diameter : array_like
        ``D`` > 0 (m).
    focus_distance : array_like
        ``S_O`` > ``f`` (m) (``+inf``: focused at infinity).
    object_distance : array_like
        ``S_O'`` > 0 (m), ``+inf`` allowed.

    Examples
    --------
    >>> round(defocus_blur_diameter(0.05, 0.05 / 2.8, 0.55, 0.55), 12)
    0.0
    """
    f = positive(focal_length, "focal_length")
    s_o = _positive_or_infinite(focus_distance, "focus_distance")
    check(s_o, s_o > f, "focus_distance", "> focal_length (a real image is needed on the film)")
    s_op = _positive_or_infinite(object_distance, "object_distance")
    film = thin_lens.image_distance(f, s_o)
    point = thin_lens.image_distance(f, s_op)
    return blur_circle_diameter(aperture_diameter, film, point)


def _blur_limit_inputs(film_distance, blur_diameter, aperture_diameter, side):
    """The checked inputs of eq. (17): ``(S_I, C, D, side)``."""
    return (positive(film_distance, "film_distance"), positive(blur_diameter, "blur_diameter"),
            positive(aperture_diameter, "aperture_diameter"), _side(side))


def image_distance_at_blur_limit(film_distance, blur_diameter, aperture_diameter, side):
    """``S_I'`` whose blur on the film at ``S_I`` is exactly ``C``.

    Corrected eq. (17) (E5): ``S_I = S_I' (1 + side C/D)``, so
    ``S_I' = S_I / (1 + side C/D)``; ``side = -1`` (object too close) gives
    ``S_I' > S_I``. Needs ``C < D`` for the near limit.

    Examples
    --------
    >>> round(image_distance_at_blur_limit(0.05, 0.001, 0.01, -1), 12)
    0.055555555556
    """
    s_i, c, d, s = _blur_limit_inputs(film_distance, blur_diameter, aperture_diameter, side)
    check(c, (c < d) | (s > 0), "blur_diameter", "< aperture_diameter for the near limit")
    return result(s_i / (1.0 + s * c / d))


def image_distance_at_blur_limit_as_printed(film_distance, blur_diameter, aperture_diameter, side):
    """Eq. (17) as printed: ``S_I = S_I'(1 +- C/D)``, "+" for the object too close.

    The printed sign assignment is reversed (E5): with "+" for the near object
    it puts ``S_I'`` *in front of* the film, where the far object's image is.

    Examples
    --------
    >>> round(image_distance_at_blur_limit_as_printed(0.05, 0.001, 0.01, -1), 12)
    0.045454545455
    """
    s_i, c, d, s = _blur_limit_inputs(film_distance, blur_diameter, aperture_diameter, side)
    return result(s_i / (1.0 - s * c / d))


def _focused_inputs(focal_length, aperture_diameter, focus_distance, blur_diameter):
    """The checked inputs of eqs. (18): ``(S_O, S_I, C, D)``, ``S_I`` the film distance that focuses ``S_O``."""
    f = positive(focal_length, "focal_length")
    d = positive(aperture_diameter, "aperture_diameter")
    s_o = positive(focus_distance, "focus_distance")
    check(s_o, s_o > f, "focus_distance", "> focal_length")
    c = positive(blur_diameter, "blur_diameter")
    return s_o, np.asarray(thin_lens.image_distance(f, s_o)), c, d


def object_distance_tolerance(focal_length, aperture_diameter, focus_distance, blur_diameter):
    """First-order half-width ``Delta S_O`` of the depth of field.

    Corrected eq. (18b) (E6): the longitudinal magnification is
    ``dS_I/dS_O = -S_I^2/S_O^2 = -M^2``, so ``Delta S_O = Delta S_I / M^2`` with
    ``Delta S_I = S_I C / D``; equivalently ``Delta S_O = S_O C / (D |M|)``,
    the form Example 3 actually evaluates (550 +- 6.2 mm).

    Parameters
    ----------
    focal_length, aperture_diameter : array_like
        ``f`` > 0, ``D`` > 0 (m).
    focus_distance : array_like
        ``S_O`` > ``f`` (m), finite.
    blur_diameter : array_like
        Acceptable blur ``C`` > 0 (m).

    Examples
    --------
    >>> round(object_distance_tolerance(0.05, 0.05 / 2.8, 0.55, 20e-6) * 1e3, 2)
    6.16
    """
    s_o, s_i, c, d = _focused_inputs(focal_length, aperture_diameter, focus_distance, blur_diameter)
    m = -s_i / s_o
    return result((s_i * c / d) / m**2)


def object_distance_tolerance_as_printed(focal_length, aperture_diameter, focus_distance, blur_diameter):
    """Eq. (18b) as printed: ``Delta S_O = -Delta S_I / M`` (E6: one power of M short).

    Examples
    --------
    >>> round(object_distance_tolerance_as_printed(0.05, 0.05 / 2.8, 0.55, 20e-6) * 1e3, 3)
    0.616
    """
    s_o, s_i, c, d = _focused_inputs(focal_length, aperture_diameter, focus_distance, blur_diameter)
    m = -s_i / s_o
    return result(-(s_i * c / d) / m)


def depth_of_field_limits_approximate(focal_length, aperture_diameter, focus_distance, blur_diameter):
    """Eq. (18a) with the corrected (18b): ``(S_O - Delta S_O, S_O + Delta S_O)`` (m).

    A first-order approximation, valid for ``C / D << 1`` *and*
    ``Delta S_O << S_O``; compare :func:`depth_of_field_limits_exact`.

    Examples
    --------
    >>> near, far = depth_of_field_limits_approximate(0.05, 0.05 / 2.8, 0.55, 20e-6)
    >>> round(near * 1e3, 1), round(far * 1e3, 1)
    (543.8, 556.2)
    """
    s_o = positive(focus_distance, "focus_distance")
    delta = np.asarray(object_distance_tolerance(focal_length, aperture_diameter, s_o, blur_diameter))
    return result(s_o - delta), result(s_o + delta)


def depth_of_field_limits_exact(focal_length, aperture_diameter, focus_distance, blur_diameter):
    """Exact near and far limits of the depth of field (corrected eq. 19a, E7).

    With ``S_I = S_I'(1 + side C/D)`` and the lens equation for both conjugates::

        1/S_O' = 1/S_O + 1/S_I - 1/S_I' = (1/S_O) (1 + side C / (D M_0)),
        M_0 = -S_I / S_O  (eq. 19b)

    ``side = -1`` is the near limit. When ``C/(D |M_0|) >= 1`` the far limit
    is at infinity (the lens is focused at or beyond the hyperfocal distance).
    This equals the textbook ``s f^2 / (f^2 -+ F C (s - f))``.

    Returns
    -------
    tuple
        ``(near, far)`` (m); ``far`` may be ``inf``.

    Examples
    --------
    >>> near, far = depth_of_field_limits_exact(0.05, 0.05 / 2.8, 0.55, 20e-6)
    >>> round(near * 1e3, 3), round(far * 1e3, 3)
    (543.908, 556.23)
    """
    s_o, s_i, c, d = _focused_inputs(focal_length, aperture_diameter, focus_distance, blur_diameter)
    m0 = -s_i / s_o
    k = c / (d * np.abs(m0))
    near = s_o / (1.0 + k)
    with np.errstate(divide="ignore"):
        far = np.where(k < 1.0, s_o / (1.0 - k), np.inf)
    return result(near), result(far)


def depth_of_field_limit_as_printed(focal_length, aperture_diameter, focus_distance, blur_diameter, side):
    """Eq. (19a) as printed: ``1/S_O' = (1/(S_O M_0)) [1 - (1 - 1/(1 +- C/D))]`` (E7).

    The bracket simplifies to ``1/(1 +- C/D)``, so the printed form gives
    ``S_O' = S_O M_0 (1 +- C/D)``, about ``-55 mm`` in Example 3: negative,
    not a distance in front of the lens. ``side`` selects the printed sign
    (``-1`` takes the lower sign in "+-").

    Examples
    --------
    >>> round(depth_of_field_limit_as_printed(0.05, 0.05 / 2.8, 0.55, 20e-6, 1) * 1e3, 2)
    -55.06
    """
    f = positive(focal_length, "focal_length")
    d = positive(aperture_diameter, "aperture_diameter")
    s_o = positive(focus_distance, "focus_distance")
    c = positive(blur_diameter, "blur_diameter")
    s = _side(side)
    s_i = np.asarray(thin_lens.image_distance(f, s_o))
    m0 = -s_i / s_o
    inverse = (1.0 / (s_o * m0)) * (1.0 - (1.0 - 1.0 / (1.0 + s * c / d)))
    return result(1.0 / inverse)


def depth_of_field(focal_length, aperture_diameter, focus_distance, blur_diameter):
    """Exact depth of field ``far - near`` (m); ``inf`` beyond the hyperfocal distance.

    Examples
    --------
    >>> round(depth_of_field(0.05, 0.05 / 2.8, 0.55, 20e-6) * 1e3, 2)
    12.32
    """
    near, far = depth_of_field_limits_exact(focal_length, aperture_diameter, focus_distance, blur_diameter)
    return result(np.asarray(far) - np.asarray(near))


def hyperfocal_distance(focal_length, f_number, blur_diameter):
    """Hyperfocal distance ``H = f + f^2 / (F C)`` (standard f-number ``F``).

    The focus distance whose far limit (:func:`depth_of_field_limits_exact`)
    is at infinity: ``C / (D |M_0|) = 1`` with ``|M_0| = f / (S_O - f)`` and
    ``D = f / F``. Focused at ``H``, everything from ``H / 2`` to
    infinity is within ``C``. Exact for the thin-lens model.

    Parameters
    ----------
    focal_length : array_like
        ``f`` > 0 (m).
    f_number : array_like
        Standard ``F`` > 0.
    blur_diameter : array_like
        ``C`` > 0 (m).

    Examples
    --------
    >>> round(hyperfocal_distance(0.05, 2.8, 30e-6), 3)
    29.812
    """
    f = positive(focal_length, "focal_length")
    f_no = positive(f_number, "f_number")
    c = positive(blur_diameter, "blur_diameter")
    return result(f + f**2 / (f_no * c))


def depth_of_focus(image_distance, aperture_diameter, blur_diameter):
    """Film-side depth of focus (m): the band of film distances in which a point imaged at ``image_distance``
    blurs to at most ``blur_diameter``.

    The cone from an aperture ``D`` to its apex at ``S_I'`` has diameter ``C = D |1 - S_I / S_I'|`` on a film at
    ``S_I`` (notes eq. 17, :func:`blur_circle_diameter`), so ``C <= c`` for
    ``S_I' (1 - c/D) <= S_I <= S_I' (1 + c/D)``: the band is ``2 S_I' c / D`` wide.

    >>> round(depth_of_focus(0.05, 0.025, 10e-6) * 1e6, 9)     # f/2 at 50 mm, 10 um pixels: 40 um
    40.0
    """
    for name, x in (("image_distance", image_distance), ("aperture_diameter", aperture_diameter),
                    ("blur_diameter", blur_diameter)):
        if not (isinstance(x, (int, float)) and math.isfinite(x) and x > 0):
            raise ValueError(f"{name} = {x!r} is out of range: must be a finite number > 0 (m)")
    return 2.0 * image_distance * blur_diameter / aperture_diameter
