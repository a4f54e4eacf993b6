"""
The wave-optics PSF of a real lens: the Airy limit, optiland's FFT PSF
======================================================================

:func:`imageform.optics.lens.psf` computes the PSF of the double Gauss
(``scenes/lenses/dgauss.50mm.dat``) from the exit-pupil wavefront of real rays.

- Stopped down to f/22 the residual wavefront is below lambda / 4000 RMS, and the
  PSF is the Airy pattern of the real exit pupil's disk: its first dark ring at
  ``j_1,1 lambda / (2 pi NA)`` (``1.22 lambda N`` with ``N = 1 / (2 NA)``), 83.78 %
  of the power inside it (Born & Wolf 8.5.2). The model error is computed, not
  guessed: the change from 128 to 256 pupil samples (the FFT's sampling), the
  residual aberration (the PSF with ``W`` against the aberration-free PSF of the
  same pupil) and the apodisation (the ray-density amplitude against a uniform one).
- The Strehl ratio and the encircled energy at 1, 2 and 4 Airy radii against
  optiland's FFT PSF (``optiland.psf.FFTPSF``, 256 pupil rays, a 512 grid), in
  optiland's convention: the paraxial entrance pupil (no rims), uniform amplitude,
  the entrance pupil taken as mapping linearly onto the exit pupil. Both PSFs are
  Nyquist-sampled, so the peak and the encircled energy are read from their Fourier
  series by the same functions. optiland scales its image by the rim rays' directions,
  the Debye integral by their points on the reference sphere: the difference (their
  transverse aberration over ``R``, 0.3-0.7 %) moves its radii, a stated model term of
  the encircled-energy rows (:func:`~imageform.optics.lens.psf.psf_peak`,
  :func:`~imageform.optics.lens.psf.encircled_energy`).
- The renders' diffraction (``camera.diffraction``, a deflection at the stop) of an
  axial point through the double Gauss at f/8 and at full aperture: the encircled
  energy at 1, 2 and 4 Airy radii against the deflection model's own Monte Carlo (the
  prediction) and the wave PSF (the truth it approximates; status ``approximation``
  where the deflection model's error shows).

References
----------
:cite:`BornWolf` M. Born, E. Wolf, *Principles of Optics*, 7th ed., 8.5.2 (Airy), 9.1 (wave aberration).
:cite:`optiland` K. van Dyke *et al.*, optiland 0.6.3, ``optiland.psf.fft``.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from ...optics import diffraction
from ...optics import lens as real_lens
from ...optics.lens import kernel as lens_kernel
from ...optics.lens.psf import (
    encircled_energy,
    psf,
    psf_peak,
    pupil_psf,
    radial_profile,
    sphere_directions,
    strehl,
    wavefront,
    wavefront_strehl,
    window_samples,
)
from ..claims import Outcome, claim
from ..harness import Settings, point_source, spot_films
from ..outside import optiland_lens
from ..registry import experiment
from .real_lens import lens_path

__all__ = ["wave_psf", "wave_psf_optiland", "wave_psf_renders", "airy_limit", "optiland_rows", "real_marginal_na",
           "render_rows"]

LAMBDA = 550e-9
"""The wavelength of every row (m)."""


def real_marginal_na(p, wavelength=LAMBDA):
    """``sin U'`` of the pupil's rim: the direction sine, seen from the reference sphere's centre, of the point
    where the real axial ray through the rim of the stop (the largest entrance-pupil height whose ray passes, by
    bisection on the meridian) crosses the reference sphere."""
    fo = real_lens.first_order(p, wavelength)
    lo, hi = 0.0, fo.entrance_pupil_diameter
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        _, alive = sphere_directions(p, ("angle", 0.0), [[0.0, mid]], wavelength)
        lo, hi = (mid, hi) if alive[0] else (lo, mid)
    lm, _ = sphere_directions(p, ("angle", 0.0), [[0.0, lo]], wavelength)
    return float(abs(lm[0, 1]))


def _first_zero(image, pitch, guess):
    from scipy import optimize

    best = optimize.minimize_scalar(lambda r: radial_profile(image, pitch, [r])[0],
                                    bounds=(0.8 * guess, 1.2 * guess), method="bounded", options={"xatol": 1e-14})
    return float(best.x)


def _airy_numbers(p, samples, amplitude, aberrations):
    wf = wavefront(p, ("angle", 0.0), LAMBDA, pupil_samples=samples, amplitude=amplitude)
    n_fft = 2 * len(wf.l)
    image = pupil_psf(wf, n_fft, aberrations)
    image = image / image.sum()
    return image, LAMBDA / (n_fft * wf.spacing), wf


def airy_limit(s: Settings):
    """The double Gauss at f/22 on axis: the wave PSF is the Airy pattern (first dark ring, encircled energy)."""
    base = real_lens.load_prescription(lens_path("dgauss50"))
    f_number = 22.0
    p = base.with_stop(real_lens.stop_diameter_for_f_number(base, f_number, LAMBDA))
    na = real_marginal_na(p)
    r0 = diffraction.AIRY_FIRST_ZERO / (2 * math.pi) * LAMBDA / na
    n_w = real_lens.working_f_number(p, math.inf, LAMBDA)
    r_paraxial = float(diffraction.airy_first_zero_radius(LAMBDA, n_w))
    ee_airy = float(diffraction.airy_encircled_energy(r0, LAMBDA, 1 / (2 * na)))
    coarser, coarse, fine = (64, 128, 256) if s.quick else (128, 256, 512)
    values = {}
    for samples in (coarser, coarse, fine):
        for amplitude in ("density", "uniform"):
            for aberrations in (True, False):
                if samples != fine and (amplitude, aberrations) != ("density", True):
                    continue
                image, pitch, wf = _airy_numbers(p, samples, amplitude, aberrations)
                values[samples, amplitude, aberrations] = (_first_zero(image, pitch, r0),
                                                           float(encircled_energy(image, pitch, [r0])[0]), wf)
    zero, ee, wf = values[fine, "density", True]

    # the lattice's pupil holds count x dL^2 of the disk's pi NA^2: the Airy scale of the sampled disk moves by the
    # square root of that ratio (the first ring's radius does; the energy inside it does not to first order, since
    # the PSF vanishes there)
    count = int(np.count_nonzero(wf.amplitude))
    lattice = abs(1 - math.sqrt(math.pi * na * na / (count * wf.spacing ** 2)))

    def error(i):
        # convergence: two successive halvings of the pupil grid (the lattice error is not monotone in n); the
        # ring's radius also carries the lattice's area error, which halvings need not reveal
        pairs = ((fine, coarse),) if i == 0 else ((fine, coarse), (coarse, coarser))
        sampling = sum(abs(values[a, "density", True][i] - values[b, "density", True][i]) for a, b in pairs)
        if i == 0:
            sampling += lattice * r0
        aberration = abs(values[fine, "density", True][i] - values[fine, "density", False][i])
        apodisation = abs(values[fine, "density", False][i] - values[fine, "uniform", False][i])
        return sampling + aberration + apodisation, (sampling, aberration, apodisation)

    e_zero, parts_zero = error(0)
    e_ee, parts_ee = error(1)
    note = ("computed (no render): the wave PSF against the Airy pattern's closed form; "
            f"f/{f_number:g} on axis at {LAMBDA * 1e9:g} nm, {fine} pupil samples, residual wavefront "
            f"{wf.rms() / LAMBDA:.2e} lambda RMS; NA = sin U' = {na:.6f} of the real marginal ray")
    rows = [claim("wave_psf_airy_zero_f22", f"wave PSF of the double Gauss at f/{f_number:g}: the first dark ring at "
                  "j_1,1 lambda / (2 pi NA) (1.22 lambda N)", measured=zero / 1e-6, stderr=0.0,
                  predicted=r0 / 1e-6, unit="um", model_error=e_zero / 1e-6,
                  evidence_note=note + f"; the paraxial 1.22 lambda N_w (N_w = {n_w:.4f}) gives "
                                f"{r_paraxial / 1e-6:.5f} um; measured: the minimum of the PSF's azimuthal average "
                                "(from its Fourier series); model error: sampling "
                                f"({coarse} vs {fine} samples, and the lattice's area {lattice:.1e}) "
                                f"{parts_zero[0] / 1e-6:.1e}, residual aberration {parts_zero[1] / 1e-6:.1e}, "
                                f"apodisation {parts_zero[2] / 1e-6:.1e} um"),
            claim("wave_psf_airy_energy_f22", f"wave PSF of the double Gauss at f/{f_number:g}: {100 * ee_airy:.2f} % "
                  "of the power inside the first dark ring", measured=ee, stderr=0.0, predicted=ee_airy, unit="",
                  model_error=e_ee,
                  evidence_note=note + "; the encircled energy from the PSF's Fourier series (no pixel quadrature); "
                                f"model error: sampling {parts_ee[0]:.1e}, residual aberration {parts_ee[1]:.1e}, "
                                f"apodisation {parts_ee[2]:.1e}")]
    return rows


def _optiland_psf(p, image_distance, degrees, samples):
    """optiland's FFT PSF (its array, normalised to a diffraction-limited peak of 100) and its pitch (m)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from optiland.psf import FFTPSF
        from optiland.utils import get_working_FNO

        op = optiland_lens(p, image_distance, field_angles_deg=(degrees,), wavelength_um=LAMBDA * 1e6)
        field = (0.0, 1.0 if degrees else 0.0)
        result = FFTPSF(op, field, LAMBDA * 1e6, num_rays=samples, grid_size=2 * samples)
        # its pitch: lambda N_w / Q with Q = grid / (rays - 1) (optiland.psf.fft._get_psf_units), in m; N_w its
        # working f-number of the field and wavelength (the public optiland.utils.get_working_FNO its PSF calls)
        n_w = np.asarray(get_working_FNO(op, field, LAMBDA * 1e6), float).ravel()[0]
        pitch = LAMBDA * float(n_w) * (samples - 1) / (2 * samples)
        return np.asarray(result.psf, float), pitch


