"""
Diffraction: the wave-optics limit of every camera
==================================================

The notes' ray optics lets a pinhole's blur ``d (1 - M)`` shrink without limit
and a lens's depth of field grow without limit as it stops down. Both fail
once the aperture's diffraction matters. This module is the wave model
(numpy and scipy only): the Airy pattern of a circular aperture, its
encircled energy and optical transfer function, and the incoherent point
spread function of a circular aperture at any Fresnel number: a lens focused
anywhere, or a pinhole, in the Fresnel approximation.

Conventions: SI units; ``wavelength`` in metres; radii on the film. The **working
f-number** is ``N_w = 1 / (2 n' |u'|)`` with ``u'`` the image-space slope of the axial
marginal ray and ``n'`` the image-space index (:func:`working_f_number`); for a thin
lens or a pinhole with the stop at the lens it is ``S_I / D``
(:func:`thin_lens_working_f_number`).
The PSF is normalised to unit power, ``int PSF 2 pi r dr = 1`` (1/m^2).

The PSF of a circular aperture of radius ``a`` on a film at distance ``z``
behind it, lit by a spherical wave whose curvature at the aperture, as seen
from the film, is ``c = 1/S_O + 1/z - P`` (``P`` the lens power, 0 for a pinhole;
``c = 0`` for a lens focused on the film), is in the Fresnel approximation

    U(r) = (2 pi / (lambda z)) int_0^a exp(-i pi c rho^2 / lambda) J0(2 pi rho r / (lambda z)) rho d rho

(Born & Wolf 8.8, the Lommel integrals), ``PSF = |U|^2 / (pi a^2)`` per unit
incident irradiance on the aperture: unit power. ``c = 0`` gives the Airy
pattern; large ``|c|`` the geometric blur circle of diameter ``2 a |c| z``. The
Fresnel number of the set-up is ``N_F = a^2 |c| / lambda``.

References
----------
:cite:`BornWolf` M. Born, E. Wolf, *Principles of Optics*, 7th ed., sections 8.5.2 (Airy), 8.8 (the
three-dimensional light distribution near focus), 9.5 (transfer function).
:cite:`Goodman` J. W. Goodman, *Introduction to Fourier Optics*, 3rd ed., 6.3 (the diffraction-limited
OTF of a circular pupil).
:cite:`Rayleigh1891` Lord Rayleigh, "On pin-hole photography", Phil. Mag. 31 (1891) 87-99.
:cite:`Petzval1859` J. Petzval (1859), as quoted by M. Young, "Pinhole optics", Appl. Opt. 10 (1971) 2763.
:cite:`Smith` W. J. Smith, *Modern Optical Engineering*, 4th ed. (2008): the working f-number
``1 / (2 n' sin U')`` of the image-space marginal ray, ``1 / (2 n' u')`` paraxially.
"""

from __future__ import annotations

import math

import numpy as np

from ._validation import as_float_array, check, finite, nonnegative, positive, result
from ._validation import wavelength as checked_wavelength

__all__ = [
    "AIRY_FIRST_ZERO",
    "working_f_number",
    "thin_lens_working_f_number",
    "airy_intensity",
    "airy_first_zero_radius",
    "airy_encircled_energy",
    "diffraction_mtf",
    "cutoff_frequency",
    "fresnel_number",
    "aperture_curvature",
    "circular_aperture_psf",
    "encircled_energy",
    "encircled_energy_radius",
    "pinhole_blur_diameter_wave",
    "optimal_pinhole",
    "rayleigh_pinhole_diameter",
    "petzval_pinhole_diameter",
    "fraunhofer_angle_quantiles",
]

AIRY_FIRST_ZERO = 3.831705970207512
"""First zero ``j_1,1`` of the Bessel function J1: the Airy disk's dark ring lies at ``v = j_1,1``
(``r = j_1,1 / pi * lambda N_w = 1.21967 lambda N_w``)."""


