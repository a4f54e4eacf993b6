"""
The ``[camera]`` table: its model per camera type, validated and resolved to a camera model (SI)
===============================================================================================

One camera validation for the scene loader and the plain Mitsuba plugins (:mod:`imageform.mitsuba`):
:func:`camera_from_table` decodes a ``[camera]`` table (mm, degrees, nm) into the Struct of its
``type`` (:data:`CAMERA_TABLES`) and builds the :class:`CameraSpec` (SI). Key types, defaults and
ranges are declared in the Structs (:mod:`imageform.tables`); the rules between keys (mutually
exclusive keys, a focus distance beyond the focal length, a film tilt below 90 degrees) are the
explicit checks of :func:`camera_from_table`.
"""

import math
from dataclasses import dataclass
from typing import Annotated, Literal

import msgspec

from ..cameras.model import CAMERA_TYPES, READOUTS, CameraModel, Film
from ..inputs import input_path
from ..optics import compound, thin_lens
from ..optics import lens as real_lens
from ..tables import Table, choice, decode, exclusive, fmt, integer, keys_of, number, text, vector
from ..units import MM
from .errors import SceneError

__all__ = ["CameraSpec", "camera_from_table", "CAMERA_KEYS", "CAMERA_TABLES", "FilmTable", "CameraTable",
           "PinholeTable", "ThinLensTable", "ThickLensTable", "CompoundTable", "ElementTable", "LensTable",
           "POSE_KEYS"]


# ---------------------------------------------------------------------------------------------- the tables
class FilmTable(Table):
    """``[camera.film]``: the film's size (mm), pixels, shift (mm), Scheimpflug tilt (degrees), readout."""

    width: number("mm", gt=0)
    height: number("mm", gt=0)
    pixels: Annotated[tuple[integer(ge=1), integer(ge=1)],
                      msgspec.Meta(extra={"must": "[W, H], two integers >= 1"})]
    shift: vector(2, "mm") = (0.0, 0.0)
    tilt: vector(2, "degrees") = (0.0, 0.0)
    readout: Literal[READOUTS] = "upright"


class CameraTable(Table):
    """The keys of every camera type: the type, the pose (mm), the film and diffraction."""

    type: Literal[CAMERA_TYPES]
    film: FilmTable
    position: vector(3, "mm") = (0.0, 0.0, 0.0)
    look_at: vector(3, "mm") = (0.0, 0.0, 1000.0)
    up: vector(3, "direction") = (0.0, 1.0, 0.0)
    diffraction: bool = False
    wavelength: number("nm", ge=100.0, le=10000.0) = 550.0


class PinholeTable(CameraTable):
    aperture_diameter: number("mm", ge=0)
    image_distance: number("mm", gt=0)


class ThinLensTable(CameraTable):
    focal_length: number("mm")                       # non-zero (checked: a Meta has no "!=")
    aperture_diameter: number("mm", gt=0) | None = None
    f_number: number(gt=0) | None = None
    image_distance: number("mm", gt=0) | None = None
    focus_distance: number("mm", gt=0) | None = None


class ThickLensTable(ThinLensTable):
    principal_plane_separation: number("mm") = 0.0


class ElementTable(Table):
    """One thin element of a ``compound`` camera: ``{ focal_length, behind, diameter }`` (mm)."""

    focal_length: number("mm")                       # non-zero
    behind: number("mm", ge=0)
    diameter: number("mm", gt=0)


class CompoundTable(CameraTable):
    elements: list[ElementTable]
    image_distance: number("mm", gt=0) | None = None
    focus_distance: number("mm", gt=0) | None = None


