"""The [mitsuba] table: a Mitsuba 3 XML scene in front of imageform's camera.

Every key and every error path (one line naming the key or the XML file and line, before any
render), the scaling by ``unit`` (geometry, point lights), emitter values in the scene's quantity,
the dropped sensors and integrator, the input files and the sweep's case identity.
"""

import math
import warnings
from pathlib import Path

import numpy as np
import pytest

import imageform as imf
from imageform.optics import illuminance
from imageform.scene.schema import SceneError

ROOT = Path(__file__).resolve().parents[2]

RECTANGLE_FACING_CAMERA = """
    <shape type="rectangle">
        <transform name="to_world"><scale value="{half}"/><rotate y="1" angle="180"/>
            <translate z="{z}"/></transform>
        {surface}
    </shape>"""


def xml(body: str) -> str:
    return f'<scene version="3.0.0">\n{body}\n</scene>\n'


def write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.write_text(text)
    return path


def scene_dict(path, unit=10, camera_z=0.0, **extra):
    """A pinhole (d = 0.5 mm, S_I = 50 mm, 4 x 4 mm film of 8 x 8 px) at (0, 0, camera_z) mm looking at +z."""
    return {"render": {"spp": 16, "max_depth": 2, "integrator": "path", **extra.pop("render", {})},
            "camera": {"type": "pinhole", "aperture_diameter": 0.5, "image_distance": 50,
                       "position": [0, 0, camera_z], "look_at": [0, 0, camera_z + 1000],
                       "film": {"width": 4, "height": 4, "pixels": [8, 8]}},
            "mitsuba": {"file": str(path), "unit": unit, **extra.pop("mitsuba", {})}, **extra}


@pytest.fixture(scope="module")
def mono_variant():
    from imageform.variants import select_variant

    return select_variant("mono")


@pytest.fixture
def emitting_wall(tmp_path):
    """A wall of radiance 50 at 100 units (cm with unit = 10), 200 units wide."""
    surface = '<bsdf type="diffuse"><rgb name="reflectance" value="0"/></bsdf>' \
              '<emitter type="area"><rgb name="radiance" value="50"/></emitter>'
    return write(tmp_path, "wall.xml", xml(RECTANGLE_FACING_CAMERA.format(half=100, z=100, surface=surface)))


# ------------------------------------------------------------------------------------------------- keys
class TestKeys:
    def test_file_unit_parameters(self, tmp_path):
        path = write(tmp_path, "p.xml", xml('<default name="rho" value="0.5"/>'
                                            '<shape type="sphere"><bsdf type="diffuse">'
                                            '<float name="reflectance" value="$rho"/></bsdf></shape>'))
        scene = imf.load_scene(scene_dict(path, unit=1000, mitsuba={"parameters": {"rho": 0.25}}))
        assert scene.mitsuba.path == path.resolve()
        assert scene.mitsuba.unit == 1000 and scene.mitsuba.scale == 1.0
        assert scene.mitsuba.parameters == (("rho", "0.25"),)
        assert scene.objects == ()                 # [mitsuba] stands instead of [[objects]]

    def test_relative_to_scene_file(self, tmp_path, emitting_wall):
        toml = tmp_path / "s.toml"
        toml.write_text('[camera]\ntype = "pinhole"\naperture_diameter = 0.5\nimage_distance = 50\n'
                        '[camera.film]\nwidth = 4\nheight = 4\npixels = [8, 8]\n'
                        '[mitsuba]\nfile = "wall.xml"\nunit = 10\n')
        scene = imf.load_scene(toml)
        assert scene.mitsuba.path == emitting_wall.resolve()
        assert emitting_wall.resolve() in scene.input_files

    @pytest.mark.parametrize(("table", "message"), [
        ({"scale": 2}, "mitsuba.scale is not a valid key; allowed keys: file, parameters, unit"),
        ({"unit": None}, "mitsuba.unit is missing: it is required"),
        ({"unit": 0}, "mitsuba.unit = 0"),
        ({"unit": -5}, "mitsuba.unit = -5"),
        ({"unit": "m"}, 'mitsuba.unit = "m"'),
        ({"unit": math.inf}, "mitsuba.unit = inf"),
        ({"file": ""}, 'mitsuba.file = "" is invalid'),
        ({"file": 3}, "mitsuba.file = 3 is invalid"),
        ({"file": "nowhere.xml"}, "mitsuba.file = 'nowhere.xml' is invalid"),
        ({"parameters": 3}, "mitsuba.parameters = 3 is invalid: must be a table"),
        ({"parameters": {"rho": {"a": 1}}}, "mitsuba.parameters.rho = {'a': 1} is invalid"),
        ({"parameters": {"rho": math.nan}}, "mitsuba.parameters.rho = nan is invalid"),
        ({"parameters": {"colour": "1, 0, 0"}}, "mitsuba.parameters = colour is invalid"),
    ])
    def test_bad_keys_one_line(self, tmp_path, emitting_wall, table, message):
        raw = scene_dict(emitting_wall)
        raw["mitsuba"].update(table)
        if table.get("unit", 1) is None:
            del raw["mitsuba"]["unit"]
        with pytest.raises(SceneError) as caught:
            imf.load_scene(raw)
        text = str(caught.value)
        assert message in text and "\n" not in text
        assert "out of range" in text or "invalid" in text or "missing" in text or "not a valid key" in text


