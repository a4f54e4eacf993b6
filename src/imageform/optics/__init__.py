"""
imageform.optics: the analytic model
====================================

Pure numpy, SI units, vectorised. One module per topic of the reference notes
(the reference optics notes):

- :mod:`~imageform.optics.pinhole`: eqs. (1)-(10);
- :mod:`~imageform.optics.thin_lens`: eqs. (11)-(16), Examples 1-2;
- :mod:`~imageform.optics.depth_of_field`: eqs. (17)-(19), Example 3;
- :mod:`~imageform.optics.tilted_planes`: eqs. (23)-(26), Example 4;
- :mod:`~imageform.optics.imaging_3d`: eqs. (20)-(22);
- :mod:`~imageform.optics.illuminance`: eqs. (27)-(30), Examples 5-6, exact forms;
- :mod:`~imageform.optics.compound`: eqs. (31)-(35), thick lens, ray transfer;
- :mod:`~imageform.optics.photometry`: lux and cd/m^2 <-> W/m^2 and W m^-2 sr^-1;
- :mod:`~imageform.optics.examples`: the worked examples, computed.

This package never imports mitsuba. Where a printed formula is wrong, the
model implements the correct physics and keeps the printed form as an
``*_as_printed`` function; ``docs/errata.md`` gives the derivations.
"""

from . import (
    compound,
    depth_of_field,
    illuminance,
    imaging_3d,
    photometry,
    pinhole,
    thin_lens,
    tilted_planes,
)

__all__ = [
    "compound",
    "depth_of_field",
    "illuminance",
    "imaging_3d",
    "photometry",
    "pinhole",
    "thin_lens",
    "tilted_planes",
]
