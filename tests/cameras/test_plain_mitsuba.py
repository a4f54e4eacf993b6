"""imageform.mitsuba: the physical cameras as plain Mitsuba plugins (mm keys, ``unit``, ``to_world``).

Every key loads; every bad key fails with one line naming it before anything renders; the pose is read as
Mitsuba's own cameras read it; ``unit`` scales the geometry without changing the irradiance; the plugin at
``unit = 1000`` renders bit-identically to the internal sensor of the scene-file path.
"""

import math
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
LENS = ROOT / "scenes" / "lenses" / "achromat100.toml"


@pytest.fixture
def plain(mono):
    import imageform.mitsuba as plain_mitsuba

    plain_mitsuba.register()
    return mono


def film(w=8, h=6):
    return {"type": "hdrfilm", "width": w, "height": h, "pixel_format": "luminance", "component_format": "float32",
            "rfilter": {"type": "box"}, "sample_border": False}


def thin_lens(**extra):
    keys = {"type": "imageform_thin_lens", "unit": 1000.0, "focal_length": 50.0, "f_number": 2.8,
            "focus_distance": 1000.0, "film_width": 36.0, "film_height": 24.0, "film": film()}
    return keys | extra


def emitter_wall(mi, z, half, radiance=1.0):
    """A rectangle at depth z (scene units), facing the camera at the origin, emitting ``radiance``."""
    return {"type": "rectangle",
            "to_world": mi.ScalarTransform4f().translate([0, 0, z]).rotate([0, 1, 0], 180).scale(half),
            "emitter": {"type": "area", "radiance": {"type": "uniform", "value": radiance}}}


class TestKeys:
    """Each plugin loads with the keys of its [camera] type; mm in, SI model out."""

    def test_thin_lens_focus_distance(self, plain):
        sensor = plain.load_dict(thin_lens())
        model = sensor.model
        assert model.image_distance == pytest.approx(50.0 * 1000.0 / 950.0 * 1e-3, rel=1e-12)
        assert 2 * model.elements[0].radius == pytest.approx(50.0 / 2.8 * 1e-3, rel=1e-12)
        assert model.film.pixels == (8, 6) and model.film.width == pytest.approx(0.036)

    def test_film_keys(self, plain):
        sensor = plain.load_dict(thin_lens(film_shift="1.5, -2", film_tilt="3 0", film_readout="as_formed"))
        f = sensor.model.film
        assert f.shift == pytest.approx((1.5e-3, -2e-3)) and f.tilt[0] == pytest.approx(math.radians(3))
        assert f.readout == "as_formed"

    def test_pinhole(self, plain):
        sensor = plain.load_dict({"type": "imageform_pinhole", "unit": 1.0, "aperture_diameter": 0.5,
                                  "image_distance": 20.0, "film_width": 10.0, "film_height": 10.0, "film": film()})
        assert sensor.model.kind == "pinhole" and sensor.model.image_distance == pytest.approx(0.02)

    def test_thick_lens(self, plain):
        sensor = plain.load_dict(thin_lens(type="imageform_thick_lens", principal_plane_separation=7.0))
        e = sensor.model.elements[0]
        assert e.z_front - e.z_back == pytest.approx(7e-3)

    def test_compound(self, plain):
        sensor = plain.load_dict({"type": "imageform_compound", "unit": 1000.0, "elements": "100, 0, 40; 100, 50, 40",
                                  "image_distance": 30.0, "film_width": 10.0, "film_height": 10.0, "film": film()})
        assert len(sensor.model.elements) == 2
        assert sensor.model.focal_length == pytest.approx(1 / (2 / 0.1 - 0.05 / 0.01), rel=1e-12)   # eq. (35)

    def test_lens_prescription_path(self, plain):
        sensor = plain.load_dict({"type": "imageform_lens", "unit": 1000.0, "prescription": str(LENS),
                                  "focus_distance": 1000.0, "film_width": 10.0, "film_height": 10.0, "film": film()})
        assert sensor.model.kind == "lens" and len(sensor.model.prescription.surfaces) == 4

    def test_diffraction_and_wavelength(self, plain):
        sensor = plain.load_dict(thin_lens(diffraction=True, wavelength=600.0))
        assert sensor.model.diffraction and sensor.model.wavelength == pytest.approx(600e-9)

    def test_wavelength_needs_diffraction(self, plain):
        with pytest.raises(Exception, match=r"imageform_thin_lens: wavelength is only valid with diffraction = true"):
            plain.load_dict(thin_lens(wavelength=600.0))

    def test_register_after_set_variant(self, plain):
        """A plugin is registered per variant: after ``mi.set_variant``, ``register()`` makes it loadable there."""
        import imageform.mitsuba as plain_mitsuba
        from imageform.variants import select_variant

        mono = plain.variant()
        rgb = select_variant("rgb")
        try:
            plain.set_variant(rgb)
            classes = plain_mitsuba.register()
            assert set(classes) == set(plain_mitsuba.PLAIN_PLUGINS)
            assert plain.load_dict(thin_lens(film=film() | {"pixel_format": "rgb"})).model.kind == "thin_lens"
        finally:
            plain.set_variant(mono)


