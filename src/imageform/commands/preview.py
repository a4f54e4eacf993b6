"""
``imageform preview FILE.exr``: the tone-mapped view of an existing EXR
=======================================================================
"""

from __future__ import annotations

from ..preview import preview_exr


def main(args) -> int:
    print(preview_exr(args.file, args.output, channel=args.channel, exposure=args.exposure))
    return 0
