"""`kaxan bench`: a small registry of named performance measurements.

Examples::

    kaxan bench                          # every registered measurement
    kaxan bench --only fmu_vs_numpy      # one of them
    kaxan bench --only loop_overhead     # runner cost per step beside the FMU's doStep
    kaxan bench --list                   # the registered names
    kaxan bench --json out/bench.json    # also write the figures as JSON

May import anything (a top-level tool, like runner/cli.py). The FMU speed measurements are in
``fmu`` (issue 11), the Python peers of the FMU in ``peers``.

Adding a measurement is one line at the bottom of this file::

    register("big_telemetry", "kaxan.runner.bench:measure_big_telemetry",
         "peak memory of kaxan plot / view --replay on a 1e6-row telemetry CSV (vs 1000 rows)")
register("viewer_fps", "kaxan.viewer.bench:orbit_fps", "viewer frames/s, offscreen", unit="frames/s")

The target is ``"module:function"`` (imported only when it runs).  A function
with a ``ctx`` parameter gets the :class:`BenchContext`, one without parameters is
called bare.  It returns ``{figure_name: (value, unit)}``, or a single number that
is reported under the measurement's name with ``unit``.  A function that raises is
reported as failed and the others still run; an unknown ``--only`` name is
reported with the list of registered ones.  The exit status is the number of
failures (unknown names included), at most 255.
"""
from __future__ import annotations

import importlib
import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from ..common.osutil import temporary_folder
from ..common.paths import KAXAN_FMU, shown

DEFAULT_FMU = KAXAN_FMU      # the shipped one, wherever the package is installed


def bench_inputs() -> dict:
    """Every FMU input of the thesis test mode (kaxan.runner.formats.scenario.default_scenario("test"))."""
    from ..formats.scenario import default_scenario

    return default_scenario("test").all_inputs()


@dataclass
class BenchContext:
    fmu: str | Path = DEFAULT_FMU
    seconds: float = 10.0      # simulated seconds per stepping measurement
    realtime_seconds: float = 5.0
    step: float = 0.01         # thesis test mode: 10 ms communication steps
    csv_rows: int = 1_000_000  # rows of the telemetry file of measure_big_telemetry
    baseline_fmu: str | None = None   # fmu_speed: the same figures of this FMU, and the ratios
    soak_steps: int = 1_000_000        # soak: paced steps (a day of training)
    soak_speed: float = 20.0           # soak: times real time
    soak_stand_in: bool = False        # soak: a stand-in window even with a display
    load_seconds: float = 60.0  # centre_load: wall seconds of the stations' load
    postgres_url: str | None = None   # centre_load: a PostgreSQL server (else $KAXAN_TEST_POSTGRES_URL)


# name -> (target "module:function", description, unit of a single-number result)
MEASUREMENTS: dict[str, tuple[str, str, str]] = {}


def register(name: str, target: str, description: str, unit: str = "") -> None:
    """Add a named measurement (see module docstring)."""
    if ":" not in target:
        raise ValueError(f"bench target must be 'module:function', got {target!r}")
    MEASUREMENTS[name] = (target, description, unit)


def _call(func, ctx: BenchContext):
    import inspect

    params = inspect.signature(func).parameters
    return func(ctx) if "ctx" in params else func()


def _resolve(target: str):
    module, _, func = target.partition(":")
    return getattr(importlib.import_module(module), func)


def fmu_path(ctx: BenchContext) -> Path:
    """ctx.fmu as given, else the shipped file it names; FileNotFoundError if absent."""
    from ..common.paths import existing_fmu

    return existing_fmu(ctx.fmu)


