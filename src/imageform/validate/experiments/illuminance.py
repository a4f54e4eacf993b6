"""
Lens illuminance and falloff: eqs. (16), (27)-(30), Examples 5 and 6
====================================================================
"""

from __future__ import annotations

import math

import numpy as np

from ... import measure
from ...optics import illuminance, thin_lens
from .. import bounds
from ..claims import Outcome, claim
from ..harness import Settings, wall_films
from ..registry import experiment
from .common import MM, camera_table, exact_falloff_exponent, exact_film_average, falloff_series, law_exponent

__all__ = ['lens_illuminance', 'lens_falloff']


@experiment(claims=("eq27_f1.4", "eq28_f1.4", "eq27_f2.8", "eq28_f2.8", "eq27_f8", "eq28_f8", "eq16", "example5",
                    "example6"),
            figures=("illuminance_f_number",))
def lens_illuminance(s: Settings):
    """Eqs. (16), (27), (28), Examples 5-6: on-axis film illuminance through a thin lens."""
    figures: dict = {}

    rows = []
    lum = 100.0
    f = 50.0
    values = {}
    for k, f_no in enumerate((1.4, 2.8, 8.0)):
        camera = camera_table("thin_lens", 0.2, 0.2, (4, 4), focal_length=f, f_number=f_no, focus_distance=1000.0)
        films, u, v, scene = wall_films(s, camera, lum, 1000.0, 8000.0, spp=512, salt=80 + k)
        model = scene.camera.model
        value = measure.region_mean(films, np.ones(films.shape[1:], bool))
        exact = exact_film_average(lum, model.aperture_diameter, model.image_distance, u, v)
        on_axis = float(illuminance.on_axis_illuminance_exact(lum, model.aperture_diameter, model.image_distance))
        # paraxial forms carried to the pixels by the exact profile (a 1e-5 correction on this 0.2 mm film)
        paraxial = float(illuminance.lens_illuminance_paraxial(lum, model.aperture_diameter,
                                                               model.image_distance)) * exact / on_axis
        m = float(thin_lens.magnification(f * MM, 1.0))
        eq28 = float(illuminance.lens_illuminance_f_number(lum, f_no, m)) * exact / on_axis
        values[f_no] = (value, exact)
        rows.append(claim(f"eq27_f{f_no:g}", f"lens on-axis illuminance pi D^2 L / (4 S_I^2) at f/{f_no:g}",
                          measured=value.value, stderr=value.stderr, predicted=exact, unit="lux",
                          printed_value=paraxial, approximation=True,
                          model_error=bounds.float32_film_error(exact, 512 * s.spp_scale),
                          as_printed="E_I = pi D^2 L_O / (4 S_I^2)", correct="E_I = pi L sin^2(alpha)",
                          evidence_note="uniform wall in focus at 1 m; centre 0.2 x 0.2 mm of the film"))
        rows.append(claim(f"eq28_f{f_no:g}", f"lens illuminance pi N^2 L / (4 (1-M)^2) at f/{f_no:g} (N = D/f)",
                          measured=value.value, stderr=value.stderr, predicted=exact, unit="lux",
                          printed_value=eq28, approximation=True,
                          model_error=bounds.float32_film_error(exact, 512 * s.spp_scale),
                          as_printed="E_I = pi N^2 L_O / (4 (1 - M)^2), N = D/f",
                          evidence_note="same render as eq27; equal to eq. (27) through S_I = f(1 - M)"))
    figures["illuminance_f_number"] = {
        "f_number": list(values), "measured_lux": [values[k][0].value for k in values],
        "stderr_lux": [values[k][0].stderr for k in values], "luminance": lum, "focal_length_mm": f,
        "focus_mm": 1000.0}
    (v1, e1), (v8, e8) = values[1.4], values[8.0]
    ratio = v1.value / v8.value
    ratio_se = ratio * math.hypot(v1.stderr / v1.value, v8.stderr / v8.value)
    rows.append(claim("eq16", "F number N = D/f: illuminance scales as N^2 (f/1.4 over f/8)", measured=ratio,
                      stderr=ratio_se, predicted=e1 / e8, unit="",
                      model_error=2 * bounds.float32_film_error(e1 / e8, 512 * s.spp_scale),
                      printed_value=(thin_lens.notes_f_number(1.4) / thin_lens.notes_f_number(8.0)) ** 2,
                      approximation=True, as_printed="N = D/f (the inverse of the standard f-number f/D)",
                      evidence_note="ratio of on-axis illuminances; (N_1.4/N_8)^2 = (8/1.4)^2 holds to the paraxial "
                               "error of each"))
    # Example 5: pinhole 20 um vs lens, L_O = 1
    s_o = 550.0
    cam_pin = camera_table("pinhole", 0.2, 0.2, (4, 4), aperture_diameter=0.02, image_distance=55.0)
    films, u, v, _ = wall_films(s, cam_pin, 1e6, s_o, 4000.0, spp=64, salt=90)
    pin = measure.region_mean(films, np.ones(films.shape[1:], bool))
    pin_exact = exact_film_average(1.0, 20e-6, 0.055, u, v)
    rows.append(claim("example5", "Example 5: pinhole illuminance 1.04e-7 L_O (d = 20 um, S_I = 55 mm)",
                      measured=pin.value / 1e6, stderr=pin.stderr / 1e6,
                      predicted=pin_exact, unit="lux per cd/m^2",
                      printed_value=1.04e-7, printed_rounding=0.005e-7,
                      model_error=bounds.float32_film_error(pin_exact, 64 * s.spp_scale),
                      as_printed="E_pinhole = pi d^2 L_O / (4 M^2 S_O^2) = 1.04e-7 L_O",
                      evidence_note="uniform wall of 1e6 cd/m^2; the lens half (0.083 L_O) is checked by eq27_f2.8 "
                               "(errata E13: the printed D = 19.7 mm is 17.9 mm)"))
    # Example 6: reflector under 1000 lux
    cam6 = camera_table("thin_lens", 0.2, 0.2, (4, 4), focal_length=50.0, f_number=2.8, image_distance=50.0)
    films, u, v, _ = wall_films(s, cam6, None, 5000.0, 40000.0, spp=512, salt=91, reflectance=0.5,
                                light={"type": "uniform", "illuminance": 1000.0})
    e6 = measure.region_mean(films, np.ones(films.shape[1:], bool))
    exact6 = exact_film_average(500 / math.pi, 50 / 2.8 * MM, 0.05, u, v)
    rows.append(claim("example6", "Example 6: 50 % reflector in 1000 lux at f/2.8, M = 0: 15.9 lux",
                      measured=e6.value, stderr=e6.stderr, predicted=exact6, unit="lux", printed_value=15.9,
                      approximation=True, printed_rounding=0.05,
                      model_error=bounds.float32_film_error(exact6, 512 * s.spp_scale),
                      as_printed="E_sensor = pi L_O N^2 / 4 = 15.9 lux (with 'luminance' 500 lux)",
                      correct="L_O = rho E / pi = 159.2 cd/m^2 (the 500 lm/m^2 is the exitance, errata E14); "
                              "exactly pi L sin^2(alpha) = 15.45 lux",
                      evidence_note="diffuse plane of reflectance 0.5 under a uniform 1000 lux surround"))
    return Outcome(rows, figures)


