"""
Parameter sweeps on Dask
========================

``imageform sweep FILE`` renders every case of a grid of scene parameters as a
Dask task, on embedded local workers (a scheduler in this process and a
``dask worker`` program in a session of its own: one worker process per core at
most, as many as the memory holds, one thread each, the Mitsuba variant set once
per worker by a worker plugin) or on any running Dask cluster (``--scheduler
ADDRESS``, which must answer within 20 s), and gathers one row per case into
``DIR/results.parquet``.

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
seed is a hash of its resolved scene (seed aside; a swept ``render.seed`` or
``render.batches`` is the case's own), so its EXR is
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

Resumable: a case whose row, EXR and sidecar verify against the folder's
manifest (``DIR/sweep.json``) is not rendered again; EXRs and sidecars are written
atomically, the table and manifest are rewritten atomically from the rows done,
so an interrupted sweep loses at most the cases in flight. The table holds
exactly the current sweep file's cases: rows of an earlier sweep file run into
the same folder are moved to ``DIR/previous`` (and the user is told).

Modules: :mod:`~imageform.sweeps.plan` (the sweep file and its cases; no Dask),
:mod:`~imageform.sweeps.case` (one case on a worker), :mod:`~imageform.sweeps.store`
(the folder: manifest, table, verification), :mod:`~imageform.sweeps.figures`,
:mod:`~imageform.sweeps.run` (:func:`sweep`) and :mod:`~imageform.sweeps.cluster`
(the only one that imports Dask: the scheduler handshake and the local workers).

References
----------
Dask distributed documentation (``Client``, ``LocalCluster``, worker plugins, ``dask worker``);
Student's t for the batch standard errors: see :mod:`imageform.measure`.
"""

from __future__ import annotations

from .case import run_case
from .plan import (
    DEFAULT_BATCHES,
    MAX_CASES,
    MEASUREMENTS,
    Sweep,
    SweepError,
    case_id,
    case_seed,
    count_cases,
    expand,
    load_sweep,
)
from .run import SweepWarning, sweep

__all__ = ["MEASUREMENTS", "Sweep", "SweepError", "SweepWarning", "load_sweep", "count_cases", "expand",
           "case_seed", "case_id", "run_case", "sweep", "VariantPlugin", "DEFAULT_BATCHES",
           "MAX_CASES"]


def __getattr__(name):
    """``VariantPlugin`` is imported with Dask, on first use (the rest of the package imports without Dask)."""
    if name == "VariantPlugin":
        from .cluster import VariantPlugin  # lazy: Dask (distributed: 1.1 s), the package imports without it

        return VariantPlugin
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
