"""
Optical media: refractive index against wavelength
==================================================

A :class:`Medium` gives the refractive index ``n(lambda)`` of the space behind a
lens surface: air, a catalogue glass (the Schott, Ohara, Hoya and CDGM catalogues
of the ``opticalglass`` package, read offline), or a glass given by its d-line
index ``n_d`` and Abbe number ``V_d``.

Conventions
-----------
- Wavelengths in metres inside (nm only at the edges: names end in ``_nm``).
- Air is the reference medium, ``n = 1`` exactly: lens data (catalogues,
  prescriptions) give indices relative to air, and the scene around the lens is air.
- The d line is helium's 587.5618 nm, F and C are hydrogen's 486.1327 and
  656.2725 nm (Fraunhofer lines as used for ``V_d = (n_d - 1) / (n_F - n_C)``).
- :data:`TABLE_WAVELENGTHS_NM` (360 to 830 nm, 1 nm) is the grid on which every
  medium is tabulated. The analytic model interpolates it with a cubic spline
  (below 1e-12); spectral renders interpolate it linearly (a glass's second
  derivative is below 2e-7 per nm^2 in the visible, so the error of linear
  interpolation is below 3e-8 in index).

An ``n_d, V_d`` glass follows Cauchy's two-term formula ``n = A + B / lambda^2``
with ``A, B`` chosen so that it passes through ``n_d`` and has
``n_F - n_C = (n_d - 1) / V_d`` (:func:`cauchy_coefficients`); without ``V_d`` it has
no dispersion.

References
----------
:cite:`Schott2016` SCHOTT, *TIE-29: Refractive index and dispersion* (2016): the
Sellmeier formula of the catalogues, the Abbe number.
:cite:`Smith2008` W. J. Smith, *Modern Optical Engineering*, 4th ed. (2008), sec. 7.2
(Cauchy's formula, the Fraunhofer lines).
"""

from __future__ import annotations

import difflib
import functools
import logging
import math
import warnings
from dataclasses import dataclass

import numpy as np

__all__ = ["D_LINE", "F_LINE", "C_LINE", "TABLE_WAVELENGTHS_NM", "CATALOGUES", "Medium", "AIR", "catalogue_glass",
           "abbe_glass", "fixed_index", "cauchy_coefficients", "catalogue_names"]

D_LINE = 587.5618e-9
"""Helium d line (m)."""
F_LINE = 486.1327e-9
"""Hydrogen F line (m)."""
C_LINE = 656.2725e-9
"""Hydrogen C line (m)."""

TABLE_WAVELENGTHS_NM = np.arange(360.0, 831.0, 1.0)
"""The wavelength grid (nm) on which media are tabulated for spectral renders."""

CATALOGUES = ("Schott", "Ohara", "Hoya", "CDGM")
"""Catalogues searched for a bare glass name, in this order; ``"OHARA:S-LAH66"`` names one."""


@dataclass(frozen=True)
class Medium:
    """A medium's index against wavelength, tabulated on :data:`TABLE_WAVELENGTHS_NM`.

    Attributes
    ----------
    name : str
        ``"air"``, the catalogue glass (``"SCHOTT:N-BK7"``) or ``"n=1.67,V=55"``.
    n_d : float
        Index at the d line (exact, not interpolated).
    table : tuple of float
        ``n`` at each wavelength of :data:`TABLE_WAVELENGTHS_NM`.
    """

    name: str
    n_d: float
    table: tuple

    @property
    def is_air(self) -> bool:
        return self.name == "air"

    @functools.cached_property
    def dispersive(self) -> bool:
        """Whether the index varies with wavelength."""
        return len(set(self.table)) > 1

    def index(self, wavelength=D_LINE):
        """Refractive index at ``wavelength`` (m; array or scalar); the d line gives ``n_d`` exactly.

        >>> g = abbe_glass(1.5168, 64.17)
        >>> round(float(g.index(F_LINE) - g.index(C_LINE)), 7)     # (n_d - 1) / V_d
        0.0080536
        """
        lam = np.asarray(wavelength, float)
        nm = lam * 1e9
        if np.any(~np.isfinite(nm)) or np.any((nm < TABLE_WAVELENGTHS_NM[0]) | (nm > TABLE_WAVELENGTHS_NM[-1])):
            raise ValueError(f"wavelength = {nm!r} nm is out of range: must be in [{TABLE_WAVELENGTHS_NM[0]:g}, "
                             f"{TABLE_WAVELENGTHS_NM[-1]:g}] nm")
        values = _spline(self.table)(nm) if self.dispersive else np.full(nm.shape, self.n_d)
        values = np.where(lam == D_LINE, self.n_d, values)
        return values if values.ndim else float(values)

    def abbe_number(self) -> float:
        """``V_d = (n_d - 1) / (n_F - n_C)`` (``inf`` without dispersion)."""
        spread = self.index(F_LINE) - self.index(C_LINE)
        return math.inf if spread == 0 else (self.n_d - 1.0) / spread

    def to_json(self) -> dict:
        return {"name": self.name, "n_d": self.n_d, "table": list(self.table)}

    @classmethod
    def from_json(cls, data: dict) -> "Medium":
        return cls(str(data["name"]), float(data["n_d"]), tuple(float(x) for x in data["table"]))


AIR = Medium("air", 1.0, tuple([1.0] * len(TABLE_WAVELENGTHS_NM)))


@functools.lru_cache(maxsize=256)
def _spline(table: tuple):
    """A cubic spline through a tabulated index (error ~ h^4 n^(4) / 384: below 1e-12 on the 1 nm grid)."""
    from scipy.interpolate import CubicSpline

    return CubicSpline(TABLE_WAVELENGTHS_NM, np.asarray(table))


