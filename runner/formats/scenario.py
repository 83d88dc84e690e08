"""Training scenarios: a TOML file -> validated :class:`Scenario`.

Usage::

    sc = load_scenario("scenarios/strong-current.toml")
    sc.validate(fmu_model_description)        # ScenarioError listing file + key of each problem
    sc.start_values()                         # FMU parameter overrides (pose, gains, [parameters])
    sc.current_at(12.0)                       # (speed, alpha, beta) from the schedule

File layout (every section optional; angles in rad, or with a ``_deg`` suffix in degrees)::

    [scenario]   name, description, mode = "test" | "normal", duration [s], step [s]
    [initial]    x y z [m], phi theta psi [rad]        -> x_start ... psi_start
    [inputs]     V1 V2 V3 V4 [V], depth_ref [m], heading_ref [rad], depth_hold, heading_hold
                 test mode: held for the whole run; normal mode: the commands used when
                 no input device is present (thesis §3.6.5) and the initial set-points
    [current]    speed [m/s], alpha, beta [rad]  (thesis §2.4, §3.6.1 Fig. 3.41): the uniform
                 current; speed_sigma [m/s], alpha_sigma, beta_sigma [rad], time_constant [s],
                 seed: a first-order Gauss-Markov variation of the total's speed and direction
                 (FMU current_speed_sigma ... current_seed; the same seed, the same sea)
    [[current.schedule]]  t [s] and any of speed/alpha/beta: step change at time t
    [[current.profile]]   depth [m], speed [m/s], alpha, beta [rad]: up to 8 rows, depths
                 increasing; the current at the vehicle's depth, interpolated between the rows
                 and constant beyond them, is added to the uniform one (FMU profile_points,
                 profile_depth_1 ...; :meth:`Scenario.sea_values`)
    [gains]      depth = {Kp, Ki, Kd}, heading = {Kp, Ki, Kd}  -> depth_Kp ... heading_Kd
    [parameters] any FMU parameter by name (checked against the modelDescription:
                 unknown name, non-tunable or outside [min, max] is an error)
    [viewer]     fog [m]: turbid water, opaque at that distance (the instructor's `fog` replaces it);
                 sonar_range [m], sonar_fov [deg]: the sonar view's fan (default 30 m, 90°);
                 the site the 3D viewer draws and the FMU's contact model feels:
                 platform = true|false (thesis §3.6.1 oil platform), platform_x,
                 platform_y [m] (NED position of its centre), seabed_depth [m] > 0 (NED
                 z of the sea bottom); where the file says nothing, the FMU's own start
                 values (:func:`site_defaults`).  With an FMU that has the contact
                 model (fmus/KaxanROV.md "Contact") these become its parameters
                 seabed_depth, platform, platform_x/y, leg_x/leg_y/leg_radius[1..4]
                 (:meth:`Scenario.site_values`), so the physics and the picture agree;
                 [parameters] may not set them too
    [exercise]   a training exercise: briefing, time limit, objectives, score, faults
                 (:mod:`kaxan.runner.formats.exercise`)
    [controller] a controller FMU in place of the vehicle's built-in holds (README
                 "Controllers"): fmu = "path" (relative to this file, or a shipped
                 fmus/...), isolate = true|false (in a process of its own), sensors =
                 true|false (it reads the pilot's sensors instead of z, psi, altitude,
                 u, v, w: :mod:`kaxan.runner.training.sensors`), and
                 [controller.parameters]: its own start values by name (e.g. gains)
    [sensors]    the pilot's instruments (depth, heading, altimeter, DVL): noise, bias,
                 dropout, ranges, seed, and hud = true to fly by them
                 (:mod:`kaxan.runner.formats.sensors`)
    [[inject]]   the instructor's commands at set times: t [s] plus the fields of a
                 command of :mod:`kaxan.runner.formats.instructor` (current, fault, bias,
                 pad_loss, teleport, fog, mark), e.g. ``t = 30.0, command = "fault",
                 thruster = 3, mode = "efficiency", value = 0.2``

Defaults are the thesis' test mode (§3.6.5: 100 Hz, Z_d = 5 m, psi_d = 0, V1 = V2 =
2.5 V) or normal mode (§3.6.5: 16 ms step, 2.5 V on thrusters 1-3 with no joystick).
"""
from __future__ import annotations

