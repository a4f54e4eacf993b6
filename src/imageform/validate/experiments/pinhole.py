"""
Pinhole experiments: eqs. (1)-(10), the off-axis blur, the slow change of the blur
==================================================================================
"""

from __future__ import annotations

import math

import numpy as np

from ... import measure
from ...optics import illuminance, imaging_3d, pinhole
from .. import bounds
from ..claims import Outcome, claim
from ..harness import Settings, measure_spot, point_source, source_image_diameter, spot_films, wall_films
from ..registry import experiment
from .common import MM, camera_table, exact_falloff_exponent, exact_film_average, falloff_series, law_exponent

__all__ = ['pinhole_spots', 'pinhole_blur_slow', 'pinhole_illuminance', 'pinhole_falloff']


# ------------------------------------------------------------------------------------------------ pinhole
@experiment(claims=("eq5", "eq1", "eq2", "eq3", "eq4", "offaxis_blur_shape", "eq8"),
            figures=("blur_vs_distance", "figure03", "figure04", "figure07"))
def pinhole_spots(s: Settings):
    """Eqs. (1)-(5), (8) and the off-axis blur: point sources through a 0.5 mm pinhole."""
    figures: dict = {}
    d, s_i, s_o = 0.5, 50.0, 200.0
    radius = 0.05
    camera = {"type": "pinhole", "aperture_diameter": d, "image_distance": s_i, "film": {"width": 1, "height": 1,
                                                                                       "pixels": [1, 1]}}
    blur = float(pinhole.blur_circle_diameter(d * MM, s_o * MM, s_i * MM)) / MM
    a = source_image_diameter(radius, s_o, s_i)     # the source's own geometric image
    m = float(pinhole.magnification(s_o * MM, s_i * MM))
    phi = math.radians(30)
    x_off = s_o * math.tan(phi)
    rows = []
    spots = {}
    for name, x in (("axis", 0.0), ("off", x_off)):
        centre = (abs(m) * x, 0.0)
        films, u, v, _ = spot_films(s, camera, point_source(x, 0, s_o, radius, 1e7), centre, 1.6 * blur, 96, 64,
                                    salt=len(spots))
        spots[name] = measure_spot(films, u, v)
    on, off = spots["axis"], spots["off"]
    model_err = bounds.spot_sampling_error(on.pitch, on.diameter.value)
    expected = math.hypot(blur, a)
    rows.append(claim("eq5", "pinhole blur circle d_b = d(1-M)", measured=on.diameter.value,
                      stderr=on.diameter.stderr, predicted=expected, unit="mm", model_error=model_err,
                      as_printed="d_b = d (S_O + S_I)/S_O = d (1 - M)",
                      evidence_note=f"second-moment diameter of an on-axis source (its own image {a:.4f} mm added "
                               "in quadrature)"))
    # eq. (3): the chief ray lands at R_I = -R_O S_I / S_O; upright readout shows |M| X. The flux centroid of
    # the blur spot sits slightly inwards of it (pinhole.off_axis_spot_centroid_shift: 1/r^2 and obliquity)
    chief = float(-pinhole.image_radius(x_off * MM, s_o * MM, s_i * MM)) / MM
    u_pred = chief + float(pinhole.off_axis_spot_centroid_shift(d * MM, s_o * MM, s_i * MM, phi)) / MM
    for eq, title in (("eq1", "ray slope r' = -R_O/S_O (chief ray through the pinhole)"),
                      ("eq2", "ray r(z) = -(R_O/S_O) z passes through the pinhole"),
                      ("eq3", "image radius R_I = -R_O S_I/S_O")):
        rows.append(claim(eq, title, measured=off.centroid_u.value, stderr=off.centroid_u.stderr, predicted=u_pred,
                          unit="mm", model_error=0.01 * off.pitch,
                          as_printed={"eq1": "r' = -R_O/S_O", "eq2": "r = -(R_O/S_O) z",
                                      "eq3": "R_I = -(R_O/S_O) S_I"}[eq],
                          evidence_note="centroid of an off-axis source 30 deg off axis (upright readout: -R_I), "
                                   f"{(u_pred - chief) * 1e3:.3f} um inwards of the chief ray by the irradiance "
                                   "gradient across the spot (pinhole.off_axis_spot_centroid_shift)"))
    rows.append(claim("eq4", "pinhole magnification M = -S_I/S_O",
                      measured=-(off.centroid_u.value - (u_pred - chief)) / x_off,
                      stderr=off.centroid_u.stderr / x_off, predicted=m, unit="", model_error=0.01 * off.pitch / x_off,
                      as_printed="M = R_I/R_O = -S_I/S_O",
                      evidence_note="(centroid - its computed offset) / object radius; the upright readout is the film "
                               "rotated by 180 deg"))
    # off-axis blur: a circle on the film, not the printed ellipse. Second moments add: the blur circle C and
    # the source disk's own (slightly elliptical, imaging_3d.disk_image_axes) chief-ray image
    tangential, radial = imaging_3d.disk_image_axes(radius, s_i, s_o, phi)
    circle = math.sqrt((blur**2 + tangential**2) / (blur**2 + radial**2))
    ratio = off.minor.value / off.major.value
    ratio_se = ratio * math.hypot(off.minor.stderr / off.minor.value, off.major.stderr / off.major.value)
    # pixel sampling moves each axis's variance by <= 0.05 pitch^2 (see _spot_model_error)
    ratio_bound = 0.05 * off.pitch**2 / (blur**2 / 16)
    rows.append(claim("offaxis_blur_shape", "off-axis pinhole blur: minor/major axis ratio (30 deg)",
                      measured=ratio, stderr=ratio_se, predicted=circle, unit="", model_error=ratio_bound,
                      printed_value=math.cos(phi) * circle,
                      as_printed="blur ellipse with major axis d(1-M), minor axis d(1-M) cos(theta)",
                      correct="a circle of diameter d(1-M) on a film parallel to the pinhole (errata E2)",
                      evidence_note="equivalent-ellipse axes of the spot of a source 30 deg off axis "
                               f"(major {off.major.value:.4f} mm, minor {off.minor.value:.4f} mm); the prediction "
                               "includes the source disk's own oblique image; model error: pixel sampling"))
    # eq. (8): flux through the hole from an off-axis source (its disk faces the hole: intensity L A)
    flux_ratio = off.flux.value / on.flux.value
    flux_se = flux_ratio * math.hypot(off.flux.stderr / off.flux.value, on.flux.stderr / on.flux.value)
    predicted = (pinhole.pinhole_solid_angle_exact(d * MM, s_o * MM, phi)
                 / pinhole.pinhole_solid_angle_exact(d * MM, s_o * MM))
    printed = float(pinhole.pinhole_solid_angle(d * MM, s_o * MM, phi) / pinhole.pinhole_solid_angle(d * MM, s_o * MM))
    rows.append(claim("eq8", "solid angle of the pinhole off axis: pi d^2 cos^3(phi) / (4 S_O^2)",
                      measured=flux_ratio, stderr=flux_se, predicted=predicted, unit="",
                      model_error=2 * bounds.float32_film_error(flux_ratio, 64 * s.spp_scale), printed_value=printed,
                      approximation=True,
                      as_printed="Omega_P = pi d^2 cos(phi) / (4 (S_O / cos(phi))^2)",
                      evidence_note="film flux of a source 30 deg off axis over that of an on-axis source, both "
                                    "facing the hole, against the exact solid angles (pinhole_solid_angle_exact); "
                                    f"the small-hole eq. (8) differs by {printed / predicted - 1:.1e} (relative); "
                                    "model error: float32 film sums of both fluxes"))
    return Outcome(rows, figures)