class LensTable(CameraTable):
    prescription: text("a file path (a .toml prescription, a pbrt-v4 .dat lens file or a Zemax .zmx file)") \
        | None = None
    surfaces: list | None = None                     # the prescription's [[surfaces]] (optics.lens decodes them)
    fresnel: bool | None = None
    f_number: number(gt=0) | None = None
    stop_diameter: number("mm", gt=0) | None = None
    stop_blades: integer(ge=0, le=64) = 0
    focus_distance: number("mm", gt=0) | None = None
    image_distance: number("mm", gt=0) | None = None


CAMERA_TABLES = {"pinhole": PinholeTable, "thin_lens": ThinLensTable, "thick_lens": ThickLensTable,
                 "compound": CompoundTable, "lens": LensTable}
"""The Struct of each camera ``type``."""

POSE_KEYS = ("type", "position", "look_at", "up", "film")
CAMERA_KEYS = {kind: set(keys_of(model)) - set(POSE_KEYS) for kind, model in CAMERA_TABLES.items()}
"""The ``[camera]`` keys of each type beside ``type``, the pose (``position``, ``look_at``, ``up``) and ``film``."""


@dataclass(frozen=True)
class CameraSpec:
    """The camera: its model (SI) and pose (m), with the resolved table (mm) for the EXR header."""

    model: CameraModel
    position: tuple[float, float, float]
    look_at: tuple[float, float, float]
    up: tuple[float, float, float]
    """A unit vector."""
    table: dict


# ---------------------------------------------------------------------------------------------- helpers
def _unit(vector, name):
    norm = math.sqrt(sum(x * x for x in vector))
    if norm == 0:
        raise SceneError(f"{name} = {list(vector)!r} is invalid: must be a non-zero vector")
    return tuple(x / norm for x in vector)


def _film(film: FilmTable) -> Film:
    for i, t in enumerate(film.tilt):
        if not abs(t) < 90:
            raise SceneError(f"camera.film.tilt = {list(film.tilt)!r} is out of range: element {i} must be in "
                             "(-90, 90) degrees")
    return Film(width=film.width * MM, height=film.height * MM, pixels=film.pixels,
                shift=(film.shift[0] * MM, film.shift[1] * MM),
                tilt=(math.radians(film.tilt[0]), math.radians(film.tilt[1])), readout=film.readout)


def _nonzero(value, given, name):
    """A focal length: any number but 0 (``given``: the value as written, for the message)."""
    if value == 0:
        raise SceneError(f"{name} = {given!r} is out of range: must be non-zero mm")
    return value


def _lens_camera(table: dict, cam: LensTable, film, base_folder):
    """The ``lens`` camera: prescription (file or inline), stop, focus (contract "Real lenses")."""
    which = exclusive(table, "camera", ("prescription", "surfaces"), error=SceneError)
    zemax = None
    if cam.fresnel is not None and which == "prescription":
        raise SceneError("camera.fresnel is only valid with inline camera.surfaces: a prescription file says "
                         "fresnel = true itself")
    try:
        if which == "prescription":
            source = cam.prescription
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
            if cam.fresnel is not None:
                inline["fresnel"] = cam.fresnel
            prescription = real_lens.prescription_from_table(inline, name="inline")
            label = "inline"
    except SceneError:
        raise
    except ValueError as error:
        raise SceneError(f"camera.{which}: {error}") from None
    blades = cam.stop_blades
    if blades in (1, 2):
        raise SceneError(f"camera.stop_blades = {blades} is out of range: must be 0 (circular) or 3..64")
    stop = exclusive(table, "camera", ("f_number", "stop_diameter"), required=False, error=SceneError)
    try:
        if stop == "f_number":
            prescription = prescription.with_stop(real_lens.stop_diameter_for_f_number(prescription, cam.f_number))
        elif stop == "stop_diameter":
            d = cam.stop_diameter
            prescription = prescription.with_stop(d * MM, what=f"camera.stop_diameter = {d:g}")
        prescription = prescription.with_stop(blades=blades)
        fo = real_lens.first_order(prescription)
    except ValueError as error:
        message = str(error)
        if not message.startswith("camera."):
            message = f"camera.{message}" if message.startswith(("f_number", "stop_diameter")) \
                else f"camera.{which}: {message}"
        raise SceneError(message) from None
    focus = exclusive(table, "camera", ("image_distance", "focus_distance"), required=zemax is None,
                      error=SceneError)
    if focus is None:                              # a .zmx file's last DISZ (contract "Aspheres and Zemax files")
        s_i = zemax.image_distance
        if not s_i > 0:
            raise SceneError(f"camera.prescription = {label!r}: its last DISZ is {s_i / MM:g} mm (the image at the "
                             "last surface): give camera.image_distance or camera.focus_distance")
    elif focus == "image_distance":
        s_i = cam.image_distance * MM
    else:
        try:
            s_i = real_lens.focus_image_distance(prescription, cam.focus_distance * MM)
        except ValueError as error:
            raise SceneError(f"camera.{error}") from None
    model = CameraModel.lens(prescription, s_i, film)
    resolved = {"prescription": label, "prescription_name": prescription.name,
                "surfaces": [dict(row) for row in prescription.table()],
                "stop_diameter": prescription.stop_diameter / MM, "stop_blades": blades,
                "f_number": fo.f_number, "image_distance": s_i / MM, "focal_length": fo.focal_length / MM}
    if zemax is not None:
        resolved["zemax"] = {"object_distance": zemax.object_distance / MM if math.isfinite(zemax.object_distance)
                             else None, "image_distance": zemax.image_distance / MM, "aperture": zemax.aperture}
    return model, resolved


