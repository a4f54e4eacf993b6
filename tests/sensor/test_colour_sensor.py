"""The colour sensor's spectral sensitivities (imageform.sensor.spectral) and the colour sensor's render."""

import numpy as np
import pytest

from imageform import spectra
from imageform.sensor import spectral

H_C = 6.62607015e-34 * 299792458.0      # SI 2019 exact constants, J m (written here, not taken from the module)
CONSTANTS_REL = 5e-8                     # colour-science's h is 6.62607e-34 (2.3e-8 below the SI value)


def _csv(tmp_path, rows, name="curves.csv", header="wavelength_nm,r,g,b"):
    path = tmp_path / name
    path.write_text((header + "\n" if header else "") + "\n".join(",".join(str(v) for v in r) for r in rows) + "\n")
    return path


def test_npl_curves_are_converted_from_per_watt_to_per_photon():
    import colour

    raw = colour.MSDS_CAMERA_SENSITIVITIES["Nikon 5100 (NPL)"]
    s = spectral.load_sensitivity("Nikon 5100 (NPL)", quantum_efficiency=0.6)
    nm = np.asarray(raw.wavelengths)
    per_photon = np.asarray(raw.values) * nm[:, None]           # r_W h c / lambda, up to a constant
    expected = per_photon / per_photon.max() * 0.6
    assert np.allclose(s.curves, expected, rtol=1e-12, atol=0)
    assert np.allclose(s.wavelengths, nm * 1e-9)
    assert s.curves.max() == pytest.approx(0.6, rel=1e-15)
    assert s.channel_names == ("R", "G", "B")
    assert not s.curves.flags.writeable


def test_csv_is_per_photon_and_ir_cut_ends_the_curves(tmp_path):
    path = _csv(tmp_path, [[400, 0, 1, 2], [500, 2, 4, 1], [700, 4, 1, 0]])
    s = spectral.load_sensitivity(path, quantum_efficiency=0.5, ir_cut=600)
    assert np.allclose(s.wavelengths * 1e9, [400, 500, 600])
    # values / 4 * 0.5; the edge at 600 nm is halfway between 500 and 700
    assert np.allclose(s.curves, [[0, 0.125, 0.25], [0.25, 0.5, 0.125], [0.375, 0.3125, 0.0625]])
    assert s.table()["ir_cut"] == pytest.approx(600)


def test_photo_electron_rate_of_a_box_filter_under_flat_light(tmp_path):
    # r = 1 on 500-600 nm (0 elsewhere, steep ramps of 1e-6 nm ignored to 1e-8), g = 0, b = 1 on 400-800
    path = _csv(tmp_path, [[400, 0, 0, 1], [500 - 1e-6, 0, 0, 1], [500, 1, 0, 1], [600, 1, 0, 1],
                           [600 + 1e-6, 0, 0, 1], [800, 0, 1e-9, 1]], header="")
    s = spectral.load_sensitivity(path, quantum_efficiency=0.5)
    area, e = 9e-12, 2e-3                                      # m^2, W m^-2 nm^-1
    rate = spectral.photo_electron_rate(s, [360, 830], [e, e], pixel_area=area)
    # A E QE int lambda dlambda / (h c): lambda in nm x 1e-9 (m), dlambda in nm (E is per nm)
    red = area * e * 0.5 * (600**2 - 500**2) / 2 * 1e-9 / H_C
    blue = area * e * 0.5 * (800**2 - 400**2) / 2 * 1e-9 / H_C
    assert rate[0] == pytest.approx(red, rel=1e-7)              # + the 1e-6 nm ramps: 2e-8
    assert rate[2] == pytest.approx(blue, rel=CONSTANTS_REL)


def test_piecewise_linear_integral_is_exact_for_cubics():
    x = np.array([0.0, 1.0, 3.0])
    f, g = np.array([1.0, 3.0, 0.0]), np.array([2.0, 0.0, 1.0])
    fine = np.linspace(0, 3, 300001)
    dense = np.trapezoid(np.interp(fine, x, f) * np.interp(fine, x, g) * fine, fine)
    assert spectra.piecewise_linear_integral((x, f), (x, g), weight_power=1) == pytest.approx(dense, rel=1e-9)


