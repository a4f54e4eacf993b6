"""
The ColorChecker: reference colours, a camera's patch responses, Delta E 2000
============================================================================

The 24 patches are colour-science's ``ColorChecker N Ohta`` spectral reflectances, in the chart's standard
order (dark skin first, the six greys last), on the scene's grid: the same spectra, illuminants and
integrals the renderer uses (:mod:`imageform.spectra`), so the ISP's references are those of the
scene the camera saw:

- **reference colour** of a patch under an illuminant (:func:`reference_xyz`): its CIE 1931 XYZ under that
  illuminant (perfect reflector ``Y = 1``, :func:`~imageform.spectra.reflectance_xyz`), adapted to the
  sRGB white (D65's chromaticity) by the Bradford transform (:func:`~imageform.spectra.bradford`; the
  camera's white balance does the same adaptation), then CIE L*a*b* with the D65 white (:func:`reference_lab`);
- **measured colour** (:func:`measured_lab`): linear sRGB from the image processing, to XYZ with the sRGB
  matrix (D65 white), scaled so that the white patch's Y equals its reference Y (exposure is not a colour
  error), then L*a*b* with the D65 white;
- **camera responses** (:func:`camera_responses`): the noise-free response of each filter to each patch,
  ``r_c = integral E(lambda) rho(lambda) lambda / (h c) s_c(lambda) d lambda`` with ``E`` the illuminant's
  relative spectral power, ``rho`` the reflectance and ``s_c`` the per-photon sensitivity: the sensor's
  photo-electron integral :func:`~imageform.sensor.spectral.photo_electron_rate` of the irradiance ``E rho``
  (the product of the two tables sampled every :data:`QUADRATURE_STEP_NM`); only ratios are used;
- **Delta E 2000** (:func:`delta_e_2000`): CIEDE2000 of colour-science.

References
----------
:cite:`Ohta1997` N. Ohta, "The basis of color reproduction engineering" (1997): the ColorChecker spectral
reflectances carried by colour-science (``colour.SDS_COLOURCHECKERS["ColorChecker N Ohta"]``).
:cite:`Lam1985` K. M. Lam, "Metamerism and colour constancy", PhD thesis, University of Bradford (1985): the
Bradford chromatic adaptation transform.
:cite:`CIE15` CIE 15:2004, *Colorimetry*, 3rd ed.: CIE 1931 XYZ and CIE L*a*b*.
:cite:`Sharma2005` G. Sharma, W. Wu, E. N. Dalal, "The CIEDE2000 color-difference formula: implementation
notes, supplementary test data, and mathematical observations", Color Res. Appl. 30 (2005) 21-30.
:cite:`IEC61966` IEC 61966-2-1:1999, the sRGB colour space (primaries, D65 white).
"""

from __future__ import annotations

import numpy as np

from .. import _lazy
from .. import spectra as _spectra
from ..sensor.spectral import photo_electron_rate
from ..spectra import xyz_from_linear_srgb

__all__ = ["CHART", "PATCH_NAMES", "GREY_PATCHES", "WHITE_PATCH", "REFERENCE_WHITE", "OBSERVER",
           "QUADRATURE_STEP_NM", "check_illuminant", "reflectances", "reference_xyz",
           "reference_lab", "camera_responses", "white_response",
           "lab_from_xyz", "measured_lab", "delta_e_2000", "chroma", "srgb_white_xyz"]

CHART = _spectra.CHART
"""The chart of ``colour.SDS_COLOURCHECKERS`` whose spectral reflectances are used."""

REFERENCE_WHITE = "D65"
"""The white every reference colour is adapted to, and the white of L*a*b* (the sRGB white)."""

OBSERVER = "CIE 1931 2 Degree Standard Observer"
"""colour-science's observer whose chromaticity of :data:`REFERENCE_WHITE` is the sRGB and L*a*b* white."""

QUADRATURE_STEP_NM = 0.25
"""Step (nm) on which the product ``E rho`` of the illuminant and the reflectance (both linear between the
grid's 1 nm nodes, as Mitsuba's spectra) is sampled for :func:`photo_electron_rate`, which reads it linearly.
The product is quadratic on each 1 nm step; read linearly on steps ``h`` its error is ``h^2 / 8`` of its
second derivative, ``(0.25)^2 / 4 a b`` for relative slopes ``a, b`` per nm (about 1e-2 each for these
tables): below 1e-5 of the response."""



PATCH_NAMES = _spectra.patch_names()
"""The 24 patch names, standard order (4 rows of 6, dark skin top left)."""

GREY_PATCHES = PATCH_NAMES[18:]
"""The six neutral patches, white to black."""

WHITE_PATCH = PATCH_NAMES.index("white 9.5 (.05 D)")
"""Index of the white patch (the measured colours are normalised on its Y)."""


def check_illuminant(name) -> str:
    """``name`` if it is an illuminant of the scene's spectra (:func:`imageform.spectra.illuminant`),
    else a one-line ``ValueError``.

    >>> check_illuminant("D65")
    'D65'
    """
    return _spectra.check_illuminant(name, "illuminant")


def reflectances() -> list:
    """The 24 patches' spectral reflectances (:class:`~imageform.spectra.Spectrum`, standard order)."""
    return [_spectra.colorchecker_patch(name) for name in PATCH_NAMES]


