"""
Lens prescriptions: surfaces, validation, TOML and pbrt-v4 ``.dat`` files
=========================================================================

A lens is a sequence of refracting surfaces (spheres, planes where the radius is 0, and even aspheres: a
``conic`` and ``aspheric`` polynomial terms on the vertex sphere), front (scene side) first, with exactly one
aperture stop. This module holds the :class:`Surface` and :class:`Prescription`
records, refuses a prescription that is not physical (naming the surface, and the file line for a lens file)
and reads the two file formats; it also writes the TOML one (:func:`prescription_to_toml`,
:func:`write_prescription`: through :mod:`imageform.outputs` and an atomic write), conic and aspheric terms
too. The conventions are in :mod:`imageform.optics.lens`.

A prescription has at most :data:`MAX_SURFACES` surfaces (refused before any work), and its stop must pass
the axial beam from infinity unclipped by every rim (real rays; :data:`STOP_RIM_TOLERANCE`): a prescribed stop
wider than the rims allow is refused, naming the largest that passes (:func:`largest_stop_diameter`).

References
----------
:cite:`Kolb1995` C. Kolb, D. Mitchell, P. Hanrahan, *A realistic camera model for computer graphics*,
SIGGRAPH 1995 (the prescription rows).
:cite:`Smith2008` W. J. Smith, *Modern Optical Engineering*, 4th ed. (2008), ch. 2-4 (the marginal ray).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import tomli_w

from ... import _atomic
from ...outputs import Output, check_outputs
from ...tables import Table, array, decode, number, text
from ...units import MM
from .. import glass as _glass
from ..glass import AIR, D_LINE, Medium
from . import paraxial as _paraxial
from .kernel import trace_lens
from .surfaces import EvenAsphere, KernelSurface, Plane, Sphere

__all__ = ["MAX_SURFACES", "MAX_ASPHERIC_TERMS", "STOP_RIM_TOLERANCE", "Surface", "Prescription",
           "SurfaceTable", "PrescriptionTable", "prescription_from_table",
           "prescription_from_dat", "validate_surfaces", "largest_stop_diameter", "check_stop_fits",
           "stop_diameter_for_f_number",
           "TOML_HEADER", "prescription_to_toml", "write_prescription"]

MAX_SURFACES = 128
"""The most surfaces a prescription may have. Photographic and zoom lenses have under 100. The kernel is unrolled
per surface (one block of vectorised code each), so its compile time grows with the count: the first exit-pupil
bounds of a 30-surface lens take about 2 s, of a 100-surface lens about 20 s (2 shared cores); a longer list is
refused before any work."""

MAX_ASPHERIC_TERMS = 10
"""The most even-asphere coefficients a surface may have (``r^2 .. r^20``): Zemax's ``EVENASPH`` has 8 (``PARM
1..8``), published phone-camera lenses go to ``r^20``; a longer list is refused."""


# ============================================================================================ prescriptions
@dataclass(frozen=True)
class Surface:
    """One surface (SI). ``radius`` 0 is a plane; ``medium`` lies behind it; ``semi_diameter`` is half the clear
    aperture; ``stop`` marks the aperture stop (a plane in air). ``conic`` and ``aspheric`` make it an even asphere,
    ``z(r) = c r^2 / (1 + sqrt(1 - (1 + k) c^2 r^2)) + sum_i a_i r^(2i)`` (:class:`~.surfaces.EvenAsphere`)."""

    radius: float
    thickness: float
    medium: Medium
    semi_diameter: float
    stop: bool = False
    conic: float = 0.0
    """``k`` of the even asphere's sag (0: a sphere, -1: a paraboloid, < -1: a hyperboloid)."""
    aspheric: tuple = ()
    """Coefficients ``a_1, a_2, ...`` of ``r^2, r^4, ...`` of the even asphere's sag, SI (m^(1-2i)); () for none."""

    @property
    def curvature(self) -> float:
        """The vertex curvature ``c = 1 / radius`` (1/m; 0 for ``radius = 0``)."""
        return 0.0 if self.radius == 0 else 1.0 / self.radius

    @property
    def aspheric_sag(self) -> bool:
        """Whether the sag departs from the vertex sphere (a conic on a curved surface, or polynomial terms)."""
        return (self.conic != 0 and self.radius != 0) or any(a != 0 for a in self.aspheric)

    @property
    def paraxial_curvature(self) -> float:
        """The curvature the paraxial optics sees (1/m): ``c + 2 a_1``. Near the axis the sag is ``c r^2 / 2 + a_1
        r^2 + O(r^4)`` (the conic enters at ``r^4``), the sag of a sphere of curvature ``c + 2 a_1``."""
        a1 = self.aspheric[0] if self.aspheric else 0.0
        return self.curvature + 2.0 * a1

    def shape(self, vertex_z: float = 0.0) -> Plane | Sphere | EvenAsphere:
        """The surface's geometry (:mod:`~imageform.optics.lens.surfaces`) with its vertex at ``vertex_z`` (m):
        a :class:`~.surfaces.Plane`, a :class:`~.surfaces.Sphere`, or an :class:`~.surfaces.EvenAsphere` when
        the sag departs from the vertex sphere."""
        if self.aspheric_sag:
            return dataclasses.replace(self._vertex_asphere, vertex_z=float(vertex_z))
        return Plane(float(vertex_z)) if self.radius == 0 else Sphere(self.curvature, float(vertex_z))

    @functools.cached_property
    def _vertex_asphere(self) -> EvenAsphere:
        """The even asphere with its vertex at 0, built once (:meth:`~.surfaces.EvenAsphere.for_aperture` derives
        its convergence criteria on a 257-point grid; they do not depend on the vertex)."""
        return EvenAsphere.for_aperture(self.curvature, float(self.conic), tuple(float(a) for a in self.aspheric),
                                        0.0, float(self.semi_diameter))

    @functools.cached_property
    def sag_extent(self) -> tuple[float, float]:
        """The least and the greatest sag (m) over the clear aperture ``0 <= r <= semi_diameter`` (an asphere's
        sag need not be monotone: its frontmost or rearmost point may lie inside the rim), on a grid of 1025
        heights and the rim."""
        if not self.aspheric_sag:
            edge = float(self.sag(self.semi_diameter))
            return min(0.0, edge), max(0.0, edge)
        z = self.sag(np.linspace(0.0, self.semi_diameter, 1025))
        return float(np.min(z)), float(np.max(z))

    def sag(self, h):
        """``z`` of the surface at height ``h`` (m, scalar or numpy array) relative to its vertex (m)."""
        from drjit.llvm.ad import Float64

        h = np.asarray(h, float)
        out = np.asarray(self.shape().sag(Float64(h.ravel())), float)
        return out.reshape(h.shape) if h.shape else float(out[0])


