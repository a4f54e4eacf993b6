"""Ctrl-C at a safe point: SIGINT held back while native libraries initialise.

A KeyboardInterrupt raised while Mitsuba's and Dr.Jit's extension modules are being imported (their
import runs Python code that can take the interrupt) or while a scene is being built leaves them half
initialised, and the process then aborts (measured: a SIGINT right after the render started ended in
SIGSEGV or SIGABRT instead of status 130). :func:`sigint_deferred` installs, for the ``with`` block, a
SIGINT handler that only notes the interrupt; at the end of the block the previous handler takes it.
"""

from __future__ import annotations

import signal
import threading
from contextlib import contextmanager

__all__ = ["sigint_deferred"]


@contextmanager
def sigint_deferred():
    """Defer SIGINT to the end of the ``with`` block (main thread only; elsewhere a no-op)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: caught.append((signum, frame)))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        if caught:
            if callable(previous):
                previous(*caught[0])
            elif previous == signal.SIG_DFL:
                signal.default_int_handler(*caught[0])
