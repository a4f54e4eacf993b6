"""
Scene files: strict validation and resolution to SI
===================================================

:func:`load_scene` reads a TOML scene file (or a dict with the same keys),
validates every key and returns a resolved :class:`Scene` in SI units. The
rules are those of the contract (``docs/scene-format.md``):

- an unknown key is an error that lists the allowed keys;
- a missing required key, a wrong type, an out-of-range value or two
  mutually exclusive keys (``aperture_diameter`` / ``f_number``,
  ``image_distance`` / ``focus_distance``, ``luminance`` / ``reflectance`` /
  ``pattern``) is a one-line ``SceneError`` naming the key, its value and
  what is valid.

Lengths are millimetres and angles degrees in the file, metres and radians in
the resolved scene. Each table's model is a Struct of :mod:`imageform.tables`, declared where the table
is resolved: :class:`SceneTable` and :class:`RenderTable` here, the cameras in
:mod:`~imageform.scene.camera_table`, objects and lights in :mod:`~imageform.scene.objects`, ``[sensor]``
in :mod:`imageform.sensor.model`, ``[isp]`` in :mod:`imageform.isp.settings`, ``[mitsuba]`` in
:mod:`~imageform.scene.mitsuba_file`. This module is the loader: it reads the file, decodes each table
and checks the rules between tables.
"""

import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Literal

import msgspec

from ..inputs import input_path
from ..isp.settings import IspSettings, isp_from_table
from ..jsonio import json_text
from ..optics import photometry
from ..sensor.model import Sensor, spectral_sensitivity_file
from ..tables import Table, decode, defaults, fmt, integer, text
from ..units import MM
from .camera_table import CAMERA_KEYS, CameraSpec, camera_from_table
from .errors import SceneError
from .mitsuba_file import MitsubaFile, read_mitsuba_table
from .objects import (
    LIGHT_TYPES,
    MAX_CHECKER_SQUARES,
    OBJECT_TYPES,
    PATTERN_TYPES,
    TEXTURE_FILTERS,
    LightSpec,
    ObjectSpec,
    light_from_table,
    object_from_table,
)

__all__ = ["SceneError", "Scene", "RenderSettings", "CameraSpec", "ObjectSpec", "LightSpec", "load_scene",
           "OBJECT_TYPES", "LIGHT_TYPES", "PATTERN_TYPES", "TEXTURE_FILTERS", "QUANTITIES", "CAMERA_KEYS",
           "camera_from_table", "MAX_SPP", "MAX_CHECKER_SQUARES", "RenderTable", "SceneTable", "INTEGRATORS",
           "SAMPLERS"]

QUANTITIES = ("illuminance", "irradiance")
INTEGRATORS = ("auto", "path", "ptracer", "direct", "volpath")
SAMPLERS = ("multijitter", "independent", "stratified", "orthogonal", "ldsampler")
MAX_SPP = 1 << 24
"""Samples per pixel at most (16.8 M: a day of rendering for a 1-megapixel film at 25 M samples/s)."""


# ---------------------------------------------------------------------------------------------- the tables
class RenderTable(Table):
    """``[render]``: samples, seed, Mitsuba variant and integrator, the unit system and the white."""

    spp: integer(ge=1, le=MAX_SPP) = 256
    seed: integer(ge=0, le=2**31 - 1) = 0
    variant: text('"auto" or a Mitsuba variant name') = "auto"
    integrator: text(f"one of {', '.join(INTEGRATORS)} or another Mitsuba integrator name") = "auto"
    max_depth: integer(ge=-1) = 3
    quantity: Literal[QUANTITIES] = "illuminance"
    sampler: Literal[SAMPLERS] = "multijitter"
    deterministic: bool = True
    white: text('an illuminant name ("E", "D65", "A", or any colour-science illuminant)') = "E"
    batches: integer(ge=1, le=64) = 1


def _array_of(name):
    return Annotated[list, msgspec.Meta(extra={"must": f"an array of tables ([[{name}]])"})]


class SceneTable(Table):
    """A scene file's top level: its tables, each decoded by its own model."""

    camera: dict
    render: dict = {}
    objects: _array_of("objects") = []
    lights: _array_of("lights") = []
    sensor: dict | None = None
    mitsuba: dict | None = None
    isp: dict | None = None


_RENDER = defaults(RenderTable)


@dataclass(frozen=True)
class RenderSettings:
    """The resolved ``[render]`` table (:class:`RenderTable`'s keys and defaults)."""

    spp: int = _RENDER["spp"]
    seed: int = _RENDER["seed"]
    variant: str = _RENDER["variant"]
    integrator: str = _RENDER["integrator"]
    max_depth: int = _RENDER["max_depth"]
    quantity: str = _RENDER["quantity"]
    sampler: str = _RENDER["sampler"]
    deterministic: bool = _RENDER["deterministic"]
    white: str = _RENDER["white"]
    batches: int = _RENDER["batches"]