def measure_fmu_vs_numpy(ctx: BenchContext) -> dict:
    """Steps/s of the FMU and of kaxan.runner.thesis.reference_model's numpy RK4, both at ctx.step.

    Each step in both loops: set the inputs, advance one communication step, read all
    34 outputs -- what the real-time loop does.  Same simulated span, same run.
    """
    from ..fmi.session import OUTPUTS, FMUSession
    from ..thesis.reference_model import KaxanReference, RK4Stepper, parameters_from_fmu

    path = fmu_path(ctx)
    n = int(round(ctx.seconds / ctx.step))
    inputs = bench_inputs()
    with FMUSession(path, step_size=ctx.step) as fmu:
        set_inputs = fmu.setter(tuple(inputs))
        values = tuple(inputs.values())
        read = fmu.reader(OUTPUTS)
        t0 = time.perf_counter()
        for _ in range(n):
            set_inputs(values)
            fmu.step()
            read()
        fmu_wall = time.perf_counter() - t0
        z_fmu = fmu.get("z")
    stepper = RK4Stepper(KaxanReference(parameters_from_fmu(str(path))), step_size=ctx.step)
    t0 = time.perf_counter()
    for _ in range(n):
        stepper.do_step(inputs)
        stepper.outputs()
    np_wall = time.perf_counter() - t0
    z_np = stepper.outputs()["z"]
    fmu_rate, np_rate = n / fmu_wall, n / np_wall
    return {
        "fmu_steps_per_s": (fmu_rate, "steps/s"),
        "numpy_steps_per_s": (np_rate, "steps/s"),
        "fmu_over_numpy": (fmu_rate / np_rate, "x"),
        "fmu_realtime_factor": (fmu_rate * ctx.step, "x real time"),
        "z_end_fmu": (z_fmu, "m"),
        "z_end_numpy": (z_np, "m"),
    }


