"""
Diffraction: the Airy pattern of a focused point at f/8 and f/16
================================================================
"""

from __future__ import annotations

import math

import numpy as np

from ... import measure
from ...optics import depth_of_field, diffraction, pinhole, thin_lens
from ..claims import Outcome, claim
from ..harness import Settings, render_batches
from ..registry import experiment
from .common import MM

__all__ = ["airy_pattern", "pinhole_optimum", "dof_f22", "edge_mtf_f16"]

LAMBDA_NM = 550.0


def _ring_estimator(film, u, v, centre, r_guess):
    """The first dark ring's radius: the minimum of the azimuthally averaged profile (bins of a third of a
    pixel) near ``r_guess``, by a parabola through the lowest bin and its neighbours."""
    uu, vv = np.meshgrid(u, v)
    rr = np.hypot(uu - centre[0], vv - centre[1])
    pitch = abs(u[1] - u[0])
    edges = np.arange(0.5 * r_guess, 1.5 * r_guess, pitch / 3)
    index = np.digitize(rr, edges)
    profile = np.array([film[index == k].mean() if np.any(index == k) else np.nan for k in range(1, len(edges))])
    centres = 0.5 * (edges[1:] + edges[:-1])
    k = int(np.nanargmin(profile))
    k = min(max(k, 1), len(profile) - 2)
    y0, y1, y2 = profile[k - 1:k + 2]
    shift = 0.5 * (y0 - y2) / (y0 - 2 * y1 + y2) if (y0 - 2 * y1 + y2) > 0 else 0.0
    return float(centres[k] + shift * (centres[1] - centres[0]))


def _exact_film(u, v, n_w, sub=6):
    """The Airy pattern averaged over each pixel (``sub x sub`` midpoint rule), in mm units."""
    du, dv = abs(u[1] - u[0]), abs(v[1] - v[0])
    offsets = (np.arange(sub) + 0.5) / sub - 0.5
    uu = (np.asarray(u)[:, None] + offsets[None, :] * du).ravel()
    vv = (np.asarray(v)[:, None] + offsets[None, :] * dv).ravel()
    r = np.hypot(uu[None, :], vv[:, None]) * MM
    psf = diffraction.airy_intensity(r, LAMBDA_NM * 1e-9, n_w)
    return psf.reshape(len(v), sub, len(u), sub).mean(axis=(1, 3)) * MM**2   # power per pixel / pixel-area-mm^2


@experiment(claims=("airy_ring_f8", "airy_energy_f8", "airy_ring_f16", "airy_energy_f16"),
            figures=("airy_psf",))
