"""
3-D imaging: skew rays, eqs. (20)-(22), lateral shift
=====================================================
"""

from __future__ import annotations

import math

import numpy as np

from ...optics import depth_of_field, imaging_3d, thin_lens
from .. import bounds
from ..claims import Outcome, claim
from ..harness import Settings, measure_spot, point_source, source_image_diameter, spot_films
from ..registry import experiment
from .common import MM, oblique_source_image

__all__ = ['skew_rays', 'imaging_3d_map', 'lateral_shift']


@experiment(claims=("skew_rays_focused",))
def skew_rays(s: Settings):
    """Prose: skew rays are focused too: an off-axis point at f/1.4 images to a point."""
    figures: dict = {}
    f, f_no, s_o, radius = 50.0, 1.4, 500.0, 0.01
    s_i = float(thin_lens.image_distance(f * MM, s_o * MM)) / MM
    m = abs(float(thin_lens.magnification(f * MM, s_o * MM)))
    x = s_o * math.tan(math.radians(15))
    camera = {"type": "thin_lens", "focal_length": f, "f_number": f_no, "focus_distance": s_o,
              "film": {"width": 1, "height": 1, "pixels": [1, 1]}}
    angle = math.atan(math.hypot(x, 0.5 * x) / s_o)
    a = oblique_source_image(radius, s_i, s_o / math.cos(angle), angle)
    films, u, v, _ = spot_films(s, camera, point_source(x, x * 0.5, s_o, radius), (m * x, m * x * 0.5), 0.03, 64, 64,
                                salt=110)
    sp = measure_spot(films, u, v)
    return Outcome([claim("skew_rays_focused",
                          "skew rays are focused: off-axis point (15 deg, f/1.4) images to a point",
                  measured=sp.diameter.value, stderr=sp.diameter.stderr, predicted=a, unit="mm",
                  model_error=bounds.spot_sampling_error(sp.pitch, sp.diameter.value),
                  as_printed="all rays from the object, including skew rays, are focussed at the image point",
                  evidence_note="second-moment diameter equals the source's own (oblique) image: every ray through "
                           "the f/1.4 aperture meets at the image point")], figures)


@experiment(claims=("eq20", "eq21", "eq22a", "eq22b"))
def imaging_3d_map(s: Settings):
    """Eqs. (20)-(22): the 3-D point map, with the film at the corrected and the printed image distance."""
    figures: dict = {}
    f, f_no, radius = 50.0, 4.0, 0.01
    p = np.array([12.0, 6.0, 400.0])  # X right, Y up, Z in front
    notes_point = np.array([p[0], p[1], -p[2]])  # notes frame: object space z < 0
    image = imaging_3d.image_point(f * MM, notes_point * MM) / MM
    printed_m = float(imaging_3d.point_magnification_as_printed(f * MM, -p[2] * MM))
    printed_image = printed_m * notes_point
    rows = []
    for k, (label, s_i) in enumerate((("corrected", float(image[2])), ("printed", float(printed_image[2])))):
        camera = {"type": "thin_lens", "focal_length": f, "f_number": f_no, "image_distance": s_i,
                  "film": {"width": 1, "height": 1, "pixels": [1, 1], "readout": "as_formed"}}
        centre = (image[0] * s_i / image[2], image[1] * s_i / image[2])  # chief ray at this film distance
        blur = float(depth_of_field.blur_circle_diameter(f / f_no * MM, s_i * MM, image[2] * MM)) / MM
        a = source_image_diameter(radius, p[2], s_i)
        films, u, v, _ = spot_films(s, camera, point_source(*p, radius), centre, 1.8 * blur + 0.04, 64, 64,
                                    salt=120 + k)
        sp = measure_spot(films, u, v)
        if label == "corrected":
            rows.append(claim("eq20", "3-D map P_I = M P_O: image position of a point at (12, 6, 400) mm",
                              measured=sp.centroid_u.value, stderr=sp.centroid_u.stderr, predicted=float(image[0]),
                              unit="mm", model_error=0.01 * sp.pitch, as_printed="P_I = (Mx, My, Mz)",
                              evidence_note="as-formed centroid with the film at the mapped depth z_I"))
            sharp = sp.diameter
            sharp_bound = bounds.spot_sampling_error(sp.pitch, sp.diameter.value)
        else:
            defocused = sp.diameter
            printed_blur = math.hypot(blur, a)
    a_c = source_image_diameter(radius, p[2], float(image[2]))
    rows.append(claim("eq21", "M(z) = f/(z - f) as printed: where the point is sharp", measured=sharp.value,
                      stderr=sharp.stderr, predicted=a_c, unit="mm (spot diameter)", model_error=sharp_bound,
                      printed_value=float(defocused.value),
                      as_printed="M = f/(z - f) in the frame with z < 0 in object space",
                      correct="M = f/(f + z) (errata E8)",
                      evidence_note=f"spot diameter with the film at the corrected z_I = {image[2]:.3f} mm (measured: "
                               f"sharp) and at the printed map's {printed_image[2]:.3f} mm (printed_value: measured "
                               f"there; geometric prediction {printed_blur:.4f} mm)"))
    rows.append(claim("eq22a", "P_I = T P_O in homogeneous coordinates (with the corrected T)",
                      measured=sharp.value, stderr=sharp.stderr, predicted=a_c, unit="mm (spot diameter)",
                      model_error=sharp_bound, as_printed="P_I = T P_O, P_O = T^-1 P_I",
                      evidence_note="the corrected T (imaging_3d.point_map_matrix) puts the film where the point is "
                                    "sharp"))
    rows.append(claim("eq22b", "homogeneous T = [[I,0],[0,0,1/f,-1]] as printed, self-inverse",
                      measured=sharp.value, stderr=sharp.stderr, predicted=a_c, unit="mm (spot diameter)",
                      model_error=sharp_bound, printed_value=float(defocused.value),
                      as_printed="T = T^-1 = [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,1/f,-1]]",
                      correct="T = [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,1/f,1]], T^-1 with -1/f (errata E8)",
                      evidence_note="same renders as eq21: the printed T puts the image where the point is blurred"))
    return Outcome(rows, figures)