def working_f_number(marginal_slope, image_index=1.0):
    """Working f-number ``N_w = 1 / (2 n' |u'|)`` (Smith): the paraxial image-space cone of the axial image.

    Parameters
    ----------
    marginal_slope : array_like
        ``u'``, the paraxial slope (rad, != 0) of the axial marginal ray in image space (the ray from the
        axial object point through the rim of the aperture stop, after the last surface).
    image_index : array_like
        ``n'`` >= 1, the refractive index of image space (1 in air).

    Returns
    -------
    float or ndarray
        ``N_w`` (dimensionless). It sets the diffraction scale on the film: the Airy pattern's first dark
        ring at ``1.22 lambda N_w`` (with ``lambda`` the vacuum wavelength), the cut-off ``1 / (lambda N_w)``.

    Examples
    --------
    A cone of half-angle slope 1/16 in air is f/8; in a medium of index 1.5 it is f/5.333:

    >>> working_f_number(1 / 16)
    8.0
    >>> round(working_f_number(-1 / 16, 1.5), 6)
    5.333333
    """
    u = as_float_array(marginal_slope, "marginal_slope")
    check(u, np.isfinite(u) & (u != 0), "marginal_slope", "finite and != 0 (a converging or diverging cone)")
    n = as_float_array(image_index, "image_index")
    check(n, np.isfinite(n) & (n >= 1), "image_index", ">= 1 and finite")
    return result(1.0 / (2.0 * n * np.abs(u)))


def thin_lens_working_f_number(image_distance, aperture_diameter):
    """``N_w = S_I / D``: :func:`working_f_number` for a thin lens (or pinhole) with the stop at the lens.

    The axial marginal ray leaves the rim of the aperture, at height ``D/2``, for the axial image point on
    the film ``S_I`` behind it, so its paraxial slope is ``|u'| = D / (2 S_I)``; in air (``n' = 1``)
    ``N_w = 1 / (2 |u'|) = S_I / D``. (For a lens focused at infinity ``S_I = f``: ``N_w`` is the f-number.)

    Parameters
    ----------
    image_distance : array_like
        ``S_I`` > 0 (m), the aperture (lens) to the film.
    aperture_diameter : array_like
        ``D`` > 0 (m).

    Examples
    --------
    >>> round(thin_lens_working_f_number(0.055, 0.005), 12)
    11.0
    """
    s_i = positive(image_distance, "image_distance")
    d = positive(aperture_diameter, "aperture_diameter")
    return working_f_number(d / (2.0 * s_i))


def _v(radius, wavelength, working_f):
    r = nonnegative(radius, "radius")
    lam = checked_wavelength(wavelength)
    n_w = positive(working_f, "working_f_number")
    return np.pi * r / (lam * n_w)


def airy_intensity(radius, wavelength, working_f):
    """The focused PSF of a circular aperture, ``PSF(r)`` (1/m^2, unit power).

    ``PSF = (pi / (4 lambda^2 N_w^2)) [2 J1(v)/v]^2`` with ``v = pi r / (lambda N_w)``: the peak is
    ``pi D^2 / (4 lambda^2 S_I^2)`` times the unit power (Born & Wolf 8.5.2).

    >>> peak = airy_intensity(0.0, 550e-9, 8.0)
    >>> round(peak * (4 * (550e-9 * 8.0) ** 2 / np.pi), 12)
    1.0
    """
    from scipy import special

    v = np.asarray(_v(radius, wavelength, working_f), float)
    lam, n_w = float(wavelength), float(working_f)
    with np.errstate(invalid="ignore", divide="ignore"):
        shape = np.where(v > 0, 2 * special.j1(v) / np.where(v > 0, v, 1.0), 1.0) ** 2
    return result(np.pi / (4 * lam**2 * n_w**2) * shape)


