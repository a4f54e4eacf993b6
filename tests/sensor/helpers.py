"""Test-only helpers of the EMVA 1288 tests: what the model expects of a series, and the standard errors of the
analysis, derived apart from :mod:`imageform.sensor.emva1288`'s analysis."""

import dataclasses
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from imageform.sensor import emva1288 as pt


def expected_series(rate_photons, sensor, steps=50):
    """The series' statistics as the model expects them (:func:`dn_moments` at every step), no noise."""
    eta = sensor.effective_quantum_efficiency
    t_sat = pt.saturation_exposure(rate_photons, sensor)
    exposures = 1.3 * t_sat * np.arange(1, steps + 1) / steps
    values = {k: [] for k in ("mean", "variance", "mean_dark", "variance_dark")}
    for t in exposures:
        at = dataclasses.replace(sensor, exposure_time=float(t))
        for prefix, electrons in (("", eta * rate_photons * t), ("_dark", 0.0)):
            mu, var = pt.dn_moments(electrons, at)
            values["mean" + prefix].append(mu)
            values["variance" + prefix].append(var)
    return pt.SeriesData(exposure_s=exposures, photons=rate_photons * exposures,
                         **{k: np.asarray(v) for k, v in values.items()}, pixels=0)


def _line_slope_se(t, variances):
    """Standard error of an unweighted least-squares slope whose points have the given variances."""
    t = np.asarray(t, float)
    d = t - t.mean()
    return math.sqrt(float(np.sum(d**2 * variances))) / float(np.sum(d**2))


def _line_intercept_se(t, variances):
    t = np.asarray(t, float)
    design = np.stack([np.ones_like(t), t], axis=1)
    inverse = np.linalg.inv(design.T @ design)
    cov = inverse @ design.T @ np.diag(variances) @ design @ inverse
    return math.sqrt(cov[0, 0])


def standard_errors(expected, sensor, pixels):
    """Standard errors of the measured K, QE, sigma_d, saturation capacity (electrons) and dark currents for
    ``pixels`` pixels per image, propagated from the model's variances at each step: a pair's temporal variance
    over N pixels has variance ``2 sigma^4 / N``, its mean ``sigma^2 / (2 N)``. The fit range is the one the
    configured sensor gives (steps at or below 70 % of the saturation signal, from the expected series)."""
    y = expected.mean - expected.mean_dark
    capacity = pt.configured(sensor)["saturation_capacity"]
    electrons = sensor.effective_quantum_efficiency * expected.photons
    fit = np.flatnonzero(electrons <= 0.7 * capacity)
    x = y[fit]
    var_s2 = 2 * (expected.variance[fit] ** 2 + expected.variance_dark[fit] ** 2) / pixels
    k_gain = sensor.gain
    se_k = math.sqrt(float(np.sum(x**2 * var_s2))) / float(np.sum(x**2))
    t = expected.exposure_s
    var_dark_variance = 2 * expected.variance_dark**2 / pixels
    s2_dark = sensor.gain**2 * sensor.dark_noise**2 + 1 / 12
    se_s2_dark = _line_intercept_se(t, var_dark_variance)
    sigma_d = sensor.dark_noise
    se_sigma_d = math.hypot(0.5 * se_s2_dark / math.sqrt(s2_dark - 1 / 12) / k_gain, sigma_d * se_k / k_gain)
    qe = 100 * sensor.effective_quantum_efficiency
    se_mean_slope = _line_slope_se(t, expected.variance_dark / (2 * pixels))
    se_var_slope = _line_slope_se(t, var_dark_variance)
    current = sensor.dark_current
    return {"K": se_k, "QE": qe * se_k / k_gain, "sigma_d": se_sigma_d, "saturation_capacity": capacity * se_k / k_gain,
            "dark_current_mean": math.hypot(se_mean_slope / k_gain, current * se_k / k_gain),
            "dark_current_variance": math.hypot(se_var_slope / k_gain**2, 2 * current * se_k / k_gain)}


def saturation_model_error(sensor, steps):
    """How far below the configured saturation capacity the measured one can lie, from the method alone: the
    temporal variance peaks where clipping begins, within 3 sigma of the capacity (sigma: its photon and dark
    noise in electrons), and the series samples it in steps of 1.3 capacity / steps."""
    capacity = pt.configured(sensor)["saturation_capacity"]
    return 1.3 * capacity / steps + 3 * math.sqrt(capacity + sensor.dark_noise**2)


REFERENCE = """
import json, logging, sys
import numpy as np
from emva1288.process.data import Data1288
from emva1288.process.loader import LoadImageData
from emva1288.process.parser import ParseEmvaDescriptorFile
from emva1288.process.results import Results1288
parser = ParseEmvaDescriptorFile(sys.argv[1], loglevel=logging.ERROR)
data = Data1288(LoadImageData(parser.images, loglevel=logging.ERROR).data, loglevel=logging.ERROR)
r = Results1288(data.data, loglevel=logging.ERROR)
print(json.dumps({"K": r.K, "QE": r.QE, "sigma_d": r.sigma_d, "saturation_capacity": r.u_e_sat, "SNR_max": r.SNR_max,
                  "dynamic_range": r.DR, "dsnu": r.DSNU1288, "prnu": r.PRNU1288, "dark_current_mean": r.u_I_mean,
                  "dark_current_variance": r.u_I_var, "saturation_step": int(r.index_u_ysat),
                  "linearity_error_min": r.LE_min, "linearity_error_max": r.LE_max}, default=float))
"""


def reference_python():
    """A virtual environment of its own for the reference implementation (PyPI ``emva1288`` 1.0.2, which needs
    numpy < 2), built once and cached under ``$IMAGEFORM_CACHE`` (default ``~/.cache/imageform``)."""
    folder = Path(os.environ.get("IMAGEFORM_CACHE", Path.home() / ".cache" / "imageform")) / "emva1288-venv"
    python = folder / "bin" / "python"
    if not (folder / ".ready").is_file():
        subprocess.run([sys.executable, "-m", "venv", "--clear", str(folder)], check=True)
        subprocess.run([str(python), "-m", "pip", "install", "-q", "numpy<2", "scipy<1.14", "matplotlib<3.10",
                        "emva1288==1.0.2", "pillow", "lxml", "jinja2"], check=True)
        (folder / ".ready").write_text("emva1288 1.0.2\n")
    return python


def reference_results(descriptor):
    """The reference implementation's results for a descriptor file (a dict of floats)."""
    import json

    out = subprocess.run([str(reference_python()), "-c", REFERENCE, str(descriptor)], capture_output=True, text=True,
                         check=True)
    return json.loads(out.stdout)
