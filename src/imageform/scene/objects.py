"""
The ``[[objects]]`` and ``[[lights]]`` tables: their models, validated and resolved to SI
========================================================================================

Each object ``type`` and light ``type`` has its Struct (:data:`OBJECT_TABLES`, :data:`LIGHT_TABLES`)
and each pattern type its own (:data:`PATTERN_TABLES`), in the file's units (mm, degrees, cd/m²,
lux, cd); :func:`object_from_table` and :func:`light_from_table` decode one entry and resolve it
(:class:`ObjectSpec`, :class:`LightSpec`, SI). The rules between keys (exactly one surface
description, ``emissive`` only with a pattern, a normal not parallel to ``up``, a grid's line
narrower than its period) are the explicit checks here.
"""

import math
from dataclasses import dataclass
from typing import Literal

from .. import spectra
from ..inputs import input_path
from ..tables import Table, choice, decode, exclusive, fmt, integer, number, text, vector
from ..units import MM
from .errors import SceneError
from .mesh import MeshSpec, inspect_mesh

__all__ = ["ObjectSpec", "LightSpec", "object_from_table", "light_from_table", "OBJECT_TYPES", "LIGHT_TYPES",
           "PATTERN_TYPES", "TEXTURE_FILTERS", "OBJECT_TABLES", "LIGHT_TABLES", "PATTERN_TABLES",
           "SpectralLuminanceTable", "MAX_CHECKER_SQUARES"]

OBJECT_TYPES = ("plane", "disk", "sphere", "box", "point", "mesh", "colorchecker")
LIGHT_TYPES = ("uniform", "directional", "point")
PATTERN_TYPES = ("checker", "slanted_edge", "siemens_star", "grid", "dots", "image")
TEXTURE_FILTERS = ("nearest", "bilinear")
"""Texel lookup of the texture patterns: ``nearest`` (edges exact to half a texel) or ``bilinear`` (a continuous
texture, whose derivatives automatic differentiation gets exactly: :mod:`imageform.scene.gradient`)."""
MAX_CHECKER_SQUARES = 250_000
"""Checkers are exact geometry (two triangles per square): at most this many squares on one object."""


# ---------------------------------------------------------------------------------------------- patterns
class _Pattern(Table):
    type: Literal[PATTERN_TYPES]
    low: number(ge=0) = 0.1
    high: number(ge=0) = 0.9


class _Filtered(_Pattern):
    filter: Literal[TEXTURE_FILTERS] = "nearest"


class CheckerTable(_Pattern):
    period: number("mm", gt=0)


class SlantedEdgeTable(_Pattern):
    angle: number("degrees", ge=-45, le=45) = 5.0


class SiemensStarTable(_Filtered):
    spokes: integer(ge=2) = 36


class GridTable(_Filtered):
    period: number("mm", gt=0)
    line_width: number("mm", gt=0)


class DotsTable(_Filtered):
    period: number("mm", gt=0)
    dot_radius: number("mm", gt=0)


class ImagePatternTable(_Filtered):
    path: text("a file path")


PATTERN_TABLES = {"checker": CheckerTable, "slanted_edge": SlantedEdgeTable, "siemens_star": SiemensStarTable,
                  "grid": GridTable, "dots": DotsTable, "image": ImagePatternTable}


# ---------------------------------------------------------------------------------------------- objects
class SpectralLuminanceTable(Table):
    """``luminance = { value, spectrum }``: cd/m² with the shape of a named illuminant."""

    value: number("cd/m^2", ge=0)
    spectrum: str


_DIRECTION = vector(3, "direction")


class _Object(Table):
    type: Literal[OBJECT_TYPES]
    center: vector(3, "mm")


