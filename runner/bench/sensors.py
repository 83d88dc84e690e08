"""`kaxan bench --only sensor_step_cost`: what the pilot's instruments cost the runner per step.

``kaxan run``'s whole loop (Simulator, test mode, ``--speed 0``, telemetry and the stream on) with
the scenario's sensors on (the default: depth, heading, altimeter and DVL readings every step, their
7 telemetry columns and the stream's sensor datagram) and off (``[sensors] on = false``),
interleaved round by round on this noisy machine: the best round of each counts, the ratio is taken
in the same run; and the same loop paced in real time (100 Hz, telemetry and stream on), its CPU
share of a core and its p99 wake-up lateness, sensors off and on.  ``sensor_update_us``: one :meth:`SensorSuite.update` and its telemetry row alone,
and ``sensor_update_degraded_us`` with dropouts and a failed sensor (the slow path).
"""
from __future__ import annotations

import time
from pathlib import Path

from ..common.osutil import temporary_folder

ROUNDS = 5


def _runner_loop(ctx, vehicle, sensors_on: bool) -> float:
    """CPU seconds per step of kaxan run's loop with the sensors on or off."""
    from ..fmi.session import FMUSession
    from ..formats.sensors import SensorConfig
    from .controller import unpaced_loop_cpu

    return unpaced_loop_cpu(ctx, vehicle, FMUSession(vehicle, step_size=ctx.step, required=None),
                            SensorConfig(on=sensors_on))


def _realtime(ctx, vehicle, sensors_on: bool) -> tuple[float, float]:
    """(CPU % of a core, p99 wake-up lateness [ms]) of kaxan run's loop paced in real time at
    1/ctx.step Hz with telemetry and the stream, sensors on or off."""
    from ..formats.scenario import default_scenario
    from ..formats.sensors import SensorConfig
    from ..formats.stream import DEFAULT_HOST
    from ..live.app import RunConfig, Simulator

    sc = default_scenario("test")
    sc.step = ctx.step
    sc.sensors = SensorConfig(on=sensors_on)
    with temporary_folder("kaxan-bench-") as tmp:
        cfg = RunConfig(fmu=vehicle, scenario=sc, speed=1.0, duration=ctx.realtime_seconds,
                        telemetry=Path(tmp) / "bench.csv", stream=(DEFAULT_HOST, 47899), use_input=False,
                        quiet=True, checkpoint_every=None)
        sim = Simulator(cfg, log=lambda m: None)
        try:
            cpu0, wall0 = time.process_time(), time.perf_counter()
            result = sim.run()
            cpu, wall = time.process_time() - cpu0, time.perf_counter() - wall0
        finally:
            sim.close()
    return 100.0 * cpu / wall, result.pacing.lateness_p99 * 1e3


def _update_alone(degraded: bool, steps: int = 20000) -> float:
    from ..fmi.session import CONTACT_OUTPUTS, OUTPUTS
    from ..training.sensors import SensorSuite

    names = OUTPUTS + CONTACT_OUTPUTS
    suite = SensorSuite(None, 0.01, names)
    if degraded:
        suite.inject("depth", "dropout", 0.1)
        suite.inject("dvl", "fail")
    out = [0.0] * len(names)
    out[names.index("z")], out[names.index("altitude")], out[names.index("u")] = 5.0, 14.0, 0.3
    best = float("inf")
    for _ in range(3):
        t0 = time.process_time()
        for k in range(steps):
            suite.update(k * 0.01, out)
            suite.row()
        best = min(best, (time.process_time() - t0) / steps)
    return best


def measure_sensor_step_cost(ctx) -> dict:
    from . import fmu_path

    vehicle = fmu_path(ctx)
    loops = {True: [], False: []}
    for _ in range(ROUNDS):
        for on in (False, True):
            loops[on].append(_runner_loop(ctx, vehicle, on))
    off, on = min(loops[False]) * 1e6, min(loops[True]) * 1e6
    paced = {True: [], False: []}
    for _ in range(2):
        for flag in (False, True):
            paced[flag].append(_realtime(ctx, vehicle, flag))
    rt = {flag: (min(c for c, _ in v), min(p for _, p in v)) for flag, v in paced.items()}
    return {
        "sensor_realtime_cpu_off_percent": (rt[False][0], f"% of a core at {1 / ctx.step:g} Hz, sensors off"),
        "sensor_realtime_cpu_on_percent": (rt[True][0], f"% of a core at {1 / ctx.step:g} Hz, sensors on"),
        "sensor_realtime_p99_off_ms": (rt[False][1], "ms wake-up lateness p99, sensors off"),
        "sensor_realtime_p99_on_ms": (rt[True][1], "ms wake-up lateness p99, sensors on"),
        "sensor_runner_loop_off_us": (off, "us/step (CPU), [sensors] on = false"),
        "sensor_runner_loop_on_us": (on, "us/step (CPU), the default sensors"),
        "sensor_runner_loop_x_off": (on / off, "x"),
        "sensor_update_us": (_update_alone(False) * 1e6, "us/step (update + row)"),
        "sensor_update_degraded_us": (_update_alone(True) * 1e6, "us/step (dropouts, a failed DVL)"),
    }
