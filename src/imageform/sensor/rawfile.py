"""
Raw digital numbers as 16-bit image files
=========================================

:func:`write_raw` writes the DN of a sensor exposure as a 16-bit file: a PNG
(grey, or RGB for three DN channels) or a TIFF (grey, or RGB: the standard raw
container, baseline TIFF with ``PhotometricInterpretation`` RGB), files that
OpenCV (``cv2.imread(path, cv2.IMREAD_UNCHANGED)``, which returns colour in BGR
order), tifffile and raw pipelines read unchanged. Values must be integers in
[0, 65535]; the file is written atomically. :func:`read_raw` reads them back
exactly, colour in R, G, B order.

TIFF goes through tifffile; PNG is encoded by the project's one PNG encoder,
:func:`imageform.image.png_bytes`, and read with OpenCV (Pillow reads a 16-bit
RGB PNG as 8 bits per channel).

References
----------
TIFF Revision 6.0 (Adobe, 1992), baseline RGB images (section 6); PNG (ISO/IEC 15948:2004), 16-bit truecolour.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from .._atomic import write_bytes_atomic
from ..image import png_bytes

__all__ = ["RAW_SUFFIXES", "write_raw", "read_raw", "check_raw_planes"]

RAW_SUFFIXES = (".png", ".tif", ".tiff")


def check_raw_planes(path, shape) -> None:
    """Refuse, before any work, a raw file name or DN shape that cannot be stored (one line naming them)."""
    path = Path(path)
    if path.suffix.lower() not in RAW_SUFFIXES:
        raise ValueError(f"raw = {str(path)!r} is invalid: must end in {', '.join(RAW_SUFFIXES)}")
    shape = tuple(shape)
    if len(shape) not in (2, 3) or (len(shape) == 3 and shape[2] != 3):
        raise ValueError(f"DN planes of shape {shape} cannot be stored: one plane (H x W) or three (H x W x 3)")


def _check(path: Path, planes: np.ndarray) -> np.ndarray:
    data = np.asarray(planes, dtype=np.float64)
    check_raw_planes(path, data.shape)
    if not np.all(np.isfinite(data)) or np.any(data != np.rint(data)) or data.min() < 0 or data.max() > 65535:
        raise ValueError("DN values must be integers in [0, 65535] for a 16-bit file")
    return data.astype(np.uint16)


def write_raw(path, planes, text: dict | None = None) -> Path:
    """Write DN planes (``H x W``, or ``H x W x 3`` as R, G, B) as a 16-bit PNG or TIFF, atomically; returns the
    path. ``text``: PNG text chunks, or the TIFF's ImageDescription (as ``key=value`` lines)."""
    path = Path(path)
    data = _check(path, planes)
    if path.suffix.lower() == ".png":
        return write_bytes_atomic(path, png_bytes(data, text))
    import tifffile

    buffer = io.BytesIO()
    description = "\n".join(f"{k}={v}" for k, v in (text or {}).items()) or None
    tifffile.imwrite(buffer, data, photometric="rgb" if data.ndim == 3 else "minisblack",
                     description=description, metadata=None)
    return write_bytes_atomic(path, buffer.getvalue())


def read_raw(path) -> np.ndarray:
    """A 16-bit PNG or TIFF as uint16 (``H x W``, or ``H x W x 3`` in R, G, B order)."""
    path = Path(path)
    if path.suffix.lower() in (".tif", ".tiff"):
        import tifffile

        data = tifffile.imread(path)
    else:
        import cv2

        data = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        if data is None:
            raise ValueError(f"raw = {str(path)!r} is not a readable PNG")
        if data.ndim == 3:
            data = data[..., ::-1]          # OpenCV keeps colour as B, G, R
    if data.dtype != np.uint16:
        raise ValueError(f"raw = {str(path)!r} holds {data.dtype} values: not a 16-bit raw file")
    return np.ascontiguousarray(data)
