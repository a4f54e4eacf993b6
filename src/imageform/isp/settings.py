"""
The ``[isp]`` table: the image processing's settings
====================================================

=================  ==========================================================================  ===============
key                value                                                                       default
=================  ==========================================================================  ===============
``white_balance``  an illuminant name (colour-science: ``"D65"``, ``"A"``, ...): its white      ``"D65"``
                   through the sensor's curves | ``"gray_world"`` | ``[gain_r, gain_g, gain_b]``
``demosaic``       ``"bilinear"`` | ``"malvar2004"`` | ``"menon2007"`` (colour-demosaicing)    ``"malvar2004"``
``ccm``            ``"auto"`` | a 3x3 list (rows: sRGB R, G, B) | a ``ccm.json`` file           ``"auto"``
``exposure``       ``"auto"`` (the 99th percentile to 0.9) | a factor > 0 on linear values      ``"auto"``
``output``         ``"srgb"`` (IEC 61966-2-1) | ``"linear"``                                     ``"srgb"``
=================  ==========================================================================  ===============

A ``ccm.json`` path is relative to the scene file's folder; the file is read when the scene loads. With
``ccm = "auto"`` the matrix is fitted under the white-balance illuminant, or under :data:`AUTO_ILLUMINANT`
when the white balance is ``"gray_world"`` or gains (:mod:`imageform.isp.ccm`). Every bad value is refused
in one line naming the key, the value and what is valid.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Literal

import msgspec

from ..tables import Table, decode, keys_of, number
from .ccm import check_matrix, read_ccm
from .colorchecker import check_illuminant

__all__ = ["IspSettings", "isp_from_table", "ISP_KEYS", "DEMOSAIC_METHODS", "OUTPUTS", "DEFAULT_DEMOSAIC",
           "DEFAULT_WHITE_BALANCE", "AUTO_ILLUMINANT", "GRAY_WORLD", "AUTO", "IspTable"]

DEMOSAIC_METHODS = ("bilinear", "malvar2004", "menon2007")
OUTPUTS = ("srgb", "linear")
GRAY_WORLD = "gray_world"
AUTO = "auto"
DEFAULT_WHITE_BALANCE = "D65"
DEFAULT_DEMOSAIC = "malvar2004"
"""Malvar et al.'s gradient-corrected linear filters: sharper than bilinear, about a tenth of Menon's cost
(``benchmarks/isp.py``)."""
AUTO_ILLUMINANT = "D65"
"""The illuminant an ``"auto"`` CCM is fitted under when the white balance names no illuminant."""


_GAINS = tuple[(number(gt=0),) * 3]


class IspTable(Table):
    """The ``[isp]`` table (the module table): its keys, forms and defaults."""

    white_balance: Annotated[str | _GAINS, msgspec.Meta(extra={"must": (
        'an illuminant name, "gray_world" or [gain_r, gain_g, gain_b] (gains must be three finite numbers > 0)'
    )})] = DEFAULT_WHITE_BALANCE
    demosaic: Literal[DEMOSAIC_METHODS] = DEFAULT_DEMOSAIC
    ccm: Annotated[str | list, msgspec.Meta(extra={"must": (
        '"auto", a 3x3 list (rows: sRGB R, G, B) or the path of a ccm.json file')})] = AUTO
    exposure: Annotated[Literal["auto"] | number(gt=0), msgspec.Meta(extra={"must": (
        '"auto" or a finite factor > 0')})] = AUTO
    output: Literal[OUTPUTS] = "srgb"


ISP_KEYS = keys_of(IspTable)


@dataclass(frozen=True)
class IspSettings:
    """The resolved ``[isp]`` table (see the module table).

    ``white_balance``: an illuminant name, ``"gray_world"`` or a tuple of three gains; ``ccm``: ``"auto"``, a
    tuple of three rows, or the path of a ccm.json (whose matrix is ``ccm_matrix``); ``exposure``: ``"auto"``
    or a factor.
    """

    white_balance: str | tuple = DEFAULT_WHITE_BALANCE
    demosaic: str = DEFAULT_DEMOSAIC
    ccm: str | tuple | Path = AUTO
    exposure: str | float = AUTO
    output: str = "srgb"
    ccm_matrix: tuple | None = None
    ccm_file: dict | None = None

    @property
    def illuminant(self) -> str:
        """The illuminant of the white balance and of an ``"auto"`` CCM."""
        wb = self.white_balance
        return wb if isinstance(wb, str) and wb != GRAY_WORLD else AUTO_ILLUMINANT

    @property
    def needs_curves(self) -> bool:
        """Whether a step needs the sensor's spectral curves (an illuminant white balance, an ``"auto"`` CCM)."""
        wb = self.white_balance
        return (isinstance(wb, str) and wb != GRAY_WORLD) or self.ccm == AUTO

    def table(self) -> dict:
        """The settings in the scene file's terms (for sidecars)."""
        ccm = str(self.ccm) if isinstance(self.ccm, Path) else (self.ccm if self.ccm == AUTO else
                                                                [list(r) for r in self.ccm])
        wb = list(self.white_balance) if isinstance(self.white_balance, tuple) else self.white_balance
        return {"white_balance": wb, "demosaic": self.demosaic, "ccm": ccm, "exposure": self.exposure,
                "output": self.output}


def isp_from_table(table, base_folder=None) -> IspSettings:
    """An :class:`IspSettings` from a scene file's ``[isp]`` table; ``base_folder``: where a ccm.json path is
    relative to (the scene file's folder).

    Examples
    --------
    >>> isp_from_table({"white_balance": [2.0, 1.0, 1.5], "exposure": 4}).white_balance
    (2.0, 1.0, 1.5)
    >>> isp_from_table({"demosaic": "nearest"})
    Traceback (most recent call last):
    ...
    ValueError: isp.demosaic = 'nearest' is invalid: must be one of bilinear, malvar2004, menon2007
    """
    keys = decode(table, IspTable, "isp", quote="'", what="a table ([isp])")
    wb = keys.white_balance
    if isinstance(wb, str) and wb != GRAY_WORLD:
        try:
            check_illuminant(wb)
        except ValueError as error:
            raise ValueError(f"isp.white_balance = {wb!r} is invalid: must be \"gray_world\", three gains or "
                             f"an illuminant{str(error).split('must be an illuminant', 1)[1]}") from None
    ccm, matrix, ccm_file = keys.ccm, None, None
    if isinstance(ccm, str) and ccm != AUTO:
        path = Path(ccm)
        if not path.is_absolute() and base_folder is not None:
            path = Path(base_folder) / path
        ccm_file = read_ccm(path, "isp.ccm")
        ccm, matrix = path, tuple(tuple(float(x) for x in row) for row in ccm_file["matrix"])
        ccm_file = {k: v for k, v in ccm_file.items() if k != "matrix"}
    elif ccm != AUTO:
        matrix = tuple(tuple(float(x) for x in row) for row in check_matrix(ccm, "isp.ccm"))
        ccm = matrix
    return IspSettings(white_balance=wb, demosaic=keys.demosaic, ccm=ccm, exposure=keys.exposure, output=keys.output,
                       ccm_matrix=matrix, ccm_file=ccm_file)
