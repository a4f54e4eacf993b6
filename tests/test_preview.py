"""The preview PNG, the one PNG encoder, and `imageform show` (issue 17 section 6; issue 18 #22)."""

import struct
import subprocess
import sys

import numpy as np
import pytest

from imageform.image import Image, describe, png_bytes, write_exr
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


class TestPng:
    @pytest.mark.parametrize("dtype", [np.uint8, np.uint16])
    @pytest.mark.parametrize("shape", [(3, 5), (3, 5, 3)])
    def test_an_outside_decoder_reads_it_back(self, tmp_path, dtype, shape):
        import cv2  # noqa: PLC0415

        values = np.random.default_rng(1).integers(0, np.iinfo(dtype).max, shape, endpoint=True).astype(dtype)
        path = tmp_path / "x.png"
        path.write_bytes(png_bytes(values, {"k": "v"}))
        back = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        if len(shape) == 3:
            back = back[..., ::-1]                  # OpenCV reads BGR
        assert back.dtype == dtype and np.array_equal(back, values)

    def test_the_preview_names_itself(self, tmp_path):
        path = write_preview(image([[1.0, 2.0]]), tmp_path / "p.png")
        assert b"imageform:preview" in path.read_bytes()[:200]

    def test_image_save_refuses_a_png_name(self, tmp_path):
        with pytest.raises(ValueError, match=r"path = '.*x\.png' is invalid: Image\.save writes OpenEXR"):
            image([[1.0]]).save(tmp_path / "x.png")
        assert list(tmp_path.iterdir()) == []


def _offset_table(data: bytes) -> int:
    """Byte position of the offset table of a single-part scan-line EXR (after the header's null byte)."""
    pos = 8
    while data[pos] != 0:
        name_end = data.index(b"\0", pos)
        type_end = data.index(b"\0", name_end + 1)
        pos = type_end + 5 + struct.unpack_from("<i", data, type_end + 1)[0]
    return pos + 1


@pytest.fixture
def exr(tmp_path):
    rng = np.random.default_rng(0)
    return write_exr(tmp_path / "x.exr", rng.random((64, 64)).astype(np.float32), ("Y",), {"imageform:version": "t"})


class TestShow:
    def test_infinities_are_counted(self, tmp_path):
        data = np.array([[1.0, 3.0], [np.inf, -np.inf]], np.float32)
        text = describe(write_exr(tmp_path / "i.exr", data, ("Y",)))
        assert "Y: min 1, mean 2, max 3 (of 2 finite pixels), 1 +inf, 1 -inf" in text

    def test_a_damaged_offset_table_is_refused(self, exr):
        data = bytearray(exr.read_bytes())
        struct.pack_into("<Q", data, _offset_table(data) + 8, 10**9)       # chunk 1 points outside the file
        exr.write_bytes(bytes(data))
        with pytest.raises(ValueError, match="damaged EXR file .*chunk 1 .*outside the file"):
            describe(exr)

    def test_a_truncated_file_prints_nothing_on_stdout(self, exr):
        exr.write_bytes(exr.read_bytes()[:-3000])
        r = subprocess.run([sys.executable, "-m", "imageform", "show", str(exr)], capture_output=True, text=True,
                           timeout=60)
        assert r.returncode != 0 and r.stdout == ""
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and "damaged" in lines[0], r.stderr
