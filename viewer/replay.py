"""Replay of a recorded run (the runner's telemetry CSV, thesis §3.6.5 record).

Usage::

    run = Replay.load("runs/test.csv")
    msg = run.at(12.5)                       # StateMessage at t = 12.5 s (interpolated)
    source = ReplaySource(run, speed=2.0)    # plays on the wall clock; pause(), seek(), faster()

Columns are the FMI names written by :mod:`kaxan.runner.formats.telemetry` (``COLUMNS``):
``time`` and ``x y z phi theta psi`` are required; ``u v w p q r``,
``V1..V4``, the set-points ``depth_ref`` and ``heading_ref`` (the thesis'
Z_d and psi_d), ``depth_hold``, ``heading_hold``, ``camera_angle``,
``camera_height``, ``pad_connected``, ``failsafe`` are used when present
(files with the pre-FMI names ``t``, ``Z_d``, ``psi_d`` are not read).
Between rows values are interpolated linearly (angles unwrapped first); the
hold switches and other flags step (value of the last row at or before t).
At a row's time the state is that row, as float32: the file is streamed and only the
columns a frame uses are kept, time as float64 and the signals as float32 (what the
renderer draws with), so a 10^6-row run needs about 100 MB, not the text's size many times.
The recording's events (objective reached, gates, current changes, hold toggles, failsafe,
contacts, ...: the ``event`` column) are on the timeline of the HUD; N / B jump to the
next / previous one.  Contacts (``contact`` and ``touchdown`` events) leave their marks in the
scene from the time they happened and flash the window as the replay passes them
(:meth:`ReplaySource.contact_marks`). A run with a tether (``kaxan run --system``) has its columns
(:func:`kaxan.runner.formats.telemetry.tether_columns`): the replay draws it from them, its
points interpolated between rows like the pose.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..runner.formats.stream import (FLAG_DEPTH_HOLD, FLAG_FAILSAFE, FLAG_HEADING_HOLD, FLAG_PAD_CONNECTED,
                           StateMessage, TetherMessage)
from ..runner.common.errors import InputError
from ..runner.formats.telemetry import TETHER_SCALARS, TIME_COLUMN

REQUIRED = ("x", "y", "z", "phi", "theta", "psi")
#: every column a frame can use (the telemetry has more)
COLUMNS = (TIME_COLUMN,) + REQUIRED + ("u", "v", "w", "p", "q", "r", "V1", "V2", "V3", "V4",
                                       "depth_ref", "heading_ref", "camera_angle", "camera_height",
                                       "depth_hold", "heading_hold", "pad_connected", "failsafe")
FLAG_COLUMNS = (("depth_hold", FLAG_DEPTH_HOLD), ("heading_hold", FLAG_HEADING_HOLD),
                ("pad_connected", FLAG_PAD_CONNECTED), ("failsafe", FLAG_FAILSAFE))
ANGLES = {"phi": 2 * math.pi, "theta": 2 * math.pi, "psi": 2 * math.pi, "heading_ref": 2 * math.pi,
          "camera_angle": 360.0}
DEFAULTS = {"camera_angle": StateMessage.camera_angle, "camera_height": StateMessage.camera_height}


class ReplayError(InputError, ValueError):
    """A telemetry file the replay cannot use."""


def _ffill(a: np.ndarray, default: float) -> np.ndarray:
    """Replace NaN by the last valid value before it (or `default`); same dtype, no copy
    when there is nothing to replace."""
    bad = ~np.isfinite(a)
    if not bad.any():
        return a
    idx = np.where(~bad, np.arange(len(a)), 0)
    np.maximum.accumulate(idx, out=idx)
    out = a[idx]
    out[~np.isfinite(out)] = default
    return out


class Replay:
    """A recorded run as arrays over time, sampled with :meth:`at`."""

    def __init__(self, columns: dict, name: str = "<replay>"):
        self.name = name
        missing = [c for c in (TIME_COLUMN,) + REQUIRED if c not in columns]
        if missing:
            raise ReplayError(f"{name}: telemetry lacks column(s) {', '.join(missing)}")
        t = np.asarray(columns[TIME_COLUMN], dtype=float)
        ok = np.isfinite(t)
        if ok.sum() == 0:
            raise ReplayError(f"{name}: no rows with a finite time")
        pick = None                                   # rows to keep, in time order
        if not ok.all() or not np.all(t[1:] >= t[:-1]):
            pick = np.flatnonzero(ok)[np.argsort(t[ok], kind="stable")]
        self.t = t if pick is None else t[pick]
        self.data: dict[str, np.ndarray] = {}
        for k, v in columns.items():
            if k == TIME_COLUMN:
                continue
            a = np.asarray(v)
            if a.dtype.kind != "f":
                a = a.astype(float)
            a = a if pick is None else a[pick]
            a = _ffill(a, DEFAULTS.get(k, 0.0))
            if k in ANGLES:
                a = np.unwrap(a, period=ANGLES[k]).astype(a.dtype, copy=False)
            self.data[k] = a
        self.rows = len(self.t)
        self.events: list = []            # (time, kind, text) from the event column
        self.tether_points = 0
        while all(f"tether.{a}{self.tether_points}" in self.data for a in "xyz"):
            self.tether_points += 1
        if self.tether_points < 2 or any(c not in self.data for c in TETHER_SCALARS):
            self.tether_points = 0

    @classmethod
    def load(cls, path) -> "Replay":
        from ..runner.formats.telemetry import read_events, read_telemetry, telemetry_columns
        path = Path(path)
        try:                 # the telemetry reader names the file: missing, a folder, not a CSV

            tether = tuple(c for c in telemetry_columns(path) if c.startswith("tether."))
        except ValueError as exc:
            raise ReplayError(str(exc)) from None
        dtypes = {c: np.float32 for c in COLUMNS + tether}
        dtypes.update({c: np.float16 for c, _ in FLAG_COLUMNS})   # 0/1 (NaN: not written)
        dtypes[TIME_COLUMN] = np.float64
        try:
            columns = read_telemetry(path, COLUMNS + tether, dtypes)
            events = read_events(path)
        except (ValueError, UnicodeDecodeError) as exc:
            text = str(exc)
            raise ReplayError(text if text.startswith(str(path)) else f"{path}: {text}") from None
        run = cls(columns, str(path))
        run.events = [e for e in events if e[1] != "start"]
        return run

    def current_at(self, t: float):
        """(speed [m/s], towards [deg]) of the recorded sea current at t, or None."""
        if "current_speed" not in self.data:
            return None
        from ..runner.common.angles import compass_deg
        speed, alpha, beta = (self._step(k, t) for k in ("current_speed", "current_alpha", "current_beta"))
        return speed, compass_deg(math.atan2(math.sin(beta), math.cos(alpha) * math.cos(beta)))

    def check_time(self, t: float, option: str = "--at") -> float:
        """``t`` when it lies within the recording, else a ReplayError naming ``option``."""
        if not (math.isfinite(t) and self.start <= t <= self.end):
            raise ReplayError(f"{option} {t:g}: outside the recording {self.name} "
                              f"(t = {self.start:g} .. {self.end:g} s)")
        return t

    @property
    def start(self) -> float:
        return float(self.t[0])

    @property
    def end(self) -> float:
        return float(self.t[-1])

    def _value(self, key: str, t: float, default: float = 0.0) -> float:
        a = self.data.get(key)
        if a is None:
            return DEFAULTS.get(key, default)
        # linear between the two rows around t (np.interp would copy a float32 column to
        # float64 on every call); angles stay unwrapped, and at a row's time the row itself
        i = int(np.searchsorted(self.t, t, side="right")) - 1
        if i < 0:
            return float(a[0])
        if i >= len(self.t) - 1 or self.t[i] == t:
            return float(a[min(i, len(a) - 1)])
        t0, t1 = self.t[i], self.t[i + 1]
        return float(a[i] + (float(a[i + 1]) - float(a[i])) * (t - t0) / (t1 - t0))

    def _step(self, key: str, t: float) -> float:
        a = self.data.get(key)
        if a is None:
            return 0.0
        i = max(0, int(np.searchsorted(self.t, t, side="right")) - 1)
        return float(a[i])

    def at(self, t: float) -> StateMessage:
        """The recorded state at simulation time t (clamped to the run)."""
        if not math.isfinite(t):
            raise ValueError(f"replay time must be finite, got {t}")
        t = min(max(t, self.start), self.end)
        flags = 0
        for key, bit in FLAG_COLUMNS:
            if self._step(key, t) > 0.5:
                flags |= bit
        i = max(0, int(np.searchsorted(self.t, t, side="right")) - 1)
        return StateMessage(
            seq=i, t=t,
            eta=tuple(self._value(k, t) for k in REQUIRED),
            nu=tuple(self._value(k, t) for k in ("u", "v", "w", "p", "q", "r")),
            voltages=tuple(self._value(f"V{k}", t) for k in range(1, 5)),
            depth_ref=self._value("depth_ref", t), heading_ref=self._value("heading_ref", t),
            camera_angle=self._value("camera_angle", t), camera_height=self._value("camera_height", t),
            wall_time=t, flags=flags, tether=self.tether_at(t) if self.tether_points else None)

    def tether_at(self, t: float) -> TetherMessage:
        """The recorded tether at t: its readings and points, linear between rows."""
        v = lambda k: self._value(k, t)                     # noqa: E731
        points = tuple(tuple(v(f"tether.{a}{i}") for a in "xyz") for i in range(self.tether_points))
        return TetherMessage(t=t, paid_out=v("tether.paid_out"), tension_top=v("tether.tension_top"),
                             tension_rov=v("tether.tension_rov"), distance=v("tether.distance"), points=points)


class ReplaySource:
    """Plays a Replay on the local clock: pause, speed, seek (same interface as LiveSource)."""

    SPEEDS = (0.1, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0)

    def __init__(self, replay: Replay, speed: float = 1.0, start: float | None = None, loop: bool = False):
        if not (math.isfinite(speed) and speed > 0):
            raise ValueError(f"replay speed must be positive, got {speed}")
        self.replay = replay
        self.speed = speed
        self.loop = loop
        self.paused = False
        self.sim_time = replay.start if start is None else min(max(start, replay.start), replay.end)
        self._last: float | None = None
        self.rejected = 0
        self.camera_resets = 0

    def update(self, now: float) -> int:
        if self._last is not None and not self.paused:
            self.sim_time += (now - self._last) * self.speed
            if self.sim_time > self.replay.end:
                if self.loop and self.replay.end > self.replay.start:
                    span = self.replay.end - self.replay.start
                    self.sim_time = self.replay.start + (self.sim_time - self.replay.start) % span
                else:
                    self.sim_time = self.replay.end
        self._last = now
        return 0

    def state(self, now: float) -> StateMessage:
        return self.replay.at(self.sim_time)

    def toggle_pause(self) -> None:
        self.paused = not self.paused

    def faster(self, steps: int = 1) -> None:
        i = min(range(len(self.SPEEDS)), key=lambda k: abs(self.SPEEDS[k] - self.speed))
        self.speed = self.SPEEDS[min(max(i + steps, 0), len(self.SPEEDS) - 1)]

    def seek(self, dt: float) -> None:
        self.sim_time = min(max(self.sim_time + dt, self.replay.start), self.replay.end)

    def link_ok(self, now: float) -> bool:
        return True

    def timeline(self) -> dict:
        return {"start": self.replay.start, "end": self.replay.end, "t": self.sim_time, "events": self.replay.events}

    def current(self):
        return self.replay.current_at(self.sim_time)

    def jump_event(self, direction: int) -> None:
        """To the next (+1) or previous (-1) event's time."""
        times = sorted({e[0] for e in self.replay.events})
        if direction > 0:
            later = [t for t in times if t > self.sim_time + 1e-6]
            if later:
                self.sim_time = later[0]
        else:
            earlier = [t for t in times if t < self.sim_time - 0.5]   # twice back steps past one
            self.sim_time = earlier[-1] if earlier else self.replay.start

    def contact_marks(self) -> list:
        """[t, obstacle, x, y, z] of the recorded touches up to the replay's time (as the runner
        sends them to the window: a seabed touch at the ROV's x, y; a leg's where the ROV was)."""
        marks = getattr(self, "_marks", None)
        if marks is None:
            marks = self._marks = []
            for t, kind, text in self.replay.events:
                if kind not in ("contact", "touchdown"):
                    continue
                obstacle = "seabed" if kind == "touchdown" or text.startswith("seabed") else \
                    text.split(" at ")[0]
                m = self.replay.at(t)
                marks.append([t, obstacle, m.eta[0], m.eta[1], m.eta[2]])
        return [m for m in marks if m[0] <= self.sim_time + 1e-9]

    def real_time_factor(self) -> float | None:
        return 0.0 if self.paused else self.speed

    def label(self) -> str:
        state = "PAUSED" if self.paused else f"x{self.speed:g}"
        return f"REPLAY {state} {self.sim_time - self.replay.start:.1f}/{self.replay.end - self.replay.start:.1f} s"
