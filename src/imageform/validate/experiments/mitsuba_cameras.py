"""
imageform's cameras against Mitsuba's own, on a Mitsuba XML scene
=================================================================

A small Mitsuba 3 XML room (in metres: a diffuse back wall and floor, two BSDFs, a diffuse box and
sphere, an area light behind the camera and a small emitting panel in view) is seen through

1. Mitsuba's ``perspective`` camera and ``imageform_pinhole`` with the same ``lookat`` and field of view;
2. Mitsuba's ``thinlens`` and ``imageform_thin_lens`` with the same focus distance and aperture;

and the plain plugin is compared with the scene-file path (3).

The built-in cameras give radiance ``L`` per pixel (a ray's weight is 1); imageform's give film irradiance.
For a film point ``x`` seeing uniform radiance through an aperture of radius ``a`` at ``S_I`` the irradiance
is ``pi L F(a, S_I, r)`` with ``F`` the exact view factor of the aperture disk from the film point at radius
``r`` (``optics.illuminance.film_illuminance_exact``, Howell B-13); for a small hole
``pi F -> pi a^2 cos^4(phi) / S_I^2``. The built-in camera renders on a film 8x finer (8x8 sub-pixels per
imageform pixel) so that ``P_j = mean_sub(L_sub * factor(r_sub))`` predicts imageform's pixel ``j`` with the
factor's variation inside the pixel resolved:

- sub-pixel term: the factor varies inside a sub-pixel by at most ``max |w_corner - w_centre| / w_centre``
  (``w`` is monotonic in ``r``), a rigorous bound on ``|ours/P - 1|`` per pixel;
- hole blur (pinhole): a hole of diameter ``d`` blurs a scene point at ``S_O`` into a disk of
  ``b = d (1 + S_I / S_O)``; energy crosses a pixel's border only within ``b/2`` of it, so
  ``|ours/P - 1| <= 2 (b / p) C_j`` with ``C_j = (max - min) / mean`` of the built-in's sub-pixels of the
  pixel and its neighbours;
- aperture weighting (thin lens): imageform weights the aperture points of a film point by
  ``w(y) = cos^4(theta) / S_I^2``, ``thinlens`` uniformly: where the radiance seen through the aperture varies
  (a defocused edge) the two means differ by at most ``(sqrt(rho) - 1) / (sqrt(rho) + 1)`` of that variation,
  ``rho = w_max / w_min`` over the aperture (the extreme of a two-valued weighted mean); the variation is taken
  as ``C_j`` over the blur circle of the farthest object (the built-in's own image of that neighbourhood).

References
----------
:cite:`Howell2010` J. R. Howell, *A Catalog of Radiation Heat Transfer Configuration Factors*, B-13.
:cite:`Jakob2022` Mitsuba 3 plugin reference: ``perspective``, ``thinlens`` (a uniform aperture sample, the ray
through the focal-plane point of the pixel's chief ray).
"""

from __future__ import annotations

import math

import numpy as np

from ... import cameras
from ... import mitsuba as plain
from ...optics import illuminance
from ...scene.builders import scene_entries
from ...scene.render import render
from ...scene.schema import load_scene
from ...units import MM
from ...variants import select_variant
from ..claims import Outcome, claim
from ..harness import Settings
from ..registry import experiment

__all__ = ["mitsuba_perspective", "mitsuba_thinlens", "mitsuba_plugin_same_exr", "ROOM_XML"]

ROOM_XML = """<scene version="3.0.0">
    <bsdf type="diffuse" id="white"><rgb name="reflectance" value="0.7, 0.7, 0.7"/></bsdf>
    <bsdf type="roughplastic" id="plastic"><rgb name="diffuse_reflectance" value="0.3, 0.3, 0.3"/>
        <float name="alpha" value="0.3"/></bsdf>
    <shape type="rectangle"><transform name="to_world"><scale value="3.5, 2.5, 1"/>
        <rotate y="1" angle="180"/><translate z="2.5"/></transform><ref id="white"/></shape>
    <shape type="rectangle"><transform name="to_world"><scale value="3.5, 1.6, 1"/>
        <rotate x="1" angle="-90"/><translate y="-0.6" z="1.2"/></transform><ref id="plastic"/></shape>
    <shape type="cube"><transform name="to_world"><scale value="0.12"/><rotate y="1" angle="30"/>
        <translate x="-0.25" y="-0.2" z="1"/></transform><ref id="plastic"/></shape>
    <shape type="sphere"><point name="center" x="0.35" y="0.1" z="2.2"/><float name="radius" value="0.2"/>
        <ref id="white"/></shape>
    <shape type="rectangle"><transform name="to_world"><scale value="0.08, 0.05, 1"/>
        <rotate y="1" angle="180"/><translate x="0.1" y="0.25" z="1"/></transform>
        <emitter type="area"><rgb name="radiance" value="4, 4, 4"/></emitter></shape>
    <shape type="rectangle"><transform name="to_world"><scale value="1.5, 1.5, 1"/>
        <translate z="-0.6"/></transform><emitter type="area"><rgb name="radiance" value="1, 1, 1"/></emitter></shape>
    {sensor}
</scene>"""
NEAREST_M, FARTHEST_M = 0.85, 2.5    # the nearest and farthest surfaces in view (m), for the blur terms

