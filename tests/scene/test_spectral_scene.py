"""Spectral scene inputs: reflectance and luminance spectra, light spectra, the colorchecker object."""

import math
import warnings

import numpy as np
import pytest

import imageform as imf
from imageform import spectra
from imageform.scene.builders import colorchecker_patches
from imageform.validate import bounds

BATCHES = 8
K = bounds.k_factor(BATCHES, checks=8)      # the checks of this file's renders, family-wise 1 %


def _scene(objects, lights=None, **render):
    return {"render": {"spp": 64, "integrator": "path", "max_depth": 2, **render},
            "camera": {"type": "pinhole", "aperture_diameter": 0.5, "image_distance": 50,
                       "film": {"width": 4, "height": 4, "pixels": [8, 8]}},
            "objects": objects,
            "lights": lights if lights is not None else [{"type": "uniform", "illuminance": 1000}]}


def _wall(**surface):
    return {"type": "plane", "center": [0, 0, 1000], "size": [2000, 2000], **surface}


def _colour_xyz(sd, illuminant):
    """XYZ (white Y = 1) of colour-science's 1 nm tables read linearly between nodes (what Mitsuba's regular
    spectra evaluate), by trapezoids on a 0.01 nm grid: independent of imageform's integrals (their difference
    from the exact integral is below 1e-8)."""
    import colour

    shape = colour.SpectralShape(360, 830, 1)
    nm = np.arange(360, 831, 1.0)
    fine = np.linspace(360, 830, 47001)
    cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"].copy().align(shape).values
    ill = np.ones_like(nm) if illuminant == "E" else colour.SDS_ILLUMINANTS[illuminant].copy().align(shape).values
    rho, s = (np.interp(fine, nm, v) for v in (sd.copy().align(shape).values, ill))
    xyz = np.array([np.trapezoid(rho * s * np.interp(fine, nm, cmfs[:, k]), fine) for k in range(3)])
    return xyz / np.trapezoid(s * np.interp(fine, nm, cmfs[:, 1]), fine)


# ------------------------------------------------------------------------------------------------ loading
def test_colorchecker_reflectance_carries_its_luminance_factor():
    import colour

    scene = imf.load_scene(_scene([_wall(reflectance={"colorchecker": "red"})], white="D65"))
    spec = scene.objects[0]
    assert spec.reflectance_spectrum == {"colorchecker": "red"}
    expected = _colour_xyz(colour.SDS_COLOURCHECKERS["ColorChecker N Ohta"]["red"], "D65")[1]
    assert spec.reflectance == pytest.approx(expected, rel=1e-6)
    assert scene.lights[0].spectrum == "D65"                          # a light's default: render.white


def test_tabulated_reflectance_is_linear_and_constant_beyond_its_rows():
    scene = imf.load_scene(_scene([_wall(reflectance={"spectrum": [[400, 0.2], [600, 0.6]]})]))
    curve = spectra.tabulated(scene.objects[0].reflectance_spectrum["spectrum"], "x")
    assert curve.values[spectra.GRID_NM == 500][0] == pytest.approx(0.4)
    assert curve.values[0] == pytest.approx(0.2) and curve.values[-1] == pytest.approx(0.6)


@pytest.mark.parametrize("surface, fragment", [
    ({"reflectance": {"colorchecker": "dark skinn"}}, "'dark skin'"),
    ({"reflectance": {"colorchecker": 3}}, "must be a patch name"),
    ({"reflectance": {"spectrum": [[400, 0.2], [400, 0.3]]}}, "wavelengths must increase"),
    ({"reflectance": {"spectrum": [[400, -0.2], [500, 0.3]]}}, "must be in \\[0, 1\\]"),
    ({"reflectance": {"spectrum": [[400, 0.2], [500, 1.3]]}}, "must be in \\[0, 1\\]"),
    ({"reflectance": {"spectrum": [[350, 0.2], [500, 0.3]]}}, "360-830 nm"),
    ({"reflectance": {"spectrum": [[400, 0.2]]}}, "at least two"),
    ({"reflectance": {"colour": "red"}}, "colorchecker = NAME"),
    ({"luminance": {"value": 10, "spectrum": "D66"}}, "objects\\[0\\].luminance.spectrum = 'D66'"),
    ({"luminance": {"value": 10}}, "objects\\[0\\].luminance.spectrum is missing"),
    ({"luminance": {"value": -1, "spectrum": "A"}}, "must be >= 0"),
])
def test_bad_spectral_surfaces_are_refused_in_one_line(surface, fragment):
    with pytest.raises(imf.SceneError, match=fragment) as error:
        imf.load_scene(_scene([_wall(**surface)]))
    assert "\n" not in str(error.value)


