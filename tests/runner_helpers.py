"""Test doubles shared by the runner tests: a fake FMU session, a fake pad, a fake clock."""
from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import pytest

from kaxan.runner.fmi.session import OUTPUTS, FMUSession
from kaxan.runner.thesis import reference_model as rm

REPO = Path(__file__).resolve().parent.parent


def kaxan_fmu_path() -> Path:
    """fmus/KaxanROV.fmu, or $KAXAN_FMU (any FMU with the interface of fmus/KaxanROV.md)."""
    return Path(os.environ.get("KAXAN_FMU", REPO / "fmus" / "KaxanROV.fmu"))


def require_kaxan_fmu() -> Path:
    p = kaxan_fmu_path()
    if not p.is_file():
        pytest.skip(f"{p} not built yet (kaxan build)")
    return p


class FakeSession:
    """Stands in for FMUSession: records inputs, refuses non-finite ones like the real one."""

    def __init__(self, outputs: dict | None = None):
        self.time = 0.0
        self.values = {n: 0.0 for n in OUTPUTS}
        self.values.update(outputs or {})
        self.inputs_log: list[dict] = []
        self.closed = False
        self.fail_at: float | None = None

    def set_inputs(self, values: dict) -> None:
        for n, v in values.items():
            if not isinstance(v, bool) and not math.isfinite(v):
                raise AssertionError(f"non-finite {n} reached the FMU")
        self.inputs_log.append(dict(values))

    def setter(self, names, check_finite: bool = False):
        names = tuple(names)
        return lambda values: self.set_inputs(dict(zip(names, values, strict=True)))

    def step(self, h=None):
        from kaxan.runner.fmi.session import FMUStepError

        if self.fail_at is not None and self.time >= self.fail_at - 1e-12:
            raise FMUStepError(self.time, 3, f"fmi2DoStep at t = {self.time:.6g} s returned Error")
        self.time += h
        return self.time

    def reader(self, names):
        return lambda: [self.values[n] for n in names]

    def close(self):
        self.closed = True


def fake_joystick(instance_id: int = 0, name: str = "Scripted pad"):
    """What GamepadInput needs from pygame.joystick.Joystick: kaxan.runner.controls.gamepad's scripted pad."""
    from kaxan.runner.controls.gamepad import ScriptedJoystick

    return ScriptedJoystick(name, instance_id=instance_id)


class FakeClock:
    """perf_counter/sleep pair: sleep advances time (plus an optional overshoot)."""

    def __init__(self, overshoot: float = 0.0):
        self.now = 100.0
        self.overshoot = overshoot
        self.sleeps = []

    def clock(self):
        return self.now

    def sleep(self, dt):
        self.sleeps.append(dt)
        self.now += dt + (self.overshoot if dt > 0 else 0.0)

    def work(self, dt):
        self.now += dt


# ---- KaxanROV parameter sets shared by the model tests ----------------------------------
ZERO_DAMPING = {n: 0.0 for n in ("X_u", "Y_v", "Z_w", "K_p", "M_q", "N_r",
                                 "X_uu", "Y_vv", "Z_ww", "K_pp", "M_qq", "N_rr")}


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


def load_table(name: str):
    """Numeric rows of a tests/data CSV ('#' comment lines, then one header line)."""
    import numpy as np

    text = (REPO / "tests" / "data" / name).read_text()
    lines = [ln for ln in text.splitlines() if ln and not ln.startswith("#")]
    return np.array([[float(c) for c in ln.split(",")] for ln in lines[1:]])


# ---------------------------------------------------------------------------------------------
# KaxanROV.fmu driver for the model tests: FMUSession, one instance reused via reset(start_values)
# ---------------------------------------------------------------------------------------------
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


MODEL_TOLERANCE = 1e-8     # fmi2SetupExperiment tolerance of the model tests


class FmuRunner:
    def __init__(self, path: Path):
        # required=KAXAN_INTERFACE (the default): every variable of fmus/KaxanROV.md, typed
        self.session = FMUSession(path, tolerance=MODEL_TOLERANCE, instance_name="kaxan_test")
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
        self.session.reset(start)               # fmi2Reset, setupExperiment(1e-8), init
        rows = [self.read_outputs()]
        for k in range(n):
            u = inputs_at(inputs, k)
            self.set_inputs([u[name] for name in rm.INPUT_NAMES])
            # FMUStepError if fmi2DoStep does not return fmi2OK; communication point k*step
            self.session.step(step)
            rows.append(self.read_outputs())
        return output_arrays(rows, step)


def output_arrays(rows: list, step: float) -> dict:
    """Rows of the reference model's outputs, one per communication point from t = 0, as
    {name: array} plus "time" (the shape kaxan.runner.thesis.reference_model.simulate returns)."""
    data = np.array(rows)
    res = {name: data[:, i] for i, name in enumerate(rm.OUTPUT_NAMES)}
    res["time"] = np.arange(len(rows)) * step
    return res