def airy_first_zero_radius(wavelength, working_f):
    """Radius of the first dark ring, ``j_1,1 lambda N_w / pi = 1.21967 lambda N_w`` (m).

    >>> round(airy_first_zero_radius(550e-9, 8.0) * 1e6, 4)
    5.3665
    """
    return result(AIRY_FIRST_ZERO / np.pi * checked_wavelength(wavelength) *
                  positive(working_f, "working_f_number"))


def airy_encircled_energy(radius, wavelength, working_f):
    """Fraction of the power within ``radius``: ``1 - J0(v)^2 - J1(v)^2`` (Rayleigh).

    >>> round(float(airy_encircled_energy(airy_first_zero_radius(550e-9, 8.0), 550e-9, 8.0)), 4)
    0.8378
    """
    from scipy import special

    v = _v(radius, wavelength, working_f)
    return result(1 - special.j0(v) ** 2 - special.j1(v) ** 2)


def cutoff_frequency(wavelength, working_f):
    """Incoherent cut-off frequency ``1 / (lambda N_w)`` (cycles per metre on the film).

    >>> round(cutoff_frequency(550e-9, 16.0) * 1e-3, 3)    # cycles per mm
    113.636
    """
    return result(1 / (checked_wavelength(wavelength) * positive(working_f, "working_f_number")))


def diffraction_mtf(frequency, wavelength, working_f):
    """MTF of an aberration-free circular pupil (Goodman 6.3):
    ``(2/pi) (phi - cos(phi) sin(phi))``, ``phi = arccos(nu / nu_c)``, 0 beyond the cut-off.

    >>> round(float(diffraction_mtf(0.5 * cutoff_frequency(550e-9, 16.0), 550e-9, 16.0)), 6)
    0.391002
    """
    nu = nonnegative(frequency, "frequency")
    s = np.clip(nu / cutoff_frequency(wavelength, working_f), 0.0, 1.0)
    phi = np.arccos(s)
    return result((2 / np.pi) * (phi - np.cos(phi) * np.sin(phi)))


def aperture_curvature(film_distance, object_distance=float("inf"), focal_length=float("inf")):
    """``c = 1/S_O + 1/z - 1/f``: the defocus curvature of the wave at the aperture seen from the film
    (1/m). 0 for a lens focused on the film; ``1/S_O + 1/z`` for a pinhole (``f = inf``).

    >>> round(aperture_curvature(0.05, float("inf"), 0.05), 12)
    0.0
    >>> aperture_curvature(0.05)
    20.0
    """
    z = float(positive(film_distance, "film_distance"))
    s_o = float(finite(object_distance, "object_distance")) if np.isfinite(object_distance) else math.inf
    f = float(focal_length) if np.isfinite(focal_length) else math.inf
    check(np.asarray(s_o), np.asarray(s_o > 0), "object_distance", "> 0 (+inf allowed)")
    return (0.0 if math.isinf(s_o) else 1 / s_o) + 1 / z - (0.0 if math.isinf(f) else 1 / f)


def fresnel_number(aperture_radius, curvature, wavelength):
    """``N_F = a^2 |c| / lambda``: the Fresnel zones the aperture spans (0: Fraunhofer, large: geometric).

    >>> round(fresnel_number(0.1e-3, 20.0, 500e-9), 6)     # 0.2 mm hole, 50 mm film, distant object
    0.4
    """
    a = float(positive(aperture_radius, "aperture_radius"))
    return a**2 * abs(float(finite(curvature, "curvature"))) / float(checked_wavelength(wavelength))


