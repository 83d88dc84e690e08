"""The coupled system's figures for `kaxan bench` (issue 16): step cost, Jacobi vs Gauss-Seidel.

Usage::

    kaxan bench --only system_step_cost coupling_difference
    from kaxan.runner.bench.system import step_cost, coupling_difference
    step_cost(seconds=10.0)              # {'system_gs_steps_per_s': (..., 'steps/s'), ...}

The standard manoeuvre (:data:`MANOEUVRE`) is systems/kaxan-tether.xml as the file starts it (the
ROV at 5 m, depth and heading hold on, the cable slack) with both aft thrusters at 4 V: the ROV
runs ahead, the 15 m cable goes taut after about 5.4 s and holds it, the hardest part for the
coupling (a 1.5 m segment is a 6.7e4 N/m spring jerked taut).

* :func:`step_cost` steps, in the same run and interleaved, the vehicle FMU alone (the same
  start values and inputs, no tether), the tether FMU alone (its inputs held at the start
  values) and the system with each coupling (Gauss-Seidel ramps the tether's inputs over a
  step: CoSimulation's ``interpolate_inputs``), and Gauss-Seidel with them held
  (``system_gs_held``), and Gauss-Seidel ramping through the three FMI calls instead of
  kaxan_fmi2RampInputs (``system_gs_fmi_ramps``), every step reading the runner's 34 vehicle
  outputs (not the tether alone); steps/s of each and the system's cost as a multiple of the
  vehicle alone.
* :func:`coupling_difference`: the largest distance between the vehicle's positions under
  Jacobi and under Gauss-Seidel at 10 ms over 30 s of the manoeuvre, and each coupling's
  convergence under step halving (20, 10, 5, 2.5 ms against 1.25 ms, over the first 10 s): the
  largest position error at each step and the observed order log2(e(h) / e(h/2)) (zero-order
  hold coupling: first order expected).
"""
from __future__ import annotations

import math
import time

import numpy as np

from ..common.paths import SYSTEMS

SYSTEM = SYSTEMS / "kaxan-tether.xml"
MANOEUVRE = {"V1_cmd": 4.0, "V2_cmd": 4.0}
COUPLINGS = ("jacobi", "gauss-seidel")
POSITION = ("x", "y", "z")


def _short(coupling: str) -> str:
    return "gs" if coupling == "gauss-seidel" else "jacobi"


def step_cost(seconds: float = 10.0, step: float = 0.01, system_path=SYSTEM, chunk: int = 50) -> dict:
    """Steps/s of the vehicle FMU alone, the tether FMU alone and the system (both couplings).

    The four loops run interleaved, ``chunk`` steps each in turn, so that a shared machine's
    load changing during the measurement weighs on all of them alike."""
    from contextlib import ExitStack

    from ..fmi.session import OUTPUTS, FMUSession
    from ..fmi.system import CoSimulation, load_system

    system = load_system(system_path)
    vehicle, tether = system.simulators[0], system.simulators[1]
    n = max(1, int(round(seconds / step)))
    with ExitStack() as stack:
        loops = {}
        fmu = stack.enter_context(FMUSession(vehicle.source, step_size=step,
                                             start_values={**vehicle.initial_values, **MANOEUVRE}))
        loops["vehicle_alone"] = (fmu.step, fmu.reader(OUTPUTS))
        cable = stack.enter_context(FMUSession(tether.source, step_size=step, start_values=tether.initial_values,
                                               required=None))
        loops["tether_alone"] = (cable.step, lambda: None)
        systems = {}
        for coupling in COUPLINGS:
            sim = systems[coupling] = stack.enter_context(CoSimulation(system, coupling=coupling, step_size=step,
                                                                       start_values=MANOEUVRE))
            loops[f"system_{_short(coupling)}"] = (sim.step, sim.reader(OUTPUTS))
        # Gauss-Seidel with the tether's inputs held over a step (as before the input ramps,
        # and as libcosim steps it): the baseline of what the ramps buy
        held = stack.enter_context(CoSimulation(system, coupling="gauss-seidel", step_size=step,
                                                start_values=MANOEUVRE, interpolate_inputs=False))
        loops["system_gs_held"] = (held.step, held.reader(OUTPUTS))
        # Gauss-Seidel ramping the tether's inputs with the three FMI calls (fmi2GetReal of the
        # held inputs, the rates in Python, fmi2SetRealInputDerivatives), not kaxan_fmi2RampInputs
        fmi_ramps = stack.enter_context(CoSimulation(system, coupling="gauss-seidel", step_size=step,
                                                     start_values=MANOEUVRE))
        fmi_ramps.sessions[tether.name].use_ramp_extension = False
        loops["system_gs_fmi_ramps"] = (fmi_ramps.step, fmi_ramps.reader(OUTPUTS))
        spent = dict.fromkeys(loops, 0.0)
        cpu = dict.fromkeys(loops, 0.0)
        done = 0
        while done < n:
            k = min(chunk, n - done)
            for name, (advance, read) in loops.items():
                c0, t0 = time.thread_time(), time.perf_counter()
                for _ in range(k):
                    advance()
                    read()
                spent[name] += time.perf_counter() - t0
                cpu[name] += time.thread_time() - c0
            done += k
        evaluations = {name: _evaluations(stack_session) for name, stack_session in
                       (("vehicle_alone", fmu), ("tether_alone", cable))}
        for name, sim in ((f"system_{_short(c)}", systems[c]) for c in COUPLINGS):
            evaluations[f"{name}_tether"] = _evaluations(sim.sessions[tether.name])
            evaluations[f"{name}_vehicle"] = _evaluations(sim.sessions[vehicle.name])
        evaluations["system_gs_held_tether"] = _evaluations(held.sessions[tether.name])
    rate = {name: n / spent[name] for name in loops}
    figures = {f"{name}_steps_per_s": (value, "steps/s") for name, value in rate.items()}
    for coupling in COUPLINGS:
        c = _short(coupling)
        figures[f"system_{c}_cost_x_vehicle"] = (rate["vehicle_alone"] / rate[f"system_{c}"], "x")
    figures["system_realtime_factor_gs"] = (rate["system_gs"] * step, "x real time")
    # the same ratios of this thread's CPU time: what another process's load does not change
    for c in ("jacobi", "gs", "gs_held", "gs_fmi_ramps"):
        figures[f"system_{c}_cpu_cost_x_vehicle"] = (cpu[f"system_{c}"] / cpu["vehicle_alone"], "x (thread CPU time)")
    figures["tether_alone_cpu_steps_per_s"] = (n / cpu["tether_alone"], "steps/CPU s")
    # model evaluations per step: the work, whatever the machine
    for name, count in evaluations.items():
        if count is not None:
            figures[f"{name}_evaluations_per_step"] = (count / n, "evaluations/step")
    return figures


