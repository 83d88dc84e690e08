"""Test doubles shared by the runner tests: a fake FMU session, a fake pad, a fake clock."""
from __future__ import annotations

import math
import os
from pathlib import Path

import pytest

from kaxan.runner.fmi.session import OUTPUTS
# the KaxanROV parameter sets and FMU driver of the model tests are the measurement code of
# kaxan.runner.thesis.agreement (what `kaxan claims` measures), not a copy of it
from kaxan.runner.thesis.agreement import (ZERO_DAMPING, FmuModelRunner as FmuRunner,  # noqa: F401
                                           inputs_at, neutral, output_arrays)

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


def load_table(name: str):
    """Numeric rows of a tests/data CSV, or of a datasheet table shipped in runner/thesis/data
    ('#' comment lines, then one header line)."""
    import numpy as np

    path = REPO / "tests" / "data" / name
    text = (path if path.is_file() else REPO / "runner" / "thesis" / "data" / name).read_text()
    lines = [ln for ln in text.splitlines() if ln and not ln.startswith("#")]
    return np.array([[float(c) for c in ln.split(",")] for ln in lines[1:]])
