"""
The EMVA 1288 photon transfer measurement of a simulated camera
===============================================================

``imageform emva1288 SCENE.toml`` renders the scene's illumination **once**
(the film's mean illuminance, or irradiance, at the scene's spp), and exposes
a uniform film at that level through the scene's ``[sensor]`` (the EMVA 1288
set-up: a bare sensor under uniform light; the scene sets the level and the
white's spectrum). The series has ``steps`` exposure times from a small one to
1.3 times the saturation exposure, two images and two dark images per step, and
16 images and 16 dark images at half saturation for the spatial (DSNU, PRNU)
measurement. Exposure scales the photons; the render is the expensive part.

It writes ``DIR/EMVA1288descriptor.txt`` in the format the EMVA 1288 reference
implementation reads (``v 4.0``; ``n BITS WIDTH HEIGHT``; ``b EXPOSURE_NS
PHOTONS`` and ``d EXPOSURE_NS`` each followed by ``i IMAGE_PATH`` lines; paths
relative to DIR), the images as 16-bit TIFF, ``DIR/report.json`` and
``report.md`` with imageform's own analysis beside the configured values, and
the standard's plots (photon transfer, SNR, linearity).

The analysis (:func:`analyse`) follows EMVA 1288 release 4.0, section 6, as the
reference implementation does: the mean ``mu_y`` and temporal variance
``sigma_y^2 = (1/2N) sum((y_A - y_B) - (mu_A - mu_B))^2`` of each image pair;
saturation at the maximum of the temporal variance; the system gain ``K`` as
the slope through the origin of ``sigma_y^2 - sigma_y.dark^2`` against
``mu_y - mu_y.dark`` up to 70 % of saturation; the responsivity ``R`` likewise
against ``mu_p``, ``eta = R/K``; ``sigma_d = sqrt(sigma_y.dark^2 - 1/12)/K``
(``sigma_y.dark^2`` at least 0.24 DN^2, the standard's quantisation floor);
``mu_e.sat = eta mu_p.sat``; ``SNR_max = sqrt(mu_e.sat)``; dynamic range
``mu_p.sat / mu_p.min`` with ``mu_p.min = (sigma_y.dark/K + 1/2)/eta``; the
linearity error from the standard's 1/y-weighted fit between 5 and 95 % of
saturation; DSNU (electrons) and PRNU (%) from the spatial variances of the
averaged stacks, their temporal residue removed.

References
----------
:cite:`EMVA1288` EMVA Standard 1288, release 4.0 (2021), sections 6 and 8.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .sensor import Sensor, _digitise

__all__ = ["SPATIAL_FRAMES", "SeriesData", "expose_uniform", "simulate_series", "analyse", "run", "write_series",
           "dn_moments", "expected_series", "analysis_standard_errors", "saturation_bound", "configured",
           "pair_statistics"]

SPATIAL_FRAMES = 16
"""Images averaged for the spatial (DSNU, PRNU) measurement, bright and dark."""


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


def expose_uniform(electrons_per_pixel: float, shape, sensor: Sensor, seed: int, frame: int) -> np.ndarray:
    """DN of a uniformly lit film: ``electrons_per_pixel`` mean photo-electrons (eta mu_p) per pixel."""
    return _digitise(np.full(shape, float(electrons_per_pixel)), sensor, seed, frame)


def pair_statistics(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """``(mu_y, sigma_y^2)`` of an image pair (EMVA 1288 eqs. 29 and 31)."""
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    difference = a - b
    return float(0.5 * (a.mean() + b.mean())), float(0.5 * np.mean((difference - difference.mean()) ** 2))


def saturation_exposure(rate_photons: float, sensor: Sensor) -> float:
    """Exposure (s) at which the mean signal saturates: the full well or the ADC, whichever comes first."""
    eta = sensor.effective_quantum_efficiency
    adc_electrons = (sensor.max_dn - sensor.black_level) / sensor.gain
    electrons = min(sensor.full_well, adc_electrons)
    if eta <= 0 or rate_photons <= 0:
        raise ValueError("the film receives no photo-electrons (zero illuminance or quantum efficiency): nothing "
                         "saturates")
    return electrons / (eta * rate_photons)


def _exposures(rate_photons, sensor, steps):
    t_sat = saturation_exposure(rate_photons, sensor)
    return 1.3 * t_sat * np.arange(1, steps + 1) / steps


def write_series(folder: Path, rate_photons: float, shape, sensor: Sensor, steps: int, seed: int):
    """Expose the series, write its images and descriptor under ``folder``; returns :class:`SeriesData`."""
    from .rawfile import write_raw  # noqa: PLC0415

    folder = Path(folder)
    images = folder / "images"
    images.mkdir(parents=True, exist_ok=True)
    eta = sensor.effective_quantum_efficiency
    h, w = shape
    lines = ["v 4.0", f"n {sensor.bits} {w} {h}"]
    exposures = _exposures(rate_photons, sensor, steps)
    data = {k: [] for k in ("mean", "variance", "mean_dark", "variance_dark")}
    frame = 0

    def frames(electrons, label, count, sensor_at):
        nonlocal frame
        out, names = [], []
        for j in range(count):
            dn = expose_uniform(electrons, shape, sensor_at, seed, frame)
            frame += 1
            name = f"images/{label}_{j:02d}.tif"
            write_raw(folder / name, dn)
            out.append(dn)
            names.append(name)
        return out, names

    for k, t in enumerate(exposures):
        at = dataclasses.replace(sensor, exposure_time=float(t))
        photons = rate_photons * t
        bright, names = frames(eta * photons, f"step{k:03d}_bright", 2, at)
        lines.append(f"b {t * 1e9:.6f} {photons:.6f}")
        lines += [f"i {n}" for n in names]
        dark, names = frames(0.0, f"step{k:03d}_dark", 2, at)
        lines.append(f"d {t * 1e9:.6f}")
        lines += [f"i {n}" for n in names]
        for prefix, pair in (("", bright), ("_dark", dark)):
            mu, var = pair_statistics(*pair)
            data["mean" + prefix].append(mu)
            data["variance" + prefix].append(var)
    # spatial: half saturation
    t_half = 0.5 * saturation_exposure(rate_photons, sensor)
    at = dataclasses.replace(sensor, exposure_time=float(t_half))
    photons_half = rate_photons * t_half
    bright, names = frames(eta * photons_half, "spatial_bright", SPATIAL_FRAMES, at)
    lines.append(f"b {t_half * 1e9:.6f} {photons_half:.6f}")
    lines += [f"i {n}" for n in names]
    dark, names = frames(0.0, "spatial_dark", SPATIAL_FRAMES, at)
    lines.append(f"d {t_half * 1e9:.6f}")
    lines += [f"i {n}" for n in names]
    from ._atomic import write_text_atomic  # noqa: PLC0415

    write_text_atomic(folder / "EMVA1288descriptor.txt", "\n".join(lines) + "\n")
    return SeriesData(exposure_s=exposures, photons=rate_photons * exposures,
                      **{k: np.asarray(v) for k, v in data.items()}, pixels=h * w,
                      spatial_mean=np.mean(bright, axis=0), spatial_dark=np.mean(dark, axis=0),
                      spatial_photons=photons_half,
                      spatial_stack_variance=float(np.mean(np.var(np.asarray(bright, float), axis=0, ddof=1))),
                      spatial_stack_variance_dark=float(np.mean(np.var(np.asarray(dark, float), axis=0, ddof=1))))


def simulate_series(rate_photons: float, shape, sensor: Sensor, steps: int = 50, seed: int = 0) -> SeriesData:
    """The same series as :func:`write_series`, statistics only (no files)."""
    eta = sensor.effective_quantum_efficiency
    exposures = _exposures(rate_photons, sensor, steps)
    data = {k: [] for k in ("mean", "variance", "mean_dark", "variance_dark")}
    frame = 0
    for t in exposures:
        at = dataclasses.replace(sensor, exposure_time=float(t))
        for prefix, electrons in (("", eta * rate_photons * t), ("_dark", 0.0)):
            pair = [expose_uniform(electrons, shape, at, seed, frame + j) for j in range(2)]
            frame += 2
            mu, var = pair_statistics(*pair)
            data["mean" + prefix].append(mu)
            data["variance" + prefix].append(var)
    t_half = 0.5 * saturation_exposure(rate_photons, sensor)
    at = dataclasses.replace(sensor, exposure_time=float(t_half))
    stacks, stack_variances = [], []
    for electrons in (eta * rate_photons * t_half, 0.0):
        stack = np.asarray([expose_uniform(electrons, shape, at, seed, frame + j) for j in range(SPATIAL_FRAMES)],
                           float)
        frame += SPATIAL_FRAMES
        stacks.append(stack.mean(axis=0))
        stack_variances.append(float(np.mean(np.var(stack, axis=0, ddof=1))))
    return SeriesData(exposure_s=exposures, photons=rate_photons * exposures,
                      **{k: np.asarray(v) for k, v in data.items()}, pixels=int(np.prod(shape)),
                      spatial_mean=stacks[0], spatial_dark=stacks[1], spatial_photons=rate_photons * t_half,
                      spatial_stack_variance=stack_variances[0], spatial_stack_variance_dark=stack_variances[1])


def dn_moments(mean_electrons: float, sensor: Sensor) -> tuple[float, float]:
    """Exact mean and variance of one pixel's DN under the linear model, clipping and rounding included.

    The charge ``q ~ Poisson(mean_electrons + dark_current t)``, the signal ``s = min(q + Normal(0,
    sigma_d), full_well)`` and ``DN = clip(round(K s + black_level), 0, 2^bits - 1)``: given ``q`` the DN
    distribution is a discretised normal whose mass above the full well is held at it; summed over the
    charge's distribution (all mass within 10 sigma). No fixed patterns.
    """
    from scipy import stats  # noqa: PLC0415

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


def expected_series(rate_photons: float, sensor: Sensor, steps: int = 50) -> SeriesData:
    """The series' statistics as the model expects them (:func:`dn_moments` at every step), no noise:
    :func:`analyse` of it is what the measurement should find, method biases included."""
    eta = sensor.effective_quantum_efficiency
    exposures = _exposures(rate_photons, sensor, steps)
    values = {k: [] for k in ("mean", "variance", "mean_dark", "variance_dark")}
    for t in exposures:
        at = dataclasses.replace(sensor, exposure_time=float(t))
        for prefix, electrons in (("", eta * rate_photons * t), ("_dark", 0.0)):
            mu, var = dn_moments(electrons, at)
            values["mean" + prefix].append(mu)
            values["variance" + prefix].append(var)
    return SeriesData(exposure_s=exposures, photons=rate_photons * exposures,
                      **{k: np.asarray(v) for k, v in values.items()}, pixels=0)


def analysis_standard_errors(expected: SeriesData, pixels: int) -> dict:
    """Standard errors of :func:`analyse`'s K, QE and sigma_d for ``pixels`` pixels per image, propagated
    from the variance estimates of the steps (a pair's temporal variance over N pixels has variance
    ``2 sigma^4 / N``, its mean ``sigma^2 / N``), with the fit range of the expected series."""
    y = expected.mean - expected.mean_dark
    saturation = int(np.argmax(expected.variance))
    fit = np.flatnonzero(y <= 0.7 * y[saturation])
    fit = fit[fit <= saturation]
    x = y[fit]
    var_s2 = 2 * (expected.variance[fit] ** 2 + expected.variance_dark[fit] ** 2) / pixels
    k_gain = _through_origin(x, (expected.variance - expected.variance_dark)[fit])
    se_k = math.sqrt(float(np.sum(x**2 * var_s2))) / float(np.sum(x**2))
    # intercept of the dark variance against exposure time (a straight-line fit)
    t = expected.exposure_s
    var_dark = 2 * expected.variance_dark**2 / pixels
    design = np.stack([np.ones_like(t), t], axis=1)
    cov = np.linalg.inv(design.T @ design) @ design.T @ np.diag(var_dark) @ design @ np.linalg.inv(design.T @ design)
    s2_dark = float(np.polyfit(t, expected.variance_dark, 1)[1])
    se_s2_dark = math.sqrt(cov[0, 0])
    sigma_d = math.sqrt(max(s2_dark, 0.24) - 1 / 12) / k_gain
    se_sigma_d = math.hypot(0.5 * se_s2_dark / math.sqrt(max(s2_dark, 0.24) - 1 / 12) / k_gain,
                            sigma_d * se_k / k_gain)
    responsivity = _through_origin(expected.photons[fit], y[fit])
    qe = 100 * responsivity / k_gain
    return {"K": se_k, "QE": qe * se_k / k_gain, "sigma_d": se_sigma_d}


def saturation_bound(expected: SeriesData, pixels: int, k: float) -> float:
    """How far (electrons) the measured saturation capacity can fall from the expected one: the saturation
    step is the maximum of noisy variances, so any step whose expected variance lies within ``k`` standard
    errors (``2 sigma^2 / sqrt(N)`` for a difference of two pair variances) of the maximum can win."""
    saturation = int(np.argmax(expected.variance))
    top = expected.variance[saturation]
    candidates = np.flatnonzero(expected.variance >= top - k * 2 * top / math.sqrt(pixels))
    electrons = expected.photons * (analyse(expected)["QE"] / 100)
    return float(np.max(np.abs(electrons[candidates] - electrons[saturation])))


def _through_origin(x, y):
    x, y = np.asarray(x, float), np.asarray(y, float)
    return float(np.sum(x * y) / np.sum(x * x))


def analyse(data: SeriesData) -> dict:
    """imageform's EMVA 1288 analysis of a series (see the module docstring); values in DN, e-, p, %."""
    y = data.mean - data.mean_dark
    s2 = data.variance - data.variance_dark
    saturation = int(np.argmax(data.variance))
    fit = np.flatnonzero(y <= 0.7 * y[saturation])
    fit = fit[fit <= saturation]
    if fit.size < 2:
        raise ValueError("the series has fewer than 2 steps below 70 % of saturation: use more steps")
    k_gain = _through_origin(y[fit], s2[fit])
    responsivity = _through_origin(data.photons[fit], y[fit])
    eta = responsivity / k_gain
    if len(np.unique(data.exposure_s)) > 2:
        slope, intercept = np.polyfit(data.exposure_s, data.variance_dark, 1)
        s2_dark = float(intercept)
    else:
        s2_dark = float(data.variance_dark[0])
    s2_dark = max(s2_dark, 0.24)
    sigma_y_dark = math.sqrt(s2_dark)
    sigma_d = math.sqrt(s2_dark - 1 / 12) / k_gain
    photons_sat = float(data.photons[saturation])
    electrons_sat = eta * photons_sat
    photons_min = (sigma_y_dark / k_gain + 0.5) / eta
    # linearity: 1/y-weighted fit between 5 and 95 % of saturation (the standard's fit)
    lin = np.flatnonzero((y >= 0.05 * y[saturation]) & (y <= 0.95 * y[saturation]))
    lin = lin[lin <= saturation]
    slope, offset = np.polynomial.polynomial.polyfit(data.photons[lin], y[lin], 1, w=1 / y[lin])[::-1]
    deviation = 100 * (y[lin] - (slope * data.photons[lin] + offset)) / (slope * data.photons[lin] + offset)
    out = {"K": k_gain, "QE": 100 * eta, "sigma_d": sigma_d, "sigma_y_dark": sigma_y_dark,
           "saturation_capacity": electrons_sat, "saturation_photons": photons_sat,
           "SNR_max": math.sqrt(electrons_sat), "SNR_max_dB": 20 * math.log10(math.sqrt(electrons_sat)),
           "dynamic_range": photons_sat / photons_min, "dynamic_range_dB": 20 * math.log10(photons_sat / photons_min),
           "absolute_sensitivity_threshold": photons_min,
           "linearity_error_min": float(deviation.min()), "linearity_error_max": float(deviation.max()),
           "fit_steps": [int(fit[0]), int(fit[-1])], "saturation_step": saturation}
    if data.spatial_mean is not None:
        # EMVA 1288 eq. (36): the spatial variance of the L-frame average less the stack's temporal variance / L
        frames = data.spatial_frames
        s2_spatial = float(np.var(data.spatial_mean, ddof=1)) - data.spatial_stack_variance / frames
        s2_spatial_dark = float(np.var(data.spatial_dark, ddof=1)) - data.spatial_stack_variance_dark / frames
        signal = float(data.spatial_mean.mean()) - float(data.spatial_dark.mean())
        out["dsnu"] = math.sqrt(s2_spatial_dark) / k_gain if s2_spatial_dark >= 0 else float("nan")
        out["prnu"] = 100 * math.sqrt(s2_spatial - s2_spatial_dark) / signal \
            if s2_spatial >= s2_spatial_dark else float("nan")
    return out


