"""Run a sweep: check everything, resume what is done, render the rest on Dask, write the table and figures.

Order of work (nothing is rendered before every check passed):

1. the sweep file and every case (:func:`~imageform.sweeps.plan.load_sweep`; at most ``MAX_CASES``);
2. ``workers`` against this machine's cores and memory, or the ``scheduler``'s answer within a bounded time;
3. the output folder and every output path (:func:`~imageform.sweeps.store.check_sweep_folder`);
4. rows of an earlier sweep file are moved to ``DIR/previous``; the cases whose files verify are kept;
5. the other cases render as Dask tasks; the table and manifest are rewritten atomically as rows arrive.

Steps 4 and 5 hold the folder's lock (:func:`~imageform.sweeps.store.lock_sweep_folder`): a second run into the
same folder meanwhile is refused in one line, and the folder is checked again under the lock.
"""

from __future__ import annotations

import os
import time
import warnings
from pathlib import Path

from ..progress import progress as progress_bar
from ..scene.memory import MEMORY_FRACTION, available_memory, memory_estimate
from ..variants import channel_kind, select_variant
from .case import run_case
from .figures import write_figures
from .plan import Sweep, SweepError, load_sweep
from .store import (
    PREVIOUS,
    TABLE,
    check_sweep_folder,
    clean_partials,
    file_sizes,
    lock_sweep_folder,
    read_manifest,
    read_table,
    retire_rows,
    verified_rows,
    write_state,
)

__all__ = ["sweep", "usable_cores", "worker_limit", "check_workers", "WORKER_MEMORY", "SweepWarning"]

WORKER_MEMORY = 100e6
"""Bytes per local worker beyond its render's :func:`~imageform.scene.memory.memory_estimate` (its share of the
worker program and its nanny). Measured on Linux x86-64 (LLVM mono variant, a 24 x 24 film): 0.20 GB resident
per worker process at its peak, which the render estimate's 0.25 GB base already covers, and 0.29 GB for the
sweep's own process."""


class SweepWarning(UserWarning):
    """Something the user should know about a sweep that ran (rows of an earlier sweep file moved aside)."""