class _Surface(_Object):
    """Exactly one of ``luminance``, ``reflectance`` (a number or a spectrum) or ``pattern``."""

    luminance: number(ge=0) | SpectralLuminanceTable | None = None
    reflectance: number(ge=0, le=1) | dict | None = None     # dict: { colorchecker } or { spectrum } (spectra)
    pattern: dict | None = None                               # decoded by its type (PATTERN_TABLES)
    emissive: bool = False


class PlaneTable(_Surface):
    size: vector(2, "mm")
    normal: _DIRECTION = (0.0, 0.0, -1.0)
    up: _DIRECTION = (0.0, 1.0, 0.0)


class BoxTable(PlaneTable):
    size: vector(3, "mm")


class DiskTable(_Surface):
    radius: number("mm", gt=0)
    normal: _DIRECTION = (0.0, 0.0, -1.0)


class SphereTable(_Surface):
    radius: number("mm", gt=0)


class PointTable(_Object):
    radius: number("mm", gt=0)
    luminance: number(ge=0) | SpectralLuminanceTable | None = None


class MeshTable(_Surface):
    path: text("a file path (PLY, OBJ or STL)")
    unit: number("mm per unit of the mesh file", gt=0) = 1.0
    rotate: vector(3, "degrees") = (0.0, 0.0, 0.0)
    shading: Literal["flat", "smooth"] | None = None
    """None: ``"smooth"`` for a PLY or OBJ file with vertex normals, else ``"flat"``."""


class ColorCheckerTable(_Object):
    size: vector(2, "mm")
    normal: _DIRECTION = (0.0, 0.0, -1.0)
    up: _DIRECTION = (0.0, 1.0, 0.0)


OBJECT_TABLES = {"plane": PlaneTable, "disk": DiskTable, "sphere": SphereTable, "box": BoxTable,
                 "point": PointTable, "mesh": MeshTable, "colorchecker": ColorCheckerTable}


# ---------------------------------------------------------------------------------------------- lights
class _Light(Table):
    type: Literal[LIGHT_TYPES]
    spectrum: str | None = None                 # an illuminant name; default: render.white


class UniformLightTable(_Light):
    illuminance: number("lux", ge=0)


class DirectionalLightTable(_Light):
    illuminance: number("lux", ge=0)
    direction: _DIRECTION


class PointLightTable(_Light):
    intensity: number("cd", ge=0)
    position: vector(3, "mm")


LIGHT_TABLES = {"uniform": UniformLightTable, "directional": DirectionalLightTable, "point": PointLightTable}


# ---------------------------------------------------------------------------------------------- resolved
@dataclass(frozen=True)
class ObjectSpec:
    """One object (SI): geometry, frame, and exactly one surface description."""

    type: str
    center: tuple[float, float, float]
    size: tuple[float, ...] | None = None
    """Width and height (a box: three sizes)."""
    radius: float | None = None
    normal: tuple[float, float, float] = (0.0, 0.0, -1.0)
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    luminance: float | None = None
    reflectance: float | None = None
    pattern: dict | None = None
    emissive: bool = False
    mesh: MeshSpec | None = None
    """A ``mesh`` object's file, checked, and its placement."""
    reflectance_spectrum: dict | None = None
    """A spectral reflectance as given: ``{"colorchecker": NAME}`` or ``{"spectrum": [[nm, value], ...]}``
    (:mod:`imageform.spectra`); ``reflectance`` then holds its luminance factor Y under ``render.white``."""
    luminance_spectrum: str | None = None
    """The illuminant whose shape a self-luminous surface has (``luminance = { value, spectrum }``); None:
    ``render.white``."""


@dataclass(frozen=True)
class LightSpec:
    type: str
    illuminance: float | None = None
    intensity: float | None = None
    direction: tuple[float, float, float] | None = None
    position: tuple[float, float, float] | None = None
    spectrum: str = "E"
    """The light's spectral shape (an illuminant name; the file's default: ``render.white``)."""


