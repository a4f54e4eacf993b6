"""``imageform show`` / ``imageform preview`` / ``imf.read_exr`` on damaged, foreign and odd files."""

import json

import numpy as np
import OpenEXR
import pytest

import imageform as imf

from .conftest import one_line_refusal, tiny


@pytest.fixture(scope="module")
def good_exr(tmp_path_factory):
    path = tmp_path_factory.mktemp("exr") / "good.exr"
    imf.render(tiny(render__spp=2)).save(path)
    return path


def _foreign_exr(path, channels, header=None):
    OpenEXR.File({"type": OpenEXR.scanlineimage, **(header or {})}, channels).write(str(path))
    return path


def test_show_a_good_file(cli_in_process, good_exr):
    done = cli_in_process("show", good_exr)
    assert done.returncode == 0 and "Y" in done.stdout


DAMAGED = {
    "empty": b"", "text": b"hello, I am not an EXR\n", "png magic": b"\x89PNG\r\n\x1a\n" + b"\0" * 64,
    "exr magic only": b"\x76\x2f\x31\x01", "exr magic + junk": b"\x76\x2f\x31\x01" + b"\xff" * 300,
}


@pytest.mark.parametrize("name", list(DAMAGED))
@pytest.mark.parametrize("command", ["show", "preview"])
def test_a_damaged_file_is_one_line(cli_in_process, tmp_path, name, command):
    path = tmp_path / "bad file.exr"
    path.write_bytes(DAMAGED[name])
    one_line_refusal(cli_in_process(command, path), "bad file.exr")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad file.exr"]


@pytest.mark.parametrize("fraction", [0.3, 0.6, 0.95])
@pytest.mark.parametrize("command", ["show", "preview"])
def test_a_truncated_imageform_exr_is_refused(cli_in_process, good_exr, tmp_path, fraction, command):
    data = good_exr.read_bytes()
    path = tmp_path / "cut.exr"
    path.write_bytes(data[: int(len(data) * fraction)])
    one_line_refusal(cli_in_process(command, path), "cut.exr")


@pytest.mark.parametrize("offset", [400, 800])
def test_a_corrupted_chunk_is_refused_by_show(cli_in_process, good_exr, tmp_path, offset):
    data = bytearray(good_exr.read_bytes())
    offset = min(offset, len(data) - 8)
    data[offset:offset + 8] = b"\xff" * 8
    path = tmp_path / "flip.exr"
    path.write_bytes(bytes(data))
    done = cli_in_process("show", path)
    assert "Traceback" not in done.stderr
    if done.returncode:
        one_line_refusal(done, "flip.exr", status=done.returncode)


@pytest.mark.parametrize("command", ["show", "preview"])
def test_a_missing_file_is_named(cli_in_process, tmp_path, command):
    one_line_refusal(cli_in_process(command, tmp_path / "nope ☃.exr"), "nope")


@pytest.mark.parametrize("command", ["show", "preview"])
def test_a_directory_is_named(cli_in_process, tmp_path, command):
    (tmp_path / "d.exr").mkdir()
    one_line_refusal(cli_in_process(command, tmp_path / "d.exr"), "d.exr")


@pytest.mark.parametrize("value", ["{}", "[1, 2]", "not json", "null", '{"type": 3}', "\u2603"])
def test_show_a_foreign_exr_with_a_bad_camera_header(cli_in_process, tmp_path, value):
    path = _foreign_exr(tmp_path / "f.exr", {"Y": np.ones((4, 4), np.float32)}, {"imageform:camera": value})
    done = cli_in_process("show", path)
    assert "Traceback" not in done.stderr
    if done.returncode:
        one_line_refusal(done, "imageform:camera", status=done.returncode)


@pytest.mark.parametrize("channels", [
    {"R": np.ones((4, 4), np.float32), "G": np.ones((4, 4), np.float32), "B": np.ones((4, 4), np.float32)},
    {"Z": np.full((3, 5), 2.0, np.float32)}, {"Y": np.full((1, 1), np.nan, np.float32)},
    {"Y": np.array([[np.inf, -np.inf], [np.nan, 1.0]], np.float32)}, {"Y": np.ones((4, 4), np.float16)},
    {"Y": np.ones((4, 4), np.uint32)}, {"A": np.ones((2, 2), np.float32)},
])
def test_show_and_preview_a_foreign_exr(cli_in_process, tmp_path, channels):
    path = _foreign_exr(tmp_path / "foreign.exr", channels)
    for command in ("show", "preview"):
        done = cli_in_process(command, path)
        assert "Traceback" not in done.stderr, done.stderr[-600:]
        if done.returncode:
            one_line_refusal(done, "foreign.exr" if command == "show" else "channels", status=done.returncode)