def usable_cores() -> int:
    """The cores this process may run on (its CPU affinity, else the machine's count)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def worker_limit(plan: Sweep, kind: str) -> tuple[int, str]:
    """The most local workers this machine can run for ``plan``, and why (cores, memory)."""
    cores = usable_cores()
    per_worker = WORKER_MEMORY + memory_estimate(plan.max_pixels, kind)
    usable = MEMORY_FRACTION * available_memory()
    by_memory = int(usable // per_worker)
    why = (f"{cores} cores, and {usable / 1e9:.3g} GB of memory usable here ({MEMORY_FRACTION:.0%} of the "
           f"available) at about {per_worker / 1e9:.2g} GB per worker for films of up to {plan.max_pixels} pixels")
    return min(cores, by_memory), why


def check_workers(workers, scheduler, plan: Sweep, kind: str) -> int | None:
    """The number of local workers to start (``None`` with a scheduler); one-line :class:`SweepError` for a
    number this machine cannot run."""
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise SweepError(f"workers = {workers!r} is out of range: must be an integer >= 1")
    if scheduler is not None:
        if not isinstance(scheduler, str) or not scheduler.strip():
            raise SweepError(f"scheduler = {scheduler!r} is invalid: give an address such as tcp://host:8786")
        if workers is not None:
            raise SweepError(f"workers = {workers} is not used with scheduler = {scheduler!r}: the cluster's own "
                             "workers render the cases (give one of the two)")
        return None
    limit, why = worker_limit(plan, kind)
    if limit < 1:
        raise SweepError(f"the sweep cannot run here: not one worker fits ({why})")
    if workers is None:
        return limit
    if workers > limit:
        raise SweepError(f"workers = {workers} is out of range: at most {limit} here ({why})")
    return workers


def sweep(source, output=None, *, workers: int | None = None, scheduler: str | None = None, variant: str = "auto",
          progress=True, force: bool = False, figures: bool = True):
    """Run a sweep; returns the results as a pandas DataFrame (one row per case of this sweep).

    Parameters
    ----------
    source : str, Path or dict
        The sweep file or a dict with the same keys.
    output : str or Path, optional
        Folder (default ``renders/sweeps/<sweep name>``).
    workers : int, optional
        Worker processes of the embedded cluster (default, and at most: one per core, as many as the memory
        holds).
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``); then no cluster is started.
    force : bool
        Write into a non-empty folder that holds no sweep, replacing files of the sweep's names.

    Returns
    -------
    pandas.DataFrame
        ``attrs``: ``folder``, ``errors`` (cases that failed), ``previous`` (rows of an earlier sweep file
        moved to ``DIR/previous`` by this run).
    """
    plan = load_sweep(source)
    kind = "mono" if variant == "auto" else channel_kind(variant)
    n_workers = check_workers(workers, scheduler, plan, kind)
    folder = Path(output) if output else Path("renders") / "sweeps" / plan.name
    check_sweep_folder(folder, plan, force)
    if scheduler is not None:
        from .cluster import probe_scheduler  # lazy: Dask (distributed: 1.1 s), only where a sweep runs on it

        probe_scheduler(scheduler)
    with lock_sweep_folder(folder):     # one run at a time writes the folder; checked again under the lock
        return _sweep_locked(plan, folder, check_sweep_folder(folder, plan, force), kind, variant, n_workers,
                             scheduler, progress, force, figures)


def _sweep_locked(plan, folder, ours, kind, variant, n_workers, scheduler, progress, force, figures):
    """:func:`sweep` from step 4 on, with the folder locked (``ours``: it holds an earlier imageform sweep)."""
    import pandas as pd

    (folder / "cases").mkdir(parents=True, exist_ok=True)
    clean_partials(folder)
    current = {cid for cid, _ in plan.resolved}
    manifest = read_manifest(folder) if ours else None
    old_rows = read_table(folder / TABLE) if ours else []
    moved = retire_rows(folder, old_rows, current) if ours else []
    rows = verified_rows(folder, old_rows, manifest, current)
    sizes = {case: file_sizes(folder, case) for case in rows}
    write_state(folder, plan, rows, sizes)          # from here on the folder is this sweep's, and says so
    if moved:
        warnings.warn(f"{len(moved)} rows of cases that are no longer this sweep's (the sweep file, or a file its "
                      f"cases read such as a mesh or a Mitsuba scene, changed) were moved from {folder / TABLE} to "
                      f"{folder / PREVIOUS / TABLE} (with their case files): {TABLE} holds this sweep's cases "
                      "only", SweepWarning, stacklevel=2)
    todo = [(cid, raw, case) for (cid, raw), case in zip(plan.resolved, plan.cases, strict=True) if cid not in rows]
    if todo:
        chosen = select_variant(kind, variant)
        # in a sweep's own folder the case files are the sweep's: an incomplete one is replaced
        _run_on_dask(plan, todo, folder, chosen, n_workers, scheduler, progress, rows, sizes, force or ours)
    write_state(folder, plan, rows, sizes)
    frame = pd.DataFrame(sorted(rows.values(), key=lambda r: r["case"]))
    if figures and len(frame):
        write_figures(frame, plan, folder)
    errors = frame[frame["error"].astype(bool)] if "error" in frame else frame.iloc[0:0]
    frame.attrs["errors"] = len(errors)
    frame.attrs["folder"] = str(folder)
    frame.attrs["previous"] = len(moved)
    return frame


def _run_on_dask(plan, todo, folder, variant, workers, scheduler, progress, rows, sizes, force):
    """Render ``todo`` on Dask; ``rows`` and ``sizes`` gain each case as it finishes (also on an interrupt)."""
    from distributed import as_completed

    from .cluster import LocalWorkers, VariantPlugin, connect_scheduler, quiet_dask_logs  # lazy: Dask, as above

    threads = None if scheduler else max(1, usable_cores() // workers)
    local = None if scheduler else LocalWorkers(workers)
    client = connect_scheduler(scheduler) if scheduler else local.__enter__()
    try:
        client.register_plugin(VariantPlugin(variant, threads))
        futures = [client.submit(run_case, cid, raw, case, plan.measure, plan.window, str(folder.resolve()),
                                 str(plan.folder), force, key=f"imageform-case-{cid}", pure=False)
                   for cid, raw, case in todo]
        last_write = time.monotonic()
        with progress_bar(len(todo), "sweep:", counter="{done}/{total} cases", quiet=not progress) as bar:
            for future in as_completed(futures):
                row = future.result()
                rows[row["case"]] = row
                if not row["error"]:
                    sizes[row["case"]] = file_sizes(folder, row["case"])
                bar.advance()
                if time.monotonic() - last_write > 2.0:
                    write_state(folder, plan, rows, sizes)
                    last_write = time.monotonic()
    except BaseException as error:
        # an interrupted client: keep the rows done, leave no partial file, say one line (the caller's)
        quiet_dask_logs()
        write_state(folder, plan, rows, sizes)
        if local is not None:
            local.__exit__(type(error), error, None)
        else:
            client.close()
        clean_partials(folder)
        raise
    if local is not None:
        local.__exit__(None, None, None)
    else:
        client.close()
