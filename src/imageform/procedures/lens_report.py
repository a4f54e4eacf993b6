"""
``imageform lens``: a prescription's first-order table and analysis figures
===========================================================================

:func:`lens_report` loads a prescription (TOML or pbrt-v4 ``.dat``), optionally
resizes its stop and focuses it, and returns the first-order table (text) and
the analysis data; :func:`write_lens_report` also writes, into a folder,

- ``first_order.json``: the contract's first-order keys (mm) and the analysis;
- ``layout``: the surfaces with traced ray fans (axis, mid and full field);
- ``spots``: spot diagrams over the field at the focus;
- ``distortion``: chief-ray distortion against field angle;
- ``relative_illumination``: film illuminance against image height (a uniform
  scene), by quadrature over the real exit pupil, with the ``cos^4`` law;
- ``psf``: the wave-optics PSF at each field (d line, from the exit-pupil
  wavefront of real rays, :func:`imageform.optics.lens.psf`), with its Strehl
  ratio; ``mtf``: the tangential and sagittal MTF at each field with the
  diffraction limit.

Every number comes from :mod:`imageform.optics.lens`.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

from .._atomic import default_folder_mode, write_text_atomic
from .._signals import sigint_deferred
from ..figures import save_figure
from ..jsonio import write_json_atomic
from ..optics import diffraction
from ..optics import lens as real_lens
from ..optics.lens.psf import PADDING, mtf_from_psf, wavefront_psf, wavefront_strehl
from ..units import MM

__all__ = ["lens_report", "write_lens_report", "is_lens_report", "default_field"]

WAVE_PUPIL_SAMPLES = 128
"""Pupil samples of the report's wave PSFs (a quick, Nyquist-sampled PSF; the Strehl ratio converges to ~1e-3)."""

FULL_FRAME_SEMI_DIAGONAL = 21.633e-3
"""Half the diagonal of a 36 x 24 mm film (m): the default field of the report."""


def default_field(p: real_lens.Prescription, image_height: float = FULL_FRAME_SEMI_DIAGONAL) -> float:
    """Field angle (rad) of ``image_height`` by the paraxial ``f tan(theta)``, reduced (1 deg steps) to the
    largest angle whose real chief ray passes the stop."""
    fo = real_lens.first_order(p)
    theta = min(math.atan(image_height / abs(fo.focal_length)), math.radians(85.0))
    while theta > math.radians(1.0):
        try:
            real_lens.aim_chief_ray(p, ("angle", theta))
            return theta
        except ValueError:
            theta -= math.radians(1.0)
    return theta


