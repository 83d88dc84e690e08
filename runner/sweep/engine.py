"""Run a sweep: expand the spec, skip finished runs, farm batches out, store rows.

Usage::

    from kaxan.runner.sweep.spec import load_spec
    from kaxan.runner.sweep.backends import make_backend
    from kaxan.runner.sweep.engine import run_sweep

    spec = load_spec("sweeps/table_4_1.toml")
    backend = make_backend(workers=2)              # or make_backend(2, dask="local")
    try:
        result = run_sweep(spec, "sweep-results/table_4_1", backend)
    finally:
        backend.close()
    print(result.runs_per_second)

The same function drives every backend (:mod:`kaxan.runner.sweep.backends`).  Runs are
made one at a time from the spec (:class:`~kaxan.runner.sweep.spec.RunTable`) and their rows
go to the store's journal as each batch returns, so neither the runs nor the rows of a sweep
are held in memory (10^5 runs need what 10^3 do), and a killed sweep loses only the batches
in flight (``--resume``).

Batches (runs per task) are sized so that the per-task cost of a backend (a few milliseconds
of the client and scheduler on Dask) does not count, whatever the machine's load: the first
task of each worker is one run, then a task is about :data:`TASK_SECONDS` of the runs' mean
wall time, but at most 1/(:data:`GUIDE` x workers) of the runs left, so tasks shrink towards
the end and the workers finish together (guided self-scheduling, Polychronopoulos and Kuck
1987).  Two tasks per worker are in flight: a worker finds the next one waiting when it
finishes one.  ``--batch K`` (or the spec's ``batch``) fixes the size instead.
"""
from __future__ import annotations

import itertools
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from .spec import RunBatch, RunTable, SweepSpec
from .store import ResultStore, column_types
from .worker import make_job, release_job, run_batch


@dataclass
class SweepResult:
    new_runs: int                    # runs executed by this call
    elapsed: float                   # wall time of the execution phase [s]
    counts: dict = field(default_factory=dict)  # status -> number of rows (old + new)
    csv_path: Path | None = None
    parquet_path: Path | None = None
    busy: float = 0.0                # sum of the new runs' wall times inside the workers [s]
    workers: int = 1
    tasks: int = 0                   # tasks submitted by this call

    @property
    def rows(self) -> list[dict]:
        """Every row of the sweep (old + new), sorted by run id: read from the Parquet file
        when the sweep ends if there are at most :data:`ROWS_READ_AT_ONCE`, else when first
        asked for (a big sweep's summary does not need them; the file must still be there)."""
        if not hasattr(self, "_rows"):
            from .store import read_results

            self._rows = read_results(self.parquet_path)
        return self._rows

    @property
    def total(self) -> int:
        """Rows in the results (old + new)."""
        return sum(self.counts.values())

    @property
    def utilisation(self) -> float:
        """busy / (elapsed x workers): near 1 when the workers never wait for the engine."""
        return self.busy / (self.elapsed * self.workers) if self.elapsed > 0 else float("nan")

    @property
    def runs_per_second(self) -> float:
        return self.new_runs / self.elapsed if self.elapsed > 0 else float("nan")


#: a sweep of at most this many rows has them read at its end (SweepResult.rows)
ROWS_READ_AT_ONCE = 10_000
#: wall seconds of work per task once a run's cost is known
TASK_SECONDS = 1.0
#: a task takes at most 1/(GUIDE x workers) of the runs not yet submitted
GUIDE = 3
#: runs per task at most (the rows of a task travel back as one message)
MAX_BATCH = 2_000


