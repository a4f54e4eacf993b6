"""
``imageform demo``: what ``make demo`` runs
===========================================
"""

from __future__ import annotations

from .. import demo


def main(args) -> int:
    return demo.main(args)
