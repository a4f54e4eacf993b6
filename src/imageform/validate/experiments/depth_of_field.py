"""
Defocus and depth of field: eqs. (17)-(19), Example 3
=====================================================
"""

from __future__ import annotations

import math

from ... import measure
from ...optics import depth_of_field, thin_lens
from .. import bounds
from ..claims import Outcome, claim
from ..harness import Settings, measure_spot, point_source, render_batches, source_image_diameter, spot_films
from ..registry import experiment
from .common import MM

__all__ = ['lens_defocus', 'dof_through_depth', 'lens_edge_blur']


@experiment(claims=("eq17_magnitude", "eq17", "eq19a_near", "eq18a_near", "eq19b", "eq18b", "example3", "eq19a_far",
                    "eq18a_far"),
            figures=("blur_vs_distance", "depth_of_field"))
def lens_defocus(s: Settings):
    """Eqs. (17)-(19), Example 3: defocus blur and the depth of field at the notes' numbers."""
    figures: dict = {}
    f, f_no, s_o, c_allow = 50.0, 2.8, 550.0, 0.020
    d = f / f_no
    s_i = float(thin_lens.image_distance(f * MM, s_o * MM)) / MM
    camera = {"type": "thin_lens", "focal_length": f, "f_number": f_no, "focus_distance": s_o,
              "film": {"width": 1, "height": 1, "pixels": [1, 1]}}
    radius = 0.01
    near, far = (x / MM for x in depth_of_field.depth_of_field_limits_exact(f * MM, d * MM, s_o * MM, c_allow * MM))
    a_near, a_far = (x / MM for x in depth_of_field.depth_of_field_limits_approximate(f * MM, d * MM, s_o * MM,
                                                                                        c_allow * MM))
    half_printed = float(depth_of_field.object_distance_tolerance_as_printed(f * MM, d * MM, s_o * MM,
                                                                             c_allow * MM)) / MM
    rows = []
    results = {}
    def rms_blur(depth):
        point_image = float(thin_lens.image_distance(f * MM, depth * MM))
        return float(depth_of_field.blur_spot_rms_diameter(d * MM, s_i * MM, point_image)) / MM

    for k, (label, depth) in enumerate((("near", near), ("far", far), ("approx_near", a_near),
                                        ("approx_far", a_far), ("near400", 400.0))):
        expected_c = rms_blur(depth)
        a = source_image_diameter(radius, depth, s_i)
        window = max(1.8 * math.hypot(expected_c, a), 0.045)
        films, u, v, _ = spot_films(s, camera, point_source(0, 0, depth, radius), (0, 0), window, 64, 128,
                                    salt=70 + k)
        sp = measure_spot(films, u, v)
        results[label] = (sp, expected_c, a)
    figures["depth_of_field"] = {
        "focal_length_mm": f, "f_number": f_no, "focus_mm": s_o, "blur_limit_mm": c_allow,
        "exact_limits_mm": [near, far], "approximate_limits_mm": [a_near, a_far],
        "points": [{"depth_mm": depth, "measured_mm": math.sqrt(max(results[k][0].diameter.value**2
                                                                     - results[k][2]**2, 0.0)),
                    "stderr_mm": results[k][0].diameter.stderr}
                   for k, depth in (("near", near), ("far", far), ("approx_near", a_near), ("approx_far", a_far),
                                    ("near400", 400.0))]}
    # eq. (17): blur of a point at 400 mm with the film focused at 550 mm: the magnitude D |S_I - S_I'| / S_I'
    sp, expected_c, a = results["near400"]
    point_image = float(thin_lens.image_distance(f * MM, 0.4)) / MM
    c_meas = math.sqrt(max(sp.diameter.value**2 - a**2, 0))
    rows.append(claim("eq17_magnitude", "defocus blur C of a point at 400 mm (lens focused at 550 mm), rms diameter",
                      measured=c_meas, stderr=sp.diameter.stderr, predicted=expected_c, unit="mm",
                      model_error=bounds.spot_sampling_error(sp.pitch, sp.diameter.value),
                      as_printed="|S_I - S_I'| = S_I' C/D",
                      evidence_note="second-moment blur (source image removed in quadrature) against the rms "
                                    "diameter of the cos^4-weighted blur circle "
                                    "(depth_of_field.blur_spot_rms_diameter)"))
    # the printed sign assignment, S_I = S_I'(1 + C/D) for the object too close, puts the near point's sharp
    # image at S_I/(1 + C/D), in front of the film: put the film there and measure the blur
    c_geometric = float(depth_of_field.blur_circle_diameter(d * MM, s_i * MM, point_image * MM)) / MM
    printed_image = s_i / (1 + c_geometric / d)
    cam_printed = {"type": "thin_lens", "focal_length": f, "f_number": f_no, "image_distance": printed_image,
                   "film": {"width": 1, "height": 1, "pixels": [1, 1]}}
    c_there = float(depth_of_field.blur_spot_rms_diameter(d * MM, printed_image * MM, point_image * MM)) / MM
    a_there = source_image_diameter(radius, 400.0, printed_image)
    films, u, v, _ = spot_films(s, cam_printed, point_source(0, 0, 400.0, radius), (0, 0),
                                1.8 * math.hypot(c_there, a_there), 64, 128, salt=79)
    sp_p = measure_spot(films, u, v)
    rows.append(claim("eq17", "defocus sign: blur of a point at 400 mm with the film where the printed eq. (17) "
                      "puts its image", measured=math.sqrt(max(sp_p.diameter.value**2 - a_there**2, 0)),
                      stderr=sp_p.diameter.stderr, predicted=c_there, unit="mm",
                      model_error=bounds.spot_sampling_error(sp_p.pitch, sp_p.diameter.value), printed_value=0.0,
                      as_printed="S_I = S_I'(1 +- C/D), + for the object too close",
                      correct="S_I = S_I'(1 -+ C/D), upper sign for the object too close (errata E5)",
                      evidence_note=f"for the point at 400 mm (C = {c_geometric * 1e3:.1f} um on the film focused "
                                    f"at 550 mm) the printed labels put its sharp image at S_I/(1 + C/D) = "
                                    f"{printed_image:.4f} mm; a film there is not sharp (printed: 0) but blurred by "
                                    f"about 2C: the image lies behind the film, at {point_image:.4f} mm"))
    # Example 3 / eqs. (18)-(19): blur at the exact limits is C; at the first-order limits it is not quite
    for label, printed_pos, exact_pos, side in (("near", a_near, near, -1), ("far", a_far, far, 1)):
        sp, expected_c, a = results[label]
        c_meas = math.sqrt(max(sp.diameter.value**2 - a**2, 0))
        printed_limit = float(depth_of_field.depth_of_field_limit_as_printed(f * MM, d * MM, s_o * MM, c_allow * MM,
                                                                             side)) / MM
        rows.append(claim(f"eq19a_{label}", f"exact depth-of-field {label} limit {exact_pos:.3f} mm: blur C = 20 um "
                          "(rms diameter)", measured=c_meas, stderr=sp.diameter.stderr, predicted=expected_c,
                          unit="mm", model_error=bounds.spot_sampling_error(sp.pitch, sp.diameter.value),
                          evidence="derivation", as_printed="1/S_O' = (1/(S_O M_0)) [1 - (1 - 1/(1 +- C/D))]",
                          correct="1/S_O' = (1/S_O)(1 -+ C/(D M_0)) (errata E7)",
                          evidence_note=f"the printed form gives S_O' = {printed_limit:.1f} mm, a limit behind the "
                                        "lens where no object can be placed: it predicts nothing to render. A point "
                                        "source at the corrected limit has blur C (measured)"))
        sp_a, expected_a, aa = results[f"approx_{label}"]
        c_a = math.sqrt(max(sp_a.diameter.value**2 - aa**2, 0))
        # measured half-width: blur is linear in depth near the limit, so Delta = Delta_approx * C / C(approx),
        # in rms diameters (the cos^4 weighting is the same to 1e-5 at both positions)
        delta_approx = abs(printed_pos - s_o)
        delta_meas = delta_approx * expected_c / c_a
        delta_se = delta_meas * sp_a.diameter.stderr / c_a
        exact_delta = abs(exact_pos - s_o)
        # the estimator's own error: the same scaling applied to the model's blur at the first-order limit
        # (C is linear in 1/S_O', not in S_O', so the scaled half-width is off by this much exactly)
        linearity = abs(delta_approx * expected_c / expected_a - exact_delta)
        delta_error = exact_delta * bounds.spot_sampling_error(sp_a.pitch, sp_a.diameter.value) / c_allow + linearity
        rows.append(claim(f"eq18a_{label}", f"first-order depth of field S_O -+ Delta S_O ({label} side)",
                          measured=delta_meas, stderr=delta_se, predicted=exact_delta, unit="mm",
                          model_error=delta_error,
                          printed_value=delta_approx, approximation=True,
                          as_printed="S_O,min,max = S_O -+ Delta S_O with Delta S_O = Delta S_I / M^2 (corrected 18b)",
                          evidence_note=f"blur {c_a * 1e3:.2f} um measured at the first-order limit "
                                        f"{printed_pos:.3f} mm; linear scaling to 20 um (model error: "
                                        f"{linearity * 1e3:.1f} um, the scaling applied to the model's own blur "
                                        "there, plus pixel sampling)"))
        if label == "near":
            rows.append(claim("eq19b", "M_0 = -S_I/S_O, the magnification at perfect focus, in eq. (19a)",
                              measured=c_meas, stderr=sp.diameter.stderr, predicted=expected_c, unit="mm",
                              model_error=bounds.spot_sampling_error(sp.pitch, sp.diameter.value),
                              as_printed="M_0 = -S_I / S_O",
                              evidence_note="the corrected eq. (19a), built with this M_0, puts the 20 um blur "
                                            "where the render has it"))
            rows.append(claim("eq18b", "Delta S_O = -Delta S_I / M as printed (near side half-width)",
                              measured=delta_meas, stderr=delta_se, predicted=exact_delta, unit="mm",
                              model_error=delta_error,
                              printed_value=half_printed, as_printed="Delta S_O = -Delta S_I / M",
                              correct="Delta S_O = Delta S_I / M^2 = S_O C/(D |M|) (errata E6)",
                              evidence_note="the printed half-width is |M| = 0.1 times the measured one"))
            rows.append(claim("example3", "Example 3: depth of field 550 +- 6.2 mm (near half-width)",
                              measured=delta_meas, stderr=delta_se, predicted=exact_delta, unit="mm",
                              model_error=delta_error,
                              printed_value=6.2, approximation=True, as_printed="S_O' = 550 +- 6.2 mm",
                              evidence_note="exact limits 543.908 and 556.230 mm: the band is not symmetric"))
    return Outcome(rows, figures)


