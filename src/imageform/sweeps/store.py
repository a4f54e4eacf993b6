"""A sweep's folder: its manifest, its table, the cases done, and the rows of earlier sweep files.

A sweep folder ``DIR`` holds::

    DIR/sweep.json              the manifest: this is an imageform sweep's folder; the cases done, with the
                                byte sizes of their EXR and sidecar
    DIR/results.parquet         one row per case of the current sweep file, exactly
    DIR/cases/case-ID.exr       each case's render, and its sidecar case-ID.json
    DIR/figures/                one figure per measurement
    DIR/previous/               rows and case files of earlier sweep files run into this folder
    DIR/.sweep.lock             held by the run writing into the folder (:func:`lock_sweep_folder`)

A folder is recognised as a sweep's by its manifest alone (a ``results.parquet`` or a ``cases/`` folder
may be anyone's). A case counts as done when its row has no error, and its EXR and sidecar exist with
the sizes the manifest recorded when the case finished (a truncated EXR or a deleted sidecar is
rendered again).
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import time
from pathlib import Path

from .._atomic import atomic_path
from .._version import __version__
from ..jsonio import write_json_atomic
from ..outputs import Output, OutputError, check_outputs
from .case import case_paths
from .plan import Sweep, SweepError, input_files

__all__ = ["MANIFEST", "TABLE", "PREVIOUS", "MANIFEST_FORMAT", "FIGURE_NAMES", "read_manifest",
           "check_sweep_folder", "write_state", "read_table", "write_table", "verified_rows", "retire_rows",
           "file_sizes", "clean_partials", "LOCK", "lock_sweep_folder"]

MANIFEST = "sweep.json"
TABLE = "results.parquet"
LOCK = ".sweep.lock"
PREVIOUS = "previous"
MANIFEST_FORMAT = "imageform sweep"
FIGURE_NAMES = ("spot_diameter", "spot_u", "spot_v", "spot_flux", "mean_value", "edge_diameter")
"""The figures a sweep may write into ``DIR/figures`` (as .png and .pdf): one per measurement column."""


def read_manifest(folder: Path) -> dict | None:
    """The manifest of the sweep folder ``folder``, or ``None`` when there is none (or not an imageform one)."""
    try:
        data = json.loads((Path(folder) / MANIFEST).read_text())
    except (OSError, ValueError, UnicodeDecodeError):
        return None
    if not isinstance(data, dict) or data.get("format") != MANIFEST_FORMAT or not isinstance(data.get("done"), dict):
        return None
    return data


@contextlib.contextmanager
def lock_sweep_folder(folder):
    """Hold the sweep folder ``folder`` for one run (created if new): an exclusive ``flock`` on ``DIR/.sweep.lock``,
    which holds the run's pid. Another run into the folder while one holds it is refused in one line naming the
    folder and the holder's pid (:class:`SweepError`): two sweeps writing one table would lose one's rows. The
    kernel drops the lock when its process ends, however it ends, so a lock file left behind blocks no one."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    handle = open(folder / LOCK, "a+", encoding="utf-8")      # held open for the run
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = ""
        for _ in range(20):                   # the holder writes its pid just after it takes the lock
            handle.seek(0)
            holder = handle.read().strip()
            if holder:
                break
            time.sleep(0.05)
        handle.close()
        raise SweepError(f"output = {str(folder)!r} is in use by another sweep (pid {holder or 'unknown'}): wait "
                         "for it to end, or give another folder") from None
    except OSError as error:                  # a file system without locks (some network mounts)
        handle.close()
        raise SweepError(f"output = {str(folder)!r} cannot be locked for the run ({error.strerror}): a second "
                         "sweep into it could not be refused and would lose rows; give a folder on a local disk") \
            from None
    try:
        handle.seek(0)
        handle.truncate()
        handle.write(f"{os.getpid()}\n")
        handle.flush()
        yield folder
    finally:
        handle.close()                        # releases the lock