def optiland_rows(s: Settings):
    """Strehl ratio and encircled energy of the double Gauss against optiland's FFT PSF."""
    rows = []
    base = real_lens.load_prescription(lens_path("dgauss50"))
    cases = [(8.0, 0.0), (8.0, 10.0), (None, 0.0), (None, 5.0)]
    for f_number, degrees in cases:
        p = base if f_number is None else base.with_stop(real_lens.stop_diameter_for_f_number(base, f_number,
                                                                                              LAMBDA))
        fo = real_lens.first_order(p, LAMBDA)
        label = f"f/{fo.f_number:.3g}"
        key = f"f{fo.f_number:.2g}_{degrees:g}deg".replace(".", "p")
        field = ("angle", math.radians(degrees))
        n_w = real_lens.working_f_number(p, math.inf, LAMBDA)
        r_airy = float(diffraction.airy_first_zero_radius(LAMBDA, n_w))
        coarse, fine = (64, 128) if s.quick else (128, 256)
        need = window_samples(p, field, LAMBDA, pupil="paraxial")      # the PSF window must hold the blur
        coarse, fine = max(coarse, need), max(fine, 2 * need)
        ours, theirs = {}, {}
        for samples in (coarse, fine):
            image, pitch = psf(p, field, LAMBDA, pupil_samples=samples, amplitude="uniform", pupil="paraxial")
            wf = wavefront(p, field, LAMBDA, pupil_samples=samples, amplitude="uniform", pupil="paraxial")
            ours[samples] = (wavefront_strehl(wf, 2 * len(wf.l)),
                             encircled_energy(image, pitch, [r_airy, 2 * r_airy, 4 * r_airy]))
            arr, opitch = _optiland_psf(p, fo.back_focal_distance, degrees, samples)
            peak, _ = psf_peak(arr)
            theirs[samples] = (peak / 100.0, encircled_energy(arr, opitch, [r_airy, 2 * r_airy, 4 * r_airy]))
        strehl_sampling = abs(ours[fine][0] - ours[coarse][0]) + abs(theirs[fine][0] - theirs[coarse][0])
        note = (f"optiland 0.6.3 FFTPSF, {fine} rays on a {2 * fine} grid, chief-ray reference sphere, its peak "
                "read between samples from the Fourier series as ours; imageform's wave PSF in optiland's convention "
                "(paraxial entrance pupil, no rims, uniform amplitude); object at infinity, image plane at the "
                "paraxial focus; "
                f"imageform's own convention (real pupil, ray-density amplitude) gives Strehl "
                f"{strehl(p, field, LAMBDA, pupil_samples=fine):.4f}")
        rows.append(claim(f"wave_psf_strehl_{key}", f"double Gauss {label}, {degrees:g} deg: the Strehl ratio against "
                          "optiland's FFT PSF (1 %)", measured=theirs[fine][0], stderr=0.0, predicted=ours[fine][0],
                          unit="", model_error=0.01 * ours[fine][0] + strehl_sampling, evidence="outside",
                          evidence_note=note + "; model error: 1 % plus both programs' change from "
                                               f"{coarse} to {fine} rays ({strehl_sampling:.1e})"))
        # optiland scales its PSF by the working f-number of the four rim rays' directions; the Debye scale is set
        # by the directions of their points on the reference sphere seen from its centre. The two differ by the
        # rim rays' transverse aberration over R, which moves optiland's radii by the relative difference delta of
        # the two f-numbers: its encircled energy by up to |EE(r (1 +- delta)) - EE(r)| (from our PSF)
        delta = _scale_difference(p, field)
        image, pitch = psf(p, field, LAMBDA, pupil_samples=fine, amplitude="uniform", pupil="paraxial")
        for j, multiple in enumerate((1, 2, 4)):
            sampling = abs(ours[fine][1][j] - ours[coarse][1][j]) + abs(theirs[fine][1][j] - theirs[coarse][1][j])
            r = multiple * r_airy
            scale = float(np.max(np.abs(encircled_energy(image, pitch, [r * (1 - delta), r * (1 + delta)])
                                        - ours[fine][1][j])))
            rows.append(claim(f"wave_psf_ee{multiple}_{key}", f"double Gauss {label}, {degrees:g} deg: encircled "
                              f"energy within {multiple} Airy radii (1.22 lambda N_w) against optiland's (1 %)",
                              measured=float(theirs[fine][1][j]), stderr=0.0, predicted=float(ours[fine][1][j]),
                              unit="", model_error=0.01 * float(ours[fine][1][j]) + sampling + scale,
                              evidence="outside",
                              evidence_note=note + f"; about the chief ray's image point; both from the PSFs' "
                                                   f"Fourier series; model error: 1 % plus the change from {coarse} "
                                                   f"to {fine} rays ({sampling:.1e}) plus optiland's image scale "
                                                   f"(its f-number from the rim rays' directions, {100 * delta:.2f} "
                                                   f"% from the reference sphere's: {scale:.1e})"))
    return rows


