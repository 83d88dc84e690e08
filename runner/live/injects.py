"""The instructor's hand on a run: thruster faults, sensor biases, the pilot's instruments
(``sensor``: kaxan.runner.training.sensors), the current, pad loss, freeze, teleport, reset, fog and marks (commands of :mod:`kaxan.runner.formats.instructor`).

Usage (the runner loop, :class:`kaxan.runner.live.app.Simulator`)::

    injects = Injects(scenario, fault_inputs=True)
    text = apply(sim, command, "console")      # CommandError: refused, nothing changed
    for cmd in injects.due(t): apply(sim, cmd, "schedule")
    speed, alpha, beta = injects.current_at(t)
    injects.fault_values(t, exercise_faults)   # FAULT_REAL_INPUTS + FAULT_BOOLEAN_INPUTS order

What stays and what goes back: a rewind (the trainee's, or the instructor's ``reset``) takes the
vehicle, the set-points and the judge back to a checkpoint; the injects stay as they are (a
trainee cannot rewind out of a fault; ``fault N clear`` ends one), a current ramp is finished
at its target, and a scheduled inject fires once.  The exercise's own faults
(``[[exercise.fault]]``, briefed) come on top: efficiencies multiply, stuck and reversed add.
The trainee's HUD shows the exercise's faults, not the instructor's (finding those is the
exercise); the sensor biases are on the HUD as a real depth gauge and compass would show them.
"""
from __future__ import annotations

import math

from ..common.angles import wrap_pi
from ..formats.exercise import ROV_HALF_HEIGHT
from ..formats.instructor import Command, CommandError

#: the teleport's target must leave this much water under the skids [m]
TELEPORT_CLEARANCE = 0.1


def current_vector(speed: float, alpha: float, beta: float) -> tuple[float, float, float]:
    """NED velocity of the current, thesis eq. 2.19: V_c [cos a cos b, sin b, sin a cos b]."""
    return (speed * math.cos(alpha) * math.cos(beta), speed * math.sin(beta),
            speed * math.sin(alpha) * math.cos(beta))


def current_angles(v) -> tuple[float, float, float]:
    """(speed, alpha, beta) of a NED current velocity (inverse of :func:`current_vector`;
    a horizontal current has alpha = 0 and beta = the direction it flows to)."""
    n, e, d = v
    speed = math.sqrt(n * n + e * e + d * d)
    if speed == 0.0:
        return 0.0, 0.0, 0.0
    if abs(d) <= 1e-12 * speed:
        return speed, 0.0, math.atan2(e, n)
    beta = math.asin(max(-1.0, min(1.0, e / speed)))
    return speed, math.atan2(d, n), beta


