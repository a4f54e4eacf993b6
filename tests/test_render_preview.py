"""A picture from every render: OUT.png beside OUT.exr by default, ``--no-preview``, the ISP picture as the
preview, ``imageform preview``, ``focus -o``, sweep cases."""

import json

import numpy as np
import pytest

from imageform.image import write_exr
from imageform.isp.picture import is_imageform_picture
from imageform.preview import is_imageform_preview, preview_exr, tone_map

from .scenes import scene_text, small_scene

SCENE = {"render": {"spp": 1, "integrator": "path"}, "film": {"width": 0.0552, "height": 0.0552, "pixels": [8, 8]}}


@pytest.fixture
def scene(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(scene_text(small_scene(**SCENE, plane={"luminance": 100})))
    return path


class TestRenderWritesItsPreview:
    def test_by_default(self, scene, tmp_path, cli_in_process):
        r = cli_in_process("render", scene, "-o", tmp_path / "o.exr")
        assert r.returncode == 0, r.stderr
        assert is_imageform_preview(tmp_path / "o.png") and str(tmp_path / "o.png") in r.stdout

    def test_preview_is_accepted_and_changes_nothing(self, scene, tmp_path, cli_in_process):
        assert cli_in_process("render", scene, "-o", tmp_path / "o.exr", "--preview").returncode == 0
        assert is_imageform_preview(tmp_path / "o.png")

    def test_no_preview(self, scene, tmp_path, cli_in_process):
        r = cli_in_process("render", scene, "-o", tmp_path / "o.exr", "--no-preview")
        assert r.returncode == 0, r.stderr
        assert sorted(p.name for p in tmp_path.iterdir()) == ["o.exr", "o.json", "s.toml"]

    def test_the_isp_picture_at_out_png_is_the_preview(self, scene, tmp_path, cli_in_process):
        """docs/colour.md writes the ISP picture to OUT.png: that picture is the preview, not replaced by it
        (and an earlier tone-mapped preview there is imageform's: replaced without --force)."""
        table = small_scene(**SCENE, plane={"luminance": 100}, sensor={"black_level": 64, "cfa": "RGGB"})
        table["isp"] = {"white_balance": [1, 1, 1], "ccm": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}
        scene.write_text(scene_text(table))
        assert cli_in_process("render", scene, "-o", tmp_path / "o.exr").returncode == 0
        r = cli_in_process("render", scene, "-o", tmp_path / "o.exr", "--isp", tmp_path / "o.png")
        assert r.returncode == 0, r.stderr
        assert is_imageform_picture(tmp_path / "o.png") and not is_imageform_preview(tmp_path / "o.png")
        r = cli_in_process("render", scene, "-o", tmp_path / "o.exr")          # and back, without --force
        assert r.returncode == 0, r.stderr
        assert is_imageform_preview(tmp_path / "o.png")


@pytest.fixture
def exr(tmp_path):
    data = np.stack([np.linspace(0, 4, 64, dtype=np.float32).reshape(8, 8), np.full((8, 8), 100, np.float32)], -1)
    return write_exr(tmp_path / "f.exr", data, ("Y", "DN"), {"imageform:units": "lux"})


class TestPreviewCommand:
    def test_beside_the_exr(self, exr, cli_in_process):
        r = cli_in_process("preview", exr)
        assert r.returncode == 0, r.stderr
        assert r.stdout.strip() == str(exr.with_suffix(".png")) and is_imageform_preview(exr.with_suffix(".png"))

    def test_exposure_in_stops(self, exr, tmp_path, cli_in_process):
        """+1 stop doubles the scale: the 99.5th percentile of 0..4 (64 values) is 3.96825..., white at half."""
        assert cli_in_process("preview", exr, "-o", tmp_path / "b.png", "--exposure", "1").returncode == 0
        text = (tmp_path / "b.png").read_bytes()
        top = float(np.percentile(np.linspace(0, 4, 64), 99.5))
        assert f"{2 / top:.9g} per lux".encode() in text and b"+1 stops" in text

    def test_a_channel(self, exr, tmp_path):
        from imageform.image import read_exr

        pixels, scale = tone_map(read_exr(exr), channel="DN")
        assert scale == 1 / 100 and np.all(pixels == 255)
        with pytest.raises(ValueError, match="--channel 'Q' is invalid: must be one of Y, DN"):
            preview_exr(exr, tmp_path / "q.png", channel="Q")

    def test_a_foreign_png_is_kept(self, exr, tmp_path, cli_in_process):
        (tmp_path / "mine.png").write_bytes(b"mine")
        r = cli_in_process("preview", exr, "-o", tmp_path / "mine.png")
        assert r.returncode == 2 and "imageform did not write it" in r.stderr
        assert (tmp_path / "mine.png").read_bytes() == b"mine"


def test_focus_writes_the_render_at_the_found_value(scene, tmp_path, cli_in_process, monkeypatch):
    """``focus -o OUT.exr``: the scene rendered at the value found (the search itself is the procedure's test:
    here it is replaced by its result), with its sidecar and preview."""
    from imageform.commands import focus as command
    from imageform.procedures.focus import FocusResult

    monkeypatch.setattr(command, "focus", lambda scene, key, **kw: FocusResult(key, 50.5, 1.0, 3, True))
    r = cli_in_process("focus", scene, "-o", tmp_path / "f.exr")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["value"] == 50.5
    side = json.loads((tmp_path / "f.json").read_text())
    assert side["resolved_scene"]["camera"]["image_distance"] == pytest.approx(50.5)
    assert is_imageform_preview(tmp_path / "f.png")


def test_a_sweep_case_writes_its_preview(tmp_path):
    from imageform.sweeps.case import run_case

    raw = small_scene(**{**SCENE, "render": {"spp": 2, "batches": 2}}, plane={"luminance": 100}, sensor=False)
    row = run_case("0", raw, {}, (), None, str(tmp_path), str(tmp_path))
    assert row["error"] == "", row["error"]
    assert is_imageform_preview(tmp_path / "cases" / "case-0.png")


def test_simulate_writes_its_preview(scene, tmp_path, cli_in_process):
    from imageform.image import png_bytes

    picture = tmp_path / "p.png"
    picture.write_bytes(png_bytes(np.tile(np.arange(0, 256, 32, dtype=np.uint8), (8, 1))))
    r = cli_in_process("simulate", picture, "--camera", scene, "-o", tmp_path / "sim.exr", "--distance", "5000")
    assert r.returncode == 0, r.stderr
    assert is_imageform_preview(tmp_path / "sim.png")
    r = cli_in_process("simulate", picture, "--camera", scene, "-o", tmp_path / "sim2.exr", "--distance", "5000",
                       "--no-preview")
    assert r.returncode == 0 and not (tmp_path / "sim2.png").exists()
