"""
Parameter sweeps on Dask
========================

``imageform sweep FILE`` renders every case of a grid of scene parameters as a
Dask task, on an embedded :class:`distributed.LocalCluster` (one worker process
per core, one thread each, the Mitsuba variant set once per worker by a worker
plugin) or on any running Dask cluster (``--scheduler ADDRESS``), and gathers
one row per case into ``DIR/results.parquet``.

A sweep file (TOML)::

    scene = "example3.toml"          # the base scene, relative to this file
    measure = ["spot", "mean"]       # "spot", "mean", "edge"
    batches = 4                      # independent batches per case: the measurements' SE (extension)
    [grid]                           # every combination (a cartesian product)
    "camera.f_number" = [1.4, 2.8, 5.6]
    "objects.0.center.2" = { from = 400.0, to = 700.0, steps = 31 }
    [zip]                            # keys varied together (equal lengths), crossed with the grid

Keys address the scene file's tables with dots, list items by index. Every
case is validated by the scene loader before anything renders. Each case's
seed is a hash of its resolved scene (seed and batches aside), so its EXR is
bit-identical on any worker, in any order, and to ``imageform render`` of the
resolved scene in its sidecar. Cases are rendered with ``render.batches``
independent batches (default 4) whose spread gives each measurement its
standard error (Student t with ``batches - 1`` degrees of freedom applies).

Rows hold the varied parameters under their keys, ``pred.`` + the sidecar's
predictions flattened with dots, the measurements with ``.se`` columns
(``spot.u``, ``spot.v`` centroid in mm, ``spot.diameter`` = 2 sqrt(2) x the RMS
radius in mm, ``spot.flux`` in film unit x mm^2; ``mean.value`` over the window;
``edge.diameter``, the blur-disk diameter fitted to a slanted edge), ``case``,
``exr``, ``seconds`` and ``error`` (empty when the case rendered).

Resumable: a case whose row and EXR exist is not rendered again; EXRs and
sidecars are written atomically, the table is rewritten atomically from the rows
done, so an interrupted sweep loses at most the cases in flight.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["MEASUREMENTS", "Sweep", "load_sweep", "expand", "set_key", "case_seed", "run_case", "sweep",
           "VariantPlugin", "DEFAULT_BATCHES"]

MEASUREMENTS = ("spot", "mean", "edge")
DEFAULT_BATCHES = 4


class SweepError(ValueError):
    """A sweep file that cannot run (one line: the key, the case, the loader's message)."""


@dataclass
class Sweep:
    """A loaded sweep: the base scene (raw dict), its folder, the cases (dicts of dotted key -> value)."""

    base: dict
    folder: Path
    measure: tuple
    keys: tuple
    cases: list
    batches: int = DEFAULT_BATCHES
    window: tuple | None = None
    name: str = "sweep"
    resolved: list = field(default_factory=list)   # (case id, resolved raw scene) per case


def _values(key, spec, where):
    if isinstance(spec, list):
        if not spec:
            raise SweepError(f"{where}.{key!r} = [] is invalid: give at least one value")
        return list(spec)
    if isinstance(spec, dict):
        if set(spec) != {"from", "to", "steps"}:
            raise SweepError(f"{where}.{key!r} = {spec!r} is invalid: a range needs exactly from, to and steps")
        steps = spec["steps"]
        if isinstance(steps, bool) or not isinstance(steps, int) or steps < 1:
            raise SweepError(f"{where}.{key!r}.steps = {steps!r} is out of range: must be an integer >= 1")
        for name in ("from", "to"):
            if isinstance(spec[name], bool) or not isinstance(spec[name], (int, float)) or \
                    not math.isfinite(spec[name]):
                raise SweepError(f"{where}.{key!r}.{name} = {spec[name]!r} is invalid: must be a finite number")
        return [float(x) for x in np.linspace(spec["from"], spec["to"], steps)]
    raise SweepError(f"{where}.{key!r} = {spec!r} is invalid: must be a list of values or {{ from, to, steps }}")


def expand(grid: dict, zipped: dict) -> tuple[tuple, list]:
    """The cases: the cartesian product of ``grid`` crossed with the rows of ``zipped`` (equal lengths)."""
    keys = tuple(grid) + tuple(zipped)
    grid_values = [_values(k, v, "grid") for k, v in grid.items()]
    zip_values = [_values(k, v, "zip") for k, v in zipped.items()]
    if zip_values and len({len(v) for v in zip_values}) != 1:
        lengths = {k: len(v) for k, v in zip(zipped, zip_values)}
        raise SweepError(f"zip = {lengths} is invalid: keys varied together need equal lengths")
    zip_rows = list(zip(*zip_values)) if zip_values else [()]
    cases = []
    for combination in itertools.product(*grid_values) if grid_values else [()]:
        for row in zip_rows:
            cases.append(dict(zip(keys, tuple(combination) + tuple(row))))
    return keys, cases


def set_key(scene: dict, key: str, value) -> None:
    """Set a dotted key (``objects.0.center.2``) in a raw scene dict, in place."""
    parts = key.split(".")
    if not all(parts):
        raise SweepError(f"key {key!r} is invalid: dotted names of the scene file's tables and list indices")
    node = scene
    for i, part in enumerate(parts[:-1]):
        nxt = parts[i + 1]
        if isinstance(node, list):
            index = _index(part, node, key)
            node = node[index]
            continue
        if part not in node:
            node[part] = [] if nxt.isdigit() else {}
        node = node[part]
    last = parts[-1]
    if isinstance(node, list):
        node[_index(last, node, key)] = value
    elif isinstance(node, dict):
        node[last] = value
    else:
        raise SweepError(f"key {key!r} is invalid: {'.'.join(parts[:-1])!r} is not a table or list")


def _index(part, node, key):
    if not part.isdigit() or int(part) >= len(node):
        raise SweepError(f"key {key!r} is invalid: {part!r} is not an index of a list of {len(node)} items")
    return int(part)


def case_seed(resolved: dict) -> int:
    """A seed from the resolved case (its scene without ``render.seed``): the same case, the same seed."""
    scene = copy.deepcopy(resolved)
    scene.get("render", {}).pop("seed", None)
    text = json.dumps(scene, sort_keys=True, default=str)
    return int.from_bytes(hashlib.sha256(text.encode()).digest()[:4], "big") % (2**31)


def load_sweep(source, *, batches: int | None = None) -> Sweep:
    """Load and validate a sweep file (path) or dict; every case passes the scene loader."""
    import tomllib  # noqa: PLC0415

    from .scene.schema import SceneError, load_scene  # noqa: PLC0415

    if isinstance(source, dict):
        data, folder, name = copy.deepcopy(source), Path.cwd(), "sweep"
    else:
        path = Path(source)
        if path.is_dir() or not path.is_file():
            raise SweepError(f"sweep file {str(path)!r} {'is a directory' if path.is_dir() else 'does not exist'}")
        try:
            data = tomllib.loads(path.read_bytes().decode("utf-8-sig"))
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as error:
            raise SweepError(f"{path}: not a valid TOML sweep file: {error}") from None
        folder, name = path.resolve().parent, path.stem
    allowed = {"scene", "measure", "grid", "zip", "batches", "window"}
    for key in data:
        if key not in allowed:
            raise SweepError(f"{key} is not a valid sweep key; allowed keys: {', '.join(sorted(allowed))}")
    if "scene" not in data:
        raise SweepError("scene is missing: a sweep needs a base scene")
    base_ref = data["scene"]
    if isinstance(base_ref, dict):
        base = copy.deepcopy(base_ref)
    else:
        scene_path = (folder / base_ref) if not Path(base_ref).is_absolute() else Path(base_ref)
        base = copy.deepcopy(load_scene(scene_path).raw)
        folder = scene_path.resolve().parent     # image patterns resolve against the base scene's folder
    measure = data.get("measure", ["spot"])
    if not isinstance(measure, list) or any(m not in MEASUREMENTS for m in measure) or not measure:
        raise SweepError(f"measure = {measure!r} is invalid: a list of {', '.join(MEASUREMENTS)}")
    b = data.get("batches", DEFAULT_BATCHES) if batches is None else batches
    if isinstance(b, bool) or not isinstance(b, int) or not 2 <= b <= 64:
        raise SweepError(f"batches = {b!r} is out of range: must be an integer in [2, 64] (for the SE)")
    window = data.get("window")
    if window is not None and (not isinstance(window, list) or len(window) != 4
                               or not all(isinstance(x, (int, float)) for x in window)
                               or not (window[0] < window[2] and window[1] < window[3])):
        raise SweepError(f"window = {window!r} is invalid: must be [u_min, v_min, u_max, v_max] in mm")
    for table in ("grid", "zip"):
        if not isinstance(data.get(table, {}), dict):
            raise SweepError(f"{table} is invalid: must be a table of dotted keys")
    keys, cases = expand(data.get("grid", {}), data.get("zip", {}))
    sweep = Sweep(base=base, folder=folder, measure=tuple(measure), keys=keys, cases=cases, batches=b,
                  window=tuple(window) if window else None, name=name)
    for index, case in enumerate(cases):
        raw = copy.deepcopy(base)
        for key, value in case.items():
            set_key(raw, key, value)
        raw.setdefault("render", {})["batches"] = b
        raw["render"].pop("seed", None)
        raw["render"]["seed"] = case_seed(raw)
        text = ", ".join(f"{k} = {v!r}" for k, v in case.items())
        try:
            load_scene(_absolute_paths(raw, folder))
        except SceneError as error:
            raise SweepError(f"case {index} ({text}): {error}") from None
        case_id = f"{index:05d}-{case_seed(raw):08x}"
        sweep.resolved.append((case_id, raw))
    return sweep


def _absolute_paths(raw: dict, folder: Path) -> dict:
    """Image pattern and lens prescription paths made absolute against the base scene's folder (workers run
    elsewhere)."""
    out = copy.deepcopy(raw)
    camera = out.get("camera")
    if isinstance(camera, dict) and isinstance(camera.get("prescription"), str) and camera["prescription"]:
        if not Path(camera["prescription"]).is_absolute():
            camera["prescription"] = str((folder / camera["prescription"]).resolve())
    for obj in out.get("objects", []):
        pattern = obj.get("pattern") if isinstance(obj, dict) else None
        if isinstance(pattern, dict) and pattern.get("type") == "image" and isinstance(pattern.get("path"), str):
            if not Path(pattern["path"]).is_absolute():
                pattern["path"] = str((folder / pattern["path"]).resolve())
    return out


def _flatten(prefix, value, out):
    if isinstance(value, dict):
        for k, v in value.items():
            _flatten(f"{prefix}.{k}", v, out)
    elif isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
        for i, v in enumerate(value):
            _flatten(f"{prefix}.{i}", v, out)
    elif isinstance(value, list):
        out[prefix] = json.dumps(value)
    elif isinstance(value, (bool, int, float)) or value is None:
        out[prefix] = None if value is None else (float(value) if not isinstance(value, bool) else value)
    else:
        out[prefix] = str(value)


def _measure(name, batches, u, v, window, scene):
    from . import measure  # noqa: PLC0415

    out = {}
    if name == "spot":
        spot = measure.measure_spot(batches, u, v)
        for key, m in (("spot.u", spot.centroid_u), ("spot.v", spot.centroid_v), ("spot.diameter", spot.diameter),
                       ("spot.flux", spot.flux)):
            out[key], out[key + ".se"] = m.value, m.stderr
    elif name == "mean":
        uu, vv = np.meshgrid(u, v)
        if window is None:
            w, h = abs(u[-1] - u[0]), abs(v[0] - v[-1])
            uc, vc = 0.5 * (u[0] + u[-1]), 0.5 * (v[0] + v[-1])
            window = (uc - w / 4, vc - h / 4, uc + w / 4, vc + h / 4)
        mask = (uu >= window[0]) & (uu <= window[2]) & (vv >= window[1]) & (vv <= window[3])
        if not mask.any():
            raise ValueError(f"mean: the window {list(window)} mm holds no pixel centre")
        m = measure.combine_batches([film[mask].mean() for film in batches])
        out["mean.value"], out["mean.value.se"] = m.value, m.stderr
    elif name == "edge":
        angle = next((o["pattern"].get("angle", 5.0) for o in scene.get("objects", [])
                      if isinstance(o.get("pattern"), dict) and o["pattern"].get("type") == "slanted_edge"), None)
        if angle is None:
            raise ValueError("edge: the scene has no slanted_edge pattern")
        m = measure.combine_batches([measure.edge_blur_diameter(film, u, v, math.radians(angle)) for film in batches])
        out["edge.diameter"], out["edge.diameter.se"] = m.value, m.stderr
    return out


def run_case(case_id: str, raw: dict, params: dict, measure: tuple, window, folder: str, base_folder: str) -> dict:
    """Render one case to ``folder/cases`` (EXR and sidecar) and measure it; returns its row. Runs on a worker.
    An error inside the render or the measurement is recorded in the row, not raised."""
    from .scene.output import render_to_files  # noqa: PLC0415
    from .scene.schema import load_scene  # noqa: PLC0415

    start = time.perf_counter()
    exr = Path(folder) / "cases" / f"case-{case_id}.exr"
    row = {"case": case_id, **{k: (float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else v)
                               for k, v in params.items()}, "exr": str(exr), "error": ""}
    try:
        scene = load_scene(_absolute_paths(raw, Path(base_folder)), name=f"case-{case_id}")
        _, _, image, sidecar = render_to_files(scene, exr, force=True, progress=False, keep_batches=True)
        flat = {}
        _flatten("pred", sidecar["predictions"], flat)
        row.update(flat)
        batches = [b if b.ndim == 2 else b[..., -1] for b in image.info["batches"]]
        for name in measure:
            row.update(_measure(name, batches, image.u, image.v, window, raw))
    except Exception as error:  # noqa: BLE001 - recorded in the row: the sweep goes on
        row["error"] = f"{type(error).__name__}: {str(error).splitlines()[0] if str(error) else ''}"
    row["seconds"] = time.perf_counter() - start
    return row


from distributed.diagnostics.plugin import WorkerPlugin  # noqa: E402 - only imported with a sweep


class VariantPlugin(WorkerPlugin):
    """Worker plugin: every worker process sets its Mitsuba variant once, before any task, and the number of
    Dr.Jit threads it may use (the cores of its machine shared among its workers)."""

    name = "imageform-variant"

    def __init__(self, variant: str, threads: int | None = None):
        self.variant = variant
        self.threads = threads

    def setup(self, worker=None):
        import drjit as dr  # noqa: PLC0415
        import mitsuba as mi  # noqa: PLC0415

        mi.set_variant(self.variant)
        if self.threads:
            dr.set_thread_count(self.threads)

    def teardown(self, worker=None):
        pass


def _write_table(rows: list, path: Path) -> None:
    import pyarrow as pa  # noqa: PLC0415
    import pyarrow.parquet as pq  # noqa: PLC0415

    from ._atomic import atomic_path  # noqa: PLC0415

    rows = sorted(rows, key=lambda r: r["case"])
    columns = list(dict.fromkeys(k for r in rows for k in r))
    table = pa.Table.from_pylist([{c: r.get(c) for c in columns} for r in rows])
    with atomic_path(path, suffix=".partial.parquet") as tmp:
        pq.write_table(table, tmp)


def _read_table(path: Path) -> list:
    if not path.is_file():
        return []
    import pyarrow.parquet as pq  # noqa: PLC0415

    try:
        return pq.read_table(path).to_pylist()
    except Exception:  # noqa: BLE001 - an unreadable table is rebuilt from the cases
        return []


def _clean_partials(folder: Path) -> None:
    """Remove temporary files a killed worker or an interrupted run left (their names start with a dot)."""
    for path in list(folder.glob(".*.partial*")) + list((folder / "cases").glob(".*.partial*")):
        try:
            path.unlink()
        except OSError:
            pass


def _check_output_folder(folder: Path, force: bool) -> None:
    if folder.exists() and not folder.is_dir():
        raise SweepError(f"output = {str(folder)!r} is not a directory")
    if folder.is_dir() and any(folder.iterdir()) and not (folder / "results.parquet").exists() \
            and not (folder / "cases").is_dir() and not force:
        raise SweepError(f"output = {str(folder)!r} is a non-empty folder that is not a sweep's: not used "
                         "(use --force, or an empty or new folder)")


def sweep(source, output=None, *, workers: int | None = None, scheduler: str | None = None, variant: str = "auto",
          progress=True, force: bool = False, figures: bool = True):
    """Run a sweep; returns the results as a pandas DataFrame (one row per case).

    Parameters
    ----------
    source : str, Path or dict
        The sweep file or a dict with the same keys.
    output : str or Path, optional
        Folder (default ``renders/sweeps/<sweep name>``).
    workers : int, optional
        Worker processes of the embedded cluster (default: one per core).
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``); then no cluster is started.
    """
    import pandas as pd  # noqa: PLC0415

    from .variants import channel_kind, select_variant  # noqa: PLC0415

    plan = load_sweep(source)
    folder = Path(output) if output else Path("renders") / "sweeps" / plan.name
    _check_output_folder(folder, force)
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise SweepError(f"workers = {workers!r} is out of range: must be an integer >= 1")
    (folder / "cases").mkdir(parents=True, exist_ok=True)
    _clean_partials(folder)
    table = folder / "results.parquet"
    done = {r["case"]: r for r in _read_table(table)
            if r.get("case") and not r.get("error") and Path(r.get("exr", "")).is_file()}
    todo = [(cid, raw, case) for (cid, raw), case in zip(plan.resolved, plan.cases) if cid not in done]
    rows = dict(done)
    if todo:
        kind = "mono" if variant == "auto" else channel_kind(variant)
        chosen = select_variant(kind, variant)
        rows.update(_run_on_dask(plan, todo, folder, chosen, workers, scheduler, progress, table, rows))
    _write_table(list(rows.values()), table)
    frame = pd.DataFrame(sorted(rows.values(), key=lambda r: r["case"]))
    if figures and len(frame):
        _figures(frame, plan, folder)
    errors = frame[frame["error"].astype(bool)] if "error" in frame else frame.iloc[0:0]
    frame.attrs["errors"] = len(errors)
    frame.attrs["folder"] = str(folder)
    return frame


def _run_on_dask(plan, todo, folder, variant, workers, scheduler, progress, table, rows):
    import os  # noqa: PLC0415

    from distributed import Client, LocalCluster, as_completed  # noqa: PLC0415

    cluster = None
    threads = None
    if scheduler:
        client = Client(scheduler, timeout="20s")
    else:
        n = workers or os.cpu_count() or 1
        threads = max(1, (os.cpu_count() or 1) // n)
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                               silence_logs=40)
        client = Client(cluster)
    new = {}
    try:
        client.register_plugin(VariantPlugin(variant, threads))
        futures = [client.submit(run_case, cid, raw, case, plan.measure, plan.window, str(folder.resolve()),
                                 str(plan.folder), key=f"imageform-case-{cid}", pure=False)
                   for cid, raw, case in todo]
        last_write = time.monotonic()
        total = len(todo)
        for count, future in enumerate(as_completed(futures), start=1):
            row = future.result()
            new[row["case"]] = row
            if progress and sys.stderr.isatty():
                sys.stderr.write(f"\rsweep: {count}/{total} cases" + ("\n" if count == total else ""))
                sys.stderr.flush()
            elif progress and (count == total or count % max(1, total // 10) == 0):
                print(f"sweep: {count}/{total} cases", file=sys.stderr, flush=True)
            if time.monotonic() - last_write > 2.0:
                _write_table(list({**rows, **new}.values()), table)
                last_write = time.monotonic()
    except BaseException:
        # an interrupted client: keep the rows done, drop nothing else, leave no partial file
        _write_table(list({**rows, **new}.values()), table)
        client.close()
        if cluster is not None:
            cluster.close()
        _clean_partials(folder)
        raise
    client.close()
    if cluster is not None:
        cluster.close()
    return new


def _figures(frame, plan, folder: Path) -> None:
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    from .figures import save_figure  # noqa: PLC0415

    if not plan.keys:
        return
    x_key = plan.keys[0]
    others = [k for k in plan.keys[1:]]
    pairs = {"spot.diameter": "pred.objects.0.spot_rms_diameter_mm", "spot.u": None, "spot.v": None,
             "spot.flux": None, "mean.value": "pred.objects.0.on_axis_illuminance_exact",
             "edge.diameter": "pred.objects.0.blur_circle_diameter_mm"}
    ok = frame[~frame["error"].astype(bool)] if "error" in frame else frame
    for column, prediction in pairs.items():
        if column not in ok or x_key not in ok:
            continue
        fig, ax = plt.subplots(figsize=(5.5, 3.8))
        groups = ok.groupby([ok[k].astype(str) for k in others]) if others else [("", ok)]
        for label, group in groups:
            group = group.sort_values(x_key)
            label = ", ".join(f"{k} = {v}" for k, v in zip(others, label if isinstance(label, tuple) else (label,)))
            ax.errorbar(group[x_key], group[column], yerr=group.get(column + ".se"), fmt="o", ms=3, capsize=2,
                        label=label or "measured")
            if prediction and prediction in group:
                ax.plot(group[x_key], group[prediction], "-", lw=1, color=ax.lines[-1].get_color() if ax.lines
                        else None)
        ax.set(xlabel=x_key, ylabel=column, title=f"{plan.name}: {column}" + (" (lines: predicted)" if prediction
                                                                              and prediction in ok else ""))
        if others:
            ax.legend(fontsize=7)
        save_figure(fig, folder / "figures", column.replace(".", "_"))
