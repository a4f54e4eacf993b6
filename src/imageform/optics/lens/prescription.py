"""
Real lenses: prescriptions, first-order data and real-ray analysis
==================================================================

A lens is a sequence of refracting surfaces (spheres, and planes where the
radius is 0), front (scene side) first, with exactly one aperture stop. This
module reads prescriptions, computes their first-order (paraxial) data and
traces real rays with numpy: spot diagrams, distortion, field curvature,
longitudinal colour and relative illumination. It never imports mitsuba; the
``lens`` camera (:mod:`imageform.cameras.lens_sensor`) traces the same surfaces
with Dr.Jit and asks this module for every prediction.

Conventions
-----------
- SI units (m); prescriptions are read in mm. ``z`` is the optical axis,
  **positive towards the film**, ``z = 0`` at the front surface's vertex; ``x``,
  ``y`` are the camera's right and up (the stop polygon has a vertex on ``+y``).
- ``radius`` is signed: ``> 0`` when the centre of curvature lies behind the
  vertex (towards the film); 0 is a plane. ``thickness`` runs from a vertex to
  the next. ``medium`` is what lies behind a surface; object and image space are
  air (``n = 1``).
- Positions "from the front vertex" (principal planes, pupils) are ``z`` values;
  ``back_focal_distance`` runs from the last vertex to the rear focal point
  (positive behind it) and ``front_focal_distance`` from the front vertex to the
  front focal point (positive in front of it), so both are positive for a
  converging lens. Object distances are measured in front of the front vertex.
- Paraxial rays are ``(y, n u)`` (height, reduced slope); refraction by
  ``[[1, 0], [-phi, 1]]`` with ``phi = c (n' - n)`` and transfer by
  ``[[1, t/n], [0, 1]]`` (unit determinant, so ``n`` times the angle is
  conserved across conjugate planes: the Lagrange invariant).

First order
-----------
With the system matrix ``M = [[A, B], [C, D]]`` from the front vertex (in air)
to the last vertex (in air), a ray from infinity ``(1, 0)`` leaves as ``(A, C)``:
``f = -1/C``, the rear focal point lies ``-A/C`` behind the last vertex and the
rear principal plane ``f`` in front of it. A ray leaving parallel, ``C y + D nu =
0``, came through the front focal point at ``z = D/C``. An object ``s`` in front
of the front vertex images ``-(A s + B)/(C s + D)`` behind the last vertex with
magnification ``1/(C s + D)``. The entrance pupil is the stop imaged back
through the surfaces in front of it (matrix ``[[A1, B1], ...]`` up to the stop:
``z_EP = B1/A1``, diameter ``D_stop/|A1|``); the exit pupil the stop imaged
through those behind it (``[[A2, B2], [C2, D2]]``: ``z_XP = z_last - B2/D2``,
diameter ``D_stop/|D2|``).

Real rays
---------
A ray meets a sphere of curvature ``c`` (vertex at ``z_v``) where
``c |q|^2 - 2 q_z = 0`` with ``q = p - (0, 0, z_v)``; along ``q + t d`` this is
``c t^2 + 2 b t + g = 0``, ``b = c q.d - d_z``, ``g = c |q|^2 - 2 q_z``, with the
roots ``g / Q`` and ``Q / c``, ``Q = -b + sign(-b) sqrt(b^2 - c g)`` (stable as ``c -> 0``);
solved from the vertex's tangent plane (no cancellation), ``g / Q`` is the crossing of the
vertex cap and ``Q / c`` the far side of the sphere. The unit normal is ``(c x, c y, c q_z - 1)`` and Snell's law
in vector form ``t = eta d + (eta cos_i - cos_t) N`` (``eta = n/n'``, ``N``
against ``d``; ``cos_t^2 < 0`` is total internal reflection). A ray outside any
clear aperture, off the vertex hemisphere, or totally reflected, is dead.

References
----------
:cite:`Smith2008` W. J. Smith, *Modern Optical Engineering*, 4th ed. (2008),
ch. 2-4 (paraxial ray trace, cardinal points, pupils), ch. 10 (real ray trace).
:cite:`Kolb1995` C. Kolb, D. Mitchell, P. Hanrahan, *A realistic camera model
for computer graphics*, SIGGRAPH 1995 (the prescription rows, exit-pupil sampling).
:cite:`Pharr2023` M. Pharr, W. Jakob, G. Humphreys, *Physically Based Rendering*,
4th ed., sec. 5.3 (RealisticCamera: exit-pupil bounds per film radius).
:cite:`Notes` Optics notes, eqs. (11)-(16), (31)-(35): the thin- and thick-lens
limits.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import glass as _glass
from . import illuminance as _illuminance
from .glass import AIR, C_LINE, D_LINE, F_LINE, Medium

__all__ = ["Surface", "Prescription", "FirstOrder", "load_prescription", "prescription_from_table",
           "prescription_from_dat", "first_order", "image_distance", "magnification", "working_f_number",
           "stop_diameter_for_f_number", "trace", "aim_chief_ray", "pupil_rays", "spot_rms_radius",
           "spot_diagram", "chief_ray_height", "distortion", "field_curves", "longitudinal_colour",
           "film_irradiance", "relative_illumination", "exit_pupil_bounds", "rear_plane_z", "front_cap_z"]

MM = 1e-3


# ============================================================================================ prescriptions
@dataclass(frozen=True)
class Surface:
    """One surface (SI). ``radius`` 0 is a plane; ``medium`` lies behind it; ``semi_diameter`` is half the clear
    aperture; ``stop`` marks the aperture stop (a plane in air)."""

    radius: float
    thickness: float
    medium: Medium
    semi_diameter: float
    stop: bool = False

    @property
    def curvature(self) -> float:
        return 0.0 if self.radius == 0 else 1.0 / self.radius

    def sag(self, h):
        """``z`` of the surface at height ``h`` relative to its vertex (m)."""
        c = self.curvature
        h = np.asarray(h, float)
        return c * h * h / (1.0 + np.sqrt(np.maximum(1.0 - c * c * h * h, 0.0)))


@dataclass(frozen=True)
class Prescription:
    """A validated lens: surfaces front first, one stop, optional polygonal stop (``stop_blades >= 3``)."""

    surfaces: tuple
    name: str = "lens"
    stop_blades: int = 0
    fresnel: bool = False

    def __post_init__(self):
        _validate(self.surfaces, self.stop_blades)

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

    def indices(self, wavelength=D_LINE):
        """``(n_before, n_after)`` arrays at one wavelength (m)."""
        before, after = self.media()
        return (np.array([m.index(wavelength) for m in before], float),
                np.array([m.index(wavelength) for m in after], float))

    def with_stop(self, diameter=None, blades=None) -> "Prescription":
        """The same lens with the stop's diameter (m) and/or blade count changed."""
        surfaces = list(self.surfaces)
        if diameter is not None:
            d = float(diameter)
            if not (math.isfinite(d) and d > 0):
                raise ValueError(f"stop_diameter = {d / MM!r} mm is out of range: must be > 0")
            k = self.stop_index
            surfaces[k] = dataclasses.replace(surfaces[k], semi_diameter=d / 2)
        return dataclasses.replace(self, surfaces=tuple(surfaces),
                                   stop_blades=self.stop_blades if blades is None else int(blades))

    def to_json(self) -> dict:
        """A JSON-able dict (SI, media tabulated) that :meth:`from_json` restores exactly."""
        return {"name": self.name, "stop_blades": self.stop_blades, "fresnel": self.fresnel,
                "surfaces": [{"radius": s.radius, "thickness": s.thickness, "semi_diameter": s.semi_diameter,
                              "stop": s.stop, "medium": s.medium.to_json()} for s in self.surfaces]}

    @classmethod
    def from_json(cls, data: dict) -> "Prescription":
        return cls(tuple(Surface(float(s["radius"]), float(s["thickness"]), Medium.from_json(s["medium"]),
                                 float(s["semi_diameter"]), bool(s["stop"])) for s in data["surfaces"]),
                   name=str(data["name"]), stop_blades=int(data["stop_blades"]), fresnel=bool(data["fresnel"]))

    def table(self) -> list[dict]:
        """The prescription in mm, one row per surface (for reports)."""
        return [{"surface": i, "radius_mm": s.radius / MM, "thickness_mm": s.thickness / MM,
                 "medium": "stop" if s.stop else s.medium.name, "n_d": s.medium.n_d,
                 "diameter_mm": 2 * s.semi_diameter / MM} for i, s in enumerate(self.surfaces)]