@dataclass(frozen=True)
class Prescription:
    """A lens: surfaces front first, one stop, optional polygonal stop (``stop_blades >= 3``).

    A plain value: making one (or :func:`dataclasses.replace` of one) checks nothing. The readers
    (:func:`prescription_from_table`, :func:`prescription_from_dat`, :meth:`from_json`, the Zemax reader) return
    :meth:`validated` lenses; code that builds a lens from a user's numbers calls it too."""

    surfaces: tuple
    name: str = "lens"
    stop_blades: int = 0
    fresnel: bool = False

    def validated(self, labels=None) -> "Prescription":
        """This prescription, once it is physical: every surface (:func:`validate_surfaces`, ``labels`` naming
        surfaces in the messages, such as the line of a lens file) and the stop against the rims
        (:func:`check_stop_fits`); otherwise a one-line ``ValueError``."""
        validate_surfaces(self.surfaces, self.stop_blades, labels)
        check_stop_fits(self, f"surfaces[{self.stop_index}] (the stop).diameter = {self.stop_diameter / MM:.6g} mm")
        return self

    @functools.cached_property
    def kernel_surfaces(self) -> tuple:
        """The surfaces as the ray-surface kernel takes them (:class:`~.surfaces.KernelSurface`, front first)."""
        z = self.vertices
        return tuple(KernelSurface(s.shape(z[k]), float(s.semi_diameter), bool(s.stop),
                                   int(self.stop_blades) if s.stop else 0) for k, s in enumerate(self.surfaces))

    # -------------------------------------------------------------------- geometry
    @property
    def vertices(self) -> np.ndarray:
        """``z`` of every vertex (m), the front one at 0."""
        return np.concatenate([[0.0], np.cumsum([s.thickness for s in self.surfaces[:-1]])])

    @property
    def stop_index(self) -> int:
        return next(i for i, s in enumerate(self.surfaces) if s.stop)

    @property
    def stop_diameter(self) -> float:
        return 2.0 * self.surfaces[self.stop_index].semi_diameter

    @property
    def last_vertex(self) -> float:
        return float(self.vertices[-1])

    @property
    def dispersive(self) -> bool:
        return any(s.medium.dispersive for s in self.surfaces)

    def media(self):
        """Media in front of each surface and behind it: ``(before, after)`` lists."""
        after = [s.medium for s in self.surfaces]
        return [AIR] + after[:-1], after

    def cached(self, key, compute):
        """``compute()``, computed once per prescription and ``key`` (a hashable tuple) and kept on it.

        A prescription is immutable (frozen, its media too), so whatever depends on it alone (its first-order data,
        its index tables) can be kept with it; :func:`dataclasses.replace` makes a new one with an empty store. The
        value is shared by every caller: store only immutable values (read-only arrays, frozen dataclasses).
        """
        store = self.__dict__.setdefault("_cached", {})
        if key not in store:
            store[key] = compute()
        return store[key]

    def indices(self, wavelength=D_LINE):
        """``(n_before, n_after)`` read-only arrays at one wavelength (m), computed once per wavelength."""
        def compute():
            before, after = self.media()
            out = (np.array([m.index(wavelength) for m in before], float),
                   np.array([m.index(wavelength) for m in after], float))
            for a in out:
                a.flags.writeable = False
            return out

        if np.ndim(wavelength) != 0:
            return compute()
        return self.cached(("indices", float(wavelength)), compute)

    def with_stop(self, diameter=None, blades=None, *, what=None) -> "Prescription":
        """The same lens with the stop's diameter (m) and/or blade count changed; a stop that a rim would clip on
        axis is refused (``what`` names the setting in the message, such as ``"camera.stop_diameter = 40"``)."""
        surfaces = list(self.surfaces)
        if diameter is not None:
            d = float(diameter)
            what = what or f"stop_diameter = {d / MM:.6g} mm"
            if not (math.isfinite(d) and d > 0):
                raise ValueError(f"{what} is out of range: must be > 0")
            k = self.stop_index
            check_stop_fits(self, what, d)
            surfaces[k] = dataclasses.replace(surfaces[k], semi_diameter=d / 2)
        blades = self.stop_blades if blades is None else int(blades)
        _check_blades(blades)
        return dataclasses.replace(self, surfaces=tuple(surfaces), stop_blades=blades)

    def to_json(self) -> dict:
        """A JSON-able dict (SI, media tabulated) that :meth:`from_json` restores exactly."""
        return {"name": self.name, "stop_blades": self.stop_blades, "fresnel": self.fresnel,
                "surfaces": [{"radius": s.radius, "thickness": s.thickness, "semi_diameter": s.semi_diameter,
                              "stop": s.stop, "medium": s.medium.to_json(), "conic": s.conic,
                              "aspheric": list(s.aspheric)} for s in self.surfaces]}

    @classmethod
    def from_json(cls, data: dict) -> "Prescription":
        return cls(tuple(Surface(float(s["radius"]), float(s["thickness"]), Medium.from_json(s["medium"]),
                                 float(s["semi_diameter"]), bool(s["stop"]), float(s.get("conic", 0.0)),
                                 tuple(float(a) for a in s.get("aspheric", ()))) for s in data["surfaces"]),
                   name=str(data["name"]), stop_blades=int(data["stop_blades"]),
                   fresnel=bool(data["fresnel"])).validated()

    def table(self) -> list[dict]:
        """The prescription in mm, one row per surface (for reports)."""
        return [{"surface": i, "radius_mm": s.radius / MM, "thickness_mm": s.thickness / MM,
                 "medium": "stop" if s.stop else s.medium.name, "n_d": s.medium.n_d,
                 "diameter_mm": 2 * s.semi_diameter / MM,
                 **({"conic": s.conic, "aspheric_mm": [a * MM ** (2 * j - 1) for j, a in enumerate(s.aspheric, 1)]}
                    if s.aspheric_sag else {})} for i, s in enumerate(self.surfaces)]


