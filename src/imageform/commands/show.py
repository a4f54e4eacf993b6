"""
``imageform show FILE.exr``: header, units and statistics
=========================================================
"""

from __future__ import annotations

from ..image import describe


def main(args) -> int:
    print(describe(args.file))
    return 0
