"""An EXR whose ``imageform:camera`` header attribute is malformed (a damaged or foreign file): reading it,
and ``imageform show``, give one line naming the attribute, never a traceback."""

import numpy as np
import pytest

from imageform.image import read_exr, write_exr

BAD = ["{}", "[1, 2]", "not json", '{"film": {"width": "wide", "height": 3}}', '{"film": [4, 3]}',
       '{"film": {"width": 4, "height": 3, "shift": 7}}', '"text"', '{"film": {"width": -4, "height": 3}}']


def _exr(path, camera):
    return write_exr(path, np.ones((3, 4), np.float32), ["Y"], {"imageform:camera": camera})


@pytest.mark.parametrize("camera", BAD)
def test_malformed_camera_metadata_is_one_line_naming_the_attribute(tmp_path, camera):
    path = _exr(tmp_path / "x.exr", camera)
    with pytest.raises(ValueError) as error:
        read_exr(path)
    text = str(error.value)
    assert "\n" not in text and "imageform:camera" in text and repr(camera)[:20] in text, text


@pytest.mark.parametrize("camera", BAD[:2])
def test_show_of_malformed_camera_metadata_is_one_line(tmp_path, cli_in_process, camera):
    run = cli_in_process("show", _exr(tmp_path / "x.exr", camera))
    assert run.returncode != 0
    lines = run.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("imageform: error:") and "imageform:camera" in lines[0], \
        run.stderr


def test_well_formed_camera_metadata_still_gives_the_film_coordinates(tmp_path):
    image = read_exr(_exr(tmp_path / "x.exr", '{"film": {"width": 4.0, "height": 3.0}}'))
    assert np.allclose(image.u, [-1.5, -0.5, 0.5, 1.5]) and np.allclose(image.v, [1.0, 0.0, -1.0])
