"""
Analytic predictions for a scene
================================

What :mod:`imageform.optics` predicts for a resolved scene: the camera's
image distance, magnification, f-number and field of view, the on-axis film
illuminance for each object's luminance (exact and paraxial), the blur circle
of each point source, and the camera's intrinsics in OpenCV's convention.
All of it goes into the render's JSON sidecar. Nothing here is measured.
"""

from __future__ import annotations

import math

import numpy as np

from ..cameras.lens_sensor import sampling_efficiency
from ..cameras.sensors import world_from_camera_matrix
from ..optics import depth_of_field, illuminance, pinhole, thin_lens  # noqa: F401
from ..optics import lens as real_lens
from ..units import MM
from .schema import Scene

__all__ = ["object_luminance", "predictions", "opencv_intrinsics", "object_depth", "scene_warnings"]



def object_depth(scene: Scene, point) -> float:
    """Distance of a point in front of the camera along the optical axis (m)."""
    position = np.asarray(scene.camera.position)
    forward = np.asarray(scene.camera.look_at) - position
    forward /= np.linalg.norm(forward)
    return float(np.dot(np.asarray(point) - position, forward))


def object_luminance(scene: Scene, spec) -> float | None:
    """Luminance of an object at its centre towards the camera (cd/m^2 or W m^-2 sr^-1).

    Self-luminous: its luminance. Reflector: ``rho E / pi`` with ``E`` the
    illuminance its centre receives from the lights (uniform: ``E``;
    directional: ``E cos``; point: ``I cos / r^2``), ignoring shadowing and
    interreflection. Patterns: None (no single value).
    """
    if spec.luminance is not None:
        return float(spec.luminance)
    if spec.reflectance is None:
        return None
    normal = np.asarray(spec.normal if spec.type in ("plane", "disk", "box") else
                        np.asarray(scene.camera.position) - np.asarray(spec.center), float)
    normal = normal / np.linalg.norm(normal)
    total = 0.0
    for light in scene.lights:
        if light.type == "uniform":
            total += light.illuminance
        elif light.type == "directional":
            total += light.illuminance * max(0.0, float(-np.dot(light.direction, normal)))
        else:
            d = np.asarray(light.position) - np.asarray(spec.center)
            r = np.linalg.norm(d)
            total += light.intensity * max(0.0, float(np.dot(d / r, normal))) / r**2
    return float(illuminance.lambertian_reflector_luminance(spec.reflectance, total))


def opencv_intrinsics(scene: Scene) -> dict:
    """Camera matrix K (pixels), distortion (zero) and image size, OpenCV's convention.

    The chief ray through the lens centre (the front and rear principal points
    for a thick or compound lens) maps a point X right, Y up, Z in front to
    ``u = S_I X / Z`` on the upright image, so ``fx = S_I / pitch_u`` with ``S_I``
    the film distance from the rear principal plane; OpenCV's pixel centres are
    at integers with y down, so ``cx = (width/2 - shift_u)/pitch_u - 1/2`` and
    ``cy = (height/2 + shift_v)/pitch_v - 1/2``. Valid for an untilted film.
    """
    model = scene.camera.model
    film = model.film
    w, h = film.pixels
    pitch_u, pitch_v = film.width / w, film.height / h
    s_i = model.rear_image_distance()
    fx, fy = s_i / pitch_u, s_i / pitch_v
    cx = (film.width / 2 - film.shift[0]) / pitch_u - 0.5
    cy = (film.height / 2 + film.shift[1]) / pitch_v - 0.5
    out = {"camera_matrix": [[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]], "dist_coeffs": [0.0] * 5,
           "image_size": [w, h]}
    if film.readout != "upright":
        out["note"] = "as_formed readout: the image is rotated by 180 degrees (K applies to the upright image)"
    if any(film.tilt):
        out["note"] = "tilted film: the mapping is a homography, not a pinhole projection; K is for the untilted film"
    return out


