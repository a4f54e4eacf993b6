"""
The ColorChecker through a camera: the chart scene, its patches on the film, the fitted matrix, the report
========================================================================================================

What ``imageform colorchecker CAMERA.toml`` does, in functions the validation calls too:

1. :func:`chart_scene`: the camera's ``[render]``, ``[camera]``, ``[sensor]`` and ``[isp]`` looking at the
   ``colorchecker`` object, centred on the axis at the focus distance (or :data:`FALLBACK_FOCAL_LENGTHS`
   focal lengths where the camera focuses at infinity), sized so that the chart fills :data:`FILL` of the
   film, under a ``uniform`` light of the illuminant's spectrum;
2. :func:`patch_windows`: each patch's square on the film, through the camera's pinhole mapping (OpenCV
   intrinsics of the sidecar: the chief ray through the principal points), :data:`WINDOW` of the patch's side
   (the patch interior: the lens blur and the demosaicing's reach stay outside it);
   :func:`chart_blur` checks, before the render, that the camera's blur leaves each measured square seeing
   only its patch; a calibration from unresolved patches is written with ``valid: false`` and the reason;
3. :func:`expose_for_chart`: the render's electron rates (``S.R``, ``S.G``, ``S.B``) are linear in the light, so
   they are scaled to put the white patch's largest channel at :data:`WHITE_LEVEL` of the full well and exposed
   again through the sensor (the same noise model, no new render);
4. :func:`measure_chart`: the image processing up to white-balanced camera RGB (black level, the illuminant's
   white balance, demosaicing), the patch means, the CCM fitted on them (constrained least squares in linear
   sRGB, rows summing to one; :func:`imageform.isp.ccm.fit_ccm`), and the measured and reference L*a*b* with
   their Delta E 2000 (:mod:`imageform.isp.colorchecker`);
5. :func:`write_colorchecker`: ``ccm.json``, ``report.json`` and ``chart.png``.

References
----------
:cite:`McCamy1976` C. S. McCamy, H. Marcus, J. G. Davidson, "A color-rendition chart", J. Appl. Photogr. Eng.
2 (1976) 95-99.
"""

from __future__ import annotations

import copy
import json
import math
import tomllib
import warnings
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from .. import spectra
from .._atomic import write_text_atomic
from ..figures.colorchecker import draw_chart
from ..image import Image
from ..isp import colorchecker
from ..isp.ccm import fit_ccm, is_imageform_ccm, white_balance_from_illuminant, write_ccm
from ..isp.picture import is_imageform_picture
from ..isp.pipeline import camera_rgb
from ..isp.settings import IspSettings
from ..jsonio import json_text
from ..optics import depth_of_field, diffraction, pinhole, thin_lens
from ..outputs import Output, check_outputs
from ..scene import load_scene
from ..scene.builders import colorchecker_patches
from ..scene.predict import opencv_intrinsics
from ..scene.render import render
from ..scene.schema import SceneError
from ..sensor.model import COLOUR_CHANNELS, expose

__all__ = ["chart_scene", "patch_windows", "expose_for_chart", "measure_chart", "ChartMeasurement",
           "write_colorchecker", "FILL", "WINDOW", "WHITE_LEVEL", "CHART_SIZE_MM", "FALLBACK_FOCAL_LENGTHS",
           "chart_report", "CHART_FILES", "render_chart", "spectral_floor", "WRITTEN_BY", "patch_means",
           "fit_patches", "chart_blur", "BLUR_WAVELENGTH", "DEMOSAIC_REACH"]

CHART_SIZE_MM = (279.0, 190.0)
"""The chart's outside size (mm), the contract's example: aspect 1.47 (a 6 x 4 patch grid on its black ground)."""
FILL = 0.85
"""Share of the film's width (or height, whichever binds) the chart's image covers."""
WINDOW = 0.7
"""Share of a patch's side measured, centred on the patch (its interior: 15 % of the side stays clear of each
edge, beyond the lens blur of a focused chart and the 2-pixel reach of the demosaicing at 30 pixels a side)."""
WHITE_LEVEL = 0.4
"""The white patch's brightest channel is exposed to this share of the full well (no patch saturates, the
photon noise is small)."""
FALLBACK_FOCAL_LENGTHS = 100
"""Chart distance in focal lengths where the camera focuses at infinity."""
CHART_FILES = ("ccm.json", "report.json", "chart.png")
WRITTEN_BY = "imageform colorchecker"
"""The ``written_by`` of the command's JSON files: how an existing file is recognised as its own."""
BLUR_WAVELENGTH = 700e-9
"""The wavelength (m) of the diffraction blur :func:`chart_blur` counts: the red end of the visible band the
chart's colours are measured over (the largest Airy pattern of it)."""
DEMOSAIC_REACH = 2
"""Pixels a demosaiced pixel reaches on each side (Malvar's and Menon's filters,
:data:`imageform.isp.pipeline.EDGE_PAD`; bilinear reaches 1)."""


