"""
imageform.measure: image analysis of rendered films
===================================================

Every function takes film data with its image coordinates (``u`` right, ``v``
up, in mm, the pixel centres of :class:`~imageform.image.Image`) and measures
from the film alone: nothing here knows the analytic model.

Estimates with a standard error take a stack of independent renders (batches,
leading axis) and return ``Measurement(value, stderr)``: the mean of the
per-batch results and the standard error of that mean.

Blur-spot size definitions and which formula each matches:

- ``second_moment_diameter``: ``sqrt(8 <r^2>)``, the diameter of the uniform disk
  with the same second moment. It equals the geometric blur-circle diameter
  ``d(1 - M)`` (eq. 5) or ``C`` (eq. 17) for a uniformly filled circular spot,
  the shape geometric optics predicts for a circular aperture on a parallel
  film.
- ``encircled_energy_diameter(f)``: the diameter of the centred circle holding a
  fraction ``f`` of the flux; for a uniform disk of diameter ``D`` it is
  ``D sqrt(f)`` (50 % -> 0.707 D, 84 % -> 0.917 D, 100 % -> D).
- ``edge_blur_diameter``: the blur-disk diameter fitted to the edge spread
  function of a (slanted) straight edge: the geometric ``C`` of eq. (17) for a
  uniformly lit blur disk, measured on an extended object instead of a point.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..optics import pinhole

__all__ = ["Measurement", "SpotMeasurement", "measure_spot", "combine_batches", "region_mask", "region_mean",
           "line_spread_variance",
           "centroid", "second_moment_diameter",
           "axis_variances", "disk_edge_spread", "edge_blur_diameter", "band_limits", "edge_mtf",
           "spot_ellipse", "encircled_energy_diameter", "radial_profile", "falloff_exponent", "window_mask"]


@dataclass(frozen=True)
class Measurement:
    """A measured value and its standard error (same unit)."""

    value: float
    stderr: float

    def __iter__(self):
        return iter((self.value, self.stderr))


def combine_batches(values) -> Measurement:
    """Mean of per-batch values and the standard error of the mean."""
    values = np.asarray(values, float)
    if values.size < 2:
        raise ValueError(f"values has {values.size} batches: at least 2 are needed for a standard error")
    return Measurement(float(values.mean()), float(values.std(ddof=1) / np.sqrt(values.size)))


def _grid(u, v):
    return np.meshgrid(np.asarray(u, float), np.asarray(v, float))


def region_mask(u, v, u_range, v_range):
    """Boolean H x W mask of pixel centres inside ``u_range`` x ``v_range`` (mm)."""
    uu, vv = _grid(u, v)
    return (uu >= u_range[0]) & (uu <= u_range[1]) & (vv >= v_range[0]) & (vv <= v_range[1])


def window_mask(u, v, centre, radius):
    """Pixels within ``radius`` (mm) of ``centre`` (u, v)."""
    uu, vv = _grid(u, v)
    return (uu - centre[0]) ** 2 + (vv - centre[1]) ** 2 <= radius**2


def region_mean(films, mask) -> Measurement:
    """Mean of the pixels in ``mask``, per batch, combined (``films``: B x H x W)."""
    films = np.asarray(films, float)
    return combine_batches(films[:, mask].mean(axis=1))


def centroid(film, u, v, mask=None):
    """Flux-weighted centroid ``(u, v)`` (mm) of one film (or of ``mask``)."""
    film = np.asarray(film, float)
    weights = film if mask is None else np.where(mask, film, 0.0)
    uu, vv = _grid(u, v)
    total = weights.sum()
    if not total > 0:
        raise ValueError("the film (region) holds no flux: no centroid")
    return float((weights * uu).sum() / total), float((weights * vv).sum() / total)


def _central_moments(film, u, v, mask=None):
    """``(<du^2>, <dv^2>, <du dv>)`` about the centroid (mm^2), the box pixel's pitch^2/12 removed per axis.

    Box pixels hold the film averaged over their area, which adds ``pitch^2 / 12`` to each axis's
    second moment; removing it is exact on average over sub-pixel positions.
    """
    film = np.asarray(film, float)
    weights = film if mask is None else np.where(mask, film, 0.0)
    cu, cv = centroid(weights, u, v)
    uu, vv = _grid(u, v)
    total = weights.sum()
    pitch_u = abs(u[1] - u[0]) if len(u) > 1 else 0.0
    pitch_v = abs(v[1] - v[0]) if len(v) > 1 else 0.0
    cuu = (weights * (uu - cu) ** 2).sum() / total - pitch_u**2 / 12
    cvv = (weights * (vv - cv) ** 2).sum() / total - pitch_v**2 / 12
    cuv = (weights * (uu - cu) * (vv - cv)).sum() / total
    return float(cuu), float(cvv), float(cuv)


def second_moment_diameter(film, u, v, mask=None, background=0.0):
    """``sqrt(8 <r^2>)`` about the centroid (mm): the equivalent uniform-disk diameter.

    ``background`` (same unit as the film) is subtracted first; the pixel box is removed
    (:func:`_central_moments`).
    """
    cuu, cvv, _ = _central_moments(np.asarray(film, float) - background, u, v, mask)
    return float(np.sqrt(8 * max(cuu + cvv, 0.0)))


def axis_variances(film, u, v, mask=None):
    """Flux-weighted variances ``(<(u - u0)^2>, <(v - v0)^2>)`` (mm^2) about the centroid, pixel box removed."""
    cuu, cvv, _ = _central_moments(film, u, v, mask)
    return cuu, cvv


def spot_ellipse(film, u, v, mask=None):
    """Full axes (major, minor) of the uniform ellipse with the same second moments (mm), and the
    major axis's angle from +u (rad)."""
    cuu, cvv, cuv = _central_moments(film, u, v, mask)
    evals, evecs = np.linalg.eigh(np.array([[cuu, cuv], [cuv, cvv]]))
    # a uniform ellipse of semi-axis a has <x^2> = a^2 / 4 along it: full axis = 4 sqrt(eigenvalue)
    major, minor = 4 * np.sqrt(max(evals[1], 0.0)), 4 * np.sqrt(max(evals[0], 0.0))
    angle = float(np.arctan2(evecs[1, 1], evecs[0, 1]))
    return float(major), float(minor), angle