def check_sweep_folder(folder: Path, plan: Sweep, force: bool) -> bool:
    """Refuse an output folder before any work; returns whether it holds an earlier imageform sweep.

    Refused (one line, naming the folder): a file where the folder goes; a non-empty folder without a sweep
    manifest, unless ``force``; and every output file :func:`imageform.outputs.check_outputs` refuses (an
    input of the sweep, a directory or special file in its place, an unwritable folder)."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise SweepError(f"output = {str(folder)!r} is not a directory")
    ours = read_manifest(folder) is not None
    if folder.is_dir() and not ours and not force and any(p.name != LOCK for p in folder.iterdir()):
        raise SweepError(f"output = {str(folder)!r} is a non-empty folder without an imageform sweep manifest "
                         f"({MANIFEST}): not used (use --force to write into it, or an empty or new folder)")

    def written_by_us(path: Path) -> bool:
        return ours

    outputs = [Output(folder / TABLE, "output", written_by_us), Output(folder / MANIFEST, "output", written_by_us),
               Output(folder / PREVIOUS / TABLE, "output", written_by_us)]
    outputs += [Output(folder / "figures" / f"{name}.{ext}", "output", written_by_us)
                for name in FIGURE_NAMES for ext in ("png", "pdf")]
    try:
        check_outputs(outputs, input_files(plan), force=force)
        check_outputs([Output(folder / "cases" / ".probe.exr", "output")], force=force)
    except OutputError as error:
        raise SweepError(str(error)) from None
    return ours


def file_sizes(folder: Path, case: str) -> dict | None:
    """The byte sizes of a case's EXR and sidecar, or ``None`` when one is missing."""
    exr, side = case_paths(folder, case)
    try:
        return {"exr_bytes": exr.stat().st_size, "sidecar_bytes": side.stat().st_size}
    except OSError:
        return None


def verified_rows(folder: Path, rows: list, manifest: dict | None, current: set) -> dict:
    """The rows of ``current`` cases that are done (see the module docstring), by case."""
    done = {}
    recorded = (manifest or {}).get("done", {})
    for row in rows:
        case = row.get("case")
        if case not in current or row.get("error") or not isinstance(recorded.get(case), dict):
            continue
        sizes = file_sizes(folder, case)
        if sizes is not None and all(sizes[k] == recorded[case].get(k) for k in sizes):
            done[case] = dict(row, exr=str(case_paths(folder, case)[0].resolve()))   # the folder may have moved
    return done


def retire_rows(folder: Path, rows: list, current: set) -> list:
    """Move the rows of cases that are not in the current sweep (an earlier sweep file's), and their case
    files, to ``DIR/previous``; returns the rows moved."""
    stale = [r for r in rows if r.get("case") and r["case"] not in current]
    if not stale:
        return []
    target = folder / PREVIOUS
    (target / "cases").mkdir(parents=True, exist_ok=True)
    for row in stale:
        for path in case_paths(folder, row["case"]):
            if path.is_file():
                os.replace(path, target / "cases" / path.name)
        row["exr"] = str((target / "cases" / f"case-{row['case']}.exr").resolve())
    kept = {r["case"]: r for r in read_table(target / TABLE) if r.get("case")}
    kept.update({r["case"]: r for r in stale})
    write_table(list(kept.values()), target / TABLE)
    return stale


def read_table(path: Path) -> list:
    """The rows of a sweep table (``[]`` when missing or unreadable: it is rebuilt from the cases)."""
    if not Path(path).is_file():
        return []
    import pyarrow.parquet as pq

    try:
        return pq.read_table(path).to_pylist()
    except Exception:  # noqa: BLE001 - an unreadable table is rebuilt from the cases
        return []


def write_table(rows: list, path: Path) -> None:
    """Write the rows (sorted by case) as a Parquet table, atomically."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    rows = sorted(rows, key=lambda r: r["case"])
    columns = list(dict.fromkeys(k for r in rows for k in r)) or ["case"]
    table = pa.Table.from_pylist([{c: r.get(c) for c in columns} for r in rows])
    with atomic_path(path, suffix=".partial.parquet") as tmp:
        pq.write_table(table, tmp)


def write_state(folder: Path, plan: Sweep, rows: dict, sizes: dict) -> None:
    """Write the table of the rows done and the manifest that records them (the manifest last: a case is done
    only once both name it)."""
    write_table(list(rows.values()), folder / TABLE)
    write_json_atomic(folder / MANIFEST, {
        "format": MANIFEST_FORMAT, "version": __version__, "sweep": plan.name,
        "source": str(plan.source.resolve()) if plan.source else None, "cases": len(plan.resolved),
        "done": {case: sizes[case] for case in sorted(rows) if sizes.get(case)}})


def clean_partials(folder: Path) -> None:
    """Remove temporary files a killed worker or an interrupted run left (their names start with a dot)."""
    for path in list(folder.glob(".*.partial*")) + list((folder / "cases").glob(".*.partial*")):
        try:
            path.unlink()
        except OSError:
            pass
