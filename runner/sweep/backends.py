"""Execution backends for sweeps: a local process pool, Dask distributed, or in-process.

All three expose the same four calls, so :func:`kaxan.runner.sweep.engine.run_sweep`
has one code path::

    handle = backend.share(job)                   # ship the job once
    fut = backend.submit(run_batch, handle, runs)
    done, pending = backend.wait_first(futures)   # -> sets of futures
    backend.close()

* :class:`LocalBackend` -- ``concurrent.futures.ProcessPoolExecutor`` with
  ``workers`` spawned processes (``--workers N``).
* :class:`DaskBackend` -- ``distributed.Client``: ``"local"`` starts a
  ``LocalCluster`` of ``workers`` single-threaded worker processes bound to
  127.0.0.1; ``"tcp://host:port"`` connects to a running scheduler.  The job,
  FMU bytes included, is scattered (broadcast) once, so remote workers need
  only the ``runner`` package installed, not the FMU file (FMPy's
  ``parameter_variation.py`` does the same sweep with ``dask.delayed``).
* :class:`InlineBackend` -- runs batches in this process, for ``--workers 0``
  (debugging, profiling).

Each worker process keeps one extracted FMU and one instance (see
:mod:`kaxan.runner.sweep.worker`).
"""
from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import logging
import multiprocessing
import shutil

from ..common.errors import InputError
from ..common.osutil import private_tempdir


class LocalBackend:
    """Process pool on this machine."""

    kind = "local"

    def __init__(self, workers: int = 1):
        if workers < 1:
            raise InputError(f"--workers must be >= 1 for the process pool, got {workers}")
        self.workers = workers
        self._ctx = multiprocessing.get_context("spawn")  # safe next to threads (tqdm, Dask)
        self._pool = self._new_pool()

    def _new_pool(self):
        from .worker import stop_on_signals     # Ctrl-C: a worker removes its folder and ends

        return cf.ProcessPoolExecutor(max_workers=self.workers, mp_context=self._ctx,
                                      initializer=stop_on_signals)

    def share(self, job):
        return job

    def submit(self, fn, *args):
        try:
            return self._pool.submit(fn, *args)
        except cf.process.BrokenProcessPool:
            # a worker died (e.g. the FMU crashed the process): start a fresh pool
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = self._new_pool()
            return self._pool.submit(fn, *args)

    @staticmethod
    def wait_first(futures):
        return cf.wait(futures, return_when=cf.FIRST_COMPLETED)

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)

    def describe(self) -> str:
        return f"local process pool, {self.workers} worker(s)"


class DaskBackend:
    """Dask distributed: a LocalCluster (``address="local"``) or a running scheduler."""

    kind = "dask"

    def __init__(self, address: str = "local", workers: int = 1):
        import dask
        from distributed import Client, LocalCluster

        self.cluster = None
        self._scratch = None
        if address == "local":
            if workers < 1:
                raise InputError(f"--workers must be >= 1 with --dask local, got {workers}")
            # every temporary file of our cluster -- its dask-scratch-space, each worker's
            # extracted FMU -- goes into one folder of ours, removed at close however the
            # workers ended (a Ctrl-C reaches them too and ends them before their cleanup)
            self._scratch = private_tempdir("kaxan-dask-")
            try:
                # the workers' statistical profiler (a stack sample every 10 ms) and GIL monitor
                # slow a Python stepping loop by ~10 %: off for our own cluster
                with dask.config.set({"distributed.worker.profile.enabled": False,
                                      "distributed.admin.system-monitor.gil.enabled": False,
                                      "temporary-directory": self._scratch}):
                    self.cluster = LocalCluster(n_workers=workers, threads_per_worker=1,
                                                processes=True, host="127.0.0.1",
                                                dashboard_address="127.0.0.1:0", scheduler_port=0,
                                                local_directory=self._scratch,
                                                env={"TMPDIR": self._scratch},
                                                # its log is not ours to print (lost workers
                                                # after a Ctrl-C); failed runs are in the rows
                                                silence_logs=logging.CRITICAL)
                self.client = Client(self.cluster)
            except BaseException:
                if self.cluster is not None:
                    self.cluster.close()
                shutil.rmtree(self._scratch, ignore_errors=True)
                raise
        elif address.startswith(("tcp://", "tls://", "inproc://", "ws://", "wss://")):
            try:
                self.client = Client(address, timeout="20s")
            except OSError as exc:
                raise InputError(f"--dask {address}: cannot reach the scheduler: {exc}") from None
        else:
            raise InputError(f"--dask must be 'local' or a scheduler address like "
                             f"tcp://127.0.0.1:8786, got {address!r}")
        self.address = address
        self.workers = len(self.client.scheduler_info()["workers"])

    def share(self, job):
        # ship the FMU itself (or the system's files): remote workers may not see this file system
        from .worker import job_payload

        shipped = dataclasses.replace(job, fmu_bytes=job_payload(job))
        return self.client.scatter(shipped, broadcast=True, hash=False)

    def submit(self, fn, *args):
        return self.client.submit(fn, *args, pure=False)

    @staticmethod
    def wait_first(futures):
        from distributed import wait

        done, pending = wait(list(futures), return_when="FIRST_COMPLETED")
        return set(done), set(pending)

    def close(self) -> None:
        try:
            self.client.close()
        finally:
            try:
                if self.cluster is not None:
                    self.cluster.close()
            finally:
                if self._scratch is not None:
                    shutil.rmtree(self._scratch, ignore_errors=True)

    def describe(self) -> str:
        where = "LocalCluster on 127.0.0.1" if self.cluster is not None else self.address
        return f"Dask distributed ({where}), {self.workers} worker(s)"


class _Done:
    """A completed future for InlineBackend."""

    def __init__(self, fn, args):
        try:
            self._value, self._exc = fn(*args), None
        except BaseException as exc:  # noqa: BLE001 - re-raised by result()
            self._value, self._exc = None, exc

    def result(self):
        if self._exc is not None:
            raise self._exc
        return self._value


class InlineBackend:
    """Run batches in this process, one at a time."""

    kind = "inline"
    workers = 0

    def share(self, job):
        return job

    def submit(self, fn, *args):
        return _Done(fn, args)

    @staticmethod
    def wait_first(futures):
        return set(futures), set()

    def close(self) -> None:
        # as a pool's worker processes do when they exit: free this process's FMU
        # instances and delete their extracted copies
        from .worker import _close_sessions

        _close_sessions()

    def describe(self) -> str:
        return "in-process (no workers)"


def make_backend(workers: int = 1, dask: str | None = None):
    """The backend for the CLI options ``--workers N`` and ``--dask ADDRESS``."""
    if dask:
        return DaskBackend(dask, workers)
    if workers == 0:
        return InlineBackend()
    return LocalBackend(workers)