def _scale_difference(p, field, wavelength=LAMBDA):
    """``|N_rays / N_sphere - 1|``: optiland's working f-number, ``1 / (2 sqrt(mean NA^2))`` over the four rim rays
    of the paraxial entrance pupil with ``NA`` the sine of each ray's angle to the chief ray
    (``optiland.psf.base.get_working_FNO``), against the same mean with ``NA`` the distance in direction cosines
    of the rays' points on the reference sphere from the chief ray's (the Debye integral's scale)."""
    fo = real_lens.first_order(p, wavelength)
    r = fo.entrance_pupil_diameter / 2
    rim = np.array([[r, 0.0], [-r, 0.0], [0.0, r], [0.0, -r]])
    start = real_lens.front_cap_z(p) - 1e-3
    o, d = real_lens.object_rays(p, field, rim, fo.entrance_pupil_position, start)
    _, dd, _ = real_lens.trace(p, o, d, wavelength, clip=False)
    o_c, d_c = real_lens.object_rays(p, field, np.zeros((1, 2)), fo.entrance_pupil_position, start)
    _, dd_c, _ = real_lens.trace(p, o_c, d_c, wavelength, clip=False)
    na_rays = np.linalg.norm(np.cross(dd, dd_c.reshape(1, 3)), axis=1)
    lm, _ = sphere_directions(p, field, np.concatenate([rim, np.zeros((1, 2))]), wavelength)
    na_sphere = np.linalg.norm(lm[:4] - lm[4], axis=1)
    return float(abs(math.sqrt(np.mean(na_sphere ** 2) / np.mean(na_rays ** 2)) - 1))


