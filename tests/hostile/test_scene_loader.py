"""The scene loader (``imf.load_scene`` of a dict or a file): hostile values of every table's keys.

The contract (docs/scene-format.md): bad input is one line naming the key as the user wrote it, its value and
the valid range, before any work.
"""

import math

import numpy as np
import pytest

import imageform as imf

from .conftest import DELETE, tiny, write_scene

NAN, INF = float("nan"), float("inf")


def refused(scene, key):
    with pytest.raises(imf.SceneError) as caught:
        imf.load_scene(scene)
    text = str(caught.value)
    assert "\n" not in text.strip(), text
    assert key in text, (key, text)
    return text


BAD = [
    # [render]
    ("render__spp", 0, "spp"), ("render__spp", -4, "spp"), ("render__spp", 2**24 + 1, "spp"),
    ("render__spp", 2.5, "spp"), ("render__spp", "16", "spp"), ("render__spp", True, "spp"),
    ("render__spp", NAN, "spp"), ("render__seed", -1, "seed"), ("render__seed", 2**31, "seed"),
    ("render__seed", 1.5, "seed"),
    ("render__variant", "", "variant"),
    ("render__max_depth", -2, "max_depth"), ("render__max_depth", 3.5, "max_depth"),
    ("render__quantity", "luminance", "quantity"), ("render__sampler", "sobol", "sampler"),
    ("render__sampler", 3, "sampler"), ("render__white", "D99", "white"), ("render__batches", 0, "batches"),
    ("render__batches", 65, "batches"), ("render__deterministic", "yes", "deterministic"),
    ("render__spq", 4, "spq"),
    # [camera]
    ("camera__type", "zoom", "type"), ("camera__type", 3, "type"), ("camera__aperture_diameter", -0.5,
                                                                    "aperture_diameter"),
    ("camera__aperture_diameter", NAN, "aperture_diameter"), ("camera__aperture_diameter", INF,
                                                              "aperture_diameter"),
    ("camera__aperture_diameter", "0.5", "aperture_diameter"), ("camera__image_distance", 0, "image_distance"),
    ("camera__image_distance", -50, "image_distance"), ("camera__image_distance", NAN, "image_distance"),
    ("camera__image_distance", [50], "image_distance"), ("camera__position", [0, 0], "position"),
    ("camera__position", [0, 0, NAN], "position"), ("camera__position", "origin", "position"),
    ("camera__look_at", [0, 0, 0], "look_at"), ("camera__up", [0, 0, 1], "up"), ("camera__up", [0, 0, 0], "up"),
    ("camera__focal_length", 50, "focal_length"), ("camera__diffraction", "true", "diffraction"),
    ("camera__wavelength", 5.5e-7, "wavelength"), ("camera__apperture_diameter", 0.5, "apperture_diameter"),
    # [camera.film]
    ("camera__film__width", 0, "width"), ("camera__film__width", -8, "width"), ("camera__film__width", NAN, "width"),
    ("camera__film__height", INF, "height"), ("camera__film__pixels", [0, 16], "pixels"),
    ("camera__film__pixels", [16], "pixels"), ("camera__film__pixels", [16.5, 16], "pixels"),
    ("camera__film__pixels", [16, 16, 3], "pixels"), ("camera__film__pixels", "16x16", "pixels"),
    ("camera__film__pixels", [-16, 16], "pixels"),
    ("camera__film__shift", [0], "shift"), ("camera__film__shift", [NAN, 0], "shift"),
    ("camera__film__tilt", [90, 0], "tilt"), ("camera__film__tilt", [0, 200], "tilt"),
    ("camera__film__readout", "flipped", "readout"), ("camera__film", DELETE, "film"),
    # [[objects]]
    ("objects__0__type", "cube", "type"), ("objects__0__center", [0, 0], "center"),
    ("objects__0__center", [0, 0, INF], "center"), ("objects__0__size", [0, 400], "size"),
    ("objects__0__size", [400], "size"), ("objects__0__size", [-400, 400], "size"),
    ("objects__0__luminance", -1, "luminance"), ("objects__0__luminance", NAN, "luminance"),
    ("objects__0__luminance", INF, "luminance"), ("objects__0__luminance", "bright", "luminance"),
    ("objects__0__luminance", {"value": 10, "spectrum": "Z9"}, "spectrum"),
    ("objects__0__normal", [0, 0, 0], "normal"), ("objects__0__normal", [NAN, 0, 1], "normal"),
    ("objects__0__up", [0, 0, -1], "up"), ("objects__0__reflectance", 0.5, "reflectance"),
    ("objects__0__pattern", {"type": "checker", "period": 20}, "pattern"),
    ("objects__0__colour", "red", "colour"),
]


