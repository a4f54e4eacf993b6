"""``imageform render``: EXR plus a JSON sidecar, both written atomically."""

from __future__ import annotations

import json
import math
from pathlib import Path

from .._atomic import write_text_atomic
from ..optics.photometry import luminous_efficacy
from .predict import opencv_intrinsics, predictions
from .render import render
from .schema import Scene

__all__ = ["render_to_files", "sidecar_path", "write_json_atomic"]


def sidecar_path(exr_path) -> Path:
    exr_path = Path(exr_path)
    return exr_path.with_suffix(".json")


def _clean(value):
    """JSON-safe: infinities as the string "inf" (JSON has none)."""
    if isinstance(value, float) and not math.isfinite(value):
        return "inf" if value > 0 else ("-inf" if value < 0 else "nan")
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    return value


def json_text(data) -> str:
    """The JSON text imageform writes (infinities as strings, 2-space indent, final newline)."""
    return json.dumps(_clean(data), indent=2) + "\n"


def write_json_atomic(path, data) -> Path:
    return write_text_atomic(path, json_text(data))


def resolved_scene(scene: Scene) -> dict:
    """The scene after validation and defaults, in the file's units (mm, degrees)."""
    from dataclasses import asdict  # noqa: PLC0415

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
    return {"render": asdict(scene.render), "camera": scene.camera.table, "objects": objects, "lights": lights}


MM = 1e-3


def render_to_files(scene: Scene, output=None, *, spp=None, seed=None, variant=None, progress=None):
    """Render ``scene`` to ``output`` (default ``renders/<name>.exr``) and its sidecar.

    Returns ``(exr_path, sidecar_path, image, sidecar_dict)``. Nothing is
    written unless the render completes: an interrupted render leaves no file.
    """
    exr = Path(output) if output else Path("renders") / f"{scene.name}.exr"
    image = render(scene, spp, seed, variant=variant, progress=progress)
    meta = image.metadata
    sidecar = {
        "scene": scene.camera.table | {"name": scene.name},
        "resolved_scene": resolved_scene(scene),
        "render": {"spp": meta["imageform:spp"], "seed": meta["imageform:seed"], "variant": meta["imageform:variant"],
                   "integrator": meta["imageform:integrator"], "passes": image.info["passes"],
                   "quantity": meta["imageform:quantity"], "units": meta["imageform:units"],
                   "samples": int(meta["imageform:spp"]) * image.data.shape[0] * image.data.shape[1]},
        "timing": {"seconds": image.info["seconds"]},
        "predictions": predictions(scene),
        "opencv": opencv_intrinsics(scene),
        "photometry": {"white": "CIE illuminant E (equal energy, 360-830 nm)",
                       "luminous_efficacy_lm_per_W": luminous_efficacy("E"),
                       "note": "values pass linearly: cd/m^2 in, lux out (or W m^-2 sr^-1 in, W/m^2 out)"},
        "version": meta["imageform:version"],
    }
    image.save(exr)
    side = write_json_atomic(sidecar_path(exr), sidecar)
    return exr, side, image, sidecar