FILM_MM = (36.0, 24.0)
PIXELS = (24, 16)
SUB = 8


def _sensor_xml(kind, params, pixels, spp, lookat='origin="0, 0, 0" target="0, 0, 1" up="0, 1, 0"'):
    values = "".join(f'<float name="{k}" value="{v!r}"/>' for k, v in params.items())
    w, h = pixels
    return (f'<sensor type="{kind}">{values}<transform name="to_world"><lookat {lookat}/></transform>'
            f'<sampler type="independent"><integer name="sample_count" value="{spp}"/></sampler>'
            f'<film type="hdrfilm"><integer name="width" value="{w}"/><integer name="height" value="{h}"/>'
            '<string name="pixel_format" value="luminance"/><string name="component_format" value="float32"/>'
            '<boolean name="sample_border" value="false"/><rfilter type="box"/></film></sensor>')


SKY_XML = """<scene version="3.0.0"><emitter type="constant"><float name="radiance" value="1"/></emitter>
    {sensor}
</scene>"""


def _render(mi, sensor_xml, spp, seed, room=ROOM_XML):
    # parallel=False: Mitsuba's parallel XML loading can order the emitters differently from one load to the
    # next, and the same seed then samples other lights (a different, equally valid picture)
    scene = mi.load_string(room.replace("{sensor}", sensor_xml), parallel=False)
    integrator = mi.load_dict({"type": "path", "max_depth": 3})
    return np.array(mi.render(scene, integrator=integrator, seed=seed, spp=spp), dtype=np.float64)[..., 0]


def _mitsuba():
    import mitsuba as mi

    mi.set_variant(select_variant("mono"))

    plain.register()
    return mi


def _film_radii(sub):
    """Film radius (m) of sub-pixel centres and corners, as (H*sub, W*sub) and (H*sub+1, W*sub+1) arrays."""
    w, h = PIXELS[0] * sub, PIXELS[1] * sub
    xs = (np.arange(w + 1) / w - 0.5) * FILM_MM[0] * MM
    ys = (np.arange(h + 1) / h - 0.5) * FILM_MM[1] * MM
    corners = np.hypot(xs[None, :], ys[:, None])
    xc, yc = (xs[:-1] + xs[1:]) / 2, (ys[:-1] + ys[1:]) / 2
    return np.hypot(xc[None, :], yc[:, None]), corners


def _factor_maps(aperture_diameter, image_distance):
    """``pi F`` at sub-pixel centres, the sub-pixel bound per imageform pixel (the largest
    ``|w_corner - w_c| / w_c`` of its sub-pixels) and ``cos^4(phi)`` at sub-pixel centres."""
    centres, corners = _film_radii(SUB)
    factor = lambda r: illuminance.film_illuminance_exact(1.0, aperture_diameter, image_distance, r)  # noqa: E731
    centre = factor(centres)
    at_corners = factor(corners)
    quads = np.stack([at_corners[:-1, :-1], at_corners[1:, :-1], at_corners[:-1, 1:], at_corners[1:, 1:]])
    sub_bound = _blocks(np.max(np.abs(quads - centre[None]) / centre[None], axis=0)).max(axis=2)
    cos4 = (image_distance**2 / (image_distance**2 + centres**2)) ** 2
    return centre, sub_bound, cos4


def _blocks(fine):
    """(H*SUB, W*SUB) -> (H, W, SUB*SUB) blocks of one imageform pixel."""
    h, w = PIXELS[1], PIXELS[0]
    return fine.reshape(h, SUB, w, SUB).transpose(0, 2, 1, 3).reshape(h, w, SUB * SUB)