class Injects:
    """What the instructor has set (see module docstring)."""

    def __init__(self, scenario, fault_inputs: bool):
        self.scenario = scenario
        self.fault_inputs = fault_inputs
        self.efficiency = [1.0] * 4
        self.stuck = [False] * 4
        self.reversed = [False] * 4
        self.depth_bias = 0.0
        self.heading_bias = 0.0          # rad
        self.ramp = None                 # (t0, t1, vector at t0, vector at t1): the instructor's current
        self.current_target = None       # (speed, towards_deg) of the last current inject
        self.pad_loss = False
        self.frozen = False
        self.fog = None                  # m, None: the scene's own
        self.schedule = list(getattr(scenario, "injects", []) or [])
        self._next = 0
        self.count = 0                   # injects applied
        self._fault_key = None           # fault_values' cache: (count, active exercise faults, faults)
        self._fault_values: list = []

    # -- checkpoints on disk (.recovery) ----------------------------------------------------------
    STATE = {"efficiency": "numbers4", "stuck": "bools4", "reversed": "bools4", "depth_bias": "number",
             "heading_bias": "number", "pad_loss": "bool", "frozen": "bool", "fog": "number?",
             "next": "integer", "count": "integer"}

    def state(self) -> dict:
        return {"efficiency": list(self.efficiency), "stuck": list(self.stuck), "reversed": list(self.reversed),
                "depth_bias": self.depth_bias, "heading_bias": self.heading_bias, "pad_loss": self.pad_loss,
                "frozen": self.frozen, "fog": self.fog, "next": self._next, "count": self.count,
                "ramp": None if self.ramp is None else [self.ramp[0], self.ramp[1], list(self.ramp[2]),
                                                        list(self.ramp[3])],
                "current_target": None if self.current_target is None else list(self.current_target)}

    def load_state(self, state: dict) -> None:
        self.efficiency, self.stuck, self.reversed = (list(state[k]) for k in ("efficiency", "stuck", "reversed"))
        self.depth_bias, self.heading_bias = state["depth_bias"], state["heading_bias"]
        self.pad_loss, self.frozen, self.fog = state["pad_loss"], state["frozen"], state["fog"]
        self._next, self.count = state["next"], state["count"]
        r = state.get("ramp")
        self.ramp = None if r is None else (r[0], r[1], tuple(r[2]), tuple(r[3]))
        c = state.get("current_target")
        self.current_target = None if c is None else tuple(c)
        self._fault_key = None

    @classmethod
    def check_state(cls, state: dict, where: str, error) -> dict:
        from .operator import check_fields

        check_fields(state, cls.STATE, where, error)
        r = state.get("ramp")

        def finite(v):
            return not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v)
        if r is not None and not (isinstance(r, list) and len(r) == 4 and finite(r[0]) and finite(r[1])
                                  and all(isinstance(x, list) and len(x) == 3 and all(map(finite, x))
                                          for x in r[2:])):
            raise error(f"{where}ramp: not [t0, t1, [n, e, d], [n, e, d]] or null ({r!r})")
        c = state.get("current_target")
        if c is not None and not (isinstance(c, list) and len(c) == 2 and all(map(finite, c))):
            raise error(f"{where}current_target: not [speed, towards] or null ({c!r})")
        return state

    # -- time ---------------------------------------------------------------------------------
    def due(self, t: float) -> list[Command]:
        """The scheduled commands whose time has come (each once)."""
        out = []
        while self._next < len(self.schedule) and self.schedule[self._next].t <= t + 1e-9:
            out.append(self.schedule[self._next].command)
            self._next += 1
        return out

    def next_due(self) -> float | None:
        """The time of the next scheduled command not yet due (None: none left)."""
        return self.schedule[self._next].t if self._next < len(self.schedule) else None

    def current_at(self, t: float, h: float = 0.0) -> tuple[float, float, float]:
        """(speed, alpha, beta) for the step from t to t + h: the scenario's (as it is at t), or
        the instructor's once set, ramped linearly (its value at the end of the step, so the
        first step after the command already moves, and a ramp of 0 s is a step change)."""
        if self.ramp is None:
            return self.scenario.current_at(t)
        t0, t1, v0, v1 = self.ramp
        t = t + h
        if t >= t1 - 1e-12:
            v = v1
        else:
            f = max(0.0, (t - t0) / (t1 - t0))
            v = tuple(a + f * (b - a) for a, b in zip(v0, v1))
        return current_angles(v)

    def ramp_left(self, t: float) -> float:
        return 0.0 if self.ramp is None else max(0.0, self.ramp[1] - t)

    def rewound(self, t: float) -> None:
        """The run went back to time t: a current ramp is finished at its target."""
        if self.ramp is not None:
            self.ramp = (t, t, self.ramp[3], self.ramp[3])

    # -- FMU inputs ---------------------------------------------------------------------------
    def thruster_state(self, t: float, exercise_faults=()) -> tuple[list, list, list]:
        """(efficiency, stuck, reversed) per thruster now: the injects with the exercise's faults."""
        eff, stuck, rev = list(self.efficiency), list(self.stuck), list(self.reversed)
        for f in exercise_faults:
            if t >= f.t - 1e-9:
                i = f.thruster - 1
                eff[i] *= f.efficiency
                stuck[i] = stuck[i] or f.stuck
                rev[i] = rev[i] or f.reversed
        return eff, stuck, rev

    def fault_values(self, t: float, exercise_faults=()) -> list:
        """The fault inputs in FAULT_REAL_INPUTS + FAULT_BOOLEAN_INPUTS order (the same list
        until an inject or an exercise fault changes them: do not modify it)."""
        active = 0
        for f in exercise_faults:
            if t >= f.t - 1e-9:
                active += 1
        key = (self.count, active, id(exercise_faults))     # every change goes through apply()
        if key != self._fault_key:
            eff, stuck, rev = self.thruster_state(t, exercise_faults)
            self._fault_values = eff + [self.depth_bias, self.heading_bias] + stuck + rev
            self._fault_numbers = tuple(eff + [self.depth_bias, self.heading_bias] + [int(b) for b in stuck + rev])
            self._fault_key = key
        return self._fault_values

    def fault_numbers(self, t: float, exercise_faults=()) -> tuple:
        """:meth:`fault_values` as the telemetry's numbers (the Booleans 0/1)."""
        self.fault_values(t, exercise_faults)
        return self._fault_numbers

    def dead(self, t: float, exercise_faults=()) -> list[int]:
        """Thrusters without thrust now (efficiency 0): an FMU without fault inputs gets 0 V on them."""
        eff, _, _ = self.thruster_state(t, exercise_faults)
        return [i + 1 for i, e in enumerate(eff) if e == 0.0]


