"""Test doubles shared by the runner tests: a fake FMU session, a fake pad, a fake clock."""
from __future__ import annotations

import math
import os
from pathlib import Path

import pytest

from runner.fmu_session import OUTPUTS

REPO = Path(__file__).resolve().parent.parent


def kaxan_fmu_path() -> Path:
    """fmus/KaxanROV.fmu, or $KAXAN_TEST_FMU (any FMU with the SPEC.md interface)."""
    return Path(os.environ.get("KAXAN_TEST_FMU", REPO / "fmus" / "KaxanROV.fmu"))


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

    def step(self, h=None):
        from runner.fmu_session import FMUStepError

        if self.fail_at is not None and self.time >= self.fail_at - 1e-12:
            raise FMUStepError(self.time, 3, f"fmi2DoStep at t = {self.time:.6g} s returned Error")
        self.time += h
        return self.time

    def reader(self, names):
        return lambda: [self.values[n] for n in names]

    def close(self):
        self.closed = True


class FakeJoystick:
    """What GamepadInput needs from pygame.joystick.Joystick."""

    def __init__(self, instance_id: int = 0, name: str = "Scripted pad", numaxes: int = 6):
        self._iid, self._name, self._n = instance_id, name, numaxes

    def get_instance_id(self):
        return self._iid

    def get_name(self):
        return self._name

    def get_numaxes(self):
        return self._n

    def get_axis(self, i):
        return 0.0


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