def configured(sensor: Sensor) -> dict:
    """What the analysis should find for a sensor: the configured values in the report's units."""
    eta = sensor.effective_quantum_efficiency
    adc = (sensor.max_dn - sensor.black_level) / sensor.gain
    return {"K": sensor.gain, "QE": 100 * eta, "sigma_d": sensor.dark_noise,
            "saturation_capacity": min(sensor.full_well, adc), "dsnu": sensor.dsnu, "prnu": 100 * sensor.prnu}


def _figures(data: SeriesData, results: dict, folder: Path) -> list[str]:
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    from .figures import save_figure  # noqa: PLC0415

    paths = []
    y = data.mean - data.mean_dark
    s2 = data.variance - data.variance_dark
    fig, ax = plt.subplots(figsize=(5, 3.6))
    ax.plot(y, s2, "o", ms=3, label="measured")
    xs = np.linspace(0, y.max(), 50)
    ax.plot(xs, results["K"] * xs, "-", label=f"K = {results['K']:.4g} DN/e-")
    ax.set(xlabel="mu_y - mu_y.dark (DN)", ylabel="sigma_y^2 - sigma_y.dark^2 (DN^2)", title="photon transfer")
    ax.legend()
    paths += save_figure(fig, folder, "photon_transfer")
    fig, ax = plt.subplots(figsize=(5, 3.6))
    snr = y / np.sqrt(np.maximum(data.variance, 1e-12))
    ax.loglog(data.photons, np.maximum(snr, 1e-3), "o", ms=3, label="measured")
    eta, k_gain = results["QE"] / 100, results["K"]
    model = eta * data.photons / np.sqrt(results["sigma_y_dark"] ** 2 / k_gain**2 + eta * data.photons)
    ax.loglog(data.photons, model, "-", label="linear model")
    ax.set(xlabel="mu_p (photons)", ylabel="SNR", title="signal-to-noise ratio")
    ax.legend()
    paths += save_figure(fig, folder, "snr")
    fig, ax = plt.subplots(figsize=(5, 3.6))
    ax.plot(data.photons, y, "o", ms=3)
    ax.set(xlabel="mu_p (photons)", ylabel="mu_y - mu_y.dark (DN)", title="linearity")
    paths += save_figure(fig, folder, "linearity")
    return paths


