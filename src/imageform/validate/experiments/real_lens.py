"""
Real lenses: renders through glass against the first-order model, real rays and optiland
========================================================================================

The ``lens`` camera traces the prescriptions of ``scenes/lenses/`` (the Kolb double
Gauss, telephoto and fisheye, and a catalogue-glass achromat). Every prediction
comes from :mod:`imageform.optics.lens` (paraxial trace, numpy real rays); the
first-order data and spot sizes are also computed by optiland
(:mod:`imageform.validate.outside`). These claims are imageform's own models, not
printed claims of the notes, except the ``cos^4`` law (eq. 30), which the relative
illumination rows show to be an approximation for real lenses.
"""

from __future__ import annotations

import math

import numpy as np

from ... import measure, resources
from ...cameras import CameraModel, Film, sensor_dict
from ...optics import illuminance
from ...optics import lens as real_lens
from ...scene.predict import opencv_intrinsics, predictions
from ...scene.render import render
from ...scene.schema import load_scene
from .. import bounds
from ..claims import Outcome, claim
from ..harness import Settings, measure_spot, mitsuba_variant, point_source, spot_films, wall_films, world
from ..outside import optiland_first_order, optiland_spot_rms
from ..registry import experiment
from .common import MM

__all__ = ["LENS_FOLDER", "FIRST_ORDER_KEYS", "lens_path", "first_order_deviation",
           "lens_first_order", "lens_focus_height", "lens_spot_rms", "lens_flux",
           "lens_relative_illumination", "lens_distortion", "lens_longitudinal_colour", "lens_thick_equivalent",
           "lens_calibration"]

LENS_FOLDER = resources.scenes_folder() / "lenses"
"""The shipped prescriptions (``scenes/lenses``, installed with the package)."""

PRESCRIPTIONS = {"dgauss50": "dgauss.50mm.dat", "telephoto250": "telephoto.250mm.dat", "fisheye10": "fisheye.10mm.dat",
                 "achromat100": "achromat100.toml"}


def lens_path(key: str) -> str:
    path = LENS_FOLDER / PRESCRIPTIONS[key]
    if not path.is_file():
        raise FileNotFoundError(f"lens prescription {str(path)!r} is missing (the package's scenes/lenses)")
    return str(path)


def _camera(key, film, **keys):
    return {"type": "lens", "prescription": lens_path(key), **keys, "film": film}


def _prescription(scene):
    return scene.camera.model.prescription


# ------------------------------------------------------------------------------------------- first order
FIRST_ORDER_KEYS = ("focal_length", "back_focal_distance", "front_focal_distance", "front_principal_plane",
                    "rear_principal_plane", "entrance_pupil_position", "entrance_pupil_diameter",
                    "exit_pupil_position", "exit_pupil_diameter")


def first_order_deviation(ours, theirs: dict) -> tuple[float, str]:
    """The largest relative difference of :data:`FIRST_ORDER_KEYS` between imageform's first order (a
    :class:`~imageform.optics.lens.FirstOrder`) and an outside program's (a dict, m), and which quantity it is;
    positions near 0 are relative to f/1000."""
    worst, which = 0.0, ""
    for name in FIRST_ORDER_KEYS:
        a, b = getattr(ours, name), theirs[name]
        scale = max(abs(a), abs(b), abs(ours.focal_length) * 1e-3)
        dev = abs(a - b) / scale
        if dev >= worst:
            worst, which = dev, name
    return worst, which


@experiment(claims=("lens_first_order_dgauss50", "lens_first_order_telephoto250", "lens_first_order_fisheye10",
                    "lens_first_order_achromat100"))
def lens_first_order(s: Settings):
    """First-order data of four prescriptions against optiland (evidence: an outside program)."""
    rows = []
    for key in PRESCRIPTIONS:
        p = real_lens.load_prescription(lens_path(key))
        ours = real_lens.first_order(p)
        worst, which = first_order_deviation(ours, optiland_first_order(p))
        rows.append(claim(f"lens_first_order_{key}", f"{p.name}: nine first-order quantities (f = "
                          f"{ours.focal_length / MM:.4f} mm) agree with optiland to 1e-9", measured=worst, stderr=0.0,
                          predicted=0.0, unit="relative", model_error=1e-9, evidence="outside",
                          evidence_note=f"largest relative difference ({which}) of EFL, BFD, FFD, both principal "
                                        "planes, both pupils' positions and diameters (optiland 0.6 paraxial trace)"))
    return Outcome(rows, {})


# ------------------------------------------------------------------------------------------- focus, image height
def _best_focus(diameters, offsets):
    """Vertex of the parabola ``D^2 = a (z - z0)^2 + c`` fitted to second-moment diameters (mm) at film offsets."""
    a2, a1, _ = np.polyfit(np.asarray(offsets), np.asarray(diameters) ** 2, 2)
    return -a1 / (2 * a2)