@experiment(claims=("wave_psf_airy_zero_f22", "wave_psf_airy_energy_f22"))
def wave_psf(s: Settings):
    """The wave-optics PSF of the double Gauss stopped down to f/22 is the Airy pattern."""
    return Outcome(airy_limit(s), {})


@experiment(claims=("wave_psf_strehl_f8_0deg", "wave_psf_ee1_f8_0deg", "wave_psf_ee2_f8_0deg", "wave_psf_ee4_f8_0deg",
                    "wave_psf_strehl_f8_10deg", "wave_psf_ee1_f8_10deg", "wave_psf_ee2_f8_10deg",
                    "wave_psf_ee4_f8_10deg", "wave_psf_strehl_f2_0deg", "wave_psf_ee1_f2_0deg", "wave_psf_ee2_f2_0deg",
                    "wave_psf_ee4_f2_0deg", "wave_psf_strehl_f2_5deg", "wave_psf_ee1_f2_5deg", "wave_psf_ee2_f2_5deg",
                    "wave_psf_ee4_f2_5deg"))
def wave_psf_optiland(s: Settings):
    """The wave-optics PSF of the double Gauss against optiland's FFT PSF (Strehl ratio, encircled energy)."""
    return Outcome(optiland_rows(s), {})


# ------------------------------------------------------------------------------------------- the renders' diffraction
RENDER_DISTANCE_MM = 1.0e6
"""The point source of the render rows: 1 km in front of the lens (its image lies 2.5 nm behind the focus of
infinity; its own geometric image, 0.1 um across for a 1 mm radius, is far below a pixel)."""


