"""
imageform's physical cameras as plain Mitsuba 3 plugins
=======================================================

``import imageform.mitsuba`` registers, for the current Mitsuba variant,

=========================  =====================================================
plugin                      keys (as the ``[camera]`` table of that type)
=========================  =====================================================
``imageform_pinhole``       ``aperture_diameter``, ``image_distance``
``imageform_thin_lens``     ``focal_length``, ``aperture_diameter`` | ``f_number``,
                            ``image_distance`` | ``focus_distance``
``imageform_thick_lens``    as thin lens, plus ``principal_plane_separation``
``imageform_compound``      ``elements`` ("focal_length, behind, diameter; ..."),
                            ``image_distance`` | ``focus_distance``
``imageform_lens``          ``prescription`` (a file path), ``f_number`` |
                            ``stop_diameter``, ``stop_blades``, ``image_distance`` |
                            ``focus_distance``
all                         ``unit`` (mm per scene unit, required), ``film_width``,
                            ``film_height`` (mm), ``film_shift`` ("a, b" mm),
                            ``film_tilt`` ("a, b" degrees), ``film_readout``,
                            ``diffraction``, ``wavelength`` (nm); ``to_world``
=========================  =====================================================

so that any Mitsuba scene, XML or dict, can use them; call :func:`register` again after
``mi.set_variant``. Lengths are in millimetres and angles in degrees, as in the scene file;
the keys are validated by the scene file's own camera validation
(:func:`imageform.scene.camera_table.camera_from_table`), and a bad key fails with one line naming
it, its value and the valid range. The pixel count is the Mitsuba film's; the pose is the
sensor's ``to_world`` in scene units, read as Mitsuba's own cameras read it (a ``lookat``
gives the same framing as ``perspective`` and ``thinlens``). A pixel holds the film
irradiance in W/m² for emitters in W·m⁻²·sr⁻¹.

How it works
------------
Each plugin is the class of the internal one (:mod:`imageform.cameras.plugins`), constructed with
another properties reader (:func:`plain_properties`): its camera model is built from these keys. The
model stays in metres; the camera frame is mapped to the world by ``to_world · diag(-1, 1, 1) ·
(1000/unit)``: the reflection turns Mitsuba's camera frame (``x`` to the image's left) into the
contract's (``x`` to the right), the scale turns metres into scene units. Camera tracing weights are
projected solid angles (unitless), so camera-traced pixels need no further factor; light tracing's
importance is per unit area, so its weights and area densities are converted from m⁻² to scene
units⁻² (× (unit/1000)²).

Parameters and derivatives
--------------------------
``mi.traverse`` gives each camera's parameters (:func:`imageform.cameras.sensors.camera_parameters`) in these
units, mm and degrees (a curvature in 1/mm): ``image_distance``, ``aperture_diameter``, ``focal_length``,
``shift_u`` ... (differentiable), and ``to_world``. Setting one and calling ``params.update()`` rebuilds the camera
(validated as the keys are); one with a gradient carries it through the camera, so ``dr.forward``,
``dr.backward`` and ``mi.ad.Adam`` optimise imageform's cameras as they do Mitsuba's own::

    params = mi.traverse(scene)
    opt = mi.ad.Adam(lr=0.05)
    opt["sensor.image_distance"] = params["sensor.image_distance"]
    params.update(opt)

References
----------
:cite:`Jakob2022` W. Jakob et al., *Mitsuba 3 renderer*, https://mitsuba-renderer.org (2022):
plugin registration (``mi.register_sensor``) and the ``lookat`` camera frame.

Examples
--------
>>> import imageform.mitsuba as imf_mitsuba
>>> sorted(imf_mitsuba.PLAIN_PLUGINS)
['compound', 'lens', 'pinhole', 'thick_lens', 'thin_lens']
>>> imf_mitsuba.PLAIN_PLUGINS["thin_lens"]
'imageform_thin_lens'
"""

from __future__ import annotations

import math
import re
from pathlib import Path

from .cameras import sensors as _sensors
from .cameras.sensors import CameraProperties
from .scene.camera_table import CAMERA_KEYS, camera_from_table
from .scene.errors import SceneError

__all__ = ["PLAIN_PLUGINS", "register", "camera_table_from_properties", "plain_properties"]

PLAIN_PLUGINS = {kind: f"imageform_{kind}" for kind in _sensors.PLUGINS}

# the [camera] keys of each type that a plugin takes (the pose is to_world; a lens comes from a prescription file)
_KEYS = {kind: keys - {"surfaces", "fresnel"} for kind, keys in CAMERA_KEYS.items()}
_FILM_KEYS = {"film_width": "width", "film_height": "height", "film_shift": "shift", "film_tilt": "tilt",
              "film_readout": "readout"}
_MITSUBA_KEYS = {"to_world", "shutter_open", "shutter_close"}   # read by Mitsuba's Sensor itself
_POSE_KEYS = {"position", "look_at", "up"}

_REGISTERED: dict[str, dict] = {}


def _pair(plugin, key, value):
    """``"a, b"`` (commas and/or spaces) -> [a, b]."""
    if isinstance(value, str):
        parts = [p for p in re.split(r"[,\s]+", value.strip()) if p]
        try:
            numbers = [float(p) for p in parts]
        except ValueError:
            numbers = []
        if len(numbers) == 2:
            return numbers
    raise ValueError(f"{plugin}: {key} = {value!r} is invalid: must be two numbers as a string \"a, b\"")


