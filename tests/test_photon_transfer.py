"""The EMVA 1288 measurement: imageform's analysis recovers the configured sensors, and the EMVA 1288 reference
implementation, run on imageform's descriptor, finds the same values."""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

import imageform as imf
from imageform import photon_transfer as pt
from imageform.sensor import Sensor
from imageform.validate.bounds import k_factor

ROOT = Path(__file__).resolve().parents[1]

SENSORS = {
    # a 12-bit machine-vision sensor: the full well (2564 DN) saturates first
    "mv12": Sensor(exposure_time=1e-3, quantum_efficiency=0.6, gain=0.25, dark_noise=6.0, full_well=10000, bits=12,
                   black_level=20),
    # a 10-bit small-pixel sensor with high dark noise
    "small10": Sensor(exposure_time=1e-3, quantum_efficiency=0.5, gain=0.15, dark_noise=20.0, full_well=6000,
                      bits=10, black_level=30),
    # an 8-bit sensor whose ADC saturates (at 4940 e-) before its full well (10000 e-)
    "adc8": Sensor(exposure_time=1e-3, quantum_efficiency=0.7, gain=0.05, dark_noise=30.0, full_well=10000, bits=8,
                   black_level=8),
}
RATE = 1e6          # photons per pixel per second
SHAPE = (64, 64)


@pytest.fixture(scope="module", params=sorted(SENSORS))
def measured(request):
    sensor = SENSORS[request.param]
    expected = pt.expected_series(RATE, sensor, 50)
    return (request.param, sensor, pt.analyse(pt.simulate_series(RATE, SHAPE, sensor, 50, seed=11)),
            pt.analyse(expected), pt.analysis_standard_errors(expected, SHAPE[0] * SHAPE[1]), expected)


class TestDnMoments:
    def test_against_simulation(self):
        sensor = SENSORS["mv12"]
        for electrons in (0.0, 500.0, 9800.0, 20000.0):
            mean, var = pt.dn_moments(electrons, sensor)
            dn = pt.expose_uniform(electrons, (256, 256), sensor, seed=2, frame=0).astype(float)
            n = dn.size
            assert abs(dn.mean() - mean) <= 5 * math.sqrt(var / n) + 1e-9, electrons
            assert abs(dn.var(ddof=1) - var) <= 5 * var * math.sqrt(2 / n) + 1e-9, electrons

    def test_linear_regime_is_the_emva_model(self):
        sensor = SENSORS["mv12"]
        mean, var = pt.dn_moments(2000.0, sensor)
        assert mean == pytest.approx(0.25 * 2000 + 20, abs=1e-6)
        assert var == pytest.approx(0.25**2 * (36 + 2000) + 1 / 12, rel=2e-4)


class TestRecovery:
    """The measurement of 50 steps of 64 x 64 pixels finds what the model expects within k SE, k for 4
    quantities x 3 sensors at a family-wise rate of 1 %; and what the model expects is the configured sensor
    (the procedure is unbiased here: sigma_y.dark >= 1.5 DN keeps the 1/12 quantisation term exact)."""

    K = k_factor(10**6, 12)

    def test_procedure_is_unbiased(self, measured):
        name, sensor, _, expected, _, _ = measured
        conf = pt.configured(sensor)
        for key in ("K", "QE", "sigma_d"):
            assert expected[key] == pytest.approx(conf[key], rel=2e-3), (name, key)

    @pytest.mark.parametrize("key", ["K", "QE", "sigma_d"])
    def test_within_derived_bounds(self, measured, key):
        name, _, got, expected, se, _ = measured
        assert abs(got[key] - expected[key]) <= self.K * se[key], (name, key, got[key], expected[key], se[key])

    def test_saturation_capacity(self, measured):
        name, sensor, got, expected, _, series = measured
        bound = pt.saturation_bound(series, SHAPE[0] * SHAPE[1], self.K)
        assert abs(got["saturation_capacity"] - expected["saturation_capacity"]) <= bound + 1e-9, name
        assert expected["saturation_capacity"] <= pt.configured(sensor)["saturation_capacity"]

    def test_adc_saturates_first(self):
        conf = pt.configured(SENSORS["adc8"])
        assert conf["saturation_capacity"] == pytest.approx((255 - 8) / 0.05)


class TestSpatial:
    def test_dsnu_and_prnu(self):
        sensor = Sensor(exposure_time=1e-3, quantum_efficiency=0.6, gain=0.25, dark_noise=6.0, full_well=10000,
                        bits=12, black_level=40, dsnu=4.0, prnu=0.01)
        got = pt.analyse(pt.simulate_series(RATE, (128, 128), sensor, 50, seed=3))
        # a spatial standard deviation over N = 16384 pixels has relative SE 1/sqrt(2N) (0.55 %); the DSNU's
        # estimate also carries the fixed pattern's own sample variance (the same order): 5 x 0.55 % x 2
        assert got["dsnu"] == pytest.approx(4.0, rel=0.055)
        assert got["prnu"] == pytest.approx(1.0, rel=0.055)