def lens_report(path, *, f_number=None, stop_diameter=None, focus_distance=None, field=None) -> dict:
    """First-order data and analysis of a prescription (SI arguments: m, rad; ``focus_distance`` from the front
    vertex, default infinity)."""
    p = real_lens.load_prescription(path)
    if f_number is not None and stop_diameter is not None:
        raise ValueError("--f-number and --stop-diameter are mutually exclusive: give one")
    if f_number is not None:
        p = p.with_stop(real_lens.stop_diameter_for_f_number(p, f_number))
    elif stop_diameter is not None:
        p = p.with_stop(stop_diameter)
        real_lens.check_stop_fits(p, f"--stop-diameter = {stop_diameter / MM:g}")
    distance = math.inf if focus_distance is None else float(focus_distance)
    image = real_lens.focus_image_distance(p, distance)
    fo = real_lens.first_order(p)
    theta_max = default_field(p) if field is None else float(field)
    if not 0 < theta_max < math.pi / 2:
        raise ValueError(f"--field = {math.degrees(theta_max):g} deg is out of range: must be in (0, 90)")
    z_img = p.last_vertex + image
    fields = [0.0, 0.5 * theta_max, 0.7 * theta_max, theta_max]

    def field_of(theta):
        return real_lens.object_field(distance, theta)

    spots = []
    for theta in fields:
        try:
            xy, w = real_lens.spot_diagram(p, field_of(theta), z_img, samples=61)
            rms, centroid = real_lens.spot_rms_radius(p, field_of(theta), z_img)
            spots.append({"field_deg": math.degrees(theta), "rms_radius_um": rms / 1e-6,
                          "centroid_mm": [float(c) / MM for c in centroid], "points": xy, "weights": w})
        except ValueError as error:
            spots.append({"field_deg": math.degrees(theta), "error": str(error)})
    angles = np.linspace(theta_max / 20, theta_max, 20)
    distortion = []
    for a in angles:
        try:
            distortion.append(float(real_lens.distortion(p, [a], distance)[0]))
        except ValueError:
            distortion.append(math.nan)
    heights = np.linspace(0.0, abs(fo.focal_length) * math.tan(theta_max) if theta_max < math.radians(80) else
                          abs(fo.focal_length), 12)
    relative, cos4 = real_lens.relative_illumination(p, heights[1:], z_img, grid=200)
    wave = [_wave_field(p, field_of(theta), image, theta) for theta in fields]
    colour = real_lens.longitudinal_colour(p, distance)
    table = {"name": p.name, **fo.as_mm(), "image_distance": image / MM,
             "working_f_number": real_lens.working_f_number(p, distance),
             "magnification": real_lens.magnification(p, distance),
             "longitudinal_colour_F_minus_C_mm": float(colour[0] - colour[2]) / MM,
             "focus_distance": None if math.isinf(distance) else distance / MM}
    return {"prescription": p, "first_order": table, "field_deg": math.degrees(theta_max), "spots": spots,
            "distortion": {"field_deg": list(np.degrees(angles)), "relative": distortion},
            "relative_illumination": {"image_height_mm": [0.0] + list(heights[1:] / MM),
                                      "relative": [1.0] + list(relative), "cos4": [1.0] + list(cos4)},
            "image_distance": image, "wave": wave}


def _wave_field(p, field, image, theta):
    """The wave PSF, Strehl ratio and MTF of one field at the d line (or the reason it has none)."""
    lam = real_lens.D_LINE
    try:
        wf = real_lens.wavefront(p, field, lam, image_distance=image, pupil_samples=WAVE_PUPIL_SAMPLES)
        n_fft = PADDING * len(wf.l)
        image_psf, pitch = wavefront_psf(wf, n_fft)
        strehl = wavefront_strehl(wf, n_fft)
        nu, tangential, sagittal = mtf_from_psf(image_psf, pitch)
    except ValueError as error:
        return {"field_deg": math.degrees(theta), "error": str(error)}
    return {"field_deg": math.degrees(theta), "strehl": strehl, "pitch_um": pitch / 1e-6,
            "wavefront_rms_waves": wf.rms() / lam, "psf": image_psf, "pitch": pitch,
            "mtf": {"cycles_per_mm": (nu * MM).tolist(), "tangential": tangential.tolist(),
                    "sagittal": sagittal.tolist()}, "cutoff_cycles_per_mm": wf.width / lam * MM}