def _where(i, label=None):
    return f"surfaces[{i}]" + (f" ({label})" if label else "")


def _validate(surfaces, stop_blades=0, labels=None):
    """Refuse a prescription that is not physical, naming the surface (``labels``: extra names, such as the line
    of a lens file)."""
    labels = labels or {}
    if not surfaces:
        raise ValueError("surfaces = [] is invalid: a lens needs at least one surface")
    stops = [i for i, s in enumerate(surfaces) if s.stop]
    if not stops:
        raise ValueError("surfaces has no stop: exactly one surface must be the aperture stop (stop = true, or a "
                         "pbrt row with radius 0 and index 0)")
    if len(stops) > 1:
        raise ValueError(f"surfaces {stops} are all stops: exactly one surface must be the aperture stop")
    if isinstance(stop_blades, bool) or not isinstance(stop_blades, int) or \
            not (stop_blades == 0 or 3 <= stop_blades <= 64):
        raise ValueError(f"stop_blades = {stop_blades!r} is out of range: must be 0 (circular) or 3..64")
    before = [AIR] + [s.medium for s in surfaces[:-1]]
    for i, s in enumerate(surfaces):
        w = _where(i, labels.get(i))
        for name, value in (("radius", s.radius), ("thickness", s.thickness), ("diameter", 2 * s.semi_diameter)):
            if not math.isfinite(value):
                raise ValueError(f"{w}.{name} = {value!r} is invalid: must be finite")
        if s.thickness < 0:
            raise ValueError(f"{w}.thickness = {s.thickness / MM!r} mm is out of range: must be >= 0 (surfaces "
                             "front to back)")
        if not s.semi_diameter > 0:
            raise ValueError(f"{w}.diameter = {2 * s.semi_diameter / MM!r} mm is out of range: must be > 0")
        if s.radius != 0 and s.semi_diameter > abs(s.radius):
            raise ValueError(f"{w}.diameter = {2 * s.semi_diameter / MM!r} mm is out of range: larger than the "
                             f"sphere it lies on (radius {s.radius / MM!r} mm); must be <= {2 * abs(s.radius) / MM!r}")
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


_SURFACE_KEYS = {"radius", "thickness", "material", "n", "abbe", "diameter", "stop"}


