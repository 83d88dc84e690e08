"""How far ``KaxanROV.fmu`` agrees with the independent numpy model of eq. 2.18 (reference_model).

Usage::

    from kaxan.runner.thesis import agreement
    worst, name, dV = agreement.parity_error("fmus/KaxanROV.fmu", seed=2, holds=False)
    drift = agreement.fmu_energy_drift("fmus/KaxanROV.fmu")   # |T/T0 - 1| over 100 s

The measurements behind the README's model claims (``kaxan claims``) and the model tests:

* **parity** -- random parameter sets (every mass, inertia, damping and gain scaled by
  0.7-1.3), poses, currents and thruster voltages, 10 s in 0.1 s communication steps; the FMU at
  tolerance 1e-8 against the reference integrated at 1e-11, the worst relative error over the
  states, voltages, forces and accelerations (with the holds: the states; the PID voltages,
  which amplify a state error by K_d/T_f, by an absolute bound);
* **energy** -- damping and restoring off, W = B, r_B = r_G, a 2 s spin-up then 100 s with
  tau = 0: kinetic energy is an invariant of eq. 2.18 with skew-symmetric C(nu) (Fossen 2011
  §6.5), so its relative drift measures the integration and the Coriolis terms together.

Results are cached per process: a test and ``kaxan claims`` in the same run measure once.
"""
from __future__ import annotations

import functools
import math
from pathlib import Path

import numpy as np

from . import reference_model as rm
from .reference_model import KaxanReference, simulate

MODEL_TOLERANCE = 1e-8     # fmi2SetupExperiment tolerance of the model comparisons
REFERENCE_TOLERANCE = 1e-11
#: (seed, holds): the cases of the parity measurement (the README's claim is over these)
PARITY_CASES = ((1, False), (2, False), (3, False), (11, True), (12, True), (13, True), (14, True))
PARITY_STEP, PARITY_STOP = 0.1, 10.0

STATE_OUTPUTS = rm.ETA_NAMES + rm.NU_NAMES
ALGEBRAIC_OUTPUTS = rm.NU_DOT_NAMES + rm.TAU_NAMES + ("F1", "F2", "F3", "F4")
VOLTAGE_OUTPUTS = ("V1", "V2", "V3", "V4")
#: randomly scaled in the parity cases
SCALED = ("m", "Ix", "Iy", "Iz", "X_udot", "Y_vdot", "Z_wdot", "K_pdot", "M_qdot", "N_rdot",
          "X_u", "Y_v", "Z_w", "K_p", "M_q", "N_r", "X_uu", "Y_vv", "Z_ww", "K_pp", "M_qq", "N_rr",
          "depth_Kp", "depth_Kd", "heading_Kp", "heading_Ki", "heading_Kd")
ZERO_DAMPING = {n: 0.0 for n in ("X_u", "Y_v", "Z_w", "K_p", "M_q", "N_r",
                                 "X_uu", "Y_vv", "Z_ww", "K_pp", "M_qq", "N_rr")}
R_G_OFFSET = (0.02, -0.01, 0.04)


def neutral(params: dict, upright: bool = False) -> dict:
    """W = B (volume = m / rho) and r_B = r_G, so g(eta) = 0 (thesis eq. 2.16).

    ``upright=True`` keeps z_B: B straight above (or at) G, the upright equilibrium.
    """
    p = dict(params)
    p["volume"] = p["m"] / p["rho"]
    p["xB"], p["yB"] = p["xG"], p["yG"]
    if not upright:
        p["zB"] = p["zG"]
    return p


def inputs_at(inputs, k: int) -> dict:
    """All inputs of step k, as reference_model.simulate() reads ``inputs``: one dict held for
    the whole run, or a list (the last entry held); unnamed inputs are rm.DEFAULT_INPUTS."""
    u = inputs[min(k, len(inputs) - 1)] if isinstance(inputs, (list, tuple)) else inputs
    unknown = set(u) - set(rm.INPUT_NAMES)
    if unknown:
        raise KeyError(f"unknown KAXAN input(s) {sorted(unknown)}")
    full = {**rm.DEFAULT_INPUTS, **u}
    for name in rm.BOOLEAN_INPUTS:          # DEFAULT_INPUTS has 0.0: FMI Booleans are bool
        full[name] = bool(full[name])
    return full


def output_arrays(rows: list, step: float) -> dict:
    """Rows of the reference model's outputs, one per communication point from t = 0, as
    {name: array} plus "time" (the shape reference_model.simulate returns)."""
    data = np.array(rows)
    res = {name: data[:, i] for i, name in enumerate(rm.OUTPUT_NAMES)}
    res["time"] = np.arange(len(rows)) * step
    return res


