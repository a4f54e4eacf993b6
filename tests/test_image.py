"""Films and their files: the one PNG encoder read back by outside decoders, ``Image.save``, and the EXR
summary that `imageform show` prints (damaged files refused in one line)."""

import struct
import subprocess
import sys

import numpy as np
import pytest

from imageform.image import Image, describe, png_bytes, write_exr


def image(values, channels=("Y",)):
    data = np.asarray(values, np.float32)
    return Image(data, channels, np.zeros(data.shape[1]), np.zeros(data.shape[0]))


class TestPng:
    TEXT = {"imageform:preview": "tone-mapped view", "Software": "imageform 1", "note": "λ = 550 nm"}

    @pytest.mark.parametrize("dtype", [np.uint8, np.uint16])
    @pytest.mark.parametrize("shape", [(3, 5), (3, 5, 3)])
    def test_an_outside_decoder_reads_it_back(self, tmp_path, dtype, shape):
        """OpenCV reads every pixel back; Pillow reads the text back (a Latin-1 value as ``tEXt``, the
        others as ``iTXt``), before the image data."""
        import cv2
        import PIL.Image

        values = np.random.default_rng(1).integers(0, np.iinfo(dtype).max, shape, endpoint=True).astype(dtype)
        path = tmp_path / "x.png"
        path.write_bytes(png_bytes(values, self.TEXT))
        back = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        if len(shape) == 3:
            back = back[..., ::-1]                  # OpenCV reads BGR
        assert back.dtype == dtype and np.array_equal(back, values)
        with PIL.Image.open(path) as picture:
            picture.load()
            assert picture.size == (5, 3) and picture.text == self.TEXT
        data = path.read_bytes()
        assert data.index(b"tEXtimageform:preview\0tone-mapped view") < data.index(b"IDAT")
        assert data.index(b"iTXtnote\0") < data.index(b"IDAT")

    @pytest.mark.parametrize("dtype", [np.uint8, np.uint16])
    def test_pillow_reads_grey_pixels_back(self, tmp_path, dtype):
        import PIL.Image

        values = np.random.default_rng(2).integers(0, np.iinfo(dtype).max, (4, 6), endpoint=True).astype(dtype)
        path = tmp_path / "g.png"
        path.write_bytes(png_bytes(values))
        with PIL.Image.open(path) as picture:
            assert np.array_equal(np.asarray(picture), values)

    @pytest.mark.parametrize("pixels", [np.zeros((2, 2), np.float32), np.zeros((2, 2, 4), np.uint8)])
    def test_other_pixels_are_refused(self, pixels):
        with pytest.raises(ValueError, match=r"pixels \(dtype .*\) is invalid: must be uint8 or uint16"):
            png_bytes(pixels)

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

    def test_focus_and_aperture_are_shown_with_units(self, tmp_path):
        """The header keeps OpenEXR's focus in metres (float32); show prints it in mm, the aperture as f/N."""
        meta = {"focus": float(np.float32(0.55)), "aperture": float(np.float32(2.8))}
        text = describe(write_exr(tmp_path / "f.exr", np.ones((2, 2), np.float32), ("Y",), meta))
        assert "focus = 550 mm (header: 0.55 m)" in text
        assert "aperture = f/2.8" in text
        assert "0.5500000" not in text and "2.7999" not in text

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
