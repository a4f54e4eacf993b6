"""The plain-Mitsuba plugins (``import imageform.mitsuba``): hostile keys at load, and hostile values set through
``mi.traverse(...)[...]`` and ``params.update()``. A bad value is one line naming the plugin, the key, its value
and the range (the last line of Mitsuba's RuntimeError at load; a ValueError from ``update``), and a refused
update leaves the camera as it was."""

import math
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
LENS = ROOT / "scenes" / "lenses" / "achromat100.toml"
NAN, INF = float("nan"), float("inf")


@pytest.fixture(scope="module")
def mi():
    import mitsuba

    from imageform.variants import select_variant

    mitsuba.set_variant(select_variant("mono"))
    import imageform.mitsuba as plain

    plain.register()
    return mitsuba


def film(w=4, h=4):
    return {"type": "hdrfilm", "width": w, "height": h, "pixel_format": "luminance", "component_format": "float32",
            "rfilter": {"type": "box"}, "sample_border": False}


def thin_lens(**extra):
    return {"type": "imageform_thin_lens", "unit": 1000.0, "focal_length": 50.0, "f_number": 2.8,
            "focus_distance": 1000.0, "film_width": 36.0, "film_height": 24.0, "film": film()} | extra


def pinhole(**extra):
    return {"type": "imageform_pinhole", "unit": 1000.0, "aperture_diameter": 0.5, "image_distance": 50.0,
            "film_width": 8.0, "film_height": 8.0, "film": film()} | extra


def last_line(error):
    return str(error).strip().splitlines()[-1]


def load_refused(mi, keys, word):
    with pytest.raises((RuntimeError, ValueError)) as caught:
        mi.load_dict(keys)
    line = last_line(caught.value)
    assert word in line and "imageform_" in line, str(caught.value)[-600:]
    return caught.value


LOAD_BAD = [
    (thin_lens(unit=0.0), "unit"), (thin_lens(unit=-1000.0), "unit"), (thin_lens(unit=NAN), "unit"),
    (thin_lens(focal_length=0.0), "focal_length"), (thin_lens(focal_length=NAN), "focal_length"),
    (thin_lens(f_number=0.0), "f_number"), (thin_lens(f_number=-2.8), "f_number"),
    (thin_lens(focus_distance=10.0), "focus_distance"), (thin_lens(film_width=0.0), "film_width"),
    (thin_lens(film_height=INF), "film_height"), (thin_lens(film_shift="1"), "film_shift"),
    (thin_lens(film_shift="a, b"), "film_shift"), (thin_lens(film_tilt="95, 0"), "film_tilt"),
    (thin_lens(film_readout="sideways"), "film_readout"), (thin_lens(wavelength=5.0), "wavelength"),
    (thin_lens(aperture_diameter=10.0), "aperture_diameter"),
    (pinhole(aperture_diameter=-0.5), "aperture_diameter"), (pinhole(image_distance=0.0), "image_distance"),
    ({k: v for k, v in pinhole().items() if k != "unit"}, "unit"),
    ({k: v for k, v in pinhole().items() if k != "film_width"}, "film_width"),
    ({"type": "imageform_compound", "unit": 1000.0, "elements": "100, 0", "image_distance": 30.0,
      "film_width": 10.0, "film_height": 10.0, "film": film()}, "elements"),
    ({"type": "imageform_compound", "unit": 1000.0, "elements": "", "image_distance": 30.0,
      "film_width": 10.0, "film_height": 10.0, "film": film()}, "elements"),
    ({"type": "imageform_compound", "unit": 1000.0, "elements": "100, 0, 40; 100, -5, 40", "image_distance": 30.0,
      "film_width": 10.0, "film_height": 10.0, "film": film()}, "behind"),
    ({"type": "imageform_lens", "unit": 1000.0, "prescription": "/no/such/lens.toml", "focus_distance": 1000.0,
      "film_width": 10.0, "film_height": 10.0, "film": film()}, "lens.toml"),
    ({"type": "imageform_lens", "unit": 1000.0, "prescription": str(LENS), "focus_distance": 1000.0,
      "stop_blades": 2, "film_width": 10.0, "film_height": 10.0, "film": film()}, "stop_blades"),
    ({"type": "imageform_lens", "unit": 1000.0, "prescription": str(LENS), "f_number": 0.5,
      "focus_distance": 1000.0, "film_width": 10.0, "film_height": 10.0, "film": film()}, "f_number"),
]


@pytest.mark.parametrize("keys, word", LOAD_BAD, ids=[f"case{i}" for i in range(len(LOAD_BAD))])
def test_a_bad_key_at_load_is_one_line(mi, keys, word):
    load_refused(mi, keys, word)


