"""The objectives an exercise can ask for, judged one sample (one communication step) at a time.

Each objective is built from its :class:`kaxan.runner.formats.exercise.ObjectiveSpec` and fed
the samples ``s`` (a mapping with at least t, x, y, z, psi, u, v, w and the altitude) while it
is the current one.  ``update`` returns events ``(kind, text)``; ``done`` and ``failed`` say how
it ended; ``target`` is the point the HUD gives distance and bearing to; ``path`` the reference
line of the path-deviation score; ``metrics`` objective-specific figures (touch-down speed,
in-view fraction).  Times are simulated seconds; a "continuous" duration restarts when the
condition breaks.
"""
from __future__ import annotations

import math

from ..common.angles import bearing, compass_text, relative_deg, wrap_pi

#: half the front camera's horizontal field of view [deg]: the viewer's front camera has a
#: 60 deg vertical field of view; at 16:9 that is 2 atan(tan(30 deg) 16/9) = 91.6 deg across
FRONT_CAMERA_HALF_FOV = 45.0
#: a hold that breaks after less than this is not worth an event [s]
_QUIET = 1.0


class Objective:
    kind = ""

    def __init__(self, spec, start):
        self.spec = spec
        self.label = spec.label
        self.start = start              # (x, y, z) where the attempt began
        self.done = False
        self.failed: str | None = None
        self.metrics: dict[str, float] = {}

    def update(self, s, ctx) -> list[tuple[str, str]]:
        return []

    def target(self):
        return None

    def progress(self) -> str:
        return ""

    def path(self) -> list[tuple[float, float]]:
        return [self.start[:2]]

    def jump(self) -> None:
        """The vehicle was moved (an instructor's teleport): forget the previous sample, so
        nothing is made of the jump (a gate crossed, a sweep round a leg)."""


class _Held:
    """A condition that must hold continuously for `duration` seconds."""

    def __init__(self, duration: float):
        self.duration = duration
        self.since: float | None = None
        self.best = 0.0

    def update(self, inside: bool, t: float) -> tuple[bool, float | None]:
        """(complete, length of a hold that just broke or None)."""
        if inside:
            if self.since is None:
                self.since = t
            self.best = max(self.best, t - self.since)
            return t - self.since >= self.duration - 1e-9, None
        broke = None if self.since is None else t - self.since
        self.since = None
        return False, broke

    def held(self, t: float) -> float:
        return 0.0 if self.since is None else t - self.since


class HoldDepth(Objective):
    kind = "hold_depth"

    def __init__(self, spec, start):
        super().__init__(spec, start)
        self.depth = spec.get("depth")
        self.tol = spec.get("tolerance")
        self.hold = _Held(spec.get("duration"))
        self._t = 0.0
        self._z = start[2]

    def update(self, s, ctx):
        self._t, self._z = s["t"], s["z"]
        inside = abs(s["z"] - self.depth) <= self.tol
        complete, broke = self.hold.update(inside, s["t"])
        events = []
        if broke is not None and broke >= _QUIET:
            events.append(("band", f"left the depth band after {broke:.1f} s"))
        if complete:
            self.done = True
        return events

    def target(self):
        return (None, None, self.depth)

    def progress(self):
        return f"held {self.hold.held(self._t):4.1f}/{self.hold.duration:.0f} s, z {self._z:.2f} m"


class Gates(Objective):
    kind = "gates"
    #: a plane crossing farther than this beside the frame does not count as trying the gate [m]
    NEAR = 4.0

    def __init__(self, spec, start):
        super().__init__(spec, start)
        self.gates = spec.gates
        self.next = 0
        self._prev = None

    def _local(self, g, s):
        dx, dy = s["x"] - g.x, s["y"] - g.y
        along = dx * math.cos(g.heading) + dy * math.sin(g.heading)
        across = -dx * math.sin(g.heading) + dy * math.cos(g.heading)
        return along, across, s["z"] - g.z

    def update(self, s, ctx):
        if self.next >= len(self.gates):
            return []
        g = self.gates[self.next]
        now = self._local(g, s)
        prev, self._prev = self._prev, now
        if prev is None or not (prev[0] < 0.0 <= now[0]):
            return []
        f = -prev[0] / (now[0] - prev[0])            # crossing between the two samples
        across = prev[1] + f * (now[1] - prev[1])
        dz = prev[2] + f * (now[2] - prev[2])
        k = self.next + 1
        if abs(across) <= g.width / 2 and abs(dz) <= g.height / 2:
            self.next += 1
            self._prev = None if self.next >= len(self.gates) else self._local(self.gates[self.next], s)
            if self.next >= len(self.gates):
                self.done = True
            return [("gate", f"gate {k} passed, {math.hypot(across, dz):.1f} m off centre")]
        if abs(across) <= g.width / 2 + self.NEAR and abs(dz) <= g.height / 2 + self.NEAR:
            side = "right" if across > 0 else "left"
            where = f"{abs(across) - g.width / 2:.1f} m too far {side}" if abs(across) > g.width / 2 else \
                f"{abs(dz) - g.height / 2:.1f} m too {'deep' if dz > 0 else 'shallow'}"
            return [("gate", f"gate {k} missed ({where}); turn back and pass it")]
        return []

    def jump(self):
        self._prev = None

    def target(self):
        if self.next >= len(self.gates):
            return None
        g = self.gates[self.next]
        return (g.x, g.y, g.z)

    def progress(self):
        return f"gate {min(self.next + 1, len(self.gates))} of {len(self.gates)}"

    def path(self):
        return [self.start[:2]] + [(g.x, g.y) for g in self.gates]