def _local_contrast(fine, radius_sub):
    """``(max - min) / mean`` of the fine image over each pixel's block dilated by ``radius_sub`` sub-pixels."""
    h, w = PIXELS[1], PIXELS[0]
    out = np.zeros((h, w))
    r = int(math.ceil(radius_sub))
    for i in range(h):
        for j in range(w):
            window = fine[max(0, i * SUB - r):(i + 1) * SUB + r, max(0, j * SUB - r):(j + 1) * SUB + r]
            mean = window.mean()
            out[i, j] = (window.max() - window.min()) / mean if mean > 0 else 0.0
    return out


def _pair(s: Settings, ours_xml, theirs_xml, spp_ours, spp_theirs, salt, room=ROOM_XML):
    mi = _mitsuba()
    ours, theirs = [], []
    for b in range(s.batches):
        seed = s.seed + 131 * salt + b
        ours.append(_render(mi, ours_xml, spp_ours * s.spp_scale, seed, room))
        theirs.append(_render(mi, theirs_xml, spp_theirs * s.spp_scale, seed + 7919, room))
    return np.stack(ours), np.stack(theirs)


def _ratio_statistics(ours, predicted, mask=None):
    """Per batch the ratio of sums ``sum_j ours_j / sum_j P_j`` over the pixels (``mask``: a subset), its mean
    and SE over the batches (a ratio of sums: no bias from a noisy denominator beyond O(1/samples)); per pixel
    the ratio of the batch means and its SE over the batches."""
    b = len(ours)
    mask = np.ones(ours.shape[1:], bool) if mask is None else mask
    per_batch = ours[:, mask].sum(axis=1) / predicted[:, mask].sum(axis=1)
    ratio = ours / np.where(predicted > 0, predicted, np.nan)
    mean_map = ours.mean(axis=0) / predicted.mean(axis=0)
    se_map = np.nanstd(ratio, axis=0, ddof=1) / math.sqrt(b)
    return float(per_batch.mean()), float(per_batch.std(ddof=1) / math.sqrt(b)), mean_map, se_map


@experiment(claims=("mitsuba_perspective_ratio", "mitsuba_perspective_spread"),
            figures=("mitsuba_cameras",))