def _needs_fault_inputs(sim, cmd: Command) -> None:
    if sim.fault_inputs:
        return
    v = cmd.values
    dead = cmd.name == "fault" and v["thruster"] in (1, 2) and (
        (v["mode"] == "efficiency" and v["value"] == 0.0) or v["mode"] == "clear")
    if not dead:
        raise CommandError(f"{cmd.name}: this FMU has no fault inputs (thrusterN_efficiency ...; "
                           "fmus/KaxanROV.md \"Faults\"): only a dead thruster 1 or 2 can be "
                           "emulated (fault 1 efficiency 0)")


def apply(sim, cmd: Command, source: str) -> str:
    """Carry out ``cmd`` on the Simulator ``sim`` now; returns the event text (also queued for
    the next telemetry row).  :class:`CommandError` if it cannot be done now (nothing changed)."""
    inj: Injects = sim.injects
    v = cmd.values
    n = cmd.name
    t = sim.t
    text = cmd.text()
    if n == "status":
        return "status"
    if n in ("freeze", "pad_loss", "reset") and sim.test_mode:
        raise CommandError(f"{n}: not in test mode (thesis §3.6.5: fixed commands, no pause, "
                           "no failsafe, no rewind)")
    if n == "current":
        v0 = current_vector(*inj.current_at(t))
        b = math.radians(v["towards_deg"])
        v1 = current_vector(v["speed"], 0.0, b)
        inj.ramp = (t, t + v["ramp"], v0, v1)
        inj.current_target = (v["speed"], v["towards_deg"])
    elif n == "fault":
        _needs_fault_inputs(sim, cmd)
        i = v["thruster"] - 1
        if v["mode"] == "efficiency":
            inj.efficiency[i] = v["value"]
        elif v["mode"] == "stuck":
            inj.stuck[i] = v["value"]
        elif v["mode"] == "reversed":
            inj.reversed[i] = v["value"]
        else:
            inj.efficiency[i], inj.stuck[i], inj.reversed[i] = 1.0, False, False
    elif n == "bias":
        _needs_fault_inputs(sim, cmd)
        if v["sensor"] == "depth":
            inj.depth_bias = v["value"]
        else:
            inj.heading_bias = v["value"]
    elif n == "pad_loss":
        if v["on"]:
            inj.pad_loss = True
            if not sim.failsafe or not sim.failsafe_reason.startswith("pad link lost"):
                sim.enter_failsafe("pad link lost (instructor)")
        else:
            inj.pad_loss = False
            sim.leave_failsafe("pad link back (instructor)")
    elif n == "freeze":
        inj.frozen = v["on"]
        if v["on"]:
            sim.pause(True, event=False)
        elif not getattr(sim, "_briefing", False):
            sim.pause(False, event=False)
    elif n == "teleport":
        teleport(sim, v["x"], v["y"], v["z"], v.get("heading_deg"))
    elif n == "reset":
        sim.reset_to_start()
    elif n == "fog":
        inj.fog = v["distance"]
    elif n == "sensor":
        if getattr(sim, "sensors", None) is None:
            raise CommandError("sensor: this run has no sensors (its scenario says [sensors] on = false)")
        sim.sensors.inject(v["sensor"], v["mode"], v.get("value"))
    inj.count += 1
    sim.note_inject(cmd.kind, f"{text} ({source})")
    return text


def teleport(sim, x: float, y: float, z: float, heading_deg: float | None) -> None:
    """Put the ROV at (x, y, z) at rest, level, heading ``heading_deg`` (default: as it is),
    keeping the simulated time: the FMU is re-initialised there (fmi2Reset, start values, start
    time now).  Z_d and psi_d follow, so the holds keep it there."""
    limit = sim.exercise.env.seabed_depth - ROV_HALF_HEIGHT - TELEPORT_CLEARANCE
    if z > limit:
        raise CommandError(f"teleport: z = {z:g} m is not above the seabed (at {sim.exercise.env.seabed_depth:g} m; "
                           f"z at most {limit:.2f} m)")
    session = sim.session
    if not hasattr(session, "reset"):
        raise CommandError("teleport: this session cannot be re-initialised")
    psi = wrap_pi(sim.out[5] if heading_deg is None else math.radians(heading_deg))
    start = dict(session.start_values)
    start.update(x_start=x, y_start=y, z_start=z, phi_start=0.0, theta_start=0.0, psi_start=psi)
    session.reset(start, start_time=sim.t)
    sim.depth_ref = min(max(0.0, z), sim.max_depth_ref)
    sim.heading_ref = psi
    sim.out = sim.read_outputs()
    sim.exercise.jump()
