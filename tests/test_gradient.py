"""imf.gradient: derivatives of renders against central finite differences (common random numbers), reverse mode
against forward mode, and the one-line refusals.

Every comparison is judged as a report row is: ``|AD - FD(h)| <= k SE + |h^2 f'''/6| + rounding``, ``SE`` over
batches (seeds) of the per-batch difference, ``k`` from Student's t at a family-wise rate of 1 % over this
file's comparisons (:func:`imageform.validate.bounds.k_factor`), the truncation from two steps
(:class:`imageform.validate.experiments.derivatives.FDComparison`).
"""

import numpy as np
import pytest

from imageform.scene.schema import load_scene
from imageform.validate import bounds
from imageform.validate.experiments.derivatives import (
    LENS_FILE,
    edge_scene,
    fd_comparison,
    lens_rim_residual,
    smooth_scene,
)

BATCHES = 4
COMPARISONS = 15          # the FD comparisons of this file (fast and slow): the family of k
K = bounds.k_factor(BATCHES, COMPARISONS)
THIN = {"type": "thin_lens", "focal_length": 50.0, "f_number": 2.8, "image_distance": 53.0}


def _small(raw, pixels=4):
    raw["camera"]["film"] = {"width": 2.0, "height": 2.0, "pixels": [pixels, pixels]}
    return raw


def _agrees(result, k=K):
    gap = abs(np.mean(result.ad) - np.mean(result.fd))
    return gap <= k * result.stderr + result.model_error, gap, k * result.stderr + result.model_error


def test_thin_lens_image_distance_matches_finite_difference():
    result = fd_comparison(_small(smooth_scene(THIN)), "camera.image_distance", 0.5, spp=8, batches=BATCHES,
                           seed=11)
    ok, gap, bound = _agrees(result)
    assert abs(np.mean(result.fd)) > 10 * bound            # a derivative that is there, not noise
    assert ok, (np.mean(result.ad), np.mean(result.fd), gap, bound)


def test_reverse_mode_equals_forward_mode(monkeypatch):
    """Reverse mode against forward mode, each path of :func:`reverse` against an independent one:

    - two keys (Mitsuba's backward pass), a linear loss: d(mean of Y)/d(key) = the mean of the forward-mode image;
    - one key, a nonlinear loss ``mean(Y^2)``: the image gradient contracted with a forward-mode film (the path
      :func:`reverse` takes for one key) = Mitsuba's backward pass for that key (forced by
      ``REVERSE_BY_FORWARD_KEYS = 0``); both use the same primal image, so ``dL/dY = 2 Y / N`` is the same and
      only the derivative films' samples differ.
    """
    import drjit as dr

    from imageform.scene import gradient as g

    keys = ["camera.image_distance", "camera.f_number"]
    setup = g.GradientSetup(load_scene(_small(smooth_scene(THIN))), keys, 4, 3)

    def squares(image):
        return dr.mean(image * image, axis=None)

    diffs = {k: [] for k in [*keys, "one"]}
    scale = {}
    for b in range(BATCHES):
        setup.seed = 3 + b
        films = g.forward_films(setup, keys)
        _, grads = g.reverse(setup, keys, lambda image: dr.mean(image, axis=None))
        for k in keys:
            diffs[k].append(grads[k] - films[k][0].mean())
            scale[k] = abs(films[k][0].mean())
            assert scale[k] > 1.0
        _, by_film = g.reverse(setup, keys[:1], squares)                  # the forward-film path (one key)
        with monkeypatch.context() as m:
            m.setattr(g, "REVERSE_BY_FORWARD_KEYS", 0)
            _, backward = g.reverse(setup, keys[:1], squares)             # Mitsuba's backward pass
        diffs["one"].append(by_film[keys[0]] - backward[keys[0]])
        scale["one"] = abs(backward[keys[0]])
        assert scale["one"] > 1.0
    k2 = bounds.k_factor(BATCHES, 3)
    for k, d in diffs.items():
        d = np.asarray(d)
        se = d.std(ddof=1) / np.sqrt(len(d))
        assert abs(d.mean()) <= k2 * se + 1e-6 * scale[k], (k, d)


def test_unknown_key_is_refused_in_one_line_listing_the_valid_ones():
    import imageform as imf

    scene = load_scene(_small(smooth_scene(THIN)))
    with pytest.raises(ValueError) as error:
        imf.gradient(scene, ["camera.image_distanse"])
    text = str(error.value)
    assert "\n" not in text and "camera.image_distanse" in text and "camera.f_number" in text
    assert "objects.0.center.2" in text


