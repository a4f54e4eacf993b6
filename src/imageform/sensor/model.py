"""
The sensor model: from film illuminance to digital numbers (EMVA 1288 linear camera)
=====================================================================================

A rendered film holds illuminance (lux) or irradiance (W/m^2) averaged over
each pixel. :func:`expose` turns it into the digital numbers (DN) a camera of
the EMVA 1288 linear model records, with its noise, its saturation and its
quantisation. Numpy only: the model is neither optics nor Mitsuba, and one
render serves any number of exposures.

=====================  ==========================================================
parameter (SI inside)   meaning (scene file unit)
=====================  ==========================================================
``exposure_time``       t (ms in the file), > 0
``quantum_efficiency``  eta, electrons per photon: a number in [0, 1], or a table
                        ``[[nm, qe], ...]`` (increasing wavelengths, qe in [0, 1]),
                        interpolated linearly and weighted by the white's spectrum
``gain``                K, DN per electron, > 0
``dark_noise``          sigma_d, electrons rms, >= 0 (read-out noise)
``dark_current``        electrons per second, >= 0 (mean; its shot noise is added)
``full_well``           saturation capacity, electrons, > 0
``bits``                ADC resolution, 1-16: DN in [0, 2^bits - 1]
``black_level``         DN added before quantisation, in [0, 2^bits - 1]
``prnu``                photo-response non-uniformity, relative sigma, >= 0
``dsnu``                dark-signal non-uniformity, electrons sigma, >= 0
``cfa``                 "none" | "RGGB" | "BGGR" | "GRBG" | "GBRG" (colour variants)
=====================  ==========================================================

The model, per pixel and frame (EMVA 1288 release 4.0, section 2)::

    mu_p  = E A t n(S)                    photons: film value E, pixel area A, time t,
                                          n(S) photons per lux s m^2 (or per J) of the
                                          white S (imageform.optics.photometry)
    mu_e  = eta mu_p                      mean photo-electrons (electrons_per_pixel)
    q     = Poisson(mu_e (1 + prnu P)) + Poisson(dark_current t)   collected charge
    s     = q + dsnu Q + Normal(0, sigma_d)                        dark signal and noise
    s     = min(s, full_well)             the well saturates (no lower clip: the black level
                                          holds negative noise, the ADC clips at 0)
    DN    = clip(round(K s + black_level), 0, 2^bits - 1)             ADC

As in the EMVA 1288 reference implementation's camera simulator, the dark noise
is added before the full-well clip, so a saturated pixel has no temporal noise.

``P`` and ``Q`` are fixed patterns (standard normal per pixel) drawn once per
seed; the temporal noise is drawn per frame. As in EMVA 1288 (sections 2.5 and
4.1), the PRNU is a gain non-uniformity of the *photo-signal* only: it scales
``mu_e`` and not the dark charge. A non-uniform dark current belongs to the dark
signal non-uniformity, the DSNU (here a fixed ``dsnu`` in electrons). Both come from numpy ``Generator``
streams of ``SeedSequence([seed, stream])``, so the same image, sensor, seed and
frame give the same DN. Away from clipping the DN of a uniformly lit film have
mean ``K mu_e + K dark_current t + black_level`` (:func:`mean_dn`) and temporal
variance ``K^2 (sigma_d^2 + mu_e + dark_current t) + 1/12``; over the pixels of
one frame (temporal and spatial) ``K^2 (dsnu^2 + prnu^2 mu_e^2)`` more
(:func:`dn_variance`).

Poisson sampling has a limit: numpy draws a Poisson count as a 64-bit integer
and refuses a mean above :data:`MAX_MEAN_ELECTRONS` (``2^63 - 1`` less 10 of its
square roots, numpy's ``POISSON_LAM_MAX``). A dark charge ``dark_current t``
beyond it is refused when the sensor is made, a film whose charge goes beyond
it when it is exposed, before any noise is drawn; the message names the
exposure time that would fit.

Colour without curves: in rgb and spectral variants each filter of the mosaic
sees its film channel (R, G or B, linear Rec. 709, in the film's unit) in place
of Y and converts it to photons with the same white spectrum and quantum
efficiency: a grey film gives every filter the same signal. Without a mosaic
(``cfa = "none"``) each of R, G, B gets its own DN channel.

The colour sensor (``spectral_sensitivity``, :mod:`imageform.sensor.spectral`):
each filter has its own curve, electrons per photon. The render (a spectral
variant) gives the mean photo-electron rate of a pixel under each filter,
channels ``S.R``, ``S.G``, ``S.B`` (e-/s), and each pixel is digitised from
``mu_e = S_k t`` of its own filter ``k``; ``quantum_efficiency`` is then one
number, the curves' peak.

References
----------
:cite:`EMVA1288` EMVA Standard 1288, *Standard for Characterization of Image
Sensors and Cameras*, release 4.0 (2021), sections 2 (linear model) and 3-6.
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np

from .. import _lazy
from ..inputs import input_path
from ..optics import photometry
from ..tables import Table, check_value, decode, defaults, integer, number, text
from .spectral import camera_names, load_sensitivity

__all__ = ["CFA_PATTERNS", "Sensor", "expose", "photons_per_pixel", "electrons_per_pixel", "mean_dn", "dn_variance",
           "cfa_channels", "MC_NOISE_FRACTION", "monte_carlo_noise_ratio", "MAX_MEAN_ELECTRONS", "MAX_PRNU", "digitise",
           "check_mean_electrons", "COLOUR_CHANNELS", "spectral_sensitivity_file", "SensorTable", "CLIPS",
           "clipping_record", "clipping_warning", "saturation_dn"]

CFA_PATTERNS = ("none", "RGGB", "BGGR", "GRBG", "GBRG")

_INT64_MAX = float(np.iinfo(np.int64).max)
MAX_MEAN_ELECTRONS = _INT64_MAX - 10 * math.sqrt(_INT64_MAX)
"""The largest mean (electrons per pixel) numpy's Poisson sampler accepts: its ``POISSON_LAM_MAX``, the 64-bit
integer range less 10 standard deviations (numpy ``random/_common.pyx``), about 9.2e18."""

MAX_PRNU = 1 / 4.753425
"""The largest PRNU the model holds to: the gain pattern ``1 + prnu P`` (``P`` standard normal) is clipped at 0
for ``P < -1/prnu``, which touches fewer than 1e-6 of the pixels (``Phi(-4.7534) = 1e-6``) up to this value;
beyond it the clipped pixels would make :func:`dn_variance` wrong."""

MC_NOISE_FRACTION = 0.1
"""The render's relative Monte Carlo SE must stay below this fraction of the photon noise 1/sqrt(eta mu_p)
(then its variance is below 1 % of the photon variance) for DN statistics to be those of the sensor."""


class SensorTable(Table):
    """The ``[sensor]`` table (the module table; ``exposure_time`` in ms): its keys, defaults and ranges, for the
    file and for :class:`Sensor`'s keyword arguments alike."""

    exposure_time: number("ms", gt=0)
    quantum_efficiency: number(ge=0, le=1) | list      # or rows [wavelength_nm, qe] (checked by _qe)
    gain: number("DN per electron", gt=0)
    dark_noise: number("electrons", ge=0)
    dark_current: number("electrons per second", ge=0) = 0.0
    full_well: number("electrons", gt=0) = 10000.0
    bits: integer(ge=1, le=16) = 12
    black_level: number("DN", ge=0) = 0.0             # and <= 2^bits - 1 (checked by Sensor)
    prnu: number(ge=0, le=MAX_PRNU) = 0.0
    dsnu: number("electrons", ge=0) = 0.0
    cfa: Literal[CFA_PATTERNS] = "none"
    spectral_sensitivity: text("a camera name or a CSV file path") | None = None
    ir_cut: number("nm") | None = None                 # in (360, 830] nm (checked by load_sensitivity)


