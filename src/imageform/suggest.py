"""
"Did you mean ...?": the nearest valid name to a mistyped one
=============================================================

One function, :func:`did_you_mean`, for every message that refuses a name (an option, a subcommand, a scene
key, an experiment): it names the closest valid one, or says nothing when none is close. Closeness is
:func:`difflib.get_close_matches` (Ratcliff/Obershelp similarity, at least 0.6), tried on the whole name and,
for a dotted key (``camera.focal_lenght``), on its last part among the valid keys of the same table.

Examples
--------
>>> did_you_mean("focal_lenght", ["focal_length", "film", "f_number"])
' (did you mean `focal_length`?)'
>>> did_you_mean("camera.focal_lenght", ["camera.focal_length", "camera.f_number", "render.spp"])
' (did you mean `camera.focal_length`?)'
>>> did_you_mean("zzz", ["focal_length"])
''

References
----------
Python documentation, ``difflib.get_close_matches``: https://docs.python.org/3/library/difflib.html
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable

__all__ = ["CUTOFF", "nearest", "did_you_mean"]

CUTOFF = 0.6
"""The least similarity (0 to 1, :class:`difflib.SequenceMatcher` ratio) of a name worth suggesting."""


def nearest(key: str, valid_keys: Iterable[str]) -> str | None:
    """The valid key closest to ``key``, or None when none is similar enough (:data:`CUTOFF`).

    A dotted ``key`` is matched whole first; failing that, its last part among the valid keys with the same
    prefix (``camera.focal_lenght`` -> ``camera.focal_length``).
    """
    valid = [str(k) for k in valid_keys]
    key = str(key)
    if not key or not valid:
        return None
    if key in valid:
        return key
    found = difflib.get_close_matches(key, valid, n=1, cutoff=CUTOFF)
    if found:
        return found[0]
    head, dot, tail = key.rpartition(".")
    if dot:
        siblings = {k.rpartition(".")[2]: k for k in valid if k.rpartition(".")[0] == head}
        found = difflib.get_close_matches(tail, list(siblings), n=1, cutoff=CUTOFF)
        if found:
            return siblings[found[0]]
    return None


def did_you_mean(key: str, valid_keys: Iterable[str]) -> str:
    """`` (did you mean `NAME`?)`` for the valid key nearest to ``key`` (:func:`nearest`), or ``""`` when none
    is near: ready to append to a one-line message."""
    found = nearest(key, valid_keys)
    return "" if found is None or found == key else f" (did you mean `{found}`?)"
