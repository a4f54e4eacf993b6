"""
The wave-optics PSF of a real lens: exit-pupil wavefront, FFT, Strehl ratio, MTF, encircled energy
==================================================================================================

The PSF of one field at one wavelength from the wavefront of real rays, in the scalar Debye (Fraunhofer)
approximation about the chief ray's image point (Born & Wolf 8.8 and 9.1; Welford ch. 6; Goodman 6.2).

Wavefront
---------
The reference sphere is centred on ``P``, where the real chief ray meets the image plane, and passes through the
chief ray's crossing of the paraxial exit-pupil plane (radius ``R``). Each ray's optical path length from the object
(a point, or for an object at infinity the plane wavefront through the chief ray's start) to the sphere, minus the
chief ray's, is the wavefront aberration ``W`` (m; positive: the ray's path is longer). A ray is labelled by its
direction cosines ``(L, M)`` (``x`` and ``y`` of the unit vector from its point on the sphere towards ``P``). The
field at ``P + (x, y, 0)`` on the image plane is

    U(x, y) = sum a(L, M) exp(i k [W(L, M) + L x + M y]) dL dM,        k = 2 pi / lambda,

since the distance from the sphere to ``P + (x, y, 0)`` is ``R + L x + M y`` to first order (the neglected term,
``(|x|^2 - (L x + M y)^2) / 2R``, is below lambda / 1000 within 20 um of ``P`` for ``R`` of a few cm).

Sampling
--------
The pupil is sampled on a **uniform square grid of** ``pupil_samples`` **points across the real exit pupil in**
``(L, M)`` (spacing ``dL``, width ``D_L``; the bounding box of the rays that pass), so that the sum is a discrete
Fourier transform: padded to ``n_fft = Q x pupil_samples`` points it gives ``U`` at the image pitch
``lambda / (n_fft dL) = lambda / (Q D_L)`` over a field ``lambda / dL`` wide. The rays that land on the grid are
found by a polynomial map from ``(L, M)`` to the entrance-pupil plane, fitted to a coarse trace and refined by two
Newton steps (one vectorised kernel call each; the residual is kept in :attr:`Wavefront.residual`). Every grid ray
is traced through the kernel with the clear apertures and the stop (:func:`~.rays.trace`): a ray that any rim or
the stop blocks carries nothing, so the pupil has the real, vignetted shape and the real exit pupil's distortion.

**The window holds the blur.** The PSF is periodic with the window ``lambda / dL = n lambda / D_L``: a blur wider
than it wraps round onto itself, and the sum still has unit power. Before the grid is traced, the coarse pass's rays
give the geometric blur on the image plane (twice the largest distance of a ray from ``P``, plus the Airy core's
``2.44 lambda / D_L``); the window must be :data:`WINDOW_MARGIN` times that, so the pupil needs ``n >= 1.2 W D_L /
lambda`` samples for a blur ``W`` (``D_L`` is about ``1 / N_w``: ``1.2 W / (lambda N_w)``). A wavefront sampled more
coarsely carries ``valid = False`` and its ``reason``, and every PSF of it is refused with that reason, which names
the pupil sampling that would hold the blur (or, past :data:`MAX_PUPIL_SAMPLES`, says to move the image plane
towards the focus). An image plane in front of the last surface's rearmost point is refused.

``Q >= 2`` (the default, :data:`PADDING`): ``|U|^2`` is a trigonometric polynomial of degree ``pupil_samples - 1``,
so ``2 pupil_samples`` samples per period hold it exactly. The encircled energy (:func:`encircled_energy`), the
peak between samples (:func:`psf_peak`) and the MTF are computed from its Fourier coefficients, not by pixel
quadrature. A coarser image pitch is refused.

Amplitude
---------
A distant object lights the entrance pupil uniformly; the flux per unit ``dL dM`` is the Jacobian ``|d(x, y) /
d(L, M)|`` of the entrance-pupil coordinates (the ray density), and the Debye integrand carries ``dOmega = dL dM /
N`` (``N`` the direction's ``z`` cosine): ``a = sqrt(|J| / N)`` (the ``1 / sqrt(cos)`` of the Richards-Wolf
integral for an aplanatic lens). For a near object point the ``cos / r^2`` variation of the entrance-pupil
irradiance, ``(D / 2 s)^2`` relative, is neglected. No Fresnel losses; no polarisation.

Strehl ratio
------------
The peak of the PSF (found between the samples) over the peak of the aberration-free PSF of the same pupil
(the same amplitude, ``W = 0``: ``|sum a|^2`` at ``P``).

References
----------
:cite:`BornWolf` M. Born, E. Wolf, *Principles of Optics*, 7th ed. (1999), 8.8 (the Debye integral), 9.1 (the
wave aberration on the reference sphere), 9.1.3 (the Strehl intensity).
:cite:`Welford1986` W. T. Welford, *Aberrations of Optical Systems* (1986), ch. 6 (wavefront aberration from the
optical path along real rays, the reference sphere on the chief ray's image).
:cite:`Goodman` J. W. Goodman, *Introduction to Fourier Optics*, 3rd ed. (2005), 6.2-6.4 (the PSF as the
Fourier transform of the pupil, the OTF as its autocorrelation).
:cite:`Richards1959` B. Richards, E. Wolf, Proc. R. Soc. A 253 (1959) 358 (the apodisation of an aplanatic focus).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..glass import D_LINE
from .paraxial import first_order
from .paraxial import image_distance as paraxial_image_distance
from .prescription import Prescription
from .rays import (
    RayAimingError,
    aim_chief_ray,
    check_field,
    describe_field,
    front_cap_z,
    object_rays,
    rear_plane_z,
    to_plane,
    trace,
)

__all__ = ["PADDING", "PUPIL_SAMPLES", "MAX_PUPIL_SAMPLES", "MAX_FFT", "WINDOW_MARGIN", "AMPLITUDES", "Wavefront",
           "wavefront", "window_samples", "psf", "strehl", "mtf",
           "psf_peak", "encircled_energy", "psf_centroid", "radial_profile", "sphere_directions", "pupil_psf",
           "wavefront_strehl", "wavefront_psf", "mtf_from_psf"]

PADDING = 2
"""Default ``Q``: FFT points per pupil sample (2: the PSF sampled at its Nyquist rate, ``lambda / (2 D_L)``)."""

PUPIL_SAMPLES = 256
"""Default pupil grid (points across the exit pupil's width in direction cosines)."""

MAX_PUPIL_SAMPLES = 2048
"""Largest pupil grid :func:`wavefront` takes (points across)."""

WINDOW_MARGIN = 1.2
"""The PSF's window ``lambda / dL`` must be at least this many times the blur it is to hold (module docstring)."""

MAX_FFT = 8192
"""Largest FFT size (points per side) a requested pitch may need."""

AMPLITUDES = ("density", "uniform")
"""The pupil amplitudes :func:`wavefront` offers."""

_COARSE = 48          # coarse grid (per side) for the polynomial map from (L, M) to the entrance pupil
_DEGREE = 6           # degree of that map
_NEWTON = 2           # Newton refinements of the grid rays


@dataclass(frozen=True)
class Wavefront:
    """The sampled exit-pupil wavefront of one field (SI).

    ``amplitude`` and ``opd`` are ``(n, n)`` arrays on the grid ``l`` (columns) x ``m`` (rows) of direction
    cosines (``amplitude`` 0 where no ray passes); ``reference`` the chief ray's image point (lens frame, m);
    ``radius`` the reference sphere's; ``spacing`` the grid step ``dL``; ``residual`` the largest distance (in
    direction cosines) between a grid point and the ray that stands for it; ``lost`` the rays dropped because they
    did not converge onto the grid; ``blur`` the width (m) the PSF's window must hold (the geometric blur about
    the reference point and the Airy core); ``window_samples`` the least pupil samples whose window holds it;
    ``valid`` whether the window ``lambda / dL`` does (:data:`WINDOW_MARGIN`), and ``reason`` why not (empty when
    valid). The PSF functions refuse an invalid wavefront with its reason."""

    amplitude: np.ndarray
    opd: np.ndarray
    l: np.ndarray  # noqa: E741
    m: np.ndarray
    spacing: float
    wavelength: float
    reference: tuple
    radius: float
    image_plane_z: float
    residual: float
    lost: int
    blur: float = 0.0
    window_samples: int = 0
    valid: bool = True
    reason: str = ""

    @property
    def window(self) -> float:
        """The PSF's window ``lambda / dL`` (m): its period on the image plane."""
        return self.wavelength / self.spacing

    @property
    def width(self) -> float:
        """``D_L``: the grid's width in direction cosines (``n dL``)."""
        return self.spacing * len(self.l)

    def pupil(self, aberrations: bool = True) -> np.ndarray:
        """The complex pupil ``a exp(i k W)`` (``aberrations=False``: ``a``, the aberration-free pupil)."""
        if not aberrations:
            return self.amplitude.astype(complex)
        return self.amplitude * np.exp(2j * math.pi / self.wavelength * self.opd)

    def rms(self) -> float:
        """RMS of ``W`` over the pupil (m), amplitude-squared weighted, piston removed."""
        w = self.amplitude ** 2
        mean = np.sum(w * self.opd) / np.sum(w)
        return float(math.sqrt(np.sum(w * (self.opd - mean) ** 2) / np.sum(w)))


def _check_inputs(field, wavelength, pupil_samples, pitch, image_distance):
    """``(field, wavelength)`` checked (:func:`~.rays.check_field`), and the numbers checked before any work."""
    field = check_field(field)
    lam = float(wavelength)
    if not (math.isfinite(lam) and 1e-8 < lam < 1e-4):
        raise ValueError(f"wavelength = {wavelength!r} m is out of range: must be in (1e-8, 1e-4) m (metres, not nm)")
    if isinstance(pupil_samples, bool) or not isinstance(pupil_samples, (int, np.integer)) or not \
            16 <= pupil_samples <= MAX_PUPIL_SAMPLES:
        raise ValueError(f"pupil_samples = {pupil_samples!r} is out of range: must be an integer in [16, "
                         f"{MAX_PUPIL_SAMPLES}]")
    if pitch is not None and not (math.isfinite(float(pitch)) and float(pitch) > 0):
        raise ValueError(f"pitch = {pitch!r} m is out of range: must be > 0")
    if image_distance is not None and not math.isfinite(float(image_distance)):
        raise ValueError(f"image_distance = {image_distance!r} m is out of range: must be finite")
    return field, lam


def _paraxial_image(p, field, lam) -> float:
    """The paraxial image of the field's object behind the last vertex (m)."""
    distance = math.inf if field[0] == "angle" else -float(field[1][2])
    return paraxial_image_distance(p, distance, lam)


def _image_plane(p, field, lam, image_distance) -> float:
    """``z`` of the image plane (lens frame, m): ``image_distance`` behind the last vertex, default the paraxial
    image of the field's object; a plane in front of the last surface's rearmost point is refused."""
    rear = rear_plane_z(p) - p.last_vertex
    if image_distance is None:
        distance = _paraxial_image(p, field, lam)
        if distance < rear:
            raise ValueError(f"the paraxial image of {describe_field(field)} lies {-distance:.6g} m in front of the "
                             f"last vertex (a virtual image): give image_distance, >= {rear:.6g} m")
        return p.last_vertex + distance
    if float(image_distance) < rear:
        raise ValueError(f"image_distance = {image_distance!r} m is out of range: the image plane must lie behind the "
                         f"lens's last surface: must be >= {rear:.6g} m (behind the last vertex)")
    return p.last_vertex + float(image_distance)


def _powers(x, degree):
    out = [np.ones_like(x)]
    for _ in range(degree):
        out.append(out[-1] * x)
    return out


def _monomials(u, v, degree):
    pu, pv = _powers(u, degree), _powers(v, degree)
    return np.stack([pu[i] * pv[j] for i in range(degree + 1) for j in range(degree + 1 - i)], axis=-1)


def _monomial_derivatives(u, v, degree):
    pu, pv = _powers(u, degree), _powers(v, degree)
    zero = np.zeros_like(u)
    du = [i * pu[i - 1] * pv[j] if i else zero for i in range(degree + 1) for j in range(degree + 1 - i)]
    dv = [j * pu[i] * pv[j - 1] if j else zero for i in range(degree + 1) for j in range(degree + 1 - i)]
    return np.stack(du, axis=-1), np.stack(dv, axis=-1)


class _Tracer:
    """Rays of one field from points of the entrance-pupil plane to the reference sphere: their direction cosines
    towards the reference point, optical path lengths to the sphere, and whether they pass."""

    def __init__(self, p, field, lam, z_img):
        self.p, self.field, self.lam = p, field, lam
        fo = first_order(p, lam)
        self.ep_z = fo.entrance_pupil_position
        self.start = front_cap_z(p) - 1e-3
        _, n_after = p.indices(lam)
        self.n_after = np.asarray(n_after, float)
        o_c, d_c = aim_chief_ray(p, field, lam)
        self.chief_origin, self.chief_direction = o_c.reshape(3), d_c.reshape(3)
        self.centre = to_plane(o_c, d_c, self.ep_z).reshape(3)[:2]
        pts, dd, alive = trace(p, o_c, d_c, lam)
        if not np.all(alive):
            raise RayAimingError(f"the chief ray of {describe_field(field)} does not pass the lens")
        pts, dd = pts.reshape(3), dd.reshape(3)
        self.reference = to_plane(pts, dd, z_img)
        if not math.isfinite(fo.exit_pupil_position):
            raise ValueError(f"prescription {p.name!r} is telecentric in image space (exit pupil at infinity): the "
                             "reference sphere is a plane, which this PSF does not handle")
        xp = to_plane(pts, dd, fo.exit_pupil_position)
        self.radius = float(np.linalg.norm(self.reference - xp))
        self.z_img = z_img
        self.chief_opl = None
        self.chief_opl = float(self.opl(o_c.reshape(1, 3), d_c.reshape(1, 3))[0][0])

    def rays(self, xy):
        return object_rays(self.p, self.field, xy, self.ep_z, self.start)

    def opl(self, origins, directions, clip=True):
        """``(opl to the sphere, (L, M), N, alive)`` of rays from ``origins`` along ``directions``."""
        pts, dd, alive, path = trace(self.p, origins, directions, self.lam, record=True, clip=clip)
        length = np.zeros(len(origins))
        if self.field[0] == "angle":
            # from the plane wavefront through the chief ray's start, normal to the (common) direction
            length += (origins - self.chief_origin) @ self.chief_direction
        previous = origins
        n_before = 1.0
        for k in range(path.shape[0]):
            step = path[k] - previous
            length += n_before * np.sqrt(np.einsum("ij,ij->i", step, step))
            previous = path[k]
            n_before = self.n_after[k]
        # last surface -> reference sphere (image space, index n_after[-1]): the crossing before the focus
        rel = pts - self.reference
        b = np.einsum("ij,ij->i", dd, rel)
        c = np.einsum("ij,ij->i", rel, rel) - self.radius ** 2
        with np.errstate(invalid="ignore"):
            t = -b - np.sqrt(b * b - c)
        length += n_before * t
        q = pts + t[:, None] * dd
        s = (self.reference - q) / self.radius
        alive = alive & np.isfinite(t)
        opl = length if self.chief_opl is None else length - self.chief_opl
        return opl, s[:, :2], s[:, 2], alive


def wavefront(prescription: Prescription, field, wavelength=D_LINE, *, image_distance=None,
              pupil_samples=PUPIL_SAMPLES, spacing=None, amplitude="density", pupil="real",
              window="report") -> Wavefront:
    """The exit-pupil wavefront of one field on a uniform grid of direction cosines (module docstring).

    Parameters
    ----------
    prescription : Prescription
    field : tuple
        ``("angle", theta)`` (rad) or ``("point", (x, y, z))`` (m), as in :mod:`~imageform.optics.lens.rays`.
    wavelength : float
        m.
    image_distance : float, optional
        The image plane behind the last vertex (m); default the paraxial image of the field's object.
    pupil_samples : int
        Grid points across the pupil's width (at least; a ``spacing`` can ask for more).
    spacing : float, optional
        Grid step ``dL`` (direction cosines); default the pupil's width over ``pupil_samples``.
    amplitude : {"density", "uniform"}
        ``"density"``: ``sqrt(|J| / N)`` (module docstring); ``"uniform"``: 1 wherever a ray passes (the
        convention of FFT PSFs that sample the entrance pupil as if it mapped linearly onto the exit pupil).
    pupil : {"real", "paraxial"}
        ``"real"``: the rays that pass every rim and the stop; ``"paraxial"``: the rays through the paraxial
        entrance pupil's disk (on the axis), no aperture clipping (the convention of lens-design programs with
        paraxial ray aiming, as :func:`~.rays.pupil_rays`).
    window : {"report", "refuse"}
        A window ``lambda / dL`` that does not hold the blur (module docstring): ``"report"`` returns the wavefront
        with ``valid = False`` and the ``reason``; ``"refuse"`` raises that reason before the grid is traced.
    """
    if window not in ("report", "refuse"):
        raise ValueError(f"window = {window!r} is invalid: must be 'report' or 'refuse'")
    if amplitude not in AMPLITUDES:
        raise ValueError(f"amplitude = {amplitude!r} is invalid: must be one of {AMPLITUDES}")
    if pupil not in ("real", "paraxial"):
        raise ValueError(f"pupil = {pupil!r} is invalid: must be 'real' or 'paraxial'")
    p = prescription
    field, lam = _check_inputs(field, wavelength, pupil_samples, None, image_distance)
    z_img = _image_plane(p, field, lam, image_distance)
    tracer = _Tracer(p, field, lam, z_img)
    fo = first_order(p, lam)

    # coarse pass: the real pupil's extent in (L, M) and the map (L, M) -> entrance-pupil plane
    reach = 2.0 * fo.entrance_pupil_diameter
    xs = (np.arange(161) + 0.5) / 161 * 2 - 1
    gx, gy = np.meshgrid(tracer.centre[0] + reach * xs, tracer.centre[1] + reach * xs)
    xy = np.stack([gx.ravel(), gy.ravel()], axis=-1)
    real = pupil == "real"
    r_ep = fo.entrance_pupil_diameter / 2

    def inside(points):
        return real or np.einsum("ij,ij->i", points, points) <= r_ep * r_ep

    o, d = tracer.rays(xy)
    pts, dd, alive = trace(p, o, d, lam, clip=real)
    alive = alive & inside(xy)
    if not alive.any():
        raise RayAimingError(f"no ray of {describe_field(field)} passes the lens")
    with np.errstate(invalid="ignore", divide="ignore"):
        hits = to_plane(pts[alive], dd[alive], z_img)[:, :2] - np.asarray(tracer.reference[:2])
    geometric = 2.0 * float(np.max(np.hypot(hits[:, 0], hits[:, 1])))
    cell = 2 * reach / 161
    lo, hi = xy[alive].min(axis=0) - 1.5 * cell, xy[alive].max(axis=0) + 1.5 * cell
    cx = lo[0] + (np.arange(_COARSE) + 0.5) / _COARSE * (hi[0] - lo[0])
    cy = lo[1] + (np.arange(_COARSE) + 0.5) / _COARSE * (hi[1] - lo[1])
    gx, gy = np.meshgrid(cx, cy)
    xy = np.stack([gx.ravel(), gy.ravel()], axis=-1)
    o, d = tracer.rays(xy)
    _, lm, _, ok = tracer.opl(o, d, clip=False)
    if real:
        _, lm_pass, _, passing = tracer.opl(o, d)
    else:
        lm_pass, passing = lm, ok & inside(xy)
    if not passing.any():
        raise RayAimingError(f"no ray of {describe_field(field)} passes the lens")
    box_lo, box_hi = lm_pass[passing].min(axis=0), lm_pass[passing].max(axis=0)
    # the pupil's width, grown by one coarse cell's image so that no passing ray falls outside the grid
    mapped_cell = np.max(np.abs(box_hi - box_lo)) / max(1, int(np.sqrt(passing.sum())))
    width = float(np.max(box_hi - box_lo)) + 2 * mapped_cell
    n = int(pupil_samples)
    step = width / n if spacing is None else float(spacing)
    if step <= 0 or not math.isfinite(step):
        raise ValueError(f"spacing = {spacing!r} is out of range: must be > 0")
    n = max(n, int(math.ceil(width / step)))
    blur = geometric + 2.44 * lam / width
    needed = int(math.ceil(WINDOW_MARGIN * blur * width / lam))
    reason = _window_reason(p, field, lam, image_distance, n, step, width, blur, needed)
    if reason and window == "refuse":
        raise ValueError(reason)
    mid = 0.5 * (box_lo + box_hi)
    scale = 0.5 * width
    fit = ok & np.all(np.isfinite(lm), axis=1)
    u = (lm[fit] - mid) / scale
    basis = _monomials(u[:, 0], u[:, 1], _DEGREE)
    coef, *_ = np.linalg.lstsq(basis, xy[fit], rcond=None)

    # the grid and the rays that land on it: the polynomial guess, then Newton steps with its Jacobian
    axis = (np.arange(n) - (n - 1) / 2) * step
    gl, gm = np.meshgrid(mid[0] + axis, mid[1] + axis)
    target = np.stack([gl.ravel(), gm.ravel()], axis=-1)
    t = (target - mid) / scale
    xy = _monomials(t[:, 0], t[:, 1], _DEGREE) @ coef
    du, dv = _monomial_derivatives(t[:, 0], t[:, 1], _DEGREE)
    jac = np.stack([du @ coef, dv @ coef], axis=-1) / scale      # d(x, y) / d(L, M): rows x, y; columns L, M
    for _ in range(_NEWTON):
        o, d = tracer.rays(xy)
        _, got, _, _ = tracer.opl(o, d, clip=False)
        miss = np.where(np.isfinite(got), target - got, 0.0)
        xy = xy + np.einsum("nij,nj->ni", jac, miss)
    o, d = tracer.rays(xy)
    opd, got, cos_z, alive = tracer.opl(o, d, clip=real)
    alive = alive & inside(xy)
    error = np.linalg.norm(np.where(np.isfinite(got), got - target, np.inf), axis=1)
    converged = error <= 1e-3 * step
    lost = int(np.sum(alive & ~converged))
    alive = alive & converged
    residual = float(np.max(error[alive])) if alive.any() else 0.0
    density = np.abs(np.linalg.det(jac))
    if amplitude == "uniform":
        weight = np.where(alive, 1.0, 0.0)
    else:
        weight = np.where(alive, np.sqrt(density / np.where(alive, cos_z, 1.0)), 0.0)
    opd = np.where(alive, opd, 0.0)
    return Wavefront(amplitude=weight.reshape(n, n), opd=opd.reshape(n, n), l=mid[0] + axis, m=mid[1] + axis,
                     spacing=step, wavelength=lam, reference=tuple(float(c) for c in tracer.reference),
                     radius=tracer.radius, image_plane_z=z_img, residual=residual, lost=lost, blur=blur,
                     window_samples=needed, valid=not reason, reason=reason)


def window_samples(prescription: Prescription, field, wavelength=D_LINE, *, image_distance=None,
                   pupil="real") -> int:
    """The least ``pupil_samples`` whose PSF window holds the field's blur (module docstring): from the coarse
    pass of :func:`wavefront` (and a 16-point grid). Arguments as :func:`wavefront`.

    >>> from imageform.optics.lens import load_prescription, stop_diameter_for_f_number
    >>> from imageform import resources
    >>> lens = load_prescription(resources.scenes_folder() / "lenses" / "dgauss.50mm.dat")
    >>> lens = lens.with_stop(stop_diameter_for_f_number(lens, 8.0))
    >>> window_samples(lens, ("angle", 0.0), 550e-9) <= 16      # in focus at f/8: a few Airy cores
    True
    """
    return wavefront(prescription, field, wavelength, image_distance=image_distance, pupil_samples=16,
                     pupil=pupil).window_samples


def _window_reason(p, field, lam, image_distance, n, step, width, blur, needed) -> str:
    """Why a grid of ``n`` points at the step ``step`` (direction cosines) cannot hold ``blur`` (m) in its PSF's
    window, and what would: the empty string when it can (module docstring)."""
    window = lam / step
    if window >= WINDOW_MARGIN * blur:
        return ""
    where = "at the paraxial image" if image_distance is None else f"at image_distance = {image_distance!r} m"
    focus = _paraxial_image(p, field, lam)
    distance = focus if image_distance is None else float(image_distance)
    # the defocus's share of the blur, |dz| D_L: where it is most of it, a plane nearer the focus helps
    if abs(distance - focus) * width > 0.5 * blur:
        nearer = f"an image plane nearer the focus (the paraxial image is at image_distance = {focus:.6g} m)"
    else:
        nearer = "a smaller aperture (the blur is the lens's aberration at this field, not defocus)"
    what = (f"pupil_samples >= {needed} (1.2 W D_L / lambda, D_L = {width:.4g} ~ 1 / N_w), or {nearer}"
            if needed <= MAX_PUPIL_SAMPLES else
            f"pupil_samples >= {needed}, more than the {MAX_PUPIL_SAMPLES} allowed: choose {nearer}")
    return (f"the PSF window does not hold the blur: {where} the blur of {describe_field(field)} is "
            f"{blur / 1e-3:.4g} mm across, and {n} pupil samples give a window lambda / dL = {window / 1e-3:.4g} mm "
            f"(at least {WINDOW_MARGIN} x the blur is needed): it needs {what}")


def sphere_directions(prescription: Prescription, field, pupil_xy, wavelength=D_LINE, *, image_distance=None):
    """Rays of ``field`` through points ``(x, y)`` of the paraxial entrance-pupil plane (m): the direction cosines
    ``(L, M)`` of their points on the reference sphere seen from its centre, and whether they pass the lens (the
    real pupil's edge in the coordinates of :func:`wavefront`)."""
    p = prescription
    field, lam = _check_inputs(field, wavelength, PUPIL_SAMPLES, None, image_distance)
    tracer = _Tracer(p, field, lam, _image_plane(p, field, lam, image_distance))
    o, d = tracer.rays(np.atleast_2d(np.asarray(pupil_xy, float)))
    _, lm, _, alive = tracer.opl(o, d)
    return lm, alive


def _fft_size(lam, pupil_samples, pitch, width):
    """``(n_fft, spacing)``: the FFT size and grid step that give ``pitch`` (m) exactly, or ``Q = PADDING``."""
    if pitch is None:
        return PADDING * pupil_samples, width / pupil_samples
    nyquist = lam / (2 * width)
    if pitch > nyquist * (1 + 1e-12):
        raise ValueError(f"pitch = {pitch / 1e-6:.6g} um is out of range: must be <= lambda / (2 D_L) = "
                         f"{nyquist / 1e-6:.6g} um (the PSF's Nyquist pitch at this pupil)")
    step0 = width / pupil_samples
    n_fft = int(math.ceil(lam / (pitch * step0)))
    if n_fft > MAX_FFT:
        raise ValueError(f"pitch = {pitch / 1e-6:.6g} um is out of range: it needs an FFT of {n_fft} points "
                         f"(at most {MAX_FFT}); must be >= {lam / (MAX_FFT * step0) / 1e-6:.6g} um at "
                         f"pupil_samples = {pupil_samples}")
    return n_fft, lam / (n_fft * pitch)


def pupil_psf(wf: Wavefront, n_fft, aberrations=True):
    """The unnormalised FFT PSF of a sampled wavefront (``aberrations=False``: of its aberration-free pupil):
    ``|sum a exp(ik(W + Lx + My))|^2`` on the ``n_fft`` grid, the reference point at index ``n_fft // 2``. A
    wavefront whose window does not hold its blur (``wf.valid`` false) is refused with its reason."""
    if not wf.valid:
        raise ValueError(wf.reason)
    n = len(wf.l)
    padded = np.zeros((n_fft, n_fft), complex)
    padded[:n, :n] = wf.pupil(aberrations)
    field = np.fft.ifft2(padded) * (n_fft * n_fft)          # sum_n P_n exp(+2 pi i n m / n_fft)
    return np.fft.fftshift(np.abs(field) ** 2)


def wavefront_psf(wf: Wavefront, n_fft):
    """``(psf, pitch)`` of a sampled wavefront on an ``n_fft`` FFT: the PSF of unit sum and its image-plane
    pitch ``lambda / (n_fft dL)`` (m), as :func:`psf` returns them."""
    image = pupil_psf(wf, n_fft)
    return image / image.sum(), wf.wavelength / (n_fft * wf.spacing)


def _prepare(prescription, field, wavelength, image_distance, pupil_samples, pitch, amplitude="density",
             pupil="real"):
    field, lam = _check_inputs(field, wavelength, pupil_samples, pitch, image_distance)
    # the window is refused before the grid is traced, but after a pitch that cannot be had at all
    wf = wavefront(prescription, field, lam, image_distance=image_distance, pupil_samples=pupil_samples,
                   amplitude=amplitude, pupil=pupil, window="refuse" if pitch is None else "report")
    n_fft, step = _fft_size(lam, pupil_samples, None if pitch is None else float(pitch), wf.width)
    if step < wf.spacing * (1 - 1e-12):
        wf = wavefront(prescription, field, lam, image_distance=image_distance, pupil_samples=pupil_samples,
                       spacing=step, amplitude=amplitude, pupil=pupil, window="refuse")
    elif not wf.valid:
        raise ValueError(wf.reason)
    # n_fft dL = lambda / pitch >= 2 D_L: the grid's outermost rows (outside the pupil: the box has a margin of a
    # coarse cell) are the only ones that a rounded-up n could push past the Nyquist limit, and they carry nothing
    return wf, n_fft, lam / (n_fft * wf.spacing)


def psf(prescription: Prescription, field, wavelength=D_LINE, *, image_distance=None, pupil_samples=PUPIL_SAMPLES,
        pitch=None, amplitude="density", pupil="real"):
    """The wave-optics PSF of a real lens: ``(psf, pitch)`` (module docstring).

    Parameters
    ----------
    prescription : Prescription
    field : tuple
        ``("angle", theta)`` (rad, an object at infinity) or ``("point", (x, y, z))`` (lens frame, m).
    wavelength : float
        m (default the d line).
    image_distance : float, optional
        Image plane behind the last vertex (m); default the paraxial image of the field's object.
    pupil_samples : int
        Pupil grid points across the real exit pupil (in direction cosines).
    pitch : float, optional
        Image-plane sample spacing (m); at most the Nyquist pitch ``lambda / (2 D_L)``; default exactly that
        (``Q = 2``). A coarser pitch is refused once the pupil's width ``D_L`` is known (after the trace).
    amplitude : {"density", "uniform"}
        The pupil amplitude (:func:`wavefront`).
    pupil : {"real", "paraxial"}
        The pupil's extent (:func:`wavefront`).

    Returns
    -------
    psf : ndarray, (n_fft, n_fft)
        Unit sum; ``psf[i, j]`` at ``x = (j - n_fft // 2) pitch``, ``y = (i - n_fft // 2) pitch`` from the chief
        ray's image point on the image plane (lens frame: ``x`` right, ``y`` up).
    pitch : float
        m.

    Examples
    --------
    >>> from imageform.optics.lens import load_prescription, stop_diameter_for_f_number
    >>> from imageform import resources
    >>> lens = load_prescription(resources.scenes_folder() / "lenses" / "dgauss.50mm.dat")
    >>> lens = lens.with_stop(stop_diameter_for_f_number(lens, 8.0))
    >>> image, pitch = psf(lens, ("angle", 0.0), 550e-9, pupil_samples=64)
    >>> peak, _ = psf_peak(image, pitch)     # per unit area, over the Airy peak pi / (4 (lambda N)^2) of unit power
    >>> image.shape, round(float(peak / pitch**2 * 4 * (550e-9 * 8.0) ** 2 / np.pi), 2)   # about the Strehl ratio
    ((128, 128), 0.99)
    """
    wf, n_fft, _ = _prepare(prescription, field, wavelength, image_distance, pupil_samples, pitch, amplitude, pupil)
    return wavefront_psf(wf, n_fft)


def _coefficients(image):
    """Fourier coefficients ``c_k`` of a Nyquist-sampled PSF with the reference point at index ``n // 2``:
    ``I(x) = sum_k c_k exp(2 pi i k . x / T)``, ``T = n pitch``, ``x`` from the reference point."""
    image = np.asarray(image, float)
    if image.ndim != 2 or image.shape[0] != image.shape[1] or image.shape[0] < 4:
        raise ValueError(f"psf of shape {image.shape} is invalid: must be a square 2-D array (at least 4 x 4)")
    n = image.shape[0]
    return np.fft.fft2(np.fft.ifftshift(image)) / (n * n), np.fft.fftfreq(n) * n


def psf_peak(image, pitch=1.0):
    """The maximum of a Nyquist-sampled PSF between its samples, by its band-limited (trigonometric)
    interpolation: ``(value, (x, y))``, position from the reference point (index ``n // 2``) in units of ``pitch``.

    The value is in the units of ``image`` (a sample's value, not a pixel's integral). Two zooms of 17 x 17 points,
    over +-1 and +-1/8 sample, locate the peak to 1/128 of a sample per axis.

    >>> x = (np.arange(64) - 32) * 0.3
    >>> g = np.exp(-((x[None, :] - 0.1) ** 2 + (x[:, None] + 0.05) ** 2) / 2)
    >>> value, (px, py) = psf_peak(g, 0.3)
    >>> round(value, 4), round(float(px), 2), round(float(py), 2)
    (1.0, 0.1, -0.05)
    """
    c, k = _coefficients(image)
    n = len(k)
    image = np.asarray(image, float)
    iy, ix = np.unravel_index(int(np.argmax(image)), image.shape)
    cy, cx = float(iy - n // 2), float(ix - n // 2)
    value = float(image[iy, ix])
    for half in (1.0, 0.125):
        offsets = np.linspace(-half, half, 17)
        ey = np.exp(2j * math.pi * np.outer(cy + offsets, k) / n)
        ex = np.exp(2j * math.pi * np.outer(cx + offsets, k) / n)
        zoom = np.real(ey @ c @ ex.T)
        j, i = np.unravel_index(int(np.argmax(zoom)), zoom.shape)
        if zoom[j, i] >= value:
            value = float(zoom[j, i])
            cy, cx = cy + offsets[j], cx + offsets[i]
    return value, (float(cx * pitch), float(cy * pitch))


def encircled_energy(image, pitch, radii, centre=(0.0, 0.0)):
    """The share of a Nyquist-sampled PSF's power within ``radii`` (m) of ``centre`` (m, from the reference point),
    exactly from its Fourier series (no pixel quadrature): ``sum_k c_k exp(2 pi i k.x0/T) r J1(2 pi nu r) / nu
    / (c_0 T^2)``, ``nu = |k| / T``, the disk's transform (Goodman 2.1).

    The PSF is periodic with period ``T = n pitch`` (the FFT's); radii should stay well inside ``T / 2``.

    >>> from imageform.optics import diffraction
    >>> x = (np.arange(256) - 128) * 0.5e-6
    >>> airy = diffraction.airy_intensity(np.hypot(x[None, :], x[:, None]), 550e-9, 8.0)   # coarse, not exact
    >>> 0.80 < float(encircled_energy(airy, 0.5e-6, [5.3665e-6])[0]) < 0.87
    True
    """
    c, k = _coefficients(image)
    pitch = float(pitch)
    if not (math.isfinite(pitch) and pitch > 0):
        raise ValueError(f"pitch = {pitch!r} m is out of range: must be > 0")
    radii = np.atleast_1d(np.asarray(radii, float))
    if np.any(~np.isfinite(radii)) or np.any(radii < 0):
        raise ValueError(f"radii = {radii.tolist()!r} are out of range: must be finite and >= 0")
    from scipy import special

    n = len(k)
    period = n * pitch
    ky, kx = np.meshgrid(k, k, indexing="ij")
    nu = np.hypot(kx, ky) / period
    shift = np.exp(2j * math.pi * (kx * centre[0] + ky * centre[1]) / period)
    weighted = c * shift
    total = np.real(c[0, 0]) * period * period
    out = []
    for r in radii:
        with np.errstate(invalid="ignore", divide="ignore"):
            disk = np.where(nu > 0, r * special.j1(2 * math.pi * nu * r) / np.where(nu > 0, nu, 1.0),
                            math.pi * r * r)
        out.append(float(np.real(np.sum(weighted * disk)) / total))
    return np.array(out)


def radial_profile(image, pitch, radii, centre=(0.0, 0.0)):
    """The azimuthal average of a Nyquist-sampled PSF at ``radii`` (m) about ``centre`` (m), exactly from its
    Fourier series: ``sum_k c_k exp(2 pi i k.x0/T) J0(2 pi nu r)`` (in the units of ``image``'s samples)."""
    from scipy import special

    c, k = _coefficients(image)
    period = len(k) * float(pitch)
    ky, kx = np.meshgrid(k, k, indexing="ij")
    nu = np.hypot(kx, ky) / period
    weighted = c * np.exp(2j * math.pi * (kx * centre[0] + ky * centre[1]) / period)
    return np.array([float(np.real(np.sum(weighted * special.j0(2 * math.pi * nu * r))))
                     for r in np.atleast_1d(np.asarray(radii, float))])


def psf_centroid(image, pitch):
    """The PSF's centroid ``(x, y)`` (m, from the reference point): the first moment of the samples over the
    FFT's field (the PSF is assumed to fall off well inside it)."""
    image = np.asarray(image, float)
    n = image.shape[0]
    x = (np.arange(n) - n // 2) * float(pitch)
    total = image.sum()
    return float(np.sum(image.sum(axis=0) * x) / total), float(np.sum(image.sum(axis=1) * x) / total)


def strehl(prescription: Prescription, field, wavelength=D_LINE, *, image_distance=None,
           pupil_samples=PUPIL_SAMPLES, amplitude="density", pupil="real") -> float:
    """The Strehl ratio: the PSF's peak (between samples, :func:`psf_peak`) over the peak of the aberration-free
    PSF of the same pupil (the same amplitude and vignetting, ``W = 0``). Arguments as :func:`psf`.

    >>> from imageform.optics.lens import load_prescription, stop_diameter_for_f_number
    >>> from imageform import resources
    >>> lens = load_prescription(resources.scenes_folder() / "lenses" / "dgauss.50mm.dat")
    >>> lens = lens.with_stop(stop_diameter_for_f_number(lens, 16.0))
    >>> strehl(lens, ("angle", 0.0), 550e-9, pupil_samples=64) > 0.99
    True
    """
    wf, n_fft, _ = _prepare(prescription, field, wavelength, image_distance, pupil_samples, None, amplitude, pupil)
    return wavefront_strehl(wf, n_fft)


def wavefront_strehl(wf, n_fft):
    """The Strehl ratio of a sampled wavefront on an ``n_fft`` FFT (``>= 2 n``; see :func:`strehl`)."""
    image = pupil_psf(wf, n_fft)
    peak, _ = psf_peak(image)
    return float(peak / np.sum(wf.amplitude) ** 2)


def mtf(prescription: Prescription, field, wavelength=D_LINE, *, image_distance=None, pupil_samples=PUPIL_SAMPLES,
        amplitude="density"):
    """The MTF from the PSF's Fourier coefficients (the normalised pupil autocorrelation): ``(frequencies,
    tangential, sagittal)``, frequencies in cycles per metre from 0 to the cut-off ``D_L / lambda``; tangential
    along ``y`` (the meridional plane), sagittal along ``x``. Arguments as :func:`psf`.

    >>> from imageform.optics.lens import load_prescription, stop_diameter_for_f_number
    >>> from imageform import resources
    >>> lens = load_prescription(resources.scenes_folder() / "lenses" / "dgauss.50mm.dat")
    >>> lens = lens.with_stop(stop_diameter_for_f_number(lens, 16.0))
    >>> nu, t, s = mtf(lens, ("angle", 0.0), 550e-9, pupil_samples=64)
    >>> j = int(np.argmin(np.abs(nu * 550e-9 * 16.0 - 0.5)))      # half the cut-off 1 / (lambda N)
    >>> round(float(t[j]), 2)     # diffraction-limited: (2 / pi) (acos x - x sqrt(1 - x^2)) = 0.39 at x = 0.5
    0.39
    """
    image, pitch = psf(prescription, field, wavelength, image_distance=image_distance, pupil_samples=pupil_samples,
                       amplitude=amplitude)
    return mtf_from_psf(image, pitch)


def mtf_from_psf(image, pitch):
    """``(frequencies, tangential, sagittal)`` of a Nyquist-sampled PSF (see :func:`mtf`)."""
    c, k = _coefficients(image)
    n = len(k)
    half = n // 2
    nu = np.arange(half) / (n * float(pitch))
    norm = abs(c[0, 0])
    tangential = np.abs(c[:half, 0]) / norm
    sagittal = np.abs(c[0, :half]) / norm
    return nu, tangential, sagittal