class FmuModelRunner:
    """KaxanROV.fmu driven as reference_model.simulate() drives the reference: one instance,
    reset with each parameter set, inputs of step k held over [t_k, t_k+1]."""

    def __init__(self, path: str | Path, tolerance: float = MODEL_TOLERANCE):
        from ..fmi.session import FMUSession

        # required=KAXAN_INTERFACE (the default): every variable of fmus/KaxanROV.md, typed
        self.session = FMUSession(path, tolerance=tolerance, instance_name="kaxan_model")
        self.md = self.session.model_description
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.defaults = rm.parameters_from_fmu(str(path))
        self.set_inputs = self.session.setter(rm.INPUT_NAMES)
        self.read_outputs = self.session.reader(rm.OUTPUT_NAMES)

    def run(self, params: dict, inputs, stop_time: float, step: float) -> dict:
        """Same conventions as reference_model.simulate(): outputs at t_k+1 use the inputs of step k."""
        n = int(round(stop_time / step))
        start = {}
        convert = {"Boolean": bool, "Integer": int, "Enumeration": int, "Real": float}
        for name, value in params.items():
            if name in self.vars and self.vars[name].causality == "parameter":
                # rm parameter sets are all floats (a Boolean switch is 0.0/1.0): FMI type
                start[name] = convert[self.vars[name].type](value)
            elif name in self.vars:
                raise RuntimeError(f"FMU variable {name} is not a parameter")
        start.update(inputs_at(inputs, 0))     # inputs' start values, before initialisation
        self.session.reset(start)               # fmi2Reset, setupExperiment, init
        rows = [self.read_outputs()]
        for k in range(n):
            u = inputs_at(inputs, k)
            self.set_inputs([u[name] for name in rm.INPUT_NAMES])
            self.session.step(step)             # FMUStepError unless fmi2DoStep returns fmi2OK
            rows.append(self.read_outputs())
        return output_arrays(rows, step)

    def close(self) -> None:
        self.session.close()


def rel_errors(fmu_res: dict, ref_res: dict, names, start: int = 0, floor: float = 1e-2) -> dict:
    """max_t |fmu - ref| / max(max_t |ref|, floor) per output."""
    return {n: float(np.abs(fmu_res[n][start:] - ref_res[n][start:]).max()
                     / max(np.abs(ref_res[n][start:]).max(), floor)) for n in names}


# -- parity ------------------------------------------------------------------------------------
def random_case(defaults: dict, seed: int, holds: bool) -> tuple[dict, list]:
    """A random parameter set, pose, current and 100 steps of voltages (and, with ``holds``,
    depth/heading set-points and hold switches every 2 s)."""
    rng = np.random.default_rng(seed)
    p = dict(defaults)
    for name in SCALED:
        p[name] = defaults[name] * rng.uniform(0.7, 1.3)
    p.update(xG=rng.uniform(-0.02, 0.02), yG=rng.uniform(-0.02, 0.02), zG=rng.uniform(0.0, 0.05),
             xB=rng.uniform(-0.02, 0.02), yB=rng.uniform(-0.02, 0.02), zB=rng.uniform(-0.06, -0.01))
    p["volume"] = p["m"] / p["rho"] * rng.uniform(0.98, 1.02)
    p.update(x_start=rng.uniform(-10, 10), y_start=rng.uniform(-10, 10), z_start=rng.uniform(0, 20),
             phi_start=rng.uniform(-0.3, 0.3), theta_start=rng.uniform(-0.3, 0.3),
             psi_start=rng.uniform(-math.pi, math.pi))
    p["thruster_T"] = float(rng.choice([0.0, rng.uniform(0.1, 0.5)]))
    for i in range(1, 5):
        for c in "xyz":
            p[f"r{i}{c}"] = defaults[f"r{i}{c}"] + rng.uniform(-0.03, 0.03)
    current = dict(current_speed=rng.uniform(0.0, 1.0), current_alpha=rng.uniform(-0.5, 0.5),
                   current_beta=rng.uniform(-math.pi, math.pi))
    inputs = []
    depth_hold = heading_hold = False
    for k in range(100):
        if holds and k % 20 == 0:
            depth_hold, heading_hold = bool(rng.integers(2)), bool(rng.integers(2))
            if k == 0:
                depth_hold = heading_hold = True
        u = {f"V{i}_cmd": float(rng.uniform(-6, 6)) for i in range(1, 5)}
        u.update(current)
        if holds:
            u.update(depth_ref=p["z_start"] + rng.uniform(-3, 3),
                     heading_ref=float(rng.uniform(-math.pi, math.pi)) if k % 20 == 0
                     else inputs[-1]["heading_ref"],
                     depth_hold=depth_hold, heading_hold=heading_hold)
        inputs.append(u)
    return p, inputs


#: one open FMU instance per FMU path, shared by the measurements until close_runners()
_RUNNERS: dict[str, FmuModelRunner] = {}


def _runner(path: str) -> FmuModelRunner:
    if path not in _RUNNERS:
        _RUNNERS[path] = FmuModelRunner(path)
    return _RUNNERS[path]


