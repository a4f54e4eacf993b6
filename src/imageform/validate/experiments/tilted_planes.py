"""
Tilted planes: Scheimpflug, Example 4, eqs. (23)-(26)
=====================================================
"""

from __future__ import annotations

import math

import numpy as np

from ... import measure
from ...optics import imaging_3d, thin_lens, tilted_planes
from ...scene.schema import load_scene
from ..claims import Outcome, claim
from ..harness import Settings, point_source, render_batches, through_focus_apex, world
from ..registry import experiment
from .common import MM

__all__ = ['scheimpflug']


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


@experiment(claims=("scheimpflug", "eq23c", "eq25e", "eq25d", "eq26a", "eq26b", "eq26c", "eq23a", "eq23b", "eq24a",
                    "eq24b", "eq25a", "eq25b", "eq25c", "example4", "lines_map_to_lines", "tilted_not_similar"),
            figures=("scheimpflug_sharpness",))
def scheimpflug(s: Settings):
    """Example 4, Scheimpflug, lines to lines, tilted planes not similar: point sources on a floor."""
    figures: dict = {}
    from scipy import ndimage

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
        frame = load_scene(scene).camera.model.film_frame()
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
    figures["scheimpflug"] = {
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
    rows.append(claim("scheimpflug", "Scheimpflug film tilt: the whole tilted floor is sharp (worst excess variance "
                      f"along u; untilted film: {blur_u:.2e} mm^2, a blur of {4 * math.sqrt(abs(blur_u)):.3f} mm)",
                      measured=blur_t, stderr=blur_se, predicted=0.0, unit="mm^2", model_error=bound,
                      as_printed="tilting the object and image planes so that both intersect the principal plane in "
                                 "the same line assures perfect focus",
                      evidence_note=f"{len(sources)} point sources on the floor of Example 4; film tilted by "
                                    f"{tilt:.3f} deg "
                               "(corrected construction, errata E9-E11); excess variance var_u - var_u(source image), "
                               "the chief-ray image of each source disk (disks lying in the floor); a blur circle C "
                               "adds C^2/16; bound 0.05 pitch^2 (pixel sampling of sharp edges)",
                      untilted_excess_variance=blur_u))
    # eq. (23c): the printed rotation R_z(-theta_z) turns N_O onto x, so y.N_O = 0 and eq. (25a) divides by zero
    n_o = tilted_planes.plane_normal_from_points(a_pt * MM, b_pt * MM, c_pt * MM)
    n_printed = tilted_planes.rotation_as_printed(tilted_planes.meridional_angle_as_printed(n_o)) @ n_o
    n_printed = n_printed / np.linalg.norm(n_printed)
    rows.append(claim("eq23c", "Example 4 construction, rotation R_z(-theta_z) with theta_z = atan(N.y/N.x)",
                      measured=blur_t, stderr=blur_se, predicted=0.0, unit="mm^2 (worst excess variance)",
                      model_error=bound, evidence="derivation", as_printed="R_z(-theta_z)",
                      correct="R_z(pi/2 - theta_z): the normal goes into the y-z plane (errata E9)",
                      evidence_note=f"the printed rotation gives the unit normal ({n_printed[0]:.4f}, "
                                    f"{n_printed[1]:.1e}, "
                                    f"{n_printed[2]:.4f}): y.N_O = 0, so the hinge height of eq. (25a) is a division "
                                    "by zero and the printed construction yields no film to render; the corrected "
                                    "rotation's film renders the floor sharp (measured)"))
    # eq. (25e): the printed S_O = A.N_O/(y.N_O) is the hinge height; with eq. (25d) it puts the image of the
    # plane's axial point at a film distance that a through-focus render of that point refutes
    printed_s_o = float(tilted_planes.axial_object_depth_as_printed(a_pt * MM, b_pt * MM, c_pt * MM)) / MM
    printed_s_i = float(thin_lens.image_distance(f * MM, printed_s_o * MM)) / MM
    axial_depth = -float(tilted_planes.axial_object_depth(a_pt * MM, b_pt * MM, c_pt * MM)) / MM
    axial_camera = {"type": "thin_lens", "focal_length": f, "f_number": f_no, "image_distance": s_i,
                    "film": {"width": 1, "height": 1, "pixels": [1, 1]}}
    apex, apex_se, apex_bound = through_focus_apex(s, axial_camera, point_source(0, 0, axial_depth, 0.05), s_i,
                                                   (-0.6, -0.3, 0.3, 0.6), salt=140)
    rows.append(claim("eq25e", "Example 4: film distance of the object plane's axial point (S_O from eq. 25e, "
                      "S_I from eq. 25d)", measured=apex, stderr=apex_se, predicted=s_i, unit="mm",
                      model_error=apex_bound, printed_value=printed_s_i, as_printed="S_O = A.N_O / (y.N_O)",
                      correct="S_O = -A.N_O / (z.N_O) (errata E10)",
                      evidence_note=f"through-focus apex of a point source at the plane's axial point "
                                    f"({axial_depth:.1f} mm); the printed S_O = {printed_s_o:.1f} mm (the hinge "
                                    f"height) gives S_I = {printed_s_i:.3f} mm by eq. (25d)"))
    rows.append(claim("eq25d", "Example 4 construction, axial points S_O and S_I, S_I = f S_O/(S_O - f)",
                      measured=apex, stderr=apex_se, predicted=s_i, unit="mm", model_error=apex_bound,
                      as_printed="S_I = f S_O / (S_O - f)",
                      evidence_note="through-focus apex of the axial point (same render as eq25e), with S_O from "
                                    "the corrected eq. (25e)"))
    # eqs. (26a)-(26c): the printed composition maps the plane's axial point off the image plane
    off_plane = float(tilted_planes.tilted_plane_map_as_printed(f * MM, sol.hinge_height, sol.object_distance,
                                                                sol.image_distance, 0.0, 0.0)[2]) / MM
    for eq, text in (("eq26a", "T_O = R_x(atan(y_P/S_O)) S_z(S_O)"), ("eq26b", "T_I = S_z(-S_I) R_x(atan(-y_P/S_I))"),
                     ("eq26c", "P_I = T_I T T_O P_O")):
        rows.append(claim(eq, f"Example 4 plane-to-plane map, {text}", measured=blur_t, stderr=blur_se,
                          predicted=0.0, unit="mm^2 (worst excess variance)", model_error=bound,
                          evidence="derivation", as_printed=text,
                          correct="the homography image_from_world T world_from_object with the corrected T and plane "
                                  "frames (tilted_planes.tilted_plane_homography; errata E8, E11, E12)",
                          evidence_note=f"the printed composition maps the plane's axial point {off_plane:.3f} mm off "
                                        "the image plane (w != 0): it predicts no point on any film, so there is "
                                        "nothing to render; the corrected map's film renders the floor sharp and its "
                                        "image positions agree (lines_map_to_lines, tilted_not_similar)"))
    confirmed_parts = (
        ("eq23a", "plane normal N_O = A x B + B x C + C x A", ""),
        ("eq23b", "azimuth of the normal theta_z = atan(N.y / N.x), four-quadrant",
         " (the angle is right; eq. 23c rotates the wrong way)"),
        ("eq24a", "object plane (P - P_0) . N_O = 0", ""),
        ("eq24b", "principal plane z = 0", ""),
        ("eq25a", "hinge height y_P = A.(B x C) / (y . N_O)", " (in the frame of the corrected rotation)"),
        ("eq25b", "hinge point P_P = (0, y_P, 0)", ""),
        ("eq25c", "hinge line (P - P_P) x z = 0", ""))
    for eq, text, note in confirmed_parts:
        rows.append(claim(eq, f"Example 4 construction, {text}", measured=blur_t, stderr=blur_se, predicted=0.0,
                          unit="mm^2 (worst excess variance)", model_error=bound, as_printed=text,
                          evidence_note="a step of the construction whose film renders the whole floor sharp" + note))
    rows.append(claim("example4", "Example 4: the sharp image plane of three points", measured=blur_t, stderr=blur_se,
                      predicted=0.0, unit="mm^2 (worst excess variance)", model_error=bound,
                      as_printed="sensor in the plane containing P_P and S_I",
                      evidence_note=f"S_O = {sol.object_distance / MM:.1f} mm, S_I = {s_i:.3f} mm, tilt {tilt:.3f} "
                                    f"deg"))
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
    rows.append(claim("lines_map_to_lines", "lines map to lines on a tilted plane (5 lines of floor points)",
                      measured=worst, stderr=err, predicted=0.0, unit="mm", model_error=2 * centroid_error,
                      as_printed="object lines image into lines",
                      evidence_note="largest distance of an inner centroid from the line through the outer two, tilted "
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
    rows.append(claim("tilted_not_similar", "tilted planes are not imaged similarly: spacing ratio along a receding "
                      "line", measured=ratio, stderr=ratio_err * err, predicted=predicted_ratio, unit="",
                      model_error=ratio_err * centroid_error,
                      as_printed="geometric similarity is assured only when object and image planes are parallel",
                      evidence_note=f"nearest over farthest image spacing of 4 floor points 300-600 mm apart; the 3-D "
                                    f"map "
                               f"predicts {predicted_ratio:.4f}, a similarity would keep the object ratio "
                               f"{similar_ratio:.4f}", similar_ratio=similar_ratio))
    return Outcome(rows, figures)
