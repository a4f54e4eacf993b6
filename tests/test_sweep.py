"""Sweeps on Dask: cases, determinism, resumption, faults (a killed worker, Ctrl-C, a failing case), --scheduler."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import imageform as imf
from imageform import sweeps as sw

ROOT = Path(__file__).resolve().parents[1]
BASE = {"render": {"spp": 16, "integrator": "ptracer", "max_depth": 2},
        "camera": {"type": "thin_lens", "focal_length": 50, "f_number": 2.8, "focus_distance": 550,
                   "film": {"width": 0.06, "height": 0.06, "pixels": [24, 24]}},
        "objects": [{"type": "point", "center": [0, 0, 550], "radius": 0.01, "luminance": 1e7}]}


def sweep_file(folder: Path, grid: dict, spp=16, extra="", zipped=None) -> Path:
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
    path = folder / "sweep.toml"
    path.write_text("\n".join(body) + "\n")
    return path


class TestExpand:
    def test_grid_and_zip(self):
        keys, cases = sw.expand({"a": [1, 2], "b": {"from": 0.0, "to": 1.0, "steps": 3}}, {"c": [5, 6], "d": [7, 8]})
        assert keys == ("a", "b", "c", "d") and len(cases) == 2 * 3 * 2
        assert cases[0] == {"a": 1, "b": 0.0, "c": 5, "d": 7} and cases[1] == {"a": 1, "b": 0.0, "c": 6, "d": 8}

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
        sw.set_key(scene, "objects.0.center.2", 600.0)
        sw.set_key(scene, "camera.film.shift", [1, 0])
        assert scene["objects"][0]["center"] == [0, 0, 600.0] and scene["camera"]["film"]["shift"] == [1, 0]
        with pytest.raises(sw.SweepError, match="not an index"):
            sw.set_key(scene, "objects.3.radius", 1.0)

    def test_seed_from_the_case(self):
        a, b = json.loads(json.dumps(BASE)), json.loads(json.dumps(BASE))
        b["render"]["seed"] = 77
        assert sw.case_seed(a) == sw.case_seed(b)          # the seed itself does not count
        b["objects"][0]["center"][2] = 551
        assert sw.case_seed(a) != sw.case_seed(b)


class TestLoad:
    def test_bad_case_fails_before_rendering(self, tmp_path):
        path = sweep_file(tmp_path, {"camera.f_number": [2.8, -1.0]})
        with pytest.raises(sw.SweepError, match=r"case 1 \(camera.f_number = -1.0\): camera.f_number"):
            sw.load_sweep(path)

    def test_unknown_key(self, tmp_path):
        path = sweep_file(tmp_path, {"camera.f_number": [2.8]}, extra="colour = 1")
        with pytest.raises(sw.SweepError, match="colour is not a valid sweep key"):
            sw.load_sweep(path)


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

    def test_measurements_agree_with_predictions(self, reference):
        _, _, frame = reference
        defocused = frame[frame["pred.objects.0.blur_circle_diameter_mm"] > 0.008]
        # 4 batches: t with 3 dof; 12 cases at a family-wise rate of 1 %; plus the pixel-sampling bound
        from imageform.validate.bounds import k_factor, spot_sampling_error

        k = k_factor(4, 12)
        for _, row in defocused.iterrows():
            bound = k * row["spot.diameter.se"] + spot_sampling_error(0.0025, row["spot.diameter"])
            assert abs(row["spot.diameter"] - row["pred.objects.0.spot_rms_diameter_mm"]) <= bound, row["case"]

    def test_exr_is_imageform_render_of_the_resolved_case(self, reference):
        _, _, frame = reference
        row = frame.iloc[5]
        raw = sw.load_sweep(reference[0]).resolved[5][1]
        assert row["case"] == sw.load_sweep(reference[0]).resolved[5][0]
        image = imf.render(raw)
        assert np.array_equal(image.data, imf.read_exr(row["exr"]).data)

    def test_camera_tracing_case_is_imageform_render(self, tmp_path):
        """A path-traced case (2 workers, one Dr.Jit thread each) equals the in-process render (two threads)."""
        scene = {"render": {"spp": 64, "integrator": "path"},
                 "camera": {"type": "thin_lens", "focal_length": 50, "f_number": 2.8, "focus_distance": 600,
                            "film": {"width": 4, "height": 4, "pixels": [40, 40]}},
                 "objects": [{"type": "plane", "center": [0, 0, 600], "size": [200, 200], "emissive": True,
                              "pattern": {"type": "checker", "period": 10, "low": 1, "high": 10}}]}
        plan = {"scene": scene, "measure": ["mean"], "grid": {"camera.f_number": [2.8, 4.0]}}
        frame = imf.sweep(plan, tmp_path / "out", workers=2, progress=False)
        for (case, raw), (_, row) in zip(sw.load_sweep(plan).resolved, frame.sort_values("case").iterrows()):
            assert row["case"] == case
            assert np.array_equal(imf.render(raw).data, imf.read_exr(row["exr"]).data)

    def test_rerun_renders_nothing_new(self, reference):
        path, out, frame = reference
        stamps = {p: p.stat().st_mtime_ns for p in (out / "cases").glob("*.exr")}
        again = imf.sweep(path, out, workers=1, progress=False)
        assert len(again) == 12
        assert {p: p.stat().st_mtime_ns for p in (out / "cases").glob("*.exr")} == stamps


def children(pid):
    out = subprocess.run(["ps", "-o", "pid=,ppid=,args=", "-A"], capture_output=True, text=True).stdout
    table = [line.split(None, 2) for line in out.splitlines() if line.strip()]
    found, frontier = [], {str(pid)}
    while frontier:
        nxt = {p for p, pp, _ in table if pp in frontier}
        found += [(p, a) for p, pp, a in table if pp in frontier]
        frontier = nxt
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
    """`imageform sweep` on 2 workers in its own process (for the fault tests)."""
    return subprocess.Popen([sys.executable, "-m", "imageform", "sweep", str(path), "-o", str(out), "--workers", "2"],
                            stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True)


class TestFaults:
    def test_kill_a_worker(self, reference, tmp_path):
        path, ref_out, ref_frame = reference
        out = tmp_path / "out"
        proc = start_sweep(path, out)
        wait_for_exrs(out, 2, proc)
        workers = [p for p, args in children(proc.pid) if "spawn_main" in args or "multiprocessing" in args]
        assert workers, children(proc.pid)
        os.kill(int(workers[-1]), signal.SIGKILL)
        proc.communicate(timeout=300)
        assert proc.returncode == 0
        import pandas as pd

        frame = pd.read_parquet(out / "results.parquet")
        assert len(frame) == 12 and frame["case"].is_unique and not frame["error"].astype(bool).any()
        for case in ref_frame["case"]:
            assert (out / "cases" / f"case-{case}.exr").read_bytes() == (ref_out / "cases" / f"case-{case}.exr").read_bytes()
        assert not [p for p in out.rglob(".*") if "partial" in p.name]

    def test_ctrl_c_then_resume(self, reference, tmp_path):
        path, _, ref_frame = reference
        out = tmp_path / "out"
        proc = start_sweep(path, out)
        wait_for_exrs(out, 3, proc)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=120)
        assert proc.returncode == 130, err
        assert err.strip().splitlines()[-1] == "imageform: interrupted"
        assert not [p for p in out.rglob("*") if "partial" in p.name]
        import pandas as pd

        partial = pd.read_parquet(out / "results.parquet")
        assert 0 < len(partial) < 12
        again = subprocess.run([sys.executable, "-m", "imageform", "sweep", str(path), "-o", str(out), "--workers", "2"],
                               capture_output=True, text=True, timeout=300)
        assert again.returncode == 0, again.stderr
        frame = pd.read_parquet(out / "results.parquet")
        assert sorted(frame["case"]) == sorted(ref_frame["case"])

    def test_a_failing_case_is_recorded(self, tmp_path):
        path = sweep_file(tmp_path, {"render.integrator": ["ptracer", "aov"]})
        result = subprocess.run([sys.executable, "-m", "imageform", "sweep", str(path), "-o", str(tmp_path / "out"),
                                 "--workers", "1"], capture_output=True, text=True, timeout=300)
        assert result.returncode == 1
        import pandas as pd

        frame = pd.read_parquet(tmp_path / "out" / "results.parquet")
        errors = frame[frame["error"].astype(bool)]
        assert len(frame) == 2 and len(errors) == 1 and "render.integrator = 'aov'" in errors.iloc[0]["error"]
        assert "1 failed" in result.stdout and "aov" in result.stderr


class TestScheduler:
    def test_running_cluster(self, tmp_path):
        info = tmp_path / "scheduler.json"
        dask = Path(sys.executable).parent / "dask"
        scheduler = subprocess.Popen([str(dask), "scheduler", "--scheduler-file", str(info), "--port", "0",
                                      "--no-dashboard", "--host", "127.0.0.1"],
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        worker = None
        try:
            for _ in range(200):
                if info.is_file() and info.stat().st_size:
                    break
                time.sleep(0.1)
            address = json.loads(info.read_text())["address"]
            worker = subprocess.Popen([str(dask), "worker", address, "--nthreads", "1", "--nworkers", "1",
                                       "--no-dashboard", "--host", "127.0.0.1"],
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            path = sweep_file(tmp_path, {"camera.f_number": [2.8, 5.6]})
            frame = imf.sweep(path, tmp_path / "out", scheduler=address, progress=False)
            assert len(frame) == 2 and not frame["error"].astype(bool).any()
        finally:
            for p in (worker, scheduler):
                if p is not None:
                    p.terminate()
                    p.wait(timeout=30)


@pytest.mark.parametrize("path", sorted((ROOT / "scenes" / "sweeps").glob("*.toml")), ids=lambda p: p.stem)
def test_shipped_sweeps_load(path):
    plan = sw.load_sweep(path)
    assert plan.cases and len(plan.resolved) == len(plan.cases)


def test_example3_sweep_reproduces_the_depth_of_field(tmp_path):
    """scenes/sweeps/example3_dof.toml: the measured spot diameters follow eq. (17)'s blur (with the source's
    own image) and cross the 20 um circle of confusion where the exact limits are."""
    from imageform.measure import band_limits
    from imageform.optics import depth_of_field, thin_lens
    from imageform.validate.bounds import k_factor, spot_sampling_error

    frame = imf.sweep(ROOT / "scenes" / "sweeps" / "example3_dof.toml", tmp_path / "out", workers=2, progress=False)
    f28 = frame[frame["camera.f_number"] == 2.8].sort_values("objects.0.center.2")
    k = k_factor(4, len(frame))
    pitch = 0.06 / 48
    for _, row in f28.iterrows():
        if row["pred.objects.0.blur_circle_diameter_mm"] > 0.01:
            bound = k * row["spot.diameter.se"] + spot_sampling_error(pitch, row["spot.diameter"])
            assert abs(row["spot.diameter"] - row["pred.objects.0.spot_rms_diameter_mm"]) <= bound
    near, far = (x * 1e3 for x in depth_of_field.depth_of_field_limits_exact(0.05, 0.05 / 2.8, 0.55, 20e-6))
    s_i = float(thin_lens.image_distance(0.05, 0.55))
    target = float(np.hypot(depth_of_field.blur_spot_rms_diameter(0.05 / 2.8, s_i, thin_lens.image_distance(
        0.05, near * 1e-3)) * 1e3, 2 * 0.01 * s_i * 1e3 / near))
    m_near, m_far = band_limits(f28["objects.0.center.2"].to_numpy(), f28["spot.diameter"].to_numpy(), target)
    # 2 mm steps: linear interpolation of the blur between them is good to 0.05 mm here
    assert abs(m_near - near) < 0.05 and abs(m_far - far) < 0.05, (m_near, m_far, near, far)


def test_lens_sweep_resolves_the_prescription_against_the_base_scene(tmp_path, monkeypatch):
    """A case runs on a worker anywhere: the base scene's relative prescription path becomes absolute."""
    monkeypatch.chdir(tmp_path)
    plan = sw.load_sweep(ROOT / "scenes" / "sweeps" / "lens_dgauss_stop.toml")
    for _, raw in plan.resolved:
        path = Path(sw._absolute_paths(raw, plan.folder)["camera"]["prescription"])
        assert path.is_absolute() and path.name == "dgauss.50mm.dat" and path.is_file()
