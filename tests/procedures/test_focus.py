"""Autofocus (imageform.procedures.focus, ``imageform focus``) and the inverse-rendering fit
(imageform.procedures.inverse)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from imageform import resources
from imageform.optics import depth_of_field, thin_lens
from imageform.procedures.focus import (
    cubic_maximum,
    focus,
    key_value,
    maximise,
    parabola_vertex,
    parse_region,
    region_pixels,
    scene_with,
    sharpness,
)
from imageform.scene.schema import SceneError, load_scene

THIN = resources.scenes_folder() / "focus_thin_lens.toml"


def _scene(**camera):
    table = {"type": "thin_lens", "focal_length": 50, "f_number": 2, "focus_distance": 550,
             "film": {"width": 2.0, "height": 1.0, "pixels": [20, 10]}} | camera
    return load_scene({"camera": table, "objects": [{"type": "plane", "center": [0, 0, 550], "size": [9, 9],
                                                     "luminance": 1}]})


# ------------------------------------------------------------------------------------------------- the metric
def test_sharpness_of_a_ramp_is_its_squared_slope():
    # I = 3 j + 5 i: every horizontal pair differs by 3, every vertical pair by 5 -> S = 9 + 25
    i, j = np.mgrid[0:6, 0:7]
    assert sharpness(3.0 * j + 5.0 * i) == pytest.approx(34.0, rel=1e-12)
    # a region: only its own pairs count (a step outside the region adds nothing)
    plane = 3.0 * j + 5.0 * i
    plane[:, 6] += 100.0
    assert sharpness(plane, slice(0, 6), slice(0, 6)) == pytest.approx(34.0, rel=1e-12)


def test_sharpness_of_a_drjit_tensor_matches_numpy_and_differentiates():
    import drjit as dr
    from drjit.llvm.ad import Float, TensorXf

    rng = np.random.default_rng(1)
    plane = rng.random((5, 6))
    x = Float(2.0)
    dr.enable_grad(x)
    tensor = TensorXf(plane.ravel().astype(np.float32), shape=(5, 6, 1)) * x      # H x W x 1, as imf.gradient
    s = sharpness(tensor, slice(1, 5), slice(0, 5))
    dr.backward(s)
    expected = sharpness(plane, slice(1, 5), slice(0, 5))
    assert float(np.asarray(s).ravel()[0]) == pytest.approx(4 * expected, rel=1e-5)          # S(2 I) = 4 S(I)
    assert float(np.asarray(dr.grad(x)).ravel()[0]) == pytest.approx(2 * 2 * expected, rel=1e-5)   # dS/dx = 2 x S


def test_sharpness_needs_two_by_two_pixels():
    with pytest.raises(ValueError, match="at least 2 x 2"):
        sharpness(np.zeros((1, 5)))


# ------------------------------------------------------------------------------------------------- region, keys
def test_region_pixels_selects_the_pixel_centres_inside():
    scene = _scene()                       # 20 x 10 px of 0.1 mm: u centres -0.95 ... 0.95, v 0.45 ... -0.45
    rows, cols = region_pixels(scene, (0.0, 0.0, 0.5, 0.5))
    assert (cols.start, cols.stop) == (10, 15)             # u = 0.05 ... 0.45
    assert (rows.start, rows.stop) == (0, 5)               # v = 0.45 ... 0.05 (row 0 at the top)
    assert region_pixels(scene, None) == (slice(0, 10), slice(0, 20))


@pytest.mark.parametrize("region, match", [((0.5, 0, 0.1, 1), "u0 < u1"), ((0, 0, 3, 0.5), "lie on the film"),
                                           ((0, 0, 0.12, 0.12), "at least 2 x 2"), ((0, 0, 1), "four numbers")])
def test_bad_regions_are_one_line_errors(region, match):
    with pytest.raises(ValueError, match=match) as error:
        region_pixels(_scene(), region)
    assert "\n" not in str(error.value)


def test_parse_region():
    assert parse_region(" -1, 2,3.5 ,4") == (-1.0, 2.0, 3.5, 4.0)
    for text in ("1,2,3", "a,b,c,d", "1,2,3,nan"):
        with pytest.raises(ValueError, match="--region"):
            parse_region(text)


def test_key_value_reads_the_resolved_camera_and_refuses_other_keys():
    scene = _scene()
    expected = thin_lens.image_distance(0.05, 0.55) / 1e-3
    assert key_value(scene, "camera.image_distance") == pytest.approx(expected, rel=1e-12)
    assert key_value(scene, "objects.0.center.2") == 550.0
    for bad in ("camera.nothing", "objects.3.center.2", "camera.type", ""):
        with pytest.raises(ValueError, match="--key"):
            key_value(scene, bad)


def test_scene_with_drops_the_excluded_keys():
    scene = _scene()
    moved = scene_with(scene, "camera.image_distance", 56.0)
    assert "focus_distance" not in moved.raw["camera"]
    assert moved.camera.model.image_distance == pytest.approx(0.056, rel=1e-12)
    wider = scene_with(_scene(), "camera.aperture_diameter", 10.0)
    assert "f_number" not in wider.raw["camera"]
    assert wider.camera.model.aperture_diameter == pytest.approx(0.010, rel=1e-12)
    with pytest.raises(ValueError, match="gives no valid scene"):
        scene_with(scene, "camera.image_distance", -1.0)
    assert "focus_distance" in scene.raw["camera"]                       # the original is untouched


def test_texture_filter_is_checked():
    table = {"camera": {"type": "pinhole", "aperture_diameter": 0.1, "image_distance": 50,
                        "film": {"width": 1, "height": 1, "pixels": [4, 4]}},
             "objects": [{"type": "plane", "center": [0, 0, 500], "size": [9, 9], "emissive": True,
                          "pattern": {"type": "siemens_star", "filter": "cubic"}}]}
    with pytest.raises(SceneError, match="filter"):
        load_scene(table)
    table["objects"][0]["pattern"] = {"type": "checker", "period": 1, "filter": "bilinear"}    # geometry: no filter
    with pytest.raises(SceneError, match="filter"):
        load_scene(table)


# ------------------------------------------------------------------------------------------------- scales
def test_depth_of_focus_is_where_the_blur_reaches_the_circle():
    s_i, d, c = 0.0555, 0.02, 10e-6
    band = depth_of_field.depth_of_focus(s_i, d, c)
    # the film at either end of the band, centred on the image, blurs a point to c (eq. 17's geometry, optics)
    ends = [s_i * (1 - c / d), s_i * (1 + c / d)]
    assert ends[1] - ends[0] == pytest.approx(band, rel=1e-12)
    for film in ends:
        assert float(depth_of_field.blur_circle_diameter(d, film, s_i)) == pytest.approx(c, rel=1e-9)
    with pytest.raises(ValueError, match="aperture_diameter"):
        depth_of_field.depth_of_focus(s_i, 0.0, c)


# ------------------------------------------------------------------------------------------------- the search
def test_cubic_maximum_is_exact_for_a_cubic():
    def f(x):
        return -(x**3) / 3 + x, -(x**2) + 1        # maximum at x = 1 (minimum at -1)

    assert cubic_maximum(0.2, *f(0.2), 1.7, *f(1.7)) == pytest.approx(1.0, abs=1e-12)
    assert cubic_maximum(0.0, 0.0, 1.0, 1.0, 1.0, 1.0) is None        # a straight line has no maximum


def _lorentz(centre, width):
    def evaluate(x):
        t = (x - centre) / width
        return 1 / (1 + t * t), -2 * t / (1 + t * t) ** 2 / width
    return evaluate


@pytest.mark.parametrize("start", [-5.0, -1.2, 0.3, 4.0])
def test_maximise_finds_a_peaked_maximum_in_few_evaluations(start):
    # a focus curve: peaked, flat tails. From up to 5 widths away, within 1e-4 widths in at most 9 evaluations
    found = maximise(_lorentz(0.7, 0.5), 0.7 + start * 0.5, 0.5, tolerance=1e-4 * 0.5)
    assert found.converged
    assert abs(found.x - 0.7) < 1e-4 * 0.5
    assert found.evaluations <= 9
    assert found.value == pytest.approx(1.0, abs=1e-6)


def test_maximise_stays_inside_its_bounds_and_stops_at_the_budget():
    seen = []

    def evaluate(x):
        seen.append(x)
        return -x, -1.0                    # always downhill to the left: the maximum is at the bound 0

    found = maximise(evaluate, 1.0, 0.5, tolerance=1e-12, max_evaluations=6, lower=0.0)
    assert min(seen) > 0.0
    assert not found.converged and found.evaluations == 6


@pytest.mark.parametrize("kwargs, match", [({"step": 0.0}, "step"), ({"tolerance": -1.0}, "tolerance"),
                                           ({"max_evaluations": 1}, "max_evaluations"), ({"lower": 2.0}, "x0")])
def test_maximise_refuses_bad_settings(kwargs, match):
    settings = {"step": 0.1, "tolerance": 1e-3} | kwargs
    with pytest.raises(ValueError, match=match):
        maximise(_lorentz(0, 1), 1.0, settings.pop("step"), **settings)


def test_parabola_vertex():
    x = np.linspace(-1, 1, 7)
    assert parabola_vertex(x, 5 - 3 * (x - 0.21) ** 2) == pytest.approx(0.21, abs=1e-12)
    with pytest.raises(ValueError, match="no maximum"):
        parabola_vertex(x, x**2)


# ------------------------------------------------------------------------------------------------- the command
@pytest.mark.parametrize("extra, match", [(["--region", "9,9,10,10"], "out of range"),
                                          (["--key", "camera.colour"], "--key"),
                                          (["--region", "1,2"], "--region")])
def test_focus_command_refuses_bad_input_before_work(extra, match, capsys):
    from imageform.cli import main

    assert main(["focus", str(THIN), *extra]) == 2
    err = capsys.readouterr().err
    assert match in err and err.count("\n") == 1


def test_focus_refuses_a_key_the_gradient_cannot_take():
    scene = load_scene(THIN)
    with pytest.raises(ValueError, match="not a differentiable key"):
        focus(scene, "objects.0.size.0")


@pytest.mark.slow
def test_focus_finds_the_thin_lens_image_within_a_tenth_of_the_depth_of_focus():
    scene = load_scene(THIN)
    model = scene.camera.model
    s_i = thin_lens.image_distance(0.05, 0.5) / 1e-3
    pitch = model.film.width / model.film.pixels[0]
    band = depth_of_field.depth_of_focus(s_i * 1e-3, model.aperture_diameter, pitch) / 1e-3
    found = focus(scene, seed=3)
    assert found.converged and found.evaluations <= 10
    assert abs(found.value - s_i) < 0.1 * band
    assert math.isfinite(found.sharpness) and found.sharpness > 0


# ------------------------------------------------------------------------------------------------- inverse rendering
def test_image_difference_on_numpy_and_drjit():
    import drjit as dr
    from drjit.llvm.ad import TensorXf

    from imageform.procedures.inverse import image_difference

    target = np.arange(6.0).reshape(2, 3)
    loss = image_difference(target)
    image = np.full((2, 3, 1), 1.0)
    expected = float(np.mean((1.0 - target) ** 2))
    assert loss(image) == pytest.approx(expected, rel=1e-12)
    tensor = TensorXf(np.ones(6, np.float32), shape=(2, 3, 1))
    dr.enable_grad(tensor)
    value = loss(tensor)
    dr.backward(value)
    assert float(np.asarray(value).ravel()[0]) == pytest.approx(expected, rel=1e-6)
    # d mean((I - T)^2) / dI = 2 (I - T) / N
    assert np.asarray(dr.grad(tensor)).ravel() == pytest.approx((2 * (1.0 - target) / 6).ravel(), rel=1e-6)
    with pytest.raises(ValueError, match="H x W"):
        image_difference(np.zeros((2, 3, 1)))


def test_descend_follows_noisy_gradients_to_the_minimum():
    from imageform.procedures.inverse import descend

    rng = np.random.default_rng(4)
    hessian = np.array([[400.0, 390.0, 0.0], [390.0, 400.0, 5.0], [0.0, 5.0, 2.0]])     # a narrow valley
    centre = np.array([0.02, -0.05, 0.03])

    def evaluate(u):            # values exact (common random numbers); gradients with 1 % noise of their own
        d = u - centre
        g = hessian @ d
        return float(0.5 * d @ hessian @ d), g * (1 + 0.01 * rng.standard_normal(3))

    u, converged, _ = descend(evaluate, 3, max_evaluations=60)
    assert converged
    assert u == pytest.approx(centre, abs=2e-3)


def test_fit_refuses_bad_input_before_work():
    from imageform.procedures.inverse import fit

    scene = load_scene(resources.scenes_folder() / "focus_chart.toml")
    photo = np.zeros((96, 96))
    with pytest.raises(ValueError, match="96 x 96"):
        fit(np.zeros((10, 10)), scene, ["camera.f_number"])
    with pytest.raises(ValueError, match="not one of keys"):
        fit(photo, scene, ["camera.f_number"], start={"camera.image_distance": 50.0})
    with pytest.raises(ValueError, match="not a differentiable key"):
        fit(photo, scene, ["objects.0.size.0"])
    with pytest.raises(ValueError, match="keys"):
        fit(photo, scene, "camera.f_number")
