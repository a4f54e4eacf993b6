"""
The subcommands of ``imageform``
================================

:mod:`imageform.cli` builds the argument parser and hands the parsed arguments to :func:`run_command`, which
imports the one module that implements the subcommand. Each module imports what it needs at its top; importing
them all would cost every command about 1.9 s (measured: the render path's imports take 0.33 s), so this
dispatch table is the one place where imageform's own modules are imported on demand.
"""

from __future__ import annotations

import importlib

__all__ = ["COMMANDS", "run_command"]

COMMANDS = {
    "example": "example:main",
    "variants": "variants:main",
    "render": "render:render",
    "simulate": "render:simulate",
    "emva1288": "emva1288:main",
    "sweep": "sweep:main",
    "lens": "lens:main",
    "focus": "focus:main",
    "show": "show:main",
    "preview": "preview:main",
    "validate": "validate:validate",
    "figures": "validate:figures",
    "colorchecker": "colorchecker:main",
    "demo": "demo:main",
}
"""Subcommand -> ``module:function`` of this package that runs it (the function takes the parsed arguments
and returns the exit status)."""


def run_command(name: str, args) -> int:
    """Run subcommand ``name`` with its parsed arguments; returns the exit status."""
    module, function = COMMANDS[name].split(":")
    return getattr(importlib.import_module(f"{__name__}.{module}"), function)(args)