import bisect
import functools
import math
from dataclasses import dataclass, field
from pathlib import Path

from ..fmi.session import FAULT_BOOLEAN_INPUTS, FAULT_REAL_INPUTS, check_start_values
from ..common.errors import InputError
from ..common.osutil import read_toml
from .exercise import Exercise, parse_exercise
from .instructor import CURRENT_MAX, FOG_RANGE, POSITION_MAX, parse_schedule
from .sensors import SensorConfig, parse_sensors

TEST_STEP = 0.01     # thesis §3.6.5: test mode at 100 Hz
NORMAL_STEP = 0.016  # thesis §3.6.1/§3.6.6: normal mode updates every 16 ms
TEST_DURATION = 25.0
STEP_RANGE = (1e-6, 10.0)   # s: what `kaxan run --step` accepts too
MAX_DURATION = 1e9          # s: `kaxan run --duration` likewise
#: ranges of the scenario's physical numbers: a value outside is a mistake in the file, named
#: there, not a model that fails a few steps later (the FMU clips voltages, but a 1e308 V command
#: overflows its equations on the way)
VOLTAGE_RANGE = (-5.0, 5.0, "V, the thrusters' command range (thesis §3.5)")
DEPTH_RANGE = (0.0, 11_000.0, "m (NED z >= 0 under water, down to the deepest ocean)")
POSITION_RANGE = (-POSITION_MAX, POSITION_MAX, "m")      # as the instructor's teleport
CURRENT_SPEED_RANGE = (0.0, CURRENT_MAX, "m/s")          # and current commands
GAIN_RANGE = (-1e6, 1e6, "")

INITIAL_KEYS = {"x": "x_start", "y": "y_start", "z": "z_start",
                "phi": "phi_start", "theta": "theta_start", "psi": "psi_start"}
ANGLE_KEYS = {"phi", "theta", "psi", "heading_ref", "alpha", "beta"}
INPUT_KEYS = {"V1": "V1_cmd", "V2": "V2_cmd", "V3": "V3_cmd", "V4": "V4_cmd",
              "depth_ref": "depth_ref", "heading_ref": "heading_ref",
              "depth_hold": "depth_hold", "heading_hold": "heading_hold"}
BOOL_INPUTS = {"depth_hold", "heading_hold"}
GAIN_LOOPS = ("depth", "heading")
GAIN_TERMS = ("Kp", "Ki", "Kd")
CURRENT_KEYS = ("speed", "alpha", "beta")
#: the FMU's sea parameters (fmus/KaxanROV.md "Sea current"): [current]'s variation keys -> names
SEA_VARIATION_KEYS = {"speed_sigma": "current_speed_sigma", "alpha_sigma": "current_alpha_sigma",
                      "beta_sigma": "current_beta_sigma", "time_constant": "current_time_constant",
                      "seed": "current_seed"}
PROFILE_ROWS = 8            # rows of the FMU's depth profile (profile_depth_1 .. _8)
PROFILE_KEYS = ("depth", "speed", "alpha", "beta")
SEED_RANGE = (0, 1_000_000)
TIME_CONSTANT_RANGE = (0.1, 1e5, "s")
SIGMA_RANGES = {"speed_sigma": (0.0, 2.0, "m/s"), "alpha_sigma": (0.0, 1.6, "rad"),
                "beta_sigma": (0.0, 3.2, "rad")}
SECTIONS = ("scenario", "initial", "inputs", "current", "gains", "parameters", "viewer", "exercise",
            "inject", "controller", "sensors")
#: the oil platform's legs (viewer/assets/make_models.py draws the same jacket): vertical
#: cylinders at these offsets [m] from the platform centre, radius PLATFORM_LEG_RADIUS; the
#: FMU's leg_x/leg_y/leg_radius start values (site_defaults) are the same, and
#: tests/test_defaults.py holds the two together
PLATFORM_LEG_OFFSETS = ((-6.0, -6.0), (6.0, -6.0), (6.0, 6.0), (-6.0, 6.0))
PLATFORM_LEG_RADIUS = 0.6
#: the FMU parameters of the site (fmus/KaxanROV.md "Contact"); :meth:`Scenario.site_values`.
#: The legs are arrays: scalar names in an FMI 2.0 FMU, one array variable each in FMI 3.0
#: (those keep their defaults, which are the viewer's legs)
SITE_SCALARS = ("seabed_depth", "platform", "platform_x", "platform_y")
SITE_LEGS = tuple(f"leg_{c}[{i}]" for c in ("x", "y", "radius") for i in range(1, 5))
SITE_PARAMETERS = SITE_SCALARS + SITE_LEGS