def _resolve(raw: dict, base: Path | None) -> dict:
    """The file paths of a scene table made absolute (a prescription, a CSV of curves, a ccm.json)."""
    data = copy.deepcopy(raw)
    if base is None:
        return data
    for table, key in (("camera", "prescription"), ("sensor", "spectral_sensitivity"), ("isp", "ccm")):
        value = data.get(table, {}).get(key) if isinstance(data.get(table), dict) else None
        if isinstance(value, str) and value not in ("inline", "auto") and not Path(value).is_absolute() \
                and (base / value).exists():
            data[table][key] = str(base / value)
    return data


def chart_scene(camera, illuminant: str = "D65", *, illuminance: float = 1000.0, pixels=None):
    """The scene of the ColorChecker in front of ``camera`` (a scene file path or dict with a [sensor]).

    Returns a resolved :class:`~imageform.scene.schema.Scene`; ``pixels``: override the film's pixel count
    (the film's size kept).
    """
    colorchecker.check_illuminant(illuminant)
    if isinstance(camera, dict):
        raw, base = dict(camera), None
    else:
        path = Path(camera)
        try:
            raw = tomllib.loads(path.read_text(encoding="utf-8-sig"))
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
            raw = None
        # the loader's one-line errors for the file, its keys and its objects; a camera file needs no
        # [[objects]] (the chart replaces them): its other tables are checked with the chart below
        if raw is None or raw.get("objects") or "mitsuba" in raw:
            load_scene(path)
        raw, base = tomllib.loads(path.read_text(encoding="utf-8-sig")), path.resolve().parent
    data = _resolve(raw, base)
    if "sensor" not in data:
        raise SceneError("camera: a [sensor] table is required (the chart is measured from its DN)")
    if pixels is not None:
        data.setdefault("camera", {}).setdefault("film", {})["pixels"] = list(pixels)
    probe = load_scene({**data, "objects": [{"type": "plane", "center": [0, 0, 1000], "size": [1, 1],
                                              "luminance": 1}], "lights": []})
    camera_spec = probe.camera
    model = camera_spec.model
    if probe.sensor.sensitivity is None:
        raise SceneError("sensor.spectral_sensitivity is required: the ColorChecker is measured through the "
                         "sensor's spectral curves")
    position = np.asarray(camera_spec.position, float)
    forward = np.asarray(camera_spec.look_at, float) - position
    forward /= np.linalg.norm(forward)
    focus = model.focus_distance_from_origin() if model.kind != "pinhole" else math.inf
    distance = focus if math.isfinite(focus) and focus > 0 else FALLBACK_FOCAL_LENGTHS * _focal_length(model)
    s_i = model.rear_image_distance()
    film = model.film
    scale = s_i / distance                                 # image size per object size (chief ray)
    width = FILL * min(film.width, film.height * CHART_SIZE_MM[0] / CHART_SIZE_MM[1]) / scale
    size = [width / 1e-3, width * CHART_SIZE_MM[1] / CHART_SIZE_MM[0] / 1e-3]
    centre = (position + distance * forward) / 1e-3
    up = np.asarray(camera_spec.up, float)
    data["objects"] = [{"type": "colorchecker", "center": centre.tolist(), "size": size,
                        "normal": (-forward).tolist(), "up": up.tolist()}]
    data["lights"] = [{"type": "uniform", "illuminance": float(illuminance), "spectrum": illuminant}]
    return load_scene(data, name=f"colorchecker_{illuminant}")


def _focal_length(model) -> float:
    for name in ("focal_length", "effective_focal_length"):
        value = getattr(model, name, None)
        value = value() if callable(value) else value
        if value:
            return float(value)
    return float(model.rear_image_distance())


