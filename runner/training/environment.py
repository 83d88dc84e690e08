"""What is around the ROV: the seabed and the oil platform's legs (altitude, contacts).

Usage::

    env = Environment.of(scenario)                 # seabed depth, platform legs of the scenario
    env.altitude(sample)                           # skids above the seabed [m]
    tracker = ContactTracker(env)
    for kind, text in tracker.update(sample): ...  # ("contact", "seabed at 0.31 m/s"), ...

The FMU has no seabed or structures (yet): the altitude is computed here from the depth z
(``seabed_depth - (z + ROV_HALF_HEIGHT)``) and a contact is the ROV's skids reaching the
seabed or its plan-view circle (``ROV_RADIUS``) touching a leg.  A sample that already
carries ``altitude`` or ``contact`` (an FMU with those outputs, or a recording) is used as it
is, so FMU-side contact models replace these without changing the callers.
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
        if given is not None and math.isfinite(given):
            return float(given)
        return self.seabed_depth - (s["z"] + ROV_HALF_HEIGHT)

    def gaps(self, s) -> list[tuple[str, float]]:
        """(obstacle, gap [m]) for the seabed and every leg; gap <= 0 is a contact."""
        out = [("seabed", self.altitude(s))]
        for i, (lx, ly) in enumerate(self.legs, start=1):
            d = math.hypot(s["x"] - lx, s["y"] - ly) - self.leg_radius - ROV_RADIUS
            out.append((f"platform leg {i}", d))
        return out


def sink_rate(s) -> float:
    from .objectives import sink_rate as rate
    return rate(s) if "theta" in s else s.get("w", 0.0)


class ContactTracker:
    """Turns gaps into contact events: one per touch (rising edge, with hysteresis)."""

    def __init__(self, env: Environment):
        self.env = env
        self.touching: set[str] = set()
        self.count = 0

    def update(self, s) -> list[tuple[str, str, str]]:
        """Events of this sample as (kind, obstacle, text); kind "contact"."""
        events = []
        for name, gap in self.env.gaps(s):
            if name in self.touching:
                if gap > CONTACT_HYSTERESIS:
                    self.touching.discard(name)
                continue
            if gap <= 0.0:
                self.touching.add(name)
                self.count += 1
                speed = abs(sink_rate(s)) if name == "seabed" else math.hypot(s.get("u", 0.0), s.get("v", 0.0))
                events.append(("contact", name, f"{name} at {speed:.2f} m/s"))
        return events
