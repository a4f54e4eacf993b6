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
the resolved scene.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from ..cameras.model import CAMERA_TYPES, READOUTS, CameraModel, Film
from ..inputs import input_path
from ..optics import compound, thin_lens
from ..units import MM

__all__ = ["SceneError", "Scene", "RenderSettings", "CameraSpec", "ObjectSpec", "LightSpec", "load_scene",
           "OBJECT_TYPES", "LIGHT_TYPES", "PATTERN_TYPES", "TEXTURE_FILTERS", "QUANTITIES", "CAMERA_KEYS",
           "camera_from_table", "MAX_SPP"]

QUANTITIES = ("illuminance", "irradiance")
INTEGRATORS = ("auto", "path", "ptracer", "direct", "volpath")
SAMPLERS = ("multijitter", "independent", "stratified", "orthogonal", "ldsampler")
OBJECT_TYPES = ("plane", "disk", "sphere", "box", "point", "mesh", "colorchecker")
LIGHT_TYPES = ("uniform", "directional", "point")
PATTERN_TYPES = ("checker", "slanted_edge", "siemens_star", "grid", "dots", "image")


class SceneError(ValueError):
    """A scene file or dict that does not follow the contract."""


# ---------------------------------------------------------------------------------------------- helpers
def _fmt(value):
    return repr(value) if not isinstance(value, str) else f'"{value}"'


def _check_keys(table: dict, where: str, allowed: set, required: set = frozenset()):
    if not isinstance(table, dict):
        raise SceneError(f"{where} = {_fmt(table)} is invalid: must be a table")
    for key in table:
        if key not in allowed:
            raise SceneError(f"{where}.{key} is not a valid key; allowed keys: {', '.join(sorted(allowed))}")
    for key in sorted(required):
        if key not in table:
            raise SceneError(f"{where}.{key} is missing: it is required")


def _number(table, key, where, *, default=None, positive=False, nonnegative=False, nonzero=False,
            minimum=None, maximum=None, integer=False, unit=""):
    name = f"{where}.{key}"
    if key not in table:
        if default is None:
            raise SceneError(f"{name} is missing: it is required")
        return default
    value = table[key]
    kinds = (int,) if integer else (int, float)
    if isinstance(value, bool) or not isinstance(value, kinds):
        raise SceneError(f"{name} = {_fmt(value)} is invalid: must be {'an integer' if integer else 'a number'}"
                         + (f" ({unit})" if unit else ""))
    if isinstance(value, float) and math.isnan(value):
        raise SceneError(f"{name} = nan is invalid: NaN is not allowed")
    if isinstance(value, float) and math.isinf(value):
        raise SceneError(f"{name} = {value!r} is out of range: must be finite")
    unit_text = f" {unit}" if unit else ""
    if positive and not value > 0:
        raise SceneError(f"{name} = {value!r} is out of range: must be > 0{unit_text}")
    if nonnegative and not value >= 0:
        raise SceneError(f"{name} = {value!r} is out of range: must be >= 0{unit_text}")
    if nonzero and value == 0:
        raise SceneError(f"{name} = {value!r} is out of range: must be non-zero{unit_text}")
    if minimum is not None and value < minimum:
        raise SceneError(f"{name} = {value!r} is out of range: must be >= {minimum}{unit_text}")
    if maximum is not None and value > maximum:
        raise SceneError(f"{name} = {value!r} is out of range: must be <= {maximum}{unit_text}")
    return value


def _vector(table, key, where, length, *, default=None, unit="mm"):
    name = f"{where}.{key}"
    if key not in table:
        if default is None:
            raise SceneError(f"{name} is missing: it is required")
        return tuple(default)
    value = table[key]
    if not isinstance(value, list) or len(value) != length:
        raise SceneError(f"{name} = {_fmt(value)} is invalid: must be a list of {length} numbers ({unit})")
    for i, x in enumerate(value):
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
            raise SceneError(f"{name} = {_fmt(value)} is invalid: element {i} ({_fmt(x)}) must be a finite number")
    return tuple(float(x) for x in value)


def _choice(table, key, where, choices, *, default=None):
    name = f"{where}.{key}"
    if key not in table:
        if default is None:
            raise SceneError(f"{name} is missing: it is required (one of {', '.join(choices)})")
        return default
    value = table[key]
    if value not in choices:
        raise SceneError(f"{name} = {_fmt(value)} is invalid: must be one of {', '.join(_fmt(c) for c in choices)}")
    return value


def _exclusive(table, where, keys, *, required=True):
    present = [k for k in keys if k in table]
    if len(present) > 1:
        raise SceneError(f"{where}: {' and '.join(present)} are mutually exclusive: give exactly one of "
                         f"{', '.join(keys)}")
    if required and not present:
        raise SceneError(f"{where}: one of {', '.join(keys)} is required")
    return present[0] if present else None



def _unit(vector, name):
    norm = math.sqrt(sum(x * x for x in vector))
    if norm == 0:
        raise SceneError(f"{name} = {list(vector)!r} is invalid: must be a non-zero vector")
    return tuple(x / norm for x in vector)