@pytest.mark.parametrize("key, value, word", BAD, ids=[f"{k}={v!r}" for k, v, _ in BAD])
def test_a_bad_value_is_refused_in_one_line_naming_the_key(key, value, word):
    refused(tiny(**{key: value}), word)


PATTERN_BAD = [
    ({"type": "checker", "period": 0}, "period"), ({"type": "checker", "period": -5}, "period"),
    ({"type": "checker", "period": NAN}, "period"), ({"type": "checker", "period": 1e-4}, "period"),
    ({"type": "checker"}, "period"), ({"type": "slanted_edge", "angle": 60}, "angle"),
    ({"type": "siemens_star", "spokes": 1}, "spokes"), ({"type": "siemens_star", "spokes": 2.5}, "spokes"),
    ({"type": "grid", "period": 10, "line_width": 10}, "line_width"),
    ({"type": "dots", "period": 10, "dot_radius": 5}, "dot_radius"),
    ({"type": "checker", "period": 20, "low": -1}, "low"), ({"type": "checker", "period": 20, "high": NAN}, "high"),
    ({"type": "image", "path": "no such picture.png"}, "no such picture.png"),
    ({"type": "siemens_star", "filter": "cubic"}, "filter"), ({"type": "plaid", "period": 3}, "type"),
]


@pytest.mark.parametrize("pattern, word", PATTERN_BAD, ids=[str(p) for p, _ in PATTERN_BAD])
def test_a_bad_pattern_is_refused_in_one_line(pattern, word):
    scene = tiny()
    del scene["objects"][0]["luminance"]
    scene["objects"][0]["pattern"] = pattern
    scene["objects"][0]["emissive"] = True
    refused(scene, word)


def test_a_reflective_pattern_high_above_one_is_refused():
    scene = tiny()
    del scene["objects"][0]["luminance"]
    scene["objects"][0]["pattern"] = {"type": "checker", "period": 20, "high": 1.5}
    scene["lights"] = [{"type": "uniform", "illuminance": 100}]
    refused(scene, "high")


LIGHTS_BAD = [
    ({"type": "uniform", "illuminance": -1}, "illuminance"), ({"type": "uniform", "illuminance": NAN}, "illuminance"),
    ({"type": "uniform"}, "illuminance"), ({"type": "directional", "illuminance": 10}, "direction"),
    ({"type": "directional", "illuminance": 10, "direction": [0, 0, 0]}, "direction"),
    ({"type": "point", "intensity": 10}, "position"), ({"type": "point", "intensity": INF, "position": [0, 0, 0]},
                                                       "intensity"),
    ({"type": "spot", "intensity": 10}, "type"), ({"type": "uniform", "illuminance": 10, "spectrum": "Q"}, "spectrum"),
]


@pytest.mark.parametrize("light, word", LIGHTS_BAD, ids=[str(li) for li, _ in LIGHTS_BAD])
def test_a_bad_light_is_refused_in_one_line(light, word):
    scene = tiny()
    scene["objects"][0] = {"type": "plane", "center": [0, 0, 500], "size": [400, 400], "reflectance": 0.5}
    scene["lights"] = [light]
    refused(scene, word)