def test_show_counts_nan_and_inf(cli_in_process, tmp_path):
    path = _foreign_exr(tmp_path / "n.exr", {"Y": np.array([[np.inf, -np.inf], [np.nan, 1.0]], np.float32)})
    done = cli_in_process("show", path)
    assert done.returncode == 0
    text = done.stdout.lower()
    assert "nan" in text and "inf" in text


def test_preview_does_not_replace_a_foreign_png(cli_in_process, good_exr, tmp_path):
    out = tmp_path / "mine.png"
    out.write_bytes(b"my holiday picture")
    done = cli_in_process("preview", good_exr, "-o", out)
    one_line_refusal(done, "mine.png")
    assert out.read_bytes() == b"my holiday picture"


@pytest.mark.parametrize("args, word", [
    (["--exposure", "nan"], "exposure"), (["--exposure", "inf"], "exposure"), (["--exposure", "1e6"], "exposure"),
    (["--channel", "Q"], "Q"), (["--channel", "DN"], "DN"), (["-o", "out.jpg"], "out.jpg"),
])
def test_preview_bad_options(cli_in_process, good_exr, tmp_path, args, word):
    args = [str(tmp_path / a) if a.endswith(".jpg") else a for a in args]
    done = cli_in_process("preview", good_exr, *args)
    one_line_refusal(done, word)


def test_preview_onto_its_own_exr_is_refused(cli_in_process, good_exr, tmp_path):
    copy = tmp_path / "c.exr"
    copy.write_bytes(good_exr.read_bytes())
    done = cli_in_process("preview", copy, "-o", copy)
    assert done.returncode == 2 and copy.read_bytes() == good_exr.read_bytes()


@pytest.mark.parametrize("stops", ["-3", "2.5"])
def test_preview_exposure_is_legitimate(cli_in_process, good_exr, tmp_path, stops):
    out = tmp_path / "p.png"
    assert cli_in_process("preview", good_exr, "-o", out, "--exposure", stops).returncode == 0 and out.exists()


def test_read_exr_of_a_foreign_file_is_one_line(tmp_path):
    path = tmp_path / "x.exr"
    path.write_text("junk")
    with pytest.raises((ValueError, OSError)) as caught:
        imf.read_exr(path)
    assert "\n" not in str(caught.value) and "x.exr" in str(caught.value)


@pytest.mark.parametrize("name", ["x.png", "x", "x.EXR.bak"])
def test_image_save_refuses_a_name_without_exr(good_exr, tmp_path, name):
    image = imf.read_exr(good_exr)
    with pytest.raises(ValueError, match="exr"):
        image.save(tmp_path / name)
    assert not (tmp_path / name).exists()


def test_image_save_round_trips_through_a_unicode_path(good_exr, tmp_path):
    image = imf.read_exr(good_exr)
    again = imf.read_exr(image.save(tmp_path / "ü ☃.exr"))
    assert (again.data == image.data).all()


@pytest.mark.parametrize("value", [2**40, 1e300, float("nan")])
def test_image_save_refuses_metadata_an_exr_cannot_hold(good_exr, tmp_path, value):
    image = imf.read_exr(good_exr)
    image.metadata["user:big"] = value
    try:
        image.save(tmp_path / "m.exr")
    except ValueError as error:
        assert "user:big" in str(error) and "\n" not in str(error)
    else:
        back = imf.read_exr(tmp_path / "m.exr").metadata["user:big"]
        assert back == value or (value != value and back != back)


def test_a_sidecar_is_json(good_exr, cli_in_process, tmp_path):
    out = tmp_path / "s.exr"
    assert cli_in_process("render", __import__("tests.hostile.conftest", fromlist=["x"]).write_scene(
        tmp_path / "s.toml", tiny()), "-o", out).returncode == 0
    assert json.loads(out.with_suffix(".json").read_text())["render"]["spp"] == 1
