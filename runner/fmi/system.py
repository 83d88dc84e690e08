"""Co-simulation of several FMUs described by an OSP-IS system structure file.

Usage::

    from kaxan.runner.fmi.system import load_system, CoSimulation
    system = load_system("systems/kaxan-tether.xml")
    with CoSimulation(system, coupling="jacobi") as sim:
        read = sim.reader(["x", "z", "tether.tension_rov"])   # unqualified: the first simulator
        for _ in range(1000):
            sim.step()
        read()

The file format is the Open Simulation Platform's ``OspSystemStructure.xml`` (OSP-IS, the format
libcosim reads, so ``kaxan validate --system`` can run the same file there): ``<Simulators>``
with ``source`` (an FMU path relative to the file), optional ``stepSize`` and
``<InitialValues>``, and ``<Connections>`` of ``<VariableConnection>`` pairs (output, input);
or an SSP 1.0 archive (``.ssp``, :mod:`kaxan.runner.fmi.ssp`), read into the same
:class:`SystemStructure`.  A file without a step takes the first FMU's DefaultExperiment
stepSize (:func:`resolve_step`); :func:`write_osp` writes a structure back as OSP-IS.

The master steps every FMU with the same fixed communication step ``h`` and holds each
connected input constant over a step (zero-order hold), so the coupling is first-order accurate
in ``h``:

* ``jacobi`` (libcosim's fixed-step algorithm): all FMUs step from t with the outputs of t,
  every output read right after the step and before any input is set (an FMU with direct
  feedthrough, the tether's end force, passes on the value of the step it took);
* ``gauss-seidel``: the FMUs step one after the other in the file's order, each with the
  newest outputs of those before it (t + h) and of the others (t). An FMU that declares
  ``canInterpolateInputs`` (the tether) gets those before it as a ramp over its step instead,
  from where its inputs are (their values at t) to theirs at t + h
  (``fmi2SetRealInputDerivatives``; ``interpolate_inputs=False`` holds them).

A connected input NAME whose FMU has a parameter NAME0 (the tether's ``rov_x0`` ..: its
vehicle end at t = 0) starts at the connected output's initial value (``match_initial``), so
a scenario may start the vehicle anywhere.  :meth:`CoSimulation.save_state` /
:meth:`~CoSimulation.restore_state` take every FMU's state together (the runner's rewind);
``reset``, ``reinstantiate`` and ``recorder`` serve the sweeps.

:class:`CoSimulation` offers the calls of :class:`~kaxan.runner.fmi.session.FMUSession` that the
runner and the sweeps use (``setter``, ``reader``, ``get``, ``step``, ``reset``, ``close``,
``time``, ``model_description``), so a system flies where one FMU does: an unqualified variable
name belongs to the first simulator of the file (the vehicle), ``"<simulator>.<name>"`` to another.
"""
from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

from ..common.errors import InputError
from ..common.paths import shipped
from .session import FMUParameterError, FMUSession, FMUStepError

NAMESPACE = "http://opensimulationplatform.com/MSMI/OSPSystemStructure"
COUPLINGS = ("jacobi", "gauss-seidel")
_TYPES = {"Real": float, "Integer": int, "Boolean": None, "String": str}


class SystemStructureError(InputError, ValueError):
    """The system structure file is malformed or names something that does not exist."""


@dataclass
class Simulator:
    name: str
    source: Path
    step_size: float | None = None
    initial_values: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Connection:
    source: tuple[str, str]      # (simulator, output)
    target: tuple[str, str]      # (simulator, input)


@dataclass
class SystemState:
    """Saved FMU states of every simulator (:meth:`CoSimulation.save_state`) and the time."""

    states: dict
    time: float


@dataclass
class SystemStructure:
    path: Path
    start_time: float
    step_size: float
    simulators: list[Simulator]
    connections: list[Connection]
    #: the default experiment's stop time (an SSP's; OSP-IS has none)
    stop_time: float | None = None

    def simulator(self, name: str) -> Simulator:
        for s in self.simulators:
            if s.name == name:
                return s
        raise KeyError(name)


def _tag(element) -> str:
    return element.tag.rsplit("}", 1)[-1]


def _children(element, name: str):
    return [c for c in element if _tag(c) == name]


