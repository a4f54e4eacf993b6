"""The render command's outputs: every path checked before any work.

The command runs in this process (``cli_in_process``, ``imageform.cli.main``); the program itself is tested in
``test_safety.py``.
"""

import pytest

import imageform as imf

from ..scenes import scene_text, small_scene, write_scene

SCENE = {"render": {"spp": 2, "integrator": "path"}, "film": {"width": 0.0552, "height": 0.0552, "pixels": [16, 16]}}
SENSOR_SCENE = scene_text(small_scene(**SCENE, plane={"luminance": 100}))


def one_line_error(result, *fragments):
    lines = [x for x in result.stderr.splitlines() if x.strip()]
    assert result.returncode != 0 and len(lines) == 1 and lines[0].startswith("imageform: error:"), result.stderr
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])
    assert "rendering" not in result.stderr       # refused before any work
    return lines[0]


@pytest.fixture
def sensor_scene(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(SENSOR_SCENE)
    return path


class TestBeforeAnyWork:
    def test_output_under_proc_is_refused_by_trying(self, sensor_scene, cli_in_process):
        # os.access says "writable" to root here; only trying finds out
        line = one_line_error(cli_in_process("render", sensor_scene, "-o", "/proc/imageform-test.exr"), "not writable")
        assert ".partial" not in line

    def test_raw_under_proc_is_refused(self, sensor_scene, tmp_path, cli_in_process):
        one_line_error(cli_in_process("render", sensor_scene, "-o", tmp_path / "o.exr", "--raw",
                                      "/proc/imageform-test.tiff"), "--raw", "not writable")
        assert not (tmp_path / "o.exr").exists()

    def test_raw_on_the_preview_is_refused(self, sensor_scene, tmp_path, cli_in_process):
        """``-o o.exr --preview --raw o.png`` would write the raw DN and then the preview over it."""
        one_line_error(cli_in_process("render", sensor_scene, "-o", tmp_path / "o.exr", "--preview", "--raw",
                                      tmp_path / "o.png"), "--raw", "same file as preview")
        assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"]

    def test_raw_on_the_scene_file_is_refused(self, sensor_scene, tmp_path, cli_in_process):
        one_line_error(cli_in_process("render", sensor_scene, "-o", tmp_path / "o.exr", "--raw", sensor_scene,
                                      "--force"), "is an input of this command")
        assert sensor_scene.read_text() == SENSOR_SCENE

    def test_a_foreign_preview_is_kept(self, sensor_scene, tmp_path, cli_in_process):
        foreign = tmp_path / "o.png"
        foreign.write_bytes(b"\x89PNG\r\n\x1a\nsomeone else's picture")
        one_line_error(cli_in_process("render", sensor_scene, "-o", tmp_path / "o.exr", "--preview"), "preview",
                       "not written by imageform")
        assert foreign.read_bytes() == b"\x89PNG\r\n\x1a\nsomeone else's picture"

    def test_an_input_picture_is_never_an_output(self, tmp_path, cli_in_process):
        import numpy as np

        from imageform.image import png_bytes

        picture = tmp_path / "o.png"
        picture.write_bytes(png_bytes(np.full((4, 4), 128, np.uint8)))
        scene = tmp_path / "p.toml"
        pattern = {"type": "image", "path": "o.png", "low": 0, "high": 100}
        write_scene(scene, small_scene(**SCENE, plane={"emissive": True, "pattern": pattern}, sensor=False))
        before = picture.read_bytes()
        one_line_error(cli_in_process("render", scene, "-o", tmp_path / "o.exr", "--preview", "--force"),
                       "is an input of this command")
        assert picture.read_bytes() == before


class TestMonoSensorPreview:
    def test_preview_of_a_mono_sensor_scene(self, sensor_scene, tmp_path, cli_in_process):
        """Channels Y and DN: the preview shows Y (it once took them for R, G, B, after writing the EXR)."""
        r = cli_in_process("render", sensor_scene, "-o", tmp_path / "o.exr", "--preview")
        assert r.returncode == 0, r.stderr
        import cv2

        png = cv2.imread(str(tmp_path / "o.png"), cv2.IMREAD_UNCHANGED)
        assert png.shape == (16, 16) and png.dtype.name == "uint8"
        assert imf.read_exr(tmp_path / "o.exr").channels == ("Y", "DN")
