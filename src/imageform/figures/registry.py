"""
The report's figures and the claims each one shows
==================================================

A report figure registers itself where it is defined::

    @figure("falloff")
    def falloff(data, folder, claims=None) -> list[str]: ...

It receives the measured series (``data``, ``renders/validation/figure_data.json``), the output folder and the
run's judged claims (``claims``: a :class:`ClaimReads`, id -> row; empty when the figure is drawn from the series
alone, as ``imageform figures`` does), and returns the files it wrote (none when its series are missing). The
notes' ray diagrams (``kind = "diagram"``) are drawn from the model and need no series.

A figure shows a claim by reading it from ``claims`` and drawing it: :func:`claim_note` writes each claim
it reads (measured value, standard error, prediction, status) under the figure. :class:`ClaimReads` records
every read, so which claims a figure shows is learnt from the figure itself (``ClaimReads.shown``), never
from a table beside it; the report links each claim to the first figure that showed it.

This module knows nothing of the validation: a claim row is anything with ``measured``, ``stderr``,
``predicted``, ``unit`` and ``status`` attributes.
"""

from __future__ import annotations

import contextlib
import fnmatch
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path

__all__ = ["Figure", "FIGURES", "KINDS", "figure", "ClaimReads", "claim_note", "draw_all"]


@dataclass(frozen=True)
class Figure:
    """One registered report figure: its file name (without suffix), its function and its kind."""

    name: str
    draw: Callable
    kind: str = "measured"


FIGURES: dict[str, Figure] = {}
"""Every registered figure by name, in registration order."""


KINDS = ("measured", "diagram")
"""``measured``: drawn from the validation's series; ``diagram``: one of the notes' figures, drawn from the model."""


def figure(name: str, kind: str = "measured"):
    """Register the decorated ``draw(data, folder, claims=None) -> list[str]`` as the report figure ``name``."""
    if kind not in KINDS:
        raise ValueError(f"kind = {kind!r} is invalid: must be one of {KINDS}")

    def register(function):
        if name in FIGURES and FIGURES[name].draw is not function:
            raise ValueError(f"figure {name!r} is registered twice")
        FIGURES[name] = Figure(name, function, kind)
        return function

    return register


class ClaimReads(Mapping):
    """The run's claims by id, read-only, recording which figure reads which claim (``shown``)."""

    def __init__(self, rows=()):
        self._rows = dict(rows) if isinstance(rows, Mapping) else {row.id: row for row in rows}
        self.shown: dict[str, list[str]] = {}
        self._reader: str | None = None

    @contextlib.contextmanager
    def reading_for(self, name: str) -> Iterator[ClaimReads]:
        """Record the reads of the block as figure ``name``'s."""
        before, self._reader = self._reader, name
        try:
            yield self
        finally:
            self._reader = before

    def __getitem__(self, key):
        row = self._rows[key]
        if self._reader is not None:
            ids = self.shown.setdefault(self._reader, [])
            if key not in ids:
                ids.append(key)
        return row

    def __iter__(self):
        return iter(self._rows)

    def __len__(self):
        return len(self._rows)

    def matching(self, *patterns: str) -> list:
        """The rows whose ids match any of the shell-style ``patterns`` (``"eq29[ab]"``, ``"eq27_*"``), in run
        order; each one is recorded as read."""
        return [self[key] for key in self._rows if any(fnmatch.fnmatchcase(key, p) for p in patterns)]


def _number(x) -> str:
    if x is None:
        return "-"
    return f"{x:.5g}" if isinstance(x, (int, float)) else str(x)


def claim_note(fig, claims: Mapping | None, *patterns: str) -> list[str]:
    """Write the claims whose ids match ``patterns`` under ``fig`` (one line each: id, measured +- SE, the model's
    prediction, the status); returns their ids. Reading them is what makes the figure show them."""
    claims = {} if claims is None else claims
    rows = claims.matching(*patterns) if isinstance(claims, ClaimReads) else [
        row for key, row in claims.items() if any(fnmatch.fnmatchcase(key, p) for p in patterns)]
    if not rows:
        return []
    lines = [f"{row.id}: measured {_number(row.measured)} +- {_number(row.stderr)} {row.unit}, model "
             f"{_number(row.predicted)}: {row.status}" for row in rows]
    columns = 2 if len(lines) > 8 else 1
    per = -(-len(lines) // columns)
    for k in range(columns):
        fig.text(0.01 + 0.5 * k, -0.01, "\n".join(lines[k * per:(k + 1) * per]), ha="left", va="top",
                 fontsize=6, family="monospace", transform=fig.transFigure)
    return [row.id for row in rows]


def draw_all(data: Mapping, folder, claims=None, kind: str | None = None) -> dict[str, list[str]]:
    """Draw every registered figure (of ``kind``, when given); returns name -> files written.

    ``claims``: the run's claims (a :class:`ClaimReads` to learn which figure showed which, or any mapping id ->
    row); without them the figures are drawn from the series alone.
    """
    import matplotlib

    matplotlib.use("Agg")
    reads = claims if isinstance(claims, ClaimReads) else ClaimReads(claims or {})
    folder = Path(folder)
    drawn = {}
    for name, entry in FIGURES.items():
        if kind is not None and entry.kind != kind:
            continue
        with reads.reading_for(name):
            drawn[name] = entry.draw(data, folder, claims=reads) or []
        if not drawn[name]:
            reads.shown.pop(name, None)
    return drawn