def _where(i, label=None):
    return f"surfaces[{i}]" + (f" ({label})" if label else "")


def _check_blades(stop_blades):
    if isinstance(stop_blades, bool) or not isinstance(stop_blades, int) or \
            not (stop_blades == 0 or 3 <= stop_blades <= 64):
        raise ValueError(f"stop_blades = {stop_blades!r} is out of range: must be 0 (circular) or 3..64")


def validate_surfaces(surfaces, stop_blades=0, labels=None):
    """Refuse surfaces that are not physical, naming the surface (``labels``: extra names, such as the line of a
    lens file): the checks of :meth:`Prescription.validated` but the stop's fit against the rims."""
    labels = labels or {}
    if not surfaces:
        raise ValueError("surfaces = [] is invalid: a lens needs at least one surface")
    if len(surfaces) > MAX_SURFACES:
        raise ValueError(f"surfaces has {len(surfaces)} rows: out of range, a lens may have at most {MAX_SURFACES}")
    stops = [i for i, s in enumerate(surfaces) if s.stop]
    if not stops:
        raise ValueError("surfaces has no stop: exactly one surface must be the aperture stop (stop = true, or a "
                         "pbrt row with radius 0 and index 0)")
    if len(stops) > 1:
        raise ValueError(f"surfaces {stops} are all stops: exactly one surface must be the aperture stop")
    _check_blades(stop_blades)
    before = [AIR] + [s.medium for s in surfaces[:-1]]
    for i, s in enumerate(surfaces):
        w = _where(i, labels.get(i))
        for name, value in (("radius", s.radius), ("thickness", s.thickness), ("diameter", 2 * s.semi_diameter),
                            ("conic", s.conic)):
            if not math.isfinite(value):
                raise ValueError(f"{w}.{name} = {value!r} is invalid: must be finite")
        if not isinstance(s.aspheric, tuple) or len(s.aspheric) > MAX_ASPHERIC_TERMS or \
                not all(isinstance(a, (int, float)) and not isinstance(a, bool) and math.isfinite(a)
                        for a in s.aspheric):
            raise ValueError(f"{w}.aspheric = {s.aspheric!r} is invalid: must be a tuple of at most "
                             f"{MAX_ASPHERIC_TERMS} finite coefficients (of r^2, r^4, ...)")
        if s.stop and (s.conic != 0 or any(s.aspheric)):
            raise ValueError(f"{w}: the stop must be flat, got conic {s.conic!r} and aspheric {s.aspheric!r}")
        if s.thickness < 0:
            raise ValueError(f"{w}.thickness = {s.thickness / MM!r} mm is out of range: must be >= 0 (surfaces "
                             "front to back)")
        if not s.semi_diameter > 0:
            raise ValueError(f"{w}.diameter = {2 * s.semi_diameter / MM!r} mm is out of range: must be > 0")
        if s.radius != 0 and s.conic == 0 and s.semi_diameter > abs(s.radius):
            raise ValueError(f"{w}.diameter = {2 * s.semi_diameter / MM!r} mm is out of range: larger than the "
                             f"sphere it lies on (radius {s.radius / MM!r} mm); must be <= {2 * abs(s.radius) / MM!r}")
        # the conic's sag c r^2 / (1 + sqrt(1 - (1 + k) c^2 r^2)) exists for (1 + k) c^2 r^2 <= 1
        if s.radius != 0 and s.conic != 0 and (1.0 + s.conic) * s.semi_diameter ** 2 > s.radius ** 2:
            limit = abs(s.radius) / math.sqrt(1.0 + s.conic)
            raise ValueError(f"{w}.diameter = {2 * s.semi_diameter / MM!r} mm is out of range: outside the domain "
                             f"of the conic (radius {s.radius / MM!r} mm, conic {s.conic!r}: (1 + k) c^2 r^2 > 1); "
                             f"must be <= {2 * limit / MM!r}")
        if not s.medium.is_air and not s.medium.n_d > 1.0:
            raise ValueError(f"{w}: medium {s.medium.name} has n_d = {s.medium.n_d!r}: a glass needs an index > 1")
        if s.stop:
            if s.radius != 0:
                raise ValueError(f"{w}: the stop must be flat (radius 0), got radius {s.radius / MM!r} mm")
            if not (before[i].is_air and s.medium.is_air):
                raise ValueError(f"{w}: the stop must lie in air, but the medium in front of it is "
                                 f"{before[i].name}")
    if not surfaces[-1].medium.is_air:
        raise ValueError(f"{_where(len(surfaces) - 1, labels.get(len(surfaces) - 1))}: the last surface must have "
                         f"air behind it (the image space), got {surfaces[-1].medium.name}")
    # neighbouring surfaces must not cross inside their common clear aperture
    z = np.concatenate([[0.0], np.cumsum([s.thickness for s in surfaces[:-1]])])
    for i in range(len(surfaces) - 1):
        a, b = surfaces[i], surfaces[i + 1]
        h = np.linspace(0.0, min(a.semi_diameter, b.semi_diameter), 257)
        gap = (z[i + 1] + b.sag(h)) - (z[i] + a.sag(h))
        if np.min(gap) < -1e-12:
            k = int(np.argmin(gap))
            raise ValueError(f"{_where(i + 1, labels.get(i + 1))} crosses {_where(i, labels.get(i))} inside the "
                             f"clear aperture: at height {h[k] / MM:.4g} mm it lies {-gap[k] / MM:.4g} mm in front "
                             "of it (increase the thickness or reduce a diameter)")


