"""
Mitsuba 3 scene files in a scene: the ``[mitsuba]`` table
=========================================================

``[mitsuba] file/unit/parameters`` puts the shapes, BSDFs, textures, media and
emitters of a Mitsuba 3 XML scene in front of imageform's camera. Mitsuba's own
parser reads the file (``mitsuba.parser.parse_file``, with the table's
``parameters`` for the file's ``$name`` defaults); before Mitsuba builds
anything, this module

- drops the file's sensors (with their films and samplers) and its
  integrators: the scene file's ``[camera]`` and ``[render]`` rule (one
  warning line names what was dropped);
- scales the file into imageform's world: ``unit`` is mm per unit of the file,
  so every length is multiplied by ``s = unit`` mm. A shape's ``to_world``
  becomes ``S(s) to_world`` (spheres, cylinders and meshes alike; a
  ``shapegroup``'s members are scaled through their ``instance``); point-like emitters (``point``,
  ``spot``, ``projector``) have their position scaled but not their frame;
  environment and directional emitters are left as they are; a medium's
  extinction is per unit length of the file, so its ``scale`` is divided by
  ``s`` (in 1/m), and a volume grid's ``to_world`` is scaled.

Emitter values are not changed: Mitsuba's quantities are radiance (per unit
area and solid angle: an area light's radiance, an ``envmap``'s, a
``constant``'s), irradiance (``directional``) and intensity (``point``,
``spot``: per solid angle, no area), none of which depends on the length unit
once the geometry is in metres. They are read, like imageform's own
``luminance`` and ``illuminance`` keys, in the units of ``render.quantity``: a
radiance of 1 is 1 cd/m² in an ``"illuminance"`` scene (an RGB value by its
Rec. 709 luminance), 1 W·m⁻²·sr⁻¹ in an ``"irradiance"`` scene; a point light's
intensity is in cd (W/sr), so the illuminance it gives falls as ``I / d²``
with ``d`` in metres after scaling.

Checks before anything renders, each one line: an XML error names the file and
line (Mitsuba's parser gives them); a plugin Mitsuba does not know is named
with its place; a file the XML references (``filename`` of a mesh, texture,
envmap or volume) that does not exist is named with its full path; a
``parameters`` entry the file does not declare is refused.

References
----------
Mitsuba 3 documentation, "Scene format" and the plugin reference (the
``to_world`` of shapes and emitters, ``homogeneous.scale``);
``mitsuba.parser`` (Mitsuba 3.7 and later).
"""

from __future__ import annotations

import hashlib
import math
import re
import warnings
from dataclasses import dataclass
from pathlib import Path

from ..tables import Table, decode, number, text
from ..units import MAX_SCENE_LENGTH, MIN_SCENE_LENGTH, MM
from .errors import SceneError, SceneWarning

__all__ = ["MitsubaFile", "MitsubaTable", "read_mitsuba_table", "mitsuba_entries", "content_digest",
           "ENVIRONMENT_EMITTERS"]

ENVIRONMENT_EMITTERS = ("constant", "envmap")
"""Emitters at infinity: a scene holds at most one (a ``uniform`` light is one)."""

POINT_LIKE_EMITTERS = ("point", "spot", "projector")
"""Emitters with a position and no extent: their position scales, their frame does not."""

UNSCALED_EMITTERS = ("constant", "envmap", "directional")


@dataclass(frozen=True)
class MitsubaFile:
    """A validated ``[mitsuba]`` table.

    Attributes
    ----------
    path : Path
        The XML file, absolute.
    unit : float
        Millimetres per unit of the file, as in the table.
    parameters : tuple
        ``(name, value)`` pairs for the file's ``$name`` defaults, values as strings.
    referenced : tuple
        Absolute paths of the files the XML reads (includes, meshes, textures).
    dropped : tuple
        What is dropped: ``"sensor 'perspective' (room.xml line 4)"``, ...
    environment : bool
        Whether the file has an environment emitter (``constant``, ``envmap``).
    """

    path: Path
    unit: float
    parameters: tuple = ()
    referenced: tuple = ()
    dropped: tuple = ()
    environment: bool = False

    @property
    def scale(self) -> float:
        """Metres per unit of the file.

        Examples
        --------
        >>> MitsubaFile(Path("room.xml"), unit=1000).scale    # a file in metres
        1.0
        """
        return self.unit * 1e-3


