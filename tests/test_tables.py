"""imageform.tables: a raw table decoded into its Struct, every refusal one line naming the key as written, its
value and what is valid (the range from the field's Meta, the unit of the file)."""

import math
from typing import Literal

import pytest

from imageform.tables import (
    Table,
    array,
    check_value,
    decode,
    defaults,
    exclusive,
    field_info,
    integer,
    keys_of,
    number,
    text,
    vector,
)


class Film(Table):
    width: number("mm", gt=0)
    pixels: integer(ge=1, le=64) = 8
    readout: Literal["upright", "as_formed"] = "upright"
    shift: vector(2, "mm") = (0.0, 0.0)


class Element(Table):
    focal_length: number("mm")
    behind: number("mm", ge=0)


class Camera(Table):
    film: Film
    name: text("a lens name") = "lens"
    elements: array(Element) = []
    diffraction: bool = False
    f_number: number(gt=0) | None = None


def refusal(table, model=Camera, where="camera", **options):
    with pytest.raises(ValueError) as info:
        decode(table, model, where, **options)
    text = str(info.value)
    assert "\n" not in text
    return text


FILM = {"width": 12}


def test_a_table_decodes_to_its_struct_with_defaults_and_floats():
    camera = decode({"film": FILM, "elements": [{"focal_length": 50, "behind": 0}]}, Camera, "camera")
    assert camera.film == Film(width=12.0) and isinstance(camera.film.width, float)
    assert camera.elements[0].focal_length == 50.0 and camera.name == "lens" and camera.f_number is None


@pytest.mark.parametrize("table, message", [
    ({"film": {"width": 0}}, "camera.film.width = 0 is out of range: must be > 0 mm"),
    ({"film": {"width": "12mm"}}, 'camera.film.width = "12mm" is invalid: must be a number (mm)'),
    ({"film": {"width": True}}, "camera.film.width = true is invalid: must be a number (mm)"),
    ({"film": {"width": 1, "pixels": 65}}, "camera.film.pixels = 65 is out of range: must be <= 64"),
    ({"film": {"width": 1, "pixels": 8.5}}, "camera.film.pixels = 8.5 is invalid: must be an integer"),
    ({"film": {"width": 1, "readout": "mirror"}},
     'camera.film.readout = "mirror" is invalid: must be one of "upright", "as_formed"'),
    ({"film": {"width": 1, "shift": [1]}}, "camera.film.shift = [1] is invalid: must be a list of 2 numbers (mm)"),
    ({"film": {"width": 1, "shift": [1, math.nan]}},
     "camera.film.shift = [1, nan] is invalid: element 1 (nan) must be a finite number"),
    ({"film": {"width": math.nan}}, "camera.film.width = nan is invalid: NaN is not allowed"),
    ({"film": {"width": math.inf}}, "camera.film.width = inf is out of range: must be finite"),
    ({"film": FILM, "f_number": 0}, "camera.f_number = 0 is out of range: must be > 0"),
    ({"film": FILM, "diffraction": 1}, "camera.diffraction = 1 is invalid: must be true or false"),
    ({"film": FILM, "name": ""}, 'camera.name = "" is invalid: must be a lens name'),
    ({"film": FILM, "elements": [{"focal_length": 50, "behind": -1}]},
     "camera.elements[0].behind = -1 is out of range: must be >= 0 mm"),
    ({"film": FILM, "elements": [{"focal_length": 50}]}, "camera.elements[0].behind is missing: it is required"),
    ({}, "camera.film is missing: it is required"),
    ("pinhole", 'camera = "pinhole" is invalid: must be a table'),
])
def test_refusals_name_the_key_its_value_and_the_range(table, message):
    assert refusal(table) == message


def test_unknown_keys_are_listed_together_with_the_allowed_ones():
    assert refusal({"film": {"width": 1, "iso": 100}, "zoom": 2, "focus": 1}) == \
        "camera.zoom, camera.focus are not valid keys; allowed keys: diffraction, elements, f_number, film, name"
    assert refusal({"film": {"width": 1, "iso": 100}}) == \
        "camera.film.iso is not a valid key; allowed keys: pixels, readout, shift, width"
    assert refusal({"x": 1, "film": FILM}, where="", label="sweep key").startswith("x is not a valid sweep key;")


def test_python_quotes_and_the_error_class():
    class Refused(ValueError):
        pass

    with pytest.raises(Refused, match=r"^isp.film.readout = 'mirror' is invalid: must be one of upright, as_formed$"):
        decode({"film": {"width": 1, "readout": "mirror"}}, Camera, "isp", error=Refused, quote="'")


def test_one_value_is_checked_against_its_field():
    assert check_value(3, Film, "pixels", "film") == 3
    with pytest.raises(ValueError, match=r"^film.width = -1 is out of range: must be > 0 s$"):
        check_value(-1, Film, "width", "film", unit="s")


def test_the_fields_keys_and_defaults_are_read_from_the_struct():
    info = field_info(Film)
    assert info["width"].required and info["width"].bounds == {"gt": 0} and info["width"].unit == "mm"
    assert info["pixels"].default == 8 and info["pixels"].bounds == {"ge": 1, "le": 64}
    assert field_info(Camera)["f_number"].type is float and field_info(Camera)["f_number"].default is None
    assert keys_of(Film) == ("width", "pixels", "readout", "shift")
    assert defaults(Film) == {"pixels": 8, "readout": "upright", "shift": (0.0, 0.0)}


def test_mutually_exclusive_keys():
    assert exclusive({"a": 1}, "camera", ("a", "b")) == "a"
    assert exclusive({}, "camera", ("a", "b"), required=False) is None
    with pytest.raises(ValueError, match="camera: a and b are mutually exclusive: give exactly one of a, b"):
        exclusive({"a": 1, "b": 2}, "camera", ("a", "b"))
    with pytest.raises(ValueError, match="camera: one of a, b is required"):
        exclusive({}, "camera", ("a", "b"))