@experiment(claims=("lens_best_focus_dgauss50", "lens_best_focus_dgauss50_real_rays", "lens_image_height_dgauss50",
                    "lens_image_height_dgauss50_real_rays"))
def lens_focus_height(s: Settings):
    """At a small stop the double Gauss focuses where the paraxial trace says and images off-axis points at the
    paraxial height (distortion aside): through-focus of an axial point, centroid of a 5-degree point."""
    rows = []
    key, z_obj, radius = "dgauss50", 2000.0, 0.05
    p = real_lens.load_prescription(lens_path(key)).with_stop(2.0 * MM)
    s_i = real_lens.image_distance(p, z_obj * MM) / MM
    offsets = [-0.3, -0.15, 0.0, 0.15, 0.3]
    per_batch = []
    realray, bound_shift = [], []
    for k, dz in enumerate(offsets):
        camera = _camera(key, {}, stop_diameter=2.0, image_distance=s_i + dz)
        films, u, v, scene = spot_films(s, camera, point_source(0, 0, z_obj, radius), (0, 0), 0.05, 64, 64,
                                        salt=500 + k)

        diameters = [measure.second_moment_diameter(film, u, v) for film in films]
        per_batch.append(diameters)
        pitch = abs(u[1] - u[0])
        rms, _ = real_lens.spot_rms_radius(p, ("point", (0.0, 0.0, -z_obj * MM)),
                                           p.last_vertex + (s_i + dz) * MM)
        a = real_lens.source_image_diameter(p, 2 * radius, z_obj * MM)
        realray.append(math.hypot(real_lens.disk_diameter_from_rms(rms) / MM, a))
        bound_shift.append(bounds.spot_sampling_error(pitch, realray[-1]))
    per_batch = np.array(per_batch).T          # batches x offsets
    apexes = np.array([_best_focus(d, offsets) for d in per_batch])
    measured, se = float(apexes.mean()), float(apexes.std(ddof=1) / math.sqrt(len(apexes)))
    predicted_rr = _best_focus(realray, offsets)
    # the sampling bound pushes the two arms' diameters opposite ways: the vertex moves by at most this much
    skew = np.array(bound_shift) * np.sign(offsets)
    fit_error = abs(_best_focus(np.array(realray) + skew, offsets) - predicted_rr)
    rows.append(claim("lens_best_focus_dgauss50", "double Gauss at 2 mm stop (f/25): the best focus of a point at "
                      "2 m is the paraxial image", measured=measured, stderr=se, predicted=0.0, unit="mm",
                      model_error=abs(predicted_rr) + fit_error,
                      evidence_note=f"vertex of D^2 against film offset (5 films, +-0.3 mm) from the paraxial image "
                                    f"{s_i:.4f} mm behind the last vertex; the real-ray spots put it at "
                                    f"{predicted_rr * 1e3:+.2f} um (residual spherical aberration), the bound's model "
                                    "error"))
    rows.append(claim("lens_best_focus_dgauss50_real_rays", "double Gauss at f/25: the best focus against the real-ray "
                      "spot model's", measured=measured, stderr=se, predicted=predicted_rr, unit="mm",
                      model_error=fit_error, evidence_note="same films; the prediction fits the numpy real-ray "
                                                           "spots the same way"))
    # image height of a point 5 degrees off axis (film at the paraxial image, upright readout)
    theta = math.radians(5.0)
    h = z_obj * math.tan(theta)
    m = real_lens.magnification(p, z_obj * MM)
    camera = _camera(key, {}, stop_diameter=2.0, image_distance=s_i)
    scene_probe = {"camera": {**camera, "film": {"width": 1, "height": 1, "pixels": [1, 1]}},
                   "objects": [point_source(0, h, z_obj, radius)]}

    pred = predictions(load_scene(scene_probe))["objects"][0]
    centre = pred["real_ray_centroid_mm"]
    # a 12 um window: the ~3.5 um spot spans 18 pixels (centroids of few-pixel spots carry pixelisation bias)
    films, u, v, _ = spot_films(s, camera, point_source(0, h, z_obj, radius), centre, 0.012, 64, 64, salt=510)
    sp = measure_spot(films, u, v)
    paraxial = -m * h        # the upright readout turns the inverted image the right way up
    rows.append(claim("lens_image_height_dgauss50", "double Gauss at f/25: a point 5 deg off axis at 2 m images at the "
                      "paraxial height m h", measured=sp.centroid_v.value, stderr=sp.centroid_v.stderr,
                      predicted=paraxial, unit="mm", model_error=abs(centre[1] - paraxial) + 0.01 * sp.pitch,
                      evidence_note=f"upright centroid; the real-ray centroid {centre[1]:.5f} mm differs from m h by "
                                    "the lens's distortion, the bound's model error"))
    rows.append(claim("lens_image_height_dgauss50_real_rays", "double Gauss at f/25: the off-axis centroid against the "
                      "real-ray centroid", measured=sp.centroid_v.value, stderr=sp.centroid_v.stderr,
                      predicted=centre[1], unit="mm", model_error=0.01 * sp.pitch,
                      evidence_note="flux-weighted real-ray centroid over the real entrance pupil"))
    return Outcome(rows, {})


