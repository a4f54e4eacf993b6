"""
The validation experiments: every claim of the notes against a render
=====================================================================

Each experiment builds scenes with the contract's keys, asks
:mod:`imageform.optics` for the prediction (and the printed form), measures
the render with :mod:`imageform.measure` and returns :class:`~.checks.Check`
rows. Bounds are ``K * SE + model error``; each experiment states its model
error (pixel size, the source's own image, the finite aperture).

Spot sizes are second-moment diameters (``measure.second_moment_diameter``),
the uniform-disk equivalent: the blur circle of geometric optics is a
uniformly lit disk, and the finite source adds its own geometric image ``a``
in quadrature (second moments of convolved distributions add), so the
prediction is ``sqrt(C^2 + a^2)``.
"""

from __future__ import annotations

import math

import numpy as np

from ..optics import compound, depth_of_field, illuminance, imaging_3d, pinhole, thin_lens, tilted_planes
from .checks import judge
from .harness import FIGURE_DATA, Settings, measure_spot, point_source, render_batches, spot_films, wall_films, world  # noqa: E501

__all__ = ["EXPERIMENTS", "run_all"]

MM = 1e-3


def _camera(kind, film_w=8.0, film_h=8.0, pixels=(64, 64), **params):
    return {"type": kind, **params, "film": {"width": film_w, "height": film_h, "pixels": list(pixels)}}


def _oblique_source_image(radius, image_distance, distance, field_angle):
    """Uniform-disk-equivalent (second-moment) diameter of a source disk's image: the quadratic mean of
    the ellipse axes of :func:`imaging_3d.disk_image_axes` (``distance`` is along the line of sight)."""
    tangential, radial = imaging_3d.disk_image_axes(radius, image_distance, distance * math.cos(field_angle),
                                                    field_angle)
    return math.sqrt((tangential**2 + radial**2) / 2)


def _obliquity_centroid_error(blur, field_angle, aperture, image_distance):
    """Bound on the centroid shift of a defocused off-axis spot: the film weight cos(th_x)cos(th_y)/r^2
    varies across the aperture by about 4 tan(phi) D / (2 S_I) (relative), a linear gradient g over the blur
    disk of radius C/2 moves its centroid by g C / 8."""
    gradient = 4 * math.tan(abs(field_angle)) * aperture / (2 * image_distance)
    return gradient * blur / 8


def _exact_film_pixels(luminance, aperture, image_distance, u, v, sub=4):
    """Exact illuminance (view factor of the aperture) of each pixel, averaged over its area by a
    ``sub x sub`` midpoint rule (u, v in mm; H x W)."""
    du, dv = abs(u[1] - u[0]) if len(u) > 1 else 0.0, abs(v[1] - v[0]) if len(v) > 1 else 0.0
    offsets = (np.arange(sub) + 0.5) / sub - 0.5
    uu = (np.asarray(u)[:, None] + offsets[None, :] * du).ravel()
    vv = (np.asarray(v)[:, None] + offsets[None, :] * dv).ravel()
    r = np.hypot(uu[None, :], vv[:, None]) * MM
    values = illuminance.film_illuminance_exact(luminance, aperture, image_distance, r)
    return values.reshape(len(v), sub, len(u), sub).mean(axis=(1, 3))


def _exact_film_average(luminance, aperture, image_distance, u, v, sub=4):
    """Exact illuminance averaged over all the pixels' areas (see :func:`_exact_film_pixels`)."""
    return float(np.mean(_exact_film_pixels(luminance, aperture, image_distance, u, v, sub)))


def _exact_falloff_exponent(luminance, aperture, image_distance_mm, u, v):
    """cos^n exponent of the exact, pixel-averaged profile fitted like the renders, and its quadrature error
    (8 x 8 against 4 x 4 sub-pixels), which is the stated model error of the falloff checks."""
    from .. import measure  # noqa: PLC0415

    fits = []
    for sub in (4, 8):
        exact = _exact_film_pixels(luminance, aperture, image_distance_mm * MM, u, v, sub)
        fits.append(measure.falloff_exponent(np.stack([exact, exact]), u, v, image_distance_mm).value)
    return fits[1], abs(fits[1] - fits[0]), _exact_film_pixels(luminance, aperture, image_distance_mm * MM, u, v, 8)


def _law_exponent(power, image_distance_mm, u, v, sub=8):
    """The cos^n exponent that the film's pixel averaging makes of an exact cos^power law (fitted like the
    renders): what a printed cos^4 or cos^3 law predicts for the measured exponent."""
    from .. import measure  # noqa: PLC0415

    du, dv = abs(u[1] - u[0]), abs(v[1] - v[0])
    offsets = (np.arange(sub) + 0.5) / sub - 0.5
    uu = (np.asarray(u)[:, None] + offsets[None, :] * du).ravel()
    vv = (np.asarray(v)[:, None] + offsets[None, :] * dv).ravel()
    phi = np.arctan(np.hypot(uu[None, :], vv[:, None]) / image_distance_mm)
    law = (np.cos(phi) ** power).reshape(len(v), sub, len(u), sub).mean(axis=(1, 3))
    return measure.falloff_exponent(np.stack([law, law]), u, v, image_distance_mm).value


def _float32_film(value, spp):
    """Systematic rounding of Mitsuba's float32 film sums: ``spp`` near-equal values per pixel can
    accumulate up to ``spp * 2^-24 / 2`` relative error in the same direction (stated model error)."""
    return abs(value) * spp * 2.0**-24 / 2


def _spot_model_error(pitch, diameter=None):
    """Stated bound on a second-moment diameter from pixel sampling.

    After removing the box pixel's ``pitch^2/12`` the variance along each axis is still off by up to
    ``0.05 pitch^2``, depending on where a sharp-edged spot's rim falls within the pixels (synthetic
    box-filtered disks of 3.6-24 pixels at random sub-pixel positions: at most 0.040 pitch^2);
    ``D^2 = 8 (var_u + var_v)`` then moves by up to ``0.8 pitch^2``, i.e. ``D`` by ``0.4 pitch^2 / D``.
    Plus 5 % of a pixel for the centring of the window.
    """
    bound = 0.05 * pitch
    if diameter:
        bound += 0.4 * pitch**2 / diameter
    return bound


def _falloff_series(label, films, u, v, image_distance_mm, exact):
    """Relative illuminance against field angle (batch means and SE in rings) for the falloff figure."""
    uu, vv = np.meshgrid(u, v)
    phi = np.degrees(np.arctan(np.hypot(uu, vv) / image_distance_mm))
    bins = np.linspace(0, phi.max() + 1e-9, 13)
    index = np.digitize(phi, bins) - 1
    centre = films[:, index == 0].mean(axis=1)
    angles, means, errors, exact_rel = [], [], [], []
    for k in range(len(bins) - 1):
        sel = index == k
        if not sel.any():
            continue
        per_batch = films[:, sel].mean(axis=1) / centre
        angles.append(float(phi[sel].mean()))
        means.append(float(per_batch.mean()))
        errors.append(float(per_batch.std(ddof=1) / np.sqrt(len(per_batch))))
        exact_rel.append(float(exact[sel].mean() / exact[index == 0].mean()))
    FIGURE_DATA.setdefault("falloff", {})[label] = {"angle_deg": angles, "relative": means, "stderr": errors,
                                                    "exact": exact_rel}


