"""``imageform render``: EXR plus a JSON sidecar, both written atomically."""

from __future__ import annotations

import fcntl
import json
import math
import os
from contextlib import contextmanager
from dataclasses import asdict
from pathlib import Path

from .._atomic import atomic_pair
from ..image import is_imageform_exr, write_exr_file
from ..jsonio import json_text, write_json_atomic
from ..outputs import Output, OutputError, check_outputs
from ..preview import is_imageform_view, preview_path, write_preview
from ..units import MM
from .mitsuba_file import content_digest
from .predict import opencv_intrinsics, predictions
from .render import render
from .schema import Scene

__all__ = ["render_to_files", "sidecar_path", "write_json_atomic", "check_output", "commit_render", "OutputError",
           "json_text"]


def sidecar_path(exr_path) -> Path:
    exr_path = Path(exr_path)
    return exr_path.with_suffix(".json")


def resolved_scene(scene: Scene) -> dict:
    """The scene after validation and defaults, in the file's units (mm, degrees)."""
    def mm(value):
        return None if value is None else [x / MM for x in value] if isinstance(value, tuple) else value / MM

    objects = []
    for spec in scene.objects:
        entry = {k: v for k, v in asdict(spec).items() if v is not None}
        if spec.type in ("sphere", "point"):
            entry.pop("normal", None)
        if spec.type in ("sphere", "point", "disk"):
            entry.pop("up", None)
        if spec.pattern is None:
            entry.pop("emissive", None)
        if spec.mesh is not None:          # the mesh's keys in the file's terms (mm per unit, degrees)
            entry["mesh"] = spec.mesh.table()
            entry.pop("normal", None)
            entry.pop("up", None)
        entry["center"] = mm(spec.center)
        if spec.size is not None:
            entry["size"] = mm(spec.size)
        if spec.radius is not None:
            entry["radius"] = mm(spec.radius)
        if spec.pattern is not None:
            pattern = dict(spec.pattern)
            for key in ("period", "line_width", "dot_radius"):
                if key in pattern:
                    pattern[key] = pattern[key] / MM
            if "angle" in pattern:
                pattern["angle"] = math.degrees(pattern["angle"])
            entry["pattern"] = pattern
        objects.append(entry)
    lights = []
    for spec in scene.lights:
        entry = {k: v for k, v in asdict(spec).items() if v is not None}
        if spec.position is not None:
            entry["position"] = mm(spec.position)
        lights.append(entry)
    resolved = {"render": asdict(scene.render), "camera": scene.camera.table, "objects": objects, "lights": lights}
    if scene.mitsuba is not None:              # the [mitsuba] file, with the hash of what it read

        resolved["mitsuba"] = {"file": str(scene.mitsuba.path), "unit": scene.mitsuba.unit,
                               "parameters": dict(scene.mitsuba.parameters),
                               "files": [str(p) for p in scene.mitsuba.referenced],
                               "sha256": content_digest(scene.mitsuba)}
    return resolved




def _is_imageform_sidecar(path: Path) -> bool:
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError, UnicodeDecodeError):
        return False
    return isinstance(data, dict) and "resolved_scene" in data and "version" in data


def check_output(exr, scene_path=None, force: bool = False, *, preview=None, raw=None,
                 inputs=(), extra=()) -> tuple[Path, Path]:
    """Refuse the render command's outputs before any work starts; returns ``(exr, sidecar)``.

    The EXR must be named ``*.exr``; it, its sidecar and the optional ``preview`` PNG and ``raw`` file go
    through :func:`imageform.outputs.check_outputs` against each other and against ``scene_path`` and
    ``inputs`` (the files the scene reads; an existing preview may be an imageform preview or ISP picture,
    either replaces the other): an input reused as an output, two outputs on one file, a
    directory or special file, a file imageform did not write (without ``force``; an existing raw file always
    needs ``force``) and a folder that refuses a file (tried) are refused. ``extra``: more
    :class:`~imageform.outputs.Output` files of the command (the ``--isp`` picture), checked with the others.
    """
    exr = Path(exr)
    if exr.suffix.lower() != ".exr":
        raise OutputError(f"output = {str(exr)!r} is invalid: must be a file name ending in .exr (the sidecar "
                          "goes beside it as .json)")
    side = sidecar_path(exr)
    planned = [Output(exr, "output", is_imageform_exr), Output(side, "sidecar", _is_imageform_sidecar)]
    if preview is not None:
        planned.append(Output(Path(preview), "preview", is_imageform_view))
    if raw is not None:
        planned.append(Output(Path(raw), "--raw", None))
    planned += list(extra)
    check_outputs(planned, [scene_path, *inputs], force=force)
    return exr, side


