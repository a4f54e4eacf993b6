"""
Looking at a render: a tone-mapped PNG preview and a text summary of any EXR
============================================================================

:func:`write_preview` writes an 8-bit PNG of an :class:`~imageform.image.Image`
for a person to look at (never for measurement): the film quantity is scaled so
that its 99.5th percentile maps to white, then encoded with the sRGB transfer
function (:func:`imageform.isp.pipeline.encode_srgb`, the one sRGB encoder). The
exposure (the scale, in PNG units per lux or per W/m^2) and the percentile are
written into the PNG's ``tEXt`` chunks, so a reader knows what a grey level
means. The preview shows the film quantity (``Y``, or ``R``, ``G``, ``B`` of a
colour film); a sensor's ``DN`` channels are not shown unless asked for
(``imageform preview EXR --channel DN``). The pixels are the EXR's rows as they
are, so the preview is in the camera's readout orientation (``film.readout``).
Every render writes one beside its EXR (``OUT.png``; :func:`preview_path`).
(The text summary of an EXR, ``imageform show``, is
:func:`imageform.image.describe`.)

References
----------
IEC 61966-2-1:1999, the sRGB transfer function.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ._atomic import write_bytes_atomic
from .image import Image, png_bytes, read_exr
from .isp.picture import is_imageform_picture
from .isp.pipeline import encode_srgb

__all__ = ["PERCENTILE", "tone_map", "write_preview", "is_imageform_preview", "is_imageform_view", "film_channels",
           "preview_path", "preview_exr"]

PERCENTILE = 99.5
"""Film values at this percentile map to white in the preview."""

PREVIEW_MARK = "imageform:preview"
"""The tEXt keyword every preview carries (how an existing preview is recognised as imageform's)."""


def film_channels(channels) -> tuple[str, ...]:
    """The film-quantity channels a preview shows: ``R, G, B`` when present, else ``Y``.

    >>> film_channels(("Y", "DN")), film_channels(("R", "G", "B", "Y", "DN.R", "DN.G", "DN.B"))
    (('Y',), ('R', 'G', 'B'))
    """
    channels = tuple(channels)
    if all(c in channels for c in ("R", "G", "B")):
        return ("R", "G", "B")
    if "Y" in channels:
        return ("Y",)
    raise ValueError(f"channels = {list(channels)!r} is invalid for a preview: needs Y or R, G, B (the film "
                     "quantity)")


def preview_path(exr) -> Path:
    """The preview beside a render's EXR: ``OUT.exr`` -> ``OUT.png``."""
    return Path(exr).with_suffix(".png")


def _shown_channels(image: Image, channel: str | None) -> tuple[str, ...]:
    if channel is None:
        return film_channels(image.channels)
    if channel in image.channels:
        return (channel,)
    group = tuple(f"{channel}.{c}" for c in "RGB")
    if all(c in image.channels for c in group):
        return group
    raise ValueError(f"--channel {channel!r} is invalid: must be one of {', '.join(image.channels)}")


def tone_map(image: Image, *, channel: str | None = None, exposure: float = 0.0) -> tuple[np.ndarray, float]:
    """8-bit preview pixels (H x W grey, or H x W x 3 for colour) and the scale (per unit of the film).

    The film quantity (:func:`film_channels`; or ``channel``: one channel, or a group ``DN`` of ``DN.R``,
    ``DN.G``, ``DN.B``) times ``scale = 2**exposure / (its 99.5th percentile over finite pixels)``,
    sRGB-encoded, times 255, rounded; NaN shows black, +inf white. ``exposure``: stops brighter (+) or darker
    (-) than the percentile's white.
    """
    if not np.isfinite(exposure) or abs(exposure) > 64:
        raise ValueError(f"--exposure {exposure!r} is invalid: must be stops between -64 and 64")
    names = _shown_channels(image, channel)
    if len(names) == 1:
        values = image.channel(names[0]).astype(np.float64)
    else:
        values = np.stack([image.channel(c) for c in names], axis=-1).astype(np.float64)
    finite = values[np.isfinite(values)]
    top = float(np.percentile(finite, PERCENTILE)) if finite.size else 0.0
    scale = 2.0 ** exposure / top if top > 0 else 0.0
    with np.errstate(invalid="ignore"):
        scaled = values * scale
    # the preview's documented display rule: NaN black, and values beyond [0, 1] (+inf too) at black or white
    shown = np.clip(np.nan_to_num(scaled, nan=0.0), 0.0, 1.0)
    pixels = np.round(255 * encode_srgb(shown)).astype(np.uint8)
    return pixels, scale


def is_imageform_preview(path) -> bool:
    """Whether ``path`` is a PNG preview imageform wrote (its text chunk names it)."""
    try:
        with open(path, "rb") as handle:
            head = handle.read(4096)
    except OSError:
        return False
    return head.startswith(b"\x89PNG\r\n\x1a\n") and PREVIEW_MARK.encode() in head


def is_imageform_view(path) -> bool:
    """Whether ``path`` is a picture imageform made to be looked at: a preview or an ISP picture (either may
    stand at ``OUT.png``, so either may be replaced by the other)."""
    return is_imageform_preview(path) or is_imageform_picture(path)


def write_preview(image: Image, path, *, channel: str | None = None, exposure: float = 0.0) -> Path:
    """Write the tone-mapped PNG preview atomically (:func:`tone_map`); returns its path."""
    pixels, scale = tone_map(image, channel=channel, exposure=exposure)
    units = image.metadata.get("imageform:units", "film units") if channel is None or channel in "RGBY" else (
        "DN" if channel.startswith("DN") else "channel units")
    white = 2.0 ** exposure / scale if scale else 0.0
    text = {PREVIEW_MARK: "tone-mapped view, not for measurement",
            "imageform:exposure": f"{scale:.9g} per {units} (linear value x exposure, then sRGB encoded)",
            "imageform:white": f"{PERCENTILE} percentile of the film = {white:.9g} {units}"
                               + (f"; {exposure:+g} stops" if exposure else ""),
            "Software": f"imageform {image.metadata.get('imageform:version', '')}"}
    return write_bytes_atomic(path, png_bytes(pixels, text))


def preview_exr(exr, png=None, *, channel: str | None = None, exposure: float = 0.0) -> Path:
    """The preview of an existing EXR (``imageform preview``): written to ``png`` (default beside it,
    :func:`preview_path`); returns its path. An existing file there that imageform did not make as a picture
    to look at is refused (one line)."""
    png = preview_path(exr) if png is None else Path(png)
    if png.suffix.lower() != ".png":
        raise ValueError(f"-o {str(png)!r} is invalid: must end in .png")
    if png.exists() and not is_imageform_view(png):
        raise ValueError(f"-o {str(png)!r} exists and imageform did not write it: remove it or choose another")
    return write_preview(read_exr(exr), png, channel=channel, exposure=exposure)