class TestErrors:
    """One line naming the key, its value and the valid range, at load time (before any render)."""

    @pytest.mark.parametrize(("change", "message"), [
        ({"unit": None}, r"imageform_thin_lens: unit is missing: it is required"),
        ({"unit": -2.0}, r"imageform_thin_lens: unit = -2.0 is out of range: must be a number > 0"),
        ({"focal": 50.0}, r"imageform_thin_lens: focal is not a valid key; allowed keys: aperture_diameter"),
        ({"position": "0, 0, 0"}, r"imageform_thin_lens: position is not taken: the pose is the sensor's to_world"),
        ({"film_width": None}, r"imageform_thin_lens: film_width is missing"),
        ({"film_shift": "1"}, r"imageform_thin_lens: film_shift = '1' is invalid: must be two numbers"),
        ({"film_tilt": "95, 0"}, r"imageform_thin_lens: film_tilt = \[95.0, 0.0\] is out of range"),
        ({"film_readout": "sideways"}, r"imageform_thin_lens: film_readout = \"sideways\" is invalid"),
        ({"f_number": -2.0}, r"imageform_thin_lens: f_number = -2.0 is out of range"),
        ({"focus_distance": 20.0}, r"imageform_thin_lens: focus_distance = 20.0 is out of range: must be > "
                                   r"focal_length"),
        ({"film_height": 0.0}, r"imageform_thin_lens: film_height = 0.0 is out of range"),
    ])
    def test_thin_lens_errors(self, plain, change, message):
        keys = thin_lens()
        for key, value in change.items():
            if value is None:
                del keys[key]
            else:
                keys[key] = value
        with pytest.raises(Exception, match=message) as info:
            plain.load_dict(keys)
        line = next(x for x in str(info.value).splitlines() if "imageform_thin_lens:" in x)
        assert len(line) < 300

    def test_compound_elements(self, plain):
        with pytest.raises(Exception, match=r"imageform_compound: elements = '100, 0' is invalid: must be "
                                            r"\"focal_length, behind, diameter; ...\""):
            plain.load_dict({"type": "imageform_compound", "unit": 1.0, "elements": "100, 0", "image_distance": 30.0,
                             "film_width": 10.0, "film_height": 10.0, "film": film()})

    def test_lens_missing_file(self, plain, tmp_path):
        with pytest.raises(Exception, match=r"imageform_lens: prescription = .* is not a file"):
            plain.load_dict({"type": "imageform_lens", "unit": 1.0, "prescription": str(tmp_path / "none.toml"),
                             "focus_distance": 1000.0, "film_width": 10.0, "film_height": 10.0, "film": film()})

    def test_scaled_to_world(self, plain):
        keys = thin_lens(to_world=plain.ScalarTransform4f().scale(2.0))
        with pytest.raises(Exception, match=r"to_world has scale factors"):
            plain.load_dict(keys)