@experiment(claims=("dof_band",))
def dof_through_depth(s: Settings):
    """Example 3's depth of field from a through-depth series of point sources (a second method for eq. 19)."""
    figures: dict = {}

    f, f_no, s_o, c_allow, radius = 50.0, 2.8, 550.0, 0.020, 0.01
    d = f / f_no
    s_i = float(thin_lens.image_distance(f * MM, s_o * MM)) / MM
    camera = {"type": "thin_lens", "focal_length": f, "f_number": f_no, "focus_distance": s_o,
              "film": {"width": 1, "height": 1, "pixels": [1, 1]}}
    depths = [540.0, 543.0, 545.0, 550.0, 555.0, 557.0, 560.0]
    blur, blur_se = [], []
    for k, depth in enumerate(depths):
        point_image = float(thin_lens.image_distance(f * MM, depth * MM))
        expected = float(depth_of_field.blur_spot_rms_diameter(d * MM, s_i * MM, point_image)) / MM
        a = source_image_diameter(radius, depth, s_i)
        films, u, v, _ = spot_films(s, camera, point_source(0, 0, depth, radius), (0, 0),
                                    max(1.8 * math.hypot(expected, a), 0.045), 64, 64, salt=210 + k)
        sp = measure_spot(films, u, v)
        blur.append(math.sqrt(max(sp.diameter.value**2 - a**2, 0.0)))
        blur_se.append(sp.diameter.stderr)
    # the rms diameter that corresponds to C = 20 um at the exact limits (F1 in docs/errata.md)
    near, far = (x / MM for x in depth_of_field.depth_of_field_limits_exact(f * MM, d * MM, s_o * MM, c_allow * MM))
    target = float(depth_of_field.blur_spot_rms_diameter(
        d * MM, s_i * MM, thin_lens.image_distance(f * MM, near * MM))) / MM
    m_near, m_far = measure.band_limits(depths, blur, target)
    # SE of a crossing: blur SE over the local slope; model error: linear interpolation of C(S_O) over 2-3 mm
    slope = abs(blur[1] - blur[0]) / (depths[1] - depths[0])
    se = max(blur_se) / slope
    # linear interpolation between the bracketing depths: its error is that of the same interpolation of the
    # model's own blur at the same depths (C(S_O) = D S_I |1/S_O' - 1/S_O| is curved)
    model_blur = [float(depth_of_field.blur_spot_rms_diameter(d * MM, s_i * MM, thin_lens.image_distance(
        f * MM, depth * MM))) / MM for depth in depths]
    i_near, i_far = measure.band_limits(depths, model_blur, target)
    interpolation = abs((i_far - i_near) - (far - near))
    return Outcome([claim("dof_band", "Example 3 depth-of-field band from a through-depth series (width)",
                  measured=m_far - m_near, stderr=math.sqrt(2) * se, predicted=far - near, unit="mm",
                  model_error=interpolation + 2 * bounds.spot_sampling_error(1 / 64 * 0.045, target) / slope,
                  printed_value=12.4, approximation=True, printed_rounding=0.05,
                  as_printed="550 +- 6.2 mm: a 12.4 mm band",
                  evidence_note=f"blur of point sources at {', '.join(f'{x:g}' for x in depths)} mm; crossings of the "
                           f"20 um (rms {target * 1e3:.2f} um) level at {m_near:.2f} and {m_far:.2f} mm "
                           f"(exact {near:.3f}, {far:.3f})")], figures)


