"""
Photometry helpers
==================

Conversions between photometric quantities (cd/m^2, lux) and radiometric ones
(W m^-2 sr^-1, W/m^2) for a stated spectrum, computed with colour-science:
``X_v = K(S) X_e`` where ``K(S)`` is the luminous efficacy (lm/W) of the
spectral distribution ``S`` for the CIE 1924 photopic observer.

The physical constants every spectral integral of imageform uses live here, once:
:data:`PLANCK_CONSTANT`, :data:`SPEED_OF_LIGHT` (exact in the SI since 2019),
:data:`H_C` (photons per joule at ``lambda`` are ``lambda / H_C``) and
:data:`MAX_LUMINOUS_EFFICACY` ``K_m`` (683 lm/W, the SI definition of the
candela, the constant colour-science uses too).

imageform's "white" is CIE illuminant **E** (equal energy per unit wavelength)
over 360-830 nm, the spectrum of a constant spectral emitter in Mitsuba's
spectral variants; colour-science gives it an efficacy of about 155 lm/W
(:func:`luminous_efficacy` computes it on the installed version).

References
----------
:cite:`CIE2004` CIE 15:2004, *Colorimetry*, 3rd ed.

:cite:`colour` colour-science, ``colour.luminous_efficacy``.

:cite:`SI2019` BIPM, *The International System of Units (SI)*, 9th ed. (2019), table 1: the defining
constants ``h = 6.62607015e-34 J s``, ``c = 299792458 m/s``, ``K_cd = 683 lm/W``.
"""

from __future__ import annotations

import functools
import warnings

import numpy as np

from .. import _lazy
from ._validation import as_float_array, check, result

__all__ = [
    "WHITE",
    "PLANCK_CONSTANT",
    "SPEED_OF_LIGHT",
    "H_C",
    "MAX_LUMINOUS_EFFICACY",
    "spectral_distribution",
    "luminous_efficacy",
    "luminance_to_radiance",
    "radiance_to_luminance",
    "illuminance_to_irradiance",
    "irradiance_to_illuminance",
    "electrons_per_lumen_second",
    "electrons_per_joule",
]

WHITE = "E"
"""Name of the spectrum assumed for "white" sources: CIE illuminant E."""

PLANCK_CONSTANT = 6.62607015e-34
"""h, J s (SI 2019, exact)."""
SPEED_OF_LIGHT = 299792458.0
"""c, m/s (SI 2019, exact)."""
H_C = PLANCK_CONSTANT * SPEED_OF_LIGHT
"""h c, J m: a photon of wavelength ``lambda`` (m) carries ``H_C / lambda`` joules."""
MAX_LUMINOUS_EFFICACY = 683.0
"""K_m, lm/W: the photopic luminous efficacy of 540 THz light (SI 2019, exact); colour-science's
``CONSTANT_K_M``."""



def spectral_distribution(spectrum=WHITE):
    """A colour-science ``SpectralDistribution`` from a name or an object.

    Parameters
    ----------
    spectrum : str or colour.SpectralDistribution
        A CIE illuminant name known to ``colour.SDS_ILLUMINANTS`` (``"E"``,
        ``"D65"``, ``"A"``, ...), or a spectral distribution.
    """
    colour = _lazy.colour()
    if isinstance(spectrum, str):
        if spectrum == "E":
            return colour.sd_ones(colour.SpectralShape(360, 830, 1))
        if spectrum not in colour.SDS_ILLUMINANTS:
            raise ValueError(f"spectrum = {spectrum!r} is not a known illuminant: "
                             f"use one of {sorted(colour.SDS_ILLUMINANTS)[:12]}... or a SpectralDistribution")
        return colour.SDS_ILLUMINANTS[spectrum]
    if isinstance(spectrum, colour.SpectralDistribution):
        return spectrum
    raise ValueError(f"spectrum = {spectrum!r} is invalid: must be an illuminant name or a "
                     "colour.SpectralDistribution")


@functools.lru_cache(maxsize=32)
def _efficacy_by_name(name):
    colour = _lazy.colour()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return float(colour.luminous_efficacy(spectral_distribution(name)))


def luminous_efficacy(spectrum=WHITE):
    """Luminous efficacy ``K`` (lm/W) of a spectrum, via ``colour.luminous_efficacy``.

    Examples
    --------
    >>> 150 < luminous_efficacy("E") < 200
    True
    """
    if isinstance(spectrum, str):
        return _efficacy_by_name(spectrum)
    colour = _lazy.colour()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return float(colour.luminous_efficacy(spectral_distribution(spectrum)))


def _nonnegative(value, name):
    array = as_float_array(value, name)
    return check(array, (array >= 0) & np.isfinite(array), name, ">= 0 and finite")