@pytest.mark.parametrize("parameters, fragment", [("camera.f_number", "non-empty list"), ([], "non-empty list"),
                                                  (["camera.f_number", "camera.f_number"], "named twice")])
def test_bad_parameter_lists_are_refused(parameters, fragment):
    import imageform as imf

    with pytest.raises(ValueError, match=fragment):
        imf.gradient(load_scene(_small(smooth_scene(THIN))), parameters)


def test_bad_loss_and_boundary_are_refused():
    from imageform.scene.gradient import gradient

    scene = load_scene(_small(smooth_scene(THIN)))
    with pytest.raises(ValueError, match="loss = 3"):
        gradient(scene, ["camera.f_number"], loss=3)
    with pytest.raises(ValueError, match="boundary = 'yes'"):
        gradient(scene, ["camera.f_number"], boundary="yes")
    with pytest.raises(ValueError, match="loss returned .* it must return a Dr.Jit scalar"):
        gradient(scene, ["camera.f_number"], spp=1, loss=lambda image: image)        # an image, not a scalar


def test_lens_camera_stop_is_not_differentiable():
    """The lens camera's stop is a mask inside its sampling: its keys are refused, naming the valid ones."""
    from imageform.resources import scenes_folder
    from imageform.scene.gradient import differentiable_keys

    camera = {"type": "lens", "prescription": str(scenes_folder() / LENS_FILE), "f_number": 4.0,
              "image_distance": 40.0}
    scene = load_scene(_small(smooth_scene(camera)))
    keys = differentiable_keys(scene)
    assert "camera.image_distance" in keys and "camera.f_number" not in keys
    import imageform as imf

    with pytest.raises(ValueError, match="camera.f_number' is not a differentiable key.*camera.image_distance"):
        imf.gradient(scene, ["camera.f_number"])


def test_a_colorchecker_moves_with_all_its_shapes():
    """objects.N.center.K of a colorchecker is a differentiable key, and its theta moves every shape of the chart
    (24 patches and the ground) by theta mm along K, and nothing else."""
    from imageform.scene.gradient import GradientSetup, differentiable_keys

    raw = _small(smooth_scene(THIN))
    raw["objects"].insert(0, {"type": "colorchecker", "center": [0.0, 0.0, 900.0], "size": [279.0, 190.0]})
    scene = load_scene(raw)
    assert "objects.0.center.0" in differentiable_keys(scene)
    setup = GradientSetup(scene, ["objects.0.center.0"], 1, 0)
    keys, axis = setup.shape_keys["objects.0.center.0"]
    names = sorted(k.split(".")[0] for k in keys)
    assert axis == 0 and names == sorted([f"object_0_patch{k:02d}" for k in range(24)] + ["object_0_ground"])
    before = {k: np.array(setup.params[k].matrix if k.endswith("to_world") else setup.params[k]) for k in keys}
    setup.attach({"objects.0.center.0": setup.mi.Float(2.0)})             # 2 mm along x
    for k in keys:
        after = np.array(setup.params[k].matrix if k.endswith("to_world") else setup.params[k])
        if k.endswith("to_world"):
            moved = after.reshape(4, 4) - before[k].reshape(4, 4)
            assert moved[0, 3] == pytest.approx(2e-3, rel=1e-5) and np.allclose(np.delete(moved.ravel(), 3), 0)
        else:
            moved = (after - before[k]).reshape(-1, 3)
            assert np.allclose(moved[:, 0], 2e-3, rtol=1e-3) and np.allclose(moved[:, 1:], 0, atol=1e-7)
    setup.attach(None)
    assert "object_1.to_world" not in keys and all(not k.startswith("object_1") for k in keys)


