"""
Spectral scene inputs: illuminants, ColorChecker patches and tabulated spectra
=============================================================================

Every spectrum of a scene lives on one grid, 360-830 nm at 1 nm (:data:`GRID_NM`, Mitsuba's
``MI_CIE_MIN``-``MI_CIE_MAX``), linear between the nodes: Mitsuba's ``regular`` spectrum plugin evaluates
exactly this interpolant, and the independent integrals (:func:`integral`) integrate it exactly.

- a named illuminant (``"D65"``, ``"A"``, ... any of ``colour.SDS_ILLUMINANTS``; ``"E"`` is 1 everywhere):
  colour-science's table aligned to the grid by colour-science (its interpolation, constant extrapolation);
- a ColorChecker patch: ``colour.SDS_COLOURCHECKERS["ColorChecker N Ohta"]`` (380-780 nm, 5 nm), aligned
  the same way (constant beyond 380 and 780 nm);
- a table ``[[nm, value], ...]``: linear between its rows, and constant beyond its first and last rows.

Photometry (lux, cd/m^2): ``K_m = 683 lm/W`` (:data:`imageform.optics.photometry.MAX_LUMINOUS_EFFICACY`) and
colour-science's CIE 1931 2-degree ``y_bar`` on the same grid. In the renderer's units a spectrum ``f`` of
photometric value ``X`` (an illuminance or a luminance) has the shape ``S`` scaled by :func:`photometric_scale`::

    f(l) = X S(l) int y_bar / int S y_bar       so that   int f y_bar / int y_bar = X,

and the spectral radiometric quantity it stands for is ``f / (K_m int y_bar)`` (W m^-2 nm^-1, per sr for
radiance): :func:`watts_per_unit`.

Colour (rgb variants): a reflectance's linear sRGB under the scene's white ``W`` is the XYZ of ``rho W``
(normalised to the white's Y = 1) adapted from ``W`` to D65 by the Bradford transform and converted with the
sRGB (Rec. 709) matrix: a perfect white reflector gives (1, 1, 1). :func:`bradford` is imageform's one
Bradford adaptation (the ISP's reference colours use it too). A light's colour is the same for the
light's own spectrum with Y = 1. Mono variants use the luminance factor ``Y`` of a reflectance under ``W``.

References
----------
:cite:`CIE2004` CIE 15:2004, *Colorimetry*, 3rd ed. (CIE 1931 observer, illuminants D65 and A).

:cite:`Ohta1997` N. Ohta, "The Basis of Color Reproduction Engineering" (1997): the ColorChecker spectra
of colour-science's ``ColorChecker N Ohta``.

:cite:`colour` colour-science: ``SDS_ILLUMINANTS``, ``SDS_COLOURCHECKERS``, ``chromatic_adaptation``
(Bradford), ``RGB_COLOURSPACES["sRGB"]`` (its primaries; the matrices here are derived from them and the
white, as colour-science derives ITU-R BT.709's).

:cite:`IEC61966` IEC 61966-2-1:1999, *Default RGB colour space - sRGB*: primaries and white; its printed
4-decimal matrix is the rounding of :data:`XYZ_FROM_LINEAR_SRGB`.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from . import _lazy
from .optics.photometry import MAX_LUMINOUS_EFFICACY

__all__ = ["GRID_NM", "CHART", "Spectrum", "illuminant", "colorchecker_patch", "patch_names", "tabulated",
           "integral", "cmfs", "y_bar", "photometric_scale", "watts_per_unit", "reflectance_rgb", "light_rgb",
           "luminance_factor", "reflectance_xyz", "check_illuminant", "CHART_WHITE", "white_xyz",
           "bradford", "piecewise_linear_integral", "PATCH_NAMES",
           "SRGB_PRIMARIES_XY", "SRGB_WHITE_XY", "normalised_primary_matrix", "XYZ_FROM_LINEAR_SRGB",
           "LINEAR_SRGB_FROM_XYZ", "xyz_from_linear_srgb", "linear_srgb_from_xyz", "luminance_from_linear_srgb"]

GRID_NM = np.arange(360.0, 831.0, 1.0)
"""The wavelengths (nm) of every scene spectrum: 360-830 nm at 1 nm."""
GRID_NM.flags.writeable = False

CHART = "ColorChecker N Ohta"
"""colour-science's ColorChecker spectra used for ``colorchecker`` reflectances and charts."""
CHART_WHITE = "D65"
"""The white of the sRGB colour space: rgb-variant colours are adapted to it (Bradford)."""