def _number(text, where: str, positive: bool = False) -> float:
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise SystemStructureError(f"{where}: {text!r} is not a number") from None
    if not math.isfinite(value) or (positive and value <= 0):
        raise SystemStructureError(f"{where}: {text!r} must be a {'positive ' if positive else ''}finite number")
    return value


def _initial_value(element, where: str):
    typed = list(element)
    if len(typed) != 1 or _tag(typed[0]) not in _TYPES:
        raise SystemStructureError(f"{where}: expected one <Real|Integer|Boolean|String value=...>")
    kind, raw = _tag(typed[0]), typed[0].get("value")
    if raw is None:
        raise SystemStructureError(f"{where}: <{kind}> has no value attribute")
    if kind == "Boolean":
        if raw.strip().lower() not in ("true", "false", "1", "0"):
            raise SystemStructureError(f"{where}: Boolean value {raw!r} is not true/false")
        return raw.strip().lower() in ("true", "1")
    if kind == "Real":
        return _number(raw, where)
    try:
        return _TYPES[kind](raw)
    except ValueError:
        raise SystemStructureError(f"{where}: {kind} value {raw!r} is not valid") from None


def load_system(path: str | Path) -> SystemStructure:
    """Read and check an OSP-IS ``OspSystemStructure.xml`` or an SSP archive (``.ssp``:
    :func:`kaxan.runner.fmi.ssp.read_ssp`); SystemStructureError names the file and the element
    of any mistake."""
    path = Path(path)
    from .ssp import is_ssp, read_ssp

    if is_ssp(path):
        return read_ssp(path)
    try:
        root = ET.parse(path).getroot()
    except OSError as exc:
        raise SystemStructureError(f"{path}: cannot read: {exc.strerror or exc}") from None
    except ET.ParseError as exc:
        raise SystemStructureError(f"{path}: not valid XML: {exc}") from None
    if _tag(root) != "OspSystemStructure":
        raise SystemStructureError(f"{path}: the root element is <{_tag(root)}>, not <OspSystemStructure>")
    start = _children(root, "StartTime")
    start_time = _number(start[0].text, f"{path}: <StartTime>") if start else 0.0
    algorithm = _children(root, "Algorithm")
    if algorithm and (algorithm[0].text or "").strip() != "fixedStep":
        raise SystemStructureError(f"{path}: <Algorithm>{algorithm[0].text}</Algorithm>: only fixedStep is supported")
    base = _children(root, "BaseStepSize")
    step_size = _number(base[0].text, f"{path}: <BaseStepSize>", positive=True) if base else None
    simulators: list[Simulator] = []
    for sims in _children(root, "Simulators"):
        for el in _children(sims, "Simulator"):
            name, source = el.get("name"), el.get("source")
            where = f"{path}: <Simulator name={name!r}>"
            if not name or not source:
                raise SystemStructureError(f"{where}: needs name and source attributes")
            if any(s.name == name for s in simulators):
                raise SystemStructureError(f"{where}: the name is used twice")
            fmu = shipped(source, path.parent).resolve()     # beside the file, else a shipped FMU
            if not fmu.is_file():
                raise SystemStructureError(f"{where}: source {source} does not exist ({fmu})")
            sim_step = (_number(el.get("stepSize"), f"{where} stepSize", positive=True)
                        if el.get("stepSize") is not None else None)
            values = {}
            for block in _children(el, "InitialValues"):
                for iv in _children(block, "InitialValue"):
                    var = iv.get("variable")
                    if not var:
                        raise SystemStructureError(f"{where}: an <InitialValue> has no variable")
                    values[var] = _initial_value(iv, f"{where} <InitialValue variable={var!r}>")
            simulators.append(Simulator(name, fmu, sim_step, values))
    if not simulators:
        raise SystemStructureError(f"{path}: no <Simulators><Simulator .../></Simulators>")
    step_size = resolve_step(path, step_size, simulators)
    names = {s.name for s in simulators}
    connections: list[Connection] = []
    for block in _children(root, "Connections"):
        for el in block:
            if _tag(el) != "VariableConnection":
                raise SystemStructureError(f"{path}: <{_tag(el)}> is not supported (use <VariableConnection>)")
            ends = _children(el, "Variable")
            if len(ends) != 2:
                raise SystemStructureError(f"{path}: a <VariableConnection> needs two <Variable> elements")
            pair = []
            for v in ends:
                sim, var = v.get("simulator"), v.get("name")
                if sim not in names or not var:
                    raise SystemStructureError(f"{path}: <Variable simulator={sim!r} name={var!r}> names no simulator of the file")
                pair.append((sim, var))
            connections.append(Connection(pair[0], pair[1]))
    targets = [c.target for c in connections]
    dupes = sorted({f"{s}.{v}" for s, v in targets if targets.count((s, v)) > 1})
    if dupes:
        raise SystemStructureError(f"{path}: inputs connected twice: {', '.join(dupes)}")
    check_interfaces(path, simulators, connections)
    return SystemStructure(path, start_time, step_size, simulators, connections)