class ScenarioError(InputError, ValueError):
    """A scenario file that cannot be used; the message names file and key of each problem."""


def _start(v):
    """A model variable's start value as Python (a list for an FMI 3.0 array)."""
    from ..fmi.session import fmi2_type

    raw = v.start
    if raw is None:
        return None
    kind = fmi2_type(v.type)
    items = raw.split() if isinstance(raw, str) and getattr(v, "dimensions", None) else [raw]
    convert = (lambda x: str(x).strip().lower() in ("true", "1")) if kind == "Boolean" else float
    values = [x if isinstance(x, (bool, float, int)) and kind != "Boolean" else convert(x) for x in items]
    return values if getattr(v, "dimensions", None) else values[0]


def site_defaults(model_description=None) -> dict:
    """The site an FMU starts with where a scenario says nothing: the start values of its
    :data:`SITE_SCALARS` (seabed depth, platform on/off, its centre) and legs
    (``leg_x[i]`` ..., FMI 3.0 arrays element by element), from ``model_description``; for
    None or an FMU without the contact model, the shipped fmus/KaxanROV.fmu's.  The one
    source of these defaults: the runner, the judge and the viewer take them from here."""
    if model_description is not None:
        found = _site_of(model_description)
        if found:
            return found
    return dict(_shipped_site())


def _site_of(md) -> dict:
    variables = {v.name: v for v in md.modelVariables}
    if not all(n in variables for n in SITE_SCALARS):
        return {}
    out = {n: _start(variables[n]) for n in SITE_SCALARS}
    for name in ("leg_x", "leg_y", "leg_radius"):
        if name in variables:                                   # FMI 3.0: one array each
            for i, value in enumerate(_start(variables[name]) or [], start=1):
                out[f"{name}[{i}]"] = value
        for i in range(1, 5):
            if f"{name}[{i}]" in variables:
                out[f"{name}[{i}]"] = _start(variables[f"{name}[{i}]"])
    return out


@functools.lru_cache(maxsize=1)
def _shipped_site() -> tuple:
    from ..common.paths import KAXAN_FMU
    from ..fmi.archive import read_model

    return tuple(_site_of(read_model(KAXAN_FMU)).items())


def default_inputs(mode: str) -> dict:
    """FMU input values of the thesis modes (§3.6.5)."""
    if mode == "test":
        return {"V1_cmd": 2.5, "V2_cmd": 2.5, "V3_cmd": 0.0, "V4_cmd": 0.0, "depth_ref": 5.0,
                "heading_ref": 0.0, "depth_hold": True, "heading_hold": True}
    return {"V1_cmd": 2.5, "V2_cmd": 2.5, "V3_cmd": 2.5, "V4_cmd": 0.0, "depth_ref": 0.0,
            "heading_ref": 0.0, "depth_hold": True, "heading_hold": True}


