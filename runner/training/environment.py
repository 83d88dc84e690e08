"""What is around the ROV: the seabed and the oil platform's legs (altitude, contacts).

Usage::

    env = Environment.of(scenario)                 # seabed depth, platform legs of the scenario
    env.altitude(sample)                           # skids above the seabed [m]
    tracker = ContactTracker(env)
    for kind, text in tracker.update(sample): ...  # ("contact", "seabed at 0.31 m/s"), ...

With an FMU that has the contact model (fmus/KaxanROV.md "Contact": outputs ``altitude``,
``seabed_contact``, ``structure_contact``, ``structure_clearance``, ``seabed_force``,
``structure_force``), a sample carries them (live, and in the telemetry a recording is judged
from) and they are used as they are: the FMU's altitude is that of the box's lowest corner,
a touch is its contact flag.  Without them (an older FMU, an old recording) the altitude is
computed here from the depth z (``seabed_depth - (z + ROV_HALF_HEIGHT)``) and a contact is
the ROV's skids reaching the seabed or its plan-view circle (``ROV_RADIUS``) touching a leg;
the vehicle then flies through both, and a touch is only counted.

A touch is judged by how fast the ROV came in: the speed on the sample *before* the touch
(the FMU's contact stops the ROV within one 16 ms step, so the speed on the touching sample
is what is left of it, not how hard it hit).
"""
from __future__ import annotations

import math

from ..formats.exercise import ROV_HALF_HEIGHT, ROV_RADIUS
from ..formats.scenario import PLATFORM_LEG_RADIUS

#: a contact ends when the gap is larger than this again [m] (one touch, one contact)
CONTACT_HYSTERESIS = 0.05


class Environment:
    def __init__(self, seabed_depth: float, legs=(), leg_radius: float = PLATFORM_LEG_RADIUS):
        self.seabed_depth = float(seabed_depth)
        self.legs = [tuple(map(float, leg)) for leg in legs]
        self.leg_radius = float(leg_radius)

    @classmethod
    def of(cls, scenario) -> "Environment":
        return cls(scenario.seabed_depth, scenario.platform_legs)

    @property
    def touchdown_depth(self) -> float:
        """Depth z of the CG when the skids touch the seabed (level ROV) [m]."""
        return self.seabed_depth - ROV_HALF_HEIGHT

    def altitude(self, s) -> float:
        """Height of the skids above the seabed [m] (a sample's own ``altitude`` if it has one)."""
        given = s.get("altitude")
        return float(given) if given is not None and math.isfinite(given) else self.altitude_at(s["z"])

    def altitude_at(self, z: float, given: float | None = None) -> float:
        """:meth:`altitude` of a vehicle at depth ``z`` whose own reading is ``given`` (or None)."""
        if given is not None and math.isfinite(given):
            return float(given)
        return self.seabed_depth - (z + ROV_HALF_HEIGHT)

    def gaps(self, s) -> list[tuple[str, float]]:
        """(obstacle, gap [m]) for the seabed and every leg; gap <= 0 is a contact."""
        out = [("seabed", self.altitude(s))]
        for i, (lx, ly) in enumerate(self.legs, start=1):
            d = math.hypot(s["x"] - lx, s["y"] - ly) - self.leg_radius - ROV_RADIUS
            out.append((f"platform leg {i}", d))
        return out


    def nearest_leg(self, s) -> int:
        """Number (1..) of the leg nearest the sample's position (0 without legs)."""
        if not self.legs:
            return 0
        d = [math.hypot(s["x"] - lx, s["y"] - ly) for lx, ly in self.legs]
        return d.index(min(d)) + 1

    def touches(self, s) -> list[tuple[str, bool, float]]:
        """(obstacle, touching now, gap [m]) for the seabed and the structures.  From the FMU's
        contact flags when the sample has them, else from :meth:`gaps`."""
        flag = s.get("seabed_contact")
        if flag is None or not math.isfinite(flag):
            return [(name, gap <= 0.0, gap) for name, gap in self.gaps(s)]
        out = [("seabed", flag > 0.5, self.altitude(s))]
        structure = s.get("structure_contact")
        if self.legs and structure is not None and math.isfinite(structure):
            gap = s.get("structure_clearance", math.inf)
            out.append((f"platform leg {self.nearest_leg(s)}", structure > 0.5,
                        gap if math.isfinite(gap) else math.inf))
        return out


def sink_rate(s) -> float:
    from .objectives import sink_rate as rate
    return rate(s) if "theta" in s else s.get("w", 0.0)


def approach_speed(name: str, s) -> float:
    """How fast a sample moves towards an obstacle: |z_dot| for the seabed, the horizontal
    speed for a leg [m/s]."""
    if name == "seabed":
        return abs(sink_rate(s))
    return math.hypot(s.get("u", 0.0), s.get("v", 0.0))


class ContactTracker:
    """Turns touches into contact events: one per touch (rising edge; a touch ends when the
    gap is larger than CONTACT_HYSTERESIS again), with the approach speed (the sample before
    the touch) and, from an FMU with contact, the force on the touching sample."""

    def __init__(self, env: Environment):
        self.env = env
        self.touching: set[str] = set()
        self.count = 0
        self._prev = None

    def update(self, s) -> list[tuple[str, str, str]]:
        """Events of this sample as (kind, obstacle, text); kind "contact"."""
        if not self.touching:          # the common case, from an FMU's contact flags: nothing
            seabed, structure = s.get("seabed_contact"), s.get("structure_contact", 0.0)
            if seabed is not None and seabed <= 0.5 and (structure is None or structure <= 0.5):
                self._prev = s         # (NaN flags fail the comparisons: the full path)
                return []
        events = []
        prev, self._prev = self._prev, s
        for name, touching, gap in self.env.touches(s):
            if name in self.touching:
                if not touching and gap > CONTACT_HYSTERESIS:
                    self.touching.discard(name)
                continue
            if touching:
                self.touching.add(name)
                self.count += 1
                speed = approach_speed(name, prev if prev is not None else s)
                force = s.get("seabed_force" if name == "seabed" else "structure_force")
                text = f"{name} at {speed:.2f} m/s"
                if force is not None and math.isfinite(force):
                    text += f", {force:.0f} N"
                events.append(("contact", name, text))
        return events

    def passed(self, s) -> None:
        """Samples without a touch up to ``s`` (their contact flags off, nothing touching)."""
        self._prev = s

    def jump(self) -> None:
        """The vehicle was moved (teleport): the next sample is not the continuation of this one."""
        self._prev = None
