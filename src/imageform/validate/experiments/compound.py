"""
Compound and thick lenses: eqs. (31)-(35)
=========================================
"""

from __future__ import annotations

import math

from ...optics import compound, thin_lens
from .. import bounds
from ..claims import Outcome, claim
from ..harness import Settings, measure_spot, point_source, source_image_diameter, spot_films
from ..registry import experiment
from .common import MM

__all__ = ['compound_lens', 'thick_lens']


@experiment(claims=("eq35_L20", "eq35_L50", "eq31", "eq32", "eq33", "eq34", "compound_focal_length", "eq35_L80",
                    "compound_thick_equivalent"),
            figures=("compound_focal_length", "figure19"))
def compound_lens(s: Settings):
    """Eqs. (31)-(35), thick lens: a compound lens behaves as a thick lens with the computed planes."""
    figures: dict = {}
    rows = []
    series = {"separation_mm": [], "measured_mm": [], "stderr_mm": []}
    figures["compound_focal_length"] = series
    f1 = f2 = 100.0
    phi = math.radians(5)
    z, radius = 50000.0, 30.0
    for k, length in enumerate((20.0, 50.0, 80.0)):
        system = compound.ThinLensSystem([f1 * MM, f2 * MM], [0.0, length * MM])
        f = system.focal_length / MM
        bfd = system.back_focal_distance / MM
        camera = {"type": "compound", "elements": [{"focal_length": f1, "behind": 0, "diameter": 40},
                                                   {"focal_length": f2, "behind": length, "diameter": 40}],
                  "image_distance": bfd, "film": {"width": 1, "height": 1, "pixels": [1, 1]}}
        # predicted image height: thick-lens imaging of the source from the front principal plane
        s_o = z + system.front_principal_plane / MM
        s_i_rear = float(thin_lens.image_distance(f * MM, s_o * MM)) / MM
        # film where the source is sharp: S_I behind the rear principal plane (thick-lens model)
        camera["image_distance"] = s_i_rear + (system.rear_principal_plane - length * MM) / MM
        x = z * math.tan(phi)
        height = s_i_rear * x / s_o
        films, u, v, _ = spot_films(s, camera, point_source(x, 0, z, radius), (height, 0), 0.3, 64, 64,
                                    salt=140 + k)
        sp = measure_spot(films, u, v)
        f_meas = sp.centroid_u.value * s_o / (x + sp.centroid_u.value)
        f_se = sp.centroid_u.stderr * s_o * x / (x + sp.centroid_u.value) ** 2
        series["separation_mm"].append(length)
        series["measured_mm"].append(f_meas)
        series["stderr_mm"].append(f_se)
        rows.append(claim(f"eq35_L{length:g}",
                          f"two-lens focal length 1/f = 1/f1 + 1/f2 - L/(f1 f2), L = {length:g} mm",
                          measured=f_meas, stderr=f_se, predicted=f, unit="mm",
                          model_error=0.01 * sp.pitch * s_o / x,
                          as_printed="1/f = 1/f1 + 1/f2 - L/(f1 f2)",
                          evidence_note=f"image height h of a source at 50 m, 5 deg off axis, film where it is sharp "
                                   f"({camera['image_distance']:.3f} mm behind the last element; back focal distance "
                                   f"{bfd:.3f} mm); f = h S_O/(X + h), S_O from the front principal plane"))
        if length == 50.0:
            for eq, text in (("eq31", "r'_O = -R_O/f1"), ("eq32", "r = -R_O (L - f1)/f1"),
                             ("eq33", "r'_I = -r/S_I"), ("eq34", "f = -R_O / r'_I")):
                rows.append(claim(eq, f"compound-lens ray construction {text} (through eq. 35)", measured=f_meas,
                                  stderr=f_se, predicted=float(compound.two_lens_focal_length_by_ray(
                                      f1 * MM, f2 * MM, length * MM)) / MM, unit="mm",
                                  model_error=0.01 * sp.pitch * s_o / x, as_printed=text,
                                  evidence_note="the ray construction of eqs. (31)-(34) gives the measured focal "
                                                "length"))
            rows.append(claim("compound_focal_length", "compound lens f = 66.7 mm (f1 = f2 = 100 mm, L = 50 mm)",
                              measured=f_meas, stderr=f_se, predicted=f, unit="mm",
                              model_error=0.01 * sp.pitch * s_o / x, as_printed="eq. (35)",
                              evidence_note="see eq35_L50"))
    # the equivalent thick lens: an object 500 mm before H is sharp S_I behind H'
    length = 50.0
    system = compound.ThinLensSystem([f1 * MM, f2 * MM], [0.0, length * MM])
    f = system.focal_length / MM
    s_o_h = 500.0
    z_obj = s_o_h - system.front_principal_plane / MM  # distance from the front element
    s_i_h = float(thin_lens.image_distance(f * MM, s_o_h * MM)) / MM
    image_distance = s_i_h + system.rear_principal_plane / MM - length  # behind the last element
    camera = {"type": "compound", "elements": [{"focal_length": f1, "behind": 0, "diameter": 20},
                                               {"focal_length": f2, "behind": length, "diameter": 20}],
              "image_distance": image_distance, "film": {"width": 1, "height": 1, "pixels": [1, 1]}}
    radius = 0.01
    a = source_image_diameter(radius, s_o_h, s_i_h)
    films, u, v, _ = spot_films(s, camera, point_source(0, 0, z_obj, radius), (0, 0), 0.03, 64, 64, salt=150)
    sp = measure_spot(films, u, v)
    delta = system.principal_plane_separation / MM
    rows.append(claim("compound_thick_equivalent", f"compound lens = thick lens with Delta = {delta:.2f} mm: "
                      "object 500 mm before H is sharp S_I behind H'", measured=sp.diameter.value,
                      stderr=sp.diameter.stderr, predicted=a, unit="mm",
                      model_error=bounds.spot_sampling_error(sp.pitch, sp.diameter.value),
                      as_printed="the compound lens can be considered a single thick lens obeying eqs. (14), (15)",
                      evidence_note=f"spot diameter with the film {image_distance:.3f} mm behind the last element "
                               "(principal planes from the ray-transfer model)"))
    return Outcome(rows, figures)