@contextmanager
def _folder_lock(folder: Path):
    """An exclusive lock on the output folder while an EXR and its sidecar are committed, so that two renders
    to one output cannot interleave their renames."""
    fd = os.open(folder, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        fcntl.flock(fd, fcntl.LOCK_UN)
        os.close(fd)


def commit_render(image, exr: Path, side: Path, sidecar: dict) -> None:
    """Write the EXR and its sidecar as a pair: both new files or, on any failure, both old ones."""
    text = json_text(sidecar)
    exr.parent.mkdir(parents=True, exist_ok=True)
    with _folder_lock(exr.parent):
        with atomic_pair([exr, side], [".partial.exr", ".partial.json"]) as (tmp_exr, tmp_side):
            write_exr_file(tmp_exr, image.data, image.channels, image.metadata)
            with open(tmp_side, "w") as handle:
                handle.write(text)


def render_to_files(scene: Scene, output=None, *, spp=None, seed=None, variant=None, progress=None, force=False,
                    scene_path=None, keep_batches=False, process=None, preview=False):
    """Render ``scene`` to ``output`` (default ``renders/<name>.exr``) and its sidecar.

    Returns ``(exr_path, sidecar_path, image, sidecar_dict)``. The output is checked before rendering
    (:func:`check_output`) and the predictions are made before rendering; nothing is written unless the render
    completes, and the EXR and sidecar are committed together under a lock on their folder. ``process``: a
    function of the rendered image returning a dict that the sidecar records under ``"isp"`` (the image
    processing's steps), called before the files are committed. ``preview``: also write the tone-mapped PNG
    beside the EXR (``OUT.png``, :func:`imageform.preview.preview_path`; checked with the other outputs before the
    render, written after the pair is committed), as every render command does.
    """
    exr = Path(output) if output else Path("renders") / f"{scene.name}.exr"
    exr, side = check_output(exr, scene_path, force, inputs=scene.input_files,
                             preview=preview_path(exr) if preview else None)
    predicted, intrinsics = predictions(scene), opencv_intrinsics(scene)   # before the render: errors come first
    image = render(scene, spp, seed, variant=variant, progress=progress, keep_batches=keep_batches)
    meta = image.metadata
    sidecar = {
        "scene": scene.camera.table | {"name": scene.name},
        "resolved_scene": resolved_scene(scene),
        "render": {"spp": meta["imageform:spp"], "seed": meta["imageform:seed"], "variant": meta["imageform:variant"],
                   "integrator": meta["imageform:integrator"], "passes": image.info["passes"],
                   "quantity": meta["imageform:quantity"], "units": meta["imageform:units"],
                   "samples": int(meta["imageform:spp"]) * image.data.shape[0] * image.data.shape[1]},
        "timing": {"seconds": image.info["seconds"]},
        "predictions": predicted,
        "opencv": intrinsics,
        "photometry": photometry_note(scene),
        "version": meta["imageform:version"],
    }
    if scene.sensor is not None:          # the sensor as the EXR header records it (a colour sensor's curves too)
        sidecar["sensor"] = scene.sensor.table()
        if "clipping" in image.info:      # each clipping's fraction of the DN values, where it happened
            sidecar["sensor"]["clipping"] = image.info["clipping"]
    if process is not None:
        sidecar["isp"] = process(image)
    commit_render(image, exr, side, sidecar)
    if preview:
        write_preview(image, preview_path(exr))
    return exr, side, image, sidecar


def photometry_note(scene: Scene) -> dict:
    """How values pass through the render (no colour-science import on the render path: its efficacy of the
    white is :func:`imageform.optics.photometry.luminous_efficacy`)."""
    units = "cd/m^2 in, lux out" if scene.render.quantity == "illuminance" else "W m^-2 sr^-1 in, W/m^2 out"
    white = scene.render.white
    rendered = "renders are grey: a constant spectrum (CIE illuminant E) in spectral variants"
    if white != "E" or any(o.type == "colorchecker" or o.reflectance_spectrum is not None or o.luminance_spectrum
                           is not None for o in scene.objects) or any(x.spectrum != "E" for x in scene.lights):
        rendered = (f"spectral variants render every light and surface with its spectrum (lights and emitters "
                    f"without one: the white, {white}); rgb and mono variants render their sRGB colours or "
                    "luminance factors (a warning says so)")
    return {"white": white, "rendered": rendered, "note": f"values pass linearly: {units}; the white's spectrum "
            "converts them to photons for the sensor"}