def run(scene, folder, steps: int = 50, seed: int | None = None, spp: int | None = None, progress=print) -> dict:
    """Render ``scene`` once, write the EMVA 1288 series and the report under ``folder``; returns the report."""
    import time  # noqa: PLC0415

    from . import __version__  # noqa: PLC0415
    from .scene.render import render  # noqa: PLC0415

    if scene.sensor is None:
        raise ValueError("the scene has no [sensor] table: the EMVA 1288 series needs a sensor")
    if scene.sensor.cfa != "none":
        raise ValueError(f"sensor.cfa = {scene.sensor.cfa!r} is invalid here: EMVA 1288 characterises a mono "
                         "sensor (or one colour channel); use cfa = \"none\"")
    if isinstance(steps, bool) or not isinstance(steps, int) or not 50 <= steps <= 1000:
        raise ValueError(f"steps = {steps!r} is out of range: must be an integer in [50, 1000] (EMVA 1288: at least 50)")
    folder = Path(folder)
    start = time.perf_counter()
    import dataclasses  # noqa: PLC0415

    image = render(dataclasses.replace(scene, sensor=None), spp, seed, progress=False)
    film = image.channel("Y").astype(np.float64)
    level = float(film.mean())
    model = scene.camera.model
    sensor = scene.sensor
    rate = level * model.film.pixel_area * sensor.photons_per_unit(scene.render.quantity)   # photons per s
    shape = film.shape
    if progress:
        progress(f"film: {level:.6g} {scene.units} mean; {rate:.6g} photons per pixel per second; "
                 f"{steps} steps")
    data = write_series(folder, rate, shape, sensor, steps, seed if seed is not None else scene.render.seed)
    results = analyse(data)
    expected = configured(sensor)
    figures = _figures(data, results, folder / "figures")
    report = {"version": __version__, "seconds": round(time.perf_counter() - start, 2),
              "scene": scene.name, "film_level": level, "units": scene.units,
              "photons_per_pixel_per_second": rate, "steps": steps, "pixels": list(shape[::-1]),
              "sensor": sensor.table(), "measured": results, "configured": expected,
              "series": {"exposure_ns": (data.exposure_s * 1e9).tolist(), "photons": data.photons.tolist(),
                         "mean": data.mean.tolist(), "variance": data.variance.tolist(),
                         "mean_dark": data.mean_dark.tolist(), "variance_dark": data.variance_dark.tolist()},
              "figures": [str(Path(p).relative_to(folder)) for p in figures],
              "descriptor": "EMVA1288descriptor.txt"}
    from ._atomic import write_text_atomic  # noqa: PLC0415
    from .scene.output import json_text  # noqa: PLC0415

    write_text_atomic(folder / "report.json", json_text(report))
    rows = ["| quantity | measured | configured | unit |", "|---|---|---|---|"]
    units = {"K": "DN/e-", "QE": "%", "sigma_d": "e-", "saturation_capacity": "e-", "SNR_max": "", "dynamic_range": "",
             "linearity_error_min": "%", "linearity_error_max": "%", "dsnu": "e-", "prnu": "%"}
    for key, unit in units.items():
        if key in results:
            conf = expected.get(key)
            rows.append(f"| {key} | {results[key]:.6g} | {'' if conf is None else f'{conf:.6g}'} | {unit} |")
    text = [f"# EMVA 1288 photon transfer of {scene.name}", "",
            f"imageform {__version__}; {steps} steps, {shape[1]} x {shape[0]} pixels, film {level:.6g} "
            f"{scene.units} ({rate:.6g} photons per pixel per second). Descriptor: `EMVA1288descriptor.txt` "
            "(EMVA 1288 reference implementation format).", "", *rows, "",
            *[f"![{Path(p).stem}]({Path(p).relative_to(folder)})" for p in figures if p.endswith(".png")], ""]
    write_text_atomic(folder / "report.md", "\n".join(text))
    return report