def mitsuba_perspective(s: Settings):
    """A Mitsuba XML scene through ``perspective`` and ``imageform_pinhole``: the same picture, times pi(d/2)^2/S_I^2
    cos^4(phi)."""
    d_mm, s_i_mm = 0.02, 20.0
    fov = 2 * math.degrees(math.atan(FILM_MM[0] / 2 / s_i_mm))
    spp_ours, spp_theirs = 64, 16
    ours_xml = _sensor_xml("imageform_pinhole", {"unit": 1000.0, "aperture_diameter": d_mm, "image_distance": s_i_mm,
                                                 "film_width": FILM_MM[0], "film_height": FILM_MM[1]},
                           PIXELS, spp_ours)
    theirs_xml = _sensor_xml("perspective", {"fov": fov}, (PIXELS[0] * SUB, PIXELS[1] * SUB), spp_theirs)
    theirs_xml = theirs_xml.replace('<float name="fov"', '<string name="fov_axis" value="x"/><float name="fov"')
    ours, theirs = _pair(s, ours_xml, theirs_xml, spp_ours, spp_theirs, salt=1)
    a, s_i = d_mm * MM / 2, s_i_mm * MM
    exact, sub_bound, cos4 = _factor_maps(2 * a, s_i)
    constant = math.pi * a**2 / s_i**2
    small_hole = float(np.max(np.abs(exact / (cos4 * constant) - 1)))
    predicted_cos4 = np.stack([_blocks(t * cos4 * constant).mean(axis=2) for t in theirs])
    mean, se, mean_map, se_map = _ratio_statistics(ours, predicted_cos4)
    blur = d_mm * (1 + s_i_mm / (NEAREST_M * 1000))
    pitch = FILM_MM[0] / PIXELS[0]
    contrast = _local_contrast(theirs.mean(axis=0), 1)
    per_pixel = sub_bound + small_hole + 2 * blur / pitch * contrast        # rigorous bound on |ours/P_j - 1|
    weights = predicted_cos4.mean(axis=0) / predicted_cos4.mean(axis=0).sum()
    model_error = constant * float(np.sum(weights * per_pixel))            # the ratio of sums weights by P_j
    rows = [claim("mitsuba_perspective_ratio", "Mitsuba's perspective and imageform_pinhole (same lookat and "
                  "field of view) on a Mitsuba XML scene: film irradiance / (L cos^4 phi) = pi (d/2)^2 / S_I^2",
                  measured=mean * constant, stderr=se * constant, predicted=constant, unit="sr",
                  model_error=model_error, as_printed="E = pi (d/2)^2 L cos^4(phi) / S_I^2 (small hole)",
                  evidence_note=f"mean over {PIXELS[0]}x{PIXELS[1]} pixels of imageform's pixel over the mean of "
                  f"the built-in's {SUB}x{SUB} sub-pixels x cos^4 phi x pi(d/2)^2/S_I^2 (d = {d_mm} mm, S_I = "
                  f"{s_i_mm} mm), as a ratio of sums; model error (relative, P-weighted mean of per-pixel bounds): "
                  f"sub-pixel <= {sub_bound.max():.2e}, small hole {small_hole:.2e}, hole blur 2 b/p C_j "
                  f"(b = {blur * 1e3:.1f} um)")]
    # the spread: pixel by pixel, is ours/P_j - mean within its own Monte Carlo error? (ours/P_j - mean) / SE_j
    # is Student t with B - 1 degrees of freedom: its RMS is sqrt(nu / (nu - 2)), its SE sqrt(2 / n) of that
    # (Gaussian approximation); the per-pixel bounds, in units of each pixel's SE, add in quadrature at most
    normalised = (mean_map - mean) / np.maximum(se_map, 1e-300)
    spread = float(np.sqrt(np.mean(normalised**2)))
    n = normalised.size
    nu = s.batches - 1
    t_rms = math.sqrt(nu / (nu - 2))
    spread_model = float(np.sqrt(t_rms**2 + np.mean((mean_map * per_pixel / np.maximum(se_map, 1e-300)) ** 2))
                         - t_rms)
    rows.append(claim("mitsuba_perspective_spread", "the same picture pixel by pixel: the ratio map's spread about "
                      "its mean is its Monte Carlo error (RMS of (ratio - mean) / SE: Student t's)", measured=spread,
                      stderr=t_rms / math.sqrt(2 * n), predicted=t_rms, unit="1", model_error=spread_model,
                      as_printed="imageform_pinhole = perspective x constant x cos^4 phi, pixel by pixel",
                      evidence_note=f"{n} pixels, SE of each from {s.batches} batches; the model error is the RMS of "
                      "the per-pixel bounds (sub-pixel, small hole, hole blur) in units of each pixel's SE"))
    figures = {"mitsuba_cameras": {"perspective": {"builtin": theirs.mean(axis=0).tolist(),
                                                   "imageform": ours.mean(axis=0).tolist(),
                                                   "ratio": (mean_map * constant).tolist(),
                                                   "predicted": constant, "unit": "sr"}}}
    return Outcome(rows, figures)


@experiment(claims=("mitsuba_thinlens_ratio", "mitsuba_thinlens_view_factor"),
            figures=("mitsuba_cameras",))