# ------------------------------------------------------------------------------------------- spot size
@experiment(claims=("lens_spot_rms_dgauss50_0deg", "lens_spot_rms_dgauss50_0deg_optiland",
                    "lens_spot_rms_dgauss50_10deg", "lens_spot_rms_dgauss50_10deg_optiland"))
def lens_spot_rms(s: Settings):
    """Spot RMS at the paraxial focus: render against the real-ray model; the real-ray model against optiland."""
    rows = []
    key, z_obj, radius = "dgauss50", 10000.0, 0.1
    base = real_lens.load_prescription(lens_path(key))
    p = base.with_stop(real_lens.stop_diameter_for_f_number(base, 4.0))
    s_i = real_lens.image_distance(p, z_obj * MM) / MM
    camera = _camera(key, {}, f_number=4.0, image_distance=s_i)

    for k, degrees in enumerate((0.0, 10.0)):
        h = z_obj * math.tan(math.radians(degrees))
        source = point_source(0, h, z_obj, radius)
        probe = load_scene({"camera": {**camera, "film": {"width": 1, "height": 1, "pixels": [1, 1]}},
                                "objects": [source]})
        pred = predictions(probe)["objects"][0]
        rr = pred["real_ray_spot_rms_diameter_mm"]
        a = real_lens.source_image_diameter(p, 2 * radius, z_obj * MM)
        coarse = real_lens.disk_diameter_from_rms(real_lens.spot_rms_radius(
            p, ("point", (0.0, h * MM, -z_obj * MM)), p.last_vertex + s_i * MM, samples=101)[0]) / MM
        predicted = math.hypot(rr, a)
        size = 8 * predicted
        films, u, v, _ = spot_films(s, camera, source, pred["real_ray_centroid_mm"], size, 96, 64, salt=520 + k)
        sp = measure_spot(films, u, v)
        rows.append(claim(f"lens_spot_rms_dgauss50_{degrees:g}deg", f"double Gauss f/4 at its paraxial focus: spot "
                          f"RMS {degrees:g} deg off axis against the real-ray model", measured=sp.diameter.value,
                          stderr=sp.diameter.stderr, predicted=predicted, unit="mm",
                          model_error=bounds.spot_sampling_error(sp.pitch, predicted) + abs(rr - coarse),
                          evidence_note=f"second-moment diameter (2 sqrt2 RMS radius) of a point at 10 m; real rays "
                                        f"{rr * 1e3:.2f} um (201^2 grid over the real entrance pupil, flux-weighted) "
                                        f"with the source's own image {a * 1e3:.2f} um in quadrature"))
        # the outside program, with the object at infinity and its convention (paraxial pupil, no rims)
        bfd = real_lens.first_order(p).back_focal_distance
        theirs = {n: optiland_spot_rms(p, bfd, degrees, grid=n) for n in (201, 401)}
        ours = {n: real_lens.spot_rms_radius(p, ("angle", math.radians(degrees)), p.last_vertex + bfd, samples=n,
                                             pupil="paraxial")[0] for n in (201, 401)}
        error = 2 * (abs(ours[401] - ours[201]) + abs(theirs[401] - theirs[201]))
        rows.append(claim(f"lens_spot_rms_dgauss50_{degrees:g}deg_optiland", f"double Gauss f/4, object at infinity, "
                          f"{degrees:g} deg: the real-ray RMS radius against optiland's", measured=theirs[401] / MM,
                          stderr=0.0, predicted=ours[401] / MM, unit="mm", model_error=error / MM,
                          evidence="outside",
                          evidence_note="both on a uniform 401 x 401 pupil grid over the paraxial entrance pupil "
                                        "(optiland's convention; its hexapolar rings read high); the model error is "
                                        "twice the two programs' changes from 201^2 to 401^2 rays"))
    return Outcome(rows, {})


