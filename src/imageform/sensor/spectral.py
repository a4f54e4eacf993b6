"""
The colour sensor's spectral sensitivities: curves per photon, and the spectral integral they define
===================================================================================================

A colour sensor's filter ``k`` (R, G or B) turns photons of wavelength ``lambda`` into photo-electrons
with probability ``eta_k(lambda)``: its curve, the relative spectral response per photon times the
sensor's quantum efficiency. A pixel under that filter, lit by the spectral film irradiance
``E(lambda)`` (W m^-2 nm^-1), collects on average

    dN_k/dt = A int E(lambda) eta_k(lambda) lambda / (h c) dlambda     electrons per second

(``A`` the pixel area; ``lambda / (h c)`` photons per joule at ``lambda``). :func:`photo_electron_rate`
computes that integral on its own (numpy, no renderer): it is the independent reference the render's
``S.R``, ``S.G``, ``S.B`` channels are checked against.

Where the curves come from (:func:`load_sensitivity`):

- a camera of colour-science's ``colour.MSDS_CAMERA_SENSITIVITIES`` (the NPL measurements of Darrodi et
  al. 2015: "Nikon 5100 (NPL)", "Sigma SDMerill (NPL)"). These are relative spectral *responsivities*:
  the camera's raw response to monochromator light of known spectral radiance measured in watts, so
  response per unit radiant energy (each channel scaled to a peak of 1). A response per watt ``r_W``
  is a response per photon ``r_W h c / lambda``: the curves are multiplied by ``lambda`` (the constant
  ``h c`` goes into the scaling below) before anything else;
- a CSV file ``wavelength_nm, r, g, b``: relative responses *per photon*, used as they are (a header
  line is allowed; wavelengths increasing, in 360-830 nm, values >= 0).

The curves (N x 3 on increasing wavelengths, linear between samples, zero outside) are then scaled
together so that their largest value over all three channels is ``quantum_efficiency`` (the channels
keep their ratios), and an ideal short-pass filter ``ir_cut`` (nm) sets them to zero above its edge
(the curves end at the edge, with their value there).

References
----------
:cite:`Darrodi2015` M. M. Darrodi, G. Finlayson, T. Goodman, M. Mackiewicz, "Reference data set for
camera spectral sensitivity estimation", J. Opt. Soc. Am. A 32(3), 381-391 (2015).

:cite:`colour` colour-science, ``colour.MSDS_CAMERA_SENSITIVITIES``.

:cite:`EMVA1288` EMVA Standard 1288, release 4.0 (2021), section 2 (photons, electrons, quantum efficiency).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import _lazy
from ..optics.photometry import H_C
from ..spectra import piecewise_linear_integral

__all__ = ["SpectralSensitivity", "load_sensitivity", "photo_electron_rate", "photo_electrons_per_joule",
           "camera_names", "CHANNEL_NAMES",
           "MIN_WAVELENGTH_NM", "MAX_WAVELENGTH_NM", "PER_WATT_SOURCES"]

CHANNEL_NAMES = ("R", "G", "B")
MIN_WAVELENGTH_NM = 360.0
"""Shortest wavelength of the scene's spectra (Mitsuba's ``MI_CIE_MIN``; the CIE tables' range)."""
MAX_WAVELENGTH_NM = 830.0
"""Longest wavelength of the scene's spectra (Mitsuba's ``MI_CIE_MAX``)."""

PER_WATT_SOURCES = ("NPL",)
"""Cameras of colour-science whose name holds one of these tags have curves per watt (converted to per photon)."""




def camera_names() -> tuple:
    """The cameras of ``colour.MSDS_CAMERA_SENSITIVITIES`` (canonical names only)."""
    return tuple(name for name in _lazy.colour().MSDS_CAMERA_SENSITIVITIES if "(" in name)