class SurfaceTable(Table):
    """One ``[[surfaces]]`` row of a prescription file (mm; front first): a refracting surface, or the stop
    (``stop = true``: ``diameter`` and ``thickness`` only)."""

    radius: number("mm") | None = None       # required but for the stop; 0 is a plane
    thickness: number("mm") = 0.0
    material: text('a glass name or "air"') | None = None    # the default: air; or n [abbe]
    n: number() | None = None
    abbe: number() | None = None
    diameter: number("mm")
    stop: bool = False
    conic: number() = 0.0
    aspheric: array(float, max_length=MAX_ASPHERIC_TERMS, must=(
        f"an array of at most {MAX_ASPHERIC_TERMS} finite numbers (coefficients of r^2, r^4, ... in mm^(1-2i))")) = []


class PrescriptionTable(Table):
    """A prescription file (TOML): its name, ``fresnel`` and the surfaces."""

    name: str | None = None
    surfaces: array(SurfaceTable, min_length=1, must="a non-empty array of tables ([[surfaces]])")
    fresnel: bool = False


def _aspheric(values) -> tuple:
    """The ``aspheric`` key (mm^(1-2i), coefficients of r^2, r^4, ...) in SI: ``a_i MM^(1-2i)`` (m^(1-2i)), since
    ``z = a r^(2i)`` in mm is ``a MM^(1-2i) r^(2i)`` in m."""
    return tuple(float(a) * MM ** (1 - 2 * i) for i, a in enumerate(values, 1))


