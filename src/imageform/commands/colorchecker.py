"""
``imageform colorchecker CAMERA``: the ColorChecker characterisation
====================================================================
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from ..procedures.chart import write_colorchecker


def main(args) -> int:
    folder = Path(args.output or f"renders/colorchecker/{Path(args.camera).stem}_{args.illuminant}")
    print(f"imageform: rendering the ColorChecker under {args.illuminant} through {args.camera}", file=sys.stderr,
          flush=True)
    report = write_colorchecker(args.camera, folder, args.illuminant, spp=args.spp, seed=args.seed, force=args.force)
    floor = report["floor"]
    print(f"Delta E 2000 through {report['sensitivity']} under {report['illuminant']}: mean {report['mean']:.3f}, "
          f"max {report['max']:.3f} (the 3x3 floor of these curves: mean {floor['mean']:.3f}, max "
          f"{floor['max']:.3f})" + ("" if report["valid"] else " -- invalid: the patches are not resolved "
                                     "(report.json says why)"))
    for path in report["files"]:
        print(f"wrote {os.path.relpath(path)}")
    return 0
