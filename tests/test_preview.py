"""The preview: the tone map of a film and the PNG file that names itself."""

import numpy as np
import pytest

from imageform.image import Image
from imageform.preview import tone_map, write_preview


def image(values, channels=("Y",)):
    data = np.asarray(values, np.float32)
    return Image(data, channels, np.zeros(data.shape[1]), np.zeros(data.shape[0]))


class TestToneMap:
    def test_hand_computed_pixels(self):
        """Finite values 0, 0.002, 0.25 and five 1s: the 99.5th percentile (linear interpolation between the
        two top order statistics, both 1) is 1, so the scale is 1. sRGB (IEC 61966-2-1): 0.002 is in the
        linear segment, 12.92 * 0.002 * 255 = 6.59 -> 7; 0.25 -> (1.055 * 0.25^(1/2.4) - 0.055) * 255 =
        (1.055 * 0.561224 - 0.055) * 255 = 136.96 -> 137; 1 -> 255. NaN shows black, +inf white."""
        pixels, scale = tone_map(image([[np.nan, np.inf, 0, 0.002, 0.25, 1, 1, 1, 1, 1]]))
        assert scale == 1.0
        assert pixels.tolist() == [[0, 255, 0, 7, 137, 255, 255, 255, 255, 255]]

    def test_scale_is_the_inverse_percentile(self):
        """Values 0..199 (200 pixels): the 99.5th percentile is at rank 0.995 * 199 = 198.005: 198.005."""
        _, scale = tone_map(image([np.arange(200.0)]))
        assert scale == pytest.approx(1 / 198.005, rel=1e-12)

    def test_a_mono_sensor_image_shows_its_film(self):
        """Channels Y and DN (a mono [sensor] scene): the preview is the grey Y, never the DN."""
        pixels, scale = tone_map(image(np.stack([np.full((2, 2), 4.0), np.full((2, 2), 4095.0)], -1), ("Y", "DN")))
        assert pixels.shape == (2, 2) and scale == 0.25 and np.all(pixels == 255)

    def test_colour_uses_rgb(self):
        """R, G, B = 1, 0.5, 0.25 (Y and DN ignored): the percentile over the three is at rank 1.99, 0.995."""
        data = np.zeros((1, 1, 5), np.float32)
        data[..., :4] = [1.0, 0.5, 0.25, 0.6]
        pixels, scale = tone_map(image(data, ("R", "G", "B", "Y", "DN")))
        assert pixels.shape == (1, 1, 3) and pixels[0, 0, 0] == 255 and scale == pytest.approx(1 / 0.995, rel=1e-12)


class TestPreviewFile:
    def test_the_preview_names_itself(self, tmp_path):
        path = write_preview(image([[1.0, 2.0]]), tmp_path / "p.png")
        assert b"imageform:preview" in path.read_bytes()[:200]