def measure_loop_overhead(ctx: BenchContext) -> dict:
    """Wall time per step of the real loop (kaxan.runner.live.app, test mode, unpaced, telemetry,
    the stream to a listening socket and the instructor's port, as `kaxan run --test --headless
    --speed 0` has them)
    beside the FMU calls it cannot avoid, interleaved three times (the medians): fmi2DoStep
    alone, and set inputs + doStep + read the 34 outputs.  runner_overhead_us = loop - that FMU
    work; runner_overhead_cpu_us the same in CPU time (this process: with its threads);
    runner_overhead_full_stream_us with every state of the stream sent (no wall-time cap);
    runner_overhead_no_instruments_us without the pilot's instruments (the run of 0.2.0).
    The loop flies its unpaced steps in blocks (kaxan.runner.live.app.BLOCK_STEPS) and does not
    set inputs again that did not change, which the FMU figure sets every step;
    runner_overhead_one_by_one_us is the same loop one step at a time (``block_steps = 1``, the
    loop of 0.3.0) and loop_blocks_speedup its cost beyond the FMU over the blocks'."""
    import socket
    import statistics

    from ..live.app import BLOCK_STEPS, DEFAULT_STREAM_WALL_RATE, INPUT_NAMES, RunConfig, Simulator
    from ..live.instructor import InstructorPort
    from ..fmi.session import OUTPUTS, FMUSession
    from ..formats.scenario import default_scenario

    path = fmu_path(ctx)
    n = int(round(ctx.seconds / ctx.step))
    inputs = bench_inputs()
    values = [inputs[name] for name in INPUT_NAMES]
    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    rx.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 22)
    rx.bind(("127.0.0.1", 0))
    rx.setblocking(False)

    def fmu_calls():
        with FMUSession(path, step_size=ctx.step) as fmu:
            set_inputs, read = fmu.setter(INPUT_NAMES), fmu.reader(OUTPUTS)
            set_inputs(values)
            t0 = time.perf_counter()
            for _ in range(n):
                fmu.step()
            do_step = (time.perf_counter() - t0) / n
            fmu.reset()
            c0, t0 = time.process_time(), time.perf_counter()
            for _ in range(n):
                set_inputs(values)
                fmu.step()
                read()
            return do_step, (time.perf_counter() - t0) / n, (time.process_time() - c0) / n

    def loop(wall_rate, instruments=True, block_steps=BLOCK_STEPS):
        sc = default_scenario("test")
        sc.step = ctx.step
        if not instruments:               # the loop as it was before the pilot's instruments (0.3.0)
            from ..formats.sensors import SensorConfig
            sc.sensors = SensorConfig(on=False)
        # the instructor's port that every kaxan run opens (no console on it)
        port = InstructorPort("127.0.0.1", 0, log=lambda m: None)
        with temporary_folder("kaxan-bench-") as tmp:
            cfg = RunConfig(fmu=path, scenario=sc, speed=0.0, duration=n * ctx.step,
                            telemetry=Path(tmp) / "bench.csv", stream=rx.getsockname(),
                            stream_wall_rate=wall_rate, use_input=False, quiet=True, block_steps=block_steps,
                            instructor=port)
            sim = Simulator(cfg, log=lambda m: None)
            try:
                c0, t0 = time.process_time(), time.perf_counter()
                res = sim.run()
                wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            finally:
                sim.close()
                port.close()
        try:
            while True:
                rx.recv(4096)
        except BlockingIOError:
            pass
        return wall / max(res.steps, 1), cpu / max(res.steps, 1)

    rounds = {"do_step": [], "io": [], "loop": [], "cpu": [], "full": [], "bare": [], "io_cpu": [], "single": []}
    try:
        for _ in range(3):
            do_step, io, io_cpu = fmu_calls()
            rounds["io_cpu"].append(io_cpu)
            rounds["do_step"].append(do_step)
            rounds["io"].append(io)
            wall, cpu = loop(DEFAULT_STREAM_WALL_RATE)
            rounds["loop"].append(wall)
            rounds["cpu"].append(cpu)
            rounds["full"].append(loop(None)[0])
            rounds["bare"].append(loop(DEFAULT_STREAM_WALL_RATE, instruments=False)[0])
            rounds["single"].append(loop(DEFAULT_STREAM_WALL_RATE, block_steps=1)[0])
    finally:
        rx.close()
    med = {k: statistics.median(v) for k, v in rounds.items()}
    return {
        "loop_us_per_step": (med["loop"] * 1e6, "us/step"),
        "fmu_do_step_us": (med["do_step"] * 1e6, "us/step"),
        "fmu_set_step_get_us": (med["io"] * 1e6, "us/step"),
        "runner_overhead_us": ((med["loop"] - med["io"]) * 1e6, "us/step"),
        "runner_overhead_cpu_us": ((med["cpu"] - med["io_cpu"]) * 1e6, "us/step"),
        "runner_overhead_full_stream_us": ((med["full"] - med["io"]) * 1e6, "us/step"),
        "runner_overhead_no_instruments_us": ((med["bare"] - med["io"]) * 1e6, "us/step"),
        "runner_overhead_x_fmu": ((med["loop"] - med["io"]) / med["io"], "x fmu_set_step_get"),
        "runner_overhead_one_by_one_us": ((med["single"] - med["io"]) * 1e6, "us/step"),
        "loop_blocks_speedup": ((med["single"] - med["io"]) / (med["loop"] - med["io"]), "x"),
    }


def _minimal_loop_cpu(path, step: float, steps: int, stream_every: int = 1) -> float:
    """CPU share [% of a core] of the least a Python runner loop does at 1/step Hz: the same
    Pacer, set the 11 inputs, fmi2DoStep, get the 32 outputs (FMUSession's fast path) and send
    one state datagram of them every ``stream_every`` steps; no input devices, judging or
    telemetry. On a virtual machine
    every step starts with cold caches after the sleep, which costs far more than the warm
    work (kaxan bench realtime_lateness: rt_loop_work_warm_percent); this is the floor."""
    import socket
    import struct

    from ..fmi.session import OUTPUTS, FMUSession
    from ..formats.scenario import default_scenario
    from ..formats.stream import DEFAULT_HOST
    from ..live.app import INPUT_NAMES
    from ..live.realtime import Pacer

    inputs = default_scenario("test").all_inputs()
    values = [inputs[n] for n in INPUT_NAMES]
    pack = struct.Struct(f"<I{len(OUTPUTS)}d").pack
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock, \
            FMUSession(path, step_size=step, start_values=inputs) as fmu:
        sock.setblocking(False)
        address = (DEFAULT_HOST, 47899)
        set_inputs, read = fmu.setter(INPUT_NAMES), fmu.reader(OUTPUTS)
        pacer = Pacer(step)
        cpu0, wall0 = time.process_time(), time.perf_counter()
        pacer.restart()
        for k in range(steps):
            set_inputs(values)
            fmu.step()
            out = read()
            if k % stream_every == 0:
                try:
                    sock.sendto(pack(k, *out), address)
                except OSError:           # nobody listening: ICMP port unreachable
                    pass
            pacer.wait()
        return 100.0 * (time.process_time() - cpu0) / (time.perf_counter() - wall0)