def _coverage(u, v, centre, radius, sub=8):
    """The area fraction of each pixel (centres ``u`` x ``v``, mm) inside the circle of ``radius`` (mm) about
    ``centre``: a ``sub x sub`` midpoint rule per pixel (the same weights for every film and prediction)."""
    du, dv = abs(u[1] - u[0]), abs(v[1] - v[0])
    offsets = (np.arange(sub) + 0.5) / sub - 0.5
    uu = (np.asarray(u)[:, None] + offsets[None, :] * du).ravel()
    vv = (np.asarray(v)[:, None] + offsets[None, :] * dv).ravel()
    inside = np.hypot(uu[None, :] - centre[0], vv[:, None] - centre[1]) <= radius
    return inside.reshape(len(v), sub, len(u), sub).mean(axis=(1, 3))


def _window_energy(film, u, v, radii, centre=(0.0, 0.0)):
    """The share of a film window's flux within each radius (mm) of ``centre``, pixel coverage weighted."""
    total = float(film.sum())
    return np.array([float(np.sum(film * _coverage(u, v, centre, r))) / total for r in radii])


def _wave_window(image, pitch, u, v, sub=4):
    """The wave PSF averaged over the film's pixels (centres ``u`` x ``v``, mm; the reference point at 0): its
    Fourier series evaluated on a ``sub x sub`` midpoint grid per pixel."""
    c = np.fft.fft2(np.fft.ifftshift(image)) / image.size
    n = image.shape[0]
    k = np.fft.fftfreq(n) * n
    period = n * pitch
    du, dv = abs(u[1] - u[0]) * 1e-3, abs(v[1] - v[0]) * 1e-3
    offsets = (np.arange(sub) + 0.5) / sub - 0.5
    xs = (np.asarray(u)[:, None] * 1e-3 + offsets[None, :] * du).ravel()
    ys = (np.asarray(v)[:, None] * 1e-3 + offsets[None, :] * dv).ravel()
    ex = np.exp(2j * math.pi * np.outer(xs, k) / period)
    ey = np.exp(2j * math.pi * np.outer(ys, k) / period)
    values = np.real(ey @ c @ ex.T)
    return values.reshape(len(v), sub, len(u), sub).mean(axis=(1, 3))


