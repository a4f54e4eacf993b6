"""
Camera geometry shared by every physical camera
===============================================

A pure-numpy description of a physical camera: the optical elements along
the axis, the film's placement (image distance, shift, tilt, readout) and the
analytic predictions that belong to it (asked of :mod:`imageform.optics`).
The Mitsuba sensors (:mod:`imageform.cameras.sensors`) trace rays through a
:class:`CameraModel`; this module never imports mitsuba.

Frame: ``camera`` coordinates, ``x`` right, ``y`` up, ``z`` forward (towards
the scene), origin at the camera's reference point (contract: the aperture
centre, the principal plane, the front principal plane or the front
element). The film lies behind, at negative ``z``. SI units.

Every camera is a chain of **elements**, scene side first. An element has a
front plane ``z_front`` and a back plane ``z_back <= z_front``; a ray crosses
it at one height ``r`` on both planes (so a thick lens is one element whose
planes are its principal planes, ``Delta`` apart), its slope changing by
``-r / f`` (Notes eq. 11) with ``f = inf`` for a bare aperture (the pinhole).
``radius`` is the clear aperture; rays outside it are stopped.

References
----------
:cite:`Notes` Optics notes, eqs. (11), (15), (31)-(35).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from ..image import pixel_centres
from ..optics import _validation, compound, illuminance, thin_lens
from ..optics import lens as real_lens

__all__ = ["Element", "Film", "CameraModel", "READOUTS", "CAMERA_TYPES"]

READOUTS = ("upright", "as_formed")
CAMERA_TYPES = ("pinhole", "thin_lens", "thick_lens", "compound", "lens")


def _finite(name, value, *, positive=False, nonzero=False):
    """One number through the analytic model's validators (one validation layer for the physics:
    :mod:`imageform.optics._validation`; the scene loader checks names and units)."""
    check = _validation.positive if positive else _validation.nonzero if nonzero else _validation.finite
    array = check(value, name)
    if array.ndim:
        raise ValueError(f"{name} = {value!r} is invalid: must be one number")
    return float(array)




@dataclass(frozen=True)
class Element:
    """One optical element of the chain (camera frame, metres).

    Attributes
    ----------
    z_front, z_back : float
        Axial positions of the scene-side and film-side planes, ``z_back <= z_front``.
    focal_length : float
        ``f`` (m), ``inf`` for a bare aperture.
    radius : float
        Clear-aperture radius (m); 0 only for the ideal pinhole.
    """

    z_front: float
    z_back: float
    focal_length: float
    radius: float

    @property
    def power(self) -> float:
        """``1/f`` (1/m), 0 for a bare aperture."""
        return 0.0 if math.isinf(self.focal_length) else 1.0 / self.focal_length

    @property
    def area(self) -> float:
        return math.pi * self.radius**2


@dataclass(frozen=True)
class Film:
    """Film size, sampling and placement (metres, radians).

    ``shift`` is in image coordinates of the chosen readout; ``tilt`` follows
    the contract (``tilt[0]`` about the horizontal centre line, positive moving
    the edge that records the top of the upright image towards the lens; then
    ``tilt[1]`` about the vertical centre line, positive moving the edge that
    records the right of the upright image towards the lens).
    """

    width: float
    height: float
    pixels: tuple[int, int]
    shift: tuple[float, float] = (0.0, 0.0)
    tilt: tuple[float, float] = (0.0, 0.0)
    readout: str = "upright"

    def __post_init__(self):
        _finite("film.width", self.width, positive=True)
        _finite("film.height", self.height, positive=True)
        if len(self.pixels) != 2:
            raise ValueError(f"film.pixels = {self.pixels!r} is invalid: must be [W, H]")
        for name, n in zip(("film.pixels[0]", "film.pixels[1]"), self.pixels, strict=True):
            if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
                raise ValueError(f"{name} = {n!r} is out of range: must be an integer >= 1")
        if len(self.shift) != 2:
            raise ValueError(f"film.shift = {self.shift!r} is invalid: must be [u, v]")
        for i, s in enumerate(self.shift):
            _finite(f"film.shift[{i}]", s)
        if len(self.tilt) != 2:
            raise ValueError(f"film.tilt = {self.tilt!r} is invalid: must be [about horizontal, about vertical]")
        for i, t in enumerate(self.tilt):
            t = _finite(f"film.tilt[{i}]", t)
            if not abs(t) < math.pi / 2:
                raise ValueError(f"film.tilt[{i}] = {math.degrees(t)!r} deg is out of range: must be in (-90, 90) deg")
        if self.readout not in READOUTS:
            raise ValueError(f"film.readout = {self.readout!r} is invalid: must be one of {list(READOUTS)}")

    @property
    def readout_sign(self) -> float:
        """+1 for upright readout, -1 as formed (upright = as formed rotated by 180 deg)."""
        return 1.0 if self.readout == "upright" else -1.0

    @property
    def area(self) -> float:
        return self.width * self.height

    @property
    def pixel_area(self) -> float:
        return self.area / (self.pixels[0] * self.pixels[1])

    def frame(self, film_z: float):
        """Film centre and axes in camera coordinates.

        Returns ``(centre, e_a, e_b, normal)``: ``e_a``, ``e_b`` are the directions
        of increasing *upright* image coordinates ``u``, ``v`` (on the untilted
        film ``e_a = -x``, ``e_b = -y``: the upright image is the film rotated by
        180 deg), ``normal`` points towards the lens.
        """
        s = self.readout_sign
        centre = np.array([-s * self.shift[0], -s * self.shift[1], film_z])
        e_a = np.array([-1.0, 0.0, 0.0])
        e_b = np.array([0.0, -1.0, 0.0])
        n = np.array([0.0, 0.0, 1.0])
        t0, t1 = self.tilt
        # about the horizontal centre line (axis e_a): the +v edge moves towards the lens (+z)
        e_b, n = math.cos(t0) * e_b + math.sin(t0) * n, -math.sin(t0) * e_b + math.cos(t0) * n
        # then about the (tilted) vertical centre line (axis e_b): the +u edge moves towards the lens
        e_a, n = math.cos(t1) * e_a + math.sin(t1) * n, -math.sin(t1) * e_a + math.cos(t1) * n
        return centre, e_a, e_b, n

    def point(self, film_z: float, u, v):
        """Camera-frame point of image coordinates ``(u, v)`` (readout frame, m)."""
        centre, e_a, e_b, _ = self.frame(film_z)
        s = self.readout_sign
        a = s * (np.asarray(u, float) - self.shift[0])
        b = s * (np.asarray(v, float) - self.shift[1])
        return centre + a[..., None] * e_a + b[..., None] * e_b

    def pixel_centres(self):
        """``(u, v)`` of pixel centres (1-D, length W and H), contract formula (m)."""
        return pixel_centres(self.width, self.height, self.pixels, self.shift)


@dataclass(frozen=True)
class CameraModel:
    """A physical camera: element chain, film, and where it is in focus.

    Use the constructors :meth:`pinhole`, :meth:`thin_lens`, :meth:`thick_lens`,
    :meth:`compound`; they validate every parameter.
    """

    kind: str
    elements: tuple
    image_distance: float
    film: Film
    ideal: bool = False
    focal_lengths: tuple = field(default=())
    diffraction: bool = False
    wavelength: float = 550e-9
    prescription: object = None

    def with_diffraction(self, wavelength: float = 550e-9) -> "CameraModel":
        """The same camera with the wave-optics spread of its aperture stop (``wavelength`` in m, used by mono
        and rgb variants; spectral variants diffract each ray at its own wavelength)."""
        lam = _finite("wavelength", wavelength, positive=True)
        if not 100e-9 <= lam <= 10e-6:
            raise ValueError(f"wavelength = {lam * 1e9:g} nm is out of range: must be in [100, 10000] nm")
        if self.kind == "lens" and self.prescription.stop_blades:
            raise ValueError("diffraction is modelled for a circular stop: stop_blades must be 0")
        if self.ideal:
            raise ValueError("diffraction needs a finite aperture: the ideal pinhole (aperture_diameter = 0) would "
                             "spread every point over the whole half space")
        return dataclasses.replace(self, diffraction=True, wavelength=lam)

    # ------------------------------------------------------------------ constructors
    @classmethod
    def pinhole(cls, aperture_diameter, image_distance, film: Film):
        """A circular hole of diameter ``d`` in an opaque plane; ``d = 0`` is the ideal pinhole.

        ``aperture_diameter = 0`` (exactly) selects the ideal-pinhole limit, in
        which pixels hold irradiance *per unit hole area* (W m^-2 per m^2).
        """
        d = _finite("aperture_diameter", aperture_diameter)
        if d < 0:
            raise ValueError(f"aperture_diameter = {d!r} is out of range: must be > 0 (or exactly 0 for the "
                             "ideal pinhole limit)")
        s_i = _finite("image_distance", image_distance, positive=True)
        return cls("pinhole", (Element(0.0, 0.0, math.inf, d / 2),), s_i, film, ideal=(d == 0))

    @classmethod
    def thin_lens(cls, focal_length, aperture_diameter, image_distance, film: Film):
        f = _finite("focal_length", focal_length, nonzero=True)
        d = _finite("aperture_diameter", aperture_diameter, positive=True)
        s_i = _finite("image_distance", image_distance, positive=True)
        return cls("thin_lens", (Element(0.0, 0.0, f, d / 2),), s_i, film, focal_lengths=(f,))

    @classmethod
    def thick_lens(cls, focal_length, aperture_diameter, image_distance, principal_plane_separation, film: Film):
        f = _finite("focal_length", focal_length, nonzero=True)
        d = _finite("aperture_diameter", aperture_diameter, positive=True)
        s_i = _finite("image_distance", image_distance, positive=True)
        delta = _finite("principal_plane_separation", principal_plane_separation)
        # the rear plane lies Delta behind the front one (towards the film, -z)
        return cls("thick_lens", (Element(0.0, -delta, f, d / 2),), s_i, film, focal_lengths=(f,))

    @classmethod
    def compound(cls, elements, image_distance, film: Film):
        """Thin lenses ``[(focal_length, behind, diameter), ...]``, front element first.

        ``behind`` is each element's distance behind the front element (0 for
        the first), strictly increasing; the film is ``image_distance`` behind
        the last element.
        """
        if not elements:
            raise ValueError("elements = [] is invalid: a compound lens needs at least one element")
        chain, focal = [], []
        previous = None
        for i, item in enumerate(elements):
            try:
                f, behind, diameter = item
            except (TypeError, ValueError):
                raise ValueError(f"elements[{i}] = {item!r} is invalid: must be (focal_length, behind, diameter)") \
                    from None
            f = _finite(f"elements[{i}].focal_length", f, nonzero=True)
            behind = _finite(f"elements[{i}].behind", behind)
            diameter = _finite(f"elements[{i}].diameter", diameter, positive=True)
            if i == 0 and behind != 0:
                raise ValueError(f"elements[0].behind = {behind!r} is out of range: the front element is at 0")
            if previous is not None and not behind > previous:
                raise ValueError(f"elements[{i}].behind = {behind!r} is out of range: must be > "
                                 f"elements[{i - 1}].behind = {previous!r} (front to back, no overlap)")
            previous = behind
            chain.append(Element(-behind, -behind, f, diameter / 2))
            focal.append(f)
        s_i = _finite("image_distance", image_distance, positive=True)
        return cls("compound", tuple(chain), s_i, film, focal_lengths=tuple(focal))

    @classmethod
    def lens(cls, prescription, image_distance, film: Film):
        """A real lens (:class:`imageform.optics.lens.Prescription`): the camera origin is the front vertex,
        the film ``image_distance`` behind the last vertex."""
        if not isinstance(prescription, real_lens.Prescription):
            raise ValueError(f"prescription = {prescription!r} is invalid: must be an imageform.optics.lens."
                             "Prescription")
        s_i = _finite("image_distance", image_distance, positive=True)
        reach, surface = cls._rearmost_glass(prescription)
        if not s_i > reach:
            raise ValueError(f"image_distance = {s_i / 1e-3:g} mm is out of range: the film would cut the glass "
                             f"(surface {surface}'s clear aperture reaches {reach / 1e-3:.6g} mm behind the last "
                             f"vertex); must be > {reach / 1e-3:.6g} mm")
        fo = real_lens.first_order(prescription)
        return cls("lens", (), s_i, film, focal_lengths=(fo.focal_length,), prescription=prescription)

    @staticmethod
    def _rearmost_glass(prescription) -> tuple[float, int]:
        """How far behind the last vertex any surface reaches within its clear aperture (m; 0 for a flat or
        concave rear), and which surface: its sag sampled from the axis to the rim."""
        vertices = np.asarray(prescription.vertices, float)
        last = float(vertices[-1])
        reach, which = 0.0, len(prescription.surfaces) - 1
        for k, surface in enumerate(prescription.surfaces):
            heights = np.linspace(0.0, float(surface.semi_diameter), 65)
            z = float(vertices[k] + np.max(np.asarray(surface.sag(heights), float))) - last
            if z > reach:
                reach, which = z, k
        return reach, which

    # ------------------------------------------------------------------ geometry
    @property
    def film_z(self) -> float:
        """Camera-frame depth of the (untilted) film centre: ``S_I`` behind the last back plane (for a real
        lens: behind its last vertex)."""
        if self.kind == "lens":
            return -(self.prescription.last_vertex + self.image_distance)
        return self.elements[-1].z_back - self.image_distance

    def first_order(self):
        """First-order data of a real lens (:class:`imageform.optics.lens.FirstOrder`), else None."""
        return real_lens.first_order(self.prescription) if self.kind == "lens" else None

    def film_frame(self):
        return self.film.frame(self.film_z)

    # ------------------------------------------------------------------ predictions (imageform.optics)
    def lens_system(self) -> compound.ThinLensSystem | None:
        """Paraxial model of the lens elements (None for the pinhole)."""
        if self.kind in ("pinhole", "lens"):
            return None
        if self.kind == "compound":
            return compound.ThinLensSystem(self.focal_lengths, tuple(-e.z_front for e in self.elements))
        return compound.ThinLensSystem(self.focal_lengths, (0.0,))

    @property
    def focal_length(self) -> float | None:
        if self.kind == "lens":
            return self.first_order().focal_length
        system = self.lens_system()
        return None if system is None else system.focal_length

    @property
    def aperture_diameter(self) -> float:
        """Diameter of the front element (the entrance aperture for one element; the entrance pupil of a real
        lens)."""
        if self.kind == "lens":
            return self.first_order().entrance_pupil_diameter
        return 2 * self.elements[0].radius

    def principal_planes(self):
        """Camera-frame depths ``(front, rear)`` of the principal planes, or None (pinhole)."""
        if self.kind == "pinhole":
            return None
        if self.kind == "thick_lens":
            return self.elements[0].z_front, self.elements[0].z_back
        if self.kind == "lens":
            fo = self.first_order()
            return -fo.front_principal_plane, -fo.rear_principal_plane
        system = self.lens_system()
        return -system.front_principal_plane, -system.rear_principal_plane

    def rear_image_distance(self) -> float:
        """Film distance from the rear principal plane (the S_I of eqs. 14-15) (m)."""
        if self.kind == "pinhole":
            return self.image_distance
        _, rear = self.principal_planes()
        return rear - self.film_z

    def focus_distance_from_front_principal_plane(self) -> float:
        """Object distance ``S_O`` from the front principal plane whose paraxial image lies on the film (m).

        The lens equation (Notes eq. 15) solved for ``S_O`` with the film distance from the rear principal
        plane. ``inf`` when the film is in the rear focal plane (and for the pinhole). Negative when no real
        object is in focus: the film nearer than the rear focal plane of a converging lens, or any film behind
        a diverging one (only a virtual object would be sharp; every real object is imaged defocused). A film
        within rounding of the rear focal plane (16 ulp: ``focus_distance = 1e30`` puts it there) is focused at
        infinity, rather than at a huge distance of either sign.
        """
        if self.kind == "pinhole":
            return math.inf
        f, s_i = self.focal_length, self.rear_image_distance()
        if abs(s_i - f) <= 16 * np.finfo(float).eps * max(abs(s_i), abs(f)):
            return math.inf
        return float(thin_lens.object_distance(f, s_i))

    def focus_distance_from_origin(self) -> float:
        """The same in-focus object distance measured from the camera origin (m): the scene key's datum.

        The origin is the contract's: the principal plane (thin lens), the front principal plane (thick
        lens), the front element (compound lens), the front vertex (real lens). ``inf`` for the pinhole and
        for a film in the rear focal plane; not positive when no real object is in focus.

        Examples
        --------
        >>> film = Film(0.01, 0.01, (4, 4))
        >>> lens = CameraModel.compound([(0.1, 0.0, 0.02), (0.1, 0.05, 0.02)], 0.07, film)
        >>> round(lens.focus_distance_from_origin() - lens.focus_distance_from_front_principal_plane(), 12)
        -0.033333333333
        """
        focus = self.focus_distance_from_front_principal_plane()
        if math.isinf(focus):
            return focus
        return focus + self.principal_planes()[0]

    def object_distance_from_front_principal_plane(self, depth: float) -> float:
        """Object distance from the front principal plane (m) of a point ``depth`` in front of the camera origin
        along the axis (the pinhole: its aperture)."""
        if self.kind == "pinhole":
            return float(depth)
        return float(depth) - self.principal_planes()[0]

    def aperture_stop(self) -> int:
        """Index of the element that is the aperture stop (paraxial marginal ray from infinity)."""
        if self.kind == "lens":
            return self.prescription.stop_index
        if len(self.elements) == 1:
            return 0
        return self.lens_system().aperture_stop([e.radius for e in self.elements])

    def entrance_pupil(self):
        """``(depth, diameter)`` of the entrance pupil: camera-frame depth (m, +z towards the scene) and
        diameter (m). One element: the element itself (its front plane)."""
        if self.kind == "lens":
            fo = self.first_order()
            return -fo.entrance_pupil_position, fo.entrance_pupil_diameter
        if len(self.elements) == 1:
            return self.elements[0].z_front, 2 * self.elements[0].radius
        position, diameter = self.lens_system().entrance_pupil([e.radius for e in self.elements])
        return -position, diameter

    def exit_pupil(self):
        """``(depth, diameter)`` of the exit pupil (camera frame, m). One element: its back plane."""
        if self.kind == "lens":
            fo = self.first_order()
            return -fo.exit_pupil_position, fo.exit_pupil_diameter
        if len(self.elements) == 1:
            return self.elements[0].z_back, 2 * self.elements[0].radius
        position, diameter = self.lens_system().exit_pupil([e.radius for e in self.elements])
        return -position, diameter

    def f_number(self) -> float | None:
        """Standard f-number ``f / D_EP`` with the entrance-pupil diameter (None for the pinhole)."""
        if self.kind == "pinhole":
            return None
        return float(self.focal_length / self.entrance_pupil()[1])

    def on_axis_illuminance(self, luminance: float) -> float:
        """Exact on-axis film illuminance for a uniform scene of ``luminance`` (cd/m^2 -> lux).

        ``pi L sin^2(alpha)`` with the cone from the film's axial point to the exit pupil
        (``illuminance.film_illuminance_exact``): the stop seen from the film. For ideal thin lenses the
        paraxial exit pupil is exact (their ray map is linear in the slopes).
        """
        if self.ideal:
            raise ValueError("the ideal pinhole has no finite illuminance (it measures irradiance per unit hole area)")
        if self.kind == "lens":
            # a real lens: quadrature over its real exit pupil seen from the film's axial point
            return real_lens.film_irradiance(self.prescription, (0.0, 0.0, -self.film_z), luminance)
        depth, diameter = self.exit_pupil()
        return float(illuminance.film_illuminance_exact(luminance, diameter, depth - self.film_z))

    def on_axis_illuminance_paraxial(self, luminance: float) -> float:
        """Notes eq. (27) with the exit pupil: ``pi L D_XP^2 / (4 d^2)`` (lux)."""
        if self.ideal:
            raise ValueError("the ideal pinhole has no finite illuminance (it measures irradiance per unit hole area)")
        depth, diameter = self.exit_pupil()
        return float(illuminance.lens_illuminance_paraxial(luminance, diameter, depth - self.film_z))
