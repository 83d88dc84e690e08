"""One attempt at an exercise (or a free flight), judged sample by sample.

Usage::

    run = ExerciseRun(scenario)                   # scenario.exercise may be None: free flight
    for s in samples:                             # mappings: t, x, y, z, psi, u, v, w, V1..V4,
        events = run.update(s)                    #   depth_ref, heading_ref, heading_hold, failsafe,
        ...                                       #   current_speed/alpha/beta [, altitude]
    run.state, run.reason                         # "running" | "passed" | "failed"
    values = run.metric_values()                  # time, iae_depth, ... (kaxan.runner.training.scoring)

Events ``(kind, text)`` come from the samples alone (so a recording gives the same ones):
``start``, ``hold`` (heading hold on/off), ``failsafe``, ``current`` (a change of the sea
current), ``contact``, ``fault``, the objectives' own (``gate``, ``look``, ``touchdown``,
``band``, ``station``, ``circle``), ``objective`` (one reached) and ``pass`` / ``fail``.
The runner adds session events (``pause``, ``resume``, ``restart``, ``rewind``, ``quit``, and
the instructor's ``inject`` and ``mark``) that no sample shows; :data:`SESSION_KINDS`.
"""
from __future__ import annotations

import copy
import math
import operator

from ..common.angles import bearing, compass_deg, compass_reading, compass_text
from .environment import ContactTracker, Environment
from .objectives import make_objective

SESSION_KINDS = ("start", "pause", "resume", "restart", "rewind", "quit", "note", "inject", "mark", "window",
                 "recover")
#: an "inject" event whose text starts with this moved the vehicle (the judge forgets the
#: sample before it: :meth:`ExerciseRun.jump`)
TELEPORT_EVENT_PREFIX = "teleport to "
#: a "rewind" event's text starts with this and the time of the checkpoint the run went back to
REWIND_EVENT_PREFIX = "back to t = "
VOLTAGES = ("V1", "V2", "V3", "V4")
#: what the judge keeps of each sample for the score (ExerciseRun.rec)
HISTORY = ("t", "x", "y", "z", "depth_ref", "heading_ref", "psi", "heading_hold") + VOLTAGES
_history_row = operator.itemgetter(*HISTORY)


def describe_current(speed: float, alpha: float, beta: float) -> str:
    """The sea current as a pilot reads it (thesis eq. 2.19: nu_c^E = V_c [cos a cos b, sin b, sin a cos b])."""
    if speed <= 0.0:
        return "no current"
    towards = compass_deg(math.atan2(math.sin(beta), math.cos(alpha) * math.cos(beta)))
    down = math.sin(alpha) * math.cos(beta)
    vertical = f", {abs(down) * speed:.2f} m/s {'down' if down > 0 else 'up'}" if abs(down) > 0.01 else ""
    return f"current {speed:.2f} m/s towards {compass_reading(towards)}°{vertical}"