def test_bad_light_spectrum_chart_keys_and_irradiance_scenes_are_refused():
    with pytest.raises(imf.SceneError, match="lights\\[0\\].spectrum = 'D99' is invalid: .*'D65'"):
        imf.load_scene(_scene([_wall(reflectance=0.5)], [{"type": "uniform", "illuminance": 1, "spectrum": "D99"}]))
    with pytest.raises(imf.SceneError, match="objects\\[0\\].reflectance is not a valid key"):
        imf.load_scene(_scene([{"type": "colorchecker", "center": [0, 0, 1000], "size": [279, 190],
                                "reflectance": 0.5}]))
    with pytest.raises(imf.SceneError, match="objects\\[0\\].size = \\[279.0, 0.0\\] is out of range"):
        imf.load_scene(_scene([{"type": "colorchecker", "center": [0, 0, 1000], "size": [279, 0]}]))
    with pytest.raises(imf.SceneError, match="need render.quantity = \"illuminance\""):
        imf.load_scene(_scene([_wall(reflectance={"colorchecker": "red"})], quantity="irradiance"))
    with pytest.raises(imf.SceneError, match="lights\\[0\\].spectrum = \"A\" needs render.quantity"):
        imf.load_scene(_scene([_wall(reflectance=0.5)], [{"type": "uniform", "illuminance": 1, "spectrum": "A"}],
                              quantity="irradiance"))


def test_colorchecker_layout_is_the_standard_order_dark_skin_top_left():
    scene = imf.load_scene(_scene([{"type": "colorchecker", "center": [0, 0, 1000], "size": [240, 200]}]))
    patches = colorchecker_patches(scene.objects[0])
    assert [p["name"] for p in patches][:2] == ["dark skin", "light skin"] and len(patches) == 24
    pitch = 0.040                                        # min(240 / 6, 200 / 4) mm
    assert patches[0]["xy"] == pytest.approx((-2.5 * pitch, 1.5 * pitch))
    assert patches[23]["xy"] == pytest.approx((2.5 * pitch, -1.5 * pitch))
    assert patches[0]["side"] == pytest.approx(0.8 * pitch)
    # seen from the camera (normal -z): plane right is world -x, so dark skin (left) lies at world x > 0
    assert patches[0]["center"][0] == pytest.approx(2.5 * pitch) and patches[0]["center"][1] == pytest.approx(0.06)


@pytest.mark.parametrize("white", ["E", "D65"])
def test_mono_colorchecker_patches_are_their_luminance_factors(white):
    """Mono variants: each patch of the chart object is the Y of its reflectance under the white (not the
    object's reflectance 0), from colour-science's 1 nm tables by fine trapezoids (independent)."""
    import colour
    import mitsuba as mi

    from imageform.scene.builders import Colour, object_entries
    from imageform.variants import select_variant

    scene = imf.load_scene(_scene([{"type": "colorchecker", "center": [0, 0, 1000], "size": [279, 190]}],
                                  white=white))
    mi.set_variant(select_variant("mono"))
    entries = object_entries(mi, "object_0", scene.objects[0], (0.0, 0.0, 0.0), Colour("mono", white))
    chart = colour.SDS_COLOURCHECKERS["ColorChecker N Ohta"]
    for k, name in enumerate(spectra.patch_names()):
        value = entries[f"object_0_patch{k:02d}"]["bsdf"]["reflectance"]["value"]
        assert value == pytest.approx(_colour_xyz(chart[name], white)[1], rel=1e-6), name


