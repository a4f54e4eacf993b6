"""``imageform sweep`` / ``imf.sweep`` files, ``imf.gradient`` keys and ``imageform focus`` (a few: it is being
changed), with hostile input refused before any case renders."""

import math

import numpy as np
import pytest
import tomli_w

import imageform as imf

from .conftest import one_line_refusal, tiny, write_scene


def _sweep(tmp_path, **sweep):
    write_scene(tmp_path / "base.toml", tiny(render__spp=4))     # spp >= the sweep's default batches
    body = {"scene": "base.toml", "measure": ["mean"], **sweep}
    path = tmp_path / "sweep.toml"
    path.write_bytes(tomli_w.dumps(body).encode())
    return path


SWEEP_BAD = [
    ({"grid": {"camera.image_distance": []}}, "camera.image_distance"),
    ({"grid": {"camera.nonexistent": [1, 2]}}, "camera.nonexistent"),
    ({"grid": {"camera.image_distance": [50, -5]}}, "image_distance"),
    ({"grid": {"camera.image_distance": {"from": 40, "to": 60, "steps": 0}}}, "steps"),
    ({"grid": {"camera.image_distance": {"from": 40, "to": 60, "steps": 10**6}}}, "steps"),
    ({"grid": {"camera.image_distance": {"from": 40, "steps": 3}}}, "to"),
    ({"grid": {"camera.image_distance": {"from": 40, "to": float("nan"), "steps": 3}}}, "to"),
    ({"grid": {"camera.image_distance": 50}}, "camera.image_distance"),
    ({"zip": {"camera.image_distance": [50, 60], "render.seed": [1]}}, "zip"),
    ({"grid": {f"objects.0.center.{i % 3}": list(range(100)) for i in range(3)} | {"render.seed": list(range(200))}},
     "100"),
    ({"measure": ["sharpness"]}, "measure"), ({"measure": "mean"}, "measure"), ({"measure": []}, "measure"),
    ({"batches": 1}, "batches"), ({"batches": 65}, "batches"), ({"window": [1, 1, -1, -1]}, "window"),
    ({"window": [0, 0, 1]}, "window"), ({"scene": "nowhere.toml"}, "nowhere.toml"),
    ({"grid": {"objects.5.luminance": [1, 2]}}, "objects.5"), ({"gird": {"camera.image_distance": [50]}}, "gird"),
    ({"grid": {"render.spp": [0, 4]}}, "spp"),
]


@pytest.mark.parametrize("sweep, word", SWEEP_BAD, ids=[f"case{i}" for i in range(len(SWEEP_BAD))])
def test_a_bad_sweep_is_refused_before_any_case(cli_in_process, tmp_path, sweep, word):
    out = tmp_path / "out"
    done = cli_in_process("sweep", _sweep(tmp_path, **sweep), "-o", out, "--workers", "1")
    one_line_refusal(done, word)
    assert not (out / "results.parquet").exists() and not (out / "cases").exists()


@pytest.mark.parametrize("text, word", [("", "scene"), ("scene = ", "bad sweep.toml"), ("[grid\n", "bad sweep.toml"),
                                        ("\xff\xfe", "bad sweep.toml")])
def test_a_malformed_sweep_file_is_one_line(cli_in_process, tmp_path, text, word):
    path = tmp_path / "bad sweep.toml"
    path.write_bytes(text.encode("latin-1"))
    one_line_refusal(cli_in_process("sweep", path, "-o", tmp_path / "out"), word)


@pytest.mark.parametrize("args, word", [(["--workers", "0"], "workers"), (["--workers", "1000"], "workers"),
                                        (["--workers", "-1"], "workers"),
                                        (["--workers", "1", "--scheduler", "tcp://x:1"], "scheduler")])
def test_sweep_bad_options(cli_in_process, tmp_path, args, word):
    one_line_refusal(cli_in_process("sweep", _sweep(tmp_path, grid={"render.seed": [1, 2]}), "-o",
                                    tmp_path / "out", *args), word)


def test_sweep_a_foreign_folder_is_not_used(cli_in_process, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "results.parquet").write_bytes(b"someone else's table")
    done = cli_in_process("sweep", _sweep(tmp_path, grid={"render.seed": [1, 2]}), "-o", out, "--workers", "1")
    one_line_refusal(done, "out")
    assert (out / "results.parquet").read_bytes() == b"someone else's table"