def measure_realtime_lateness(ctx: BenchContext) -> dict:
    """The real loop (kaxan.runner.live.app, test mode, stream at its default rate, no telemetry) paced at
    1/ctx.step Hz: lateness, and the process's CPU time (time.process_time) as a share of a core,
    beside the FMU's own share (its set + step + get in the C harness, csrc/host/fmu_bench.c,
    each step after a sleep of one step as in the loop; also warm, back to back), that of the
    pacer alone (the same number of wake-ups with no work), that of the same loop
    run unpaced (its work with warm caches) and that of the least loop a Python runner could
    be (:func:`_minimal_loop_cpu`), all in the same run."""
    from ..crosscheck.chost import HostError, time_steps
    from ..fmi.session import OUTPUTS
    from ..live.app import DEFAULT_STREAM_RATE, INPUT_NAMES, RunConfig, Simulator
    from ..live.realtime import Pacer
    from ..formats.scenario import default_scenario
    from ..formats.stream import DEFAULT_HOST

    sc = default_scenario("test")
    sc.step = ctx.step
    cfg = RunConfig(fmu=fmu_path(ctx), scenario=sc, speed=1.0, duration=ctx.realtime_seconds,
                    stream=(DEFAULT_HOST, 47899), use_input=False, quiet=True)
    sim = Simulator(cfg, log=lambda m: None)
    try:
        cpu0, wall0 = time.process_time(), time.perf_counter()
        res = sim.run()
        cpu, wall = time.process_time() - cpu0, time.perf_counter() - wall0
    finally:
        sim.close()
    st = res.pacing
    figures = {"rt_cpu_percent": (100.0 * cpu / wall, "% of a core")}
    try:
        inputs = sc.all_inputs()
        timing = time_steps(fmu_path(ctx), steps=200, rounds=5, step_size=ctx.step, start_values=inputs,
                            inputs={n: inputs[n] for n in INPUT_NAMES}, outputs=list(OUTPUTS),
                            paced=min(st.steps, 500))
        # the FMU's CPU per step when, as in the loop, every step follows a sleep (its caches
        # cold): about ten times its cost back to back on a virtual machine
        fmu_share = 100.0 * timing.paced_ns[0] * 1e-9 * st.steps / wall
        figures["rt_fmu_cpu_percent"] = (fmu_share, "% of a core (C harness, each step after a sleep)")
        figures["rt_fmu_warm_cpu_percent"] = (100.0 * timing.io_ns[1] * 1e-9 * st.steps / wall,
                                              "% of a core (C harness, back to back, median)")
        figures["rt_cpu_beyond_fmu_percent"] = (100.0 * cpu / wall - fmu_share, "% of a core")
    except HostError as exc:
        print(f"  C harness unavailable ({exc}): the FMU's share is not subtracted", flush=True)
    # the same pacer with no work, same rate and length: what the wake-ups alone cost here (a
    # virtual machine's timer interrupts can cost ~0.1 ms of CPU each), so the loop's own share
    # can be told from the machine's
    pacer = Pacer(ctx.step)
    cpu0, wall0 = time.process_time(), time.perf_counter()
    pacer.restart()
    for _ in range(st.steps):
        pacer.wait()
    idle = 100.0 * (time.process_time() - cpu0) / (time.perf_counter() - wall0)
    figures["rt_pacer_alone_cpu_percent"] = (idle, "% of a core (no work, same rate)")
    # the same loop unpaced (speed 0, caches warm): its work per step at the paced rate; the
    # paced loop costs more because every step starts cold after a sleep
    hot = Simulator(RunConfig(fmu=fmu_path(ctx), scenario=sc, speed=0.0, duration=ctx.realtime_seconds,
                              stream=(DEFAULT_HOST, 47899), use_input=False, quiet=True), log=lambda m: None)
    try:
        cpu0 = time.process_time()
        hot_steps = hot.run().steps
        hot_cpu = time.process_time() - cpu0
    finally:
        hot.close()
    figures["rt_loop_work_warm_percent"] = (100.0 * hot_cpu / max(hot_steps, 1) / ctx.step,
                                            "% of a core (the same steps unpaced, at the paced rate)")
    every = max(1, round(1.0 / (DEFAULT_STREAM_RATE * ctx.step)))   # the loop's stream rate
    minimal = _minimal_loop_cpu(fmu_path(ctx), ctx.step, st.steps, every)
    figures["rt_minimal_loop_cpu_percent"] = (minimal, f"% of a core (pacer + set/doStep/get, a datagram "
                                                       f"every {every} steps)")
    figures["rt_loop_over_minimal"] = (figures["rt_cpu_percent"][0] / minimal, "x")
    if "rt_cpu_beyond_fmu_percent" in figures:
        figures["rt_cpu_beyond_fmu_and_pacer_percent"] = (figures["rt_cpu_beyond_fmu_percent"][0] - idle,
                                                          "% of a core")
    return figures | {
        "rt_rate": (1.0 / ctx.step, "Hz"),
        "rt_steps": (st.steps, "steps"),
        "rt_late_steps": (st.late, "steps"),
        "rt_lateness_p50": (st.lateness_p50 * 1e3, "ms"),
        "rt_lateness_p99": (st.lateness_p99 * 1e3, "ms"),
        "rt_lateness_max": (st.lateness_max * 1e3, "ms"),
    }