# ---------------------------------------------------------------------------------------------- specs
@dataclass(frozen=True)
class RenderSettings:
    spp: int = 256
    seed: int = 0
    variant: str = "auto"
    integrator: str = "auto"
    max_depth: int = 3
    quantity: str = "illuminance"
    sampler: str = "multijitter"
    deterministic: bool = True
    white: str = "E"
    batches: int = 1


@dataclass(frozen=True)
class CameraSpec:
    """The camera: its model (SI) and pose (m), with the resolved table (mm) for the EXR header."""

    model: CameraModel
    position: tuple
    look_at: tuple
    up: tuple
    table: dict


@dataclass(frozen=True)
class ObjectSpec:
    """One object (SI): geometry, frame, and exactly one surface description."""

    type: str
    center: tuple
    size: tuple | None = None
    radius: float | None = None
    normal: tuple = (0.0, 0.0, -1.0)
    up: tuple = (0.0, 1.0, 0.0)
    luminance: float | None = None
    reflectance: float | None = None
    pattern: dict | None = None
    emissive: bool = False
    mesh: object = None
    """A ``mesh`` object's file and placement (:class:`~imageform.scene.mesh.MeshSpec`)."""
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
    direction: tuple | None = None
    position: tuple | None = None
    spectrum: str = "E"
    """The light's spectral shape (an illuminant name; the file's default: ``render.white``)."""


@dataclass(frozen=True)
class Scene:
    """A resolved scene (SI). ``source`` is the scene file text (or the dict's TOML-like repr)."""

    render: RenderSettings
    camera: CameraSpec
    objects: tuple
    lights: tuple
    name: str = "scene"
    source: str = ""
    raw: dict = field(default_factory=dict, repr=False)
    sensor: object = None
    input_files: tuple = ()
    """Every file the scene reads (the scene file, a prescription, pattern pictures): never an output."""
    mitsuba: object = None
    """The ``[mitsuba]`` table: a :class:`~imageform.scene.mitsuba_file.MitsubaFile`, or ``None``."""
    isp: object = None
    """The ``[isp]`` table: an :class:`~imageform.isp.settings.IspSettings`, or ``None``."""
    folder: Path | None = None
    """The folder the scene's relative paths are resolved against (:func:`input_path`): the scene file's, or
    ``None`` for a dict scene (the working folder)."""

    @property
    def units(self) -> str:
        return "lux" if self.render.quantity == "illuminance" else "W/m^2"


MAX_SPP = 1 << 24
"""Samples per pixel at most (16.8 M: a day of rendering for a 1-megapixel film at 25 M samples/s)."""


def _boolean(table, key, where, *, default):
    value = table.get(key, default)
    if not isinstance(value, bool):
        raise SceneError(f"{where}.{key} = {_fmt(value)} is invalid: must be true or false")
    return value


# ---------------------------------------------------------------------------------------------- sections
def _render(table) -> RenderSettings:
    where = "render"
    _check_keys(table, where, {"spp", "seed", "variant", "integrator", "max_depth", "quantity", "sampler",
                               "deterministic", "white", "batches"})
    white = table.get("white", "E")
    if not isinstance(white, str) or not white:
        raise SceneError(f"render.white = {_fmt(white)} is invalid: must be an illuminant name (\"E\", \"D65\", "
                         "\"A\", or any colour-science illuminant)")
    if white != "E":
        from ..optics import photometry  # noqa: PLC0415

        try:
            photometry.spectral_distribution(white)
        except ValueError as error:
            raise SceneError(f"render.white = {white!r} is invalid: {error}") from None
    variant = table.get("variant", "auto")
    if not isinstance(variant, str) or not variant:
        raise SceneError(f"render.variant = {_fmt(variant)} is invalid: must be \"auto\" or a Mitsuba variant name")
    integrator = table.get("integrator", "auto")
    if not isinstance(integrator, str) or not integrator:
        raise SceneError(f"render.integrator = {_fmt(integrator)} is invalid: must be one of "
                         f"{', '.join(INTEGRATORS)} or another Mitsuba integrator name")
    return RenderSettings(
        spp=_number(table, "spp", where, default=256, integer=True, minimum=1, maximum=MAX_SPP),
        seed=_number(table, "seed", where, default=0, integer=True, minimum=0, maximum=2**31 - 1),
        variant=variant, integrator=integrator,
        max_depth=_number(table, "max_depth", where, default=3, integer=True, minimum=-1),
        quantity=_choice(table, "quantity", where, QUANTITIES, default="illuminance"),
        sampler=_choice(table, "sampler", where, SAMPLERS, default="multijitter"),
        deterministic=_boolean(table, "deterministic", where, default=True), white=white,
        batches=_number(table, "batches", where, default=1, integer=True, minimum=1, maximum=64))