def _medium(row: SurfaceTable, where) -> Medium:
    if row.material is not None and (row.n is not None or row.abbe is not None):
        raise ValueError(f"{where}: give either material or n (and abbe), not both")
    if row.abbe is not None and row.n is None:
        raise ValueError(f"{where}.abbe needs {where}.n (the d-line index)")
    if row.n is not None:
        try:
            if row.abbe is not None:
                return _glass.abbe_glass(row.n, row.abbe, name=f"{where}.n")
            return _glass.fixed_index(row.n, name=f"{where}.n")
        except ValueError as error:
            raise ValueError(str(error).replace("abbe =", f"{where}.abbe =")) from None
    material = row.material if row.material is not None else "air"
    if material.strip().lower() == "air":
        return AIR
    try:
        return _glass.catalogue_glass(material)
    except ValueError as error:
        raise ValueError(f"{where}.{error}") from None


def prescription_from_table(data: dict, *, name: str | None = None) -> Prescription:
    """A prescription from a TOML-like dict: ``name`` and ``surfaces = [{radius, thickness, material | n [abbe],
    diameter, stop, conic, aspheric}]`` in mm (contract; ``aspheric`` the coefficients of r^2, r^4, ... in
    mm^(1-2i)); also ``fresnel = true`` for Fresnel losses at every glass surface."""
    if not isinstance(data, dict):
        raise ValueError(f"prescription = {data!r} is invalid: must be a table with [[surfaces]]")
    rows = data.get("surfaces")
    if isinstance(rows, list) and len(rows) > MAX_SURFACES:        # before any row is read
        raise ValueError(f"surfaces has {len(rows)} rows: out of range, a lens may have at most {MAX_SURFACES}")
    table = decode(data, PrescriptionTable, "", quote="'", what="a table with [[surfaces]]")
    surfaces = []
    for i, (raw, row) in enumerate(zip(rows, table.surfaces, strict=True)):
        where = f"surfaces[{i}]"
        if row.stop:
            extra = set(raw) - {"stop", "diameter", "thickness"}
            if extra:
                raise ValueError(f"{where} is the stop: it takes diameter and thickness only, not {sorted(extra)}")
            surfaces.append(Surface(0.0, row.thickness * MM, AIR, row.diameter * MM / 2, True))
            continue
        if row.radius is None:
            raise ValueError(f"{where}.radius is missing (mm, signed; 0 for a plane)")
        surfaces.append(Surface(row.radius * MM, row.thickness * MM, _medium(row, where), row.diameter * MM / 2,
                                conic=row.conic, aspheric=_aspheric(row.aspheric)))
    fresnel = table.fresnel
    title = table.name if table.name is not None else (name or "lens")
    return Prescription(tuple(surfaces), name=str(title), fresnel=fresnel).validated()


