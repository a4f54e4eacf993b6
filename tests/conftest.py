"""Shared test settings: one BLAS thread, hypothesis profiles (fixed seed in CI), renders shared between tests.

OpenBLAS's threads and Dr.Jit's thread pool compete for the cores once Mitsuba is imported: measured on
2 cores, a complex matrix-vector product took 4x, and ``diffraction.circular_aperture_psf`` on 10^4 radii
0.34 s with one BLAS thread against 5.3 s with OpenBLAS's default. The tests run with one BLAS thread (set
before numpy is imported; subprocesses inherit it); the numbers are the same, the matrices here are small.
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import pytest  # noqa: E402
from hypothesis import settings  # noqa: E402

settings.register_profile("ci", derandomize=True, max_examples=60, deadline=None)
settings.register_profile("dev", max_examples=100, deadline=None)
settings.load_profile("ci" if os.environ.get("CI") else "dev")


@pytest.fixture(scope="session")
def render_once():
    """Share a render between tests: ``render_once(key, make)`` calls ``make()`` the first time a key is asked
    for in the session and returns that result every time (treat it as read-only: copy before changing it).

    A key names everything the render depends on, e.g. ``("radiometry", "thin_lens", spp, seed)``.
    """
    cache = {}

    def get(key, make):
        if key not in cache:
            cache[key] = make()
        return cache[key]

    return get


@pytest.fixture
def cli_in_process():
    """Run the ``imageform`` command in this process: ``cli_in_process(*args)`` calls
    :func:`imageform.cli.main` (what the program calls) with stdout and stderr captured, and returns a
    :class:`subprocess.CompletedProcess` like ``subprocess.run(..., capture_output=True, text=True)`` does.

    Saves a fresh interpreter and Mitsuba's import (about 0.5 s to 2 s on 2 cores) for checks of what the
    command prints and writes; the program itself (``python -m imageform``, its exit status, a Ctrl-C) stays
    tested in subprocesses. The SIGINT handler and ``warnings.showwarning`` that ``main`` installs are restored.
    """
    import contextlib
    import io
    import signal
    import subprocess
    import warnings

    from imageform.cli import main

    def run(*args):
        argv = [str(a) for a in args]
        out, err = io.StringIO(), io.StringIO()
        handler, showwarning = signal.getsignal(signal.SIGINT), warnings.showwarning
        try:
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                try:
                    status = main(argv)
                except SystemExit as stop:              # argparse: --help, a bad option
                    status = stop.code if isinstance(stop.code, int) else (0 if stop.code is None else 1)
        finally:
            signal.signal(signal.SIGINT, handler)
            warnings.showwarning = showwarning
        return subprocess.CompletedProcess(["imageform", *argv], status, out.getvalue(), err.getvalue())

    return run