@pytest.mark.parametrize("rows, fragment", [
    ([[400, 0, 1, 2], [400, 1, 1, 1]], "must increase"),
    ([[400, 0, 1, 2], [500, -1, 1, 1]], "negative"),
    ([[300, 0, 1, 2], [500, 1, 1, 1]], "outside 360-830"),
    ([[400, 0, 1], [500, 1, 1]], "columns"),
    ([[400, 0, 0, 0], [500, 0, 0, 0]], "every value is 0"),
    ([[400, 0, 1, 2]], "at least two rows"),
])
def test_bad_csv_files_are_refused_in_one_line(tmp_path, rows, fragment):
    with pytest.raises(ValueError, match=fragment) as error:
        spectral.load_sensitivity(_csv(tmp_path, rows))
    assert "\n" not in str(error.value) and "sensor.spectral_sensitivity" in str(error.value)


@pytest.mark.parametrize("kwargs, fragment", [
    ({"spec": "Canon 5D"}, "Nikon 5100 \\(NPL\\)"),
    ({"spec": "missing.csv"}, "is not a file"),
    ({"spec": "Nikon 5100 (NPL)", "quantum_efficiency": 1.5}, "quantum_efficiency = 1.5"),
    ({"spec": "Nikon 5100 (NPL)", "quantum_efficiency": [[400, 0.5], [500, 0.5]]}, "one number"),
    ({"spec": "Nikon 5100 (NPL)", "ir_cut": 900}, "ir_cut = 900"),
    ({"spec": "Nikon 5100 (NPL)", "ir_cut": 370}, "nothing would pass"),
])
def test_bad_names_and_values_are_refused(kwargs, fragment):
    with pytest.raises(ValueError, match=fragment) as error:
        spectral.load_sensitivity(**kwargs)
    assert "\n" not in str(error.value)


# ------------------------------------------------------------------------------------------ the colour sensor
SENSOR = {"exposure_time": 1.0, "quantum_efficiency": 0.6, "gain": 0.1, "dark_noise": 2.0, "full_well": 1e6,
          "bits": 16, "cfa": "RGGB", "spectral_sensitivity": "Nikon 5100 (NPL)"}


def _colour_scene(sensor=None, **render):
    return {"render": {"spp": 64, "batches": 8, "integrator": "path", "max_depth": 2, **render},
            "camera": {"type": "pinhole", "aperture_diameter": 0.5, "image_distance": 50,
                       "film": {"width": 4, "height": 4, "pixels": [8, 8]}},
            "objects": [{"type": "plane", "center": [0, 0, 1000], "size": [2000, 2000],
                         "luminance": {"value": 100, "spectrum": "D65"}}],
            "sensor": {**SENSOR, **(sensor or {})}}


