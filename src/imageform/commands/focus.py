"""
``imageform focus SCENE``: autofocus by gradient
================================================
"""

from __future__ import annotations

import sys

from ..jsonio import json_text
from ..procedures.focus import focus, key_value, parse_region, region_pixels
from ..scene import load_scene


def main(args) -> int:
    scene = load_scene(args.scene)
    region = None if args.region is None else parse_region(args.region)
    key_value(scene, args.key)                      # bad key and region: one line, before any work
    region_pixels(scene, region)
    result = focus(scene, args.key, region=region, spp=args.spp, seed=args.seed, max_time=args.max_time,
                   progress=True)
    if not result.converged:
        print(f"imageform: warning: {result.reason}", file=sys.stderr)
    print(json_text(result.to_json()), end="")
    return 0
