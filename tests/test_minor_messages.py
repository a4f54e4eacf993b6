"""Five small message defects, one test each: the docs on ``simulate --isp``, an empty STL, ``inverse.fit``'s
key error in a Python call, a camera plugin's error inside Mitsuba's, and a self-including Mitsuba XML."""

import re
from pathlib import Path

import numpy as np
import pytest

import imageform as imf
from imageform.procedures import inverse
from imageform.scene.schema import SceneError

ROOT = Path(__file__).resolve().parents[1]
SMALL = {"render": {"spp": 1},
         "camera": {"type": "thin_lens", "focal_length": 50, "f_number": 8, "focus_distance": 1000,
                    "film": {"width": 3, "height": 3, "pixels": [8, 8]}}}


def test_the_reference_says_simulate_isp_writes_the_picture():
    """``simulate --isp`` writes the picture (tests/procedures/test_simulate_colour.py renders one): the reference
    must not say it is refused."""
    text = (ROOT / "docs" / "scene-format.md").read_text()
    assert "until the colour pipeline" not in text
    simulate = text[text.index("imageform simulate"):]
    assert re.search(r"`--isp[^`]*`[^.]*writes", simulate), "the simulate section does not say what --isp does"


@pytest.mark.parametrize("body", [b"", b"\x00" * 30])
def test_an_empty_or_short_stl_is_named_without_python_values(tmp_path, body):
    path = tmp_path / "empty.stl"
    path.write_bytes(body)
    with pytest.raises(SceneError) as error:
        imf.load_scene({**SMALL, "objects": [{"type": "mesh", "path": str(path), "center": [0, 0, 1000],
                                              "luminance": 100}]})
    text = str(error.value)
    assert "\n" not in text and "objects[0].path" in text and "empty.stl" in text
    assert "False" not in text and "True" not in text, text
    assert f"{len(body)} B" in text, text


def test_inverse_fit_names_its_keys_argument_not_a_command_option():
    scene = imf.load_scene({**SMALL, "objects": [{"type": "plane", "center": [0, 0, 1000], "size": [9, 9],
                                                  "luminance": 1}]})
    with pytest.raises(ValueError) as error:
        inverse.fit(np.zeros((8, 8)), scene, ["camera.image_distance", "camera.nonsense"])
    text = str(error.value)
    assert "--key" not in text and text.startswith("keys[1] = 'camera.nonsense' is invalid"), text


def test_a_plugin_error_ends_with_the_one_line_the_reference_promises():
    """Mitsuba wraps an exception raised by a Python plugin's constructor in its own RuntimeError with the Python
    stack (nanobind renders it); imageform's one line is that error's last line, as the reference says."""
    mi = pytest.importorskip("mitsuba")
    import imageform.mitsuba as plain
    from imageform.variants import select_variant

    mi.set_variant(select_variant("mono"))
    plain.register()
    with pytest.raises(RuntimeError) as error:
        mi.load_dict({"type": "imageform_thin_lens", "unit": 1000.0, "focal_length": 50.0, "f_number": -2.0,
                      "focus_distance": 1000.0, "film_width": 36.0, "film_height": 24.0})
    last = str(error.value).strip().splitlines()[-1]
    assert last == "ValueError: imageform_thin_lens: f_number = -2.0 is out of range: must be > 0", last
    reference = (ROOT / "docs" / "scene-format.md").read_text()
    assert "last line" in reference[reference.index("| `imageform_pinhole` |"):][:4000]


def test_a_self_including_mitsuba_file_is_one_short_line(tmp_path):
    xml = tmp_path / "self.xml"
    xml.write_text('<scene version="3.0.0"><include filename="self.xml"/><shape type="sphere"/></scene>')
    with pytest.raises(SceneError) as error:
        imf.load_scene({**SMALL, "mitsuba": {"file": str(xml), "unit": 1000}})
    text = str(error.value)
    assert "\n" not in text and len(text) < 400, (len(text), text)
    assert text.startswith(f"mitsuba.file = {str(xml)!r} is invalid") and "include" in text, text
    assert text.count("self.xml") <= 3, text
