"""
Rendered films and their EXR files
==================================

:class:`Image` is a rendered film: pixel data (float32, H x W or H x W x C),
channel names, the pixel-centre image coordinates ``u``, ``v`` (mm, contract
formula) and the metadata that goes into the EXR header.

EXR files are written through the official OpenEXR bindings, float32 only
(half floats round at 0.05 % and overflow at 65504), ZIP-compressed, and
*atomically*: to a temporary file in the target folder, then renamed, so an
interrupted or failed write leaves no partial file.

Header attributes (contract): ``imageform:quantity``, ``imageform:units``,
``imageform:camera`` (JSON), ``imageform:scene``, ``imageform:version``,
``imageform:variant``, ``imageform:spp`` (int), ``imageform:seed`` (int),
and for lenses ``aperture`` (f-number, float) and ``focus`` (m, float; left out when no real object is in
focus).

:func:`png_bytes` is the project's one PNG encoder (8- or 16-bit, grey or RGB, with text chunks), and
:func:`describe` the text summary of any EXR that ``imageform show`` prints.

References
----------
OpenEXR file layout: https://openexr.com/en/latest/OpenEXRFileLayout.html (header, offset table, chunks).
PNG: ISO/IEC 15948:2004 (W3C PNG 2nd ed.), chunks IHDR, tEXt, iTXt, IDAT, IEND; written by Pillow
(``PIL.PngImagePlugin.PngInfo`` for the text).
"""

from __future__ import annotations

import io
import json
import math
import os
import struct
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ._atomic import atomic_path

__all__ = ["Image", "read_exr", "write_exr", "write_exr_file", "is_imageform_exr", "png_bytes", "describe",
           "exr_damage", "pixel_centres"]

_STANDARD = {"channels", "compression", "dataWindow", "displayWindow", "lineOrder", "pixelAspectRatio",
             "screenWindowCenter", "screenWindowWidth", "type"}



def pixel_centres(width, height, pixels, shift=(0.0, 0.0)):
    """Image coordinates ``(u, v)`` of the pixel centres of a ``W x H`` film (contract, any length unit).

    ``u = (j + 1/2) width / W - width/2 + shift_u``, ``v = height/2 - (i + 1/2) height / H + shift_v``
    for column ``j`` and row ``i`` (row 0 at the top).

    >>> [float(x) for x in pixel_centres(4.0, 2.0, (2, 1), (1.0, 0.0))[0]]
    [0.0, 2.0]
    """
    w, h = (int(n) for n in pixels)
    u = (np.arange(w) + 0.5) * width / w - width / 2 + shift[0]
    v = height / 2 - (np.arange(h) + 0.5) * height / h + shift[1]
    return u, v


@dataclass
class Image:
    """A rendered film.

    Attributes
    ----------
    data : ndarray
        float32, ``H x W`` (one channel) or ``H x W x C``.
    channels : tuple of str
        ``("Y",)`` or ``("R", "G", "B", "Y")``.
    u, v : ndarray
        Pixel-centre image coordinates (mm), length W and H.
    metadata : dict
        EXR header attributes (str, int or float values).
    info : dict
        Facts about the render that are not stored in the EXR (timing, passes),
        so that the same scene, seed and variant give a bit-identical file.
    """

    data: np.ndarray
    channels: tuple
    u: np.ndarray
    v: np.ndarray
    metadata: dict = field(default_factory=dict)
    info: dict = field(default_factory=dict)

    def __post_init__(self):
        self.data = np.ascontiguousarray(self.data, dtype=np.float32)
        self.channels = tuple(self.channels)
        n = 1 if self.data.ndim == 2 else self.data.shape[2]
        if self.data.ndim not in (2, 3) or n != len(self.channels):
            raise ValueError(f"data has shape {self.data.shape}: must be H x W (one channel) or H x W x C with "
                             f"C = len(channels) = {len(self.channels)}")

    def channel(self, name: str) -> np.ndarray:
        """One channel as an H x W array."""
        if name not in self.channels:
            raise ValueError(f"channel = {name!r} is not in this image: channels are {list(self.channels)}")
        return self.data if self.data.ndim == 2 else self.data[..., self.channels.index(name)]

    def save(self, path) -> Path:
        """Write an EXR atomically (see :func:`write_exr`); ``path`` must end in ``.exr``.

        >>> Image(np.zeros((1, 1)), ("Y",), np.zeros(1), np.zeros(1)).save("x.png")
        Traceback (most recent call last):
        ...
        ValueError: path = 'x.png' is invalid: Image.save writes OpenEXR, so it must end in .exr (a tone-mapped \
PNG view: imageform.preview.write_preview)
        """
        return write_exr(path, self.data, self.channels, self.metadata)