@dataclass(frozen=True, eq=False)
class Spectrum:
    """A spectrum on :data:`GRID_NM` (linear between the nodes): ``values`` (471,), read-only."""

    name: str
    values: np.ndarray

    @property
    def wavelengths_nm(self) -> np.ndarray:
        return GRID_NM

    def mitsuba(self, scale: float = 1.0) -> dict:
        """The Mitsuba ``regular`` spectrum entry of ``scale`` times this spectrum (spectral variants)."""
        values = np.asarray(self.values, float) * float(scale)
        return {"type": "regular", "wavelength_min": float(GRID_NM[0]), "wavelength_max": float(GRID_NM[-1]),
                "values": ", ".join(f"{v:.9g}" for v in values)}


def _frozen(name, values) -> Spectrum:
    values = np.ascontiguousarray(values, dtype=np.float64)
    values.flags.writeable = False
    return Spectrum(name=name, values=values)


def _shape():
    return _lazy.colour().SpectralShape(float(GRID_NM[0]), float(GRID_NM[-1]), 1.0)


def check_illuminant(name, where: str) -> str:
    """``name`` if colour-science knows the illuminant (or it is ``"E"``), else a one-line ``ValueError``."""
    colour = _lazy.colour()
    if isinstance(name, str) and (name == "E" or name in colour.SDS_ILLUMINANTS):
        return name
    some = ", ".join(repr(n) for n in ("E", "D65", "D50", "A", "FL2", "FL11", "LED-B1"))
    raise ValueError(f"{where} = {name!r} is invalid: must be an illuminant colour-science knows, e.g. {some} "
                     "(colour.SDS_ILLUMINANTS)")


@functools.lru_cache(maxsize=64)
def illuminant(name: str) -> Spectrum:
    """A named illuminant on the grid (relative; ``"E"`` is 1)."""
    colour = _lazy.colour()
    check_illuminant(name, "spectrum")
    if name == "E":
        return _frozen("E", np.ones_like(GRID_NM))
    sd = colour.SDS_ILLUMINANTS[name].copy().align(_shape())
    return _frozen(name, sd.values)


PATCH_NAMES = ("dark skin", "light skin", "blue sky", "foliage", "blue flower", "bluish green", "orange",
               "purplish blue", "moderate red", "purple", "yellow green", "orange yellow", "blue", "green", "red",
               "yellow", "magenta", "cyan", "white 9.5 (.05 D)", "neutral 8 (.23 D)", "neutral 6.5 (.44 D)",
               "neutral 5 (.70 D)", "neutral 3.5 (1.05 D)", "black 2 (1.5 D)")
"""The 24 patch names of :data:`CHART`, in the chart's standard order (4 rows of 6, dark skin top left): data,
written here so that naming patches imports no colour-science (1.9 s); ``tests/isp/test_colour_math.py`` checks
them against colour-science's chart."""


def patch_names() -> tuple:
    """The 24 patch names of the ColorChecker, in the chart's standard order (dark skin first).

    Examples
    --------
    >>> names = patch_names()
    >>> len(names), names[0], names[18]
    (24, 'dark skin', 'white 9.5 (.05 D)')
    """
    return PATCH_NAMES


@functools.lru_cache(maxsize=32)
def colorchecker_patch(name: str) -> Spectrum:
    """The reflectance of a ColorChecker patch (``"dark skin"``, ..., ``"black 2 (1.5 D)"``) on the grid."""
    colour = _lazy.colour()
    chart = colour.SDS_COLOURCHECKERS[CHART]
    if name not in chart:
        some = ", ".join(repr(n) for n in list(chart)[:4]) + ", ..., " + repr(list(chart)[-1])
        raise ValueError(f"colorchecker = {name!r} is invalid: must be a patch of {CHART} ({some}; "
                         "24 names of colour.SDS_COLOURCHECKERS)")
    sd = chart[name].copy().align(_shape())
    return _frozen(name, sd.values)