def _film(table) -> Film:
    where = "camera.film"
    _check_keys(table, where, {"width", "height", "pixels", "shift", "tilt", "readout"}, {"width", "height", "pixels"})
    width = _number(table, "width", where, positive=True, unit="mm")
    height = _number(table, "height", where, positive=True, unit="mm")
    pixels = table["pixels"]
    if (not isinstance(pixels, list) or len(pixels) != 2
            or any(isinstance(p, bool) or not isinstance(p, int) for p in pixels)):
        raise SceneError(f"camera.film.pixels = {_fmt(pixels)} is invalid: must be [W, H], two integers >= 1")
    if min(pixels) < 1:
        raise SceneError(f"camera.film.pixels = {pixels!r} is out of range: W and H must be >= 1")
    shift = _vector(table, "shift", where, 2, default=(0.0, 0.0))
    tilt = _vector(table, "tilt", where, 2, default=(0.0, 0.0), unit="degrees")
    for i, t in enumerate(tilt):
        if not abs(t) < 90:
            raise SceneError(f"camera.film.tilt = {list(tilt)!r} is out of range: element {i} must be in (-90, 90) "
                             "degrees")
    readout = _choice(table, "readout", where, READOUTS, default="upright")
    return Film(width=width * MM, height=height * MM, pixels=(int(pixels[0]), int(pixels[1])),
                shift=(shift[0] * MM, shift[1] * MM), tilt=(math.radians(tilt[0]), math.radians(tilt[1])),
                readout=readout)


def _lens_camera(table, where, film, base_folder):
    """The ``lens`` camera: prescription (file or inline), stop, focus (contract "Real lenses")."""
    from ..optics import lens as real_lens  # noqa: PLC0415

    which = _exclusive(table, where, ("prescription", "surfaces"))
    zemax = None
    if "fresnel" in table and which == "prescription":
        raise SceneError("camera.fresnel is only valid with inline camera.surfaces: a prescription file says "
                         "fresnel = true itself")
    try:
        if which == "prescription":
            source = table["prescription"]
            if not isinstance(source, str) or not source:
                raise SceneError(f"camera.prescription = {_fmt(source)} is invalid: must be a file path (a .toml "
                                 "prescription, a pbrt-v4 .dat lens file or a Zemax .zmx file)")
            path = input_path(source, base_folder)
            if not path.is_file():
                raise SceneError(f"camera.prescription = {source!r} is invalid: {str(path)!r} is not a file")
            if path.suffix.lower() == ".zmx":       # a Zemax file also gives the image distance (its last DISZ)
                zemax = real_lens.read_zemax(path)
                prescription = zemax.prescription
            else:
                prescription = real_lens.load_prescription(path)
            label = source
        else:
            inline = {"surfaces": table["surfaces"]}
            if "fresnel" in table:
                inline["fresnel"] = table["fresnel"]
            prescription = real_lens.prescription_from_table(inline, name="inline")
            label = "inline"
    except SceneError:
        raise
    except ValueError as error:
        raise SceneError(f"camera.{which}: {error}") from None
    blades = _number(table, "stop_blades", where, default=0, integer=True, minimum=0, maximum=64)
    if blades in (1, 2):
        raise SceneError(f"camera.stop_blades = {blades} is out of range: must be 0 (circular) or 3..64")
    stop = _exclusive(table, where, ("f_number", "stop_diameter"), required=False)
    try:
        if stop == "f_number":
            n = _number(table, "f_number", where, positive=True)
            prescription = prescription.with_stop(real_lens.stop_diameter_for_f_number(prescription, n))
        elif stop == "stop_diameter":
            d = _number(table, "stop_diameter", where, positive=True, unit="mm")
            prescription = prescription.with_stop(d * MM, what=f"camera.stop_diameter = {d:g}")
        prescription = prescription.with_stop(blades=blades)
        fo = real_lens.first_order(prescription)
    except ValueError as error:
        text = str(error)
        if not text.startswith("camera."):
            text = f"camera.{text}" if text.startswith(("f_number", "stop_diameter")) else f"camera.{which}: {text}"
        raise SceneError(text) from None
    focus = _exclusive(table, where, ("image_distance", "focus_distance"), required=zemax is None)
    if focus is None:                              # a .zmx file's last DISZ (contract "Aspheres and Zemax files")
        s_i = zemax.image_distance
        if not s_i > 0:
            raise SceneError(f"camera.prescription = {label!r}: its last DISZ is {s_i / MM:g} mm (the image at the "
                             "last surface): give camera.image_distance or camera.focus_distance")
    elif focus == "image_distance":
        s_i = _number(table, "image_distance", where, positive=True, unit="mm") * MM
    else:
        s_o = _number(table, "focus_distance", where, positive=True, unit="mm")
        try:
            s_i = real_lens.focus_image_distance(prescription, s_o * MM)
        except ValueError as error:
            raise SceneError(f"camera.{error}") from None
    model = CameraModel.lens(prescription, s_i, film)
    resolved = {"prescription": label, "prescription_name": prescription.name,
                "surfaces": [{k: v for k, v in row.items()} for row in prescription.table()],
                "stop_diameter": prescription.stop_diameter / MM, "stop_blades": blades,
                "f_number": fo.f_number, "image_distance": s_i / MM, "focal_length": fo.focal_length / MM}
    if zemax is not None:
        resolved["zemax"] = {"object_distance": zemax.object_distance / MM if math.isfinite(zemax.object_distance)
                             else None, "image_distance": zemax.image_distance / MM, "aperture": zemax.aperture}
    return model, resolved


