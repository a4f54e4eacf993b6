"""
Progress output: the one place that tells the user how far a long job is
=========================================================================

A render's passes and a sweep's cases report their progress through
:func:`progress`, a context manager whose :meth:`Progress.advance` counts one
step done. It writes to standard error (or ``stream``), never to standard
output, so a command's output stays machine-readable.

Two forms, chosen by ``live``:

- live (a terminal): one line rewritten in place (``\\r``), ended with a newline
  after the last step;
- lines (a pipe or a log file): a whole line at every tenth of the total and at
  the last step, so a log shows the job moving without a line per step.

``live = None`` picks live when the stream is a terminal. ``quiet`` writes
nothing. The text is ``description``, an optional bar of ``bar_width``
characters (``#`` done, ``.`` to do) and ``counter`` with ``{done}`` and
``{total}`` filled in:

>>> import io
>>> out = io.StringIO()
>>> with progress(2, "sweep:", counter="{done}/{total} cases", stream=out, live=False) as bar:
...     bar.advance()
...     bar.advance()
>>> out.getvalue()
'sweep: 1/2 cases\\nsweep: 2/2 cases\\n'
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["Progress", "progress"]


class Progress:
    """The state of one job's progress; made by :func:`progress`."""

    def __init__(self, total: int, description: str, *, counter: str, bar_width: int, stream, live: bool,
                 quiet: bool):
        self.total, self.description, self.counter, self.bar_width = int(total), description, counter, bar_width
        self.stream, self.live, self.quiet, self.done = stream, live, quiet, 0

    def text(self) -> str:
        """The line as it reads now (no ``\\r`` or newline)."""
        parts = [self.description]
        if self.bar_width:
            filled = int(self.bar_width * self.done / self.total)
            parts.append(f"[{'#' * filled}{'.' * (self.bar_width - filled)}]")
        parts.append(self.counter.format(done=self.done, total=self.total))
        return " ".join(parts)

    def advance(self, steps: int = 1) -> None:
        """Count ``steps`` more done and show it."""
        self.done += steps
        if self.quiet:
            return
        last = self.done >= self.total
        if self.live:
            self.stream.write("\r" + self.text() + ("\n" if last else ""))
        elif last or self.done % max(1, self.total // 10) == 0:
            self.stream.write(self.text() + "\n")
        else:
            return
        self.stream.flush()


@contextmanager
def progress(total: int, description: str, *, counter: str = "{done}/{total}", bar_width: int = 0, stream=None,
             live: bool | None = None, quiet: bool = False) -> Iterator[Progress]:
    """Report the progress of a job of ``total`` steps (see the module's text); ``stream`` defaults to the
    standard error of the moment (``sys.stderr`` when the job starts)."""
    stream = sys.stderr if stream is None else stream
    if live is None:
        live = bool(getattr(stream, "isatty", lambda: False)())
    yield Progress(total, description, counter=counter, bar_width=bar_width, stream=stream, live=live, quiet=quiet)