def test_a_relative_prescription_is_resolved_as_the_loader_did(tmp_path, monkeypatch):
    """A key the loader derives camera parameters from reloads the camera from its table: its relative
    prescription is the scene folder's file, not the first input file whose name ends with it (here the scene
    file itself, 'big.dat', which is no prescription: reading it would fail)."""
    import shutil

    from imageform.resources import scenes_folder
    from imageform.scene.gradient import camera_parameter_tangent

    shutil.copy(scenes_folder() / LENS_FILE, tmp_path / "g.dat")
    scene_file = tmp_path / "big.dat"
    scene_file.write_text('[camera]\ntype = "lens"\nprescription = "g.dat"\nf_number = 4\nfocus_distance = 1000\n'
                          '[camera.film]\nwidth = 2\nheight = 2\npixels = [4, 4]\n'
                          '[[objects]]\ntype = "disk"\ncenter = [0, 0, 1000]\nradius = 3000\nreflectance = 0.5\n')
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    scene = load_scene(scene_file)
    tangent = camera_parameter_tangent(scene, "camera.focus_distance")
    # a farther focus brings the film nearer: dS_I/dS < 0, of the order of the square of the magnification
    f = scene.camera.model.focal_length
    assert set(tangent) == {"image_distance"}
    assert -1e-3 * 10 * (f / 1.0) ** 2 < tangent["image_distance"] < 0


def test_camera_parameter_tangent_of_f_number_is_the_aperture_derivative():
    """d(aperture diameter)/dN = -f / N^2 through the loader (f = 50 mm, N = 2.8), to 1e-9; nothing else moves."""
    from imageform.scene.gradient import camera_parameter_tangent

    tangent = camera_parameter_tangent(load_scene(_small(smooth_scene(THIN))), "camera.f_number")
    assert set(tangent) == {"aperture_diameter"}
    assert tangent["aperture_diameter"] == pytest.approx(-50e-3 / 2.8**2, rel=1e-9)


def test_a_camera_parameter_key_is_the_plugin_parameter():
    """``camera.image_distance`` (mm) is the plugin's ``image_distance`` (m): 1e-3 per mm, no finite difference;
    its chain with the plugin's kernel tangent moves the film centre 1e-3 m per mm along the axis, nothing else."""
    from imageform.scene.gradient import GradientSetup, camera_parameter_tangent

    scene = load_scene(_small(smooth_scene(THIN)))
    assert camera_parameter_tangent(scene, "camera.image_distance") == {"image_distance": 1e-3}
    setup = GradientSetup(scene, ["camera.image_distance"], 1, 0)
    tangent = setup.tangents["camera.image_distance"]
    assert tangent["centre"] == pytest.approx([0.0, 0.0, -1e-3], abs=1e-12)
    assert all(np.all(v == 0) for k, v in tangent.items() if k != "centre")


def test_a_camera_key_beside_an_object_key_gives_its_own_derivative():
    """Forward mode differentiates each key on its own passes: the camera key's film beside an object key is the
    film it has alone (same seed, same samples: equal up to float32 rounding, 1e-5 being a hundred ulps, as the
    kernels that hold the object's vertices differ), and the object key moves the object, not the camera."""
    from imageform.scene.gradient import gradient

    scene = load_scene(_small(smooth_scene(THIN)))
    alone = gradient(scene, ["camera.image_distance"], spp=2, seed=5)["camera.image_distance"].data
    both = gradient(scene, ["objects.0.center.2", "camera.image_distance"], spp=2, seed=5)
    assert np.allclose(both["camera.image_distance"].data, alone, rtol=1e-5, atol=0) and np.abs(alone).max() > 0
    assert not np.allclose(both["objects.0.center.2"].data, alone, rtol=1e-2)


# ---------------------------------------------------------------------------------------------- slow: every camera
CAMERAS = {
    "pinhole": ({"type": "pinhole", "aperture_diameter": 1.0, "image_distance": 50.0}, 1.0, None),
    "thick_lens": ({"type": "thick_lens", "focal_length": 50.0, "f_number": 2.8, "image_distance": 53.0,
                    "principal_plane_separation": 8.0}, 0.5, None),
}
COMPOUND = {"type": "compound", "image_distance": 45.0,
            "elements": [{"focal_length": 100.0, "behind": 0.0, "diameter": 40.0},
                         {"focal_length": 100.0, "behind": 10.0, "diameter": 10.0}]}


@pytest.mark.slow
@pytest.mark.parametrize("kind", sorted(CAMERAS))
def test_every_camera_image_distance_matches_finite_difference(kind):
    camera, step, region = CAMERAS[kind]
    result = fd_comparison(_small(smooth_scene(camera)), "camera.image_distance", step, spp=8, batches=BATCHES,
                           seed=21, region=region)
    ok, gap, bound = _agrees(result)
    assert abs(np.mean(result.fd)) > 10 * bound
    assert ok, (kind, np.mean(result.ad), np.mean(result.fd), gap, bound)


@pytest.mark.slow
@pytest.mark.parametrize("key, step", [("camera.f_number", 0.1), ("objects.0.center.2", 20.0),
                                       ("camera.focal_length", 0.2)])