def _header(metadata) -> dict:
    """EXR header attributes from ``metadata``; refuses what the file cannot store exactly."""
    import OpenEXR

    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    for key, value in (metadata or {}).items():
        if not isinstance(key, str) or not key or key in _STANDARD:
            raise ValueError(f"metadata key {key!r} is invalid: must be a non-empty string other than the EXR "
                             f"standard attributes {sorted(_STANDARD)}")
        if isinstance(value, (bool, np.bool_)):
            value = int(value)
        if isinstance(value, (np.integer, np.floating)):
            value = value.item()
        if isinstance(value, int):
            if not -2**31 <= value < 2**31:
                raise ValueError(f"metadata[{key!r}] = {value!r} is out of range: EXR header integers are 32-bit, "
                                 "[-2^31, 2^31); store larger numbers as strings")
        elif isinstance(value, float):
            if value == value and float(np.float32(value)) != value:
                raise ValueError(f"metadata[{key!r}] = {value!r} cannot be stored exactly: EXR header floats are "
                                 "32-bit; pass float(numpy.float32(x)) or a string")
        elif isinstance(value, str):
            if "\0" in value:
                raise ValueError(f"metadata[{key!r}] is invalid: a string with a NUL character cannot be stored")
        else:
            raise ValueError(f"metadata[{key!r}] = {value!r} is invalid: header values must be str, int or float")
        header[key] = value
    return header


def write_exr_file(tmp, data, channels, metadata=None) -> None:
    """Write float32 channels and header attributes to ``tmp`` (not atomic: see :func:`write_exr`)."""
    import OpenEXR

    data = np.asarray(data, dtype=np.float32)
    planes = [data] if data.ndim == 2 else [data[..., i] for i in range(data.shape[2])]
    if len(planes) != len(channels):
        raise ValueError(f"channels = {list(channels)!r} do not match data of shape {data.shape}")
    exr = OpenEXR.File(_header(metadata),
                       {name: np.ascontiguousarray(p) for name, p in zip(channels, planes, strict=True)})
    exr.write(str(tmp))


def write_exr(path, data, channels, metadata=None) -> Path:
    """Write float32 channels and header attributes to ``path`` atomically.

    Parameters
    ----------
    path : str or Path
        Target file; its folder is created.
    data : ndarray
        ``H x W`` or ``H x W x C``.
    channels : sequence of str
        Channel names, one per plane of ``data``.
    metadata : dict, optional
        Header attributes: str, int (32-bit) or float (exactly representable in 32 bits); anything
        else is refused (``ValueError``) before a file is touched.
    """
    path = Path(path)
    if path.suffix.lower() != ".exr":
        raise ValueError(f"path = {str(path)!r} is invalid: Image.save writes OpenEXR, so it must end in .exr "
                         "(a tone-mapped PNG view: imageform.preview.write_preview)")
    _header(metadata)
    with atomic_path(path, suffix=".partial.exr") as tmp:
        write_exr_file(tmp, data, channels, metadata)
    return path


def is_imageform_exr(path) -> bool:
    """Whether ``path`` is an EXR file that imageform wrote (its header has ``imageform:version``)."""
    try:
        with open(path, "rb") as handle:
            if handle.read(4) != b"\x76\x2f\x31\x01":   # OpenEXR magic number
                return False
        import OpenEXR

        return "imageform:version" in OpenEXR.File(str(path)).header()
    except Exception:  # noqa: BLE001 - unreadable means "not ours"
        return False