def close_runners() -> None:
    """Close the FMU instances the measurements keep open (their unpacked FMUs go with them):
    what a command that measured calls when it ends, however it ends."""
    while _RUNNERS:
        _, runner = _RUNNERS.popitem()
        runner.close()


@functools.lru_cache(maxsize=None)
def parity_error(fmu: str | Path, seed: int, holds: bool) -> tuple[float, str, float]:
    """(worst relative error, the output it is on, worst |V_fmu - V_ref| in volts) of one case."""
    runner = _runner(str(Path(fmu).resolve()))
    p, inputs = random_case(runner.defaults, seed, holds)
    got = runner.run(p, inputs, PARITY_STOP, PARITY_STEP)
    ref = simulate(KaxanReference(p), inputs, PARITY_STOP, PARITY_STEP,
                   rtol=REFERENCE_TOLERANCE, atol=REFERENCE_TOLERANCE)
    err = rel_errors(got, ref, STATE_OUTPUTS)
    dV = max(float(np.abs(got[n] - ref[n]).max()) for n in VOLTAGE_OUTPUTS)
    if not holds:
        # PID voltages amplify the state error by up to K_d/T_f ~ 800 1/s, and F/tau/nu_dot jump
        # where a PID voltage crosses a thrust-curve breakpoint: with holds they are compared
        # through the states (and the voltages by dV)
        err.update(rel_errors(got, ref, VOLTAGE_OUTPUTS))
        err.update(rel_errors(got, ref, ALGEBRAIC_OUTPUTS, start=1))
    worst = max(err, key=err.get)
    return err[worst], worst, dV


def worst_parity(fmu: str | Path, holds: bool) -> float:
    """The worst relative error over the parity cases with (or without) the holds."""
    return max(parity_error(fmu, seed, h)[0] for seed, h in PARITY_CASES if h == holds)


def worst_hold_voltage_error(fmu: str | Path) -> float:
    return max(parity_error(fmu, seed, True)[2] for seed, h in PARITY_CASES if h)


# -- energy ------------------------------------------------------------------------------------
def energy_case(defaults: dict, r_G=R_G_OFFSET, seed: int = 4) -> tuple[dict, list]:
    """Spin up 2 s with random voltages on all four thrusters (gives all six nu components via
    the Coriolis coupling), then cut thrust: 100 s of free, undamped, unrestored motion.
    Damping 0, W = B, r_B = r_G, so g(eta) = 0 and tau = 0 after the spin-up.  Seed 4: with the
    calibrated inertias (UsersGuide.Calibration) it spins all of p, q, r above 0.5 rad/s."""
    rng = np.random.default_rng(seed)
    p = {**defaults, **ZERO_DAMPING, "thruster_T": 0.0, "seabed_depth": 1e4}   # open water: no seabed within reach
    p.update(xG=r_G[0], yG=r_G[1], zG=r_G[2])
    p = neutral(p)
    spin = {f"V{i}_cmd": float(rng.choice([-1, 1]) * rng.uniform(3, 5)) for i in range(1, 5)}
    return p, [spin, spin] + [{}] * 100


def kinetic_energy_drift(model: KaxanReference, res: dict) -> tuple[float, np.ndarray]:
    """max |T(t)/T(2 s) - 1| after the spin-up, and nu at 2 s."""
    nu = np.column_stack([res[n] for n in rm.NU_NAMES])[2:]
    T = np.array([model.kinetic_energy(n) for n in nu])
    return float(np.abs(T / T[0] - 1).max()), nu[0]


@functools.lru_cache(maxsize=None)
def fmu_energy(fmu: str | Path) -> tuple[float, tuple]:
    """(kinetic energy drift over the 100 s, nu at the end of the spin-up) of the FMU."""
    runner = _runner(str(Path(fmu).resolve()))
    p, inputs = energy_case(runner.defaults)
    res = runner.run(p, inputs, 102.0, 1.0)
    drift, nu0 = kinetic_energy_drift(KaxanReference(p), res)
    return drift, tuple(float(x) for x in nu0)


def fmu_energy_drift(fmu: str | Path) -> float:
    return fmu_energy(fmu)[0]


def reference_energy_drift(defaults: dict, crb: str, r_G=R_G_OFFSET) -> float:
    """The energy case on the reference with C_RB ``crb`` ("fossen" or "thesis_E1"); inf when
    the integrator gives up (the energy grew without bound)."""
    p, inputs = energy_case(defaults, r_G)
    model = KaxanReference(p, crb=crb)
    try:
        with np.errstate(over="ignore", invalid="ignore"):
            res = simulate(model, inputs, 102.0, 1.0, rtol=1e-10, atol=1e-10)
    except RuntimeError:
        return math.inf
    return kinetic_energy_drift(model, res)[0]
