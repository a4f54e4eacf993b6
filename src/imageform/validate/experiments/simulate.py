"""
Pictures and RGB-D through the camera (``imageform simulate``)
==============================================================

A picture of known content at a known distance through the thin lens, focused on it:

- a disk: its image's equivalent diameter (from its flux over the centre's illuminance) is
  ``|M|`` times the disk's, ``M = -S_I / S_O`` (notes eq. 4), and its centre's illuminance is the
  lens's exact on-axis illuminance of the picture's luminance;
- a bar target: its bars' centroid spacing is ``|M|`` times their period;
- an RGB-D step (two depths): the line spread of each side's edge has the second moment of its own
  uniform blur disk, ``C^2 / 16`` with ``C = D |1 - S_I / S_I'|`` (``optics.depth_of_field``).

References
----------
Reference notes, eq. (4) (magnification), the blur circle above eq. (17), eq. (28) (illuminance).
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np

from ...measure import line_spread_variance
from ...optics import depth_of_field, pinhole, thin_lens
from ...procedures.simulate import simulate_scene
from ...scene.render import render
from ..claims import Outcome, claim
from ..harness import Settings
from ..registry import experiment
from .common import MM

__all__ = ["simulate_picture", "simulate_rgbd"]

FOCAL, FOCUS = 50.0, 1500.0      # mm
LUMINANCE = 100.0                # cd/m^2 of white


def _camera(f_number, film_mm, pixels, focus=FOCUS):
    return {"render": {"max_depth": 2},
            "camera": {"type": "thin_lens", "position": [0, 0, 0], "look_at": [0, 0, 1000], "up": [0, 1, 0],
                       "focal_length": FOCAL, "f_number": f_number, "focus_distance": focus,
                       "film": {"width": film_mm[0], "height": film_mm[1], "pixels": list(pixels)}}}


def _write_png(path: Path, grey: np.ndarray) -> Path:
    import cv2

    if not cv2.imwrite(str(path), grey):
        raise OSError(f"could not write the validation picture {path}")
    return path


def _write_depth(path: Path, depth_mm: np.ndarray) -> Path:
    import OpenEXR

    OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage},
                 {"Z": np.ascontiguousarray(depth_mm, dtype=np.float32)}).write(str(path))
    return path


def _films(settings: Settings, scene, spp, salt):
    return np.stack([render(scene, spp=spp * settings.spp_scale, seed=settings.seed + 97 * salt + b,
                            progress=False).channel("Y").astype(np.float64) for b in range(settings.batches)])


def _mean_se(values):
    values = np.asarray(values, float)
    return float(values.mean()), float(values.std(ddof=1) / math.sqrt(len(values)))


@experiment(claims=("simulate_disk_diameter", "simulate_disk_illuminance", "simulate_bar_period"))
def simulate_picture(s: Settings):
    """A disk and a bar target through the thin lens: image size and illuminance as predicted."""
    camera = _camera(4.0, (6.4, 6.4), (64, 64))
    s_i = float(thin_lens.image_distance(FOCAL * MM, FOCUS * MM))
    m = abs(float(pinhole.magnification(FOCUS * MM, s_i)))
    pitch = 6.4 / 64                                          # mm
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        # the disk: radius 20 texels on black, 200 mm wide picture (texel 3.125 mm) at the focus distance
        n = 64
        yy, xx = np.mgrid[0:n, 0:n] + 0.5
        disk = np.where((xx - n / 2) ** 2 + (yy - n / 2) ** 2 < 20 ** 2, 255, 0).astype(np.uint8)
        width = 200.0
        scene, _ = simulate_scene(_write_png(Path(folder) / "disk.png", disk), camera, width=width,
                                  luminance=LUMINANCE)
        films = _films(s, scene, 16, salt=1)
        centre = films[:, 31:33, 31:33].mean(axis=(1, 2))     # the 2 x 2 pixels at the axis
        area = films.sum(axis=(1, 2)) * pitch**2 / films[:, 30:34, 30:34].mean(axis=(1, 2))
        diameters = np.sqrt(4 * area / math.pi)
        texel_image = width / n * m                            # mm on the film
        predicted = math.sqrt(4 * np.count_nonzero(disk) / math.pi) * texel_image
        rim = math.atan(20 * texel_image / (s_i / MM))
        d, d_se = _mean_se(diameters)
        rows.append(claim("simulate_disk_diameter", "a picture's disk is imaged |M| times its size "
                          "(imageform simulate)", measured=d, stderr=d_se, predicted=predicted, unit="mm",
                          model_error=predicted * (1 - math.cos(rim) ** 4),
                          as_printed="M = -S_I/S_O",
                          evidence_note=f"a 40-texel disk on a {width:g} mm picture at {FOCUS:g} mm, f/4 thin lens "
                          "focused on it; equivalent diameter sqrt(4A/pi), A = flux / centre illuminance; model "
                          "error: the cos^4 falloff at the disk's rim"))
        e, e_se = _mean_se(centre)
        e_pred = scene.camera.model.on_axis_illuminance(LUMINANCE)
        corner = math.atan(math.hypot(pitch, pitch) / (s_i / MM))
        rows.append(claim("simulate_disk_illuminance", "a picture's white at --luminance L gives the lens's "
                          "on-axis illuminance of L", measured=e, stderr=e_se, predicted=e_pred, unit="lx",
                          model_error=e_pred * (1 - math.cos(corner) ** 4), as_printed="eq. (28), exact form",
                          evidence_note="the 2 x 2 film pixels at the axis, inside the disk's image; model error: "
                          "cos^4 at their outer corners"))
        # the bar target: 3 bars 4 texels wide, period 8, default width (the picture fills the film)
        bars = np.zeros((n, n), np.uint8)
        for k in range(3):
            bars[16:48, 22 + 8 * k:26 + 8 * k] = 255
        scene, _ = simulate_scene(_write_png(Path(folder) / "bars.png", bars), camera, luminance=LUMINANCE)
        films = _films(s, scene, 16, salt=2)
        profiles = films[:, 20:44, :].sum(axis=1)             # columns
        x = np.arange(n) + 0.5
        periods = []
        for p in profiles:
            centroids = [float((p[a:b] * x[a:b]).sum() / p[a:b].sum()) for a, b in ((18, 30), (30, 38), (38, 46))]
            periods.append((centroids[2] - centroids[0]) / 2 * pitch)
        width_default = 6.4 / m
        predicted = 8 * width_default / n * m
        period, period_se = _mean_se(periods)
        # the cos^4 slope shifts a bar's centroid by (w^2 / 12) d ln E / dx at most, w the bar's image width
        w, x_far = 4 * pitch, 16 * pitch
        shift = w**2 / 12 * 4 * x_far / (s_i / MM) ** 2
        rows.append(claim("simulate_bar_period", "a picture's bar target is imaged |M| times its period, the "
                          "default width filling the film", measured=period, stderr=period_se, predicted=predicted,
                          unit="mm", model_error=shift, as_printed="M = -S_I/S_O",
                          evidence_note=f"3 bars of period 8 texels on the default-width picture "
                          f"({width_default:.2f} mm = film width / |M|); centroid spacing of the outer bars"))
    return Outcome(rows, {})


@experiment(claims=("simulate_rgbd_focus", "simulate_rgbd_near"))
def simulate_rgbd(s: Settings):
    """An RGB-D step (two depths): each side blurs by the blur circle of its own depth."""
    near = 600.0
    camera = _camera(2.0, (12.0, 3.0), (64, 16), focus=1000.0)
    pitch = 12.0 / 64
    pic = np.zeros((16, 64), np.uint8)
    pic[:, 16:48] = 255                                      # edges at columns 16 (1000 mm) and 48 (near)
    depth = np.full((16, 64), 1000.0)
    depth[:, 32:] = near
    films = []
    with tempfile.TemporaryDirectory() as folder:
        depth_path = _write_depth(Path(folder) / "step.exr", depth)
        for k, (name, values) in enumerate((("step.png", pic), ("white.png", np.full_like(pic, 255)))):
            scene, _ = simulate_scene(_write_png(Path(folder) / name, values), camera, depth=depth_path,
                                      luminance=LUMINANCE)
            films.append(_films(s, scene, 64, salt=3 + k))
    edges = films[0] / films[1]                              # the white render takes out the cos^4 falloff
    aperture = FOCAL / 2.0 * MM
    s_i = float(thin_lens.image_distance(FOCAL * MM, 1.0))
    rows = []
    for tag, columns, distance in (("focus", slice(8, 25), 1000.0), ("near", slice(40, 57), near)):
        blur = float(depth_of_field.blur_circle_diameter(aperture, s_i,
                                                         float(thin_lens.image_distance(FOCAL * MM,
                                                                                        distance * MM)))) / MM
        variances = [line_spread_variance(e[6:10, columns].mean(axis=0)) * pitch**2 for e in edges]
        v, v_se = _mean_se(variances)
        rows.append(claim(f"simulate_rgbd_{tag}", f"an RGB-D step: the side at {distance:g} mm blurs by its own "
                          "blur circle (line-spread variance C^2/16)", measured=v - pitch**2 / 8, stderr=v_se,
                          predicted=blur**2 / 16, unit="mm^2", model_error=pitch**2 / 8,
                          as_printed="C = D |1 - S_I/S_I'|",
                          evidence_note=f"f/2 thin lens focused at 1000 mm, depth map 1000 | {near:g} mm, a vertical "
                          f"edge on each side (C = {blur:.4f} mm); the edge render over an all-white one on the "
                          "same depths; measured less the pixel-sampling term p^2/8, whose range is +-p^2/8 "
                          "(the model error)"))
    return Outcome(rows, {})