# ------------------------------------------------------------------------------------------------ pinhole
def pinhole_spots(s: Settings):
    """Eqs. (1)-(5), (8) and the off-axis blur: point sources through a 0.5 mm pinhole."""
    d, s_i, s_o = 0.5, 50.0, 200.0
    radius = 0.05
    camera = {"type": "pinhole", "aperture_diameter": d, "image_distance": s_i, "film": {"width": 1, "height": 1,
                                                                                       "pixels": [1, 1]}}
    blur = float(pinhole.blur_circle_diameter(d * MM, s_o * MM, s_i * MM)) / MM
    a = 2 * radius * s_i / s_o                       # the source's own geometric image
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
    model_err = _spot_model_error(on.pitch, on.diameter.value)
    expected = math.hypot(blur, a)
    rows.append(judge("eq5", "pinhole blur circle d_b = d(1-M)", measured=on.diameter.value,
                      stderr=on.diameter.stderr, predicted=expected, unit="mm", model_error=model_err,
                      as_printed="d_b = d (S_O + S_I)/S_O = d (1 - M)",
                      evidence=f"second-moment diameter of an on-axis source (its own image {a:.4f} mm added "
                               "in quadrature)"))
    # eq. (3): the chief ray lands at R_I = -R_O S_I / S_O; upright readout shows |M| X. The flux centroid of
    # the blur spot sits slightly inwards of it (pinhole.off_axis_spot_centroid_shift: 1/r^2 and obliquity)
    chief = float(-pinhole.image_radius(x_off * MM, s_o * MM, s_i * MM)) / MM
    u_pred = chief + float(pinhole.off_axis_spot_centroid_shift(d * MM, s_o * MM, s_i * MM, phi)) / MM
    for eq, title in (("eq1", "ray slope r' = -R_O/S_O (chief ray through the pinhole)"),
                      ("eq2", "ray r(z) = -(R_O/S_O) z passes through the pinhole"),
                      ("eq3", "image radius R_I = -R_O S_I/S_O")):
        rows.append(judge(eq, title, measured=off.centroid_u.value, stderr=off.centroid_u.stderr, predicted=u_pred,
                          unit="mm", model_error=0.01 * off.pitch,
                          as_printed={"eq1": "r' = -R_O/S_O", "eq2": "r = -(R_O/S_O) z",
                                      "eq3": "R_I = -(R_O/S_O) S_I"}[eq],
                          evidence="centroid of an off-axis source 30 deg off axis (upright readout: -R_I), "
                                   f"{(u_pred - chief) * 1e3:.3f} um inwards of the chief ray by the irradiance "
                                   "gradient across the spot (pinhole.off_axis_spot_centroid_shift)"))
    rows.append(judge("eq4", "pinhole magnification M = -S_I/S_O",
                      measured=-(off.centroid_u.value - (u_pred - chief)) / x_off,
                      stderr=off.centroid_u.stderr / x_off, predicted=m, unit="", model_error=0.01 * off.pitch / x_off,
                      as_printed="M = R_I/R_O = -S_I/S_O",
                      evidence="(centroid - its computed offset) / object radius; the upright readout is the film "
                               "rotated by 180 deg"))
    # off-axis blur: a circle on the film, not the printed ellipse. Second moments add: the blur circle C and
    # the source disk's own (slightly elliptical, imaging_3d.disk_image_axes) chief-ray image
    tangential, radial = imaging_3d.disk_image_axes(radius, s_i, s_o, phi)
    circle = math.sqrt((blur**2 + tangential**2) / (blur**2 + radial**2))
    ratio = off.minor.value / off.major.value
    ratio_se = ratio * math.hypot(off.minor.stderr / off.minor.value, off.major.stderr / off.major.value)
    # pixel sampling moves each axis's variance by <= 0.05 pitch^2 (see _spot_model_error)
    ratio_bound = 0.05 * off.pitch**2 / (blur**2 / 16)
    rows.append(judge("offaxis_blur_shape", "off-axis pinhole blur: minor/major axis ratio (30 deg)",
                      measured=ratio, stderr=ratio_se, predicted=circle, unit="", model_error=ratio_bound,
                      printed_value=math.cos(phi) * circle,
                      as_printed="blur ellipse with major axis d(1-M), minor axis d(1-M) cos(theta)",
                      correct="a circle of diameter d(1-M) on a film parallel to the pinhole (errata E2)",
                      evidence="equivalent-ellipse axes of the spot of a source 30 deg off axis "
                               f"(major {off.major.value:.4f} mm, minor {off.minor.value:.4f} mm); the prediction "
                               "includes the source disk's own oblique image; model error: pixel sampling"))
    # eq. (8): flux through the hole from an off-axis source (its disk faces the hole: intensity L A)
    flux_ratio = off.flux.value / on.flux.value
    flux_se = flux_ratio * math.hypot(off.flux.stderr / off.flux.value, on.flux.stderr / on.flux.value)
    predicted = float(pinhole.pinhole_solid_angle(d * MM, s_o * MM, phi) / pinhole.pinhole_solid_angle(d * MM,
                                                                                                        s_o * MM))
    rows.append(judge("eq8", "solid angle of the pinhole off axis: pi d^2 cos^3(phi) / (4 S_O^2)",
                      measured=flux_ratio, stderr=flux_se, predicted=predicted, unit="", model_error=2e-3,
                      as_printed="Omega_P = pi d^2 cos(phi) / (4 (S_O / cos(phi))^2)",
                      evidence="film flux of a source 30 deg off axis over that of an on-axis source, both "
                               "facing the hole (model error: the hole's finite size, (d/S_O)^2 terms)"))
    return rows


def pinhole_blur_slow(s: Settings):
    """Prose: a pinhole's blur changes slowly with film distance (eq. 5 vs the lens's eq. 17)."""
    d, s_o, radius = 0.5, 300.0, 0.05
    sizes = {}
    for k, s_i in enumerate((40.0, 60.0)):
        camera = {"type": "pinhole", "aperture_diameter": d, "image_distance": s_i,
                  "film": {"width": 1, "height": 1, "pixels": [1, 1]}}
        blur = float(pinhole.blur_circle_diameter(d * MM, s_o * MM, s_i * MM)) / MM
        films, u, v, _ = spot_films(s, camera, point_source(0, 0, s_o, radius), (0, 0), 1.6 * blur, 64, 64,
                                    salt=10 + k)
        sizes[s_i] = (measure_spot(films, u, v), blur, 2 * radius * s_i / s_o)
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
        a = 2 * radius * 50.0 / depth
        series["object_distance_mm"].append(depth)
        series["measured_mm"].append(math.sqrt(max(sp.diameter.value**2 - a**2, 0.0)))
        series["stderr_mm"].append(sp.diameter.stderr)
        series["source_image_mm"].append(a)
    FIGURE_DATA["pinhole_blur"] = series | {"pinhole_diameter_mm": d, "image_distance_mm": 50.0}
    return [judge("pinhole_blur_slow", "pinhole blur changes slowly with film distance (d_b slope)",
                  measured=slope, stderr=slope_se, predicted=predicted, unit="mm/mm",
                  model_error=2 * _spot_model_error(m40.pitch, m40.diameter.value) / 20.0,
                  as_printed="the image blur does not change greatly as the image plane is moved",
                  evidence=f"blur at S_I = 40 and 60 mm; slope d/S_O = {d / s_o:.5f}, against {lens_rate:.4f} "
                           "for a lens of the same diameter")]


def pinhole_illuminance(s: Settings):
    """Eqs. (6)-(7): on-axis illuminance behind a pinhole, small-hole form against the exact one."""
    rows = []
    lum = 100.0
    for label, d, s_i in (("eq7", 10.0, 25.0), ("eq6", 1.0, 25.0)):
        camera = _camera("pinhole", 0.2, 0.2, (4, 4), aperture_diameter=d, image_distance=s_i)
        films, u, v, _ = wall_films(s, camera, lum, 500.0, 4000.0, spp=256, salt=20 + int(d))
        from .. import measure  # noqa: PLC0415

        value = measure.region_mean(films, np.ones(films.shape[1:], bool))
        exact = _exact_film_average(lum, d * MM, s_i * MM, u, v)
        # the small-hole law at each film point (eq. 10's cos^4 carries eq. 7 to the pixels off the axis)
        paraxial = exact * float(pinhole.illuminance_on_axis(lum, d * MM, s_i * MM)) / float(
            illuminance.film_illuminance_exact(lum, d * MM, s_i * MM))
        if label == "eq7":
            rows.append(judge("eq7", f"pinhole on-axis illuminance pi d^2 L / (4 S_I^2), d = {d:g} mm",
                              measured=value.value, stderr=value.stderr, predicted=exact, unit="lux",
                              printed_value=paraxial, approximation=True,
                              model_error=_float32_film(exact, 256 * s.spp_scale),
                              as_printed="E_I = pi d^2 L_O / (4 S_I^2)",
                              correct="E_I = pi L sin^2(alpha) (view factor of the hole)",
                              evidence=f"uniform wall, central 0.2 x 0.2 mm of the film; (d/2S_I)^2 = "
                                       f"{(d / 2 / s_i) ** 2:.3f}"))
        else:
            for eq, text in (("eq6a", "A_I = pi d^2 (S_O + S_I)^2 / (4 S_O^2)"),
                             ("eq6b", "A_O = pi d^2 (S_O + S_I)^2 / (4 S_I^2)"),
                             ("eq6c", "Omega_P = pi d^2 / (4 S_O^2)")):
                rows.append(judge(eq, f"pinhole flux bookkeeping {text.split(' =')[0]} (through eq. 7)",
                                  measured=value.value, stderr=value.stderr, predicted=paraxial, unit="lux",
                                  model_error=abs(exact - paraxial) * 1.01 + _float32_film(exact, 256 * s.spp_scale),
                                  as_printed=text,
                                  evidence=f"E_I = L A_O Omega_P / A_I with d = {d:g} mm (paraxial error "
                                           f"{abs(exact / paraxial - 1):.1e}, in the bound)"))
    return rows


