"""Sweep specifications (TOML): parsing, validation and expansion into runs.

A spec names an FMU, the fixed start values, the swept variables, the
sampling plan, the time grid and the metrics.  Example (the shipped ones are in
``sweeps/``; ``sweeps/README.md`` documents every key)::

    fmu = "../fmus/KaxanROV.fmu"    # relative to this file
    # scenario_file = "../scenarios/strong-current.toml"   # optional: a `kaxan run` scenario
    stop_time = 25.0                # [s]
    step = 0.001                    # communication step [s] (thesis: 1 kHz)
    sampling = "grid"               # "grid" (full factorial) | "random"
    # samples = 1000 ; seed = 1     # random sampling only
    # recording = "dense"           # samples from the integrator's continuous extension

    [start]                         # fixed start values (FMI names)
    depth_hold = true
    depth_ref = 5.0

    [vary]                          # swept: list | range | distribution
    depth_Kp = [5, 10, 20]
    depth_Kd = {from = 0, to = 100, step = 10}
    depth_Ki = {from = 0.1, to = 10, num = 5, scale = "log"}
    current_speed = {distribution = "uniform", low = 0, high = 0.5}

    [scenario]                      # named numbers that are not FMU variables
    t_off = 10.0

    [[event]]                       # input changes during a run
    time = "t_off"                  # number or a scenario/variable name
    set = {V1_cmd = 0.0}

    [[metric]]
    name = "rise_time"              # a kaxan.runner.common.metrics function
    signal = "z"                    # any FMU variable
    setpoint = "depth_ref"          # number or a variable/scenario name
    options = {never = "end"}       # keyword options of the metric
    # column = "tr_z"  scale = 57.29577951308232  (rad -> deg, applies to setpoint too)

    [reference]                     # optional: values printed/plotted beside ours
    file = "thesis_table_4_1.csv"   # relative to this file, else a table in runner/thesis/data/

Names in ``[vary]`` may also be run settings (``stop_time``, ``step``,
``tolerance``) or ``[scenario]`` fields.

Instead of ``fmu`` a spec may name a co-simulation system, an OSP-IS file or an SSP archive
(:mod:`kaxan.runner.fmi.system`)::

    system = "../systems/kaxan-tether.xml"
    coupling = "gauss-seidel"       # or "jacobi" (default: gauss-seidel, as `kaxan run`)
    [vary]
    "tether.EA" = [5e4, 1e5, 2e5]   # "<simulator>.<name>": another FMU of the file
    x_start = [2.0, 4.0]            # unqualified: the first simulator (the vehicle)

and then every name (start, vary, events, metric signals) may be qualified the same way.

``controller = "../fmus/KaxanAutopilot.fmu"`` (with ``fmu`` or ``system``) flies every run with a
controller FMU in place of the vehicle's built-in holds, connected by name as ``kaxan run
--controller`` connects it (kaxan.runner.fmi.controller): the operator's names (``depth_ref``,
``depth_hold``, ``V1_cmd`` ...) and the names the vehicle and the controller share (``depth_Kp``,
``z_start``) reach it; a name only it has is ``"controller.<name>"`` (``"controller.lambda"``).  A system file that couples a controller to its vehicle
(systems/kaxan-autopilot.xml) is flown the same way.  Everything is checked against the
FMU's modelDescription before a single run starts; bad input raises
:class:`SpecError` naming the file and the key.

Size limits are checked *before* anything is expanded, so an absurd spec is refused at once
instead of running out of memory: at most :data:`MAX_RUNS` runs (grid product or samples),
:data:`MAX_STEPS` communication steps per run; every number must be finite.
"""
from __future__ import annotations

import hashlib
import inspect
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..common import metrics as _metrics
from ..thesis import tables as _thesis_data
from ..common.errors import InputError
from ..common.osutil import read_toml
from ..common.paths import shipped

