"""One sweep case on a worker: render it to its EXR and sidecar, measure it, return its table row.

Runs inside a Dask worker process (no Dask import here): the row records an error inside the
render or the measurement instead of raising it, so the sweep goes on.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from .. import measure
from ..jsonio import json_text
from ..scene.files import absolute_paths
from ..scene.output import render_to_files, sidecar_path
from ..scene.schema import load_scene

__all__ = ["run_case", "case_paths", "flatten", "column_value"]


def case_paths(folder, case: str) -> tuple[Path, Path]:
    """The EXR and sidecar of case ``case`` in the sweep folder ``folder``."""
    exr = Path(folder) / "cases" / f"case-{case}.exr"
    return exr, sidecar_path(exr)


def column_value(value):
    """A swept value as its table cell: numbers as floats, booleans and strings as they are, lists and tables
    as their JSON text (``"[16, 16]"``), so that every column of the Parquet table has one type."""
    if isinstance(value, bool) or isinstance(value, str) or value is None:
        return value
    if isinstance(value, (int, float)):
        return float(value)
    return json_text(value, indent=None).rstrip("\n")


def flatten(prefix, value, out):
    """``value`` (nested tables and lists) as dotted columns under ``prefix`` in ``out``."""
    if isinstance(value, dict):
        for k, v in value.items():
            flatten(f"{prefix}.{k}", v, out)
    elif isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
        for i, v in enumerate(value):
            flatten(f"{prefix}.{i}", v, out)
    elif isinstance(value, list):
        out[prefix] = json_text(value, indent=None).rstrip("\n")
    elif isinstance(value, (bool, int, float)) or value is None:
        out[prefix] = None if value is None else (float(value) if not isinstance(value, bool) else value)
    else:
        out[prefix] = str(value)


def _measure(name, batches, u, v, window, scene):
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


def run_case(case_id: str, raw: dict, params: dict, measure: tuple, window, folder: str, base_folder: str,
             force: bool = False) -> dict:
    """Render one case to ``folder/cases`` (EXR and sidecar) and measure it; returns its row. Runs on a worker.
    An error inside the render or the measurement is recorded in the row, not raised."""
    start = time.perf_counter()
    exr, _ = case_paths(folder, case_id)
    row = {"case": case_id, **{k: column_value(v) for k, v in params.items()}, "exr": str(exr), "error": ""}
    try:
        scene = load_scene(absolute_paths(raw, Path(base_folder)), name=f"case-{case_id}")
        _, _, image, sidecar = render_to_files(scene, exr, force=force, progress=False, keep_batches=True,
                                               preview=True)
        flat = {}
        flatten("pred", sidecar["predictions"], flat)
        row.update(flat)
        batches = [b if b.ndim == 2 else b[..., -1] for b in image.info["batches"]]
        for name in measure:
            row.update(_measure(name, batches, image.u, image.v, window, raw))
    except Exception as error:  # noqa: BLE001 - recorded in the row: the sweep goes on
        row["error"] = f"{type(error).__name__}: {str(error).splitlines()[0] if str(error) else ''}"
    row["seconds"] = time.perf_counter() - start
    return row