def circular_aperture_psf(radius, wavelength, aperture_radius, film_distance, curvature=0.0, nodes=None):
    """The incoherent PSF of a circular aperture on a film (1/m^2, unit power), Fresnel approximation.

    Parameters
    ----------
    radius : array_like
        Film radii (m) from the chief ray.
    wavelength, aperture_radius, film_distance : float
        ``lambda``, ``a``, ``z`` (m).
    curvature : float
        ``c`` (1/m), :func:`aperture_curvature`.
    nodes : int, optional
        Gauss-Legendre nodes in the aperture radius (default: enough for the phase's and the Bessel
        function's oscillations).

    The integral of the module docstring, by Gauss-Legendre quadrature in ``rho``. ``c = 0`` is the Airy
    pattern (:func:`airy_intensity` with ``N_w = z / 2a``).

    >>> a, z = 0.5e-3, 0.05
    >>> r = np.array([0.0, 10e-6])
    >>> np.allclose(circular_aperture_psf(r, 550e-9, a, z), airy_intensity(r, 550e-9, z / (2 * a)), rtol=1e-9)
    True
    """
    from scipy import special

    r = np.asarray(nonnegative(radius, "radius"), float)
    lam = float(checked_wavelength(wavelength))
    a = float(positive(aperture_radius, "aperture_radius"))
    z = float(positive(film_distance, "film_distance"))
    c = float(finite(curvature, "curvature"))
    flat = r.ravel()
    out = np.empty(flat.shape)
    zones = a**2 * abs(c) / lam
    chunk = 512                     # radii per block: the (radii x nodes) Bessel matrix stays small
    for start in range(0, flat.size, chunk):
        block = flat[start:start + chunk]
        oscillations = a * float(np.max(block, initial=0.0)) / (lam * z)   # J0's periods across the aperture
        n = int(nodes) if nodes else int(64 + 8 * zones + 8 * oscillations)
        x, w = np.polynomial.legendre.leggauss(n)
        rho = a * (x + 1) / 2
        w = w * a / 2
        phase = np.exp(-1j * np.pi * c * rho**2 / lam)
        bessel = special.j0(2 * np.pi * np.outer(block, rho) / (lam * z))
        field = (2 * np.pi / (lam * z)) * (bessel @ (phase * rho * w))
        out[start:start + chunk] = np.abs(field) ** 2 / (np.pi * a**2)
    return result(out.reshape(r.shape))


def encircled_energy(radius, wavelength, aperture_radius, film_distance, curvature=0.0, samples=4000):
    """Fraction of the PSF's power within ``radius`` (cumulative integral of :func:`circular_aperture_psf`).

    >>> round(float(encircled_energy(1.21967 * 550e-9 * 50, 550e-9, 0.5e-3, 0.05)), 3)
    0.838
    """
    r_max = float(np.max(nonnegative(radius, "radius")))
    grid = np.linspace(0.0, r_max, samples)
    psf = circular_aperture_psf(grid, wavelength, aperture_radius, film_distance, curvature)
    ring = 2 * np.pi * grid * psf
    cumulative = np.concatenate([[0.0], np.cumsum(0.5 * (ring[1:] + ring[:-1]) * np.diff(grid))])
    return result(np.interp(np.asarray(radius, float), grid, cumulative))


def encircled_energy_radius(fraction, wavelength, aperture_radius, film_distance, curvature=0.0):
    """Radius (m) that holds ``fraction`` of the PSF's power.

    >>> round(encircled_energy_radius(0.5, 550e-9, 0.5e-3, 0.05) / (550e-9 * 50), 3)   # Airy: v = 1.680
    0.535
    """
    fraction = float(fraction)
    check(np.asarray(fraction), np.asarray(0 < fraction < 0.99), "fraction", "in (0, 0.99)")
    lam, a, z = float(checked_wavelength(wavelength)), float(aperture_radius), float(film_distance)
    # the geometric blur radius and the diffraction scale bound the search
    r_max = 1.5 * a * abs(float(curvature)) * z + 30 * lam * z / (2 * a)
    grid = np.linspace(0.0, r_max, 4000)
    ee = encircled_energy(grid, lam, a, z, curvature, samples=4000)
    # the EE of the Fresnel PSF approaches 1 from below; find the first crossing
    index = int(np.argmax(ee >= fraction))
    if ee[index] < fraction:
        raise ValueError(f"fraction = {fraction!r} is out of range: not reached within {r_max:.3g} m")
    return float(np.interp(fraction, ee[index - 1:index + 1], grid[index - 1:index + 1])) if index else 0.0


