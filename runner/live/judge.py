"""The judge of the loop: the exercise judged on every sample, the session's events, the marks.

Usage (:class:`~kaxan.runner.live.app.Simulator`)::

    judge = Judge(scenario, say=print)
    judge.note("pause", "paused at t = 3.00 s")       # a session event for the next row
    events = judge.update(sample, t)                  # the exercise's and the session's events
    judge.finished, judge.run.state, judge.run.reason

The exercise itself is :class:`kaxan.runner.training.exercise.ExerciseRun` (the same code judges
a recording in ``kaxan report``); this part adds what only the live run has: the events of the
session (pause, rewind, the instructor's injects ...), the last few events for the HUD, and the
marks where the ROV touched the seabed or a leg.
"""
from __future__ import annotations

import math

from ..training.exercise import ExerciseRun

#: contact marks kept for the window (where the ROV touched)
MAX_MARKS = 20
#: events the runner's log says as they happen
SAID = ("objective", "pass", "fail", "gate", "touchdown", "contact", "fault", "look", "controller", "window", "recover")


class Judge:
    def __init__(self, scenario, say=print):
        self.run = ExerciseRun(scenario)
        self.say = say
        self.pending: list = []            # session events for the next row
        self.recent: list = []             # the last events (t, kind, text) for the HUD
        self.marks: list = []              # (t, obstacle, x, y, z) of the touches
        self._touches_seen = 0
        self.altitude: float | None = None
        self.sample: dict | None = None

    @property
    def env(self):
        return self.run.env

    @property
    def finished(self) -> bool:
        return self.run.finished

    def note(self, kind: str, text: str) -> None:
        self.pending.append((kind, text))

    def update(self, s: dict, t: float) -> list:
        """Judge the sample ``s`` at time ``t``; its events (with the pending session events)."""
        self.sample = s
        self.altitude = self.run.env.altitude(s)
        events = self.pending
        if events and any(k == "inject" and x.startswith("teleport to ") for k, x in events):
            self.run.jump()        # (again: kaxan report does it on this row too)
        judged = self.run.update(s)
        if judged or events:
            events = events + judged
            self.pending = []
        self._mark_touches(s, t)
        if events:
            for kind, text in events:
                if kind != "start":
                    self.recent.append((t, kind, text))
                    if kind in SAID:
                        self.say(f"t = {t:7.2f} s  {kind}: {text}")
            del self.recent[:-6]
        return events

    def quiet(self, current: tuple, heading_hold: bool, failsafe: bool, contact: bool,
              previous_current: tuple | None = None) -> bool:
        """A sample with these inputs and contact flags (``contact``: either one on, or unknown)
        would have no event and change nothing but the time and the last sample
        (ExerciseRun.quiet; no session event waiting).  ``previous_current``: the current of
        the sample before, when that one was let pass too (else the judge's last sample's)."""
        return not self.pending and not contact and self.run.quiet(current, heading_hold, failsafe, previous_current)

    def passed_quietly(self, s: dict) -> None:
        """The judge as :meth:`update` leaves it after quiet samples (:meth:`quiet`) up to ``s``."""
        self.sample = s
        self.altitude = self.run.env.altitude(s)
        self.run.passed_quietly(s)

    def resumed(self, run: ExerciseRun) -> None:
        """The judge of a recording up to a checkpoint takes over (``kaxan run --resume``)."""
        self.run = run
        self._touches_seen = run.contacts.count

    def rewound(self, run: ExerciseRun) -> None:
        """The judge of a checkpoint takes over (a copy, so the checkpoint can be returned to)."""
        self.run = run.snapshot()
        self._touches_seen = self.run.contacts.count

    def _mark_touches(self, s: dict, t: float) -> None:
        """New touches of the judge's contact tracker become marks: where the ROV touched."""
        tracker = self.run.contacts
        if tracker.count < self._touches_seen:          # a rewound judge
            self._touches_seen = tracker.count
        if tracker.count == self._touches_seen:
            return
        self._touches_seen = tracker.count
        env = self.run.env
        for name in sorted(tracker.touching):
            if any(m[1] == name and t - m[0] < 0.5 for m in self.marks):
                continue
            if name == "seabed":
                point = (s["x"], s["y"], env.seabed_depth)
            else:
                lx, ly = env.legs[env.nearest_leg(s) - 1]
                d = math.hypot(s["x"] - lx, s["y"] - ly) or 1.0
                r = env.leg_radius
                point = (lx + (s["x"] - lx) * r / d, ly + (s["y"] - ly) * r / d, s["z"])
            self.marks.append((t, name, *point))
        del self.marks[:-MAX_MARKS]
