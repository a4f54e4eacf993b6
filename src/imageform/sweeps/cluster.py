"""The Dask side of a sweep: a running scheduler reached with a bounded handshake, or local workers.

This is the only sweep module that imports Dask (``distributed``); the others import without it.

Local workers are a ``dask worker`` program started as a child process in a session of its own
(``python -m distributed.cli.dask_worker ADDRESS --nworkers N --nthreads 1``), connected to a
scheduler inside this process. So:

- the worker processes start from a clean ``__main__`` (the worker program's, not the caller's): a
  script that calls :func:`imageform.sweep` without an ``if __name__ == "__main__":`` guard is not run
  again in every worker, as it would be by :mod:`multiprocessing`'s ``spawn`` start method;
- a Ctrl-C at the terminal (SIGINT to the whole process group) reaches this process only, which stops
  the workers itself: one line, no worker tracebacks;
- a worker that dies is restarted by its nanny, and its case is rendered again.

References
----------
Dask distributed, "Worker" and "Nanny" (the nanny restarts a worker process that dies);
Python :mod:`multiprocessing`, "Safe importing of main module" (why ``spawn`` re-runs an unguarded script).
"""

from __future__ import annotations

import asyncio
import logging
import os
import signal
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

from distributed import Client, LocalCluster
from distributed.comm import connect
from distributed.diagnostics.plugin import WorkerPlugin

import imageform

from .plan import SweepError

__all__ = ["VariantPlugin", "CONNECT_TIMEOUT", "probe_scheduler", "connect_scheduler", "LocalWorkers",
           "quiet_dask_logs"]

CONNECT_TIMEOUT = 20.0
"""Seconds to reach a scheduler and hear it answer its identity (the TCP connect and Dask's handshake)."""
WORKER_START_TIMEOUT = 120.0
"""Seconds for the local workers to start and register (imports of Mitsuba included)."""


class VariantPlugin(WorkerPlugin):
    """Worker plugin: every worker process sets its Mitsuba variant once, before any task, and the number of
    Dr.Jit threads it may use (the cores of its machine shared among its workers)."""

    name = "imageform-variant"

    def __init__(self, variant: str, threads: int | None = None):
        self.variant = variant
        self.threads = threads

    def setup(self, worker=None):
        import drjit as dr
        import mitsuba as mi

        mi.set_variant(self.variant)
        if self.threads:
            dr.set_thread_count(self.threads)

    def teardown(self, worker=None):
        pass


def quiet_dask_logs(level=logging.CRITICAL) -> None:
    """Silence Dask's loggers (a shutdown after Ctrl-C or a lost worker logs tracebacks the user need not see)."""
    for name in ("distributed", "distributed.nanny", "distributed.scheduler", "distributed.worker",
                 "distributed.core", "distributed.comm", "distributed.client", "tornado"):
        logging.getLogger(name).setLevel(level)


async def _identity(address: str, timeout: float) -> dict:
    comm = await asyncio.wait_for(connect(address, timeout=timeout), timeout)
    try:
        await asyncio.wait_for(comm.write({"op": "identity"}), timeout)
        return await asyncio.wait_for(comm.read(), timeout)
    finally:
        comm.abort()


def probe_scheduler(address: str, timeout: float | None = None) -> dict:
    """The scheduler's identity, or a one-line :class:`SweepError` after at most about ``timeout`` seconds.

    Dask's own ``Client(address, timeout=...)`` bounds the TCP connect but not the handshake: a port that
    accepts connections and says nothing held it for more than 6 minutes. Here every step has a deadline,
    in an event loop of its own (so this works also where the caller runs one, as in Jupyter)."""
    timeout = CONNECT_TIMEOUT if timeout is None else timeout
    result = {}

    def run():
        try:
            result["identity"] = asyncio.run(_identity(address, timeout))
        except BaseException as error:  # noqa: BLE001 - reported below, in the caller's thread
            result["error"] = error

    thread = threading.Thread(target=run, name="imageform-scheduler-probe", daemon=True)
    thread.start()
    thread.join(timeout + 5.0)
    error = result.get("error")
    identity = result.get("identity")
    if identity is None or error is not None:
        why = "it did not answer" if error is None or isinstance(error, (TimeoutError, asyncio.TimeoutError)) \
            else f"{type(error).__name__}: {str(error).splitlines()[0] if str(error) else 'no reason given'}"
        raise SweepError(f"scheduler = {address!r}: no Dask scheduler answered within {timeout:g} s ({why}); "
                         "check the address and that `dask scheduler` runs there")
    if not isinstance(identity, dict) or identity.get("type") != "Scheduler":
        raise SweepError(f"scheduler = {address!r} answered, but is not a Dask scheduler ({identity!r:.80})")
    return identity


