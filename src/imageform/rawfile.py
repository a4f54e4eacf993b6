"""
Raw digital numbers as 16-bit image files
=========================================

:func:`write_raw` writes the DN of a sensor exposure as a 16-bit PNG (grey, or
RGB for three DN channels) or a 16-bit grey TIFF, files that OpenCV
(``cv2.imread(path, cv2.IMREAD_UNCHANGED)``), Pillow and raw pipelines read
unchanged. Values must be integers in [0, 65535]; the file is written
atomically. :func:`read_raw` reads them back (Pillow).
"""

from __future__ import annotations

import io
import struct
import zlib
from pathlib import Path

import numpy as np

from ._atomic import write_bytes_atomic

__all__ = ["RAW_SUFFIXES", "write_raw", "read_raw", "png16"]

RAW_SUFFIXES = (".png", ".tif", ".tiff")


def png16(planes: np.ndarray, text: dict | None = None) -> bytes:
    """A 16-bit PNG file of ``H x W`` (grey) or ``H x W x 3`` (RGB) unsigned integers."""
    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    pixels = np.asarray(planes, dtype=">u2")
    h, w = pixels.shape[:2]
    colour = 2 if pixels.ndim == 3 else 0
    rows = pixels.reshape(h, -1)
    raw = b"".join(b"\x00" + rows[i].tobytes() for i in range(h))
    out = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 16, colour, 0, 0, 0))
    for key, value in (text or {}).items():
        out += chunk(b"tEXt", key.encode("latin-1") + b"\x00" + str(value).encode("latin-1", "replace"))
    return out + chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b"")


def _check(path: Path, planes: np.ndarray) -> np.ndarray:
    if path.suffix.lower() not in RAW_SUFFIXES:
        raise ValueError(f"raw = {str(path)!r} is invalid: must end in {', '.join(RAW_SUFFIXES)}")
    data = np.asarray(planes, dtype=np.float64)
    if data.ndim not in (2, 3) or (data.ndim == 3 and data.shape[2] != 3):
        raise ValueError(f"DN planes of shape {data.shape} cannot be stored: one plane (H x W) or three (H x W x 3)")
    if data.ndim == 3 and path.suffix.lower() != ".png":
        raise ValueError(f"raw = {str(path)!r} is invalid: three DN channels need a .png (16-bit RGB); a TIFF holds "
                         "one mosaic or mono plane")
    if not np.all(np.isfinite(data)) or np.any(data != np.rint(data)) or data.min() < 0 or data.max() > 65535:
        raise ValueError("DN values must be integers in [0, 65535] for a 16-bit file")
    return data.astype(np.uint16)


def write_raw(path, planes, text: dict | None = None) -> Path:
    """Write DN planes as a 16-bit PNG or TIFF, atomically; returns the path."""
    path = Path(path)
    data = _check(path, planes)
    if path.suffix.lower() == ".png":
        return write_bytes_atomic(path, png16(data, text))
    from PIL import Image as PILImage  # noqa: PLC0415 - Pillow comes with matplotlib

    buffer = io.BytesIO()
    PILImage.fromarray(data).save(buffer, format="TIFF")   # uint16 -> mode I;16
    return write_bytes_atomic(path, buffer.getvalue())


def read_raw(path) -> np.ndarray:
    """A 16-bit PNG or TIFF as uint16 (H x W or H x W x 3)."""
    from PIL import Image as PILImage  # noqa: PLC0415

    with PILImage.open(path) as img:
        if img.mode in ("I;16", "I;16B", "I"):
            return np.asarray(img, dtype=np.uint16)
        return np.asarray(img)
