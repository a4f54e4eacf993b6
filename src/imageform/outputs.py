"""The one output-path check: every path a user can name is checked before any work starts.

Each command lists what it will write (:class:`Output`: the path, the option the
user named it with, and how to recognise a file imageform wrote there before) and
what it reads. :func:`check_outputs` then refuses, with one line naming the option
and the path:

- an output that is also an input, or two outputs that are the same file;
- a directory, or a special file (FIFO, device, socket), where a file goes;
- an existing file that imageform did not write, unless ``force``;
- a folder that cannot be created, or that refuses a file: the check *tries*
  (opens an unnamed temporary file there), since ``os.access`` answers "yes" to
  root on a read-only or virtual file system such as ``/proc``.

Examples
--------
>>> import tempfile, pathlib
>>> folder = pathlib.Path(tempfile.mkdtemp())
>>> check_outputs([Output(folder / "a.exr", "output"), Output(folder / "a.exr", "--raw")])
Traceback (most recent call last):
...
imageform.outputs.OutputError: --raw = '.../a.exr' is the same file as output: choose another name
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

__all__ = ["Output", "OutputError", "check_outputs", "check_folder_writable"]


class OutputError(ValueError):
    """An output path that imageform refuses to write (one line: the option, the path and why)."""


@dataclass(frozen=True)
class Output:
    """One file a command will write.

    ``option``: how the user named it (``"output"``, ``"--raw"``, ``"sidecar"``). ``ours``: a test that an
    existing file there was written by imageform (then it is replaced without ``force``); ``None``: any existing
    file needs ``force``.
    """

    path: Path
    option: str
    ours: Callable[[Path], bool] | None = None


def _same(a: Path, b: Path) -> bool:
    try:
        return a.resolve() == b.resolve()
    except OSError:
        return os.path.abspath(a) == os.path.abspath(b)


def check_folder_writable(folder: Path, option: str) -> None:
    """Refuse a folder that cannot be created or that refuses a new file (tried, not asked)."""
    folder = Path(folder) if str(folder) else Path(".")
    existing = folder
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        raise OutputError(f"{option}: folder {str(folder)!r} cannot be created: {str(existing)!r} is not a "
                          "directory")
    try:
        # an unnamed file (O_TMPFILE where the file system has it): an interrupt cannot leave it behind
        with tempfile.TemporaryFile(prefix=".imageform-probe-", dir=existing):
            pass
    except OSError as error:
        raise OutputError(f"{option}: folder {str(existing)!r} is not writable ({error.strerror})") from None


def check_outputs(outputs: Iterable[Output], inputs: Iterable = (), *, force: bool = False) -> list[Path]:
    """Refuse the first output that would be unsafe to write (see the module docstring); returns the paths."""
    outputs = [Output(Path(o.path), o.option, o.ours) for o in outputs]
    inputs = [Path(p) for p in inputs if p is not None]
    for i, out in enumerate(outputs):
        path = out.path
        for src in inputs:
            if _same(path, src):
                raise OutputError(f"{out.option} = {str(path)!r} is an input of this command ({str(src)!r}): "
                                  "choose another name")
        for other in outputs[:i]:
            if _same(path, other.path):
                raise OutputError(f"{out.option} = {str(path)!r} is the same file as {other.option}: choose "
                                  "another name")
        if path.is_dir():
            raise OutputError(f"{out.option} = {str(path)!r} is a directory: give a file name")
        if path.exists() or path.is_symlink():
            if not path.is_file():
                raise OutputError(f"{out.option} = {str(path)!r} is not a regular file (a FIFO, device, socket or "
                                  "broken link): it is never replaced")
            if not force and not (out.ours is not None and out.ours(path)):
                raise OutputError(f"{out.option} = {str(path)!r} exists and was not written by imageform: not "
                                  "replaced (use --force to replace it)")
    for folder in dict.fromkeys(o.path.parent for o in outputs):
        option = next(o.option for o in outputs if o.path.parent == folder)
        check_folder_writable(folder, option)
    return [o.path for o in outputs]
