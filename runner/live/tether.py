"""The umbilical in a flown system (``kaxan run --system``): winch, readings, points to draw.

Usage::

    sim = CoSimulation(load_system("systems/kaxan-tether.xml"), ...)
    tether = TetherLink.find(sim, log=print)       # None without a tether in the system
    tether.before_step(winch_rate, h, current)     # paid_out +- WINCH_RATE, the sea current
    sim.step(h)
    tether.after_step()                            # tension, distance, points
    tether.message()                               # TetherMessage for the viewer's stream
    tether.row()                                   # telemetry values (formats.telemetry.tether_columns)

A tether is any simulator of the file (not the vehicle) with the interface of
fmus/Tether.md: inputs ``paid_out``, ``top_x .. top_z`` and ``rov_x .. rov_z``, outputs
``tension_top``, ``tension_rov``, ``distance`` and ``node_x[i] .. node_z[i]``.  Its points,
from the surface end to the vehicle, are the surface end (its ``top_*`` inputs), its nodes and
its vehicle end (``rov_*``: the vehicle's attachment point the file connects to them).

The winch is the operator's (key map ``winch_out`` / ``winch_in``): it pays out or in at
:data:`~kaxan.runner.controls.keymap.WINCH_RATE` (0.5 m/s, about what an ROV's
tether winch runs at) between :data:`MIN_PAID_OUT` and the ``paid_out`` maximum the FMU declares
(else :data:`MAX_PAID_OUT`), unless the file connects ``paid_out`` to another FMU.  At the start
it pays out at least :data:`START_SLACK` times the distance between the ends, so that a
scenario that starts the vehicle further away than the file's cable does not begin with the
cable stretched.  The sea current of the scenario goes to the tether's ``current_*`` inputs as
to the vehicle's.
"""
from __future__ import annotations

import math

from ..controls.keymap import WINCH_RATE
from ..formats.stream import TetherMessage
from ..formats.telemetry import tether_columns

MIN_PAID_OUT = 2.0        # m: the winch never pays in below this
MAX_PAID_OUT = 200.0      # m: the drum, when the FMU declares no maximum
START_SLACK = 1.05        # paid out at t = 0: at least this times the distance between the ends

REQUIRED_INPUTS = ("paid_out", "top_x", "top_y", "top_z", "rov_x", "rov_y", "rov_z")
REQUIRED_OUTPUTS = ("tension_top", "tension_rov", "distance", "node_x[1]", "node_y[1]", "node_z[1]")
CURRENT_INPUTS = ("current_speed", "current_alpha", "current_beta")


class TetherLink:
    def __init__(self, sim, name: str, log=print):
        self.sim, self.name, self.log = sim, name, log
        session = sim.sessions[name]
        variables = session._vars
        n = 1
        while f"node_x[{n}]" in variables:
            n += 1
        self.nodes = n - 1
        q = lambda v: f"{name}.{v}"                          # noqa: E731
        ends = {c.target[1]: c.source for c in sim.system.connections if c.target[0] == name}
        # the vehicle end: the tether's rov_x .. inputs, which the master sets from the vehicle's
        # attachment point after each step (read there: one cheap getReal, not the vehicle's)
        self._read = sim.reader([q("tension_top"), q("tension_rov"), q("distance"),
                                 q("top_x"), q("top_y"), q("top_z")]
                                + [q(f"node_{a}[{i}]") for i in range(1, n) for a in "xyz"]
                                + [q(f"rov_{a}") for a in "xyz"])
        self.winch = "paid_out" not in ends
        current = [c for c in CURRENT_INPUTS if c in variables and c not in ends]
        self._current = [CURRENT_INPUTS.index(c) for c in current]
        setting = (["paid_out"] if self.winch else []) + current
        self._set = sim.setter([q(v) for v in setting]) if setting else None
        declared = variables["paid_out"].max
        self.max_paid_out = float(declared) if declared is not None else MAX_PAID_OUT
        self.paid_out = float(sim.get(q("paid_out")))
        self.values: list[float] = []
        self.after_step()
        if self.winch and self.paid_out < START_SLACK * self.distance:
            start = min(self.max_paid_out, math.ceil(START_SLACK * self.distance * 10) / 10)
            self.log(f"tether: the ends start {self.distance:.1f} m apart; paying out {start:g} m "
                     f"instead of {self.paid_out:g} m")
            self.paid_out = start

    @classmethod
    def find(cls, sim, log=print) -> "TetherLink | None":
        """The tether of a CoSimulation (module docstring), or None (one FMU, or no tether)."""
        system = getattr(sim, "system", None)
        if system is None:
            return None
        for s in system.simulators[1:]:
            variables = sim.sessions[s.name]._vars
            if all(variables.get(v) is not None and variables[v].causality == "input" for v in REQUIRED_INPUTS) \
                    and all(variables.get(v) is not None and variables[v].causality == "output"
                            for v in REQUIRED_OUTPUTS):
                return cls(sim, s.name, log)
        return None

    # -- readings ---------------------------------------------------------------------
    @property
    def tension_top(self) -> float:
        return self.values[0]

    @property
    def tension_rov(self) -> float:
        return self.values[1]

    @property
    def distance(self) -> float:
        return self.values[2]

    @property
    def points(self) -> list[tuple[float, float, float]]:
        """Surface end, nodes, vehicle end (NED)."""
        v = self.values[3:]
        return [tuple(v[i:i + 3]) for i in range(0, len(v), 3)]

    @property
    def columns(self) -> tuple[str, ...]:
        return tether_columns(self.nodes + 2)

    # -- the loop ---------------------------------------------------------------------
    def before_step(self, rate: float, h: float, current: tuple) -> None:
        """Winch at ``rate`` (+1 out, -1 in, 0 stop) for one step ``h``; the sea current."""
        if self.winch and rate:
            self.paid_out = min(self.max_paid_out, max(MIN_PAID_OUT, self.paid_out + rate * WINCH_RATE * h))
        if self._set is not None:
            self._set(([self.paid_out] if self.winch else []) + [current[i] for i in self._current])

    def after_step(self) -> None:
        self.values = self._read()
        if not self.winch:
            self.paid_out = float(self.sim.get(f"{self.name}.paid_out"))

    def restored(self) -> None:
        """After a rewind: the paid-out length is the one saved with the FMU state (an input)."""
        self.paid_out = float(self.sim.get(f"{self.name}.paid_out"))
        self.after_step()

    def message(self, t: float) -> TetherMessage:
        return TetherMessage(t=t, paid_out=self.paid_out, tension_top=self.tension_top,
                             tension_rov=self.tension_rov, distance=self.distance,
                             points=tuple(self.points))

    def row(self) -> list:
        """Telemetry: paid out, tensions, distance, then the points to the millimetre."""
        return [self.paid_out, self.tension_top, self.tension_rov, self.distance] + \
            [round(v, 3) for v in self.values[3:]]

    def final(self) -> dict:
        """The readings by telemetry name (RunResult.outputs)."""
        return {"tether.paid_out": self.paid_out, "tether.distance": self.distance,
                "tether.tension_top": self.tension_top, "tether.tension_rov": self.tension_rov}