def _deflection_film(p, object_z, film_z, u, v, rays, seed, wavelength=LAMBDA):
    """The renders' diffraction model, in double precision on the ray-surface kernel: rays from an axial point
    through the entrance pupil (uniform by area: a distant point lights it evenly), deflected where they cross the
    stop by a slope drawn from the stop's Fraunhofer pattern (``sin theta = v lambda / (pi D)``, ``v`` from the
    inverse Airy encircled energy, azimuth uniform: the ``lens`` camera's deflection), traced to the film and
    binned into its pixels. Returns the binned film (rays per pixel)."""
    from drjit.llvm.ad import Float64

    rng = np.random.default_rng(seed)
    fo = real_lens.first_order(p, wavelength)
    radius = 0.55 * fo.entrance_pupil_diameter          # a disk over the whole pupil; the stop trims it
    r = radius * np.sqrt(rng.random(rays))
    phi = 2 * math.pi * rng.random(rays)
    xy = np.stack([r * np.cos(phi), r * np.sin(phi)], axis=-1)
    o, d = real_lens.object_rays(p, ("point", (0.0, 0.0, object_z)), xy, fo.entrance_pupil_position, 0.0)
    table, _ = diffraction.fraunhofer_angle_quantiles()
    g = rng.random(rays) * (len(table) - 1)
    i = np.minimum(g.astype(int), len(table) - 2)
    vv = table[i] + (g - i) * (table[i + 1] - table[i])
    sin_t = vv * wavelength / (math.pi * p.stop_diameter)
    psi = 2 * math.pi * rng.random(rays)
    delta = (Float64(sin_t * np.cos(psi)), Float64(sin_t * np.sin(psi)))

    def at_stop(direction):
        az = abs(direction[2])
        x, y, z = direction[0] + delta[0] * az, direction[1] + delta[1] * az, direction[2]
        norm = 1.0 / (x * x + y * y + z * z) ** 0.5
        return x * norm, y * norm, z * norm

    t = lens_kernel.trace_lens(p, o, d, wavelength, at_stop=at_stop)
    pts, dd, alive = t.position, t.direction, t.valid
    hit = real_lens.to_plane(pts[alive], dd[alive], film_z)[:, :2] / MM_M
    du, dv = abs(u[1] - u[0]), abs(v[1] - v[0])
    edges_u = np.concatenate([np.sort(u) - du / 2, [np.max(u) + du / 2]])
    edges_v = np.concatenate([np.sort(v) - dv / 2, [np.max(v) + dv / 2]])
    film, _, _ = np.histogram2d(hit[:, 1], hit[:, 0], bins=[edges_v, edges_u])
    return film


MM_M = 1e-3
"""One millimetre in metres (film coordinates are mm)."""


