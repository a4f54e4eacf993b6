"""Autofocus reports its validity and checks what it can before work: keys that cannot be differentiated, the
cost of the evaluations against ``max_time``, a scene with nothing to focus on, a result that is not a verified
maximum, and patterns whose texels automatic differentiation must see (imageform.procedures.focus,
imageform.procedures.optimum, ``imageform focus``)."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from imageform.optics import depth_of_field, thin_lens
from imageform.procedures.focus import focus, scene_with, sharpness
from imageform.procedures.optimum import FAMILY_WISE_RATE, evaluation_seconds, verify_optimum
from imageform.scene.gradient import gradient, primal
from imageform.scene.schema import load_scene
from tests.scenes import write_scene


def star_scene(pixels=32, spp=16, image_distance=54.3333333, pattern=None, film=6.0, distance=800.0):
    """f = 50 mm at f/2.8, a Siemens star ``distance`` mm away filling the ``film`` mm film (thin-lens focus at
    ``50 distance / (distance - 50)`` mm: 53.333 mm at 800 mm)."""
    size = film * distance / (50 * distance / (distance - 50))
    return {"render": {"spp": spp, "seed": 0},
            "camera": {"type": "thin_lens", "focal_length": 50, "f_number": 2.8, "image_distance": image_distance,
                       "film": {"width": film, "height": film, "pixels": [pixels, pixels]}},
            "objects": [{"type": "plane", "center": [0, 0, distance], "size": [size, size], "emissive": True,
                         "pattern": pattern or {"type": "siemens_star", "low": 0.1, "high": 1.0}}]}


# ------------------------------------------------------------------------------------------- the verification
def test_verify_optimum_takes_k_from_the_t_distribution_at_the_family_wise_rate():
    from scipy import stats

    centre = np.array([1.0, 1.1, 0.9, 1.0])
    # differences 0.5 +- 0.1 over 4 batches: SE = sd / 2; two sides share the rate (Bonferroni), one-sided
    sides = {"-": centre - np.array([0.4, 0.5, 0.6, 0.5]), "+": centre - np.array([0.5, 0.5, 0.5, 0.5])}
    result = verify_optimum(centre, sides, step=0.1)
    k = stats.t.ppf(1 - FAMILY_WISE_RATE / 2, 3)
    assert result.k == pytest.approx(k, rel=1e-9)
    assert result.converged and result.reason == ""
    se = np.std([0.4, 0.5, 0.6, 0.5], ddof=1) / 2
    assert result.standard_errors["-"] == pytest.approx(se, rel=1e-12)
    # a side that is better, or worse by less than k SE: not a verified maximum, the side named
    sides["+"] = centre - np.array([0.02, -0.01, 0.05, 0.0])
    result = verify_optimum(centre, sides, step=0.1)
    assert not result.converged and "+" in result.reason and "not a verified maximum" in result.reason
    flat = verify_optimum(np.zeros(4), {"-": np.zeros(4), "+": np.zeros(4)}, step=0.1)
    assert not flat.converged
    minimum = verify_optimum(-centre, {k: -v for k, v in sides.items()}, step=0.1, maximum=False)
    assert not minimum.converged and "minimum" in minimum.reason


def test_evaluation_seconds_separates_the_fixed_cost_from_the_cost_per_sample():
    # a fake clock: 0.3 s fixed per evaluation, 2 us per sample; 1000 pixels
    calls = []

    def timed(spp):
        calls.append(spp)
        return 0.3 + 2e-6 * spp * 1000

    seconds = evaluation_seconds(timed, spp=4096, pixels=1000)
    assert seconds == pytest.approx(0.3 + 2e-6 * 4096 * 1000, rel=1e-9)
    assert max(calls) < 4096                     # measured on tiny evaluations, not on the real one


# ------------------------------------------------------------------------------------------- defect: keys
def test_a_key_that_is_not_differentiable_is_named_as_such_with_the_valid_keys(tmp_path, capsys):
    from imageform.cli import main

    scene = load_scene(star_scene())
    with pytest.raises(ValueError, match="not a differentiable key") as error:
        focus(scene, "render.spp")
    text = str(error.value)
    assert "render.spp" in text and "camera.image_distance" in text and "camera.f_number" in text
    assert "integer" not in text and "\n" not in text
    path = tmp_path / "star.toml"
    write_scene(path, star_scene())
    assert main(["focus", str(path), "--key", "render.spp"]) == 2
    err = capsys.readouterr().err
    assert "not a differentiable key" in err and err.count("\n") == 1


def test_the_fit_names_a_key_that_is_not_differentiable_as_such():
    from imageform.procedures.inverse import fit

    scene = load_scene(star_scene(pixels=8))
    with pytest.raises(ValueError, match="not a differentiable key") as error:
        fit(np.zeros((8, 8)), scene, ["render.spp"])
    assert "integer" not in str(error.value)


# ------------------------------------------------------------------------------------------- defect: cost
def test_a_search_longer_than_max_time_is_refused_with_its_estimate(tmp_path, capsys):
    from imageform.cli import main

    scene = load_scene(star_scene(pixels=16, spp=4))
    start = time.perf_counter()
    with pytest.raises(ValueError, match="max_time") as error:
        focus(scene, spp=16777216)
    assert time.perf_counter() - start < 30                     # refused from tiny evaluations, not run
    assert "estimated" in str(error.value) and "\n" not in str(error.value)
    path = tmp_path / "star.toml"
    write_scene(path, star_scene(pixels=16, spp=4))
    assert main(["focus", str(path), "--spp", "1024", "--max-time", "0.5"]) == 2
    err = capsys.readouterr().err
    assert "--max-time" in err and "estimated" in err and err.count("\n") == 1
    with pytest.raises(ValueError, match="max_time"):
        focus(scene, max_time=0.0)


# ------------------------------------------------------------------------------------------- defect: black
def test_a_black_scene_has_nothing_to_focus_on(tmp_path, capsys):
    from imageform.cli import main

    black = star_scene(pixels=16, spp=4, pattern={"type": "siemens_star", "low": 0.0, "high": 0.0})
    with pytest.raises(ValueError, match="nothing to focus on"):
        focus(load_scene(black))
    path = tmp_path / "black.toml"
    write_scene(path, black)
    assert main(["focus", str(path)]) == 2
    err = capsys.readouterr().err
    assert "nothing to focus on" in err and err.count("\n") == 1


# ------------------------------------------------------------------------------------------- defect: not a maximum
def _near_scene(image_distance):
    """The star 500 mm away (thin-lens focus 55.556 mm), bilinear texels, 32 px over 0.96 mm, 16 spp."""
    return star_scene(pixels=32, spp=16, image_distance=image_distance, film=0.96, distance=500.0,
                      pattern={"type": "siemens_star", "low": 10, "high": 100, "filter": "bilinear"})


def test_a_search_far_out_of_focus_is_not_reported_as_a_maximum(tmp_path, capsys):
    # started at 80 mm, 24 mm behind the focus: the sharpness is flat there and the derivative's sign is noise
    import json

    from imageform.cli import main

    path = tmp_path / "far.toml"
    write_scene(path, _near_scene(80.0))
    assert main(["focus", str(path)]) == 0
    captured = capsys.readouterr()
    result = json.loads(captured.out)
    s_i = thin_lens.image_distance(0.05, 0.5) / 1e-3
    assert abs(result["value"] - s_i) > 1.0
    assert result["converged"] is False and result["reason"]
    warnings = [line for line in captured.err.splitlines() if "warning" in line]
    assert len(warnings) == 1 and result["reason"] in warnings[0]


def test_a_search_near_focus_is_verified_and_shows_its_estimate(capsys):
    scene = load_scene(_near_scene(55.75))
    found = focus(scene, progress=True)
    model = scene.camera.model
    s_i = thin_lens.image_distance(0.05, 0.5) / 1e-3
    # the search's first step: one depth of focus of a one-pixel circle at the start
    band = depth_of_field.depth_of_focus(55.75e-3, model.aperture_diameter, model.film.width / 32) / 1e-3
    assert found.converged, found.reason
    assert found.verification.step == pytest.approx(band, rel=1e-9)
    assert abs(found.value - s_i) < found.verification.step               # a maximum on that scale
    assert found.to_json()["converged"] is True and found.to_json()["reason"] == ""
    err = capsys.readouterr().err
    assert "estimated" in err and "evaluations" in err


# ------------------------------------------------------------------------------------------- defect: texels
def _sharpness_derivatives(table, seeds, h):
    """``(AD, central difference at h, at 2 h)`` of dS/d(image distance) per seed: reverse-mode AD (the focus's
    derivative) and central differences of the films ``primal`` renders with the same seed (common random
    numbers)."""
    key = "camera.image_distance"
    scene = load_scene(table)
    x = scene.camera.model.image_distance / 1e-3
    ad, fd, fd2 = [], [], []
    for seed in seeds:
        _, grads = gradient(scene, [key], seed=seed, loss=sharpness)
        ad.append(grads[key])
        s = {d: sharpness(primal(scene_with(scene, key, x + d), seed=seed)) for d in (-2 * h, -h, h, 2 * h)}
        fd.append((s[h] - s[-h]) / (2 * h))
        fd2.append((s[2 * h] - s[-2 * h]) / (4 * h))
    return np.array(ad), np.array(fd), np.array(fd2)


def test_the_sharpness_gradient_sees_the_edges_of_a_nearest_texel_pattern():
    # the star's default texture is looked up nearest-texel: its texels' edges have no derivative, so plain AD of
    # dS/dx missed them (25 times too small); differentiated with the texels filtered bilinearly it matches the
    # central difference within k SE and the difference's own error
    from scipy import stats

    ad, fd, fd2 = _sharpness_derivatives(star_scene(pixels=32, spp=16), seeds=range(4), h=0.05)
    difference = ad - fd
    se = np.std(difference, ddof=1) / math.sqrt(len(difference))
    k = stats.t.ppf(1 - 0.01 / 2, len(difference) - 1)
    # the central difference's error, h^2 S_xxx / 6, estimated by Richardson: (D(2h) - D(h)) / 3
    truncation = abs(np.mean(fd2 - fd)) / 3
    assert abs(np.mean(difference)) < k * se + truncation
    assert np.mean(fd) < 0 and np.all(ad < 0)       # 1 mm behind the focus: sharper towards the lens


@pytest.mark.slow
def test_focus_on_a_nearest_texel_star_finds_the_thin_lens_image():
    # f = 50 mm, f/2.8, the star 800 mm away filling 6 mm of film (128 px), 64 spp, started 1 mm behind the focus
    scene = load_scene(star_scene(pixels=128, spp=64))
    s_i = thin_lens.image_distance(0.05, 0.8) / 1e-3
    band = depth_of_field.depth_of_focus(s_i * 1e-3, scene.camera.model.aperture_diameter, 6e-3 / 128) / 1e-3
    found = focus(scene, progress=False)
    assert found.converged, found.reason
    assert abs(found.value - s_i) < 0.1 * band


# ------------------------------------------------------------------------------------------- the inverse fit
def _fit_case(pixels=16, spp=8):
    from imageform.scene.render import render

    table = _near_scene(55.6)
    table["camera"]["film"]["pixels"] = [pixels, pixels]
    scene = load_scene(table)
    photo = render(scene, spp=spp, seed=5, progress=False).channel("Y")
    return scene, photo


def test_a_fit_longer_than_max_time_is_refused_and_one_that_runs_out_is_not_converged():
    from imageform.procedures.inverse import fit

    scene, photo = _fit_case()
    with pytest.raises(ValueError, match="max_time") as error:
        fit(photo, scene, ["camera.image_distance"], spp=16777216)
    assert "estimated" in str(error.value)
    result = fit(photo, scene, ["camera.image_distance"], start={"camera.image_distance": 56.7}, spp=8,
                 max_evaluations=2, progress=False)
    assert not result.converged and result.reason.startswith("no convergence")
    assert result.to_json()["converged"] is False


@pytest.mark.slow
def test_a_fit_that_stalls_is_not_reported_as_a_minimum():
    # one key, 2 % long, 32 px at 16 spp: the descent stalls short of the truth (55.6 mm) and says it converged;
    # the verification finds the difference lower 1 % nearer, so the fit is not reported as a minimum
    from imageform.procedures.inverse import fit
    from imageform.scene.render import render

    scene, photo = _fit_case(pixels=32, spp=16)
    result = fit(photo, scene, ["camera.image_distance"], start={"camera.image_distance": 56.7}, spp=16,
                 progress=False)
    value = result.values["camera.image_distance"]
    if result.converged:                            # a verified minimum lies within the step of the truth
        assert abs(value - 55.6) < 0.01 * 55.6
        return
    assert "not a verified minimum" in result.reason or result.reason.startswith("no convergence")
    if result.verification is not None:
        # an independent check (other seeds, plain renders): the side the reason names is no worse
        side = min(result.verification.differences, key=result.verification.differences.get)
        factor = math.exp(-0.01 if "-0.01" in side else 0.01)

        def difference(x):
            films = [render(scene_with(scene, "camera.image_distance", x), spp=16, seed=100 + b,
                            progress=False).channel("Y") for b in range(4)]
            return np.mean([np.mean((f - photo) ** 2) for f in films])

        assert difference(value * factor) < difference(value)
