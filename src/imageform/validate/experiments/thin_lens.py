"""
Thin-lens experiments: Example 1, eqs. (11)-(15), Example 2
===========================================================
"""

from __future__ import annotations

import math

from ...optics import depth_of_field, thin_lens
from .. import bounds
from ..claims import Outcome, claim
from ..harness import Settings, measure_spot, point_source, spot_films, through_focus_apex
from ..registry import experiment
from .common import MM, oblique_source_image

__all__ = ['lens_focal_plane', 'lens_magnification']


# ------------------------------------------------------------------------------------------------ thin lens
@experiment(claims=("example1", "eq11", "eq12", "eq13"),
            figures=("figure10",))
def lens_focal_plane(s: Settings):
    """Eqs. (11)-(13), Example 1: parallel rays at angle phi meet the focal plane at f tan(phi)."""
    figures: dict = {}
    f, f_no, phi = 50.0, 2.8, math.radians(10)
    z = 100000.0
    radius = 50.0
    camera = {"type": "thin_lens", "focal_length": f, "f_number": f_no, "image_distance": f,
              "film": {"width": 1, "height": 1, "pixels": [1, 1]}}
    r_pred = float(thin_lens.focal_plane_radius(f * MM, phi)) / MM
    point_image = float(thin_lens.image_distance(f * MM, z * MM))
    blur = float(depth_of_field.blur_circle_diameter(f / f_no * MM, f * MM, point_image)) / MM
    a = oblique_source_image(radius, f, z / math.cos(phi), phi)
    window = max(4 * math.hypot(blur, a), 0.08)
    films, u, v, _ = spot_films(s, camera, point_source(z * math.tan(phi), 0, z, radius), (r_pred, 0), window, 64,
                                64, salt=40)
    spot = measure_spot(films, u, v)
    centroid_error = bounds.obliquity_centroid_error(blur, phi, f / f_no, f) + 0.01 * spot.pitch
    rows = [claim("example1", "Example 1: parallel rays at 10 deg meet the focal plane at f tan(phi)",
                  measured=spot.centroid_u.value, stderr=spot.centroid_u.stderr, predicted=r_pred, unit="mm",
                  model_error=centroid_error, as_printed="r = f tan(phi_O)",
                  evidence_note="centroid of a source at 100 m, 10 deg off axis, film in the focal plane (model error: "
                           "the obliquity weighting across the small residual blur shifts the centroid)")]
    for eq, text in (("eq11", "Delta r' = -r / f"), ("eq12", "r_O(z) = A_O + B_O z, r_I(z) = A_I + B_I z"),
                     ("eq13", "A_I = A_O, B_I = B_O - A_O / f")):
        rows.append(claim(eq, f"thin-lens ray bending {text}: the bundle converges to a point",
                          measured=spot.diameter.value, stderr=spot.diameter.stderr, predicted=math.hypot(blur, a),
                          unit="mm", model_error=bounds.spot_sampling_error(spot.pitch, spot.diameter.value),
                          as_printed=text,
                          evidence_note="second-moment diameter of the spot of a distant source 10 deg off axis "
                                   f"(defocus of 100 m against infinity: {blur * 1e3:.1f} um; the source's own "
                                   f"oblique image {a * 1e3:.1f} um)"))
    return Outcome(rows, figures)


@experiment(claims=("eq14", "example2", "eq15"),
            figures=("figure11",))
def lens_magnification(s: Settings):
    """Eqs. (4), (14), (15), Example 2: image position and the lens equation (through-focus)."""
    figures: dict = {}
    f, f_no, s_o = 25.0, 4.0, 100.0
    s_i = float(thin_lens.image_distance(f * MM, s_o * MM)) / MM
    m = float(thin_lens.magnification(f * MM, s_o * MM))
    x, radius = 3.0, 0.02
    camera = {"type": "thin_lens", "focal_length": f, "f_number": f_no, "image_distance": s_i,
              "film": {"width": 1, "height": 1, "pixels": [1, 1], "readout": "as_formed"}}
    films, u, v, _ = spot_films(s, camera, point_source(x, 0, s_o, radius), (m * x, 0), 0.1, 64, 64, salt=50)
    spot = measure_spot(films, u, v)
    m_meas = spot.centroid_u.value / x
    m_se = spot.centroid_u.stderr / x
    rows = [claim("eq14", "thin-lens magnification M = f/(S_O - f) as printed", measured=m_meas, stderr=m_se,
                  predicted=m, unit="", model_error=0.01 * spot.pitch / x,
                  printed_value=float(thin_lens.magnification_as_printed(f * MM, s_o * MM)),
                  as_printed="M = R_I/R_O = f/(S_O - f) = (S_I - f)/f",
                  correct="M = f/(f - S_O) = (f - S_I)/f = -S_I/S_O (errata E4)",
                  evidence_note="as-formed readout (the film as it lies): a source 3 mm right of the axis at 100 mm "
                           "images 1 mm left of it")]
    rows.append(claim("example2", "Example 2: 25 mm lens, object at 100 mm: M = -0.33", measured=m_meas,
                      stderr=m_se, predicted=m, unit="", model_error=0.01 * spot.pitch / x,
                      printed_value=-0.33, printed_rounding=0.005, as_printed="S_I = 33.3 mm, M = -0.33",
                      evidence_note="the notes print M to two digits (agreement within half a unit of the last digit)"))
    # through-focus: blur at film distances around S_I; the V's apex is the lens-equation image distance
    apex, apex_se, apex_bound = through_focus_apex(s, camera, point_source(0, 0, s_o, radius), s_i,
                                                   (-0.6, -0.3, 0.3, 0.6), salt=60)
    rows.append(claim("eq15", "lens equation 1/f = 1/S_O + 1/S_I (through-focus apex)", measured=apex,
                      stderr=apex_se, predicted=s_i, unit="mm", model_error=apex_bound,
                      as_printed="1/f = 1/S_O + 1/S_I",
                      evidence_note="blur diameters at S_I +- 0.3 and +- 0.6 mm; the two arms of C(s) meet at the "
                                    "image "
                               "distance (model error: the spots' pixel-sampling bounds over the arms' slopes)"))
    return Outcome(rows, figures)