def format_table(report: dict) -> str:
    """The first-order table and the prescription, as text (mm)."""
    t = report["first_order"]
    p = report["prescription"]
    focus = "infinity" if t["focus_distance"] is None else f"{t['focus_distance']:g} mm"
    lines = [f"{t['name']}", "",
             f"  focal length                {t['focal_length']:12.6f} mm",
             f"  back focal distance         {t['back_focal_distance']:12.6f} mm  (last vertex -> rear focal point)",
             f"  front focal distance        {t['front_focal_distance']:12.6f} mm  (front focal point -> front vertex)",
             f"  front principal plane       {t['front_principal_plane']:12.6f} mm  (from the front vertex)",
             f"  rear principal plane        {t['rear_principal_plane']:12.6f} mm  (from the front vertex)",
             f"  entrance pupil              {t['entrance_pupil']['position']:12.6f} mm, diameter "
             f"{t['entrance_pupil']['diameter']:.6f} mm",
             f"  exit pupil                  {t['exit_pupil']['position']:12.6f} mm, diameter "
             f"{t['exit_pupil']['diameter']:.6f} mm",
             f"  f-number                    {t['f_number']:12.6f}     (focal length / entrance-pupil diameter)",
             f"  working f-number            {t['working_f_number']:12.6f}",
             f"  image distance              {t['image_distance']:12.6f} mm  (film behind the last vertex, focus "
             f"{focus})",
             f"  longitudinal colour F - C   {t['longitudinal_colour_F_minus_C_mm']:12.6f} mm", "",
             "  surface   radius mm  thickness mm  medium            n_d        diameter mm"]
    for row in p.table():
        lines.append(f"  {row['surface']:7d} {row['radius_mm']:11.4f} {row['thickness_mm']:13.4f}  "
                     f"{row['medium']:<16s} {row['n_d']:9.6f} {row['diameter_mm']:12.4f}")
    lines.append("")
    lines.append(f"  field (half angle {report['field_deg']:.2f} deg): spot RMS radius")
    for s in report["spots"]:
        if "error" in s:
            lines.append(f"    {s['field_deg']:6.2f} deg: {s['error']}")
        else:
            lines.append(f"    {s['field_deg']:6.2f} deg: {s['rms_radius_um']:9.3f} um at "
                         f"({s['centroid_mm'][0]:.4f}, {s['centroid_mm'][1]:.4f}) mm")
    lines.append("")
    lines.append("  wave PSF at the d line (exit-pupil wavefront of real rays): Strehl ratio, wavefront RMS")
    for w in report.get("wave", []):
        if "error" in w:
            lines.append(f"    {w['field_deg']:6.2f} deg: {w['error']}")
        else:
            lines.append(f"    {w['field_deg']:6.2f} deg: Strehl {w['strehl']:.4f}, "
                         f"{w['wavefront_rms_waves']:.4f} waves RMS")
    return "\n".join(lines)


def _layout(report, ax):
    p = report["prescription"]
    z = p.vertices / MM
    for k, s in enumerate(p.surfaces):
        h = np.linspace(-s.semi_diameter, s.semi_diameter, 101)
        zs = z[k] + s.sag(h) / MM
        ax.plot(zs, h / MM, color="black" if not s.stop else "tab:red", lw=1.2 if not s.stop else 2.0)
    image_z = p.last_vertex + report["image_distance"]
    ax.axvline(image_z / MM, color="grey", lw=0.8, ls="--")
    colours = ["tab:blue", "tab:green", "tab:orange"]
    theta_max = math.radians(report["field_deg"])
    fo = real_lens.first_order(p)
    distance = report["first_order"]["focus_distance"]
    distance = math.inf if distance is None else distance * MM
    for colour, theta in zip(colours, (0.0, 0.7 * theta_max, theta_max), strict=True):
        try:
            o_c, d_c = real_lens.aim_chief_ray(p, real_lens.object_field(distance, theta))
        except ValueError:
            continue
        centre = real_lens.to_plane(o_c, d_c, fo.entrance_pupil_position).reshape(3)[1]
        ys = centre + np.linspace(-1, 1, 11) * fo.entrance_pupil_diameter * 0.75
        xy = np.stack([np.zeros_like(ys), ys], axis=-1)
        start = real_lens.front_cap_z(p) - 0.15 * max(p.last_vertex, 1e-3)
        o, d = real_lens.object_rays(p, real_lens.object_field(distance, theta), xy, fo.entrance_pupil_position, start)
        pts, dd, alive, path = real_lens.trace(p, o, d, record=True)
        end = real_lens.to_plane(pts, dd, image_z)
        for i in np.nonzero(alive)[0]:
            zz = np.concatenate([[o[i, 2]], path[:, i, 2], [end[i, 2]]]) / MM
            yy = np.concatenate([[o[i, 1]], path[:, i, 1], [end[i, 1]]]) / MM
            ax.plot(zz, yy, color=colour, lw=0.5)
    ax.set_aspect("equal")
    ax.set_xlabel("z (mm, from the front vertex)")
    ax.set_ylabel("y (mm)")
    ax.set_title(f"{p.name}: layout and ray fans (0, 0.7, 1 x {report['field_deg']:.1f} deg)")