_DEFAULTS = defaults(SensorTable)


def _number(name, value, *, unit=None):
    """One keyword argument of :class:`Sensor` checked against its key of :class:`SensorTable`."""
    if type(value).__module__ == "numpy" and hasattr(value, "item"):
        value = value.item()                     # numpy scalars are numbers
    if name == "bits" and isinstance(value, float) and value.is_integer():
        value = int(value)
    return check_value(value, SensorTable, name.split("[")[0], "sensor", quote="'", unit=unit)


def _row_number(name, value, *, low, high=None, low_open=False):
    if type(value).__module__ == "numpy" and hasattr(value, "item"):
        value = value.item()
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"sensor.{name} = {value!r} is invalid: must be a finite number")
    if (value <= low if low_open else value < low) or (high is not None and value > high):
        rng = (f"> {low:g}" if low_open else f">= {low:g}") + (f" and <= {high:g}" if high is not None else "")
        raise ValueError(f"sensor.{name} = {value!r} is out of range: must be {rng}")
    return float(value)


def _qe(value):
    if isinstance(value, (list, tuple, np.ndarray)):
        rows = list(value)
        if len(rows) < 2:
            raise ValueError(f"sensor.quantum_efficiency = {value!r} is invalid: a table needs at least two "
                             "[wavelength_nm, qe] rows")
        table = []
        for i, row in enumerate(rows):
            if not isinstance(row, (list, tuple, np.ndarray)) or len(row) != 2:
                raise ValueError(f"sensor.quantum_efficiency[{i}] = {row!r} is invalid: must be [wavelength_nm, qe]")
            nm = _row_number(f"quantum_efficiency[{i}][0]", row[0], low=0, low_open=True)
            qe = _row_number(f"quantum_efficiency[{i}][1]", row[1], low=0, high=1)
            table.append((nm, qe))
        for i in range(1, len(table)):
            if not table[i][0] > table[i - 1][0]:
                raise ValueError(f"sensor.quantum_efficiency[{i}][0] = {table[i][0]!r} is out of range: "
                                 f"wavelengths must increase (previous {table[i - 1][0]!r} nm)")
        return tuple(table)
    return float(_number("quantum_efficiency", value))