def airy_pattern(s: Settings):
    """A distant point focused by a 50 mm lens at f/8 and f/16 with ``camera.diffraction``: the first dark
    ring's radius and the encircled energy inside it, against the Airy pattern (Born & Wolf 8.5.2)."""
    rows, figures = [], {"airy": {}}
    f = 50.0
    for k, n in enumerate((8.0, 16.0)):
        r1 = float(diffraction.airy_first_zero_radius(LAMBDA_NM * 1e-9, n)) / MM       # mm
        window = 6 * r1
        camera = {"type": "thin_lens", "focal_length": f, "f_number": n, "image_distance": f, "diffraction": True,
                  "wavelength": LAMBDA_NM, "film": {"width": window, "height": window, "pixels": [96, 96]}}
        source = {"type": "point", "center": [0, 0, 1e7], "radius": 1.0, "luminance": 1e10}
        scene = {"render": {"integrator": "ptracer", "max_depth": 2}, "camera": camera, "objects": [source]}
        films, u, v, _ = render_batches(s, scene, 64, "ptracer", salt=400 + k)
        pitch = abs(u[1] - u[0])
        uu, vv = np.meshgrid(u, v)
        radii, energies = [], []
        # the share of the window's flux inside r_1, from each film alone (a reference render would put its
        # whole point image into one pixel, whose float32 sum of ~1e6 splats is itself biased)
        for film in films:
            c = measure.centroid(film, u, v)
            radii.append(_ring_estimator(film, u, v, c, r1))
            inside = np.hypot(uu - c[0], vv - c[1]) <= r1
            energies.append(float(film[inside].sum() / film.sum()))
        ring, energy = measure.combine_batches(radii), measure.combine_batches(energies)
        exact = _exact_film(u, v, n)
        exact_ring = _ring_estimator(exact, u, v, (0.0, 0.0), r1)
        exact_inside = float(exact[np.hypot(uu, vv) <= r1].sum() / exact.sum())
        # the 6 x 6 midpoint rule of the pixel averages: its change from 3 x 3 bounds its error
        coarse = _exact_film(u, v, n, sub=3)
        quadrature = abs(float(coarse[np.hypot(uu, vv) <= r1].sum() / coarse.sum()) - exact_inside)
        ring_quadrature = abs(_ring_estimator(coarse, u, v, (0.0, 0.0), r1) - exact_ring)
        window_share = float(exact.sum() * pitch**2)          # of all the power, in the window
        rows.append(claim(f"airy_ring_f{n:g}", f"first dark ring of a focused point at f/{n:g}: radius 1.22 lambda N_w",
                          measured=ring.value, stderr=ring.stderr, predicted=exact_ring, unit="mm",
                          model_error=ring_quadrature, printed_value=None,
                          as_printed="(the notes' ray optics: a point images to a point)",
                          evidence_note=f"minimum of the azimuthal profile of {len(films)} light-traced films "
                                        f"({pitch * 1e3:.3f} um pixels) against the same estimator on the "
                                        f"pixel-averaged Airy pattern; 1.22 lambda N_w = {r1 * 1e3:.4f} um at "
                                        f"{LAMBDA_NM:g} nm (the estimator on exact pixels: {exact_ring * 1e3:.4f} um; "
                                        f"{100 * (ring.value / r1 - 1):+.2f} % from 1.22 lambda N_w)"))
        rows.append(claim(f"airy_energy_f{n:g}", f"encircled energy inside the first dark ring at f/{n:g} (83.8 %), "
                          "as a share of the film window's flux", measured=energy.value, stderr=energy.stderr,
                          predicted=exact_inside, unit="", model_error=quadrature,
                          as_printed="(the notes' ray optics: all the energy in the point image)",
                          evidence_note="film flux within r_1 of the centroid over the film's flux (a 6 r_1 "
                                        f"window, which holds {window_share:.4f} of the power); predicted: the same "
                                        f"share of the pixel-averaged Airy pattern ({exact_inside:.4f}, i.e. "
                                        f"{exact_inside * window_share:.4f} of all the power; the continuous disk "
                                        "holds "
                                        f"{float(diffraction.airy_encircled_energy(r1 * MM, LAMBDA_NM * 1e-9, n)):.4f}"
                                        "); "
                                        "model error: pixel quadrature"))
        figures["airy"][f"f/{n:g}"] = {"radius_mm": [float(x) for x in np.linspace(0, 3 * r1, 60)],
                                       "ring_mm": ring.value, "r1_mm": r1}
    return Outcome(rows, figures)