def render(mi, sensor, shapes, spp=16, seed=0, integrator="path"):
    scene = mi.load_dict({"type": "scene", "integrator": {"type": integrator, "max_depth": 2},
                          "sensor": sensor | {"sampler": {"type": "independent", "sample_count": spp}}, **shapes})
    return np.array(mi.render(scene, seed=seed, spp=spp), dtype=np.float64)[..., 0]


class TestParameters:
    """``mi.traverse`` gives each plugin's parameters in the keys' units (mm, degrees), differentiable; setting one
    rebuilds the camera, checked as the keys are."""

    def test_thin_lens_parameters_in_mm(self, plain):
        sensor = plain.load_dict(thin_lens(film_shift="1.5, 0", film_tilt="0, 2"))
        params = plain.traverse(sensor)
        model = sensor.model
        f32 = 1e-7                                                          # the parameters are float32
        assert params["image_distance"][0] == pytest.approx(model.image_distance * 1e3, rel=f32)
        assert params["aperture_diameter"][0] == pytest.approx(50.0 / 2.8, rel=f32)
        assert params["focal_length"][0] == pytest.approx(50.0, rel=f32)
        assert params["shift_u"][0] == pytest.approx(1.5, rel=f32) and params["tilt_1"][0] == pytest.approx(2.0)
        flags = {key: params.properties[key][3] for key in params.keys()}
        non_differentiable = int(plain.ParamFlags.NonDifferentiable)
        assert all(not flags[k] & non_differentiable for k in ("image_distance", "aperture_diameter", "focal_length",
                                                                "shift_u", "shift_v", "tilt_0", "tilt_1"))
        assert flags["to_world"] & non_differentiable

    def test_setting_a_parameter_rebuilds_the_camera(self, plain):
        sensor = plain.load_dict(thin_lens())
        params = plain.traverse(sensor)
        params["image_distance"] = 60.0
        params["tilt_0"] = 3.0
        params.update()
        assert sensor.model.image_distance == pytest.approx(0.06, rel=1e-7)
        assert sensor.model.film.tilt[0] == pytest.approx(math.radians(3.0), rel=1e-7)
        params["aperture_diameter"] = -1.0
        refusal = r"^imageform_thin_lens: aperture_diameter = -1 is out of range: must be > 0"     # in mm, as set
        with pytest.raises(ValueError, match=refusal):
            params.update()

    def test_ideal_pinhole_aperture_is_not_differentiable(self, plain):
        sensor = plain.load_dict({"type": "imageform_pinhole", "unit": 1.0, "aperture_diameter": 0.0,
                                  "image_distance": 20.0, "film_width": 10.0, "film_height": 10.0, "film": film()})
        params = plain.traverse(sensor)
        assert params.properties["aperture_diameter"][3] & int(plain.ParamFlags.NonDifferentiable)

    def test_compound_and_lens_parameters(self, plain):
        compound = plain.load_dict({"type": "imageform_compound", "unit": 1000.0,
                                    "elements": "100, 0, 40; 100, 50, 40", "image_distance": 30.0,
                                    "film_width": 10.0, "film_height": 10.0, "film": film()})
        keys = set(plain.traverse(compound).keys())
        assert {"elements.0.focal_length", "elements.0.diameter", "elements.1.focal_length", "elements.1.behind",
                "elements.1.diameter"} <= keys and "elements.0.behind" not in keys
        lens = plain.load_dict({"type": "imageform_lens", "unit": 1000.0, "prescription": str(LENS),
                                "focus_distance": 1000.0, "film_width": 10.0, "film_height": 10.0, "film": film()})
        params = plain.traverse(lens)
        surfaces = lens.model.prescription.surfaces
        curved = [k for k, s in enumerate(surfaces) if s.radius != 0]
        assert {f"surfaces.{k}.curvature" for k in curved} <= set(params.keys())
        k = curved[0]
        assert params[f"surfaces.{k}.curvature"][0] == pytest.approx(1e-3 / surfaces[k].radius, rel=1e-6)  # 1/mm
        assert params["stop_diameter"][0] == pytest.approx(lens.model.prescription.stop_diameter * 1e3, rel=1e-7)