def mitsuba_thinlens(s: Settings):
    """A Mitsuba XML scene through ``thinlens`` and ``imageform_thin_lens``: the same picture, defocus included,
    times the exact view factor of the aperture at each film point."""
    f_mm, f_number, focus_mm = 50.0, 1.4, 1000.0
    d_mm = f_mm / f_number
    s_i_mm = f_mm * focus_mm / (focus_mm - f_mm)
    fov = 2 * math.degrees(math.atan(FILM_MM[0] / 2 / s_i_mm))
    spp_ours, spp_theirs = 64, 16
    ours_xml = _sensor_xml("imageform_thin_lens", {"unit": 1000.0, "focal_length": f_mm, "f_number": f_number,
                                                   "focus_distance": focus_mm, "film_width": FILM_MM[0],
                                                   "film_height": FILM_MM[1]}, PIXELS, spp_ours)
    theirs_xml = _sensor_xml("thinlens", {"fov": fov, "aperture_radius": d_mm / 2000, "focus_distance":
                                          focus_mm / 1000}, (PIXELS[0] * SUB, PIXELS[1] * SUB), spp_theirs)
    theirs_xml = theirs_xml.replace('<float name="fov"', '<string name="fov_axis" value="x"/><float name="fov"')
    ours, theirs = _pair(s, ours_xml, theirs_xml, spp_ours, spp_theirs, salt=2)
    a, s_i = d_mm * MM / 2, s_i_mm * MM
    exact, sub_bound, cos4 = _factor_maps(2 * a, s_i)
    predicted = np.stack([_blocks(t * exact).mean(axis=2) for t in theirs])
    mean, se, mean_map, se_map = _ratio_statistics(ours, predicted)
    # aperture weighting: rho = w_max / w_min over the aperture for each pixel's centre
    centres, _ = _film_radii(1)
    near = np.maximum(centres - a, 0.0)
    far = centres + a
    rho = ((s_i**2 + far**2) / (s_i**2 + near**2)) ** 2
    weighting = (np.sqrt(rho) - 1) / (np.sqrt(rho) + 1)
    s_i_far = f_mm * FARTHEST_M * 1000 / (FARTHEST_M * 1000 - f_mm)
    s_i_near = f_mm * NEAREST_M * 1000 / (NEAREST_M * 1000 - f_mm)
    blur_mm = d_mm * max(abs(s_i_mm - s_i_far) / s_i_far, abs(s_i_near - s_i_mm) / s_i_near)
    pitch_sub = FILM_MM[0] / (PIXELS[0] * SUB)
    contrast = _local_contrast(theirs.mean(axis=0), blur_mm / pitch_sub)
    per_pixel = sub_bound + weighting * contrast
    weights = predicted.mean(axis=0) / predicted.mean(axis=0).sum()
    model_error = float(np.sum(weights * per_pixel))
    corner = float(illuminance.film_illuminance_exact(1.0, 2 * a, s_i, math.hypot(FILM_MM[0], FILM_MM[1]) / 2 * MM))
    axis = float(illuminance.film_illuminance_exact(1.0, 2 * a, s_i, 0.0))
    cos4_corner = (s_i**2 / (s_i**2 + (math.hypot(*FILM_MM) / 2 * MM) ** 2)) ** 2
    rows = [claim("mitsuba_thinlens_ratio", f"Mitsuba's thinlens and imageform_thin_lens (f/{f_number:g}, focused at "
                  f"{focus_mm:g} mm) on a Mitsuba XML scene: the same picture, defocus included, times the exact "
                  "view factor pi F(D/2, S_I, r) of the aperture at each film point", measured=mean, stderr=se,
                  predicted=1.0, unit="1", model_error=model_error,
                  as_printed="E(r) = pi L F(D/2, S_I, r) (Howell B-13), not a constant",
                  evidence_note=f"ratio of sums over pixels of imageform's pixels to the built-in's {SUB}x{SUB} "
                  f"sub-pixels x pi F; pi F falls from {axis:.4f} on axis to {corner:.4f} in the film corner "
                  f"(ratio {corner / axis:.3f}; cos^4 would give {cos4_corner:.3f}); model error (P-weighted mean "
                  f"of per-pixel bounds): sub-pixel <= {sub_bound.max():.2e}, aperture weighting (sqrt(rho) - 1) / "
                  f"(sqrt(rho) + 1) C_j over the blur circle ({blur_mm:.2f} mm) of the nearest and farthest surfaces")]
    # the factor itself, where nothing else varies: both cameras under a uniform sky (the built-in sees L = 1
    # exactly), the outer ring of pixels (r > 0.7 r_max) against the axis (r < 0.3 r_max)
    sky_ours, sky_theirs = _pair(s, ours_xml, theirs_xml, spp_ours, 1, salt=3, room=SKY_XML)
    radius = _film_radii(1)[0]
    r_max = radius.max()
    ring, core = radius > 0.7 * r_max, radius < 0.3 * r_max
    ratio_b = sky_ours / np.stack([_blocks(t).mean(axis=2) for t in sky_theirs])       # E / L per pixel and batch
    falloff = ratio_b[:, ring].mean(axis=1) / ratio_b[:, core].mean(axis=1)
    exact_px = _blocks(exact).mean(axis=2)
    cos4_px = _blocks(cos4).mean(axis=2)
    predicted_falloff = float(exact_px[ring].mean() / exact_px[core].mean())
    printed_falloff = float(cos4_px[ring].mean() / cos4_px[core].mean())
    bound = float(sub_bound[ring].max() + sub_bound[core].max())
    rows.append(claim("mitsuba_thinlens_view_factor", f"at f/{f_number:g} the irradiance factor follows the exact view "
                      "factor of the aperture, not a constant times cos^4 (uniform sky, outer ring against the axis)",
                      measured=float(falloff.mean()), stderr=float(falloff.std(ddof=1) / math.sqrt(len(falloff))),
                      predicted=predicted_falloff, printed_value=printed_falloff, approximation=True, unit="1",
                      model_error=bound * predicted_falloff,
                      as_printed="E = constant x L cos^4(phi) (the small-aperture limit)",
                      evidence_note=f"mean E/L of the {int(ring.sum())} pixels at r > 0.7 r_max over that of the "
                      f"{int(core.sum())} at r < 0.3 r_max; model error: the sub-pixel bounds of both sets"))
    figures = {"mitsuba_cameras": {"thinlens": {"builtin": theirs.mean(axis=0).tolist(),
                                                "imageform": ours.mean(axis=0).tolist(),
                                                "ratio": (mean_map * _blocks(exact).mean(axis=2)).tolist(),
                                                "predicted_axis": axis, "unit": "sr"}}}
    return Outcome(rows, figures)