def _error(message):
    return SceneError(message)


class MitsubaTable(Table):
    """``[mitsuba]``: the XML file (relative to the scene file's folder), its unit (mm per unit of the file) and
    values of its ``$name`` defaults."""

    file: text("the path of a Mitsuba 3 XML scene file")
    unit: number("mm per unit of the file", gt=0)
    parameters: dict = {}


def _parameter_text(name, value):
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        if not math.isfinite(value):
            raise _error(f"mitsuba.parameters.{name} = {value!r} is invalid: must be a finite number or a string")
        return repr(value)
    if isinstance(value, str):
        if _non_finite_numbers(value):
            raise _error(f"mitsuba.parameters.{name} = {value!r} is invalid: every number must be finite")
        return value
    if isinstance(value, list) and value and all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                                 for x in value):
        if not all(math.isfinite(x) for x in value):
            raise _error(f"mitsuba.parameters.{name} = {value!r} is invalid: every number must be finite")
        return ", ".join(repr(x) for x in value)
    raise _error(f"mitsuba.parameters.{name} = {value!r} is invalid: must be a string, a number, true/false "
                 "or a list of numbers")


def _non_finite_numbers(text: str) -> bool:
    """Whether ``text`` is a list of numbers (comma or space separated) of which one is NaN or infinite."""
    fields = text.replace(",", " ").split()
    try:
        numbers = [float(x) for x in fields]
    except ValueError:
        return False          # not numbers (a file name, a plugin's string)
    return bool(numbers) and not all(math.isfinite(x) for x in numbers)


def _non_finite_property(mi, props) -> str | None:
    """The name of a number property of ``props`` that is NaN or infinite, if any."""
    for key in props.keys():
        kind = str(props.type(key)).rsplit(".", 1)[-1]
        if kind in ("Object", "Reference", "ResolvedReference"):
            continue
        try:
            text = str(props[key]) if kind == "String" else props.as_string(key)
        except RuntimeError:          # a value Properties cannot print
            continue
        if kind == "String":
            if _non_finite_numbers(text):
                return key
        elif _NON_FINITE.search(text):
            return key
    return None


_NON_FINITE = re.compile(r"(?<![A-Za-z_])[-+]?(nan|inf)(?![A-Za-z_])", re.IGNORECASE)


def _location(parser, state, node) -> str:
    """``room.xml line 4`` of a node (Mitsuba gives ``file (line L, col C)``)."""
    text = parser.file_location(state, node)
    head, _, tail = text.rpartition(" (line ")
    return f"{Path(head).name} line {tail.split(',')[0]}" if head else text


def _one_line(error) -> str:
    """Mitsuba's error as one line without its ``[parser.cpp:1087]`` source tags; a nesting of the same level
    (an include of an include of ... itself) is said once, with how many times it repeats."""
    lines = [line.strip() for line in str(error).splitlines() if line.strip()]
    text = " ".join(lines) if lines else type(error).__name__
    levels = [level.strip() for level in re.split(r"\[[\w.]+:\d+\] ", text) if level.strip()]
    kept = []
    for level in levels:
        if kept and kept[-1][0] == level:
            kept[-1][1] += 1
        else:
            kept.append([level, 1])
    return " ".join(level + (f" (x{count}, nested)" if count > 1 else "") for level, count in kept)


def _parse(path: Path, parameters, variant: str):
    """Mitsuba's parse state of the file; parse errors as one SceneError line naming the file and line."""
    import mitsuba.parser as parser

    config = parser.ParserConfig(variant)
    try:
        state = parser.parse_file(config, str(path), **dict(parameters))
        parser.transform_resolve(config, state)           # named references; a broken one is an error
    except Exception as error:  # noqa: BLE001 - Mitsuba's parser says what and where
        text = _one_line(error)
        if "unused parameters" in text.lower():
            names = ", ".join(part.split("=")[0].lstrip("-$ ") for part in text.split(":", 1)[1].split(" - ")
                              if part.strip())
            raise _error(f"mitsuba.parameters = {names} is invalid: {path} declares no such $name "
                         "(a <default name=...> or a $name in its values)") from None
        raise _error(f"mitsuba.file = {str(path)!r} is invalid: {text}") from None
    return parser, config, state


def _children(state, node):
    """Indices of the nodes a node holds or refers to (resolved references only)."""
    import mitsuba as mi

    resolved = mi.Properties.Type.ResolvedReference
    return [(key, node.props[key].index()) for key in node.props.keys() if node.props.type(key) == resolved]


