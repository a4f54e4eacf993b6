"""
imageform.cameras: physical cameras for Mitsuba 3
=================================================

- :mod:`~imageform.cameras.model`: the camera geometry (pure numpy) and its
  predictions, asked of :mod:`imageform.optics`;
- :mod:`~imageform.cameras.plugins`: the Mitsuba sensor plugins, one class per file
  (:class:`~imageform.cameras.plugins.film.FilmSensor`, the film-plane irradiance estimator, camera and
  light tracing; ``pinhole``, ``thin_lens``, ``thick_lens``, ``compound``, ``lens``), with ``traverse`` and
  ``parameters_changed`` (imported once a Mitsuba variant is set);
- :mod:`~imageform.cameras.sensors`: what the plugins share, in numpy: their properties, their traversed
  parameters and the kernel's numbers, and their registration per variant;
- :mod:`~imageform.cameras.lens_sensor`: the ``lens`` camera's sampling region and camera-ray trace,
  generic over the Dr.Jit array type (the plugin and the analysis share them);
- :mod:`~imageform.cameras.render`: renders of a camera model in independent
  batches, for measurements (imported on use).

This package index re-exports the camera model (:class:`CameraModel`,
:class:`Element`, :class:`Film`, :data:`CAMERA_TYPES`, :data:`READOUTS`), the
plugin registration (:data:`PLUGINS`, :func:`register`,
:func:`world_from_camera_matrix`) and two helpers: :func:`film_dict` (the
``hdrfilm`` entry) and :func:`sensor_dict`, which turns a
:class:`~imageform.cameras.model.CameraModel` and a pose into the ``sensor``
entry of a Mitsuba scene dict.

Examples
--------
>>> from imageform import cameras
>>> "lens" in cameras.CAMERA_TYPES and "sensor_dict" in cameras.__all__
True
"""

from __future__ import annotations

from .model import CAMERA_TYPES, READOUTS, CameraModel, Element, Film
from .sensors import PLUGINS, properties_from_model, register, world_from_camera_matrix

__all__ = ["CAMERA_TYPES", "READOUTS", "CameraModel", "Element", "Film", "PLUGINS", "register",
           "film_dict", "sensor_dict", "world_from_camera_matrix"]


def film_dict(model: CameraModel, pixel_format: str = "luminance", bands: dict | None = None) -> dict:
    """``hdrfilm`` for measurement renders: float32, box filter, the camera's pixel count.

    With ``bands`` (spectral variants: ``{channel name: Mitsuba spectrum entry}``) a ``specfilm`` instead, one
    channel per band in the order given (name them so that their sorted order is that order): each channel
    integrates the film's spectral value against its band, ``int f(l) band(l) dl``, with wavelengths sampled
    in proportion to the sum of the bands (Mitsuba's ``specfilm``).
    """
    w, h = model.film.pixels
    if bands:
        names = list(bands)
        if names != sorted(names):
            raise ValueError(f"bands = {names} is invalid: names must be in sorted order (specfilm sorts them)")
        return {"type": "specfilm", "width": int(w), "height": int(h), "component_format": "float32",
                "rfilter": {"type": "box"}, "sample_border": False, **bands}
    return {"type": "hdrfilm", "width": int(w), "height": int(h), "pixel_format": pixel_format,
            "component_format": "float32", "rfilter": {"type": "box"}, "sample_border": False}


def sensor_dict(model: CameraModel, position=(0, 0, 0), look_at=(0, 0, 1), up=(0, 1, 0), *,
                spp: int = 64, seed: int = 0, sampler: str = "independent", pixel_format: str = "luminance",
                bands: dict | None = None) -> dict:
    """The scene dict entry of a physical camera (registers the plugins for the current variant); ``bands``:
    a spectral film's channels (:func:`film_dict`)."""
    import mitsuba as mi

    register()
    if isinstance(spp, bool) or not isinstance(spp, int) or spp < 1:
        raise ValueError(f"spp = {spp!r} is out of range: must be an integer >= 1")
    entry = properties_from_model(model)
    entry["to_world"] = mi.ScalarTransform4f(world_from_camera_matrix(position, look_at, up))
    entry["film"] = film_dict(model, pixel_format, bands)
    entry["sampler"] = {"type": sampler, "sample_count": spp, "seed": seed}
    return entry