@experiment(claims=("lateral_shift_distortion_free", "similar_parallel_planes"))
def lateral_shift(s: Settings):
    """Prose: similar images for parallel planes; lateral shift gives distortion-free off-axis images."""
    figures: dict = {}
    f, f_no, s_o, radius = 35.0, 8.0, 700.0, 0.05
    m = abs(float(thin_lens.magnification(f * MM, s_o * MM)))
    grid = [(x, y) for x in (80.0, 120.0, 160.0) for y in (-40.0, 0.0, 40.0)]
    camera = {"type": "thin_lens", "focal_length": f, "f_number": f_no, "focus_distance": s_o,
              "film": {"width": 1, "height": 1, "pixels": [1, 1]}}
    measured, errors = [], []
    for k, (x, y) in enumerate(grid):
        films, u, v, _ = spot_films(s, camera, point_source(x, y, s_o, radius), (m * x, m * y), 0.05, 48, 64,
                                    salt=160 + k)
        sp = measure_spot(films, u, v)
        measured.append((sp.centroid_u.value, sp.centroid_v.value))
        errors.append(max(sp.centroid_u.stderr, sp.centroid_v.stderr))
        pitch = sp.pitch
    measured = np.array(measured)
    obj = np.array(grid)
    # least-squares similarity (scale, rotation, translation) from object to image; residual = distortion
    design = np.zeros((2 * len(grid), 4))
    design[0::2] = np.column_stack([obj[:, 0], -obj[:, 1], np.ones(len(grid)), np.zeros(len(grid))])
    design[1::2] = np.column_stack([obj[:, 1], obj[:, 0], np.zeros(len(grid)), np.ones(len(grid))])
    coef, *_ = np.linalg.lstsq(design, measured.ravel(), rcond=None)
    residual = float(np.abs(design @ coef - measured.ravel()).max())
    scale = float(math.hypot(coef[0], coef[1]))
    err = float(max(errors))
    return Outcome([
        claim("lateral_shift_distortion_free", "lateral shift: an off-axis grid images without distortion",
              measured=residual, stderr=err, predicted=0.0, unit="mm", model_error=0.05 * pitch,
              as_printed="a lateral shift allows imaging without geometric distortion",
              evidence_note="largest residual of a similarity fit to the centroids of a 3 x 3 grid 80-160 mm right of "
                       "the axis, film shifted to it"),
        claim("similar_parallel_planes", "parallel planes image similarly: the fitted scale is |M|",
              measured=scale, stderr=err / 80.0, predicted=m, unit="", model_error=0.05 * pitch / 80.0,
              as_printed="objects and images are geometrically similar when the planes are parallel",
              evidence_note="scale of the similarity fit"),
    ], figures)