@dataclass(frozen=True)
class Scene:
    """A resolved scene (SI). ``source`` is the scene file text (or the dict's TOML-like repr)."""

    render: RenderSettings
    camera: CameraSpec
    objects: tuple[ObjectSpec, ...]
    lights: tuple[LightSpec, ...]
    name: str = "scene"
    source: str = ""
    raw: dict = field(default_factory=dict, repr=False)
    sensor: Sensor | None = None
    input_files: tuple[Path, ...] = ()
    """Every file the scene reads (the scene file, a prescription, pattern pictures): never an output."""
    mitsuba: MitsubaFile | None = None
    """The ``[mitsuba]`` table, or ``None``."""
    isp: IspSettings | None = None
    """The ``[isp]`` table, or ``None``."""
    folder: Path | None = None
    """The folder the scene's relative paths are resolved against (:func:`input_path`): the scene file's, or
    ``None`` for a dict scene (the working folder)."""

    @property
    def units(self) -> str:
        return "lux" if self.render.quantity == "illuminance" else "W/m^2"


# ---------------------------------------------------------------------------------------------- tables
def _render(table) -> RenderSettings:
    settings = decode(table, RenderTable, "render", error=SceneError)
    if settings.white != "E":
        try:
            photometry.spectral_distribution(settings.white)
        except ValueError as error:
            raise SceneError(f"render.white = {settings.white!r} is invalid: {error}") from None
    return RenderSettings(**msgspec.structs.asdict(settings))