def prescription_from_dat(text: str, *, name: str = "lens") -> Prescription:
    """A pbrt-v4 / Kolb lens file: rows ``radius thickness index aperture`` (mm), front first; the stop is the
    row of radius 0 and index 0; an index of 1 is air; ``#`` starts a comment. Indices carry no dispersion."""
    surfaces, labels = [], {}
    for line_no, line in enumerate(text.splitlines(), 1):
        body = line.split("#", 1)[0].strip()
        if not body:
            continue
        fields = body.replace(",", " ").split()
        i = len(surfaces)
        if i >= MAX_SURFACES:
            raise ValueError(f"line {line_no}: the lens file has more than {MAX_SURFACES} surface rows: out of range, "
                             f"a lens may have at most {MAX_SURFACES}")
        if len(fields) != 4:
            raise ValueError(f"line {line_no}: {body!r} is invalid: a lens row has 4 numbers (radius, thickness, "
                             "index, aperture)")
        try:
            radius, thickness, index, aperture = (float(x) for x in fields)
        except ValueError:
            raise ValueError(f"line {line_no}: {body!r} is invalid: a lens row has 4 numbers") from None
        labels[i] = f"line {line_no}"
        if radius == 0 and index == 0:
            surfaces.append(Surface(0.0, thickness * MM, AIR, aperture * MM / 2, True))
            continue
        if index == 1:
            medium = AIR
        else:
            try:
                medium = _glass.fixed_index(index, name=f"surfaces[{i}] (line {line_no}).index")
            except ValueError as error:
                raise ValueError(str(error)) from None
        surfaces.append(Surface(radius * MM, thickness * MM, medium, aperture * MM / 2))
    if not surfaces:
        raise ValueError("the lens file has no surface rows")
    return Prescription(tuple(surfaces), name=name).validated(labels)     # the file's line numbers in the messages





# ============================================================================================ the stop
STOP_RIM_TOLERANCE = 0.01
"""How much wider (relative, in diameter) than the rims pass on axis a stop may be: Kolb's double Gauss as
published (``dgauss.50mm.dat``, stop 17.1 mm) is 0.68 % wider than its rims pass (real rays: 16.985 mm), a
published design's rounding; a stop a rim makes meaningless (that lens with a 40 mm stop) is refused."""