#: a sweep of more runs is refused up front (8 bytes per swept value of a random sweep are held)
MAX_RUNS = 1_000_000
#: communication steps of one run: the run's recorded signals are held in memory
MAX_STEPS = 10_000_000
_SAFE_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.\-]*")

RUN_SETTINGS = ("start_time", "stop_time", "step", "tolerance")
DISTRIBUTIONS = {
    "uniform": ("low", "high"),
    "loguniform": ("low", "high"),
    "normal": ("mean", "std"),
    "randint": ("low", "high"),  # inclusive integers
}
COUPLINGS = ("gauss-seidel", "jacobi")
_TOP_KEYS = {"fmu", "system", "coupling", "controller", "name", "description", "scenario_file", "sampling", "samples", "seed",
             "start", "vary",
             "scenario", "event", "metric", "reference", "diverge_limit", "run_timeout",
             "batch", "record", "recording", *RUN_SETTINGS}
RECORDINGS = ("steps", "dense")      # the first is the default


class SpecError(InputError, ValueError):
    """A sweep specification is invalid; the message names the file and key.

    ``key`` (e.g. ``"start.Z_ww"``) and ``detail`` (the message without file and
    key) are set when known, so a wrapper such as ``kaxan table44`` can name its
    own option instead of the spec file."""

    def __init__(self, message: str, *, key: str | None = None, detail: str | None = None):
        super().__init__(message)
        self.key = key
        self.detail = detail if detail is not None else message