def add_arguments(p) -> None:
    from ..common.cliargs import input_path, integer, number, path

    p.epilog = ("exit status: the number of failed or unknown measurements, at most 255 "
                "(0 = all ran)")
    p.add_argument("--fmu", type=input_path, default=DEFAULT_FMU,
                   help=f"FMU to step (default: the shipped {shown(DEFAULT_FMU)})")
    p.add_argument("--only", nargs="+", metavar="NAME", help="run only these measurements")

    p.add_argument("--seconds", type=number(above=0, at_most=1e6), default=10.0,
                   help="simulated seconds per stepping measurement (default 10)")
    p.add_argument("--realtime-seconds", type=number(above=0, at_most=1e6), default=5.0,
                   help="wall seconds of the 100 Hz real-time loop (default 5)")
    p.add_argument("--csv-rows", type=integer(at_least=1000, at_most=100_000_000), default=1_000_000,
                   help="rows of the telemetry CSV that big_telemetry plots and replays (default 1e6)")
    p.add_argument("--baseline-fmu", type=input_path, metavar="FMU",
                   help="fmu_speed also measures this FMU and prints new/old ratios, trajectory "
                        "compares with it too "
                        "(e.g. the FMU of an earlier commit: git show REV:fmus/KaxanROV.fmu > old.fmu)")
    p.add_argument("--load-seconds", type=number(above=0, at_most=1e5), default=60.0,
                   help="centre_load: seconds of 20 stations' load on one kaxan server (default 60)")
    p.add_argument("--postgres", metavar="URL", help="centre_load: a PostgreSQL server to measure beside "
                   "SQLite (default $KAXAN_TEST_POSTGRES_URL; tools/postgres-test-server starts one)")
    p.add_argument("--soak-steps", type=integer(at_least=1000, at_most=100_000_000), default=1_000_000,
                   help="soak: paced steps of the trainee's loop with everything on (default 1e6: 4.4 h of flying)")
    p.add_argument("--soak-speed", type=number(above=0, at_most=1000), default=20.0,
                   help="soak: pacing, times real time (default 20: 1e6 steps in about 15 min)")
    p.add_argument("--json", type=path(), metavar="FILE", help="write the figures as JSON")
    p.add_argument("--list", action="store_true", help="list the registered measurements")