class _Missing:
    """Collects the predictions that cannot be made for a scene, each with its reason."""

    def __init__(self):
        self.entries: dict[str, str] = {}

    def note(self, key: str, reason: str) -> None:
        self.entries[key] = reason

    def attempt(self, entry: dict, key: str, where: str, compute) -> None:
        """``entry[key] = compute()``, or a missing entry ``where`` naming the ValueError's message."""
        try:
            entry[key] = compute()
        except ValueError as error:
            self.note(where, str(error))


def predictions(scene: Scene) -> dict:
    """The analytic predictions of the sidecar (lengths in mm, angles in degrees), for the scene as set up.

    Computed before a render (so that a scene's errors surface before any work): a prediction that
    cannot be made for this set-up (a film in front of or behind focus has no in-focus object distance;
    a lens analysis that finds no real ray) is left out and listed under ``"missing"`` (its key, dotted as
    in a sweep's columns, and the reason): it never stops a render. A defocused film is a legitimate
    set-up: the blur and the (chief-ray) magnification of each object's defocused image are predicted as
    for a focused one.

    ``focus_distance_mm`` is measured from the camera origin, as the scene key ``camera.focus_distance``;
    ``focus_distance_from_front_principal_plane_mm`` and each object's ``depth_mm`` from the front principal
    plane (the S_O of the lens equation).

    Examples
    --------
    >>> import imageform as imf
    >>> scene = imf.load_scene({"camera": {"type": "thin_lens", "focal_length": 50, "f_number": 4,
    ...     "image_distance": 45, "film": {"width": 4, "height": 4, "pixels": [4, 4]}},
    ...     "objects": [{"type": "point", "center": [0, 0, 1000], "radius": 0.1, "luminance": 1}]})
    >>> out = predictions(scene)
    >>> out["focus_distance_mm"], sorted(out["missing"])
    (None, ['focus_distance_mm', 'magnification_at_focus'])
    >>> round(out["objects"][0]["blur_circle_diameter_mm"], 6)    # D |1 - S_I/S_I'| = 12.5 (1 - 45/(1000/19))
    1.8125
    """
    model = scene.camera.model
    film = model.film
    kind = model.kind
    missing = _Missing()
    s_i = model.rear_image_distance()
    out = {"camera": kind,
           "image_distance_mm": model.image_distance / MM,
           "field_of_view_deg": [math.degrees(2 * math.atan(film.width / 2 / s_i)),
                                 math.degrees(2 * math.atan(film.height / 2 / s_i))]}
    if kind == "lens":
        out["camera"] = _lens_camera_predictions(model, missing)
    focus_pp = model.focus_distance_from_front_principal_plane()
    if kind != "pinhole":
        focus = model.focus_distance_from_origin()
        real_focus = focus_pp > 0
        out |= {"focal_length_mm": model.focal_length / MM, "f_number": model.f_number(),
                "focus_distance_mm": focus / MM if real_focus and math.isfinite(focus) else None,
                "focus_distance_from_front_principal_plane_mm": focus_pp / MM if real_focus and
                math.isfinite(focus_pp) else None,
                "image_distance_from_rear_principal_plane_mm": s_i / MM}
        if real_focus:
            out["magnification_at_focus"] = 0.0 if math.isinf(focus_pp) else \
                float(pinhole.magnification(focus_pp, s_i))
        else:
            reason = (f"no real object is in focus: the film is {s_i / MM:.6g} mm behind the rear principal plane "
                      f"and the focal length is {model.focal_length / MM:.6g} mm, so only a virtual object "
                      f"({focus_pp / MM:.6g} mm) would be sharp; every object is imaged defocused")
            missing.note("focus_distance_mm", reason)
            missing.note("magnification_at_focus", reason)
        planes = model.principal_planes()
        out["principal_planes_mm"] = [planes[0] / MM, planes[1] / MM]
        (ep_z, ep_d), (xp_z, xp_d) = model.entrance_pupil(), model.exit_pupil()
        out["aperture_stop"] = model.aperture_stop()
        out["entrance_pupil"] = {"depth_mm": ep_z / MM, "diameter_mm": ep_d / MM}
        out["exit_pupil"] = {"depth_mm": xp_z / MM, "diameter_mm": xp_d / MM}
    objects = []
    for i, spec in enumerate(scene.objects):
        where = f"objects.{i}"
        depth = model.object_distance_from_front_principal_plane(object_depth(scene, spec.center))
        entry = {"index": i, "type": spec.type, "depth_mm": depth / MM}
        objects.append(entry)
        if not depth > 0:
            missing.note(f"{where}", f"the object's centre lies {-depth / MM:.6g} mm behind the camera's "
                         "aperture (front principal plane): nothing is predicted for it")
            continue
        if spec.type == "mesh" or getattr(spec, "depth", None) is not None:
            # a mesh (or an RGB-D picture) has no one depth or facing: its centre is only where it was placed
            reason = ("a mesh's surfaces lie at many depths and facings; magnification and illuminance are "
                      "predicted for planes, disks, spheres, boxes and points")
            missing.note(f"{where}.magnification", reason)
            missing.note(f"{where}.on_axis_illuminance_exact", reason)
            continue
        entry["magnification"] = float(pinhole.magnification(depth, s_i))  # eq. (4): the chief ray
        lum = object_luminance(scene, spec)
        if lum is not None and not model.ideal and spec.type != "point":
            # film illuminance where the object fills the view through the stop (seen as the exit pupil)
            entry["luminance"] = lum
            missing.attempt(entry, "on_axis_illuminance_exact", f"{where}.on_axis_illuminance_exact",
                            lambda lum=lum: model.on_axis_illuminance(lum))
            # eq. (27); = eq. (7) for the pinhole, (28) at focus
            entry["on_axis_illuminance_paraxial"] = model.on_axis_illuminance_paraxial(lum)
        if spec.type != "point":
            continue
        entry["geometric_image_diameter_mm"] = 2 * abs(float(pinhole.image_radius(spec.radius, depth, s_i))) / MM
        if kind == "pinhole" and not model.ideal:
            entry["blur_circle_diameter_mm"] = float(pinhole.blur_circle_diameter(
                model.aperture_diameter, depth, s_i)) / MM
        elif kind in ("thin_lens", "thick_lens"):
            point_image = float(thin_lens.image_distance(model.focal_length, depth))
            entry["blur_circle_diameter_mm"] = float(depth_of_field.blur_circle_diameter(
                model.aperture_diameter, s_i, point_image)) / MM
            # the image's second-moment (uniform-disk-equivalent) diameter: the cos^4-weighted blur circle
            # and the source's own image add in quadrature (second moments of a convolution add)
            rms = float(depth_of_field.blur_spot_rms_diameter(model.aperture_diameter, s_i, point_image)) / MM
            entry["spot_rms_diameter_mm"] = math.hypot(rms, entry["geometric_image_diameter_mm"])
            entry["in_focus"] = bool(math.isclose(depth, focus_pp, rel_tol=1e-9))
        elif kind == "lens":
            if any(film.tilt):
                missing.note(f"{where}.real_ray_spot_rms_diameter_mm", "the real-ray spot is predicted for an "
                             "untilted film only")
                continue
            try:
                entry |= _lens_point_predictions(scene, spec)
            except ValueError as error:      # RayAimingError and the like: no real ray reaches this point
                missing.note(f"{where}.real_ray_spot_rms_diameter_mm", str(error))
                continue
            # the source's own (paraxial) image adds in quadrature, as for the thin lens
            entry["spot_rms_diameter_mm"] = math.hypot(entry["real_ray_spot_rms_diameter_mm"],
                                                       entry["geometric_image_diameter_mm"])
    out["objects"] = objects
    out["missing"] = missing.entries
    return out


