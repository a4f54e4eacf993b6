"""A zero-energy emitter renders black whatever its spectrum: Mitsuba's ``regular`` spectrum cannot be built
from an all-zero table (its sampling distribution has no mass), so a light or luminance of value 0 is a
constant 0, exactly what the spectrum would have given."""

import numpy as np
import pytest

import imageform as imf
from imageform.scene.builders import Colour

pytest.importorskip("mitsuba")


def _scene(objects, lights):
    return {"render": {"spp": 2, "white": "D65"},
            "camera": {"type": "pinhole", "aperture_diameter": 0.5, "image_distance": 50,
                       "film": {"width": 4, "height": 4, "pixels": [4, 4]}},
            "objects": objects, "lights": lights}


@pytest.mark.parametrize("shape", ["A", "D65", "E", None])
def test_a_zero_emission_is_a_constant_zero_in_every_variant_kind(shape):
    for kind in ("spectral", "rgb", "mono"):
        entry = Colour(kind, "D65").emission(0.0, shape)
        assert entry["type"] in ("uniform", "rgb")
        assert np.all(np.asarray(entry["value"], float) == 0.0), (kind, shape, entry)


def test_a_uniform_light_of_zero_illuminance_with_a_spectrum_renders_black():
    data = _scene([{"type": "plane", "center": [0, 0, 1000], "size": [400, 400], "reflectance": 0.5}],
                  [{"type": "uniform", "illuminance": 0, "spectrum": "A"}])
    image = imf.render(imf.load_scene(data), variant="llvm_ad_spectral")
    assert np.all(image.data == 0.0)


def test_a_disk_of_zero_luminance_with_a_spectrum_renders_black():
    data = _scene([{"type": "disk", "center": [0, 0, 1000], "radius": 400,
                    "luminance": {"value": 0, "spectrum": "D65"}}],
                  [{"type": "directional", "illuminance": 0, "direction": [0, 0, 1], "spectrum": "D65"}])
    image = imf.render(imf.load_scene(data), variant="llvm_ad_spectral")
    assert np.all(image.data == 0.0)