def render_rows(s: Settings):
    """The renders' diffraction (``camera.diffraction``: a deflection at the stop) through the double Gauss at
    f/8 and f/2 against the wave PSF: encircled energy at 1, 2 and 4 Airy radii of an axial point. Returns the
    claims and the figure's series (``wave_psf``: per f-number the encircled-energy curves of the renders, the
    deflection model and the wave PSF, and the wave PSF over the film's pixels)."""
    rows, figure = [], {}
    base = real_lens.load_prescription(lens_path("dgauss50"))
    z_obj = RENDER_DISTANCE_MM
    for k, f_number in enumerate((8.0, None)):
        p = base if f_number is None else base.with_stop(real_lens.stop_diameter_for_f_number(base, f_number,
                                                                                              LAMBDA))
        fo = real_lens.first_order(p, LAMBDA)
        label = f"f/{fo.f_number:.3g}"
        s_i = real_lens.image_distance(p, z_obj * MM_M, LAMBDA)
        film_z = p.last_vertex + s_i
        n_w = real_lens.working_f_number(p, z_obj * MM_M, LAMBDA)
        r_airy = float(diffraction.airy_first_zero_radius(LAMBDA, n_w)) / MM_M        # mm
        rms, _ = real_lens.spot_rms_radius(p, ("point", (0.0, 0.0, -z_obj * MM_M)), film_z, LAMBDA)
        size = max(12 * r_airy, 8 * rms / MM_M)
        pixels = 64 if f_number else 128
        camera = {"type": "lens", "prescription": lens_path("dgauss50"), "image_distance": s_i / MM_M,
                  "diffraction": True, "wavelength": LAMBDA * 1e9, "film": {}}
        if f_number:
            camera["f_number"] = f_number
        films, u, v, _ = spot_films(s, camera, point_source(0, 0, z_obj, 1.0, luminance=1e12), (0, 0), size,
                                    pixels, 8, salt=800 + k)
        radii = [m * r_airy for m in (1, 2, 4)]
        measured = np.array([_window_energy(f, u, v, radii) for f in films])
        # the deflection model's own prediction (Monte Carlo in batches) and the wave PSF's (the truth)
        rays = 150_000 if s.quick else 400_000
        model = np.array([_window_energy(_deflection_film(p, -z_obj * MM_M, film_z, u, v, rays, 9000 + 97 * k + b),
                                         u, v, radii) for b in range(8)])
        image, pitch = psf(p, ("point", (0.0, 0.0, -z_obj * MM_M)), LAMBDA, pupil_samples=128 if s.quick else 256)
        wave_film = _wave_window(image, pitch, u, v)
        wave_coarse = _wave_window(image, pitch, u, v, sub=2)
        truth = _window_energy(wave_film, u, v, radii)
        quadrature = np.abs(truth - _window_energy(wave_coarse, u, v, radii))
        curve = np.linspace(0.25, 6.0, 24) * r_airy           # the figure's encircled-energy curves
        figure[label] = {"radii_airy": (curve / r_airy).tolist(),
                         "render": np.mean([_window_energy(f, u, v, curve) for f in films], axis=0).tolist(),
                         "wave": _window_energy(wave_film, u, v, curve).tolist(),
                         "deflection_model": _window_energy(_deflection_film(p, -z_obj * MM_M, film_z, u, v, rays,
                                                                          9000 + 97 * k), u, v, curve).tolist(),
                         "wave_film": (wave_film / wave_film.max()).tolist(), "half_width_um": size / 2 * 1e3}
        for j, multiple in enumerate((1, 2, 4)):
            m_value = float(measured[:, j].mean())
            m_se = float(measured[:, j].std(ddof=1) / math.sqrt(len(measured)))
            pred = float(model[:, j].mean())
            pred_se = float(model[:, j].std(ddof=1) / math.sqrt(len(model)))
            rows.append(claim(
                f"wave_psf_render_ee{multiple}_{label.replace('/', '').replace('.', 'p')}",
                f"double Gauss {label} with camera.diffraction: encircled energy within {multiple} Airy radii of an "
                "axial point, against the wave PSF", measured=m_value, stderr=math.hypot(m_se, pred_se),
                predicted=pred, unit="", model_error=float(quadrature[j]), printed_value=float(truth[j]),
                approximation=True, as_printed="the wave PSF of the exit-pupil wavefront (the truth the deflection "
                                               "model approximates)",
                evidence_note=f"light-traced films ({len(films)} batches, {pixels} px over {size * 1e3:.1f} um) of a "
                              f"point 1 km away, film at its paraxial image; share of the window's flux within "
                              f"{multiple} x 1.22 lambda N_w = {multiple * r_airy * 1e3:.3f} um (pixel coverage "
                              "weighted); predicted: the renders' deflection model by Monte Carlo on the kernel in "
                              f"double precision (8 x {rays} rays; its SE is in the bound); printed: the wave PSF "
                              f"({truth[j]:.4f}) averaged over the same pixels, the deflection model's error "
                              f"{100 * (pred / truth[j] - 1):+.1f} %; geometric spot RMS {rms * 1e6:.2f} um",
                wave=float(truth[j]), deflection_model=pred))
    return rows, figure


@experiment(claims=("wave_psf_render_ee1_f8", "wave_psf_render_ee2_f8", "wave_psf_render_ee4_f8",
                    "wave_psf_render_ee1_f2p03", "wave_psf_render_ee2_f2p03", "wave_psf_render_ee4_f2p03"),
            figures=("wave_psf",))
def wave_psf_renders(s: Settings):
    """The renders' diffraction (a deflection at the stop) through the double Gauss against the wave PSF."""
    rows, figure = render_rows(s)
    return Outcome(rows, {"wave_psf": figure})
