"""Sweep throughput (runs/s) for `kaxan bench`: 1 and 2 workers, local pool and Dask.

Usage::

    from kaxan.runner.sweep.bench import sweep_throughput
    figs = sweep_throughput("fmus/KaxanROV.fmu", runs=40)
    # {'sweep_local_1w_runs_per_s': (12.3, 'runs/s'), ..., 'sweep_run_seconds': (5.0, 's')}

    # in runner/bench.py (its registry):
    register("sweep_throughput", "kaxan.runner.sweep.bench:measure_sweep_throughput",
             "kaxan sweep runs/s, 1 and 2 workers, local process pool and Dask LocalCluster")

Each configuration first runs a warm-up sweep of 2 runs per worker (worker
start, FMU extraction and instantiation happen there) and then the timed
random sweep of ``runs`` runs on the same backend: the figure is the steady
state throughput of :func:`kaxan.runner.sweep.engine.run_sweep`, with the time to
start the backend reported separately.  The sweep varies the depth gains of
KaxanROV.fmu (or the PID gains of MassSpringDamper.fmu, or of any FMU with
parameters Kp, Kd and output x).
"""
from __future__ import annotations

import time
from pathlib import Path

from ..common.osutil import temporary_folder

CONFIGS = (("local", 1), ("local", 2), ("dask", 1), ("dask", 2))


def bench_spec_dict(fmu: str | Path, runs: int, stop_time: float, step: float, seed: int = 1) -> dict:
    """A random sweep spec (as a dict) suited to the FMU's interface."""
    from fmpy import read_model_description

    names = {v.name for v in read_model_description(str(fmu)).modelVariables}
    raw = {"name": "bench", "fmu": str(Path(fmu).resolve()), "stop_time": stop_time, "step": step,
           "sampling": "random", "samples": runs, "seed": seed}
    if {"depth_Kp", "depth_Kd", "z", "depth_ref"} <= names:  # KaxanROV (thesis ch. 4 set-up)
        from ..formats.scenario import default_scenario

        # thesis test-mode commands (Z_d = 5 m, V1 = V2 = 2.5 V), heading hold off as in ch. 4
        raw["start"] = {**default_scenario("test").inputs, "heading_hold": False}
        raw["vary"] = {"depth_Kp": {"distribution": "uniform", "low": 5.0, "high": 200.0},
                       "depth_Kd": {"distribution": "uniform", "low": 0.0, "high": 100.0}}
        signal, setpoint = "z", "depth_ref"
    elif {"Kp", "Kd", "x"} <= names:
        if "controllerType" in names:
            raw["start"] = {"controllerType": 3}
        raw["vary"] = {"Kp": {"distribution": "uniform", "low": 100.0, "high": 500.0},
                       "Kd": {"distribution": "uniform", "low": 10.0, "high": 50.0}}
        signal, setpoint = "x", ("x_d" if "x_d" in names else 1.0)
    else:
        raise ValueError(f"{fmu}: no depth_Kp/depth_Kd/z nor Kp/Kd/x to sweep for the benchmark")
    raw["metric"] = [{"name": n, "signal": signal, "setpoint": setpoint}
                     for n in ("rise_time", "settling_time", "overshoot", "iae")]
    return raw


def sweep_throughput(fmu: str | Path = "fmus/KaxanROV.fmu", runs: int = 40, stop_time: float = 5.0,
                     step: float = 0.01, configs=CONFIGS, batch: int | None = None) -> dict:
    """Runs/s of `kaxan sweep` per backend and worker count.

    Returns ``{figure: (value, unit)}`` with, for each (backend, workers) in
    ``configs``: ``sweep_<backend>_<n>w_runs_per_s`` and
    ``sweep_<backend>_<n>w_startup_s`` and ``sweep_<backend>_<n>w_utilisation`` (sum of
    the runs' wall times inside the workers / (elapsed x workers): below 1 when
    workers idle waiting for tasks; CPU contention slows the runs instead), plus ``sweep_run_seconds`` (simulated
    seconds per run) and ``sweep_runs`` (timed runs per configuration).
    """
    from .backends import make_backend
    from .engine import run_sweep
    from .spec import parse_spec

    fmu = Path(fmu)
    if not fmu.is_file():
        raise FileNotFoundError(f"FMU not found: {fmu} (build it with `kaxan build`)")
    figures: dict = {"sweep_runs": (runs, "runs"), "sweep_run_seconds": (stop_time, "s")}
    with temporary_folder("kaxan-sweep-bench-") as tmp:
        for kind, workers in configs:
            t0 = time.perf_counter()
            backend = make_backend(workers, "local" if kind == "dask" else None)
            try:
                warm = parse_spec(bench_spec_dict(fmu, 2 * workers, stop_time, step, seed=99))
                run_sweep(warm, Path(tmp) / f"warm-{kind}-{workers}", backend, progress=False,
                          batch=1)
                startup = time.perf_counter() - t0
                spec = parse_spec(bench_spec_dict(fmu, runs, stop_time, step))
                res = run_sweep(spec, Path(tmp) / f"{kind}-{workers}", backend, progress=False,
                                batch=batch)
            finally:
                backend.close()
            if res.counts.get("ok", 0) != runs:
                raise RuntimeError(f"{kind} x{workers}: runs failed: {res.counts}")
            figures[f"sweep_{kind}_{workers}w_runs_per_s"] = (res.runs_per_second, "runs/s")
            figures[f"sweep_{kind}_{workers}w_startup_s"] = (startup, "s")
            figures[f"sweep_{kind}_{workers}w_utilisation"] = (res.utilisation, "busy fraction")
    return figures


def measure_sweep_throughput(ctx) -> dict:
    """`kaxan bench` entry point: ctx.fmu (looked up as bench does), ctx.step; 5 simulated
    seconds per run."""
    from ..common.paths import existing_fmu

    return sweep_throughput(existing_fmu(ctx.fmu), runs=40, stop_time=5.0, step=ctx.step)
