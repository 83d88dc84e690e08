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

The same function drives every backend (:mod:`kaxan.runner.sweep.backends`).  At
most ``2 x workers`` batches are in flight; rows are appended to the store as
each batch returns, so a killed sweep loses only the batches in flight.
"""
from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from .spec import SweepSpec, expand
from .store import ResultStore, column_types
from .worker import make_job, release_job, run_batch


@dataclass
class SweepResult:
    rows: list[dict]                 # every row of the sweep (old + new), sorted by run id
    new_runs: int                    # runs executed by this call
    elapsed: float                   # wall time of the execution phase [s]
    counts: dict = field(default_factory=dict)  # status -> number of rows
    csv_path: Path | None = None
    parquet_path: Path | None = None
    busy: float = 0.0                # sum of the new runs' wall times inside the workers [s]
    workers: int = 1

    @property
    def utilisation(self) -> float:
        """busy / (elapsed x workers): near 1 when the workers never wait for the engine."""
        return self.busy / (self.elapsed * self.workers) if self.elapsed > 0 else float("nan")

    @property
    def runs_per_second(self) -> float:
        return self.new_runs / self.elapsed if self.elapsed > 0 else float("nan")


def auto_batch(n_runs: int, workers: int) -> int:
    """Runs per task: enough to amortise the per-task overhead (~1 ms on Dask),
    small enough to keep every worker busy and lose little on a kill."""
    return max(1, min(16, n_runs // (max(workers, 1) * 20)))


def run_sweep(spec: SweepSpec, out: str | Path, backend, *, resume: bool = False,
              overwrite: bool = False, retry_failed: bool = False, batch: int | None = None,
              progress: bool = True, parquet_every: float = 5.0) -> SweepResult:
    job = make_job(spec)
    runs = expand(spec)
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
    try:
        todo = [r for r in runs if r["run_id"] not in store.done_ids]
        workers = max(1, getattr(backend, "workers", 1))
        size = batch or spec.batch or auto_batch(len(todo), workers)
        batches = [todo[i:i + size] for i in range(0, len(todo), size)]
        bar = _progress(len(runs), len(runs) - len(todo), spec.name, progress)
        t_start = time.perf_counter()
        new, busy = 0, 0.0
        if batches:
            handle = backend.share(job)
            window = 2 * workers
            pending: dict = {}
            queue = iter(batches)
            exhausted = False
            while pending or not exhausted:
                while not exhausted and len(pending) < window:
                    b = next(queue, None)
                    if b is None:
                        exhausted = True
                        break
                    pending[backend.submit(run_batch, handle, b)] = b
                if not pending:
                    break
                done, _ = backend.wait_first(list(pending))
                for fut in done:
                    b = pending.pop(fut)
                    try:
                        rows = fut.result()
                    except Exception as exc:  # the worker itself failed (crash, lost)
                        if len(b) > 1 or not b[0].get("_retried"):
                            # a crash takes its whole pool down: run each of these runs
                            # again on its own, once, so only the culprit is recorded failed
                            for r in b:
                                if not r.get("_retried"):
                                    r = dict(r, _retried=True)
                                    pending[backend.submit(run_batch, handle, [r])] = [r]
                                else:
                                    store.append([_failed_row(r, spec, exc)])
                                    new += 1
                                    bar.update(1)
                            continue
                        rows = [_failed_row(r, spec, exc) for r in b]
                    for r in rows:
                        r.pop("_retried", None)
                    store.append(rows)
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
    rows = sorted(store.rows, key=lambda r: r["run_id"])
    counts: dict = {}
    for r in rows:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    return SweepResult(rows, new, elapsed, counts, store.csv_path, store.parquet_path, busy,
                       workers)


def _failed_row(run: dict, spec: SweepSpec, exc: BaseException) -> dict:
    row = {k: v for k, v in run.items() if k != "_retried"}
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