def disk_edge_spread(x, edge, radius, low, high):
    """Edge spread of a uniform blur disk: ``low + (high - low) G((x - edge) / radius)``.

    ``G(t) = 1/2 + (t sqrt(1 - t^2) + asin(t)) / pi`` for ``|t| <= 1`` (the fraction
    of a unit disk on the bright side of a line at signed distance ``t``), 0 and
    1 beyond.
    """
    t = np.clip((np.asarray(x, float) - edge) / radius, -1.0, 1.0)
    return low + (high - low) * (0.5 + (t * np.sqrt(1 - t * t) + np.arcsin(t)) / np.pi)


def line_spread_variance(profile) -> float:
    """Second central moment (samples^2) of the line spread of a monotone edge profile: the profile's
    differences, signed so that they sum positive (noise in the flat parts averages out), as weights.

    >>> round(line_spread_variance([0, 0, 1, 3, 4, 4]), 6)     # differences 0, 1, 2, 1, 0: variance 1/2
    0.5
    """
    d = np.diff(np.asarray(profile, float))
    d = d * np.sign(d.sum())
    x = np.arange(len(d))
    w = d / d.sum()
    mean = (w * x).sum()
    return float((w * (x - mean) ** 2).sum())


def edge_blur_diameter(film, u, v, angle, centre=(0.0, 0.0)):
    """Blur-disk diameter (mm) fitted to the image of a straight edge.

    The edge runs through ``centre`` (mm) with its bright side towards the
    normal ``(cos(angle), -sin(angle))`` (``angle`` in rad from the vertical:
    the ``slanted_edge`` pattern's convention, upright readout). Pixels are
    projected onto the normal (a slanted edge oversamples the profile) and
    :func:`disk_edge_spread` is fitted by least squares; the pixel box adds
    ``pitch^2/12`` to the profile's variance, removed from the fitted disk's
    (``R^2/4``).
    """
    from scipy.optimize import curve_fit

    film = np.asarray(film, float)
    uu, vv = _grid(u, v)
    x = (uu - centre[0]) * np.cos(angle) - (vv - centre[1]) * np.sin(angle)
    x, y = x.ravel(), film.ravel()
    low, high = np.percentile(y, 2), np.percentile(y, 98)
    guess = (0.0, max(np.ptp(x) / 8, 1e-6), low, high)
    (edge, radius, low, high), _ = curve_fit(disk_edge_spread, x, y, p0=guess, maxfev=20000)
    # a box pixel of pitch du x dv adds (du^2 cos^2 + dv^2 sin^2)/12 to the variance across the edge
    du, dv = abs(u[1] - u[0]), abs(v[1] - v[0])
    box = ((du * np.cos(angle)) ** 2 + (dv * np.sin(angle)) ** 2) / 12
    radius = np.sqrt(max(radius**2 - 4 * box, 0.0))
    return float(2 * abs(radius))