def chart_blur(scene) -> dict:
    """Whether the camera resolves the chart's patches: its blur on the film against a patch's image, before
    the render.

    The bound. A patch's image has side ``s`` (its side times ``S_I / z``, the chief-ray scale of
    :func:`patch_windows`, ``z`` the chart's depth); its measured square is :data:`WINDOW` ``s`` around its
    centre, so the square's edge is ``(1 - WINDOW) s / 2`` from the patch's edge. A pixel of pitch ``p`` in it
    integrates ``p / 2`` beyond its centre, demosaicing mixes in :data:`DEMOSAIC_REACH` pixels on each side
    (none for ``cfa = "none"``), and the camera spreads a point over a disk of diameter ``b``. The supports of a
    convolution add, so every measured pixel sees only its patch when

        b / 2 + (DEMOSAIC_REACH + 1/2) p <= (1 - WINDOW) s / 2,   i.e.   b <= b_max = (1 - WINDOW) s - (2 R + 1) p.

    ``b`` is the geometric blur of a point of the chart's plane (on the axis) plus, where the camera renders
    diffraction (``camera.diffraction = true``), the diameter of the Airy pattern's first dark ring
    ``2 x 1.21967 lambda N_w`` at :data:`BLUR_WAVELENGTH` (83.8 % of its power,
    :func:`imageform.optics.diffraction.airy_first_zero_radius`), ``N_w`` the working f-number of the cone from
    the exit pupil to the film: the sum bounds the support of their convolution. The geometric blur: the
    pinhole's ``d (1 + S_I / S_O)`` (:func:`imageform.optics.pinhole.blur_circle_diameter`); a lens's paraxial
    defocus blur through its exit pupil (:func:`imageform.optics.depth_of_field.blur_circle_diameter`), 0 for
    the chart at the focus distance (a real lens's aberrations are not counted: the bound is necessary, not
    sufficient). A calibration from patches with ``b > b_max`` is a mix of each patch with the black ground
    and its neighbours: it is marked invalid.

    Returns ``geometric_m``, ``diffraction_m``, ``blur_m`` (``b``), ``patch_m`` (``s``), ``pixel_m`` (``p``),
    ``allowed_m`` (``b_max``), ``valid`` and ``reason`` (None, or one line).
    """
    model = scene.camera.model
    chart = next(o for o in scene.objects if o.type == "colorchecker")
    position = np.asarray(scene.camera.position, float)
    forward = np.asarray(scene.camera.look_at, float) - position
    forward /= np.linalg.norm(forward)
    depth = float(np.dot(np.asarray(chart.center, float) - position, forward))
    if model.kind == "pinhole":
        geometric = 0.0 if model.ideal else float(pinhole.blur_circle_diameter(
            model.aperture_diameter, depth, model.image_distance))
        cone = (model.image_distance, model.aperture_diameter)
    else:
        s_o = model.object_distance_from_front_principal_plane(depth)
        z_image = model.principal_planes()[1] - float(thin_lens.image_distance(model.focal_length, s_o))
        z_pupil, pupil = model.exit_pupil()
        geometric = float(depth_of_field.blur_circle_diameter(pupil, z_pupil - model.film_z, z_pupil - z_image))
        cone = (z_pupil - model.film_z, pupil)
    spread = 0.0
    if model.diffraction:
        working_f = diffraction.working_f_number(cone[1] / (2.0 * cone[0]))
        spread = 2.0 * float(diffraction.airy_first_zero_radius(BLUR_WAVELENGTH, working_f))
    film = model.film
    pitch = film.width / film.pixels[0]
    side = colorchecker_patches(chart)[0]["side"] * model.rear_image_distance() / depth
    reach = DEMOSAIC_REACH if scene.sensor is not None and scene.sensor.cfa != "none" else 0
    allowed = (1.0 - WINDOW) * side - (2 * reach + 1) * pitch
    blur = geometric + spread
    valid = blur <= allowed
    reason = None if valid else (
        f"the patches are not resolved: the camera's blur on the film is {blur / 1e-3:.3g} mm (geometric "
        f"{geometric / 1e-3:.3g} mm + diffraction {spread / 1e-3:.3g} mm) against at most {allowed / 1e-3:.3g} mm "
        f"for the measured {WINDOW:g} of a patch's {side / 1e-3:.3g} mm image to see only the patch (with the "
        f"pixel and {reach} pixels of demosaicing); a sharper camera (a lens focused on the chart, a smaller "
        "pinhole) or a larger film resolves them")
    return {"geometric_m": geometric, "diffraction_m": spread, "blur_m": blur, "patch_m": side, "pixel_m": pitch,
            "allowed_m": allowed, "valid": bool(valid), "reason": reason}