# ------------------------------------------------------------------------------------------ XML errors
class TestXmlErrors:
    """Each refused at load (before any render), one line naming the file and, where the XML has one, the line."""

    def check(self, path, *parts):
        with pytest.raises(SceneError) as caught:
            imf.load_scene(scene_dict(path))
        text = str(caught.value)
        assert "\n" not in text, text
        for part in parts:
            assert part in text, text

    def test_syntax_error_names_file_and_line(self, tmp_path):
        path = write(tmp_path, "broken.xml", '<scene version="3.0.0">\n<shape type="sphere">\n</scene>\n')
        self.check(path, "broken.xml", "line 3")

    @pytest.mark.parametrize("variant_set", [False, True])
    def test_unknown_plugin_names_it(self, tmp_path, variant_set, mono_variant):
        if variant_set:                       # then a Python-registered plugin of that name is looked for
            import mitsuba as mi

            mi.set_variant(mono_variant)
        path = write(tmp_path, "u.xml", xml('<shape type="sphere"/>\n<shape type="nosuchshape"/>'))
        self.check(path, "plugin 'nosuchshape' is unknown", "u.xml line 3")

    def test_python_plugin_is_known(self, tmp_path, mono_variant):
        """A BSDF registered from Python (absent from Mitsuba's plugin list) is not refused."""
        import mitsuba as mi

        mi.set_variant(mono_variant)

        class Grey(mi.BSDF):
            pass

        mi.register_bsdf("imageform_test_grey", lambda props: Grey(props))
        path = write(tmp_path, "py.xml", xml('<shape type="sphere"><bsdf type="imageform_test_grey"/></shape>'))
        assert imf.load_scene(scene_dict(path)).mitsuba is not None

    def test_missing_mesh_names_path(self, tmp_path):
        path = write(tmp_path, "m.xml", xml('<shape type="ply"><string name="filename" value="gone.ply"/></shape>'))
        self.check(path, str((tmp_path / "gone.ply").resolve()), "m.xml line 2", "ply filename 'gone.ply'")

    def test_missing_texture_names_path(self, tmp_path):
        path = write(tmp_path, "t.xml", xml(
            '<shape type="sphere"><bsdf type="diffuse"><texture type="bitmap" name="reflectance">'
            '<string name="filename" value="tex/wood.png"/></texture></bsdf></shape>'))
        self.check(path, str((tmp_path / "tex" / "wood.png").resolve()), "bitmap filename")

    def test_broken_reference(self, tmp_path):
        path = write(tmp_path, "r.xml", xml('<shape type="sphere"><ref id="nothing"/></shape>'))
        self.check(path, "r.xml", "nothing")

    def test_plugin_error_when_built_names_file_and_line(self, tmp_path, mono_variant, monkeypatch):
        """Errors only Mitsuba's plugins find (a property no plugin takes) come when the render builds the scene,
        as one line with the file and line, before any sample is traced."""
        import mitsuba as mi

        path = write(tmp_path, "prop.xml", xml('<shape type="sphere">\n<float name="radius_typo" value="2"/></shape>'))
        scene = imf.load_scene(scene_dict(path))
        monkeypatch.setattr(mi, "render", lambda *a, **k: pytest.fail("rendered"))
        with pytest.raises(SceneError) as caught:
            imf.render(scene, spp=1)
        text = str(caught.value)
        assert "\n" not in text and "prop.xml" in text and "line 2" in text and "radius_typo" in text, text

    def test_uniform_light_beside_environment(self, tmp_path):
        path = write(tmp_path, "env.xml", xml('<emitter type="constant"/><shape type="sphere"/>'))
        with pytest.raises(SceneError, match="uniform light is invalid beside the environment emitter"):
            imf.load_scene(scene_dict(path, lights=[{"type": "uniform", "illuminance": 10}]))

    def test_input_files_cover_includes_and_meshes(self, tmp_path):
        ply = ("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
               "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 1\n1 0 1\n0 1 1\n3 0 1 2\n")
        (tmp_path / "meshes").mkdir()
        write(tmp_path / "meshes", "tri.ply", ply)
        write(tmp_path, "part.xml", xml('<shape type="ply"><string name="filename" value="meshes/tri.ply"/></shape>'))
        path = write(tmp_path, "main.xml", xml('<include filename="part.xml"/>'))
        scene = imf.load_scene(scene_dict(path))
        names = {p.name for p in scene.input_files}
        assert {"main.xml", "part.xml", "tri.ply"} <= names


