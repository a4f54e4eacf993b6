"""The ColorChecker characterisation's camera file and the resolution it needs: a camera file needs no
``[[objects]]`` (the command places its own chart), and a camera whose blur mixes a patch's measured square with
its surroundings gives a calibration marked ``valid: false`` with the reason (checked before the render, warned
in one line), which a scene's ``isp.ccm`` then refuses."""

import json

import pytest

from imageform.procedures import chart

SENSOR = """
[sensor]
exposure_time = 10
quantum_efficiency = 0.6
gain = 0.1
dark_noise = 3.0
full_well = 40000
bits = 12
black_level = 64
cfa = "RGGB"
spectral_sensitivity = "Nikon 5100 (NPL)"
"""

THIN_LENS = """
[render]
spp = 4

[camera]
type = "thin_lens"
focal_length = 50
f_number = 4
focus_distance = 5000

[camera.film]
width = 1.2
height = 0.8
pixels = [180, 120]
""" + SENSOR

PINHOLE = """
[render]
spp = 2

[camera]
type = "pinhole"
aperture_diameter = 0.5
image_distance = 50

[camera.film]
width = 6
height = 4
pixels = [180, 120]
""" + SENSOR


def _file(tmp_path, text, name="camera.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_a_camera_file_without_objects_is_a_camera_file(tmp_path):
    scene = chart.chart_scene(_file(tmp_path, THIN_LENS))
    assert [o.type for o in scene.objects] == ["colorchecker"]


def test_a_camera_file_with_a_bad_key_is_still_refused_in_one_line(tmp_path):
    with pytest.raises(ValueError) as error:
        chart.chart_scene(_file(tmp_path, THIN_LENS.replace("f_number = 4", "f_number = -4")))
    assert "\n" not in str(error.value) and "f_number = -4" in str(error.value)


def test_the_pinholes_blur_against_a_patchs_image(tmp_path):
    """An independent account of the 0.5 mm pinhole: the chart at 100 image distances (5 m), its geometric blur
    d (1 + S_I / S_O) (similar triangles), the patch's image side from the chart's fill of the film."""
    scene = chart.chart_scene(_file(tmp_path, PINHOLE))
    blur = chart.chart_blur(scene)
    s_o, s_i, d = 5.0, 0.05, 0.5e-3
    assert blur["geometric_m"] == pytest.approx(d * (1 + s_i / s_o), rel=1e-9)
    assert blur["diffraction_m"] == 0.0                     # the camera does not render diffraction
    # the chart's width on the film is FILL of the 4 mm film height times its aspect 279 / 190; 6 patches
    # across, each PATCH_FILL of its pitch
    side = 0.85 * min(6e-3, 4e-3 * 279 / 190) / 6 * 0.8
    assert blur["patch_m"] == pytest.approx(side, rel=1e-6)
    pitch = 6e-3 / 180
    allowed = (1 - chart.WINDOW) / 2 * side - (chart.DEMOSAIC_REACH + 0.5) * pitch
    assert blur["allowed_m"] == pytest.approx(2 * allowed, rel=1e-6)
    assert blur["valid"] is False
    assert "0.505 mm" in blur["reason"] and "\n" not in blur["reason"]


def test_a_focused_lens_resolves_the_patches(tmp_path):
    blur = chart.chart_blur(chart.chart_scene(_file(tmp_path, THIN_LENS)))
    assert blur["geometric_m"] == pytest.approx(0.0, abs=1e-12) and blur["valid"] is True
    assert blur["reason"] is None


def test_diffraction_counts_where_the_camera_renders_it(tmp_path):
    text = THIN_LENS.replace("focus_distance = 5000", "focus_distance = 5000\ndiffraction = true")
    blur = chart.chart_blur(chart.chart_scene(_file(tmp_path, text)))
    working_f = 4 * (1 + 0.05 / (5.0 - 0.05))                    # N (1 + |m|) of the focused thin lens
    airy = 2 * 1.2196698912665045 * chart.BLUR_WAVELENGTH * working_f   # first dark ring's diameter
    assert blur["diffraction_m"] == pytest.approx(airy, rel=1e-6)


@pytest.mark.render
def test_a_pinhole_calibration_is_marked_invalid_and_refused_by_scenes(tmp_path, cli_in_process):
    camera = _file(tmp_path, PINHOLE)
    run = cli_in_process("colorchecker", camera, "-o", tmp_path / "out", "--spp", "2")
    assert run.returncode == 0, run.stderr
    warned = [line for line in run.stderr.splitlines() if "patches are not resolved" in line]
    assert len(warned) == 1 and warned[0].startswith("imageform: warning: "), run.stderr
    ccm = json.loads((tmp_path / "out" / "ccm.json").read_text())
    report = json.loads((tmp_path / "out" / "report.json").read_text())
    for data in (ccm, report):
        assert data["valid"] is False and "not resolved" in data["reason"]
    assert "invalid" in run.stdout
    scene = _file(tmp_path, THIN_LENS + f'\n[isp]\nccm = "{tmp_path / "out" / "ccm.json"}"\n'
                  '\n[[objects]]\ntype = "plane"\ncenter = [0, 0, 5000]\nsize = [100, 100]\nreflectance = 0.5\n',
                  "scene.toml")
    import imageform as imf

    with pytest.raises(ValueError) as error:
        imf.load_scene(scene)
    assert "valid = false" in str(error.value) and "\n" not in str(error.value)


def test_a_lens_focused_at_infinity_sees_the_chart_defocused(tmp_path):
    """The chart at 100 focal lengths (5 m) in front of a thin lens focused at infinity: the defocus disk
    D |1 - S_I / S_I'| (similar triangles, the lens equation for S_I')."""
    text = THIN_LENS.replace("focus_distance = 5000", "image_distance = 50").replace("f_number = 4", "f_number = 2")
    blur = chart.chart_blur(chart.chart_scene(_file(tmp_path, text)))
    f, s_o, d = 0.05, 5.0, 0.025
    s_image = 1 / (1 / f - 1 / s_o)
    assert blur["geometric_m"] == pytest.approx(d * abs(1 - f / s_image), rel=1e-9)
    assert blur["valid"] is False                       # 0.25 mm against patches of 0.13 mm
