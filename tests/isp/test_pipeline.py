"""The ISP's steps on arrays: the [isp] table's error paths, black level, white balance, demosaicing, exposure,
the whole chain on a noise-free chart mosaic, and the picture files."""

import numpy as np
import pytest

from imageform.isp import colorchecker, picture, pipeline
from imageform.isp.settings import isp_from_table

pytestmark = pytest.mark.filterwarnings("ignore:Aligning")

IDENTITY = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]


@pytest.mark.parametrize("table,message", [
    ({"colour": 1}, "isp.colour is not a valid key"),
    ({"white_balance": "D99"}, "isp.white_balance = 'D99' is invalid"),
    ({"white_balance": [1, 2]}, "isp.white_balance = \\[1, 2\\] is invalid"),
    ({"white_balance": [1, 0, 1]}, "gains must be three finite numbers > 0"),
    ({"white_balance": [1, float("nan"), 1]}, "isp.white_balance"),
    ({"white_balance": 3}, "isp.white_balance = 3 is invalid"),
    ({"demosaic": "ahd"}, "isp.demosaic = 'ahd' is invalid: must be one of bilinear, malvar2004, menon2007"),
    ({"ccm": [[1, 0], [0, 1]]}, "isp.ccm = .* must be a 3x3 list"),
    ({"ccm": [[1, 0, 0], [0, 1, 0], [0, 0, True]]}, "isp.ccm"),
    ({"ccm": [[1, 1, 1], [1, 1, 1], [1, 1, 1]]}, "singular"),
    ({"ccm": "missing.json"}, "the file does not exist"),
    ({"exposure": 0}, "isp.exposure = 0 is invalid"),
    ({"exposure": "bright"}, "isp.exposure = 'bright' is invalid"),
    ({"output": "rec2020"}, "isp.output = 'rec2020' is invalid: must be one of srgb, linear"),
])
def test_every_bad_value_is_one_line(table, message, tmp_path):
    with pytest.raises(ValueError, match=message) as info:
        isp_from_table(table, tmp_path)
    assert "\n" not in str(info.value)


def test_ccm_json_is_read_relative_to_the_scene_folder(tmp_path):
    from imageform.isp.ccm import write_ccm

    m = [[1.5, -0.3, -0.2], [-0.1, 1.2, -0.1], [0.0, -0.4, 1.4]]
    write_ccm(tmp_path / "ccm.json", m, [2, 1, 1.5], "D65", "Nikon 5100 (NPL)")
    s = isp_from_table({"ccm": "ccm.json"}, tmp_path)
    assert np.allclose(s.ccm_matrix, m) and s.ccm_file["sensitivity"] == "Nikon 5100 (NPL)"
    (tmp_path / "bad.json").write_text("{\"matrix\": [1, 2]}")
    with pytest.raises(ValueError, match="bad.json"):
        isp_from_table({"ccm": "bad.json"}, tmp_path)


def test_gray_world_makes_the_channel_means_equal():
    rng = np.random.default_rng(0)
    rgb = rng.uniform(0.1, 1.0, (16, 16, 3)) * [3.0, 1.0, 0.25]
    gains = pipeline.white_balance_gains("gray_world", rgb, "none")
    assert np.allclose((rgb * gains).reshape(-1, 3).mean(axis=0), rgb[..., 1].mean())


@pytest.mark.parametrize("cfa", ["RGGB", "BGGR", "GRBG", "GBRG"])
@pytest.mark.parametrize("method", ["bilinear", "malvar2004", "menon2007"])
def test_a_uniform_colour_mosaic_demosaics_exactly_to_the_border(cfa, method):
    from imageform.sensor.model import cfa_channels

    colour = np.array([0.7, 0.4, 0.2])
    mosaic = colour[cfa_channels(cfa, (12, 10))]
    assert np.allclose(pipeline.demosaic(mosaic, cfa, method), colour, atol=1e-6)


def test_auto_exposure_puts_the_99th_percentile_at_0_9():
    rgb = np.random.default_rng(1).uniform(0, 5, (100, 100, 3)).astype(np.float32)
    factor = pipeline.exposure_factor(rgb, "auto")
    assert np.mean(rgb.max(axis=-1) * factor <= 0.9) == pytest.approx(0.99, abs=1e-4)


def _chart_mosaic(sensitivity, illuminant, cfa="RGGB", block=24, black=64.0, scale=2000.0):
    """A noise-free mosaic of the 24 patches (4 x 6 blocks) from the camera's spectral model."""
    from imageform.sensor.model import cfa_channels

    resp = colorchecker.camera_responses(sensitivity, illuminant)
    resp = resp / resp.max() * scale
    rgb = np.repeat(np.repeat(resp.reshape(4, 6, 3), block, 0), block, 1)
    if cfa == "none":
        return rgb + black
    return np.take_along_axis(rgb, cfa_channels(cfa, rgb.shape[:2])[..., None], -1)[..., 0] + black


def _patch_means(image, block=24, margin=6):
    return np.array([image[r * block + margin:(r + 1) * block - margin, c * block + margin:(c + 1) * block - margin]
                     .reshape(-1, 3).mean(axis=0) for r in range(4) for c in range(6)])


