"""``imageform colorchecker``: its files, the chart found on the film, and its refusals before the render."""

import json

import pytest

from ..scenes import scene_text, small_scene

CHART_CAMERA = {
    "render": {"spp": 16},
    "camera": {"f_number": 4, "image_distance": None, "focus_distance": 5000},
    "film": {"width": 1.2, "height": 0.8, "pixels": [180, 120]},
    "plane": {"size": [100, 100], "reflectance": 0.5},
    "sensor": {"exposure_time": 10, "gain": 0.1, "dark_noise": 3.0, "full_well": 40000, "black_level": 64,
               "cfa": "RGGB", "spectral_sensitivity": "Nikon 5100 (NPL)"},
}
CAMERA = scene_text(small_scene(**CHART_CAMERA))


def _camera(tmp_path, text=CAMERA):
    path = tmp_path / "camera.toml"
    path.write_text(text)
    return path


@pytest.mark.render
@pytest.mark.slow
def test_colorchecker_writes_its_three_files_near_the_floor(tmp_path, cli_in_process):
    camera = _camera(tmp_path)
    run = cli_in_process("colorchecker", camera, "-o", tmp_path / "out", "--illuminant", "A")
    assert run.returncode == 0, run.stderr
    ccm = json.loads((tmp_path / "out" / "ccm.json").read_text())
    report = json.loads((tmp_path / "out" / "report.json").read_text())
    assert {"matrix", "white_balance", "illuminant", "sensitivity"} <= set(ccm) and ccm["illuminant"] == "A"
    assert ccm["valid"] is True and report["valid"] is True and report["reason"] is None
    assert [sum(row) for row in ccm["matrix"]] == pytest.approx([1, 1, 1], abs=1e-9)
    assert len(report["patches"]) == 24 and report["patches"][0]["name"] == "dark skin"
    assert set(report["patches"][0]) == {"name", "reference_lab", "measured_lab", "delta_e_2000"}
    # windows on the wrong patches would give Delta E of tens; the render's noise adds well under 1 to the floor
    # (the colour_isp rows: 0.04 to 0.2 for the Nikon at similar patch sizes and samples)
    assert report["mean"] < report["floor"]["mean"] + 1.0
    assert (tmp_path / "out" / "chart.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # a second run replaces its own files without --force
    assert cli_in_process("colorchecker", camera, "-o", tmp_path / "out", "--illuminant", "A",
                          "--spp", "4").returncode == 0


@pytest.mark.parametrize("edit,args,message", [
    ({"sensor": False}, [], "a [sensor] table is required"),
    ({"sensor": CHART_CAMERA["sensor"] | {"spectral_sensitivity": None}}, [],
     "sensor.spectral_sensitivity is required"),
    ({}, ["--illuminant", "D99"], "illuminant = 'D99' is invalid"),
    ({"film": CHART_CAMERA["film"] | {"pixels": [30, 20]}}, [], "is out of range for the chart"),
])
def test_refusals_come_before_the_render(tmp_path, cli_in_process, edit, args, message):
    camera = _camera(tmp_path, scene_text(small_scene(**CHART_CAMERA | edit)))
    run = cli_in_process("colorchecker", camera, "-o", tmp_path / "out", *args)
    assert run.returncode == 2 and message in run.stderr, run.stderr
    assert not (tmp_path / "out").exists()


def test_a_foreign_file_in_the_folder_is_not_replaced(tmp_path, cli_in_process):
    camera = _camera(tmp_path)
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "report.json").write_text("{\"mine\": 1}")
    run = cli_in_process("colorchecker", camera, "-o", tmp_path / "out")
    assert run.returncode == 2 and "report.json" in run.stderr
    assert (tmp_path / "out" / "report.json").read_text() == "{\"mine\": 1}"
