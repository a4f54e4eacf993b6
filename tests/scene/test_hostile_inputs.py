"""Hostile values for meshes, patterns, simulate and their keys: values that would reach Mitsuba as overflow, NaN
pixels, black films or tracebacks are refused before any render, in one line naming the key and the valid range.
The ranges are Mitsuba's float32 limits (:mod:`imageform.units`)."""

from pathlib import Path

import pytest

import imageform as imf
from imageform.procedures.simulate import simulate_scene
from imageform.scene.schema import SceneError
from imageform.units import MAX_RADIANCE, MAX_SCENE_LENGTH

DATA = Path(__file__).resolve().parents[1] / "data"
SCENES = Path(__file__).resolve().parents[2] / "src" / "imageform" / "scenes"
PICTURE = SCENES / "simulate" / "bar_target.png"
CAMERA = SCENES / "simulate" / "camera.toml"


def one_line(error):
    text = str(error.value)
    assert "\n" not in text, text
    return text


def test_the_float32_limits_are_derived():
    assert MAX_SCENE_LENGTH == pytest.approx(1.8446744e19, rel=1e-7)          # sqrt(FLT_MAX)
    assert MAX_RADIANCE == pytest.approx(3.4028235e38 / (3.141592653589793 * 2 ** 24), rel=1e-7)


def test_a_mesh_unit_that_overflows_float32_is_refused():
    scene = {"render": {"spp": 4}, "camera": {"type": "thin_lens", "focal_length": 50, "f_number": 8,
                                              "focus_distance": 1000, "film": {"width": 3, "height": 3,
                                                                               "pixels": [8, 8]}},
             "objects": [{"type": "mesh", "path": str(DATA / "meshes" / "square.ply"), "center": [0, 0, 1000],
                          "luminance": 100, "unit": 1e300}]}
    with pytest.raises(SceneError) as error:
        imf.load_scene(scene)
    assert one_line(error).startswith("objects[0].unit = 1e+300 is out of range")
    scene["objects"][0]["unit"] = 1.0
    assert imf.load_scene(scene).objects[0].mesh is not None


@pytest.mark.parametrize("keys, start", [
    ({"luminance": 1e300}, "luminance = 1e+300 is out of range"),
    ({"distance": 1e300}, "distance = 1e+300 mm is out of range"),
    ({"depth_scale": 2.0}, "depth_scale = 2.0 is invalid without depth"),
])
def test_simulate_refuses_what_float32_cannot_hold(keys, start):
    with pytest.raises(ValueError) as error:
        simulate_scene(PICTURE, CAMERA, **keys)
    assert one_line(error).startswith(start)
    simulate_scene(PICTURE, CAMERA)        # the defaults work


def mitsuba_scene(path, unit=1000, parameters=None):
    table = {"file": str(path), "unit": unit}
    if parameters:
        table["parameters"] = parameters
    return {"render": {"spp": 4}, "camera": {"type": "pinhole", "aperture_diameter": 0.5, "image_distance": 50,
                                             "film": {"width": 4, "height": 4, "pixels": [8, 8]}},
            "mitsuba": table}


ROOM = ('<scene version="3.0.0"><default name="colour" value="0.5, 0.5, 0.5"/>'
        '<shape type="rectangle"><transform name="to_world"><translate z="3"/></transform>'
        '<bsdf type="diffuse"><rgb name="reflectance" value="$colour"/></bsdf></shape>{extra}</scene>')


def test_non_finite_numbers_in_a_mitsuba_scene_are_refused(tmp_path):
    good = tmp_path / "room.xml"
    good.write_text(ROOM.format(extra=""))
    imf.load_scene(mitsuba_scene(good))
    with pytest.raises(SceneError) as error:
        imf.load_scene(mitsuba_scene(good, parameters={"colour": "nan, 0, 0"}))
    assert one_line(error) == "mitsuba.parameters.colour = 'nan, 0, 0' is invalid: every number must be finite"
    for extra, what in (('<shape type="sphere"><float name="radius" value="nan"/></shape>', "'sphere' has radius"),
                        ('<emitter type="point"><point name="position" x="0" y="1" z="1"/>'
                         '<rgb name="intensity" value="inf"/></emitter>', "'point' has intensity")):
        bad = tmp_path / "bad.xml"
        bad.write_text(ROOM.format(extra=extra))
        with pytest.raises(SceneError) as error:
            imf.load_scene(mitsuba_scene(bad))
        text = one_line(error)
        assert "bad.xml line 1" in text and what in text and "every number must be finite" in text
    for unit in (1e-300, 1e300):
        with pytest.raises(SceneError) as error:
            imf.load_scene(mitsuba_scene(good, unit=unit))
        assert one_line(error).startswith(f"mitsuba.unit = {unit!r} is out of range")


def test_a_plain_plugin_refuses_a_non_finite_pose():
    import mitsuba as mi

    from imageform.variants import select_variant

    previous = mi.variant()
    mi.set_variant(select_variant("mono", "auto"))
    try:
        import imageform.mitsuba as plain

        plain.register()
        sensor = {"type": "imageform_thin_lens", "unit": 1000.0, "focal_length": 50.0, "f_number": 2.8,
                  "focus_distance": 1000.0, "film_width": 36.0, "film_height": 24.0,
                  "film": {"type": "hdrfilm", "width": 12, "height": 8}}
        mi.load_dict(sensor)
        with pytest.raises(Exception, match="to_world is not finite"):
            mi.load_dict({**sensor, "to_world": mi.ScalarTransform4f().translate([float("nan"), 0, 0])})
    finally:
        if previous:
            mi.set_variant(previous)


def test_no_magnification_or_illuminance_is_claimed_for_a_mesh():
    """A mesh's surfaces have no one depth or facing (an edge-on or turned mesh renders black on the axis), so the
    sidecar claims neither a magnification nor the illuminance of a plane facing the camera: both are missing."""
    from imageform.scene.predict import predictions

    scene = imf.load_scene({"render": {"spp": 4}, "camera": {"type": "thin_lens", "focal_length": 50, "f_number": 8,
                                                             "focus_distance": 1000,
                                                             "film": {"width": 3, "height": 3, "pixels": [8, 8]}},
                            "objects": [{"type": "mesh", "path": str(DATA / "meshes" / "square.ply"),
                                         "center": [0, 0, 1000], "rotate": [0, 90, 0], "luminance": 100}]})
    out = predictions(scene)
    entry = out["objects"][0]
    assert "magnification" not in entry and "on_axis_illuminance_exact" not in entry
    assert set(out["missing"]) >= {"objects.0.magnification", "objects.0.on_axis_illuminance_exact"}


def test_prnu_is_bounded_where_the_gain_pattern_is_not_clipped():
    """``1 + prnu P`` is clipped at 0; up to MAX_PRNU fewer than 1e-6 of the pixels are (so dn_variance holds)."""
    from scipy.stats import norm

    from imageform.sensor import Sensor
    from imageform.sensor.model import MAX_PRNU

    assert norm.cdf(-1 / MAX_PRNU) == pytest.approx(1e-6, rel=1e-5)
    keys = {"exposure_time": 1e-3, "quantum_efficiency": 0.5, "gain": 1.0, "dark_noise": 2.0}
    Sensor(**keys, prnu=0.2)
    with pytest.raises(ValueError, match=r"^sensor\.prnu = 3 is out of range: must be <= 0\.21"):
        Sensor(**keys, prnu=3)
