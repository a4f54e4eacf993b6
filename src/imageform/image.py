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

__all__ = ["Image", "read_exr", "write_exr"]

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
        Header attributes: str, int or float values.
    """
    import OpenEXR  # noqa: PLC0415

    path = Path(path)
    data = np.asarray(data, dtype=np.float32)
    planes = [data] if data.ndim == 2 else [data[..., i] for i in range(data.shape[2])]
    if len(planes) != len(channels):
        raise ValueError(f"channels = {list(channels)!r} do not match data of shape {data.shape}")
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    for key, value in (metadata or {}).items():
        if isinstance(value, (bool, np.bool_)):
            value = int(value)
        if not isinstance(value, (str, int, float, np.integer, np.floating)):
            raise ValueError(f"metadata[{key!r}] = {value!r} is invalid: header values must be str, int or float")
        header[key] = value.item() if isinstance(value, (np.integer, np.floating)) else value
    with atomic_path(path, suffix=".partial.exr") as tmp:
        exr = OpenEXR.File(header, {name: np.ascontiguousarray(p) for name, p in zip(channels, planes)})
        exr.write(tmp)
    return path


def read_exr(path) -> Image:
    """Read an imageform EXR (data, channels, coordinates and metadata)."""
    import json  # noqa: PLC0415

    import OpenEXR  # noqa: PLC0415

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"path = {str(path)!r} is not a file")
    exr = OpenEXR.File(str(path), separate_channels=True)
    header = exr.header()
    stored = exr.channels()
    order = [c for c in ("R", "G", "B", "Y") if c in stored] + sorted(c for c in stored if c not in "RGBY")
    planes = [np.asarray(stored[name].pixels, dtype=np.float32) for name in order]
    data = planes[0] if len(planes) == 1 else np.stack(planes, axis=-1)
    metadata = {k: v for k, v in header.items() if k not in _STANDARD}
    h, w = planes[0].shape
    u = v = None
    camera = metadata.get("imageform:camera")
    if camera:
        cam = json.loads(camera)
        film = cam.get("film", cam)
        width, height = film["width"], film["height"]
        shift = film.get("shift", [0.0, 0.0])
        u = (np.arange(w) + 0.5) * width / w - width / 2 + shift[0]
        v = height / 2 - (np.arange(h) + 0.5) * height / h + shift[1]
    if u is None:
        u, v = np.arange(w) + 0.5, -(np.arange(h) + 0.5)
    return Image(data=data, channels=tuple(order), u=u, v=v, metadata=metadata)
