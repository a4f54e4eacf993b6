"""Sweeps on Dask: cases, determinism, resumption, faults (a killed worker, Ctrl-C, a failing case), --scheduler,
the output folder (manifest, --force, earlier sweep files), limits (cases, workers, a silent scheduler)."""

import json
import math
import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import psutil
import pytest

import imageform as imf
from imageform import sweeps as sw
from imageform.keys import KeyPathError, get_key, set_key
from imageform.scene.files import absolute_paths

ROOT = Path(__file__).resolve().parents[2]
BASE = {"render": {"spp": 16, "integrator": "ptracer", "max_depth": 2},
        "camera": {"type": "thin_lens", "focal_length": 50, "f_number": 2.8, "focus_distance": 550,
                   "film": {"width": 0.06, "height": 0.06, "pixels": [24, 24]}},
        "objects": [{"type": "point", "center": [0, 0, 550], "radius": 0.01, "luminance": 1e7}]}
ENV = {**os.environ, "PYTHONPATH": str(ROOT / "src") + os.pathsep + os.environ.get("PYTHONPATH", "")}


def sweep_file(folder: Path, grid: dict, spp=16, extra="", zipped=None, name="sweep.toml") -> Path:
    scene = folder / "base.json.toml"
    lines = ["[render]", f"spp = {spp}", 'integrator = "ptracer"', "max_depth = 2", "[camera]", 'type = "thin_lens"',
             "focal_length = 50", "f_number = 2.8", "focus_distance = 550", "[camera.film]", "width = 0.06",
             "height = 0.06", "pixels = [24, 24]", "[[objects]]", 'type = "point"', "center = [0, 0, 550]",
             "radius = 0.01", "luminance = 1e7"]
    scene.write_text("\n".join(lines) + "\n")
    body = [f'scene = "{scene.name}"', 'measure = ["spot"]', extra, "[grid]"]
    body += [f'"{k}" = {json.dumps(v)}' for k, v in grid.items()]
    if zipped:
        body += ["[zip]"] + [f'"{k}" = {json.dumps(v)}' for k, v in zipped.items()]
    path = folder / name
    path.write_text("\n".join(body) + "\n")
    return path


def thin_lens_spot_diameter(f, n, focus, z, radius):
    """The uniform-disk-equivalent diameter (mm) of an axial sphere's image through an ideal thin lens, from the
    lens equation alone (not imageform.optics): the defocus disk, lit as cos^4 of the ray angle (integrated
    numerically here), and the sphere's own image in quadrature (second moments of a convolution add)."""
    s_i = 1 / (1 / f - 1 / focus)                   # the film
    s_p = 1 / (1 / f - 1 / z)                       # the point's image
    aperture = f / n
    blur = aperture * abs(s_i - s_p) / s_p          # similar triangles
    k = (aperture / (2 * s_p)) ** 2                 # tan^2 of the marginal ray's angle
    rho = np.linspace(0.0, 1.0, 200001)
    weight = 1 / (1 + k * rho**2) ** 2
    mean_rho2 = np.trapezoid(rho**3 * weight, rho) / np.trapezoid(rho * weight, rho)
    return math.hypot(blur * math.sqrt(2 * mean_rho2), 2 * radius * s_i / z), blur


def ideal_edge_image(u, v, angle, diameter, k, low, high, supersample=16):
    """The film of a straight edge through the axis, bright towards (cos(angle), -sin(angle)), blurred by a disk of
    ``diameter`` whose points are lit as 1 / (1 + k rho^2)^2 (cos^4 of the ray angle), each pixel integrated on
    ``supersample``^2 points: the edge spread is the weighted disk's cumulative profile across the edge."""
    t = np.linspace(-1.0, 1.0, 4001)
    y = np.linspace(-1.0, 1.0, 4001)
    tt, yy = np.meshgrid(t, y)
    rho2 = tt**2 + yy**2
    profile = np.where(rho2 <= 1.0, 1 / (1 + k * rho2) ** 2, 0.0).sum(axis=0)
    spread = np.concatenate([[0.0], np.cumsum(0.5 * (profile[1:] + profile[:-1]))])
    spread /= spread[-1]
    pitch_u, pitch_v = abs(u[1] - u[0]), abs(v[1] - v[0])
    offsets = (np.arange(supersample) + 0.5) / supersample - 0.5
    film = np.zeros((len(v), len(u)))
    for du in offsets:
        for dv in offsets:
            uu, vv = np.meshgrid(np.asarray(u) + du * pitch_u, np.asarray(v) + dv * pitch_v)
            x = uu * math.cos(angle) - vv * math.sin(angle)
            film += np.interp(x / (diameter / 2), t, spread, left=0.0, right=1.0)
    return low + (high - low) * film / supersample**2