@dataclass
class Scenario:
    name: str = "default"
    description: str = ""
    mode: str = "test"
    duration: float | None = TEST_DURATION
    step: float = TEST_STEP
    source: str = "<defaults>"
    initial: dict = field(default_factory=dict)          # FMU names x_start ...
    inputs: dict = field(default_factory=lambda: default_inputs("test"))
    current: tuple = (0.0, 0.0, 0.0)
    schedule: list = field(default_factory=list)          # [(t, {speed/alpha/beta: value})]
    gains: dict = field(default_factory=dict)             # FMU names depth_Kp ...
    parameters: dict = field(default_factory=dict)        # FMU names as written
    viewer: dict = field(default_factory=dict)            # [viewer] keys given in the file
    exercise: Exercise | None = None                      # [exercise]: a training exercise
    injects: list = field(default_factory=list)           # [[inject]]: ScheduledInject, by time
    sea: dict = field(default_factory=dict)               # FMU names profile_* / current_*_sigma ...
    sensors: SensorConfig = field(default_factory=SensorConfig)   # [sensors]: the pilot's instruments
    controller: dict | None = None                        # [controller]: fmu (Path), isolate, parameters
    #: what the file itself set ("step", FMU input names, "current"): a system file's values may
    #: fill in the rest (``kaxan run --system`` honours the file's step and start values)
    explicit: set = field(default_factory=set)
    #: the site where [viewer] says nothing: the FMU's (:func:`site_defaults`; set by
    #: :meth:`validate` and :meth:`fmu_site_values` from the FMU flown), else the shipped one's
    site_defaults: dict = field(default_factory=dict)

    def _site(self, key: str):
        return (self.site_defaults or site_defaults())[key]

    @property
    def seabed_depth(self) -> float:
        """NED z of the sea bottom [m] ([viewer] seabed_depth, default the FMU's seabed_depth)."""
        return float(self.viewer.get("seabed_depth", self._site("seabed_depth")))

    @property
    def platform_legs(self) -> list[tuple[float, float]]:
        """NED (x, y) of the oil platform's legs [m]; empty without the platform."""
        if not self.viewer.get("platform", self._site("platform")):
            return []
        px = self.viewer.get("platform_x", self._site("platform_x"))
        py = self.viewer.get("platform_y", self._site("platform_y"))
        return [(px + dx, py + dy) for dx, dy in PLATFORM_LEG_OFFSETS]

    def site_values(self) -> dict:
        """The FMU parameters of the site this scenario shows (:data:`SITE_PARAMETERS`):
        seabed depth, platform on/off, its centre and the legs the viewer draws."""
        px = float(self.viewer.get("platform_x", self._site("platform_x")))
        py = float(self.viewer.get("platform_y", self._site("platform_y")))
        out = {"seabed_depth": self.seabed_depth,
               "platform": bool(self.viewer.get("platform", self._site("platform"))),
               "platform_x": px, "platform_y": py}
        for i, (dx, dy) in enumerate(PLATFORM_LEG_OFFSETS, start=1):
            out[f"leg_x[{i}]"], out[f"leg_y[{i}]"] = float(dx), float(dy)
            out[f"leg_radius[{i}]"] = PLATFORM_LEG_RADIUS
        return out

    def all_inputs(self, t: float = 0.0) -> dict:
        """Every FMU input at time t: :attr:`inputs` plus the current of the schedule."""
        speed, alpha, beta = self.current_at(t)
        return {**self.inputs, "current_speed": speed, "current_alpha": alpha,
                "current_beta": beta}

    def start_values(self) -> dict:
        """All FMU parameter overrides of this scenario."""
        return {**self.parameters, **self.gains, **self.initial, **self.sea}

    @property
    def profile(self) -> list[tuple[float, float, float, float]]:
        """[[current.profile]] as (depth, speed, alpha, beta) rows, depths increasing."""
        n = int(self.sea.get("profile_points", 0))
        return [tuple(self.sea[f"profile_{k}_{i}"] for k in PROFILE_KEYS) for i in range(1, n + 1)]

    def fmu_site_values(self, model_description) -> dict:
        """The part of :meth:`site_values` this FMU has as parameters ({} without the contact
        model); the FMU's own site becomes the defaults (:attr:`site_defaults`)."""
        names = {v.name for v in model_description.modelVariables}
        if not all(n in names for n in SITE_SCALARS):
            return {}
        self.site_defaults = site_defaults(model_description)
        return {k: v for k, v in self.site_values().items() if k in names}

    def fmu_start_values(self, model_description) -> dict:
        """:meth:`start_values` plus the site (:meth:`fmu_site_values`) when the FMU has the
        contact model's parameters; what ``kaxan run`` starts an FMU with."""
        return {**self.fmu_site_values(model_description), **self.start_values()}

    def validate(self, model_description) -> None:
        """Check every FMU parameter override against the model description, and that the
        faults and injects it asks for can be done by this FMU (its fault inputs); the FMU's
        own site becomes the defaults where [viewer] says nothing."""
        self.site_defaults = site_defaults(model_description)
        problems = []
        for section, values in (("[parameters]", self.parameters), ("[gains]", self.gains),
                                ("[initial]", self.initial)):
            problems += check_start_values(model_description, values,
                                           where=f"{self.source}: {section}")
        names = {v.name for v in model_description.modelVariables}
        missing = [n for n in self.sea if n not in names]
        if missing:
            problems.append(f"{self.source}: [current]: {model_description.modelName} has no "
                            f"{', '.join(missing[:3])}{' ...' if len(missing) > 3 else ''} (a depth profile and a "
                            "variation need the sea parameters of fmus/KaxanROV.md \"Sea current\", "
                            "KaxanROV 0.3.0)")
        else:
            problems += check_start_values(model_description, self.sea, where=f"{self.source}: [current]")
        for name in self.sea:
            if name in self.parameters:
                problems.append(f"{self.source}: [parameters] {name}: also set by [current]")
        site = self.fmu_site_values(model_description)
        if site:
            problems += check_start_values(model_description, site, where=f"{self.source}: [viewer]")
            for name in SITE_PARAMETERS:
                if name in self.parameters:
                    problems.append(f"{self.source}: [parameters] {name}: the site is set by [viewer] "
                                    "(the picture and the physics must agree)")
        if not all(n in names for n in FAULT_REAL_INPUTS + FAULT_BOOLEAN_INPUTS):
            why = (f"{model_description.modelName} has no fault inputs (thrusterN_efficiency ...; "
                   "fmus/KaxanROV.md \"Faults\"): only a dead thruster 1 or 2 can be emulated (0 V)")
            for i, fault in enumerate(self.exercise.faults if self.exercise else [], start=1):
                if not fault.emulated_by_zero_volts:
                    problems.append(f"{self.source}: [[exercise.fault]] #{i}: {why}")
            for i, inject in enumerate(self.injects, start=1):
                c = inject.command
                if c.name == "bias" or (c.name == "fault" and not (
                        c.values["thruster"] in (1, 2) and c.values["mode"] == "efficiency"
                        and c.values["value"] == 0.0)):
                    problems.append(f"{self.source}: [[inject]] at t = {inject.t:g} s: {why}")
        if problems:
            raise ScenarioError("\n".join(problems))

    def current_at(self, t: float) -> tuple[float, float, float]:
        """(speed, alpha, beta) in force at time t: the last schedule entry with t_i <= t.

        The cumulative state after each entry is computed once (rebuilt when entries
        are added or removed or the base current changes; edit an entry in place by
        replacing the list); a lookup is a bisection, so the loop's per-step call is
        O(log n) whatever the time order.
        """
        if not self.schedule:
            return self.current
        key = (len(self.schedule), self.current)
        if getattr(self, "_index_key", None) != key:
            self._build_index(key)
        i = bisect.bisect_right(self._index_times, t)
        return self._index_states[i]

    def _build_index(self, key) -> None:
        speed, alpha, beta = self.current
        times, states = [], [self.current]
        for t_i, change in self.schedule:
            speed = change.get("speed", speed)
            alpha = change.get("alpha", alpha)
            beta = change.get("beta", beta)
            times.append(t_i)
            states.append((speed, alpha, beta))
        self._index_times, self._index_states, self._index_key = times, states, key


