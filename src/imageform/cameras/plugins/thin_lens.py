"""
``imageform_si_thin_lens``: the thin lens camera
================================================

An ideal thin lens: a ray's slope changes by ``-h / f`` at the lens (height ``h``).

The estimator is the film sensor's (:mod:`imageform.cameras.plugins.film`). The plain Mitsuba plugin
``imageform_thin_lens`` (mm, degrees, ``unit``: :mod:`imageform.mitsuba`) is this class with another reader.

========================  ===========  ========  ==============================================
parameter                 type         default   meaning
========================  ===========  ========  ==============================================
``focal_length``          float (m)    required  (traversed)
``aperture_diameter``     float (m)    required  the clear aperture (traversed)
``image_distance``        float (m)    required  film behind the lens (traversed)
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
>>> sensor = mi.load_dict({"type": "imageform_si_thin_lens",
...                        "focal_length": 0.05, "aperture_diameter": 0.05 / 2.8,
...                        "image_distance": 0.0526,
...                        "film_width": 0.036, "film_height": 0.024,
...                        "film": {"type": "hdrfilm", "width": 36, "height": 24, "pixel_format": "luminance",
...                                 "rfilter": {"type": "box"}}})
>>> params = mi.traverse(sensor)
>>> params["image_distance"] = 0.0531
>>> _ = params.update()
>>> round(sensor.model.image_distance, 6)
0.0531
"""

from __future__ import annotations

import mitsuba as mi

from .film import FilmSensor

VARIANT = mi.variant()
"""The Mitsuba variant this module's class was built for."""

__all__ = ["ThinLensCamera"]


class ThinLensCamera(FilmSensor):
    """``imageform_si_thin_lens`` (see the module docstring)."""

    KIND = "thin_lens"


# the class bound now: a later import for another variant rebinds the module name, not this plugin
mi.register_sensor("imageform_si_thin_lens", lambda props, cls=ThinLensCamera: cls(props))