# ------------------------------------------------------------------------------------------- flux
@experiment(claims=("lens_flux_dgauss50", "lens_flux_dgauss50_paraxial_pupil"))
def lens_flux(s: Settings):
    """The whole flux of a distant axial source that enters the entrance pupil reaches the film (no Fresnel loss)."""
    rows = []
    key, z_obj, radius, lum = "dgauss50", 2000.0, 0.5, 1e7
    base = real_lens.load_prescription(lens_path(key))
    p = base.with_stop(real_lens.stop_diameter_for_f_number(base, 4.0))
    fo = real_lens.first_order(p)
    s_i = real_lens.image_distance(p, z_obj * MM) / MM
    camera = _camera(key, {}, f_number=4.0, image_distance=s_i)
    image = real_lens.source_image_diameter(p, 2 * radius, z_obj * MM)
    films, u, v, _ = spot_films(s, camera, point_source(0, 0, z_obj, radius), (0, 0), 2.5 * image + 0.05, 64, 32,
                                salt=530)
    sp = measure_spot(films, u, v)
    area = math.pi * (radius * MM) ** 2
    solid = real_lens.entrance_pupil_solid_angle(p, (0.0, 0.0, -z_obj * MM), samples=401)
    coarse = real_lens.entrance_pupil_solid_angle(p, (0.0, 0.0, -z_obj * MM), samples=201)
    real_flux = lum * area * solid / MM**2          # lux mm^2
    paraxial = lum * float(illuminance.coaxial_disks_etendue(radius * MM, fo.entrance_pupil_diameter / 2,
                                                             z_obj * MM + fo.entrance_pupil_position)) / MM**2
    error = lum * area * abs(solid - coarse) / MM**2 + bounds.float32_film_error(real_flux, 32 * s.spp_scale)
    rows.append(claim("lens_flux_dgauss50", "double Gauss f/4: the film receives the flux of a source at 2 m through "
                      "the real entrance pupil", measured=sp.flux.value, stderr=sp.flux.stderr, predicted=real_flux,
                      unit="lux mm^2", model_error=error,
                      evidence_note=f"film flux of a disk source (radius {radius} mm); prediction L A Omega with the "
                                    "real pupil's solid angle by quadrature over the entrance-pupil plane (401^2)"))
    rows.append(claim("lens_flux_dgauss50_paraxial_pupil", "double Gauss f/4: ... and the paraxial entrance pupil's "
                      "etendue", measured=sp.flux.value, stderr=sp.flux.stderr, predicted=paraxial, unit="lux mm^2",
                      model_error=error + abs(real_flux - paraxial),
                      evidence_note=f"coaxial-disk etendue with the paraxial pupil; the real pupil passes "
                                    f"{(real_flux / paraxial - 1) * 100:+.3f} % more (pupil aberration), the bound's "
                                    "model error"))
    return Outcome(rows, {})


# ------------------------------------------------------------------------------------------- relative illumination
@experiment(claims=("lens_relative_illumination_dgauss50_8mm", "lens_relative_illumination_dgauss50_14mm",
                    "lens_relative_illumination_dgauss50_19mm"),
            figures=("lens_relative_illumination",))
def lens_relative_illumination(s: Settings):
    """Relative illumination of the double Gauss at f/2 across the field (a uniform wall) against a quadrature over
    its real exit pupil; the cos^4 law (eq. 30) shown for comparison."""
    rows = []
    figures = {"lens_relative_illumination": {"radius_mm": [], "relative": [], "stderr": [], "quadrature": [],
                                              "cos4": []}}
    key, z_wall, lum = "dgauss50", 5000.0, 100.0
    p = real_lens.load_prescription(lens_path(key))
    s_i = real_lens.image_distance(p, z_wall * MM) / MM
    z_film = p.last_vertex + s_i * MM
    radii = [0.0, 8.0, 14.0, 19.0]
    window, pixels = 0.2, 4
    values = []
    for k, r in enumerate(radii):
        film = {"width": window, "height": window, "pixels": [pixels, pixels], "shift": [r, 0.0]}
        films, u, v, _ = wall_films(s, _camera(key, film, image_distance=s_i), lum, z_wall, 12000.0, spp=256,
                                    salt=540 + k)
        values.append(films.mean(axis=(1, 2)))
        figures["lens_relative_illumination"]["radius_mm"].append(r)
    values = np.array(values)                 # radii x batches
    fo = real_lens.first_order(p)

    def quadrature(r, grid):
        # at the window's centre: over +-0.1 mm the illuminance's curvature changes the mean by ~(0.1/20)^2
        return real_lens.film_irradiance(p, (r * MM, 0.0, z_film), 1.0, grid=grid)

    e0 = {g: quadrature(0.0, g) for g in (200, 400)}
    for k, r in enumerate(radii[1:], 1):
        ratio = values[k] / values[0]
        e = {g: quadrature(r, g) for g in (200, 400)}
        predicted = e[400] / e0[400]
        error = 2 * abs(predicted - e[200] / e0[200])
        cos4 = float(illuminance.relative_illuminance_cos4(math.atan2(r * MM, z_film - fo.exit_pupil_position)))
        fig = figures["lens_relative_illumination"]
        fig["relative"].append(float(ratio.mean()))
        fig["stderr"].append(float(ratio.std(ddof=1) / math.sqrt(len(ratio))))
        fig["quadrature"].append(predicted)
        fig["cos4"].append(cos4)
        rows.append(claim(f"lens_relative_illumination_dgauss50_{r:g}mm", f"double Gauss f/2: film illuminance "
                          f"{r:g} mm off axis relative to the centre (a uniform wall)", measured=float(ratio.mean()),
                          stderr=float(ratio.std(ddof=1) / math.sqrt(len(ratio))), predicted=predicted,
                          unit="relative", model_error=error, printed_value=cos4, approximation=True,
                          as_printed="E = E_0 cos^4(phi) (eq. 30), phi from the exit pupil's centre",
                          evidence_note="quadrature over the real exit pupil (rays traced from the film point through "
                                        "a 400^2 grid on the rear plane; error: twice the change from 200^2); the "
                                        "rims of the front and rear groups vignette the oblique beams"))
    return Outcome(rows, figures)