def largest_stop_diameter(p) -> float:
    """The widest stop (m) whose axial beam from infinity passes every rim: real rays parallel to the axis, traced
    through the kernel with the stop opened, up to the first height that a rim stops; the stop height of the last
    one that passes (refined by bisection to 1e-6 of the front aperture). ``inf`` when no rim limits the beam
    before the front surface's own rim. A stop that is the first surface has no rim in front of it: the beam is
    then traced up to the rim of the first surface behind it, and one that passes there entire is as wide as the
    stop may be (the stop's height of its widest ray)."""
    k_stop = p.stop_index
    opened = list(p.kernel_surfaces)
    opened[k_stop] = dataclasses.replace(opened[k_stop], semi_diameter=math.inf, blades=0)
    stop_first = k_stop == 0 and len(p.surfaces) > 1
    front = p.surfaces[1 if stop_first else 0].semi_diameter
    z0 = p.surfaces[0].sag_extent[0] - 1e-3

    def passing(heights):
        """The axial rays at ``heights``: ``valid`` (whether each passes every rim) and ``path[0]`` (its point at
        the stop)."""
        h = np.asarray(heights, float)
        return trace_lens(p, np.stack([np.zeros_like(h), h, np.full_like(h, z0)], axis=-1),
                          np.array([0.0, 0.0, 1.0]), surfaces=opened, record=(k_stop,))

    h = np.linspace(0.0, front, 2049)[1:]
    # the ray exactly on the front rim grazes every later rim as wide (a thin lens's rear surface), where the last
    # bit of rounding decides: it is taken 1e-9 of the front aperture inside, below the bisection's resolution
    h[-1] = front * (1.0 - 1e-9)
    ok = passing(h).valid
    if ok.all():
        return 2.0 * abs(float(passing(h[-1:]).path[0, 0, 1])) if stop_first else math.inf
    i = int(np.argmin(ok))
    if i == 0:
        return 0.0
    lo, hi = h[i - 1], h[i]
    for _ in range(20):
        mid = 0.5 * (lo + hi)
        if passing([mid]).valid[0]:
            lo = mid
        else:
            hi = mid
    return 2.0 * abs(float(passing([lo]).path[0, 0, 1]))


def check_stop_fits(p, what: str, diameter: float | None = None):
    """Refuse a stop (of ``diameter``, m; default the prescribed one) wider than the rims pass on axis
    (:func:`largest_stop_diameter`, beyond :data:`STOP_RIM_TOLERANCE`): a rim, not the stop, would set the
    aperture. ``what`` names the setting in the one-line message, which names the largest stop that passes on
    axis and its f-number."""
    d = p.stop_diameter if diameter is None else float(diameter)
    largest = largest_stop_diameter(p)
    if d <= largest * (1 + STOP_RIM_TOLERANCE):
        return
    ep_per_stop = _paraxial.entrance_pupil(p)[1] / p.stop_diameter
    try:
        power = _paraxial.system_power(p)
    except ValueError:
        power = 0.0
    f_text = f" (f/{1.0 / power / (ep_per_stop * largest):.4g})" if power > 0 and largest > 0 else ""
    raise ValueError(f"{what} is out of range: a rim would clip the axial beam (the stop would not be the stop); "
                     f"the stop may be at most {largest / MM:.4g} mm{f_text}")


def stop_diameter_for_f_number(p, f_number: float, wavelength: float = D_LINE) -> float:
    """Stop diameter (m) giving ``focal_length / D_EP = f_number``; refuses one that a rim would clip on axis."""
    n = float(f_number)
    if not (math.isfinite(n) and n > 0):
        raise ValueError(f"f_number = {f_number!r} is out of range: must be > 0")
    fo = _paraxial.first_order(p, wavelength)
    if fo.focal_length <= 0:
        raise ValueError(f"f_number needs a converging lens (focal length {fo.focal_length / MM:.6g} mm): give "
                         "stop_diameter")
    scale = fo.entrance_pupil_diameter / p.stop_diameter        # EP diameter per stop diameter (1/|A1|)
    diameter = fo.focal_length / n / scale
    check_stop_fits(p, f"f_number = {n:g}", diameter)
    return diameter