@pytest.mark.slow
def test_sweep_a_base_scene_spp_below_the_default_batches(cli_in_process, tmp_path):
    write_scene(tmp_path / "base.toml", tiny(render__spp=2))
    path = tmp_path / "sweep.toml"
    path.write_bytes(tomli_w.dumps({"scene": "base.toml", "measure": ["mean"],
                                    "grid": {"render.seed": [1, 2]}}).encode())
    done = cli_in_process("sweep", path, "-o", tmp_path / "out", "--workers", "1")
    assert "cases" not in done.stderr            # refused before any case runs
    line = one_line_refusal(done, "batches")
    assert "spp" in line


def test_imf_sweep_refuses_a_bad_dict_in_one_line(tmp_path):
    with pytest.raises((ValueError, imf.SceneError)) as caught:
        imf.sweep({"scene": tiny(), "grid": {"camera.image_distance": [np.float64(50), "sixty"]}}, tmp_path / "o")
    assert "\n" not in str(caught.value) and "image_distance" in str(caught.value)


# ---- imf.gradient ----------------------------------------------------------------------------------------------
THIN = tiny(camera={"type": "thin_lens", "focal_length": 50, "f_number": 4, "image_distance": 52,
                    "film": {"width": 4, "height": 4, "pixels": [8, 8]}})


@pytest.mark.parametrize("keys, word", [
    (["camera.nonexistent"], "camera.nonexistent"), (["render.spp"], "render.spp"), ([], "parameters"),
    (["camera.film.pixels"], "camera.film.pixels"), (["camera.type"], "camera.type"),
    ("camera.image_distance", "parameters"), ([3], "3"), (["objects.7.luminance"], "objects.7"),
    (["camera.image_distance", "camera.image_distance"], "camera.image_distance"),
])
def test_gradient_bad_keys_are_one_line(keys, word):
    with pytest.raises((ValueError, TypeError, imf.SceneError)) as caught:
        imf.gradient(THIN, keys, spp=1)
    assert "\n" not in str(caught.value) and word in str(caught.value), str(caught.value)


@pytest.mark.parametrize("kwargs, word", [({"spp": 0}, "spp"), ({"spp": 2.5}, "spp"), ({"seed": -1}, "seed"),
                                          ({"loss": "mean"}, "loss")])
def test_gradient_bad_arguments_are_one_line(kwargs, word):
    with pytest.raises((ValueError, TypeError, imf.SceneError)) as caught:
        imf.gradient(THIN, ["camera.image_distance"], **{"spp": 1, **kwargs})
    assert "\n" not in str(caught.value) and word in str(caught.value), str(caught.value)


def test_gradient_of_a_uniform_wall_against_the_film_illuminance_law():
    # a uniform emitter filling the view: E = pi L sin^2(alpha), tan(alpha) = D / (2 S_I); dE/dS_I analytic
    scene = tiny(camera={"type": "thin_lens", "focal_length": 50, "aperture_diameter": 12.5, "image_distance": 52,
                         "film": {"width": 0.2, "height": 0.2, "pixels": [2, 2]}})
    scene["objects"][0]["size"] = [4000, 4000]
    grads = imf.gradient(scene, ["camera.image_distance"], spp=64, seed=0)
    d, si, lum = 12.5e-3, 52e-3, 100.0
    # E = pi L a^2 / (a^2 + si^2): dE/dsi = -2 pi L a^2 si / (a^2 + si^2)^2 (per m); the key is in mm
    a = d / 2
    expected_per_mm = -2 * math.pi * lum * a * a * si / (a * a + si * si) ** 2 * 1e-3
    value = float(np.asarray(grads["camera.image_distance"].data).mean())
    assert abs(value / expected_per_mm - 1) < 0.05, (value, expected_per_mm)


# ---- imageform focus (a few cases: being changed) --------------------------------------------------------------
@pytest.mark.parametrize("args, word", [(["--region", "1,2,3"], "region"), (["--region", "a,b,c,d"], "region"),
                                        (["--key", "camera.nonexistent"], "camera.nonexistent"),
                                        (["--spp", "0"], "spp")])
def test_focus_bad_options(cli_in_process, tmp_path, args, word):
    path = write_scene(tmp_path / "thin.toml", THIN)
    one_line_refusal(cli_in_process("focus", path, *args), word)