class TestExpand:
    def test_grid_and_zip(self):
        keys, cases = sw.expand({"a": [1, 2], "b": {"from": 0.0, "to": 1.0, "steps": 3}}, {"c": [5, 6], "d": [7, 8]})
        assert keys == ("a", "b", "c", "d") and len(cases) == 2 * 3 * 2
        assert cases[0] == {"a": 1, "b": 0.0, "c": 5, "d": 7} and cases[1] == {"a": 1, "b": 0.0, "c": 6, "d": 8}
        assert [c["b"] for c in cases[::2][:3]] == [0.0, 0.5, 1.0]

    @pytest.mark.parametrize("grid, zipped, match", [({"a": []}, {}, "at least one value"),
                                                     ({"a": {"from": 0, "to": 1}}, {}, "from, to and steps"),
                                                     ({"a": {"from": 0, "to": 1, "steps": 0}}, {}, "steps"),
                                                     ({}, {"c": [1], "d": [1, 2]}, "equal lengths"),
                                                     ({"a": "x"}, {}, "must be a list")])
    def test_invalid(self, grid, zipped, match):
        with pytest.raises(sw.SweepError, match=match):
            sw.expand(grid, zipped)

    def test_set_key(self):
        scene = json.loads(json.dumps(BASE))
        set_key(scene, "objects.0.center.2", 600.0)
        set_key(scene, "camera.film.shift", [1, 0])
        assert scene["objects"][0]["center"] == [0, 0, 600.0] and scene["camera"]["film"]["shift"] == [1, 0]
        with pytest.raises(KeyPathError, match="not an index"):
            set_key(scene, "objects.3.radius", 1.0)

    def test_seed_from_the_case(self):
        a, b = json.loads(json.dumps(BASE)), json.loads(json.dumps(BASE))
        b["render"]["seed"] = 77
        assert sw.case_seed(a) == sw.case_seed(b)          # the seed itself does not count
        b["objects"][0]["center"][2] = 551
        assert sw.case_seed(a) != sw.case_seed(b)


class TestLimits:
    """The cases are counted from the lengths, before anything is built or validated."""

    def test_count_without_expanding(self):
        assert sw.count_cases({"a": [1, 2, 3], "b": {"from": 0, "to": 1, "steps": 7}}, {"c": [1, 2], "d": [3, 4]}) \
            == 3 * 7 * 2

    @pytest.mark.parametrize("grid, match", [
        ({"a": {"from": 0.0, "to": 1.0, "steps": 10**7}}, r"steps = 10000000 is out of range: .*\[1, 100000\]"),
        ({"a": {"from": 0.0, "to": 1.0, "steps": 1000}, "b": {"from": 0.0, "to": 1.0, "steps": 1000}},
         r"the sweep has 1000000 cases .* limit of 100000")])
    def test_too_many_cases_refused_at_once(self, tmp_path, grid, match):
        plan = {"scene": BASE, "measure": ["spot"], "grid": {f"objects.0.center.{i}": v for i, v in
                                                              zip((0, 1), grid.values(), strict=False)}}
        start = time.perf_counter()
        with pytest.raises(sw.SweepError, match=match):
            imf.sweep(plan, tmp_path / "out", progress=False)
        assert time.perf_counter() - start < 5.0
        assert not (tmp_path / "out").exists()


class TestLoad:
    def test_bad_case_fails_before_rendering(self, tmp_path):
        path = sweep_file(tmp_path, {"camera.f_number": [2.8, -1.0]})
        with pytest.raises(sw.SweepError, match=r"case 1 \(camera.f_number = -1.0\): camera.f_number"):
            sw.load_sweep(path)

    def test_unknown_key(self, tmp_path):
        path = sweep_file(tmp_path, {"camera.f_number": [2.8]}, extra="colour = 1")
        with pytest.raises(sw.SweepError, match="colour is not a valid sweep key"):
            sw.load_sweep(path)

    def test_swept_seed_and_batches_are_the_cases_own(self):
        """A swept render.seed and render.batches reach the case; others get the sweep's."""
        plan = sw.load_sweep({"scene": BASE, "batches": 5, "grid": {"render.seed": [11, 12], "render.batches": [2, 3]}})
        renders = [raw["render"] for _, raw in plan.resolved]
        assert [(r["seed"], r["batches"]) for r in renders] == [(11, 2), (11, 3), (12, 2), (12, 3)]
        assert len({cid for cid, _ in plan.resolved}) == 4
        plain = sw.load_sweep({"scene": BASE, "batches": 5, "grid": {"camera.f_number": [2.8, 4.0]}})
        assert {raw["render"]["batches"] for _, raw in plain.resolved} == {5}

    def test_swept_batches_out_of_range(self):
        with pytest.raises(sw.SweepError, match=r"case 0 \(render.batches = 1\): render.batches = 1 is out of range"):
            sw.load_sweep({"scene": BASE, "grid": {"render.batches": [1, 2]}})


def test_pure_helpers_import_without_dask():
    """With dask and distributed blocked, the sweep file's helpers still import and work."""
    code = ("import sys\n"
            "for name in ('dask', 'distributed'):\n"
            "    sys.modules[name] = None\n"
            "from imageform.sweeps import load_sweep, expand, count_cases, case_seed, sweep, run_case\n"
            "from imageform.keys import set_key\n"
            "import imageform.sweeps.store, imageform.sweeps.figures, imageform.sweeps.run\n"
            "print(count_cases({'a': [1, 2]}, {}), expand({'a': [1, 2]}, {})[1])\n"
            "try:\n"
            "    import imageform.sweeps.cluster\n"
            "except ImportError:\n"
            "    print('cluster needs dask')\n")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=ENV)
    assert result.returncode == 0, result.stderr
    assert result.stdout.split("\n")[:2] == ["2 [{'a': 1}, {'a': 2}]", "cluster needs dask"]