def pinhole_blur_diameter_wave(pinhole_diameter, image_distance, wavelength, object_distance=float("inf"),
                               fraction=0.5):
    """Blur of a pinhole image in the wave model: the diameter holding ``fraction`` of the power (m).

    The default, the half-power diameter, is finite for every pattern (the Airy pattern's second moment is
    not) and well conditioned (the encircled energy is flat near the dark rings, so a fraction near 0.838
    is not): ``1.0696 lambda N_w`` in the Fraunhofer limit, ``d (1 - M) / sqrt(2)`` in the geometric one
    (a uniform disk).
    """
    a = float(positive(pinhole_diameter, "pinhole_diameter")) / 2
    c = aperture_curvature(image_distance, object_distance)
    return 2 * encircled_energy_radius(fraction, wavelength, a, image_distance, c)


def optimal_pinhole(image_distance, wavelength, object_distance=float("inf"), fraction=0.5):
    """The pinhole diameter (m) of the smallest wave-model blur (:func:`pinhole_blur_diameter_wave`), and
    that blur: ``(d_opt, blur)``. A bounded scalar minimisation over ``0.2 to 5 sqrt(lambda z)``."""
    from scipy import optimize

    z = float(positive(image_distance, "image_distance"))
    lam = float(checked_wavelength(wavelength))
    scale = math.sqrt(lam * z)
    best = optimize.minimize_scalar(lambda d: pinhole_blur_diameter_wave(d * scale, z, lam, object_distance,
                                                                         fraction),
                                    bounds=(0.2, 5.0), method="bounded", options={"xatol": 1e-5})
    return float(best.x * scale), float(best.fun)


def rayleigh_pinhole_diameter(image_distance, wavelength):
    """Rayleigh's (1891) pinhole: ``d = 1.9 sqrt(lambda S_I)`` (a rule, not an optimum of any stated measure).

    >>> round(rayleigh_pinhole_diameter(0.05, 550e-9) * 1e6, 2)
    315.08
    """
    return 1.9 * math.sqrt(float(checked_wavelength(wavelength)) * float(positive(image_distance,
                                                                                     "image_distance")))


def petzval_pinhole_diameter(image_distance, wavelength):
    """Petzval's pinhole: ``d = sqrt(2 lambda S_I)`` (a rule).

    >>> round(petzval_pinhole_diameter(0.05, 550e-9) * 1e6, 2)
    234.52
    """
    return math.sqrt(2 * float(checked_wavelength(wavelength)) * float(positive(image_distance,
                                                                                   "image_distance")))


def fraunhofer_angle_quantiles(samples: int = 1 << 16, v_max: float = 2000.0) -> tuple[np.ndarray, float]:
    """The inverse of the Airy encircled energy: ``v(u)`` on ``u = (0, ..., 1) * EE(v_max)`` for sampling
    deflections (``sin(theta) = v lambda / (pi D)``), and the power beyond ``v_max`` that the table omits.

    Returns ``(table, omitted)``: ``samples + 1`` values of ``v`` at equally spaced ``u`` from 0 to
    ``EE(v_max)``, and ``1 - EE(v_max)`` (about ``2 / (pi v_max)``).
    """
    from scipy import special

    # the EE rises as v^2/4 near 0 and as 1 - 2/(pi v) far out: a grid dense in log v
    v = np.concatenate([[0.0], np.geomspace(1e-4, v_max, 400_000)])
    ee = 1 - special.j0(v) ** 2 - special.j1(v) ** 2
    ee = np.maximum.accumulate(ee)
    top = float(ee[-1])
    u = np.linspace(0.0, top, samples + 1)
    return np.interp(u, ee, v), 1 - top
