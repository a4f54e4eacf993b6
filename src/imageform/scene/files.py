"""
The files a raw scene names
===========================

A scene table names input files (a lens prescription, image patterns, meshes, a ``[mitsuba]`` file, a colour
sensor's CSV, an ``isp.ccm`` json); :func:`imageform.inputs.input_path` places each relative to the scene file's
folder. Work that loads a scene elsewhere (sweep workers, autofocus's trial scenes) first makes them absolute.
"""

from __future__ import annotations

import copy
from pathlib import Path

from ..inputs import input_path
from ..isp.settings import AUTO
from ..sensor import spectral_sensitivity_file

__all__ = ["absolute_paths", "sensitivity_file", "ccm_file", "named_files"]

def absolute_paths(raw: dict, folder: Path) -> dict:
    """Every file path of a raw scene made absolute against ``folder`` (sweep workers and autofocus load it
    elsewhere), by the
    scene loader's rule (:func:`imageform.inputs.input_path`): the lens prescription, image patterns, mesh
    files, the ``[mitsuba]`` file, a colour sensor's ``sensor.spectral_sensitivity`` CSV (a colour-science camera
    name stays a name: :func:`imageform.sensor.spectral_sensitivity_file`) and an ``isp.ccm`` json file."""
    def absolute(value):                      # an absolute path stays as it is
        return value if Path(value).is_absolute() else str(input_path(value, folder).resolve())

    out = copy.deepcopy(raw)
    camera = out.get("camera")
    if isinstance(camera, dict) and isinstance(camera.get("prescription"), str) and camera["prescription"]:
        camera["prescription"] = absolute(camera["prescription"])
    for obj in out.get("objects", []):
        pattern = obj.get("pattern") if isinstance(obj, dict) else None
        if isinstance(pattern, dict) and pattern.get("type") == "image" and isinstance(pattern.get("path"), str):
            pattern["path"] = absolute(pattern["path"])
        if isinstance(obj, dict) and obj.get("type") == "mesh" and isinstance(obj.get("path"), str):
            obj["path"] = absolute(obj["path"])                    # mesh files
    table = out.get("mitsuba")
    if isinstance(table, dict) and isinstance(table.get("file"), str):
        table["file"] = absolute(table["file"])
    if sensitivity_file(out, folder) is not None:
        out["sensor"]["spectral_sensitivity"] = absolute(out["sensor"]["spectral_sensitivity"])
    ccm = ccm_file(out)
    if ccm is not None:
        out["isp"]["ccm"] = absolute(ccm)
    return out


def sensitivity_file(raw: dict, folder) -> Path | None:
    """The colour sensor's CSV a raw scene names (None: none, or a camera of colour-science)."""
    sensor = raw.get("sensor")
    value = sensor.get("spectral_sensitivity") if isinstance(sensor, dict) else None
    if not isinstance(value, str) or not value:
        return None                                  # none, or refused by the scene loader
    return spectral_sensitivity_file(value, folder)


def ccm_file(raw: dict) -> str | None:
    """The ``isp.ccm`` json path a raw scene names as given (None: "auto", a matrix, or no ``[isp]``)."""
    isp = raw.get("isp")
    value = isp.get("ccm") if isinstance(isp, dict) else None
    if not isinstance(value, str) or not value:
        return None
    return None if value == AUTO else value


def named_files(scene: dict) -> list[Path]:
    """The files an absolute raw scene (:func:`absolute_paths`) names itself (not those of its [mitsuba]
    file): prescription, image patterns, meshes, the colour sensor's CSV, the ccm json."""
    files = []
    camera = scene.get("camera", {})
    if isinstance(camera, dict) and isinstance(camera.get("prescription"), str) and camera["prescription"]:
        files.append(Path(camera["prescription"]))
    for obj in scene.get("objects", []):
        pattern = obj.get("pattern") if isinstance(obj, dict) else None
        if isinstance(pattern, dict) and pattern.get("type") == "image":
            files.append(Path(pattern["path"]))
        if isinstance(obj, dict) and obj.get("type") == "mesh":
            files.append(Path(obj["path"]))
    files += [Path(p) for p in (sensitivity_file(scene, None), ccm_file(scene)) if p is not None]
    return files