# ============================================================================================ writing TOML
TOML_HEADER = "# lens prescription written by imageform (mm)"
"""The first line of every prescription file :func:`write_prescription` writes (it may replace such a file)."""


def _medium_keys(medium, where) -> dict:
    """The TOML keys of a medium: a catalogue name, ``n`` (and ``abbe``), or nothing for air."""
    if medium.is_air:
        return {}
    name = medium.name
    if ":" in name and not name.startswith("n="):
        return {"material": name}
    if not medium.dispersive:
        if _glass.fixed_index(medium.n_d).table == medium.table:
            return {"n": float(medium.n_d)}
    else:
        abbe = _abbe_from_name(name)
        for candidate in ([abbe] if abbe else []) + [medium.abbe_number()]:
            try:
                if _glass.abbe_glass(medium.n_d, candidate).table == medium.table:
                    return {"n": float(medium.n_d), "abbe": float(candidate)}
            except ValueError:
                continue
    raise ValueError(f"{where}: medium {name!r} cannot be written as TOML: it is neither a catalogue glass, a fixed "
                     "index nor an n_d, V_d glass")


def _abbe_from_name(name: str):
    match = re.search(r",V=([0-9.eE+-]+)$", name)
    return float(match.group(1)) if match else None


def prescription_to_toml(p: Prescription) -> str:
    """The prescription as the contract's TOML (mm): ``name``, ``fresnel`` and ``[[surfaces]]`` rows that
    :func:`prescription_from_table` reads back to the same lens (lengths to the last bit of their mm values;
    ``conic`` as it is and ``aspheric`` as ``a_i / MM^(1-2i)``, the reader's :func:`_aspheric` inverted; media by
    catalogue name or exact ``n``, ``abbe``; written by tomli-w, floats as their shortest round-trip ``repr``). A
    polygonal stop's blade count is a camera key and is not written.

    >>> lens = prescription_from_table({"name": "singlet", "surfaces": [{"stop": True, "diameter": 10},
    ...     {"radius": 60, "thickness": 2, "material": "N-BK7", "diameter": 12}, {"radius": -300, "diameter": 12}]})
    >>> import tomllib
    >>> text = prescription_to_toml(lens)
    >>> "radius = 60.0" in text.splitlines() and prescription_from_table(tomllib.loads(text)) == lens
    True
    """
    rows = []
    for i, s in enumerate(p.surfaces):
        if s.stop:
            rows.append({"stop": True, "thickness": s.thickness / MM, "diameter": 2 * s.semi_diameter / MM})
            continue
        row = {"radius": s.radius / MM, "thickness": s.thickness / MM, **_medium_keys(s.medium, f"surfaces[{i}]"),
               "diameter": 2 * s.semi_diameter / MM}
        if s.conic != 0:
            row["conic"] = float(s.conic)
        if s.aspheric:
            row["aspheric"] = [a / MM ** (1 - 2 * j) for j, a in enumerate(s.aspheric, 1)]
        rows.append(row)
    # one [[surfaces]] table per row (tomli-w would write short rows as one inline array)
    return "\n".join([TOML_HEADER + "\n" + tomli_w.dumps({"name": p.name, "fresnel": p.fresnel})] +
                     ["[[surfaces]]\n" + tomli_w.dumps(row) for row in rows])


def _ours(path: Path) -> bool:
    try:
        with open(path, encoding="utf-8") as handle:
            return handle.readline().rstrip("\n") == TOML_HEADER
    except (OSError, UnicodeDecodeError):
        return False


def write_prescription(p: Prescription, path, *, force: bool = False) -> Path:
    """Write :func:`prescription_to_toml` to ``path`` (``.toml``), atomically; an existing file is replaced only if
    imageform wrote it (its first line is :data:`TOML_HEADER`) or with ``force``."""
    path = Path(path)
    if path.suffix.lower() != ".toml":
        raise ValueError(f"path = {str(path)!r} is invalid: a prescription file must end in .toml")
    text = prescription_to_toml(p)
    (target,) = check_outputs([Output(path, "path", _ours)], force=force)
    return _atomic.write_text_atomic(target, text)
