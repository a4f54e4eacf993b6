"""``imageform simulate`` / ``colorchecker`` / ``emva1288`` / ``validate`` / ``figures`` / ``variants``, the ISP
table and a ``ccm.json``: hostile arguments and files, checked before any work."""

import json
from pathlib import Path

import numpy as np
import OpenEXR
import pytest
from PIL import Image as PILImage

from .conftest import one_line_refusal, tiny, write_scene

ROOT = Path(__file__).resolve().parents[2]
CAMERA = ROOT / "scenes" / "simulate" / "camera.toml"
BARS = ROOT / "scenes" / "simulate" / "bar_target.png"
SENSOR = {"exposure_time": 2, "quantum_efficiency": 0.6, "gain": 0.25, "dark_noise": 6.0}


def _camera(tmp_path, **changes):
    scene = tiny(**changes)
    del scene["objects"]
    return write_scene(tmp_path / "cam.toml", scene)


@pytest.fixture
def picture(tmp_path):
    path = tmp_path / "pic ☃.png"
    PILImage.fromarray(np.full((8, 8), 128, np.uint8)).save(path)
    return path


# ---- simulate --------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("args, word", [
    (["--distance", "0"], "distance"), (["--distance", "-500"], "distance"), (["--distance", "nan"], "distance"),
    (["--distance", "inf"], "distance"), (["--width", "0"], "width"), (["--width", "nan"], "width"),
    (["--luminance", "-1"], "luminance"), (["--luminance", "inf"], "luminance"), (["--spp", "0"], "spp"),
    (["--depth-scale", "0"], "depth"), (["--seed", "-1"], "seed"),
])
def test_simulate_bad_options(cli_in_process, tmp_path, picture, args, word):
    out = tmp_path / "o.exr"
    done = cli_in_process("simulate", picture, "--camera", _camera(tmp_path), "-o", out, "--distance", "500", *args)
    one_line_refusal(done, word)
    assert not out.exists()