def test_variant_plugin_is_still_public():
    from distributed.diagnostics.plugin import WorkerPlugin

    assert issubclass(sw.VariantPlugin, WorkerPlugin) and "VariantPlugin" in sw.__all__


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """A running Dask cluster (`dask scheduler` and `dask worker`, 2 workers of one thread) shared by the tests
    that do not test the embedded cluster; yields the scheduler's address."""
    info = tmp_path_factory.mktemp("cluster") / "scheduler.json"
    dask = Path(sys.executable).parent / "dask"
    scheduler = subprocess.Popen([str(dask), "scheduler", "--scheduler-file", str(info), "--port", "0",
                                  "--no-dashboard", "--host", "127.0.0.1"],
                                 stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    worker = None
    try:
        for _ in range(300):
            if info.is_file() and info.stat().st_size:
                break
            time.sleep(0.1)
        address = json.loads(info.read_text())["address"]
        worker = subprocess.Popen([str(dask), "worker", address, "--nthreads", "1", "--nworkers", "2",
                                   "--no-dashboard", "--host", "127.0.0.1"],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=ENV)
        yield address
    finally:
        for p in (worker, scheduler):
            if p is not None:
                p.terminate()
                p.wait(timeout=30)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """An undisturbed run of a 12-case sweep (its EXRs are the reference of the fault tests)."""
    folder = tmp_path_factory.mktemp("sweep")
    path = sweep_file(folder, {"camera.f_number": [2.8, 4.0, 5.6], "objects.0.center.2": [540.0, 545.0, 555.0, 560.0]},
                      spp=4096)
    frame = imf.sweep(path, folder / "out", workers=2, progress=False)
    return path, folder / "out", frame


class TestRun:
    def test_table(self, reference):
        _, out, frame = reference
        assert len(frame) == 12 and frame["case"].is_unique and not frame["error"].astype(bool).any()
        for column in ("camera.f_number", "objects.0.center.2", "spot.u", "spot.u.se", "spot.diameter",
                       "spot.diameter.se", "spot.flux", "spot.flux.se", "pred.objects.0.blur_circle_diameter_mm",
                       "exr", "seconds"):
            assert column in frame, column
        import pandas as pd

        assert len(pd.read_parquet(out / "results.parquet")) == 12
        assert (out / "figures" / "spot_diameter.png").is_file()
        manifest = json.loads((out / "sweep.json").read_text())
        assert manifest["format"] == "imageform sweep" and sorted(manifest["done"]) == sorted(frame["case"])

    def test_measurements_agree_with_the_thin_lens(self, reference):
        """The measured spot diameter against the lens equation's blur disk (computed here, not by imageform), for
        the cases defocused by more than 3 pixels."""
        from imageform.validate.bounds import k_factor, spot_sampling_error

        _, _, frame = reference
        # 4 batches: t with 3 dof; 12 cases at a family-wise rate of 1 %; plus the pixel-sampling bound
        k = k_factor(4, 12)
        checked = 0
        for _, row in frame.iterrows():
            expected, blur = thin_lens_spot_diameter(50.0, row["camera.f_number"], 550.0, row["objects.0.center.2"],
                                                     0.01)
            if blur <= 3 * 0.0025:
                continue
            bound = k * row["spot.diameter.se"] + spot_sampling_error(0.0025, expected)
            assert abs(row["spot.diameter"] - expected) <= bound, (row["case"], row["spot.diameter"], expected, bound)
            # the sidecar's prediction is the same model: equal to the quadrature's accuracy
            assert row["pred.objects.0.spot_rms_diameter_mm"] == pytest.approx(expected, rel=1e-6)
            checked += 1
        assert checked >= 6

    def test_exr_is_imageform_render_of_the_resolved_case(self, reference):
        _, _, frame = reference
        row = frame.iloc[5]
        raw = sw.load_sweep(reference[0]).resolved[5][1]
        assert row["case"] == sw.load_sweep(reference[0]).resolved[5][0]
        image = imf.render(raw)
        assert np.array_equal(image.data, imf.read_exr(row["exr"]).data)

    def test_camera_tracing_case_is_imageform_render(self, tmp_path, cluster):
        """A path-traced case rendered on a worker process equals the in-process render."""
        scene = {"render": {"spp": 64, "integrator": "path"},
                 "camera": {"type": "thin_lens", "focal_length": 50, "f_number": 2.8, "focus_distance": 600,
                            "film": {"width": 4, "height": 4, "pixels": [40, 40]}},
                 "objects": [{"type": "plane", "center": [0, 0, 600], "size": [200, 200], "emissive": True,
                              "pattern": {"type": "checker", "period": 10, "low": 1, "high": 10}}]}
        plan = {"scene": scene, "measure": ["mean"], "grid": {"camera.f_number": [2.8, 4.0]}}
        frame = imf.sweep(plan, tmp_path / "out", scheduler=cluster, progress=False)
        for (case, raw), (_, row) in zip(sw.load_sweep(plan).resolved, frame.sort_values("case").iterrows(),
                                         strict=True):
            assert row["case"] == case
            assert np.array_equal(imf.render(raw).data, imf.read_exr(row["exr"]).data)

    def test_rerun_renders_nothing_new(self, reference):
        path, out, frame = reference
        stamps = {p: p.stat().st_mtime_ns for p in (out / "cases").glob("*.exr")}
        again = imf.sweep(path, out, workers=1, progress=False)
        assert len(again) == 12 and again.attrs["previous"] == 0
        assert {p: p.stat().st_mtime_ns for p in (out / "cases").glob("*.exr")} == stamps

    def test_resume_verifies_the_case_files(self, reference, tmp_path, cluster):
        """A truncated EXR and a deleted sidecar are rendered again, the other cases are not."""
        _, ref_out, frame = reference
        out = tmp_path / "out"
        shutil.copytree(ref_out, out)
        truncated, orphan = sorted(frame["case"])[1], sorted(frame["case"])[7]
        exr = out / "cases" / f"case-{truncated}.exr"
        exr.write_bytes(exr.read_bytes()[: exr.stat().st_size // 2])
        (out / "cases" / f"case-{orphan}.json").unlink()
        untouched = {p.name: p.stat().st_mtime_ns for p in (out / "cases").glob("*.exr")
                     if truncated not in p.name and orphan not in p.name}
        again = imf.sweep(reference[0], out, scheduler=cluster, progress=False)
        assert len(again) == 12 and not again["error"].astype(bool).any()
        for case in (truncated, orphan):
            for suffix in (".exr", ".json"):
                name = f"case-{case}{suffix}"
                assert (out / "cases" / name).is_file(), name
            assert (out / "cases" / f"case-{case}.exr").read_bytes() == \
                (ref_out / "cases" / f"case-{case}.exr").read_bytes()
        assert {p.name: p.stat().st_mtime_ns for p in (out / "cases").glob("*.exr") if p.name in untouched} \
            == untouched
        assert set(again["exr"]) == {str((out / "cases" / f"case-{c}.exr").resolve()) for c in frame["case"]}


@pytest.fixture(scope="module")
def varied(tmp_path_factory, cluster):
    """A sweep over a list-valued key, render.seed and render.batches (a defocused point: noisy films)."""
    scene = json.loads(json.dumps(BASE))
    scene["objects"][0]["center"][2] = 540.0
    plan = {"scene": scene, "measure": ["spot"],
            "grid": {"camera.film.pixels": [[16, 16], [24, 24]], "render.seed": [1, 2], "render.batches": [2, 3]}}
    out = tmp_path_factory.mktemp("varied") / "out"
    return plan, out, imf.sweep(plan, out, scheduler=cluster, progress=False)


class TestSweptKeys:
    def test_seed_and_batches_are_honoured(self, varied):
        """8 cases are 8 different renders, each with the seed and batches its row names."""
        _, _, frame = varied
        assert len(frame) == 8 and not frame["error"].astype(bool).any()
        films = []
        for _, row in frame.iterrows():
            side = json.loads(Path(row["exr"]).with_suffix(".json").read_text())
            assert side["render"]["seed"] == row["render.seed"]
            assert side["resolved_scene"]["render"]["batches"] == row["render.batches"]
            assert side["render"]["passes"] >= row["render.batches"]
            films.append(imf.read_exr(row["exr"]).data.tobytes())
        assert len(set(films)) == 8

    def test_list_valued_key(self, varied):
        """A list-valued key renders, tabulates (as its JSON text) and draws end to end."""
        _, out, frame = varied
        assert sorted(set(frame["camera.film.pixels"])) == ["[16, 16]", "[24, 24]"]
        for _, row in frame.iterrows():
            width, height = json.loads(row["camera.film.pixels"])
            assert imf.read_exr(row["exr"]).data.shape[:2] == (height, width)
        assert (out / "figures" / "spot_diameter.png").stat().st_size > 1000


class TestMeasurements:
    def test_edge_and_window(self, tmp_path, cluster):
        """The ``edge`` measurement (the slanted edge's angle from the scene) and ``mean`` over a ``window``,
        against the thin lens. Edge: the fit to the render equals the fit to the ideal image built here (the
        blur disk A |s_i - s'| / s' lit as cos^4, each pixel integrated), which is within 3 % of the disk's
        diameter (the estimator's own bias at 3.6 pixels). Mean: away from the edge, pi L sin^2(theta)."""
        from imageform.measure import edge_blur_diameter
        from imageform.validate.bounds import k_factor

        high, low, angle = 100.0, 10.0, math.radians(5)
        scene = {"render": {"spp": 256, "integrator": "path"},
                 "camera": {"type": "thin_lens", "focal_length": 50, "f_number": 2.8, "focus_distance": 550,
                            "film": {"width": 1.0, "height": 1.0, "pixels": [40, 40]}},
                 "objects": [{"type": "plane", "center": [0, 0, 500], "size": [400, 400], "emissive": True,
                              "pattern": {"type": "slanted_edge", "angle": 5, "low": low, "high": high}}]}
        window = [0.2, -0.45, 0.45, 0.45]
        plan = {"scene": scene, "measure": ["edge", "mean"], "window": window, "grid": {"camera.f_number": [2.8, 5.6]}}
        frame = imf.sweep(plan, tmp_path / "out", scheduler=cluster, progress=False)
        assert not frame["error"].astype(bool).any(), frame["error"].tolist()
        k = k_factor(4, 4)      # 2 cases x 2 measurements, 1 % family-wise
        s_i, s_p = 1 / (1 / 50 - 1 / 550), 1 / (1 / 50 - 1 / 500)
        for _, row in frame.iterrows():
            image = imf.read_exr(row["exr"])
            aperture = 50 / row["camera.f_number"]
            blur = aperture * abs(s_i - s_p) / s_p
            sin2 = (aperture / 2) ** 2 / ((aperture / 2) ** 2 + s_i**2)
            ideal = ideal_edge_image(image.u, image.v, angle, blur, (aperture / (2 * s_p)) ** 2,
                                     math.pi * low * sin2, math.pi * high * sin2)
            expected = edge_blur_diameter(ideal, image.u, image.v, angle)
            assert abs(expected - blur) <= 0.03 * blur
            # the ideal image is integrated on 16 x 16 points per pixel: its fit is good to 0.1 % of a pixel
            assert abs(row["edge.diameter"] - expected) <= k * row["edge.diameter.se"] + 0.001 * 0.025, (row, expected)
            # the window lies >= 0.07 mm beyond the blurred edge: the whole cone sees the bright side, pi L sin^2
            # on axis, times cos^4 of the film point's angle averaged over the window's pixel centres (1.2e-4 here);
            # what the cos^4 law leaves out at this aperture is of order sin^2(theta) x 1.2e-4 < 1e-5
            uu, vv = np.meshgrid(image.u, image.v)
            inside = (uu >= window[0]) & (uu <= window[2]) & (vv >= window[1]) & (vv <= window[3])
            cos4 = np.mean(1 / (1 + (uu[inside] ** 2 + vv[inside] ** 2) / s_i**2) ** 2)
            expected = math.pi * high * sin2 * cos4
            assert abs(row["mean.value"] - expected) <= k * row["mean.value.se"] + 1e-5 * expected, (row, expected)

    def test_edge_without_a_slanted_edge(self):
        from imageform.sweeps.case import _measure

        film = [np.ones((4, 4))] * 2
        with pytest.raises(ValueError, match="no slanted_edge pattern"):
            _measure("edge", film, np.arange(4.0), np.arange(4.0), None, BASE)

    def test_window_selects_its_pixels(self):
        """``mean`` over a window: the mean of exactly the pixel centres inside it (here a known ramp)."""
        from imageform.sweeps.case import _measure

        u = np.linspace(-1.5, 1.5, 4)
        v = np.linspace(1.5, -1.5, 4)
        films = [np.arange(16.0).reshape(4, 4), np.arange(16.0).reshape(4, 4) + 2]
        out = _measure("mean", films, u, v, (0.0, -2.0, 2.0, 0.0), BASE)     # columns 2, 3 of rows 2, 3
        assert out["mean.value"] == pytest.approx((10 + 11 + 14 + 15) / 4 + 1)
        assert out["mean.value.se"] == pytest.approx(1.0)                   # batches 2 apart: SE = 2 / 2
        default = _measure("mean", films, u, v, None, BASE)                  # the central quarter: 4 centres
        assert default["mean.value"] == pytest.approx((5 + 6 + 9 + 10) / 4 + 1)
        with pytest.raises(ValueError, match="holds no pixel centre"):
            _measure("mean", films, u, v, (0.1, 0.1, 0.2, 0.2), BASE)


class TestOutputFolder:
    """A sweep folder is recognised by its manifest; the table is the current sweep's."""

    @pytest.mark.parametrize("cases_folder", [False, True])
    def test_foreign_results_parquet_is_not_replaced(self, tmp_path, cases_folder):
        out = tmp_path / "out"
        out.mkdir()
        (out / "results.parquet").write_bytes(b"PAR1 another program's table")
        if cases_folder:
            (out / "cases").mkdir()
        path = sweep_file(tmp_path, {"camera.f_number": [2.8]})
        result = subprocess.run([sys.executable, "-m", "imageform", "sweep", str(path), "-o", str(out)],
                                capture_output=True, text=True, timeout=120, env=ENV)
        assert result.returncode == 2
        assert result.stderr.strip().splitlines() == [
            f"imageform: error: output = {str(out)!r} is a non-empty folder without an imageform sweep manifest "
            "(sweep.json): not used (use --force to write into it, or an empty or new folder)"]
        assert (out / "results.parquet").read_bytes() == b"PAR1 another program's table"
        assert sorted(p.name for p in out.iterdir()) == (["cases", "results.parquet"] if cases_folder
                                                         else ["results.parquet"])

    def test_an_input_is_never_an_output(self, tmp_path):
        out = tmp_path / "out"
        out.mkdir()
        path = sweep_file(out, {"camera.f_number": [2.8]}, name="sweep.json")
        with pytest.raises(sw.SweepError, match="is an input of this command"):
            imf.sweep(path, out, force=True, progress=False)
        assert sorted(p.name for p in out.iterdir()) == ["base.json.toml", "sweep.json"]

    def test_force_writes_into_a_foreign_folder(self, tmp_path, cluster):
        import pandas as pd

        out = tmp_path / "out"
        out.mkdir()
        (out / "results.parquet").write_bytes(b"PAR1 another program's table")
        (out / "notes.txt").write_text("kept")
        path = sweep_file(tmp_path, {"camera.f_number": [2.8]})
        frame = imf.sweep(path, out, scheduler=cluster, progress=False, force=True)
        assert len(frame) == 1 and not frame["error"].astype(bool).any()
        assert list(pd.read_parquet(out / "results.parquet")["case"]) == list(frame["case"])
        assert (out / "notes.txt").read_text() == "kept"
        assert json.loads((out / "sweep.json").read_text())["done"].keys() == set(frame["case"])

    def test_edited_sweep_file_keeps_only_its_cases(self, tmp_path, cluster):
        import pandas as pd

        out = tmp_path / "out"
        path = sweep_file(tmp_path, {"camera.f_number": [2.8, 4.0]})
        first = imf.sweep(path, out, scheduler=cluster, progress=False)
        path = sweep_file(tmp_path, {"camera.f_number": [5.6, 8.0]})
        with pytest.warns(sw.SweepWarning, match="2 rows of cases that are no longer this sweep.s .* were moved"):
            second = imf.sweep(path, out, scheduler=cluster, progress=False)
        table = pd.read_parquet(out / "results.parquet")
        assert sorted(table["camera.f_number"]) == [5.6, 8.0] and sorted(second["camera.f_number"]) == [5.6, 8.0]
        assert second.attrs["previous"] == 2
        previous = pd.read_parquet(out / "previous" / "results.parquet")
        assert sorted(previous["camera.f_number"]) == [2.8, 4.0]
        assert sorted(p.name for p in (out / "cases").glob("*.exr")) == sorted(f"case-{c}.exr" for c in second["case"])
        for case in first["case"]:
            assert (out / "previous" / "cases" / f"case-{case}.exr").is_file()


class TestWorkers:
    """--workers is bounded by the cores and the memory, before any work."""

    def test_more_workers_than_cores(self, tmp_path):
        cores = len(os.sched_getaffinity(0))
        with pytest.raises(sw.SweepError, match=rf"workers = 1000 is out of range: at most \d+ here \({cores} cores"):
            imf.sweep({"scene": BASE, "grid": {"camera.f_number": [2.8]}}, tmp_path / "out", workers=1000,
                      progress=False)
        assert not (tmp_path / "out").exists()

    def test_bounded_by_memory(self, monkeypatch):
        from imageform.sweeps import run

        monkeypatch.setattr(run, "usable_cores", lambda: 8)
        monkeypatch.setattr(run, "available_memory", lambda: 1.0e9)
        plan = sw.load_sweep({"scene": BASE, "grid": {"camera.f_number": [2.8]}})
        # 80 % of 1 GB over (0.1 GB per worker + the render's 250 MB + 50 B x 576 pixels) = 2.11: 2 workers
        assert run.check_workers(None, None, plan, "mono") == 2
        with pytest.raises(sw.SweepError, match=r"workers = 3 is out of range: at most 2 here \(8 cores, and 0.8 GB"):
            run.check_workers(3, None, plan, "mono")

    def test_workers_with_a_scheduler(self, tmp_path):
        with pytest.raises(sw.SweepError, match="workers = 2 is not used with scheduler"):
            imf.sweep({"scene": BASE, "grid": {"camera.f_number": [2.8]}}, tmp_path / "out", workers=2,
                      scheduler="tcp://127.0.0.1:1", progress=False)


def silent_server():
    """A local TCP server that accepts connections and never says anything."""
    server = socket.create_server(("127.0.0.1", 0))
    accepted = []

    def accept():
        while True:
            try:
                accepted.append(server.accept()[0])
            except OSError:
                return

    threading.Thread(target=accept, daemon=True).start()
    return server, accepted


class TestScheduler:
    def test_running_cluster(self, tmp_path, cluster):
        path = sweep_file(tmp_path, {"camera.f_number": [2.8, 5.6]})
        frame = imf.sweep(path, tmp_path / "out", scheduler=cluster, progress=False)
        assert len(frame) == 2 and not frame["error"].astype(bool).any()

    def test_a_silent_port_fails_in_bounded_time(self, tmp_path, monkeypatch):
        """A port that accepts and says nothing is refused after the connect timeout (1 s here)."""
        from imageform.sweeps import cluster

        monkeypatch.setattr(cluster, "CONNECT_TIMEOUT", 1.0)
        server, accepted = silent_server()
        address = f"tcp://127.0.0.1:{server.getsockname()[1]}"
        outcome = {}

        def run():
            try:
                imf.sweep({"scene": BASE, "grid": {"camera.f_number": [2.8]}}, tmp_path / "out", scheduler=address,
                          progress=False)
            except Exception as error:  # noqa: BLE001 - judged below
                outcome["error"] = error

        start = time.perf_counter()
        thread = threading.Thread(target=run, daemon=True)
        thread.start()
        thread.join(30)
        elapsed = time.perf_counter() - start
        server.close()
        assert not thread.is_alive(), "the sweep still waits for the silent port"
        assert accepted, "the server was never reached"
        assert isinstance(outcome.get("error"), sw.SweepError), outcome
        assert str(outcome["error"]) == (f"scheduler = {address!r}: no Dask scheduler answered within 1 s (it did "
                                         "not answer); check the address and that `dask scheduler` runs there")
        assert elapsed < 10.0
        assert not (tmp_path / "out").exists()

    @pytest.mark.slow
    def test_a_silent_port_from_the_command_line(self, tmp_path):
        server, _ = silent_server()
        path = sweep_file(tmp_path, {"camera.f_number": [2.8]})
        start = time.perf_counter()
        result = subprocess.run([sys.executable, "-m", "imageform", "sweep", str(path), "-o", str(tmp_path / "out"),
                                 "--scheduler", f"tcp://127.0.0.1:{server.getsockname()[1]}"],
                                capture_output=True, text=True, timeout=120, env=ENV)
        server.close()
        assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1, result.stderr
        assert "no Dask scheduler answered within 20 s" in result.stderr
        assert time.perf_counter() - start < 40


def descendants(pid):
    """(pid, command line) of every process below ``pid`` (psutil: full command lines, at any path length)."""
    found = []
    for child in psutil.Process(pid).children(recursive=True):
        try:
            found.append((child.pid, " ".join(child.cmdline())))
        except psutil.Error:
            pass
    return found


def wait_for_exrs(folder, n, proc, timeout=120):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if len(list((folder / "cases").glob("case-*.exr"))) >= n:
            return
        assert proc.poll() is None, proc.stderr.read()
        time.sleep(0.05)
    raise AssertionError("the sweep made no progress")


def start_sweep(path, out):
    """`imageform sweep` on 2 workers in its own process group (for the fault tests)."""
    return subprocess.Popen([sys.executable, "-m", "imageform", "sweep", str(path), "-o", str(out), "--workers", "2"],
                            stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=ENV,
                            start_new_session=True)


class TestFaults:
    @pytest.mark.slow    # a process killed, interrupted or re-imported: seconds each (the fast tier's budget)
    def test_kill_a_worker(self, reference, tmp_path):
        path, ref_out, ref_frame = reference
        out = tmp_path / "out"
        proc = start_sweep(path, out)
        wait_for_exrs(out, 2, proc)
        workers = [p for p, args in descendants(proc.pid) if "spawn_main" in args]
        assert len(workers) == 2, descendants(proc.pid)
        os.kill(workers[-1], signal.SIGKILL)
        proc.communicate(timeout=300)
        assert proc.returncode == 0
        import pandas as pd

        frame = pd.read_parquet(out / "results.parquet")
        assert len(frame) == 12 and frame["case"].is_unique and not frame["error"].astype(bool).any()
        for case in ref_frame["case"]:
            name = f"case-{case}.exr"
            assert (out / "cases" / name).read_bytes() == (ref_out / "cases" / name).read_bytes()
        assert not [p for p in out.rglob(".*") if "partial" in p.name]

    @pytest.mark.slow    # a process killed, interrupted or re-imported: seconds each (the fast tier's budget)
    def test_ctrl_c_to_the_process_group_then_resume(self, reference, tmp_path, cluster):
        """Ctrl-C at a terminal signals the whole process group: one line, status 130."""
        path, _, ref_frame = reference
        out = tmp_path / "out"
        proc = start_sweep(path, out)
        wait_for_exrs(out, 3, proc)
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=120)
        assert proc.returncode == 130, err
        lines = [line for line in err.strip().splitlines() if not line.startswith("sweep: ")]
        assert lines == ["imageform: interrupted"], err
        assert not [p for p in out.rglob("*") if "partial" in p.name]
        import pandas as pd

        partial = pd.read_parquet(out / "results.parquet")
        assert 0 < len(partial) < 12
        kept = {c: (out / "cases" / f"case-{c}.exr").stat().st_mtime_ns for c in partial["case"]}
        again = imf.sweep(path, out, scheduler=cluster, progress=False)
        frame = pd.read_parquet(out / "results.parquet")
        assert sorted(frame["case"]) == sorted(again["case"]) == sorted(ref_frame["case"])
        # the cases done before the interrupt are not rendered again
        assert {c: (out / "cases" / f"case-{c}.exr").stat().st_mtime_ns for c in partial["case"]} == kept

    @pytest.mark.slow    # a sweep on the cluster with a failing case (the fast tier's budget)
    def test_a_failing_case_is_recorded(self, tmp_path, cluster):
        path = sweep_file(tmp_path, {"render.integrator": ["ptracer", "aov"]})
        result = subprocess.run([sys.executable, "-m", "imageform", "sweep", str(path), "-o", str(tmp_path / "out"),
                                 "--scheduler", cluster], capture_output=True, text=True, timeout=300, env=ENV)
        assert result.returncode == 1
        import pandas as pd

        frame = pd.read_parquet(tmp_path / "out" / "results.parquet")
        errors = frame[frame["error"].astype(bool)]
        assert len(frame) == 2 and len(errors) == 1 and "render.integrator = 'aov'" in errors.iloc[0]["error"]
        assert "1 failed" in result.stdout and "aov" in result.stderr

    @pytest.mark.slow    # a process killed, interrupted or re-imported: seconds each (the fast tier's budget)
    def test_a_script_without_a_main_guard_runs_once(self, tmp_path):
        """The workers start from a clean __main__, so an unguarded script is not run again."""
        log = tmp_path / "runs.txt"
        script = tmp_path / "unguarded.py"
        script.write_text("import imageform as imf\n"
                          f"open({str(log)!r}, 'a').write('run\\n')\n"
                          f"plan = {{'scene': {BASE!r}, 'grid': {{'camera.f_number': [2.8]}}}}\n"
                          f"frame = imf.sweep(plan, {str(tmp_path / 'out')!r}, workers=1, progress=False)\n"
                          "print(len(frame), frame.attrs['errors'])\n")
        try:                       # Dask's default HTTP port taken (as by another scheduler): no warning either
            busy = socket.create_server(("127.0.0.1", 8787))
        except OSError:
            busy = None            # already taken
        try:
            result = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=300,
                                    env=ENV, cwd=tmp_path)
        finally:
            if busy is not None:
                busy.close()
        assert result.returncode == 0, result.stderr
        assert result.stdout.split() == ["1", "0"]
        assert log.read_text() == "run\n"
        assert result.stderr == ""


@pytest.mark.parametrize("path", sorted((ROOT / "scenes" / "sweeps").glob("*.toml")), ids=lambda p: p.stem)
def test_shipped_sweeps_load(path):
    plan = sw.load_sweep(path)
    assert plan.cases and len(plan.resolved) == len(plan.cases)


@pytest.mark.slow
def test_example3_sweep_reproduces_the_depth_of_field(tmp_path, cluster):
    """scenes/sweeps/example3_dof.toml: the measured spot diameters follow the lens equation's blur (with the
    source's own image, computed here) and cross the 20 um circle of confusion where the exact thin-lens limits
    are (543.908 and 556.230 mm at f/2.8)."""
    from imageform.measure import band_limits
    from imageform.validate.bounds import k_factor, spot_sampling_error

    frame = imf.sweep(ROOT / "scenes" / "sweeps" / "example3_dof.toml", tmp_path / "out", scheduler=cluster,
                      progress=False)
    f28 = frame[frame["camera.f_number"] == 2.8].sort_values("objects.0.center.2")
    k = k_factor(4, len(frame))
    pitch = 0.06 / 48
    checked = 0
    for _, row in f28.iterrows():
        expected, blur = thin_lens_spot_diameter(50.0, 2.8, 550.0, row["objects.0.center.2"], 0.01)
        if blur > 0.01:
            bound = k * row["spot.diameter.se"] + spot_sampling_error(pitch, expected)
            assert abs(row["spot.diameter"] - expected) <= bound, (row["objects.0.center.2"], expected)
            checked += 1
    assert checked >= 6
    # the exact limits: the object distances whose image lies D s_i / (D -+ c) behind the lens (blur = c)
    f, s, c, aperture = 50.0, 550.0, 0.02, 50.0 / 2.8
    s_i = 1 / (1 / f - 1 / s)
    near, far = (1 / (1 / f - 1 / (aperture * s_i / (aperture - sign * c))) for sign in (1, -1))
    assert (round(near, 3), round(far, 3)) == (543.908, 556.230)
    target = thin_lens_spot_diameter(f, 2.8, s, near, 0.01)[0]
    m_near, m_far = band_limits(f28["objects.0.center.2"].to_numpy(), f28["spot.diameter"].to_numpy(), target)
    # 2 mm steps: linear interpolation of the blur between them is good to 0.05 mm here
    assert abs(m_near - near) < 0.05 and abs(m_far - far) < 0.05, (m_near, m_far, near, far)


def test_lens_sweep_resolves_the_prescription_against_the_base_scene(tmp_path, monkeypatch):
    """A case runs on a worker anywhere: the base scene's relative prescription path becomes absolute."""
    monkeypatch.chdir(tmp_path)
    plan = sw.load_sweep(ROOT / "scenes" / "sweeps" / "lens_dgauss_stop.toml")
    for _, raw in plan.resolved:
        path = Path(absolute_paths(raw, plan.folder)["camera"]["prescription"])
        assert path.is_absolute() and path.name == "dgauss.50mm.dat" and path.is_file()


def test_colour_sensor_and_ccm_files_are_inputs_resolved_and_counted_in_case_ids(tmp_path, monkeypatch):
    """A sweep's base scene names a sensitivity CSV and a ccm.json relative to its folder: a worker elsewhere gets
    absolute paths, both are inputs of the sweep, and an edit to either makes new case ids."""
    folder = tmp_path / "study"
    folder.mkdir()
    (folder / "camera.csv").write_text("wavelength_nm,r,g,b\n400,0,1,2\n500,2,4,1\n700,4,1,0\n")
    (folder / "ccm.json").write_text(json.dumps({"matrix": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}))
    (folder / "base.toml").write_text(
        '[camera]\ntype = "pinhole"\naperture_diameter = 0.5\nimage_distance = 50\n'
        '[camera.film]\nwidth = 4\nheight = 4\npixels = [4, 4]\n'
        '[[objects]]\ntype = "plane"\ncenter = [0, 0, 1000]\nsize = [100, 100]\nluminance = 10\n'
        '[sensor]\nexposure_time = 1\nquantum_efficiency = 0.5\ngain = 0.1\ndark_noise = 1\ncfa = "RGGB"\n'
        'spectral_sensitivity = "camera.csv"\n[isp]\nccm = "ccm.json"\n')
    (folder / "sweep.toml").write_text('scene = "base.toml"\nmeasure = ["mean"]\n[grid]\n"sensor.gain" = [0.1, 0.2]\n')
    elsewhere = tmp_path / "worker"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)

    def ids():
        return [case for case, _ in sw.load_sweep(folder / "sweep.toml").resolved]

    plan = sw.load_sweep(folder / "sweep.toml")
    for _, raw in plan.resolved:
        absolute = absolute_paths(raw, plan.folder)
        assert Path(absolute["sensor"]["spectral_sensitivity"]) == (folder / "camera.csv").resolve()
        assert Path(absolute["isp"]["ccm"]) == (folder / "ccm.json").resolve()
        imf.load_scene(absolute)                        # what a worker loads, from its own folder
    files = [p.resolve() for p in sw.plan.input_files(plan)]
    assert (folder / "camera.csv").resolve() in files and (folder / "ccm.json").resolve() in files
    first = ids()
    assert ids() == first and len(set(first)) == 2
    (folder / "camera.csv").write_text("wavelength_nm,r,g,b\n400,0,1,2\n500,2,4,1\n700,4,2,0\n")
    second = ids()
    assert all(a != b for a, b in zip(first, second, strict=True))
    (folder / "ccm.json").write_text(json.dumps({"matrix": [[1, 0, 0], [0, 1, 0], [0, 0, 2]]}))
    assert all(a != b for a, b in zip(second, ids(), strict=True))


