"""
``imageform emva1288 SCENE``: the EMVA 1288 measurement
=======================================================
"""

from __future__ import annotations

from pathlib import Path

from ..procedures.emva1288 import run
from ..scene import load_scene
from ..sensor.emva1288 import QUANTITIES


def main(args) -> int:
    scene = load_scene(args.scene)
    folder = Path(args.output or f"renders/emva1288/{scene.name}")
    report = run(scene, folder, steps=args.steps, spp=args.spp, seed=args.seed, force=args.force,
                 scene_path=args.scene)
    m, c = report["measured"], report["configured"]
    print(f"{folder}/EMVA1288descriptor.txt, report.json, report.md ({report['seconds']:.1f} s)")
    for key in ("K", "QE", "sigma_d", "saturation_capacity", "dark_current_mean", "dsnu", "prnu"):
        row, q = m[key], QUANTITIES[key]
        value = f"{row['value']:.6g}" if isinstance(row["value"], float) else str(row["value"])
        note = "" if row["valid"] else f"  INVALID: {row['reason']}"
        print(f"  {key} ({q.symbol}): {value} {q.unit} (configured {c[key]:.6g}){note}")
    return 0
