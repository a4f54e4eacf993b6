"""did_you_mean: the nearest valid name, or nothing when none is near."""

import pytest

from imageform.suggest import did_you_mean, nearest

CAMERA_KEYS = ["type", "focal_length", "f_number", "focus_distance", "image_distance", "film", "aperture_diameter"]


@pytest.mark.parametrize("typo, meant", [("focal_lenght", "focal_length"), ("focallength", "focal_length"),
                                         ("fnumber", "f_number"), ("focus_distnace", "focus_distance"),
                                         ("flim", "film")])
def test_a_typo_names_the_key_meant(typo, meant):
    assert did_you_mean(typo, CAMERA_KEYS) == f" (did you mean `{meant}`?)"


def test_nothing_near_says_nothing():
    assert did_you_mean("gain", CAMERA_KEYS) == ""
    assert did_you_mean("x", []) == ""


def test_a_valid_key_needs_no_suggestion():
    assert did_you_mean("film", CAMERA_KEYS) == ""


def test_a_dotted_key_is_matched_within_its_table():
    keys = [f"camera.{k}" for k in CAMERA_KEYS] + ["render.spp", "render.seed"]
    assert nearest("camera.focal_lenght", keys) == "camera.focal_length"
    assert nearest("render.sp", keys) == "render.spp"
    assert nearest("sensor.gain", keys) is None
