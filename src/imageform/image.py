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
and for lenses ``aperture`` (f-number, float) and ``focus`` (m, float).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ._atomic import atomic_path

__all__ = ["Image", "read_exr", "write_exr", "write_exr_file", "is_imageform_exr"]

_STANDARD = {"channels", "compression", "dataWindow", "displayWindow", "lineOrder", "pixelAspectRatio",
             "screenWindowCenter", "screenWindowWidth", "type"}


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
        """Write an EXR atomically (see :func:`write_exr`)."""
        return write_exr(path, self.data, self.channels, self.metadata)


def _header(metadata) -> dict:
    """EXR header attributes from ``metadata``; refuses what the file cannot store exactly."""
    import OpenEXR  # noqa: PLC0415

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
    import OpenEXR  # noqa: PLC0415

    data = np.asarray(data, dtype=np.float32)
    planes = [data] if data.ndim == 2 else [data[..., i] for i in range(data.shape[2])]
    if len(planes) != len(channels):
        raise ValueError(f"channels = {list(channels)!r} do not match data of shape {data.shape}")
    exr = OpenEXR.File(_header(metadata), {name: np.ascontiguousarray(p) for name, p in zip(channels, planes)})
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
        import OpenEXR  # noqa: PLC0415

        return "imageform:version" in OpenEXR.File(str(path)).header()
    except Exception:  # noqa: BLE001 - unreadable means "not ours"
        return False


def read_exr(path) -> Image:
    """Read an imageform EXR (data, channels, coordinates and metadata)."""
    import json  # noqa: PLC0415

    import OpenEXR  # noqa: PLC0415

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"path = {str(path)!r} is not a file")
    with open(path, "rb") as handle:
        if handle.read(4) != b"\x76\x2f\x31\x01":
            raise ValueError(f"path = {str(path)!r} is not an OpenEXR file (no EXR magic number)")
    try:
        exr = OpenEXR.File(str(path), separate_channels=True)
        stored_check = exr.channels()
        for channel in stored_check.values():
            np.asarray(channel.pixels)
    except Exception as error:  # noqa: BLE001 - the decoder's message names the damage
        raise ValueError(f"path = {str(path)!r} is not a readable EXR file (truncated or damaged: "
                         f"{str(error).splitlines()[0] if str(error) else type(error).__name__})") from None
    header = exr.header()
    stored = exr.channels()
    order = [c for c in ("R", "G", "B", "Y") if c in stored] + sorted(c for c in stored
                                                                   if c not in ("R", "G", "B", "Y"))
    planes = [np.asarray(stored[name].pixels, dtype=np.float32) for name in order]
    data = planes[0] if len(planes) == 1 else np.stack(planes, axis=-1)
    metadata = {k: v for k, v in header.items() if k not in _STANDARD}
    h, w = planes[0].shape
    u = v = None
    camera = metadata.get("imageform:camera")
    if camera:
        cam = json.loads(camera)
        film = cam.get("film", cam)
        from .cameras.model import pixel_centres  # noqa: PLC0415

        u, v = pixel_centres(film["width"], film["height"], (w, h), film.get("shift", [0.0, 0.0]))
    if u is None:
        u, v = np.arange(w) + 0.5, -(np.arange(h) + 0.5)
    return Image(data=data, channels=tuple(order), u=u, v=v, metadata=metadata)