def tabulated(rows, where: str, *, maximum: float | None = None) -> Spectrum:
    """A spectrum from ``[[nm, value], ...]`` rows (increasing, 360-830 nm, values >= 0 and <= ``maximum``):
    linear between rows, constant beyond the first and last; one-line ``ValueError`` otherwise."""
    if not isinstance(rows, (list, tuple)) or len(rows) < 2:
        raise ValueError(f"{where} = {rows!r} is invalid: must be a list of at least two [nm, value] rows")
    table = []
    for i, row in enumerate(rows):
        if not isinstance(row, (list, tuple)) or len(row) != 2 or any(
                isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x) for x in row):
            raise ValueError(f"{where}[{i}] = {row!r} is invalid: must be [wavelength_nm, value], two finite numbers")
        table.append((float(row[0]), float(row[1])))
    nm = np.array([r[0] for r in table])
    values = np.array([r[1] for r in table])
    for i in range(1, len(nm)):
        if not nm[i] > nm[i - 1]:
            raise ValueError(f"{where}[{i}][0] = {table[i][0]!r} is out of range: wavelengths must increase "
                             f"(previous {table[i - 1][0]!r} nm)")
    if nm[0] < GRID_NM[0] or nm[-1] > GRID_NM[-1]:
        i = 0 if nm[0] < GRID_NM[0] else len(nm) - 1
        raise ValueError(f"{where}[{i}][0] = {table[i][0]!r} is out of range: wavelengths must be in "
                         f"{GRID_NM[0]:g}-{GRID_NM[-1]:g} nm")
    for i, v in enumerate(values):
        if v < 0 or (maximum is not None and v > maximum):
            rng = f"in [0, {maximum:g}]" if maximum is not None else ">= 0"
            raise ValueError(f"{where}[{i}][1] = {table[i][1]!r} is out of range: must be {rng}")
    return _frozen("table", np.interp(GRID_NM, nm, values))

def piecewise_linear_integral(*tables, weight_power: int = 0) -> float:
    """``int prod_i f_i(lambda) lambda^p dlambda`` of piecewise-linear functions, exactly for up to three
    factors (degree <= 3 between breakpoints: Simpson's rule is exact there).

    Each table is ``(x, y)`` with increasing ``x``, linear between samples and zero outside them; ``p`` is
    ``weight_power`` (0 or 1). The integral runs over the union of all breakpoints inside the common range.

    Examples
    --------
    >>> round(piecewise_linear_integral(([0.0, 2.0], [1.0, 1.0]), ([0.0, 2.0], [0.0, 2.0]), weight_power=1), 12)
    2.666666666667
    """
    if len(tables) + weight_power > 3:
        raise ValueError(f"piecewise_linear_integral: {len(tables)} tables with weight_power = {weight_power} "
                         "exceed degree 3 (Simpson's rule is exact only up to it)")
    lo = max(float(np.asarray(x)[0]) for x, _ in tables)
    hi = min(float(np.asarray(x)[-1]) for x, _ in tables)
    if hi <= lo:
        return 0.0
    grid = np.unique(np.concatenate([np.asarray(x, float) for x, _ in tables] + [[lo, hi]]))
    grid = grid[(grid >= lo) & (grid <= hi)]
    mid = 0.5 * (grid[1:] + grid[:-1])

    def product(points):
        out = points ** weight_power
        for x, y in tables:
            out = out * np.interp(points, np.asarray(x, float), np.asarray(y, float))
        return out

    a, m, b = product(grid[:-1]), product(mid), product(grid[1:])
    return float(np.sum(np.diff(grid) * (a + 4 * m + b) / 6))


def integral(*spectra, weight=None) -> float:
    """``int prod f_i(l) [w(l)] dl`` over the grid for spectra linear between the nodes (exact: Simpson's rule
    on each 1 nm step for the product of up to three linear factors). ``spectra`` are :class:`Spectrum` or
    (471,) arrays on :data:`GRID_NM`; ``weight`` another such array."""
    tables = [(GRID_NM, np.asarray(s.values if isinstance(s, Spectrum) else s, float)) for s in spectra]
    if weight is not None:
        tables.append((GRID_NM, np.asarray(weight, float)))
    return piecewise_linear_integral(*tables)