@dataclass(frozen=True)
class Sensor:
    """An EMVA 1288 linear camera (SI units: seconds, electrons, DN). See the module table."""

    exposure_time: float
    quantum_efficiency: float | tuple
    gain: float
    dark_noise: float
    dark_current: float = _DEFAULTS["dark_current"]
    full_well: float = _DEFAULTS["full_well"]
    bits: int = _DEFAULTS["bits"]
    black_level: float = _DEFAULTS["black_level"]
    prnu: float = _DEFAULTS["prnu"]
    dsnu: float = _DEFAULTS["dsnu"]
    cfa: str = _DEFAULTS["cfa"]
    white: str = "E"
    extra: dict = field(default_factory=dict, compare=False)
    sensitivity: object = field(default=None, compare=False)
    """The colour sensor's curves (:class:`~imageform.sensor.spectral.SpectralSensitivity`), or None."""

    def __post_init__(self):
        set_ = object.__setattr__
        for name in ("exposure_time", "gain", "dark_noise", "dark_current", "full_well", "bits", "prnu", "dsnu",
                     "cfa", "black_level"):
            value = _number(name, getattr(self, name), unit="s" if name == "exposure_time" else None)
            set_(self, name, value if isinstance(value, str) else (int(value) if name == "bits" else float(value)))
        set_(self, "quantum_efficiency", _qe(self.quantum_efficiency))
        if self.black_level > self.max_dn:
            raise ValueError(f"sensor.black_level = {self.black_level:g} is out of range: must be <= {self.max_dn} "
                             f"(2^bits - 1) and >= 0")
        if self.dark_current * self.exposure_time > MAX_MEAN_ELECTRONS:
            raise ValueError(f"sensor.dark_current = {self.dark_current!r} is out of range: at exposure_time = "
                             f"{self.exposure_time!r} s it gives {self.dark_current * self.exposure_time:.3g} dark "
                             f"electrons per pixel; must be <= {MAX_MEAN_ELECTRONS / self.exposure_time:.6g} e-/s "
                             f"(the Poisson sampler's limit of {MAX_MEAN_ELECTRONS:.4g} electrons)")

    @property
    def max_dn(self) -> int:
        return 2 ** int(self.bits) - 1

    @classmethod
    def from_table(cls, table: dict, white: str = "E", base_folder=None) -> "Sensor":
        """From a scene file's ``[sensor]`` table (``exposure_time`` in ms); unknown keys are refused.

        ``spectral_sensitivity`` (a camera name or a CSV path, relative to ``base_folder``: the scene file's
        folder, :func:`spectral_sensitivity_file`) and ``ir_cut`` (nm) make it a colour sensor
        (:func:`imageform.sensor.spectral.load_sensitivity`)."""
        keys = decode(table, SensorTable, "sensor", quote="'", what="a table ([sensor])")
        values = {k: getattr(keys, k) for k in table}
        values["exposure_time"] = keys.exposure_time * 1e-3
        spec, ir_cut = values.pop("spectral_sensitivity", None), values.pop("ir_cut", None)
        if spec is None and ir_cut is not None:
            raise ValueError(f"sensor.ir_cut = {table['ir_cut']!r} is only valid with sensor.spectral_sensitivity "
                             "(the curves it cuts)")
        if spec is not None:
            path = spectral_sensitivity_file(spec, base_folder)
            if path is not None and not path.is_file():
                raise ValueError(f"sensor.spectral_sensitivity = {spec!r} is invalid: {str(path)!r} is not a file "
                                 "(a CSV wavelength_nm, r, g, b) and not a camera of "
                                 f"colour.MSDS_CAMERA_SENSITIVITIES ({', '.join(map(repr, camera_names()))})")
            values["sensitivity"] = load_sensitivity(spec if path is None else path, values["quantum_efficiency"],
                                                     ir_cut)
        return cls(**values, white=white)

    def table(self) -> dict:
        """The sensor in the scene file's units (exposure in ms), for sidecars and headers."""
        qe = self.quantum_efficiency
        return {"exposure_time": self.exposure_time * 1e3,
                "quantum_efficiency": [list(r) for r in qe] if isinstance(qe, tuple) else qe,
                "gain": self.gain, "dark_noise": self.dark_noise, "dark_current": self.dark_current,
                "full_well": self.full_well, "bits": self.bits, "black_level": self.black_level,
                "prnu": self.prnu, "dsnu": self.dsnu, "cfa": self.cfa, "white": self.white,
                **({"spectral_sensitivity": self.sensitivity.table()} if self.sensitivity is not None else {})}

    def electrons_per_unit(self, quantity: str) -> float:
        """Mean photo-electrons per (film unit x m^2 x s): per lux s m^2, or per J (W/m^2 s m^2)."""
        if quantity == "illuminance":
            return photometry.electrons_per_lumen_second(self.white, self.quantum_efficiency)
        return photometry.electrons_per_joule(self.white, self.quantum_efficiency)

    def photons_per_unit(self, quantity: str) -> float:
        """Mean photons per (film unit x m^2 x s)."""
        if quantity == "illuminance":
            return photometry.electrons_per_lumen_second(self.white, 1.0)
        return photometry.electrons_per_joule(self.white, 1.0)

    @property
    def effective_quantum_efficiency(self) -> float:
        """eta weighted by the white's spectrum: electrons per photon of that light."""
        return self.electrons_per_unit("irradiance") / self.photons_per_unit("irradiance")


