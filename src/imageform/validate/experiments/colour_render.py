"""
The colour sensor: photo-electrons per filter, and the rgb shortcut, on a ColorChecker
=====================================================================================

A ColorChecker (colour-science's ColorChecker N Ohta spectra) under a uniform light of illuminance ``E``
through an ideal thin lens in focus. A patch of reflectance ``rho(l)`` under a light of spectral irradiance
``E_e(l)`` has the spectral radiance ``rho E_e / pi``; a film point inside its image sees it through the whole
aperture, so its spectral irradiance is ``F rho E_e / pi`` with ``F = pi x`` the aperture's view factor
(:func:`~imageform.optics.illuminance.film_illuminance_exact` of a unit luminance, averaged over each pixel).

(a) **Photo-electrons per channel.** The colour sensor's filter k collects

    S_k = A F int rho(l) E_e(l) / pi  eta_k(l) l / (h c) dl         electrons per second

(:func:`~imageform.sensor.spectral.photo_electron_rate`, numpy only, no renderer), for the red, green and
blue patches in the R, G and B channels; the mean DN of the mosaic pixels under that filter is
``K S_k t + black_level`` (EMVA 1288, away from clipping). The render's ``S.R``, ``S.G``, ``S.B`` come from
Mitsuba's ``specfilm`` sampling wavelengths in proportion to the bands: an independent path to the same
integral. Model error: float32 film sums, and the 0.25 nm band nodes (a quadratic integrand read linearly:
below 1e-5, stated as 1e-5 of the value).

(b) **The rgb shortcut.** An rgb variant multiplies the patch's sRGB colour (under the scene's white, D65) by
the light's colour (illuminant A): not the colour of the product of the spectra. The spectral variant's
linear Rec. 709 R, G, B of a patch are compared with the exact integral ``F E / pi int rho A c_bar /
int A y_bar`` (c_bar: colour-science's CIE 1931 functions, to Rec. 709); the rgb variant's value is the
"printed" shortcut, and its error is stated (relative, and as CIE Delta E 2000 over the 24 patches). Model
error of the spectral value: Mitsuba's XYZ film uses its own CIE table, which differs from colour-science's
(the difference of the two integrals is computed and stated), plus the float32 sums.

References
----------
:cite:`EMVA1288` EMVA Standard 1288, release 4.0 (2021), section 2.

:cite:`Darrodi2015` M. M. Darrodi et al., J. Opt. Soc. Am. A 32(3), 381 (2015): the Nikon 5100 curves (NPL).

:cite:`CIE2004` CIE 15:2004, *Colorimetry*; CIE 142:2001 (Delta E 2000).
"""

from __future__ import annotations

import warnings

import numpy as np

from ... import _lazy, measure, spectra
from ...optics import illuminance, thin_lens
from ...scene.builders import colorchecker_patches
from ...scene.render import render
from ...scene.schema import load_scene
from ...sensor import cfa_channels, spectral
from ...spectra import GRID_NM, linear_srgb_from_xyz
from .. import bounds
from ..claims import Outcome, claim
from ..harness import Settings
from ..registry import experiment
from .common import MM, camera_table, exact_film_pixels

__all__ = ["colour_render", "chart_scene", "patch_masks", "CAMERA_SENSITIVITY"]

CAMERA_SENSITIVITY = "Nikon 5100 (NPL)"
ILLUMINANCE = 1000.0                       # lux on the chart
DISTANCE = 1000.0                          # mm
CHART_SIZE = (279.0, 190.0)                # mm
FOCAL_LENGTH, F_NUMBER = 50.0, 8.0
FILM = (16.0, 11.0, (96, 66))              # mm, mm, pixels: the whole chart (b)
WINDOW = (7.6, 2.3, (76, 23), (-3.668, -1.223))   # mm, mm, pixels, shift (mm): row 3's blue, green, red (a)
BAND_ERROR = 1e-5                          # relative: the 0.25 nm band nodes (render.BAND_STEP_NM)
TARGET_ELECTRONS = 20000.0                 # the brightest filter's mean charge: far from the 1e5 e- well
CHANNEL_PATCHES = (("R", "red"), ("G", "green"), ("B", "blue"))
LUMINOUS_EFFICACY_MAX = 683.0              # lm/W, K_m (CIE 15:2004): written here, independent of the renderer