@pytest.mark.parametrize("content, name", [
    (b"", "empty.png"), (b"not a picture", "text.png"), (b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR", "cut.png"),
    (b"GIF89a" + b"\0" * 20, "anim.gif"), (b"\xff\xd8\xff" + b"\0" * 10, "cut.jpg"), (b"junk", "pic.exr"),
])
def test_simulate_bad_pictures(cli_in_process, tmp_path, content, name):
    path = tmp_path / name
    path.write_bytes(content)
    done = cli_in_process("simulate", path, "--camera", _camera(tmp_path), "-o", tmp_path / "o.exr",
                          "--distance", "500")
    one_line_refusal(done, name)


def test_simulate_a_missing_picture(cli_in_process, tmp_path):
    one_line_refusal(cli_in_process("simulate", tmp_path / "nope.png", "--camera", _camera(tmp_path),
                                    "--distance", "500"), "nope.png")


def test_simulate_a_missing_camera(cli_in_process, tmp_path, picture):
    one_line_refusal(cli_in_process("simulate", picture, "--camera", tmp_path / "nocam.toml"), "nocam.toml")


@pytest.mark.parametrize("mode", ["1", "P", "LA", "RGBA", "I;16", "F"])
def test_simulate_pictures_of_other_modes(cli_in_process, tmp_path, mode):
    path = tmp_path / f"m{mode.replace(';', '')}.png" if mode != "F" else tmp_path / "mF.tiff"
    image = PILImage.new(mode, (8, 8), color=1 if mode in ("1", "P") else (200 if mode == "I;16" else None))
    image.save(path)
    done = cli_in_process("simulate", path, "--camera", _camera(tmp_path), "-o", tmp_path / "o.exr",
                          "--distance", "500")
    assert "Traceback" not in done.stderr
    if done.returncode:
        one_line_refusal(done, path.name, status=2)


@pytest.mark.parametrize("values", [np.nan, -1.0, np.inf])
def test_simulate_an_exr_picture_with_bad_values(cli_in_process, tmp_path, values):
    data = np.ones((4, 4), np.float32)
    data[1, 1] = values
    path = tmp_path / "bad.exr"
    OpenEXR.File({"type": OpenEXR.scanlineimage}, {"Y": data}).write(str(path))
    done = cli_in_process("simulate", path, "--camera", _camera(tmp_path), "-o", tmp_path / "o.exr",
                          "--distance", "500")
    one_line_refusal(done, "bad.exr")


@pytest.mark.parametrize("shape, value, word", [((4, 4), 2000.0, "depth"), ((8, 8), 0.0, "depth"),
                                                ((8, 8), np.nan, "depth"), ((8, 8), -10.0, "depth")])
def test_simulate_bad_depth_maps(cli_in_process, tmp_path, picture, shape, value, word):
    depth = tmp_path / "depth.exr"
    OpenEXR.File({"type": OpenEXR.scanlineimage}, {"Z": np.full(shape, value, np.float32)}).write(str(depth))
    done = cli_in_process("simulate", picture, "--camera", _camera(tmp_path), "-o", tmp_path / "o.exr",
                          "--distance", "500", "--depth", depth)
    one_line_refusal(done, word)


def test_simulate_a_png_depth_without_scale(cli_in_process, tmp_path, picture):
    depth = tmp_path / "depth.png"
    PILImage.fromarray(np.full((8, 8), 2000, np.uint16)).save(depth)
    done = cli_in_process("simulate", picture, "--camera", _camera(tmp_path), "-o", tmp_path / "o.exr",
                          "--distance", "500", "--depth", depth)
    one_line_refusal(done, "depth_scale")


def test_simulate_the_picture_is_never_the_output(cli_in_process, tmp_path):
    path = tmp_path / "p.exr"
    OpenEXR.File({"type": OpenEXR.scanlineimage}, {"Y": np.ones((4, 4), np.float32)}).write(str(path))
    before = path.read_bytes()
    done = cli_in_process("simulate", path, "--camera", _camera(tmp_path), "-o", path, "--distance", "500", "--force")
    assert done.returncode == 2 and path.read_bytes() == before


def test_simulate_without_distance_through_a_pinhole(cli_in_process, tmp_path, picture):
    one_line_refusal(cli_in_process("simulate", picture, "--camera", _camera(tmp_path)), "distance")


def test_simulate_a_grey_picture_gives_the_pinhole_illuminance(tmp_path, picture):
    import imageform as imf

    # sRGB 128 decodes to 0.2158605; 100 cd/m^2 per unit; the 0.5 mm pinhole at 50 mm, near the axis
    image = imf.simulate(picture, _camera(tmp_path), distance=500, spp=4, seed=0)
    a, si = 0.25e-3, 0.05
    linear = ((128 / 255 + 0.055) / 1.055) ** 2.4
    expected = 100 * linear * np.pi * a * a / (a * a + si * si)
    y = image.data if image.data.ndim == 2 else image.data[..., -1]
    assert abs(float(y[7:9, 7:9].mean()) / expected - 1) < 0.02


def test_simulate_numpy_arguments(tmp_path, picture):
    import imageform as imf

    image = imf.simulate(picture, _camera(tmp_path), distance=np.float32(500), spp=np.int64(1), seed=np.int32(0),
                         luminance=np.float64(100))
    assert np.isfinite(image.data).all()


# ---- colorchecker ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("args, word", [
    (["--illuminant", "D99"], "illuminant"), (["--illuminant", ""], "illuminant"), (["--spp", "0"], "spp"),
    (["--seed", "-5"], "seed"),
])
def test_colorchecker_bad_options(cli_in_process, tmp_path, args, word):
    out = tmp_path / "cc"
    done = cli_in_process("colorchecker", ROOT / "scenes" / "colour_camera.toml", "-o", out, *args)
    one_line_refusal(done, word)
    assert not out.exists() or not list(out.iterdir())


def test_colorchecker_without_a_sensor(cli_in_process, tmp_path):
    done = cli_in_process("colorchecker", _camera(tmp_path), "-o", tmp_path / "cc")
    one_line_refusal(done, "sensor")


def test_colorchecker_with_a_mono_sensor(cli_in_process, tmp_path):
    scene = tiny()
    scene["sensor"] = SENSOR
    done = cli_in_process("colorchecker", write_scene(tmp_path / "s.toml", scene), "-o", tmp_path / "cc")
    one_line_refusal(done, "spectral_sensitivity")


def test_colorchecker_keeps_a_foreign_ccm(cli_in_process, tmp_path):
    out = tmp_path / "cc"
    out.mkdir()
    (out / "ccm.json").write_text("my matrix")
    done = cli_in_process("colorchecker", ROOT / "scenes" / "colour_camera.toml", "-o", out, "--spp", "1")
    one_line_refusal(done, "ccm.json")
    assert (out / "ccm.json").read_text() == "my matrix"