def read_exr(path) -> Image:
    """Read an imageform EXR (data, channels, coordinates and metadata)."""
    import OpenEXR

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"path = {str(path)!r} is not a file")
    with open(path, "rb") as handle:
        if handle.read(4) != b"\x76\x2f\x31\x01":
            raise ValueError(f"path = {str(path)!r} is not an OpenEXR file (no EXR magic number)")
    noise: list[str] = []
    try:
        with _decoder_output(noise):        # the decoder prints its complaints on stdout and stderr
            exr = OpenEXR.File(str(path), separate_channels=True)
            stored_check = exr.channels()
            for channel in stored_check.values():
                np.asarray(channel.pixels)
    except Exception as error:  # noqa: BLE001 - the decoder's message names the damage
        said = next((line.strip() for line in noise if "EXR_ERR" in line or "rror" in line), "") or \
            (str(error).splitlines()[0] if str(error) else type(error).__name__)
        raise ValueError(f"path = {str(path)!r} is not a readable EXR file (truncated or damaged: {said})") from None
    damage = exr_damage(path)
    if damage or any(line.strip() for line in noise):
        said = damage[0] if damage else next(line.strip() for line in noise if line.strip())
        raise ValueError(f"path = {str(path)!r} is a damaged EXR file ({said}): its pixels cannot be trusted")
    header = exr.header()
    stored = exr.channels()
    known = ("S.R", "S.G", "S.B", "R", "G", "B", "Y", "DN", "DN.R", "DN.G", "DN.B")   # a render's own order
    order = [c for c in known if c in stored] + sorted(c for c in stored if c not in known)
    planes = [np.asarray(stored[name].pixels, dtype=np.float32) for name in order]
    data = planes[0] if len(planes) == 1 else np.stack(planes, axis=-1)
    metadata = {k: v for k, v in header.items() if k not in _STANDARD}
    h, w = planes[0].shape
    u = v = None
    camera = metadata.get("imageform:camera")
    if camera:
        width, height, shift = _camera_film(camera, path)
        u, v = pixel_centres(width, height, (w, h), shift)
    if u is None:
        u, v = np.arange(w) + 0.5, -(np.arange(h) + 0.5)
    return Image(data=data, channels=tuple(order), u=u, v=v, metadata=metadata)


def _camera_film(text, path) -> tuple:
    """The film's ``(width, height, shift)`` (mm) of an ``imageform:camera`` header attribute (a camera table,
    or its ``film`` table, as JSON); a malformed one (a damaged or foreign file) in one line naming it."""
    shown = repr(text) if len(str(text)) <= 80 else repr(str(text)[:77] + "...")

    def bad(why):
        return ValueError(f"imageform:camera = {shown} in {str(path)!r} is invalid: {why} (the header attribute "
                          "of a damaged or foreign file)")

    try:
        camera = json.loads(text)
    except (TypeError, ValueError):
        raise bad("not JSON") from None
    film = camera.get("film", camera) if isinstance(camera, dict) else None
    if not isinstance(film, dict):
        raise bad("must be a JSON object with a film table {width, height} (mm)")
    width, height, shift = film.get("width"), film.get("height"), film.get("shift", [0.0, 0.0])

    def number(x):
        return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)

    if not (number(width) and number(height) and width > 0 and height > 0):
        raise bad(f"film width = {width!r} and height = {height!r} must be numbers > 0 (mm)")
    if not (isinstance(shift, list) and len(shift) == 2 and all(number(x) for x in shift)):
        raise bad(f"film shift = {shift!r} must be two finite numbers (mm)")
    return float(width), float(height), [float(x) for x in shift]


_LINES_PER_CHUNK = {0: 1, 1: 1, 2: 1, 3: 16, 4: 32, 5: 16, 6: 32, 7: 32, 8: 32, 9: 256}
"""Scan lines per chunk of each OpenEXR compression (none, RLE, ZIPS, ZIP, PIZ, PXR24, B44, B44A, DWAA, DWAB)."""