def chart_scene(spp: int, batches: int, *, light="D65", white="D65", sensor=None, variant="auto",
                window=False) -> dict:
    """The chart under a uniform light through the thin lens (contract keys, mm); ``window``: the film on the
    blue, green and red patches only."""
    film = WINDOW if window else FILM
    camera = camera_table("thin_lens", film[0], film[1], film[2], focal_length=FOCAL_LENGTH, f_number=F_NUMBER,
                          focus_distance=DISTANCE)
    if window:
        camera["film"]["shift"] = list(WINDOW[3])
    scene = {"render": {"spp": spp, "batches": batches, "integrator": "path", "max_depth": 2, "white": white,
                        "variant": variant},
             "camera": camera,
             "objects": [{"type": "colorchecker", "center": [0, 0, DISTANCE], "size": list(CHART_SIZE)}],
             "lights": [{"type": "uniform", "illuminance": ILLUMINANCE, "spectrum": light}]}
    if sensor is not None:
        scene["sensor"] = sensor
    return scene


def patch_masks(scene, u, v, margin: float = 0.25) -> dict:
    """For each patch name the pixels whose centres lie in its image, ``margin`` (of the patch side) inside it."""
    m = abs(float(thin_lens.magnification(FOCAL_LENGTH * MM, DISTANCE * MM)))
    out = {}
    for patch in colorchecker_patches(scene.objects[0]):
        x, y = (c / MM * m for c in patch["xy"])
        half = (0.5 - margin) * patch["side"] / MM * m
        out[patch["name"]] = measure.region_mask(u, v, (x - half, x + half), (y - half, y + half))
    return out


def _render(scene_dict):
    scene = load_scene(scene_dict)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        image = render(scene, progress=False, keep_batches=True)
    return scene, image


def _film_factor(scene, image):
    model = scene.camera.model
    return exact_film_pixels(1.0, model.aperture_diameter, model.image_distance, image.u, image.v)


def _photon_rows(s: Settings):
    sensitivity = spectral.load_sensitivity(CAMERA_SENSITIVITY, quantum_efficiency=0.6)
    light = _light_spectrum()                                                     # W m^-2 nm^-1 on GRID_NM
    fine = np.linspace(spectra.GRID_NM[0], spectra.GRID_NM[-1], 4 * (len(spectra.GRID_NM) - 1) + 1)

    def radiance(patch):        # rho E_e / pi on a 0.25 nm grid: the product of the two linear interpolants
        rho = spectra.colorchecker_patch(patch)
        return np.interp(fine, spectra.GRID_NM, rho.values) * np.interp(fine, spectra.GRID_NM, light) / np.pi

    # the rates per unit view factor F and unit pixel area; exposure for TARGET_ELECTRONS in the brightest
    per_f = {name: spectral.photo_electron_rate(sensitivity, fine, radiance(name)) for _, name in CHANNEL_PATCHES}
    pixel_area = (WINDOW[0] / WINDOW[2][0]) * (WINDOW[1] / WINDOW[2][1]) * MM**2
    f_centre = float(np.pi * _view_factor_centre())
    brightest = max(per_f[name][k] for k, (_, name) in enumerate(CHANNEL_PATCHES)) * pixel_area * f_centre
    exposure_ms = round(TARGET_ELECTRONS / brightest * 1e3, 4)
    gain, black = 0.05, 64
    sensor = {"exposure_time": exposure_ms, "quantum_efficiency": 0.6, "gain": gain, "dark_noise": 2.0,
              "full_well": 100000, "bits": 16, "black_level": black, "cfa": "RGGB",
              "spectral_sensitivity": CAMERA_SENSITIVITY}
    spp = 128 * s.spp_scale
    scene, image = _render(chart_scene(spp, s.batches, sensor=sensor, window=True))
    factor = _film_factor(scene, image)
    masks = patch_masks(scene, image.u, image.v)
    batches = np.stack(image.info["batches"])              # B x H x W x (S.R, S.G, S.B, Y)

    index = cfa_channels("RGGB", image.data.shape[:2])
    dn = image.channel("DN")
    t = scene.sensor.exposure_time
    rows = []
    for k, (channel, name) in enumerate(CHANNEL_PATCHES):
        mask = masks[name]
        predicted = float(np.mean(factor[mask])) * pixel_area * per_f[name][k]     # factor: lux per cd/m^2
        value = measure.region_mean(batches[..., k], mask)
        rows.append(claim(f"colour_photons_{channel}", f"colour sensor: mean S.{channel} of the {name} patch "
                          "against the spectral integral illuminant x reflectance x curve x QE",
                          measured=value.value, stderr=value.stderr, predicted=predicted, unit="e-/s",
                          model_error=predicted * BAND_ERROR + bounds.float32_film_error(predicted, spp),
                          as_printed="S_k = A F int rho(l) E_e(l)/pi eta_k(l) l/(h c) dl",
                          evidence_note=f"{CAMERA_SENSITIVITY}, QE 0.6; D65 {ILLUMINANCE:g} lx on the chart at "
                                        f"{DISTANCE:g} mm, f = {FOCAL_LENGTH:g} mm f/{F_NUMBER:g} in focus; F from the "
                                        f"aperture's view factor per pixel; {int(mask.sum())} px"))
        under = mask & (index == k)
        electrons = factor[under] * pixel_area * per_f[name][k] * t
        predicted_dn = float(np.mean(gain * electrons + black))
        values = dn[under].astype(float)
        # SE of the mean DN from the pixels' scatter about their own predictions (photon, read and MC noise)
        scatter = values - (gain * electrons + black)
        stderr = float(np.std(scatter, ddof=1) / np.sqrt(values.size))
        rows.append(claim(f"colour_dn_{channel}", f"colour sensor: mean DN of the {channel} pixels of the mosaic "
                          f"on the {name} patch, K S_k t + black level",
                          measured=float(values.mean()), stderr=stderr, predicted=predicted_dn, unit="DN",
                          model_error=abs(predicted_dn - black) * BAND_ERROR + 0.5 / np.sqrt(values.size),
                          as_printed="mu_DN = K eta mu_p + black_level (EMVA 1288 eq. 9)",
                          evidence_note=f"RGGB, K = {gain:g} DN/e-, t = {exposure_ms:g} ms, black level {black}; "
                                        f"{values.size} px; SE from the pixels' scatter; rounding bound 0.5/sqrt(n)"))
    return rows