@experiment(claims=("thick_lens_positive", "thick_lens_positive_sharp", "thick_lens_crossed",
                    "thick_lens_crossed_sharp"))
def thick_lens(s: Settings):
    """Thick lens: eqs. (14)-(15) hold between the principal planes, for positive and crossed Delta."""
    figures: dict = {}
    f, f_no, s_o, radius, x = 50.0, 4.0, 500.0, 0.01, 20.0
    s_i = float(thin_lens.image_distance(f * MM, s_o * MM)) / MM
    m = float(thin_lens.magnification(f * MM, s_o * MM))
    rows = []
    for k, delta in enumerate((12.0, -12.0)):
        camera = {"type": "thick_lens", "focal_length": f, "f_number": f_no, "principal_plane_separation": delta,
                  "image_distance": s_i, "film": {"width": 1, "height": 1, "pixels": [1, 1], "readout": "as_formed"}}
        a = source_image_diameter(radius, s_o, s_i)
        films, u, v, _ = spot_films(s, camera, point_source(x, 0, s_o, radius), (m * x, 0), 0.02, 64, 64,
                                    salt=170 + k)
        sp = measure_spot(films, u, v)
        name = "positive" if delta > 0 else "crossed"
        rows.append(claim(f"thick_lens_{name}", f"thick lens (Delta = {delta:+g} mm): an object S_O = 500 mm before "
                          "H is imaged at M X, S_I behind H'", measured=sp.centroid_u.value,
                          stderr=sp.centroid_u.stderr, predicted=m * x, unit="mm",
                          model_error=0.01 * sp.pitch,
                          as_printed="the geometry of Figures 11 and 12 and eqs. (14), (15) apply to the thick lens",
                          evidence_note=f"as-formed centroid of a source 20 mm off axis; its spot is sharp "
                                   f"({sp.diameter.value * 1e3:.2f} um against the source's own {a * 1e3:.2f} um)",
                          spot_diameter=sp.diameter.value))
        rows.append(claim(f"thick_lens_{name}_sharp", f"thick lens (Delta = {delta:+g} mm): the image S_I behind H' "
                          "is sharp", measured=sp.diameter.value, stderr=sp.diameter.stderr, predicted=a, unit="mm",
                          model_error=bounds.spot_sampling_error(sp.pitch, a),
                          as_printed="rays travel parallel to the axis between the principal planes",
                          evidence_note="second-moment spot diameter against the source's own image"))
    return Outcome(rows, figures)