# ----------------------------------------------------------------------------------------- scaling
class TestScaling:
    def test_shapes_and_point_lights_scale(self, tmp_path, mono_variant):
        """unit = 10 (cm): every length x 0.01 m. Built by Mitsuba, read back from the objects."""
        import mitsuba as mi

        from imageform.scene.mitsuba_file import mitsuba_entries

        path = write(tmp_path, "g.xml", xml(
            '<shape type="sphere"><point name="center" x="0" y="0" z="50"/><float name="radius" value="5"/></shape>'
            '<shape type="rectangle"><transform name="to_world"><scale value="20"/><translate z="30"/></transform>'
            '</shape>'
            '<emitter type="point"><point name="position" x="1" y="2" z="3"/><float name="intensity" value="7"/>'
            '</emitter>'
            '<emitter type="spot"><transform name="to_world"><lookat origin="0, 0, 10" target="0, 0, 20"/>'
            '</transform></emitter>'))
        scene = imf.load_scene(scene_dict(path, unit=10))
        mi.set_variant(mono_variant)
        with warnings.catch_warnings():
            warnings.simplefilter("error")        # nothing dropped: no warning
            entries = mitsuba_entries(mi, scene.mitsuba, mono_variant)
        boxes = [(np.array(e.bbox().min).ravel(), np.array(e.bbox().max).ravel()) for k, e in entries.items()
                 if k.startswith("mitsuba_shape")]
        rectangle, sphere = sorted(boxes, key=lambda b: float(b[0][2]))
        np.testing.assert_allclose(sphere[0], [-0.05, -0.05, 0.45], atol=1e-6)
        np.testing.assert_allclose(sphere[1], [0.05, 0.05, 0.55], atol=1e-6)
        np.testing.assert_allclose(rectangle[0], [-0.2, -0.2, 0.3], atol=1e-6)
        np.testing.assert_allclose(rectangle[1], [0.2, 0.2, 0.3], atol=1e-6)
        lights = [e for k, e in entries.items() if k.startswith("mitsuba_emitter")]
        params = [mi.traverse(e) for e in lights]
        point = next(p for p in params if "position" in p.keys())
        np.testing.assert_allclose(np.array(point["position"]).ravel(), [0.01, 0.02, 0.03], atol=1e-7)
        assert float(np.array(point["intensity.value"]).ravel()[0]) == 7.0      # not scaled: cd (W/sr)
        spot = next(p for p in params if "cutoff_angle" in p.keys())
        matrix = np.array(spot["to_world"].matrix).reshape(4, 4)
        np.testing.assert_allclose(matrix[:3, 3], [0, 0, 0.1], atol=1e-7)     # its position scales,
        np.testing.assert_allclose(matrix[:3, :3] @ matrix[:3, :3].T, np.eye(3), atol=1e-6)   # its frame does not

    def test_point_light_falls_as_inverse_square_in_metres(self, tmp_path, mono_variant):
        """A point light of I = 10 cd at the pinhole and a Lambertian wall (rho = 0.5) 100 cm away (unit = 10):
        the wall's luminance on the axis is rho I cos^3(phi) / (pi D^2), D = 1 m / cos(phi), and the film's
        illuminance pi L F(d/2, S_I, r) (illuminance.film_illuminance_exact). Were the intensity scaled
        by unit^2 or the distance left in file units, the film would be 10^4 off.

        Bound: direct light only (max_depth 2), a delta light: a sample's value varies only with its point in
        the pixel and the pinhole, smoothly; the 4 central pixels (r <= 0.35 mm, phi <= 0.4 deg) vary by
        < 1e-4 relative over a pixel (cos^7 over +-0.25 mm at 50 mm: 7 (0.5/50)^2 / 2 = 3.5e-4 at most, whose
        pixel mean departs from the centre value by a third of it: 1.2e-4) and the wall's reflectance and
        the light's intensity are float32 (6e-8): 2e-4 relative."""
        surface = '<bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf>'
        path = write(tmp_path, "lit.xml", xml(
            RECTANGLE_FACING_CAMERA.format(half=300, z=100, surface=surface)
            + '<emitter type="point"><point name="position" x="0" y="0" z="0"/>'
              '<float name="intensity" value="10"/></emitter>'))
        image = imf.render(imf.load_scene(scene_dict(path, unit=10)), spp=16, seed=1)
        y = image.channel("Y")[3:5, 3:5]
        uu, vv = np.meshgrid(image.u[3:5], image.v[3:5])
        r = np.hypot(uu, vv) * 1e-3
        cos_phi = 50e-3 / np.hypot(50e-3, r)
        luminance = 0.5 * 10 * cos_phi**3 / (math.pi * 1.0**2)
        expected = illuminance.film_illuminance_exact(luminance, 0.5e-3, 50e-3, r)
        np.testing.assert_allclose(y, expected, rtol=2e-4)


    def test_medium_extinction_per_file_unit(self, tmp_path, mono_variant):
        """A purely absorbing cube (sigma_t = 0.1 per cm, unit = 10) 10 cm thick in front of the emitting wall:
        transmittance exp(-0.1 x 10 / cos(phi)) = e^-1 on the axis. Unconverted (0.1 per metre) it would be
        e^-0.01. volpath with albedo 0 scores L or 0 per sample (a free flight past the cube or not), so with
        independent samples the film mean's standard error is at most E sqrt(T (1 - T) / N), N = spp x 64;
        k = 3.29 (two-sided, family-wise rate 1e-3; N = 8192, the t distribution is the normal here) plus the
        pixel-averaging error of the wall's F (2e-4 relative, see test_area_radiance_is_luminance_unscaled)."""
        surface = '<bsdf type="diffuse"><rgb name="reflectance" value="0"/></bsdf>' \
                  '<emitter type="area"><rgb name="radiance" value="50"/></emitter>'
        cube = ('<shape type="cube"><transform name="to_world"><scale value="5"/><translate z="50"/></transform>'
                '<bsdf type="null"/><medium type="homogeneous" name="interior">'
                '<rgb name="albedo" value="0"/><float name="sigma_t" value="0.1"/></medium></shape>')
        path = write(tmp_path, "fog.xml", xml(RECTANGLE_FACING_CAMERA.format(half=100, z=100, surface=surface)
                                              + cube))
        raw = scene_dict(path, unit=10, render={"integrator": "volpath", "max_depth": 4, "sampler": "independent"})
        image = imf.render(imf.load_scene(raw), spp=128, seed=4)
        uu, vv = np.meshgrid(image.u, image.v)
        r = np.hypot(uu, vv) * 1e-3
        cos_phi = 50e-3 / np.hypot(50e-3, r)
        transmittance = np.exp(-0.1 * 10 / cos_phi)
        clear = illuminance.film_illuminance_exact(50.0, 0.5e-3, 50e-3, r)
        expected = float(np.mean(clear * transmittance))
        se = float(np.mean(clear)) * math.sqrt(math.exp(-1) * (1 - math.exp(-1)) / (128 * 64))
        assert abs(float(np.mean(image.channel("Y"))) - expected) <= 3.29 * se + 2e-4 * expected