CAMERA_KEYS = {
    "pinhole": {"aperture_diameter", "image_distance"},
    "thin_lens": {"aperture_diameter", "f_number", "focal_length", "image_distance", "focus_distance"},
    "thick_lens": {"aperture_diameter", "f_number", "focal_length", "image_distance", "focus_distance",
                   "principal_plane_separation"},
    "compound": {"elements", "image_distance", "focus_distance"},
    "lens": {"prescription", "surfaces", "fresnel", "f_number", "stop_diameter", "stop_blades", "focus_distance",
             "image_distance"},
}
CAMERA_KEYS = {kind: keys | {"diffraction", "wavelength"} for kind, keys in CAMERA_KEYS.items()}
"""The ``[camera]`` keys of each type beside ``type``, the pose (``position``, ``look_at``, ``up``) and ``film``."""


def _camera(table, base_folder=None) -> CameraSpec:
    where = "camera"
    if not isinstance(table, dict):
        raise SceneError(f"camera = {_fmt(table)} is invalid: must be a table ([camera])")
    kind = _choice(table, "type", where, CAMERA_TYPES)
    allowed = {"type", "position", "look_at", "up", "film"} | CAMERA_KEYS[kind]
    _check_keys(table, where, allowed, {"type", "film"})
    position = _vector(table, "position", where, 3, default=(0.0, 0.0, 0.0))
    look_at = _vector(table, "look_at", where, 3, default=(0.0, 0.0, 1000.0))
    up = _vector(table, "up", where, 3, default=(0.0, 1.0, 0.0))
    forward = tuple(b - a for a, b in zip(position, look_at, strict=True))
    if math.sqrt(sum(x * x for x in forward)) == 0:
        raise SceneError(f"camera.look_at = {list(look_at)!r} is invalid: must differ from camera.position")
    f_u = _unit(forward, "camera.look_at - camera.position")
    up_u = _unit(up, "camera.up")
    if abs(sum(a * b for a, b in zip(f_u, up_u, strict=True))) > 1 - 1e-9:
        raise SceneError(f"camera.up = {list(up)!r} is invalid: must not be parallel to the viewing direction")
    film = _film(table["film"])
    resolved = {"type": kind}
    try:
        if kind == "lens":
            model, lens_resolved = _lens_camera(table, where, film, base_folder)
            resolved |= lens_resolved
        elif kind == "pinhole":
            d = _number(table, "aperture_diameter", where, nonnegative=True, unit="mm")
            s_i = _number(table, "image_distance", where, positive=True, unit="mm")
            model = CameraModel.pinhole(d * MM, s_i * MM, film)
            resolved |= {"aperture_diameter": d, "image_distance": s_i}
        elif kind in ("thin_lens", "thick_lens"):
            f = _number(table, "focal_length", where, nonzero=True, unit="mm")
            which = _exclusive(table, where, ("aperture_diameter", "f_number"))
            if which == "aperture_diameter":
                d = _number(table, "aperture_diameter", where, positive=True, unit="mm")
            else:
                if f <= 0:
                    raise SceneError(f"camera.f_number needs a positive camera.focal_length (got {f!r} mm): "
                                     "give aperture_diameter for a diverging lens")
                d = f / _number(table, "f_number", where, positive=True)
            delta = _number(table, "principal_plane_separation", where, default=0.0, unit="mm") \
                if kind == "thick_lens" else 0.0
            which = _exclusive(table, where, ("image_distance", "focus_distance"))
            if which == "image_distance":
                s_i = _number(table, "image_distance", where, positive=True, unit="mm")
            else:
                s_o = _number(table, "focus_distance", where, positive=True, unit="mm")
                if not s_o > f:
                    raise SceneError(f"camera.focus_distance = {s_o!r} is out of range: must be > focal_length "
                                     f"({f!r} mm) for a real image")
                s_i = float(thin_lens.image_distance(f * MM, s_o * MM)) / MM
            if kind == "thin_lens":
                model = CameraModel.thin_lens(f * MM, d * MM, s_i * MM, film)
            else:
                model = CameraModel.thick_lens(f * MM, d * MM, s_i * MM, delta * MM, film)
            resolved |= {"focal_length": f, "aperture_diameter": d, "f_number": f / d, "image_distance": s_i}
            if kind == "thick_lens":
                resolved["principal_plane_separation"] = delta
        else:
            elements = table.get("elements")
            if not isinstance(elements, list) or not elements:
                raise SceneError(f"camera.elements = {_fmt(elements)} is invalid: must be a non-empty list of "
                                 "{ focal_length, behind, diameter } tables (mm)")
            parsed = []
            for i, e in enumerate(elements):
                w = f"camera.elements[{i}]"
                _check_keys(e, w, {"focal_length", "behind", "diameter"}, {"focal_length", "behind", "diameter"})
                parsed.append((_number(e, "focal_length", w, nonzero=True, unit="mm") * MM,
                               _number(e, "behind", w, nonnegative=True, unit="mm") * MM,
                               _number(e, "diameter", w, positive=True, unit="mm") * MM))
            which = _exclusive(table, where, ("image_distance", "focus_distance"))
            if which == "image_distance":
                s_i = _number(table, "image_distance", where, positive=True, unit="mm")
            else:
                s_o = _number(table, "focus_distance", where, positive=True, unit="mm")
                system = compound.ThinLensSystem([p[0] for p in parsed], [p[1] for p in parsed])
                s_i_m = float(system.image_distance(s_o * MM))
                if not (math.isfinite(s_i_m) and s_i_m > 0):
                    raise SceneError(f"camera.focus_distance = {s_o!r} is out of range: the lens forms no real "
                                     "image of that distance behind its last element")
                s_i = s_i_m / MM
            model = CameraModel.compound(parsed, s_i * MM, film)
            resolved |= {"elements": [{"focal_length": p[0] / MM, "behind": p[1] / MM, "diameter": p[2] / MM}
                                      for p in parsed], "image_distance": s_i,
                         "focal_length": model.focal_length / MM}
    except SceneError:
        raise
    except ValueError as error:  # from CameraModel: name the key in the file's terms
        raise SceneError(f"camera: {error}") from None
    diffraction = _boolean(table, "diffraction", where, default=False)
    wavelength = _number(table, "wavelength", where, default=550.0, minimum=100.0, maximum=10000.0, unit="nm")
    if "wavelength" in table and not diffraction:
        raise SceneError("camera.wavelength is only valid with camera.diffraction = true")
    if diffraction:
        try:
            model = model.with_diffraction(wavelength * 1e-9)
        except ValueError as error:
            raise SceneError(f"camera.diffraction = true is invalid here: {error}") from None
        resolved |= {"diffraction": True, "wavelength": wavelength}
    focus = model.focus_distance_from_origin()      # the contract's datum: the camera origin
    resolved |= {"position": list(position), "look_at": list(look_at), "up": list(up),
                 "focus_distance": focus / MM if math.isfinite(focus) and focus > 0 else None,
                 "film": {"width": film.width / MM, "height": film.height / MM, "pixels": list(film.pixels),
                          "shift": [s / MM for s in film.shift], "tilt": [math.degrees(t) for t in film.tilt],
                          "readout": film.readout}}
    return CameraSpec(model=model, position=tuple(x * MM for x in position), look_at=tuple(x * MM for x in look_at),
                      up=up, table=resolved)