def _evaluations(session) -> int | None:
    """Derivative evaluations of a kaxan-built FMI 2.0 FMU since instantiation (None without
    kaxan_evaluation_counts)."""
    from .fmu import _evaluation_counts

    counts = _evaluation_counts(session)
    return None if counts is None else counts[1]


def manoeuvre(coupling: str, step: float, seconds: float, every: float = 0.02, system_path=SYSTEM):
    """The vehicle's x, y, z at every ``every`` seconds of the manoeuvre (rows), and the tension."""
    from ..fmi.system import CoSimulation, load_system

    n = int(round(seconds / step))
    stride = max(1, int(round(every / step)))
    rows = []
    with CoSimulation(load_system(system_path), coupling=coupling, step_size=step,
                      start_values=MANOEUVRE) as sim:
        read = sim.reader(POSITION + ("tether.tension_rov",))
        for k in range(1, n + 1):
            sim.step(step)
            if k % stride == 0:
                rows.append(read())
    return np.array(rows)


#: how much farther from the converged trajectory the shipped system may be than the same FMUs
#: integrated exactly at the same 10 ms communication step: the integrator adds at most a tenth
#: to the error the coupling itself has (kaxan bench system_trajectory; issue 23)
ERROR_TOLERANCE = 1.1
TRAJECTORY = POSITION + ("tether.tension_rov", "tether.tension_top")


def dormand_prince(session) -> bool:
    """Step a kaxan-built FMU with rumoca's Dormand-Prince 5(4) (the kaxan_integrator extension
    of an FMU built with integrator = "rkc", runner/build/csrc/common/rkc.c); False without it."""
    import ctypes

    func = getattr(getattr(session._fmu, "dll", None), "kaxan_integrator", None)
    if func is None:
        return False
    func.argtypes, func.restype = [ctypes.c_void_p, ctypes.c_int], ctypes.c_int
    return func(session._fmu.component, 1) == 0


def trajectory(step: float, seconds: float, exact: bool = False, every: float = 0.02,
               system_path=SYSTEM, interpolate_inputs: bool = True) -> np.ndarray:
    """The Gauss-Seidel manoeuvre: :data:`TRAJECTORY` every ``every`` seconds. ``exact``: every
    FMU at tolerance 1e-10, an RKC-built one with Dormand-Prince (rumoca's integrator);
    ``interpolate_inputs``: the master's (False: the tether's inputs held over a step)."""
    from ..fmi.system import CoSimulation, load_system

    n = int(round(seconds / step))
    stride = max(1, int(round(every / step)))
    options = {"tolerance": 1e-10} if exact else {}
    rows = []
    with CoSimulation(load_system(system_path), coupling="gauss-seidel", step_size=step,
                      start_values=MANOEUVRE, interpolate_inputs=interpolate_inputs, **options) as sim:
        if exact:
            for session in sim.sessions.values():
                dormand_prince(session)
        read = sim.reader(TRAJECTORY)
        for k in range(1, n + 1):
            sim.step(step)
            if k % stride == 0:
                rows.append(read())
    return np.array(rows)