def pinhole_falloff(s: Settings):
    """Eqs. (9)-(10): the off-axis falloff behind a small pinhole: fitted exponent n of cos^n."""
    from .. import measure  # noqa: PLC0415

    d, s_i = 0.2, 20.0
    camera = _camera("pinhole", 40.0, 40.0, (32, 32), aperture_diameter=d, image_distance=s_i)
    films, u, v, _ = wall_films(s, camera, 100.0, 300.0, 4000.0, spp=64, salt=30)
    n = measure.falloff_exponent(films, u, v, s_i)
    # the exact view factor of the hole differs from cos^4 by (d/2S_I)^2 terms: fit the exact law, averaged over
    # each pixel as the film measures it, the same way
    n_exact, quadrature, exact = _exact_falloff_exponent(100.0, d * MM, s_i, u, v)
    s_i_mm = s_i
    _falloff_series("pinhole d = 0.2 mm", films, u, v, s_i, exact)
    rows = [judge("eq10", "pinhole falloff of a Lambertian object: cos^4", measured=n.value, stderr=n.stderr,
                  predicted=n_exact, unit="exponent n", model_error=quadrature,
                  printed_value=_law_exponent(4, s_i_mm, u, v), approximation=True,
                  as_printed="E_I = pi d^2 L_O cos^4(phi) / (4 S_I^2)",
                  evidence="exponent of cos^n fitted to every pixel of a film reaching 45 deg, against the same fit "
                           "of the exact pixel-averaged profile; model error: its sub-pixel quadrature"),
            judge("eq9", "pinhole falloff for the luminance towards the hole: cos^3 as printed", measured=n.value,
                  stderr=n.stderr, predicted=n_exact, unit="exponent n", model_error=quadrature,
                  printed_value=_law_exponent(3, s_i_mm, u, v),
                  as_printed="E_I = pi d^2 L(phi) cos^3(phi) / (4 S_I^2), with L(phi) = L_O cos(phi) for a "
                             "diffuse emitter",
                  correct="E_I = pi d^2 L(phi) cos^4(phi) / (4 S_I^2); a Lambertian surface has constant "
                          "luminance L(phi) = L_O (errata E3)",
                  evidence="a Lambertian wall has the same luminance in every direction (Mitsuba's area emitter), "
                           "and the falloff is cos^4, not cos^3")]
    return rows


# ------------------------------------------------------------------------------------------------ thin lens
def lens_focal_plane(s: Settings):
    """Eqs. (11)-(13), Example 1: parallel rays at angle phi meet the focal plane at f tan(phi)."""
    f, f_no, phi = 50.0, 2.8, math.radians(10)
    z = 100000.0
    radius = 50.0
    camera = {"type": "thin_lens", "focal_length": f, "f_number": f_no, "image_distance": f,
              "film": {"width": 1, "height": 1, "pixels": [1, 1]}}
    r_pred = float(thin_lens.focal_plane_radius(f * MM, phi)) / MM
    point_image = float(thin_lens.image_distance(f * MM, z * MM))
    blur = float(depth_of_field.blur_circle_diameter(f / f_no * MM, f * MM, point_image)) / MM
    a = _oblique_source_image(radius, f, z / math.cos(phi), phi)
    window = max(4 * math.hypot(blur, a), 0.08)
    films, u, v, _ = spot_films(s, camera, point_source(z * math.tan(phi), 0, z, radius), (r_pred, 0), window, 64,
                                64, salt=40)
    spot = measure_spot(films, u, v)
    centroid_error = _obliquity_centroid_error(blur, phi, f / f_no, f) + 0.01 * spot.pitch
    rows = [judge("example1", "Example 1: parallel rays at 10 deg meet the focal plane at f tan(phi)",
                  measured=spot.centroid_u.value, stderr=spot.centroid_u.stderr, predicted=r_pred, unit="mm",
                  model_error=centroid_error, as_printed="r = f tan(phi_O)",
                  evidence="centroid of a source at 100 m, 10 deg off axis, film in the focal plane (model error: "
                           "the obliquity weighting across the small residual blur shifts the centroid)")]
    for eq, text in (("eq11", "Delta r' = -r / f"), ("eq12", "r_O(z) = A_O + B_O z, r_I(z) = A_I + B_I z"),
                     ("eq13", "A_I = A_O, B_I = B_O - A_O / f")):
        rows.append(judge(eq, f"thin-lens ray bending {text}: the bundle converges to a point",
                          measured=spot.diameter.value, stderr=spot.diameter.stderr, predicted=math.hypot(blur, a),
                          unit="mm", model_error=_spot_model_error(spot.pitch, spot.diameter.value), as_printed=text,
                          evidence="second-moment diameter of the spot of a distant source 10 deg off axis "
                                   f"(defocus of 100 m against infinity: {blur * 1e3:.1f} um; the source's own "
                                   f"oblique image {a * 1e3:.1f} um)"))
    return rows


def lens_magnification(s: Settings):
    """Eqs. (4), (14), (15), Example 2: image position and the lens equation (through-focus)."""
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
    rows = [judge("eq14", "thin-lens magnification M = f/(S_O - f) as printed", measured=m_meas, stderr=m_se,
                  predicted=m, unit="", model_error=0.01 * spot.pitch / x,
                  printed_value=float(thin_lens.magnification_as_printed(f * MM, s_o * MM)),
                  as_printed="M = R_I/R_O = f/(S_O - f) = (S_I - f)/f",
                  correct="M = f/(f - S_O) = (f - S_I)/f = -S_I/S_O (errata E4)",
                  evidence="as-formed readout (the film as it lies): a source 3 mm right of the axis at 100 mm "
                           "images 1 mm left of it")]
    rows.append(judge("example2", "Example 2: 25 mm lens, object at 100 mm: M = -0.33", measured=m_meas,
                      stderr=m_se, predicted=m, unit="", model_error=0.01 * spot.pitch / x,
                      printed_value=-0.33, printed_rounding=0.005, as_printed="S_I = 33.3 mm, M = -0.33",
                      evidence="the notes print M to two digits (agreement within half a unit of the last digit)"))
    # through-focus: blur at film distances around S_I; the V's apex is the lens-equation image distance
    d = f / f_no
    offsets = (-0.6, -0.3, 0.3, 0.6)
    diam, diam_se, diam_bound = [], [], []
    for k, delta in enumerate(offsets):
        cam = {**camera, "image_distance": s_i + delta, "film": {**camera["film"], "readout": "upright"}}
        blur = d * abs(delta) / s_i
        films, u, v, _ = spot_films(s, cam, point_source(0, 0, s_o, radius), (0, 0), 1.8 * blur + 0.05, 64, 64,
                                    salt=60 + k)
        sp = measure_spot(films, u, v)
        diam.append(sp.diameter.value)
        diam_se.append(sp.diameter.stderr)
        diam_bound.append(_spot_model_error(sp.pitch, sp.diameter.value))
    # C = D |s - S_I'| / S_I' on each arm: the blur, source image removed in quadrature, is linear in s
    a_at = [2 * radius * (s_i + o) / s_o for o in offsets]
    c = [math.sqrt(max(dm**2 - aa**2, 0.0)) for dm, aa in zip(diam, a_at)]
    slope_left = (c[0] - c[1]) / (offsets[1] - offsets[0])
    apex_left = s_i + offsets[1] + c[1] / slope_left
    slope_right = (c[3] - c[2]) / (offsets[3] - offsets[2])
    apex_right = s_i + offsets[2] - c[2] / slope_right
    apex = 0.5 * (apex_left + apex_right)
    apex_se = 0.5 * math.hypot(*[diam_se[i] / slope_left for i in (0, 1)], *[diam_se[i] / slope_right for i in (2, 3)])
    # each arm's apex moves by (its diameters' pixel-sampling bounds) / slope; the two arms are averaged
    apex_bound = 0.5 * (sum(diam_bound[i] for i in (0, 1)) * 2 / abs(slope_left)
                        + sum(diam_bound[i] for i in (2, 3)) * 2 / abs(slope_right))
    rows.append(judge("eq15", "lens equation 1/f = 1/S_O + 1/S_I (through-focus apex)", measured=apex,
                      stderr=apex_se, predicted=s_i, unit="mm", model_error=apex_bound,
                      as_printed="1/f = 1/S_O + 1/S_I",
                      evidence="blur diameters at S_I +- 0.3 and +- 0.6 mm; the two arms of C(s) meet at the image "
                               "distance (model error: the spots' pixel-sampling bounds over the arms' slopes)"))
    return rows