def default_scenario(mode: str = "test") -> Scenario:
    if mode == "test":
        return Scenario(name="thesis test mode", mode="test")
    return Scenario(name="normal mode", mode="normal", duration=None, step=NORMAL_STEP,
                    inputs=default_inputs("normal"))


class _Section:
    """Typed access to one TOML table that remembers which keys were read."""

    def __init__(self, source: str, name: str, table, problems: list):
        self.source, self.name, self.problems = source, name, problems
        if not isinstance(table, dict):
            problems.append(f"{source}: [{name}] must be a table")
            table = {}
        self.table = table
        self.used: set[str] = set()

    def where(self, key: str) -> str:
        return f"{self.source}: [{self.name}] {key}"

    def number(self, key: str, default=None, positive=False, angle=False, within=None):
        """The number at ``key`` (``key_deg`` in degrees for an angle), checked finite, > 0 if
        ``positive`` and inside ``within`` = (low, high, unit) if given; a problem and
        ``default`` otherwise."""
        v = self._number(key, default, positive, angle)
        given = key in self.table or (angle and key + "_deg" in self.table)
        if within is not None and given and v is not None and not within[0] <= v <= within[1]:
            low, high, unit = within
            self.problems.append(f"{self.where(key)}: must be within {low:g} .. {high:g} {unit}".rstrip()
                                 + f", got {v:g}")
            return default
        return v

    def _number(self, key, default, positive, angle):
        deg = key + "_deg"
        if angle and deg in self.table:
            self.used.add(deg)
            if key in self.table:
                self.used.add(key)
                self.problems.append(f"{self.where(key)}: give {key} or {deg}, not both")
                return default
            v = self._num(deg, self.table[deg], positive)
            return None if v is None else math.radians(v)
        if key not in self.table:
            return default
        self.used.add(key)
        v = self._num(key, self.table[key], positive)
        return default if v is None else v

    def _num(self, key, value, positive):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.problems.append(f"{self.where(key)}: expected a number, got {value!r}")
            return None
        value = float(value)
        if not math.isfinite(value):
            self.problems.append(f"{self.where(key)}: {value} is not finite")
            return None
        if positive and value <= 0:
            self.problems.append(f"{self.where(key)}: must be > 0, got {value}")
            return None
        return value

    def boolean(self, key: str, default=None):
        if key not in self.table:
            return default
        self.used.add(key)
        v = self.table[key]
        if not isinstance(v, bool):
            self.problems.append(f"{self.where(key)}: expected true or false, got {v!r}")
            return default
        return v

    def string(self, key: str, default=None, choices=None):
        if key not in self.table:
            return default
        self.used.add(key)
        v = self.table[key]
        if not isinstance(v, str) or (choices and v not in choices):
            want = " or ".join(repr(c) for c in choices) if choices else "a string"
            self.problems.append(f"{self.where(key)}: expected {want}, got {v!r}")
            return default
        return v

    def finish(self, allowed_extra=()) -> None:
        for key in self.table:
            if key not in self.used and key not in allowed_extra:
                self.problems.append(f"{self.where(key)}: unknown key")


