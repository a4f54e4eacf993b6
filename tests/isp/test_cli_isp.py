"""``imageform render --isp``: the picture, its record in the sidecar, and every refusal before the render."""

import json

import numpy as np
import pytest

from ..scenes import scene_text, small_scene

PICTURE = {"render": {"spp": 4, "variant": "auto"}, "film": {"width": 0.1104, "height": 0.1104, "pixels": [32, 32]},
           "plane": {"reflectance": 0.5}, "lights": [{"type": "uniform", "illuminance": 1000}]}
SENSOR = {"black_level": 64, "cfa": "RGGB"}
SCENE = scene_text(small_scene(**PICTURE, sensor=SENSOR))

ISP = """
[isp]
white_balance = [1, 1, 1]
ccm = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
exposure = 0.0005
output = "linear"
"""


def _scene(tmp_path, text):
    path = tmp_path / "s.toml"
    path.write_text(text)
    return path


@pytest.mark.render
@pytest.mark.slow
def test_render_writes_the_picture_and_records_every_step(tmp_path, cli_in_process):
    from imageform.isp.picture import read_picture

    scene = _scene(tmp_path, SCENE + ISP)
    exr, picture = tmp_path / "s.exr", tmp_path / "s.png"
    run = cli_in_process("render", scene, "-o", exr, "--isp", picture, "--isp-bits", "16")
    assert run.returncode == 0, run.stderr
    record = json.loads(exr.with_suffix(".json").read_text())["isp"]
    assert record["ccm"]["matrix"] == [[1, 0, 0], [0, 1, 0], [0, 0, 1]] and record["exposure"]["factor"] == 0.0005
    assert record["white_balance"]["gains"] == [1, 1, 1] and record["bits"] == 16
    # a grey wall: every pixel (DN - 64) * 0.0005, neutral; the DN mean is ~1085 above black (Example 6)
    pixels = read_picture(picture).astype(float) / 65535
    from imageform.image import read_exr

    dn = read_exr(exr).channel("DN")
    assert pixels.shape == (32, 32, 3)
    # the demosaiced mean weights the same noisy pixels differently from the plain DN mean: their difference has
    # an SD below 2 sigma / sqrt(N) (sigma = std(DN), N = 1024 pixels); 5 SD, and the 16-bit rounding
    tolerance = 0.0005 * 5 * 2 * dn.std() / np.sqrt(dn.size) + 0.5 / 65535
    assert abs(np.mean(pixels) - (dn.mean() - 64) * 0.0005) < tolerance
    # imageform's own picture is replaced without --force; a foreign file is not
    assert cli_in_process("render", scene, "-o", exr, "--isp", picture).returncode == 0
    other = tmp_path / "other.png"
    other.write_bytes(b"mine")
    run = cli_in_process("render", scene, "-o", exr, "--isp", other)
    assert run.returncode == 2 and "--isp" in run.stderr and other.read_bytes() == b"mine"


@pytest.mark.parametrize("extra,args,message", [
    (ISP, ["--isp", "p.bmp"], "--isp 'p.bmp' is invalid: must end in"),
    (ISP, ["--isp", "p.jpg", "--isp-bits", "16"], "--isp-bits 16 is invalid for .jpg"),
    (ISP, ["--isp-bits", "16"], "--isp-bits 16 needs --isp"),
    ("\n[isp]\nccm = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n", ["--isp", "p.png"],
     "isp.white_balance = 'D65' needs the sensor's spectral curves"),
    ("\n[isp]\nwhite_balance = [1, 1, 1]\n", ["--isp", "p.png"], "isp.ccm = 'auto' needs the sensor's spectral curves"),
    ("\n[isp]\ndemosaic = \"vng\"\n", ["--isp", "p.png"], "isp.demosaic = 'vng' is invalid"),
])
def test_refusals_come_before_the_render(tmp_path, cli_in_process, extra, args, message):
    scene = _scene(tmp_path, SCENE + extra)
    run = cli_in_process("render", scene, "-o", tmp_path / "s.exr", *[str(tmp_path / a) if a.startswith("p.") else a
                                                                        for a in args])
    assert run.returncode == 2
    assert message in run.stderr.replace(str(tmp_path) + "/", "") and len(run.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "s.exr").exists()


def test_isp_needs_a_sensor(tmp_path, cli_in_process):
    scene = _scene(tmp_path, scene_text(small_scene(**PICTURE, sensor=False)) + ISP)
    run = cli_in_process("render", scene, "-o", tmp_path / "s.exr", "--isp", tmp_path / "p.png")
    assert run.returncode == 2 and "isp needs a [sensor] table" in run.stderr