@dataclass(frozen=True)
class Axis:
    """One swept quantity: discrete ``values`` or a random ``distribution``."""
    name: str
    values: tuple | None = None
    distribution: str | None = None
    args: tuple[float, ...] = ()

    def sample(self, rng: np.random.Generator, n: int) -> list:
        """``n`` draws as Python values."""
        column = self.sample_array(rng, n)
        return [self.value_at(column, i) for i in range(n)]

    def sample_array(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` draws as a numpy array: the values themselves, or for a list or range the
        indices of the values drawn."""
        if self.values is not None:
            return rng.integers(0, len(self.values), size=n)
        a, b = self.args
        if self.distribution == "uniform":
            return rng.uniform(a, b, size=n)
        if self.distribution == "loguniform":
            return np.exp(rng.uniform(math.log(a), math.log(b), size=n))
        if self.distribution == "normal":
            return rng.normal(a, b, size=n)
        if self.distribution == "randint":
            return rng.integers(int(a), int(b) + 1, size=n)
        raise AssertionError(self.distribution)

    def value_at(self, column: np.ndarray, i: int):
        """Draw ``i`` of :meth:`sample_array`'s column as a Python value."""
        if self.values is not None:
            return self.values[int(column[i])]
        return column[i].item()


@dataclass(frozen=True)
class MetricSpec:
    column: str
    name: str
    signal: str
    setpoint: Any = None          # number, variable/scenario name, or None
    scale: float = 1.0
    options: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Event:
    time: Any                     # number or name
    set: dict                     # FMU input name -> value (number/bool or name)


@dataclass
class SweepSpec:
    path: Path | None
    fmu: Path                     # the FMU, or with a system the vehicle's (its first simulator)
    name: str
    sampling: str
    samples: int | None
    seed: int | None
    settings: dict                # start_time, stop_time, step, tolerance
    start: dict                   # fixed FMU start values
    axes: list[Axis]
    scenario: dict
    events: list[Event]
    metrics: list[MetricSpec]
    record: list[str]             # extra signals to keep (none by default)
    diverge_limit: float
    run_timeout: float
    batch: int | None
    reference: dict | None        # {"file": Path, "title": str, "label": str}
    raw: dict
    system: Path | None = None    # a system file (OSP-IS or SSP) instead of one FMU
    coupling: str = COUPLINGS[0]
    controller: Path | None = None  # a controller FMU in place of the vehicle's built-in holds
    recording: str = RECORDINGS[0]   # "dense": samples from the integrator's continuous extension

    @property
    def swept_names(self) -> list[str]:
        return [a.name for a in self.axes]

    @property
    def metric_columns(self) -> list[str]:
        return [m.column for m in self.metrics]

    def digest(self) -> str:
        """Hash of everything that determines the runs (for --resume checks)."""
        return hashlib.sha256(json.dumps(self.raw, sort_keys=True, default=str).encode()).hexdigest()[:16]


# ----------------------------------------------------------------------------- parsing
def load_spec(path: str | Path, overrides: dict | None = None) -> SweepSpec:
    """Read and validate a TOML spec; ``overrides`` replace top-level keys
    (e.g. ``{"samples": 10, "stop_time": 1.0}`` from the command line)."""
    path = Path(path)
    raw = read_toml(path, SpecError, missing="sweep spec not found")
    for k, v in (overrides or {}).items():
        if v is not None:
            raw[k] = v
    return parse_spec(raw, path)


def parse_spec(raw: dict, path: str | Path | None = None) -> SweepSpec:
    """Validate a spec given as a dict (what tomllib returns)."""
    where = str(path) if path is not None else "<spec>"
    base = Path(path).resolve().parent if path is not None else Path.cwd()

    def err(key: str, msg: str) -> SpecError:
        return SpecError(f"{where}: {key}: {msg}", key=key, detail=msg)

    unknown = set(raw) - _TOP_KEYS
    if unknown:
        raise err(", ".join(sorted(unknown)), f"unknown key(s); known: {', '.join(sorted(_TOP_KEYS))}")
    system = None
    if "system" in raw:
        if "fmu" in raw:
            raise err("fmu/system", "name either an FMU or a system file, not both")
        if not isinstance(raw["system"], str) or not raw["system"] or "\0" in raw["system"]:
            raise err("system", f"must be the path of a system file (OSP-IS .xml or SSP .ssp, a string), got {raw['system']!r}")
        system = Path(raw["system"])
        system = shipped(system, base).resolve()      # beside the spec, else a shipped file
        from ..fmi.system import SystemStructureError, load_system

        try:
            structure = load_system(system)
        except SystemStructureError as exc:
            raise err("system", str(exc)) from None
        raw = {**raw, "fmu": str(structure.simulators[0].source)}
    elif "coupling" in raw:
        raise err("coupling", "needs system = '<OSP-IS file>'")
    controller = None
    if "controller" in raw:
        if not isinstance(raw["controller"], str) or not raw["controller"] or "\0" in raw["controller"]:
            raise err("controller", f"must be the path of a controller FMU (a string), got {raw['controller']!r}")
        controller = shipped(Path(raw["controller"]), base).resolve()
        if not controller.is_file():
            raise err("controller", f"{raw['controller']}: no such file ({controller})")
    coupling = raw.get("coupling", COUPLINGS[0])
    if coupling not in COUPLINGS:
        raise err("coupling", f"must be one of {', '.join(COUPLINGS)}, got {coupling!r}")
    if "fmu" not in raw:
        raise err("fmu", "missing (path of the FMU, relative to the spec file; or system = '<OSP-IS file>')")
    if not isinstance(raw["fmu"], str) or not raw["fmu"] or "\0" in raw["fmu"]:
        raise err("fmu", f"must be the path of an FMU file (a string), got {raw['fmu']!r}")
    if "scenario_file" in raw and (not isinstance(raw["scenario_file"], str)
                                   or "\0" in raw["scenario_file"]):
        raise err("scenario_file", f"must be a path (a string), got {raw['scenario_file']!r}")
    if "name" in raw and (not isinstance(raw["name"], str) or not _SAFE_NAME.fullmatch(raw["name"])
                          or ".." in raw["name"]):
        raise err("name", f"must be a plain file name (letters, digits, _ . -), got {raw['name']!r}:"
                          " it names the result files")
    fmu = shipped(raw["fmu"], base).resolve()         # beside the spec, else a shipped file

    base_start, base_events, scenario_digest = {}, [], None
    if "scenario_file" in raw:
        base_start, base_events, run_defaults, scenario_digest = _training_scenario(
            raw["scenario_file"], base, err)
        raw = {**run_defaults, **raw}
    settings = {"start_time": 0.0, "tolerance": None}
    for key in ("stop_time", "step"):
        if key not in raw:
            raise err(key, "missing")
    for key in RUN_SETTINGS:
        if key in raw:
            settings[key] = _number(raw[key], err, key)
    _check_settings(settings, err)

    sampling = raw.get("sampling", "grid")
    if sampling not in ("grid", "random"):
        raise err("sampling", f"must be 'grid' or 'random', got {sampling!r}")
    samples = raw.get("samples")
    seed = raw.get("seed")
    if sampling == "random":
        if not isinstance(samples, int) or isinstance(samples, bool) or samples < 1:
            raise err("samples", f"random sampling needs a positive integer, got {samples!r}")
        if samples > MAX_RUNS:
            raise err("samples", f"{samples} runs is more than the {MAX_RUNS} a sweep may have")
        if seed is not None and (not isinstance(seed, int) or isinstance(seed, bool)
                                 or not 0 <= seed < 2 ** 128):
            raise err("seed", f"must be an integer in 0 .. 2**128 - 1, got {seed!r}")
        if seed is None:
            raise err("seed", "random sampling needs a seed (runs must be reproducible for --resume)")

    start = {**base_start, **_table(raw, "start", err)}
    scenario = _table(raw, "scenario", err)
    for k, v in scenario.items():
        _number(v, err, f"scenario.{k}")
    for k, v in start.items():
        _value(v, err, f"start.{k}")
    vary = _table(raw, "vary", err)
    axes = [_axis(name, value, sampling, err) for name, value in vary.items()]
    if sampling == "grid":
        total = math.prod(len(a.values) for a in axes if a.values is not None)
        if total > MAX_RUNS:
            raise err("vary", f"the grid has {' x '.join(str(len(a.values)) for a in axes)} = "
                              f"{total:.3g} runs, more than the {MAX_RUNS} a sweep may have")
    _check_steps(settings, axes, err)
    clash = set(raw.get("start", {})) & set(vary)
    if clash:
        raise err("start/vary", f"{', '.join(sorted(clash))} both fixed and swept")
    for name in vary:  # a swept name replaces the training scenario's start value
        start.pop(name, None)

    events = list(base_events)
    if not isinstance(raw.get("event", []), list):
        raise err("event", "must be an array of tables [[event]]")
    for i, ev in enumerate(raw.get("event", [])):
        if not isinstance(ev, dict) or "time" not in ev or not isinstance(ev.get("set"), dict):
            raise err(f"event[{i}]", "needs time = number|name and set = {input = value, ...}")
        _value(ev["time"], err, f"event[{i}].time", boolean=False)
        for k, v in ev["set"].items():
            _value(v, err, f"event[{i}].set.{k}")
        events.append(Event(ev["time"], dict(ev["set"])))

    metric_list = raw.get("metric", [])
    if not isinstance(metric_list, list) or not metric_list:
        raise err("metric", "at least one [[metric]] table is required")
    mspecs, columns = [], set()
    for i, m in enumerate(metric_list):
        key = f"metric[{i}]"
        if not isinstance(m, dict) or "name" not in m or "signal" not in m:
            raise err(key, "needs name = '<metric>' and signal = '<FMU variable>'")
        extra = set(m) - {"name", "signal", "setpoint", "scale", "options", "column"}
        if extra:
            raise err(key, f"unknown key(s) {', '.join(sorted(extra))}")
        if m["name"] not in _metrics.METRICS:
            raise err(f"{key}.name", f"unknown metric {m['name']!r}; known: {', '.join(_metrics.METRICS)}")
        column = m.get("column", m["name"])
        if column in columns:
            raise err(f"{key}.column", f"duplicate column {column!r}: give each metric a distinct column")
        columns.add(column)
        options = m.get("options", {})
        if not isinstance(options, dict):
            raise err(f"{key}.options", "must be a table")
        accepted = set(inspect.signature(_metrics.METRICS[m["name"]]).parameters) - {"t", "y", "u",
                                                                                   "setpoint", "y0"}
        unknown = sorted(set(options) - accepted)
        if unknown:
            raise err(f"{key}.options", f"{', '.join(unknown)}: not an option of {m['name']} "
                                        f"(it takes {', '.join(sorted(accepted)) or 'none'})")
        if not isinstance(m["signal"], str):
            raise err(f"{key}.signal", f"must be a variable name, got {m['signal']!r}")
        if m.get("setpoint") is not None:
            _value(m["setpoint"], err, f"{key}.setpoint", boolean=False)
        mspecs.append(MetricSpec(column, m["name"], str(m["signal"]), m.get("setpoint"),
                                 _number(m.get("scale", 1.0), err, f"{key}.scale"), dict(options)))
    reserved = {"run_id", "status", "error", "wall_time", "worker"}
    bad = (columns | set(vary)) & reserved
    if bad or columns & set(vary):
        raise err("metric/vary", f"column name clash: {sorted(bad or columns & set(vary))}")

    record = raw.get("record", [])
    if not isinstance(record, list) or not all(isinstance(s, str) for s in record):
        raise err("record", "must be a list of FMU variable names")

    reference = raw.get("reference")
    if reference is not None:
        if not isinstance(reference, dict) or "file" not in reference:
            raise err("reference", "must be a table with file = '<csv>' (thesis values)")
        reference = dict(reference)
        if not isinstance(reference["file"], str):
            raise err("reference.file", f"must be a string, got {reference['file']!r}")
        # a path relative to this spec file, else (a bare name) a table shipped in
        # runner/thesis/data/ (kaxan.runner.thesis.tables.resolve)
        reference["file"] = _thesis_data.resolve(reference["file"], base)
        if not reference["file"].is_file():
            raise err("reference.file", f"{reference['file']} not found (a path relative to the "
                      "spec file, or the bare name of a table in runner/thesis/data/)")
        try:                # read it now: a bad table is refused before any run, not after
            _thesis_data.read_table(reference["file"])
        except (OSError, ValueError) as exc:
            raise err("reference.file", str(exc)) from None

    batch = raw.get("batch")
    if batch is not None and (not isinstance(batch, int) or isinstance(batch, bool)
                              or not 1 <= batch <= 100_000):
        raise err("batch", f"must be an integer in 1 .. 100000, got {batch!r}")
    recording = raw.get("recording", RECORDINGS[0])
    if recording not in RECORDINGS:
        raise err("recording", f"must be one of {', '.join(map(repr, RECORDINGS))}, got {recording!r}")
    diverge_limit = _number(raw.get("diverge_limit", 1e6), err, "diverge_limit")
    if not diverge_limit > 0:
        raise err("diverge_limit", f"must be > 0, got {diverge_limit}")
    run_timeout = _number(raw.get("run_timeout", 600.0), err, "run_timeout")
    if not run_timeout > 0:
        raise err("run_timeout", f"must be > 0 [s], got {run_timeout}")

    return SweepSpec(
        path=Path(path) if path is not None else None, fmu=fmu,
        name=str(raw.get("name", Path(path).stem if path else "sweep")),
        sampling=sampling, samples=samples, seed=seed, settings=settings, start=start,
        axes=axes, scenario=scenario, events=events, metrics=mspecs, record=list(record),
        diverge_limit=diverge_limit, run_timeout=run_timeout,
        batch=batch, reference=reference,
        raw=raw if scenario_digest is None else {**raw, "scenario_sha256": scenario_digest},
        system=system, coupling=coupling, recording=recording, controller=controller)


def _training_scenario(value, base: Path, err):
    """Start values, events and run defaults from a `kaxan run` scenario file
    (kaxan.runner.formats.scenario): its [initial], [inputs], [gains], [parameters] become start
    values, its current and [[current.schedule]] become current_* inputs and
    events, its duration/step the default stop_time/step."""
    from ..formats.scenario import ScenarioError, load_scenario

    path = shipped(value, base).resolve()             # beside the spec, else a shipped file
    try:
        sc = load_scenario(path, mode="test")
    except ScenarioError as exc:
        raise err("scenario_file", str(exc)) from None
    start = {**sc.inputs, **sc.start_values()}
    start.update(current_speed=sc.current[0], current_alpha=sc.current[1],
                 current_beta=sc.current[2])
    events = []
    for t_i, change in sc.schedule:
        events.append(Event(float(t_i), {f"current_{k}": float(v) for k, v in change.items()}))
    defaults = {"step": sc.step}
    if sc.duration:
        defaults["stop_time"] = sc.duration
    digest = hashlib.sha256(path.read_bytes()).hexdigest()[:16]
    return start, events, defaults, digest


def _table(raw, key, err) -> dict:
    value = raw.get(key, {})
    if not isinstance(value, dict):
        raise err(key, "must be a table")
    return dict(value)


def _number(value, err, key) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise err(key, f"must be a number, got {value!r}")
    try:
        number = float(value)
    except OverflowError:          # a TOML integer beyond the float range
        raise err(key, f"must be a finite number, got {value!r}") from None
    if not math.isfinite(number):
        raise err(key, f"must be a finite number, got {value!r}")
    return number


def _value(value, err, key, boolean: bool = True):
    """A start/event/setpoint value: a finite number, true/false, or the name of a variable."""
    if isinstance(value, bool):
        if not boolean:
            raise err(key, f"must be a number or a name, got {value!r}")
        return value
    if isinstance(value, str):
        if not value or len(value) > 200:
            raise err(key, f"must be a number or the name of a variable, got {value!r}")
        return value
    return _number(value, err, key)


def _check_steps(settings: dict, axes: list, err) -> None:
    """Every combination of the (swept) run settings must give 1 .. MAX_STEPS steps."""
    def extremes(name):
        axis = next((a for a in axes if a.name == name), None)
        if axis is None:
            return [settings.get(name)]
        if axis.values is None:
            raise err(f"vary.{name}", "a run setting cannot follow a distribution (only lists "
                                      "and ranges)")
        values = []
        for v in axis.values:
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise err(f"vary.{name}", f"values must be numbers, got {v!r}")
            values.append(float(v))
        return [min(values), max(values)]
    steps = [h for h in extremes("step") if h is not None]
    if any(not h > 0 for h in steps):
        raise err("step", f"must be > 0, got {min(steps)}")
    h_min = min(steps)
    starts, stops = extremes("start_time"), extremes("stop_time")
    longest = max(stops) - min(starts)
    shortest = min(stops) - max(starts)
    if not shortest > 0:
        raise err("stop_time", f"must be > start_time in every run, got {min(stops)} vs "
                               f"{max(starts)}")
    if shortest < max(steps) * (1 - 1e-9):
        raise err("step", f"{max(steps)} s is longer than the run ({shortest} s): not one step")
    if longest / h_min > MAX_STEPS:
        raise err("step", f"{longest:g} s at {h_min:g} s is {longest / h_min:.3g} steps per run, "
                          f"more than {MAX_STEPS}")


def _check_settings(s: dict, err) -> None:
    if not s["step"] > 0:
        raise err("step", f"must be > 0, got {s['step']}")
    if not s["stop_time"] > s["start_time"]:
        raise err("stop_time", f"must be > start_time ({s['start_time']}), got {s['stop_time']}")
    if s.get("tolerance") is not None and not s["tolerance"] > 0:
        raise err("tolerance", f"must be > 0, got {s['tolerance']}")


def _axis(name: str, value, sampling: str, err) -> Axis:
    key = f"vary.{name}"
    if isinstance(value, list):
        if not value:
            raise err(key, "empty list")
        if len(value) > MAX_RUNS:
            raise err(key, f"{len(value)} values, more than the {MAX_RUNS} runs a sweep may have")
        for i, v in enumerate(value):
            if not isinstance(v, bool):
                _number(v, lambda k, m: err(key, f"value #{i + 1}: {m} (a list holds numbers "
                                                 "or true/false)"), key)
        return Axis(name, values=tuple(value))
    if not isinstance(value, dict):
        raise err(key, f"must be a list, a range {{from, to, step|num}} or a distribution, got {value!r}")
    if "distribution" in value:
        dist = value["distribution"]
        if dist not in DISTRIBUTIONS:
            raise err(key, f"unknown distribution {dist!r}; known: {', '.join(DISTRIBUTIONS)}")
        if sampling != "random":
            raise err(key, "a distribution needs sampling = 'random'")
        names = DISTRIBUTIONS[dist]
        missing = [n for n in names if n not in value]
        if missing:
            raise err(key, f"{dist} needs {', '.join(names)}")
        args = tuple(_number(value[n], err, f"{key}.{n}") for n in names)
        if dist in ("uniform", "loguniform") and not args[0] < args[1]:
            raise err(key, f"needs low < high, got {args}")
        if dist == "randint" and not args[0] <= args[1]:
            raise err(key, f"needs low <= high, got {args}")
        if dist == "loguniform" and args[0] <= 0:
            raise err(key, "loguniform needs low > 0")
        if dist == "normal" and args[1] < 0:
            raise err(key, "normal needs std >= 0")
        if dist == "randint" and not (all(float(x).is_integer() for x in args)
                                      and -2 ** 62 <= args[0] and args[1] < 2 ** 62):
            raise err(key, f"randint needs integer low, high within +-2**62, got {args}")
        return Axis(name, distribution=dist, args=args)
    if "from" in value and "to" in value:
        a = _number(value["from"], err, f"{key}.from")
        b = _number(value["to"], err, f"{key}.to")
        scale = value.get("scale", "linear")
        if "step" in value:
            h = _number(value["step"], err, f"{key}.step")
            if h <= 0 or b < a:
                raise err(key, "needs step > 0 and from <= to")
            count = (b - a) / h + 1
            if not count <= MAX_RUNS:
                raise err(key, f"from {a:g} to {b:g} in steps of {h:g} is {count:.3g} values, more "
                               f"than the {MAX_RUNS} runs a sweep may have")
            n = int(math.floor((b - a) / h + 1e-9)) + 1
            vals = [a + i * h for i in range(n)]
        elif "num" in value:
            n = value["num"]
            if not isinstance(n, int) or isinstance(n, bool) or n < 1:
                raise err(f"{key}.num", f"must be a positive integer, got {n!r}")
            if n > MAX_RUNS:
                raise err(f"{key}.num", f"{n} values, more than the {MAX_RUNS} runs a sweep may have")
            if scale == "log":
                if a <= 0 or b <= 0:
                    raise err(key, "scale = 'log' needs from, to > 0")
                vals = np.geomspace(a, b, n).tolist()
            elif scale == "linear":
                vals = np.linspace(a, b, n).tolist()
            else:
                raise err(f"{key}.scale", f"must be 'linear' or 'log', got {scale!r}")
        else:
            raise err(key, "a range needs step or num")
        # clean binary noise (0.1 * 3 -> 0.30000000000000004)
        vals = [float(f"{v:.12g}") for v in vals]
        return Axis(name, values=tuple(vals))
    raise err(key, "must be a list, a range {from, to, step|num} or {distribution = ...}")


# ----------------------------------------------------------------------------- expansion
@dataclass
class RunBatch:
    """The runs of one task, compact: their ids and, for a random sweep, each axis' draws at
    those ids (numpy arrays).  A task's arguments are kept by the Dask scheduler for a while;
    a few arrays instead of a list of dicts keep that small (a batch of 2000 runs as dicts is
    ~10^4 Python objects).  :meth:`RunTable.runs` turns it back into run dicts."""
    ids: np.ndarray
    columns: list | None = None
    retried: bool = False          # the runs of a task that failed, again one by one

    def __len__(self) -> int:
        return len(self.ids)


class RunTable:
    """The runs of a spec, made one at a time: ``len(table)``, ``table[i]`` -> ``{"run_id": i,
    name: value, ...}``, iteration in run-id order.

    Grid: the full factorial product of the axes in spec order (the last axis varies fastest),
    run ``i`` found from its digits in the mixed radix of the axis lengths.  Random:
    ``samples`` independent draws per axis from ``numpy.random.default_rng(seed)``, axes drawn
    in spec order, lists and ranges sampled uniformly among their values; the draws are kept as
    numpy arrays (8 bytes per swept value), a run's dict is made when it is asked for.
    Deterministic, so the run ids are stable for ``--resume``.  No axes -> a single run.
    A sweep of 10^5 runs so holds no 10^5 dicts (the engine streams them to the workers as
    :class:`RunBatch` es, which :meth:`runs` turns into dicts on the worker).
    """

    def __init__(self, spec: SweepSpec | None):
        if spec is None:                       # for shape()
            return
        self.names = spec.swept_names
        self.axes = spec.axes
        self.grid = spec.sampling == "grid"
        if self.grid:
            self.sizes = [len(a.values) for a in spec.axes]
            self.n = math.prod(self.sizes)
            self.columns = None
        else:
            rng = np.random.default_rng(spec.seed)
            self.n = spec.samples
            # the draws of Axis.sample, in the same order: the same runs as ever
            self.columns = [a.sample_array(rng, spec.samples) for a in spec.axes]

    def __len__(self) -> int:
        return self.n

    def __getitem__(self, i: int) -> dict:
        if not 0 <= i < self.n:
            raise IndexError(i)
        if self.grid:
            return self._grid_run(int(i))
        return self._run(int(i), [column[i] for column in self.columns])

    def _grid_run(self, i: int) -> dict:
        run, digits = {"run_id": i}, []
        for size in reversed(self.sizes):
            i, d = divmod(i, size)
            digits.append(d)
        for axis, d in zip(self.axes, reversed(digits)):
            run[axis.name] = axis.values[d]
        return run

    def _run(self, i: int, draws) -> dict:
        run = {"run_id": i}
        for axis, draw in zip(self.axes, draws):
            run[axis.name] = axis.values[int(draw)] if axis.values is not None else draw.item()
        return run

    def __iter__(self):
        return (self[i] for i in range(self.n))

    def batch(self, ids) -> RunBatch:
        """The runs ``ids`` as a :class:`RunBatch`."""
        ids = np.asarray(ids, dtype=np.int64)
        return RunBatch(ids, None if self.grid else [column[ids] for column in self.columns])

    def shape(self) -> "RunTable":
        """This table without its draws (what a worker needs to turn a RunBatch into runs)."""
        light = RunTable(None)
        light.__dict__.update(self.__dict__, columns=None)
        return light

    def runs(self, batch: RunBatch) -> list[dict]:
        """The run dicts of ``batch`` (on this table or its :meth:`shape`)."""
        if self.grid:
            return [self._grid_run(int(i)) for i in batch.ids]
        return [self._run(int(i), [column[k] for column in batch.columns])
                for k, i in enumerate(batch.ids)]

    def types(self) -> dict[str, set]:
        """Swept name -> the Python types of the values its runs take."""
        out = {}
        for axis, column in zip(self.axes, self.columns or [None] * len(self.axes)):
            if axis.values is None:
                out[axis.name] = {int} if axis.distribution == "randint" else {float}
            elif column is None:
                out[axis.name] = {type(v) for v in axis.values}
            else:                                  # the values actually drawn
                out[axis.name] = {type(axis.values[j]) for j in np.unique(column)}
        return out


def expand(spec: SweepSpec) -> list[dict]:
    """The runs of a spec as a list (:class:`RunTable` makes them one at a time)."""
    return list(RunTable(spec))
