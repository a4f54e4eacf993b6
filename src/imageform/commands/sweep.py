"""
``imageform sweep FILE``: a parameter grid on Dask
==================================================
"""

from __future__ import annotations

import sys

from ..sweeps import sweep


def main(args) -> int:
    frame = sweep(args.file, args.output, workers=args.workers, scheduler=args.scheduler, force=args.force)
    folder = frame.attrs["folder"]
    errors = int(frame.attrs["errors"])
    moved = int(frame.attrs.get("previous", 0))
    print(f"{folder}/results.parquet: {len(frame)} cases, {errors} failed"
          + (f"; {moved} rows of cases no longer in this sweep moved to {folder}/previous/results.parquet"
             if moved else ""))
    if errors:
        for _, row in frame[frame["error"].astype(bool)].iterrows():
            print(f"  case {row['case']}: {row['error']}", file=sys.stderr)
        return 1
    return 0