def run_measurements(ctx: BenchContext, names=None, out=None) -> tuple[dict, dict]:
    """Run the named (default: all) measurements; return (figures, failures by name)."""
    out = sys.stdout if out is None else out     # looked up now: callers may redirect it
    figures, failures = {}, {}
    for name in names or list(MEASUREMENTS):
        if name not in MEASUREMENTS:
            failures[name] = f"unknown measurement (registered: {', '.join(MEASUREMENTS)})"
            print(f"[{name}] {failures[name]}", file=out, flush=True)
            continue
        target, desc, unit = MEASUREMENTS[name]
        print(f"[{name}] {desc}", file=out, flush=True)
        try:
            result = _call(_resolve(target), ctx)
            if not isinstance(result, dict):
                result = {name: (float(result), unit)}
        except Exception as exc:
            failures[name] = f"{type(exc).__name__}: {exc}"
            print(f"  FAILED: {failures[name]}", file=out)
            continue
        for key, (value, unit) in result.items():
            figures[key] = {"value": value, "unit": unit, "measurement": name}
            print(f"  {key:24s} {value:14.6g} {unit}", file=out)
    return figures, failures


def main(args) -> int:
    if args.list:
        for name, (target, desc, _) in MEASUREMENTS.items():
            print(f"{name:22s} {target:40s} {desc}")
        return 0
    ctx = BenchContext(fmu=args.fmu, seconds=args.seconds, realtime_seconds=args.realtime_seconds,
                       csv_rows=args.csv_rows, baseline_fmu=args.baseline_fmu,
                       load_seconds=args.load_seconds, postgres_url=args.postgres,
                       soak_steps=args.soak_steps, soak_speed=args.soak_speed)
    figures, failures = run_measurements(ctx, args.only)
    if args.json:
        from ..common.outputs import write_atomic

        write_atomic(args.json, json.dumps({"figures": figures, "failures": failures}, indent=2),
                     {"--fmu": args.fmu})
        print(f"wrote {args.json}")
    return min(len(failures), 255)   # exit statuses are 8 bits


def _peak_rss(argv: list[str], cwd: str) -> tuple[float, float]:
    """(peak resident memory [MB], wall time [s]) of one `kaxan` subprocess, from wait4."""
    import os
    import subprocess

    t0 = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "kaxan.runner.cli", *argv], cwd=cwd,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    err = proc.stderr.read().decode(errors="replace").strip()
    proc.stderr.close()
    if proc.returncode != 0:
        raise RuntimeError(f"kaxan {' '.join(argv[:1])} exited {proc.returncode}: {err[-300:]}")
    return usage.ru_maxrss / 1024.0, time.perf_counter() - t0


def measure_big_telemetry(ctx: BenchContext) -> dict:
    """Peak memory and wall time of `kaxan plot` and `kaxan view --replay` (one offscreen
    frame) on a telemetry CSV of ctx.csv_rows rows, beside the same commands on a 1000-row
    file in the same run (the fixed cost of the interpreter, matplotlib, OpenGL)."""

    from ..formats.telemetry import write_synthetic

    figures = {}
    with temporary_folder("kaxan-bench-") as tmp:
        for label, rows in (("small", 1000), ("big", ctx.csv_rows)):
            csv_file = write_synthetic(Path(tmp) / f"{label}.csv", rows)
            mb, wall = _peak_rss(["plot", str(csv_file), "--out", str(Path(tmp) / f"{label}-plots")], tmp)
            figures[f"plot_{label}_peak_mb"] = (mb, "MB")
            figures[f"plot_{label}_wall_s"] = (wall, "s")
            mb, wall = _peak_rss(["view", "--screenshot", str(Path(tmp) / f"{label}.png"), "--replay",
                                  str(csv_file), "--at", str(rows * 0.005), "--size", "320x240"], tmp)
            figures[f"replay_{label}_peak_mb"] = (mb, "MB")
            figures[f"replay_{label}_wall_s"] = (wall, "s")
        figures["csv_rows"] = (float(ctx.csv_rows), "rows")
        figures["csv_mb"] = ((Path(tmp) / "big.csv").stat().st_size / 1e6, "MB")
    return figures