def test_get_key_is_set_keys_reading():
    raw = {"objects": [{"center": [0.0, 0.0, 500.0]}], "camera": {"film": {"shift": [1.0, 2.0]}}}
    set_key(raw, "objects.0.center.2", 600.0)
    assert get_key(raw, "objects.0.center.2") == 600.0 and get_key(raw, "camera.film.shift.1") == 2.0
    assert get_key(raw, "camera.film.tilt.0", None) is None
    with pytest.raises(KeyPathError, match="key 'objects.1.center' is invalid: the scene has no 'objects.1'"):
        get_key(raw, "objects.1.center")


def test_the_default_batches_against_a_low_spp_is_named_as_the_sweeps_default():
    """A base scene of spp = 2 under the sweep's default batches (4, never written by the user): refused at load,
    before any case runs, naming the default and what to write; an explicit batches = 2 runs."""
    base = {**BASE, "render": {**BASE["render"], "spp": 2}}
    with pytest.raises(sw.SweepError, match=r"render.spp = 2 is less than the sweep's batches = 4 \(its default\)"):
        sw.load_sweep({"scene": base, "grid": {"camera.f_number": [2.8, 4.0]}})
    with pytest.raises(sw.SweepError, match=r"batches = 8: each case"):
        sw.load_sweep({"scene": {**base, "render": {**base["render"], "spp": 4}}, "batches": 8,
                       "grid": {"camera.f_number": [2.8]}})
    plan = sw.load_sweep({"scene": base, "batches": 2, "grid": {"camera.f_number": [2.8, 4.0]}})
    assert [raw["render"]["batches"] for _, raw in plan.resolved] == [2, 2]