# ---- a ccm.json and the [isp] table ----------------------------------------------------------------------------
CCM_BAD = {
    "not json": "{{{", "a list": "[1, 2, 3]", "no matrix": '{"valid": true}',
    "2x2": '{"ccm": [[1, 0], [0, 1]]}', "nan": '{"ccm": [[NaN, 0, 0], [0, 1, 0], [0, 0, 1]]}',
    "strings": '{"ccm": [["1", 0, 0], [0, 1, 0], [0, 0, 1]]}', "empty": "",
}


def _colour_scene(tmp_path, isp):
    scene = tiny()
    scene["sensor"] = {**SENSOR, "spectral_sensitivity": "Nikon 5100 (NPL)", "cfa": "RGGB"}
    scene["isp"] = isp
    return scene


@pytest.mark.parametrize("name", list(CCM_BAD))
def test_a_malformed_ccm_json_is_refused_at_load(tmp_path, name):
    import imageform as imf

    (tmp_path / "ccm.json").write_text(CCM_BAD[name])
    path = write_scene(tmp_path / "s.toml", _colour_scene(tmp_path, {"ccm": "ccm.json"}))
    with pytest.raises((imf.SceneError, ValueError)) as caught:
        imf.load_scene(path)
    assert "\n" not in str(caught.value) and "ccm" in str(caught.value), str(caught.value)


@pytest.mark.parametrize("isp, word", [
    ({"white_balance": "D99"}, "white_balance"), ({"white_balance": [1, 1]}, "white_balance"),
    ({"white_balance": [1, -1, 1]}, "white_balance"), ({"demosaic": "ahd"}, "demosaic"),
    ({"ccm": [[1, 0, 0], [0, 1, 0]]}, "ccm"), ({"ccm": "missing ccm.json"}, "missing ccm.json"),
    ({"exposure": 0}, "exposure"), ({"exposure": "bright"}, "exposure"), ({"output": "adobe"}, "output"),
    ({"gamma": 2.2}, "gamma"),
])
def test_a_bad_isp_key_is_refused(tmp_path, isp, word):
    import imageform as imf

    with pytest.raises((imf.SceneError, ValueError)) as caught:
        imf.load_scene(write_scene(tmp_path / "s.toml", _colour_scene(tmp_path, isp)))
    assert "\n" not in str(caught.value) and word in str(caught.value), str(caught.value)


@pytest.mark.parametrize("name, bits", [("o.png", "12"), ("o.jpg", "16"), ("o.bmp", None), ("o.png", "0")])
def test_render_isp_bad_outputs(cli_in_process, tmp_path, name, bits):
    scene = write_scene(tmp_path / "s.toml", _colour_scene(tmp_path, {}))
    args = ["--isp", tmp_path / name] + (["--isp-bits", bits] if bits else [])
    done = cli_in_process("render", scene, "-o", tmp_path / "o.exr", *args)
    one_line_refusal(done, "isp")


# ---- emva1288 --------------------------------------------------------------------------------------------------
def _sensor_scene(tmp_path, **sensor):
    scene = tiny()
    scene["sensor"] = {**SENSOR, **sensor}
    return write_scene(tmp_path / "sens.toml", scene)


@pytest.mark.parametrize("args, word", [(["--steps", "49"], "steps"), (["--steps", "1001"], "steps"),
                                        (["--steps", "0"], "steps"), (["--spp", "0"], "spp")])
def test_emva1288_bad_options(cli_in_process, tmp_path, args, word):
    out = tmp_path / "em"
    one_line_refusal(cli_in_process("emva1288", _sensor_scene(tmp_path), "-o", out, *args), word)
    assert not out.exists() or not list(out.iterdir())


def test_emva1288_without_a_sensor(cli_in_process, tmp_path):
    one_line_refusal(cli_in_process("emva1288", write_scene(tmp_path / "s.toml", tiny()), "-o", tmp_path / "em"),
                     "sensor")


def test_emva1288_with_a_mosaic(cli_in_process, tmp_path):
    one_line_refusal(cli_in_process("emva1288", _sensor_scene(tmp_path, cfa="RGGB"), "-o", tmp_path / "em"), "cfa")


def test_emva1288_black_level_at_the_top(cli_in_process, tmp_path):
    done = cli_in_process("emva1288", _sensor_scene(tmp_path, black_level=4095), "-o", tmp_path / "em")
    one_line_refusal(done, "black_level")