def srgb_white_xyz() -> np.ndarray:
    """XYZ of the sRGB (and L*a*b*) white: D65's chromaticity with Y = 1."""
    colour = _lazy.colour()
    return np.asarray(colour.xy_to_XYZ(colour.CCS_ILLUMINANTS[OBSERVER][REFERENCE_WHITE]), float)


def reference_xyz(illuminant: str = "D65") -> np.ndarray:
    """24 x 3 XYZ of the patches under ``illuminant``, Bradford-adapted to the D65 white (perfect white Y = 1).

    Examples
    --------
    >>> xyz = reference_xyz("A")
    >>> xyz.shape, bool(abs(xyz[WHITE_PATCH, 1] - 0.90) < 0.02)
    ((24, 3), True)
    """
    check_illuminant(illuminant)
    xyz = np.array([_spectra.reflectance_xyz(rho, illuminant) for rho in reflectances()])
    return _spectra.bradford(xyz, _spectra.white_xyz(illuminant), srgb_white_xyz())


def lab_from_xyz(xyz) -> np.ndarray:
    """CIE L*a*b* of XYZ (white Y = 1) with the D65 white."""
    colour = _lazy.colour()
    return np.asarray(colour.XYZ_to_Lab(np.asarray(xyz, float), colour.CCS_ILLUMINANTS[OBSERVER][REFERENCE_WHITE]),
                      float)


def reference_lab(illuminant: str = "D65") -> np.ndarray:
    """24 x 3 reference L*a*b* of the patches under ``illuminant`` (see the module docstring).

    >>> lab = reference_lab("D65")
    >>> bool(abs(lab[WHITE_PATCH, 1]) < 1.5 and abs(lab[WHITE_PATCH, 2]) < 3)
    True
    """
    return lab_from_xyz(reference_xyz(illuminant))



def measured_lab(rgb, illuminant: str = "D65") -> np.ndarray:
    """L*a*b* of 24 x 3 measured linear sRGB patch values, normalised on the white patch's Y.

    The scale makes the white patch's Y equal its reference Y under ``illuminant`` (exposure is not a colour
    error; the contract's rule).
    """
    xyz = xyz_from_linear_srgb(rgb)
    if xyz.shape != (len(PATCH_NAMES), 3):
        raise ValueError(f"rgb of shape {np.shape(rgb)} is invalid: must be 24 x 3 (the patches, standard order)")
    if not xyz[WHITE_PATCH, 1] > 0:
        raise ValueError(f"the white patch's Y = {xyz[WHITE_PATCH, 1]!r} is invalid: must be > 0 to normalise on")
    scale = reference_xyz(illuminant)[WHITE_PATCH, 1] / xyz[WHITE_PATCH, 1]
    return lab_from_xyz(xyz * scale)


def delta_e_2000(lab_a, lab_b) -> np.ndarray:
    """CIEDE2000 colour differences of L*a*b* rows (colour-science).

    The first pair of Sharma et al.'s test data (Table 1) gives 2.0425:

    >>> round(float(delta_e_2000([50.0, 2.6772, -79.7751], [50.0, 0.0, -82.7485])), 4)
    2.0425
    """
    return np.asarray(_lazy.colour().delta_E(np.asarray(lab_a, float), np.asarray(lab_b, float),
                                              method="CIE 2000"), float)


def chroma(lab) -> np.ndarray:
    """C*ab = sqrt(a*^2 + b*^2) of L*a*b* rows (CIE 15:2004)."""
    lab = np.asarray(lab, float)
    return np.hypot(lab[..., 1], lab[..., 2])


def camera_responses(sensitivity, illuminant: str, spectra=None) -> np.ndarray:
    """Noise-free responses (N x 3, arbitrary common scale) of the sensor's three filters to reflectances under
    ``illuminant``: ``integral E rho lambda / (h c) s_c d lambda`` (module docstring).

    Parameters
    ----------
    sensitivity : imageform.sensor.spectral.SpectralSensitivity
        ``wavelengths`` (m, increasing) and ``curves`` (N x 3, per photon).
    illuminant : str
        An illuminant of :func:`imageform.spectra.illuminant`.
    spectra : sequence of imageform.spectra.Spectrum, optional
        Reflectances on the scene's grid; default the 24 patches (:func:`reflectances`).
    """
    check_illuminant(illuminant)
    grid = _spectra.GRID_NM
    nm = np.linspace(grid[0], grid[-1], int(round((grid[-1] - grid[0]) / QUADRATURE_STEP_NM)) + 1)
    power = np.interp(nm, grid, _spectra.illuminant(illuminant).values)
    spectra = reflectances() if spectra is None else spectra
    rows = [photo_electron_rate(sensitivity, nm, power * np.interp(nm, grid, np.asarray(rho.values, float)))
            for rho in spectra]
    return np.asarray(rows, float)


def white_response(sensitivity, illuminant: str) -> np.ndarray:
    """The three filters' responses to a perfect reflector under ``illuminant`` (same scale as
    :func:`camera_responses`): the white the white balance divides by."""
    flat = _spectra.Spectrum("perfect reflector", np.ones_like(_spectra.GRID_NM))
    return camera_responses(sensitivity, illuminant, [flat])[0]
