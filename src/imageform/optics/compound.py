"""
Thick and compound lenses
=========================

Two principal planes and one focal length (the thick lens), the focal length
and cardinal points of two thin lenses a distance ``L`` apart, and a general
paraxial ray-transfer (ABCD) model of any number of thin lenses.

Conventions. Positions along the axis increase towards the image. Elements
are given front (scene side) first with positions ``z_k`` in metres. A
paraxial ray is ``(y, u)``: height and slope. Transfer over a gap ``d`` is
``[[1, d], [0, 1]]``; a thin lens of focal length ``f`` is an element of
power ``1/f``, ``[[1, 0], [-1/f, 1]]`` (Notes eq. 11): the ray-transfer
engine of :mod:`~imageform.optics.ray_transfer`, the one a real lens's
surfaces use. The system matrix
``[[A, B], [C, D]]`` maps a ray at the first element (just before it) to the
ray at the last element (just after it). Then

- effective focal length ``f = -1 / C`` (Notes eq. 34: entry height over
  exit slope, with the sign that makes a converging system positive);
- back focal distance ``BFD = -A / C`` (last element to rear focal point);
- front focal distance ``FFD = -D / C`` (front focal point to first element);
- rear principal plane at ``(1 - A) / C`` from the last element, front
  principal plane at ``(D - 1) / C`` from the first (positive = towards image);
- principal-plane separation ``Delta`` = rear minus front position
  (negative: crossed principal planes, as in the contract's
  ``principal_plane_separation``).

An afocal system (``C = 0``) has no focal length or principal planes and
raises ``ValueError``.

References
----------
:cite:`Notes` Optics notes, "Thick Lens Optics", eqs. (31)-(35).

:cite:`Hecht2017` E. Hecht, *Optics*, 5th ed., sec. 6.2 (matrix methods).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import ray_transfer, thin_lens
from ._validation import as_float_array, check, finite, nonzero, positive, positive_or_infinite, result
from .ray_transfer import step_matrix, system_matrix

__all__ = [
    "two_lens_focal_length",
    "two_lens_focal_length_by_ray",
    "two_lens_back_focal_distance",
    "two_lens_principal_plane_separation",
    "thick_lens_focal_plane_separation",
    "thick_lens_image_distance",
    "ThinLensSystem",
]


def two_lens_focal_length(focal_length_1, focal_length_2, separation):
    """Focal length of two thin lenses ``L`` apart, eq. (35).

    ``1/f = 1/f1 + 1/f2 - L/(f1 f2)``. Valid for every ``L >= 0`` (the ray
    construction of eqs. 31-34 degenerates at ``L = f1`` but the result does
    not). An afocal pair (``L = f1 + f2``) gives ``f = inf``.

    Parameters
    ----------
    focal_length_1, focal_length_2 : array_like
        ``f1``, ``f2`` != 0 (m).
    separation : array_like
        ``L`` >= 0 (m).

    Examples
    --------
    >>> round(two_lens_focal_length(0.1, 0.1, 0.0), 12)
    0.05
    >>> two_lens_focal_length(0.5, 0.25, 0.75)
    inf
    """
    f1 = nonzero(focal_length_1, "focal_length_1")
    f2 = nonzero(focal_length_2, "focal_length_2")
    length = as_float_array(separation, "separation")
    check(length, (length >= 0) & np.isfinite(length), "separation", ">= 0 and finite")
    # 1/f = (f1 + f2 - L) / (f1 f2): the afocal case L = f1 + f2 is then an exact zero.
    numerator = f1 + f2 - length
    with np.errstate(divide="ignore"):
        return result(np.where(numerator == 0, np.inf, f1 * f2 / numerator))


def two_lens_focal_length_by_ray(focal_length_1, focal_length_2, separation, entry_height=1e-3):
    """Eqs. (31)-(34) followed literally: trace a ray entering parallel at ``R_O``.

    (31) slope ``-R_O/f1`` after lens 1; (32) height ``r = -R_O (L - f1)/f1``
    at lens 2; the first axis crossing, ``S_O = L - f1`` in front of lens 2,
    is imaged by eq. (15) to ``S_I``; (33) exit slope ``-r / S_I``; (34)
    ``f = -R_O / r'_I``. ``L = f1`` (``S_O = 0``, ray crosses the axis at lens 2)
    has exit slope ``-R_O/f1 + ... `` computed directly from eq. (13) instead.

    Examples
    --------
    >>> round(two_lens_focal_length_by_ray(0.1, 0.1, 0.3), 12)
    -0.1
    """
    f1 = float(nonzero(focal_length_1, "focal_length_1"))
    f2 = float(nonzero(focal_length_2, "focal_length_2"))
    length = float(finite(separation, "separation"))
    r_o = float(positive(entry_height, "entry_height"))
    slope_1 = -r_o / f1                                  # (31)
    r = -r_o * (length - f1) / f1                        # (32)
    if length == f1:
        exit_slope = float(thin_lens.refract(r, slope_1, f2))  # eq. (13): the crossing is at lens 2
    else:
        s_i = thin_lens.image_distance(f2, length - f1)  # (15)
        if np.isinf(s_i):
            exit_slope = 0.0
        else:
            exit_slope = -r / s_i                        # (33)
    if exit_slope == 0.0:
        return np.inf
    return -r_o / exit_slope                             # (34)


def two_lens_back_focal_distance(focal_length_1, focal_length_2, separation):
    """Back focal distance ``f (1 - L/f1)`` from lens 2 to the rear focal point.

    Examples
    --------
    >>> round(two_lens_back_focal_distance(0.1, 0.1, 0.05), 12)
    0.033333333333
    """
    f = np.asarray(two_lens_focal_length(focal_length_1, focal_length_2, separation))
    return result(f * (1.0 - np.asarray(separation, float) / np.asarray(focal_length_1, float)))


def two_lens_principal_plane_separation(focal_length_1, focal_length_2, separation):
    """``Delta = -f L^2 / (f1 f2)`` (rear minus front principal plane).

    From the front plane at ``f L / f2`` behind lens 1 and the rear plane at
    ``-f L / f1`` from lens 2. Two positive lenses closer than ``f1 + f2`` have
    crossed principal planes (``Delta < 0``).

    Examples
    --------
    >>> round(two_lens_principal_plane_separation(0.1, 0.1, 0.05), 12)
    -0.016666666667
    """
    f1 = nonzero(focal_length_1, "focal_length_1")
    f2 = nonzero(focal_length_2, "focal_length_2")
    f = np.asarray(two_lens_focal_length(f1, f2, separation))
    check(f, np.isfinite(f), "separation", "!= focal_length_1 + focal_length_2 (afocal pair)")
    return result(-f * np.asarray(separation, float) ** 2 / (f1 * f2))


def thick_lens_focal_plane_separation(focal_length, principal_plane_separation):
    """Distance between the two focal planes of a thick lens: ``2 f + Delta``.

    The thin lens (``Delta = 0``) has ``2 f`` (Notes, "Thick Lens Optics").

    Examples
    --------
    >>> round(thick_lens_focal_plane_separation(0.05, -0.01), 12)
    0.09
    """
    f = nonzero(focal_length, "focal_length")
    delta = finite(principal_plane_separation, "principal_plane_separation")
    return result(2.0 * f + delta)


def thick_lens_image_distance(focal_length, object_distance_from_front_plane, *, allow_infinite=True):
    """Image distance behind the *rear* principal plane (eq. 15 between the planes).

    Rays cross between the principal planes parallel to the axis (unit
    magnification), so eqs. (14)-(15) hold with ``S_O`` measured from the front
    plane and ``S_I`` from the rear one.

    Examples
    --------
    >>> round(thick_lens_image_distance(0.05, 0.55), 12)
    0.055
    """
    return thin_lens.image_distance(focal_length, object_distance_from_front_plane,
                                    allow_infinite=allow_infinite)


@dataclass(frozen=True)
class ThinLensSystem:
    """Paraxial model of thin lenses on a common axis.

    Parameters
    ----------
    focal_lengths : sequence of float
        ``f_k`` != 0 (m), front element first.
    positions : sequence of float
        Axial positions ``z_k`` (m), non-decreasing (coincident lenses are
        allowed: they add powers). Usually ``z_0 = 0``.

    Examples
    --------
    >>> system = ThinLensSystem([0.1, 0.1], [0.0, 0.05])
    >>> round(system.focal_length, 12), round(system.principal_plane_separation, 12)
    (0.066666666667, -0.016666666667)
    """

    focal_lengths: tuple
    positions: tuple

    def __post_init__(self):
        f = nonzero(self.focal_lengths, "focal_lengths")
        z = finite(self.positions, "positions")
        if f.ndim != 1 or z.shape != f.shape or f.size == 0:
            raise ValueError(f"focal_lengths (shape {f.shape}) and positions (shape {z.shape}) "
                             "must be 1-D sequences of the same non-zero length")
        check(np.diff(z), np.diff(z) >= 0, "positions", "non-decreasing (elements front to back)")
        object.__setattr__(self, "focal_lengths", tuple(float(x) for x in f))
        object.__setattr__(self, "positions", tuple(float(x) for x in z))

    @property
    def powers(self) -> list:
        """The elements' powers ``1 / f_k`` (1/m)."""
        return [1.0 / f for f in self.focal_lengths]

    @property
    def gaps(self) -> list:
        """The gaps between neighbouring elements (m; in air, so also the reduced gaps)."""
        return [b - a for a, b in zip(self.positions[:-1], self.positions[1:], strict=True)]

    @property
    def matrix(self) -> np.ndarray:
        """System matrix from just before the first element to just after the last
        (:func:`~imageform.optics.ray_transfer.system_matrix`)."""
        return system_matrix(self.powers, self.gaps)

    def _power(self) -> float:
        c = self.matrix[1, 0]
        if c == 0.0:
            raise ValueError(f"the lens system (focal_lengths={self.focal_lengths}, positions={self.positions}) "
                             "is afocal: it has no focal length or principal planes")
        return c

    @property
    def length(self) -> float:
        """Distance from the first to the last element (m)."""
        return self.positions[-1] - self.positions[0]

    @property
    def focal_length(self) -> float:
        """Effective focal length ``-1/C`` (m)."""
        return float(-1.0 / self._power())

    @property
    def back_focal_distance(self) -> float:
        """Last element to rear focal point, ``-A/C`` (m)."""
        return float(-self.matrix[0, 0] / self._power())

    @property
    def front_focal_distance(self) -> float:
        """Front focal point to first element, ``-D/C`` (m)."""
        return float(-self.matrix[1, 1] / self._power())

    @property
    def front_principal_plane(self) -> float:
        """Axial position of the front principal plane (m), absolute."""
        return float(self.positions[0] + (self.matrix[1, 1] - 1.0) / self._power())

    @property
    def rear_principal_plane(self) -> float:
        """Axial position of the rear principal plane (m), absolute."""
        return float(self.positions[-1] + (1.0 - self.matrix[0, 0]) / self._power())

    @property
    def principal_plane_separation(self) -> float:
        """``Delta`` = rear minus front principal-plane position (m)."""
        return float(self.rear_principal_plane - self.front_principal_plane)

    def trace(self, height, slope):
        """Trace paraxial rays through every element.

        Parameters
        ----------
        height, slope : array_like
            Ray height (m) and slope at the first element (before it).

        Returns
        -------
        tuple of ndarray
            ``(heights, slopes)`` with a leading axis over elements: heights
            at each element, and slopes just after each element.
        """
        y = finite(height, "height")
        u = finite(slope, "slope")
        y, u = np.broadcast_arrays(y, u)
        heights, slopes = ray_transfer.ray(self.powers, self.gaps, y, u)
        return np.array(heights), np.array(slopes)

    # ------------------------------------------------------------------ aperture stop and pupils
    def _radii(self, radii) -> np.ndarray:
        r = positive(radii, "radii")
        if r.shape != (len(self.focal_lengths),):
            raise ValueError(f"radii has shape {r.shape}: must give one clear-aperture radius per element "
                             f"({len(self.focal_lengths)})")
        return r

    def _front_matrix(self, stop: int) -> np.ndarray:
        """Matrix from just before the first element to just before element ``stop``."""
        if stop == 0:
            return np.eye(2)
        return step_matrix(ray_transfer.transfer, self.gaps[stop - 1]) @ system_matrix(self.powers, self.gaps, 0,
                                                                                       stop - 1)

    def _rear_matrix(self, stop: int) -> np.ndarray:
        """Matrix from just before element ``stop`` (its lens included) to just after the last element."""
        return system_matrix(self.powers, self.gaps, stop)

    def aperture_stop(self, radii, object_distance=float("inf")) -> int:
        """Index of the element whose rim limits the axial cone from an object at ``object_distance``.

        A paraxial marginal ray from the axial object point (for ``inf``, parallel to the axis) has
        height ``h_k`` at element ``k``; the stop is the element with the smallest ``radius_k / |h_k|``
        (the first such element on a tie). Paraxial: valid for the ideal thin lenses of this model.

        Examples
        --------
        >>> system = ThinLensSystem([0.1, 0.1], [0.0, 0.05])
        >>> system.aperture_stop([0.02, 0.005]), system.aperture_stop([0.005, 0.02])
        (1, 0)
        """
        r = self._radii(radii)
        s_o = float(positive_or_infinite(object_distance, "object_distance"))
        heights, _ = self.trace(1.0, 0.0) if math.isinf(s_o) else self.trace(s_o, 1.0)
        heights = np.abs(heights)
        with np.errstate(divide="ignore"):
            ratio = np.where(heights > 0, r / np.where(heights > 0, heights, 1.0), np.inf)
        return int(np.argmin(ratio))

    def entrance_pupil(self, radii, object_distance=float("inf")):
        """Position (absolute, on the ``positions`` axis) and diameter of the entrance pupil (m).

        The paraxial image of the stop through the elements in front of it. With ``[[A, B], [C, D]]``
        from the first element to the stop, a plane a distance ``d`` in front of the first element is
        conjugate to the stop when ``A d + B = 0``, with magnification ``A``: the pupil lies at
        ``positions[0] + B/A`` and has radius ``r_stop / |A|``.

        Examples
        --------
        >>> system = ThinLensSystem([0.1, 0.1], [0.0, 0.05])
        >>> [round(x, 12) for x in system.entrance_pupil([0.02, 0.005])]   # stop 50 mm behind a 100 mm lens
        [0.1, 0.02]
        """
        r = self._radii(radii)
        stop = self.aperture_stop(r, object_distance)
        (a, b), _ = self._front_matrix(stop)
        return float(self.positions[0] + b / a), float(2 * r[stop] / abs(a))

    def exit_pupil(self, radii, object_distance=float("inf")):
        """Position (absolute) and diameter of the exit pupil (m): the paraxial image of the stop through
        the elements behind it (the stop's own lens included), ``d' = -B'/D'`` behind the last element
        with magnification ``1/D'``.

        Examples
        --------
        >>> system = ThinLensSystem([0.05], [0.0])
        >>> system.exit_pupil([0.01])
        (0.0, 0.02)
        """
        r = self._radii(radii)
        stop = self.aperture_stop(r, object_distance)
        (_, b), (_, d) = self._rear_matrix(stop)
        return float(self.positions[-1] - b / d), float(2 * r[stop] * abs(1 / d))

    def image_distance(self, object_distance):
        """Image distance behind the last element for an object ``S_O`` in front of the first.

        The axial ray with slope ``u`` has height ``u S_O`` at the first element;
        after the system ``(y', u') = M (u S_O, u)``, and it meets the axis
        ``s = -y'/u' = -(A S_O + B) / (C S_O + D)`` behind the last element.
        ``S_O = +inf`` gives the back focal distance ``-A/C``; an image at
        infinity (``C S_O + D = 0``) gives ``inf``; negative results are virtual.

        Examples
        --------
        >>> system = ThinLensSystem([0.05], [0.0])
        >>> round(system.image_distance(0.55), 12), round(system.image_distance(float("inf")), 12)
        (0.055, 0.05)
        """
        s_o = as_float_array(object_distance, "object_distance")
        check(s_o, s_o != 0, "object_distance", "non-zero (+inf allowed)")
        (a, b), (c, d) = self.matrix
        inverse = 1.0 / s_o  # 0 for an object at infinity
        numerator = -(a + b * inverse)
        denominator = c + d * inverse
        with np.errstate(divide="ignore", invalid="ignore"):
            image = numerator / denominator
        return result(np.where(denominator == 0, np.inf, image))