def _walk(state):
    """Indices of every node reachable from the root, each once, with the sensors' and integrators' subtrees
    cut off (their films and samplers are not checked)."""
    import mitsuba as mi

    seen, order, stack = set(), [], [0]
    while stack:
        index = stack.pop()
        if index in seen:
            continue
        seen.add(index)
        order.append(index)
        node = state.nodes[index]
        if node.type in (mi.ObjectType.Sensor, mi.ObjectType.Integrator):
            continue
        stack += [child for _, child in _children(state, node)]
    return order


def _resolve(state, node, value: str) -> Path:
    """A ``filename`` as Mitsuba reads it: relative to the folder of the XML file that names it."""
    return (Path(str(state.files[node.file_index])).resolve().parent / value).resolve()


def _referenced_files(parser, state, order, base: Path) -> list[Path]:
    """Absolute paths of the ``filename`` strings of the kept nodes; a missing one is refused with its path."""
    import mitsuba as mi

    files = []
    for index in order:
        node = state.nodes[index]
        if node.type in (mi.ObjectType.Sensor, mi.ObjectType.Integrator) or "filename" not in node.props.keys():
            continue
        if node.props.type("filename") != mi.Properties.Type.String:
            continue
        value = node.props["filename"]
        path = _resolve(state, node, value)
        if not path.is_file():
            raise _error(f"mitsuba.file = {str(base)!r} is invalid: {_location(parser, state, node)}: "
                         f"{node.props.plugin_name()} filename {value!r} is not a file ({path})")
        files.append(path)
    return files


def _python_plugin(mi, name: str) -> bool:
    """Whether ``name`` is a plugin registered from Python for the variant in force (Mitsuba's plugin manager
    lists only its own): building it bare fails for want of properties, not for want of the plugin."""
    if not mi.variant():
        return False
    try:
        mi.load_dict({"type": name})
    except Exception as error:  # noqa: BLE001 - only the "not found" answer matters
        return "not found" not in str(error)
    return True


def read_mitsuba_table(table, base_folder) -> MitsubaFile:
    """Validate a ``[mitsuba]`` table and its XML file (parsed, not built: no variant is set).

    ``base_folder`` is the scene file's folder (``None`` for a dict scene: the working folder).

    Raises
    ------
    SceneError
        One line naming the key and its value, or the XML file, line and what is wrong.
    """
    spec = decode(table, MitsubaTable, "mitsuba", error=SceneError)
    name = spec.file
    path = Path(name)
    if not path.is_absolute():
        path = (Path(base_folder) if base_folder is not None else Path.cwd()) / path
    path = path.resolve()
    if not path.is_file():
        raise _error(f"mitsuba.file = {name!r} is invalid: {str(path)!r} is not a file")
    unit = spec.unit
    if not MIN_SCENE_LENGTH <= unit * MM <= MAX_SCENE_LENGTH:
        raise _error(f"mitsuba.unit = {table['unit']!r} is out of range: must be {MIN_SCENE_LENGTH / MM:.3g} to "
                     f"{MAX_SCENE_LENGTH / MM:.3g} (mm per unit; Mitsuba's geometry is float32)")
    parameters = tuple((str(k), _parameter_text(k, v)) for k, v in spec.parameters.items())

    import mitsuba as mi

    variant = "scalar_rgb" if "scalar_rgb" in mi.variants() else mi.variants()[0]
    parser, _, state = _parse(path, parameters, variant)
    order = _walk(state)
    plugins = mi.PluginManager.instance()
    dropped, environment = [], False
    for index in order[1:]:
        node = state.nodes[index]
        plugin = node.props.plugin_name()
        if node.type in (mi.ObjectType.Sensor, mi.ObjectType.Integrator):
            kind = "sensor" if node.type == mi.ObjectType.Sensor else "integrator"
            dropped.append(f"{kind} {plugin!r} ({_location(parser, state, node)})")
            continue
        if plugins.plugin_type(plugin) == mi.ObjectType.Unknown and not _python_plugin(mi, plugin):
            raise _error(f"mitsuba.file = {name!r} is invalid: {_location(parser, state, node)}: plugin "
                         f"{plugin!r} is unknown to Mitsuba {mi.__version__}")
        bad = _non_finite_property(mi, node.props)
        if bad is not None:
            raise _error(f"mitsuba.file = {name!r} is invalid: {_location(parser, state, node)}: {plugin!r} has "
                         f"{bad} = {node.props.as_string(bad)}; every number must be finite")
        environment |= node.type == mi.ObjectType.Emitter and plugin in ENVIRONMENT_EMITTERS
    included = [Path(str(f)).resolve() for f in state.files[1:]] if len(state.files) > 1 else []
    referenced = included + _referenced_files(parser, state, order, path)
    return MitsubaFile(path=path, unit=float(unit), parameters=parameters,
                       referenced=tuple(dict.fromkeys(referenced)), dropped=tuple(dropped),
                       environment=environment)