# ------------------------------------------------------------------------------------------- distortion
@experiment(claims=("lens_distortion_dgauss50_12deg", "lens_distortion_dgauss50_20deg",
                    "lens_distortion_fisheye10_40deg", "lens_distortion_fisheye10_70deg"))
def lens_distortion(s: Settings):
    """Distortion of the double Gauss and the fisheye from rendered point images against the chief-ray trace."""
    rows = []
    cases = [("dgauss50", 3000.0, 2.0, (12.0, 20.0)), ("fisheye10", 1000.0, 1.0, (40.0, 70.0))]
    for c, (key, z_obj, stop, angles) in enumerate(cases):
        p = real_lens.load_prescription(lens_path(key)).with_stop(stop * MM)
        s_i = real_lens.image_distance(p, z_obj * MM) / MM
        m = real_lens.magnification(p, z_obj * MM)
        camera = _camera(key, {}, stop_diameter=stop, image_distance=s_i)
        for k, degrees in enumerate(angles):
            h = z_obj * math.tan(math.radians(degrees))
            # the point stays at z_obj in front of the front vertex: the field angle is seen from there
            source = point_source(0, h, z_obj, 0.02 * z_obj / 1000)
            probe = load_scene({"camera": {**camera, "film": {"width": 1, "height": 1, "pixels": [1, 1]}},
                                    "objects": [source]})
            pred = predictions(probe)["objects"][0]
            centre = pred["real_ray_centroid_mm"]
            films, u, v, _ = spot_films(s, camera, source, centre, 0.06, 64, 64, salt=550 + 10 * c + k)
            sp = measure_spot(films, u, v)
            paraxial = -m * h
            chief = float(real_lens.distortion(p, [math.radians(degrees)], z_obj * MM)[0])
            measured = sp.centroid_v.value / paraxial - 1.0
            rows.append(claim(f"lens_distortion_{key}_{degrees:g}deg", f"{p.name}: distortion {degrees:g} deg off "
                              f"axis (point at {z_obj / 1000:g} m) against the chief-ray trace",
                              measured=measured, stderr=sp.centroid_v.stderr / abs(paraxial), predicted=chief,
                              unit="relative",
                              model_error=(abs(centre[1] - (1 + chief) * paraxial) + 0.01 * sp.pitch) / abs(paraxial),
                              evidence_note=f"centroid against m h = {paraxial:.4f} mm at the paraxial image; the "
                                            "flux-weighted real-ray centroid differs from the chief ray by the "
                                            "residual coma at this small stop, the bound's model error"))
    return Outcome(rows, {})


