"""Two sweeps into one folder: the folder is locked for a run, so a second run while one holds it is refused in
one line naming the folder and the other run's pid, and no sweep's rows are lost. Real processes: the lock
must hold across programs, not threads."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "PYTHONPATH": str(ROOT / "src") + os.pathsep + os.environ.get("PYTHONPATH", ""),
       "OPENBLAS_NUM_THREADS": "1"}
SCENE = """[render]
spp = 16
integrator = "ptracer"
max_depth = 2
[camera]
type = "thin_lens"
focal_length = 50
f_number = 2.8
focus_distance = 550
[camera.film]
width = 0.06
height = 0.06
pixels = [24, 24]
[[objects]]
type = "point"
center = [0, 0, 550]
radius = 0.01
luminance = 1e7
"""


def _sweep_file(folder: Path, name: str, f_numbers) -> Path:
    (folder / "base.toml").write_text(SCENE)
    path = folder / name
    path.write_text(f'scene = "base.toml"\nmeasure = ["spot"]\n[grid]\n"camera.f_number" = {json.dumps(f_numbers)}\n')
    return path


def _sweep(path, out):
    return subprocess.Popen([sys.executable, "-m", "imageform", "sweep", str(path), "-o", str(out), "--workers", "1"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)


HOLD = """
import sys
from pathlib import Path
from imageform.sweeps.store import lock_sweep_folder
with lock_sweep_folder(Path(sys.argv[1])):
    print("held", flush=True)
    sys.stdin.read()
"""


def test_a_sweep_into_a_folder_another_run_holds_is_refused_naming_it_and_the_pid(tmp_path):
    out = tmp_path / "out"
    holder = subprocess.Popen([sys.executable, "-c", HOLD, str(out)], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True, env=ENV)
    try:
        assert holder.stdout.readline().strip() == "held", holder.stderr.read()
        run = _sweep(_sweep_file(tmp_path, "a.toml", [2.8, 4.0]), out)
        stdout, stderr = run.communicate(timeout=120)
        assert run.returncode == 2, stderr
        assert stderr.strip().splitlines() == [
            f"imageform: error: output = {str(out)!r} is in use by another sweep (pid {holder.pid}): wait for it "
            "to end, or give another folder"], stderr
        assert not (out / "results.parquet").exists() and not (out / "sweep.json").exists()
    finally:
        holder.stdin.close()
        holder.wait(timeout=30)
    from imageform.sweeps.store import lock_sweep_folder

    with lock_sweep_folder(out):           # released when its process ended
        pass


@pytest.mark.slow    # two sweeps, each with its own Dask cluster: about 20 s on 2 cores
def test_two_sweeps_started_together_lose_no_rows(tmp_path):
    out = tmp_path / "out"
    plans = {"a.toml": [2.8, 4.0], "b.toml": [5.6, 8.0, 11.0]}
    runs = {name: _sweep(_sweep_file(tmp_path, name, f), out) for name, f in plans.items()}
    results = {name: (run.communicate(timeout=300), run.returncode) for name, run in runs.items()}
    finished = [name for name, (_, code) in results.items() if code == 0]
    assert finished, results
    for (_, stderr), code in results.values():
        if code != 0:
            lines = stderr.strip().splitlines()
            assert len(lines) == 1 and f"output = {str(out)!r} is in use by another sweep (pid " in lines[0], stderr
    table = pd.read_parquet(out / "results.parquet")
    previous = out / "previous" / "results.parquet"
    kept = pd.concat([table, pd.read_parquet(previous)]) if previous.exists() else table
    # every sweep that said it ran has all its rows: in the table (the last one's) or moved to previous
    for name in finished:
        assert set(plans[name]) <= set(kept["camera.f_number"]), (name, kept)
    assert len(table) in {len(plans[name]) for name in finished}