@functools.lru_cache(maxsize=1)
def _cmfs() -> np.ndarray:
    colour = _lazy.colour()
    cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"].copy().align(_shape())
    values = np.ascontiguousarray(cmfs.values, dtype=np.float64)
    values.flags.writeable = False
    return values


def cmfs() -> np.ndarray:
    """CIE 1931 2-degree ``x_bar, y_bar, z_bar`` on the grid, (471, 3) (colour-science's table, 1 nm), read-only."""
    return _cmfs()


def y_bar() -> np.ndarray:
    """CIE 1931 2-degree ``y_bar`` on the grid (colour-science's table, 1 nm)."""
    return _cmfs()[:, 1]


def photometric_scale(spectrum: Spectrum) -> float:
    """``int y_bar / int S y_bar``: a spectrum ``X S`` times this has photometric value ``X`` (module docstring).

    Examples
    --------
    >>> round(photometric_scale(illuminant("E")), 12)
    1.0
    >>> d65 = illuminant("D65")
    >>> round(integral(d65.values * 250 * photometric_scale(d65), y_bar()) / integral(y_bar()), 9)   # 250 lux
    250.0
    """
    denominator = integral(spectrum, y_bar())
    if not denominator > 0:
        raise ValueError(f"spectrum {spectrum.name!r} has no luminous power (int S y_bar = 0): it cannot carry a "
                         "luminance or illuminance")
    return integral(y_bar()) / denominator


def watts_per_unit(quantity: str = "illuminance") -> float:
    """W m^-2 nm^-1 (or per sr) of one renderer unit of a spectrum: ``1 / (K_m int y_bar)`` in ``illuminance``
    scenes (``K_m`` = :data:`imageform.optics.photometry.MAX_LUMINOUS_EFFICACY`)."""
    if quantity != "illuminance":
        raise ValueError(f"render.quantity = {quantity!r} is invalid with spectra and colour sensors: they need "
                         "\"illuminance\" (photometric inputs with their spectral shapes)")

    return 1.0 / (MAX_LUMINOUS_EFFICACY * integral(y_bar()))


def reflectance_xyz(reflectance: Spectrum, white: str) -> np.ndarray:
    """XYZ of ``rho W`` over the white's Y (a perfect reflector has Y = 1)."""
    w = illuminant(white)
    cmfs = _cmfs()
    norm = integral(w, cmfs[:, 1])
    return np.array([integral(reflectance, w, cmfs[:, k]) for k in range(3)]) / norm


def white_xyz(white: str) -> np.ndarray:
    """XYZ of an illuminant itself (a perfect reflector under it) with Y = 1, integrated on the grid.

    Examples
    --------
    >>> np.round(white_xyz("D65"), 4).tolist()          # CIE 15:2004 table T.3: 95.04, 100, 108.88
    [0.9505, 1.0, 1.0888]
    """
    return reflectance_xyz(_frozen("perfect reflector", np.ones_like(GRID_NM)), white)


def bradford(xyz, source_white, target_white) -> np.ndarray:
    """XYZ (rows ``(..., 3)``) seen under ``source_white`` adapted to ``target_white`` (XYZ of the two whites,
    any common scale): von Kries scaling of Bradford's cone responses (Lam 1985), colour-science's
    ``chromatic_adaptation_VonKries(..., transform="Bradford")``. The one Bradford adaptation of imageform.

    Examples
    --------
    >>> np.round(bradford([0.9505, 1.0, 1.089], [0.9505, 1.0, 1.089], [1.0985, 1.0, 0.3558]), 4).tolist()
    [1.0985, 1.0, 0.3558]
    """
    colour = _lazy.colour()
    return np.asarray(colour.adaptation.chromatic_adaptation_VonKries(
        np.asarray(xyz, float), np.asarray(source_white, float), np.asarray(target_white, float),
        transform="Bradford"), float)


SRGB_PRIMARIES_XY = ((0.64, 0.33), (0.30, 0.60), (0.15, 0.06))
"""CIE 1931 xy of the sRGB (ITU-R BT.709) red, green and blue primaries (IEC 61966-2-1)."""
SRGB_WHITE_XY = (0.3127, 0.3290)
"""CIE 1931 xy of the sRGB white (D65 as IEC 61966-2-1 and ITU-R BT.709 round it)."""