def camera_from_table(table: dict, base_folder=None) -> CameraSpec:
    """Validate a ``[camera]`` table (mm, degrees) and build its :class:`CameraSpec` (SI).

    The one camera validation of the contract, also used by the plain Mitsuba plugins
    (:mod:`imageform.mitsuba`). ``base_folder`` resolves a relative ``prescription`` path.
    Raises :class:`SceneError` with one line naming the key (``camera.<key>``).
    """
    return _camera(table, base_folder)


_PATTERN_KEYS = {
    "checker": ({"type", "period", "low", "high"}, {"period"}),
    "slanted_edge": ({"type", "angle", "low", "high"}, set()),
    "siemens_star": ({"type", "spokes", "low", "high", "filter"}, set()),
    "grid": ({"type", "period", "line_width", "low", "high", "filter"}, {"period", "line_width"}),
    "dots": ({"type", "period", "dot_radius", "low", "high", "filter"}, {"period", "dot_radius"}),
    "image": ({"type", "path", "low", "high", "filter"}, {"path"}),
}

TEXTURE_FILTERS = ("nearest", "bilinear")
"""Texel lookup of the texture patterns: ``nearest`` (edges exact to half a texel) or ``bilinear`` (a continuous
texture, whose derivatives automatic differentiation gets exactly: :mod:`imageform.scene.gradient`)."""


