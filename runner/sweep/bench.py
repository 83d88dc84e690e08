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


# ------------------------------------------------------------------ at scale (issue 23)
#: sweeps/random_1000.toml (the thesis' 25 s test length, dense recording) at this many runs
SCALE_RUNS = 2000
SCALE_SECONDS = 25.0
#: the order of the timed sweeps: each pair whose ratio is a target is adjacent in time, so a
#: load that changes during the measurement weighs on both alike
SCALE_CONFIGS = (("local", 1), ("dask", 1), ("dask", 2), ("local", 2))


def scale_spec(fmu=None, runs: int = SCALE_RUNS, stop_time: float = SCALE_SECONDS, seed: int | None = None):
    """sweeps/random_1000.toml with ``runs`` samples of ``stop_time`` seconds (its FMU, or ``fmu``)."""
    import dataclasses

    from ..common.paths import SWEEPS
    from .spec import load_spec

    overrides = {"samples": runs, "stop_time": stop_time, "seed": seed}
    spec = load_spec(SWEEPS / "random_1000.toml", overrides)
    return dataclasses.replace(spec, fmu=Path(fmu).resolve()) if fmu else spec


def _cpu_seconds(process) -> float:
    times = process.cpu_times()
    return times.user + times.system


def sweep_scaling(fmu=None, runs: int = SCALE_RUNS, stop_time: float = SCALE_SECONDS,
                  configs=SCALE_CONFIGS) -> dict:
    """Runs/s of one big sweep (``runs`` runs of random_1000.toml, ``stop_time`` s each) on the
    local pool and on a Dask LocalCluster with 1 and 2 workers, one after the other in
    :data:`SCALE_CONFIGS` order, each after a warm-up of 2 runs per worker on the same backend;
    the ratios the issue asks for; what each configuration's client process (the engine, and
    for Dask the scheduler) spent of a core; the workers' CPU seconds per run (the same for
    every configuration when the backend adds nothing inside the workers); the machine's load
    average at the start and the end (other processes take the cores a 2-worker sweep needs)."""
    import os

    import psutil

    from .backends import make_backend
    from .engine import run_sweep

    figures: dict = {"sweep_scale_runs": (runs, "runs"), "sweep_scale_run_seconds": (stop_time, "s"),
                     "sweep_scale_load_start": (os.getloadavg()[0], "load average (1 min)")}
    me = psutil.Process()
    with temporary_folder("kaxan-sweep-scale-") as tmp:
        for kind, workers in configs:
            name = f"sweep_scale_{kind}_{workers}w"
            backend = make_backend(workers, "local" if kind == "dask" else None)
            try:
                run_sweep(scale_spec(fmu, 2 * workers, stop_time, seed=99), Path(tmp) / f"warm-{kind}-{workers}",
                          backend, progress=False, batch=1)
                kids = [p for p in me.children(recursive=True)]
                cpu0, kids0 = _cpu_seconds(me), {p.pid: _cpu_seconds(p) for p in kids}
                res = run_sweep(scale_spec(fmu, runs, stop_time), Path(tmp) / f"{kind}-{workers}", backend,
                                progress=False)
                client = _cpu_seconds(me) - cpu0
                worker_cpu = 0.0
                for p in kids:
                    try:
                        worker_cpu += _cpu_seconds(p) - kids0[p.pid]
                    except psutil.Error:
                        pass
            finally:
                backend.close()
            if res.counts.get("ok", 0) != runs:
                raise RuntimeError(f"{kind} x{workers}: runs failed: {res.counts}")
            figures[f"{name}_runs_per_s"] = (res.runs_per_second, "runs/s")
            figures[f"{name}_utilisation"] = (res.utilisation, "busy fraction")
            figures[f"{name}_tasks"] = (res.tasks, "tasks")
            figures[f"{name}_client_cpu_percent"] = (100.0 * client / res.elapsed, "% of a core")
            figures[f"{name}_worker_cpu_ms_per_run"] = (1e3 * worker_cpu / runs, "ms/run")
    rate = {k: v[0] for k, v in figures.items() if k.endswith("_runs_per_s")}
    figures["sweep_scale_dask_2w_over_1w"] = (rate["sweep_scale_dask_2w_runs_per_s"]
                                              / rate["sweep_scale_dask_1w_runs_per_s"], "x (target >= 1.8)")
    figures["sweep_scale_dask_2w_over_local_2w"] = (rate["sweep_scale_dask_2w_runs_per_s"]
                                                    / rate["sweep_scale_local_2w_runs_per_s"], "x (target >= 0.85)")
    figures["sweep_scale_local_2w_over_1w"] = (rate["sweep_scale_local_2w_runs_per_s"]
                                               / rate["sweep_scale_local_1w_runs_per_s"], "x (what the cores gave)")
    figures["sweep_scale_load_end"] = (os.getloadavg()[0], "load average (1 min)")
    return figures