# ---------------------------------------------------------------------------------------------- entry point
def _plain(value):
    """A dict scene with tuples, numpy arrays and numpy scalars turned into lists and Python numbers."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    tolist = getattr(value, "tolist", None)   # numpy arrays and scalars
    if callable(tolist) and type(value).__module__ == "numpy":
        return _plain(tolist())
    return value


def _resolve_image_paths(specs, base_folder):
    """Image pattern paths relative to the scene file's folder (or the working folder for a dict scene);
    the file must be an image that can be decoded."""
    for index, spec in enumerate(specs):
        pattern = spec.pattern
        if pattern is None or pattern["type"] != "image":
            continue
        where = f"objects[{index}].pattern.path"
        path = input_path(pattern["path"], base_folder)
        if not path.is_file():
            raise SceneError(f"{where} = {pattern['path']!r} is invalid: {str(path)!r} is not a file")
        try:
            import matplotlib.image

            matplotlib.image.imread(path)
        except Exception as error:  # noqa: BLE001 - any decoder error is the user's file
            raise SceneError(f"{where} = {pattern['path']!r} is invalid: {str(path)!r} is not an image that "
                             f"can be read ({type(error).__name__})") from None
        pattern["path"] = str(path)


def _check_checker_size(specs):
    for index, spec in enumerate(specs):
        if spec.pattern is None or spec.pattern["type"] != "checker" or spec.size is None:
            continue
        period = spec.pattern["period"]
        squares = (spec.size[0] / period + 1) * (spec.size[1] / period + 1)
        if squares > MAX_CHECKER_SQUARES:
            smallest = ((spec.size[0] * spec.size[1]) / MAX_CHECKER_SQUARES) ** 0.5 / MM
            raise SceneError(f"objects[{index}].pattern.period = {period / MM:g} is out of range: the checker "
                             f"would have {squares:.3g} squares on this object; at most {MAX_CHECKER_SQUARES} "
                             f"(period >= {smallest:.3g} mm here)")


def _check_spectral_quantity(settings, objects, lights, sensor):
    """Spectral inputs and colour sensors are photometric: they need ``render.quantity = "illuminance"``."""
    if settings.quantity == "illuminance":
        return
    for i, o in enumerate(objects):
        if o.type == "colorchecker" or o.reflectance_spectrum is not None or o.luminance_spectrum is not None:
            raise SceneError(f"objects[{i}]: spectral surfaces need render.quantity = \"illuminance\" (got "
                             f"{settings.quantity!r}): their spectra are scaled photometrically")
    for i, light in enumerate(lights):
        if "spectrum" in light:
            raise SceneError(f"lights[{i}].spectrum = {fmt(light['spectrum'])} needs render.quantity = "
                             f"\"illuminance\" (got {settings.quantity!r}): a spectral shape is scaled photometrically")
    if sensor is not None and sensor.sensitivity is not None:
        raise SceneError(f"sensor.spectral_sensitivity needs render.quantity = \"illuminance\" (got "
                         f"{settings.quantity!r}): the film's spectral irradiance is derived from photometric inputs")


def _dumps(data) -> str:
    """A readable rendering of a dict scene for the EXR header: strict JSON (:mod:`imageform.jsonio`)."""
    return json_text(data, indent=1).rstrip("\n")


def load_scene(source, *, name: str | None = None) -> Scene:
    """Load and validate a scene from a TOML file path or a dict with the same keys.

    Raises
    ------
    SceneError
        One line naming the key, its value and what is valid.
    """
    base_folder = None
    if isinstance(source, dict):
        data, text, scene_name = _plain(source), _dumps(_plain(source)), name or "scene"
    else:
        if not isinstance(source, (str, Path)):
            raise SceneError(f"scene = {fmt(source)} is invalid: must be a file path or a dict")
        path = Path(source)
        if path.is_dir():
            raise SceneError(f"scene file {str(path)!r} is a directory: give a scene file (TOML)")
        if not path.exists():
            raise SceneError(f"scene file {str(path)!r} does not exist")
        if not path.is_file():
            raise SceneError(f"scene file {str(path)!r} is not a regular file")
        try:
            raw_bytes = path.read_bytes()
        except OSError as error:
            raise SceneError(f"scene file {str(path)!r} cannot be read: {error.strerror}") from None
        try:
            text = raw_bytes.decode("utf-8-sig")   # a UTF-8 byte-order mark is accepted
        except UnicodeDecodeError as error:
            raise SceneError(f"scene file {str(path)!r} is not UTF-8 text (byte {error.start})") from None
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as error:
            raise SceneError(f"{path}: not valid TOML: {error}") from None
        scene_name = name or path.stem
        base_folder = path.resolve().parent
    decode(data, SceneTable, "scene", error=SceneError)
    settings = _render(data.get("render", {}))
    sensor = None
    if "sensor" in data:
        try:
            sensor = Sensor.from_table(data["sensor"], white=settings.white, base_folder=base_folder)
        except ValueError as error:
            raise SceneError(str(error)) from None
    camera = camera_from_table(data["camera"], base_folder)
    objects, lights = data.get("objects", []), data.get("lights", [])
    object_specs = tuple(object_from_table(o, i, settings.white, base_folder) for i, o in enumerate(objects))
    _check_checker_size(object_specs)
    _resolve_image_paths(object_specs, base_folder)
    light_specs = tuple(light_from_table(x, i, settings.white) for i, x in enumerate(lights))
    _check_spectral_quantity(settings, object_specs, lights, sensor)
    mitsuba_file = None
    if "mitsuba" in data:                      # a Mitsuba 3 XML scene (scene/mitsuba_file.py)
        mitsuba_file = read_mitsuba_table(data["mitsuba"], base_folder)
        if mitsuba_file.environment and any(light.type == "uniform" for light in light_specs):
            raise SceneError("lights: a uniform light is invalid beside the environment emitter of "
                             f"mitsuba.file = {data['mitsuba']['file']!r}: a scene has at most one")
    if not object_specs and mitsuba_file is None:
        raise SceneError("objects is empty: a scene needs at least one [[objects]] entry (or a [mitsuba] file)")
    inputs = [] if isinstance(source, dict) else [Path(source)]
    label = camera.table.get("prescription")
    if camera.table["type"] == "lens" and label != "inline":
        inputs.append(input_path(label, base_folder))
    if sensor is not None and sensor.sensitivity is not None:      # a colour sensor's CSV (a camera name: none)
        csv = spectral_sensitivity_file(data["sensor"]["spectral_sensitivity"], base_folder)
        inputs += [csv] if csv is not None else []
    inputs += [Path(o.pattern["path"]) for o in object_specs if o.pattern is not None and o.pattern["type"] == "image"]
    inputs += [Path(o.mesh.path) for o in object_specs if o.mesh is not None]
    if mitsuba_file is not None:
        inputs += [mitsuba_file.path, *mitsuba_file.referenced]
    isp = None
    if "isp" in data:                          # the image processing (imageform.isp reads its own table)
        try:
            isp = isp_from_table(data["isp"], base_folder)
        except ValueError as error:
            raise SceneError(str(error)) from None
        inputs += [isp.ccm] if isp.ccm_file is not None else []
    return Scene(render=settings, camera=camera, objects=object_specs, lights=light_specs, name=scene_name,
                 source=text, raw=data, sensor=sensor, input_files=tuple(inputs), mitsuba=mitsuba_file, isp=isp,
                 folder=base_folder)
