"""The sidecar's predictions: made for what the user set up, before the render, and never a reason to stop it.

A film in front of or behind focus (the docs' compound example, a thin lens at S_I < f, a diverging lens, the
double Gauss at 30 mm, focus at 1e30 mm) renders and gets its predictions, with no error naming a key the user
never gave. One datum per focus distance.
"""

from pathlib import Path

import numpy as np
import pytest

import imageform as imf
from imageform.scene import output as output_module
from imageform.scene import predict as predict_module
from imageform.scene.output import render_to_files
from imageform.scene.predict import predictions

ROOT = Path(__file__).resolve().parents[2]
DGAUSS = str(ROOT / "scenes" / "lenses" / "dgauss.50mm.dat")
FILM = {"width": 4, "height": 4, "pixels": [8, 8]}
OBJECTS = [{"type": "plane", "center": [0, 0, 2000], "size": [2000, 2000], "luminance": 100},
           {"type": "point", "center": [0, 0, 1000], "radius": 0.1, "luminance": 1e4}]
# a patterned plane has no single luminance: no on-axis illuminance quadrature (seconds through a real lens)
PATTERNED = [{"type": "plane", "center": [0, 0, 2000], "size": [2000, 2000], "emissive": True,
              "pattern": {"type": "checker", "period": 100, "low": 1, "high": 2}}]
# the two-element compound lens of docs/scene-format.md, with its own film distance
DOCS_COMPOUND = {"type": "compound", "elements": [{"focal_length": 100, "behind": 0, "diameter": 25},
                                                  {"focal_length": -50, "behind": 60, "diameter": 8}],
                 "image_distance": 120}
DEFOCUSED = {
    "docs_compound": DOCS_COMPOUND,
    "thin_lens_in_front_of_focus": {"type": "thin_lens", "focal_length": 50, "f_number": 4, "image_distance": 45},
    "diverging_lens": {"type": "thin_lens", "focal_length": -50, "aperture_diameter": 10, "image_distance": 45},
    "double_gauss_at_30": {"type": "lens", "prescription": DGAUSS, "image_distance": 30},
}


@pytest.fixture(autouse=True)
def quick_ray_efficiency(monkeypatch):
    """The lens camera's 200k-ray sampling efficiency is not what these tests are about (7 s a lens)."""
    from imageform.cameras import lens_sensor

    monkeypatch.setattr(lens_sensor, "sampling_efficiency", lambda model: 0.5)


def scene_with(camera, objects=OBJECTS, spp=1):
    return imf.load_scene({"render": {"spp": spp, "integrator": "path"}, "camera": camera | {"film": FILM},
                           "objects": objects})