def exr_damage(path) -> list[str]:
    """What is wrong with the chunk offset table of a single-part scan-line EXR (empty when nothing is).

    Each entry of the offset table must point at a chunk whose leader holds the chunk's first scan line
    and a size that ends inside the file (OpenEXR file layout). The decoder silently rebuilds a broken
    table by scanning, so a damaged file would otherwise be summarised as if whole. Tiled, multi-part
    and deep files are not checked (empty list).
    """
    data = Path(path).read_bytes()
    if len(data) < 8 or data[:4] != b"\x76\x2f\x31\x01" or data[5] & 0x1E:    # tiled, long names, deep, multi
        return []
    pos, attributes = 8, {}
    try:
        while data[pos] != 0:
            name_end = data.index(b"\0", pos)
            type_end = data.index(b"\0", name_end + 1)
            size = struct.unpack_from("<i", data, type_end + 1)[0]
            attributes[data[pos:name_end].decode("latin-1")] = data[type_end + 5:type_end + 5 + size]
            pos = type_end + 5 + size
        pos += 1
        compression = attributes["compression"][0]
        _, y_min, _, y_max = struct.unpack("<4i", attributes["dataWindow"])
    except (ValueError, IndexError, KeyError, struct.error):
        return ["the header cannot be parsed"]
    lines = _LINES_PER_CHUNK.get(compression)
    if lines is None:
        return []
    chunks = -(-(y_max - y_min + 1) // lines)
    if pos + 8 * chunks > len(data):
        return ["the chunk offset table is cut off"]
    out = []
    for k, offset in enumerate(struct.unpack_from(f"<{chunks}Q", data, pos)):
        if not pos + 8 * chunks <= offset <= len(data) - 8:
            out.append(f"chunk {k} (scan line {y_min + k * lines}) has offset {offset}, outside the file")
            continue
        y, size = struct.unpack_from("<2i", data, offset)
        if y != y_min + k * lines or not 0 <= size <= len(data) - offset - 8:
            out.append(f"chunk {k} (scan line {y_min + k * lines}) is damaged: its leader says scan line {y}, "
                       f"{size} bytes")
    return out


class _decoder_output:
    """Capture what native code writes to file descriptors 1 and 2 (lines appended to ``lines``).

    Process-wide while it lasts (the decoder's C++ writes to the descriptors, not to ``sys.stdout``);
    where the descriptors cannot be duplicated (closed), nothing is captured."""

    def __init__(self, lines: list):
        self.lines = lines

    def __enter__(self):
        sys.stdout.flush()
        sys.stderr.flush()
        self.capture = tempfile.TemporaryFile()
        try:
            self.saved = [os.dup(1), os.dup(2)]
        except OSError:
            self.saved = None
            return self
        os.dup2(self.capture.fileno(), 1)
        os.dup2(self.capture.fileno(), 2)
        return self

    def __exit__(self, *exc):
        if self.saved is None:
            self.capture.close()
            return False
        for fd, saved in zip((1, 2), self.saved, strict=True):
            os.dup2(saved, fd)
            os.close(saved)
        self.capture.seek(0)
        self.lines.extend(self.capture.read().decode("utf-8", "replace").splitlines())
        self.capture.close()
        return False


def png_bytes(pixels: np.ndarray, text: dict | None = None) -> bytes:
    """A PNG file of ``H x W`` (grey) or ``H x W x 3`` (RGB) ``uint8`` or ``uint16`` pixels, with text chunks.

    Encoded by Pillow, the text through its ``PngInfo`` (a ``tEXt`` chunk per key, ``iTXt`` for a value that is
    not Latin-1), before the image data. Pillow has no 16-bit RGB mode: those pixels are encoded by OpenCV and
    Pillow's text chunks put after the header chunk (PNG requires ``IHDR`` first and text before ``IDAT``).

    >>> png_bytes(np.zeros((1, 2), np.uint8))[:8] == b"\\x89PNG\\r\\n\\x1a\\n"
    True
    """
    import PIL.Image
    import PIL.PngImagePlugin

    pixels = np.asarray(pixels)
    if pixels.dtype not in (np.uint8, np.uint16) or pixels.ndim not in (2, 3) or \
            (pixels.ndim == 3 and pixels.shape[2] != 3):
        raise ValueError(f"pixels (dtype {pixels.dtype}, shape {pixels.shape}) is invalid: must be uint8 or uint16, "
                         "H x W or H x W x 3")
    info = PIL.PngImagePlugin.PngInfo()
    for key, value in (text or {}).items():
        info.add_text(key, str(value))
    buffer = io.BytesIO()
    if pixels.dtype == np.uint16 and pixels.ndim == 3:
        import cv2

        ok, encoded = cv2.imencode(".png", np.ascontiguousarray(pixels[..., ::-1]))     # OpenCV takes BGR
        encoded = encoded.tobytes()
        if not ok or encoded[12:16] != b"IHDR":
            raise ValueError("the pixels could not be encoded as PNG")
        header = 8 + 4 + 4 + 13 + 4                # the signature, then IHDR: length, type, 13 bytes, CRC
        for cid, data, _ in info.chunks:
            PIL.PngImagePlugin.putchunk(buffer, cid, data)
        return encoded[:header] + buffer.getvalue() + encoded[header:]
    PIL.Image.fromarray(np.ascontiguousarray(pixels)).save(buffer, "PNG", pnginfo=info, compress_level=6)
    return buffer.getvalue()


def _shown_value(key: str, value) -> str:
    """A header value as ``show`` prints it, with its unit: OpenEXR's ``focus`` (metres in the header) in mm,
    its ``aperture`` as an f-number; both stored as float32, so printed to float32's 7 digits.

    >>> _shown_value("focus", 0.550000011920929), _shown_value("aperture", 2.799999952316284)
    ('550 mm (header: 0.55 m)', 'f/2.8')
    >>> _shown_value("focus", float("inf")), _shown_value("imageform:spp", 64)
    ('infinity', '64')
    """
    if key == "focus" and isinstance(value, float):
        return "infinity" if np.isinf(value) else f"{value * 1e3:.7g} mm (header: {value:.7g} m)"
    if key == "aperture" and isinstance(value, float):
        return f"f/{value:.7g}"
    return str(value)


def describe(path) -> str:
    """Header, units and per-channel statistics of an EXR file, as text.

    The statistics are over the finite pixels; NaN and +-inf pixels are counted beside them. A damaged
    file is refused (:func:`read_exr`), never summarised.
    """
    image = read_exr(path)
    h, w = image.data.shape[:2]
    meta = image.metadata
    units = meta.get("imageform:units", "(not an imageform file: units unknown)")
    lines = [f"{path}: {w} x {h} pixels, channels {', '.join(image.channels)}, units {units}"]
    for key in ("imageform:quantity", "imageform:version", "imageform:variant", "imageform:integrator",
                "imageform:spp", "imageform:seed", "aperture", "focus"):
        if key in meta:
            lines.append(f"  {key} = {_shown_value(key, meta[key])}")
    if "imageform:camera" in meta:
        camera = json.loads(meta["imageform:camera"])
        film = camera.get("film", {})
        lines.append(f"  camera: {camera.get('type')}, film {film.get('width')} x {film.get('height')} mm")
    for name in image.channels:
        data = image.channel(name).astype(np.float64)
        finite = data[np.isfinite(data)]
        counts = [(int(np.isnan(data).sum()), "NaN"), (int((data == np.inf).sum()), "+inf"),
                  (int((data == -np.inf).sum()), "-inf")]
        others = "".join(f", {n} {label}" for n, label in counts if n)
        if finite.size:
            share = f" (of {finite.size} finite pixels)" if others else ""
            lines.append(f"  {name}: min {finite.min():.6g}, mean {finite.mean():.6g}, max {finite.max():.6g}"
                         f"{share}{others}")
        else:
            lines.append(f"  {name}: no finite values{others}")
    return "\n".join(lines)