def measure_sweep_scaling(ctx) -> dict:
    """`kaxan bench` entry point: random_1000.toml at 2000 runs of 25 s (``--fmu``: that FMU)."""
    from ..common.paths import KAXAN_FMU, existing_fmu

    fmu = existing_fmu(ctx.fmu)
    return sweep_scaling(None if Path(fmu) == Path(KAXAN_FMU) else fmu)


#: the memory measurement's sweep: MassSpringDamper.fmu for 5 steps a run, two metrics
TINY_SPEC = """name = "tiny"
fmu = {fmu}
stop_time = 0.05
step = 0.01
sampling = "random"
samples = {samples}
seed = 3
[start]
controllerType = 3
[vary]
Kp = {{distribution = "uniform", low = 100.0, high = 500.0}}
Kd = {{distribution = "uniform", low = 10.0, high = 50.0}}
[[metric]]
name = "last_value"
signal = "x"
[[metric]]
name = "iae"
signal = "x"
setpoint = 1.0
"""


def _peak_rss_tree(argv: list[str], cwd: str, every: float = 0.05) -> tuple[float, float, float]:
    """(peak RSS of the process [MB], the largest peak RSS of one of its descendants [MB], wall
    time [s]) of ``python -m kaxan.runner.cli ARGV``, sampled every ``every`` seconds."""
    import subprocess
    import sys

    import psutil

    t0 = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "kaxan.runner.cli", *argv], cwd=cwd,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    top, kids = 0, {}
    try:
        me = psutil.Process(proc.pid)
        while proc.poll() is None:
            try:
                top = max(top, me.memory_info().rss)
                for p in me.children(recursive=True):
                    kids[p.pid] = max(kids.get(p.pid, 0), p.memory_info().rss)
            except psutil.Error:
                pass
            time.sleep(every)
    finally:
        if proc.poll() is None:
            proc.kill()
        err = proc.communicate()[1].decode(errors="replace").strip()
    if proc.returncode != 0:
        raise RuntimeError(f"kaxan {' '.join(argv[:2])} exited {proc.returncode}: {err[-300:]}")
    return top / 2**20, max(kids.values(), default=0) / 2**20, time.perf_counter() - t0


def sweep_memory(sizes=(10_000, 100_000), backend=("--dask", "local", "--workers", "2")) -> dict:
    """Peak resident memory of `kaxan sweep` (the client) and of its largest worker, for a sweep
    of each size in ``sizes`` (:data:`TINY_SPEC`: runs of a few steps, so 10^5 of them take a
    minute): results stream to the store, so the peaks do not grow with the number of runs."""
    import json

    from ..common.paths import FMUS

    fmu = FMUS / "MassSpringDamper.fmu"
    if not fmu.is_file():
        raise FileNotFoundError(f"{fmu} not found (kaxan build MassSpringDamper)")
    figures = {}
    with temporary_folder("kaxan-sweep-memory-") as tmp:
        spec = Path(tmp) / "tiny.toml"
        spec.write_text(TINY_SPEC.format(fmu=json.dumps(str(fmu)), samples=max(sizes)))
        for n in sizes:
            client, worker, wall = _peak_rss_tree(["sweep", str(spec), "--samples", str(n), *backend,
                                                   "--out", f"tiny-{n}", "--no-progress", "--no-table"], tmp)
            label = f"{n:.0e}".replace("+0", "").replace("+", "")
            figures[f"sweep_memory_{label}_client_peak_mb"] = (client, "MB")
            figures[f"sweep_memory_{label}_worker_peak_mb"] = (worker, "MB")
            figures[f"sweep_memory_{label}_wall_s"] = (wall, "s")
    small, big = (f"{n:.0e}".replace("+0", "").replace("+", "") for n in (min(sizes), max(sizes)))
    figures["sweep_memory_client_growth_mb"] = (figures[f"sweep_memory_{big}_client_peak_mb"][0]
                                                - figures[f"sweep_memory_{small}_client_peak_mb"][0],
                                                f"MB ({max(sizes)} runs vs {min(sizes)})")
    return figures


def measure_sweep_memory(ctx) -> dict:
    """`kaxan bench` entry point: 10^4 and 10^5 runs on a 2-worker Dask LocalCluster."""
    return sweep_memory()