def _number(table, key, where, default=None):
    value = table.get(key, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{where}.{key} = {value!r} is invalid: must be a finite number")
    return float(value)


def _medium(table, where) -> Medium:
    if "material" in table and ("n" in table or "abbe" in table):
        raise ValueError(f"{where}: give either material or n (and abbe), not both")
    if "abbe" in table and "n" not in table:
        raise ValueError(f"{where}.abbe needs {where}.n (the d-line index)")
    if "n" in table:
        n = _number(table, "n", where)
        try:
            if "abbe" in table:
                return _glass.abbe_glass(n, _number(table, "abbe", where), name=f"{where}.n")
            return _glass.fixed_index(n, name=f"{where}.n")
        except ValueError as error:
            raise ValueError(str(error).replace("abbe =", f"{where}.abbe =")) from None
    material = table.get("material", "air")
    if not isinstance(material, str):
        raise ValueError(f"{where}.material = {material!r} is invalid: must be a glass name or \"air\"")
    if material.strip().lower() == "air":
        return AIR
    try:
        return _glass.catalogue_glass(material)
    except ValueError as error:
        raise ValueError(f"{where}.{error}") from None


def prescription_from_table(data: dict, *, name: str | None = None) -> Prescription:
    """A prescription from a TOML-like dict: ``name`` and ``surfaces = [{radius, thickness, material | n [abbe],
    diameter, stop}]`` in mm (contract); also ``fresnel = true`` for Fresnel losses at every glass surface."""
    if not isinstance(data, dict):
        raise ValueError(f"prescription = {data!r} is invalid: must be a table with [[surfaces]]")
    unknown = set(data) - {"name", "surfaces", "fresnel"}
    if unknown:
        raise ValueError(f"prescription has unknown key(s) {sorted(unknown)}: allowed are name, surfaces, fresnel")
    rows = data.get("surfaces")
    if not isinstance(rows, list) or not rows:
        raise ValueError(f"surfaces = {rows!r} is invalid: must be a non-empty array of tables ([[surfaces]])")
    surfaces = []
    for i, row in enumerate(rows):
        where = f"surfaces[{i}]"
        if not isinstance(row, dict):
            raise ValueError(f"{where} = {row!r} is invalid: must be a table")
        extra = set(row) - _SURFACE_KEYS
        if extra:
            raise ValueError(f"{where} has unknown key(s) {sorted(extra)}: allowed are {sorted(_SURFACE_KEYS)}")
        stop = row.get("stop", False)
        if not isinstance(stop, bool):
            raise ValueError(f"{where}.stop = {stop!r} is invalid: must be true or false")
        if "diameter" not in row:
            raise ValueError(f"{where}.diameter is missing: every surface needs its clear aperture (mm)")
        if stop:
            extra = set(row) - {"stop", "diameter", "thickness"}
            if extra:
                raise ValueError(f"{where} is the stop: it takes diameter and thickness only, not {sorted(extra)}")
            surfaces.append(Surface(0.0, _number(row, "thickness", where, 0.0) * MM, AIR,
                                    _number(row, "diameter", where) * MM / 2, True))
            continue
        if "radius" not in row:
            raise ValueError(f"{where}.radius is missing (mm, signed; 0 for a plane)")
        surfaces.append(Surface(_number(row, "radius", where) * MM, _number(row, "thickness", where, 0.0) * MM,
                                _medium(row, where), _number(row, "diameter", where) * MM / 2))
    fresnel = data.get("fresnel", False)
    if not isinstance(fresnel, bool):
        raise ValueError(f"fresnel = {fresnel!r} is invalid: must be true or false")
    title = data.get("name", name or "lens")
    return Prescription(tuple(surfaces), name=str(title), fresnel=fresnel)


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
    _validate(tuple(surfaces), 0, labels)        # first with the file's line numbers in the messages
    return Prescription(tuple(surfaces), name=name)


def load_prescription(path) -> Prescription:
    """Read a prescription file: TOML (contract) or a pbrt-v4 ``.dat`` lens file (by extension)."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"prescription = {str(path)!r} is not a file")
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as error:
        raise ValueError(f"prescription = {str(path)!r} cannot be read: {error}") from None
    try:
        if path.suffix.lower() == ".dat":
            return prescription_from_dat(text, name=path.name)
        if path.suffix.lower() != ".toml":
            raise ValueError("must end in .toml (a prescription) or .dat (a pbrt-v4 lens file)")
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as error:
            raise ValueError(f"not valid TOML: {error}") from None
        return prescription_from_table(data, name=path.stem)
    except ValueError as error:
        raise ValueError(f"prescription {path.name}: {error}") from None


# ============================================================================================ paraxial
def _refraction(c, n, n_after):
    return np.array([[1.0, 0.0], [-c * (n_after - n), 1.0]])


def _transfer(t, n):
    return np.array([[1.0, t / n], [0.0, 1.0]])


def _matrix(p: Prescription, first: int, last: int, wavelength) -> np.ndarray:
    """System matrix from just before surface ``first`` to just after surface ``last`` (``(y, n u)``)."""
    n_before, n_after = p.indices(wavelength)
    m = np.eye(2)
    for k in range(first, last + 1):
        if k > first:
            m = _transfer(p.surfaces[k - 1].thickness, n_after[k - 1]) @ m
        m = _refraction(p.surfaces[k].curvature, n_before[k], n_after[k]) @ m
    return m


@dataclass(frozen=True)
class FirstOrder:
    """Paraxial (first-order) data of a lens (m); see the module docstring for the conventions."""

    focal_length: float
    back_focal_distance: float
    front_focal_distance: float
    front_principal_plane: float
    rear_principal_plane: float
    entrance_pupil_position: float
    entrance_pupil_diameter: float
    exit_pupil_position: float
    exit_pupil_diameter: float
    last_vertex: float

    @property
    def f_number(self) -> float:
        """``focal_length / entrance-pupil diameter``."""
        return self.focal_length / self.entrance_pupil_diameter

    def as_mm(self) -> dict:
        """The contract's keys (mm): focal_length, back/front_focal_distance, principal planes, pupils, f_number."""
        return _plain_floats({"focal_length": self.focal_length / MM, "back_focal_distance": self.back_focal_distance / MM,
                "front_focal_distance": self.front_focal_distance / MM,
                "front_principal_plane": self.front_principal_plane / MM,
                "rear_principal_plane": self.rear_principal_plane / MM,
                "entrance_pupil": {"position": self.entrance_pupil_position / MM,
                                   "diameter": self.entrance_pupil_diameter / MM},
                "exit_pupil": {"position": self.exit_pupil_position / MM, "diameter": self.exit_pupil_diameter / MM},
                "f_number": self.f_number})


def _plain_floats(value):
    if isinstance(value, dict):
        return {k: _plain_floats(v) for k, v in value.items()}
    return float(value)


def first_order(p: Prescription, wavelength: float = D_LINE) -> FirstOrder:
    """First-order data of ``p`` at ``wavelength`` (m).

    >>> lens = prescription_from_table({"surfaces": [{"radius": 50, "thickness": 5, "n": 1.5, "diameter": 20},
    ...     {"radius": -50, "diameter": 20}, {"stop": True, "diameter": 10}]})
    >>> round(float(first_order(lens).focal_length) / MM, 6)   # thick-lens formula: 1/f = (n-1)(2/R - (n-1) t/(n R^2))
    50.847458
    """
    a, b, c, d = _matrix(p, 0, len(p.surfaces) - 1, wavelength).ravel()
    if c == 0:
        raise ValueError(f"prescription {p.name!r} is afocal (zero power): it has no focal length")
    z_last = p.last_vertex
    f = -1.0 / c
    bfd = -a / c
    ffd = -d / c      # the front focal point lies at z = d/c, i.e. -d/c in front of the front vertex
    k = p.stop_index
    r_stop = p.surfaces[k].semi_diameter
    if k == 0:
        ep_z, ep_d = 0.0, 2 * r_stop
    else:
        # transfer to the stop plane (air) before asking where its centre's image lies
        m1 = _transfer(p.surfaces[k - 1].thickness, 1.0) @ _matrix(p, 0, k - 1, wavelength)
        a1, b1 = m1[0]
        ep_z, ep_d = (math.inf if a1 == 0 else b1 / a1), (math.inf if a1 == 0 else 2 * r_stop / abs(a1))
    if k == len(p.surfaces) - 1:
        xp_z, xp_d = z_last, 2 * r_stop
    else:
        m2 = _matrix(p, k + 1, len(p.surfaces) - 1, wavelength) @ _transfer(p.surfaces[k].thickness, 1.0)
        _, b2, _, d2 = m2.ravel()
        xp_z = math.inf if d2 == 0 else z_last - b2 / d2
        xp_d = math.inf if d2 == 0 else 2 * r_stop / abs(d2)
    return FirstOrder(focal_length=f, back_focal_distance=bfd, front_focal_distance=ffd,
                      front_principal_plane=ffd * -1.0 + f, rear_principal_plane=z_last + bfd - f,
                      entrance_pupil_position=ep_z, entrance_pupil_diameter=ep_d,
                      exit_pupil_position=xp_z, exit_pupil_diameter=xp_d, last_vertex=z_last)


def _conjugate(p, object_distance, wavelength):
    a, b, c, d = _matrix(p, 0, len(p.surfaces) - 1, wavelength).ravel()
    s = float(object_distance)
    if math.isinf(s):
        return -a / c, 0.0, c
    denom = c * s + d
    return (math.inf if denom == 0 else -(a * s + b) / denom), (math.inf if denom == 0 else 1.0 / denom), denom


def image_distance(p: Prescription, object_distance: float, wavelength: float = D_LINE) -> float:
    """Paraxial image of an object ``object_distance`` in front of the front vertex (``inf`` allowed): its distance
    behind the last vertex (m; negative: inside or in front of the last surface)."""
    return _conjugate(p, object_distance, wavelength)[0]


def focus_image_distance(p: Prescription, object_distance: float, wavelength: float = D_LINE) -> float:
    """As :func:`image_distance`, refusing an object the lens forms no real image of behind its last surface."""
    s = float(object_distance)
    if not s > 0:
        raise ValueError(f"focus_distance = {s / MM!r} mm is out of range: must be > 0 (in front of the lens)")
    d_img, _, denom = _conjugate(p, s, wavelength)
    fo = first_order(p, wavelength)
    if not math.isinf(s) and denom >= 0 and fo.focal_length > 0:
        raise ValueError(f"focus_distance = {s / MM:.6g} mm is out of range: the lens forms no real image of it "
                         f"(inside its front focal distance); must be > {fo.front_focal_distance / MM:.6g} mm")
    if not (math.isfinite(d_img) and d_img > 0):
        raise ValueError(f"focus_distance = {s / MM:.6g} mm is out of range: its image would lie "
                         f"{d_img / MM:.4g} mm behind the last surface (a real image behind the lens is needed)")
    return d_img


def magnification(p: Prescription, object_distance: float, wavelength: float = D_LINE) -> float:
    """Paraxial transverse magnification ``1/(C s + D)`` for an object ``s`` in front of the front vertex."""
    return _conjugate(p, object_distance, wavelength)[1]


def working_f_number(p: Prescription, object_distance: float = math.inf, wavelength: float = D_LINE) -> float:
    """Paraxial working f-number ``1 / (2 |u'|)`` of the axial marginal ray in image space."""
    fo = first_order(p, wavelength)
    r = fo.entrance_pupil_diameter / 2
    a, b, c, d = _matrix(p, 0, len(p.surfaces) - 1, wavelength).ravel()
    s = float(object_distance)
    if math.isinf(s):
        u_out = c * r
    else:
        u = r / (s + fo.entrance_pupil_position)       # slope from the axial object to the EP rim
        u_out = c * (u * s) + d * u
    return 1.0 / (2.0 * abs(u_out))


def marginal_heights(p: Prescription, object_distance: float = math.inf, wavelength: float = D_LINE) -> np.ndarray:
    """Heights (m) of the paraxial marginal ray (filling the stop) at every surface."""
    fo = first_order(p, wavelength)
    r = fo.entrance_pupil_diameter / 2
    s = float(object_distance)
    if math.isinf(s):
        y, nu = r, 0.0
    else:
        u = r / (s + fo.entrance_pupil_position)
        y, nu = u * s, u
    n_before, n_after = p.indices(wavelength)
    out = []
    for k, surf in enumerate(p.surfaces):
        out.append(y)
        nu = nu - y * surf.curvature * (n_after[k] - n_before[k])
        y = y + surf.thickness * nu / n_after[k]
    return np.abs(np.array(out))


def stop_diameter_for_f_number(p: Prescription, f_number: float, wavelength: float = D_LINE) -> float:
    """Stop diameter (m) giving ``focal_length / D_EP = f_number``; refuses one that a rim would clip on axis."""
    n = float(f_number)
    if not (math.isfinite(n) and n > 0):
        raise ValueError(f"f_number = {f_number!r} is out of range: must be > 0")
    fo = first_order(p, wavelength)
    if fo.focal_length <= 0:
        raise ValueError(f"f_number needs a converging lens (focal length {fo.focal_length / MM:.6g} mm): give "
                         "stop_diameter")
    scale = fo.entrance_pupil_diameter / p.stop_diameter        # EP diameter per stop diameter (1/|A1|)
    diameter = fo.focal_length / n / scale
    check_stop_fits(p.with_stop(diameter), f"f_number = {n:g}")
    return diameter


def check_stop_fits(p: Prescription, what: str):
    """Refuse a stop whose axial beam (object at infinity) a rim clips: the stop would not be the stop."""
    heights = marginal_heights(p)
    semi = np.array([s.semi_diameter for s in p.surfaces])
    ratio = heights / semi
    k = int(np.argmax(np.where([s.stop for s in p.surfaces], 0.0, ratio)))
    if ratio[k] > 1 + 1e-9:
        fo = first_order(p)
        largest = p.stop_diameter / ratio[k]
        raise ValueError(f"{what} is out of range: surface {k}'s clear aperture ({2 * semi[k] / MM:.4g} mm) would "
                         f"clip the axial beam (height {heights[k] / MM:.4g} mm there); the stop may be at most "
                         f"{largest / MM:.4g} mm (f/{fo.focal_length / (fo.entrance_pupil_diameter / ratio[k]):.4g})")


# ============================================================================================ real rays
def front_cap_z(p: Prescription) -> float:
    """The frontmost ``z`` of the first surface within its clear aperture (m): a plane in front of all glass."""
    s = p.surfaces[0]
    return float(min(0.0, s.sag(s.semi_diameter)))


def rear_plane_z(p: Prescription) -> float:
    """The rearmost ``z`` of the last surface within its clear aperture: the plane camera rays are sampled on."""
    s = p.surfaces[-1]
    return float(p.last_vertex + max(0.0, float(s.sag(s.semi_diameter))))


def _inside_stop(x, y, radius, blades):
    if blades < 3:
        return x * x + y * y <= radius * radius
    sector = 2 * math.pi / blades
    psi = np.mod(np.arctan2(x, y), sector) - sector / 2
    return np.hypot(x, y) * np.cos(psi) <= radius * math.cos(math.pi / blades)


@np.errstate(invalid="ignore", over="ignore", divide="ignore")
def _intersect(q, d, c):
    """Parameter ``t`` where ``q + t d`` (vertex-relative) meets the surface of curvature ``c``, and validity.

    The ray is first carried to the vertex's tangent plane, ``t_0 = -q_z / d_z`` (no cancellation: from a
    distant start ``b^2 - c g`` would cancel), and the sphere met from there: with ``q_0`` on the plane the
    quadratic ``c t^2 + 2 b t + g = 0`` (``b = c q_0.d - d_z``, ``g = c |q_0|^2``) has the roots ``g / Q`` and
    ``Q / c``, ``Q = -b + sign(-b) sqrt(b^2 - c g)``: ``g / Q`` (small, continuous with the plane's ``t = 0``)
    is the vertex cap's crossing and must lie on the vertex hemisphere (``c z < 1``) ahead of the start;
    ``Q / c`` is the far side of the sphere.
    """
    t0 = -q[..., 2] / d[..., 2]
    q0 = q + t0[..., None] * d
    q0[..., 2] = 0.0
    if c == 0:
        ok = np.isfinite(t0) & (t0 > -1e-12)
        return np.where(ok, t0, np.inf), ok
    b = c * np.einsum("...i,...i", q0, d) - d[..., 2]
    g = c * (q0[..., 0] ** 2 + q0[..., 1] ** 2)
    disc = b * b - c * g
    ok = disc >= 0
    root = np.sqrt(np.maximum(disc, 0.0))
    big_q = -b + np.copysign(root, -b)
    t = np.where(big_q != 0, g / big_q, np.inf)
    good = np.isfinite(t) & (t0 + t > -1e-12) & (c * t * d[..., 2] < 1.0)
    t = np.where(good, t0 + t, np.inf)
    return t, ok & good


def _refract(d, normal, eta):
    """Snell's law in vector form; ``normal`` is unit and is flipped to face against ``d``."""
    cos_i = -np.einsum("...i,...i", normal, d)
    flip = cos_i < 0
    normal = np.where(flip[..., None], -normal, normal)
    cos_i = np.abs(cos_i)
    cos_t2 = 1.0 - eta * eta * (1.0 - cos_i * cos_i)
    ok = cos_t2 >= 0
    cos_t = np.sqrt(np.maximum(cos_t2, 0.0))
    out = eta[..., None] * d + (eta * cos_i - cos_t)[..., None] * normal
    return out / np.linalg.norm(out, axis=-1, keepdims=True), ok


def trace(p: Prescription, origins, directions, wavelength=D_LINE, *, reverse=False, record=False, clip=True):
    """Trace real rays through every surface (numpy, float64).

    Parameters
    ----------
    origins, directions : array_like, (..., 3)
        Start points (m, in air in front of the first surface, or behind the last one with ``reverse``) and
        directions (normalised here).
    wavelength : float or array_like
        m; one per ray allowed.
    reverse : bool
        Trace from the image side to the object side (surfaces last to first).
    record : bool
        Also return the points on every surface, ``(n_surfaces, ..., 3)``.
    clip : bool
        Apply the clear apertures and the stop (``False``: every surface extends as far as its sphere does).

    Returns
    -------
    points, directions, alive[, path]
        Where each ray leaves the last surface traced, its direction, and whether it passed every aperture.
    """
    pts = np.array(origins, float)
    d = np.array(directions, float)
    d = d / np.linalg.norm(d, axis=-1, keepdims=True)
    alive = np.ones(pts.shape[:-1], bool)
    lam = np.broadcast_to(np.asarray(wavelength, float), pts.shape[:-1])
    lam_values = np.unique(lam)
    z_v = p.vertices
    before = [m for m in p.media()[0]]
    after = [s.medium for s in p.surfaces]
    order = range(len(p.surfaces) - 1, -1, -1) if reverse else range(len(p.surfaces))
    path = []
    for k in order:
        s = p.surfaces[k]
        c = s.curvature
        q = pts - np.array([0.0, 0.0, z_v[k]])
        t, ok = _intersect(q, d, c)
        q = q + np.where(ok, t, 0.0)[..., None] * d
        if s.stop:
            if clip:
                ok &= _inside_stop(q[..., 0], q[..., 1], s.semi_diameter, p.stop_blades)
        else:
            if clip:
                ok &= q[..., 0] ** 2 + q[..., 1] ** 2 <= s.semi_diameter ** 2
            n_from, n_to = (after[k], before[k]) if reverse else (before[k], after[k])
            if len(lam_values) == 1:
                eta = np.full(pts.shape[:-1], n_from.index(float(lam_values[0])) / n_to.index(float(lam_values[0])))
            else:
                eta = np.asarray(n_from.index(lam)) / np.asarray(n_to.index(lam))
            normal = np.stack([c * q[..., 0], c * q[..., 1], c * q[..., 2] - 1.0], axis=-1)
            d, ok_t = _refract(d, normal, eta)
            ok &= ok_t
        alive &= ok
        pts = q + np.array([0.0, 0.0, z_v[k]])
        if record:
            path.append(pts.copy())
    if record:
        return pts, d, alive, np.stack(path if not reverse else path[::-1])
    return pts, d, alive


def to_plane(points, directions, z):
    """Where rays meet the plane ``z = const`` (m)."""
    t = (z - points[..., 2]) / directions[..., 2]
    return points + t[..., None] * directions


def _object_rays(p, field, pupil_xy, pupil_z, start_z):
    """Rays from an object through points ``(x, y)`` of the plane ``z = pupil_z`` (object space, straight lines).

    ``field`` is ``("angle", theta)`` (radians, object at infinity, tilted towards +y) or ``("point", (x, y, z))``.
    Returns origins on ``z = start_z`` (or the object point) and directions.
    """
    kind, value = field
    target = np.concatenate([pupil_xy, np.full(pupil_xy.shape[:-1] + (1,), pupil_z)], axis=-1)
    if kind == "angle":
        d = np.broadcast_to(np.array([0.0, -math.sin(value), math.cos(value)]), target.shape).copy()
        origins = to_plane(target, d, start_z)
        return origins, d
    obj = np.broadcast_to(np.asarray(value, float), target.shape)
    d = target - obj
    return obj.copy(), d / np.linalg.norm(d, axis=-1, keepdims=True)


def _field(object_distance, field_angle=None, height=None):
    if math.isinf(object_distance):
        if height is not None:
            raise ValueError("an object at infinity is given by its field angle, not a height")
        return ("angle", float(field_angle or 0.0))
    if height is None:
        height = object_distance * math.tan(float(field_angle or 0.0))
    return ("point", (0.0, float(height), -float(object_distance)))


def aim_chief_ray(p: Prescription, field, wavelength=D_LINE):
    """The real chief ray of a field: the ray through the centre of the stop. Returns ``(origin, direction)``.

    Solved in the meridional plane by Brent's method on the ray's crossing of the paraxial entrance-pupil plane.
    """
    from scipy.optimize import brentq  # noqa: PLC0415

    fo = first_order(p, wavelength)
    k = p.stop_index
    start = front_cap_z(p) - 1e-3
    ep_z = fo.entrance_pupil_position
    z_stop = p.vertices[k]

    def stop_heights(ys):
        ys = np.atleast_1d(np.asarray(ys, float))
        xy = np.stack([np.zeros_like(ys), ys], axis=-1)
        o, d = _object_rays(p, field, xy, ep_z, start)
        if k == 0:
            return to_plane(o, d, z_stop)[:, 1]
        pts, dd = _trace_unclipped(p, o, d, wavelength, upto=k)
        return to_plane(pts, dd, z_stop)[:, 1]

    def stop_height(y):
        return float(stop_heights([y])[0])

    # bracket the root: scan the entrance-pupil plane's meridian (the paraxial guess 0 is poor for wide angles,
    # where pupil aberration is large and many rays miss a surface), then refine the sign change nearest to 0
    if field[0] == "angle":
        reach = abs(math.tan(field[1])) * (abs(ep_z - start) + 1e-3) + 2 * p.surfaces[0].semi_diameter
    else:
        obj = np.asarray(field[1], float)
        reach = abs(obj[1]) * (1 + abs(ep_z - start) / max(abs(obj[2] - start), 1e-9)) + \
            2 * p.surfaces[0].semi_diameter
    ys = np.linspace(-reach, reach, 801)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        values = stop_heights(ys)
    finite = np.isfinite(values)
    change = np.nonzero(finite[:-1] & finite[1:] & (np.sign(values[:-1]) != np.sign(values[1:])))[0]
    exact = np.nonzero(finite & (values == 0))[0]
    if len(exact):
        lo = hi = float(ys[exact[np.argmin(np.abs(ys[exact]))]])
    elif len(change):
        i = change[np.argmin(np.abs(ys[change]))]
        lo, hi = float(ys[i]), float(ys[i + 1])
    else:
        raise ValueError(f"no real chief ray reaches the stop for field {field}")
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        y0 = lo if lo == hi else brentq(stop_height, lo, hi, xtol=1e-15, rtol=1e-15, maxiter=200)
    o, d = _object_rays(p, field, np.array([0.0, y0]), ep_z, start)
    return o, d


@np.errstate(invalid="ignore")
def _trace_unclipped(p, origins, directions, wavelength, upto):
    """Trace through surfaces ``0..upto-1`` ignoring apertures (for ray aiming; a miss gives NaN)."""
    pts, d = np.array(origins, float), np.array(directions, float)
    z_v = p.vertices
    before, _ = p.media()
    for k in range(upto):
        s = p.surfaces[k]
        c = s.curvature
        q = pts - np.array([0.0, 0.0, z_v[k]])
        t, ok = _intersect(q, d, c)
        q = q + np.where(ok, t, np.nan)[..., None] * d
        if not s.stop:
            eta = np.full(pts.shape[:-1], before[k].index(wavelength) / s.medium.index(wavelength))
            normal = np.stack([c * q[..., 0], c * q[..., 1], c * q[..., 2] - 1.0], axis=-1)
            d, _ = _refract(d, normal, eta)
        pts = q + np.array([0.0, 0.0, z_v[k]])
    return pts, d


def pupil_rays(p: Prescription, field, wavelength=D_LINE, *, samples=201, pupil="real"):
    """Rays of one field filling the entrance pupil, equally spaced on the paraxial entrance-pupil plane.

    ``pupil="real"``: a coarse grid first finds the region of the plane whose rays pass every aperture (the real,
    vignetted pupil, what a camera records); a ``samples x samples`` grid then covers its bounding box.
    ``pupil="paraxial"``: the grid covers the paraxial entrance pupil's disk (on the axis, diameter ``D_EP``) and
    no aperture clips (the convention of lens-design programs with paraxial ray aiming, such as optiland's).
    Returns ``(origins, directions, weights, pupil_xy)`` of the rays that pass: ``weights`` are the flux each ray
    carries (uniform for an object at infinity, ``cos / r^2`` of the grid cell's solid angle for a near object).
    """
    fo = first_order(p, wavelength)
    ep_z = fo.entrance_pupil_position
    start = front_cap_z(p) - 1e-3
    if pupil == "paraxial":
        radius = fo.entrance_pupil_diameter / 2
        xs = ((np.arange(samples) + 0.5) / samples * 2 - 1) * radius
        gx, gy = np.meshgrid(xs, xs)
        inside = gx ** 2 + gy ** 2 <= radius ** 2
        xy = np.stack([gx[inside], gy[inside]], axis=-1)
        o, d = _object_rays(p, field, xy, ep_z, start)
        _, _, alive = trace(p, o, d, wavelength, clip=False)
        return o[alive], d[alive], _ray_weights(field, xy, ep_z)[alive], xy[alive]
    if pupil != "real":
        raise ValueError(f"pupil = {pupil!r} is invalid: must be 'real' or 'paraxial'")
    o_c, d_c = aim_chief_ray(p, field, wavelength)
    centre = to_plane(o_c, d_c, ep_z)[..., :2].reshape(2)
    radius = 2.0 * fo.entrance_pupil_diameter + abs(centre[1])

    def grid(x0, x1, y0, y1, n):
        xs = x0 + (np.arange(n) + 0.5) * (x1 - x0) / n
        ys = y0 + (np.arange(n) + 0.5) * (y1 - y0) / n
        gx, gy = np.meshgrid(xs, ys)
        return np.stack([gx.ravel(), gy.ravel()], axis=-1), (x1 - x0) / n, (y1 - y0) / n

    xy, hx, hy = grid(centre[0] - radius, centre[0] + radius, centre[1] - radius, centre[1] + radius, 161)
    o, d = _object_rays(p, field, xy, ep_z, start)
    _, _, alive = trace(p, o, d, wavelength)
    if not alive.any():
        raise ValueError(f"no ray of field {field} passes the lens")
    sel = xy[alive]
    x0, y0 = sel.min(axis=0) - np.array([hx, hy])
    x1, y1 = sel.max(axis=0) + np.array([hx, hy])
    xy, hx, hy = grid(x0, x1, y0, y1, samples)
    o, d = _object_rays(p, field, xy, ep_z, start)
    _, _, alive = trace(p, o, d, wavelength)
    return o[alive], d[alive], _ray_weights(field, xy, ep_z)[alive], xy[alive]


def _ray_weights(field, xy, ep_z):
    """Flux per grid cell of the entrance-pupil plane: 1 for a distant object, ``cos / r^2`` for a near one."""
    if field[0] == "angle":
        return np.ones(len(xy))
    rel = np.concatenate([xy, np.full((len(xy), 1), ep_z)], axis=-1) - np.asarray(field[1])
    r2 = np.einsum("ij,ij->i", rel, rel)
    return rel[:, 2] / np.sqrt(r2) / r2


def entrance_pupil_solid_angle(p: Prescription, object_point, wavelength=D_LINE, *, samples=401):
    """Solid angle (sr) that the real entrance pupil subtends at a near object point (lens frame, m): the
    quadrature ``sum cos dA / r^2`` over the cells of the entrance-pupil plane whose rays pass the lens. A small
    Lambertian source of intensity ``I`` sends ``I`` times this into the lens."""
    field = ("point", tuple(float(x) for x in object_point))
    _, _, w, xy = pupil_rays(p, field, wavelength, samples=samples)
    xs = np.unique(xy[:, 0])
    ys = np.unique(xy[:, 1])
    cell = (xs[1] - xs[0]) * (ys[1] - ys[0]) if len(xs) > 1 and len(ys) > 1 else 0.0
    return float(np.sum(w) * cell)


def spot_diagram(p: Prescription, field, image_plane_z, wavelength=D_LINE, *, samples=201, pupil="real"):
    """Points ``(x, y)`` (m) where the rays of :func:`pupil_rays` meet the plane ``z = image_plane_z``, and their
    flux weights."""
    o, d, w, _ = pupil_rays(p, field, wavelength, samples=samples, pupil=pupil)
    pts, dd, alive = trace(p, o, d, wavelength, clip=(pupil == "real"))
    hit = to_plane(pts, dd, image_plane_z)
    return hit[:, :2], w


def spot_rms_radius(p: Prescription, field, image_plane_z, wavelength=D_LINE, *, samples=201, pupil="real"):
    """RMS radius (m) of the spot about its flux-weighted centroid, and the centroid ``(x, y)`` (m)."""
    xy, w = spot_diagram(p, field, image_plane_z, wavelength, samples=samples, pupil=pupil)
    centroid = np.average(xy, axis=0, weights=w)
    r2 = np.sum((xy - centroid) ** 2, axis=1)
    return float(math.sqrt(np.average(r2, weights=w))), centroid


def chief_ray_height(p: Prescription, field, image_plane_z, wavelength=D_LINE) -> float:
    """Height (m, along ``y``) where the real chief ray meets the plane ``z = image_plane_z``."""
    o, d = aim_chief_ray(p, field, wavelength)
    pts, dd, alive = trace(p, o, d, wavelength)
    return float(to_plane(pts, dd, image_plane_z).reshape(3)[1])


def distortion(p: Prescription, field_angles, object_distance=math.inf, wavelength=D_LINE):
    """Relative chief-ray distortion ``(y_real - y_paraxial) / y_paraxial`` at the paraxial image plane.

    ``y_paraxial`` is ``-f tan(theta)`` for an object at infinity and ``m h`` for an object at ``object_distance``
    (m) with height ``h = s tan(theta)``. Returns an array over ``field_angles`` (radians, non-zero).
    """
    fo = first_order(p, wavelength)
    z_img = fo.last_vertex + image_distance(p, object_distance, wavelength)
    out = []
    for theta in np.atleast_1d(np.asarray(field_angles, float)):
        field = _field(object_distance, theta)
        real = chief_ray_height(p, field, z_img, wavelength)
        if math.isinf(object_distance):
            parax = -fo.focal_length * math.tan(theta)
        else:
            parax = magnification(p, object_distance, wavelength) * field[1][1]
        out.append((real - parax) / parax)
    return np.array(out)


def field_curves(p: Prescription, field_angles, object_distance=math.inf, wavelength=D_LINE, *, step=1e-3):
    """Tangential and sagittal focus shifts (m, along the axis from the paraxial image plane) over the field.

    Each focus is where two rays a small step (``step`` of the entrance-pupil radius) either side of the chief ray,
    in the meridional (tangential) or sagittal direction, cross in image space. Returns ``(dz_t, dz_s)`` arrays.
    """
    fo = first_order(p, wavelength)
    z_img = fo.last_vertex + image_distance(p, object_distance, wavelength)
    start = front_cap_z(p) - 1e-3
    eps = step * fo.entrance_pupil_diameter / 2
    tang, sag = [], []
    for theta in np.atleast_1d(np.asarray(field_angles, float)):
        field = _field(object_distance, theta)
        o_c, d_c = aim_chief_ray(p, field, wavelength)
        centre = to_plane(o_c, d_c, fo.entrance_pupil_position).reshape(3)[:2]
        for offsets, out, axis in (((0.0, eps), tang, 1), ((eps, 0.0), sag, 0)):
            xy = np.array([centre + offsets, centre - np.array(offsets)])
            o, d = _object_rays(p, field, xy, fo.entrance_pupil_position, start)
            pts, dd, alive = trace(p, o, d, wavelength)
            # the z where the two rays' separation along `axis` vanishes (transverse crossing)
            a0, a1 = pts[0, axis], pts[1, axis]
            s0, s1 = dd[0, axis] / dd[0, 2], dd[1, axis] / dd[1, 2]
            z0, z1 = pts[0, 2], pts[1, 2]
            # x_i(z) = a_i + s_i (z - z_i)
            z = ((a1 - s1 * z1) - (a0 - s0 * z0)) / (s0 - s1)
            out.append(z - z_img)
    return np.array(tang), np.array(sag)


def longitudinal_colour(p: Prescription, object_distance=math.inf, wavelengths=(F_LINE, D_LINE, C_LINE)):
    """Paraxial image distances behind the last vertex (m) at each wavelength (default F, d, C lines)."""
    return np.array([image_distance(p, object_distance, lam) for lam in wavelengths])


# ============================================================================================ illumination
def _sampling_square(p, film_point, grid):
    """A grid of points on the rear sampling plane covering every ray that can pass from ``film_point``."""
    z_s = rear_plane_z(p)
    last = p.surfaces[-1]
    sag = abs(float(last.sag(last.semi_diameter)))
    dist = abs(film_point[2] - z_s)
    reach = last.semi_diameter + sag / max(dist, 1e-12) * (math.hypot(film_point[0], film_point[1]) +
                                                          last.semi_diameter)
    xs = (np.arange(grid) + 0.5) / grid * 2 * reach - reach
    gx, gy = np.meshgrid(xs, xs)
    pts = np.stack([gx.ravel(), gy.ravel(), np.full(gx.size, z_s)], axis=-1)
    return pts, (2 * reach / grid) ** 2


def _grid_on_plane(box, n, z):
    """An ``n x n`` midpoint grid over ``box = (x0, x1, y0, y1)`` on the plane ``z``, and the cell area."""
    u = (np.arange(n) + 0.5) / n
    gx, gy = np.meshgrid(box[0] + u * (box[1] - box[0]), box[2] + u * (box[3] - box[2]))
    return np.stack([gx.ravel(), gy.ravel(), np.full(gx.size, z)], axis=-1), \
        (box[1] - box[0]) * (box[3] - box[2]) / (n * n)


def pupil_region(p: Prescription, film_point, wavelength=D_LINE, *, coarse=64):
    """A box ``(x0, x1, y0, y1)`` on the rear plane (m) holding every ray from ``film_point`` that passes the lens:
    the passing points of a coarse grid over the whole rear element, grown by 1.5 cells, joined with the paraxial
    exit pupil's projection from the film point at twice its size (so a pupil smaller than a coarse cell is not
    missed)."""
    film_point = np.asarray(film_point, float)
    z_s = rear_plane_z(p)
    pts, area = _sampling_square(p, film_point, coarse)
    half = float(np.max(np.abs(pts[:, 0]))) + math.sqrt(area) / 2
    _, _, alive = trace(p, pts, pts - film_point, wavelength, reverse=True)
    fo = first_order(p, wavelength)
    scale = (z_s - film_point[2]) / (fo.exit_pupil_position - film_point[2])
    centre = film_point[:2] * (1 - scale)
    radius = abs(fo.exit_pupil_diameter / 2 * scale) * 2
    box = [centre[0] - radius, centre[0] + radius, centre[1] - radius, centre[1] + radius]
    if alive.any():
        cell = 1.5 * math.sqrt(area)
        sel = pts[alive, :2]
        box = [min(box[0], sel[:, 0].min() - cell), max(box[1], sel[:, 0].max() + cell),
               min(box[2], sel[:, 1].min() - cell), max(box[3], sel[:, 1].max() + cell)]
    return np.clip(np.array(box), -half, half)


def film_irradiance(p: Prescription, film_point, radiance=1.0, wavelength=D_LINE, *, grid=400):
    """Irradiance (W/m^2 per W m^-2 sr^-1, or lux per cd/m^2) at a film point behind the lens from a uniform
    scene of radiance ``radiance``: the quadrature ``L sum cos(th_film) cos(th_plane) dA / r^2`` over a
    ``grid x grid`` midpoint grid covering :func:`pupil_region` on the rear plane, counting the points whose rays
    pass the lens (the real exit pupil seen from that point; untilted film).
    """
    film_point = np.asarray(film_point, float)
    pts, area = _grid_on_plane(pupil_region(p, film_point, wavelength), grid, rear_plane_z(p))
    seg = pts - film_point
    r2 = np.einsum("ij,ij->i", seg, seg)
    d = seg / np.sqrt(r2)[:, None]
    _, _, alive = trace(p, pts, d, wavelength, reverse=True)
    cos = np.abs(d[:, 2])
    return float(radiance * np.sum((cos * cos / r2 * area)[alive]))


def relative_illumination(p: Prescription, film_radii, image_plane_z, wavelength=D_LINE, *, grid=400):
    """Film irradiance at heights ``film_radii`` (m, along ``-y``) relative to the axis, and ``cos^4`` of the angle
    from the paraxial exit pupil's centre (the thin-lens law) for comparison. Returns ``(ratio, cos4)``."""
    fo = first_order(p, wavelength)
    e0 = film_irradiance(p, (0.0, 0.0, image_plane_z), 1.0, wavelength, grid=grid)
    ratio, cos4 = [], []
    dist = image_plane_z - fo.exit_pupil_position
    for r in np.atleast_1d(np.asarray(film_radii, float)):
        ratio.append(film_irradiance(p, (0.0, -r, image_plane_z), 1.0, wavelength, grid=grid) / e0)
        cos4.append(float(_illuminance.relative_illuminance_cos4(math.atan2(r, dist))))
    return np.array(ratio), np.array(cos4)


def exit_pupil_bounds(p: Prescription, film_z: float, max_radius: float, *, bins: int = 48, grid: int = 48):
    """Per film radius, a rectangle on the rear sampling plane containing every ray that passes the lens.

    The film point ``(r, 0, film_z)`` is traced at both edges and the middle of each of ``bins`` radial bins
    (``0..max_radius``, m) through a ``grid x grid`` grid over its :func:`pupil_region` (a coarse pass over the
    whole rear element and the paraxial exit pupil), so the bound is as tight at f/8 as at f/2;
    the passing points' bounding box, grown by 1.5 fine cells, is the bound (pbrt-v4's method, refined; a
    polygonal stop is bounded by its circumscribed circle). For a film point at azimuth ``phi`` the rectangle is
    rotated by ``phi`` (rotational symmetry).

    Returns ``(z_plane, bounds)`` with ``bounds`` of shape ``(bins, 4)``: ``x_lo, x_hi, y_lo, y_hi`` (m; empty bins
    have ``x_lo > x_hi``).
    """
    circle = p.with_stop(blades=0) if p.stop_blades else p
    z_s = rear_plane_z(p)
    radii = np.linspace(0.0, max_radius, 2 * bins + 1)        # the bins' edges and middles
    films = np.stack([radii, np.zeros_like(radii), np.full_like(radii, film_z)], axis=-1)

    def passing_boxes(squares, n):
        """Trace an n x n grid over each film point's square (x0, x1, y0, y1); boxes of the passing points."""
        u = (np.arange(n) + 0.5) / n
        gx, gy = np.meshgrid(u, u)
        x = squares[:, :1] + gx.ravel()[None, :] * (squares[:, 1:2] - squares[:, :1])
        y = squares[:, 2:3] + gy.ravel()[None, :] * (squares[:, 3:4] - squares[:, 2:3])
        pts = np.stack([x, y, np.full_like(x, z_s)], axis=-1)
        _, _, alive = trace(circle, pts.reshape(-1, 3), (pts - films[:, None, :]).reshape(-1, 3), reverse=True)
        alive = alive.reshape(len(films), n * n)
        boxes = np.full((len(films), 4), np.nan)
        for j in range(len(films)):
            if alive[j].any():
                sel = pts[j, alive[j], :2]
                boxes[j] = [sel[:, 0].min(), sel[:, 0].max(), sel[:, 1].min(), sel[:, 1].max()]
        cell = np.stack([(squares[:, 1] - squares[:, 0]) / n, (squares[:, 3] - squares[:, 2]) / n], axis=-1)
        return boxes, cell

    grown = np.array([pupil_region(circle, film, coarse=max(grid // 2, 16)) for film in films])
    fine, cell = passing_boxes(grown, grid)
    out = np.zeros((bins, 4))
    for i in range(bins):
        rows = [j for j in (2 * i, 2 * i + 1, 2 * i + 2) if np.all(np.isfinite(fine[j]))]
        if not rows:
            out[i] = [1.0, -1.0, 1.0, -1.0]
            continue
        margin = 1.5 * np.max(cell[rows])
        out[i] = [min(fine[j, 0] for j in rows) - margin, max(fine[j, 1] for j in rows) + margin,
                  min(fine[j, 2] for j in rows) - margin, max(fine[j, 3] for j in rows) + margin]
    return z_s, out
