"""Training exercises: the ``[exercise]`` section of a scenario file -> :class:`Exercise`.

A scenario (:mod:`kaxan.runner.formats.scenario`) becomes an exercise when it has an
``[exercise]`` section: a briefing, a time limit, objectives done in order, the score terms
and optional faults.  Parsing and checking live here (both the runner and the viewer read
scenario files); evaluating objectives and scores is :mod:`kaxan.runner.training`.

File layout (lengths in m, times in s of simulated time, angles in degrees)::

    [exercise]
    briefing = '''What the trainee reads before starting (several lines).'''
    time_limit = 120.0          # the attempt fails when it is reached
    order = 1                   # position in the picker (default 100)
    area_radius = 60.0          # optional: leaving this horizontal radius around the start fails
    max_contacts = 2            # optional: more contacts (seabed, platform legs) fail
    navigation = false          # optional: no distance and bearing to the target on the HUD and
                                #   no target marker (the trainee must find it: by sonar)
    competences = ["depth-control"]   # optional: the skills it assesses, ids of the centre's
                                # competence list (scenarios/centre/competences.toml; formats/competences.py):
                                # a passed attempt shows them in the trainee's logbook

    [[exercise.objective]]      # done one after the other
    type = "hold_depth"         # depth, tolerance, duration (continuously inside the band)
    type = "gates"              # gates = [{x, y, z, heading_deg, width, height}, ...] in order
    type = "station_keep"       # x, y, z, radius, depth_tolerance, duration
    type = "circle"             # x, y (a platform leg or any point), standoff_min, standoff_max,
                                #   sweep_deg (default 360), looks (default 4), look_time (3 s),
                                #   look_half_angle_deg (default 20)
    type = "land"               # x, y (target on the seabed), radius, max_speed (|w| at touch-down)
    type = "reach"              # x, y, z (optional), radius, max_speed (come to rest), dwell (s)
    label = "..."               # optional HUD text (a default is made from the numbers)

    [[exercise.score]]          # points = weight, linear from `good` (all) to `bad` (none)
    metric = "time"             # see SCORE_METRICS
    points = 30
    good = 45.0
    bad = 120.0

    [[exercise.fault]]          # a thruster fault from time t on, briefed (the HUD shows it)
    t = 0.0
    thruster = 1                # 1..4
    efficiency = 0.0            # optional, 0..1: fraction of its thrust (default 0: failed)
    stuck = false               # optional: it keeps the command it had at t
    reversed = false            # optional: it gets its command with the opposite sign

With an FMU that has the fault inputs (fmus/KaxanROV.md "Faults") these are its inputs
thrusterN_efficiency / _stuck / _reversed.  An FMU without them can only have a failed
thruster 1 or 2 (efficiency 0, not stuck, not reversed): its commanded voltage is forced to
0 V (3 and 4 are driven by the PIDs inside the FMU); ``Scenario.validate`` says so otherwise.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from .competences import is_competence_id

#: the metrics a score term may use (definitions: kaxan.runner.training.scoring)
SCORE_METRICS = ("time", "iae_depth", "iae_heading", "path_deviation", "effort", "contacts",
                 "touchdown_speed", "in_view")
OBJECTIVE_TYPES = ("hold_depth", "gates", "station_keep", "circle", "land", "reach")

#: ROV geometry used by the exercises [m]: half height (skids below the CG, thesis §2.5
#: 1.1 x 0.65 x 0.5 m box) and the radius of the circle around it in plan view that
#: counts as touching a vertical obstacle.
ROV_HALF_HEIGHT = 0.25
ROV_RADIUS = 0.45


@dataclass
class Gate:
    x: float
    y: float
    z: float
    heading: float          # rad: the direction of passage (the gate's normal)
    width: float
    height: float


@dataclass
class ObjectiveSpec:
    """One objective as written in the file; ``values`` holds the type's keys (SI, rad)."""

    type: str
    label: str
    values: dict = field(default_factory=dict)
    gates: list = field(default_factory=list)

    def get(self, key: str, default=None):
        return self.values.get(key, default)


