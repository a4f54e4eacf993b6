"""
The processed picture as a file: PNG, JPEG or TIFF
==================================================

:func:`write_picture` quantises a picture in [0, 1] (``round(v (2^bits - 1))``) and writes it atomically:

=============  ===============  ==================================================================
suffix         bits             container
=============  ===============  ==================================================================
``.png``       8 (default), 16  the project's PNG encoder (:func:`imageform.image.png_bytes`)
``.jpg/.jpeg`` 8                OpenCV's baseline JPEG at quality :data:`JPEG_QUALITY`
``.tif/.tiff`` 16 (default), 8  tifffile, baseline RGB
=============  ===============  ==================================================================

Each file carries the mark :data:`PICTURE_MARK` (a PNG ``tEXt`` chunk, a JPEG comment segment, the TIFF's
ImageDescription), by which :func:`is_imageform_picture` recognises a picture imageform wrote (replaced without
``--force``).

References
----------
PNG (ISO/IEC 15948:2004); JPEG (ITU-T T.81, the COM marker segment, B.2.4.5); TIFF Revision 6.0 (1992).
"""

from __future__ import annotations

import io
import struct
from pathlib import Path

import numpy as np

from .._atomic import write_bytes_atomic
from ..image import png_bytes

__all__ = ["PICTURE_SUFFIXES", "PICTURE_MARK", "JPEG_QUALITY", "picture_bits", "quantise", "write_picture",
           "is_imageform_picture", "read_picture"]

PICTURE_SUFFIXES = (".png", ".jpg", ".jpeg", ".tif", ".tiff")
PICTURE_MARK = "imageform:isp"
JPEG_QUALITY = 95


def picture_bits(path, bits=None) -> int:
    """The bit depth of a picture file: ``bits`` checked against the suffix, or the suffix's default; one line
    for a bad suffix or depth.

    >>> picture_bits("a.png"), picture_bits("a.tiff"), picture_bits("a.png", 16)
    (8, 16, 16)
    """
    suffix = Path(path).suffix.lower()
    if suffix not in PICTURE_SUFFIXES:
        raise ValueError(f"--isp {str(path)!r} is invalid: must end in {', '.join(PICTURE_SUFFIXES)}")
    allowed = (8,) if suffix in (".jpg", ".jpeg") else (8, 16)
    default = 16 if suffix in (".tif", ".tiff") else 8
    if bits is None:
        return default
    if isinstance(bits, bool) or bits not in allowed:
        raise ValueError(f"--isp-bits {bits!r} is invalid for {suffix}: must be "
                         f"{' or '.join(str(b) for b in allowed)}")
    return int(bits)


def quantise(picture, bits: int) -> np.ndarray:
    """``round(v (2^bits - 1))`` of values in [0, 1] as uint8 or uint16 (values outside, infinities too, are
    clipped first: the picture's encoding has no code beyond black and white). A NaN has no code at all: it is
    refused in one line, never written as black.

    >>> quantise(np.array([0.0, 0.5, 1.0]), 8).tolist()
    [0, 128, 255]
    >>> quantise(np.array([0.5, np.nan]), 8)
    Traceback (most recent call last):
    ...
    ValueError: picture holds 1 NaN value (of 2): the image processing produced no number there; not quantised
    """
    top = (1 << bits) - 1
    values = np.asarray(picture, np.float64)
    bad = int(np.count_nonzero(np.isnan(values)))
    if bad:
        raise ValueError(f"picture holds {bad} NaN value{'s' if bad > 1 else ''} (of {values.size}): the image "
                         "processing produced no number there; not quantised")
    values = np.clip(values, 0.0, 1.0)
    return np.rint(values * top).astype(np.uint8 if bits == 8 else np.uint16)


def _jpeg_with_comment(pixels: np.ndarray, comment: str) -> bytes:
    import cv2

    ok, data = cv2.imencode(".jpg", np.ascontiguousarray(pixels[..., ::-1]), [cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY])
    if not ok:
        raise ValueError("the picture could not be encoded as JPEG")
    data = bytes(data)
    text = comment.encode("latin-1", "replace")[:65000]
    # a COM segment right after SOI (FF D8): FF FE, a 2-byte length that counts itself, the text
    return data[:2] + b"\xff\xfe" + struct.pack(">H", len(text) + 2) + text + data[2:]


def write_picture(path, picture, bits=None, text: dict | None = None) -> Path:
    """Write an H x W x 3 picture in [0, 1] (already encoded: sRGB or linear) atomically; returns the path."""
    path = Path(path)
    bits = picture_bits(path, bits)
    pixels = quantise(picture, bits)
    text = {PICTURE_MARK: "processed picture (imageform [isp])", **(text or {})}
    suffix = path.suffix.lower()
    if suffix == ".png":
        return write_bytes_atomic(path, png_bytes(pixels, text))
    if suffix in (".jpg", ".jpeg"):
        return write_bytes_atomic(path, _jpeg_with_comment(pixels, "\n".join(f"{k}={v}" for k, v in text.items())))
    import tifffile

    buffer = io.BytesIO()
    tifffile.imwrite(buffer, pixels, photometric="rgb", metadata=None,
                     description="\n".join(f"{k}={v}" for k, v in text.items()))
    return write_bytes_atomic(path, buffer.getvalue())


def is_imageform_picture(path) -> bool:
    """Whether ``path`` is a picture imageform's image processing wrote (it carries :data:`PICTURE_MARK`)."""
    path = Path(path)
    try:
        if path.suffix.lower() in (".tif", ".tiff"):
            import tifffile

            with tifffile.TiffFile(path) as tif:
                return PICTURE_MARK in (tif.pages[0].description or "")
        with open(path, "rb") as handle:
            head = handle.read(65536)
    except Exception:  # noqa: BLE001 - anything unreadable is not ours
        return False
    return PICTURE_MARK.encode() in head


def read_picture(path) -> np.ndarray:
    """A picture file's pixels (H x W x 3, R, G, B; uint8 or uint16) - for tests and figures."""
    path = Path(path)
    if path.suffix.lower() in (".tif", ".tiff"):
        import tifffile

        return np.asarray(tifffile.imread(path))
    import cv2

    data = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if data is None:
        raise ValueError(f"picture = {str(path)!r} is not a readable image")
    return np.ascontiguousarray(data[..., ::-1])