def test_light_tracing_a_shaped_emissive_texture_is_refused_in_one_line():
    from imageform.scene.builders import shaped_textures

    star = {"type": "siemens_star", "spokes": 8, "low": 10, "high": 100}
    data = _scene([_wall(pattern=star, emissive=True)], [], white="D65", integrator="ptracer")
    scene = imf.load_scene(data)
    assert shaped_textures(scene) == [0]
    with pytest.raises(ValueError, match="ptracer") as info:
        imf.render(scene, variant="llvm_ad_spectral")
    assert "\n" not in str(info.value)
    data["render"]["white"] = "E"
    assert shaped_textures(imf.load_scene(data)) == []


# ------------------------------------------------------------------------------------------------ rendering
def _render(scene_dict, variant):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        image = imf.render(imf.load_scene(scene_dict), variant=variant, keep_batches=True)
    return image, [str(w.message) for w in caught if "spectral inputs" in str(w.message)]


def _centre_mean(image, channel_index):
    films = np.stack(image.info["batches"])
    films = films[:, 2:6, 2:6, channel_index] if films.ndim == 4 else films[:, 2:6, 2:6]
    per_batch = films.mean(axis=(1, 2))
    return per_batch.mean(), per_batch.std(ddof=1) / math.sqrt(len(per_batch))


def _level(scene):
    """Lux of a unit-luminance wall over the centre 4 x 4 pixels (aperture view factor, per pixel)."""
    from imageform.optics import illuminance

    m = scene.camera.model
    pitch = 0.5e-3
    offsets = (np.arange(4) - 1.5) * pitch
    sub = (np.arange(8) + 0.5) / 8 * pitch - pitch / 2
    xs = (offsets[:, None] + sub[None, :]).ravel()
    r = np.hypot(xs[None, :], xs[:, None])
    return float(np.mean(illuminance.film_illuminance_exact(1.0, m.aperture_diameter, m.image_distance, r)))


def test_spectral_variant_is_exact_for_a_patch_under_illuminant_a():
    import colour

    pytest.importorskip("mitsuba")
    data = _scene([_wall(reflectance={"colorchecker": "orange"})],
                  [{"type": "uniform", "illuminance": 1000, "spectrum": "A"}], white="D65", batches=BATCHES)
    image, notes = _render(data, "llvm_ad_spectral")
    assert notes == []
    xyz = _colour_xyz(colour.SDS_COLOURCHECKERS["ColorChecker N Ohta"]["orange"], "A")
    level = _level(imf.load_scene(data)) * 1000 / math.pi
    y, se = _centre_mean(image, 3)
    # model error: Mitsuba's XYZ film has its own CIE table (1e-3 of the integrals at most: stated in
    # imageform.validate.experiments.colour_render), and float32 sums
    assert abs(y - xyz[1] * level) <= K * se + 1.5e-3 * y
    rgb = imf.spectra.linear_srgb_from_xyz(xyz * level)
    for k in range(3):
        value, se_k = _centre_mean(image, k)
        assert abs(value - rgb[k]) <= K * se_k + 1.5e-3 * abs(value) + 1e-3 * rgb.max()


@pytest.mark.slow
def test_rgb_variant_renders_the_srgb_colour_with_one_warning():
    import colour

    data = _scene([_wall(reflectance={"colorchecker": "blue sky"})], white="D65", batches=BATCHES)
    image, notes = _render(data, "llvm_ad_rgb")
    assert len(notes) == 1 and "linear sRGB colours under render.white = 'D65'" in notes[0]
    xyz = _colour_xyz(colour.SDS_COLOURCHECKERS["ColorChecker N Ohta"]["blue sky"], "D65")
    white = _colour_xyz(colour.sd_ones(colour.SpectralShape(360, 830, 1)), "D65")
    # colour-science's sRGB matrix for the white as integrated: a perfect reflector gives (1, 1, 1)
    npm = colour.normalised_primary_matrix(colour.RGB_COLOURSPACES["sRGB"].primaries, colour.XYZ_to_xy(white))
    expected = np.linalg.solve(npm, xyz) * _level(imf.load_scene(data)) * 1000 / math.pi
    for k in range(3):
        value, se = _centre_mean(image, k)
        assert abs(value - expected[k]) <= K * se + 1e-5 * abs(value)