@dataclass(frozen=True, eq=False)
class SpectralSensitivity:
    """The curves of a colour sensor's three filters, electrons per photon.

    Attributes
    ----------
    name : str
        The camera's name, or the CSV file's path.
    wavelengths : numpy.ndarray
        m, increasing (N,).
    curves : numpy.ndarray
        (N, 3): for R, G, B the electrons per photon at each wavelength, after ``quantum_efficiency``
        scaling and the ``ir_cut`` (linear between samples, zero outside them). Read-only.
    quantum_efficiency : float
        The largest value of ``curves`` before the ir cut.
    ir_cut : float or None
        m, the short-pass edge, or None.

    Examples
    --------
    >>> s = load_sensitivity("Nikon 5100 (NPL)", quantum_efficiency=0.5)
    >>> s.channel_names, s.curves.shape[1], round(float(s.curves.max()), 12)
    (('R', 'G', 'B'), 3, 0.5)
    """

    name: str
    wavelengths: np.ndarray
    curves: np.ndarray
    quantum_efficiency: float = 1.0
    ir_cut: float | None = None
    channel_names: tuple = field(default=CHANNEL_NAMES, init=False)

    @property
    def wavelengths_nm(self) -> np.ndarray:
        return self.wavelengths * 1e9

    def table(self) -> dict:
        """The sensitivity for sidecars and headers (nm at the edge)."""
        def nm(metres):           # m -> nm, without the rounding of the conversion (1e-12 nm)
            return round(float(metres) * 1e9, 9)

        return {"name": self.name, "quantum_efficiency": self.quantum_efficiency,
                "ir_cut": None if self.ir_cut is None else nm(self.ir_cut),
                "wavelength_range": [nm(self.wavelengths[0]), nm(self.wavelengths[-1])],
                "per_photon": True}

    def curve(self, channel: str) -> np.ndarray:
        """The (N,) curve of ``channel`` ("R", "G" or "B")."""
        if channel not in CHANNEL_NAMES:
            raise ValueError(f"channel = {channel!r} is invalid: must be one of R, G, B")
        return self.curves[:, CHANNEL_NAMES.index(channel)]


def _fail(what, value, why):
    raise ValueError(f"sensor.{what} = {value!r} is invalid: {why}")


def _read_csv(path: Path):
    rows = []
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as error:
        _fail("spectral_sensitivity", str(path), f"cannot be read ({type(error).__name__})")
    for number, row in enumerate(csv.reader(text.splitlines()), start=1):
        if not row or all(not cell.strip() for cell in row) or row[0].lstrip().startswith("#"):
            continue
        try:
            values = [float(cell) for cell in row]
        except ValueError:
            if not rows and number == 1:
                continue                       # a header line
            _fail("spectral_sensitivity", str(path), f"line {number} is not four numbers: {','.join(row)[:60]!r}")
        if len(values) != 4:
            _fail("spectral_sensitivity", str(path), f"line {number} has {len(values)} columns; must be "
                  "wavelength_nm, r, g, b")
        rows.append(values)
    if len(rows) < 2:
        _fail("spectral_sensitivity", str(path), "needs at least two rows of wavelength_nm, r, g, b")
    return np.array(rows, float)


def _check_table(what, name, nm, values):
    if not np.all(np.isfinite(nm)) or not np.all(np.isfinite(values)):
        _fail(what, name, "holds a value that is not finite")
    steps = np.diff(nm)
    if np.any(steps <= 0):
        i = int(np.argmax(steps <= 0)) + 1
        _fail(what, name, f"wavelengths must increase (row {i}: {nm[i]:g} nm after {nm[i - 1]:g} nm)")
    if nm[0] < MIN_WAVELENGTH_NM or nm[-1] > MAX_WAVELENGTH_NM:
        _fail(what, name, f"wavelengths {nm[0]:g}-{nm[-1]:g} nm go outside {MIN_WAVELENGTH_NM:g}-"
              f"{MAX_WAVELENGTH_NM:g} nm, where the scene's spectra are defined")
    if np.any(values < 0):
        _fail(what, name, "a value is negative: responses must be >= 0")
    if not np.any(values > 0):
        _fail(what, name, "every value is 0")