def _lens_camera_predictions(model, missing: _Missing) -> dict:
    """A real lens's first-order data (contract keys, mm) and the sampling efficiency of its camera rays."""
    fo = model.first_order()
    data = {"type": "lens", "name": model.prescription.name, **fo.as_mm(),
            "image_distance": model.image_distance / MM}
    focus = model.focus_distance_from_origin()          # from the front vertex, as lens.working_f_number takes it
    if model.focus_distance_from_front_principal_plane() > 0:
        missing.attempt(data, "working_f_number", "camera.working_f_number",
                        lambda: float(real_lens.working_f_number(model.prescription, focus)))
    else:
        missing.note("camera.working_f_number", "no real object is in focus on this film (see focus_distance_mm)")
    missing.attempt(data, "camera_ray_efficiency", "camera.camera_ray_efficiency",
                    lambda: sampling_efficiency(model))
    return data


def _lens_point_predictions(scene: Scene, spec) -> dict:
    """Real-ray spot of a point source through a lens: RMS diameter (2 sqrt 2 x RMS radius, the uniform disk of that
    second moment, as ``spot.diameter`` is measured) and centroid on the upright film (mm)."""
    model = scene.camera.model
    film = model.film
    matrix = world_from_camera_matrix(scene.camera.position, scene.camera.look_at, scene.camera.up)
    local = matrix[:3, :3].T @ (np.asarray(spec.center, float) - np.asarray(scene.camera.position, float))
    x, y, z_lens = local[0], local[1], -local[2]
    r = math.hypot(x, y)
    psi = math.atan2(x, y)
    z_film = -model.film_z
    rms, centroid = real_lens.spot_rms_radius(model.prescription, ("point", (0.0, r, z_lens)), z_film)
    cx, cy = centroid[1] * math.sin(psi) + centroid[0] * math.cos(psi), centroid[1] * math.cos(psi) - \
        centroid[0] * math.sin(psi)
    centre, e_a, e_b, _ = film.frame(model.film_z)
    q = np.array([cx, cy, model.film_z]) - centre
    u = film.readout_sign * float(np.dot(q, e_a)) + film.shift[0]
    v = film.readout_sign * float(np.dot(q, e_b)) + film.shift[1]
    return {"real_ray_spot_rms_diameter_mm": real_lens.disk_diameter_from_rms(rms) / MM,
            "real_ray_centroid_mm": [u / MM, v / MM]}