def test_thin_lens_keys_match_finite_difference(key, step):
    result = fd_comparison(_small(smooth_scene(THIN)), key, step, spp=8, batches=BATCHES, seed=31)
    ok, gap, bound = _agrees(result)
    assert abs(np.mean(result.fd)) > 10 * bound
    assert ok, (key, np.mean(result.ad), np.mean(result.fd), gap, bound)


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["lens", "compound"])
@pytest.mark.parametrize("make", [smooth_scene, edge_scene])
def test_lens_and_compound_film_keys_match_finite_difference(kind, make):
    """The double Gauss's and a two-element compound's d/d image distance by the flux of landing points: a smooth
    scene and a hard edge, the whole film (vignetting included)."""
    from imageform.resources import scenes_folder

    camera = COMPOUND if kind == "compound" else {"type": "lens", "prescription": str(scenes_folder() / LENS_FILE),
                                                  "f_number": 4.0, "image_distance": 40.0}
    result = fd_comparison(make(camera), "camera.image_distance", 0.3, spp=64, batches=8, seed=41)
    ok, gap, bound = _agrees(result, bounds.k_factor(8, COMPARISONS))
    assert abs(np.mean(result.fd)) > bound
    assert ok, (np.mean(result.ad), np.mean(result.fd), gap, bound)


@pytest.mark.slow
@pytest.mark.parametrize("camera, key, step", [
    (THIN, "objects.0.center.0", 10.0),
    ({"type": "pinhole", "aperture_diameter": 0.0, "image_distance": 50.0}, "objects.0.center.0", 10.0)])
def test_hard_edge_needs_the_edge_term(camera, key, step):
    """A chart's edge moves sideways: plain AD gives 0 (the integrand is constant on either side), the edge term
    gives the finite difference."""
    result = fd_comparison(_small(edge_scene(camera), 8), key, step, spp=16, batches=BATCHES, seed=51)
    ok, gap, bound = _agrees(result)
    assert np.all(result.plain == 0)
    assert abs(np.mean(result.fd)) > bound                 # the plain estimator (0) fails the same check
    assert ok, (np.mean(result.ad), np.mean(result.fd), gap, bound)


DOUBLE_GAUSS = [  # the Kolb double Gauss (docs/scene-format.md), mm
    {"radius": 29.475, "thickness": 3.76, "n": 1.67, "diameter": 25.2},
    {"radius": 84.83, "thickness": 0.12, "diameter": 25.2},
    {"radius": 19.275, "thickness": 4.025, "n": 1.67, "diameter": 23},
    {"radius": 40.77, "thickness": 3.275, "n": 1.699, "diameter": 23},
    {"radius": 12.75, "thickness": 5.705, "diameter": 18},
    {"stop": True, "thickness": 4.5, "diameter": 17.1},
    {"radius": -14.495, "thickness": 1.18, "n": 1.603, "diameter": 17},
    {"radius": 40.77, "thickness": 6.065, "n": 1.658, "diameter": 20},
    {"radius": -20.385, "thickness": 0.19, "diameter": 20},
    {"radius": 437.065, "thickness": 3.22, "n": 1.717, "diameter": 20},
    {"radius": -39.73, "thickness": 0.0, "diameter": 20}]


@pytest.mark.slow
@pytest.mark.parametrize("key, step", [("camera.surfaces.3.radius", 0.5), ("camera.surfaces.7.radius", 0.5),
                                       ("camera.surfaces.4.thickness", 0.1)])
def test_inline_lens_surfaces_match_finite_difference_where_the_stop_limits(key, step):
    """At f/4 the stop limits the axial bundle: the sample held on the paraxial exit pupil (which moves and scales
    with the surfaces) keeps its rim still, up to the pupil's aberration (stated as the image distance's)."""
    camera = {"type": "lens", "surfaces": DOUBLE_GAUSS, "f_number": 4.0, "image_distance": 40.0}
    region = np.zeros((4, 4), bool)
    region[1:3, 1:3] = True
    result = fd_comparison(_small(smooth_scene(camera)), key, step, spp=8, batches=BATCHES, seed=61, region=region)
    result.residual = abs(lens_rim_residual({**camera, "image_distance": 40.0}, 0.3) * result.level)
    ok, gap, bound = _agrees(result)
    assert abs(np.mean(result.fd)) > bound
    assert ok, (key, np.mean(result.ad), np.mean(result.fd), gap, bound)