def connect_scheduler(address: str, timeout: float | None = None) -> Client:
    """A client of the running scheduler at ``address`` (probed first: see :func:`probe_scheduler`)."""
    timeout = CONNECT_TIMEOUT if timeout is None else timeout
    probe_scheduler(address, timeout)
    return Client(address, timeout=f"{timeout}s")


class LocalWorkers:
    """A scheduler in this process and ``workers`` worker processes (one thread each) in a session of their own;
    a context manager that yields a connected :class:`distributed.Client` and stops everything on exit."""

    def __init__(self, workers: int):
        self.workers = workers
        self.cluster = self.client = self.process = None
        self._log = None

    def __enter__(self) -> Client:
        quiet_dask_logs(logging.ERROR)
        # no dashboard, and the scheduler's HTTP routes on a free port: the default 8787 may be taken (by
        # another scheduler), which Dask reports as a warning on every sweep
        self.cluster = LocalCluster(n_workers=0, processes=False, protocol="tcp", host="127.0.0.1",
                                    scheduler_port=0, dashboard_address=None, silence_logs=logging.ERROR,
                                    scheduler_kwargs={"dashboard": False, "dashboard_address": "127.0.0.1:0"})
        address = self.cluster.scheduler_address

        env = dict(os.environ)
        here = str(Path(imageform.__file__).resolve().parents[1])
        env["PYTHONPATH"] = here + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
        self._log = tempfile.TemporaryFile(mode="w+")
        # --memory-limit 0: no per-worker share of the memory (Dask would pause or restart a worker above it);
        # the sweep bounded the number of workers by the memory its renders need before starting them
        self.process = subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_worker", address, "--nworkers", str(self.workers),
             "--nthreads", "1", "--no-dashboard", "--host", "127.0.0.1", "--death-timeout", "60",
             "--memory-limit", "0"],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=self._log, env=env, start_new_session=True)
        try:
            self.client = Client(address, timeout=f"{CONNECT_TIMEOUT}s")
            self.client.wait_for_workers(self.workers, timeout=WORKER_START_TIMEOUT)
        except (KeyboardInterrupt, SystemExit):
            self.__exit__(KeyboardInterrupt, None, None)
            raise
        except Exception:  # noqa: BLE001 - a worker program that did not start: its last line says why
            status = self.process.poll()
            self._log.seek(0)
            lines = [line.strip() for line in self._log.read().splitlines() if line.strip()]
            self.__exit__(None, None, None)
            raise SweepError(f"workers = {self.workers}: the local Dask workers did not start within "
                             f"{WORKER_START_TIMEOUT:g} s (exit status {status}): "
                             f"{lines[-1] if lines else 'no message'}") from None
        return self.client

    def __exit__(self, kind, error, traceback):
        if kind is not None:
            quiet_dask_logs()
        if self.client is not None:
            try:
                self.client.close(timeout=10)
            except Exception:  # noqa: BLE001, S110 - closing after a failure: the processes are stopped below
                pass
        if self.process is not None and self.process.poll() is None:
            self.process.terminate()          # the worker program closes its nannies and workers
            try:
                self.process.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(self.process.pid, signal.SIGKILL)   # its own session: only the processes it started
                self.process.wait(timeout=10)
        if self.cluster is not None:
            try:
                self.cluster.close(timeout=10)
            except Exception:  # noqa: BLE001, S110 - the scheduler of a closed sweep
                pass
        if self._log is not None:
            self._log.close()
        return False
