"""Execution backends for sweeps: a local process pool, Dask distributed, or in-process.

All three expose the same calls, so :func:`kaxan.runner.sweep.engine.run_sweep`
has one code path::

    handle = backend.share(job)                   # ship the job once
    fut = backend.submit(run_batch, handle, runs)
    done, pending = backend.wait_first(futures)   # -> sets of futures
    backend.capacity()                            # batches it runs at once (workers x threads)
    backend.close()

* :class:`LocalBackend` -- ``concurrent.futures.ProcessPoolExecutor`` with
  ``workers`` spawned processes (``--workers N``).
* :class:`DaskBackend` -- ``distributed.Client``: ``"local"`` starts a
  ``LocalCluster`` of ``workers`` single-threaded worker processes bound to
  127.0.0.1; ``"tcp://host:port"`` connects to a running scheduler, a path ending in
  ``.json`` to the one a ``--scheduler-file`` names (``dask-scheduler``, ``dask-worker``,
  dask-jobqueue).  The job, FMU bytes included, is scattered (broadcast) once, so the workers
  need only this package installed (the same version: checked when connecting), not the FMU
  file nor this checkout (FMPy's ``parameter_variation.py`` does the same sweep with
  ``dask.delayed``).
* :class:`InlineBackend` -- runs batches in this process, for ``--workers 0``
  (debugging, profiling).

Each worker process (each thread of a multi-threaded Dask worker) keeps one extracted FMU and
one instance (see :mod:`kaxan.runner.sweep.worker`).
"""
from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import logging
import multiprocessing
import shutil
import time

from ..common.errors import InputError
from ..common.osutil import private_tempdir

#: our LocalCluster's housekeeping at intervals that cost its processes ~1.5 % of a core
#: instead of ~9 % (measured idle, 2 workers: the event loops' 20 ms tick, the 0.5 s system
#: monitor, the nannies' 0.1 s memory monitor, work stealing every 0.1 s), CPU a 2-core
#: machine's workers get back; the statistical profiler (a stack sample every 10 ms) and the
#: GIL monitor slow a Python stepping loop by ~10 %: off.  The tasks are queued on the
#: scheduler (distributed's default), so no work is there to steal.
LOCAL_CLUSTER_CONFIG = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.system-monitor.gil.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.scheduler.work-stealing": False,
}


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

    def capacity(self) -> int:
        return self.workers

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)

    def describe(self) -> str:
        return f"local process pool, {self.workers} worker(s)"


class DaskBackend:
    """Dask distributed: a LocalCluster (``address="local"``), a running scheduler
    (``tcp://host:port``) or the one a scheduler file names (``path.json``)."""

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
                with dask.config.set({**LOCAL_CLUSTER_CONFIG, "temporary-directory": self._scratch}):
                    # the scheduler's HTTP server (health, metrics; no dashboard) on a free port
                    # of 127.0.0.1, not on 8787 that another cluster may hold
                    self.cluster = LocalCluster(n_workers=workers, threads_per_worker=1,
                                                processes=True, host="127.0.0.1",
                                                dashboard_address=None, scheduler_port=0,
                                                scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
                                                local_directory=self._scratch,
                                                env={"TMPDIR": self._scratch},
                                                # its log is not ours to print (lost workers
                                                # after a Ctrl-C); failed runs are in the rows
                                                silence_logs=logging.CRITICAL)
                # results straight from the worker that holds them, not relayed by the scheduler
                self.client = Client(self.cluster, direct_to_workers=True)
                # the scheduler runs in this process and hooks a diagnosis (a psutil call, a log
                # line we silence) into every full garbage collection; a SIGTERM or Ctrl-C that
                # arrives inside that gc callback is an exception Python ignores and prints
                # ("Exception ignored in ... GCDiagnosis._gc_callback"), not the end of the sweep
                from distributed.gc import disable_gc_diagnosis

                disable_gc_diagnosis(force=True)
            except BaseException:
                if self.cluster is not None:
                    self.cluster.close()
                shutil.rmtree(self._scratch, ignore_errors=True)
                raise
        elif address.startswith(("tcp://", "tls://", "inproc://", "ws://", "wss://")):
            self.client = self._connect(address, lambda: Client(address, timeout="20s"))
        elif address.endswith(".json"):
            import os

            if not os.path.isfile(address):
                raise InputError(f"--dask {address}: no such scheduler file (dask-scheduler "
                                 "--scheduler-file writes it)")
            self.client = self._connect(address, lambda: Client(scheduler_file=address, timeout="20s"))
        else:
            raise InputError(f"--dask must be 'local', a scheduler address like "
                             f"tcp://127.0.0.1:8786 or a scheduler file (.json), got {address!r}")
        self.address = address
        self._capacity, self._checked = 0, 0.0
        if self.cluster is None:
            self._check_workers()

    @staticmethod
    def _connect(address: str, connect):
        try:
            return connect()
        except (OSError, TimeoutError) as exc:
            raise InputError(f"--dask {address}: cannot reach the scheduler: {exc}") from None

    def _check_workers(self) -> None:
        """Every worker there now must run this version of the package (it unpickles our
        jobs and runs our code); one line naming the first that does not."""
        from ..fmi.interface import DISTRIBUTION, package_version

        ours = package_version()
        answers = self.client.run(package_version, on_error="return")
        for worker, answer in sorted(answers.items()):
            if isinstance(answer, BaseException):
                self.close()
                raise OSError(f"--dask {self.address}: worker {worker} cannot run the sweep "
                              f"({type(answer).__name__}: {answer}); install this package "
                              f"({DISTRIBUTION} {ours}) in the workers' environment")
            if answer != ours:
                self.close()
                raise OSError(f"--dask {self.address}: worker {worker} has version {answer} of "
                              f"this package, the client {ours}: install the same version there")

    def capacity(self) -> int:
        """Threads of the cluster's workers (looked up again at most once a second: workers
        that join a running sweep get work)."""
        now = time.monotonic()
        if now - self._checked >= 1.0:
            workers = self.client.scheduler_info()["workers"].values()
            self._capacity = sum(w.get("nthreads", 1) for w in workers)
            self._checked = now
        return self._capacity

    @property
    def workers(self) -> int:
        return self.capacity()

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
        return f"Dask distributed ({where}), {self.capacity()} worker thread(s)"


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

    @staticmethod
    def capacity() -> int:
        return 1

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
