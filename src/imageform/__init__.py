"""
imageform
=========

A physically based image-formation simulator: every model of the reference
optics notes implemented twice, as an analytic model (:mod:`imageform.optics`,
pure numpy) and as a physical simulation in Mitsuba 3 (film-plane irradiance
sensors in :mod:`imageform.cameras`), compared by a validation suite.

``import imageform`` is cheap: Mitsuba is imported only by the modules that
render.
"""

from ._version import __version__

__all__ = ["__version__"]