def is_lens_report(folder) -> bool:
    """Whether ``folder`` holds a report :func:`write_lens_report` wrote: its ``first_order.json`` is strict JSON
    with the report's keys (a file of that name written by another program does not count)."""
    try:
        data = json.loads((Path(folder) / "first_order.json").read_text(encoding="utf-8"),
                          parse_constant=lambda name: (_ for _ in ()).throw(ValueError(name)))
    except (OSError, ValueError, UnicodeDecodeError):
        return False
    return isinstance(data, dict) and {"first_order", "field_deg", "spots", "distortion"} <= set(data)


def write_lens_report(path, folder, **kwargs) -> dict:
    """:func:`lens_report`, and its table, JSON and figures into ``folder`` (created)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    report = lens_report(path, **kwargs)
    target = Path(folder)
    target.parent.mkdir(parents=True, exist_ok=True)
    # written as a unit: into a hidden folder beside the target, then moved into place with Ctrl-C held back, so
    # an interrupted or failed run leaves the previous report (or nothing), never half of one
    staging = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".partial", dir=target.parent))
    try:
        os.chmod(staging, default_folder_mode())
        report["files"] = [str(target / Path(f).name) for f in _write_report_files(report, staging, plt)]
        with sigint_deferred():
            if not target.exists():
                os.rename(staging, target)
            else:
                for name in os.listdir(staging):
                    os.replace(staging / name, target / name)
    finally:
        if staging.exists():
            shutil.rmtree(staging, ignore_errors=True)
    return report


def _write_report_files(report, folder: Path, plt) -> list[str]:
    """The table, JSON and figures of a lens report into ``folder``; returns the paths written."""
    data = {"first_order": report["first_order"], "field_deg": report["field_deg"],
            "spots": [{k: v for k, v in s.items() if k not in ("points", "weights")} for s in report["spots"]],
            "distortion": report["distortion"], "relative_illumination": report["relative_illumination"],
            "wave_psf": [{k: v for k, v in w.items() if k not in ("psf", "pitch", "mtf")} for w in report["wave"]]}
    write_json_atomic(folder / "first_order.json", data, indent=1)
    write_text_atomic(folder / "first_order.txt", format_table(report) + "\n")
    files = [str(folder / "first_order.json"), str(folder / "first_order.txt")]

    fig, ax = plt.subplots(figsize=(9, 4.5))
    _layout(report, ax)
    files += save_figure(fig, folder, "layout")

    spots = [s for s in report["spots"] if "points" in s]
    fig, axes = plt.subplots(1, max(1, len(spots)), figsize=(3.2 * max(1, len(spots)), 3.4))
    axes = np.atleast_1d(axes)
    for ax, s in zip(axes, spots, strict=False):
        xy = s["points"] / 1e-6
        c = np.asarray(s["centroid_mm"]) * 1e3
        ax.scatter(xy[:, 0] - c[0], xy[:, 1] - c[1], s=0.3, color="tab:blue")
        ax.set_aspect("equal")
        ax.set_title(f"{s['field_deg']:.1f} deg: RMS {s['rms_radius_um']:.2f} um", fontsize=9)
        ax.set_xlabel("x - centroid (um)")
    axes[0].set_ylabel("y - centroid (um)")
    files += save_figure(fig, folder, "spots")

    fig, ax = plt.subplots(figsize=(5, 3.5))
    ax.plot(report["distortion"]["field_deg"], np.array(report["distortion"]["relative"]) * 100, "o-", ms=3)
    ax.set_xlabel("field angle (deg)")
    ax.set_ylabel("distortion (%)")
    ax.set_title("chief-ray distortion at the focus")
    ax.grid(alpha=0.3)
    files += save_figure(fig, folder, "distortion")

    fig, ax = plt.subplots(figsize=(5, 3.5))
    ri = report["relative_illumination"]
    ax.plot(ri["image_height_mm"], ri["relative"], "o-", ms=3, label="quadrature over the real exit pupil")
    ax.plot(ri["image_height_mm"], ri["cos4"], "--", label="cos^4 from the paraxial exit pupil")
    ax.set_xlabel("image height (mm)")
    ax.set_ylabel("relative illumination")
    ax.set_ylim(0, 1.05)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    files += save_figure(fig, folder, "relative_illumination")
    files += _wave_figures(report, folder, plt)
    return files


def _wave_figures(report, folder, plt) -> list[str]:
    """The ``psf`` (log scale, 2 lambda N_w ... the spot's size around the chief ray's image) and ``mtf`` figures."""
    wave = [w for w in report["wave"] if "psf" in w]
    if not wave:
        return []
    files = []
    fig, axes = plt.subplots(1, len(wave), figsize=(3.2 * len(wave), 3.4))
    axes = np.atleast_1d(axes)
    spots = {round(s["field_deg"], 9): s.get("rms_radius_um", 0.0) for s in report["spots"]}
    for ax, w in zip(axes, wave, strict=True):
        image, pitch = w["psf"], w["pitch"]
        n = len(image)
        cutoff = w["cutoff_cycles_per_mm"] / MM
        half = max(12.0 / cutoff, 3.0 * spots.get(round(w["field_deg"], 9), 0.0) * 1e-6)
        k = int(min(n // 2 - 1, math.ceil(half / pitch)))
        crop = image[n // 2 - k:n // 2 + k + 1, n // 2 - k:n // 2 + k + 1]
        extent = np.array([-k - 0.5, k + 0.5, -k - 0.5, k + 0.5]) * pitch / 1e-6
        shown = ax.imshow(np.log10(np.maximum(crop / crop.max(), 1e-5)), origin="lower", extent=extent,
                          cmap="magma", vmin=-5, vmax=0)
        ax.set_title(f"{w['field_deg']:.1f} deg: Strehl {w['strehl']:.3f}", fontsize=9)
        ax.set_xlabel("x (um)")
    axes[0].set_ylabel("y (um, about the chief ray's image)")
    fig.colorbar(shown, ax=list(axes), shrink=0.85, label="log10 intensity (peak 1)")
    fig.suptitle("wave PSF at the d line (log10 of the peak-normalised intensity)", fontsize=9)
    files += save_figure(fig, folder, "psf")

    fig, ax = plt.subplots(figsize=(5.5, 3.8))

    for j, w in enumerate(wave):
        colour = f"C{j}"
        m = w["mtf"]
        ax.plot(m["cycles_per_mm"], m["tangential"], "-", color=colour, label=f"{w['field_deg']:.1f} deg T")
        ax.plot(m["cycles_per_mm"], m["sagittal"], "--", color=colour, label=f"{w['field_deg']:.1f} deg S")
    n_w = report["first_order"]["working_f_number"]
    nu_c = float(diffraction.cutoff_frequency(real_lens.D_LINE, n_w)) * MM
    nu = np.linspace(0.0, nu_c, 200)
    ax.plot(nu, diffraction.diffraction_mtf(nu / MM, real_lens.D_LINE, n_w), ":", color="black",
            label="diffraction limit (axis)")
    ax.set_xlim(0, nu_c)
    ax.set_ylim(0, 1.02)
    ax.set_xlabel("spatial frequency (cycles/mm)")
    ax.set_ylabel("MTF")
    ax.set_title("wave MTF at the d line (T: tangential, S: sagittal)", fontsize=9)
    ax.legend(fontsize=6, ncol=2)
    ax.grid(alpha=0.3)
    files += save_figure(fig, folder, "mtf")
    return files