def lens_defocus(s: Settings):
    """Eqs. (17)-(19), Example 3: defocus blur and the depth of field at the notes' numbers."""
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
        a = 2 * radius * s_i / depth
        window = max(1.8 * math.hypot(expected_c, a), 0.045)
        films, u, v, _ = spot_films(s, camera, point_source(0, 0, depth, radius), (0, 0), window, 64, 128,
                                    salt=70 + k)
        sp = measure_spot(films, u, v)
        results[label] = (sp, expected_c, a)
    FIGURE_DATA["depth_of_field"] = {
        "focal_length_mm": f, "f_number": f_no, "focus_mm": s_o, "blur_limit_mm": c_allow,
        "exact_limits_mm": [near, far], "approximate_limits_mm": [a_near, a_far],
        "points": [{"depth_mm": depth, "measured_mm": math.sqrt(max(results[k][0].diameter.value**2
                                                                     - results[k][2]**2, 0.0)),
                    "stderr_mm": results[k][0].diameter.stderr}
                   for k, depth in (("near", near), ("far", far), ("approx_near", a_near), ("approx_far", a_far),
                                    ("near400", 400.0))]}
    # eq. (17): blur of a point at 400 mm
    sp, expected_c, a = results["near400"]
    point_image = float(thin_lens.image_distance(f * MM, 0.4)) / MM
    # the printed sign assignment, S_I = S_I'(1 + C/D) for the near object, gives C = D (S_I/S_I' - 1) < 0
    printed_c = d * (s_i / point_image - 1) * expected_c / float(
        depth_of_field.blur_circle_diameter(d * MM, s_i * MM, point_image * MM) / MM)
    c_meas = math.sqrt(max(sp.diameter.value**2 - a**2, 0))
    rows.append(judge("eq17", "defocus blur C of a point at 400 mm (lens focused at 550 mm), rms diameter",
                      measured=c_meas,
                      stderr=sp.diameter.stderr, predicted=expected_c, unit="mm",
                      model_error=_spot_model_error(sp.pitch, sp.diameter.value), printed_value=printed_c,
                      as_printed="S_I = S_I'(1 +- C/D), + for the object too close",
                      correct="S_I = S_I'(1 -+ C/D), upper sign for the object too close (errata E5)",
                      evidence="second-moment blur (source image removed in quadrature) against the rms diameter "
                               "of the cos^4-weighted blur circle (depth_of_field.blur_spot_rms_diameter); the "
                               "printed sign makes C negative for a near object"))
    # Example 3 / eqs. (18)-(19): blur at the exact limits is C; at the first-order limits it is not quite
    for label, printed_pos, exact_pos, side in (("near", a_near, near, -1), ("far", a_far, far, 1)):
        sp, expected_c, a = results[label]
        c_meas = math.sqrt(max(sp.diameter.value**2 - a**2, 0))
        rows.append(judge(f"eq19a_{label}", f"exact depth-of-field {label} limit {exact_pos:.3f} mm: blur C = 20 um "
                          "(rms diameter)", measured=c_meas, stderr=sp.diameter.stderr, predicted=expected_c,
                          unit="mm",
                          model_error=_spot_model_error(sp.pitch, sp.diameter.value),
                          printed_value=float(depth_of_field.depth_of_field_limit_as_printed(
                              f * MM, d * MM, s_o * MM, c_allow * MM, side)) / MM,
                          as_printed="1/S_O' = (1/(S_O M_0)) [1 - (1 - 1/(1 +- C/D))]",
                          correct="1/S_O' = (1/S_O)(1 -+ C/(D M_0)) (errata E7)",
                          evidence="a point source at the corrected limit has blur C; the printed form gives "
                                   "S_O' < 0 (printed_value, mm), no point in front of the lens"))
        sp_a, expected_a, aa = results[f"approx_{label}"]
        c_a = math.sqrt(max(sp_a.diameter.value**2 - aa**2, 0))
        # measured half-width: blur is linear in depth near the limit, so Delta = Delta_approx * C / C(approx),
        # in rms diameters (the cos^4 weighting is the same to 1e-5 at both positions)
        delta_approx = abs(printed_pos - s_o)
        delta_meas = delta_approx * expected_c / c_a
        delta_se = delta_meas * sp_a.diameter.stderr / c_a
        exact_delta = abs(exact_pos - s_o)
        rows.append(judge(f"eq18a_{label}", f"first-order depth of field S_O -+ Delta S_O ({label} side)",
                          measured=delta_meas, stderr=delta_se, predicted=exact_delta, unit="mm",
                          model_error=exact_delta * _spot_model_error(sp_a.pitch, sp_a.diameter.value) / c_allow + 0.002 * exact_delta,
                          printed_value=delta_approx, approximation=True,
                          as_printed="S_O,min,max = S_O -+ Delta S_O with Delta S_O = Delta S_I / M^2 (corrected 18b)",
                          evidence=f"blur {c_a * 1e3:.2f} um measured at the first-order limit {printed_pos:.3f} mm; "
                                   "linear interpolation to 20 um (model error: 0.2 % for the curvature of C(S_O))"))
        if label == "near":
            rows.append(judge("eq19b", "M_0 = -S_I/S_O, the magnification at perfect focus, in eq. (19a)",
                              measured=c_meas, stderr=sp.diameter.stderr, predicted=expected_c, unit="mm",
                              model_error=_spot_model_error(sp.pitch, sp.diameter.value), as_printed="M_0 = -S_I / S_O",
                              evidence="the corrected eq. (19a), built with this M_0, puts the 20 um blur where the "
                                       "render has it"))
            rows.append(judge("eq18b", "Delta S_O = -Delta S_I / M as printed (near side half-width)",
                              measured=delta_meas, stderr=delta_se, predicted=exact_delta, unit="mm",
                              model_error=exact_delta * _spot_model_error(sp_a.pitch, sp_a.diameter.value) / c_allow + 0.002 * exact_delta,
                              printed_value=half_printed, as_printed="Delta S_O = -Delta S_I / M",
                              correct="Delta S_O = Delta S_I / M^2 = S_O C/(D |M|) (errata E6)",
                              evidence="the printed half-width is |M| = 0.1 times the measured one"))
            rows.append(judge("example3", "Example 3: depth of field 550 +- 6.2 mm (near half-width)",
                              measured=delta_meas, stderr=delta_se, predicted=exact_delta, unit="mm",
                              model_error=exact_delta * _spot_model_error(sp_a.pitch, sp_a.diameter.value) / c_allow + 0.002 * exact_delta,
                              printed_value=6.2, approximation=True, as_printed="S_O' = 550 +- 6.2 mm",
                              evidence="exact limits 543.908 and 556.230 mm: the band is not symmetric"))
    return rows


def dof_through_depth(s: Settings):
    """Example 3's depth of field from a through-depth series of point sources (a second method for eq. 19)."""
    from .. import measure  # noqa: PLC0415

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
        a = 2 * radius * s_i / depth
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
    # C(S_O) = D S_I |1/S_O' - 1/S_O|: over a 3 mm chord its curvature 2 D S_I / S^3 moves the crossing by
    # C'' h^2 / 8 / C' = 4 um here; 5 um stated
    interpolation = 0.005
    return [judge("dof_band", "Example 3 depth-of-field band from a through-depth series (width)",
                  measured=m_far - m_near, stderr=math.sqrt(2) * se, predicted=far - near, unit="mm",
                  model_error=2 * interpolation + 2 * _spot_model_error(1 / 64 * 0.045, target) / slope,
                  printed_value=12.4, approximation=True, printed_rounding=0.05,
                  as_printed="550 +- 6.2 mm: a 12.4 mm band",
                  evidence=f"blur of point sources at {', '.join(f'{x:g}' for x in depths)} mm; crossings of the "
                           f"20 um (rms {target * 1e3:.2f} um) level at {m_near:.2f} and {m_far:.2f} mm "
                           f"(exact {near:.3f}, {far:.3f})")]


def lens_edge_blur(s: Settings):
    """Eq. (17) by a second method: the blur fitted to a defocused slanted edge (an extended object)."""
    from .. import measure  # noqa: PLC0415

    f, f_no, focus, depth = 50.0, 2.8, 550.0, 400.0
    d = f / f_no
    s_i = float(thin_lens.image_distance(f * MM, focus * MM)) / MM
    point_image = float(thin_lens.image_distance(f * MM, depth * MM)) / MM
    c = float(depth_of_field.blur_circle_diameter(d * MM, s_i * MM, point_image * MM)) / MM
    c_rms = float(depth_of_field.blur_spot_rms_diameter(d * MM, s_i * MM, point_image * MM)) / MM
    angle = 5.0
    scene = {"render": {"integrator": "path"},
             "camera": {"type": "thin_lens", "focal_length": f, "f_number": f_no, "focus_distance": focus,
                        "film": {"width": 2.0, "height": 2.0, "pixels": [160, 160]}},
             "objects": [{"type": "plane", "center": [0, 0, depth], "size": [60, 60],
                          "pattern": {"type": "slanted_edge", "angle": angle, "low": 10, "high": 100},
                          "emissive": True}]}
    films, u, v, _ = render_batches(s, scene, 64, "path", salt=200)
    values = [measure.edge_blur_diameter(film, u, v, math.radians(angle)) for film in films]
    m = measure.combine_batches(values)
    pitch = abs(u[1] - u[0])
    return [judge("eq17_edge", "defocus blur C from a slanted edge at 400 mm (lens focused at 550 mm)",
                  measured=m.value, stderr=m.stderr, predicted=c, unit="mm",
                  model_error=abs(c - c_rms) + 0.05 * pitch, printed_value=-c,
                  as_printed="S_I = S_I'(1 +- C/D), + for the object too close",
                  correct="S_I = S_I'(1 -+ C/D) (errata E5)",
                  evidence="blur-disk diameter fitted to the edge spread function of a 5 deg slanted edge (exact "
                           "geometry) - a second method beside the point source of eq17; model error: the cos^4 "
                           f"weighting of the blur (C - C_rms = {(c - c_rms) * 1e3:.2f} um) and 5 % of a pixel")]