class TestCommand:
    def test_writes_descriptor_images_and_report(self, tmp_path):
        scene = imf.load_scene(ROOT / "scenes" / "sensor_example6.toml")
        report = pt.run(scene, tmp_path, steps=50, spp=64, progress=None)
        lines = (tmp_path / "EMVA1288descriptor.txt").read_text().splitlines()
        assert lines[0] == "v 4.0" and lines[1] == "n 12 64 64"
        images = [line.split(" ", 1)[1] for line in lines if line.startswith("i ")]
        assert len(images) == 50 * 4 + 2 * pt.SPATIAL_FRAMES and all((tmp_path / p).is_file() for p in images)
        assert sum(line.startswith("b ") for line in lines) == 51 and sum(line.startswith("d ") for line in lines) == 51
        data = json.loads((tmp_path / "report.json").read_text())
        for key in ("K", "QE", "sigma_d", "saturation_capacity", "SNR_max", "dynamic_range", "linearity_error_min",
                    "linearity_error_max", "dsnu", "prnu"):
            assert key in data["measured"]
        assert report["measured"]["K"] == pytest.approx(0.25, rel=0.02)
        assert {Path(p).stem for p in data["figures"]} >= {"photon_transfer", "snr", "linearity"}

    @pytest.mark.parametrize("args, match", [(["--steps", "10"], "steps = 10 is out of range"),
                                             ([], "no \\[sensor\\] table")])
    def test_bad_input(self, tmp_path, args, match):
        scene = ROOT / "scenes" / ("sensor_example6.toml" if args else "example6.toml")
        result = subprocess.run([sys.executable, "-m", "imageform", "emva1288", str(scene), "-o", str(tmp_path / "o"),
                                 *args], capture_output=True, text=True)
        assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1
        assert __import__("re").search(match, result.stderr), result.stderr
        assert not (tmp_path / "o").exists() or not any((tmp_path / "o").iterdir())


REFERENCE = """
import json, logging, sys
from emva1288.process.data import Data1288
from emva1288.process.loader import LoadImageData
from emva1288.process.parser import ParseEmvaDescriptorFile
from emva1288.process.results import Results1288
parser = ParseEmvaDescriptorFile(sys.argv[1], loglevel=logging.ERROR)
data = Data1288(LoadImageData(parser.images, loglevel=logging.ERROR).data, loglevel=logging.ERROR)
r = Results1288(data.data, loglevel=logging.ERROR)
print(json.dumps({"K": r.K, "QE": r.QE, "sigma_d": r.sigma_d, "saturation_capacity": r.u_e_sat, "SNR_max": r.SNR_max,
                  "dynamic_range": r.DR, "dsnu": r.DSNU1288, "prnu": r.PRNU1288}, default=float))
"""


def reference_python():
    """A virtual environment of its own for the reference implementation, which needs numpy < 2."""
    folder = Path(os.environ.get("IMAGEFORM_CACHE", Path.home() / ".cache" / "imageform")) / "emva1288-venv"
    python = folder / "bin" / "python"
    if not (folder / ".ready").is_file():
        subprocess.run([sys.executable, "-m", "venv", "--clear", str(folder)], check=True)
        subprocess.run([str(python), "-m", "pip", "install", "-q", "numpy<2", "scipy<1.14", "matplotlib<3.10",
                        "emva1288==1.0.2", "pillow", "lxml", "jinja2"], check=True)
        (folder / ".ready").write_text("emva1288 1.0.2\n")
    return python


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(SENSORS))
def test_reference_implementation_agrees(tmp_path, name):
    try:
        python = reference_python()
    except (subprocess.CalledProcessError, OSError) as error:
        pytest.skip(f"the reference implementation could not be installed: {error}")
    sensor = SENSORS[name]
    data = pt.write_series(tmp_path, RATE, SHAPE, sensor, 50, seed=4)
    ours = pt.analyse(data)
    out = subprocess.run([str(python), "-c", REFERENCE, str(tmp_path / "EMVA1288descriptor.txt")],
                         capture_output=True, text=True, check=True)
    theirs = json.loads(out.stdout)
    # same images, same procedure: agreement to the descriptor's printed precision (photons to 1e-6)
    for key in ("K", "QE", "sigma_d", "saturation_capacity", "SNR_max", "dynamic_range"):
        assert theirs[key] == pytest.approx(ours[key], rel=1e-6), (name, key, theirs[key], ours[key])