@experiment(claims=("pinhole_blur_slow",),
            figures=("blur_vs_distance",))
def pinhole_blur_slow(s: Settings):
    """Prose: a pinhole's blur changes slowly with film distance (eq. 5 vs the lens's eq. 17)."""
    figures: dict = {}
    d, s_o, radius = 0.5, 300.0, 0.05
    sizes = {}
    for k, s_i in enumerate((40.0, 60.0)):
        camera = {"type": "pinhole", "aperture_diameter": d, "image_distance": s_i,
                  "film": {"width": 1, "height": 1, "pixels": [1, 1]}}
        blur = float(pinhole.blur_circle_diameter(d * MM, s_o * MM, s_i * MM)) / MM
        films, u, v, _ = spot_films(s, camera, point_source(0, 0, s_o, radius), (0, 0), 1.6 * blur, 64, 64,
                                    salt=10 + k)
        sizes[s_i] = (measure_spot(films, u, v), blur, source_image_diameter(radius, s_o, s_i))
    (m40, b40, a40), (m60, b60, a60) = sizes[40.0], sizes[60.0]
    slope = (m60.diameter.value - m40.diameter.value) / 20.0
    slope_se = math.hypot(m60.diameter.stderr, m40.diameter.stderr) / 20.0
    predicted = (math.hypot(b60, a60) - math.hypot(b40, a40)) / 20.0
    # a thin lens of the same diameter focused at 50 mm changes its blur by D / S_I' per mm of film travel
    lens_rate = d / 50.0
    # blur against object distance (figure): film at 50 mm
    series = {"object_distance_mm": [], "measured_mm": [], "stderr_mm": [], "source_image_mm": []}
    for k, depth in enumerate((100.0, 200.0, 500.0, 2000.0)):
        camera = {"type": "pinhole", "aperture_diameter": d, "image_distance": 50.0,
                  "film": {"width": 1, "height": 1, "pixels": [1, 1]}}
        blur = float(pinhole.blur_circle_diameter(d * MM, depth * MM, 0.05)) / MM
        films, u, v, _ = spot_films(s, camera, point_source(0, 0, depth, radius), (0, 0), 1.6 * blur, 64, 32,
                                    salt=12 + k)
        sp = measure_spot(films, u, v)
        a = source_image_diameter(radius, depth, 50.0)
        series["object_distance_mm"].append(depth)
        series["measured_mm"].append(math.sqrt(max(sp.diameter.value**2 - a**2, 0.0)))
        series["stderr_mm"].append(sp.diameter.stderr)
        series["source_image_mm"].append(a)
    figures["pinhole_blur"] = series | {"pinhole_diameter_mm": d, "image_distance_mm": 50.0}
    return Outcome([claim("pinhole_blur_slow", "pinhole blur changes slowly with film distance (d_b slope)",
                  measured=slope, stderr=slope_se, predicted=predicted, unit="mm/mm",
                  model_error=2 * bounds.spot_sampling_error(m40.pitch, m40.diameter.value) / 20.0,
                  as_printed="the image blur does not change greatly as the image plane is moved",
                  evidence_note=f"blur at S_I = 40 and 60 mm; slope d/S_O = {d / s_o:.5f}, against {lens_rate:.4f} "
                           "for a lens of the same diameter")], figures)