# ------------------------------------------------------------------------------------------- photometry
class TestEmitters:
    @pytest.mark.parametrize(("kind", "quantity", "units"), [("mono", "illuminance", "lux"),
                                                             ("rgb", "illuminance", "lux"),
                                                             ("mono", "irradiance", "W/m^2")])
    def test_area_radiance_is_luminance_unscaled(self, emitting_wall, kind, quantity, units):
        """radiance 50 in an illuminance scene is 50 cd/m^2 (in an irradiance scene 50 W m^-2 sr^-1): every film
        pixel sees it through the whole pinhole,
        E = pi L F(d/2, S_I, r) at the pixel centre; the pixel mean departs from it by < 1.2e-4 relative
        (see the point-light test: F varies as cos^4 here, less than cos^7) and the value is float32:
        2e-4 relative over the whole 8 x 8 film (r <= 2.9 mm: F's curvature over a pixel, 4 (0.5/50)^2 / 2
        = 2e-4 at most, a third of it in the mean)."""
        from imageform.variants import select_variant

        scene = imf.load_scene(scene_dict(emitting_wall, unit=10, render={"quantity": quantity}))
        image = imf.render(scene, spp=16, seed=2, variant=select_variant(kind))
        uu, vv = np.meshgrid(image.u, image.v)
        r = np.hypot(uu, vv) * 1e-3
        expected = illuminance.film_illuminance_exact(50.0, 0.5e-3, 50e-3, r)
        np.testing.assert_allclose(image.channel("Y"), expected, rtol=2e-4)
        assert image.metadata["imageform:units"] == units

    def test_objects_and_lights_beside_the_file(self, emitting_wall, mono_variant):
        """An imageform plane of 0 cd/m^2 in front of half the wall (the camera's world, in mm) blacks out
        that half: the file's coordinates x unit are the scene file's millimetres."""
        raw = scene_dict(emitting_wall, unit=10, objects=[
            {"type": "plane", "center": [-500, 0, 900], "size": [1000, 3000], "luminance": 0}])
        image = imf.render(imf.load_scene(raw), spp=4, seed=3)
        y = image.channel("Y")
        # Mitsuba's look-at frame: world -x is on the film's right half (u > 0). The pinhole's blur of the
        # plane's edge is d (S_I + D) / D = 0.53 mm wide on the film: pixels (0.5 mm) whose centre is more
        # than 0.27 + 0.25 mm from u = 0 are wholly in or out of the shadow
        right, left = y[:, image.u > 0.55], y[:, image.u < -0.55]
        assert right.max() == 0.0 and left.min() > 0.9 * illuminance.film_illuminance_exact(
            50.0, 0.5e-3, 50e-3, 3e-3)

    def test_sensor_attached_to_a_shape_is_dropped(self, tmp_path, mono_variant):
        """An irradiance meter on a shape is a sensor too: dropped, so imageform's camera is the scene's only one."""
        body = ('<shape type="sphere"><float name="radius" value="1"/><point name="center" x="0" y="0" z="500"/>'
                '<sensor type="irradiancemeter"><film type="hdrfilm"><integer name="width" value="1"/>'
                '<integer name="height" value="1"/></film></sensor></shape>'
                + RECTANGLE_FACING_CAMERA.format(half=100, z=100, surface='<emitter type="area"/>'))
        path = write(tmp_path, "meter.xml", xml(body))
        scene = imf.load_scene(scene_dict(path))
        assert any("irradiancemeter" in text for text in scene.mitsuba.dropped)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            image = imf.render(scene, spp=1)
        assert image.data.shape[:2] == (8, 8) and image.channel("Y").min() > 0

    def test_dropped_sensor_and_integrator_one_warning(self, tmp_path, mono_variant):
        from imageform.scene.errors import SceneWarning

        body = ('<integrator type="path"/><sensor type="perspective"><film type="hdrfilm">'
                '<integer name="width" value="4"/><integer name="height" value="4"/></film></sensor>'
                + RECTANGLE_FACING_CAMERA.format(half=100, z=100, surface='<emitter type="area"/>'))
        path = write(tmp_path, "cam.xml", xml(body))
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            imf.render(imf.load_scene(scene_dict(path)), spp=1)
        ours = [str(w.message) for w in caught if issubclass(w.category, SceneWarning) and "dropped" in
                str(w.message)]
        assert len(ours) == 1 and "\n" not in ours[0]
        assert "sensor 'perspective' (cam.xml line 2)" in ours[0] and "integrator 'path' (cam.xml line 2)" in ours[0]


