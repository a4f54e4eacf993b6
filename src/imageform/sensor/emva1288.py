"""
The EMVA 1288 photon transfer series of a simulated camera, and its analysis
===========================================================================

This module holds the series and the standard's analysis; the run that renders the scene and writes the
report folder is :func:`imageform.procedures.emva1288.run`.

``imageform emva1288 SCENE.toml`` renders the scene's illumination **once**
(the film's mean illuminance, or irradiance, at the scene's spp), and exposes
a uniform film at that level through the scene's ``[sensor]`` (the EMVA 1288
set-up: a bare sensor under uniform light; the scene sets the level and the
white's spectrum). The series has ``steps`` exposure times from a small one to
1.3 times the saturation exposure, two images and two dark images per step, and
16 images and 16 dark images at half saturation for the spatial (DSNU, PRNU)
measurement. Exposure scales the photons; the render is the expensive part.

The output folder is written as a unit: everything goes to a new hidden folder
beside it, which then takes the place of the previous run's entries
(``EMVA1288descriptor.txt``, ``report.json``, ``report.md``, ``images/``,
``figures/``); an interrupted or failed run leaves the previous run whole and
no partial folder. ``report.json`` lists every file of the run (``files``), and
the descriptor names exactly the run's images. Before any work the outputs go
through :func:`imageform.outputs.check_outputs` (a foreign file among them is
replaced only with ``force``), and the memory and disk the series needs are
estimated (:func:`series_memory`, :func:`series_disk`) and refused when they do
not fit.

The descriptor has the format the EMVA 1288 reference implementation reads
(``v 4.0``; ``n BITS WIDTH HEIGHT``; ``b EXPOSURE_NS PHOTONS`` and ``d
EXPOSURE_NS`` each followed by ``i IMAGE_PATH`` lines; paths relative to DIR).

The analysis (:func:`analyse`) follows EMVA 1288 release 4.0, section 6, as the
reference implementation does: the mean ``mu_y`` and temporal variance
``sigma_y^2 = (1/2N) sum((y_A - y_B) - (mu_A - mu_B))^2`` of each image pair;
the saturation step found by scanning from the longest exposure down to the
first maximum of the temporal variance (:func:`saturation_step`); the system
gain ``K`` as the slope through the origin of ``sigma_y^2 - sigma_y.dark^2``
against ``mu_y - mu_y.dark`` over the *sensitivity* fit range (from the first
step to the last at or below 70 % of the saturation signal); the responsivity
``R`` likewise against ``mu_p``, ``eta = R/K``; ``sigma_d = sqrt(sigma_y.dark^2
- 1/12)/K`` with ``sigma_y.dark^2`` the intercept of the dark variance against
exposure time (at least 0.24 DN^2, the standard's quantisation floor);
``mu_e.sat = eta mu_p.sat``; ``SNR_max = sqrt(mu_e.sat)``; dynamic range
``mu_p.sat / mu_p.min`` with ``mu_p.min = (sigma_y.dark/K + 1/2)/eta``; the
linearity error from the standard's 1/y-weighted fit over the *linearity* fit
range (5 to 95 % of the saturation signal); the dark current from the slope of
the dark mean against exposure time (``mu_I.mean``, e-/s) and of the dark
variance (``mu_I.var``); DSNU (electrons) and PRNU (%) from the spatial
variances of the averaged stacks, their temporal residue removed.

Every result is a :data:`QUANTITIES` entry with its name, symbol, unit and the
section of the standard, as the reference implementation labels its results;
``report.json``, ``report.md`` and the command's summary are generated from
them. A result the measurement cannot stand behind is marked invalid with the
reason (:class:`Measurement`): clipped pixels in the fit range, a dark noise at
the quantisation floor, too few steps in a fit range, a negative variance
difference.

References
----------
:cite:`EMVA1288` EMVA Standard 1288, release 4.0 (2021), sections 6 (temporal), 7 (dark current) and 8 (spatial).
The reference implementation: EMVA 1288 ``emva1288`` 1.0.2, ``emva1288.process.results.Results1288``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._atomic import write_text_atomic
from .model import Sensor, digitise
from .rawfile import write_raw

__all__ = ["SPATIAL_FRAMES", "QUANTIZATION_VARIANCE", "DARK_VARIANCE_FLOOR", "CLIPPED_FRACTION_LIMIT",
           "SERIES_BYTES_PER_PIXEL", "Quantity", "QUANTITIES", "Measurement", "SeriesData", "expose_uniform",
           "simulate_series", "write_series", "analyse", "dn_moments", "configured", "pair_statistics",
           "saturation_step", "saturation_exposure", "check_measurable", "series_images", "series_memory",
           "series_disk", "check_mean_dark", "DESCRIPTOR"]

SPATIAL_FRAMES = 16
"""Images averaged for the spatial (DSNU, PRNU) measurement, bright and dark."""

QUANTIZATION_VARIANCE = 1 / 12
"""DN^2: the variance of the rounding to whole DN (a uniform error of one DN's width)."""

DARK_VARIANCE_FLOOR = 0.24
"""DN^2: the standard's lower limit for ``sigma_y.dark^2``; below it quantisation dominates the dark noise and
``sigma_d`` is not measured (EMVA 1288 release 4.0, section 6.3)."""

CLIPPED_FRACTION_LIMIT = 1e-3
"""Largest fraction of pixels at 0 DN or at the ADC maximum in an image a fit uses. A normal variate censored at
its upper 0.1 % (z = 3.09) keeps all but 0.25 % of its variance; more clipping biases the variances, so the
results that use them are marked invalid."""

SERIES_BYTES_PER_PIXEL = 150
"""Peak memory of the series per film pixel (B): measured with ``tracemalloc`` on 256^2 to 1024^2 films at 84 to
88 B/px with every block of rows drawn at once (the spatial sums, one frame and its float64 electrons, the fixed
patterns, the noise blocks, the TIFF encoding; the 460 B/px of the first version kept both 16-frame stacks), and
a margin for the interpreter and allocator. The render before it has its own guard."""

DESCRIPTOR = "EMVA1288descriptor.txt"
_TIFF_HEADER_BYTES = 4096


@dataclass(frozen=True)
class Quantity:
    """One EMVA 1288 result: its key, symbol, unit, section of the standard and meaning."""

    name: str
    symbol: str
    unit: str
    section: str
    description: str


QUANTITIES = {q.name: q for q in (
    Quantity("K", "K", "DN/e-", "sensitivity", "overall system gain"),
    Quantity("responsivity", "R", "DN/p", "sensitivity", "responsivity"),
    Quantity("QE", "eta", "%", "sensitivity", "quantum efficiency"),
    Quantity("sigma_y_dark", "sigma_y.dark", "DN", "sensitivity", "temporal dark noise"),
    Quantity("sigma_d", "sigma_d", "e-", "sensitivity", "temporal dark noise"),
    Quantity("absolute_sensitivity_threshold", "mu_p.min", "p", "sensitivity", "absolute sensitivity threshold"),
    Quantity("saturation_photons", "mu_p.sat", "p", "sensitivity", "saturation irradiation"),
    Quantity("saturation_capacity", "mu_e.sat", "e-", "sensitivity", "saturation capacity"),
    Quantity("SNR_max", "SNR_max", "", "sensitivity", "maximum signal-to-noise ratio"),
    Quantity("SNR_max_dB", "SNR_max", "dB", "sensitivity", "maximum signal-to-noise ratio"),
    Quantity("dynamic_range", "DR", "", "sensitivity", "dynamic range"),
    Quantity("dynamic_range_dB", "DR", "dB", "sensitivity", "dynamic range"),
    Quantity("linearity_error_min", "LE_min", "%", "linearity", "minimum linearity error"),
    Quantity("linearity_error_max", "LE_max", "%", "linearity", "maximum linearity error"),
    Quantity("dark_current_mean", "mu_I.mean", "e-/s", "dark_current", "dark current from the dark mean"),
    Quantity("dark_current_variance", "mu_I.var", "e-/s", "dark_current", "dark current from the dark variance"),
    Quantity("dsnu", "DSNU_1288", "e-", "spatial", "dark signal non-uniformity"),
    Quantity("prnu", "PRNU_1288", "%", "spatial", "photo response non-uniformity"),
)}
"""Every result of :func:`analyse`, in report order."""

_USES_K = ("QE", "sigma_d", "absolute_sensitivity_threshold", "saturation_capacity", "SNR_max", "SNR_max_dB",
           "dynamic_range", "dynamic_range_dB", "dark_current_mean", "dark_current_variance", "dsnu")
_USES_DARK_NOISE = ("sigma_d", "absolute_sensitivity_threshold", "dynamic_range", "dynamic_range_dB")


@dataclass
class Measurement:
    """The results of :func:`analyse`: ``measurement["K"]`` is a value in its :data:`QUANTITIES` unit.

    ``invalid`` maps a result's name to the reason the measurement cannot stand behind it; ``fit_ranges`` names
    the steps (first, last, inclusive) each fit used: ``sensitivity`` (K, R), ``linearity`` and ``dark`` (the
    dark noise and dark current, every step); ``saturation_step`` is the step of saturation."""

    values: dict
    invalid: dict
    fit_ranges: dict
    saturation_step: int

    def __getitem__(self, key):
        return self.values[key]

    def __iter__(self):
        return iter(self.values)

    def __len__(self):
        return len(self.values)

    def __contains__(self, key):
        return key in self.values

    def keys(self):
        return self.values.keys()

    def valid(self, key) -> bool:
        return key not in self.invalid

    def table(self) -> dict:
        """Each result with its symbol, unit, section, validity and reason (the report's ``measured``)."""
        out = {}
        for name, q in QUANTITIES.items():
            if name in self.values:
                out[name] = {"value": self.values[name], "symbol": q.symbol, "unit": q.unit, "section": q.section,
                             "description": q.description, "valid": name not in self.invalid,
                             "reason": self.invalid.get(name, "")}
        return out


@dataclass
class SeriesData:
    """Per-step statistics of a photon transfer series (DN), and the averaged spatial stacks."""

    exposure_s: np.ndarray
    photons: np.ndarray          # mean photons per pixel mu_p
    mean: np.ndarray             # mu_y
    variance: np.ndarray         # sigma_y^2 (temporal)
    mean_dark: np.ndarray
    variance_dark: np.ndarray
    pixels: int
    spatial_mean: np.ndarray | None = None        # average of SPATIAL_FRAMES bright images
    spatial_dark: np.ndarray | None = None
    spatial_photons: float = 0.0
    spatial_frames: int = SPATIAL_FRAMES
    spatial_stack_variance: float = 0.0       # mean over pixels of each pixel's variance over the frames
    spatial_stack_variance_dark: float = 0.0
    clipped: np.ndarray | None = None         # per step: the largest fraction of pixels at 0 or max DN, bright
    clipped_dark: np.ndarray | None = None
    spatial_clipped: float = 0.0
    spatial_clipped_dark: float = 0.0


def expose_uniform(electrons_per_pixel: float, shape, sensor: Sensor, seed: int, frame: int) -> np.ndarray:
    """DN of a uniformly lit film: ``electrons_per_pixel`` mean photo-electrons (eta mu_p) per pixel."""
    return digitise(np.full(shape, float(electrons_per_pixel)), sensor, seed, frame)


def pair_statistics(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """``(mu_y, sigma_y^2)`` of an image pair (EMVA 1288 eqs. 29 and 31)."""
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    difference = a - b
    return float(0.5 * (a.mean() + b.mean())), float(0.5 * np.mean((difference - difference.mean()) ** 2))


def _adc_electrons(sensor: Sensor) -> float:
    return (sensor.max_dn - sensor.black_level) / sensor.gain


def check_measurable(sensor: Sensor) -> None:
    """Refuse, before any work, a sensor whose signal has no room in the ADC (one line naming the cause).

    The series runs from dark to 1.3 times the saturation exposure, where the well (``full_well``) or the ADC
    (``(2^bits - 1 - black_level)/K`` electrons) fills. With ``black_level`` at the ADC maximum nothing fits."""
    if _adc_electrons(sensor) <= 0:
        raise ValueError(f"sensor.black_level = {sensor.black_level!r} is out of range for EMVA 1288: it leaves no "
                         f"ADC range for the signal at {sensor.bits} bits (maximum {sensor.max_dn} DN); must be "
                         f"< {sensor.max_dn}")
    if sensor.cfa != "none":
        raise ValueError(f"sensor.cfa = {sensor.cfa!r} is invalid here: EMVA 1288 characterises a mono "
                         "sensor (or one colour channel); use cfa = \"none\"")


def saturation_exposure(rate_photons: float, sensor: Sensor) -> float:
    """Exposure (s) at which the mean signal saturates: the full well or the ADC, whichever comes first."""
    check_measurable(sensor)
    eta = sensor.effective_quantum_efficiency
    electrons = min(sensor.full_well, _adc_electrons(sensor))
    if eta <= 0 or rate_photons <= 0:
        raise ValueError("the film receives no photo-electrons (zero illuminance or quantum efficiency): nothing "
                         "saturates")
    return electrons / (eta * rate_photons)


def _exposures(rate_photons, sensor, steps):
    t_sat = saturation_exposure(rate_photons, sensor)
    return 1.3 * t_sat * np.arange(1, steps + 1) / steps


def series_images(steps: int) -> int:
    """Images of a series of ``steps`` steps: a bright and a dark pair per step, and the two spatial stacks."""
    return 4 * steps + 2 * SPATIAL_FRAMES


def series_memory(shape) -> float:
    """Peak memory (bytes) of the series on a film of ``shape`` (see :data:`SERIES_BYTES_PER_PIXEL`)."""
    return float(SERIES_BYTES_PER_PIXEL * int(np.prod(shape)))


def series_disk(shape, steps: int) -> float:
    """Disk (bytes) the series writes: its uncompressed 16-bit TIFF images (2 B/px and a header each), and
    1 MB for the descriptor, reports and figures."""
    return float(series_images(steps) * (2 * int(np.prod(shape)) + _TIFF_HEADER_BYTES) + 1e6)


class _Stack:
    """Running per-pixel sums of integer DN frames: exact in float64 for up to 2^53 / 65535^2 frames."""

    def __init__(self):
        self.count, self.sum, self.squares, self.clipped = 0, None, None, 0.0

    def add(self, dn: np.ndarray, max_dn: int):
        dn = np.asarray(dn, np.float64)
        if self.sum is None:
            self.sum, self.squares = np.zeros_like(dn), np.zeros_like(dn)
        self.sum += dn
        self.squares += dn * dn
        self.count += 1
        self.clipped = max(self.clipped, _clipped_fraction(dn, max_dn))

    def mean(self) -> np.ndarray:
        return self.sum / self.count

    def temporal_variance(self) -> float:
        """Mean over pixels of each pixel's variance over the frames (ddof = 1)."""
        return float(np.mean((self.squares - self.sum * self.sum / self.count) / (self.count - 1)))


def _clipped_fraction(dn: np.ndarray, max_dn: int) -> float:
    return float(np.count_nonzero((dn <= 0) | (dn >= max_dn))) / dn.size


def _series(rate_photons: float, shape, sensor: Sensor, steps: int, seed: int, sink=None):
    """The series' frames, in the descriptor's order; ``sink(kind, exposure_s, photons, label, frames)`` gets each
    group's frames (a list of DN arrays) as it is made. Returns :class:`SeriesData`."""
    eta = sensor.effective_quantum_efficiency
    exposures = _exposures(rate_photons, sensor, steps)
    check_mean_dark(sensor, float(exposures[-1]))
    data = {k: [] for k in ("mean", "variance", "mean_dark", "variance_dark", "clipped", "clipped_dark")}
    frame = 0
    for k, t in enumerate(exposures):
        at = dataclasses.replace(sensor, exposure_time=float(t))
        photons = rate_photons * t
        for prefix, electrons, kind in (("", eta * photons, "b"), ("_dark", 0.0, "d")):
            pair = [expose_uniform(electrons, shape, at, seed, frame + j) for j in range(2)]
            frame += 2
            if sink is not None:
                sink(kind, t, photons, f"step{k:03d}_{'bright' if kind == 'b' else 'dark'}", pair)
            mu, var = pair_statistics(*pair)
            data["mean" + prefix].append(mu)
            data["variance" + prefix].append(var)
            data["clipped" + prefix].append(max(_clipped_fraction(p, sensor.max_dn) for p in pair))
    t_half = 0.5 * saturation_exposure(rate_photons, sensor)
    at = dataclasses.replace(sensor, exposure_time=float(t_half))
    photons_half = rate_photons * t_half
    stacks = {}
    for kind, electrons in (("b", eta * photons_half), ("d", 0.0)):
        stack = _Stack()
        label = "spatial_bright" if kind == "b" else "spatial_dark"
        for j in range(SPATIAL_FRAMES):
            dn = expose_uniform(electrons, shape, at, seed, frame)
            frame += 1
            if sink is not None:
                sink(kind, t_half, photons_half, f"{label}_{j:02d}", [dn])
            stack.add(dn, sensor.max_dn)
        stacks[kind] = stack
    return SeriesData(exposure_s=exposures, photons=rate_photons * exposures,
                      **{k: np.asarray(v) for k, v in data.items()}, pixels=int(np.prod(shape)),
                      spatial_mean=stacks["b"].mean(), spatial_dark=stacks["d"].mean(), spatial_photons=photons_half,
                      spatial_stack_variance=stacks["b"].temporal_variance(),
                      spatial_stack_variance_dark=stacks["d"].temporal_variance(),
                      spatial_clipped=stacks["b"].clipped, spatial_clipped_dark=stacks["d"].clipped)


def check_mean_dark(sensor: Sensor, longest_exposure: float) -> None:
    """Refuse a dark charge at the series' longest exposure that fills the well before the light does."""
    dark = sensor.dark_current * longest_exposure
    capacity = min(sensor.full_well, _adc_electrons(sensor))
    if dark >= capacity:
        raise ValueError(f"sensor.dark_current = {sensor.dark_current:.6g} e-/s is out of range for EMVA 1288: at the "
                         f"series' longest exposure ({longest_exposure:.4g} s) the dark charge "
                         f"({dark:.4g} e-) fills the saturation capacity ({capacity:.4g} e-); must be < "
                         f"{capacity / longest_exposure:.4g} e-/s")


def write_series(folder: Path, rate_photons: float, shape, sensor: Sensor, steps: int, seed: int):
    """Expose the series, write its images (``images/*.tif``) and descriptor under ``folder``; returns
    :class:`SeriesData` and the list of files written (relative to ``folder``)."""
    folder = Path(folder)
    (folder / "images").mkdir(parents=True, exist_ok=True)
    h, w = shape
    lines = ["v 4.0", f"n {sensor.bits} {w} {h}"]
    files = []
    last = {}

    def sink(kind, exposure, photons, label, frames):
        head = f"b {exposure * 1e9:.6f} {photons:.6f}" if kind == "b" else f"d {exposure * 1e9:.6f}"
        if last.get("head") != head:
            lines.append(head)
            last["head"] = head
        for j, dn in enumerate(frames):
            name = f"images/{label}_{j:02d}.tif" if len(frames) > 1 else f"images/{label}.tif"
            write_raw(folder / name, dn)
            lines.append(f"i {name}")
            files.append(name)

    data = _series(rate_photons, shape, sensor, steps, seed, sink)

    write_text_atomic(folder / DESCRIPTOR, "\n".join(lines) + "\n")
    return data, [DESCRIPTOR, *files]


def simulate_series(rate_photons: float, shape, sensor: Sensor, steps: int = 50, seed: int = 0) -> SeriesData:
    """The same series as :func:`write_series` (same frames), statistics only (no files)."""
    return _series(rate_photons, shape, sensor, steps, seed)


def dn_moments(mean_electrons: float, sensor: Sensor) -> tuple[float, float]:
    """Exact mean and variance of one pixel's DN under the linear model, clipping and rounding included.

    The charge ``q ~ Poisson(mean_electrons + dark_current t)``, the signal ``s = min(q + Normal(0,
    sigma_d), full_well)`` and ``DN = clip(round(K s + black_level), 0, 2^bits - 1)``: given ``q`` the DN
    distribution is a discretised normal whose mass above the full well is held at it; summed over the
    charge's distribution (all mass within 10 sigma). No fixed patterns.
    """
    from scipy import stats

    lam = float(mean_electrons) + sensor.dark_current * sensor.exposure_time
    spread = 10 * math.sqrt(lam + 1)
    top = math.ceil(sensor.full_well + 10 * sensor.dark_noise)   # above this every read-out is held
    q = np.arange(min(max(0, math.floor(lam - spread)), top), min(top, math.ceil(lam + spread)) + 1)
    weights = stats.poisson.pmf(q, lam)
    weights[-1] += stats.poisson.sf(q[-1], lam)   # charges beyond the window read as the last (all held)
    weights = weights / weights.sum()
    centre = sensor.gain * q + sensor.black_level            # DN before noise and rounding
    width = max(sensor.gain * sensor.dark_noise, 1e-12)
    cap = sensor.gain * sensor.full_well + sensor.black_level  # a full well, in DN before rounding
    low = max(0, math.floor(min(centre.min() - 10 * width, cap)) - 1)
    high = min(sensor.max_dn, math.ceil(min(centre.max() + 10 * width, cap)) + 1)
    n = np.arange(low, high + 1, dtype=float)
    upper = np.minimum(np.where(n >= sensor.max_dn, np.inf, n + 0.5), cap)
    lower = np.minimum(np.where(n <= 0, -np.inf, n - 0.5), cap)
    cdf_hi = stats.norm.cdf((upper[None, :] - centre[:, None]) / width)
    cdf_lo = stats.norm.cdf((lower[None, :] - centre[:, None]) / width)
    p = np.clip(cdf_hi - cdf_lo, 0, None)
    # the read-out at or above the full well is held at it: that mass rounds to round(cap), ADC-clipped
    held = stats.norm.sf((cap - centre) / width)
    n_cap = min(max(float(np.rint(cap)), 0.0), float(sensor.max_dn))
    if low <= n_cap <= high:          # else no read-out comes within 10 sigma of the full well
        p[:, int(n_cap - low)] += held
    p *= weights[:, None]
    p_n = p.sum(axis=0)
    p_n /= p_n.sum()
    mean = float(np.sum(p_n * n))
    return mean, float(np.sum(p_n * (n - mean) ** 2))


def saturation_step(variance) -> int:
    """The saturation step of a series: the maximum of the temporal variance found from the top (EMVA 1288
    section 6.5; the reference implementation's ``index_u_ysat``).

    Starting at the longest exposure the scan moves to shorter ones while the variance keeps rising, or the step
    after next still reaches it (one noisy step does not end the scan); it stops at the first step both of whose
    shorter neighbours fall below it. A noisy image at a short exposure cannot win, as it can with ``argmax``.

    Examples
    --------
    >>> saturation_step([1, 2, 9, 3, 4, 5, 6, 0, 0])     # the short exposure's outlier 9 is not the saturation
    6
    """
    v = np.asarray(variance, float)
    i = len(v) - 1
    while i > 0 and (v[i - 1] >= v[i] or v[max(i - 2, 0)] >= v[i]):
        i -= 1
    return i


def _through_origin(x, y):
    x, y = np.asarray(x, float), np.asarray(y, float)
    return float(np.sum(x * y) / np.sum(x * x))


def _weighted_line(x, y):
    """The standard's linearity fit: ``y = a x + b`` weighted by 1/y (EMVA 1288 eq. 44); returns (a, b)."""
    a, b = np.polynomial.polynomial.polyfit(x, y, 1, w=1 / y)[::-1]
    return float(a), float(b)


def analyse(data: SeriesData) -> Measurement:
    """imageform's EMVA 1288 analysis of a series (see the module docstring); values in the units of
    :data:`QUANTITIES`. It never raises on a degenerate series: what it cannot measure is marked invalid."""
    nan = float("nan")
    invalid: dict = {}

    def mark(names, reason):
        for name in names:
            invalid.setdefault(name, reason)

    y = data.mean - data.mean_dark
    s2 = data.variance - data.variance_dark
    n = len(y)
    saturation = saturation_step(data.variance)
    y_sat = float(y[saturation])
    below = np.flatnonzero(y <= 0.7 * y_sat)
    sensitivity = (0, int(below[-1])) if below.size else (0, -1)
    fit = slice(sensitivity[0], sensitivity[1] + 1)
    values = dict.fromkeys(QUANTITIES, nan)
    if y_sat <= 0 or sensitivity[1] < 1:
        mark(QUANTITIES, f"the series has {sensitivity[1] + 1} step(s) up to 70 % of the saturation signal "
                         f"({y_sat:.3g} DN): the gain fit needs at least 2 (the signal has no room in the ADC)")
        return Measurement(values, invalid, {"sensitivity": list(sensitivity)}, saturation)
    clipped = None if data.clipped is None else float(np.max(np.maximum(data.clipped, data.clipped_dark)[fit]))
    if clipped is not None and clipped > CLIPPED_FRACTION_LIMIT:
        mark(("K", "responsivity", *_USES_K), f"{100 * clipped:.3g} % of the pixels read 0 DN or the ADC maximum in "
                                              f"the sensitivity fit range (limit {100 * CLIPPED_FRACTION_LIMIT:g} %): "
                                              "the variances are clipped; raise black_level or lower the gain")
    k_gain = _through_origin(y[fit], s2[fit])
    responsivity = _through_origin(data.photons[fit], y[fit])
    if not k_gain > 0:
        mark(QUANTITIES, f"the photon transfer slope K = {k_gain:.3g} DN/e- is not positive: no photon noise "
                         "above the dark noise is measured")
        values.update(K=k_gain, responsivity=responsivity)
        return Measurement(values, invalid, {"sensitivity": list(sensitivity)}, saturation)
    eta = responsivity / k_gain
    if len(np.unique(data.exposure_s)) > 2:
        dark_slope, s2_dark = np.polyfit(data.exposure_s, data.variance_dark, 1)
        mean_slope = float(np.polyfit(data.exposure_s, data.mean_dark, 1)[0])
    else:
        dark_slope, s2_dark, mean_slope = nan, float(data.variance_dark[0]), nan
        mark(("dark_current_mean", "dark_current_variance"), "fewer than 3 exposure times")
    if s2_dark < DARK_VARIANCE_FLOOR:
        mark(_USES_DARK_NOISE, f"sigma_y.dark^2 = {s2_dark:.3g} DN^2 is below the standard's floor "
                               f"{DARK_VARIANCE_FLOOR} DN^2: quantisation dominates the dark noise, so sigma_d is "
                               "an upper bound and the threshold and dynamic range are bounds too")
    dark_clipped = None if data.clipped_dark is None else float(np.max(data.clipped_dark))
    if dark_clipped is not None and dark_clipped > CLIPPED_FRACTION_LIMIT:
        mark(("sigma_y_dark", *_USES_DARK_NOISE, "dark_current_mean", "dark_current_variance"),
             f"{100 * dark_clipped:.3g} % of the dark pixels read 0 DN or the ADC maximum (limit "
             f"{100 * CLIPPED_FRACTION_LIMIT:g} %): raise black_level")
    s2_dark = max(float(s2_dark), DARK_VARIANCE_FLOOR)
    sigma_y_dark = math.sqrt(s2_dark)
    photons_sat = float(data.photons[saturation])
    electrons_sat = eta * photons_sat
    photons_min = (sigma_y_dark / k_gain + 0.5) / eta
    values.update(K=k_gain, responsivity=responsivity, QE=100 * eta, sigma_y_dark=sigma_y_dark,
                  sigma_d=math.sqrt(s2_dark - QUANTIZATION_VARIANCE) / k_gain,
                  absolute_sensitivity_threshold=photons_min, saturation_photons=photons_sat,
                  saturation_capacity=electrons_sat, SNR_max=math.sqrt(electrons_sat),
                  SNR_max_dB=20 * math.log10(math.sqrt(electrons_sat)), dynamic_range=photons_sat / photons_min,
                  dynamic_range_dB=20 * math.log10(photons_sat / photons_min),
                  dark_current_mean=mean_slope / k_gain,
                  dark_current_variance=dark_slope / k_gain**2 if dark_slope >= 0 else nan)
    if not dark_slope >= 0:
        mark(("dark_current_variance",), "the dark variance falls with exposure time (a negative slope)")
    # linearity: the steps from the first at or above 5 % to the last at or below 95 % of the saturation signal
    low, high = np.flatnonzero(y >= 0.05 * y_sat), np.flatnonzero(y <= 0.95 * y_sat)
    linearity = (int(low[0]), int(high[-1])) if low.size and high.size else (0, -1)
    lin = slice(linearity[0], linearity[1] + 1)
    if linearity[1] - linearity[0] < 1 or np.any(y[lin] <= 0):
        mark(("linearity_error_min", "linearity_error_max"), f"the linearity fit range (steps {linearity[0]} to "
                                                             f"{linearity[1]}) holds fewer than 2 positive signals")
    else:
        slope, offset = _weighted_line(data.photons[lin], y[lin])
        line = slope * data.photons[lin] + offset
        deviation = 100 * (y[lin] - line) / line
        values.update(linearity_error_min=float(deviation.min()), linearity_error_max=float(deviation.max()))
    ranges = {"sensitivity": list(sensitivity), "linearity": list(linearity), "dark": [0, n - 1]}
    if data.spatial_mean is not None:
        _spatial(data, k_gain, values, mark)
    else:
        mark(("dsnu", "prnu"), "the series has no spatial stacks")
    return Measurement(values, invalid, ranges, saturation)


def _spatial(data: SeriesData, k_gain: float, values: dict, mark) -> None:
    # EMVA 1288 eq. (36): the spatial variance of the L-frame average less the stack's temporal variance / L
    frames = data.spatial_frames
    s2_spatial = float(np.var(data.spatial_mean, ddof=1)) - data.spatial_stack_variance / frames
    s2_spatial_dark = float(np.var(data.spatial_dark, ddof=1)) - data.spatial_stack_variance_dark / frames
    signal = float(data.spatial_mean.mean()) - float(data.spatial_dark.mean())
    if s2_spatial_dark >= 0:
        values["dsnu"] = math.sqrt(s2_spatial_dark) / k_gain
    else:
        mark(("dsnu",), f"the dark spatial variance less its temporal part is negative ({s2_spatial_dark:.3g} DN^2): "
                        "the DSNU is below what this film's pixels resolve")
    if s2_spatial >= s2_spatial_dark and signal > 0:
        values["prnu"] = 100 * math.sqrt(s2_spatial - s2_spatial_dark) / signal
    else:
        mark(("prnu",), f"the bright spatial variance ({s2_spatial:.3g} DN^2) is below the dark one "
                        f"({s2_spatial_dark:.3g} DN^2): the PRNU is below what this film's pixels resolve")
    for clipped, names, what in ((data.spatial_clipped, ("prnu",), "bright"),
                                 (data.spatial_clipped_dark, ("dsnu", "prnu"), "dark")):
        if clipped > CLIPPED_FRACTION_LIMIT:
            mark(names, f"{100 * clipped:.3g} % of the {what} spatial stack's pixels are clipped (limit "
                        f"{100 * CLIPPED_FRACTION_LIMIT:g} %)")


def configured(sensor: Sensor) -> dict:
    """What the analysis should find for a sensor: the configured values in the report's units."""
    eta = sensor.effective_quantum_efficiency
    return {"K": sensor.gain, "QE": 100 * eta, "sigma_d": sensor.dark_noise,
            "saturation_capacity": min(sensor.full_well, _adc_electrons(sensor)), "dsnu": sensor.dsnu,
            "prnu": 100 * sensor.prnu, "dark_current_mean": sensor.dark_current,
            "dark_current_variance": sensor.dark_current}