def test_photo_electrons_per_channel_match_the_spectral_integral():
    import math

    import colour

    import imageform as imf
    from imageform.optics import illuminance
    from imageform.validate import bounds

    scene = imf.load_scene(_colour_scene({"cfa": "none"}))
    image = imf.render(scene, keep_batches=True)
    assert image.channels[:4] == ("S.R", "S.G", "S.B", "Y") and image.metadata["imageform:variant"].endswith(
        "spectral")
    # independent: the wall's spectral radiance from colour-science's D65 and y_bar (1 nm, linear between nodes)
    shape = colour.SpectralShape(360, 830, 1)
    nm = np.arange(360, 831, 1.0)
    d65 = colour.SDS_ILLUMINANTS["D65"].copy().align(shape).values
    y_bar = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"].copy().align(shape).values[:, 1]
    fine = np.linspace(360, 830, 47001)
    luminous = 683.0 * np.trapezoid(np.interp(fine, nm, d65) * np.interp(fine, nm, y_bar), fine)   # lm/(W/nm)
    radiance = 100 * d65 / luminous                      # W m^-2 sr^-1 nm^-1 of 100 cd/m^2 of D65's shape
    m = scene.camera.model
    pitch = 0.5e-3
    sub = (np.arange(8) + 0.5) / 8 * pitch - pitch / 2
    xs = ((np.arange(4) - 1.5)[:, None] * pitch + sub[None, :]).ravel()
    view = float(np.mean(illuminance.film_illuminance_exact(1.0, m.aperture_diameter, m.image_distance,
                                                            np.hypot(xs[None, :], xs[:, None]))))
    curves = spectral.load_sensitivity("Nikon 5100 (NPL)", 0.6)
    films = np.stack(image.info["batches"])[:, 2:6, 2:6, :]
    k = bounds.k_factor(8, checks=4)
    lam = curves.wavelengths_nm
    for index in range(3):
        eta = np.interp(fine, lam, curves.curves[:, index], left=0, right=0)
        rate = pitch**2 * view * np.trapezoid(np.interp(fine, nm, radiance) * eta * fine * 1e-9 / H_C, fine)
        per_batch = films[..., index].mean(axis=(1, 2))
        se = per_batch.std(ddof=1) / math.sqrt(8)
        # model error: the bands' 0.25 nm nodes (1e-5), colour-science's h (CONSTANTS_REL), float32 sums
        assert abs(per_batch.mean() - rate) <= k * se + (1e-5 + CONSTANTS_REL) * rate, (index, per_batch.mean(), rate)
    y = films[..., 3].mean(axis=(1, 2))
    assert abs(y.mean() - 100 * view) <= k * y.std(ddof=1) / math.sqrt(8) + 1e-5 * y.mean()
    import json

    recorded = json.loads(image.metadata["imageform:sensor"])["spectral_sensitivity"]
    assert recorded["name"] == "Nikon 5100 (NPL)" and recorded["quantum_efficiency"] == 0.6
    assert recorded["ir_cut"] is None and image.channels[4:] == ("DN.R", "DN.G", "DN.B")   # cfa = "none"


def test_each_pixel_of_the_mosaic_is_digitised_from_its_own_filter():
    from imageform.image import Image
    from imageform.sensor import Sensor, expose

    sensor = Sensor.from_table({**SENSOR, "dark_noise": 0.0, "gain": 1.0, "cfa": "RGGB"})
    rates = np.zeros((4, 4, 4), np.float32)
    rates[..., 0], rates[..., 1], rates[..., 2] = 1e6, 2e6, 3e6         # e-/s under R, G, B; t = 1 ms
    image = Image(data=rates, channels=("S.R", "S.G", "S.B", "Y"), u=np.arange(4.0), v=np.arange(4.0),
                  metadata={"imageform:quantity": "illuminance"})
    dn = expose(image, sensor, seed=3)["DN"]
    # RGGB: R at (even, even), B at (odd, odd); Poisson(1000 e-) per pixel: |DN - mean| < 6 sigma = 190 (2000, 3000)
    expected = np.array([[1000, 2000], [2000, 3000]])
    assert np.all(np.abs(dn - np.tile(expected, (2, 2))) < 6 * np.sqrt(np.tile(expected, (2, 2))))
    with pytest.raises(ValueError, match="needs the image channels S.R, S.G, S.B"):
        expose(Image(data=rates[..., 3], channels=("Y",), u=np.arange(4.0), v=np.arange(4.0), metadata={}), sensor)


@pytest.mark.parametrize("variant, fragment", [("llvm_ad_rgb", "a rgb variant has no wavelengths"),
                                               ("llvm_ad_mono", "a mono variant has no wavelengths")])
def test_mono_and_rgb_variants_are_refused_for_a_colour_sensor(variant, fragment):
    import imageform as imf

    with pytest.raises(ValueError, match=fragment):
        imf.render(imf.load_scene(_colour_scene(variant=variant)))