def _elements(plugin, value):
    """``"f, behind, diameter; ..."`` (mm) -> the ``[camera]`` list of tables."""
    out = []
    if isinstance(value, str):
        for part in value.split(";"):
            if not part.strip():
                continue
            numbers = [p for p in re.split(r"[,\s]+", part.strip()) if p]
            try:
                f, behind, diameter = (float(x) for x in numbers)
            except ValueError:
                out = []
                break
            out.append({"focal_length": f, "behind": behind, "diameter": diameter})
    if not out:
        raise ValueError(f"{plugin}: elements = {value!r} is invalid: must be \"focal_length, behind, diameter; "
                         "...\" (mm, front element first)")
    return out


def camera_table_from_properties(kind: str, values: dict, pixels) -> tuple[dict, float]:
    """The ``[camera]`` table (mm, degrees) and ``unit`` (mm per scene unit) of a plain plugin's keys.

    ``values`` maps the plugin's scalar keys to their values (Mitsuba's objects and ``to_world``
    left out); ``pixels`` is the Mitsuba film's ``(W, H)``. Raises ``ValueError`` with one line
    naming a key that is unknown, missing or of the wrong kind.

    Examples
    --------
    >>> table, unit = camera_table_from_properties(
    ...     "thin_lens", {"unit": 1000.0, "focal_length": 50.0, "f_number": 2.8, "focus_distance": 1000.0,
    ...                   "film_width": 36.0, "film_height": 24.0, "film_shift": "1, 0"}, (36, 24))
    >>> unit, table["film"]["shift"], table["film"]["pixels"]
    (1000.0, [1.0, 0.0], [36, 24])
    >>> camera_table_from_properties("pinhole", {"unit": 1, "aperture": 1.0}, (4, 4))
    Traceback (most recent call last):
    ...
    ValueError: imageform_pinhole: aperture is not a valid key; allowed keys: aperture_diameter, diffraction, \
film_height, film_readout, film_shift, film_tilt, film_width, image_distance, unit, wavelength
    """
    plugin = PLAIN_PLUGINS[kind]
    allowed = _KEYS[kind] | set(_FILM_KEYS) | {"unit"}
    for key in values:
        if key in _POSE_KEYS:
            raise ValueError(f"{plugin}: {key} is not taken: the pose is the sensor's to_world (scene units)")
        if key not in allowed:
            raise ValueError(f"{plugin}: {key} is not a valid key; allowed keys: {', '.join(sorted(allowed))}")
    if "unit" not in values:
        raise ValueError(f"{plugin}: unit is missing: it is required (mm per scene unit, e.g. 1000 for a scene "
                         "in metres)")
    unit = values["unit"]
    if isinstance(unit, bool) or not isinstance(unit, int | float) or not (math.isfinite(unit) and unit > 0):
        raise ValueError(f"{plugin}: unit = {unit!r} is out of range: must be a number > 0 (mm per scene unit)")
    table: dict = {"type": kind}
    film: dict = {"pixels": [int(pixels[0]), int(pixels[1])]}
    for key, value in values.items():
        if key == "unit":
            continue
        if key in _FILM_KEYS:
            name = _FILM_KEYS[key]
            film[name] = _pair(plugin, key, value) if name in ("shift", "tilt") else value
        elif key == "elements":
            table[key] = _elements(plugin, value)
        else:
            table[key] = value
    for key in ("film_width", "film_height"):
        if key not in values:
            raise ValueError(f"{plugin}: {key} is missing: it is required (mm)")
    table["film"] = film
    return table, float(unit)


def _plugin_message(plugin: str, error: Exception) -> str:
    """A schema message in the plugin's key names: ``camera.film.width`` -> ``film_width``."""
    text = str(error)
    text = re.sub(r"\bcamera\.film\.(\w+)", r"film_\1", text)
    text = re.sub(r"\bcamera\.(?=\w)", "", text)
    text = re.sub(r"^camera: ", "", text)
    return f"{plugin}: {text}"


def plain_properties(kind: str, props, pixels) -> CameraProperties:
    """The plain plugins' reader (:class:`imageform.cameras.sensors.CameraProperties`): the keys of a ``[camera]``
    table (mm, degrees) and ``unit``, validated by the scene file's camera validation; the traversed parameters
    in mm and degrees, the camera frame Mitsuba's (mirrored)."""
    import mitsuba as mi

    plugin = PLAIN_PLUGINS[kind]
    values = {}
    for key in props.keys():
        value = props[key]
        if key in _MITSUBA_KEYS or isinstance(value, mi.Object):
            continue
        values[key] = value
    table, unit = camera_table_from_properties(kind, values, pixels)
    try:
        spec = camera_from_table(table, base_folder=Path.cwd())
    except SceneError as error:
        raise ValueError(_plugin_message(plugin, error)) from None
    return CameraProperties(spec.model, f"{plugin}[unit={unit!r}, {table!r}]", metres_per_unit=unit * 1e-3,
                            mirrored=True, length_unit=1e-3, angle_unit=math.pi / 180.0)


def register(variant: str | None = None) -> dict[str, type]:
    """Register the five plain plugins (and imageform's internal ones) for the current Mitsuba variant.

    Call it again after ``mi.set_variant``; idempotent per variant. ``variant``, if given, is set
    first. Returns ``{camera type: sensor class}``: the plugin classes of :mod:`imageform.cameras.plugins`,
    which the plain plugins construct with :func:`plain_properties`.
    """
    import mitsuba as mi

    classes = _sensors.register(variant)
    current = mi.variant()
    if current not in _REGISTERED:
        for kind, cls in classes.items():
            mi.register_sensor(PLAIN_PLUGINS[kind], lambda props, cls=cls: cls(props, plain_properties))
        _REGISTERED[current] = dict(classes)
    return _REGISTERED[current]


def _register_on_import():
    import mitsuba as mi

    if mi.variant() is None:   # no variant yet: register() after mi.set_variant
        return
    register()


_register_on_import()