@experiment(claims=("eq7", "eq6a", "eq6b", "eq6c"))
def pinhole_illuminance(s: Settings):
    """Eqs. (6)-(7): on-axis illuminance behind a pinhole, small-hole form against the exact one."""
    figures: dict = {}
    rows = []
    lum = 100.0
    for label, d, s_i in (("eq7", 10.0, 25.0), ("eq6", 1.0, 25.0)):
        camera = camera_table("pinhole", 0.2, 0.2, (4, 4), aperture_diameter=d, image_distance=s_i)
        films, u, v, _ = wall_films(s, camera, lum, 500.0, 4000.0, spp=256, salt=20 + int(d))

        value = measure.region_mean(films, np.ones(films.shape[1:], bool))
        exact = exact_film_average(lum, d * MM, s_i * MM, u, v)
        # the small-hole law at each film point (eq. 10's cos^4 carries eq. 7 to the pixels off the axis)
        paraxial = exact * float(pinhole.illuminance_on_axis(lum, d * MM, s_i * MM)) / float(
            illuminance.film_illuminance_exact(lum, d * MM, s_i * MM))
        if label == "eq7":
            rows.append(claim("eq7", f"pinhole on-axis illuminance pi d^2 L / (4 S_I^2), d = {d:g} mm",
                              measured=value.value, stderr=value.stderr, predicted=exact, unit="lux",
                              printed_value=paraxial, approximation=True,
                              model_error=bounds.float32_film_error(exact, 256 * s.spp_scale),
                              as_printed="E_I = pi d^2 L_O / (4 S_I^2)",
                              correct="E_I = pi L sin^2(alpha) (view factor of the hole)",
                              evidence_note=f"uniform wall, central 0.2 x 0.2 mm of the film; (d/2S_I)^2 = "
                                       f"{(d / 2 / s_i) ** 2:.3f}"))
        else:
            for eq, text in (("eq6a", "A_I = pi d^2 (S_O + S_I)^2 / (4 S_O^2)"),
                             ("eq6b", "A_O = pi d^2 (S_O + S_I)^2 / (4 S_I^2)"),
                             ("eq6c", "Omega_P = pi d^2 / (4 S_O^2)")):
                rows.append(claim(eq, f"pinhole flux bookkeeping {text.split(' =')[0]} (through eq. 7)",
                                  measured=value.value, stderr=value.stderr, predicted=paraxial, unit="lux",
                                  model_error=abs(exact - paraxial) * 1.01
                                  + bounds.float32_film_error(exact, 256 * s.spp_scale),
                                  as_printed=text,
                                  evidence_note=f"E_I = L A_O Omega_P / A_I with d = {d:g} mm (paraxial error "
                                           f"{abs(exact / paraxial - 1):.1e}, in the bound)"))
    return Outcome(rows, figures)


