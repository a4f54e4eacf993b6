"""The one JSON writer: every JSON file or string imageform writes is strict JSON.

JSON (RFC 8259) has no infinities and no NaN; Python's :func:`json.dumps` writes
``Infinity`` and ``NaN`` by default, which strict readers (browsers, ``jq``, Rust's
``serde_json``) refuse. Here a non-finite float becomes the string ``"inf"``,
``"-inf"`` or ``"nan"`` (the sidecar's documented convention), numpy scalars and
arrays become numbers and lists, paths become strings, and anything else that
JSON cannot hold is refused with a :class:`TypeError` naming its type.

Examples
--------
>>> json_text({"f": float("inf"), "n": [1.5, float("nan")]}, indent=None)
'{"f": "inf", "n": [1.5, "nan"]}\\n'
"""

from __future__ import annotations

import json
import math
from pathlib import PurePath

import numpy as np

from ._atomic import write_text_atomic

__all__ = ["json_safe", "json_text", "write_json_atomic"]


def json_safe(value):
    """``value`` with every non-finite float as a string and numpy/path values as plain JSON types."""
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, (np.bool_,)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        value = float(value)
        if math.isfinite(value):
            return value
        return "inf" if value > 0 else ("-inf" if value < 0 else "nan")
    if isinstance(value, dict):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if isinstance(value, np.ndarray):
        return json_safe(value.tolist())
    if isinstance(value, PurePath):
        return str(value)
    raise TypeError(f"a {type(value).__name__} cannot be written as JSON")


def json_text(data, *, indent: int | None = 2, sort_keys: bool = False) -> str:
    """Strict JSON text of ``data`` (see the module docstring), with a final newline."""
    return json.dumps(json_safe(data), indent=indent, sort_keys=sort_keys, allow_nan=False) + "\n"


def write_json_atomic(path, data, *, indent: int | None = 2):
    """Write :func:`json_text` of ``data`` to ``path`` atomically; returns the path."""
    return write_text_atomic(path, json_text(data, indent=indent))
