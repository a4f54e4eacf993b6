"""Ctrl-C at a safe point: SIGINT held back while native libraries initialise.

A KeyboardInterrupt raised while Mitsuba's and Dr.Jit's extension modules are being imported or a variant
is being set leaves them half initialised, and the process then crashes at exit (a segmentation fault
instead of status 130, measured: SIGINT right after the render started). :func:`sigint_deferred` blocks
SIGINT for such a section; a Ctrl-C that arrives meanwhile is delivered as soon as it ends.
"""

from __future__ import annotations

import signal
import threading
from contextlib import contextmanager

__all__ = ["sigint_deferred"]


@contextmanager
def sigint_deferred():
    """Hold SIGINT back for the ``with`` block (main thread only; elsewhere a no-op)."""
    if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "pthread_sigmask"):
        yield
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)