# ------------------------------------------------------------------------------------------- sweeps
class TestSweepIdentity:
    def test_changed_xml_changes_case_id_and_seed(self, tmp_path, emitting_wall):
        from imageform.sweeps.plan import load_sweep

        sweep = {"scene": scene_dict(emitting_wall), "grid": {"render.spp": [4]}}
        before = load_sweep(sweep).resolved[0]
        emitting_wall.write_text(emitting_wall.read_text().replace('value="50"', 'value="60"'))
        after = load_sweep(sweep).resolved[0]
        assert before[0] != after[0]
        assert before[1]["render"]["seed"] != after[1]["render"]["seed"]
        assert "sha256" not in after[1]["mitsuba"]          # the scene itself is unchanged

    def test_sweep_input_files_hold_the_xml(self, tmp_path, emitting_wall):
        from imageform.sweeps.plan import input_files, load_sweep

        sweep = load_sweep({"scene": scene_dict(emitting_wall), "grid": {"render.spp": [4, 8, 12]}})
        files = input_files(sweep)
        assert files.count(emitting_wall.resolve()) == 1


# ------------------------------------------------------------------------------------------- example
def test_shipped_example_room(mono_variant):
    scene = imf.load_scene(ROOT / "scenes" / "mitsuba_room.toml")
    assert scene.camera.table["prescription"].endswith("dgauss.50mm.dat") and scene.sensor is not None
    assert (ROOT / "scenes" / "room.xml").resolve() in scene.input_files


