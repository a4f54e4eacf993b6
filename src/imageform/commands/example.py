"""
``imageform example N``: a worked example of the notes, computed by the analytic model
======================================================================================
"""

from __future__ import annotations

from ..optics.examples import EXAMPLES, example


def main(args) -> int:
    numbers = sorted(EXAMPLES) if args.number == "all" else [int(args.number)]
    for i, number in enumerate(numbers):
        if i:
            print()
        print(example(number).format())
    return 0