def patch_windows(scene) -> list[tuple[slice, slice]]:
    """For each patch (standard order) the rows and columns of its measured square on the film
    (:data:`WINDOW` of its side around its image, through the camera's OpenCV intrinsics)."""
    chart = next(o for o in scene.objects if o.type == "colorchecker")
    k = np.asarray(opencv_intrinsics(scene)["camera_matrix"], float)
    camera = scene.camera
    position = np.asarray(camera.position, float)
    forward = np.asarray(camera.look_at, float) - position
    forward /= np.linalg.norm(forward)
    up = np.asarray(camera.up, float)
    up = up - np.dot(up, forward) * forward
    up /= np.linalg.norm(up)
    right = np.cross(forward, up)                          # the contract: right = forward x up
    w, h = camera.model.film.pixels
    flip = camera.model.film.readout != "upright"
    windows = []
    for patch in colorchecker_patches(chart):
        d = np.asarray(patch["center"], float) - position
        z = float(np.dot(d, forward))
        col = k[0, 0] * np.dot(d, right) / z + k[0, 2]
        row = k[1, 2] - k[1, 1] * np.dot(d, up) / z          # OpenCV rows grow downwards
        if flip:
            col, row = w - 1 - col, h - 1 - row
        half = 0.5 * WINDOW * patch["side"] * k[0, 0] / z
        if half < 1.5:
            raise ValueError(f"camera.film.pixels = [{w}, {h}] is out of range for the chart: a patch's measured "
                             f"square would be {2 * half:.1f} pixels wide; give at least "
                             f"{math.ceil(w * 3 / (2 * half))} pixels across")
        r0, r1 = int(math.ceil(row - half)), int(math.floor(row + half)) + 1
        c0, c1 = int(math.ceil(col - half)), int(math.floor(col + half)) + 1
        if r0 < 0 or c0 < 0 or r1 > h or c1 > w:
            raise ValueError(f"patch {patch['name']!r} falls outside the film: the chart does not fit")
        windows.append((slice(r0, r1), slice(c0, c1)))
    return windows


def expose_for_chart(image, scene, seed: int = 0, scale: float | None = None):
    """The DN of the chart with the white patch's brightest channel at :data:`WHITE_LEVEL` of the full well:
    ``(dn, light_scale)`` (module docstring, step 3); ``image``: an Image or an H x W x 3 array of the
    ``S.R``, ``S.G``, ``S.B`` rates; ``scale``: the light's factor as given (batches of one render share it)."""
    sensor = scene.sensor
    if isinstance(image, np.ndarray):
        rates = [image[..., k].astype(np.float64) for k in range(3)]
        u, v = scene.camera.model.film.pixel_centres()
        u, v, metadata = np.asarray(u) / 1e-3, np.asarray(v) / 1e-3, {"imageform:quantity": "irradiance"}
    else:
        rates = [image.channel(c).astype(np.float64) for c in COLOUR_CHANNELS]
        u, v, metadata = image.u, image.v, dict(image.metadata)
    if scale is None:
        rows, cols = patch_windows(scene)[colorchecker.WHITE_PATCH]
        white = max(float(r[rows, cols].mean()) for r in rates)
        if not white > 0:
            raise ValueError("the white patch renders black: the chart is not lit (or not in view)")
        scale = WHITE_LEVEL * sensor.full_well / (white * sensor.exposure_time)
    data = np.stack([r * scale for r in rates], axis=-1).astype(np.float32)
    scaled = Image(data=data, channels=COLOUR_CHANNELS, u=u, v=v, metadata=metadata)
    dn = expose(scaled, sensor, seed, pixel_area=scene.camera.model.film.pixel_area)
    planes = dn["DN"] if "DN" in dn else np.stack([dn[f"DN.{c}"] for c in "RGB"], axis=-1)
    return planes, scale