def _unit(vector, name):
    norm = math.sqrt(sum(x * x for x in vector))
    if norm == 0:
        raise SceneError(f"{name} = {list(vector)!r} is invalid: must be a non-zero vector")
    return tuple(x / norm for x in vector)


def _frame(table, where, entry, *, up=True):
    normal = _unit(entry.normal, f"{where}.normal")
    if not up:
        return {"normal": normal}
    up_u = _unit(entry.up, f"{where}.up")
    if abs(sum(a * b for a, b in zip(normal, up_u, strict=True))) > 1 - 1e-9:
        raise SceneError(f"{where}.up = {list(table.get('up', [0, 1, 0]))!r} is invalid: must not be parallel to "
                         f"{where}.normal")
    return {"normal": normal, "up": up_u}


def _pattern(table, where):
    if not isinstance(table, dict):
        raise SceneError(f"{where} = {fmt(table)} is invalid: must be a table with a type")
    kind = choice(table, "type", where, PATTERN_TYPES, error=SceneError)
    p = decode(table, PATTERN_TABLES[kind], where, error=SceneError)
    out = {"type": kind, "low": p.low, "high": p.high}
    if kind in ("checker", "grid", "dots"):
        out["period"] = p.period * MM
    if kind == "grid":
        out["line_width"] = p.line_width * MM
        if out["line_width"] >= out["period"]:
            raise SceneError(f"{where}.line_width = {table['line_width']!r} is out of range: must be < period")
    if kind == "dots":
        out["dot_radius"] = p.dot_radius * MM
        if 2 * out["dot_radius"] >= out["period"]:
            raise SceneError(f"{where}.dot_radius = {table['dot_radius']!r} is out of range: must be < period / 2")
    if kind == "slanted_edge":
        out["angle"] = math.radians(p.angle)
    if kind == "siemens_star":
        out["spokes"] = p.spokes
    if isinstance(p, _Filtered):
        out["filter"] = p.filter
    if kind == "image":
        out["path"] = p.path
    return out


def _spectral_reflectance(value, where, white):
    """``reflectance = { colorchecker = NAME }`` or ``{ spectrum = [[nm, value], ...] }``: (descriptor, Y)."""
    name = f"{where}.reflectance"
    if len(value) != 1 or next(iter(value)) not in ("colorchecker", "spectrum"):
        raise SceneError(f"{name} = {fmt(value)} is invalid: must be a number in [0, 1], "
                         "{ colorchecker = NAME } or { spectrum = [[nm, value], ...] }")
    try:
        if "colorchecker" in value:
            patch = value["colorchecker"]
            if not isinstance(patch, str):
                raise ValueError(f"colorchecker = {fmt(patch)} is invalid: must be a patch name (e.g. \"dark skin\")")
            curve = spectra.colorchecker_patch(patch)
            descriptor = {"colorchecker": patch}
        else:
            curve = spectra.tabulated(value["spectrum"], "spectrum", maximum=1.0)
            descriptor = {"spectrum": [[float(a), float(b)] for a, b in value["spectrum"]]}
    except ValueError as error:
        raise SceneError(f"{name}.{error}") from None
    return descriptor, spectra.luminance_factor(curve, white)


def _illuminant(name, where):
    try:
        return spectra.check_illuminant(name, where)
    except ValueError as error:
        raise SceneError(str(error)) from None


