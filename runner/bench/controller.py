"""`kaxan bench --only controller_step_cost`: what a controller FMU costs the runner per step.

The runner's step from Python -- set the 11 inputs, doStep, get the 32 outputs (FMUSession's
fast path, ``fmu_set_step_get_us`` of :mod:`.fmu`) -- measured for the vehicle alone and for the
vehicle with ``KaxanAutopilot.fmu`` in place of its built-in holds, in this process and in one of
its own (:mod:`kaxan.runner.fmi.isolated`), interleaved round by round (the machine is noisy: the
best round of each counts, and the ratios are taken in the same run).  CPU time (process_time) is
the measure in this process; the isolated controller also takes the child's, so it is timed by
the wall clock, which includes the two process switches of each step.  ``controller_runner_loop_*``:
the same through ``kaxan run``'s whole loop (telemetry, stream, judge) at ``--speed 0``.
"""
from __future__ import annotations

import time
from pathlib import Path

from ..fmi.session import OUTPUTS, REAL_INPUTS, BOOLEAN_INPUTS

ROUNDS = 5


def _loop(session, steps: int, clock) -> float:
    """Seconds per step of the runner's set + step + get."""
    names = REAL_INPUTS + BOOLEAN_INPUTS
    values = [2.5, 2.5, 0.0, 0.0, 5.0, 0.0, 0.0, 0.0, 0.0, True, True]
    setter, read = session.setter(names), session.reader(OUTPUTS)
    t0 = clock()
    for _ in range(steps):
        setter(values)
        session.step()
        read()
    return (clock() - t0) / steps


def measure_controller_step_cost(ctx) -> dict:
    from . import fmu_path
    from ..fmi.archive import read_model
    from ..fmi.controller import ControlledSession, load_controller
    from ..fmi.session import FMUSession

    vehicle = fmu_path(ctx)
    autopilot = Path(vehicle).with_name("KaxanAutopilot.fmu")
    md = read_model(vehicle)
    spec = load_controller(autopilot, md)
    steps = max(200, int(round(ctx.seconds / ctx.step)))
    alone = FMUSession(vehicle, step_size=ctx.step, required=None)
    inproc = ControlledSession(FMUSession(vehicle, step_size=ctx.step, required=None), spec, step_size=ctx.step)
    isolated = ControlledSession(FMUSession(vehicle, step_size=ctx.step, required=None), spec, step_size=ctx.step,
                                 isolate=True)
    best = {"alone_cpu": [], "inproc_cpu": [], "alone_wall": [], "isolated_wall": []}
    try:
        for _ in range(ROUNDS):
            best["alone_cpu"].append(_loop(alone, steps, time.process_time))
            best["inproc_cpu"].append(_loop(inproc, steps, time.process_time))
            best["alone_wall"].append(_loop(alone, steps, time.perf_counter))
            best["isolated_wall"].append(_loop(isolated, steps, time.perf_counter))
    finally:
        for s in (alone, inproc, isolated):
            s.close()
    loops = {"alone": [], "controlled": []}
    for _ in range(3):          # the runner's own loop, as fast as it goes, telemetry and stream on
        loops["alone"].append(_runner_loop(ctx, vehicle, None))
        loops["controlled"].append(_runner_loop(ctx, vehicle, spec))
    b = {k: min(v) * 1e6 for k, v in best.items()}
    loop_alone, loop_controlled = min(loops["alone"]) * 1e6, min(loops["controlled"]) * 1e6
    return {
        "controller_vehicle_alone_us": (b["alone_cpu"], "us/step (CPU)"),
        "controller_in_process_us": (b["inproc_cpu"], "us/step (CPU)"),
        "controller_in_process_x_vehicle": (b["inproc_cpu"] / b["alone_cpu"], "x"),
        "controller_own_process_us": (b["isolated_wall"], "us/step (wall)"),
        "controller_own_process_extra_us": (b["isolated_wall"] - b["alone_wall"], "us/step (wall)"),
        "controller_own_process_x_vehicle": (b["isolated_wall"] / b["alone_wall"], "x"),
        "controller_runner_loop_vehicle_us": (loop_alone, "us/step (CPU)"),
        "controller_runner_loop_us": (loop_controlled, "us/step (CPU)"),
        "controller_runner_loop_x_vehicle": (loop_controlled / loop_alone, "x"),
        "controller_steps": (float(steps), "steps per round"),
    }


def _runner_loop(ctx, vehicle, spec) -> float:
    """CPU seconds per step of kaxan run's loop (Simulator, test mode, --speed 0, telemetry and the
    stream on), with the vehicle's holds or with ``spec``'s controller."""
    from ..fmi.controller import ControlledSession
    from ..fmi.session import FMUSession

    session = FMUSession(vehicle, step_size=ctx.step, required=None)
    if spec is not None:
        session = ControlledSession(session, spec, step_size=ctx.step)
    return unpaced_loop_cpu(ctx, vehicle, session)


def unpaced_loop_cpu(ctx, vehicle, session, sensors=None) -> float:
    """CPU seconds per step of kaxan run's loop on ``session`` (test mode, --speed 0, telemetry
    and the stream on; ``sensors``: the scenario's [sensors], None for the default)."""
    from ..common.osutil import temporary_folder
    from ..formats.scenario import default_scenario
    from ..formats.stream import DEFAULT_HOST
    from ..live.app import RunConfig, Simulator

    sc = default_scenario("test")
    sc.step = ctx.step
    if sensors is not None:
        sc.sensors = sensors
    n = max(200, int(round(ctx.seconds / ctx.step)))
    with temporary_folder("kaxan-bench-") as tmp:
        cfg = RunConfig(fmu=vehicle, scenario=sc, speed=0.0, duration=n * ctx.step,
                        telemetry=Path(tmp) / "bench.csv", stream=(DEFAULT_HOST, 47899), use_input=False,
                        quiet=True, checkpoint_every=None)
        sim = Simulator(cfg, session=session, log=lambda m: None)
        try:
            t0 = time.process_time()
            result = sim.run()
            return (time.process_time() - t0) / max(result.steps, 1)
        finally:
            sim.close()