@experiment(claims=("mitsuba_plugin_same_exr",))
def mitsuba_plugin_same_exr(s: Settings):
    """The plain-Mitsuba plugin and the scene-file path give the same EXR for the same scene."""
    # seed 0: the scene-file path's first pass is then seeded 0 too (render's pass seeds are affine in the seed
    # and the pass index), so the plain scene renders with seed 0 and no formula is repeated here
    table = {"render": {"quantity": "irradiance", "spp": 16, "seed": 0, "sampler": "independent",
                        "integrator": "path", "max_depth": 3},
             "camera": {"type": "thin_lens", "focal_length": 50, "f_number": 2, "focus_distance": 1000,
                        "position": [0, 0, 0], "look_at": [0, 0, 1000], "up": [0, 1, 0],
                        "film": {"width": 36, "height": 24, "pixels": [24, 16]}},
             "objects": [{"type": "plane", "center": [0, 0, 1000], "size": [600, 400],
                          "pattern": {"type": "checker", "period": 50}},
                         {"type": "sphere", "center": [150, 50, 1500], "radius": 100, "luminance": 2.0}],
             "lights": [{"type": "uniform", "illuminance": 3.0}]}
    scene = load_scene(table)
    image = render(scene, progress=False)
    reference = image.channel(image.channels[0]).astype(np.float32)
    mi = _mitsuba()

    camera = scene.camera
    matrix = cameras.world_from_camera_matrix(camera.position, camera.look_at, camera.up)
    matrix[:3, 0] *= -1                        # Mitsuba's camera frame: x to the picture's left
    model = camera.model
    plain = {"type": "imageform_thin_lens", "unit": 1000.0, "focal_length": 50.0, "f_number": 2.0,
             "focus_distance": 1000.0, "film_width": 36.0, "film_height": 24.0,
             "to_world": mi.ScalarTransform4f(matrix), "film": cameras.film_dict(model),
             "sampler": {"type": "independent", "sample_count": 16, "seed": 0}}
    mi_scene = mi.load_dict({"type": "scene", "integrator": {"type": "path", "max_depth": 3}, "sensor": plain,
                             **scene_entries(mi, scene)})
    if image.info["passes"] != 1:
        raise RuntimeError(f"mitsuba_plugin_same_exr: the scene-file path rendered {image.info['passes']} passes, "
                           "expected one (the film is 24 x 16 pixels at 16 spp)")
    pass_seed = 0
    film = np.array(mi.render(mi_scene, seed=pass_seed, spp=16), dtype=np.float64)
    ours = film[..., 0].astype(np.float32)
    identical = bool(np.array_equal(ours, reference))
    max_rel = float(np.max(np.abs(ours.astype(np.float64) - reference) / np.maximum(np.abs(reference), 1e-30)))
    rows = [claim("mitsuba_plugin_same_exr", "imageform_thin_lens in a plain Mitsuba dict and the scene-file path "
                  "give the same EXR pixels for the same scene, pose and seed (bit-identical)",
                  measured=max_rel, stderr=0.0, predicted=0.0, unit="1", model_error=0.0,
                  as_printed="the plain plugin is the scene-file sensor with user-facing keys",
                  evidence_note=("bit-identical" if identical else "NOT bit-identical") +
                  ": the same camera model (one validation, camera_from_table), the same float32 frame "
                  "(to_world with Mitsuba's x negated, times diag(-1, 1, 1) inside the plugin: exact), the same "
                  "sampler, seed and scene entries, so the same float32 operations")]
    return Outcome(rows, {})
