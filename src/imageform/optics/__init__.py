"""
imageform.optics: the analytic model
====================================

Pure numpy (and scipy), SI units, vectorised. One module per topic of the
reference optics notes, and the models that go beyond them:

- :mod:`~imageform.optics.pinhole`: eqs. (1)-(10);
- :mod:`~imageform.optics.thin_lens`: eqs. (11)-(16), Examples 1-2;
- :mod:`~imageform.optics.depth_of_field`: eqs. (17)-(19), Example 3;
- :mod:`~imageform.optics.tilted_planes`: eqs. (23)-(26), Example 4;
- :mod:`~imageform.optics.imaging_3d`: eqs. (20)-(22);
- :mod:`~imageform.optics.illuminance`: eqs. (27)-(30), Examples 5-6, exact forms;
- :mod:`~imageform.optics.compound`: eqs. (31)-(35), thick lens, thin-lens systems;
- :mod:`~imageform.optics.ray_transfer`: the one paraxial engine (elements of power ``phi``, reduced gaps),
  of thin-lens systems and of real lenses' surfaces;
- :mod:`~imageform.optics.photometry`: lux and cd/m^2 <-> W/m^2 and W m^-2 sr^-1;
- :mod:`~imageform.optics.examples`: the worked examples, computed;
- :mod:`~imageform.optics.diffraction`: the wave-optics limit: Airy pattern, encircled energy, the
  diffraction-limited MTF, the Fresnel point spread function of a lens or a pinhole;
- :mod:`~imageform.optics.glass`: optical media, refractive index against wavelength (catalogue glasses);
- :mod:`~imageform.optics.lens`: real lenses: prescriptions, first-order data, real-ray analysis.

The first nine are imported with the package; ``examples``, ``diffraction``,
``glass`` and ``lens`` on first use (``imageform.optics.lens`` or ``from
imageform.optics import lens`` both work), so that ``import imageform.optics``
stays cheap.

This package never imports mitsuba. Where a printed formula is wrong, the
model implements the correct physics and keeps the printed form as an
``*_as_printed`` function; ``docs/errata.md`` gives the derivations.

Examples
--------
>>> from imageform import optics
>>> optics.LAZY
('examples', 'diffraction', 'glass', 'lens')
>>> optics.lens.__name__
'imageform.optics.lens'
"""

import importlib

from . import (
    compound,
    depth_of_field,
    illuminance,
    imaging_3d,
    photometry,
    pinhole,
    ray_transfer,
    thin_lens,
    tilted_planes,
)

__all__ = ["compound", "depth_of_field", "illuminance", "imaging_3d", "photometry", "pinhole", "ray_transfer",
           "thin_lens", "tilted_planes", "examples", "diffraction", "glass", "lens"]

LAZY = ("examples", "diffraction", "glass", "lens")
"""The modules imported on first use (attribute access or ``from imageform.optics import ...``)."""

EAGER = tuple(name for name in __all__ if name not in LAZY)
"""The modules imported with the package."""


def __getattr__(name):
    if name in LAZY:
        module = importlib.import_module(f".{name}", __name__)
        globals()[name] = module
        return module
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(LAZY))