class TestPose:
    def test_framing_is_that_of_perspective(self, plain):
        """An off-axis source lands in the same pixel as with Mitsuba's ``perspective`` of the same field of view
        (``to_world`` from ``lookat``: Mitsuba's camera frame, x to the image's left)."""
        mi = plain
        to_world = mi.ScalarTransform4f().look_at(origin=[0, 0, 0], target=[0, 0, 1], up=[0, 1, 0])
        spot = {"spot": emitter_wall(mi, 2.0, 0.05) | {
            "to_world": mi.ScalarTransform4f().translate([0.45, 0.2, 2]).rotate([0, 1, 0], 180).scale(0.05)}}
        ours = render(mi, {"type": "imageform_pinhole", "unit": 1000.0, "aperture_diameter": 0.1,
                           "image_distance": 20.0, "film_width": 36.0, "film_height": 27.0, "to_world": to_world,
                           "film": film(16, 12)}, spot)
        theirs = render(mi, {"type": "perspective", "fov": 2 * math.degrees(math.atan(18 / 20)), "fov_axis": "x",
                             "to_world": to_world, "film": film(16, 12)}, spot)
        assert np.unravel_index(ours.argmax(), ours.shape) == np.unravel_index(theirs.argmax(), theirs.shape)
        row, col = np.unravel_index(theirs.argmax(), theirs.shape)
        assert col < 8 and row < 6       # +x (Mitsuba's left) and +y (up): the top left quarter

    def test_unit_scales_geometry_not_irradiance(self, plain):
        """The same scene in metres (unit 1000) and in millimetres (unit 1): the same film irradiance. Every ray
        meets one uniform emitter, so a pixel is L times a projected solid angle; the two renders use the same
        samples and differ by float32 rounding of the scaled geometry only."""
        mi = plain
        metres = render(mi, thin_lens(film=film(8, 6)), {"wall": emitter_wall(mi, 1.0, 5.0)})
        millimetres = render(mi, thin_lens(unit=1.0, film=film(8, 6)), {"wall": emitter_wall(mi, 1000.0, 5000.0)})
        on_axis = plain.load_dict(thin_lens()).model.on_axis_illuminance(1.0)
        assert metres.max() == pytest.approx(on_axis, rel=0.05)          # pi L sin^2(alpha), cos^4 falloff
        np.testing.assert_allclose(millimetres, metres, rtol=1e-5)

    def test_lens_camera_in_scene_units(self, plain):
        """The real-lens plugin (its own ray tracer) in a metre and a millimetre scene: the same film, and
        light tracing in the millimetre scene agrees with camera tracing."""
        mi = plain
        lens = {"type": "imageform_lens", "unit": 1000.0, "prescription": str(LENS), "f_number": 8.0,
                "focus_distance": 1000.0, "film_width": 10.0, "film_height": 10.0, "film": film(4, 4)}
        metres = render(mi, lens, {"wall": emitter_wall(mi, 1.0, 5.0)})
        millimetres = render(mi, lens | {"unit": 1.0}, {"wall": emitter_wall(mi, 1000.0, 5000.0)})
        assert metres.min() > 0
        np.testing.assert_allclose(millimetres, metres, rtol=1e-4)
        # the wall just fills the lens's view (field 2.9 deg, blur included), so that light tracing's particles
        # mostly reach the film
        light_and_camera_traced_agree(mi, lens | {"unit": 1.0}, {"wall": emitter_wall(mi, 1000.0, 80.0)},
                                      spp_light=1024, spp_camera=256)

    def test_light_tracing_in_scene_units(self, plain):
        """``ptracer`` (light tracing: importance per unit area, converted to scene units) agrees with camera
        tracing in a millimetre scene (thin lens)."""
        mi = plain
        light_and_camera_traced_agree(mi, thin_lens(unit=1.0, film=film(4, 4)),
                                      {"wall": emitter_wall(mi, 1000.0, 3000.0)}, spp_light=256, spp_camera=64)