class TestDefocusedFilm:
    @pytest.mark.parametrize("name", sorted(DEFOCUSED))
    def test_predictions_report_what_is_missing(self, name):
        lens = DEFOCUSED[name]["type"] == "lens"       # its real-ray analyses take seconds: a patterned plane
        out = predictions(scene_with(DEFOCUSED[name], PATTERNED if lens else OBJECTS))
        assert out["focus_distance_mm"] is None
        assert "no real object is in focus" in out["missing"]["focus_distance_mm"]
        # what holds is still predicted: the chief-ray magnification of each object's defocused image
        assert out["objects"][0]["magnification"] < 0

    def test_focus_at_1e30_is_focus_at_infinity(self):
        """1e30 mm puts the film on the rear focal plane up to rounding (the double Gauss's sums then gave
        -2.8e17 mm and a failed render): it is focused at infinity, and predicted as such."""
        scene = scene_with({"type": "lens", "prescription": DGAUSS, "focus_distance": 1e30}, PATTERNED)
        out = predictions(scene)
        assert out["focus_distance_mm"] is None and out["magnification_at_focus"] == 0.0
        assert out["missing"] == {}
        assert scene.camera.model.focus_distance_from_origin() == float("inf")

    @pytest.mark.parametrize("name", ["docs_compound", "thin_lens_in_front_of_focus", "diverging_lens"])
    def test_renders_with_its_sidecar(self, name, tmp_path):
        exr, side, image, sidecar = render_to_files(scene_with(DEFOCUSED[name]), tmp_path / "o.exr", spp=1)
        assert exr.is_file() and side.is_file() and float(image.data.sum()) > 0
        assert "focus_distance_mm" in sidecar["predictions"]["missing"]

    def test_thin_lens_blur_of_a_defocused_film(self):
        """f = 50 mm, D = 12.5 mm, film at 45 mm, point at 1 m: its image lies at 1000 * 50 / 950 = 52.632 mm,
        so C = 12.5 (1 - 45 / 52.632) = 1.8125 mm and M = -45 / 1000."""
        entry = predictions(scene_with(DEFOCUSED["thin_lens_in_front_of_focus"]))["objects"][1]
        assert entry["blur_circle_diameter_mm"] == pytest.approx(1.8125, rel=1e-12)
        assert entry["magnification"] == pytest.approx(-0.045, rel=1e-12)
        assert entry["in_focus"] is False

    def test_the_docs_compound_example_renders_with_its_sidecar(self, tmp_path):
        exr, side, image, sidecar = render_to_files(scene_with(DOCS_COMPOUND), tmp_path / "c.exr", spp=1)
        assert exr.is_file() and side.is_file()
        assert "focus_distance_mm" in sidecar["predictions"]["missing"]
        assert "focus" not in image.metadata          # no real object is in focus: no EXR focus attribute


class TestOrder:
    def test_predictions_are_made_before_the_render(self, monkeypatch, tmp_path):
        def broken(scene):
            raise RuntimeError("prediction failed")

        called = []
        monkeypatch.setattr(output_module, "predictions", broken)
        monkeypatch.setattr(output_module, "render", lambda *a, **k: called.append(1))
        with pytest.raises(RuntimeError, match="prediction failed"):
            render_to_files(scene_with(DEFOCUSED["thin_lens_in_front_of_focus"]), tmp_path / "o.exr")
        assert not called

    def test_a_lens_analysis_error_is_a_missing_prediction(self, monkeypatch):
        def no_chief_ray(scene, spec):
            raise ValueError("no real chief ray reaches the stop")

        monkeypatch.setattr(predict_module, "_lens_point_predictions", no_chief_ray)
        out = predictions(scene_with({"type": "lens", "prescription": DGAUSS, "focus_distance": 1000}))
        assert out["missing"]["objects.1.real_ray_spot_rms_diameter_mm"] == "no real chief ray reaches the stop"
        assert "real_ray_spot_rms_diameter_mm" not in out["objects"][1]


class TestDatums:
    def test_compound_focus_distance_keeps_the_key_datum(self):
        """Two 100 mm lenses 50 mm apart (f = 66.7 mm, front principal plane 33.3 mm behind the front element)
        focused at 1000 mm from the front element: the resolved key, the sidecar and the EXR all say 1000 mm."""
        camera = {"type": "compound", "focus_distance": 1000,
                  "elements": [{"focal_length": 100, "behind": 0, "diameter": 20},
                               {"focal_length": 100, "behind": 50, "diameter": 20}]}
        scene = scene_with(camera)
        assert scene.camera.table["focus_distance"] == pytest.approx(1000.0, rel=1e-12)
        out = predictions(scene)
        assert out["focus_distance_mm"] == pytest.approx(1000.0, rel=1e-12)
        assert out["focus_distance_from_front_principal_plane_mm"] == pytest.approx(1000 + 100 / 3, rel=1e-12)
        image = imf.render(scene, spp=1)
        assert image.metadata["focus"] == float(np.float32(1.0))

    def test_real_lens_focus_is_from_the_front_vertex(self):
        scene = scene_with({"type": "lens", "prescription": DGAUSS, "focus_distance": 2000})
        assert scene.camera.table["focus_distance"] == pytest.approx(2000.0, rel=1e-9)
        assert scene.camera.model.focus_distance_from_origin() == pytest.approx(2.0, rel=1e-9)