def _disk_convolved_film(u, v, disk_diameter, n_w, sub=4):
    """A uniform disk (the geometric pinhole image) convolved with the Airy pattern of working f-number
    ``n_w``, averaged over the pixels: what the render's Fraunhofer deflection at the hole makes of a point."""
    from scipy import signal

    pitch = abs(u[1] - u[0]) / sub
    n = len(u) * sub
    x = (np.arange(n) - (n - 1) / 2) * pitch
    xx, yy = np.meshgrid(x, x)
    rr = np.hypot(xx, yy)
    disk = (rr <= disk_diameter / 2).astype(float)
    if disk.sum() == 0:
        disk[n // 2, n // 2] = 1.0
    airy = diffraction.airy_intensity(rr * MM, LAMBDA_NM * 1e-9, n_w)
    film = signal.fftconvolve(disk / disk.sum(), airy / airy.sum(), mode="same")
    return film.reshape(len(v), sub, len(u), sub).mean(axis=(1, 3))


def _wave_film(u, v, hole_diameter, image_distance, object_distance):
    uu, vv = np.meshgrid(u, v)
    c = diffraction.aperture_curvature(image_distance * MM, object_distance * MM)
    return diffraction.circular_aperture_psf(np.hypot(uu, vv).ravel() * MM, LAMBDA_NM * 1e-9, hole_diameter * MM / 2,
                                             image_distance * MM, c).reshape(uu.shape)


@experiment(claims=("pinhole_diffraction_d0.1", "pinhole_diffraction_d0.15", "pinhole_diffraction_d0.2",
                    "pinhole_diffraction_d0.25", "pinhole_diffraction_d0.3", "pinhole_diffraction_d0.4",
                    "pinhole_diffraction_d0.6", "pinhole_optimum"),
            figures=("optimal_pinhole",))
def pinhole_optimum(s: Settings):
    """The optimal pinhole (S_I = 50 mm, a distant point, 550 nm): the half-power diameter of renders with
    ``camera.diffraction`` against the hole diameter, beside the Fraunhofer-deflection model the renders
    implement, the Fresnel-Kirchhoff wave model and the notes' ray optics d (1 - M)."""
    s_i, s_o = 50.0, 1e7
    diameters = (0.1, 0.15, 0.2, 0.25, 0.3, 0.4, 0.6)
    rows, curve = [], {"d_mm": [], "render_mm": [], "render_se_mm": [], "deflection_model_mm": [], "wave_mm": [],
                       "ray_mm": []}
    for k, d in enumerate(diameters):
        ray = float(pinhole.blur_circle_diameter(d * MM, s_o * MM, s_i * MM)) / MM
        wave = diffraction.pinhole_blur_diameter_wave(d * MM, s_i * MM, LAMBDA_NM * 1e-9, s_o * MM) / MM
        window = 4 * max(wave, ray)
        camera = {"type": "pinhole", "aperture_diameter": d, "image_distance": s_i, "diffraction": True,
                  "wavelength": LAMBDA_NM, "film": {"width": window, "height": window, "pixels": [96, 96]}}
        scene = {"render": {"integrator": "ptracer", "max_depth": 2}, "camera": camera,
                 "objects": [{"type": "point", "center": [0, 0, s_o], "radius": 1.0, "luminance": 1e14}]}
        films, u, v, _ = render_batches(s, scene, 64, "ptracer", salt=450 + k)
        m = measure.combine_batches([measure.encircled_energy_diameter(f, u, v, 0.5) for f in films])
        n_w = float(diffraction.thin_lens_working_f_number(s_i * MM, d * MM))
        model = measure.encircled_energy_diameter(_disk_convolved_film(u, v, ray, n_w), u, v, 0.5)
        coarse = measure.encircled_energy_diameter(_disk_convolved_film(u, v, ray, n_w, sub=2), u, v, 0.5)
        curve.setdefault("deflection_model_coarse_mm", []).append(coarse)
        wave_film = measure.encircled_energy_diameter(_wave_film(u, v, d, s_i, s_o), u, v, 0.5)
        curve["d_mm"].append(d)
        curve["render_mm"].append(m.value)
        curve["render_se_mm"].append(m.stderr)
        curve["deflection_model_mm"].append(model)
        curve["wave_mm"].append(wave_film)
        curve["ray_mm"].append(ray / math.sqrt(2))
        n_f = diffraction.fresnel_number(d * MM / 2, diffraction.aperture_curvature(s_i * MM, s_o * MM),
                                         LAMBDA_NM * 1e-9)
        rows.append(claim(f"pinhole_diffraction_d{d:g}", f"pinhole blur with diffraction, d = {d:g} mm "
                          "(half-power diameter, S_I = 50 mm, distant point)", measured=m.value, stderr=m.stderr,
                          predicted=model, unit="mm", model_error=abs(model - coarse) + 0.02 * abs(u[1] - u[0]),
                          printed_value=ray / math.sqrt(2), approximation=True,
                          as_printed="d_b = d (1 - M) (ray optics)",
                          evidence_note=f"renders with the Fraunhofer deflection at the hole against that model "
                                        f"(the ray-optics disk convolved with the hole's Airy pattern); Fresnel "
                                        f"number {n_f:.2f}; the Fresnel-Kirchhoff wave model gives {wave_film:.5f} mm "
                                        f"(the renders' approximation: {100 * (m.value / wave_film - 1):+.1f} %)",
                          wave_model=wave_film, fresnel_number=n_f))

    def minimum(xs, ys):
        i = int(np.argmin(ys))
        i = min(max(i, 1), len(xs) - 2)
        a, b, c = np.polyfit(xs[i - 1:i + 2], ys[i - 1:i + 2], 2)
        return -b / (2 * a)

    best_wave, blur_wave = diffraction.optimal_pinhole(s_i * MM, LAMBDA_NM * 1e-9, s_o * MM)
    figures = {"optimal_pinhole": curve | {"wave_optimum_mm": best_wave / MM, "wave_optimum_blur_mm": blur_wave / MM}}
    xs = np.array(diameters)
    render_best = minimum(xs, np.array(curve["render_mm"]))
    model_best = minimum(xs, np.array(curve["deflection_model_mm"]))
    # SE of the minimum: the estimator applied to the curve perturbed by its standard errors (fixed draws)
    rng = np.random.default_rng(12)
    draws = [minimum(xs, np.array(curve["render_mm"]) + rng.standard_normal(len(xs)) * np.array(curve["render_se_mm"]))
             for _ in range(200)]
    quadrature = abs(minimum(xs, np.array(curve["deflection_model_coarse_mm"])) - model_best)
    rows.append(claim("pinhole_optimum", "the optimal pinhole (S_I = 50 mm, 550 nm): the hole of the smallest blur",
                      measured=render_best, stderr=float(np.std(draws, ddof=1)),
                      predicted=model_best, unit="mm", model_error=quadrature,
                      printed_value=0.0, approximation=True,
                      as_printed="d_b = d (1 - M): the smaller the hole the sharper (the optimum: d = 0)",
                      evidence_note="ray optics puts the optimum at d = 0 (its blur falls to 0 with the hole); the "
                                    "renders' curve (parabola through its three lowest points) has its minimum "
                                    f"where the deflection model has it; the Fresnel-Kirchhoff wave model's is "
                                    f"{best_wave / MM:.3f} mm, {100 * (best_wave / MM / render_best - 1):+.0f} % "
                                    "from the renders': near one Fresnel zone the hole focuses like a zone plate, "
                                    "which a deflection at the hole does not model "
                                    f"(Rayleigh 1.9 sqrt(lambda S_I) = "
                                    f"{diffraction.rayleigh_pinhole_diameter(s_i * MM, LAMBDA_NM * 1e-9) / MM:.3f}, "
                                    f"Petzval sqrt(2 lambda S_I) = "
                                    f"{diffraction.petzval_pinhole_diameter(s_i * MM, LAMBDA_NM * 1e-9) / MM:.3f} mm)"))
    return Outcome(rows, figures)


@experiment(claims=("eq19a_f22_diffraction",))
def dof_f22(s: Settings):
    """Example 3's lens stopped down to f/22: at the exact depth-of-field limits for C = 20 um the Airy disk
    (2.44 lambda N_w = 30 um) is larger than C, so the blur there is not C (eqs. 18-19 fail)."""
    f, f_no, s_o, c_allow = 50.0, 22.0, 550.0, 0.020
    d = f / f_no
    s_i = float(thin_lens.image_distance(f * MM, s_o * MM)) / MM
    near, _ = (x / MM for x in depth_of_field.depth_of_field_limits_exact(f * MM, d * MM, s_o * MM, c_allow * MM))
    point_image = float(thin_lens.image_distance(f * MM, near * MM)) / MM
    c_geometric = float(depth_of_field.blur_circle_diameter(d * MM, s_i * MM, point_image * MM)) / MM
    n_w = float(diffraction.thin_lens_working_f_number(s_i * MM, d * MM))
    airy = 2 * float(diffraction.airy_first_zero_radius(LAMBDA_NM * 1e-9, n_w)) / MM
    window = 4 * max(airy, c_geometric)
    camera = {"type": "thin_lens", "focal_length": f, "f_number": f_no, "focus_distance": s_o, "diffraction": True,
              "wavelength": LAMBDA_NM, "film": {"width": window, "height": window, "pixels": [96, 96]}}
    scene = {"render": {"integrator": "ptracer", "max_depth": 2}, "camera": camera,
             "objects": [{"type": "point", "center": [0, 0, near], "radius": 1e-4, "luminance": 1e14}]}
    films, u, v, _ = render_batches(s, scene, 64, "ptracer", salt=480)
    m = measure.combine_batches([measure.encircled_energy_diameter(f_, u, v, 0.5) for f_ in films])
    model = measure.encircled_energy_diameter(_disk_convolved_film(u, v, c_geometric, n_w), u, v, 0.5)
    coarse = measure.encircled_energy_diameter(_disk_convolved_film(u, v, c_geometric, n_w, sub=2), u, v, 0.5)
    uu, vv = np.meshgrid(u, v)
    curvature = 1 / (s_i * MM) - 1 / (point_image * MM)
    wave_psf = diffraction.circular_aperture_psf(np.hypot(uu, vv).ravel() * MM, LAMBDA_NM * 1e-9, d * MM / 2,
                                                 s_i * MM, curvature).reshape(uu.shape)
    wave = measure.encircled_energy_diameter(wave_psf, u, v, 0.5)
    printed = c_geometric / math.sqrt(2)     # ray optics: a uniform disk of diameter C
    return Outcome([claim("eq19a_f22_diffraction", "f/22: blur at the exact near depth-of-field limit for C = 20 um "
                          "(half-power diameter)", measured=m.value, stderr=m.stderr, predicted=model, unit="mm",
                          model_error=abs(model - coarse) + 0.02 * abs(u[1] - u[0]), printed_value=printed,
                          approximation=True, as_printed="the blur at the limits of eq. (19a) is C",
                          evidence_note=f"a point at the exact near limit {near:.2f} mm, lens 50 mm f/22 focused at "
                                        f"550 mm, with camera.diffraction: ray optics gives a 20 um disk (half-power "
                                        f"{printed * 1e3:.1f} um) but the Airy disk is {airy * 1e3:.1f} um wide; the "
                                        f"Fresnel wave model gives {wave * 1e3:.1f} um "
                                        f"({100 * (wave / printed - 1):+.0f} % over ray optics); the renders' "
                                        f"deflection model gives {model * 1e3:.1f} um, "
                                        f"{100 * (model / wave - 1):+.0f} % "
                                        "over the wave model: near one Fresnel zone of defocus a deflection at the "
                                        "stop overestimates the blur (the regime in which it is approximate)",
                          wave_model=wave, airy_diameter=airy)], {})


def _edge_spread(x_mm, n_w, samples=4000):
    """The edge spread function of the diffraction-limited pupil: ``1/2 + int_0^nu_c MTF(nu) sin(2 pi nu x) /
    (pi nu) d nu`` (the edge is the integral of the line spread function, the inverse transform of the MTF)."""
    nu_c = float(diffraction.cutoff_frequency(LAMBDA_NM * 1e-9, n_w)) * MM      # cycles per mm
    nu = (np.arange(samples) + 0.5) / samples * nu_c
    mtf = diffraction.diffraction_mtf(nu / MM, LAMBDA_NM * 1e-9, n_w)
    x = np.asarray(x_mm, float)
    return 0.5 + (np.sin(2 * np.pi * np.multiply.outer(x, nu)) / (np.pi * nu)) @ (mtf * nu_c / samples)


@experiment(claims=("diffraction_mtf_f16_0.2", "diffraction_mtf_f16_0.4", "diffraction_mtf_f16_0.6"),
            figures=("mtf_f16",))
def edge_mtf_f16(s: Settings):
    """An in-focus slanted edge through a 50 mm lens at f/16 with ``camera.diffraction``: the MTF from the edge
    against the diffraction-limited MTF of a circular pupil (Goodman 6.3)."""
    f, n, focus, angle = 50.0, 16.0, 1000.0, 5.0
    s_i = float(thin_lens.image_distance(f * MM, focus * MM)) / MM
    n_w = float(diffraction.thin_lens_working_f_number(s_i * MM, f / n * MM))
    nu_c = float(diffraction.cutoff_frequency(LAMBDA_NM * 1e-9, n_w)) * MM
    fractions = (0.2, 0.4, 0.6)
    pixels, width = 100, 0.2
    camera = {"type": "thin_lens", "focal_length": f, "f_number": n, "focus_distance": focus, "diffraction": True,
              "wavelength": LAMBDA_NM, "film": {"width": width, "height": width, "pixels": [pixels, pixels]}}
    scene = {"render": {"integrator": "path", "max_depth": 2}, "camera": camera,
             "objects": [{"type": "plane", "center": [0, 0, focus], "size": [60, 60], "emissive": True,
                          "pattern": {"type": "slanted_edge", "angle": angle, "low": 10, "high": 100}}]}
    films, u, v, _ = render_batches(s, scene, 64, "path", salt=490)
    nus = np.array(fractions) * nu_c
    values = np.array([measure.edge_mtf(film, u, v, math.radians(angle), nus) for film in films])
    # the same estimator on the exact edge image: the ESF averaged over each pixel (n x n sub-pixels); the
    # change from 2 x 2 to 4 x 4 bounds that quadrature's error
    pitch = abs(u[1] - u[0])
    uu, vv = np.meshgrid(u, v)

    def exact_film(n_sub):
        sub = (np.arange(n_sub) + 0.5) / n_sub - 0.5
        out = np.zeros_like(uu)
        for du in sub:
            for dv in sub:
                x = ((uu + du * pitch) * math.cos(math.radians(angle))
                     - (vv + dv * pitch) * math.sin(math.radians(angle)))
                out += _edge_spread(x, n_w)
        return out / n_sub**2

    predicted = measure.edge_mtf(exact_film(4), u, v, math.radians(angle), nus)
    quadrature = np.abs(predicted - measure.edge_mtf(exact_film(2), u, v, math.radians(angle), nus))
    rows = []
    for k, fraction in enumerate(fractions):
        m = measure.combine_batches(values[:, k])
        theory = float(diffraction.diffraction_mtf(nus[k] / MM, LAMBDA_NM * 1e-9, n_w))
        rows.append(claim(f"diffraction_mtf_f16_{fraction:g}", f"MTF of an in-focus slanted edge at f/16, "
                          f"{fraction:g} of the cut-off ({nus[k]:.1f} cycles/mm)", measured=m.value, stderr=m.stderr,
                          predicted=float(predicted[k]), unit="", model_error=float(quadrature[k]),
                          as_printed="(the notes' ray optics: an in-focus edge is sharp, MTF 1)",
                          evidence_note=f"{len(films)} camera-traced films of a 5 deg edge; the edge estimator "
                                        f"(measure.edge_mtf) on the exact pixel-averaged edge gives "
                                        f"{float(predicted[k]):.4f}, the diffraction-limited MTF {theory:.4f} "
                                        f"(N_w = {n_w:.2f}); model error: the pixel quadrature of the exact edge"))
    return Outcome(rows, {"mtf_f16": {"fraction": list(fractions), "measured": values.mean(0).tolist(),
                                      "wavelength_nm": LAMBDA_NM, "working_f_number": n_w,
                                      "theory": [float(diffraction.diffraction_mtf(x / MM, LAMBDA_NM * 1e-9, n_w))
                                                 for x in nus]}})