def resolve_step(path: Path, step_size: float | None, simulators: list[Simulator]) -> float:
    """The system's communication step: the file's, else the simulators' common stepSize,
    else the first FMU's DefaultExperiment stepSize (the model's own default, not one of the
    runner's); every simulator must step with it (multi-rate coupling is not supported)."""
    steps = {s.step_size for s in simulators if s.step_size is not None}
    if step_size is None:
        if len(steps) > 1:
            raise SystemStructureError(f"{path}: simulators have different step sizes and the file gives "
                                       "no base step")
        if steps:
            step_size = steps.pop()
        else:
            from .archive import read_model

            experiment = read_model(simulators[0].source).defaultExperiment
            step_size = getattr(experiment, "stepSize", None)
            if step_size is None:
                raise SystemStructureError(f"{path}: no step size: the file gives none and "
                                           f"{simulators[0].source.name} has no DefaultExperiment stepSize")
            step_size = float(step_size)
    if any(abs(s - step_size) > 1e-12 * step_size for s in steps):
        raise SystemStructureError(f"{path}: every simulator must step with the base step "
                                   f"{step_size} s (multi-rate coupling is not supported)")
    return step_size


def write_osp(system: SystemStructure, path: str | Path, sources: dict[str, str] | None = None) -> Path:
    """Write ``system`` as an OSP-IS file at ``path``; ``sources``: simulator -> the ``source``
    to write (default: each FMU's absolute path).  The sweeps snapshot any system this way."""
    root = ET.Element("OspSystemStructure", xmlns=NAMESPACE, version="0.1")
    ET.SubElement(root, "StartTime").text = repr(float(system.start_time))
    ET.SubElement(root, "BaseStepSize").text = repr(float(system.step_size))
    ET.SubElement(root, "Algorithm").text = "fixedStep"
    sims = ET.SubElement(root, "Simulators")
    for sim in system.simulators:
        el = ET.SubElement(sims, "Simulator", name=sim.name,
                           source=(sources or {}).get(sim.name, str(sim.source)))
        if sim.step_size is not None:
            el.set("stepSize", repr(float(sim.step_size)))
        if sim.initial_values:
            block = ET.SubElement(el, "InitialValues")
            for var, value in sim.initial_values.items():
                iv = ET.SubElement(block, "InitialValue", variable=var)
                if isinstance(value, bool):
                    ET.SubElement(iv, "Boolean", value="true" if value else "false")
                elif isinstance(value, int):
                    ET.SubElement(iv, "Integer", value=str(value))
                elif isinstance(value, float):
                    ET.SubElement(iv, "Real", value=repr(value))
                else:
                    ET.SubElement(iv, "String", value=str(value))
    if system.connections:
        conns = ET.SubElement(root, "Connections")
        for c in system.connections:
            vc = ET.SubElement(conns, "VariableConnection")
            for sim, var in (c.source, c.target):
                ET.SubElement(vc, "Variable", simulator=sim, name=var)
    ET.indent(root)
    path = Path(path)
    ET.ElementTree(root).write(path, encoding="utf-8", xml_declaration=True)
    return path