@dataclass
class ScoreTerm:
    metric: str
    points: float
    good: float
    bad: float

    def award(self, value: float) -> float:
        """Points for a metric value: all at `good`, none at `bad`, linear between."""
        if not math.isfinite(value):
            return 0.0
        frac = (self.bad - value) / (self.bad - self.good)
        return self.points * min(1.0, max(0.0, frac))


@dataclass
class Fault:
    t: float
    thruster: int
    efficiency: float = 0.0
    stuck: bool = False
    reversed: bool = False

    @property
    def emulated_by_zero_volts(self) -> bool:
        """A failed thruster 1 or 2: what an FMU without fault inputs can do (0 V)."""
        return self.thruster in (1, 2) and self.efficiency == 0.0 and not self.stuck and not self.reversed

    def text(self) -> str:
        if self.stuck or self.reversed:
            parts = [w for w, on in (("stuck", self.stuck), ("reversed", self.reversed)) if on]
            if self.efficiency < 1.0:
                parts.append(f"efficiency {self.efficiency:.2f}")
            return f"thruster {self.thruster} " + ", ".join(parts)
        if self.efficiency == 0.0:
            return f"thruster {self.thruster} failed (no thrust)"
        return f"thruster {self.thruster} weak (efficiency {self.efficiency:.2f})"


@dataclass
class Exercise:
    briefing: str
    time_limit: float
    objectives: list
    score: list
    faults: list = field(default_factory=list)
    order: int = 100
    area_radius: float | None = None
    max_contacts: int | None = None
    #: the HUD shows the target's distance and bearing and the window its marker (false: the
    #: trainee finds it, e.g. by sonar in turbid water)
    navigation: bool = True
    competences: tuple = ()       # ids of the centre's competence list (formats/competences.py)

    @property
    def max_points(self) -> float:
        return sum(term.points for term in self.score)


# keys of each objective type: name -> (required, positive, angle)
_OBJECTIVE_KEYS = {
    "hold_depth": {"depth": (True, False, False), "tolerance": (True, True, False),
                   "duration": (True, True, False)},
    "gates": {},
    "station_keep": {"x": (True, False, False), "y": (True, False, False), "z": (True, False, False),
                     "radius": (True, True, False), "depth_tolerance": (False, True, False),
                     "duration": (True, True, False)},
    "circle": {"x": (True, False, False), "y": (True, False, False),
               "standoff_min": (True, True, False), "standoff_max": (True, True, False),
               "sweep_deg": (False, True, False), "looks": (False, False, False),
               "look_time": (False, True, False), "look_half_angle_deg": (False, True, False)},
    "land": {"x": (True, False, False), "y": (True, False, False), "radius": (True, True, False),
             "max_speed": (True, True, False)},
    "reach": {"x": (True, False, False), "y": (True, False, False), "z": (False, False, False),
              "radius": (True, True, False), "max_speed": (False, True, False),
              "dwell": (False, True, False)},
}
_GATE_KEYS = ("x", "y", "z", "heading_deg", "width", "height")


def _number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def default_label(spec: ObjectiveSpec) -> str:
    v = spec.values
    if spec.type == "hold_depth":
        return f"Hold {v['depth']:.1f} m ±{v['tolerance']:.1f} m for {v['duration']:.0f} s"
    if spec.type == "gates":
        return f"Pass the {len(spec.gates)} gates in order"
    if spec.type == "station_keep":
        return f"Stay within {v['radius']:.1f} m of the marker for {v['duration']:.0f} s"
    if spec.type == "circle":
        return (f"Circle the leg at {v['standoff_min']:g}-{v['standoff_max']:g} m, "
                f"look at it {int(v.get('looks', 4))} times")
    if spec.type == "land":
        return f"Land within {v['radius']:.1f} m of the target, sinking < {v['max_speed']:.2f} m/s"
    return f"Reach the marker (within {v['radius']:.1f} m) and stop"