def _light_spectrum() -> np.ndarray:
    """The light's spectral irradiance (W m^-2 nm^-1) on the scene grid, built apart from the renderer's
    photometric scaling (``spectra.photometric_scale``, ``spectra.watts_per_unit``), so that an error there
    cannot cancel: colour-science's D65 and CIE 1931 ``y_bar`` aligned to 1 nm (read linearly between nodes,
    as the renderer's spectra are), ``E_e = E D65 / (K_m int D65 y_bar)`` with ``K_m = 683 lm/W`` written
    here (CIE 15:2004) and the integral by trapezoids on a 0.01 nm grid (below 1e-8 of the exact value)."""
    colour = _lazy.colour()
    shape = colour.SpectralShape(float(GRID_NM[0]), float(GRID_NM[-1]), 1.0)
    d65 = np.asarray(colour.SDS_ILLUMINANTS["D65"].copy().align(shape).values, float)
    y_bar = np.asarray(colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"].copy().align(shape).values,
                       float)[:, 1]
    fine = np.linspace(GRID_NM[0], GRID_NM[-1], 100 * (len(GRID_NM) - 1) + 1)
    luminous = LUMINOUS_EFFICACY_MAX * np.trapezoid(np.interp(fine, GRID_NM, d65) * np.interp(fine, GRID_NM, y_bar),
                                                    fine)                        # lm m^-2 per unit of D65
    return ILLUMINANCE * d65 / luminous


def _view_factor_centre():
    s_i = float(thin_lens.image_distance(FOCAL_LENGTH * MM, DISTANCE * MM))
    return float(illuminance.film_illuminance_exact(1.0, FOCAL_LENGTH / F_NUMBER * MM, s_i)) / np.pi