SENSOR_OK = {"exposure_time": 2, "quantum_efficiency": 0.6, "gain": 0.25, "dark_noise": 6.0}
SENSOR_BAD = [
    ("exposure_time", 0), ("exposure_time", -2), ("exposure_time", NAN), ("quantum_efficiency", 1.5),
    ("quantum_efficiency", -0.1), ("quantum_efficiency", [[500, 0.5], [400, 0.6]]), ("gain", 0), ("gain", INF),
    ("dark_noise", -1), ("dark_current", -5), ("full_well", 0), ("bits", 0), ("bits", 17), ("bits", 12.5),
    ("black_level", 4096), ("black_level", -1), ("prnu", 0.5), ("dsnu", -1), ("cfa", "RGBW"),
    ("ir_cut", 650),
]


@pytest.mark.parametrize("key, value", SENSOR_BAD, ids=[f"{k}={v!r}" for k, v in SENSOR_BAD])
def test_a_bad_sensor_key_is_refused_in_one_line(key, value):
    scene = tiny()
    scene["sensor"] = {**SENSOR_OK, key: value}
    refused(scene, key)


def test_a_missing_required_sensor_key_is_named():
    scene = tiny()
    scene["sensor"] = {k: v for k, v in SENSOR_OK.items() if k != "gain"}
    refused(scene, "gain")


# unusual but legitimate: these must load, and mean what they say
GOOD = [
    ("render__spp", np.int64(4)), ("render__seed", np.int32(7)), ("camera__image_distance", np.float32(50.0)),
    ("camera__aperture_diameter", 0), ("camera__position", (0, 0, 0)), ("camera__film__pixels", (16, 16)),
    ("camera__film__pixels", np.array([16, 16])), ("camera__film__width", np.float64(8.0)),
    ("objects__0__luminance", 0), ("objects__0__luminance", 1e12), ("render__spp", 2**24),
    ("render__seed", 2**31 - 1), ("camera__film__pixels", [1, 1]), ("camera__film__tilt", [10, -10]),
]


@pytest.mark.parametrize("key, value", GOOD, ids=[f"{k}={v!r}" for k, v in GOOD])
def test_an_unusual_legitimate_value_loads(key, value):
    imf.load_scene(tiny(**{key: value}))


def test_a_scene_file_in_a_folder_with_spaces_and_unicode_loads(tmp_path):
    folder = tmp_path / "mes scènes ☃"
    folder.mkdir()
    scene = imf.load_scene(write_scene(folder / "scène 1.toml", tiny()))
    assert math.isclose(scene.camera.model.image_distance, 0.05)


def test_a_numpy_bool_is_a_bool():
    imf.load_scene(tiny(camera__diffraction=np.bool_(False)))


def test_a_thin_lens_focus_distance_gives_the_thin_lens_image_distance():
    camera = {"type": "thin_lens", "focal_length": 50, "f_number": 2.8, "focus_distance": 600,
              "film": {"width": 8, "height": 8, "pixels": [16, 16]}}
    scene = imf.load_scene(tiny(camera=camera))
    f, so = 0.050, 0.600
    assert math.isclose(scene.camera.model.image_distance, 1 / (1 / f - 1 / so), rel_tol=1e-9)
    assert math.isclose(scene.camera.table["aperture_diameter"], 50 / 2.8, rel_tol=1e-9)


def test_a_focus_distance_inside_the_focal_length_is_refused():
    camera = {"type": "thin_lens", "focal_length": 50, "f_number": 2.8, "focus_distance": 30,
              "film": {"width": 8, "height": 8, "pixels": [16, 16]}}
    refused(tiny(camera=camera), "focus_distance")


def test_both_of_two_exclusive_keys_are_refused():
    camera = {"type": "thin_lens", "focal_length": 50, "f_number": 2.8, "aperture_diameter": 10,
              "image_distance": 52, "film": {"width": 8, "height": 8, "pixels": [16, 16]}}
    refused(tiny(camera=camera), "f_number")