class StationKeep(Objective):
    kind = "station_keep"

    def __init__(self, spec, start):
        super().__init__(spec, start)
        self.x, self.y, self.z = spec.get("x"), spec.get("y"), spec.get("z")
        self.radius = spec.get("radius")
        self.dz = spec.get("depth_tolerance")
        self.hold = _Held(spec.get("duration"))
        self._t = 0.0
        self._d = math.nan

    def update(self, s, ctx):
        self._t = s["t"]
        self._d = math.hypot(s["x"] - self.x, s["y"] - self.y)
        inside = self._d <= self.radius and (self.dz is None or abs(s["z"] - self.z) <= self.dz)
        complete, broke = self.hold.update(inside, s["t"])
        events = []
        if broke is not None and broke >= _QUIET:
            events.append(("station", f"drifted off the marker after {broke:.1f} s"))
        if complete:
            self.done = True
        return events

    def target(self):
        return (self.x, self.y, self.z)

    def progress(self):
        return f"on station {self.hold.held(self._t):4.1f}/{self.hold.duration:.0f} s"

    def path(self):
        return [(self.x, self.y)]


class Circle(Objective):
    """Go round a point (a platform leg) inside a stand-off band and look at it from all sides.

    The sweep is the signed angle travelled around the point while inside the band (going
    back undoes progress).  The circle is cut into ``looks`` equal sectors, the first centred
    where the ROV first entered the band; in each, the point must be held within ``look_half_angle_deg`` of the
    bow for ``look_time`` s.  ``metrics["in_view"]`` is the fraction of in-band time with the
    point inside the front camera's field of view.  (Why looks and not "always in view": the
    lateral thruster 3 sits 0.135 m ahead of the CG, so its sway always comes with a yaw to
    the same side; circling while facing the centre needs the opposite pairing, which the
    KAXAN's thrusters cannot make.)
    """

    kind = "circle"

    def __init__(self, spec, start):
        super().__init__(spec, start)
        self.cx, self.cy = spec.get("x"), spec.get("y")
        self.rmin, self.rmax = spec.get("standoff_min"), spec.get("standoff_max")
        self.sweep_needed = math.radians(spec.get("sweep_deg", 360.0))
        self.looks = int(spec.get("looks", 4))
        self.look_time = spec.get("look_time", 3.0)
        self.look_half = spec.get("look_half_angle_deg", 20.0)
        self.sweep = 0.0
        self.theta0: float | None = None
        self._theta: float | None = None
        self.looked = [False] * self.looks
        self._look = _Held(self.look_time)
        self._sector: int | None = None
        self._t_band = 0.0
        self._t_view = 0.0
        self._t_prev: float | None = None
        self._r = math.nan
        self.metrics["in_view"] = math.nan

    def update(self, s, ctx):
        t = s["t"]
        dt = 0.0 if self._t_prev is None else t - self._t_prev
        self._t_prev = t
        theta = math.atan2(s["y"] - self.cy, s["x"] - self.cx)
        self._r = r = math.hypot(s["x"] - self.cx, s["y"] - self.cy)
        in_band = self.rmin <= r <= self.rmax
        events = []
        if in_band:
            if self.theta0 is None:
                self.theta0 = theta
                events.append(("circle", f"in the stand-off band at {r:.1f} m"))
            if self._theta is not None:
                self.sweep += wrap_pi(theta - self._theta)
            self._theta = theta
            rel = relative_deg(s["psi"], bearing(s["x"], s["y"], self.cx, self.cy))
            self._t_band += dt
            if abs(rel) <= FRONT_CAMERA_HALF_FOV:
                self._t_view += dt
            width = 2 * math.pi / self.looks         # sectors centred on the entry angle
            sector = int(((theta - self.theta0 + width / 2) % (2 * math.pi)) / width) % self.looks
            if sector != self._sector:
                self._look = _Held(self.look_time)
                self._sector = sector
            if not self.looked[sector]:
                complete, _ = self._look.update(abs(rel) <= self.look_half, t)
                if complete:
                    self.looked[sector] = True
                    events.append(("look", f"look {sum(self.looked)}/{self.looks} done "
                                           f"(from {compass_text(theta)}°)"))
        else:
            self._theta = None                        # progress only counts inside the band
            self._look.update(False, t)
        if self._t_band > 0:
            self.metrics["in_view"] = self._t_view / self._t_band
        if abs(self.sweep) >= self.sweep_needed - 1e-9 and all(self.looked):
            self.done = True
        return events

    def jump(self):
        self._theta = None
        self._t_prev = None

    def target(self):
        return (self.cx, self.cy, None)

    def progress(self):
        band = "in band" if self.rmin <= self._r <= self.rmax else \
            ("too close" if self._r < self.rmin else "too far")
        return (f"{abs(math.degrees(self.sweep)):3.0f}/{math.degrees(self.sweep_needed):.0f}°, "
                f"looks {sum(self.looked)}/{self.looks}, {self._r:.1f} m {band}")

    def path(self):
        r = 0.5 * (self.rmin + self.rmax)
        return [(self.cx + r * math.cos(2 * math.pi * k / 72), self.cy + r * math.sin(2 * math.pi * k / 72))
                for k in range(73)]