def load_scenario(path: str | Path, mode: str | None = None) -> Scenario:
    """Parse and check a scenario file (structure, types, ranges); see module docstring.

    ``mode`` overrides [scenario] mode (``kaxan run --test``).  Parameter names are
    checked later against the FMU with :meth:`Scenario.validate`.
    """
    path = Path(path)
    source = str(path)
    doc = read_toml(path, ScenarioError, missing="no such scenario file")
    problems: list[str] = []
    for key in doc:
        if key not in SECTIONS:
            problems.append(f"{source}: unknown section [{key}] "
                            f"(known: {', '.join('[%s]' % k for k in SECTIONS)})")

    head = _Section(source, "scenario", doc.get("scenario", {}), problems)
    file_mode = head.string("mode", "test", choices=("test", "normal"))
    mode = mode or file_mode
    sc = default_scenario(mode)
    sc.source = source
    sc.name = head.string("name", path.stem)
    sc.description = head.string("description", "")
    sc.duration = head.number("duration", sc.duration, positive=True)
    sc.step = head.number("step", sc.step, positive=True)
    if sc.duration is not None and sc.duration > MAX_DURATION:
        problems.append(f"{head.where('duration')}: at most {MAX_DURATION:g} s, got {sc.duration:g}")
    if not STEP_RANGE[0] <= sc.step <= STEP_RANGE[1]:
        problems.append(f"{head.where('step')}: must be within {STEP_RANGE[0]:g} .. "
                        f"{STEP_RANGE[1]:g} s, got {sc.step:g}")
    head.finish()

    initial = _Section(source, "initial", doc.get("initial", {}), problems)
    for key, fmi in INITIAL_KEYS.items():
        v = initial.number(key, angle=key in ANGLE_KEYS,
                           within={"x": POSITION_RANGE, "y": POSITION_RANGE, "z": DEPTH_RANGE}.get(key))
        if v is not None:
            sc.initial[fmi] = v
    initial.finish()

    inputs = _Section(source, "inputs", doc.get("inputs", {}), problems)
    for key, fmi in INPUT_KEYS.items():
        if key in BOOL_INPUTS:
            v = inputs.boolean(key)
        else:
            v = inputs.number(key, angle=key in ANGLE_KEYS,
                              within=DEPTH_RANGE if key == "depth_ref" else
                              VOLTAGE_RANGE if fmi.endswith("_cmd") else None)
        if v is not None:
            sc.inputs[fmi] = v
    inputs.finish()

    current = _Section(source, "current", doc.get("current", {}), problems)
    speed = current.number("speed", 0.0, within=CURRENT_SPEED_RANGE)
    sc.current = (speed, current.number("alpha", 0.0, angle=True),
                  current.number("beta", 0.0, angle=True))
    schedule = current.table.get("schedule", [])
    current.used.add("schedule")
    if not isinstance(schedule, list):
        problems.append(f"{source}: [current] schedule must be an array of tables [[current.schedule]]")
        schedule = []
    last_t = -math.inf
    for i, entry in enumerate(schedule, start=1):
        s = _Section(source, f"current.schedule #{i}", entry, problems)
        t = s.number("t")
        if t is None:
            if "t" not in s.table:
                problems.append(f"{source}: [current.schedule #{i}] t: missing")
            continue
        if t < 0 or t <= last_t:
            problems.append(f"{s.where('t')}: times must be >= 0 and increasing, got {t}")
        last_t = t
        change = {}
        for key in CURRENT_KEYS:
            v = s.number(key, angle=key != "speed", within=CURRENT_SPEED_RANGE if key == "speed" else None)
            if v is not None:
                change[key] = v
        if not change:
            problems.append(f"{source}: [current.schedule #{i}]: no speed, alpha or beta given")
        s.finish()
        sc.schedule.append((t, change))
    for key, fmi in SEA_VARIATION_KEYS.items():
        if key == "seed":
            v = current.table.get("seed")
            current.used.add("seed")
            if v is None:
                continue
            if isinstance(v, bool) or not isinstance(v, int) or not SEED_RANGE[0] <= v <= SEED_RANGE[1]:
                problems.append(f"{current.where('seed')}: expected a whole number within "
                                f"{SEED_RANGE[0]} .. {SEED_RANGE[1]}, got {v!r}")
                continue
        else:
            v = current.number(key, angle=key in ("alpha_sigma", "beta_sigma"),
                               within=TIME_CONSTANT_RANGE if key == "time_constant" else SIGMA_RANGES[key])
            if v is None:
                continue
        sc.sea[fmi] = v
    rows = current.table.get("profile", [])
    current.used.add("profile")
    if not isinstance(rows, list):
        problems.append(f"{source}: [current] profile must be an array of tables [[current.profile]]")
        rows = []
    if len(rows) > PROFILE_ROWS:
        problems.append(f"{source}: [[current.profile]]: at most {PROFILE_ROWS} rows (the FMU's "
                        f"profile_depth_1 .. _{PROFILE_ROWS}), got {len(rows)}")
        rows = rows[:PROFILE_ROWS]
    last_depth = -math.inf
    good = 0
    for i, entry in enumerate(rows, start=1):
        row = _Section(source, f"current.profile #{i}", entry, problems)
        depth = row.number("depth", within=DEPTH_RANGE)
        if depth is None:
            if "depth" not in row.table:
                problems.append(f"{source}: [current.profile #{i}] depth: missing")
            row.finish()
            continue
        if depth <= last_depth:
            problems.append(f"{row.where('depth')}: depths must increase from row to row, got "
                            f"{depth:g} m after {last_depth:g} m")
        last_depth = depth
        values = {"depth": depth,
                  "speed": row.number("speed", 0.0, within=CURRENT_SPEED_RANGE),
                  "alpha": row.number("alpha", 0.0, angle=True, within=(-math.pi / 2, math.pi / 2, "rad")),
                  "beta": row.number("beta", 0.0, angle=True, within=(-2 * math.pi, 2 * math.pi, "rad"))}
        row.finish()
        good += 1
        for key, value in values.items():
            sc.sea[f"profile_{key}_{good}"] = value
    if good:
        sc.sea["profile_points"] = good
    current.finish()

    gains = _Section(source, "gains", doc.get("gains", {}), problems)
    for loop in GAIN_LOOPS:
        if loop not in gains.table:
            continue
        gains.used.add(loop)
        g = _Section(source, f"gains.{loop}", gains.table[loop], problems)
        for term in GAIN_TERMS:
            v = g.number(term, within=GAIN_RANGE)
            if v is not None:
                sc.gains[f"{loop}_{term}"] = v
        g.finish()
    gains.finish()

    params = doc.get("parameters", {})
    if not isinstance(params, dict):
        problems.append(f"{source}: [parameters] must be a table")
        params = {}
    for key, value in params.items():
        if isinstance(value, dict):
            problems.append(f"{source}: [parameters] {key}: expected a value, got a table")
            continue
        sc.parameters[key] = value
    for name in sc.parameters:
        for section, values in (("[gains]", sc.gains), ("[initial]", sc.initial)):
            if name in values:
                problems.append(f"{source}: [parameters] {name}: also set by {section}")

    view = _Section(source, "viewer", doc.get("viewer", {}), problems)
    platform = view.boolean("platform")
    if platform is not None:
        sc.viewer["platform"] = platform
    for key in ("platform_x", "platform_y"):
        v = view.number(key, within=POSITION_RANGE)
        if v is not None:
            sc.viewer[key] = v
    v = view.number("seabed_depth", positive=True, within=DEPTH_RANGE)
    if v is not None:
        sc.viewer["seabed_depth"] = v
    for key, within in (("fog", FOG_RANGE + ("m: where the water becomes opaque",)),
                        ("sonar_range", (1.0, 500.0, "m")), ("sonar_fov", (10.0, 170.0, "degrees"))):
        v = view.number(key, within=within)
        if v is not None:
            sc.viewer[key] = v
    view.finish()

    entries = doc.get("inject", [])
    if not isinstance(entries, list):
        problems.append(f"{source}: inject must be an array of tables [[inject]]")
    else:
        sc.injects = parse_schedule(entries, source, problems)
        for i, inject in enumerate(sc.injects, start=1):
            if sc.duration is not None and inject.t > sc.duration:
                problems.append(f"{source}: [[inject]] at t = {inject.t:g} s: after the end "
                                f"of the scenario ({sc.duration:g} s)")

    if "controller" in doc:
        sc.controller = _controller_section(doc["controller"], path, problems)
    if "sensors" in doc:
        sc.sensors = parse_sensors(doc["sensors"], _Section, source, problems)

    section = doc.get("scenario", {})       # (a section of the wrong type is one of the problems)
    inputs = doc.get("inputs", {})
    sc.explicit = ({"step"} if isinstance(section, dict) and "step" in section else set()) | \
        ({INPUT_KEYS[k.removesuffix("_deg")] for k in inputs if k.removesuffix("_deg") in INPUT_KEYS}
         if isinstance(inputs, dict) else set()) | \
        ({"current"} if "current" in doc else set())

    if "exercise" in doc:
        sc.exercise = parse_exercise(doc["exercise"], source, problems)
        if sc.exercise is not None and sc.mode != "normal":
            problems.append(f"{source}: [exercise] needs mode = \"normal\" (the trainee flies it)")

    if problems:
        raise ScenarioError("\n".join(problems))
    return sc


def _controller_section(table, path: Path, problems: list) -> dict | None:
    """[controller]: fmu (a path relative to the scenario, or a shipped fmus/...), isolate,
    [controller.parameters] (checked against the controller FMU when it is loaded)."""
    from ..common.paths import shipped

    section = _Section(str(path), "controller", table, problems)
    fmu = section.string("fmu")
    isolate = section.boolean("isolate", False)
    sensors = section.boolean("sensors", False)
    parameters = section.table.get("parameters", {})
    section.used.add("parameters")
    section.finish()
    if not isinstance(parameters, dict) or any(isinstance(v, (dict, list)) for v in parameters.values()):
        problems.append(f"{path}: [controller.parameters] must be a table of values")
        parameters = {}
    if fmu is None:
        if section.table:
            problems.append(f"{section.where('fmu')}: missing (the controller FMU's path)")
        return None
    if not fmu.strip():
        problems.append(f"{section.where('fmu')}: empty")
        return None
    return {"fmu": shipped(fmu, relative_to=path.parent), "isolate": bool(isolate), "sensors": bool(sensors),
            "parameters": dict(parameters)}