def _shortcut_rows(s: Settings):
    import mitsuba as mi

    colour = _lazy.colour()
    spp = 64 * s.spp_scale
    light, white = "A", "D65"
    scene_s, spectral_image = _render(chart_scene(spp, s.batches, light=light, white=white,
                                                  variant="llvm_ad_spectral"))
    # Mitsuba's own CIE table, for the model error of its XYZ film (the spectral variant is still set)
    xyz_mi = np.asarray(mi.cie1931_xyz(mi.Float(spectra.GRID_NM)), float).reshape(3, -1).T
    _, rgb_image = _render(chart_scene(spp, s.batches, light=light, white=white, variant="llvm_ad_rgb"))
    factor = _film_factor(scene_s, spectral_image)
    masks = patch_masks(scene_s, spectral_image.u, spectral_image.v)
    a = spectra.illuminant(light)
    cmfs = spectra.cmfs()

    def exact_xyz(name, table):   # XYZ of the patch per unit F E / pi, white Y = 1
        rho = spectra.colorchecker_patch(name)
        return np.array([spectra.integral(rho, a, table[:, j]) for j in range(3)]) / spectra.integral(a, table[:, 1])

    spectral_b = np.stack(spectral_image.info["batches"])   # B x H x W x (R, G, B, Y)
    rgb_b = np.stack(rgb_image.info["batches"])
    to_xyz = np.linalg.inv(np.asarray(colour.RGB_COLOURSPACES["ITU-R BT.709"].matrix_XYZ_to_RGB))
    white_xyz = np.array([spectra.integral(a, cmfs[:, j]) for j in range(3)]) / spectra.integral(a, cmfs[:, 1])
    delta_e, rows = {}, []
    for name, mask in masks.items():
        level = float(np.mean(factor[mask])) * ILLUMINANCE / np.pi      # lux of a perfect white there
        lab = []
        for film in (spectral_b, rgb_b):
            rgb = film[:, mask, :3].mean(axis=(0, 1)) / level
            lab.append(colour.XYZ_to_Lab(to_xyz @ rgb, colour.XYZ_to_xy(white_xyz)))
        truth = colour.XYZ_to_Lab(exact_xyz(name, cmfs), colour.XYZ_to_xy(white_xyz))
        delta_e[name] = (float(colour.delta_E(truth, lab[0], method="CIE 2000")),
                         float(colour.delta_E(truth, lab[1], method="CIE 2000")))
    mean_rgb = float(np.mean([d[1] for d in delta_e.values()]))
    max_name = max(delta_e, key=lambda n: delta_e[n][1])
    mean_spectral = float(np.mean([d[0] for d in delta_e.values()]))
    for k, (channel, name) in enumerate(CHANNEL_PATCHES):
        mask = masks[name]
        level = float(np.mean(factor[mask])) * ILLUMINANCE / np.pi
        predicted = float(linear_srgb_from_xyz(exact_xyz(name, cmfs))[k]) * level
        with_mitsuba_table = float(linear_srgb_from_xyz(exact_xyz(name, xyz_mi))[k]) * level
        measured = measure.region_mean(spectral_b[..., k], mask)
        shortcut = measure.region_mean(rgb_b[..., k], mask)
        rows.append(claim(f"colour_rgb_shortcut_{channel}", f"rgb variant against the spectral truth: linear "
                          f"Rec. 709 {channel} of the {name} patch under illuminant A (white D65)",
                          measured=measured.value, stderr=measured.stderr, predicted=predicted, unit="lux",
                          model_error=abs(with_mitsuba_table - predicted) + bounds.float32_film_error(predicted, spp),
                          printed_value=shortcut.value, approximation=True,
                          as_printed="rgb variant: RGB(rho under D65) x RGB(A) (Bradford-adapted sRGB colours)",
                          correct="spectral: F E / pi int rho(l) A(l) c_bar(l) dl / int A y_bar, to Rec. 709",
                          evidence_note=f"the rgb shortcut's CIE Delta E 2000 over the 24 patches: mean "
                                        f"{mean_rgb:.2f}, max {delta_e[max_name][1]:.2f} ({max_name}); the spectral "
                                        f"render's: mean {mean_spectral:.2f} (noise); Mitsuba's CIE table vs "
                                        f"colour-science's: {abs(with_mitsuba_table / predicted - 1):.1e} (model "
                                        "error)",
                          delta_e_2000={n: {"spectral": d[0], "rgb": d[1]} for n, d in delta_e.items()}))
    return rows


@experiment(claims=("colour_photons_R", "colour_dn_R", "colour_photons_G", "colour_dn_G", "colour_photons_B",
                    "colour_dn_B", "colour_rgb_shortcut_R", "colour_rgb_shortcut_G", "colour_rgb_shortcut_B"))
def colour_render(s: Settings):
    """The colour sensor's photo-electrons per filter, and the rgb shortcut's colour error, on a ColorChecker."""
    return Outcome(_photon_rows(s) + _shortcut_rows(s), {})