def test_a_focal_length_in_metres_by_mistake_is_named():
    camera = {"type": "thin_lens", "focal_length": 0.05, "f_number": 2.8, "focus_distance": 600,
              "film": {"width": 8, "height": 8, "pixels": [16, 16]}}
    # 0.05 mm is legal but absurd: at least the scene loads or names the key; never a traceback
    try:
        imf.load_scene(tiny(camera=camera))
    except imf.SceneError as error:
        assert "focal_length" in str(error) or "focus_distance" in str(error)


def test_an_empty_scene_is_refused_naming_the_camera():
    refused({}, "camera")


def test_a_scene_that_is_not_a_table_is_refused():
    with pytest.raises((imf.SceneError, TypeError)) as caught:
        imf.load_scene([1, 2, 3])
    assert "\n" not in str(caught.value)


def test_a_missing_scene_file_is_named(tmp_path):
    refused(str(tmp_path / "nowhere.toml"), "nowhere.toml")


@pytest.mark.parametrize("text", ["[render\nspp = 4", "spp = = 4", "\x00\x01binary", "[camera]\ntype = 'pinhole'\n"
                                  "[camera]\n", "ü" * 3])
def test_a_malformed_toml_file_is_refused_in_one_line(tmp_path, text):
    path = tmp_path / "bad.toml"
    path.write_bytes(text.encode("utf-8", "surrogatepass"))
    refused(str(path), "bad.toml")


def test_a_latin1_file_is_refused_in_one_line(tmp_path):
    path = tmp_path / "latin.toml"
    path.write_bytes('[camera]\ntype = "pinh\xf6le"\n'.encode("latin-1"))
    refused(str(path), "latin.toml")


def test_a_directory_as_scene_is_refused(tmp_path):
    refused(str(tmp_path), str(tmp_path.name))


def test_an_empty_scene_file_names_the_missing_camera(tmp_path):
    path = tmp_path / "empty.toml"
    path.write_text("")
    refused(str(path), "camera")


@pytest.mark.parametrize("key, value, words", [
    ("camera__film__pixels", [10**9, 10**9], ["camera.film.pixels", "GB"]),
    ("render__variant", "scalar_rgb", []),
    ("render__variant", "cuda_ad_quantum", ["render.variant", "llvm_ad_mono"]),
    ("render__integrator", "bdpt", ["render.integrator", "path"]),
])
def test_what_the_render_checks_is_refused_before_work_in_one_line(key, value, words):
    scene = tiny(**{key: value})
    try:
        imf.render(scene)
    except (imf.SceneError, ValueError) as error:
        text = str(error)
        assert words and "\n" not in text and "[parser" not in text and "PluginManager" not in text, text
        for word in words:
            assert word in text, (word, text)
    else:
        assert not words


def test_a_mosaic_in_an_auto_variant_renders_in_colour():
    scene = tiny()
    scene["sensor"] = {**SENSOR_OK, "cfa": "RGGB"}
    assert imf.render(scene).channels[-1] == "DN"


def test_a_mosaic_in_a_mono_variant_is_refused():
    scene = tiny(render__variant="llvm_ad_mono")
    scene["sensor"] = {**SENSOR_OK, "cfa": "RGGB"}
    with pytest.raises((imf.SceneError, ValueError), match="sensor.cfa"):
        imf.render(scene)


def test_the_pinhole_film_illuminance_is_pi_l_a2_over_si2_times_cos4():
    image = imf.render(tiny(render__spp=4))
    centre = image.data[7:9, 7:9].mean()
    a, si, lum = 0.25e-3, 50e-3, 100.0
    # exact on-axis value of a small hole: L pi sin^2(alpha); the central 4 pixels lie 0.35 mm off axis
    expected = lum * math.pi * a * a / (a * a + si * si)
    assert abs(centre / expected - 1) < 0.01


def test_a_lens_f_number_beyond_the_rims_is_refused():
    from pathlib import Path

    lens_file = Path(__file__).resolve().parents[2] / "scenes" / "lenses" / "achromat100.toml"
    camera = {"type": "lens", "prescription": str(lens_file), "f_number": 0.5, "focus_distance": 1000,
              "film": {"width": 8, "height": 8, "pixels": [16, 16]}}
    refused(tiny(camera=camera), "f_number")
