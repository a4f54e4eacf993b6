"""A colour picture through the spectral colour camera (``imageform simulate --camera colour.toml``).

Fast tests on small films: the variant rule (a colour sensor takes a spectral variant for any picture), the
photometric calibration of a picture's white in a spectral variant against the mono render (Y within k SE),
a uniform colour picture's R, G, B in a spectral render and its ``S.R``, ``S.G``, ``S.B`` against
independent spectral integrals of the spectrum its texel stands for (Jakob and Hanika's sigmoid evaluated
here from Mitsuba's coefficients, times CIE D65 from colour-science's table), the texture's D65 scale against
colour-science's tables, and ``--isp`` writing the picture. Family: the file's 8 comparisons with k SE bounds.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import imageform as imf
from imageform.cli import main
from imageform.procedures import simulate as sim
from imageform.validate.bounds import k_factor

from .test_simulate import CAMERA as SIMULATE_CAMERA

CHECKS = 8          # the k SE comparisons of this file, judged as one family (white: 2, R G B: 3, S: 3)
BATCHES = 8
FLOAT32_REL = 1e-6  # a float32 film's rounding of a mean of a few hundred pixels

CAMERA = SIMULATE_CAMERA.replace("spp = 16", "spp = 256")   # the camera of test_simulate.py, more samples

SENSOR = """
[sensor]
spectral_sensitivity = "Nikon 5100 (NPL)"
quantum_efficiency = 0.5
ir_cut = 690
cfa = "RGGB"
exposure_time = 0.2
gain = 0.1
dark_noise = 3.0
full_well = 40000
bits = 12
black_level = 64
"""

ISP = """
[isp]
white_balance = "D65"
demosaic = "bilinear"
ccm = "auto"
exposure = "auto"
output = "srgb"
"""

CENTRE = (slice(3, 13), slice(4, 20))      # away from the film's edges (the picture fills the film's width)


def _exr(path, rgb, shape=(16, 24)):
    import OpenEXR

    planes = {c: np.full(shape, v, np.float32) for c, v in zip("RGB", rgb, strict=True)}
    OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}, planes).write(str(path))
    return path


def _camera(tmp_path, text, name="camera.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _batch_means(image, channel):
    return np.array([float((b if b.ndim == 2 else b[..., channel])[CENTRE].mean()) for b in image.info["batches"]])


def _render(picture, camera, variant=None):
    scene, colour = sim.simulate_scene(picture, camera, luminance=100)
    scene = dataclasses.replace(scene, render=dataclasses.replace(scene.render, batches=BATCHES))
    chosen = variant or sim.simulate_variant(scene, colour)
    return imf.render(scene, seed=5, variant=chosen, keep_batches=True)


def test_a_colour_sensor_renders_every_picture_in_a_spectral_variant(tmp_path):
    colour_picture = _exr(tmp_path / "c.exr", (0.8, 0.2, 0.1))
    grey_picture = _exr(tmp_path / "g.exr", (0.5, 0.5, 0.5))
    with_sensor = _camera(tmp_path, CAMERA + SENSOR, "s.toml")
    plain = _camera(tmp_path, CAMERA, "p.toml")
    for picture, camera, kind in ((colour_picture, with_sensor, "spectral"), (grey_picture, with_sensor, "spectral"),
                                  (colour_picture, plain, "rgb"), (grey_picture, plain, None)):
        scene, colour = sim.simulate_scene(picture, camera)
        variant = sim.simulate_variant(scene, colour)
        assert (variant is None) if kind is None else (kind in variant), (picture.name, camera.name, variant)
    # an explicit variant is the scene's own choice, and a colour sensor still refuses rgb
    fixed = _camera(tmp_path, CAMERA.replace("spp = 256", "spp = 2\nvariant = \"llvm_ad_rgb\"") + SENSOR, "f.toml")
    scene, colour = sim.simulate_scene(colour_picture, fixed)
    assert sim.simulate_variant(scene, colour) is None
    with pytest.raises(ValueError, match="spectral_sensitivity"):
        imf.render(scene, variant=sim.simulate_variant(scene, colour))
    # and light tracing is refused with a colour sensor, as for any scene
    traced = _camera(tmp_path, CAMERA.replace("spp = 256", "spp = 2\nintegrator = \"ptracer\"") + SENSOR, "t.toml")
    scene, colour = sim.simulate_scene(colour_picture, traced)
    with pytest.raises(ValueError, match="ptracer"):
        imf.render(scene, variant=sim.simulate_variant(scene, colour))


def test_white_picture_has_its_luminance_in_spectral_variants(tmp_path):
    """A uniform white (1, 1, 1) through the same camera: spectral Y = mono Y, in the XYZ film and the colour
    camera's film. (A colour picture's white: the texture test and the R, G, B test below.)"""
    import mitsuba as mi

    from imageform import spectra

    white = _exr(tmp_path / "w.exr", (1.0, 1.0, 1.0))
    camera = _camera(tmp_path, CAMERA)
    mono = _render(white, camera, "llvm_ad_mono")
    m = _batch_means(mono, -1)
    k = k_factor(BATCHES, CHECKS)
    # Mitsuba's xyz film weighs by its own CIE y table (/ spectral_luminance_scale); the picture's white is
    # calibrated with colour-science's y_bar: for D65 the two differ by this much (derived here)
    mi.set_variant("llvm_ad_spectral")
    fine = np.linspace(360.0, 830.0, 47001)
    y_mi = np.asarray(mi.cie1931_y(mi.Float(fine)), dtype=np.float64)
    d65 = np.interp(fine, spectra.GRID_NM, spectra.illuminant("D65").values)
    y_cs = np.interp(fine, spectra.GRID_NM, spectra.y_bar())
    table_error = abs(np.trapezoid(d65 * y_mi, fine) / np.trapezoid(y_mi, fine)
                      / (np.trapezoid(d65 * y_cs, fine) / np.trapezoid(y_cs, fine)) - 1)
    # the colour camera's film (auto: spectral) weighs Y by colour-science's y_bar itself: no table error
    colour_camera = _camera(tmp_path, CAMERA + SENSOR, "colour.toml")
    for picture, cam, variant, model in ((white, camera, "llvm_ad_spectral", table_error),
                                         (white, colour_camera, None, 0.0)):
        spectral = _render(picture, cam, variant)
        assert "spectral" in spectral.metadata["imageform:variant"]
        s = _batch_means(spectral, -1)
        se = math.sqrt(np.var(s, ddof=1) / BATCHES + np.var(m, ddof=1) / BATCHES)
        bound = k * se + (model + FLOAT32_REL) * m.mean()
        print(f"{picture.name} through {cam.name}: spectral Y {s.mean():.5f}, mono {m.mean():.5f}, SE {se:.2g}, "
              f"bound {bound:.3g} (table {model:.2g})")
        assert abs(s.mean() - m.mean()) <= bound, (picture.name, cam.name, s.mean(), m.mean(), se)


def test_colour_picture_keeps_its_colour_in_a_spectral_render(tmp_path):
    """R, G, B of a uniform (0.8, 0.2, 0.1) in a spectral render (XYZ film) against the XYZ of its spectrum."""
    import colour
    import mitsuba as mi

    from imageform.spectra import luminance_from_linear_srgb

    rgb = (0.8, 0.2, 0.1)
    picture = _exr(tmp_path / "c.exr", rgb)
    camera = _camera(tmp_path, CAMERA)
    spectral = _render(picture, camera, "llvm_ad_spectral")
    mono = _render(picture, camera, "llvm_ad_mono")
    # the film's geometry times the luminance: the mono Y over the picture's Rec. 709 luminance (a white's Y)
    white_y = _batch_means(mono, -1) / float(luminance_from_linear_srgb(np.asarray(rgb, float)))
    # expected: the XYZ film of the texel's spectrum (D65 x the upsampled curve) over its white's Y (D65 x 1),
    # with the film's own CIE table (Mitsuba's), in Rec. 709 by colour-science's matrix
    nm = np.linspace(360.0, 780.0, 42001)
    d65_sd = colour.SDS_ILLUMINANTS["D65"]
    d65 = np.interp(nm, d65_sd.wavelengths, d65_sd.values)
    mi.set_variant("llvm_ad_spectral")
    xyz_bar = np.array([np.asarray(c, dtype=np.float64) for c in mi.cie1931_xyz(mi.Float(nm))])
    xyz = np.trapezoid(d65 * _sigmoid_spectrum(rgb, nm) * xyz_bar, nm, axis=1)
    expected = np.asarray(colour.RGB_COLOURSPACES["ITU-R BT.709"].matrix_XYZ_to_RGB) @ (
        xyz / np.trapezoid(d65 * xyz_bar[1], nm))
    k = k_factor(BATCHES, CHECKS)
    # model error: the CIE tables' tail beyond 780 nm (< 2e-5 of a white's Y; X, Z smaller) through the matrix
    # (row sums < 3.3), and the float32 film
    model = 3.3 * 2e-5 + FLOAT32_REL
    for index, name in enumerate("RGB"):
        ratios = _batch_means(spectral, index) / white_y
        se = float(np.std(ratios, ddof=1) / math.sqrt(BATCHES))
        print(f"{name}: {ratios.mean():.5f} of the white's Y, expected {expected[index]:.5f} (picture {rgb[index]}), "
              f"SE {se:.2g}")
        assert abs(ratios.mean() - expected[index]) <= k * se + model, (name, ratios.mean(), expected[index], se)


def _sigmoid_spectrum(rgb, nm):
    """Jakob and Hanika (2019), eq. 7-8: ``s = 1/2 + x / (2 sqrt(1 + x^2))``, ``x = c0 l^2 + c1 l + c2`` (nm),
    with Mitsuba's coefficients of ``rgb`` (its table lookup) and the polynomial and sigmoid evaluated here."""
    import mitsuba as mi

    mi.set_variant("scalar_spectral")
    c = [float(v) for v in mi.srgb_model_fetch(mi.ScalarColor3f(*rgb))]
    x = (c[0] * nm + c[1]) * nm + c[2]
    return 0.5 + x / (2 * np.sqrt(1 + x * x))