def spectral_sensitivity_file(value, base_folder=None) -> Path | None:
    """The file a ``sensor.spectral_sensitivity`` value names, or ``None`` where it names a camera of
    colour-science's ``colour.MSDS_CAMERA_SENSITIVITIES`` (a name stays a name; the mapping's own lookup, as
    :func:`imageform.sensor.spectral.load_sensitivity` makes it). Any other value is a path: a relative one is
    relative to the scene file's folder ``base_folder`` (the scene loader's rule,
    :func:`imageform.inputs.input_path`), whatever its suffix.

    Examples
    --------
    >>> spectral_sensitivity_file("Nikon 5100 (NPL)", "/data") is None
    True
    >>> str(spectral_sensitivity_file("curves/camera.txt", "/data"))
    '/data/curves/camera.txt'
    """
    if not isinstance(value, (str, Path)) or not str(value):
        raise ValueError(f"sensor.spectral_sensitivity = {value!r} is invalid: must be a camera name or a CSV file "
                         "path")
    if isinstance(value, str):

        colour = _lazy.colour()
        if value in colour.MSDS_CAMERA_SENSITIVITIES:
            return None

    return input_path(value, base_folder)


def _film_values(values) -> np.ndarray:
    values = np.asarray(values, np.float64)
    if np.any(values < 0) or not np.all(np.isfinite(values)):
        raise ValueError("image values must be finite and >= 0 to be exposed")
    return values