def parse_exercise(table, source: str, problems: list) -> Exercise | None:
    """Check and convert the ``[exercise]`` table; problems are appended as 'file: [..] key: why'."""
    where = f"{source}: [exercise]"
    if not isinstance(table, dict):
        problems.append(f"{where} must be a table")
        return None
    known = {"briefing", "time_limit", "order", "area_radius", "max_contacts", "objective", "score",
             "fault", "navigation", "competences"}
    for key in table:
        if key not in known:
            problems.append(f"{where} {key}: unknown key (known: {', '.join(sorted(known))})")
    briefing = table.get("briefing")
    if not isinstance(briefing, str) or not briefing.strip():
        problems.append(f"{where} briefing: a text is required")
        briefing = ""
    time_limit = table.get("time_limit")
    if not _number(time_limit) or time_limit <= 0:
        problems.append(f"{where} time_limit: expected a number of seconds > 0, got {time_limit!r}")
        time_limit = 1.0
    order = table.get("order", 100)
    if not isinstance(order, int) or isinstance(order, bool):
        problems.append(f"{where} order: expected an integer, got {order!r}")
        order = 100
    area = table.get("area_radius")
    if area is not None and (not _number(area) or area <= 0):
        problems.append(f"{where} area_radius: expected a number > 0, got {area!r}")
        area = None
    max_contacts = table.get("max_contacts")
    if max_contacts is not None and (not isinstance(max_contacts, int) or isinstance(max_contacts, bool)
                                     or max_contacts < 0):
        problems.append(f"{where} max_contacts: expected an integer >= 0, got {max_contacts!r}")
        max_contacts = None
    navigation = table.get("navigation", True)
    if not isinstance(navigation, bool):
        problems.append(f"{where} navigation: expected true or false, got {navigation!r}")
        navigation = True
    competences = table.get("competences", [])
    if not isinstance(competences, list) or not all(is_competence_id(c) for c in competences) \
            or len(set(competences)) != len(competences) or len(competences) > 32:
        problems.append(f"{where} competences: expected a list of distinct competence ids (a-z, 0-9, "
                        f"'-'; scenarios/centre/competences.toml), got {competences!r}"[:300])
        competences = []

    objectives = []
    entries = table.get("objective", [])
    if not isinstance(entries, list) or not entries:
        problems.append(f"{where}: at least one [[exercise.objective]] is required")
        entries = []
    for i, entry in enumerate(entries, start=1):
        spec = _objective(entry, f"{source}: [[exercise.objective]] #{i}", problems)
        if spec is not None:
            objectives.append(spec)

    score = []
    for i, entry in enumerate(table.get("score", []) if isinstance(table.get("score", []), list) else [],
                              start=1):
        w = f"{source}: [[exercise.score]] #{i}"
        if not isinstance(entry, dict):
            problems.append(f"{w}: must be a table")
            continue
        extra = set(entry) - {"metric", "points", "good", "bad"}
        if extra:
            problems.append(f"{w}: unknown key(s) {', '.join(sorted(extra))}")
        metric = entry.get("metric")
        if metric not in SCORE_METRICS:
            problems.append(f"{w} metric: expected one of {', '.join(SCORE_METRICS)}, got {metric!r}")
            continue
        nums = [entry.get(k) for k in ("points", "good", "bad")]
        if not all(_number(v) for v in nums):
            problems.append(f"{w}: points, good and bad must be numbers, got {nums}")
            continue
        if nums[0] <= 0 or nums[1] == nums[2]:
            problems.append(f"{w}: points must be > 0 and good != bad")
            continue
        score.append(ScoreTerm(metric, float(nums[0]), float(nums[1]), float(nums[2])))
    if not score:
        problems.append(f"{where}: at least one [[exercise.score]] term is required")

    faults = []
    for i, entry in enumerate(table.get("fault", []) if isinstance(table.get("fault", []), list) else [],
                              start=1):
        w = f"{source}: [[exercise.fault]] #{i}"
        keys = {"t", "thruster", "efficiency", "stuck", "reversed"}
        if not isinstance(entry, dict) or set(entry) - keys or "thruster" not in entry:
            problems.append(f"{w}: expected thruster and optionally t, efficiency, stuck, reversed")
            continue
        t, thruster = entry.get("t", 0.0), entry.get("thruster")
        if not _number(t) or t < 0:
            problems.append(f"{w} t: expected a time >= 0, got {t!r}")
            continue
        if thruster not in (1, 2, 3, 4) or isinstance(thruster, bool):
            problems.append(f"{w} thruster: 1, 2, 3 or 4, got {thruster!r}")
            continue
        efficiency = entry.get("efficiency", 0.0)
        if not _number(efficiency) or not 0.0 <= efficiency <= 1.0:
            problems.append(f"{w} efficiency: expected a number 0..1, got {efficiency!r}")
            continue
        flags = [entry.get(k, False) for k in ("stuck", "reversed")]
        if not all(isinstance(f, bool) for f in flags):
            problems.append(f"{w}: stuck and reversed must be true or false")
            continue
        if efficiency == 1.0 and not any(flags):
            problems.append(f"{w}: efficiency 1 and neither stuck nor reversed is no fault")
            continue
        faults.append(Fault(float(t), int(thruster), float(efficiency), *flags))
    return Exercise(briefing=briefing.strip(), time_limit=float(time_limit), objectives=objectives,
                    score=score, faults=faults, order=order, area_radius=area,
                    max_contacts=max_contacts, navigation=navigation, competences=tuple(competences))


