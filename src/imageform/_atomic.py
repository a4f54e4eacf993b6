"""Atomic file writes: the one writer of every file imageform writes.

A temporary file is written in the target's folder, flushed to disk
(``fsync``), given the mode a new file gets under the process umask (not the
0600 of :func:`tempfile.mkstemp`), and renamed over the target; the folder is
fsynced after the rename. An interrupted or failed write leaves neither a
partial target nor the temporary file. :func:`atomic_pair` commits several
files (an EXR and its sidecar) so that a failure before the last rename
restores the files that were there before.

The umask can only be read by setting it (``os.umask``), which is process-wide:
flipping it for every file would race with threads creating files meanwhile
(they would get mode 0666). It is read once, when this module is imported
(imports hold the import lock, so no other thread of imageform writes then), and
:func:`default_file_mode` returns the mode it gives.
"""

from __future__ import annotations

import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

__all__ = ["atomic_path", "atomic_pair", "write_text_atomic", "write_bytes_atomic", "default_file_mode",
           "default_folder_mode"]


def _read_umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


_UMASK = _read_umask()


def default_file_mode() -> int:
    """The mode ``open(path, "w")`` gives a new file under the process umask, read once at import
    (0o666 & ~umask)."""
    return 0o666 & ~_UMASK


def default_folder_mode() -> int:
    """The mode ``os.mkdir`` gives a new folder under the process umask (0o777 & ~umask), for folders made with
    :func:`tempfile.mkdtemp` (0700) and renamed into place."""
    return 0o777 & ~_UMASK


def _fsync_folder(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _temporary(path: Path, suffix: str) -> str:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix, dir=path.parent)
    os.close(fd)
    os.chmod(tmp, default_file_mode())
    return tmp


def _sync_file(tmp: str) -> None:
    fd = os.open(tmp, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextmanager
def atomic_path(path, suffix=".partial"):
    """Yield a temporary path next to ``path``; on success it replaces ``path``, on any error it is removed."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = _temporary(path, suffix)
    try:
        yield tmp
        _sync_file(tmp)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    _fsync_folder(path.parent)


@contextmanager
def atomic_pair(paths, suffixes=None):
    """Yield temporary paths for several targets; commit them all or none.

    Each target that exists is first moved aside (hard link, so it is never
    missing), then the temporaries are renamed in order. If anything fails
    before the last rename, the targets already replaced are restored from
    their saved copies and every temporary is removed.
    """
    paths = [Path(p) for p in paths]
    suffixes = list(suffixes or [".partial"] * len(paths))
    for p in paths:
        p.parent.mkdir(parents=True, exist_ok=True)
    tmps = []
    try:
        for p, suffix in zip(paths, suffixes, strict=True):
            tmps.append(_temporary(p, suffix))
        yield tmps
        for tmp in tmps:
            _sync_file(tmp)
    except BaseException:
        for tmp in tmps:
            if os.path.exists(tmp):
                os.unlink(tmp)
        raise
    backups, done = [], []
    try:
        for p in paths:
            if p.exists():
                backup = _temporary(p, ".previous")
                os.unlink(backup)
                os.link(p, backup)
                backups.append((p, backup))
        for tmp, p in zip(tmps, paths, strict=True):
            os.replace(tmp, p)
            done.append(p)
    except BaseException:
        saved = dict(backups)
        for p in done:
            if p in saved:
                os.replace(saved.pop(p), p)
            else:
                os.unlink(p)
        for tmp in tmps:
            if os.path.exists(tmp):
                os.unlink(tmp)
        for _, backup in saved.items():
            if os.path.exists(backup):
                os.unlink(backup)
        raise
    for _, backup in backups:
        if os.path.exists(backup):
            os.unlink(backup)
    for folder in {p.parent for p in paths}:
        _fsync_folder(folder)


def write_bytes_atomic(path, data: bytes) -> Path:
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as handle:
            handle.write(data)
    return Path(path)


def write_text_atomic(path, text: str) -> Path:
    return write_bytes_atomic(path, text.encode("utf-8"))