def light_and_camera_traced_agree(mi, sensor, shapes, spp_light, spp_camera, seeds=4):
    """The film means of ``seeds`` light-traced and ``seeds`` camera-traced renders agree within k standard errors
    of their difference; k = 5.84 (Student t, 3 degrees of freedom: the smaller group's, two-sided 1e-2)."""
    light = [render(mi, sensor, shapes, spp=spp_light, seed=s, integrator="ptracer").mean() for s in range(seeds)]
    camera = [render(mi, sensor, shapes, spp=spp_camera, seed=100 + s).mean() for s in range(seeds)]
    stderr = math.hypot(np.std(light, ddof=1), np.std(camera, ddof=1)) / math.sqrt(seeds)
    assert min(light) > 0 and stderr > 0
    assert abs(np.mean(light) - np.mean(camera)) <= 5.84 * stderr, (light, camera)


def test_bit_identical_to_the_scene_file_path(plain):
    """At ``unit = 1000`` (the scene-file path's world is in metres) and the same pose, the plain plugin renders
    exactly the internal sensor that ``sensor_dict`` writes: same model, same float32 frame, same samples."""
    mi = plain
    from imageform import cameras

    model = plain.load_dict(thin_lens(film=film(8, 6))).model
    internal = cameras.sensor_dict(model, (0.0, 0.0, 0.0), (0.3, 0.1, 1.0), (0.0, 1.0, 0.0), spp=16)
    matrix = cameras.world_from_camera_matrix((0.0, 0.0, 0.0), (0.3, 0.1, 1.0), (0.0, 1.0, 0.0))
    matrix[:3, 0] *= -1                   # Mitsuba's frame: x to the image's left
    sensor = thin_lens(film=film(8, 6), to_world=mi.ScalarTransform4f(matrix))
    shapes = {"wall": emitter_wall(mi, 2.0, 0.5), "back": emitter_wall(mi, 3.0, 5.0, 0.3)}
    ours = render(mi, sensor, shapes)
    theirs = render(mi, {k: v for k, v in internal.items() if k != "sampler"}, shapes)
    assert ours.max() > 0 and np.array_equal(ours, theirs)


def test_the_figure_draws_both_pairs(tmp_path):
    """The validation figure: built-in, imageform and the ratio map for each pair (synthetic data, no render)."""
    from imageform.figures.mitsuba_cameras import mitsuba_cameras

    fine, coarse = np.ones((16, 24)), np.full((2, 3), 2.0)
    data = {"mitsuba_cameras": {"perspective": {"builtin": fine.tolist(), "imageform": coarse.tolist(),
                                                "ratio": coarse.tolist(), "predicted": 2.0, "unit": "sr"},
                                "thinlens": {"builtin": fine.tolist(), "imageform": coarse.tolist(),
                                             "ratio": coarse.tolist(), "predicted_axis": 2.0, "unit": "sr"}}}
    paths = mitsuba_cameras(data, tmp_path)
    assert sorted(Path(p).name for p in paths) == ["mitsuba_cameras.pdf", "mitsuba_cameras.png"]
    assert all(Path(p).stat().st_size > 0 for p in paths)
    assert mitsuba_cameras({}, tmp_path / "none") == []


@pytest.mark.slow
def test_the_validation_rows_hold():
    """The three mitsuba_* experiments at quick settings: every row within its bound (k for 5 claims)."""
    from imageform.validate.claims import judge_all
    from imageform.validate.experiments import mitsuba_cameras
    from imageform.validate.harness import Settings

    settings = Settings.make(True)
    claims = []
    for experiment in (mitsuba_cameras.mitsuba_perspective, mitsuba_cameras.mitsuba_thinlens,
                       mitsuba_cameras.mitsuba_plugin_same_exr):
        claims += experiment(settings).claims
    checks = judge_all(claims, settings.batches)
    assert {c.status for c in checks} <= {"confirmed", "approximation"}, [(c.id, c.status) for c in checks]
    by_id = {c.id: c for c in checks}
    assert by_id["mitsuba_thinlens_view_factor"].status == "approximation"    # not cos^4: the view factor
    assert by_id["mitsuba_plugin_same_exr"].measured == 0.0                   # bit-identical