def _thin_or_thick(table: dict, cam: ThinLensTable, kind, film):
    f = _nonzero(cam.focal_length, table["focal_length"], "camera.focal_length")
    if exclusive(table, "camera", ("aperture_diameter", "f_number"), error=SceneError) == "aperture_diameter":
        d = cam.aperture_diameter
    else:
        if f <= 0:
            raise SceneError(f"camera.f_number needs a positive camera.focal_length (got {f!r} mm): "
                             "give aperture_diameter for a diverging lens")
        d = f / cam.f_number
    delta = cam.principal_plane_separation if kind == "thick_lens" else 0.0
    if exclusive(table, "camera", ("image_distance", "focus_distance"), error=SceneError) == "image_distance":
        s_i = cam.image_distance
    else:
        s_o = cam.focus_distance
        if not s_o > f:
            raise SceneError(f"camera.focus_distance = {table['focus_distance']!r} is out of range: must be > "
                             f"focal_length ({table['focal_length']!r} mm) for a real image")
        s_i = float(thin_lens.image_distance(f * MM, s_o * MM)) / MM
    if kind == "thin_lens":
        model = CameraModel.thin_lens(f * MM, d * MM, s_i * MM, film)
    else:
        model = CameraModel.thick_lens(f * MM, d * MM, s_i * MM, delta * MM, film)
    resolved = {"focal_length": f, "aperture_diameter": d, "f_number": f / d, "image_distance": s_i}
    if kind == "thick_lens":
        resolved["principal_plane_separation"] = delta
    return model, resolved


def _compound(table: dict, cam: CompoundTable, film):
    if not cam.elements:
        raise SceneError(f"camera.elements = {fmt(table['elements'])} is invalid: must be a non-empty list of "
                         "{ focal_length, behind, diameter } tables (mm)")
    parsed = [(_nonzero(e.focal_length, table["elements"][i]["focal_length"], f"camera.elements[{i}].focal_length")
               * MM, e.behind * MM, e.diameter * MM) for i, e in enumerate(cam.elements)]
    if exclusive(table, "camera", ("image_distance", "focus_distance"), error=SceneError) == "image_distance":
        s_i = cam.image_distance
    else:
        s_o = cam.focus_distance
        system = compound.ThinLensSystem([p[0] for p in parsed], [p[1] for p in parsed])
        s_i_m = float(system.image_distance(s_o * MM))
        if not (math.isfinite(s_i_m) and s_i_m > 0):
            raise SceneError(f"camera.focus_distance = {table['focus_distance']!r} is out of range: the lens forms "
                             "no real image of that distance behind its last element")
        s_i = s_i_m / MM
    model = CameraModel.compound(parsed, s_i * MM, film)
    return model, {"elements": [{"focal_length": p[0] / MM, "behind": p[1] / MM, "diameter": p[2] / MM}
                                for p in parsed], "image_distance": s_i, "focal_length": model.focal_length / MM}