def _pattern(table, where):
    if not isinstance(table, dict):
        raise SceneError(f"{where} = {_fmt(table)} is invalid: must be a table with a type")
    kind = _choice(table, "type", where, PATTERN_TYPES)
    allowed, required = _PATTERN_KEYS[kind]
    _check_keys(table, where, allowed, required | {"type"})
    out = {"type": kind, "low": _number(table, "low", where, default=0.1, nonnegative=True),
           "high": _number(table, "high", where, default=0.9, nonnegative=True)}
    if kind in ("checker", "grid", "dots"):
        out["period"] = _number(table, "period", where, positive=True, unit="mm") * MM
    if kind == "grid":
        out["line_width"] = _number(table, "line_width", where, positive=True, unit="mm") * MM
        if out["line_width"] >= out["period"]:
            raise SceneError(f"{where}.line_width = {table['line_width']!r} is out of range: must be < period")
    if kind == "dots":
        out["dot_radius"] = _number(table, "dot_radius", where, positive=True, unit="mm") * MM
        if 2 * out["dot_radius"] >= out["period"]:
            raise SceneError(f"{where}.dot_radius = {table['dot_radius']!r} is out of range: must be < period / 2")
    if kind == "slanted_edge":
        out["angle"] = math.radians(_number(table, "angle", where, default=5.0, minimum=-45, maximum=45,
                                            unit="degrees"))
    if kind == "siemens_star":
        out["spokes"] = _number(table, "spokes", where, default=36, integer=True, minimum=2)
    if "filter" in allowed:
        out["filter"] = _choice(table, "filter", where, TEXTURE_FILTERS, default="nearest")
    if kind == "image":
        path = table["path"]
        if not isinstance(path, str) or not path:
            raise SceneError(f"{where}.path = {_fmt(path)} is invalid: must be a file path")
        out["path"] = path
    return out


def _spectral_reflectance(value, where, white):
    """``reflectance = { colorchecker = NAME }`` or ``{ spectrum = [[nm, value], ...] }``: (descriptor, Y)."""
    from .. import spectra  # noqa: PLC0415

    name = f"{where}.reflectance"
    if len(value) != 1 or next(iter(value)) not in ("colorchecker", "spectrum"):
        raise SceneError(f"{name} = {_fmt(value)} is invalid: must be a number in [0, 1], "
                         "{ colorchecker = NAME } or { spectrum = [[nm, value], ...] }")
    try:
        if "colorchecker" in value:
            patch = value["colorchecker"]
            if not isinstance(patch, str):
                raise ValueError(f"colorchecker = {_fmt(patch)} is invalid: must be a patch name (e.g. \"dark skin\")")
            curve = spectra.colorchecker_patch(patch)
            descriptor = {"colorchecker": patch}
        else:
            curve = spectra.tabulated(value["spectrum"], "spectrum", maximum=1.0)
            descriptor = {"spectrum": [[float(a), float(b)] for a, b in value["spectrum"]]}
    except ValueError as error:
        raise SceneError(f"{name}.{error}") from None
    return descriptor, spectra.luminance_factor(curve, white)


def _spectral_luminance(value, where):
    from .. import spectra  # noqa: PLC0415

    name = f"{where}.luminance"
    _check_keys(value, name, {"value", "spectrum"}, {"value", "spectrum"})
    lum = _number(value, "value", name, nonnegative=True, unit="cd/m^2")
    try:
        shape = spectra.check_illuminant(value["spectrum"], f"{name}.spectrum")
    except ValueError as error:
        raise SceneError(str(error)) from None
    return lum, shape


def _colorchecker(table, where, spec):
    """The 24-patch chart: a plane of patches on a black ground (``size`` = the whole chart)."""
    _check_keys(table, where, {"type", "center", "size", "normal", "up"}, {"center", "size"})
    size = _vector(table, "size", where, 2)
    if min(size) <= 0:
        raise SceneError(f"{where}.size = {list(size)!r} is out of range: width and height must be > 0 mm")
    normal = _unit(_vector(table, "normal", where, 3, default=(0.0, 0.0, -1.0), unit="direction"),
                   f"{where}.normal")
    up = _unit(_vector(table, "up", where, 3, default=(0.0, 1.0, 0.0), unit="direction"), f"{where}.up")
    if abs(sum(a * b for a, b in zip(normal, up, strict=True))) > 1 - 1e-9:
        raise SceneError(f"{where}.up = {list(table.get('up', [0, 1, 0]))!r} is invalid: must not be parallel to "
                         f"{where}.normal")
    return ObjectSpec(**spec, size=tuple(x * MM for x in size), normal=normal, up=up)