@dataclass
class ChartMeasurement:
    """What :func:`measure_chart` measures: per patch (24, standard order) the camera RGB means (white-balanced,
    normalised on the white patch), the fitted or given CCM, linear sRGB, measured and reference L*a*b* and
    Delta E 2000; ``gains`` of the white balance; ``se`` the camera RGB means' standard errors (pixel spread)."""

    camera: np.ndarray
    se: np.ndarray
    matrix: np.ndarray
    gains: np.ndarray
    srgb: np.ndarray
    measured_lab: np.ndarray
    reference_lab: np.ndarray
    delta_e: np.ndarray
    illuminant: str
    extra: dict = field(default_factory=dict)


def patch_means(dn, scene, illuminant: str, *, windows=None):
    """Steps 4a: white-balanced, demosaiced camera RGB averaged over each patch's window: ``(means 24 x 3, se
    24 x 3 (pixel spread), gains, record)``. Linear in the DN (a mean of frames gives the mean of these)."""
    sensor = scene.sensor
    settings = replace(scene.isp if scene.isp is not None else IspSettings(), white_balance=illuminant)
    rgb, record = camera_rgb(dn, settings, black_level=sensor.black_level, cfa=sensor.cfa,
                             sensitivity=sensor.sensitivity)
    windows = patch_windows(scene) if windows is None else windows
    blocks = [rgb[r, c].reshape(-1, 3).astype(np.float64) for r, c in windows]
    means = np.array([b.mean(axis=0) for b in blocks])
    se = np.array([b.std(axis=0, ddof=1) / math.sqrt(len(b)) for b in blocks])
    return means, se, np.asarray(record["white_balance"]["gains"], float), record


def fit_patches(camera, illuminant: str, *, matrix=None, gains=None, se=None) -> ChartMeasurement:
    """Step 4b: from the 24 camera RGB means, the CCM (fitted when ``matrix`` is None), linear sRGB, L*a*b*
    and Delta E 2000 against the references."""
    target = spectra.linear_srgb_from_xyz(colorchecker.reference_xyz(illuminant))
    # exposure is not a colour error: the camera values are scaled so that the white patch's mean channel is the
    # reference white patch's (the CCM keeps neutrals, so this is the normalisation on the white patch)
    camera = np.asarray(camera, float)
    norm = target[colorchecker.WHITE_PATCH].mean() / camera[colorchecker.WHITE_PATCH].mean()
    camera = camera * norm
    se = np.zeros_like(camera) if se is None else np.asarray(se, float) * norm
    matrix = fit_ccm(camera, target) if matrix is None else np.asarray(matrix, float)
    srgb = camera @ matrix.T
    measured = colorchecker.measured_lab(srgb, illuminant)
    reference = colorchecker.reference_lab(illuminant)
    return ChartMeasurement(camera=camera, se=se, matrix=matrix, gains=np.ones(3) if gains is None else gains,
                            srgb=srgb, measured_lab=measured, reference_lab=reference,
                            delta_e=colorchecker.delta_e_2000(measured, reference), illuminant=illuminant)


def measure_chart(dn, scene, illuminant: str, *, matrix=None, windows=None) -> ChartMeasurement:
    """Step 4 (module docstring): ``matrix`` None fits the CCM on the patches; a matrix is applied as given."""
    means, se, gains, record = patch_means(dn, scene, illuminant, windows=windows)
    m = fit_patches(means, illuminant, matrix=matrix, gains=gains, se=se)
    m.extra["demosaic"] = record["demosaic"]
    return m


def render_chart(camera, illuminant: str = "D65", *, spp=None, seed=None, pixels=None):
    """Render the chart through ``camera`` and expose it: ``(scene, image, dn, light_scale)``."""
    scene = chart_scene(camera, illuminant, pixels=pixels)
    patch_windows(scene)                                   # a film too coarse for the patches: refused first
    blur = chart_blur(scene)                               # a camera too blurred for them: warned first
    if not blur["valid"]:
        warnings.warn(f"{blur['reason']}: the calibration is marked invalid (valid = false)", stacklevel=2)
    image = render(scene, spp, seed, progress=False)
    dn, scale = expose_for_chart(image, scene, seed=scene.render.seed if seed is None else seed)
    return scene, image, dn, scale