@pytest.mark.slow
def test_mono_variant_renders_the_luminance_factor_with_one_warning():
    data = _scene([_wall(reflectance={"spectrum": [[380, 0.1], [780, 0.7]]})], batches=BATCHES)
    image, notes = _render(data, "llvm_ad_mono")
    assert len(notes) == 1 and "luminance factors Y" in notes[0]
    import colour

    sd = colour.SpectralDistribution(dict(zip(range(360, 831), np.interp(np.arange(360, 831), [380, 780],
                                                                          [0.1, 0.7]), strict=True)))
    y_factor = _colour_xyz(sd, "E")[1]
    value, se = _centre_mean(image, 0)
    expected = y_factor * _level(imf.load_scene(data)) * 1000 / math.pi
    assert abs(value - expected) <= K * se + 2e-5 * expected


@pytest.mark.slow
@pytest.mark.parametrize("pattern", [{"type": "siemens_star", "spokes": 8, "low": 10, "high": 100},
                                     {"type": "checker", "period": 400, "low": 10, "high": 100}])
def test_emissive_patterns_have_the_whites_colour_in_spectral_variants(pattern):
    """render.white = D65: an emissive bitmap (siemens star) and mesh (checker) pattern both emit D65's shape,
    as every other light, so the film's R/Y, B/Y are D65's in Rec. 709 (near 1; E, what both emitted before,
    gives 1.21 and 0.91). Reference: colour-science's
    D65 and CIE 1931 tables (independent of imageform's integrals) through colour-science's Rec. 709 matrix;
    model error: Mitsuba's own CIE table, the ratio computed with it and with colour-science's."""
    import colour
    import mitsuba as mi

    data = _scene([_wall(pattern=pattern, emissive=True)], [], white="D65", batches=BATCHES, spp=32)
    data["camera"]["film"]["pixels"] = [8, 8]
    image, _ = _render(data, "llvm_ad_spectral")
    films = np.stack(image.info["batches"])                         # B x H x W x (R, G, B, Y)
    sums = films.reshape(BATCHES, -1, 4).sum(axis=1)
    to_rgb = np.asarray(colour.RGB_COLOURSPACES["ITU-R BT.709"].matrix_XYZ_to_RGB)
    expected = to_rgb @ _colour_xyz(colour.sd_ones(colour.SpectralShape(360, 830, 1)), "D65")
    # Mitsuba's CIE table (the spectral variant is set by the render): the same ratio with it
    nm = np.arange(360, 831, 1.0)
    cie = np.asarray(mi.cie1931_xyz(mi.Float(nm)), float).reshape(3, -1).T
    d65 = colour.SDS_ILLUMINANTS["D65"].copy().align(colour.SpectralShape(360, 830, 1)).values
    xyz_mi = np.array([np.trapezoid(d65 * cie[:, k], nm) for k in range(3)])
    with_mitsuba = to_rgb @ (xyz_mi / xyz_mi[1])
    k = bounds.k_factor(BATCHES, checks=4)                           # 2 ratios x 2 patterns, family-wise 1 %
    for channel in (0, 2):
        ratio = sums[:, channel].mean() / sums[:, 3].mean()
        se = np.std(sums[:, channel] - ratio * sums[:, 3], ddof=1) / math.sqrt(BATCHES) / sums[:, 3].mean()
        model = abs(with_mitsuba[channel] - expected[channel]) + 1e-4
        assert abs(ratio - expected[channel]) <= k * se + model, (channel, ratio, expected[channel], se, model)


@pytest.mark.slow
def test_luminance_spectrum_keeps_the_luminance_exact():
    data = _scene([_wall(luminance={"value": 50, "spectrum": "FL2"})], [], batches=BATCHES)
    image, notes = _render(data, "llvm_ad_spectral")
    value, se = _centre_mean(image, 3)
    expected = 50 * _level(imf.load_scene(data))
    assert abs(value - expected) <= K * se + 1.5e-3 * expected