# ------------------------------------------------------------------------------------------- longitudinal colour
@experiment(claims=("lens_longitudinal_colour_nbk7",))
def lens_longitudinal_colour(s: Settings):
    """Spectral renders of an N-BK7 singlet at the F and C lines: the focus moves as the paraxial trace says."""
    import mitsuba as mi

    rows = []
    p = real_lens.prescription_from_table(
        {"name": "N-BK7 biconvex singlet", "surfaces": [
            {"stop": True, "diameter": 3.0, "thickness": 2.0},
            {"radius": 51.68, "thickness": 4.0, "material": "SCHOTT:N-BK7", "diameter": 25.0},
            {"radius": -51.68, "diameter": 25.0}]})
    z_obj, radius = 1.0, 0.05e-3
    lines = {"F": real_lens.F_LINE, "C": real_lens.C_LINE}
    focus = {k: real_lens.image_distance(p, z_obj, lam) for k, lam in lines.items()}
    centre = 0.5 * (focus["F"] + focus["C"])
    offsets = np.array([-0.6, -0.3, 0.0, 0.3, 0.6]) * MM
    with mitsuba_variant("spectral"):
        def band(lam):
            nm = lam * 1e9
            return {"type": "regular", "wavelength_min": nm - 0.5, "wavelength_max": nm + 0.5, "values": "1, 1"}

        per_line = {k: [] for k in lines}
        size, pixels = 0.16e-3 * 1e3, 64
        for j, dz in enumerate(offsets):
            film = Film(width=size * MM, height=size * MM, pixels=(pixels, pixels))
            model = CameraModel.lens(p, centre + dz, film)
            diam = {k: [] for k in lines}
            for b in range(s.batches):
                entry = sensor_dict(model, (0, 0, 0), (0, 0, 1), (0, 1, 0), spp=64, seed=b)
                entry["film"] = {"type": "specfilm", "width": pixels, "height": pixels, "component_format": "float32",
                                 "rfilter": {"type": "box"}, "band_F": band(lines["F"]), "band_C": band(lines["C"])}
                scene = mi.load_dict({"type": "scene", "integrator": {"type": "path", "max_depth": 2},
                                      "sensor": entry,
                                      "source": {"type": "disk", "to_world": mi.ScalarTransform4f().translate(
                                          [0, 0, z_obj]).rotate([1, 0, 0], 180).scale(radius),
                                          "emitter": {"type": "area", "radiance": {"type": "uniform", "value": 1.0}}}})
                seed = s.seed + 97 * (600 + j) + b
                image = np.array(mi.render(scene, seed=seed, spp=256 * s.spp_scale), dtype=np.float64)
                u = (np.arange(pixels) + 0.5) / pixels * size - size / 2
                for c, k in enumerate(lines):
                    diam[k].append(measure.second_moment_diameter(image[..., c], u, u[::-1]))
            for k in lines:
                per_line[k].append(diam[k])
    apex = {k: np.array([_best_focus(np.array(per_line[k])[:, b], offsets / MM) for b in range(s.batches)])
            for k in lines}
    shift = apex["C"] - apex["F"]
    predicted = (focus["C"] - focus["F"]) / MM
    # the real-ray best focus at each line (same fit) differs from the paraxial one by spherical aberration
    realray, fit_error = {}, 0.0
    pitch = size / pixels
    for k, lam in lines.items():
        d = np.array([math.hypot(real_lens.disk_diameter_from_rms(real_lens.spot_rms_radius(
                                     p, ("point", (0.0, 0.0, -z_obj)), p.last_vertex + centre + dz, lam)[0]),
                                 real_lens.source_image_diameter(p, 2 * radius, z_obj, lam)) / MM for dz in offsets])
        realray[k] = _best_focus(d, offsets / MM)
        skew = np.array([bounds.spot_sampling_error(pitch, x) for x in d]) * np.sign(offsets)
        fit_error += abs(_best_focus(d + skew, offsets / MM) - realray[k])
    spherical = abs((realray["C"] - realray["F"]) - predicted)
    rows.append(claim("lens_longitudinal_colour_nbk7", "N-BK7 singlet (f = 50 mm, f/17): the C-line focus lies "
                      f"{predicted:.4f} mm behind the F-line focus (paraxial trace)", measured=float(shift.mean()),
                      stderr=float(shift.std(ddof=1) / math.sqrt(len(shift))), predicted=predicted, unit="mm",
                      model_error=spherical + fit_error,
                      evidence_note="spectral render with two 1 nm bands (486.1, 656.3 nm) of a specfilm, best focus "
                                    "of each from the D^2 parabola over 5 films; catalogue index from opticalglass; "
                                    "model error: the real-ray spots' own fit minus the paraxial shift, plus the "
                                    "pixel-sampling bound carried through the fit"))
    return Outcome(rows, {})


# ------------------------------------------------------------------------------------------- thick-lens limit
@experiment(claims=("lens_thick_equivalent_dgauss50",))
def lens_thick_equivalent(s: Settings):
    """The seed's thick lens is the lens camera's first-order limit: same focal length and principal planes, same
    image of a near-axis point at a small stop."""
    rows = []
    key, z_obj, radius = "dgauss50", 1000.0, 0.02
    p = real_lens.load_prescription(lens_path(key)).with_stop(2.0 * MM)
    fo = real_lens.first_order(p)
    s_i = real_lens.image_distance(p, z_obj * MM) / MM
    h = z_obj * math.tan(math.radians(1.0))
    m = real_lens.magnification(p, z_obj * MM)
    lens_camera = _camera(key, {}, stop_diameter=2.0, image_distance=s_i)
    z_p, z_p2 = fo.front_principal_plane / MM, fo.rear_principal_plane / MM
    thick = {"type": "thick_lens", "focal_length": fo.focal_length / MM,
             "aperture_diameter": fo.entrance_pupil_diameter / MM, "principal_plane_separation": z_p2 - z_p,
             "image_distance": p.last_vertex / MM + s_i - z_p2, "position": [0, 0, -z_p], "look_at": [0, 0, 1000 - z_p],
             "film": {}}
    centre = (0.0, -m * h)
    a, b = [], []
    for k, camera in enumerate((lens_camera, thick)):
        films, u, v, _ = spot_films(s, camera, point_source(0, h, z_obj, radius), centre, 0.04, 64, 64, salt=620 + k)
        sp = measure_spot(films, u, v)
        (a if k == 0 else b).append(sp)
    diff = a[0].centroid_v.value - b[0].centroid_v.value
    se = math.hypot(a[0].centroid_v.stderr, b[0].centroid_v.stderr)
    chief = float(real_lens.distortion(p, [math.radians(1.0)], z_obj * MM)[0]) * abs(m * h)
    rows.append(claim("lens_thick_equivalent_dgauss50", "double Gauss at f/25 and the thick lens of its focal length "
                      "and principal planes image a point 1 deg off axis to the same place", measured=diff,
                      stderr=se, predicted=0.0, unit="mm", model_error=abs(chief) + 0.02 * a[0].pitch,
                      evidence_note=f"difference of the two cameras' centroids (thick lens: f = "
                                    f"{fo.focal_length / MM:.3f} mm, Delta = {z_p2 - z_p:.3f} mm, placed at H); "
                                    "model error: the real lens's distortion at 1 deg from the chief-ray trace"))
    return Outcome(rows, {})


