"""
Argument validation shared by the analytic model
================================================

Every public function of :mod:`imageform.optics` checks its inputs with these
helpers, so that bad input fails with one uniform message that names the
parameter, the offending value and the valid range::

    ValueError: focal_length = 0.0 is out of range: must be non-zero and finite

Nothing is clamped or silently ignored.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = [
    "as_float_array",
    "check",
    "positive",
    "nonnegative",
    "nonzero",
    "finite",
    "positive_or_infinite",
    "wavelength",
    "vectors",
    "result",
]


def _describe(value: np.ndarray, bad: np.ndarray) -> str:
    """The offending value(s) as text: the scalar, or the first bad element."""
    if value.ndim == 0:
        return repr(float(value))
    index = tuple(int(i) for i in np.argwhere(bad)[0])
    return f"{float(value[index])!r} (at index {index})"


def as_float_array(value: Any, name: str) -> np.ndarray:
    """``value`` as a float64 array; NaN is always rejected.

    Parameters
    ----------
    value
        Scalar or array-like.
    name
        Parameter name used in the error message.
    """
    try:
        raw = np.asarray(value)
        if raw.dtype.kind in "USV":   # np.asarray("50", float) would take the text "50" as 50 m
            raise ValueError(f"{name} = {value!r} is text: must be a real number or array of real numbers "
                             "(SI units)")
        array = raw.astype(np.float64)
    except (TypeError, ValueError) as error:
        if isinstance(error, ValueError) and str(error).startswith(f"{name} = "):
            raise
        raise ValueError(f"{name} = {value!r} is not a real number or array of real numbers") from error
    nan = np.isnan(array)
    if np.any(nan):
        raise ValueError(f"{name} = {_describe(array, nan)} is out of range: NaN is not allowed")
    return array


def check(array: np.ndarray, ok: np.ndarray, name: str, valid: str) -> np.ndarray:
    """Raise ``ValueError`` unless every element satisfies ``ok``."""
    bad = ~np.asarray(ok, dtype=bool)
    if np.any(bad):
        bad = np.broadcast_to(bad, array.shape) if bad.shape != array.shape else bad
        raise ValueError(f"{name} = {_describe(array, bad)} is out of range: must be {valid}")
    return array


def positive(value: Any, name: str) -> np.ndarray:
    """``value`` > 0 and finite."""
    array = as_float_array(value, name)
    return check(array, (array > 0) & np.isfinite(array), name, "> 0 and finite")


def positive_or_infinite(value: Any, name: str) -> np.ndarray:
    """``value`` > 0; +inf allowed (an infinite conjugate)."""
    array = as_float_array(value, name)
    return check(array, array > 0, name, "> 0 (+inf allowed)")


WAVELENGTH_RANGE = (1e-8, 1e-4)
"""The plausible vacuum wavelengths (m), 10 nm (far ultraviolet) to 100 um (far infrared): a value outside
is a unit mistake (550 for 550 nm gives a 5 km Airy disk)."""


def wavelength(value: Any, name: str = "wavelength") -> np.ndarray:
    """A wavelength in metres, within :data:`WAVELENGTH_RANGE`."""
    array = as_float_array(value, name)
    low, high = WAVELENGTH_RANGE
    return check(array, (array >= low) & (array <= high), name,
                 f"a wavelength in metres, {low:g} to {high:g} m (550 nm is 550e-9)")


def nonnegative(value: Any, name: str) -> np.ndarray:
    """``value`` >= 0 and finite."""
    array = as_float_array(value, name)
    return check(array, (array >= 0) & np.isfinite(array), name, ">= 0 and finite")


def nonzero(value: Any, name: str) -> np.ndarray:
    """``value`` != 0 and finite (focal lengths: negative means diverging)."""
    array = as_float_array(value, name)
    return check(array, (array != 0) & np.isfinite(array), name, "non-zero and finite")


def finite(value: Any, name: str) -> np.ndarray:
    """Any finite real number."""
    array = as_float_array(value, name)
    return check(array, np.isfinite(array), name, "finite")


def vectors(value: Any, name: str, length: int) -> np.ndarray:
    """Finite array of ``length``-vectors (trailing axis of that length)."""
    array = finite(value, name)
    if array.ndim == 0 or array.shape[-1] != length:
        raise ValueError(f"{name} has shape {array.shape}: must be an array of {length}-vectors "
                         f"(trailing axis of length {length})")
    return array


def result(array: np.ndarray) -> float | np.ndarray:
    """Return a Python float for 0-d results, the array otherwise."""
    array = np.asarray(array)
    return float(array) if array.ndim == 0 else array