@pytest.mark.filterwarnings("ignore:the render's Monte Carlo noise")
def test_colour_picture_through_the_colour_camera_matches_the_spectral_integral(tmp_path):
    """S.R, S.G, S.B over Y of a uniform linear (0.8, 0.2, 0.1) against photo_electron_rate of its spectrum."""
    import colour

    from imageform.sensor import spectral as sensor_spectral

    rgb = (0.8, 0.2, 0.1)
    picture = _exr(tmp_path / "c.exr", rgb)
    camera = _camera(tmp_path, CAMERA + SENSOR)
    image = _render(picture, camera)
    assert "spectral" in image.metadata["imageform:variant"]
    # the spectrum the texel stands for, up to a constant: CIE D65 (colour-science's 5 nm table, linear
    # between, as Mitsuba's d65 table) times the upsampled curve, on 360-780 nm (the table's end)
    nm = np.arange(360.0, 780.5, 0.5)
    d65_sd = colour.SDS_ILLUMINANTS["D65"]
    d65 = np.interp(nm, d65_sd.wavelengths, d65_sd.values)
    f = d65 * _sigmoid_spectrum(rgb, nm)
    cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"]
    y = np.interp(nm, cmfs.wavelengths, cmfs.values[:, 1])
    y_full = np.interp(np.arange(360.0, 830.5, 0.5), cmfs.wavelengths, cmfs.values[:, 1])
    # Y in the film's units: int f y_bar / int y_bar (the luminance per unit of the film's geometry); the
    # electrons: photo_electron_rate of the spectral radiance f w (w: W per unit) with the same geometry
    watts = 1.0 / (float(colour.constants.CONSTANT_K_M) * np.trapezoid(y_full, dx=0.5))
    luminance = np.trapezoid(f * y, nm) / np.trapezoid(y_full, dx=0.5)
    sens = sensor_spectral.load_sensitivity("Nikon 5100 (NPL)", quantum_efficiency=0.5, ir_cut=690)
    scene, _ = sim.simulate_scene(picture, camera)
    area = scene.camera.model.film.pixel_area
    expected = sensor_spectral.photo_electron_rate(sens, nm, f * watts, pixel_area=area) / luminance
    # model error: the trapezoids of the smooth curve on a 0.5 nm grid (second difference bound, 1e-5 measured
    # against 0.1 nm), Y's tail beyond 780 nm (y_bar < 1.3e-4 of its peak there: < 2e-5 of int f y_bar), and
    # the curves' end at 690 nm (inside the grid)
    model = 1e-5 + 2e-5 + FLOAT32_REL
    ys = _batch_means(image, 3)
    k = k_factor(BATCHES, CHECKS)
    for index, name in enumerate(("S.R", "S.G", "S.B")):
        ratios = _batch_means(image, index) / ys
        se = float(np.std(ratios, ddof=1) / math.sqrt(BATCHES))
        measured = float(ratios.mean())
        print(f"{name}/Y: {measured:.6g} e-/s per lux, expected {expected[index]:.6g}, SE {se:.2g} "
              f"({abs(measured / expected[index] - 1):.2g} off)")
        assert abs(measured - expected[index]) <= k * se + model * expected[index], (name, measured, se)
    # and the picture is red: R collects the most per lux of the three
    assert expected[0] > expected[1] > expected[2]