def edge_mtf(film, u, v, angle, frequencies, centre=(0.0, 0.0), half_width=None):
    """MTF at ``frequencies`` (cycles/mm) from the image of a slanted edge (ISO 12233-style).

    The pixels are projected onto the edge normal ``x = (u - c_u) cos(angle) - (v - c_v) sin(angle)`` and
    averaged in bins of a quarter pixel (an oversampled edge spread function), differentiated into the line
    spread function within ``|x| <= half_width`` (default: 0.4 of the film's smaller side), Fourier-transformed
    and normalised at zero frequency. The box pixel (its projection on the normal) and the bins are
    divided out: ``sinc(nu p_u cos) sinc(nu p_v sin) sinc(nu bin)``.
    """
    film = np.asarray(film, float)
    uu, vv = _grid(u, v)
    x = ((uu - centre[0]) * np.cos(angle) - (vv - centre[1]) * np.sin(angle)).ravel()
    y = film.ravel()
    pitch_u, pitch_v = abs(u[1] - u[0]), abs(v[1] - v[0])
    width = 0.4 * min(abs(u[-1] - u[0]), abs(v[-1] - v[0])) if half_width is None else half_width
    step = 0.25 * min(pitch_u, pitch_v)
    edges = np.arange(-width, width + step, step)
    index = np.digitize(x, edges) - 1
    keep = (index >= 0) & (index < len(edges) - 1)
    sums = np.bincount(index[keep], weights=y[keep], minlength=len(edges) - 1)
    counts = np.bincount(index[keep], minlength=len(edges) - 1)
    if np.any(counts == 0):
        raise ValueError("edge_mtf: some quarter-pixel bins hold no pixel (the edge angle gives no oversampling)")
    esf = sums / counts
    centres = 0.5 * (edges[1:] + edges[:-1])
    lsf = np.gradient(esf, centres)
    nu = np.asarray(frequencies, float)
    transform = np.abs(np.exp(-2j * np.pi * np.outer(nu, centres)) @ lsf) / abs(lsf.sum())
    pixel = np.sinc(nu * pitch_u * np.cos(angle)) * np.sinc(nu * pitch_v * np.sin(angle)) * np.sinc(nu * step)
    return transform / pixel


def band_limits(positions, sizes, limit):
    """Where a through-focus or through-depth series of blur sizes crosses ``limit`` on each side.

    Parameters
    ----------
    positions : array_like
        Object distances (or film distances), increasing.
    sizes : array_like
        Measured blur sizes at those positions, with one minimum inside.
    limit : float
        The acceptable blur (same unit as ``sizes``).

    Returns
    -------
    tuple of float
        ``(near, far)``: linear interpolation between the two measurements that
        bracket ``limit`` on each side of the smallest one.
    """
    x = np.asarray(positions, float)
    y = np.asarray(sizes, float)
    if x.ndim != 1 or x.shape != y.shape or np.any(np.diff(x) <= 0):
        raise ValueError("positions must be increasing and match sizes in length")
    k = int(np.argmin(y))

    def crossing(indices):
        for i, j in zip(indices[:-1], indices[1:], strict=True):
            if (y[i] - limit) * (y[j] - limit) <= 0 and y[i] != y[j]:
                return float(x[i] + (limit - y[i]) * (x[j] - x[i]) / (y[j] - y[i]))
        raise ValueError(f"limit = {limit!r} is not crossed on one side of the minimum: extend the series")

    return crossing(list(range(k, -1, -1))), crossing(list(range(k, len(x))))


