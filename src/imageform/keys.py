"""
Dotted key paths into a raw scene table
=======================================

A key names one value of a scene file's tables as the user writes it: ``camera.focal_length``,
``objects.0.center.2`` (list items by index). Sweeps vary keys, derivatives and autofocus differentiate
them, inverse fits solve for them: every one of them reads and writes a raw scene dict through
:func:`get_key` and :func:`set_key`.
"""

from __future__ import annotations

__all__ = ["KeyPathError", "get_key", "set_key"]


class KeyPathError(ValueError):
    """A key that names no value of the scene (one line naming the key and what is wrong)."""


def set_key(scene: dict, key: str, value) -> None:
    """Set a dotted key (``objects.0.center.2``) in a raw scene dict, in place."""
    parts = key.split(".")
    if not all(parts):
        raise KeyPathError(f"key {key!r} is invalid: dotted names of the scene file's tables and list indices")
    node = scene
    for i, part in enumerate(parts[:-1]):
        nxt = parts[i + 1]
        if isinstance(node, list):
            index = _index(part, node, key)
            node = node[index]
            continue
        if not isinstance(node, dict):
            raise KeyPathError(f"key {key!r} is invalid: {'.'.join(parts[:i])!r} is not a table or list")
        if part not in node:
            node[part] = [] if nxt.isdigit() else {}
        node = node[part]
    last = parts[-1]
    if isinstance(node, list):
        node[_index(last, node, key)] = value
    elif isinstance(node, dict):
        node[last] = value
    else:
        raise KeyPathError(f"key {key!r} is invalid: {'.'.join(parts[:-1])!r} is not a table or list")


_MISSING = object()


def get_key(scene: dict, key: str, default=_MISSING):
    """The value at a dotted key (``objects.0.center.2``) of a raw scene dict, as :func:`set_key` names it.

    A key the scene does not hold gives ``default``, or without one a :class:`KeyPathError` naming the key.

    Examples
    --------
    >>> get_key({"objects": [{"center": [0, 0, 500]}]}, "objects.0.center.2")
    500
    >>> get_key({"camera": {}}, "camera.film.shift.0", None) is None
    True
    """
    parts = key.split(".")
    if not all(parts):
        raise KeyPathError(f"key {key!r} is invalid: dotted names of the scene file's tables and list indices")
    node = scene
    for i, part in enumerate(parts):
        if isinstance(node, list) and part.isdigit() and int(part) < len(node):
            node = node[int(part)]
        elif isinstance(node, dict) and part in node:
            node = node[part]
        elif default is not _MISSING:
            return default
        else:
            raise KeyPathError(f"key {key!r} is invalid: the scene has no {'.'.join(parts[:i + 1])!r}")
    return node


def _index(part, node, key):
    if not part.isdigit() or int(part) >= len(node):
        raise KeyPathError(f"key {key!r} is invalid: {part!r} is not an index of a list of {len(node)} items")
    return int(part)