def test_isp_writes_the_colour_picture(tmp_path):
    import cv2

    picture = _exr(tmp_path / "c.exr", (0.8, 0.2, 0.1))
    camera = _camera(tmp_path, CAMERA.replace("spp = 256", "spp = 4") + SENSOR + ISP)
    out = tmp_path / "out.png"
    assert main(["simulate", str(picture), "--camera", str(camera), "-o", str(tmp_path / "s.exr"), "--spp", "4",
                 "--isp", str(out)]) == 0
    data = cv2.imread(str(out), cv2.IMREAD_UNCHANGED)
    assert data.shape[:2] == (16, 24) and data.dtype == np.uint8
    b, g, r = (float(data[4:12, 6:18, c].mean()) for c in range(3))
    assert r > g and r > b, (r, g, b)      # the red picture comes out red


@pytest.mark.parametrize("rgb, most", [((1.0, 1.0, 1.0), 1.0), ((0.8, 0.2, 0.1), 1.0), ((4.0, 2.0, 1.0), 4.0)])
def test_the_white_of_the_texture_has_the_luminance(rgb, most):
    """The texture's D65 scale: a linear (1, 1, 1) has ``luminance`` (colour-science's tables, integrated here),
    and a picture brighter than 1 is upsampled over its largest value and scaled back by it."""
    import colour
    import mitsuba as mi

    mi.set_variant("llvm_ad_spectral")
    values = np.full((2, 3, 3), rgb, np.float32)
    values[0, 0] = 1.0                                   # one white texel
    texture = sim.spectral_picture_texture(mi, values, 250.0)
    nested = np.asarray(texture["nested"]["bitmap"], dtype=np.float64)
    # the bitmap's row 0 is the picture's bottom row; a colour texel is stored over the largest value
    expected = np.asarray(rgb[:nested.shape[-1]]) / most
    assert texture["type"] == "d65" and np.allclose(nested[0, 1], expected, rtol=1e-7, atol=0), nested[0, 1]
    assert np.allclose(nested[1, 0], 1 / most, rtol=1e-7, atol=0)          # the white texel (top left)
    assert texture["nested"]["raw"] is (rgb == (1.0, 1.0, 1.0))     # grey: raw values; colour: upsampled
    # white: scale x Mitsuba's d65 (CIE table x MI_CIE_D65_NORMALIZATION) x 1; its luminance over 360-780 nm
    # (colour-science's CIE tables end at 780; y_bar's tail beyond is < 2e-5 of the integral)
    nm = np.arange(360.0, 780.5, 0.5)
    d65 = colour.SDS_ILLUMINANTS["D65"]
    cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"]
    y = np.interp(nm, cmfs.wavelengths, cmfs.values[:, 1])
    y_all = np.trapezoid(np.interp(np.arange(360.0, 830.5, 0.5), cmfs.wavelengths, cmfs.values[:, 1]), dx=0.5)
    white = texture["scale"] / most * mi.MI_CIE_D65_NORMALIZATION * np.interp(nm, d65.wavelengths, d65.values)
    luminance = np.trapezoid(white * y, nm) / y_all
    # 0.5 nm trapezoids of a product of 1 nm-linear tables: < 1e-6; the tail: 2e-5; float32 normalisation: 1e-7
    assert luminance == pytest.approx(250.0, rel=2.2e-5), luminance
