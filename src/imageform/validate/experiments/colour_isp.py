"""
The image processing on a ColorChecker: Delta E 2000 against the 3x3 floor, neutral greys, demosaicing, sRGB
============================================================================================================

**ColorChecker Delta E 2000** (``colour_isp_de_*``). The chart is rendered through a thin lens (50 mm, f/4,
focused on the chart at 10 m) onto an RGGB sensor with the spectral curves of two real cameras (the NPL
measurements in colour-science) under D65 and A, in 16 batches (own seeds: Monte Carlo and sensor noise),
and processed as ``imageform colorchecker`` does: black level, the illuminant's white balance through the
curves, ``malvar2004``, patch means over the central 70 % of each patch, the CCM fitted on them (constrained
least squares in linear sRGB), L*a*b* normalised on the white patch, CIEDE2000 against the Bradford-adapted
references. The prediction is the **floor**: the same fit on the camera's noise-free spectral patch values
(illuminant x reflectance x per-photon curve), no render - what a 3x3 matrix does at best for those curves.

The render may add to the floor only (derived bound, ``model_error``; the batches' spread gives ``k SE``):

- *mosaic*: zero. A patch's measured square keeps ``(1 - WINDOW) / 2`` of its side (5 pixels here) from its edges,
  beyond the 2-pixel reach of Malvar's filters; a uniform area demosaics exactly
  (``tests/isp/test_pipeline.py``), and the lens focused on the chart adds no blur;
- *noise*: Delta E is not linear in the noise ``n`` of a patch's L*a*b*, so its batch mean is biased by up to
  ``E|n|_00 <= 1.5 sqrt(s_L^2 + s_a^2 + s_b^2)`` (CIEDE2000's weights ``S_L, S_C, S_H >= 1`` and its ``a'``
  stretch ``1 + G <= 1.5``; ``s`` the batches' standard deviations of the patch's L*, a*, b*, Jensen's
  inequality). The mean over patches takes the mean of these terms, the maximum their maximum;
- *illumination*: the thin lens's film illuminance falls off as ``cos^4`` of the field angle: at most
  ``eps = 1 - cos^4(theta)`` across the chart (``theta`` its corner, 1.0 deg); a luminance error ``eps`` moves
  ``L*`` by ``(116/3) eps (Y)^(1/3) <= 38.7 eps`` and ``a*, b*`` by ``eps/3`` of themselves (``|a|, |b| < 100``):
  ``1.5 * 51 eps`` in Delta E 2000;
- *spectral model*: the camera's spectral integrals (0.25 nm trapezoids, :mod:`imageform.isp.colorchecker`)
  against the render's exact piecewise-linear ones: below 1e-5 relative, negligible.

**Grey patches neutral** (``colour_isp_grey_*``): the mean chroma ``C*ab`` of the six greys after the white
balance and the fitted CCM, against the floor's (the N Ohta greys are nearly, not exactly, flat); the noise
biases a chroma up by at most ``sqrt(s_a^2 + s_b^2)``.

**Demosaicing** (``colour_isp_demosaic_*``): a Siemens star (8 spokes, reflectance 0.1 / 0.8) under D65,
through the same sensor; the render's own electron rates (the same film, no sensor noise: mean DN) as a
mosaic and, as the reference, with ``cfa = "none"`` (three DN per pixel). Each algorithm's PSNR against the
reference (peak: the white's DN) is stated - zipper and false colour at the spokes' edges are expected - and
the judged claim is that in flat areas (7 x 7 neighbourhoods uniform within 10 % in the smoothed batch-mean
reference)
the demosaiced image is unbiased: its mean error there is 0 within ``k SE`` (the Monte Carlo noise of the
film enters both images; interpolation weights sum to one).

**sRGB encoding** (``colour_isp_srgb``): the ISP's encoding of linear values tabulated from IEC 61966-2-1
(:data:`SRGB_TABLE`), to 8-bit rounding: the largest code difference must be 0.

References
----------
:cite:`Darrodi2015` (the NPL camera curves); :cite:`Sharma2005` (CIEDE2000); :cite:`IEC61966` (sRGB);
:cite:`Malvar2004`, :cite:`Menon2007` (demosaicing).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ... import measure
from ...isp import colorchecker
from ...isp.pipeline import camera_rgb, encode_srgb
from ...isp.settings import IspSettings
from ...procedures import chart as chart_mod
from ...scene import load_scene
from ...scene.render import render
from ...sensor.model import cfa_channels
from ..claims import Outcome, claim
from ..harness import Settings
from ..registry import experiment

__all__ = ["colour_isp", "CAMERAS", "ILLUMINANTS", "SRGB_TABLE", "NOISE_FACTOR", "jackknife_se"]

CAMERAS = ("Nikon 5100 (NPL)", "Sigma SDMerill (NPL)")
ILLUMINANTS = ("D65", "A")
NOISE_FACTOR = 1.5
"""CIEDE2000 of a small L*a*b* difference ``n`` is at most ``1.5 |n|`` (weights >= 1, the a' stretch <= 1.5)."""
LIGHTNESS_FACTOR = 51.0
"""A relative luminance error ``eps`` moves L*a*b* by at most ``51 eps`` (``sqrt(38.7^2 + (100/3)^2)``)."""

SRGB_TABLE = ((0.0, 0), (0.0003035, 1), (0.0030353, 10), (0.0031308, 10), (0.0318960, 50), (0.1274377, 100),
              (0.18, 118), (0.2158605, 128), (0.5, 188), (0.5028865, 188), (0.9559734, 250), (1.0, 255))
"""IEC 61966-2-1: linear values and their 8-bit codes (the codes' decoded values to 7 digits; 18 % grey ->
118, 0.5 -> 188)."""

PIXEL_PITCH_MM = 0.005
DISTANCE_MM = 10000.0
DEMOSAICS = ("bilinear", "malvar2004", "menon2007")


def _camera_scene(sensitivity: str, pixels, spp: int, batches: int, seed: int, cfa: str = "RGGB") -> dict:
    w, h = pixels
    return {"render": {"spp": spp, "seed": seed, "batches": batches, "integrator": "path", "max_depth": 2},
            "camera": {"type": "thin_lens", "focal_length": 50.0, "f_number": 4.0, "focus_distance": DISTANCE_MM,
                       "film": {"width": w * PIXEL_PITCH_MM, "height": h * PIXEL_PITCH_MM, "pixels": [w, h]}},
            "objects": [{"type": "plane", "center": [0, 0, DISTANCE_MM], "size": [1, 1], "luminance": 1}],
            "sensor": {"exposure_time": 10.0, "quantum_efficiency": 0.6, "gain": 0.1, "dark_noise": 3.0,
                       "full_well": 40000, "bits": 12, "black_level": 64, "cfa": cfa,
                       "spectral_sensitivity": sensitivity},
            "isp": {"demosaic": "malvar2004"}}


def _illumination_eps(scene) -> float:
    chart = next(o for o in scene.objects if o.type == "colorchecker")
    theta = math.atan(math.hypot(*chart.size) / 2 / DISTANCE_MM / 1e-3)
    return 1 - math.cos(theta) ** 4


def jackknife_se(values) -> float:
    """The jackknife standard error of an estimator from its ``B`` leave-one-batch-out values:
    ``sqrt((B - 1) / B sum (v_i - mean v)^2)`` (Efron & Tibshirani 1993, eq. 11.5)."""
    v = np.asarray(values, float)
    b = v.shape[0]
    return np.sqrt((b - 1) / b * ((v - v.mean(axis=0)) ** 2).sum(axis=0))


def _chart_rows(s: Settings, figures: dict):
    pixels = (256, 174) if s.quick else (480, 324)
    spp = 2 * s.batches * s.spp_scale
    rows = []
    greys = slice(18, 24)
    for ci, camera in enumerate(CAMERAS):
        for li, illuminant in enumerate(ILLUMINANTS):
            salt = 10 * ci + li
            scene = chart_mod.chart_scene(_camera_scene(camera, pixels, spp, s.batches, s.seed + 101 * salt),
                                          illuminant)
            image = render(scene, progress=False, keep_batches=True)
            windows = chart_mod.patch_windows(scene)
            _, scale = chart_mod.expose_for_chart(image, scene, seed=s.seed)
            # each batch's film exposed as its own frame (own sensor noise); the patch means are linear in the DN,
            # so the estimate is the fit on the mean over the frames, its SE the jackknife over them
            means, gains = [], None
            for b, film in enumerate(image.info["batches"]):
                dn_b, _ = chart_mod.expose_for_chart(film[..., :3], scene, seed=s.seed + 7 * salt + b, scale=scale)
                m_b, _, gains, _ = chart_mod.patch_means(dn_b, scene, illuminant, windows=windows)
                means.append(m_b)
            means = np.stack(means)
            full = chart_mod.fit_patches(means.mean(axis=0), illuminant, gains=gains)
            jack = [chart_mod.fit_patches(np.delete(means, i, axis=0).mean(axis=0), illuminant)
                    for i in range(len(means))]
            lab_se = jackknife_se([j.measured_lab for j in jack])            # 24 x 3
            spread = np.sqrt((lab_se**2).sum(axis=-1))
            chroma_spread = np.sqrt((lab_se[:, 1:] ** 2).sum(axis=-1))
            floor = chart_mod.spectral_floor(scene.sensor.sensitivity, illuminant)
            eps = _illumination_eps(scene)
            systematic = NOISE_FACTOR * LIGHTNESS_FACTOR * eps
            tag = f"{camera.split()[0].lower()}_{illuminant.lower()}"
            size = sum((w[0].stop - w[0].start) * (w[1].stop - w[1].start) for w in windows) // 24
            note = (f"{s.batches} frames, each from a batch of {spp // s.batches} spp ({pixels[0]} x {pixels[1]} px "
                    f"of 5 um, RGGB, malvar2004, {size} px per patch), the fit on their mean, SE by the jackknife; "
                    f"floor (noise-free spectral patch values, same fit): mean {floor.delta_e.mean():.3f}, max "
                    f"{floor.delta_e.max():.3f} ({colorchecker.PATCH_NAMES[int(np.argmax(floor.delta_e))]}); "
                    f"render: max at {colorchecker.PATCH_NAMES[int(np.argmax(full.delta_e))]}; bound: mosaic 0 "
                    f"(patch interiors), noise bias {NOISE_FACTOR} |SE_Lab|, cos^4 illumination {eps:.1e} -> "
                    f"{systematic:.3f}; the fitted CCM's largest coefficient {np.abs(full.matrix).max():.2f} (it "
                    "multiplies the noise)")
            rows.append(claim(f"colour_isp_de_mean_{tag}", f"ColorChecker through {camera} under {illuminant}, "
                              "fitted CCM: mean Delta E 2000 against the 3x3 floor of these curves",
                              measured=float(full.delta_e.mean()),
                              stderr=float(jackknife_se([j.delta_e.mean() for j in jack])),
                              predicted=float(floor.delta_e.mean()), unit="Delta E 2000",
                              model_error=NOISE_FACTOR * float(spread.mean()) + systematic,
                              as_printed="(the issue: the render adds no more than its noise and mosaic terms)",
                              evidence_note=note, delta_e_2000=full.delta_e.tolist(),
                              floor_per_patch=floor.delta_e.tolist()))
            rows.append(claim(f"colour_isp_de_max_{tag}", f"ColorChecker through {camera} under {illuminant}, "
                              "fitted CCM: max Delta E 2000 against the 3x3 floor",
                              measured=float(full.delta_e.max()),
                              stderr=float(jackknife_se([j.delta_e.max() for j in jack])),
                              predicted=float(floor.delta_e.max()), unit="Delta E 2000",
                              model_error=NOISE_FACTOR * float(spread.max()) + systematic, evidence_note=note))
            grey = colorchecker.chroma(full.measured_lab[greys])
            rows.append(claim(f"colour_isp_grey_{tag}", f"grey patches neutral after white balance ({camera}, "
                              f"{illuminant}): mean C*ab of the six greys against the floor's",
                              measured=float(grey.mean()),
                              stderr=float(jackknife_se([colorchecker.chroma(j.measured_lab[greys]).mean()
                                                         for j in jack])),
                              predicted=float(colorchecker.chroma(floor.measured_lab[greys]).mean()), unit="C*ab",
                              model_error=float(chroma_spread[greys].mean()) + LIGHTNESS_FACTOR * eps,
                              evidence_note=f"chroma of each grey: {np.round(grey, 3).tolist()} (floor "
                                            f"{np.round(colorchecker.chroma(floor.measured_lab[greys]), 3).tolist()}"
                                            f"); noise term sqrt(SE_a^2 + SE_b^2) per grey; white balance gains "
                                            f"{np.round(gains, 4).tolist()}"))
            if ci == 0 and li == 0:
                figures["chart"] = {"camera": camera, "illuminant": illuminant,
                                    "measured_lab": full.measured_lab.tolist(),
                                    "reference_lab": full.reference_lab.tolist(), "delta_e": full.delta_e.tolist(),
                                    "names": list(colorchecker.PATCH_NAMES)}
    return rows


def _flat(reference: np.ndarray, tolerance: float) -> np.ndarray:
    """Pixels whose 7 x 7 neighbourhood of the Gaussian-smoothed reference spans less than ``tolerance`` in every
    channel: away from the spokes' edges. The smoothing (2 pixels) takes the Monte Carlo noise out of the choice:
    a pixel's own value weighs 4 % in it, so choosing a pixel hardly selects its noise."""
    from scipy import ndimage

    smooth = ndimage.gaussian_filter(reference, sigma=(2.0, 2.0, 0))
    hi = ndimage.maximum_filter(smooth, size=(7, 7, 1))
    lo = ndimage.minimum_filter(smooth, size=(7, 7, 1))
    return np.all(hi - lo <= tolerance, axis=-1)


def _psnr(outs, refs, peak, keep) -> float:
    """PSNR (dB) of the mean of the demosaiced frames ``keep`` against the mean of their references."""
    return 10 * math.log10(peak**2 / float(np.mean((outs[keep].mean(0) - refs[keep].mean(0)) ** 2)))


def _demosaic_rows(s: Settings):
    pixels = (96, 96) if s.quick else (192, 192)
    spp = 8 * s.batches * s.spp_scale
    data = _camera_scene(CAMERAS[0], pixels, spp, s.batches, s.seed + 555)
    data["objects"] = [{"type": "plane", "center": [0, 0, 1000.0], "size": [9.6, 9.6], "emissive": False,
                        "pattern": {"type": "siemens_star", "spokes": 8, "low": 0.1, "high": 0.8}}]
    data["camera"]["focus_distance"] = 1000.0
    data["lights"] = [{"type": "uniform", "illuminance": 1000.0, "spectrum": "D65"}]
    scene = load_scene(data)
    image = render(scene, progress=False, keep_batches=True)
    sensor = scene.sensor
    rates = np.stack([np.stack([f[..., k] for k in range(3)], -1) for f in image.info["batches"]])  # B x H x W x 3
    top = float(np.percentile(rates.mean(axis=0), 99.5))
    electrons = rates.astype(np.float64) * (0.4 * sensor.full_well / top)     # the white at 40 % of the full well
    mean_dn = sensor.gain * electrons + sensor.black_level                    # noise-free DN (the EMVA mean)
    base = IspSettings(white_balance="D65", demosaic="malvar2004")
    index = cfa_channels(sensor.cfa, pixels[::-1])
    references = [camera_rgb(d, base, black_level=sensor.black_level, cfa="none",
                             sensitivity=sensor.sensitivity)[0].astype(np.float64) for d in mean_dn]
    reference_mean = np.mean(references, axis=0)
    peak = float(np.percentile(reference_mean, 99.5))
    flat = _flat(reference_mean, 0.1 * peak)
    flat[:4], flat[-4:], flat[:, :4], flat[:, -4:] = False, False, False, False
    rows = []
    for method in DEMOSAICS:
        settings = replace(base, demosaic=method)
        outs, bias = [], []
        for d, ref in zip(mean_dn, references, strict=True):
            mosaic = np.take_along_axis(d, index[..., None], axis=-1)[..., 0]
            out = camera_rgb(mosaic, settings, black_level=sensor.black_level, cfa=sensor.cfa,
                             sensitivity=sensor.sensitivity)[0].astype(np.float64)
            outs.append(out)
            bias.append(float(np.mean((out - ref)[flat])) / peak)
        # PSNR of the mean over the batches (the demosaicing is linear: the mean's demosaic), SE by the jackknife
        outs = np.stack(outs)
        refs = np.stack(references)

        every = np.arange(len(outs))
        values = [_psnr(outs, refs, peak, keep) for keep in [every] + [np.delete(every, i) for i in every]]
        p = measure.Measurement(values[0], float(jackknife_se(values[1:])))
        m = measure.combine_batches(bias)
        rows.append(claim(f"colour_isp_demosaic_{method}", f"demosaicing {method} against cfa = \"none\" on a "
                          f"Siemens star: PSNR {p.value:.1f} dB; the flat areas unbiased", measured=m.value,
                          stderr=m.stderr, predicted=0.0, unit="of the white",
                          evidence_note=f"PSNR {p.value:.2f} +- {p.stderr:.2f} dB over the whole star (peak: "
                                        "the white's 99.5th percentile; zipper and false colour at the spokes' "
                                        f"edges, as expected); {int(flat.sum())} flat pixels (7 x 7 uniform within "
                                        f"10 % after a 2-pixel Gaussian) of {flat.size}; mean DN of the render's own "
                                        f"electron rates, {s.batches} batches ({spp} spp)",
                          psnr_db=p.value, psnr_se_db=p.stderr))
    return rows


def _srgb_row():
    linear = np.array([x for x, _ in SRGB_TABLE])
    codes = np.rint(encode_srgb(linear) * 255).astype(int)
    worst = int(np.max(np.abs(codes - np.array([c for _, c in SRGB_TABLE]))))
    return claim("colour_isp_srgb", "the sRGB encoding of the image processing against IEC 61966-2-1 (8-bit codes)",
                 measured=worst, stderr=0.0, predicted=0.0, unit="8-bit codes", evidence="outside",
                 evidence_note="no render (the standard's table is the reference; V = 12.92 L for L <= 0.0031308, "
                               "1.055 L^(1/2.4) - 0.055 above): the encoding the ISP calls (colour-science's "
                               f"cctf_encoding) against {len(SRGB_TABLE)} linear values and their codes tabulated from "
                               "the standard; the largest code difference")


@experiment(claims=("colour_isp_de_mean_nikon_d65", "colour_isp_de_max_nikon_d65", "colour_isp_grey_nikon_d65",
                    "colour_isp_de_mean_nikon_a", "colour_isp_de_max_nikon_a", "colour_isp_grey_nikon_a",
                    "colour_isp_de_mean_sigma_d65", "colour_isp_de_max_sigma_d65", "colour_isp_grey_sigma_d65",
                    "colour_isp_de_mean_sigma_a", "colour_isp_de_max_sigma_a", "colour_isp_grey_sigma_a",
                    "colour_isp_demosaic_bilinear", "colour_isp_demosaic_malvar2004", "colour_isp_demosaic_menon2007",
                    "colour_isp_srgb"),
            figures=("chart",))
def colour_isp(s: Settings):
    """The image processing on a ColorChecker through two real cameras' curves (Delta E 2000 against the 3x3
    floor, neutral greys), demosaicing against cfa = "none", and the sRGB encoding."""
    figures: dict = {}
    rows = _chart_rows(s, figures) + _demosaic_rows(s) + [_srgb_row()]
    return Outcome(rows, figures)