class Land(Objective):
    kind = "land"
    REARM = 0.1     # m above the seabed before another touch-down counts

    def __init__(self, spec, start, env):
        super().__init__(spec, start)
        self.x, self.y = spec.get("x"), spec.get("y")
        self.radius = spec.get("radius")
        self.max_speed = spec.get("max_speed")
        self.env = env
        self.armed = True
        self.metrics["touchdown_speed"] = math.nan
        self._alt = math.nan
        self._prev = None

    def jump(self):
        self._prev = None

    def update(self, s, ctx):
        self._alt = alt = self.env.altitude(s)
        prev, self._prev = self._prev, s
        if not self.armed:
            if alt > self.REARM:
                self.armed = True
            return []
        if alt > 0.0:
            return []
        self.armed = False
        # how fast it came down: the sample before the touch (an FMU's contact has already
        # stopped the ROV on the touching one; environment module docstring)
        speed = abs(sink_rate(prev if prev is not None else s))
        d = math.hypot(s["x"] - self.x, s["y"] - self.y)
        self.metrics["touchdown_speed"] = speed
        if speed >= self.max_speed:
            self.failed = f"hard landing: sinking at {speed:.2f} m/s at touch-down (limit {self.max_speed:.2f})"
            return [("touchdown", f"hard touch-down at {speed:.2f} m/s, {d:.1f} m from the target")]
        if d > self.radius:
            return [("touchdown", f"touched down {d:.1f} m from the target at {speed:.2f} m/s: "
                                  "lift off and try again")]
        self.done = True
        return [("touchdown", f"soft touch-down at {speed:.2f} m/s, {d:.1f} m from the target")]

    def target(self):
        return (self.x, self.y, self.env.touchdown_depth)

    def progress(self):
        return f"altitude {self._alt:5.2f} m"

    def path(self):
        return [self.start[:2], (self.x, self.y)]


class Reach(Objective):
    kind = "reach"

    def __init__(self, spec, start):
        super().__init__(spec, start)
        self.x, self.y, self.z = spec.get("x"), spec.get("y"), spec.get("z")
        self.radius = spec.get("radius")
        self.max_speed = spec.get("max_speed", 0.2)
        self.hold = _Held(spec.get("dwell", 2.0))
        self._d = math.nan
        self._t = 0.0

    def update(self, s, ctx):
        self._t = s["t"]
        self._d = math.hypot(s["x"] - self.x, s["y"] - self.y)
        speed = math.sqrt(s["u"] ** 2 + s["v"] ** 2 + s["w"] ** 2)
        inside = self._d <= self.radius and speed <= self.max_speed and \
            (self.z is None or abs(s["z"] - self.z) <= 1.0)
        complete, _ = self.hold.update(inside, s["t"])
        if complete:
            self.done = True
        return []

    def target(self):
        return (self.x, self.y, self.z)

    def progress(self, navigation: bool = True):
        """How far and how long; without navigation (the trainee finds the place) only how long."""
        stopped = f"stopped {self.hold.held(self._t):.1f} s" if self.hold.since else ""
        if not navigation:
            return stopped or "not there yet"
        return f"{self._d:5.1f} m to go" + (f", {stopped}" if stopped else "")

    def path(self):
        return [self.start[:2], (self.x, self.y)]


def sink_rate(s) -> float:
    """Vertical speed z_dot [m/s] (NED, + down) from the body velocities: the third row of
    J1(eta2) (thesis eq. 2.4), z_dot = -u sin(theta) + v cos(theta) sin(phi) + w cos(theta) cos(phi).
    For a level ROV this is w; at full ahead the KAXAN pitches some 25 deg, so w alone would not do."""
    st, ct = math.sin(s["theta"]), math.cos(s["theta"])
    return -s["u"] * st + s["v"] * ct * math.sin(s["phi"]) + s["w"] * ct * math.cos(s["phi"])


def make_objective(spec, start, env) -> Objective:
    if spec.type == "hold_depth":
        return HoldDepth(spec, start)
    if spec.type == "gates":
        return Gates(spec, start)
    if spec.type == "station_keep":
        return StationKeep(spec, start)
    if spec.type == "circle":
        return Circle(spec, start)
    if spec.type == "land":
        return Land(spec, start, env)
    if spec.type == "reach":
        return Reach(spec, start)
    raise ValueError(f"unknown objective type {spec.type!r}")