def _objective(entry, where: str, problems: list) -> ObjectiveSpec | None:
    if not isinstance(entry, dict):
        problems.append(f"{where}: must be a table")
        return None
    kind = entry.get("type")
    if kind not in OBJECTIVE_TYPES:
        problems.append(f"{where} type: expected one of {', '.join(OBJECTIVE_TYPES)}, got {kind!r}")
        return None
    keys = _OBJECTIVE_KEYS[kind]
    allowed = set(keys) | {"type", "label"} | ({"gates"} if kind == "gates" else set())
    for key in entry:
        if key not in allowed:
            problems.append(f"{where} {key}: unknown key for type {kind!r} "
                            f"(known: {', '.join(sorted(allowed))})")
    spec = ObjectiveSpec(type=kind, label="")
    ok = True
    for key, (required, positive, _angle) in keys.items():
        if key not in entry:
            if required:
                problems.append(f"{where} {key}: missing")
                ok = False
            continue
        v = entry[key]
        if not _number(v) or (positive and v <= 0):
            problems.append(f"{where} {key}: expected a number{' > 0' if positive else ''}, got {v!r}")
            ok = False
            continue
        spec.values[key] = float(v)
    if kind == "hold_depth" and spec.values.get("depth", 1.0) <= 0:
        problems.append(f"{where} depth: must be > 0 (under water)")
        ok = False
    if kind == "circle" and ok and spec.values["standoff_min"] >= spec.values["standoff_max"]:
        problems.append(f"{where}: standoff_min must be < standoff_max")
        ok = False
    if kind == "circle" and "looks" in spec.values and spec.values["looks"] != int(spec.values["looks"]):
        problems.append(f"{where} looks: expected an integer")
        ok = False
    if kind == "gates":
        gates = entry.get("gates")
        if not isinstance(gates, list) or not gates:
            problems.append(f"{where} gates: expected a list of {{x, y, z, heading_deg, width, height}}")
            ok = False
            gates = []
        for k, g in enumerate(gates, start=1):
            if not isinstance(g, dict) or set(g) != set(_GATE_KEYS) or not all(_number(g[c]) for c in _GATE_KEYS):
                problems.append(f"{where} gates #{k}: expected numbers {', '.join(_GATE_KEYS)}, got {g!r}")
                ok = False
                continue
            if g["width"] <= 0 or g["height"] <= 0 or g["z"] <= 0:
                problems.append(f"{where} gates #{k}: width, height and z must be > 0")
                ok = False
                continue
            spec.gates.append(Gate(float(g["x"]), float(g["y"]), float(g["z"]),
                                   math.radians(g["heading_deg"]), float(g["width"]), float(g["height"])))
    label = entry.get("label")
    if label is not None and not isinstance(label, str):
        problems.append(f"{where} label: expected a text")
        label = None
    if not ok:
        return None
    spec.label = label or default_label(spec)
    return spec