def luminance_to_radiance(luminance, spectrum=WHITE):
    """Radiance (W m^-2 sr^-1) of a source of ``luminance`` (cd/m^2) and given spectrum.

    Examples
    --------
    >>> round(luminance_to_radiance(luminous_efficacy("D65"), "D65"), 12)
    1.0
    """
    return result(_nonnegative(luminance, "luminance") / luminous_efficacy(spectrum))


def radiance_to_luminance(radiance, spectrum=WHITE):
    """Luminance (cd/m^2) of a source of ``radiance`` (W m^-2 sr^-1).

    Examples
    --------
    >>> round(radiance_to_luminance(1.0, "E") / luminous_efficacy("E"), 12)
    1.0
    """
    return result(_nonnegative(radiance, "radiance") * luminous_efficacy(spectrum))


def illuminance_to_irradiance(illuminance, spectrum=WHITE):
    """Irradiance (W/m^2) for ``illuminance`` (lux) of a given spectrum.

    Examples
    --------
    >>> round(illuminance_to_irradiance(luminous_efficacy("E")), 12)
    1.0
    """
    return result(_nonnegative(illuminance, "illuminance") / luminous_efficacy(spectrum))


def irradiance_to_illuminance(irradiance, spectrum=WHITE):
    """Illuminance (lux) for ``irradiance`` (W/m^2) of a given spectrum.

    Examples
    --------
    >>> round(irradiance_to_illuminance(1.0) / luminous_efficacy(), 12)
    1.0
    """
    return result(_nonnegative(irradiance, "irradiance") * luminous_efficacy(spectrum))


# ------------------------------------------------------------------ photons (for the sensor model)
def _quantum_efficiency_weights(wavelengths_nm, quantum_efficiency):
    """eta(lambda) on a wavelength grid: a constant, or a table ``[[nm, qe], ...]`` interpolated linearly
    (zero outside the table)."""
    if np.ndim(quantum_efficiency) == 0:
        return np.full_like(wavelengths_nm, float(quantum_efficiency))
    table = as_float_array(quantum_efficiency, "quantum_efficiency")
    return np.interp(wavelengths_nm, table[:, 0], table[:, 1], left=0.0, right=0.0)


@functools.lru_cache(maxsize=64)
def _photon_integrals(name, qe_key):
    colour = _lazy.colour()
    sd = spectral_distribution(name).copy().align(colour.SpectralShape(360, 830, 1))
    lam = np.asarray(sd.wavelengths, float)
    s = np.asarray(sd.values, float)
    qe = _quantum_efficiency_weights(lam, qe_key if not isinstance(qe_key, tuple) else np.array(qe_key))
    cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"].copy().align(colour.SpectralShape(360, 830, 1))
    y_bar = np.asarray(cmfs.values, float)[:, 1]
    photons = np.trapezoid(s * qe * lam * 1e-9 / H_C, lam)   # electrons per unit of S
    luminous = MAX_LUMINOUS_EFFICACY * np.trapezoid(s * y_bar, lam)
    radiant = np.trapezoid(s, lam)
    return float(photons), float(luminous), float(radiant)


def _qe_key(quantum_efficiency):
    if np.ndim(quantum_efficiency) == 0:
        return float(quantum_efficiency)
    return tuple(map(tuple, np.asarray(quantum_efficiency, float).tolist()))


def electrons_per_lumen_second(spectrum=WHITE, quantum_efficiency=1.0):
    """Photo-electrons per lumen per second of light of ``spectrum`` (1/(lm s)).

    ``int S(l) eta(l) l/(h c) dl / (K_m int S(l) y_bar(l) dl)`` over 360-830 nm with colour-science's
    CIE 1931 2-degree observer and constants (``K_m`` = 683 lm/W); ``quantum_efficiency = 1`` gives
    photons. A lux on a pixel of area A for a time t gives ``A t`` times this.

    Examples
    --------
    >>> round(electrons_per_lumen_second("E") / 1e16, 4)   # (1/155.3 J per lm) x 2.995e18 photons per J
    1.9289
    """
    photons, luminous, _ = _photon_integrals(spectrum if isinstance(spectrum, str) else spectrum,
                                             _qe_key(quantum_efficiency))
    return photons / luminous


def electrons_per_joule(spectrum=WHITE, quantum_efficiency=1.0):
    """Photo-electrons per joule of light of ``spectrum`` in 360-830 nm: ``int S eta l/(hc) / int S`` (1/J).

    Examples
    --------
    >>> round(electrons_per_joule("E") / 1e18, 4)          # mean photon energy: that of 595 nm
    2.9953
    """
    photons, _, radiant = _photon_integrals(spectrum if isinstance(spectrum, str) else spectrum,
                                            _qe_key(quantum_efficiency))
    return photons / radiant
