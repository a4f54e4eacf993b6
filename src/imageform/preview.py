"""
Looking at a render: a tone-mapped PNG preview and a text summary of any EXR
============================================================================

:func:`write_preview` writes an 8-bit PNG of an :class:`~imageform.image.Image`
for a person to look at (never for measurement): the film quantity is scaled so
that its 99.5th percentile maps to white, then encoded with the sRGB transfer
function. The exposure (the scale, in PNG units per lux or per W/m^2) and the
percentile are written into the PNG's ``tEXt`` chunks, so a reader knows what a
grey level means. :func:`describe` summarises any EXR: size, channels, units,
imageform header and per-channel statistics.

References
----------
IEC 61966-2-1:1999, the sRGB transfer function.
"""

from __future__ import annotations

import json
import struct
import zlib
from pathlib import Path

import numpy as np

from ._atomic import write_bytes_atomic
from .image import Image, read_exr

__all__ = ["PERCENTILE", "tone_map", "write_preview", "check_preview_path", "describe"]

PERCENTILE = 99.5
"""Film values at this percentile map to white in the preview."""


def _srgb_encode(linear: np.ndarray) -> np.ndarray:
    """IEC 61966-2-1 transfer function of linear values in [0, 1]."""
    linear = np.clip(linear, 0.0, 1.0)
    return np.where(linear <= 0.0031308, 12.92 * linear, 1.055 * np.power(linear, 1 / 2.4) - 0.055)


def tone_map(image: Image) -> tuple[np.ndarray, float]:
    """8-bit preview pixels (H x W grey, or H x W x 3 for colour) and the scale (per unit of the film)."""
    if image.channels == ("Y",):
        values = image.channel("Y").astype(np.float64)
    else:
        values = np.stack([image.channel(c) for c in ("R", "G", "B")], axis=-1).astype(np.float64)
    finite = values[np.isfinite(values)]
    top = float(np.percentile(finite, PERCENTILE)) if finite.size else 0.0
    scale = 1.0 / top if top > 0 else 0.0
    pixels = np.round(255 * _srgb_encode(np.nan_to_num(values * scale, nan=0.0))).astype(np.uint8)
    return pixels, scale


def _png(pixels: np.ndarray, text: dict) -> bytes:
    """A PNG file (8-bit grey or RGB) with tEXt chunks."""
    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    h, w = pixels.shape[:2]
    colour = 2 if pixels.ndim == 3 else 0
    rows = pixels.reshape(h, -1)
    raw = b"".join(b"\x00" + rows[i].tobytes() for i in range(h))
    out = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, colour, 0, 0, 0))
    for key, value in text.items():
        out += chunk(b"tEXt", key.encode("latin-1") + b"\x00" + str(value).encode("latin-1", "replace"))
    return out + chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b"")


def check_preview_path(path, force: bool = False) -> None:
    """Refuse a preview path that is a directory or special file, or a PNG imageform did not write."""
    path = Path(path)
    if path.is_dir() or (path.exists() and not path.is_file()):
        raise ValueError(f"preview = {str(path)!r} is not a regular file: it is never replaced")
    if path.is_file() and not force:
        try:
            ours = b"imageform:preview" in path.read_bytes()[:4096]
        except OSError:
            ours = False
        if not ours:
            raise ValueError(f"preview = {str(path)!r} exists and was not written by imageform: not replaced "
                             "(use --force to replace it)")


def write_preview(image: Image, path) -> Path:
    """Write the tone-mapped PNG preview atomically; returns its path."""
    pixels, scale = tone_map(image)
    units = image.metadata.get("imageform:units", "film units")
    text = {"imageform:preview": "tone-mapped view, not for measurement",
            "imageform:exposure": f"{scale:.9g} per {units} (linear value x exposure, then sRGB encoded)",
            "imageform:white": f"{PERCENTILE} percentile of the film = {1 / scale if scale else 0:.9g} {units}",
            "Software": f"imageform {image.metadata.get('imageform:version', '')}"}
    return write_bytes_atomic(path, _png(pixels, text))


def describe(path) -> str:
    """Header, units and per-channel statistics of an EXR file, as text."""
    image = read_exr(path)
    h, w = image.data.shape[:2]
    meta = image.metadata
    units = meta.get("imageform:units", "(not an imageform file: units unknown)")
    lines = [f"{path}: {w} x {h} pixels, channels {', '.join(image.channels)}, units {units}"]
    for key in ("imageform:quantity", "imageform:version", "imageform:variant", "imageform:integrator",
                "imageform:spp", "imageform:seed", "aperture", "focus"):
        if key in meta:
            lines.append(f"  {key} = {meta[key]}")
    if "imageform:camera" in meta:
        camera = json.loads(meta["imageform:camera"])
        film = camera.get("film", {})
        lines.append(f"  camera: {camera.get('type')}, film {film.get('width')} x {film.get('height')} mm")
    for name in image.channels:
        data = image.channel(name).astype(np.float64)
        finite = data[np.isfinite(data)]
        nan = int(np.isnan(data).sum())
        if finite.size:
            lines.append(f"  {name}: min {finite.min():.6g}, mean {finite.mean():.6g}, max {finite.max():.6g}"
                         f"{f', {nan} NaN' if nan else ''}")
        else:
            lines.append(f"  {name}: no finite values ({nan} NaN)")
    return "\n".join(lines)