def scene_warnings(scene: Scene, integrator: str) -> list[str]:
    """Degenerate scenes that render but record nothing useful: each a one-line warning."""
    out = []
    emissive = any(o.luminance is not None or (o.pattern is not None and o.emissive) for o in scene.objects)
    emissive |= scene.mitsuba is not None      # a [mitsuba] file may hold area lights (not looked into)
    if scene.render.max_depth == 0:
        out.append("render.max_depth = 0: no light reaches the film, every pixel will be 0 (use >= 1; 2 for "
                   "reflectors lit by [[lights]])")
    elif scene.render.max_depth == 1 and not emissive and integrator != "ptracer":
        out.append("render.max_depth = 1 with no self-luminous object: reflectors are not lit, the film will be "
                   "black (use max_depth >= 2)")
    position = np.asarray(scene.camera.position, float)
    for i, spec in enumerate(scene.objects):
        centre = np.asarray(spec.center, float)
        inside = False
        if spec.type == "sphere":
            inside = np.linalg.norm(position - centre) < spec.radius
        elif spec.type == "box":
            normal = np.asarray(spec.normal, float)
            up = np.asarray(spec.up, float)
            up = up - np.dot(up, normal) * normal
            up /= np.linalg.norm(up)
            right = np.cross(up, normal)
            local = np.array([np.dot(position - centre, axis) for axis in (right, up, normal)])
            inside = bool(np.all(np.abs(local) < np.asarray(spec.size) / 2))
        if inside:
            out.append(f"the camera lies inside objects[{i}] (a closed {spec.type}): the film sees only its "
                       "inside")
    model = scene.camera.model
    film = model.film
    pitch = min(film.width / film.pixels[0], film.height / film.pixels[1])
    if model.rear_image_distance() < pitch:
        out.append(f"the film is {model.rear_image_distance() / MM:.3g} mm behind the lens, less than one pixel "
                   f"({pitch / MM:.3g} mm): every object images into a fraction of a pixel")
    return out