# ------------------------------------------------------------------------------------------- camera calibration
def _distortion_fit(p, distances, film_z, tan_max, area_weighted=True, points=40):
    """``k1`` of OpenCV's radial model ``r_d = F t (1 + k1 t^2 + k2 t^4)`` (``t = tan`` of the field angle from the
    entrance pupil) fitted to the real chief rays of objects at each distance, the film fixed at ``film_z``."""
    fo = real_lens.first_order(p)
    u = (np.arange(points) + 0.5) / points
    t = tan_max * (np.sqrt(u) if area_weighted else u)
    out = []
    for distance in distances:
        y = np.array([-real_lens.chief_ray_height(p, ("point", (0.0, tt * (distance + fo.entrance_pupil_position),
                                                                -distance)), film_z) for tt in t])
        design = np.stack([t, t**3, t**5], axis=-1)
        coef = np.linalg.lstsq(design, y, rcond=None)[0]
        out.append(coef[1] / coef[0])
    return np.array(out)


def _board_views(views, rng):
    """Board poses: centre (mm, camera frame: x right, y up, z ahead) and tilts (deg) about x and y."""
    out = []
    for _ in range(views):
        z = 750.0 + 350.0 * rng.random()
        # a 200 x 140 mm board stays inside the 36 x 24 mm film's view (half widths 0.34 z and 0.23 z)
        out.append({"z": z, "x": (2 * rng.random() - 1) * 0.18 * z, "y": (2 * rng.random() - 1) * 0.11 * z,
                    "tilt_x": (rng.random() - 0.5) * 40.0, "tilt_y": (rng.random() - 0.5) * 40.0})
    return out


