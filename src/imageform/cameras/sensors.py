"""
The camera plugins' properties, parameters and registration
===========================================================

imageform's cameras are Mitsuba sensor plugins, one class per file in :mod:`imageform.cameras.plugins` (the
estimator: :mod:`imageform.cameras.plugins.film`). This module holds what they share and what the layers
above call, in numpy (no Mitsuba import):

- :data:`PLUGINS` and :func:`register`: the internal plugin names (SI properties, written by
  :func:`imageform.cameras.sensor_dict`; the user-facing ``imageform_pinhole`` ... in mm are
  :mod:`imageform.mitsuba`'s) and their registration per variant;
- :func:`properties_from_model`, :func:`model_from_properties`, :func:`si_properties`: a camera model to the SI
  properties and back;
- :func:`camera_parameters` and :func:`model_with`: the parameters a plugin traverses, and the model with new
  values; :func:`kernel_parameters` and :func:`kernel_tangent`: the numbers the kernels read and their
  derivative with respect to a parameter;
- :func:`world_from_camera_matrix`: a pose from position, look-at and up.

==========================  ========================================================
plugin                       properties (SI: metres, radians)
==========================  ========================================================
``imageform_si_pinhole``     ``aperture_diameter`` (0: the ideal pinhole limit), ``image_distance``
``imageform_si_thin_lens``   ``focal_length``, ``aperture_diameter``, ``image_distance``
``imageform_si_thick_lens``  as thin lens, plus ``principal_plane_separation``
``imageform_si_compound``    ``elements`` ("f,behind,diameter; ..." front first), ``image_distance``
``imageform_si_lens``        ``prescription`` (JSON), ``image_distance``
all                          ``film_width``, ``film_height``, ``shift_u``, ``shift_v``,
                             ``tilt_0``, ``tilt_1``, ``readout`` ("upright" | "as_formed"),
                             ``diffraction``, ``wavelength``,
                             ``to_world`` (columns: right, up, forward, position), ``film``, ``sampler``
==========================  ========================================================

The film (``hdrfilm``) must have ``W x H`` pixels matching the camera; use float32 and a box filter
(:func:`imageform.cameras.film_dict`).
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass

import numpy as np

from ..jsonio import json_text
from ..optics.lens import Prescription, check_stop_fits, rear_plane_z
from ..optics.lens.prescription import validate_surfaces
from . import plugins
from .model import CameraModel, Film

__all__ = ["register", "PLUGINS", "model_from_properties", "properties_from_model", "kernel_parameters",
           "CameraProperties", "si_properties", "camera_parameters", "model_with", "kernel_tangent",
           "PARAMETER_DIMENSIONS", "TANGENT_STEP", "world_from_camera_matrix"]

# the internal plugins (SI properties, written by ``sensor_dict``); the user-facing names
# ``imageform_pinhole`` ... (mm, degrees, ``unit``) are those of :mod:`imageform.mitsuba`
PLUGINS = {
    "pinhole": "imageform_si_pinhole",
    "thin_lens": "imageform_si_thin_lens",
    "thick_lens": "imageform_si_thick_lens",
    "compound": "imageform_si_compound",
    "lens": "imageform_si_lens",
}

_REGISTERED: dict[str, type] = {}


def _elements_to_text(elements) -> str:
    return ";".join(f"{f!r},{b!r},{d!r}" for f, b, d in elements)


def _elements_from_text(text: str):
    out = []
    for part in text.split(";"):
        if part.strip():
            out.append(tuple(float(x) for x in part.split(",")))
    return out


def properties_from_model(model: CameraModel) -> dict:
    """Plugin properties (a Mitsuba dict fragment, no film/sampler/to_world) for a model."""
    film = model.film
    props = {
        "type": PLUGINS[model.kind],
        "image_distance": model.image_distance,
        "film_width": film.width,
        "film_height": film.height,
        "shift_u": float(film.shift[0]),
        "shift_v": float(film.shift[1]),
        "tilt_0": float(film.tilt[0]),
        "tilt_1": float(film.tilt[1]),
        "readout": film.readout,
    }
    if model.kind == "compound":
        props["elements"] = _elements_to_text(
            (e.focal_length, -e.z_front, 2 * e.radius) for e in model.elements)
    elif model.kind == "lens":
        props["prescription"] = json_text(model.prescription.to_json(), indent=None)
    else:
        props["aperture_diameter"] = 2 * model.elements[0].radius
    if model.kind in ("thin_lens", "thick_lens"):
        props["focal_length"] = model.focal_lengths[0]
    if model.kind == "thick_lens":
        props["principal_plane_separation"] = model.elements[0].z_front - model.elements[0].z_back
    if model.diffraction:
        props["diffraction"] = True
        props["wavelength"] = float(model.wavelength)
    return props


def kernel_parameters(model: CameraModel) -> dict:
    """The numbers the film sensors' camera-tracing kernel reads from a model (SI, camera frame).

    ``centre``, ``e_a``, ``e_b``, ``normal``: the film frame (:meth:`~imageform.cameras.model.CameraModel.film_frame`);
    ``elements``: one row ``(z_front, z_back, power, radius)`` per element, front first (none for the ``lens``
    camera); ``surfaces``: the ``lens`` camera's ``(curvature, vertex_z)`` per surface and ``planes`` its
    paraxial exit pupil's ``z``, its rear sampling plane's ``z`` and the exit pupil's diameter (lens frame;
    zeros for the other cameras).
    A plugin attaches them to its differentiable parameters (:func:`kernel_tangent`).
    """
    centre, e_a, e_b, normal = model.film_frame()
    rows = [(e.z_front, e.z_back, e.power, e.radius) for e in model.elements]
    surfaces, planes = [], [0.0, 0.0, 0.0]
    if model.kind == "lens":
        p = model.prescription
        surfaces = [(float(k.shape.curvature), float(k.shape.vertex_z)) for k in p.kernel_surfaces]
        first = model.first_order()
        planes = [float(first.exit_pupil_position), float(rear_plane_z(p)), float(first.exit_pupil_diameter)]
    return {"centre": np.asarray(centre, float), "e_a": np.asarray(e_a, float), "e_b": np.asarray(e_b, float),
            "normal": np.asarray(normal, float), "elements": np.asarray(rows, float).reshape(-1, 4),
            "surfaces": np.asarray(surfaces, float).reshape(-1, 2), "planes": np.asarray(planes, float)}


def model_from_properties(kind: str, get, pixels) -> CameraModel:
    """Build (and validate) the camera model from plugin properties.

    ``get(name, default)`` reads a property; ``pixels`` is the film's ``(W, H)``.
    """
    def need(name):
        value = get(name, None)
        if value is None:
            raise ValueError(f"{PLUGINS[kind]}: required parameter {name!r} is missing")
        return value

    film = Film(width=need("film_width"), height=need("film_height"), pixels=tuple(int(p) for p in pixels),
                shift=(get("shift_u", 0.0), get("shift_v", 0.0)), tilt=(get("tilt_0", 0.0), get("tilt_1", 0.0)),
                readout=get("readout", "upright"))
    if kind == "pinhole":
        model = CameraModel.pinhole(need("aperture_diameter"), need("image_distance"), film)
    elif kind == "thin_lens":
        model = CameraModel.thin_lens(need("focal_length"), need("aperture_diameter"), need("image_distance"), film)
    elif kind == "thick_lens":
        model = CameraModel.thick_lens(need("focal_length"), need("aperture_diameter"), need("image_distance"),
                                       get("principal_plane_separation", 0.0), film)
    elif kind == "compound":
        model = CameraModel.compound(_elements_from_text(need("elements")), need("image_distance"), film)
    elif kind == "lens":
        model = CameraModel.lens(Prescription.from_json(json.loads(need("prescription"))), need("image_distance"),
                                 film)
    else:
        raise ValueError(f"camera type {kind!r} is unknown: must be one of {list(PLUGINS)}")
    if get("diffraction", False):
        model = model.with_diffraction(get("wavelength", 550e-9))
    return model


def register(variant: str | None = None) -> dict[str, type]:
    """Register the sensor plugins (:mod:`imageform.cameras.plugins`) for the current (or given) Mitsuba variant.

    Idempotent per variant. Returns ``{camera type: sensor class}``.
    """
    import mitsuba as mi

    if variant is not None and mi.variant() != variant:
        mi.set_variant(variant)
    variant = mi.variant()
    if variant not in _REGISTERED:
        _REGISTERED[variant] = plugins.load()
    return _REGISTERED[variant]


# ---------------------------------------------------------------------------------------------- plugin parameters
@dataclass(frozen=True)
class CameraProperties:
    """What a plugin's properties give it: the camera ``model`` (SI), a ``description`` for ``to_string``, and
    how the plugin's numbers relate to SI. ``metres_per_unit``: the scene unit (the pose's ``to_world``);
    ``mirrored``: the camera frame is Mitsuba's (``x`` to the image's left) and is reflected into imageform's;
    ``length_unit`` / ``angle_unit``: metres and radians per unit of the traversed parameters (1 for the SI
    plugins; 1e-3 and pi/180 for :mod:`imageform.mitsuba`'s, in mm and degrees)."""

    model: CameraModel
    description: str
    metres_per_unit: float = 1.0
    mirrored: bool = False
    length_unit: float = 1.0
    angle_unit: float = 1.0


_SI_NAMES = ("aperture_diameter", "image_distance", "focal_length", "principal_plane_separation", "film_width",
             "film_height", "shift_u", "shift_v", "tilt_0", "tilt_1", "readout", "elements", "diffraction",
             "wavelength", "prescription")


def si_properties(kind: str, props, pixels) -> CameraProperties:
    """The SI plugins' reader (``imageform_si_<type>``): their properties (:func:`properties_from_model`) as a
    :class:`CameraProperties`. ``props``: Mitsuba's ``Properties`` (or a dict); ``pixels``: the film's ``(W, H)``."""
    values = {name: props[name] for name in _SI_NAMES if name in props}
    model = model_from_properties(kind, values.get, pixels)
    return CameraProperties(model, f"{PLUGINS[kind]}[{json_text(values, indent=None).strip()}]")


PARAMETER_DIMENSIONS = ("length", "angle", "curvature")


def camera_parameters(model: CameraModel) -> dict[str, tuple[float, str]]:
    """The camera's parameters as its plugin traverses them: ``{name: (SI value, dimension)}``, ``dimension`` one
    of :data:`PARAMETER_DIMENSIONS`. Every camera has ``image_distance``, ``shift_u``, ``shift_v``, ``tilt_0``,
    ``tilt_1``; one-element cameras their ``aperture_diameter`` (and ``focal_length``, the thick lens its
    ``principal_plane_separation``); the compound camera ``elements.K.focal_length``, ``elements.K.behind`` (K >
    0) and ``elements.K.diameter``; the real lens its ``stop_diameter`` and, per surface K (front first),
    ``surfaces.K.curvature`` (curved surfaces) and ``surfaces.K.thickness`` (all but the last).
    :func:`model_with` is the inverse."""
    film = model.film
    out: dict[str, tuple[float, str]] = {"image_distance": (float(model.image_distance), "length")}
    kind = model.kind
    if kind in ("pinhole", "thin_lens", "thick_lens"):
        element = model.elements[0]
        out["aperture_diameter"] = (2.0 * float(element.radius), "length")
        if kind != "pinhole":
            out["focal_length"] = (float(model.focal_lengths[0]), "length")
        if kind == "thick_lens":
            out["principal_plane_separation"] = (float(element.z_front - element.z_back), "length")
    elif kind == "compound":
        for k, (element, f) in enumerate(zip(model.elements, model.focal_lengths, strict=True)):
            out[f"elements.{k}.focal_length"] = (float(f), "length")
            if k > 0:
                out[f"elements.{k}.behind"] = (float(-element.z_front), "length")
            out[f"elements.{k}.diameter"] = (2.0 * float(element.radius), "length")
    elif kind == "lens":
        p = model.prescription
        out["stop_diameter"] = (float(p.stop_diameter), "length")
        for k, surface in enumerate(p.surfaces):
            if surface.radius != 0:
                out[f"surfaces.{k}.curvature"] = (float(surface.curvature), "curvature")
            if k < len(p.surfaces) - 1:
                out[f"surfaces.{k}.thickness"] = (float(surface.thickness), "length")
    out["shift_u"], out["shift_v"] = ((float(s), "length") for s in film.shift)
    out["tilt_0"], out["tilt_1"] = ((float(t), "angle") for t in film.tilt)
    return out


def model_with(model: CameraModel, values: dict, *, checked: bool = True) -> CameraModel:
    """``model`` with some of its :func:`camera_parameters` (``{name: SI value}``) changed, validated as a plugin's
    properties are (a value out of range fails with one line naming it: a real lens's new surfaces as a
    prescription's are, :meth:`~imageform.optics.lens.Prescription.validated`, the stop against the rims
    included). ``checked=False`` skips the real lens's check (:func:`kernel_tangent`'s small steps about a checked
    model)."""
    current = {name: value for name, (value, _) in camera_parameters(model).items()}
    if model.kind == "lens":       # a flat surface made curved (a curvature set to 0 made it flat)
        current |= {f"surfaces.{k}.curvature": 0.0 for k, s in enumerate(model.prescription.surfaces)
                    if s.radius == 0 and not s.stop}
    unknown = sorted(set(values) - set(current))
    if unknown:
        raise ValueError(f"{unknown[0]} is not a parameter of the {model.kind} camera; parameters: "
                         f"{', '.join(current)}")
    v = current | {name: float(x) for name, x in values.items()}
    film = dataclasses.replace(model.film, shift=(v["shift_u"], v["shift_v"]), tilt=(v["tilt_0"], v["tilt_1"]))
    kind = model.kind
    if kind == "pinhole":
        out = CameraModel.pinhole(v["aperture_diameter"], v["image_distance"], film)
    elif kind == "thin_lens":
        out = CameraModel.thin_lens(v["focal_length"], v["aperture_diameter"], v["image_distance"], film)
    elif kind == "thick_lens":
        out = CameraModel.thick_lens(v["focal_length"], v["aperture_diameter"], v["image_distance"],
                                     v["principal_plane_separation"], film)
    elif kind == "compound":
        rows = [(v[f"elements.{k}.focal_length"], v.get(f"elements.{k}.behind", 0.0), v[f"elements.{k}.diameter"])
                for k in range(len(model.elements))]
        out = CameraModel.compound(rows, v["image_distance"], film)
    else:
        p = model.prescription
        surfaces = []
        for k, surface in enumerate(p.surfaces):
            changes = {}
            if f"surfaces.{k}.curvature" in v and v[f"surfaces.{k}.curvature"] != surface.curvature:
                c = v[f"surfaces.{k}.curvature"]
                changes["radius"] = 0.0 if c == 0 else 1.0 / c
            if f"surfaces.{k}.thickness" in v and v[f"surfaces.{k}.thickness"] != surface.thickness:
                changes["thickness"] = v[f"surfaces.{k}.thickness"]
            if surface.stop and v["stop_diameter"] != p.stop_diameter:
                changes["semi_diameter"] = v["stop_diameter"] / 2.0
            surfaces.append(dataclasses.replace(surface, **changes) if changes else surface)
        if any(a is not b for a, b in zip(surfaces, p.surfaces, strict=True)):
            p = dataclasses.replace(p, surfaces=tuple(surfaces))
            if checked:
                _check_lens(p, values)
        out = CameraModel.lens(p, v["image_distance"], film)
    if model.diffraction:
        out = out.with_diffraction(model.wavelength)
    return out


def _check_lens(p, values: dict):
    """Refuse a real lens's new surfaces (``values``: the changed parameters, SI) that are not a physical
    prescription, in one line naming the parameter (the first changed one the check's message is about) and its
    value, then the check's reason."""
    try:
        validate_surfaces(p.surfaces, p.stop_blades)
    except ValueError as error:
        reason = str(error)
        named = [name for name in values if name.startswith("surfaces.")
                 and f"surfaces[{name.split('.')[1]}]" in reason]
        name = (named or list(values))[0]
        raise ValueError(f"{name} = {values[name]!r} is refused: {reason}") from None
    name = "stop_diameter" if "stop_diameter" in values else next(iter(values))
    check_stop_fits(p, f"{name} = {values[name]!r}")


TANGENT_STEP = 1e-4
"""Relative step of :func:`kernel_tangent`'s central difference (times the parameter's value, or times a
millimetre, a milliradian or a per-metre when it is 0), halved once for Richardson's extrapolation."""

_ZERO_SCALE = {"length": 1e-3, "angle": 1e-3, "curvature": 1.0}


def kernel_tangent(model: CameraModel, name: str) -> dict:
    """d(:func:`kernel_parameters`)/d(parameter ``name``), per SI unit of the parameter.

    The kernel's numbers are the camera model's geometry (one definition, in numpy: the film frame, the
    elements' planes, the real lens's vertices and paraxial pupil); their derivative is the central difference
    of that deterministic map, with Richardson's extrapolation over two steps (:data:`TANGENT_STEP`; no Monte
    Carlo in it: below 1e-9 of the tangent for these smooth maps, exact for the linear ones)."""
    value, dimension = camera_parameters(model)[name]
    h = TANGENT_STEP * (abs(value) if value != 0 else _ZERO_SCALE[dimension])

    def central(step):
        plus = kernel_parameters(model_with(model, {name: value + step}, checked=False))
        minus = kernel_parameters(model_with(model, {name: value - step}, checked=False))
        return {k: (plus[k] - minus[k]) / (2 * step) for k in plus}

    coarse, fine = central(h), central(h / 2)
    return {k: (4 * fine[k] - coarse[k]) / 3 for k in fine}


def world_from_camera_matrix(position, look_at, up) -> np.ndarray:
    """4x4 matrix with columns (right, up, forward, position), contract frame.

    ``forward`` points from ``position`` to ``look_at``; ``up`` is made
    perpendicular to it; ``right = forward x up``.
    """
    position = np.asarray(position, float)
    forward = np.asarray(look_at, float) - position
    norm = np.linalg.norm(forward)
    if not norm > 0:
        raise ValueError(f"look_at = {list(look_at)!r} is invalid: must differ from position = {list(position)!r}")
    forward /= norm
    up = np.asarray(up, float)
    up = up - np.dot(up, forward) * forward
    norm_up = np.linalg.norm(up)
    if not norm_up > 1e-12:
        raise ValueError(f"up = {list(up)!r} is invalid: must not be parallel to the viewing direction")
    up /= norm_up
    right = np.cross(forward, up)
    matrix = np.eye(4)
    matrix[:3, 0], matrix[:3, 1], matrix[:3, 2], matrix[:3, 3] = right, up, forward, position
    return matrix
