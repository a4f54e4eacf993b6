"""A sweep file and its cases: loading, counting, expanding and seeding (no Dask, no Mitsuba).

The cases are counted from the lengths of the ``[grid]`` and ``[zip]`` values before
any list is built, so that a sweep beyond :data:`MAX_CASES` is refused at once. Every
case is then resolved (the base scene with the case's keys set) and checked by the
scene loader before anything renders.

Examples
--------
>>> count_cases({"a": [1, 2, 3], "b": {"from": 0.0, "to": 1.0, "steps": 5}}, {"c": [1, 2]})
30
>>> keys, cases = expand({"a": [1, 2]}, {"c": [5, 6], "d": [7, 8]})
>>> keys, cases[1]
(('a', 'c', 'd'), {'a': 1, 'c': 6, 'd': 8})
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Literal

import msgspec
import numpy as np

from ..jsonio import json_text
from ..keys import KeyPathError, set_key
from ..scene.files import absolute_paths, ccm_file, named_files, sensitivity_file
from ..scene.mesh import file_digest
from ..scene.mitsuba_file import content_digest, read_mitsuba_table
from ..scene.schema import RenderSettings, SceneError, load_scene
from ..tables import Table, array, check_value, decode, integer, number, vector

__all__ = ["MEASUREMENTS", "DEFAULT_BATCHES", "MAX_CASES", "BATCHES_RANGE", "SweepError", "Sweep", "load_sweep",
           "count_cases", "expand", "case_seed", "case_id", "input_files", "SweepTable", "RangeTable"]

MEASUREMENTS = ("spot", "mean", "edge")
DEFAULT_BATCHES = 4
BATCHES_RANGE = (2, 64)
"""Batches per case: at least 2 for a standard error, at most 64."""
MAX_CASES = 100_000
"""Cases in one sweep at most. Each case is resolved and checked by the scene loader before any render
(measured: about 0.4 ms and 250 B per case, so 10^5 cases take about 40 s and 25 MB); split a larger study
into several sweeps, or a grid of coarser steps."""


class SweepError(ValueError):
    """A sweep file that cannot run (one line: the key, the case, the loader's message)."""


class RangeTable(Table):
    """A swept key's ``{ from, to, steps }``: ``steps`` values from ``from`` to ``to`` (a linspace)."""

    start: number() = msgspec.field(name="from")
    to: number()
    steps: integer(ge=1, le=MAX_CASES, must=f"an integer in [1, {MAX_CASES}] (the most cases a sweep may have)")


_KEYS_TABLE = Annotated[dict, msgspec.Meta(extra={"must": "a table of dotted keys"})]


class SweepTable(Table):
    """A sweep file: the base scene (a path relative to the sweep file, or a table), what to measure, the keys
    varied (``[grid]``: every combination; ``[zip]``: together) and the batches per case."""

    scene: str | dict
    measure: array(Literal[MEASUREMENTS], min_length=1, must=f"a list of {', '.join(MEASUREMENTS)}") = ("spot",)
    grid: _KEYS_TABLE = {}
    zip: _KEYS_TABLE = {}
    batches: integer(ge=BATCHES_RANGE[0], le=BATCHES_RANGE[1],
                     must=f"an integer in [{BATCHES_RANGE[0]}, {BATCHES_RANGE[1]}] (for the SE)") = DEFAULT_BATCHES
    window: vector(4, "mm", must="[u_min, v_min, u_max, v_max] in mm") | None = None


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
    source: Path | None = None                      # the sweep file (None for a dict)
    scene_file: Path | None = None                  # the base scene file (None for an inline table)
    max_pixels: int = 0                             # the largest film of any case (pixels)


def _length(key, spec, where) -> int:
    """The number of values of one key, checked, without building a range."""
    if isinstance(spec, list):
        if not spec:
            raise SweepError(f"{where}.{key!r} = [] is invalid: give at least one value")
        return len(spec)
    if isinstance(spec, dict):
        if set(spec) != {"from", "to", "steps"}:
            raise SweepError(f"{where}.{key!r} = {spec!r} is invalid: a range needs exactly from, to and steps")
        steps = decode(spec, RangeTable, f"{where}.{key!r}", error=SweepError, quote="'").steps
        return steps
    raise SweepError(f"{where}.{key!r} = {spec!r} is invalid: must be a list of values or {{ from, to, steps }}")


def count_cases(grid: dict, zipped: dict) -> int:
    """The number of cases of ``grid`` crossed with ``zipped``, from the lengths alone (nothing expanded)."""
    grid_lengths = [_length(k, v, "grid") for k, v in grid.items()]
    zip_lengths = {k: _length(k, v, "zip") for k, v in zipped.items()}
    if zip_lengths and len(set(zip_lengths.values())) != 1:
        raise SweepError(f"zip = {zip_lengths} is invalid: keys varied together need equal lengths")
    return math.prod(grid_lengths) * (next(iter(zip_lengths.values())) if zip_lengths else 1)


def _values(key, spec, where) -> list:
    _length(key, spec, where)
    if isinstance(spec, list):
        return list(spec)
    return [float(x) for x in np.linspace(spec["from"], spec["to"], spec["steps"])]


def expand(grid: dict, zipped: dict) -> tuple[tuple, list]:
    """The cases: the cartesian product of ``grid`` crossed with the rows of ``zipped`` (equal lengths).

    Refused before anything is built: more than :data:`MAX_CASES` cases."""
    count = count_cases(grid, zipped)
    if count > MAX_CASES:
        raise SweepError(f"the sweep has {count} cases ([grid] x [zip]), more than the limit of {MAX_CASES}: "
                         "split it into several sweeps or use fewer steps")
    keys = tuple(grid) + tuple(zipped)
    grid_values = [_values(k, v, "grid") for k, v in grid.items()]
    zip_values = [_values(k, v, "zip") for k, v in zipped.items()]
    zip_rows = list(zip(*zip_values, strict=True)) if zip_values else [()]
    cases = []
    for combination in itertools.product(*grid_values) if grid_values else [()]:
        for row in zip_rows:
            cases.append(dict(zip(keys, tuple(combination) + tuple(row), strict=True)))
    return keys, cases



def _digest(scene: dict) -> bytes:
    return hashlib.sha256(json_text(scene, indent=None, sort_keys=True).encode()).digest()


def case_seed(resolved: dict) -> int:
    """A seed from the resolved case (its scene without ``render.seed``): the same case, the same seed."""
    scene = copy.deepcopy(resolved)
    scene.get("render", {}).pop("seed", None)
    return int.from_bytes(_digest(scene)[:4], "big") % (2**31)


def case_id(index: int, resolved: dict, file_digests=()) -> str:
    """The case's name: its index in the sweep and a hash of its whole resolved scene (seed and batches
    included) and of the contents of the files it reads (``file_digests``: the SHA-256 of each mesh file, of a
    colour sensor's CSV and of a ccm json), so that a case whose scene or one of these files changed is a new
    case."""
    digest = _digest(resolved)
    if file_digests:
        digest = hashlib.sha256(digest + "".join(file_digests).encode()).digest()
    return f"{index:05d}-{digest[:4].hex()}"


def load_sweep(source, *, batches: int | None = None) -> Sweep:
    """Load and validate a sweep file (path) or dict; every case passes the scene loader.

    A swept ``render.seed`` or ``render.batches`` is the case's own; otherwise the case's seed is
    :func:`case_seed` and its batches the sweep's ``batches`` (a base scene's seed and batches are
    replaced by these)."""
    sweep_path = None
    if isinstance(source, dict):
        data, folder, name = copy.deepcopy(source), Path.cwd(), "sweep"
    else:
        sweep_path = Path(source)
        if sweep_path.is_dir() or not sweep_path.is_file():
            raise SweepError(f"sweep file {str(sweep_path)!r} "
                             f"{'is a directory' if sweep_path.is_dir() else 'does not exist'}")
        try:
            data = tomllib.loads(sweep_path.read_bytes().decode("utf-8-sig"))
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as error:
            raise SweepError(f"{sweep_path}: not a valid TOML sweep file: {error}") from None
        folder, name = sweep_path.resolve().parent, sweep_path.stem
    plan = decode(data, SweepTable, "", error=SweepError, quote="'", label="sweep key")
    expand_args = (plan.grid, plan.zip)
    count_cases(*expand_args)          # a bad or oversized grid is refused before the base scene is read
    base_ref, scene_file = plan.scene, None
    if isinstance(base_ref, dict):
        base = copy.deepcopy(base_ref)
    else:
        scene_file = (folder / base_ref) if not Path(base_ref).is_absolute() else Path(base_ref)
        base = copy.deepcopy(load_scene(scene_file).raw)
        folder = scene_file.resolve().parent     # image patterns resolve against the base scene's folder
    b = plan.batches if batches is None else check_value(batches, SweepTable, "batches", "", error=SweepError)
    window = plan.window
    if window is not None and not (window[0] < window[2] and window[1] < window[3]):
        raise SweepError(f"window = {data['window']!r} is invalid: must be [u_min, v_min, u_max, v_max] in mm "
                         "(u_min < u_max, v_min < v_max)")
    keys, cases = expand(*expand_args)
    sweep = Sweep(base=base, folder=folder, measure=tuple(plan.measure), keys=keys, cases=cases, batches=b,
                  window=window, name=name, source=sweep_path, scene_file=scene_file)
    digests: dict = {}                       # one hash per [mitsuba] table in this load (files can be large)
    file_hashes: dict = {}                   # one hash per CSV or ccm json file in this load
    for index, case in enumerate(cases):
        text = ", ".join(f"{k} = {v!r}" for k, v in case.items())
        raw = copy.deepcopy(base)
        for key, value in case.items():
            try:
                set_key(raw, key, value)
            except KeyPathError as error:
                raise SweepError(f"case {index} ({text}): {error}") from None
        render = raw.setdefault("render", {})
        if not isinstance(render, dict):
            raise SweepError(f"case {index} ({text}): render is invalid: must be a table")
        if "render.batches" in case:          # a case's own batches: the sweep's range (a standard error)
            try:
                check_value(case["render.batches"], SweepTable, "batches", "render", error=SweepError)
            except SweepError as error:
                raise SweepError(f"case {index} ({text}): {error}") from None
        else:
            spp = render.get("spp", RenderSettings.spp)
            if isinstance(spp, int) and not isinstance(spp, bool) and 1 <= spp < b:
                given = "batches" in data or batches is not None
                fix = (f"give batches = {BATCHES_RANGE[0]} to {spp} in the sweep file, or render.spp >= {b}"
                       if spp >= BATCHES_RANGE[0] else f"give render.spp >= {BATCHES_RANGE[0]} (at least "
                       f"{BATCHES_RANGE[0]} batches make a standard error)")
                raise SweepError(f"case {index} ({text}): render.spp = {spp} is less than the sweep's batches = {b}"
                                 f"{'' if given else ' (its default)'}: each case renders its samples in that many "
                                 f"batches for the standard error; {fix}")
            render["batches"] = b
        identity = _with_file_digests(raw, folder, digests)   # a [mitsuba] file's content is part of the case
        if "render.seed" not in case:
            render.pop("seed", None)
            render["seed"] = case_seed(identity)      # identity shares raw's render table: it has the seed
        try:
            scene = load_scene(absolute := absolute_paths(raw, folder))
        except SceneError as error:
            raise SweepError(f"case {index} ({text}): {error}") from None
        sweep.max_pixels = max(sweep.max_pixels, int(np.prod(scene.raw["camera"]["film"]["pixels"])))
        contents = tuple(o.mesh.digest for o in scene.objects if o.mesh is not None)   # the mesh files
        contents += tuple(_file_digest(p, file_hashes) for p in (sensitivity_file(absolute, None), ccm_file(absolute))
                          if p is not None)                 # a colour sensor's CSV, a ccm json
        sweep.resolved.append((case_id(index, identity, contents), raw))
    return sweep


def _file_digest(path, cache: dict) -> str:
    """The SHA-256 of a file a case reads (``cache``: by path, one hash per file in a load)."""
    key = str(path)
    if key not in cache:
        cache[key] = file_digest(path)
    return cache[key]


def _with_file_digests(raw: dict, folder: Path, cache: dict) -> dict:
    """The case as its identity: with a ``[mitsuba]`` file, the SHA-256 of that file and of every file it
    references is added (``mitsuba.sha256``), so that a changed XML file makes a new case id and seed.
    ``cache`` holds the digests of the tables already hashed (key: the table as JSON)."""
    table = raw.get("mitsuba")
    if not isinstance(table, dict) or not isinstance(table.get("file"), str):
        return raw

    key = json_text(table, indent=None, sort_keys=True)
    if key not in cache:
        try:
            cache[key] = content_digest(read_mitsuba_table(table, folder))
        except SceneError:
            return raw                            # load_scene names the error
    return {**raw, "mitsuba": {**table, "sha256": cache[key]}}



def input_files(plan: Sweep) -> list[Path]:
    """Every file the sweep reads: the sweep file, the base scene, prescriptions, image patterns, meshes, the
    [mitsuba] files, colour sensors' CSV files and ccm json files."""
    files = [p for p in (plan.source, plan.scene_file) if p is not None]
    read = set()                             # [mitsuba] tables already parsed
    for _, raw in plan.resolved:
        scene = absolute_paths(raw, plan.folder)
        files += named_files(scene)
        table = scene.get("mitsuba")
        if isinstance(table, dict) and isinstance(table.get("file"), str) and \
                json_text(table, indent=None, sort_keys=True) not in read:
            read.add(json_text(table, indent=None, sort_keys=True))
            spec = read_mitsuba_table(table, plan.folder)
            files += [spec.path, *spec.referenced]
    return list(dict.fromkeys(files))