def object_from_table(table, index, white="E", base_folder=None) -> ObjectSpec:
    """One ``[[objects]]`` entry (mm) as an :class:`ObjectSpec` (SI). A mesh's file, relative to ``base_folder``
    (the scene file's folder; ``None``: the working folder), is checked (:func:`~imageform.scene.mesh.inspect_mesh`)."""
    where = f"objects[{index}]"
    if not isinstance(table, dict):
        raise SceneError(f"{where} = {fmt(table)} is invalid: must be a table")
    kind = choice(table, "type", where, OBJECT_TYPES, error=SceneError)
    entry = decode(table, OBJECT_TABLES[kind], where, error=SceneError)
    spec = {"type": kind, "center": tuple(x * MM for x in entry.center)}
    if kind in ("plane", "box", "colorchecker"):
        if min(entry.size) <= 0:
            which = "all three sizes" if kind == "box" else "width and height"
            raise SceneError(f"{where}.size = {list(entry.size)!r} is out of range: {which} must be > 0 mm")
        spec["size"] = tuple(x * MM for x in entry.size)
    if kind == "colorchecker":
        return ObjectSpec(**spec, **_frame(table, where, entry))
    if kind in ("disk", "sphere", "point"):
        spec["radius"] = entry.radius * MM
    if kind in ("plane", "box"):
        spec |= _frame(table, where, entry)
    elif kind == "disk":
        spec |= _frame(table, where, entry, up=False)
    which = exclusive(table, where, ("luminance", "reflectance", "pattern"), error=SceneError)
    if which == "luminance" and isinstance(entry.luminance, SpectralLuminanceTable):
        spec["luminance"] = entry.luminance.value
        spec["luminance_spectrum"] = _illuminant(entry.luminance.spectrum, f"{where}.luminance.spectrum")
    elif which == "luminance":
        spec["luminance"] = entry.luminance
    elif which == "reflectance" and isinstance(entry.reflectance, dict):
        spec["reflectance_spectrum"], spec["reflectance"] = _spectral_reflectance(entry.reflectance, where, white)
    elif which == "reflectance":
        spec["reflectance"] = entry.reflectance
    else:
        spec["pattern"] = _pattern(table["pattern"], f"{where}.pattern")
        spec["emissive"] = bool(entry.emissive)
        if not spec["emissive"] and spec["pattern"]["high"] > 1:
            raise SceneError(f"{where}.pattern.high = {spec['pattern']['high']!r} is out of range: a reflectance "
                             "must be <= 1 (set emissive = true for a luminance pattern)")
    if which != "pattern" and "emissive" in table:
        raise SceneError(f"{where}.emissive is only valid with pattern")
    if kind == "mesh" and which == "pattern" and spec["pattern"]["type"] != "image":
        raise SceneError(f"{where}.pattern.type = {fmt(spec['pattern']['type'])} is invalid on a mesh: must be "
                         "\"image\" (it uses the mesh's texture coordinates)")
    if kind == "mesh":
        spec["mesh"] = inspect_mesh(entry.path, input_path(entry.path, base_folder), where, entry.unit * MM,
                                    tuple(math.radians(a) for a in entry.rotate), entry.shading)
        if which == "pattern" and not spec["mesh"].has_texcoords:
            raise SceneError(f"{where}.pattern = {{ type = \"image\" }} is invalid here: {entry.path!r} has no "
                             "texture coordinates")
    return ObjectSpec(**spec)


def light_from_table(table, index, white="E") -> LightSpec:
    """One ``[[lights]]`` entry (lux, cd, mm) as a :class:`LightSpec` (SI); its spectrum defaults to ``white``."""
    where = f"lights[{index}]"
    if not isinstance(table, dict):
        raise SceneError(f"{where} = {fmt(table)} is invalid: must be a table")
    kind = choice(table, "type", where, LIGHT_TYPES, error=SceneError)
    if "spectrum" in table:
        spectrum = _illuminant(table["spectrum"], f"{where}.spectrum")
    else:
        spectrum = white
    light = decode(table, LIGHT_TABLES[kind], where, error=SceneError)
    if kind == "uniform":
        return LightSpec(kind, illuminance=light.illuminance, spectrum=spectrum)
    if kind == "directional":
        return LightSpec(kind, illuminance=light.illuminance, direction=_unit(light.direction, f"{where}.direction"),
                         spectrum=spectrum)
    return LightSpec(kind, intensity=light.intensity, position=tuple(x * MM for x in light.position),
                     spectrum=spectrum)
