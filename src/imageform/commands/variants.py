"""
``imageform variants``: which Mitsuba variants work here
========================================================
"""

from __future__ import annotations

from .. import variants


def main(args) -> int:
    for kind in ("mono", "rgb", "spectral"):
        report = variants.probe_report(kind, refresh=args.refresh)
        chosen = next((v for v, (ok, _) in report.items() if ok), None)
        print(f"{kind}: auto -> {chosen}")
        for variant, (ok, reason) in report.items():
            print(f"  {'ok  ' if ok else 'FAIL'} {variant:<20} {reason}")
    return 0