@experiment(claims=("eq10", "eq9"),
            figures=("falloff",))
def pinhole_falloff(s: Settings):
    """Eqs. (9)-(10): the off-axis falloff behind a small pinhole: fitted exponent n of cos^n."""
    figures: dict = {}

    d, s_i = 0.2, 20.0
    camera = camera_table("pinhole", 40.0, 40.0, (32, 32), aperture_diameter=d, image_distance=s_i)
    films, u, v, _ = wall_films(s, camera, 100.0, 300.0, 4000.0, spp=64, salt=30)
    n = measure.falloff_exponent(films, u, v, s_i)
    # the exact view factor of the hole differs from cos^4 by (d/2S_I)^2 terms: fit the exact law, averaged over
    # each pixel as the film measures it, the same way
    n_exact, quadrature, exact = exact_falloff_exponent(100.0, d * MM, s_i, u, v)
    s_i_mm = s_i
    figures.setdefault("falloff", {})["pinhole d = 0.2 mm"] = falloff_series(films, u, v, s_i, exact)
    rows = [claim("eq10", "pinhole falloff of a Lambertian object: cos^4", measured=n.value, stderr=n.stderr,
                  predicted=n_exact, unit="exponent n", model_error=quadrature,
                  printed_value=law_exponent(4, s_i_mm, u, v), approximation=True,
                  as_printed="E_I = pi d^2 L_O cos^4(phi) / (4 S_I^2)",
                  evidence_note="exponent of cos^n fitted to every pixel of a film reaching 45 deg, against the "
                                "same fit of the exact pixel-averaged profile; model error: its sub-pixel quadrature"),
            claim("eq9", "pinhole falloff for the luminance towards the hole: cos^3 as printed", measured=n.value,
                  stderr=n.stderr, predicted=n_exact, unit="exponent n", model_error=quadrature,
                  printed_value=law_exponent(3, s_i_mm, u, v),
                  as_printed="E_I = pi d^2 L(phi) cos^3(phi) / (4 S_I^2), with L(phi) = L_O cos(phi) for a "
                             "diffuse emitter",
                  correct="E_I = pi d^2 L(phi) cos^4(phi) / (4 S_I^2); a Lambertian surface has constant "
                          "luminance L(phi) = L_O (errata E3)",
                  evidence_note="a Lambertian wall has the same luminance in every direction (Mitsuba's area emitter), "
                           "and the falloff is cos^4, not cos^3")]
    return Outcome(rows, figures)
