"""
The EMVA 1288 measurement run
=============================

:func:`run` renders a scene's uniform light through its camera and sensor (:func:`imageform.scene.render.render`),
simulates the photon-transfer series of :mod:`imageform.sensor.emva1288` at that irradiance, analyses it and
writes the standard's report into one folder: ``EMVA1288descriptor.txt``, the series' images, ``report.json``,
``report.md`` and the photon-transfer figures. The folder is staged and committed whole: a failed run leaves
none of it.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

from .._atomic import default_folder_mode, write_text_atomic
from .._version import __version__
from ..figures.sensor import photon_transfer_figures
from ..jsonio import write_json_atomic
from ..outputs import Output, check_outputs
from ..scene.memory import MEMORY_FRACTION, available_memory
from ..scene.render import render
from ..sensor.emva1288 import (
    DESCRIPTOR,
    SERIES_BYTES_PER_PIXEL,
    analyse,
    check_measurable,
    configured,
    series_disk,
    series_images,
    series_memory,
    write_series,
)
from ..sensor.model import photons_per_pixel

__all__ = ["run", "report_markdown", "GENERATOR"]

GENERATOR = "imageform emva1288"
_ENTRIES = (DESCRIPTOR, "report.json", "report.md", "images", "figures")


def _folder_is_ours(folder: Path) -> bool:
    """A folder an earlier ``imageform emva1288`` wrote: its report.json names the generator (or, from earlier
    versions, the descriptor beside the measured values)."""
    try:
        report = json.loads((folder / "report.json").read_text())
    except (OSError, ValueError):
        return False
    return isinstance(report, dict) and (report.get("generator") == GENERATOR
                                         or (report.get("descriptor") == DESCRIPTOR and "measured" in report))


def _check_planned_outputs(folder: Path, steps: int, scene_path, force: bool) -> None:
    """Every file the run writes or replaces goes through :func:`imageform.outputs.check_outputs` before any
    work: the descriptor, reports and figures, the first image (the images' names are unique by construction
    and end in .tif, so the rest cannot meet each other or the scene), and each file now in ``images/`` and
    ``figures/`` of a folder an earlier run did not write (they are replaced with the folder's entries)."""
    ours = _folder_is_ours(folder)

    def test(_path):
        return ours

    names = [DESCRIPTOR, "report.json", "report.md", "images/step000_bright_00.tif"]
    names += [f"figures/{stem}.{ext}" for stem in ("photon_transfer", "snr", "linearity") for ext in ("png", "pdf")]
    check_outputs([Output(folder / n, "output", test) for n in names], [scene_path], force=force)
    if ours:
        return
    for sub in ("images", "figures"):
        if (folder / sub).is_dir():
            for path in sorted((folder / sub).rglob("*")):
                if not path.is_dir():
                    check_outputs([Output(path, "output", test)], [scene_path], force=force)


def _check_resources(folder: Path, shape, steps: int) -> None:
    need, have = series_memory(shape), available_memory()
    if need > MEMORY_FRACTION * have:
        raise ValueError(f"camera.film.pixels = {list(shape[::-1])} is too large for the EMVA 1288 series: it needs "
                         f"about {need / 1e9:.3g} GB of memory ({SERIES_BYTES_PER_PIXEL} B per pixel) and "
                         f"{MEMORY_FRACTION:.0%} of the {have / 1e9:.3g} GB available is "
                         f"{MEMORY_FRACTION * have / 1e9:.3g} GB: use fewer pixels")
    existing = folder
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    disk, free = series_disk(shape, steps), shutil.disk_usage(existing).free
    if disk > free:
        raise ValueError(f"output = {str(folder)!r}: the series writes about {disk / 1e9:.3g} GB "
                         f"({series_images(steps)} images of {shape[1]} x {shape[0]} pixels) and the disk has "
                         f"{free / 1e9:.3g} GB free: use fewer pixels or steps, or another folder")


def _commit(staged: Path, folder: Path) -> None:
    """Put the staged run in place of the folder's entries of the same names, all or none: each old entry is
    moved aside first (report.json first, so a half-moved folder never looks like a finished run) and restored if
    a rename fails; the new report.json goes in last."""
    if not folder.exists():
        os.rename(staged, folder)
        return
    order = sorted(os.listdir(staged), key=lambda name: (name == "report.json", name))
    aside = Path(tempfile.mkdtemp(prefix=f".{folder.name}.previous-", dir=folder.parent))
    moved, placed = [], []
    try:
        for name in sorted(order, key=lambda name: name != "report.json"):
            if os.path.lexists(folder / name):
                os.rename(folder / name, aside / name)
                moved.append(name)
        for name in order:
            os.rename(staged / name, folder / name)
            placed.append(name)
    except BaseException:
        for name in placed:
            os.rename(folder / name, staged / name)
        for name in moved:
            os.rename(aside / name, folder / name)
        shutil.rmtree(aside, ignore_errors=True)
        raise
    shutil.rmtree(aside, ignore_errors=True)
    shutil.rmtree(staged, ignore_errors=True)


def run(scene, folder, steps: int = 50, seed: int | None = None, spp: int | None = None, progress=print,
        force: bool = False, scene_path=None) -> dict:
    """Render ``scene`` once, write the EMVA 1288 series and the report under ``folder`` as a unit; returns the
    report. Every check (sensor, steps, output paths against each other and ``scene_path``, memory, disk) comes
    before the render; ``force`` replaces files in ``folder`` that imageform did not write."""
    if scene.sensor is None:
        raise ValueError("the scene has no [sensor] table: the EMVA 1288 series needs a sensor")
    check_measurable(scene.sensor)
    if isinstance(steps, bool) or not isinstance(steps, int) or not 50 <= steps <= 1000:
        raise ValueError(f"steps = {steps!r} is out of range: must be an integer in [50, 1000] (EMVA 1288: at "
                         "least 50)")
    folder = Path(folder)
    model = scene.camera.model
    shape = (int(model.film.pixels[1]), int(model.film.pixels[0]))
    if folder.exists() and not folder.is_dir():
        raise ValueError(f"output = {str(folder)!r} is not a folder: the EMVA 1288 output is a folder")
    _check_planned_outputs(folder, steps, scene_path, force)
    _check_resources(folder, shape, steps)
    start = time.perf_counter()
    image = render(dataclasses.replace(scene, sensor=None), spp, seed, progress=False)
    level = float(np.mean(image.channel("Y"), dtype=np.float64))
    del image                                   # the series needs only the level: free the render's memory
    sensor = scene.sensor
    rate = float(np.asarray(_photons_per_second(level, scene.render.quantity, model.film.pixel_area, sensor)))
    if progress:
        progress(f"film: {level:.6g} {scene.units} mean; {rate:.6g} photons per pixel per second; "
                 f"{steps} steps")
    folder.parent.mkdir(parents=True, exist_ok=True)
    staged = Path(tempfile.mkdtemp(prefix=f".{folder.name}.partial-", dir=folder.parent))
    try:
        os.chmod(staged, default_folder_mode())          # the mode a folder made by mkdir gets, not mkdtemp's 0700
        data, files = write_series(staged, rate, shape, sensor, steps,
                                   seed if seed is not None else scene.render.seed)
        results = analyse(data)
        figures = photon_transfer_figures(data, results, staged / "figures")
        figures = [str(Path(p).relative_to(staged)) for p in figures]
        report = {"generator": GENERATOR, "version": __version__, "seconds": round(time.perf_counter() - start, 2),
                  "scene": scene.name, "film_level": level, "units": scene.units,
                  "photons_per_pixel_per_second": rate, "steps": steps, "pixels": list(shape[::-1]),
                  "sensor": sensor.table(), "measured": results.table(), "configured": configured(sensor),
                  "fit_ranges": results.fit_ranges, "saturation_step": results.saturation_step,
                  "series": {"exposure_ns": (data.exposure_s * 1e9).tolist(), "photons": data.photons.tolist(),
                             "mean": data.mean.tolist(), "variance": data.variance.tolist(),
                             "mean_dark": data.mean_dark.tolist(), "variance_dark": data.variance_dark.tolist()},
                  "figures": figures, "descriptor": DESCRIPTOR,
                  "files": sorted([*files, *figures, "report.md", "report.json"])}
        write_text_atomic(staged / "report.md", report_markdown(report))
        write_json_atomic(staged / "report.json", report)
        _commit(staged, folder)
    except BaseException:
        shutil.rmtree(staged, ignore_errors=True)
        raise
    return report


def _photons_per_second(level, quantity, pixel_area, sensor):
    """Mean photons per pixel per second of a film value: :func:`photons_per_pixel` over the exposure time."""
    return photons_per_pixel(level, quantity, pixel_area, sensor) / sensor.exposure_time


def report_markdown(report: dict) -> str:
    """``report.md``: the results by section of the standard, from :data:`QUANTITIES`, invalid ones with their
    reason, beside the configured values."""
    measured, conf = report["measured"], report["configured"]
    shape = report["pixels"]
    text = [f"# EMVA 1288 photon transfer of {report['scene']}", "",
            f"imageform {report['version']}; {report['steps']} steps, {shape[0]} x {shape[1]} pixels, film "
            f"{report['film_level']:.6g} {report['units']} ({report['photons_per_pixel_per_second']:.6g} photons "
            f"per pixel per second). Descriptor: `{DESCRIPTOR}` (EMVA 1288 reference implementation format).", "",
            "Fit ranges (steps, inclusive): " + "; ".join(f"{k} {v[0]}-{v[1]}" for k, v in
                                                          report["fit_ranges"].items())
            + f"; saturation at step {report['saturation_step']}.", ""]
    section = None
    for name, row in measured.items():
        if row["section"] != section:
            section = row["section"]
            text += ["", f"## {section}", "", "| quantity | symbol | measured | configured | unit | note |",
                     "|---|---|---|---|---|---|"]
        value = row["value"]
        shown = f"{value:.6g}" if isinstance(value, float) and math.isfinite(value) else str(value)
        c = conf.get(name)
        note = "" if row["valid"] else f"invalid: {row['reason']}"
        text.append(f"| {name} | {row['symbol']} | {shown} | {'' if c is None else f'{c:.6g}'} | {row['unit']} | "
                    f"{note} |")
    text += ["", *[f"![{Path(p).stem}]({p})" for p in report["figures"] if p.endswith(".png")], ""]
    return "\n".join(text)