@pytest.mark.parametrize("cfa,method", [("RGGB", "menon2007"), ("GBRG", "bilinear"), ("none", "malvar2004")])
def test_the_chain_on_a_noise_free_chart_reaches_the_spectral_floor(cfa, method):
    """With exact patch values, the processed chart's Delta E is the 3x3 matrix's floor: the patch interiors of a
    mosaic demosaic exactly, and the white balance and CCM are those of the floor."""
    from imageform.isp import ccm
    from imageform.sensor.spectral import load_sensitivity

    s = load_sensitivity("Nikon 5100 (NPL)")
    settings = isp_from_table({"white_balance": "A", "demosaic": method, "exposure": 1e-3, "output": "linear"})
    out = pipeline.process(_chart_mosaic(s, "A", cfa), settings, black_level=64, cfa=cfa, sensitivity=s)
    measured = colorchecker.measured_lab(_patch_means(out.linear), "A")
    matrix, gains = ccm.auto_ccm(s, "A")
    floor_cam = colorchecker.camera_responses(s, "A") * gains
    floor = colorchecker.measured_lab(floor_cam @ matrix.T, "A")
    assert np.allclose(out.record["white_balance"]["gains"], gains)
    assert np.max(colorchecker.delta_e_2000(measured, floor)) < 1e-3


def test_illuminant_white_balance_needs_curves():
    settings = isp_from_table({"white_balance": "D65", "ccm": IDENTITY})
    with pytest.raises(ValueError, match="needs the sensor's spectral curves"):
        pipeline.process(np.ones((4, 4)), settings, black_level=0, cfa="RGGB")
    with pytest.raises(ValueError, match="needs a \\[sensor\\]"):
        pipeline.check_isp_inputs(settings, None, None)


def test_dn_shape_must_fit_the_cfa():
    settings = isp_from_table({"white_balance": [1, 1, 1], "ccm": IDENTITY})
    with pytest.raises(ValueError, match="H x W x 3"):
        pipeline.process(np.ones((4, 4)), settings, black_level=0, cfa="none")


@pytest.mark.parametrize("name,bits", [("a.png", 8), ("a.png", 16), ("a.tiff", 16), ("a.tif", 8), ("a.jpg", 8)])
def test_pictures_round_trip_and_carry_the_mark(tmp_path, name, bits):
    values = np.linspace(0, 1, 4 * 5 * 3).reshape(4, 5, 3)
    path = picture.write_picture(tmp_path / name, values, bits)
    back = picture.read_picture(path).astype(float) / ((1 << bits) - 1)
    assert back.shape == (4, 5, 3)
    assert np.max(np.abs(back - values)) <= (0.5 / ((1 << bits) - 1) if name != "a.jpg" else 0.1)
    assert picture.is_imageform_picture(path)
    (tmp_path / "other.png").write_bytes(b"\x89PNG\r\n\x1a\nnot ours")
    assert not picture.is_imageform_picture(tmp_path / "other.png")


@pytest.mark.parametrize("name,bits,message", [("a.bmp", None, "must end in"), ("a.jpg", 16, "must be 8"),
                                               ("a.png", 12, "must be 8 or 16")])
def test_picture_names_and_depths_are_checked(name, bits, message):
    with pytest.raises(ValueError, match=message):
        picture.picture_bits(name, bits)


def test_a_ccm_json_of_other_curves_is_used_with_one_warning(tmp_path):
    from types import SimpleNamespace

    from imageform.isp.ccm import write_ccm
    from imageform.sensor.spectral import load_sensitivity

    write_ccm(tmp_path / "ccm.json", IDENTITY, [1, 1, 1], "A", "Sigma SDMerill (NPL)")
    settings = isp_from_table({"ccm": "ccm.json", "white_balance": "D65", "exposure": 1, "output": "linear"},
                              tmp_path)
    sensor = SimpleNamespace(black_level=0.0, cfa="RGGB", max_dn=4095, full_well=1e4, gain=0.4,
                             sensitivity=load_sensitivity("Nikon 5100 (NPL)"))
    image = SimpleNamespace(channels=("DN",), channel=lambda name: np.full((4, 4), 0.25))
    with pytest.warns(UserWarning, match="fitted for the curves 'Sigma SDMerill \\(NPL\\)'.*under 'A'") as seen:
        out = pipeline.process_image(image, sensor, settings)
    assert len(seen) == 1 and out.record["ccm"]["source"].endswith("ccm.json")


def test_a_saturated_white_stays_white_and_is_counted():
    """A full well on every filter (DN = round(K full_well + black level), below the ADC's 4095): the white
    balance's gains must not lift red and blue past green (magenta); cameras clip after the white balance."""
    from types import SimpleNamespace

    sensor = SimpleNamespace(black_level=64.0, cfa="RGGB", max_dn=4095, full_well=1e4, gain=0.25, sensitivity=None)
    saturated = round(sensor.gain * sensor.full_well + sensor.black_level)
    assert saturated < sensor.max_dn
    image = SimpleNamespace(channels=("DN",), channel=lambda name: np.full((16, 16), float(saturated)))
    settings = isp_from_table({"white_balance": [2.0, 1.0, 1.5], "ccm": IDENTITY, "exposure": 1e-3,
                               "output": "linear"})
    out = pipeline.process_image(image, sensor, settings)
    centre = out.linear[4:-4, 4:-4].reshape(-1, 3)
    assert np.allclose(centre, centre[:, 1:2], rtol=1e-6)          # R = G = B
    assert out.record["saturated_fraction"] == 1.0