def test_emva1288_keeps_a_foreign_report(cli_in_process, tmp_path):
    out = tmp_path / "em"
    out.mkdir()
    (out / "report.json").write_text('{"mine": 1}')
    done = cli_in_process("emva1288", _sensor_scene(tmp_path), "-o", out)
    one_line_refusal(done, "report.json")
    assert json.loads((out / "report.json").read_text()) == {"mine": 1}


@pytest.mark.slow
def test_emva1288_measures_the_configured_gain(cli_in_process, tmp_path):
    scene = tiny(render__spp=16)
    scene["camera"]["film"]["pixels"] = [16, 16]
    scene["sensor"] = {**SENSOR, "dark_noise": 3.0, "full_well": 4000, "gain": 0.5}
    out = tmp_path / "em"
    done = cli_in_process("emva1288", write_scene(tmp_path / "s.toml", scene), "-o", out, "--steps", "50")
    assert done.returncode == 0, done.stderr[-800:]
    report = json.loads((out / "report.json").read_text())
    k = report["measured"]["K"]
    # 256 pixels, 2 images: the gain from the photon transfer is within a few per cent
    assert abs(k["value"] / 0.5 - 1) < 0.05 or not k["valid"]


# ---- validate, figures, variants -------------------------------------------------------------------------------
def test_validate_list(cli_in_process):
    done = cli_in_process("validate", "--list")
    assert done.returncode == 0 and "pinhole_spots" in done.stdout


@pytest.mark.parametrize("names", [["no_such_experiment"], ["pinhole_spot"], [""], ["pinhole_spots", "bogus"]])
def test_validate_only_unknown(cli_in_process, tmp_path, names):
    done = cli_in_process("validate", "--only", *names, "-o", tmp_path / "v")
    one_line_refusal(done, names[-1] if names[-1] else "only")
    assert not (tmp_path / "v").exists()


@pytest.mark.slow
def test_validate_only_nothing(tmp_path):
    import os
    import subprocess
    import sys

    env = {**os.environ, "PYTHONPATH": str(ROOT / "src"), "OPENBLAS_NUM_THREADS": "1"}
    try:
        done = subprocess.run([sys.executable, "-m", "imageform", "validate", "--only", "-o", str(tmp_path / "v")],
                              env=env, capture_output=True, text=True, timeout=20)
    except subprocess.TimeoutExpired:
        pytest.fail("still validating after 20 s")
    one_line_refusal(done, "only")


@pytest.mark.slow
def test_validate_into_a_file(cli_in_process, tmp_path):
    (tmp_path / "afile").write_text("x")
    done = cli_in_process("validate", "--only", "pinhole_spots", "-o", tmp_path / "afile")
    assert "claims" not in done.stdout + done.stderr          # refused before any experiment renders
    assert "Not a directory" not in done.stderr
    one_line_refusal(done, "afile", status=done.returncode)
    assert (tmp_path / "afile").read_text() == "x"


@pytest.mark.parametrize("content", ["", "{", "[]", '{"figures": 3}', '{"unknown_figure": {}}'])
@pytest.mark.slow
def test_figures_with_bad_data(cli_in_process, tmp_path, content):
    data = tmp_path / "figure_data.json"
    data.write_text(content)
    done = cli_in_process("figures", "-o", tmp_path / "figs", "--data", data)
    assert "Traceback" not in done.stderr, done.stderr[-800:]
    if done.returncode:
        one_line_refusal(done, "figure_data.json", status=done.returncode)


@pytest.mark.slow
def test_figures_with_missing_data(tmp_path):
    import os
    import subprocess
    import sys

    env = {**os.environ, "PYTHONPATH": str(ROOT / "src"), "OPENBLAS_NUM_THREADS": "1"}
    try:
        done = subprocess.run([sys.executable, "-m", "imageform", "figures", "-o", str(tmp_path / "figs"), "--data",
                               str(tmp_path / "none.json")], env=env, capture_output=True, text=True, timeout=30)
    except subprocess.TimeoutExpired:
        pytest.fail("still drawing after 30 s")
    one_line_refusal(done, "none.json", status=done.returncode)


def test_variants(cli_in_process):
    done = cli_in_process("variants")
    assert done.returncode == 0 and "llvm_ad_mono" in done.stdout


@pytest.mark.parametrize("argv", [["example", "7"], ["example", "0"], ["nosuchcommand"], ["render"]])
def test_bad_commands_are_refused_with_status_2(cli_in_process, argv):
    done = cli_in_process(*argv)
    assert done.returncode == 2 and "Traceback" not in done.stderr