def load_sensitivity(spec, quantum_efficiency=None, ir_cut=None) -> SpectralSensitivity:
    """The curves of a camera of colour-science or of a CSV file, per photon (see the module docstring).

    Parameters
    ----------
    spec : str or path
        A name of ``colour.MSDS_CAMERA_SENSITIVITIES`` (e.g. ``"Nikon 5100 (NPL)"``) or a CSV file
        ``wavelength_nm, r, g, b`` (relative responses per photon).
    quantum_efficiency : float, optional
        Electrons per photon at the largest value of the three curves, in (0, 1]; None: 1.
    ir_cut : float, optional
        nm, an ideal short-pass edge in 360-830 nm: the curves are zero above it.

    Examples
    --------
    >>> s = load_sensitivity("Nikon 5100 (NPL)", quantum_efficiency=0.6, ir_cut=680)
    >>> float(s.wavelengths_nm[-1]), float(s.curves[-1].max()) > 0
    (680.0, True)
    """
    colour = _lazy.colour()
    if quantum_efficiency is None:
        qe = 1.0
    else:
        if isinstance(quantum_efficiency, bool) or not isinstance(quantum_efficiency, (int, float, np.number)) \
                or not math.isfinite(float(quantum_efficiency)) or not 0 < float(quantum_efficiency) <= 1:
            raise ValueError(f"sensor.quantum_efficiency = {quantum_efficiency!r} is out of range: with "
                             "spectral_sensitivity it must be one number in (0, 1] (the peak of the curves)")
        qe = float(quantum_efficiency)
    if isinstance(spec, str) and spec in colour.MSDS_CAMERA_SENSITIVITIES:
        msds = colour.MSDS_CAMERA_SENSITIVITIES[spec]
        name = msds.name
        nm = np.asarray(msds.wavelengths, float)
        values = np.asarray(msds.values, float)
        _check_table("spectral_sensitivity", name, nm, values)
        if any(tag in name for tag in PER_WATT_SOURCES):
            values = values * nm[:, None]      # per watt -> per photon: r_W h c / lambda (constants scaled below)
    elif isinstance(spec, (str, Path)) and (str(spec).lower().endswith(".csv") or Path(spec).is_file()):
        path = Path(spec)
        if not path.is_file():
            _fail("spectral_sensitivity", str(spec), "is not a file (a CSV wavelength_nm, r, g, b)")
        name = str(path)
        table = _read_csv(path)
        nm, values = table[:, 0], table[:, 1:]
        _check_table("spectral_sensitivity", name, nm, values)
    else:
        known = ", ".join(repr(n) for n in camera_names())
        raise ValueError(f"sensor.spectral_sensitivity = {spec!r} is invalid: must be a camera of "
                         f"colour.MSDS_CAMERA_SENSITIVITIES ({known}) or a CSV file wavelength_nm, r, g, b")
    values = values / values.max() * qe
    cut = None
    if ir_cut is not None:
        if isinstance(ir_cut, bool) or not isinstance(ir_cut, (int, float, np.number)) \
                or not math.isfinite(float(ir_cut)) or not MIN_WAVELENGTH_NM < float(ir_cut) <= MAX_WAVELENGTH_NM:
            raise ValueError(f"sensor.ir_cut = {ir_cut!r} is out of range: must be a wavelength in nm in "
                             f"({MIN_WAVELENGTH_NM:g}, {MAX_WAVELENGTH_NM:g}]")
        cut = float(ir_cut)
        if cut <= nm[0]:
            raise ValueError(f"sensor.ir_cut = {ir_cut!r} is out of range: the curves start at {nm[0]:g} nm, so "
                             "nothing would pass; must be above it")
        if cut < nm[-1]:
            edge = np.array([np.interp(cut, nm, values[:, k]) for k in range(3)])
            keep = nm < cut
            nm = np.append(nm[keep], cut)
            values = np.vstack([values[keep], edge])
    wavelengths = nm * 1e-9
    curves = np.ascontiguousarray(values)
    wavelengths.flags.writeable = False
    curves.flags.writeable = False
    return SpectralSensitivity(name=name, wavelengths=wavelengths, curves=curves, quantum_efficiency=qe,
                               ir_cut=None if cut is None else cut * 1e-9)




