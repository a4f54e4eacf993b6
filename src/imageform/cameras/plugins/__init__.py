"""
imageform's camera plugins for Mitsuba 3, one per file
======================================================

==============================  ======================================  ===============================
plugin (SI properties)          class                                   module
==============================  ======================================  ===============================
(base, not registered)          :class:`~.film.FilmSensor`              :mod:`~.film`
``imageform_si_pinhole``        :class:`~.pinhole.PinholeCamera`        :mod:`~.pinhole`
``imageform_si_thin_lens``      :class:`~.thin_lens.ThinLensCamera`     :mod:`~.thin_lens`
``imageform_si_thick_lens``     :class:`~.thick_lens.ThickLensCamera`   :mod:`~.thick_lens`
``imageform_si_compound``       :class:`~.compound.CompoundCamera`      :mod:`~.compound`
``imageform_si_lens``           :class:`~.lens.LensCamera`              :mod:`~.lens`
==============================  ======================================  ===============================

As Mitsuba's own Python plugins (``mitsuba/python/ad/integrators``), each module defines its class at module
level on the current variant's ``mi.Sensor`` and registers it at its bottom; :func:`load` imports the modules,
and imports them again after ``mi.set_variant``. Use :func:`imageform.cameras.register` (it calls :func:`load`
once per variant); the plain plugins in mm (``imageform_thin_lens`` ...) are :mod:`imageform.mitsuba`'s, the
same classes with another properties reader.
"""

from __future__ import annotations

import importlib
import sys

import mitsuba as mi

__all__ = ["MODULES", "load"]

MODULES = {"pinhole": "pinhole", "thin_lens": "thin_lens", "thick_lens": "thick_lens", "compound": "compound",
           "lens": "lens"}
"""The plugin module of each camera type (the base :mod:`~.film` is imported first)."""

_CLASSES = {"pinhole": "PinholeCamera", "thin_lens": "ThinLensCamera", "thick_lens": "ThickLensCamera",
            "compound": "CompoundCamera", "lens": "LensCamera"}


def load() -> dict[str, type]:
    """Import the plugin modules for the current Mitsuba variant (again, if they were built for another) and
    return ``{camera type: class}``; importing a module registers its plugin."""
    if mi.variant() is None:
        raise RuntimeError("no Mitsuba variant is set: call mi.set_variant first")
    out = {}
    for name in ("film", *MODULES.values()):
        full = f"{__name__}.{name}"
        loaded = full in sys.modules
        module = importlib.import_module(full)
        if loaded and module.VARIANT != mi.variant():
            module = importlib.reload(module)
        out[name] = module
    return {kind: getattr(out[name], _CLASSES[kind]) for kind, name in MODULES.items()}
