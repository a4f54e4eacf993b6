"""
The imports kept lazy, each for a measured reason
=================================================

Every other import of imageform is at the top of its module. These libraries are imported on first use
because a render or a command that does not need them should not pay for them (import times measured on
2 cores, warm disk cache):

- :func:`colour`: colour-science, about 1.1 s (spectra, colour sensors, the ISP's colour maths);
- :func:`colour_demosaicing`: colour-demosaicing, which imports colour-science too (the ISP's demosaicing).

Mitsuba and Dr.Jit are imported through :mod:`imageform.variants` (choosing a variant is itself the
lazy step); matplotlib through :mod:`imageform.figures`; Dask through :mod:`imageform.sweeps`.
"""

from __future__ import annotations

import functools
import warnings

__all__ = ["colour", "colour_demosaicing"]


@functools.cache
def colour():
    """The ``colour`` (colour-science) module, imported once with its import-time warnings silenced."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import colour as module  # lazy: about 1.1 s
    return module


@functools.cache
def colour_demosaicing():
    """The ``colour_demosaicing`` module (imports colour-science as well)."""
    colour()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import colour_demosaicing as module  # lazy: imports colour-science
    return module
