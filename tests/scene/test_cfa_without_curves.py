"""A colour mosaic (``sensor.cfa``) without ``sensor.spectral_sensitivity`` exposes the film's linear Rec. 709
R, G, B. In a spectral variant (``auto`` picks one for spectral inputs such as a ColorChecker) those are a
matrix of the XYZ film, and they go negative: saturated patches lie outside the Rec. 709 gamut, and each sample's
single wavelengths do too. The render is refused before any work, naming that cause."""

import numpy as np
import pytest

import imageform as imf
from imageform.scene import render as render_module

pytest.importorskip("mitsuba")

SENSOR = {"quantum_efficiency": 0.5, "cfa": "RGGB", "exposure_time": 0.2, "gain": 0.1, "dark_noise": 3.0,
          "full_well": 40000, "bits": 12, "black_level": 64}
ISP = '[isp]\nwhite_balance = [2.0, 1.0, 1.5]\nccm = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\nexposure = "auto"\n'


def _chart_scene(sensor=True):
    data = {"render": {"spp": 4, "white": "D65"},
            "camera": {"type": "pinhole", "aperture_diameter": 0.5, "image_distance": 50,
                       "film": {"width": 24, "height": 16, "pixels": [48, 32]}},
            "objects": [{"type": "colorchecker", "center": [0, 0, 1000], "size": [400, 270]}],
            "lights": [{"type": "uniform", "illuminance": 400, "spectrum": "D65"}]}
    if sensor:
        data["sensor"] = dict(SENSOR)
    return data


def _toml(data, extra=""):
    import tomli_w

    return tomli_w.dumps(data) + extra


def test_the_spectral_films_rec709_rgb_of_a_colorchecker_goes_negative():
    """The cause itself: the chart's spectral render without a sensor has negative R, G, B somewhere."""
    image = imf.render(imf.load_scene(_chart_scene(sensor=False)), variant="llvm_ad_spectral")
    rgb = np.stack([image.channel(c) for c in "RGB"], axis=-1)
    assert rgb.min() < -0.01 * rgb.max()          # measured: -0.00049 against a maximum of 0.0162


def test_a_mosaic_without_curves_in_a_spectral_variant_is_refused_before_the_render(monkeypatch):
    def no_render(*args, **kwargs):
        raise AssertionError("the scene was built for a render")

    monkeypatch.setattr(render_module, "scene_entries", no_render)
    with pytest.raises(ValueError) as error:
        imf.render(imf.load_scene(_chart_scene()))
    text = str(error.value)
    assert "\n" not in text
    assert text.startswith("sensor.cfa = 'RGGB' without sensor.spectral_sensitivity is invalid in a spectral "
                           "variant"), text
    assert "negative" in text and "objects[0]" in text and "spectral_sensitivity" in text


@pytest.mark.filterwarnings("ignore:the render.s Monte Carlo noise")
def test_a_mosaic_without_curves_renders_in_an_rgb_variant():
    data = _chart_scene()
    data["render"]["variant"] = "llvm_ad_rgb"
    with pytest.warns(render_module.SceneWarning, match="linear sRGB colours"):
        image = imf.render(imf.load_scene(data))
    assert "DN" in image.channels


@pytest.mark.parametrize("isp", [False, True])
def test_the_command_names_the_cause_in_one_line_with_and_without_isp(tmp_path, cli_in_process, isp):
    scene = tmp_path / "chart.toml"
    scene.write_text(_toml(_chart_scene(), ISP if isp else ""))
    args = ["render", scene, "-o", tmp_path / "out.exr"] + (["--isp", tmp_path / "out.png"] if isp else [])
    result = cli_in_process(*args)
    assert result.returncode != 0
    errors = [line for line in result.stderr.splitlines() if "error" in line]
    assert len(errors) == 1 and "sensor.cfa = 'RGGB' without sensor.spectral_sensitivity" in errors[0], \
        result.stderr
    assert "must be finite" not in result.stderr
    assert not (tmp_path / "out.exr").exists()