def content_digest(spec: MitsubaFile) -> str:
    """SHA-256 (hex) of the XML file and every file it references, in order: a changed file, a new digest."""
    digest = hashlib.sha256()
    for path in (spec.path, *spec.referenced):
        digest.update(str(path).encode() + b"\0")
        with open(path, "rb") as handle:
            for block in iter(lambda: handle.read(1 << 20), b""):
                digest.update(block)
    return digest.hexdigest()


def _scale_state(mi, state, order, scale: float):
    """Drop sensors and integrators from the root and scale the kept nodes by ``scale`` (m per unit)."""
    root = state.nodes[0]
    for parent in order:                       # top-level ones, and sensors attached to shapes
        node = state.nodes[parent]
        for key, index in _children(state, node):
            if state.nodes[index].type in (mi.ObjectType.Sensor, mi.ObjectType.Integrator):
                del node.props[key]
    top = {index for _, index in _children(state, root)}
    transform = mi.ScalarAffineTransform4d
    world_scale = transform().scale(scale)
    for index in order[1:]:
        node = state.nodes[index]
        props, plugin = node.props, node.props.plugin_name()
        keys = props.keys()
        if node.type == mi.ObjectType.Shape and plugin != "shapegroup" and index in top:
            props["to_world"] = world_scale @ (props["to_world"] if "to_world" in keys else transform())
        elif node.type == mi.ObjectType.Emitter and plugin in POINT_LIKE_EMITTERS:
            if "position" in keys:
                position = props["position"]
                props["position"] = type(position)(*(scale * float(x) for x in position))
            if "to_world" in keys:
                matrix = props["to_world"].matrix
                matrix[0][3], matrix[1][3], matrix[2][3] = (scale * float(matrix[i][3]) for i in range(3))
                props["to_world"] = transform(matrix)
        elif node.type == mi.ObjectType.Medium:
            props["scale"] = float(props["scale"] if "scale" in keys else 1.0) / scale
        elif node.type == mi.ObjectType.Volume and "to_world" in keys:
            props["to_world"] = world_scale @ props["to_world"]


def mitsuba_entries(mi, spec: MitsubaFile, variant: str) -> dict:
    """The file's shapes and emitters, built by Mitsuba in ``variant`` (which must be set), as scene-dict
    entries ``mitsuba_shape_<i>`` and ``mitsuba_emitter_<i>`` (area emitters ride on their shapes)."""
    if spec.dropped:
        warnings.warn(f"mitsuba.file {spec.path.name}: dropped {', '.join(spec.dropped)} (the scene file's [camera] "
                      "and [render] are used)", SceneWarning, stacklevel=3)
    parser, config, state = _parse(spec.path, spec.parameters, variant)
    order = _walk(state)
    _scale_state(mi, state, order, spec.scale)
    for index in order[1:]:            # files resolved as checked (no dependence on Mitsuba's file resolver)
        node = state.nodes[index]
        if "filename" in node.props.keys() and node.props.type("filename") == mi.Properties.Type.String:
            node.props["filename"] = str(_resolve(state, node, node.props["filename"]))
    try:
        parser.transform_all(config, state)
        built = parser.instantiate(config, state)
    except Exception as error:  # noqa: BLE001 - Mitsuba says which plugin and why
        raise _error(f"mitsuba.file = {str(spec.path)!r} is invalid: {_one_line(error)}") from None
    entries = {f"mitsuba_shape_{i}": shape for i, shape in enumerate(built.shapes())}
    emitters = [e for e in built.emitters() if not mi.has_flag(e.flags(), mi.EmitterFlags.Surface)]
    entries |= {f"mitsuba_emitter_{i}": emitter for i, emitter in enumerate(emitters)}
    return entries
