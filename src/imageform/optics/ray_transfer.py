"""
Paraxial ray transfer: one engine for thin lenses and refracting surfaces
=========================================================================

A paraxial ray is ``(y, w)``: its height and its reduced slope ``w = n u``. A system is a row of *elements*, each
of power ``phi``, with *reduced gaps* ``tau = t / n`` between neighbours. An element refracts the ray, ``w' = w -
y phi`` (:func:`refract`); a gap transfers it, ``y' = y + tau w`` (:func:`transfer`). Both lens kinds are such rows:

- thin lenses in air (:class:`~imageform.optics.compound.ThinLensSystem`): ``phi = 1 / f``, ``tau`` the distance
  to the next lens (Notes eq. 11);
- the refracting surfaces of a real lens (:mod:`~imageform.optics.lens.paraxial`): ``phi = c (n' - n)`` with ``c``
  the paraxial curvature, ``tau = t / n'`` in the medium behind the surface (Smith ch. 2).

The steps are linear, so a run of them is a 2x2 matrix ``[[A, B], [C, D]]`` of unit determinant
(:func:`system_matrix`, built from the same two steps: :func:`step_matrix`); :func:`ray` carries one ray (or
arrays of them, numpy or Dr.Jit: differentiable) through every element. Reading the matrix (focal length ``-1 /
C``, focal and principal points, conjugates, pupils) is the callers' business.

References
----------
:cite:`Smith2008` W. J. Smith, *Modern Optical Engineering*, 4th ed. (2008), ch. 2-4 (the ``y``-``nu`` paraxial
ray trace, refraction ``nu' = nu - y phi``, transfer ``y' = y + t nu' / n'``).
:cite:`Hecht2017` E. Hecht, *Optics*, 5th ed., sec. 6.2 (matrix methods).
:cite:`Notes` Optics notes, eqs. (11), (31)-(35).
"""

from __future__ import annotations

import numpy as np

__all__ = ["refract", "transfer", "step_matrix", "system_matrix", "ray"]


def refract(y, w, power):
    """Refraction by an element of ``power``: ``(y, w - y phi)``.

    >>> refract(2.0, 0.0, 0.5)
    (2.0, -1.0)
    """
    return y, w - y * power


def transfer(y, w, gap):
    """Transfer over a reduced gap ``tau``: ``(y + tau w, w)``.

    >>> transfer(2.0, -1.0, 0.5)
    (1.5, -1.0)
    """
    return y + gap * w, w


def step_matrix(step, value) -> np.ndarray:
    """The matrix of one linear step (:func:`refract` or :func:`transfer` with its ``value``): its images of
    ``(1, 0)`` and ``(0, 1)`` as columns.

    >>> step_matrix(refract, 0.5).tolist(), step_matrix(transfer, 0.25).tolist()
    ([[1.0, 0.0], [-0.5, 1.0]], [[1.0, 0.25], [0.0, 1.0]])
    """
    a = step(1.0, 0.0, value)
    b = step(0.0, 1.0, value)
    return np.array([[a[0], b[0]], [a[1], b[1]]], float)


def system_matrix(powers, gaps, first: int = 0, last: int | None = None) -> np.ndarray:
    """The matrix from just before element ``first`` to just after element ``last`` (default the last one):
    refraction by each element, transfer over ``gaps[k]`` (the reduced gap from element ``k`` to ``k + 1``)
    between them.

    >>> m = system_matrix([10.0, 10.0], [0.05])       # two f = 100 mm lenses 50 mm apart
    >>> round(float(-1 / m[1, 0]), 12)                 # f = f1 f2 / (f1 + f2 - L)
    0.066666666667
    """
    last = len(powers) - 1 if last is None else last
    m = step_matrix(refract, powers[first])
    for k in range(first + 1, last + 1):
        # one element at a time, its gap and its refraction together: two thin lenses f1 + f2 apart give C = 0
        # exactly (afocal) when every product is exact
        m = (step_matrix(refract, powers[k]) @ step_matrix(transfer, gaps[k - 1])) @ m
    return m


def ray(powers, gaps, y, w):
    """Heights at every element and reduced slopes after it of the ray ``(y, w)`` just before the first element:
    refraction, then transfer to the next element. Generic over the numbers it is given (floats, numpy or Dr.Jit
    arrays). Returns two lists.

    >>> ray([10.0, 10.0], [0.05], 1.0, 0.0)            # entering parallel: -1 / f leaves the second lens
    ([1.0, 0.5], [-10.0, -15.0])
    """
    heights, slopes = [], []
    for k, power in enumerate(powers):
        heights.append(y)
        y, w = refract(y, w, power)
        slopes.append(w)
        if k < len(gaps):
            y, w = transfer(y, w, gaps[k])
    return heights, slopes