class BatchSizer:
    """Runs per task (module docstring): ``fixed``, or guided and about TASK_SECONDS long."""

    def __init__(self, fixed: int | None = None):
        self.fixed = fixed
        self._wall, self._runs = 0.0, 0

    def learn(self, rows: list[dict]) -> None:
        """The wall times of finished runs (NaN for a failed task: not counted)."""
        for r in rows:
            if r["wall_time"] == r["wall_time"]:
                self._wall += r["wall_time"]
                self._runs += 1

    def size(self, left: int, workers: int) -> int:
        if self.fixed:
            return self.fixed
        guided = -(-left // (GUIDE * max(workers, 1)))
        if self._runs == 0:
            return 1                       # one run each until the first comes back
        mean = max(self._wall / self._runs, 1e-6)
        return max(1, min(guided, int(TASK_SECONDS / mean), MAX_BATCH))


def run_sweep(spec: SweepSpec, out: str | Path, backend, *, resume: bool = False,
              overwrite: bool = False, retry_failed: bool = False, batch: int | None = None,
              progress: bool = True, parquet_every: float = 5.0) -> SweepResult:
    job = make_job(spec)
    runs = RunTable(spec)
    types = column_types(runs, spec.swept_names, spec.metric_columns)
    meta = {"name": spec.name, "spec": str(spec.path) if spec.path else None,
            "spec_digest": spec.digest(), "fmu": str(spec.fmu), "fmu_sha256": job.fmu_sha256,
            "runs": len(runs)}
    try:
        store = ResultStore(out, types, meta, resume=resume, overwrite=overwrite,
                            retry_failed=retry_failed, parquet_every=parquet_every)
    except BaseException:
        release_job(job)
        raise
    job.table = runs.shape()        # the workers make the runs of a RunBatch from it
    new, busy, tasks = 0, 0.0, 0
    try:
        left = len(runs) - len(store.done_ids)        # runs not yet submitted
        todo = (i for i in range(len(runs)) if i not in store.done_ids)
        sizer = BatchSizer(batch or spec.batch)
        bar = _progress(len(runs), len(runs) - left, spec.name, progress)
        t_start = time.perf_counter()
        if left:
            handle = backend.share(job)
            pending: dict = {}

            def submit(b: RunBatch) -> None:
                nonlocal tasks
                pending[backend.submit(run_batch, handle, b)] = b
                tasks += 1

            while pending or left:
                workers = max(1, backend.capacity())
                while left and len(pending) < 2 * workers:
                    size = min(left, sizer.size(left, workers))
                    submit(runs.batch(list(itertools.islice(todo, size))))
                    left -= size
                done, _ = backend.wait_first(list(pending))
                for fut in done:
                    b = pending.pop(fut)
                    try:
                        rows = fut.result()
                    except Exception as exc:  # the worker itself failed (crash, lost)
                        if not b.retried:
                            # a crash takes its whole pool down: run each of these runs
                            # again on its own, once, so only the culprit is recorded failed
                            for i in b.ids:
                                again = runs.batch([i])
                                again.retried = True
                                submit(again)
                            continue
                        rows = [_failed_row(r, spec, exc) for r in runs.runs(b)]
                    store.append(rows)
                    sizer.learn(rows)
                    new += len(rows)
                    busy += sum(r["wall_time"] for r in rows if r["wall_time"] == r["wall_time"])
                    bar.update(len(rows))
        elapsed = time.perf_counter() - t_start
        bar.close()
    finally:
        try:
            store.close()
        finally:
            release_job(job)  # the workers hold their own extracted copies
    result = SweepResult(new, elapsed, dict(store.counts), store.csv_path, store.parquet_path, busy,
                         max(1, backend.capacity()), tasks)
    if result.total <= ROWS_READ_AT_ONCE:
        result.rows                      # read now: callers may remove the files
    return result


def _failed_row(run: dict, spec: SweepSpec, exc: BaseException) -> dict:
    row = dict(run)
    for c in spec.metric_columns:
        row[c] = float("nan")
    row.update(status="error", error=f"worker failed: {type(exc).__name__}: {exc}",
               wall_time=float("nan"), worker="")
    return row


class _NoBar:
    def update(self, n):
        pass

    def close(self):
        pass


def _progress(total: int, initial: int, name: str, enabled: bool):
    if not enabled:
        return _NoBar()
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, desc=name, unit="run", file=sys.stderr,
                dynamic_ncols=True, smoothing=0.1)
