"""
What a render needs of the machine's memory
===========================================

The estimates a render, a light-traced render, a sweep, the EMVA 1288 series and simulate check before any
work: a film's peak bytes by variant kind (measured), and the memory this process may still use.
"""

from __future__ import annotations

import os

__all__ = ["MEMORY_BASE", "MEMORY_PER_PIXEL", "MEMORY_FRACTION", "memory_estimate", "available_memory"]

MEMORY_BASE = 250e6
"""Bytes of a render process before its film (Mitsuba, LLVM, the scene): measured 120-240 MB."""

MEMORY_PER_PIXEL = {"mono": 50, "rgb": 125, "spectral": 170, "colour": 225}
"""Peak bytes per film pixel of one render: Mitsuba's image block and developed film, the float64
accumulation and the float32 result (measured with /usr/bin/time at 2048^2 and 4096^2 px: 43-49, 121 and
164 bytes per pixel). ``colour``: a colour sensor's render (the four-band ``specfilm`` and the DN of its
mosaic), measured the same way between 1024^2 and 2048^2 px: 223 bytes per pixel (spectral XYZ film without a
sensor, same run: 169)."""


MEMORY_FRACTION = 0.8
"""Share of the available memory a render may plan to use (the estimate's own error and the system's margin)."""


def memory_estimate(pixels: int, kind: str) -> float:
    """Estimated peak bytes of rendering a film of ``pixels`` pixels in a ``kind`` variant."""
    return MEMORY_BASE + MEMORY_PER_PIXEL[kind] * pixels


def available_memory() -> float:
    """Bytes this process may still use: MemAvailable of /proc/meminfo (else physical memory)."""
    try:
        with open("/proc/meminfo") as handle:
            for line in handle:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024
    except OSError:
        pass

    return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
