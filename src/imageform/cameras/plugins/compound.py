"""
``imageform_si_compound``: the compound camera
==============================================

A chain of ideal thin lenses, front element first; every element's rim vignettes.

The estimator is the film sensor's (:mod:`imageform.cameras.plugins.film`). The plain Mitsuba plugin
``imageform_compound`` (mm, degrees, ``unit``: :mod:`imageform.mitsuba`) is this class with another reader.

===========================  ===========  ========  ==============================================
parameter                    type         default   meaning
===========================  ===========  ========  ==============================================
``elements``                 string       required  ``f,behind,diameter; ...`` (m), front first
``image_distance``           float (m)    required  film behind the last element (traversed)
``elements.K.focal_length``  float (m)              element K's focal length (traversed)
``elements.K.behind``        float (m)              element K's place, K > 0 (traversed)
``elements.K.diameter``      float (m)              element K's clear aperture (traversed)
``film_width``               float (m)    required  the film's width
``film_height``              float (m)    required  the film's height
``shift_u``, ``shift_v``     float (m)    0         film shift (traversed, differentiable)
``tilt_0``, ``tilt_1``       float (rad)  0         film tilt (traversed, differentiable)
``readout``                  string       upright   ``upright`` or ``as_formed``
``diffraction``              bool         false     the stop's Fraunhofer spread
``wavelength``               float (m)    550e-9    with ``diffraction`` (mono, rgb variants)
``to_world``                 transform    identity  right, up, forward, position (traversed)
``film``, ``sampler``        objects                ``hdrfilm`` of the camera's pixels, box filter
===========================  ===========  ========  ==============================================

Every parameter marked *traversed* is a ``mi.Float`` in ``mi.traverse`` (``mi.ParamFlags.Differentiable``);
``parameters_changed`` rebuilds the camera model and the kernel's numbers from the new values.

Examples
--------
>>> import mitsuba as mi
>>> from imageform.cameras import register
>>> from imageform.variants import select_variant
>>> mi.set_variant(select_variant("mono"))
>>> _ = register()
>>> sensor = mi.load_dict({"type": "imageform_si_compound",
...                        "elements": "0.1,0,0.04;0.1,0.05,0.04", "image_distance": 0.03,
...                        "film_width": 0.036, "film_height": 0.024,
...                        "film": {"type": "hdrfilm", "width": 36, "height": 24, "pixel_format": "luminance",
...                                 "rfilter": {"type": "box"}}})
>>> params = mi.traverse(sensor)
>>> params["elements.1.focal_length"] = 0.08
>>> _ = params.update()
>>> [round(f, 6) for f in sensor.model.focal_lengths]
[0.1, 0.08]
"""

from __future__ import annotations

import mitsuba as mi

from .film import FilmSensor

VARIANT = mi.variant()
"""The Mitsuba variant this module's class was built for."""

__all__ = ["CompoundCamera"]


class CompoundCamera(FilmSensor):
    """``imageform_si_compound`` (see the module docstring)."""

    KIND = "compound"


# the class bound now: a later import for another variant rebinds the module name, not this plugin
mi.register_sensor("imageform_si_compound", lambda props, cls=CompoundCamera: cls(props))