def _check_glass_index(n_d, name):
    if not (isinstance(n_d, (int, float)) and not isinstance(n_d, bool) and math.isfinite(n_d)):
        raise ValueError(f"{name} = {n_d!r} is invalid: must be a number (the d-line index)")
    if not n_d > 1.0:
        raise ValueError(f"{name} = {n_d!r} is out of range: a glass needs an index > 1 (use material = \"air\" "
                         "for air)")
    if not n_d < 5.0:
        raise ValueError(f"{name} = {n_d!r} is out of range: must be < 5 (no optical glass comes near)")


def fixed_index(n_d: float, name: str = "n") -> Medium:
    """A medium of one index at every wavelength (no dispersion)."""
    _check_glass_index(n_d, name)
    return Medium(f"n={n_d:g}", float(n_d), tuple([float(n_d)] * len(TABLE_WAVELENGTHS_NM)))


def cauchy_coefficients(n_d: float, abbe: float):
    """``(A, B)`` of ``n = A + B / lambda^2`` (``lambda`` in m) through ``n_d`` with Abbe number ``V_d``.

    ``n_F - n_C = B (1/lambda_F^2 - 1/lambda_C^2) = (n_d - 1)/V_d`` and ``A = n_d - B / lambda_d^2``.

    >>> a, b = cauchy_coefficients(1.5168, 64.17)
    >>> round(a + b / D_LINE**2, 12)
    1.5168
    """
    b = (n_d - 1.0) / abbe / (1.0 / F_LINE**2 - 1.0 / C_LINE**2)
    return n_d - b / D_LINE**2, b


def abbe_glass(n_d: float, abbe: float, name: str = "n") -> Medium:
    """A glass of d-line index ``n_d`` and Abbe number ``abbe`` (Cauchy's two-term dispersion)."""
    _check_glass_index(n_d, name)
    if not (isinstance(abbe, (int, float)) and not isinstance(abbe, bool) and math.isfinite(abbe)):
        raise ValueError(f"abbe = {abbe!r} is invalid: must be a number")
    if not 5.0 <= abbe <= 150.0:
        raise ValueError(f"abbe = {abbe!r} is out of range: must be in [5, 150] (optical glasses lie in 17..95)")
    a, b = cauchy_coefficients(float(n_d), float(abbe))
    lam = TABLE_WAVELENGTHS_NM * 1e-9
    return Medium(f"n={n_d:g},V={abbe:g}", float(n_d), tuple(float(x) for x in a + b / lam**2))


@functools.cache
def _factory():
    logging.getLogger("opticalglass").setLevel(logging.ERROR)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from opticalglass import glassfactory
    return glassfactory


@functools.cache
def catalogue_names(catalogue: str) -> tuple:
    """Every glass name of one catalogue (``"Schott"``, ``"Ohara"``, ``"Hoya"``, ``"CDGM"``)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return tuple(str(n) for n in _factory().get_glass_catalog(catalogue).get_glass_names())


def _catalogue_key(text: str) -> str | None:
    for cat in CATALOGUES:
        if cat.upper() == text.strip().upper():
            return cat
    return None


@functools.cache
def catalogue_glass(name: str) -> Medium:
    """A catalogue glass by name: ``"N-BK7"`` (searched in :data:`CATALOGUES` order) or ``"OHARA:S-LAH66"``.

    Raises
    ------
    ValueError
        An unknown name, with the closest names of the catalogues.

    >>> round(catalogue_glass("N-BK7").n_d, 5)
    1.5168
    """
    if not isinstance(name, str) or not name.strip():
        raise ValueError(f"material = {name!r} is invalid: must be a glass name such as \"N-BK7\" or "
                         "\"OHARA:S-LAH66\", or \"air\"")
    text = name.strip()
    if ":" in text:
        cat_text, glass = text.split(":", 1)
        cat = _catalogue_key(cat_text)
        if cat is None:
            raise ValueError(f"material = {name!r} is invalid: catalogue {cat_text!r} is unknown; must be one of "
                             f"{list(CATALOGUES)}")
        searched = (cat,)
    else:
        glass, searched = text, CATALOGUES
    glass = glass.strip()
    for cat in searched:
        names = catalogue_names(cat)
        match = next((n for n in names if n.upper() == glass.upper()), None)
        if match is None:
            continue

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            medium = _factory().create_glass(match, cat)
            n_d = float(medium.calc_rindex(D_LINE * 1e9))
            table = np.asarray(medium.calc_rindex(TABLE_WAVELENGTHS_NM), float)
        if not (np.all(np.isfinite(table)) and n_d > 1.0):
            raise ValueError(f"material = {name!r} is invalid: the {cat} catalogue gives no usable index over "
                             "360-830 nm")
        return Medium(f"{cat.upper()}:{match}", n_d, tuple(float(x) for x in table))
    pool = [(n, cat) for cat in searched for n in catalogue_names(cat)]
    close = difflib.get_close_matches(glass.upper(), [n.upper() for n, _ in pool], n=5, cutoff=0.5)
    suggestions = []
    for c in close:
        n, cat = next(p for p in pool if p[0].upper() == c)
        suggestions.append(f"{cat.upper()}:{n}")
    hint = f"; closest: {', '.join(suggestions)}" if suggestions else ""
    raise ValueError(f"material = {name!r} is unknown: no such glass in the {'/'.join(searched)} catalogue"
                     f"{'s' if len(searched) > 1 else ''}{hint}")