@experiment(claims=("lens_calibration_k1_dgauss50",))
def lens_calibration(s: Settings):
    """OpenCV's calibrateCamera on rendered checkerboards through the double Gauss recovers the barrel distortion
    (k1 < 0) the chief-ray trace predicts."""
    import cv2

    key, focus, period = "dgauss50", 900.0, 20.0
    width_px, height_px = 720, 480
    camera = _camera(key, {"width": 36.0, "height": 24.0, "pixels": [width_px, height_px]}, f_number=8.0,
                     focus_distance=focus)
    rng = np.random.default_rng(s.seed + 7)
    views = _board_views(s.batches, rng)
    corners_board = np.array([[x * period, y * period, 0.0] for y in range(2, -4, -1) for x in range(-4, 5)],
                             np.float32)
    image_points, object_points = [], []
    K = None
    for i, view in enumerate(views):
        ax, ay = math.radians(view["tilt_x"]), math.radians(view["tilt_y"])
        # board frame in the camera frame: normal towards the camera, tilted about x then y
        normal = np.array([math.sin(ay), -math.sin(ax) * math.cos(ay), -math.cos(ax) * math.cos(ay)])
        up = np.array([0.0, math.cos(ax), -math.sin(ax)])
        centre = np.array([view["x"], view["y"], view["z"]])
        to_world = np.diag([-1.0, 1.0, 1.0])       # camera frame (x right) -> world (x left of the camera)
        right_c = np.cross(-normal, up)
        board = {"type": "plane", "center": list(to_world @ centre), "size": [10 * period, 8 * period],
                 "normal": list(to_world @ normal), "up": list(to_world @ up),
                 "pattern": {"type": "checker", "period": period, "low": 5.0, "high": 100.0}, "emissive": True}
        # a white strip over the top row (3p..4p) leaves 10 x 7 full squares: 9 x 6 inner corners (asymmetric)
        strip_centre = centre + up * 3.6 * period + normal * 1.0     # 1 mm in front of the board
        strip = {"type": "plane", "center": list(to_world @ strip_centre), "size": [10.4 * period, 1.4 * period],
                 "normal": list(to_world @ normal), "up": list(to_world @ up), "luminance": 100.0}
        back = {"type": "plane", "center": world(0, 0, 3000), "size": [8000, 8000], "luminance": 100.0}
        scene = {"render": {"integrator": "path", "max_depth": 1}, "camera": camera, "objects": [board, strip, back]}
        resolved = load_scene(scene)
        K = np.array(opencv_intrinsics(resolved)["camera_matrix"])

        image = render(resolved, spp=32 * s.spp_scale, seed=s.seed + 97 * 700 + i, progress=False).channel("Y")
        gray = np.clip(image / np.percentile(image, 99.5) * 230.0, 0, 255).astype(np.uint8)
        found, corners = cv2.findChessboardCorners(gray, (9, 6))
        if not found:
            continue
        corners = cv2.cornerSubPix(gray, corners, (5, 5), (-1, -1),
                                   (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 100, 1e-4))
        # match each detected corner to the nearest pinhole projection of the board's corners (distortion is 1 %
        # of the field, far below a square)
        world_corners = centre[None, :] + corners_board[:, :1] * right_c + corners_board[:, 1:2] * up
        projected = (K @ (world_corners * np.array([1.0, -1.0, 1.0])).T).T
        projected = projected[:, :2] / projected[:, 2:]
        detected = corners.reshape(-1, 2)
        order = [int(np.argmin(np.sum((detected - q) ** 2, axis=1))) for q in projected]
        if len(set(order)) != len(order):
            continue
        image_points.append(detected[order].astype(np.float32).reshape(-1, 1, 2))
        object_points.append(corners_board)
    n = len(image_points)
    if n < 8:
        raise RuntimeError(f"only {n} of {len(views)} rendered checkerboards were detected")
    flags = cv2.CALIB_USE_INTRINSIC_GUESS | cv2.CALIB_ZERO_TANGENT_DIST | cv2.CALIB_FIX_K3

    def calibrate(indices, full=False):
        result = cv2.calibrateCamera([object_points[i] for i in indices], [image_points[i] for i in indices],
                                     (width_px, height_px), K.copy(), np.zeros(5), flags=flags)
        return result if full else float(result[2].ravel()[0])

    # a view whose corners fit the calibrated camera more than 3x worse than the median view's is a bad detection
    # (it would drag every fit): it is dropped, as in any calibration
    _, k_fit, dist, rvecs, tvecs = calibrate(range(n), full=True)
    per_view = []
    for i in range(n):
        projected_i, _ = cv2.projectPoints(object_points[i], rvecs[i], tvecs[i], k_fit, dist)
        per_view.append(float(np.sqrt(np.mean(np.sum((projected_i - image_points[i]) ** 2, axis=-1)))))
    kept = [i for i in range(n) if per_view[i] <= 3 * float(np.median(per_view))]
    dropped = n - len(kept)
    k1_all = calibrate(kept)
    # jackknife over the kept views
    m = len(kept)
    loo = np.array([calibrate([j for j in kept if j != i]) for i in kept])
    se = math.sqrt((m - 1) / m * np.sum((loo - loo.mean()) ** 2))
    p = real_lens.load_prescription(lens_path(key))
    p = p.with_stop(real_lens.stop_diameter_for_f_number(p, 8.0))
    film_z = p.last_vertex + real_lens.image_distance(p, focus * MM)
    tan_max = math.hypot(18.0, 12.0) / (K[0, 0] * 36.0 / width_px)
    depths = [v["z"] * MM for v in views]
    span = _distortion_fit(p, [min(depths), float(np.median(depths)), max(depths)], film_z, tan_max)
    uniform = _distortion_fit(p, [float(np.median(depths))], film_z, tan_max, area_weighted=False)
    predicted = float(span[1])
    error = float(np.ptp(span)) / 2 + abs(float(uniform[0]) - predicted)
    rows = [claim("lens_calibration_k1_dgauss50", "OpenCV calibrateCamera on rendered checkerboards through the "
                  "double Gauss (f/8) recovers its barrel distortion k1", measured=k1_all, stderr=se,
                  predicted=predicted, unit="1", model_error=error,
                  evidence_note=f"{m} views ({dropped} dropped: reprojection error over 3x the median view's), "
                                "9 x 6 inner corners, k1 and k2 free (no tangential, no k3); SE by jackknife over "
                                "views; prediction: OpenCV's radial model fitted to the real chief "
                                "rays from the entrance pupil, the film at the 0.9 m focus; model error: half its "
                                "spread over the boards' depths plus its change with the weighting of the field")]
    return Outcome(rows, {})