def _object(table, index, white="E") -> ObjectSpec:
    where = f"objects[{index}]"
    if not isinstance(table, dict):
        raise SceneError(f"{where} = {_fmt(table)} is invalid: must be a table")
    kind = _choice(table, "type", where, OBJECT_TYPES)
    if kind == "colorchecker":
        center = _vector(table, "center", where, 3)
        return _colorchecker(table, where, {"type": kind, "center": tuple(x * MM for x in center)})
    geometry = {"plane": {"size", "normal", "up"}, "disk": {"radius", "normal"}, "sphere": {"radius"},
                "box": {"size", "normal", "up"}, "point": {"radius"}, "mesh": {"path", "unit", "rotate"}}[kind]
    surface = {"luminance", "reflectance", "pattern", "emissive"} if kind != "point" else {"luminance"}
    _check_keys(table, where, {"type", "center"} | geometry | surface, {"center"})
    center = _vector(table, "center", where, 3)
    spec = {"type": kind, "center": tuple(x * MM for x in center)}
    if kind == "plane":
        size = _vector(table, "size", where, 2)
        if min(size) <= 0:
            raise SceneError(f"{where}.size = {list(size)!r} is out of range: width and height must be > 0 mm")
        spec["size"] = tuple(x * MM for x in size)
    if kind == "box":
        size = _vector(table, "size", where, 3)
        if min(size) <= 0:
            raise SceneError(f"{where}.size = {list(size)!r} is out of range: all three sizes must be > 0 mm")
        spec["size"] = tuple(x * MM for x in size)
    if kind in ("disk", "sphere", "point"):
        spec["radius"] = _number(table, "radius", where, positive=True, unit="mm") * MM
    if kind == "mesh":
        spec["mesh"] = _mesh_keys(table, where)
    if "normal" in geometry:
        normal = _unit(_vector(table, "normal", where, 3, default=(0.0, 0.0, -1.0), unit="direction"),
                       f"{where}.normal")
        spec["normal"] = normal
        if "up" in geometry:
            up = _unit(_vector(table, "up", where, 3, default=(0.0, 1.0, 0.0), unit="direction"), f"{where}.up")
            if abs(sum(a * b for a, b in zip(normal, up, strict=True))) > 1 - 1e-9:
                raise SceneError(f"{where}.up = {list(table.get('up', [0, 1, 0]))!r} is invalid: must not be "
                                 f"parallel to {where}.normal")
            spec["up"] = up
    which = _exclusive(table, where, ("luminance", "reflectance", "pattern"))
    if which == "luminance" and isinstance(table["luminance"], dict):
        spec["luminance"], spec["luminance_spectrum"] = _spectral_luminance(table["luminance"], where)
    elif which == "luminance":
        spec["luminance"] = _number(table, "luminance", where, nonnegative=True)
    elif which == "reflectance" and isinstance(table["reflectance"], dict):
        spec["reflectance_spectrum"], spec["reflectance"] = _spectral_reflectance(table["reflectance"], where, white)
    elif which == "reflectance":
        spec["reflectance"] = _number(table, "reflectance", where, nonnegative=True, maximum=1)
    else:
        spec["pattern"] = _pattern(table["pattern"], f"{where}.pattern")
        emissive = table.get("emissive", False)
        if not isinstance(emissive, bool):
            raise SceneError(f"{where}.emissive = {_fmt(emissive)} is invalid: must be true or false")
        spec["emissive"] = emissive
        if not emissive and spec["pattern"]["high"] > 1:
            raise SceneError(f"{where}.pattern.high = {spec['pattern']['high']!r} is out of range: a reflectance "
                             "must be <= 1 (set emissive = true for a luminance pattern)")
    if which != "pattern" and "emissive" in table:
        raise SceneError(f"{where}.emissive is only valid with pattern")
    if kind == "mesh" and which == "pattern" and spec["pattern"]["type"] != "image":
        raise SceneError(f"{where}.pattern.type = {_fmt(spec['pattern']['type'])} is invalid on a mesh: must be "
                         "\"image\" (it uses the mesh's texture coordinates)")
    return ObjectSpec(**spec)


def _mesh_keys(table, where):
    """A mesh's path, unit and rotate as given (checked against the file by :func:`_resolve_meshes`)."""
    path = table.get("path")
    if not isinstance(path, str) or not path:
        raise SceneError(f"{where}.path = {_fmt(path)} is invalid: must be a file path (PLY, OBJ or STL)"
                         if "path" in table else f"{where}.path is missing: it is required")
    unit = _number(table, "unit", where, default=1.0, positive=True, unit="mm per unit of the mesh file")
    rotate = _vector(table, "rotate", where, 3, default=(0.0, 0.0, 0.0), unit="degrees")
    return {"path": path, "unit": float(unit), "rotate": rotate}


def _resolve_meshes(specs, base_folder):
    """Mesh paths relative to the scene file's folder (or the working folder for a dict scene), each file
    checked (:func:`~imageform.scene.mesh.inspect_mesh`)."""
    from dataclasses import replace  # noqa: PLC0415

    from .mesh import inspect_mesh  # noqa: PLC0415

    out = []
    for index, spec in enumerate(specs):
        if spec.type == "mesh":
            keys = spec.mesh
            path = input_path(keys["path"], base_folder)
            where = f"objects[{index}]"
            mesh = inspect_mesh(keys["path"], path, where, keys["unit"] * MM,
                                tuple(math.radians(a) for a in keys["rotate"]))
            if spec.pattern is not None and not mesh.has_texcoords:
                raise SceneError(f"{where}.pattern = {{ type = \"image\" }} is invalid here: {keys['path']!r} "
                                 "has no texture coordinates")
            spec = replace(spec, mesh=mesh)
        out.append(spec)
    return tuple(out)