def photons_per_pixel(values, quantity: str, pixel_area: float, sensor: Sensor) -> np.ndarray:
    """Mean photons per pixel ``mu_p = E A t n(S)`` of film values.

    Parameters
    ----------
    values : array_like
        Film illuminance (lux) or irradiance (W/m^2), >= 0.
    quantity : {"illuminance", "irradiance"}
    pixel_area : float
        m^2.
    sensor : Sensor
        Its exposure time and white spectrum.

    Examples
    --------
    >>> s = Sensor(exposure_time=1e-3, quantum_efficiency=0.5, gain=1.0, dark_noise=0.0)
    >>> mu_p = float(photons_per_pixel(1.0, "illuminance", 1e-12, s))
    >>> round(mu_p / (1e-12 * 1e-3 * s.photons_per_unit("illuminance")), 12)
    1.0
    """
    return _film_values(values) * (pixel_area * sensor.exposure_time * sensor.photons_per_unit(quantity))


def electrons_per_pixel(values, quantity: str, pixel_area: float, sensor: Sensor) -> np.ndarray:
    """Mean photo-electrons per pixel ``mu_e = eta mu_p`` of film values (the one place it is computed).

    Parameters as :func:`photons_per_pixel`; ``eta`` is the quantum efficiency weighted by the white's
    spectrum (a table is integrated over the photon spectrum, not applied to ``mu_p`` afterwards).

    Examples
    --------
    >>> s = Sensor(exposure_time=2e-3, quantum_efficiency=0.25, gain=1.0, dark_noise=0.0)
    >>> e = float(electrons_per_pixel(3.0, "irradiance", 4e-12, s))
    >>> p = float(photons_per_pixel(3.0, "irradiance", 4e-12, s))
    >>> round(e / p, 12)
    0.25
    """
    return _film_values(values) * (pixel_area * sensor.exposure_time * sensor.electrons_per_unit(quantity))


def mean_dn(mean_photons, sensor: Sensor) -> np.ndarray:
    """Expected DN of the linear model away from clipping: ``K (eta mu_p + dark_current t) + black_level``.

    ``mean_photons``: ``mu_p`` per pixel (:func:`photons_per_pixel`)."""
    electrons = sensor.effective_quantum_efficiency * np.asarray(mean_photons, float) \
        + sensor.dark_current * sensor.exposure_time
    return sensor.gain * electrons + sensor.black_level


def dn_variance(mean_photons, sensor: Sensor, spatial: bool = False) -> np.ndarray:
    """DN variance of the linear model away from clipping (EMVA 1288 eqs. 8 and 41), DN^2.

    Temporal: ``K^2 (sigma_d^2 + mu_e + dark_current t) + 1/12``, with ``mu_e = eta mu_p`` and the dark
    charge's own shot noise. With ``spatial`` (the variance over the pixels of one frame) the fixed patterns
    add ``K^2 (dsnu^2 + prnu^2 mu_e^2)``: the PRNU is a non-uniformity of the photo-signal's gain, so it
    scales ``mu_e`` only, never the dark charge (EMVA 1288: a non-uniform dark current is DSNU).

    Examples
    --------
    >>> s = Sensor(exposure_time=1.0, quantum_efficiency=1.0, gain=2.0, dark_noise=3.0, dark_current=100.0,
    ...            full_well=1e6, bits=16, prnu=0.1, dsnu=4.0)
    >>> float(dn_variance(400.0, s)) == 4 * (9 + 400 + 100) + 1 / 12
    True
    >>> float(dn_variance(400.0, s, spatial=True)) == 4 * (9 + 400 + 100 + 16 + 40.0**2) + 1 / 12
    True
    """
    photo = sensor.effective_quantum_efficiency * np.asarray(mean_photons, float)
    dark = sensor.dark_current * sensor.exposure_time
    variance = sensor.gain**2 * (sensor.dark_noise**2 + photo + dark) + 1 / 12
    if spatial:
        variance = variance + sensor.gain**2 * (sensor.dsnu**2 + (sensor.prnu * photo) ** 2)
    return variance


def check_mean_electrons(peak_electrons: float, sensor: Sensor, what: str = "the film") -> None:
    """Refuse a charge the Poisson sampler cannot draw, naming the exposure time that would fit.

    ``peak_electrons``: the largest mean photo-electrons per pixel (at ``sensor.exposure_time``)."""
    total = float(peak_electrons) + sensor.dark_current * sensor.exposure_time
    if total > MAX_MEAN_ELECTRONS:
        rate = total / sensor.exposure_time
        raise ValueError(f"sensor.exposure_time = {sensor.exposure_time!r} s is out of range for {what}: it gives up "
                         f"to {total:.3g} mean electrons per pixel; must be <= {MAX_MEAN_ELECTRONS / rate:.6g} s "
                         f"(the Poisson sampler's limit of {MAX_MEAN_ELECTRONS:.4g} electrons)")