@experiment(claims=("eq17_edge_magnitude", "eq17_edge"))
def lens_edge_blur(s: Settings):
    """Eq. (17) by a second method: the blur fitted to a defocused slanted edge (an extended object)."""
    figures: dict = {}

    f, f_no, focus, depth = 50.0, 2.8, 550.0, 400.0
    d = f / f_no
    s_i = float(thin_lens.image_distance(f * MM, focus * MM)) / MM
    point_image = float(thin_lens.image_distance(f * MM, depth * MM)) / MM
    c = float(depth_of_field.blur_circle_diameter(d * MM, s_i * MM, point_image * MM)) / MM
    c_rms = float(depth_of_field.blur_spot_rms_diameter(d * MM, s_i * MM, point_image * MM)) / MM
    angle = 5.0
    # the printed sign of eq. (17) puts the near edge's sharp image at S_I/(1 + C/D): render the edge there too
    printed_image = s_i / (1 + c / d)
    c_there = float(depth_of_field.blur_circle_diameter(d * MM, printed_image * MM, point_image * MM)) / MM
    c_there_rms = float(depth_of_field.blur_spot_rms_diameter(d * MM, printed_image * MM, point_image * MM)) / MM
    out = {}
    # the printed film's blur (~2C) needs a wider film for the whole edge spread
    for k, (label, camera_distance, width) in enumerate((("focused", {"focus_distance": focus}, 2.0),
                                                         ("printed", {"image_distance": printed_image}, 4.0))):
        scene = {"render": {"integrator": "path"},
                 "camera": {"type": "thin_lens", "focal_length": f, "f_number": f_no, **camera_distance,
                            "film": {"width": width, "height": width, "pixels": [160, 160]}},
                 "objects": [{"type": "plane", "center": [0, 0, depth], "size": [60, 60],
                              "pattern": {"type": "slanted_edge", "angle": angle, "low": 10, "high": 100},
                              "emissive": True}]}
        films, u, v, _ = render_batches(s, scene, 64, "path", salt=200 + k)
        out[label] = (measure.combine_batches([measure.edge_blur_diameter(film, u, v, math.radians(angle))
                                               for film in films]), abs(u[1] - u[0]))
    (m, pitch), (m_p, pitch_p) = out["focused"], out["printed"]
    return Outcome([
        claim("eq17_edge_magnitude", "defocus blur C from a slanted edge at 400 mm (lens focused at 550 mm)",
              measured=m.value, stderr=m.stderr, predicted=c_rms, unit="mm", model_error=abs(c - c_rms) + 0.05 * pitch,
              as_printed="|S_I - S_I'| = S_I' C/D",
              evidence_note="blur-disk diameter fitted to the edge spread function of a 5 deg slanted edge (exact "
                            "geometry), a second method beside the point source of eq17_magnitude, against the rms "
                            "diameter of the cos^4-weighted blur circle; model error: a uniform-disk edge fitted to "
                            f"that weighted disk lands within C - C_rms = {(c - c_rms) * 1e3:.2f} um of C_rms, and "
                            "5 % of a pixel"),
        claim("eq17_edge", "defocus sign: edge blur at 400 mm with the film where the printed eq. (17) puts the image",
              measured=m_p.value, stderr=m_p.stderr, predicted=c_there_rms, unit="mm",
              model_error=abs(c_there - c_there_rms) + 0.05 * pitch_p, printed_value=0.0,
              as_printed="S_I = S_I'(1 +- C/D), + for the object too close",
              correct="S_I = S_I'(1 -+ C/D) (errata E5)",
              evidence_note=f"the edge rendered with the film at the printed image position {printed_image:.4f} mm "
                            "(second method beside eq17): blurred, not sharp")], figures)