def _light(table, index, white="E") -> LightSpec:
    where = f"lights[{index}]"
    if not isinstance(table, dict):
        raise SceneError(f"{where} = {_fmt(table)} is invalid: must be a table")
    kind = _choice(table, "type", where, LIGHT_TYPES)
    spectrum = white
    if isinstance(table, dict) and "spectrum" in table:
        from .. import spectra  # noqa: PLC0415

        try:
            spectrum = spectra.check_illuminant(table["spectrum"], f"{where}.spectrum")
        except ValueError as error:
            raise SceneError(str(error)) from None
    if kind == "uniform":
        _check_keys(table, where, {"type", "illuminance", "spectrum"}, {"illuminance"})
        return LightSpec(kind, illuminance=_number(table, "illuminance", where, nonnegative=True), spectrum=spectrum)
    if kind == "directional":
        _check_keys(table, where, {"type", "illuminance", "direction", "spectrum"}, {"illuminance", "direction"})
        return LightSpec(kind, illuminance=_number(table, "illuminance", where, nonnegative=True),
                         direction=_unit(_vector(table, "direction", where, 3, unit="direction"),
                                         f"{where}.direction"), spectrum=spectrum)
    _check_keys(table, where, {"type", "intensity", "position", "spectrum"}, {"intensity", "position"})
    return LightSpec(kind, intensity=_number(table, "intensity", where, nonnegative=True),
                     position=tuple(x * MM for x in _vector(table, "position", where, 3)), spectrum=spectrum)


# ---------------------------------------------------------------------------------------------- entry point
MAX_CHECKER_SQUARES = 250_000
"""Checkers are exact geometry (two triangles per square): at most this many squares on one object."""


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
            import matplotlib.image  # noqa: PLC0415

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
            raise SceneError(f"lights[{i}].spectrum = {_fmt(light['spectrum'])} needs render.quantity = "
                             f"\"illuminance\" (got {settings.quantity!r}): a spectral shape is scaled photometrically")
    if sensor is not None and getattr(sensor, "sensitivity", None) is not None:
        raise SceneError(f"sensor.spectral_sensitivity needs render.quantity = \"illuminance\" (got "
                         f"{settings.quantity!r}): the film's spectral irradiance is derived from photometric inputs")


def _dumps(data) -> str:
    """A readable rendering of a dict scene for the EXR header: strict JSON (:mod:`imageform.jsonio`)."""
    from ..jsonio import json_text  # noqa: PLC0415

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
            raise SceneError(f"scene = {_fmt(source)} is invalid: must be a file path or a dict")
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
    _check_keys(data, "scene", {"render", "camera", "objects", "lights", "sensor", "mitsuba", "isp"},
                {"camera"})
    settings = _render(data.get("render", {}))
    sensor = None
    if "sensor" in data:
        from ..sensor import Sensor  # noqa: PLC0415

        try:
            sensor = Sensor.from_table(data["sensor"], white=settings.white, base_folder=base_folder)
        except ValueError as error:
            raise SceneError(str(error)) from None
    camera = _camera(data["camera"], base_folder)
    objects = data.get("objects", [])
    if not isinstance(objects, list):
        raise SceneError(f"objects = {_fmt(objects)} is invalid: must be an array of tables ([[objects]])")
    lights = data.get("lights", [])
    if not isinstance(lights, list):
        raise SceneError(f"lights = {_fmt(lights)} is invalid: must be an array of tables ([[lights]])")
    object_specs = tuple(_object(o, i, settings.white) for i, o in enumerate(objects))
    _check_checker_size(object_specs)
    _resolve_image_paths(object_specs, base_folder)
    object_specs = _resolve_meshes(object_specs, base_folder)
    light_specs = tuple(_light(x, i, settings.white) for i, x in enumerate(lights))
    _check_spectral_quantity(settings, object_specs, lights, sensor)
    mitsuba_file = None
    if "mitsuba" in data:                      # a Mitsuba 3 XML scene (scene/mitsuba_file.py)
        from .mitsuba_file import read_mitsuba_table  # noqa: PLC0415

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
        from ..sensor import spectral_sensitivity_file  # noqa: PLC0415

        csv = spectral_sensitivity_file(data["sensor"]["spectral_sensitivity"], base_folder)
        inputs += [csv] if csv is not None else []
    inputs += [Path(o.pattern["path"]) for o in object_specs if o.pattern is not None and o.pattern["type"] == "image"]
    inputs += [Path(o.mesh.path) for o in object_specs if o.mesh is not None]
    if mitsuba_file is not None:
        inputs += [mitsuba_file.path, *mitsuba_file.referenced]
    isp = None
    if "isp" in data:                          # the image processing (imageform.isp reads its own table)
        from ..isp.settings import isp_from_table  # noqa: PLC0415

        try:
            isp = isp_from_table(data["isp"], base_folder)
        except ValueError as error:
            raise SceneError(str(error)) from None
        inputs += [isp.ccm] if isp.ccm_file is not None else []
    return Scene(render=settings, camera=camera, objects=object_specs, lights=light_specs, name=scene_name,
                 source=text, raw=data, sensor=sensor, input_files=tuple(inputs), mitsuba=mitsuba_file, isp=isp,
                 folder=base_folder)
