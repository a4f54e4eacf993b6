"""
Measured-against-predicted figures
==================================

Each function draws one figure from the series the validation experiments
leave in ``figure_data.json`` against curves from :mod:`imageform.optics`,
writes under it the claims it shows (:func:`~imageform.figures.registry.claim_note`)
and writes PNG and PDF. Each registers itself (:func:`~imageform.figures.registry.figure`);
so do the figures of the Mitsuba cameras, the Mitsuba scene, the ColorChecker and the
wave PSF, imported here.
"""

from __future__ import annotations

import numpy as np

from ..optics import compound, depth_of_field, diffraction, illuminance, pinhole, thin_lens
from ..units import MM
from . import registry, save_figure
from .colorchecker import chart
from .mitsuba_cameras import mitsuba_cameras
from .mitsuba_scene import camera_comparison
from .registry import claim_note, figure
from .wave_psf import wave_psf

__all__ = ["draw_all", "chart", "mitsuba_cameras", "camera_comparison", "wave_psf"]


def _save(fig, folder, name: str) -> list[str]:
    return save_figure(fig, folder, name)


@figure("falloff")
def falloff(data, folder, claims=None):
    data = data.get("falloff")
    if not data:
        return []
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    phi = np.linspace(0, 46, 200)
    ax.plot(phi, illuminance.relative_illuminance_cos4(np.radians(phi)), "k-", label="cos$^4\\varphi$ (eqs. 10, 29b)")
    ax.plot(phi, np.cos(np.radians(phi)) ** 3, "k--", label="cos$^3\\varphi$ (eqs. 9, 29a as printed)")
    markers = iter("osD^v")
    for label, series in data.items():
        m = next(markers)
        ax.errorbar(series["angle_deg"], series["relative"], yerr=series["stderr"], fmt=m, ms=4, capsize=2,
                    label=f"render: {label}")
        ax.plot(series["angle_deg"], series["exact"], ":", lw=1, color=ax.lines[-1].get_color())
    ax.set_xlabel("field angle $\\varphi$ (deg)")
    ax.set_ylabel("E / E(axis)")
    ax.set_title("Off-axis falloff: renders (points), exact view factor (dotted)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    claim_note(fig, claims, "eq9", "eq10", "eq29[ab]", "eq30[ab]", "falloff_*")
    return _save(fig, folder, "falloff")


@figure("blur_vs_distance")
def blur_vs_distance(data, folder, claims=None):
    if not (data.get("pinhole_blur") or data.get("depth_of_field")):
        return []
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    pin = data.get("pinhole_blur")
    if pin:
        s_o = np.geomspace(80, 3000, 200)
        d, s_i = pin["pinhole_diameter_mm"], pin["image_distance_mm"]
        a1.plot(s_o, pinhole.blur_circle_diameter(d * MM, s_o * MM, s_i * MM) / MM, "k-", label="d(1 - M), eq. (5)")
        a1.errorbar(pin["object_distance_mm"], pin["measured_mm"], yerr=pin["stderr_mm"], fmt="o", label="render")
        a1.set_xscale("log")
        a1.set_xlabel("object distance S_O (mm)")
        a1.set_ylabel("blur diameter (mm)")
        a1.set_title(f"Pinhole d = {d} mm, S_I = {s_i} mm")
        a1.legend()
        a1.grid(alpha=0.3)
    dof = data.get("depth_of_field")
    if dof:
        f, n, focus = dof["focal_length_mm"], dof["f_number"], dof["focus_mm"]
        depth = np.linspace(380, 720, 400)
        s_i = thin_lens.image_distance(f * MM, focus * MM)
        rms = depth_of_field.blur_spot_rms_diameter(f / n * MM, s_i, thin_lens.image_distance(f * MM, depth * MM))
        a2.plot(depth, rms / MM * 1e3, "k-", label="blur C (rms, eq. 17 with cos$^4$ weighting)")
        pts = dof["points"]
        a2.errorbar([p["depth_mm"] for p in pts], [p["measured_mm"] * 1e3 for p in pts],
                    yerr=[p["stderr_mm"] * 1e3 for p in pts], fmt="o", label="render")
        a2.set_xlabel("object distance S_O' (mm)")
        a2.set_ylabel("blur diameter (um)")
        a2.set_title(f"Thin lens {f:g} mm f/{n:g} focused at {focus:g} mm")
        a2.legend(fontsize=8)
        a2.grid(alpha=0.3)
    fig.tight_layout()
    claim_note(fig, claims, "eq5", "pinhole_blur_slow", "eq17", "eq17_magnitude")
    return _save(fig, folder, "blur_vs_distance")


@figure("depth_of_field")
def depth_of_field_band(data, folder, claims=None):
    import matplotlib.pyplot as plt

    dof = data.get("depth_of_field")
    if not dof:
        return []
    f, n, focus, c = dof["focal_length_mm"], dof["f_number"], dof["focus_mm"], dof["blur_limit_mm"]
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    depth = np.linspace(538, 562, 400)
    s_i = thin_lens.image_distance(f * MM, focus * MM)
    rms = depth_of_field.blur_spot_rms_diameter(f / n * MM, s_i, thin_lens.image_distance(f * MM, depth * MM))
    ax.plot(depth, rms / MM * 1e3, "k-", label="blur (rms)")
    ax.axhline(c * 1e3, color="gray", lw=0.8)
    near, far = dof["exact_limits_mm"]
    a_near, a_far = dof["approximate_limits_mm"]
    ax.axvspan(near, far, color="tab:green", alpha=0.15,
               label=f"exact band {near:.2f}-{far:.2f} mm (eq. 19, corrected)")
    for x in (a_near, a_far):
        ax.axvline(x, color="tab:orange", ls="--", lw=1)
    ax.plot([], [], color="tab:orange", ls="--", label="first-order limits 550 -+ 6.16 mm (eq. 18)")
    printed = float(depth_of_field.object_distance_tolerance_as_printed(f * MM, f / n * MM, focus * MM, c * MM)) / MM
    for x in (focus - printed, focus + printed):
        ax.axvline(x, color="tab:red", ls=":", lw=1)
    ax.plot([], [], color="tab:red", ls=":", label="eq. (18b) as printed: 550 -+ 0.62 mm")
    pts = [p for p in dof["points"] if 538 < p["depth_mm"] < 562]
    ax.errorbar([p["depth_mm"] for p in pts], [p["measured_mm"] * 1e3 for p in pts],
                yerr=[p["stderr_mm"] * 1e3 for p in pts], fmt="o", color="tab:blue", label="render")
    ax.set_xlabel("object distance (mm)")
    ax.set_ylabel("blur diameter (um)")
    ax.set_title("Example 3: depth of field for C = 20 um")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    claim_note(fig, claims, "eq18a_*", "eq18b", "eq19a_near", "eq19a_far", "eq19b", "example3")
    return _save(fig, folder, "depth_of_field")


@figure("illuminance_f_number")
def illuminance_f_number(data, folder, claims=None):
    import matplotlib.pyplot as plt

    d = data.get("illuminance_f_number")
    if not d:
        return []
    f, lum, focus = d["focal_length_mm"], d["luminance"], d["focus_mm"]
    s_i = thin_lens.image_distance(f * MM, focus * MM)
    n = np.geomspace(1.0, 16, 100)
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ax.plot(n, illuminance.on_axis_illuminance_exact(lum, f / n * MM, s_i), "k-", label="exact: pi L sin$^2\\alpha$")
    ax.plot(n, illuminance.lens_illuminance_paraxial(lum, f / n * MM, s_i), "k--", label="eqs. (27)/(28), paraxial")
    ax.errorbar(d["f_number"], d["measured_lux"], yerr=d["stderr_lux"], fmt="o", label="render")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("f-number F = f/D")
    ax.set_ylabel("on-axis illuminance (lux)")
    ax.set_title(f"Uniform wall of {lum:g} cd/m$^2$ through a {f:g} mm lens")
    ax.legend()
    ax.grid(alpha=0.3, which="both")
    claim_note(fig, claims, "eq16", "eq27_*", "eq28_*")
    return _save(fig, folder, "illuminance_f_number")


@figure("scheimpflug_sharpness")
def scheimpflug_map(data, folder, claims=None):
    import matplotlib.pyplot as plt

    d = data.get("scheimpflug")
    if not d:
        return []
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    vmax = max(max(p["blur_mm"] for p in d["untilted"]), 1e-3) * 1e3
    for ax, label in zip(axes, ("untilted", "tilted"), strict=True):
        pts = d[label]
        sc = ax.scatter([p["u"] for p in pts], [p["v"] for p in pts], c=[p["blur_mm"] * 1e3 for p in pts],
                        s=80, cmap="viridis", vmin=0, vmax=vmax)
        ax.set_title(f"{label} film" + (f" ({d['tilt_deg']:.2f} deg)" if label == "tilted" else ""))
        ax.set_xlabel("u (mm)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("v (mm)")
    fig.colorbar(sc, ax=axes, label="blur beyond the source image (um)")
    claim_note(fig, claims, "scheimpflug", "example4", "eq23*", "eq24*", "eq25*", "eq26*")
    return _save(fig, folder, "scheimpflug_sharpness")


@figure("compound_focal_length")
def compound_focal_length(data, folder, claims=None):
    import matplotlib.pyplot as plt

    d = data.get("compound_focal_length")
    if not d:
        return []
    length = np.linspace(0, 95, 300)
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ax.plot(length, compound.two_lens_focal_length(0.1, 0.1, length * MM) / MM, "k-",
            label="eq. (35): 1/f = 1/f1 + 1/f2 - L/(f1 f2)")
    ax.errorbar(d["separation_mm"], d["measured_mm"], yerr=d["stderr_mm"], fmt="o", label="render")
    ax.set_xlabel("separation L (mm)")
    ax.set_ylabel("focal length f (mm)")
    ax.set_title("Two thin lenses f1 = f2 = 100 mm")
    ax.legend()
    ax.grid(alpha=0.3)
    claim_note(fig, claims, "eq35_*", "compound_focal_length", "compound_thick_equivalent")
    return _save(fig, folder, "compound_focal_length")


@figure("optimal_pinhole")
def optimal_pinhole(data, folder, claims=None):
    import matplotlib.pyplot as plt

    d = data.get("optimal_pinhole")
    if not d:
        return []
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    x = np.array(d["d_mm"])
    ax.errorbar(x, np.array(d["render_mm"]) * 1e3, yerr=np.array(d["render_se_mm"]) * 1e3, fmt="o",
                label="render (diffraction at the hole)")
    ax.plot(x, np.array(d["deflection_model_mm"]) * 1e3, "-", label="disk (x) Airy: the renders' model")
    ax.plot(x, np.array(d["wave_mm"]) * 1e3, "k-", label="Fresnel-Kirchhoff wave model")
    ax.plot(x, np.array(d["ray_mm"]) * 1e3, "k--", label="ray optics d (1 - M) (notes)")
    ax.axvline(d["wave_optimum_mm"], color="0.6", lw=0.8)
    ax.set_xlabel("pinhole diameter d (mm)")
    ax.set_ylabel("half-power diameter (um)")
    ax.set_title("Pinhole blur, S_I = 50 mm, distant point, 550 nm")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    claim_note(fig, claims, "pinhole_optimum", "pinhole_diffraction_*")
    return _save(fig, folder, "optimal_pinhole")


@figure("airy_psf")
def airy_psf(data, folder, claims=None):
    import matplotlib.pyplot as plt

    d = data.get("airy")
    if not d:
        return []
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for label, entry in d.items():
        n = float(label.split("/")[1])
        r = np.linspace(0, 3 * entry["r1_mm"], 400)
        psf = diffraction.airy_intensity(r * MM, 550e-9, n)
        line, = ax.plot(r * 1e3, psf / psf.max(), label=f"Airy {label}")
        ax.axvline(entry["ring_mm"] * 1e3, color=line.get_color(), ls=":", lw=1)
    ax.set_yscale("log")
    ax.set_ylim(1e-4, 1.2)
    ax.set_xlabel("film radius (um)")
    ax.set_ylabel("PSF / peak")
    ax.set_title("Focused point with camera.diffraction: dotted, the rendered first dark ring")
    ax.legend()
    ax.grid(alpha=0.3)
    claim_note(fig, claims, "airy_*")
    return _save(fig, folder, "airy_psf")


@figure("mtf_f16")
def mtf_f16(data, folder, claims=None):
    import matplotlib.pyplot as plt

    d = data.get("mtf_f16")
    if not d:
        return []

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    # the curve against frequency / cut-off is the same for every wavelength and N_w; these are the render's
    wavelength, n_w = d.get("wavelength_nm", 550.0) * 1e-9, d.get("working_f_number", 16.0)
    s = np.linspace(0, 1, 200)
    curve = diffraction.diffraction_mtf(s * diffraction.cutoff_frequency(wavelength, n_w), wavelength, n_w)
    ax.plot(s, curve, "k-", label="diffraction-limited MTF")
    ax.plot(d["fraction"], d["measured"], "o", label="slanted-edge render, f/16")
    ax.set_xlabel("frequency / cut-off 1/(lambda N_w)")
    ax.set_ylabel("MTF")
    ax.set_title("In-focus edge with camera.diffraction")
    ax.legend()
    ax.grid(alpha=0.3)
    claim_note(fig, claims, "diffraction_mtf_f16_*")
    return _save(fig, folder, "mtf_f16")


@figure("lens_relative_illumination")
def lens_relative_illumination(data, folder, claims=None):
    """Relative illumination of the double Gauss at f/2: renders, the real-exit-pupil quadrature, cos^4."""
    import matplotlib.pyplot as plt

    d = data.get("lens_relative_illumination")
    if not d or not d.get("relative"):
        return []
    radii = d["radius_mm"][1:]
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ax.plot([0.0] + radii, [1.0] + d["cos4"], "k--", label="cos^4 from the paraxial exit pupil (eq. 30)")
    ax.plot([0.0] + radii, [1.0] + d["quadrature"], "k-", label="quadrature over the real exit pupil")
    ax.errorbar(radii, d["relative"], yerr=d["stderr"], fmt="o", label="render")
    ax.set_xlabel("image height (mm)")
    ax.set_ylabel("film illuminance / axial")
    ax.set_ylim(0, 1.05)
    ax.set_title("Kolb double Gauss at f/2.03: rims vignette the oblique beams")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    claim_note(fig, claims, "lens_relative_illumination_*")
    return _save(fig, folder, "lens_relative_illumination")



def draw_all(data: dict, folder, claims=None) -> dict[str, list[str]]:
    """Draw every measured-against-predicted figure the data allows; returns name -> files
    (:func:`imageform.figures.registry.draw_all`; ``claims``: the run's claims, written under the figures)."""
    return registry.draw_all(data, folder, claims, kind="measured")