def test_sidecar_records_the_file(tmp_path, emitting_wall):
    from imageform.scene.mitsuba_file import content_digest
    from imageform.scene.output import resolved_scene

    scene = imf.load_scene(scene_dict(emitting_wall, mitsuba={"parameters": {}}))
    table = resolved_scene(scene)["mitsuba"]
    assert table["file"] == str(emitting_wall.resolve()) and table["unit"] == 10
    before = table["sha256"]
    emitting_wall.write_text(emitting_wall.read_text() + " ")
    assert content_digest(scene.mitsuba) != before


def test_render_refuses_to_overwrite_the_xml(tmp_path, emitting_wall, capsys):
    """The XML is an input: an output of the same path is refused before any work, even with --force."""
    from imageform.cli import main

    named = tmp_path / "wall.exr"                  # an XML file may have any name
    named.write_text(emitting_wall.read_text())
    scene = tmp_path / "s.toml"
    scene.write_text('[camera]\ntype = "pinhole"\naperture_diameter = 0.5\nimage_distance = 50\n'
                     '[camera.film]\nwidth = 4\nheight = 4\npixels = [8, 8]\n'
                     '[mitsuba]\nfile = "wall.exr"\nunit = 10\n')
    before = named.read_bytes()
    assert main(["render", str(scene), "-o", str(named), "--force"]) == 2
    assert "is an input of this command" in capsys.readouterr().err
    assert named.read_bytes() == before


def test_camera_comparison_figure(tmp_path):
    """The figure of the two validation rows: nothing without their data, a PNG and a PDF with it."""
    from imageform.figures.mitsuba_scene import camera_comparison

    assert camera_comparison({}, tmp_path) == []
    picture = np.outer(np.arange(1.0, 5.0), np.ones(6)).tolist()
    series = {"builtin": picture, "physical": picture, "u": list(np.linspace(-2.5, 2.5, 6)),
              "v": list(np.linspace(1.5, -1.5, 4)), "builtin_name": "perspective", "ratio": 1.0, "stderr": 0.001}
    paths = camera_comparison({"mitsuba_scene": {"pinhole": series}}, tmp_path)
    assert [Path(p).suffix for p in paths] == [".png", ".pdf"] and all(Path(p).stat().st_size > 0 for p in paths)


def test_instances_scale_once(tmp_path, mono_variant):
    """A shapegroup's members are in the group's frame: only the instance is scaled (unit = 10: x 0.01 m)."""
    import mitsuba as mi

    from imageform.scene.mitsuba_file import mitsuba_entries

    path = write(tmp_path, "inst.xml", xml(
        '<shape type="shapegroup" id="ball"><shape type="sphere"><float name="radius" value="5"/></shape></shape>'
        '<shape type="instance"><ref id="ball"/><transform name="to_world"><translate z="100"/></transform>'
        '</shape>'))
    scene = imf.load_scene(scene_dict(path, unit=10))
    mi.set_variant(mono_variant)
    (shape,) = [e for k, e in mitsuba_entries(mi, scene.mitsuba, mono_variant).items() if k.startswith("mitsuba_shape")]
    box = shape.bbox()
    np.testing.assert_allclose(np.array(box.min).ravel(), [-0.05, -0.05, 0.95], atol=1e-6)
    np.testing.assert_allclose(np.array(box.max).ravel(), [0.05, 0.05, 1.05], atol=1e-6)