def photo_electron_rate(sensitivity: SpectralSensitivity, wavelengths_nm, spectral_irradiance,
                        pixel_area: float = 1.0) -> np.ndarray:
    """Mean photo-electrons per second of a pixel under each filter, lit by a spectral film irradiance.

    ``A int E(lambda) eta_k(lambda) lambda / (h c) dlambda`` for k = R, G, B: exact for the piecewise-linear
    tables (see :func:`piecewise_linear_integral`), with ``h c`` = :data:`imageform.optics.photometry.H_C`.

    Parameters
    ----------
    sensitivity : SpectralSensitivity
    wavelengths_nm : array_like
        nm, increasing: where ``spectral_irradiance`` is given (linear between, zero outside).
    spectral_irradiance : array_like
        W m^-2 nm^-1 at the film, >= 0.
    pixel_area : float
        m^2, > 0 (1: the rate per m^2).

    Returns
    -------
    numpy.ndarray
        (3,) electrons per second for R, G, B.

    Examples
    --------
    A flat 1e-3 W m^-2 nm^-1 over 360-830 nm on a 4 um pixel: through the Nikon curves green collects most:

    >>> s = load_sensitivity("Nikon 5100 (NPL)", quantum_efficiency=0.5)
    >>> rate = photo_electron_rate(s, [360, 830], [1e-3, 1e-3], pixel_area=16e-12)
    >>> int(np.argmax(rate))
    1
    """
    nm = np.asarray(wavelengths_nm, float)
    e = np.asarray(spectral_irradiance, float)
    if nm.ndim != 1 or e.shape != nm.shape or nm.size < 2:
        raise ValueError(f"spectral_irradiance: needs as many values as wavelengths_nm (>= 2); got {e.shape} "
                         f"and {nm.shape}")
    if np.any(np.diff(nm) <= 0):
        raise ValueError("wavelengths_nm is invalid: wavelengths must increase")
    if np.any(e < 0) or not np.all(np.isfinite(e)):
        raise ValueError("spectral_irradiance is out of range: values must be finite and >= 0 (W/m^2/nm)")
    if not (isinstance(pixel_area, (int, float)) and math.isfinite(pixel_area) and pixel_area > 0):
        raise ValueError(f"pixel_area = {pixel_area!r} is out of range: must be > 0 and finite (m^2)")
    lam = sensitivity.wavelengths_nm
    # E [W/m^2/nm] x eta [e-/photon] x lambda [nm] x 1e-9 / (h c) [photons/J]: electrons / (s m^2 nm) -> integral
    scale = pixel_area * 1e-9 / H_C
    return np.array([scale * piecewise_linear_integral((nm, e), (lam, sensitivity.curves[:, k]), weight_power=1)
                     for k in range(3)])


def photo_electrons_per_joule(sensitivity: SpectralSensitivity, wavelengths_nm=None) -> np.ndarray:
    """The (N, 3) curves as electrons per joule at their own wavelengths: ``eta_k(lambda) lambda / (h c)``
    (1/J): the weights a film integrating spectral irradiance in W m^-2 nm^-1 needs to give electrons per
    second per m^2. ``wavelengths_nm`` (optional) resamples them (linear, zero outside).
    """
    lam = sensitivity.wavelengths_nm
    curves = sensitivity.curves
    if wavelengths_nm is not None:
        points = np.asarray(wavelengths_nm, float)
        curves = np.stack([np.interp(points, lam, curves[:, k], left=0.0, right=0.0) for k in range(3)], axis=1)
        lam = points
    return curves * (lam * 1e-9 / H_C)[:, None]