def lens_illuminance(s: Settings):
    """Eqs. (16), (27), (28), Examples 5-6: on-axis film illuminance through a thin lens."""
    from .. import measure  # noqa: PLC0415

    rows = []
    lum = 100.0
    f = 50.0
    values = {}
    for k, f_no in enumerate((1.4, 2.8, 8.0)):
        camera = _camera("thin_lens", 0.2, 0.2, (4, 4), focal_length=f, f_number=f_no, focus_distance=1000.0)
        films, u, v, scene = wall_films(s, camera, lum, 1000.0, 8000.0, spp=512, salt=80 + k)
        model = scene.camera.model
        value = measure.region_mean(films, np.ones(films.shape[1:], bool))
        exact = _exact_film_average(lum, model.aperture_diameter, model.image_distance, u, v)
        on_axis = float(illuminance.on_axis_illuminance_exact(lum, model.aperture_diameter, model.image_distance))
        # paraxial forms carried to the pixels by the exact profile (a 1e-5 correction on this 0.2 mm film)
        paraxial = float(illuminance.lens_illuminance_paraxial(lum, model.aperture_diameter,
                                                               model.image_distance)) * exact / on_axis
        m = float(thin_lens.magnification(f * MM, 1.0))
        eq28 = float(illuminance.lens_illuminance_f_number(lum, f_no, m)) * exact / on_axis
        values[f_no] = (value, exact)
        rows.append(judge(f"eq27_f{f_no:g}", f"lens on-axis illuminance pi D^2 L / (4 S_I^2) at f/{f_no:g}",
                          measured=value.value, stderr=value.stderr, predicted=exact, unit="lux",
                          printed_value=paraxial, approximation=True, model_error=_float32_film(exact, 512 * s.spp_scale),
                          as_printed="E_I = pi D^2 L_O / (4 S_I^2)", correct="E_I = pi L sin^2(alpha)",
                          evidence="uniform wall in focus at 1 m; centre 0.2 x 0.2 mm of the film"))
        rows.append(judge(f"eq28_f{f_no:g}", f"lens illuminance pi N^2 L / (4 (1-M)^2) at f/{f_no:g} (N = D/f)",
                          measured=value.value, stderr=value.stderr, predicted=exact, unit="lux",
                          printed_value=eq28, approximation=True, model_error=_float32_film(exact, 512 * s.spp_scale),
                          as_printed="E_I = pi N^2 L_O / (4 (1 - M)^2), N = D/f",
                          evidence="same render as eq27; equal to eq. (27) through S_I = f(1 - M)"))
    FIGURE_DATA["illuminance_f_number"] = {
        "f_number": list(values), "measured_lux": [values[k][0].value for k in values],
        "stderr_lux": [values[k][0].stderr for k in values], "luminance": lum, "focal_length_mm": f,
        "focus_mm": 1000.0}
    (v1, e1), (v8, e8) = values[1.4], values[8.0]
    ratio = v1.value / v8.value
    ratio_se = ratio * math.hypot(v1.stderr / v1.value, v8.stderr / v8.value)
    rows.append(judge("eq16", "F number N = D/f: illuminance scales as N^2 (f/1.4 over f/8)", measured=ratio,
                      stderr=ratio_se, predicted=e1 / e8, unit="", model_error=2 * _float32_film(e1 / e8, 512 * s.spp_scale),
                      printed_value=(thin_lens.notes_f_number(1.4) / thin_lens.notes_f_number(8.0)) ** 2,
                      approximation=True, as_printed="N = D/f (the inverse of the standard f-number f/D)",
                      evidence="ratio of on-axis illuminances; (N_1.4/N_8)^2 = (8/1.4)^2 holds to the paraxial "
                               "error of each"))
    # Example 5: pinhole 20 um vs lens, L_O = 1
    s_o = 550.0
    cam_pin = _camera("pinhole", 0.2, 0.2, (4, 4), aperture_diameter=0.02, image_distance=55.0)
    films, u, v, _ = wall_films(s, cam_pin, 1e6, s_o, 4000.0, spp=64, salt=90)
    pin = measure.region_mean(films, np.ones(films.shape[1:], bool))
    pin_exact = _exact_film_average(1.0, 20e-6, 0.055, u, v)
    rows.append(judge("example5", "Example 5: pinhole illuminance 1.04e-7 L_O (d = 20 um, S_I = 55 mm)",
                      measured=pin.value / 1e6, stderr=pin.stderr / 1e6,
                      predicted=pin_exact, unit="lux per cd/m^2",
                      printed_value=1.04e-7, printed_rounding=0.005e-7,
                      model_error=_float32_film(pin_exact, 64 * s.spp_scale),
                      as_printed="E_pinhole = pi d^2 L_O / (4 M^2 S_O^2) = 1.04e-7 L_O",
                      evidence="uniform wall of 1e6 cd/m^2; the lens half (0.083 L_O) is checked by eq27_f2.8 "
                               "(errata E13: the printed D = 19.7 mm is 17.9 mm)"))
    # Example 6: reflector under 1000 lux
    cam6 = _camera("thin_lens", 0.2, 0.2, (4, 4), focal_length=50.0, f_number=2.8, image_distance=50.0)
    films, u, v, _ = wall_films(s, cam6, None, 5000.0, 40000.0, spp=512, salt=91, reflectance=0.5,
                                light={"type": "uniform", "illuminance": 1000.0})
    e6 = measure.region_mean(films, np.ones(films.shape[1:], bool))
    exact6 = _exact_film_average(500 / math.pi, 50 / 2.8 * MM, 0.05, u, v)
    rows.append(judge("example6", "Example 6: 50 % reflector in 1000 lux at f/2.8, M = 0: 15.9 lux",
                      measured=e6.value, stderr=e6.stderr, predicted=exact6, unit="lux", printed_value=15.9,
                      approximation=True, printed_rounding=0.05, model_error=_float32_film(exact6, 512 * s.spp_scale), as_printed="E_sensor = pi L_O N^2 / 4 = 15.9 lux (with 'luminance' 500 lux)",
                      correct="L_O = rho E / pi = 159.2 cd/m^2 (the 500 lm/m^2 is the exitance, errata E14); "
                              "exactly pi L sin^2(alpha) = 15.45 lux",
                      evidence="diffuse plane of reflectance 0.5 under a uniform 1000 lux surround"))
    return rows


def lens_falloff(s: Settings):
    """Eqs. (29)-(30): the off-axis falloff through a thin lens (f/16) and its deviation at f/1.4."""
    from .. import measure  # noqa: PLC0415

    rows = []
    f = 20.0
    for k, f_no in enumerate((16.0, 1.4)):
        camera = _camera("thin_lens", 40.0, 40.0, (32, 32), focal_length=f, f_number=f_no, focus_distance=500.0)
        films, u, v, scene = wall_films(s, camera, 100.0, 500.0, 8000.0, spp=64, salt=100 + k)
        model = scene.camera.model
        n = measure.falloff_exponent(films, u, v, model.image_distance / MM)
        n_exact, quadrature, exact = _exact_falloff_exponent(100.0, model.aperture_diameter,
                                                             model.image_distance / MM, u, v)
        s_i_mm = model.image_distance / MM
        _falloff_series(f"thin lens f/{f_no:g}", films, u, v, model.image_distance / MM, exact)
        if f_no == 16.0:
            rows.append(judge("eq29b", "lens falloff of a Lambertian object: cos^4 (f/16)", measured=n.value,
                              stderr=n.stderr, predicted=n_exact, unit="exponent n", model_error=quadrature,
                              printed_value=_law_exponent(4, s_i_mm, u, v), approximation=True,
                              as_printed="E_I = pi N^2 L_O cos^4(phi) / (4 (1 - M)^2)",
                              evidence="exponent fitted to a film reaching 45 deg"))
            for eq, printed in (("eq29a", "E_I = pi N^2 L(phi) cos^3(phi) / (4 (1 - M)^2)"),
                                ("eq30a", "E_I = pi N^2 L(phi) cos^3(phi) / 4")):
                rows.append(judge(eq, f"lens falloff for the luminance towards the lens: cos^3 as printed ({eq})",
                                  measured=n.value, stderr=n.stderr, predicted=n_exact, unit="exponent n",
                                  model_error=quadrature, printed_value=_law_exponent(3, s_i_mm, u, v), as_printed=printed,
                                  correct=printed.replace("cos^3", "cos^4") + " (errata E3)",
                                  evidence="a Lambertian wall (constant luminance) falls off as cos^4"))
            rows.append(judge("eq30b", "E_I = N^2 E_O cos^4(phi) / 4 for a diffuse object (M ~ 0)",
                              measured=n.value, stderr=n.stderr, predicted=n_exact, unit="exponent n",
                              model_error=quadrature, printed_value=_law_exponent(4, s_i_mm, u, v), approximation=True,
                              as_printed="E_I = N^2 E_O cos^4(phi) / 4", evidence="same render as eq29b"))
        else:
            rows.append(judge("falloff_wide_aperture", "cos^4 at f/1.4: the exact falloff is the aperture's view "
                              "factor", measured=n.value, stderr=n.stderr, predicted=n_exact, unit="exponent n",
                              model_error=quadrature, printed_value=_law_exponent(4, s_i_mm, u, v), approximation=True,
                              as_printed="the cos^4 law of eq. (29b)",
                              evidence="fitted exponent against the exact view-factor profile, fitted the same way"))
    return rows


