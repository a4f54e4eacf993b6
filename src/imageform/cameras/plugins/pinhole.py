"""
``imageform_si_pinhole``: the pinhole camera
============================================

A circular hole in an opaque plane. ``aperture_diameter = 0`` is the ideal pinhole limit:
its pixels hold irradiance per unit hole area, and its aperture is traversed as not differentiable.

The estimator is the film sensor's (:mod:`imageform.cameras.plugins.film`). The plain Mitsuba plugin
``imageform_pinhole`` (mm, degrees, ``unit``: :mod:`imageform.mitsuba`) is this class with another reader.

========================  ===========  ========  ==============================================
parameter                 type         default   meaning
========================  ===========  ========  ==============================================
``aperture_diameter``     float (m)    required  the hole's diameter (traversed)
``image_distance``        float (m)    required  film behind the hole (traversed)
``film_width``            float (m)    required  the film's width
``film_height``           float (m)    required  the film's height
``shift_u``, ``shift_v``  float (m)    0         film shift (traversed, differentiable)
``tilt_0``, ``tilt_1``    float (rad)  0         film tilt (traversed, differentiable)
``readout``               string       upright   ``upright`` or ``as_formed``
``diffraction``           bool         false     the stop's Fraunhofer spread
``wavelength``            float (m)    550e-9    with ``diffraction`` (mono, rgb variants)
``to_world``              transform    identity  right, up, forward, position (traversed)
``film``, ``sampler``     objects                ``hdrfilm`` of the camera's pixels, box filter
========================  ===========  ========  ==============================================

Every parameter marked *traversed* is a ``mi.Float`` in ``mi.traverse`` (``mi.ParamFlags.Differentiable``);
``parameters_changed`` rebuilds the camera model and the kernel's numbers from the new values.

Examples
--------
>>> import mitsuba as mi
>>> from imageform.cameras import register
>>> from imageform.variants import select_variant
>>> mi.set_variant(select_variant("mono"))
>>> _ = register()
>>> sensor = mi.load_dict({"type": "imageform_si_pinhole",
...                        "aperture_diameter": 1e-3, "image_distance": 0.05,
...                        "film_width": 0.036, "film_height": 0.024,
...                        "film": {"type": "hdrfilm", "width": 36, "height": 24, "pixel_format": "luminance",
...                                 "rfilter": {"type": "box"}}})
>>> params = mi.traverse(sensor)
>>> params["image_distance"] = 0.06
>>> _ = params.update()
>>> round(sensor.model.image_distance, 6)
0.06
"""

from __future__ import annotations

import mitsuba as mi

from .film import FilmSensor

VARIANT = mi.variant()
"""The Mitsuba variant this module's class was built for."""

__all__ = ["PinholeCamera"]


class PinholeCamera(FilmSensor):
    """``imageform_si_pinhole`` (see the module docstring)."""

    KIND = "pinhole"


# the class bound now: a later import for another variant rebinds the module name, not this plugin
mi.register_sensor("imageform_si_pinhole", lambda props, cls=PinholeCamera: cls(props))