# ---------------------------------------------------------------------------------------------- entry point
def camera_from_table(table: dict, base_folder=None) -> CameraSpec:
    """Validate a ``[camera]`` table (mm, degrees) and build its :class:`CameraSpec` (SI).

    The one camera validation of the contract, also used by the plain Mitsuba plugins
    (:mod:`imageform.mitsuba`). ``base_folder`` resolves a relative ``prescription`` path.
    Raises :class:`SceneError` with one line naming the key (``camera.<key>``).
    """
    if not isinstance(table, dict):
        raise SceneError(f"camera = {fmt(table)} is invalid: must be a table ([camera])")
    kind = choice(table, "type", "camera", CAMERA_TYPES, error=SceneError)
    cam = decode(table, CAMERA_TABLES[kind], "camera", error=SceneError, what="a table ([camera])")
    forward = tuple(b - a for a, b in zip(cam.position, cam.look_at, strict=True))
    if math.sqrt(sum(x * x for x in forward)) == 0:
        raise SceneError(f"camera.look_at = {list(cam.look_at)!r} is invalid: must differ from camera.position")
    f_u = _unit(forward, "camera.look_at - camera.position")
    up_u = _unit(cam.up, "camera.up")
    if abs(sum(a * b for a, b in zip(f_u, up_u, strict=True))) > 1 - 1e-9:
        raise SceneError(f"camera.up = {list(cam.up)!r} is invalid: must not be parallel to the viewing direction")
    film = _film(cam.film)
    resolved = {"type": kind}
    try:
        if kind == "lens":
            model, more = _lens_camera(table, cam, film, base_folder)
        elif kind == "pinhole":
            model = CameraModel.pinhole(cam.aperture_diameter * MM, cam.image_distance * MM, film)
            more = {"aperture_diameter": cam.aperture_diameter, "image_distance": cam.image_distance}
        elif kind in ("thin_lens", "thick_lens"):
            model, more = _thin_or_thick(table, cam, kind, film)
        else:
            model, more = _compound(table, cam, film)
        resolved |= more
    except SceneError:
        raise
    except ValueError as error:  # from CameraModel: name the key in the file's terms
        raise SceneError(f"camera: {error}") from None
    if "wavelength" in table and not cam.diffraction:
        raise SceneError("camera.wavelength is only valid with camera.diffraction = true")
    if cam.diffraction:
        try:
            model = model.with_diffraction(cam.wavelength * 1e-9)
        except ValueError as error:
            raise SceneError(f"camera.diffraction = true is invalid here: {error}") from None
        resolved |= {"diffraction": True, "wavelength": cam.wavelength}
    focus = model.focus_distance_from_origin()      # the contract's datum: the camera origin
    resolved |= {"position": list(cam.position), "look_at": list(cam.look_at), "up": list(cam.up),
                 "focus_distance": focus / MM if math.isfinite(focus) and focus > 0 else None,
                 "film": {"width": film.width / MM, "height": film.height / MM, "pixels": list(film.pixels),
                          "shift": [s / MM for s in film.shift], "tilt": [math.degrees(t) for t in film.tilt],
                          "readout": film.readout}}
    return CameraSpec(model=model, position=tuple(x * MM for x in cam.position),
                      look_at=tuple(x * MM for x in cam.look_at), up=cam.up, table=resolved)