def check_interfaces(path: Path, simulators: list[Simulator], connections: list[Connection]) -> None:
    """Every name of the file against its FMU's model description, before anything is loaded:
    initial values name variables, connections go from a Real output to a Real input (FMI 2.0
    sets only inputs while stepping)."""
    from .archive import read_model

    variables = {s.name: {v.name: v for v in read_model(s.source).modelVariables} for s in simulators}
    sources = {s.name: s.source.name for s in simulators}
    for sim in simulators:
        for name in sim.initial_values:
            if name not in variables[sim.name]:
                raise SystemStructureError(f"{path}: <Simulator name={sim.name!r}> <InitialValue variable={name!r}>: "
                                           f"{sources[sim.name]} has no such variable")
    for c in connections:
        for (sim, name), causality in ((c.source, "output"), (c.target, "input")):
            v = variables[sim].get(name)
            where = f"{path}: {c.source[0]}.{c.source[1]} -> {c.target[0]}.{c.target[1]}"
            if v is None:
                raise SystemStructureError(f"{where}: {sources[sim]} ({sim}) has no variable {name!r}")
            if v.causality != causality or v.type != "Real":
                raise SystemStructureError(f"{where}: {sim}.{name} is a {v.type} {v.causality}, not a Real "
                                           f"{causality} (a connection goes from a Real output to a Real input)")