def skew_rays(s: Settings):
    """Prose: skew rays are focused too: an off-axis point at f/1.4 images to a point."""
    f, f_no, s_o, radius = 50.0, 1.4, 500.0, 0.01
    s_i = float(thin_lens.image_distance(f * MM, s_o * MM)) / MM
    m = abs(float(thin_lens.magnification(f * MM, s_o * MM)))
    x = s_o * math.tan(math.radians(15))
    camera = {"type": "thin_lens", "focal_length": f, "f_number": f_no, "focus_distance": s_o,
              "film": {"width": 1, "height": 1, "pixels": [1, 1]}}
    angle = math.atan(math.hypot(x, 0.5 * x) / s_o)
    a = _oblique_source_image(radius, s_i, s_o / math.cos(angle), angle)
    films, u, v, _ = spot_films(s, camera, point_source(x, x * 0.5, s_o, radius), (m * x, m * x * 0.5), 0.03, 64, 64,
                                salt=110)
    sp = measure_spot(films, u, v)
    return [judge("skew_rays_focused", "skew rays are focused: off-axis point (15 deg, f/1.4) images to a point",
                  measured=sp.diameter.value, stderr=sp.diameter.stderr, predicted=a, unit="mm",
                  model_error=_spot_model_error(sp.pitch, sp.diameter.value),
                  as_printed="all rays from the object, including skew rays, are focussed at the image point",
                  evidence="second-moment diameter equals the source's own (oblique) image: every ray through "
                           "the f/1.4 aperture meets at the image point")]


def imaging_3d_map(s: Settings):
    """Eqs. (20)-(22): the 3-D point map, with the film at the corrected and the printed image distance."""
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
        a = 2 * radius * s_i / p[2]
        films, u, v, _ = spot_films(s, camera, point_source(*p, radius), centre, 1.8 * blur + 0.04, 64, 64,
                                    salt=120 + k)
        sp = measure_spot(films, u, v)
        if label == "corrected":
            rows.append(judge("eq20", "3-D map P_I = M P_O: image position of a point at (12, 6, 400) mm",
                              measured=sp.centroid_u.value, stderr=sp.centroid_u.stderr, predicted=float(image[0]),
                              unit="mm", model_error=0.01 * sp.pitch, as_printed="P_I = (Mx, My, Mz)",
                              evidence="as-formed centroid with the film at the mapped depth z_I"))
            sharp = sp.diameter
            sharp_bound = _spot_model_error(sp.pitch, sp.diameter.value)
        else:
            defocused = sp.diameter
            printed_blur = math.hypot(blur, a)
    a_c = 2 * radius * float(image[2]) / p[2]
    rows.append(judge("eq21", "M(z) = f/(z - f) as printed: where the point is sharp", measured=sharp.value,
                      stderr=sharp.stderr, predicted=a_c, unit="mm (spot diameter)", model_error=sharp_bound,
                      printed_value=float(defocused.value),
                      as_printed="M = f/(z - f) in the frame with z < 0 in object space",
                      correct="M = f/(f + z) (errata E8)",
                      evidence=f"spot diameter with the film at the corrected z_I = {image[2]:.3f} mm (measured: "
                               f"sharp) and at the printed map's {printed_image[2]:.3f} mm (printed_value: measured "
                               f"there; geometric prediction {printed_blur:.4f} mm)"))
    rows.append(judge("eq22a", "P_I = T P_O in homogeneous coordinates (with the corrected T)",
                      measured=sharp.value, stderr=sharp.stderr, predicted=a_c, unit="mm (spot diameter)",
                      model_error=sharp_bound, as_printed="P_I = T P_O, P_O = T^-1 P_I",
                      evidence="the corrected T (imaging_3d.point_map_matrix) puts the film where the point is sharp"))
    rows.append(judge("eq22b", "homogeneous T = [[I,0],[0,0,1/f,-1]] as printed, self-inverse",
                      measured=sharp.value, stderr=sharp.stderr, predicted=a_c, unit="mm (spot diameter)",
                      model_error=sharp_bound, printed_value=float(defocused.value),
                      as_printed="T = T^-1 = [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,1/f,-1]]",
                      correct="T = [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,1/f,1]], T^-1 with -1/f (errata E8)",
                      evidence="same renders as eq21: the printed T puts the image where the point is blurred"))
    return rows


def _chief_ray_image(points_cam, film_frame):
    """Upright film coordinates (mm) where the chief rays of camera-frame points (m) meet the film
    (:func:`imaging_3d.chief_ray_intersection`)."""
    centre, e_a, e_b, normal = film_frame
    q = imaging_3d.chief_ray_intersection(np.atleast_2d(points_cam), centre, normal) - centre
    return np.stack([q @ e_a, q @ e_b], axis=-1) / MM


