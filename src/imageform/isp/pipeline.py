"""
The image processing: from a sensor's digital numbers to a picture
==================================================================

:func:`process` runs the steps of a camera's image signal processor on the DN of one exposure, in this
order, and records every step's parameters (:attr:`IspResult.record`, written into the render's sidecar):

1. **black level** (:func:`subtract_black`): ``x = DN - black_level`` (the sensor's); values below zero are
   kept (they hold the read noise; clipping them would bias dark means up) until the output clips;
2. **white balance** (:func:`white_balance_gains`), per filter, on the mosaic: an illuminant's white through
   the sensor's curves (gains ``w_G / w_c``, :func:`imageform.isp.ccm.white_balance_from_illuminant`),
   ``"gray_world"`` (``mean_G / mean_c`` over the pixels of each filter) or the gains given;
   then clipped at the white-balanced saturation level ``min_c(g_c) (saturation - black_level)``
   (:func:`clip_saturated`), as cameras do (dcraw's scaling): a saturated white stays white, not magenta;
3. **demosaicing** (:func:`demosaic`): colour-demosaicing's ``bilinear``, ``malvar2004`` or ``menon2007`` with
   the sensor's ``cfa``; ``cfa = "none"`` has three channels already and skips it;
4. **colour correction** (``M cam``, :mod:`imageform.isp.ccm`): to linear sRGB;
5. **exposure** (:func:`exposure_factor`): ``"auto"`` scales the 99th percentile of the pixels' largest
   channel to 0.9, or a factor;
6. **output**: clipped to [0, 1], then the IEC 61966-2-1 sRGB encoding through colour-science
   (:func:`encode_srgb`), or kept linear.

The steps take numpy arrays (float32 for big frames), so the processing of one render can be rerun with other
settings without rendering again.

References
----------
:cite:`Malvar2004` H. S. Malvar, L. He, R. Cutler, "High-quality linear interpolation for demosaicing of
Bayer-patterned color images", ICASSP 2004.
:cite:`Menon2007` D. Menon, S. Andriani, G. Calvagno, "Demosaicing with directional filtering and a
posteriori decision", IEEE Trans. Image Process. 16 (2007) 132-141.
:cite:`Buchsbaum1980` G. Buchsbaum, "A spatial processor model for object colour perception", J. Franklin
Inst. 310 (1980) 1-26 (grey world).
:cite:`IEC61966` IEC 61966-2-1:1999, the sRGB transfer function.
:cite:`Ramanath2005` R. Ramanath, W. E. Snyder, Y. Yoo, M. S. Drew, "Color image processing pipeline", IEEE
Signal Process. Mag. 22 (2005) 34-43 (the order of the steps).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np

from .. import _lazy
from ..sensor.model import cfa_channels, saturation_dn
from .ccm import apply_ccm, auto_ccm, white_balance_from_illuminant
from .settings import AUTO, GRAY_WORLD, IspSettings

__all__ = ["IspResult", "process", "subtract_black", "white_balance_gains", "apply_gains", "demosaic",
           "exposure_factor", "encode_srgb", "EDGE_PAD", "EXPOSURE_PERCENTILE", "EXPOSURE_TARGET", "camera_rgb",
           "resolve_ccm", "check_isp_inputs", "dn_planes", "process_image", "decode_srgb", "clip_saturated"]

EDGE_PAD = 4
"""Mirrored pixels added around a mosaic before demosaicing (even: the Bayer phase is kept; Malvar's and
Menon's filters reach 2 pixels)."""

EXPOSURE_PERCENTILE = 99.0
EXPOSURE_TARGET = 0.9
"""``exposure = "auto"``: the :data:`EXPOSURE_PERCENTILE` th percentile of the pixels' largest linear sRGB
channel becomes :data:`EXPOSURE_TARGET`."""


@dataclass
class IspResult:
    """What :func:`process` returns: ``picture`` (H x W x 3 float32 in [0, 1], encoded as ``record["output"]``
    says), ``linear`` (H x W x 3 float32 linear sRGB after exposure, before clipping) and ``record`` (every
    step's parameters)."""

    picture: np.ndarray
    linear: np.ndarray
    record: dict = field(default_factory=dict)



def subtract_black(dn, black_level: float) -> np.ndarray:
    """``DN - black_level`` as float32 (negative values kept).

    >>> subtract_black(np.array([64.0, 70.0, 60.0]), 64).tolist()
    [0.0, 6.0, -4.0]
    """
    return np.asarray(dn, np.float32) - np.float32(black_level)


def _channel_index(cfa: str, shape) -> np.ndarray:
    return cfa_channels(cfa, shape)


def white_balance_gains(setting, raw, cfa: str, sensitivity=None) -> np.ndarray:
    """The gains ``[r, g, b]`` of a white-balance setting (green gain 1 for an illuminant and grey world).

    Parameters
    ----------
    setting : str or sequence of 3 floats
        An illuminant name, ``"gray_world"`` or the gains.
    raw : ndarray
        Black-subtracted values: H x W (the mosaic of ``cfa``) or H x W x 3 (``cfa = "none"``).
    cfa : str
        The sensor's mosaic.
    sensitivity : SpectralSensitivity, optional
        Needed for an illuminant.

    Examples
    --------
    >>> raw = np.tile(np.array([[4.0, 2.0], [2.0, 1.0]]), (2, 2))        # RGGB: R 4, G 2, B 1
    >>> white_balance_gains("gray_world", raw, "RGGB").tolist()
    [0.5, 1.0, 2.0]
    """
    if isinstance(setting, (tuple, list, np.ndarray)):
        return np.asarray(setting, float)
    if setting == GRAY_WORLD:
        raw = np.asarray(raw)
        if cfa == "none":
            means = raw.reshape(-1, 3).mean(axis=0, dtype=np.float64)
        else:
            index = _channel_index(cfa, raw.shape)
            means = np.array([raw[index == c].mean(dtype=np.float64) for c in range(3)])
        if not np.all(means > 0):
            raise ValueError(f"isp.white_balance = 'gray_world' is invalid for this image: a filter's mean is not "
                             f"> 0 after the black level (means {means.tolist()}); give gains")
        return means[1] / means

    if sensitivity is None:
        raise ValueError(f"isp.white_balance = {setting!r} needs the sensor's spectral curves "
                         "(sensor.spectral_sensitivity); give gains or \"gray_world\"")
    return white_balance_from_illuminant(sensitivity, setting)


def apply_gains(raw, gains, cfa: str) -> np.ndarray:
    """Multiply each filter's pixels by its gain (on the mosaic, or on the three planes of ``cfa = "none"``)."""
    gains = np.asarray(gains, np.float32)
    if cfa == "none":
        return np.asarray(raw, np.float32) * gains
    index = _channel_index(cfa, np.shape(raw))
    return np.asarray(raw, np.float32) * gains[index]


def clip_saturated(balanced, gains, black_level: float, saturation: float) -> np.ndarray:
    """Clip white-balanced values at ``min_c(g_c) (saturation - black_level)``: every channel of a pixel
    saturated in the raw reaches that level, so a clipped white comes out neutral (in place, float32).

    >>> clip_saturated(np.array([200.0, 100.0, 150.0], np.float32), [2, 1, 1.5], 0, 100).tolist()
    [100.0, 100.0, 100.0]
    """
    level = np.float32(float(np.min(gains)) * (float(saturation) - float(black_level)))
    return np.minimum(balanced, level, out=balanced)


def demosaic(raw, cfa: str, method: str) -> np.ndarray:
    """H x W x 3 from a mosaic of ``cfa`` by colour-demosaicing's ``method`` (float32 out); ``cfa = "none"``:
    the planes as they are.

    A uniform grey mosaic stays uniform:

    >>> all(np.allclose(demosaic(np.full((8, 8), 0.5), "RGGB", m), 0.5) for m in ("bilinear", "menon2007"))
    True
    """
    if cfa == "none":
        return np.asarray(raw, np.float32)
    functions = {"bilinear": "demosaicing_CFA_Bayer_bilinear", "malvar2004": "demosaicing_CFA_Bayer_Malvar2004",
                 "menon2007": "demosaicing_CFA_Bayer_Menon2007"}
    if method not in functions:
        raise ValueError(f"isp.demosaic = {method!r} is invalid: must be one of {', '.join(functions)}")
    function = getattr(_lazy.colour_demosaicing(), functions[method])
    # colour-demosaicing's bilinear convolves with zeros beyond the border (a uniform frame's edge rows come out
    # 0.5x to 2.25x): the mosaic is first extended by EDGE_PAD mirrored pixels. A mirror about the edge pixel
    # ("reflect") of an even width keeps the Bayer phase: row -k takes row k, and k, -k have one parity.
    raw = np.pad(np.asarray(raw, np.float32), EDGE_PAD, mode="reflect")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        out = function(raw, cfa)
    return np.asarray(out[EDGE_PAD:-EDGE_PAD, EDGE_PAD:-EDGE_PAD], np.float32)


def exposure_factor(rgb, setting) -> float:
    """The exposure factor: ``setting`` itself, or for ``"auto"`` :data:`EXPOSURE_TARGET` over the
    :data:`EXPOSURE_PERCENTILE` th percentile of each pixel's largest channel (1 for a black image).

    >>> round(exposure_factor(np.linspace(0, 2, 101)[:, None] * np.ones(3), "auto"), 6)
    0.454545
    """
    if setting != AUTO:
        return float(setting)
    peak = np.asarray(rgb).max(axis=-1)
    top = float(np.percentile(peak[np.isfinite(peak)], EXPOSURE_PERCENTILE)) if peak.size else 0.0
    return EXPOSURE_TARGET / top if top > 0 else 1.0


SRGB_LINEAR_LIMIT = 0.0031308
"""IEC 61966-2-1: the linear value below which the encoding is linear (``12.92 L``)."""
SRGB_ENCODED_LIMIT = 0.04045
"""IEC 61966-2-1: the encoded value below which the decoding is linear (``V / 12.92``)."""


def encode_srgb(linear) -> np.ndarray:
    """The IEC 61966-2-1 encoding of linear values in [0, 1]: ``12.92 L`` up to :data:`SRGB_LINEAR_LIMIT`, else
    ``1.055 L^(1/2.4) - 0.055``; in the input's float type.

    Written out here rather than taken from colour-science's ``cctf_encoding`` (the same function;
    ``tests/isp/test_colour_math.py`` compares the two) because importing colour-science costs 1.9 s, and every
    render's preview encodes through this.

    Examples
    --------
    >>> [round(float(x), 6) for x in encode_srgb(np.array([0.0, 0.0031308, 0.214041, 1.0]))]
    [0.0, 0.04045, 0.5, 1.0]
    """
    values = np.asarray(linear)
    dtype = values.dtype if values.dtype.kind == "f" else np.dtype(np.float64)
    v = values.astype(dtype, copy=False)
    power = np.power(np.maximum(v, dtype.type(SRGB_LINEAR_LIMIT)), dtype.type(1 / 2.4))
    return np.where(v <= SRGB_LINEAR_LIMIT, v * dtype.type(12.92),
                    dtype.type(1.055) * power - dtype.type(0.055)).astype(dtype, copy=False)


def decode_srgb(encoded) -> np.ndarray:
    """Linear float32 values of sRGB-encoded values in [0, 1] (IEC 61966-2-1, the inverse of :func:`encode_srgb`):
    ``V / 12.92`` up to :data:`SRGB_ENCODED_LIMIT`, else ``((V + 0.055) / 1.055)^2.4``.

    Examples
    --------
    >>> [round(float(x), 6) for x in decode_srgb(np.array([0.0, 0.04045, 0.5, 1.0]))]
    [0.0, 0.003131, 0.214041, 1.0]
    """
    v = np.asarray(encoded, dtype=np.float32)
    power = np.power((np.maximum(v, np.float32(SRGB_ENCODED_LIMIT)) + np.float32(0.055)) / np.float32(1.055),
                     np.float32(2.4))
    return np.where(v <= SRGB_ENCODED_LIMIT, v / np.float32(12.92), power).astype(np.float32, copy=False)


def check_isp_inputs(settings: IspSettings, sensor, sensitivity) -> None:
    """Refuse, before a render, an ``[isp]`` the sensor cannot serve (one line)."""
    if sensor is None:
        raise ValueError("isp needs a [sensor] table in the scene (the image processing starts from its DN)")
    _check_curves(settings, sensitivity)


def _check_curves(settings: IspSettings, sensitivity) -> None:
    if settings.needs_curves and sensitivity is None:
        wb = settings.white_balance
        what = f"isp.white_balance = {wb!r}" if isinstance(wb, str) and wb != GRAY_WORLD else "isp.ccm = 'auto'"
        raise ValueError(f"{what} needs the sensor's spectral curves (sensor.spectral_sensitivity); without them "
                         "give isp.white_balance as gains or \"gray_world\" and isp.ccm as a 3x3 list or a ccm.json")


def resolve_ccm(settings: IspSettings, sensitivity) -> tuple[np.ndarray, dict]:
    """The matrix of ``settings.ccm`` and how it was made (for the record)."""
    if settings.ccm == AUTO:
        matrix, _ = auto_ccm(sensitivity, settings.illuminant)
        how = {"source": "auto", "illuminant": settings.illuminant,
               "fitted_on": "the camera's noise-free spectral model of the 24 ColorChecker N Ohta patches "
                            "(illuminant x reflectance x per-photon curve), white-balanced on the illuminant's "
                            "white; constrained least squares in linear sRGB, rows summing to one"}
        return matrix, how
    how = {"source": str(settings.ccm) if settings.ccm_file is not None else "given"}
    if settings.ccm_file is not None:
        how |= {k: settings.ccm_file[k] for k in ("illuminant", "sensitivity") if k in settings.ccm_file}
    return np.asarray(settings.ccm_matrix, float), how


def camera_rgb(dn, settings: IspSettings, *, black_level: float, cfa: str, sensitivity=None, saturation=None):
    """Steps 1-3: white-balanced, demosaiced camera RGB (H x W x 3 float32) and their record; ``saturation``
    (DN, :func:`imageform.sensor.saturation_dn`) clips the white-balanced values (:func:`clip_saturated`)."""
    raw = subtract_black(dn, black_level)
    expected = 2 if cfa != "none" else 3
    if raw.ndim != expected or (expected == 3 and raw.shape[2] != 3):
        raise ValueError(f"DN of shape {raw.shape} is invalid for sensor.cfa = {cfa!r}: must be "
                         f"{'H x W (the mosaic)' if expected == 2 else 'H x W x 3 (DN.R, DN.G, DN.B)'}")
    gains = white_balance_gains(settings.white_balance, raw, cfa, sensitivity)
    balanced = apply_gains(raw, gains, cfa)
    if saturation is not None:
        clip_saturated(balanced, gains, black_level, saturation)
    rgb = demosaic(balanced, cfa, settings.demosaic)
    wb = settings.white_balance
    record = {"black_level": float(black_level),
              "white_balance": {"setting": list(wb) if isinstance(wb, tuple) else wb, "gains": gains.tolist()},
              "demosaic": {"method": settings.demosaic if cfa != "none" else "none (cfa = none)", "cfa": cfa}}
    return rgb, record


def process(dn, settings: IspSettings, *, black_level: float, cfa: str, sensitivity=None,
            saturation=None) -> IspResult:
    """Run every step (module docstring) on one exposure's DN.

    Parameters
    ----------
    dn : ndarray
        H x W (the mosaic of ``cfa``) or H x W x 3 (``cfa = "none"``: DN.R, DN.G, DN.B), in DN.
    settings : IspSettings
    black_level : float
        DN (the sensor's).
    cfa : str
        The sensor's mosaic (``"RGGB"``, ..., or ``"none"``).
    sensitivity : SpectralSensitivity, optional
        The sensor's curves: needed for an illuminant white balance and an ``"auto"`` CCM.
    saturation : float, optional
        The DN of a saturated pixel (:func:`imageform.sensor.saturation_dn`: a full well, or the ADC's largest
        value if lower): the white-balanced values are clipped at its balanced level, and the DN at or above it
        are counted in the record (``saturated_fraction``).

    Examples
    --------
    A neutral uniform mosaic through the identity matrix comes out neutral at the exposure asked for:

    >>> from imageform.isp.settings import isp_from_table
    >>> s = isp_from_table({"white_balance": [1, 1, 1], "ccm": [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
    ...                     "exposure": 0.01, "output": "linear"})
    >>> out = process(np.full((4, 4), 114.0), s, black_level=64, cfa="RGGB")
    >>> out.picture.mean(axis=(0, 1)).round(6).tolist(), out.record["exposure"]["factor"]
    ([0.5, 0.5, 0.5], 0.01)
    """
    _check_curves(settings, sensitivity)
    rgb, record = camera_rgb(dn, settings, black_level=black_level, cfa=cfa, sensitivity=sensitivity,
                             saturation=saturation)

    matrix, how = resolve_ccm(settings, sensitivity)
    linear = apply_ccm(rgb, matrix.astype(np.float32))
    factor = exposure_factor(linear, settings.exposure)
    linear *= np.float32(factor)
    picture = np.clip(linear, 0.0, 1.0)
    if settings.output == "srgb":
        picture = encode_srgb(picture)
    record |= {"ccm": {"matrix": matrix.tolist(), **how},
               "exposure": {"setting": settings.exposure, "factor": factor,
                            **({"rule": f"{EXPOSURE_PERCENTILE:g}th percentile of the largest channel -> "
                                        f"{EXPOSURE_TARGET:g}"} if settings.exposure == AUTO else {})},
               "output": {"encoding": "sRGB (IEC 61966-2-1, colour-science cctf_encoding)"
                          if settings.output == "srgb" else "linear sRGB", "clipped_to": [0.0, 1.0],
                          "clipped_fraction": float(np.mean((linear < 0) | (linear > 1)))}}
    if saturation is not None:
        record["saturation_dn"] = float(saturation)
        record["saturated_fraction"] = float(np.mean(np.asarray(dn) >= saturation))
    return IspResult(picture=picture, linear=linear, record=record)


def _warn_foreign_ccm(settings: IspSettings, sensitivity) -> None:
    """One warning when a ccm.json was fitted for other curves or under another illuminant than this camera's
    white balance (the matrix is used as given: it may be what the user wants)."""
    info = settings.ccm_file
    if info is None:
        return
    wb = settings.white_balance
    notes = []
    if sensitivity is not None and info.get("sensitivity") not in (None, sensitivity.name):
        notes.append(f"for the curves {info['sensitivity']!r}, not {sensitivity.name!r}")
    if isinstance(wb, str) and wb != GRAY_WORLD and info.get("illuminant") not in (None, wb):
        notes.append(f"under {info['illuminant']!r}, not the white balance's {wb!r}")
    if notes:
        warnings.warn(f"isp.ccm = {str(settings.ccm)!r} was fitted {' and '.join(notes)}: used as given",
                      UserWarning, stacklevel=3)


def dn_planes(image) -> np.ndarray:
    """The DN of a rendered :class:`~imageform.image.Image`: its mosaic ``DN`` (H x W) or ``DN.R``, ``DN.G``,
    ``DN.B`` (H x W x 3); one line when it has none (a render without a [sensor])."""
    if "DN" in image.channels:
        return image.channel("DN")
    names = ("DN.R", "DN.G", "DN.B")
    if all(n in image.channels for n in names):
        return np.stack([image.channel(n) for n in names], axis=-1)
    raise ValueError(f"the image has no DN channels (channels {', '.join(image.channels)}): the image processing "
                     "needs a render with a [sensor]")


def process_image(image, sensor, settings: IspSettings | None = None) -> IspResult:
    """:func:`process` on a rendered image's DN with its sensor's black level, mosaic and curves (the scene's
    ``[isp]``, or the defaults when ``settings`` is None)."""
    settings = IspSettings() if settings is None else settings
    sensitivity = getattr(sensor, "sensitivity", None)
    check_isp_inputs(settings, sensor, sensitivity)
    _warn_foreign_ccm(settings, sensitivity)
    result = process(dn_planes(image), settings, black_level=sensor.black_level, cfa=sensor.cfa,
                     sensitivity=sensitivity, saturation=saturation_dn(sensor))
    result.record = {"settings": settings.table(),
                     **({"sensitivity": sensitivity.name} if sensitivity is not None else {}), **result.record}
    return result