def system_trajectory(seconds: float = 30.0, system_path=SYSTEM) -> dict:
    """How far the manoeuvre of the shipped FMUs at their default tolerances (the tether's RKC
    at 1e-3) and the 10 ms step is from the converged one (every FMU integrated exactly,
    tolerance 1e-10 and Dormand-Prince, at 1.25 ms): the vehicle's position [m] and the tensions
    [N]; beside it the same FMUs integrated exactly at 10 ms (what the coupling alone leaves),
    the shipped FMUs with the tether's inputs held over a step (as before the input ramps, and
    as libcosim steps it), and the integrator's own part (shipped against exact at 10 ms).
    :data:`ERROR_TOLERANCE` bounds the shipped error over the coupling's."""
    shipped = trajectory(0.01, seconds, system_path=system_path)
    exact = trajectory(0.01, seconds, exact=True, system_path=system_path)
    fine = trajectory(0.00125, seconds, exact=True, system_path=system_path)
    held = trajectory(0.01, seconds, system_path=system_path, interpolate_inputs=False)

    def position(a, b):
        return float(np.linalg.norm(a[:, :3] - b[:, :3], axis=1).max())

    def tension(a, b):
        return float(np.abs(a[:, 3:] - b[:, 3:]).max())

    figures = {"system_integration_position_m": (position(shipped, exact), "m"),
               "system_integration_tension_n": (tension(shipped, exact), "N"),
               "system_coupling_position_m": (position(exact, fine), "m"),
               "system_coupling_tension_n": (tension(exact, fine), "N")}
    ratio = max(figures["system_integration_position_m"][0] / figures["system_coupling_position_m"][0],
                figures["system_integration_tension_n"][0] / figures["system_coupling_tension_n"][0])
    figures["system_integration_over_coupling"] = (ratio, "x")
    figures["system_error_position_m"] = (position(shipped, fine), "m")
    figures["system_error_tension_n"] = (tension(shipped, fine), "N")
    figures["system_held_error_position_m"] = (position(held, fine), "m")
    figures["system_held_error_tension_n"] = (tension(held, fine), "N")
    error = max(figures["system_error_position_m"][0] / figures["system_coupling_position_m"][0],
                figures["system_error_tension_n"][0] / figures["system_coupling_tension_n"][0])
    figures["system_error_over_coupling"] = (error, f"x (stated tolerance <= {ERROR_TOLERANCE})")
    return figures


def measure_system_trajectory(ctx) -> dict:
    """`kaxan bench` entry: the manoeuvre over max(30 s, ctx.seconds)."""
    return system_trajectory(max(30.0, ctx.seconds))


def coupling_difference(seconds: float = 10.0, long_seconds: float = 30.0, system_path=SYSTEM) -> dict:
    """Jacobi vs Gauss-Seidel at 10 ms, and both under step halving (module docstring)."""
    figures = {}
    runs = {c: manoeuvre(c, 0.01, long_seconds, system_path=system_path) for c in COUPLINGS}
    d = np.linalg.norm(runs["jacobi"][:, :3] - runs["gauss-seidel"][:, :3], axis=1)
    figures["jacobi_vs_gs_max_position_m"] = (float(d.max()), "m")
    figures["jacobi_vs_gs_at_s"] = (float((np.argmax(d) + 1) * 0.02), "s")
    figures["jacobi_vs_gs_final_position_m"] = (float(d[-1]), "m")
    t = np.abs(runs["jacobi"][:, 3] - runs["gauss-seidel"][:, 3])
    figures["jacobi_vs_gs_max_tension_n"] = (float(t.max()), "N")
    figures["manoeuvre_max_tension_n"] = (float(runs["gauss-seidel"][:, 3].max()), "N")
    steps = (0.02, 0.01, 0.005, 0.0025)
    for coupling in COUPLINGS:
        reference = manoeuvre(coupling, 0.00125, seconds, system_path=system_path)[:, :3]
        errors = []
        for h in steps:
            e = np.linalg.norm(manoeuvre(coupling, h, seconds, system_path=system_path)[:, :3] - reference, axis=1)
            errors.append(float(e.max()))
            figures[f"{_short(coupling)}_error_{h * 1e3:g}ms_m"] = (errors[-1], "m")
        orders = [math.log2(a / b) for a, b in zip(errors, errors[1:]) if a > 0 and b > 0]
        figures[f"{_short(coupling)}_order_mean"] = (float(np.mean(orders)) if orders else math.nan, "")
    return figures


def measure_step_cost(ctx) -> dict:
    """`kaxan bench` entry: ctx.seconds of the manoeuvre at ctx.step."""
    return step_cost(ctx.seconds, ctx.step)


def measure_coupling_difference(ctx) -> dict:
    """`kaxan bench` entry: convergence over ctx.seconds (default 10 s), Jacobi vs GS over 30 s."""
    return coupling_difference(ctx.seconds, max(30.0, ctx.seconds))