def chart_report(m: ChartMeasurement, floor: ChartMeasurement | None = None) -> dict:
    """The ``report.json`` of a measurement: ``patches`` (name, reference_lab, measured_lab, delta_e_2000),
    ``mean``, ``max``, and the floor's (the same fit on the camera's noise-free spectral model)."""
    patches = [{"name": name, "reference_lab": m.reference_lab[i].tolist(), "measured_lab": m.measured_lab[i].tolist(),
                "delta_e_2000": float(m.delta_e[i])} for i, name in enumerate(colorchecker.PATCH_NAMES)]
    out = {"illuminant": m.illuminant, "patches": patches, "mean": float(m.delta_e.mean()),
           "max": float(m.delta_e.max()),
           "reference": "ColorChecker N Ohta under the illuminant, Bradford-adapted to D65, CIE L*a*b* (D65 white); "
                        "measured values normalised on the white patch's Y"}
    if floor is not None:
        out["floor"] = {"mean": float(floor.delta_e.mean()), "max": float(floor.delta_e.max()),
                        "note": "the same constrained CCM fit on the camera's noise-free spectral patch values "
                                "(illuminant x reflectance x per-photon curve), no render: the best a 3x3 matrix "
                                "does for these curves"}
    return out


def spectral_floor(sensitivity, illuminant: str) -> ChartMeasurement:
    """The floor: the CCM fitted on the camera's noise-free spectral patch values, no render."""
    gains = white_balance_from_illuminant(sensitivity, illuminant)
    return fit_patches(colorchecker.camera_responses(sensitivity, illuminant) * gains, illuminant, gains=gains)


def write_colorchecker(camera, folder, illuminant: str = "D65", *, spp=None, seed=None, force=False) -> dict:
    """``imageform colorchecker``: render, measure and write ``DIR/ccm.json``, ``report.json``, ``chart.png``
    (every output checked before the render); returns the report with ``files``."""
    folder = Path(folder)
    inputs = [] if isinstance(camera, dict) else [Path(camera)]
    planned = [Output(folder / "ccm.json", "ccm.json", is_imageform_ccm),
               Output(folder / "report.json", "report.json", _is_ours_json),
               Output(folder / "chart.png", "chart.png", _is_ours_png)]
    if folder.exists() and not folder.is_dir():
        raise ValueError(f"--output = {str(folder)!r} is not a folder: give a new or existing folder")
    ccm_path, report_path, chart_path = check_outputs(planned, inputs, force=force)   # written to these
    scene, image, dn, scale = render_chart(camera, illuminant, spp=spp, seed=seed)
    m = measure_chart(dn, scene, illuminant)
    floor = spectral_floor(scene.sensor.sensitivity, illuminant)
    name = str(camera) if not isinstance(camera, dict) else "(dict)"
    blur = chart_blur(scene)
    validity = {"valid": blur["valid"], "reason": blur["reason"]}
    report = validity | chart_report(m, floor) | {"written_by": WRITTEN_BY, "camera": name,
                                       "resolution": {k: v for k, v in blur.items() if k.endswith("_m")},
                                       "sensitivity": scene.sensor.sensitivity.name,
                                       "render": {"spp": int(image.metadata["imageform:spp"]),
                                                  "seed": int(image.metadata["imageform:seed"]),
                                                  "variant": image.metadata["imageform:variant"],
                                                  "light_scale": scale}}
    folder.mkdir(parents=True, exist_ok=True)
    fitted_on = "the rendered ColorChecker (patch means), constrained least squares in linear sRGB, rows summing to one"
    files = [str(write_ccm(ccm_path, m.matrix, m.gains, illuminant, scene.sensor.sensitivity.name, force=force,
                           written_by=WRITTEN_BY, fitted_on=fitted_on,
                           delta_e_2000={"mean": report["mean"], "max": report["max"]}, **validity))]

    files.append(str(write_text_atomic(report_path, json_text(report))))
    files.append(str(draw_chart(m, chart_path)))
    return report | {"files": files}


def _is_ours_json(path) -> bool:
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, ValueError, UnicodeDecodeError):
        return False
    return isinstance(data, dict) and data.get("written_by") == WRITTEN_BY


def _is_ours_png(path) -> bool:
    return is_imageform_picture(path)
