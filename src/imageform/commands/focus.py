"""
``imageform focus SCENE``: autofocus by gradient
================================================

With ``-o OUT.exr`` the scene is rendered once more at the value found, as ``imageform render`` writes it
(OUT.exr, the sidecar OUT.json and the preview OUT.png; the outputs are checked before the search starts).
"""

from __future__ import annotations

import sys

from ..jsonio import json_text
from ..preview import preview_path
from ..procedures.focus import focus, key_value, parse_region, region_pixels, scene_with
from ..scene import load_scene
from ..scene.output import check_output, render_to_files


def main(args) -> int:
    scene = load_scene(args.scene)
    region = None if args.region is None else parse_region(args.region)
    key_value(scene, args.key)                      # bad key and region: one line, before any work
    region_pixels(scene, region)
    output = getattr(args, "output", None)
    force = getattr(args, "force", False)
    if output is not None:                          # the render's files, before the search
        check_output(output, args.scene, force, preview=preview_path(output), inputs=scene.input_files)
    result = focus(scene, args.key, region=region, spp=args.spp, seed=args.seed, max_time=args.max_time,
                   progress=True)
    if not result.converged:
        print(f"imageform: warning: {result.reason}", file=sys.stderr)
    if output is not None:
        focused = scene_with(scene, args.key, result.value)
        exr, side, _, _ = render_to_files(focused, output, spp=args.spp, seed=args.seed, force=force,
                                          scene_path=args.scene, preview=True)
        print(f"imageform: rendered at {args.key} = {result.value:.6g} -> {exr}, {side}, {preview_path(exr)}",
              file=sys.stderr)
    print(json_text(result.to_json()), end="")
    return 0