def test_a_scaled_to_world_is_refused(mi):
    load_refused(mi, pinhole(to_world=mi.ScalarTransform4f().scale(2.0)), "to_world")


UPDATE_BAD = [
    ("image_distance", -1.0), ("image_distance", 0.0), ("image_distance", NAN), ("image_distance", INF),
    ("aperture_diameter", -1.0), ("aperture_diameter", NAN), ("focal_length", 0.0), ("focal_length", NAN),
    ("tilt_0", 95.0), ("tilt_1", NAN), ("shift_u", INF), ("shift_v", NAN),
]


@pytest.mark.parametrize("key, value", UPDATE_BAD, ids=[f"{k}={v}" for k, v in UPDATE_BAD])
def test_a_bad_value_through_params_is_one_line_and_keeps_the_camera(mi, key, value):
    sensor = mi.load_dict(thin_lens())
    before = sensor.model
    params = mi.traverse(sensor)
    params[key] = value
    with pytest.raises(ValueError) as caught:
        params.update()
    text = str(caught.value)
    assert "\n" not in text and key.split("_")[0] in text and "imageform_thin_lens" in text, text
    assert sensor.model == before


@pytest.mark.parametrize("value", [np.float64(60.0), 60, np.float32(60.0)])
def test_python_and_numpy_numbers_through_params(mi, value):
    sensor = mi.load_dict(thin_lens())
    params = mi.traverse(sensor)
    params["image_distance"] = value
    params.update()
    assert sensor.model.image_distance == pytest.approx(0.06, rel=1e-7)


def test_a_string_through_params_is_refused(mi):
    sensor = mi.load_dict(thin_lens())
    params = mi.traverse(sensor)
    with pytest.raises((TypeError, ValueError)):
        params["image_distance"] = "60"
        params.update()


def test_a_wide_value_through_params_is_refused(mi):
    sensor = mi.load_dict(thin_lens())
    params = mi.traverse(sensor)
    params["image_distance"] = mi.Float([50.0, 60.0])
    with pytest.raises((TypeError, ValueError, RuntimeError)) as caught:
        params.update()
    assert "image_distance" in last_line(caught.value)


def test_the_thin_lens_focus_distance_gives_the_lens_equation(mi):
    sensor = mi.load_dict(thin_lens(focus_distance=600.0))
    assert sensor.model.image_distance == pytest.approx(1 / (1 / 0.05 - 1 / 0.6), rel=1e-12)


def test_a_refused_lens_update_keeps_the_lens(mi):
    sensor = mi.load_dict({"type": "imageform_lens", "unit": 1000.0, "prescription": str(LENS),
                           "focus_distance": 1000.0, "film_width": 10.0, "film_height": 10.0, "film": film()})
    before = sensor.model
    params = mi.traverse(sensor)
    params["stop_diameter"] = 1e6
    with pytest.raises(ValueError) as caught:
        params.update()
    assert "stop_diameter" in str(caught.value) and "\n" not in str(caught.value)
    assert sensor.model == before


@pytest.mark.parametrize("key, value", [
    ("surfaces.1.curvature", 10.0), ("surfaces.1.thickness", -1.0), ("surfaces.1.curvature", NAN),
])
def test_a_bad_lens_surface_update_is_one_line(mi, key, value):
    sensor = mi.load_dict({"type": "imageform_lens", "unit": 1000.0, "prescription": str(LENS),
                           "focus_distance": 1000.0, "film_width": 10.0, "film_height": 10.0, "film": film()})
    params = mi.traverse(sensor)
    params[key] = value
    with pytest.raises(ValueError) as caught:
        params.update()
    text = str(caught.value)
    assert "\n" not in text and key.split(".")[0] in text, text


def test_the_pinhole_irradiance_through_the_plugin(mi):
    wall = {"type": "rectangle", "to_world": mi.ScalarTransform4f().translate([0, 0, 1]).rotate([0, 1, 0], 180)
            .scale(5), "emitter": {"type": "area", "radiance": {"type": "uniform", "value": 1.0}}}
    scene = mi.load_dict({"type": "scene", "integrator": {"type": "direct"}, "wall": wall,
                          "sensor": pinhole(film_width=0.2, film_height=0.2)})
    image = np.asarray(mi.render(scene, spp=64, seed=0)).ravel()
    a, si = 0.25e-3, 0.05
    assert abs(image.mean() / (math.pi * a * a / (a * a + si * si)) - 1) < 1e-3