def normalised_primary_matrix(primaries_xy, white_xy) -> np.ndarray:
    """The 3x3 matrix ``M`` with ``XYZ = M RGB`` for primaries and a white given by their xy (SMPTE RP 177).

    Each primary's XYZ column ``(x/y, 1, (1-x-y)/y)`` is scaled so that RGB = (1, 1, 1) gives the white's XYZ
    at Y = 1.

    Examples
    --------
    >>> np.round(normalised_primary_matrix(SRGB_PRIMARIES_XY, SRGB_WHITE_XY)[1], 4).tolist()
    [0.2126, 0.7152, 0.0722]
    """
    def xyz(xy):
        x, y = xy
        return np.array([x / y, 1.0, (1.0 - x - y) / y])

    columns = np.stack([xyz(p) for p in primaries_xy], axis=1)
    return columns * np.linalg.solve(columns, xyz(white_xy))[None, :]


XYZ_FROM_LINEAR_SRGB = normalised_primary_matrix(SRGB_PRIMARIES_XY, SRGB_WHITE_XY)
"""Linear sRGB (Rec. 709 primaries, D65 white) to CIE XYZ, no chromatic adaptation; its row 1 is the
luminance ``Y = 0.2126 R + 0.7152 G + 0.0722 B``."""
XYZ_FROM_LINEAR_SRGB.flags.writeable = False
LINEAR_SRGB_FROM_XYZ = np.linalg.inv(XYZ_FROM_LINEAR_SRGB)
"""CIE XYZ to linear sRGB (the inverse of :data:`XYZ_FROM_LINEAR_SRGB`)."""
LINEAR_SRGB_FROM_XYZ.flags.writeable = False


def xyz_from_linear_srgb(rgb) -> np.ndarray:
    """CIE XYZ of linear sRGB values (last axis R, G, B), D65 white, no adaptation."""
    return np.asarray(rgb, float) @ XYZ_FROM_LINEAR_SRGB.T


def linear_srgb_from_xyz(xyz) -> np.ndarray:
    """Linear sRGB of CIE XYZ values (last axis X, Y, Z), the inverse of :func:`xyz_from_linear_srgb`."""
    return np.asarray(xyz, float) @ LINEAR_SRGB_FROM_XYZ.T


def luminance_from_linear_srgb(rgb) -> np.ndarray:
    """Relative luminance Y of linear sRGB values (last axis R, G, B): row 1 of :data:`XYZ_FROM_LINEAR_SRGB`."""
    return np.asarray(rgb) @ XYZ_FROM_LINEAR_SRGB[1]


def _xyz_to_srgb(xyz: np.ndarray, white: str) -> np.ndarray:
    d65_xyz = white_xyz(CHART_WHITE)
    adapted = bradford(xyz, white_xyz(white), d65_xyz)
    # the white of D65 as integrated here maps to (1, 1, 1): the matrix is derived for this white point
    matrix = normalised_primary_matrix(SRGB_PRIMARIES_XY, d65_xyz[:2] / np.sum(d65_xyz))
    return np.linalg.solve(matrix, adapted)


def reflectance_rgb(reflectance: Spectrum, white: str) -> np.ndarray:
    """Linear sRGB of a reflectance under the scene's white, adapted to D65 (white paper: (1, 1, 1)).

    Examples
    --------
    >>> np.round(reflectance_rgb(tabulated([[360, 1.0], [830, 1.0]], "x"), "A"), 9).tolist()
    [1.0, 1.0, 1.0]
    """
    return _xyz_to_srgb(reflectance_xyz(reflectance, white), white)


def light_rgb(spectrum: Spectrum, white: str) -> np.ndarray:
    """Linear sRGB of a light's spectrum at Y = 1 as the scene's white sees it (the white itself: (1, 1, 1))."""
    cmfs = _cmfs()
    xyz = np.array([integral(spectrum, cmfs[:, k]) for k in range(3)])
    return _xyz_to_srgb(xyz / xyz[1], white)


def luminance_factor(reflectance: Spectrum, white: str) -> float:
    """Y of a reflectance under the scene's white (the mono variants' reflectance).

    Examples
    --------
    >>> round(luminance_factor(tabulated([[400, 0.5], [700, 0.5]], "x"), "D65"), 12)
    0.5
    """
    return float(reflectance_xyz(reflectance, white)[1])