@experiment(claims=("eq29b", "eq29a", "eq30a", "eq30b", "falloff_wide_aperture"),
            figures=("falloff",))
def lens_falloff(s: Settings):
    """Eqs. (29)-(30): the off-axis falloff through a thin lens (f/16) and its deviation at f/1.4."""
    figures: dict = {}

    rows = []
    f = 20.0
    for k, f_no in enumerate((16.0, 1.4)):
        camera = camera_table("thin_lens", 40.0, 40.0, (32, 32), focal_length=f, f_number=f_no, focus_distance=500.0)
        films, u, v, scene = wall_films(s, camera, 100.0, 500.0, 8000.0, spp=64, salt=100 + k)
        model = scene.camera.model
        n = measure.falloff_exponent(films, u, v, model.image_distance / MM)
        n_exact, quadrature, exact = exact_falloff_exponent(100.0, model.aperture_diameter,
                                                             model.image_distance / MM, u, v)
        s_i_mm = model.image_distance / MM
        figures.setdefault("falloff", {})[f"thin lens f/{f_no:g}"] = falloff_series(films, u, v, s_i_mm, exact)
        if f_no == 16.0:
            rows.append(claim("eq29b", "lens falloff of a Lambertian object: cos^4 (f/16)", measured=n.value,
                              stderr=n.stderr, predicted=n_exact, unit="exponent n", model_error=quadrature,
                              printed_value=law_exponent(4, s_i_mm, u, v), approximation=True,
                              as_printed="E_I = pi N^2 L_O cos^4(phi) / (4 (1 - M)^2)",
                              evidence_note="exponent fitted to a film reaching 45 deg"))
            for eq, printed in (("eq29a", "E_I = pi N^2 L(phi) cos^3(phi) / (4 (1 - M)^2)"),
                                ("eq30a", "E_I = pi N^2 L(phi) cos^3(phi) / 4")):
                rows.append(claim(eq, f"lens falloff for the luminance towards the lens: cos^3 as printed ({eq})",
                                  measured=n.value, stderr=n.stderr, predicted=n_exact, unit="exponent n",
                                  model_error=quadrature, printed_value=law_exponent(3, s_i_mm, u, v),
                                  as_printed=printed,
                                  correct=printed.replace("cos^3", "cos^4") + " (errata E3)",
                                  evidence_note="a Lambertian wall (constant luminance) falls off as cos^4"))
            rows.append(claim("eq30b", "E_I = N^2 E_O cos^4(phi) / 4 for a diffuse object (M ~ 0)",
                              measured=n.value, stderr=n.stderr, predicted=n_exact, unit="exponent n",
                              model_error=quadrature, printed_value=law_exponent(4, s_i_mm, u, v), approximation=True,
                              as_printed="E_I = N^2 E_O cos^4(phi) / 4", evidence_note="same render as eq29b"))
        else:
            rows.append(claim("falloff_wide_aperture", "cos^4 at f/1.4: the exact falloff is the aperture's view "
                              "factor", measured=n.value, stderr=n.stderr, predicted=n_exact, unit="exponent n",
                              model_error=quadrature, printed_value=law_exponent(4, s_i_mm, u, v), approximation=True,
                              as_printed="the cos^4 law of eq. (29b)",
                              evidence_note="fitted exponent against the exact view-factor profile, fitted the "
                                            "same way"))
    return Outcome(rows, figures)