class CoSimulation:
    """Fixed-step master of a :class:`SystemStructure` (module docstring), FMUSession-like.

    ``coupling``  ``"jacobi"`` or ``"gauss-seidel"``
    ``start_values``  {name: value} on top of the file's initial values; unqualified names go
                  to the first simulator
    ``required``  interface the first simulator must have (as FMUSession's ``required``)
    ``match_initial``  a connected input NAME with a parameter NAME0 (the tether's vehicle end
                  ``rov_x0 ..``) starts at the connected output's initial value (False: as the
                  file and ``start_values`` say, as libcosim runs it)
    ``initialize``  False: instantiate only; the first :meth:`reset` initialises (the sweeps)
    ``initial_exchange``  False: the connected inputs start at 0.0 instead of the connected
                  outputs' initial values (FMPy's ``simulate_ssp`` does this; ``kaxan validate``
                  compares it with the same rule)
    ``interpolate_inputs``  Gauss-Seidel only: an FMU that declares canInterpolateInputs (the
                  tether) gets the inputs from a simulator stepped before it as a ramp over the
                  step (fmi2SetRealInputDerivatives), not held from its start (False: held, as
                  libcosim, Ecos and FMPy's SSP master do)
    Other keyword arguments (``tolerance``, ``default_tolerance``, ``validate``) go to every
    :class:`FMUSession`.
    """

    def __init__(self, system: SystemStructure, coupling: str = "jacobi",
                 step_size: float | None = None, start_values: dict | None = None,
                 required=None, match_initial: bool = True, initialize: bool = True,
                 initial_exchange: bool = True, interpolate_inputs: bool = True, **session_options):
        if coupling not in COUPLINGS:
            raise ValueError(f"coupling must be one of {', '.join(COUPLINGS)}, not {coupling!r}")
        self.system = system
        self.coupling = coupling
        self.interpolate_inputs = interpolate_inputs and coupling == "gauss-seidel"
        self.step_size = step_size or system.step_size
        self.primary = system.simulators[0].name
        self.sessions: dict[str, FMUSession] = {}
        try:
            for i, sim in enumerate(system.simulators):
                values = {**sim.initial_values, **self._split(start_values or {}).get(sim.name, {})}
                try:
                    self.sessions[sim.name] = FMUSession(
                        sim.source, step_size=self.step_size, start_values=values,
                        required=required if i == 0 else None, instance_name=sim.name,
                        start_time=system.start_time, initialize=initialize, **session_options)
                except FMUParameterError as exc:    # name the simulator: "tether: ... EA = -5"
                    raise FMUParameterError(f"{sim.name} ({sim.source.name}): {exc}") from None
            self._wire()
        except Exception:
            self.close()
            raise
        self.model_description = self.sessions[self.primary].model_description
        self.time = system.start_time
        #: called as observer(self) after every FMU has taken the step and before a connected
        #: input changes: the outputs of the step itself, where libcosim's observers sample them
        #: (after the exchange an output with direct feedthrough reflects the new inputs)
        self.observer = None
        self.match_initial = match_initial
        self.initial_exchange = initial_exchange
        if initialize:
            self._exchange_all()
            if match_initial:
                self._match_initial_inputs(start_values or {})

    def _match_initial_inputs(self, explicit: dict) -> bool:
        """A connected input NAME whose FMU has a parameter NAME0 starts from it (the tether's
        ``rov_x0`` for ``rov_x``: its vehicle end at t = 0, fmus/Tether.md). Set NAME0 to the
        connected output's initial value, unless the caller gave it, and initialise again if
        any changed: the tether then starts at the vehicle wherever a scenario puts it. True if
        it re-initialised."""
        given = set(explicit)
        changes: dict[str, dict] = {}
        for c in self.system.connections:
            sim, name = c.target
            param = self.sessions[sim]._vars.get(name + "0")
            if param is None or param.causality != "parameter" or f"{sim}.{name}0" in given:
                continue
            value = self.sessions[c.source[0]].get(c.source[1])
            if value != self.sessions[sim].get(name + "0"):
                changes.setdefault(sim, {})[name + "0"] = value
        if not changes:
            return False
        for sim, values in changes.items():
            session = self.sessions[sim]
            session.reset({**session.start_values, **values})
        self.time = self.sessions[self.primary].time
        self._exchange_all()
        return True

    # -- names -----------------------------------------------------------------------
    def _locate(self, name: str) -> tuple[str, str]:
        sim, dot, var = name.partition(".")
        if dot and sim in self.sessions:
            return sim, var
        return self.primary, name

    def _split(self, values: dict) -> dict[str, dict]:
        out: dict[str, dict] = {}
        for name, value in values.items():
            sim, dot, var = name.partition(".")
            if dot and any(s.name == sim for s in self.system.simulators):
                out.setdefault(sim, {})[var] = value
            else:
                out.setdefault(self.primary, {})[name] = value
        return out

    def _wire(self) -> None:
        """One reader per source simulator and one setter per target simulator, built once."""
        by_target: dict[str, list[Connection]] = {}
        for c in self.system.connections:
            for sim, var in (c.source, c.target):
                v = self.sessions[sim]._vars.get(var)      # the session's own name table
                if v is None:
                    raise SystemStructureError(f"{self.system.path}: {sim} has no variable {var!r}")
            kind = self.sessions[c.source[0]]._vars[c.source[1]].type
            if kind != "Real" or self.sessions[c.target[0]]._vars[c.target[1]].type != "Real":
                raise SystemStructureError(f"{self.system.path}: {c.source[0]}.{c.source[1]} -> "
                                           f"{c.target[0]}.{c.target[1]}: only Real connections are supported")
            by_target.setdefault(c.target[0], []).append(c)
        self._connected_inputs = {c.target for c in self.system.connections}
        # per target simulator and source simulator: one transfer (get into a buffer, set from
        # it: FMUSession.transfer) of all the connections between them
        self._transfers = []      # (target simulator, [transfer per source simulator])
        self._sources: dict[str, tuple[str, ...]] = {}     # target -> its transfers' source simulators
        for target, conns in by_target.items():
            by_source: dict[str, list[Connection]] = {}
            for c in conns:
                by_source.setdefault(c.source[0], []).append(c)
            moves = [self.sessions[src].transfer([c.source[1] for c in group], self.sessions[target],
                                                 [c.target[1] for c in group])
                     for src, group in by_source.items()]
            self._transfers.append((target, moves))
            self._sources[target] = tuple(by_source)
        self._order = [s.name for s in self.system.simulators]
        moves_into = {target: moves for target, moves in self._transfers}
        # Gauss-Seidel's step: each simulator's inputs moved in, then its step, in file order.
        # Inputs from a simulator that has already stepped, into one that interpolates its
        # inputs (canInterpolateInputs), are ramped from their values at t to the source's at
        # t + h (move.ramp) instead of jumping to them at t
        self._gauss_seidel = []
        for position, sim in enumerate(self._order):
            before = set(self._order[:position])
            held, ramped = [], []
            for move, source in zip(moves_into.get(sim, ()), self._sources.get(sim, ())):
                if self.interpolate_inputs and source in before and move.ramp is not None:
                    ramped.append(move.ramp)
                else:
                    held.append(move)
            self._gauss_seidel.append((sim, tuple(held), tuple(ramped), self.sessions[sim].step))

    def _exchange(self, target: str | None = None) -> None:
        """Connected inputs from the outputs now. All targets (Jacobi): every output is read
        before any input is set, so an FMU with direct feedthrough (the tether's end force
        follows the vehicle's velocity) passes on the value of the step it just took, as
        libcosim does; else only ``target``'s inputs (Gauss-Seidel)."""
        if target is None:
            for _, moves in self._transfers:
                for move in moves:
                    move.fetch()
            for _, moves in self._transfers:
                for move in moves:
                    move.deliver()
            return
        for sim, moves in self._transfers:
            if sim == target:
                for move in moves:
                    move()

    def _exchange_all(self) -> None:
        """Initial values of the connected inputs: one pass in the file's order (the outputs
        right after initialisation, as libcosim's initialisation iteration gives them); 0.0
        without ``initial_exchange``."""
        if not getattr(self, "initial_exchange", True):
            for _, moves in self._transfers:
                for move in moves:
                    move.zero()
            return
        for sim in self._order:
            self._exchange(sim)

    # -- FMUSession-like API ---------------------------------------------------------
    def setter(self, names, check_finite: bool = False):
        names = tuple(names)
        located = [self._locate(n) for n in names]
        connected = [f"{s}.{v}" for s, v in located if (s, v) in self._connected_inputs]
        if connected:
            raise ValueError(f"{', '.join(connected)}: connected in {self.system.path.name}, not settable")
        groups: dict[str, list[int]] = {}
        for i, (sim, _) in enumerate(located):
            groups.setdefault(sim, []).append(i)
        parts = [(self.sessions[sim].setter([located[i][1] for i in idx], check_finite), idx)
                 for sim, idx in groups.items()]

        def set_values(values) -> None:
            for set_part, idx in parts:
                set_part([values[i] for i in idx])

        set_values.names = names
        return set_values

    def set_inputs(self, values: dict) -> None:
        self.setter(tuple(values), check_finite=True)(tuple(values.values()))

    def set_values(self, values: dict) -> None:
        """Set variables by name (a connected input is refused: the master sets it)."""
        if values:
            self.setter(tuple(values))(tuple(values.values()))

    def recorder(self, names, dense: bool = False):
        """``record = sim.recorder(names); t = record(out, h=None)``: ``len(out)`` system
        steps, the Reals ``names`` after step j in ``out[j]`` (as FMUSession.recorder; a coupled
        system exchanges its connections at every step, so ``dense`` changes nothing)."""
        read = self.reader(names)

        def record(out, h: float | None = None) -> float:
            for j in range(len(out)):
                self.step(h)
                out[j] = read()
            return self.time

        record.names = tuple(names)
        return record

    def reader(self, names, numpy: bool = False):
        names = tuple(names)
        located = [self._locate(n) for n in names]
        groups: dict[str, list[int]] = {}
        for i, (sim, _) in enumerate(located):
            groups.setdefault(sim, []).append(i)
        parts = [(self.sessions[sim].reader([located[i][1] for i in idx]), idx)
                 for sim, idx in groups.items()]
        n = len(names)
        if len(parts) == 1 and not numpy:        # one simulator's (the runner's 34): its reader
            return self.sessions[located[0][0]].reader([v for _, v in located])

        def read():
            out = [0.0] * n
            for read_part, idx in parts:
                for i, value in zip(idx, read_part()):
                    out[i] = value
            return out

        if numpy:
            import numpy as np

            return lambda: np.asarray(read())
        return read

    def get(self, name: str):
        sim, var = self._locate(name)
        return self.sessions[sim].get(var)

    def step(self, h: float | None = None) -> float:
        """One communication step of the whole system (Jacobi or Gauss-Seidel)."""
        h = self.step_size if h is None else h
        sim = self.primary
        try:
            if self.coupling == "jacobi":
                for sim in self._order:
                    self.sessions[sim].step(h)
                self.time = self.sessions[self.primary].time
                if self.observer is not None:
                    self.observer(self)
                self._exchange()
            else:
                for sim, moves, ramps, advance in self._gauss_seidel:
                    for move in moves:
                        move()
                    for ramp in ramps:
                        ramp(h)
                    advance(h)
                self.time = self.sessions[self.primary].time
                if self.observer is not None:
                    self.observer(self)
        except FMUStepError as exc:          # which FMU of the file failed
            raise FMUStepError(exc.time, exc.status, f"{sim} ({self.system.simulator(sim).source.name}): "
                                                     f"{exc}") from exc
        return self.time

    # -- FMU state: every FMU's, together ---------------------------------------------
    @property
    def can_save_state(self) -> bool:
        """Every FMU of the system declares canGetAndSetFMUstate."""
        return all(s.can_save_state for s in self.sessions.values())

    def save_state(self) -> "SystemState":
        """The state of every FMU now (their inputs included) and the system's time."""
        states: dict = {}
        try:
            for name, session in self.sessions.items():
                states[name] = session.save_state()
        except Exception:
            for name, state in states.items():
                self.sessions[name].free_state(state)
            raise
        return SystemState(states, self.time)

    def restore_state(self, state: "SystemState") -> None:
        """Every FMU back to ``state``: the run goes on as it went from there."""
        for name, session in self.sessions.items():
            session.restore_state(state.states[name])
        self.time = state.time

    def free_state(self, state: "SystemState") -> None:
        for name, saved in state.states.items():
            if name in self.sessions:
                self.sessions[name].free_state(saved)

    def last_error(self) -> str:
        """The FMUs' latest warning/error messages, each named by its simulator."""
        said = [f"{name}: {s.last_error()}" for name, s in self.sessions.items() if s.last_error()]
        return "; ".join(said)

    def reset(self, start_values: dict | None = None, **experiment) -> None:
        """Every FMU re-initialised (fmi2Reset), optionally with new start values (unqualified
        names: the first simulator; the file's initial values stay under them) and experiment
        (``start_time``, ``stop_time``, ``tolerance``: FMUSession.reset)."""
        self._restart("reset", start_values, experiment)

    def reinstantiate(self, start_values: dict | None = None, **experiment) -> None:
        """As :meth:`reset`, with a new instance of every FMU (after a failed step)."""
        self._restart("reinstantiate", start_values, experiment)

    def _restart(self, how: str, start_values, experiment) -> None:
        split = self._split(start_values) if start_values is not None else {}
        for sim in self.system.simulators:
            values = None if start_values is None else {**sim.initial_values, **split.get(sim.name, {})}
            try:
                getattr(self.sessions[sim.name], how)(values, **experiment)
            except FMUParameterError as exc:
                raise FMUParameterError(f"{sim.name} ({sim.source.name}): {exc}") from None
        self.time = self.sessions[self.primary].time
        self._exchange_all()
        if self.match_initial:
            self._match_initial_inputs(start_values or {})

    def close(self) -> None:
        for session in self.sessions.values():
            session.close()
        self.sessions = {}

    def __enter__(self) -> "CoSimulation":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def split_controller(system: SystemStructure) -> tuple[SystemStructure, Simulator | None, dict]:
    """A system file's controller, taken out of it: (the rest of the system, the controller's
    Simulator or None, its wiring {controller variable: vehicle variable}).

    A controller is a simulator other than the first (the vehicle) with an output connected to one
    of the vehicle's thruster inputs ``V1_cmd .. V4_cmd``; every connection it has must be with the
    vehicle.  The runner then steps it as :class:`~kaxan.runner.fmi.controller.ControlledSession`
    does any controller FMU (the operator's set-points, the failsafe, its own process), the rest
    of the file with this master."""
    from .controller import CONTROLLER_OUTPUTS

    vehicle = system.simulators[0].name
    found = [s for s in system.simulators[1:]
             if any(c.source[0] == s.name and c.target == (vehicle, c.target[1]) and c.target[1] in CONTROLLER_OUTPUTS
                    for c in system.connections)]
    if not found:
        return system, None, {}
    if len(found) > 1:
        raise SystemStructureError(f"{system.path}: {', '.join(s.name for s in found)} all drive the vehicle's "
                                   "thrusters: one controller at a time")
    controller = found[0]
    wiring = {}
    for c in system.connections:
        ends = {c.source[0], c.target[0]}
        if controller.name not in ends:
            continue
        if ends != {controller.name, vehicle}:
            raise SystemStructureError(f"{system.path}: {c.source[0]}.{c.source[1]} -> {c.target[0]}.{c.target[1]}: "
                                       f"the controller {controller.name} may be connected to the vehicle only")
        if c.source[0] == controller.name:
            wiring[c.source[1]] = c.target[1]           # controller output -> vehicle input
        else:
            wiring[c.target[1]] = c.source[1]           # controller input <- vehicle output
    rest = SystemStructure(system.path, system.start_time, system.step_size,
                           [s for s in system.simulators if s is not controller],
                           [c for c in system.connections if controller.name not in (c.source[0], c.target[0])])
    return rest, controller, wiring