def cfa_channels(pattern: str, shape) -> np.ndarray:
    """For each pixel the index of its filter (0 R, 1 G, 2 B) for a 2x2 mosaic such as "RGGB"."""
    if pattern not in CFA_PATTERNS or pattern == "none":
        raise ValueError(f"cfa = {pattern!r} is invalid: must be one of {', '.join(CFA_PATTERNS[1:])}")
    h, w = shape
    tile = np.array(["RGB".index(c) for c in pattern]).reshape(2, 2)
    return np.tile(tile, ((h + 1) // 2, (w + 1) // 2))[:h, :w]


CHUNK_ROWS = 256
"""Rows per block of the noise generators: each block has its own streams, so the DN do not depend on how many
threads draw them."""


def _generator(seed: int, stream: int, block: int = 0) -> np.random.Generator:
    return np.random.Generator(np.random.SFC64(np.random.SeedSequence([int(seed), int(stream), int(block)])))


_PATTERNS: dict = {}
"""The fixed patterns of the last seed and film shape (standard normal, float32, read-only): the frames of a
series, and every exposure of one render, reuse them."""


def _pattern(seed: int, kind: int, block: int, shape) -> np.ndarray:
    key = (int(seed), kind, block, tuple(shape))
    if key not in _PATTERNS:
        if len(_PATTERNS) > 4096 or any(k[0] != key[0] for k in list(_PATTERNS)[:1]):
            _PATTERNS.clear()
        pattern = _generator(seed, 0, block + (kind << 20)).standard_normal(shape, dtype=np.float32)
        pattern.flags.writeable = False
        _PATTERNS[key] = pattern
    return _PATTERNS[key]


CLIPS = ("full_well", "adc_max", "zero")
"""Where a pixel's signal is clipped, in the order of :func:`digitise`: the well (``s >= full_well`` electrons),
the ADC's largest value (``K s + black_level > 2^bits - 1``) and its zero (``K s + black_level < 0``: the black
level did not hold the negative noise)."""


def saturation_dn(sensor: Sensor) -> float:
    """The DN of a saturated pixel: a full well through the ADC, ``min(round(K full_well + black_level),
    2^bits - 1)`` (the level an image processor clips at)."""
    return float(min(np.rint(np.float32(sensor.full_well) * np.float32(sensor.gain) + np.float32(sensor.black_level)),
                     sensor.max_dn))


def clipping_record(counts: dict) -> dict:
    """The sidecar's record of :func:`digitise`'s tally ``counts`` (``"pixels"`` and one count per
    :data:`CLIPS` name): each clipping's fraction of the pixels."""
    pixels = max(int(counts.get("pixels", 0)), 1)
    return {"pixels": int(counts.get("pixels", 0)),
            **{f"{name}_fraction": int(counts.get(name, 0)) / pixels for name in CLIPS}}


def clipping_warning(record: dict) -> str | None:
    """One line naming each clipping of :func:`clipping_record`'s ``record`` above 0 (None when nothing
    clipped)."""
    words = {"full_well": "at full well", "adc_max": "at the ADC's maximum", "zero": "clipped at 0 DN (below the "
             "black level)"}
    parts = [f"{100 * record[f'{n}_fraction']:.3g} % {words[n]}" for n in CLIPS if record[f"{n}_fraction"] > 0]
    return f"the sensor clipped: {', '.join(parts)} of {record['pixels']} pixel values" if parts else None


def _digitise_block(mean_electrons: np.ndarray, sensor: Sensor, seed: int, frame: int, block: int,
                    tally: list | None = None) -> np.ndarray:
    shape = mean_electrons.shape
    light = mean_electrons
    if sensor.prnu:
        light = mean_electrons * np.maximum(1 + np.float32(sensor.prnu) * _pattern(seed, 0, block, shape), 0)
    noise = _generator(seed, 1 + int(frame), block)
    signal = noise.poisson(light).astype(np.float32)
    if sensor.dark_current:
        signal += noise.poisson(sensor.dark_current * sensor.exposure_time, size=shape)
    if sensor.dsnu:
        signal += np.float32(sensor.dsnu) * _pattern(seed, 1, block, shape)
    if sensor.dark_noise:
        signal += np.float32(sensor.dark_noise) * noise.standard_normal(shape, dtype=np.float32)
    full = np.count_nonzero(signal >= np.float32(sensor.full_well)) if tally is not None else 0
    np.minimum(signal, np.float32(sensor.full_well), out=signal)   # the well holds at most full_well electrons
    signal *= np.float32(sensor.gain)
    signal += np.float32(sensor.black_level)
    np.rint(signal, out=signal)
    if tally is not None:
        tally.append({"pixels": signal.size, "full_well": full, "adc_max": np.count_nonzero(signal > sensor.max_dn),
                      "zero": np.count_nonzero(signal < 0)})
    return np.clip(signal, 0, sensor.max_dn, out=signal)


def digitise(mean_electrons: np.ndarray, sensor: Sensor, seed: int, frame: int,
             clipped: dict | None = None) -> np.ndarray:
    """DN of one frame of mean photo-electrons ``mu_e`` per pixel (float32 holding integers), in blocks of
    :data:`CHUNK_ROWS` rows drawn in parallel threads (numpy's generators release the GIL); the streams of block
    ``b`` are ``SeedSequence([seed, stream, b])``. A charge beyond :data:`MAX_MEAN_ELECTRONS` is refused first.
    ``clipped``: a dict that gains the count of ``"pixels"`` and of each clipping of :data:`CLIPS` where it
    happens (:func:`clipping_record` makes their fractions)."""
    mean_electrons = np.atleast_2d(np.asarray(mean_electrons, np.float64))
    check_mean_electrons(float(mean_electrons.max(initial=0.0)), sensor)
    h = mean_electrons.shape[0]
    starts = list(range(0, h, CHUNK_ROWS))
    out = np.empty(mean_electrons.shape, np.float32)
    tallies = [[] for _ in starts] if clipped is not None else [None] * len(starts)

    def work(index):
        start = starts[index]
        out[start:start + CHUNK_ROWS] = _digitise_block(mean_electrons[start:start + CHUNK_ROWS], sensor, seed,
                                                        frame, index, tallies[index])

    if len(starts) == 1:
        work(0)
    else:
        with ThreadPoolExecutor(max_workers=min(len(starts), os.cpu_count() or 1)) as pool:
            list(pool.map(work, range(len(starts))))
    if clipped is not None:
        for tally in tallies:
            for key, n in tally[0].items():
                clipped[key] = clipped.get(key, 0) + int(n)
    return out


def expose(image, sensor: Sensor, seed: int = 0, frame: int = 0, pixel_area: float | None = None,
           clipped: dict | None = None) -> dict:
    """The digital numbers of one exposure of ``image``: ``{"DN": H x W}`` (mono, or one mosaic channel),
    or ``{"DN.R": ..., "DN.G": ..., "DN.B": ...}`` for colour without a mosaic (float32 holding integers).

    Parameters
    ----------
    image : imageform.Image
        A rendered film (its ``imageform:quantity`` and pixel pitch from ``u``, ``v`` in mm).
    sensor : Sensor
    seed : int
        Fixed patterns (PRNU, DSNU) depend on the seed only; the temporal noise on seed and frame.
    frame : int
        The frame of a series (>= 0): same fixed patterns, new temporal noise.
    pixel_area : float, optional
        m^2; by default from the pixel pitch of ``image.u`` and ``image.v``. A colour sensor's image holds
        electrons per second of its rendered pixel: ``pixel_area`` scales them by its ratio to that pixel's area.
    clipped : dict, optional
        Gains the counts of :func:`digitise` over every channel exposed (:func:`clipping_record`).
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed = {seed!r} is out of range: must be an integer >= 0")
    if isinstance(frame, bool) or not isinstance(frame, (int, np.integer)) or frame < 0:
        raise ValueError(f"frame = {frame!r} is out of range: must be an integer >= 0")
    quantity = image.metadata.get("imageform:quantity", "illuminance")
    if quantity not in ("illuminance", "irradiance"):
        raise ValueError(f"imageform:quantity = {quantity!r} is invalid: must be illuminance or irradiance")
    if pixel_area is not None and not (isinstance(pixel_area, (int, float)) and not isinstance(pixel_area, bool)
                                       and pixel_area > 0 and math.isfinite(pixel_area)):
        raise ValueError(f"pixel_area = {pixel_area!r} is out of range: must be > 0 and finite (m^2)")
    if sensor.sensitivity is not None:
        return _expose_colour(image, sensor, seed, frame, pixel_area, clipped)
    if pixel_area is None:
        pixel_area = _rendered_pixel_area(image)
    colour = "R" in image.channels
    if sensor.cfa != "none" and not colour:
        raise ValueError(f"sensor.cfa = {sensor.cfa!r} needs a colour image (an rgb or spectral variant); this "
                         "image has only Y (mono)")

    def electrons(values):
        return electrons_per_pixel(values, quantity, pixel_area, sensor)

    if not colour:
        return {"DN": digitise(electrons(image.channel("Y")), sensor, seed, frame, clipped)}
    rgb = np.stack([image.channel(c) for c in ("R", "G", "B")], axis=-1)
    if sensor.cfa == "none":
        out = {}
        for k, name in enumerate("RGB"):
            out[f"DN.{name}"] = digitise(electrons(rgb[..., k]), sensor, seed * 3 + k, frame, clipped)
        return out
    index = cfa_channels(sensor.cfa, rgb.shape[:2])
    mosaic = np.take_along_axis(rgb, index[..., None], axis=-1)[..., 0]
    return {"DN": digitise(electrons(mosaic), sensor, seed, frame, clipped)}


COLOUR_CHANNELS = ("S.R", "S.G", "S.B")
"""The colour sensor's film channels: mean photo-electrons per second of a pixel under each filter."""


def _rendered_pixel_area(image) -> float:
    """The area (m^2) of the image's pixels, from the pitch of ``image.u`` and ``image.v`` (mm)."""
    if len(image.u) < 2 or len(image.v) < 2:
        raise ValueError("image has fewer than 2 x 2 pixels: give pixel_area (m^2)")
    return abs(float(image.u[1] - image.u[0]) * float(image.v[1] - image.v[0])) * 1e-6


def _expose_colour(image, sensor: Sensor, seed: int, frame: int, pixel_area: float | None = None,
                   clipped: dict | None = None) -> dict:
    """DN of a colour sensor: each pixel from ``S_k t`` of its filter (module docstring). ``S_k`` are electrons
    per second of the rendered pixel: a ``pixel_area`` scales them by ``pixel_area / A`` (``A`` the rendered
    pixel's area, from the pitch of ``u`` and ``v``), the same film irradiance on a pixel of that area; ``None``
    keeps the rendered pixel."""
    missing = [c for c in COLOUR_CHANNELS if c not in image.channels]
    if missing:
        raise ValueError(f"sensor.spectral_sensitivity needs the image channels {', '.join(COLOUR_CHANNELS)} (a "
                         f"colour-sensor render in a spectral variant); this image lacks {', '.join(missing)}")
    rates = np.stack([np.asarray(image.channel(c), np.float64) for c in COLOUR_CHANNELS], axis=-1)
    if np.any(rates < 0) or not np.all(np.isfinite(rates)):
        raise ValueError("image values must be finite and >= 0 to be exposed")
    electrons = rates * sensor.exposure_time
    if pixel_area is not None:
        electrons = electrons * (pixel_area / _rendered_pixel_area(image))
    if sensor.cfa == "none":
        return {f"DN.{name}": digitise(electrons[..., k], sensor, seed * 3 + k, frame, clipped)
                for k, name in enumerate("RGB")}
    index = cfa_channels(sensor.cfa, electrons.shape[:2])
    mosaic = np.take_along_axis(electrons, index[..., None], axis=-1)[..., 0]
    return {"DN": digitise(mosaic, sensor, seed, frame, clipped)}


def monte_carlo_noise_ratio(half_a, half_b, mean_electrons) -> float:
    """The render's relative Monte Carlo SE over the photon noise ``1/sqrt(eta mu_p)``.

    ``half_a``, ``half_b``: two independent renders of half the samples each; the full render's pixel
    variance is estimated as ``mean((a - b)^2) / 4`` (the mean of two halves), relative to the mean value,
    and compared with the relative photon noise at the mean number of photo-electrons.
    """
    a, b = np.asarray(half_a, float), np.asarray(half_b, float)
    mean = 0.5 * (a.mean() + b.mean())
    if mean <= 0 or mean_electrons <= 0:
        return 0.0
    relative_se = math.sqrt(float(np.mean((a - b) ** 2)) / 4) / mean
    return relative_se * math.sqrt(mean_electrons)
