"""What ``make demo`` runs: the worked examples, then (once cameras exist) a render."""

from __future__ import annotations

__all__ = ["main"]


def main(args=None) -> int:
    from .optics.examples import EXAMPLES, example  # noqa: PLC0415
    from .variants import select_variant  # noqa: PLC0415

    print("imageform demo: the notes' worked examples, computed by imageform.optics\n")
    for number in sorted(EXAMPLES):
        print(example(number).format())
        print()
    print(f"Mitsuba variant for mono scenes on this machine: {select_variant('mono')}")
    return 0
