"""Tests of the scene loader: the contract's keys, strict validation, SI resolution."""

import math
import re
from pathlib import Path

import pytest

import imageform as imf
from imageform.scene.schema import SceneError

from ..scenes import small_scene, write_scene

ROOT = Path(__file__).resolve().parents[2]
INVALID = sorted((ROOT / "tests" / "data" / "invalid").glob("*.toml"))
SCENES = sorted((ROOT / "scenes").glob("*.toml"))


def expected_message(path):
    first = path.read_text().splitlines()[0]
    assert first.startswith("# expect: "), f"{path.name} lacks its '# expect:' line"
    return first[len("# expect: "):]


class TestInvalidFiles:
    def test_at_least_25(self):
        assert len(INVALID) >= 25

    @pytest.mark.parametrize("path", INVALID, ids=[p.stem for p in INVALID])
    def test_clear_one_line_error(self, path):
        with pytest.raises(SceneError) as info:
            imf.load_scene(path)
        message = str(info.value)
        assert "\n" not in message.strip() or "TOML" in message
        assert re.search(expected_message(path), message), message


class TestValidScenes:
    @pytest.mark.parametrize("path", SCENES, ids=[p.stem for p in SCENES])
    def test_loads(self, path):
        scene = imf.load_scene(path)
        assert (scene.objects or scene.mitsuba is not None) and scene.camera.model.film.pixels[0] >= 1

    def test_si_units(self):
        scene = imf.load_scene(ROOT / "scenes" / "example3.toml")
        model = scene.camera.model
        assert model.focal_length == pytest.approx(0.05)
        assert model.aperture_diameter == pytest.approx(0.05 / 2.8)
        assert model.image_distance == pytest.approx(0.055)
        assert model.film.width == pytest.approx(0.008)
        assert scene.objects[0].center[2] == pytest.approx(0.543908)

    def test_dict_equals_file(self):
        import tomllib

        path = ROOT / "scenes" / "example2.toml"
        a = imf.load_scene(path)
        b = imf.load_scene(tomllib.loads(path.read_text()))
        assert a.camera.model == b.camera.model and a.objects == b.objects

    def test_dict_errors_too(self):
        with pytest.raises(SceneError, match="scene.camera is missing"):
            imf.load_scene({"objects": []})

    def test_focus_distance_resolves_image_distance(self):
        scene = imf.load_scene(ROOT / "scenes" / "example2.toml")
        assert scene.camera.table["image_distance"] == pytest.approx(100 / 3)
        assert scene.camera.table["focus_distance"] == pytest.approx(100.0)

    def test_tilt_in_radians(self):
        scene = imf.load_scene(ROOT / "scenes" / "example4.toml")
        assert scene.camera.model.film.tilt[0] == pytest.approx(math.radians(19.0256))

    def test_compound_focus(self):
        scene = imf.load_scene(ROOT / "scenes" / "compound.toml")
        assert scene.camera.model.focal_length == pytest.approx(0.2 / 3)
        assert scene.camera.model.focus_distance_from_origin() == pytest.approx(1.0)
        # the key keeps its datum (the front element) in the resolved table
        assert scene.camera.table["focus_distance"] == pytest.approx(1000.0)

    def test_missing_file(self):
        with pytest.raises(SceneError, match="does not exist"):
            imf.load_scene("no/such/scene.toml")


# ---------------------------------------------------------------------------------------------- input files
COLOUR_SCENE = {  # a pinhole camera, a luminous plane 1 m away, a colour sensor
    "camera": {"type": "pinhole", "focal_length": None, "f_number": None, "aperture_diameter": 0.5},
    "film": {"width": 4, "height": 4, "pixels": [4, 4]},
    "plane": {"center": [0, 0, 1000], "size": [100, 100], "luminance": 10},
    "sensor": {"exposure_time": 1, "quantum_efficiency": 0.5, "gain": 0.1, "dark_noise": 1, "full_well": None,
               "bits": None, "cfa": "RGGB"},
}


def _colour_scene_file(folder: Path, curves: str, isp: str = "") -> Path:
    """A scene with a colour sensor in ``folder``, its curves ``curves`` (a CSV beside it or a camera name)."""
    (folder / "curves").mkdir(exist_ok=True)
    (folder / "curves" / "camera.txt").write_text("wavelength_nm,r,g,b\n400,0,1,2\n500,2,4,1\n700,4,1,0\n")
    sensor = COLOUR_SCENE["sensor"] | {"spectral_sensitivity": curves}
    return write_scene(folder / "s.toml", small_scene(**COLOUR_SCENE | {"sensor": sensor}), isp)


class TestInputFiles:
    def test_a_relative_sensitivity_file_of_any_suffix_is_beside_the_scene(self, tmp_path, monkeypatch):
        """Not on the working folder: a path without .csv is still the scene folder's file, and an input."""
        elsewhere = tmp_path / "elsewhere"
        elsewhere.mkdir()
        monkeypatch.chdir(elsewhere)
        scene = imf.load_scene(_colour_scene_file(tmp_path, "curves/camera.txt"))
        csv = tmp_path / "curves" / "camera.txt"
        assert scene.sensor.sensitivity.name == str(csv)
        assert csv in scene.input_files and scene.folder == tmp_path.resolve()

    def test_a_camera_name_stays_a_name(self, tmp_path):
        scene = imf.load_scene(_colour_scene_file(tmp_path, "Nikon 5100 (NPL)"))
        assert scene.sensor.sensitivity.name == "Nikon 5100 (NPL)"
        assert scene.input_files == (tmp_path / "s.toml",)

    def test_a_missing_sensitivity_file_is_named_in_one_line(self, tmp_path):
        with pytest.raises(SceneError) as info:
            imf.load_scene(_colour_scene_file(tmp_path, "curves/none.txt"))
        message = str(info.value)
        assert "\n" not in message and "sensor.spectral_sensitivity = 'curves/none.txt' is invalid" in message
        assert str(tmp_path / "curves" / "none.txt") in message and "Nikon 5100 (NPL)" in message

    def test_input_path_is_the_loaders_rule(self, tmp_path):
        from imageform.inputs import input_path

        scene = imf.load_scene(ROOT / "scenes" / "lens_dgauss.toml")
        label = scene.raw["camera"]["prescription"]
        assert input_path(label, scene.folder) in scene.input_files and input_path(label, scene.folder).is_file()
        assert imf.load_scene(tomllib_loads(ROOT / "scenes" / "example2.toml")).folder is None


def tomllib_loads(path: Path) -> dict:
    import tomllib

    return tomllib.loads(path.read_text())


def test_a_mistyped_key_names_the_nearest_valid_one():
    hint = r"camera.focal_lenght is not a valid key \(did you mean `focal_length`\?\)"
    with pytest.raises(imf.SceneError, match=hint):
        imf.load_scene({"camera": {"type": "thin_lens", "focal_lenght": 50.0}, "objects": []})


def test_numpy_numbers_are_numbers():
    """A Python caller's numpy scalars and arrays are the numbers they hold (as TOML's would be)."""
    import numpy as np

    from imageform.optics.lens import prescription_from_table

    lens = prescription_from_table({"surfaces": [
        {"radius": np.float64(50.0), "thickness": np.float32(5.0), "n": 1.5, "diameter": np.int64(20)},
        {"radius": np.float64(-200.0), "thickness": 0.0, "diameter": 20.0}, {"stop": np.bool_(True), "diameter": 10}]})
    assert lens.surfaces[0].radius == pytest.approx(0.05) and lens.surfaces[2].stop