def test_light_tracing_and_bad_sensor_keys_are_refused(tmp_path):
    import imageform as imf

    with pytest.raises(ValueError, match="ptracer.*is invalid with sensor.spectral_sensitivity"):
        imf.render(imf.load_scene(_colour_scene(integrator="ptracer")))
    plain = {k: v for k, v in {**SENSOR, "ir_cut": 650}.items() if k != "spectral_sensitivity"}
    with pytest.raises(imf.SceneError, match="sensor.ir_cut = 650 is only valid with sensor.spectral_sensitivity"):
        imf.load_scene(_colour_scene() | {"sensor": plain})
    with pytest.raises(imf.SceneError, match="with spectral_sensitivity it must be one number"):
        imf.load_scene(_colour_scene({"quantum_efficiency": [[400, 0.5], [700, 0.5]]}))
    with pytest.raises(imf.SceneError, match="sensor.spectral_sensitivity = 'Canon' is invalid"):
        imf.load_scene(_colour_scene({"spectral_sensitivity": "Canon"}))


def test_a_csv_sensitivity_is_found_beside_the_scene_file(tmp_path):
    import imageform as imf

    _csv(tmp_path, [[400, 0, 1, 2], [500, 2, 4, 1], [700, 4, 1, 0]], name="camera.csv")
    (tmp_path / "s.toml").write_text(
        '[camera]\ntype = "pinhole"\naperture_diameter = 0.5\nimage_distance = 50\n'
        '[camera.film]\nwidth = 4\nheight = 4\npixels = [4, 4]\n'
        '[[objects]]\ntype = "plane"\ncenter = [0, 0, 1000]\nsize = [100, 100]\nluminance = 10\n'
        '[sensor]\nexposure_time = 1\nquantum_efficiency = 0.5\ngain = 0.1\ndark_noise = 1\n'
        'spectral_sensitivity = "camera.csv"\nir_cut = 650\n')
    sensor = imf.load_scene(tmp_path / "s.toml").sensor
    assert sensor.sensitivity.name == str(tmp_path / "camera.csv") and sensor.table()["spectral_sensitivity"][
        "ir_cut"] == pytest.approx(650)


def test_auto_integrator_is_camera_tracing_for_a_colour_sensor():
    import imageform as imf
    from imageform.scene.render import resolve_integrator

    data = _colour_scene(integrator="auto")
    data["objects"] = [{"type": "point", "center": [0, 0, 1000], "radius": 1, "luminance": 1e6}]
    assert resolve_integrator(imf.load_scene(data)) == "path"
    plain = dict(data)
    plain["sensor"] = {k: v for k, v in SENSOR.items() if k not in ("spectral_sensitivity", "cfa")}
    assert resolve_integrator(imf.load_scene(plain)) == "ptracer"


def test_the_exr_round_trips_the_colour_channels_in_order(tmp_path):
    import imageform as imf
    from imageform.image import Image

    data = np.arange(2 * 2 * 5, dtype=np.float32).reshape(2, 2, 5)
    channels = ("S.R", "S.G", "S.B", "Y", "DN")
    Image(data=data, channels=channels, u=np.arange(2.0), v=np.arange(2.0), metadata={}).save(tmp_path / "c.exr")
    back = imf.read_exr(tmp_path / "c.exr")
    assert back.channels == channels and np.array_equal(back.data, data)


def test_curves_per_joule_are_the_curves_times_lambda_over_hc():
    s = spectral.load_sensitivity("Nikon 5100 (NPL)", quantum_efficiency=0.5)
    per_joule = spectral.photo_electrons_per_joule(s, [550.0, 900.0])
    assert per_joule[1].tolist() == [0.0, 0.0, 0.0]                    # zero outside the curves
    expected = np.array([np.interp(550.0, s.wavelengths_nm, s.curves[:, k]) for k in range(3)]) * 550e-9 / H_C
    assert np.allclose(per_joule[0], expected, rtol=CONSTANTS_REL)