# ---- the registry: one line per measurement ------------------------------------------
register("fmu_speed", "kaxan.runner.bench.fmu:measure_fmu_speed",
         "runner step (set 11 + doStep + get 32), recorder, C harness, vs numpy / numba RK4 and solve_ivp")
register("trajectory", "kaxan.runner.bench.fmu:measure_trajectory",
         "z, psi of the shipped FMU vs unpatched and implicit-form builds of the same sources (rumoca)")
register("fmu_vs_numpy", "kaxan.runner.bench:measure_fmu_vs_numpy",
         "KaxanROV.fmu vs numpy eq. 2.18 (RK4), steps/s at 10 ms communication steps")
register("loop_overhead", "kaxan.runner.bench:measure_loop_overhead",
         "runner loop cost per step (telemetry + stream) beside the FMU's fmi2DoStep")
register("realtime_lateness", "kaxan.runner.bench:measure_realtime_lateness",
         "real-time loop at 100 Hz: late steps, wake-up lateness p50/p99")
register("sweep_throughput", "kaxan.runner.sweep.bench:measure_sweep_throughput",
         "kaxan sweep runs/s, 1 and 2 workers, local process pool and Dask LocalCluster")
register("sweep_scaling", "kaxan.runner.sweep.bench:measure_sweep_scaling",
         "random_1000.toml at 2000 runs of 25 s: local pool and Dask LocalCluster, 1 and 2 workers, the ratios")
register("sweep_memory", "kaxan.runner.sweep.bench:measure_sweep_memory",
         "peak memory of `kaxan sweep --dask local --workers 2` (client, worker) at 10^4 and 10^5 runs")
register("soak", "kaxan.runner.bench.soak:measure_soak",
         "a day of training: 1e6 paced steps with telemetry, stream, window and instructor console; "
         "memory, fds, threads and p99 lateness at the start vs the end")
register("controller_step_cost", "kaxan.runner.bench.controller:measure_controller_step_cost",
         "the runner's set + step + get with KaxanAutopilot.fmu in place of the built-in holds, in this "
         "process (CPU) and in its own (wall), beside the vehicle alone, interleaved")
register("sensor_step_cost", "kaxan.runner.bench.sensors:measure_sensor_step_cost",
         "kaxan run's loop with the pilot's sensors (depth, heading, altimeter, DVL) on and off, "
         "interleaved; one sensor update alone")
register("system_step_cost", "kaxan.runner.bench.system:measure_step_cost",
         "systems/kaxan-tether.xml steps/s (Jacobi, Gauss-Seidel) vs the vehicle FMU alone, same run")
register("system_trajectory", "kaxan.runner.bench.system:measure_system_trajectory",
         "systems/kaxan-tether.xml: the shipped FMUs at 10 ms vs the converged manoeuvre, beside the coupling's own "
         "error, the integrator's and the held inputs'")
register("coupling_difference", "kaxan.runner.bench.system:measure_coupling_difference",
         "Jacobi vs Gauss-Seidel: position difference at 10 ms, convergence under step halving")
register("big_telemetry", "kaxan.runner.bench:measure_big_telemetry",
         "peak memory of kaxan plot / view --replay on a 1e6-row telemetry CSV (vs 1000 rows)")
register("viewer_fps", "kaxan.viewer.bench:orbit_fps",
         "viewer frames/s, scripted orbit rendered offscreen at 1280x720", unit="frames/s")
register("sonar_fps", "kaxan.viewer.bench:sonar_fps",
         "the sonar view's frames/s at 1280x720 drawn as the window draws it, beside the orbit view "
         "(same run); a ping's cost")
register("centre_load", "kaxan.runner.centre.bench:centre_load",
         "kaxan server with 1e4 attempts, 20 stations uploading and reporting state for 60 s: p99 latency, "
         "uploads lost (SQLite, PostgreSQL)")
