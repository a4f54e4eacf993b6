"""
``imageform_si_thick_lens``: thick lens camera
==============================================

An ideal thick lens: a thin lens whose two principal planes lie ``principal_plane_separation`` apart (the rear one behind the front one). The estimator is the film sensor's (:mod:`imageform.cameras.plugins.film`); the plain Mitsuba plugin
``imageform_thick_lens`` (mm, degrees, ``unit``) is this class with :mod:`imageform.mitsuba`'s reader.

=============================  ===========  ===========  ============================================
parameter                    type        default      meaning
=============================  ===========  ===========  ============================================
``focal_length``             float (m)   required     (traversed, differentiable)
``aperture_diameter``        float (m)   required     (traversed, differentiable)
``image_distance``           float (m)   required     film distance behind the rear principal plane (traversed)
``principal_plane_separation`` float (m) 0            (traversed, differentiable)
``film_width``, ``film_height``  float (m)   required     the film's size
``shift_u``, ``shift_v``     float (m)   0            film shift (traversed, differentiable)
``tilt_0``, ``tilt_1``       float (rad) 0            film tilt (traversed, differentiable)
``readout``                  string      "upright"    "upright" or "as_formed"
``diffraction``              bool        false        the stop's Fraunhofer spread
``wavelength``               float (m)   550e-9       with ``diffraction`` (mono and rgb variants)
``to_world``                 transform   identity     columns: right, up, forward, position (traversed)
``film``, ``sampler``        objects                  an ``hdrfilm`` of the camera's pixels, box filter
=============================  ===========  ===========  ============================================

Every traversed parameter is a ``mi.Float`` (``mi.ParamFlags.Differentiable``); ``parameters_changed`` rebuilds
the camera model and the kernel's numbers from it.

Examples
--------
>>> import mitsuba as mi                                                   # doctest: +SKIP
>>> from imageform.cameras import register                                 # doctest: +SKIP
>>> register("llvm_ad_mono")                                               # doctest: +SKIP
>>> sensor = mi.load_dict({"type": "imageform_si_thick_lens", "focal_length": 0.05, "aperture_diameter": 0.05 / 2.8, "image_distance": 0.053, "principal_plane_separation": 0.01,    # doctest: +SKIP
...                        "film_width": 0.036, "film_height": 0.024,
...                        "film": {"type": "hdrfilm", "width": 36, "height": 24, "rfilter": {"type": "box"}}})
>>> params = mi.traverse(sensor)                                           # doctest: +SKIP
>>> params["image_distance"] = params["image_distance"] * 1.01             # doctest: +SKIP
>>> params.update()                                                        # doctest: +SKIP
"""

from __future__ import annotations

import mitsuba as mi

from .film import FilmSensor

VARIANT = mi.variant()
"""The Mitsuba variant this module's class was built for."""

__all__ = ["ThickLensCamera"]


class ThickLensCamera(FilmSensor):
    """``imageform_si_thick_lens`` (see the module docstring)."""

    KIND = "thick_lens"


# the class bound now: a later import for another variant rebinds the module name, not this plugin
mi.register_sensor("imageform_si_thick_lens", lambda props, cls=ThickLensCamera: cls(props))