def encircled_energy_diameter(film, u, v, fraction, mask=None):
    """Diameter (mm) of the circle about the centroid holding ``fraction`` of the flux.

    Pixels are split into 4 x 4 sub-pixels (uniform within a pixel) for a smooth
    cumulative curve. At 100 % the result is set by the outermost lit pixel: it
    exceeds the true diameter by up to ``2 * (7/8) sqrt(2)`` pixel pitches (a
    corner pixel barely touched by the spot).
    """
    if not 0 < fraction <= 1:
        raise ValueError(f"fraction = {fraction!r} is out of range: must be in (0, 1]")
    film = np.asarray(film, float)
    weights = film if mask is None else np.where(mask, film, 0.0)
    cu, cv = centroid(weights, u, v)
    pitch_u, pitch_v = abs(u[1] - u[0]), abs(v[1] - v[0])
    sub = (np.arange(4) + 0.5) / 4 - 0.5
    uu, vv = _grid(u, v)
    du, dv = np.broadcast_arrays(uu[..., None, None] + sub[:, None] * pitch_u,
                                 vv[..., None, None] + sub[None, :] * pitch_v)
    du, dv = du.reshape(-1), dv.reshape(-1)
    w = np.repeat(weights.reshape(-1), 16) / 16
    r = np.hypot(du - cu, dv - cv)
    order = np.argsort(r)
    cumulative = np.cumsum(w[order])
    cumulative /= cumulative[-1]
    index = int(np.searchsorted(cumulative, fraction * (1 - 1e-12)))
    return float(2 * r[order][min(index, len(r) - 1)])


def radial_profile(film, u, v, bins):
    """Mean film value in radial bins about the axis (u = v = 0): ``(r_centres, means)`` (mm)."""
    uu, vv = _grid(u, v)
    r = np.hypot(uu, vv)
    index = np.digitize(r, bins) - 1
    means = np.array([np.asarray(film)[index == k].mean() if np.any(index == k) else np.nan
                      for k in range(len(bins) - 1)])
    return 0.5 * (bins[1:] + bins[:-1]), means


def falloff_exponent(films, u, v, image_distance_mm, max_angle_deg=None):
    """Fitted exponent ``n`` of ``E(phi) = E0 cos^n(phi)`` per batch, combined.

    ``phi = atan(r / S_I)`` at each pixel centre; the fit is least squares of
    ``log E = log E0 + n log cos(phi)`` over all pixels (within ``max_angle_deg``).
    """
    films = np.asarray(films, float)
    uu, vv = _grid(u, v)
    phi = pinhole.field_angle(np.hypot(uu, vv), image_distance_mm)
    keep = np.ones_like(phi, bool) if max_angle_deg is None else phi <= np.radians(max_angle_deg)
    x = np.log(np.cos(phi[keep]))
    design = np.stack([np.ones_like(x), x], axis=1)
    exponents = []
    for film in films:
        y = np.log(np.maximum(film[keep], 1e-300))
        coef, *_ = np.linalg.lstsq(design, y, rcond=None)
        exponents.append(coef[1])
    return combine_batches(exponents)


@dataclass(frozen=True)
class SpotMeasurement:
    centroid_u: Measurement
    centroid_v: Measurement
    diameter: Measurement       # second-moment (uniform-disk equivalent)
    major: Measurement          # equivalent-ellipse full axes
    minor: Measurement
    flux: Measurement           # sum of pixel values x pixel area (lux mm^2 = 1e-6 lm)
    pitch: float                        # mm


def measure_spot(films, u, v) -> SpotMeasurement:
    """Centroid, second-moment diameter, equivalent-ellipse axes and flux of a spot, each the mean of
    independent batches (films) with its standard error."""
    cu, cv, dia, major, minor, flux = [], [], [], [], [], []
    pitch = abs(u[1] - u[0])
    for film in films:
        if not film.sum() > 0:
            raise ValueError("a spot window received no light: the predicted position or window is wrong")
        c = centroid(film, u, v)
        cu.append(c[0])
        cv.append(c[1])
        dia.append(second_moment_diameter(film, u, v))
        a, b, _ = spot_ellipse(film, u, v)
        major.append(a)
        minor.append(b)
        flux.append(film.sum() * pitch * abs(v[1] - v[0]))
    return SpotMeasurement(*(combine_batches(x) for x in (cu, cv, dia, major, minor, flux)), pitch=pitch)
