"""A scaled ``to_world`` is refused by every imageform sensor, as Mitsuba's ``thinlens`` refuses it."""

import numpy as np
import pytest

from imageform.cameras import CameraModel, Film, sensor_dict

FILM = Film(0.004, 0.004, (4, 4))
MODELS = {"pinhole": CameraModel.pinhole(0.5e-3, 0.05, FILM),
          "thin_lens": CameraModel.thin_lens(0.05, 0.01, 0.055, FILM),
          "compound": CameraModel.compound([(0.1, 0.0, 0.02), (0.1, 0.05, 0.02)], 0.07, FILM)}


@pytest.fixture(scope="module")
def mi():
    mitsuba = pytest.importorskip("mitsuba")
    mitsuba.set_variant("llvm_ad_mono")
    return mitsuba


@pytest.mark.parametrize("kind", sorted(MODELS))
def test_a_scaled_pose_is_refused(mi, kind):
    entry = sensor_dict(MODELS[kind], spp=1)
    entry["to_world"] = mi.ScalarTransform4f().scale([1.0, 1.0, 1.01])   # 1 % stretch along the axis
    with pytest.raises((RuntimeError, ValueError), match=r"to_world has scale factors \(column lengths 1, 1, 1\.01\)"):
        mi.load_dict(entry)


@pytest.mark.parametrize("kind", sorted(MODELS))
def test_a_rigid_pose_with_a_mirror_is_accepted(mi, kind):
    entry = sensor_dict(MODELS[kind], spp=1)
    entry["to_world"] = mi.ScalarTransform4f().translate([1.0, 2.0, 3.0]).rotate([0, 1, 0], 30).scale([-1, 1, 1])
    sensor = mi.load_dict(entry)
    assert np.allclose(np.array(sensor.world_transform().translation()).ravel(), [1.0, 2.0, 3.0])


def test_a_scale_set_through_the_parameters_is_refused(mi):
    sensor = mi.load_dict(sensor_dict(MODELS["thin_lens"], spp=1))
    params = mi.traverse(sensor)
    params["to_world"] = mi.ScalarTransform4f().scale(2.0)
    with pytest.raises((RuntimeError, ValueError), match="to_world has scale factors"):
        params.update()


def test_the_lens_camera_refuses_it_too(mi):
    from pathlib import Path

    from imageform.optics import lens

    p = lens.load_prescription(Path(__file__).resolve().parents[2] / "scenes" / "lenses" / "dgauss.50mm.dat")
    entry = sensor_dict(CameraModel.lens(p, lens.image_distance(p, 1.0), FILM), spp=1)
    entry["to_world"] = mi.ScalarTransform4f().scale([1.0, 1.0, 1.01])
    with pytest.raises((RuntimeError, ValueError), match="to_world has scale factors"):
        mi.load_dict(entry)