class ExerciseRun:
    def __init__(self, scenario):
        self.scenario = scenario
        self.exercise = scenario.exercise
        self.env = Environment.of(scenario)
        self.contacts = ContactTracker(self.env)
        self.state = "running"
        self.reason = ""
        self.t = 0.0
        self.t_end: float | None = None
        self.objectives = []
        self.index = 0
        self.start = None
        self.path = None
        self._prev = None
        self._faults_done: set[int] = set()
        self._told_current = None
        self.penalty_contacts = 0
        # per-sample records for the score (:attr:`rec`): one tuple of HISTORY a sample, in a
        # list that only grows; a snapshot shares it and keeps its own length, so a checkpoint
        # costs the same at t = 10 s and after an hour
        self._history: list[tuple] = []
        self._history_len = 0

    def snapshot(self) -> "ExerciseRun":
        """An independent copy of the judge as it is now (a rewind checkpoint); the scenario,
        the exercise and the environment are shared, they do not change, and so are the samples
        recorded so far (the copy's are the first ``_history_len``)."""
        shared = {id(self.scenario): self.scenario, id(self.exercise): self.exercise,
                  id(self.env): self.env, id(self._history): self._history}
        return copy.deepcopy(self, shared)

    @property
    def rec(self) -> dict:
        """The per-sample records for the score: {t, x, y, z, depth_ref, heading_error_deg
        (|psi_d - psi| while heading hold is on, else 0), effort (sum |V|)} as float arrays."""
        import numpy as np

        n = self._history_len
        h = np.array(self._history[:n], dtype=float).reshape(n, len(HISTORY))
        col = {name: h[:, i] for i, name in enumerate(HISTORY)}
        error = np.fmod(col["heading_ref"] - col["psi"] + math.pi, 2.0 * math.pi)   # wrap_pi, vectorised
        error[error <= 0.0] += 2.0 * math.pi
        error = np.abs(np.degrees(error - math.pi))
        return {"t": col["t"], "x": col["x"], "y": col["y"], "z": col["z"], "depth_ref": col["depth_ref"],
                "heading_error_deg": np.where(col["heading_hold"] != 0.0, error, 0.0),
                "effort": np.abs(h[:, HISTORY.index("V1"):HISTORY.index("V4") + 1]).sum(axis=1)}

    def jump(self) -> None:
        """The vehicle was teleported: the next sample does not continue from the last one."""
        self.contacts.jump()
        for o in self.objectives:
            o.jump()

    # -- the samples ------------------------------------------------------------------------
    @property
    def current(self):
        return self.objectives[self.index] if self.index < len(self.objectives) else None

    @property
    def finished(self) -> bool:
        return self.state != "running"

    def _begin(self, s) -> list:
        self.start = (s["x"], s["y"], s["z"])
        self._told_current = (s["current_speed"], s["current_alpha"], s["current_beta"])
        ex = self.exercise
        if ex is not None:
            self.objectives = [make_objective(spec, self.start, self.env) for spec in ex.objectives]
            self.path = [p for o in self.objectives for p in o.path()]
        else:
            self.path = [self.start[:2]]
        return [("current", describe_current(s["current_speed"], s["current_alpha"], s["current_beta"]))] \
            if s.get("current_speed", 0.0) > 0.0 else []

    def update(self, s) -> list[tuple[str, str]]:
        """Judge one sample; returns its events.  Samples after the end are ignored."""
        if self.finished:
            return []
        events = self._begin(s) if self.start is None else []
        self.t = t = s["t"]
        events += self._operator_events(s)
        for _, obstacle, text in self.contacts.update(s):
            land = self.current is not None and self.current.kind == "land"
            if obstacle == "seabed" and land:
                continue                 # a touch-down: the landing objective judges it
            self.penalty_contacts += 1
            events.append(("contact", text))
        ex = self.exercise
        if ex is not None:
            for i, fault in enumerate(ex.faults):
                if i not in self._faults_done and t >= fault.t - 1e-9:
                    self._faults_done.add(i)
                    events.append(("fault", fault.text()))
            obj = self.current
            if obj is not None:
                events += obj.update(s, self)
                if obj.failed:
                    self._finish("failed", obj.failed, events)
                elif obj.done:
                    events.append(("objective", f"done: {obj.label}"))
                    self.index += 1
                    if self.current is None:
                        self._finish("passed", f"all objectives done in {t:.1f} s", events)
            if not self.finished:
                if ex.max_contacts is not None and self.penalty_contacts > ex.max_contacts:
                    n = self.penalty_contacts
                    self._finish("failed", f"{n} contact{'s' if n != 1 else ''} (at most {ex.max_contacts})", events)
                elif ex.area_radius is not None and \
                        math.hypot(s["x"] - self.start[0], s["y"] - self.start[1]) > ex.area_radius:
                    self._finish("failed", f"left the exercise area ({ex.area_radius:.0f} m around the start)",
                                 events)
                elif t >= ex.time_limit - 1e-9:
                    self._finish("failed", f"time limit {ex.time_limit:.0f} s reached", events)
        self._record(s)
        self._prev = s
        return events

    def quiet(self, current: tuple, heading_hold: bool, failsafe: bool, previous_current: tuple | None = None) -> bool:
        """Whether a sample with these inputs, and its contact flags off, would change nothing
        but the time and the last sample (no event): a free flight under way, nothing touching,
        the holds and failsafe the last sample's, the current as last told or still changing
        (:meth:`_operator_events` tells it once it is steady).  The live loop's blocks of
        steps (kaxan.runner.live.app) pass such samples by (:meth:`passed_quietly`) instead of
        judging each; ``previous_current``: the current of the sample before when that one was
        passed by too (else the last judged sample's)."""
        p = self._prev
        if p is None:
            return False
        if previous_current is None:
            previous_current = (p["current_speed"], p["current_alpha"], p["current_beta"])
        return (self.exercise is None and self.state == "running" and not self.contacts.touching
                and (current == self._told_current or current != previous_current)
                and bool(heading_hold) == bool(p["heading_hold"]) and bool(failsafe) == bool(p.get("failsafe", 0)))

    def passed_quietly(self, s) -> None:
        """The judge as :meth:`update` leaves it after quiet samples (:meth:`quiet`) up to ``s``."""
        self.t = s["t"]
        self.contacts.passed(s)
        self._prev = s

    def _operator_events(self, s) -> list:
        p = self._prev
        if p is None:
            return []
        events = []
        if bool(s["heading_hold"]) != bool(p["heading_hold"]):
            events.append(("hold", f"heading hold on, psi_d {compass_text(s['heading_ref'])}°"
                           if s["heading_hold"] else "heading hold off"))
        if bool(s.get("failsafe", 0)) != bool(p.get("failsafe", 0)):
            events.append(("failsafe", "FAILSAFE: operator voltages 0 V, depth held" if s.get("failsafe")
                           else "failsafe cleared"))
        # a change of the current is told once it is steady again (two samples alike): a step
        # change one sample late, a ramp (an instructor's inject) once, at its end
        cur = (s["current_speed"], s["current_alpha"], s["current_beta"])
        if cur == (p["current_speed"], p["current_alpha"], p["current_beta"]) and cur != self._told_current:
            self._told_current = cur
            events.append(("current", describe_current(*cur)))
        return events

    def _finish(self, state: str, reason: str, events: list) -> None:
        self.state, self.reason, self.t_end = state, reason, self.t
        events.append(("pass" if state == "passed" else "fail", reason))

    def _record(self, s) -> None:
        if self.exercise is None:         # a free flight has no score: a day of it keeps nothing
            return
        history = self._history
        if len(history) > self._history_len:      # a rewound run: the samples after its checkpoint go
            del history[self._history_len:]
        history.append(_history_row(s))
        self._history_len += 1

    # -- what the HUD and the card show -----------------------------------------------------
    def objective_metrics(self) -> dict:
        out = {}
        for o in self.objectives:
            out.update({k: v for k, v in o.metrics.items() if not (k in out and math.isnan(v))})
        return out

    def metric_values(self) -> dict:
        from .scoring import metric_values
        return metric_values(self)

    def status(self, s=None) -> dict:
        """What the HUD needs: objective, progress, target distance and bearing, timer."""
        ex = self.exercise
        out = {"state": self.state, "reason": self.reason, "t": self.t, "contacts": self.penalty_contacts}
        if ex is None:
            return out
        out["time_limit"] = ex.time_limit
        out["step"] = f"{min(self.index + 1, len(self.objectives))}/{len(self.objectives)}"
        obj = self.current
        if obj is None:
            return out
        out["objective"] = obj.label
        out["progress"] = obj.progress() if ex.navigation or obj.kind != "reach" else obj.progress(navigation=False)
        target = obj.target() if ex.navigation else None      # navigation = false: the trainee finds it
        if target is not None and s is not None:
            tx, ty, tz = target
            if tx is not None:
                out["distance"] = math.hypot(tx - s["x"], ty - s["y"])
                out["bearing"] = compass_deg(bearing(s["x"], s["y"], tx, ty))
                out["target_xy"] = (tx, ty)
            if tz is not None:
                out["depth_to_go"] = tz - s["z"]
        return out