def _source_image_moments(centre_cam, radius_m, normal_cam, film_frame, n=200):
    """Chief-ray image of a uniform source disk (camera frame, m): its centroid (mm) and its variance along
    u (mm^2) on the film. Midpoint rule in area (n radial x 4n angular points): relative error ~ 1/n^2."""
    centre_cam = np.asarray(centre_cam, float)
    axis = np.asarray(normal_cam, float) / np.linalg.norm(normal_cam)
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(axis, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    rho = np.sqrt((np.arange(n) + 0.5) / n) * radius_m
    phi = (np.arange(4 * n) + 0.5) / (4 * n) * 2 * np.pi
    rr, pp = np.meshgrid(rho, phi)
    pts = centre_cam + (rr * np.cos(pp)).reshape(-1, 1) * e1 + (rr * np.sin(pp)).reshape(-1, 1) * e2
    img = _chief_ray_image(pts, film_frame)
    return img.mean(axis=0), float(np.var(img[:, 0]))


def scheimpflug(s: Settings):
    """Example 4, Scheimpflug, lines to lines, tilted planes not similar: point sources on a floor."""
    import imageform as imf  # noqa: PLC0415

    from scipy import ndimage  # noqa: PLC0415

    from .. import measure  # noqa: PLC0415

    f, f_no, radius = 50.0, 2.0, 3.0
    a_pt, b_pt, c_pt = np.array([0, -100, -500.0]), np.array([150, -100, -500.0]), np.array([0, -60, -900.0])
    sol = tilted_planes.scheimpflug_from_points(f * MM, a_pt * MM, b_pt * MM, c_pt * MM)
    tilt = math.degrees(sol.image_tilt)
    s_i = sol.image_distance / MM
    # sources on the floor y = -100 + 0.1 (z - 500): lines across (constant z) and a receding line (x = 0)
    depths = [800.0, 1100.0, 1500.0, 2100.0]
    sources = [(x, -100 + 0.1 * (z - 500), z) for z in depths for x in (-80.0, 0.0, 80.0)]
    rows = []
    results = {}
    for k, film_tilt in enumerate((tilt, 0.0)):
        # tilted: fine pixels (8.3 x 4.2 um) for sharp spots; untilted: coarse, its blur is large
        pixels, spp = ([1488, 2496], 1) if film_tilt else ([744, 624], 2)
        camera = {"type": "thin_lens", "focal_length": f, "f_number": f_no, "image_distance": s_i,
                  "film": {"width": 12.4, "height": 10.4, "pixels": pixels, "tilt": [film_tilt, 0]}}
        # source disks lying in the floor (a disk facing the camera would stick out of the sharp plane)
        floor_normal_world = [0.0, 0.995037, -0.0995037]
        scene = {"render": {"integrator": "ptracer"}, "camera": camera,
                 "objects": [{"type": "disk", "center": world(x, y, z), "radius": radius, "normal": floor_normal_world,
                              "luminance": 1e6} for x, y, z in sources]}
        # fine rows: the in-floor disks are seen at grazing incidence, so their images are flat
        films, u, v, _ = render_batches(s, scene, spp, "ptracer", salt=130 + k)
        frame = imf.load_scene(scene).camera.model.film_frame()
        labels, count = ndimage.label(ndimage.binary_dilation(films.mean(0) > 0, iterations=2))
        if count != len(sources):
            raise RuntimeError(f"scheimpflug: {count} spots found on the film for {len(sources)} sources")
        boxes = ndimage.find_objects(labels)
        for box in boxes:  # a spot touching the film edge would be clipped: measurements would be biased
            if box[0].start == 0 or box[1].start == 0 or box[0].stop == len(v) or box[1].stop == len(u):
                raise RuntimeError("scheimpflug: a spot touches the film edge; enlarge the film")
        mean = films.mean(0)
        label_centres = np.array([measure.centroid(np.where(labels[b] == i + 1, mean[b], 0.0), u[b[1]], v[b[0]])
                                  for i, b in enumerate(boxes)])
        spots = []
        normal_cam = np.array([0.0, 0.995037, -0.0995037])  # camera frame (x right): same as world here but x
        for x, y, z in sources:
            src_c, src_var_u = _source_image_moments(np.array([x, y, z]) * MM, radius * MM, normal_cam, frame)
            index = int(np.argmin(np.hypot(*(label_centres - src_c).T))) + 1  # the spot nearest the prediction
            box = boxes[index - 1]
            mask = labels[box] == index
            cu, cv = u[box[1]], v[box[0]]
            cents, blurs = [], []
            for film in films:
                local = np.where(mask, film[box], 0.0)
                cents.append(measure.centroid(local, cu, cv))
                var_u, _ = measure.axis_variances(local, cu, cv)
                # a uniform blur disk of diameter C adds C^2/16 to the variance along u
                blurs.append(var_u - src_var_u)
            cents = np.array(cents)
            spots.append({"source": (x, y, z), "u": measure.combine_batches(cents[:, 0]),
                          "v": measure.combine_batches(cents[:, 1]), "blur": measure.combine_batches(blurs),
                          "chief_ray": src_c})
        results[film_tilt] = (spots, abs(u[1] - u[0]))
    spots_t, pitch = results[tilt]
    spots_u, _ = results[0.0]
    FIGURE_DATA["scheimpflug"] = {
        label: [{"u": sp["u"].value, "v": sp["v"].value,
                 "blur_mm": 4 * math.sqrt(max(sp["blur"].value, 0.0))} for sp in spots]
        for label, spots in (("tilted", spots_t), ("untilted", spots_u))} | {"tilt_deg": tilt}

    worst_t = max(spots_t, key=lambda sp: abs(sp["blur"].value))
    worst_u = max(spots_u, key=lambda sp: abs(sp["blur"].value))
    blur_t, blur_u = worst_t["blur"].value, worst_u["blur"].value
    blur_se = worst_t["blur"].stderr
    # box pixels sampled at their centres: the variance of a sharp-edged spot is off by up to 0.05 pitch^2
    # depending on where its edges fall within pixels (the pitch^2/12 correction is exact only on average;
    # see _spot_model_error)
    bound = 0.05 * pitch**2
    rows.append(judge("scheimpflug", "Scheimpflug film tilt: the whole tilted floor is sharp (worst excess variance "
                      f"along u; untilted film: {blur_u:.2e} mm^2, a blur of {4 * math.sqrt(abs(blur_u)):.3f} mm)",
                      measured=blur_t, stderr=blur_se, predicted=0.0, unit="mm^2", model_error=bound,
                      as_printed="tilting the object and image planes so that both intersect the principal plane in "
                                 "the same line assures perfect focus",
                      evidence=f"{len(sources)} point sources on the floor of Example 4; film tilted by {tilt:.3f} deg "
                               "(corrected construction, errata E9-E11); excess variance var_u - var_u(source image), "
                               "the chief-ray image of each source disk (disks lying in the floor); a blur circle C "
                               "adds C^2/16; bound 0.05 pitch^2 (pixel sampling of sharp edges)",
                      untilted_excess_variance=blur_u))
    for eq, text, correct in (
            ("eq23c", "rotation R_z(-theta_z) with theta_z = atan(N.y/N.x)",
             "R_z(pi/2 - theta_z): the printed rotation puts N_O along x and y.N_O = 0 (errata E9)"),
            ("eq25e", "S_O = A.N_O / (y.N_O)", "S_O = -A.N_O / (z.N_O) (errata E10)"),
            ("eq26a", "T_O = R_x(atan(y_P/S_O)) S_z(S_O)",
             "translate after rotating about the axial point (errata E11)")):
        rows.append(judge(eq, f"Example 4 construction, {text}", measured=blur_t, stderr=blur_se, predicted=0.0,
                          unit="mm^2 (worst excess variance)", model_error=bound, printed_value=float("nan"), as_printed=text,
                          correct=correct,
                          evidence="the printed construction cannot be evaluated (a division by zero, or a frame "
                                   "off the plane); the corrected one gives the film on which the floor is sharp"))
    confirmed_parts = (
        ("eq23a", "plane normal N_O = A x B + B x C + C x A", ""),
        ("eq23b", "azimuth of the normal theta_z = atan(N.y / N.x), four-quadrant",
         " (the angle is right; eq. 23c rotates the wrong way)"),
        ("eq24a", "object plane (P - P_0) . N_O = 0", ""),
        ("eq24b", "principal plane z = 0", ""),
        ("eq25a", "hinge height y_P = A.(B x C) / (y . N_O)", " (in the frame of the corrected rotation)"),
        ("eq25b", "hinge point P_P = (0, y_P, 0)", ""),
        ("eq25c", "hinge line (P - P_P) x z = 0", ""),
        ("eq25d", "axial points S_O and S_I, S_I = f S_O/(S_O - f)", " (with S_O from the corrected eq. 25e)"))
    for eq, text, note in confirmed_parts:
        rows.append(judge(eq, f"Example 4 construction, {text}", measured=blur_t, stderr=blur_se, predicted=0.0,
                          unit="mm^2 (worst excess variance)", model_error=bound, as_printed=text,
                          evidence="a step of the construction whose film renders the whole floor sharp" + note))
    for eq, text in (("eq26b", "T_I = S_z(-S_I) R_x(atan(-y_P/S_I))"), ("eq26c", "P_I = T_I T T_O P_O")):
        off_plane = float(tilted_planes.tilted_plane_map_as_printed(f * MM, sol.hinge_height, sol.object_distance,
                                                                    sol.image_distance, 0.0, 0.0)[2]) / MM
        rows.append(judge(eq, f"Example 4 plane-to-plane map, {text}", measured=blur_t, stderr=blur_se,
                          predicted=0.0, unit="mm^2 (worst excess variance)", model_error=bound,
                          printed_value=float("nan"), as_printed=text,
                          correct="the homography image_from_world T world_from_object with the corrected T and plane "
                                  "frames (tilted_planes.tilted_plane_homography; errata E8, E11, E12)",
                          evidence=f"the printed composition maps the axial object point {off_plane:.3f} mm off the "
                                   "image plane; the corrected map agrees with the render (lines_map_to_lines, "
                                   "tilted_not_similar)"))
    rows.append(judge("example4", "Example 4: the sharp image plane of three points", measured=blur_t, stderr=blur_se,
                      predicted=0.0, unit="mm^2 (worst excess variance)", model_error=bound,
                      as_printed="sensor in the plane containing P_P and S_I",
                      evidence=f"S_O = {sol.object_distance / MM:.1f} mm, S_I = {s_i:.3f} mm, tilt {tilt:.3f} deg"))
    # lines map to lines: the receding line x = 0 and the three lines across
    centroid_error = 0.02 * pitch  # spots >= 3 pixels: sampling bias of the centroid, stated
    deviations = []
    lines = [[sp for sp in spots_t if sp["source"][0] == 0.0]] + \
        [[sp for sp in spots_t if sp["source"][2] == z] for z in depths]
    for line in lines:
        pts = np.array([[sp["u"].value, sp["v"].value] for sp in line])
        direction = pts[-1] - pts[0]
        normal = np.array([-direction[1], direction[0]]) / np.linalg.norm(direction)
        deviations.extend(np.abs((pts[1:-1] - pts[0]) @ normal))
    worst = float(max(deviations))
    err = float(max(max(sp["u"].stderr, sp["v"].stderr) for sp in spots_t))
    rows.append(judge("lines_map_to_lines", "lines map to lines on a tilted plane (5 lines of floor points)",
                      measured=worst, stderr=err, predicted=0.0, unit="mm", model_error=2 * centroid_error,
                      as_printed="object lines image into lines",
                      evidence="largest distance of an inner centroid from the line through the outer two, tilted "
                               "film; model error: centroid sampling bias, 2% of a pixel each"))
    # not similar: image spacings along the receding line, against the 3-D map and against a similarity
    column = sorted(lines[0], key=lambda sp: sp["source"][2])
    pts = np.array([[sp["u"].value, sp["v"].value] for sp in column])
    spacing = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    ratio = float(spacing[0] / spacing[-1])
    ratio_err = ratio * math.sqrt(2) * math.hypot(1 / spacing[0], 1 / spacing[-1])
    floor = np.array([[0.0, -100 + 0.1 * (z - 500), -z] for z in depths])  # notes frame: object space z < 0
    images = imaging_3d.image_point(f * MM, floor * MM)
    model_spacing = np.linalg.norm(np.diff(images, axis=0), axis=1)
    object_spacing = np.linalg.norm(np.diff(floor, axis=0), axis=1)
    predicted_ratio = float(model_spacing[0] / model_spacing[-1])
    similar_ratio = float(object_spacing[0] / object_spacing[-1])
    rows.append(judge("tilted_not_similar", "tilted planes are not imaged similarly: spacing ratio along a receding "
                      "line", measured=ratio, stderr=ratio_err * err, predicted=predicted_ratio, unit="",
                      model_error=ratio_err * centroid_error,
                      as_printed="geometric similarity is assured only when object and image planes are parallel",
                      evidence=f"nearest over farthest image spacing of 4 floor points 300-600 mm apart; the 3-D map "
                               f"predicts {predicted_ratio:.4f}, a similarity would keep the object ratio "
                               f"{similar_ratio:.4f}", similar_ratio=similar_ratio))
    return rows


def compound_lens(s: Settings):
    """Eqs. (31)-(35), thick lens: a compound lens behaves as a thick lens with the computed planes."""
    rows = []
    series = {"separation_mm": [], "measured_mm": [], "stderr_mm": []}
    FIGURE_DATA["compound_focal_length"] = series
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
        rows.append(judge(f"eq35_L{length:g}", f"two-lens focal length 1/f = 1/f1 + 1/f2 - L/(f1 f2), L = {length:g} mm",
                          measured=f_meas, stderr=f_se, predicted=f, unit="mm",
                          model_error=0.01 * sp.pitch * s_o / x,
                          as_printed="1/f = 1/f1 + 1/f2 - L/(f1 f2)",
                          evidence=f"image height h of a source at 50 m, 5 deg off axis, film where it is sharp "
                                   f"({camera['image_distance']:.3f} mm behind the last element; back focal distance "
                                   f"{bfd:.3f} mm); f = h S_O/(X + h), S_O from the front principal plane"))
        if length == 50.0:
            for eq, text in (("eq31", "r'_O = -R_O/f1"), ("eq32", "r = -R_O (L - f1)/f1"),
                             ("eq33", "r'_I = -r/S_I"), ("eq34", "f = -R_O / r'_I")):
                rows.append(judge(eq, f"compound-lens ray construction {text} (through eq. 35)", measured=f_meas,
                                  stderr=f_se, predicted=float(compound.two_lens_focal_length_by_ray(
                                      f1 * MM, f2 * MM, length * MM)) / MM, unit="mm",
                                  model_error=0.01 * sp.pitch * s_o / x, as_printed=text,
                                  evidence="the ray construction of eqs. (31)-(34) gives the measured focal length"))
            rows.append(judge("compound_focal_length", "compound lens f = 66.7 mm (f1 = f2 = 100 mm, L = 50 mm)",
                              measured=f_meas, stderr=f_se, predicted=f, unit="mm",
                              model_error=0.01 * sp.pitch * s_o / x, as_printed="eq. (35)",
                              evidence="see eq35_L50"))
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
    a = 2 * radius * s_i_h / s_o_h
    films, u, v, _ = spot_films(s, camera, point_source(0, 0, z_obj, radius), (0, 0), 0.03, 64, 64, salt=150)
    sp = measure_spot(films, u, v)
    delta = system.principal_plane_separation / MM
    rows.append(judge("compound_thick_equivalent", f"compound lens = thick lens with Delta = {delta:.2f} mm: "
                      "object 500 mm before H is sharp S_I behind H'", measured=sp.diameter.value,
                      stderr=sp.diameter.stderr, predicted=a, unit="mm", model_error=_spot_model_error(sp.pitch, sp.diameter.value),
                      as_printed="the compound lens can be considered a single thick lens obeying eqs. (14), (15)",
                      evidence=f"spot diameter with the film {image_distance:.3f} mm behind the last element "
                               "(principal planes from the ray-transfer model)"))
    return rows


def thick_lens(s: Settings):
    """Thick lens: eqs. (14)-(15) hold between the principal planes, for positive and crossed Delta."""
    f, f_no, s_o, radius, x = 50.0, 4.0, 500.0, 0.01, 20.0
    s_i = float(thin_lens.image_distance(f * MM, s_o * MM)) / MM
    m = float(thin_lens.magnification(f * MM, s_o * MM))
    rows = []
    for k, delta in enumerate((12.0, -12.0)):
        camera = {"type": "thick_lens", "focal_length": f, "f_number": f_no, "principal_plane_separation": delta,
                  "image_distance": s_i, "film": {"width": 1, "height": 1, "pixels": [1, 1], "readout": "as_formed"}}
        a = 2 * radius * s_i / s_o
        films, u, v, _ = spot_films(s, camera, point_source(x, 0, s_o, radius), (m * x, 0), 0.02, 64, 64,
                                    salt=170 + k)
        sp = measure_spot(films, u, v)
        name = "positive" if delta > 0 else "crossed"
        rows.append(judge(f"thick_lens_{name}", f"thick lens (Delta = {delta:+g} mm): an object S_O = 500 mm before "
                          "H is imaged at M X, S_I behind H'", measured=sp.centroid_u.value,
                          stderr=sp.centroid_u.stderr, predicted=m * x, unit="mm",
                          model_error=0.01 * sp.pitch,
                          as_printed="the geometry of Figures 11 and 12 and eqs. (14), (15) apply to the thick lens",
                          evidence=f"as-formed centroid of a source 20 mm off axis; its spot is sharp "
                                   f"({sp.diameter.value * 1e3:.2f} um against the source's own {a * 1e3:.2f} um)",
                          spot_diameter=sp.diameter.value))
        rows.append(judge(f"thick_lens_{name}_sharp", f"thick lens (Delta = {delta:+g} mm): the image S_I behind H' "
                          "is sharp", measured=sp.diameter.value, stderr=sp.diameter.stderr, predicted=a, unit="mm",
                          model_error=_spot_model_error(sp.pitch, a),
                          as_printed="rays travel parallel to the axis between the principal planes",
                          evidence="second-moment spot diameter against the source's own image"))
    return rows


def lateral_shift(s: Settings):
    """Prose: similar images for parallel planes; lateral shift gives distortion-free off-axis images."""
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
    return [
        judge("lateral_shift_distortion_free", "lateral shift: an off-axis grid images without distortion",
              measured=residual, stderr=err, predicted=0.0, unit="mm", model_error=0.05 * pitch,
              as_printed="a lateral shift allows imaging without geometric distortion",
              evidence="largest residual of a similarity fit to the centroids of a 3 x 3 grid 80-160 mm right of "
                       "the axis, film shifted to it"),
        judge("similar_parallel_planes", "parallel planes image similarly: the fitted scale is |M|",
              measured=scale, stderr=err / 80.0, predicted=m, unit="", model_error=0.05 * pitch / 80.0,
              as_printed="objects and images are geometrically similar when the planes are parallel",
              evidence="scale of the similarity fit"),
    ]


EXPERIMENTS = [pinhole_spots, pinhole_blur_slow, pinhole_illuminance, pinhole_falloff, lens_focal_plane,
               lens_magnification, lens_defocus, dof_through_depth, lens_edge_blur, lens_illuminance, lens_falloff, skew_rays, imaging_3d_map,
               scheimpflug, compound_lens, thick_lens, lateral_shift]


def run_all(quick: bool = True, only=None, progress=print):
    """Run every experiment; returns the list of checks."""
    settings = Settings.make(quick)
    checks = []
    for experiment in EXPERIMENTS:
        if only and experiment.__name__ not in only:
            continue
        rows = experiment(settings)
        checks.extend(rows)
        if progress:
            progress(f"  {experiment.__name__}: " + ", ".join(f"{c.id} {c.status}" for c in rows))
    return checks

