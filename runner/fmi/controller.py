"""A controller FMU in the loop: connected to the vehicle by name, stepped with it.

Usage::

    spec = load_controller("fmus/KaxanAutopilot.fmu", vehicle_md)   # ControllerError: one line
    plant = ControlledSession(FMUSession("fmus/KaxanROV.fmu", ...), spec, step_size=0.01)
    set_inputs = plant.setter(("V1_cmd", "V2_cmd", "depth_ref", "depth_hold"))   # the operator's
    plant.step()                  # the controller reads the vehicle at t, the vehicle steps with its voltages

The interface (README "Controllers", ``KaxanROV.Control.Interfaces.Controller``), by name:

* a controller's **inputs** are outputs of the vehicle FMU (``z``, ``psi``, ``w``, ``altitude`` ...,
  any Real output) and the operator's set-points :data:`OPERATOR_INPUTS`: ``depth_ref``,
  ``heading_ref``, ``depth_hold``, ``heading_hold`` (Boolean or Real), the pad's voltages
  ``V1_pad .. V4_pad``, and ``Vk_cmd`` = the pad's ``Vk_pad`` for a controller that does not write
  that voltage;
* its **outputs** are any of :data:`CONTROLLER_OUTPUTS`, ``V1_cmd .. V4_cmd``; the vehicle gets
  them in place of the operator's, the rest stay the pad's.

Anything else a controller declares as an input or output, a wrong causality or type, is a
:class:`ControllerError` naming the variable and the file, before anything runs.

Stepping (a Gauss-Seidel step, controller first): at t the controller's inputs are set from the
vehicle's outputs at t (``z`` and ``psi`` with :attr:`ControlledSession.sensor_bias`: the
instructor's sensor faults; or, flying on the sensors, :data:`SENSED` from the pilot's
instruments) and the operator's values, its outputs at t are read and set on the
vehicle, then both step to t + h with them held.  The vehicle's own holds stay off while the
controller drives; :meth:`ControlledSession.detach` gives them back (the failsafe's fallback).

A controller that fails -- a step or call status above Warning, a NaN or infinite output, longer
than ``slot`` seconds of wall time for its share of a step, a crash of its process when it runs in
one of its own (``isolate=True``, :mod:`.isolated`) -- raises :class:`ControllerFault`; the plant
itself has not stepped then.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

from ..common.errors import InputError, ModelError
from .session import ETA, NU, FMUStepError, fmi2_type

CONTROLLER_OUTPUTS = ("V1_cmd", "V2_cmd", "V3_cmd", "V4_cmd")
PAD_INPUTS = ("V1_pad", "V2_pad", "V3_pad", "V4_pad")
HOLDS = ("depth_hold", "heading_hold")
#: what a controller may read of the operator: name -> the operator value it is
OPERATOR_INPUTS = {"depth_ref": "depth_ref", "heading_ref": "heading_ref", "depth_hold": "depth_hold",
                   "heading_hold": "heading_hold",
                   **{p: c for p, c in zip(PAD_INPUTS, CONTROLLER_OUTPUTS)},
                   **{c: c for c in CONTROLLER_OUTPUTS}}
#: vehicle outputs the sensor biases act on (the instructor's `bias depth|heading`)
SENSORS = {"z": "depth_bias", "psi": "heading_bias"}
#: vehicle outputs a controller reads from the pilot's instruments instead when it flies on the
#: sensors (``ControlledSession.sensors``; kaxan.runner.training.sensors: depth, heading,
#: altimeter, DVL)
SENSED = ("z", "psi", "altitude", "u", "v", "w")
#: vehicle outputs that are states: unchanged by setting inputs, so the runner's read after a step is
#: what the controller reads at the next
STATE_OUTPUTS = frozenset(ETA + NU)
#: wall time a controller may take for one step when no real-time slot applies (a hang) [s]
DEFAULT_TIMEOUT = 5.0


class ControllerError(InputError, ValueError):
    """A controller FMU that cannot be connected (names the file and the variable)."""


class ControllerFault(ModelError, RuntimeError):
    """The controller failed in the loop (error status, NaN/Inf, overrun, crash); the live loop
    trips its failsafe, a sweep records the run as failed (exit 1 where it ends a command)."""

    def __init__(self, time: float, reason: str):
        super().__init__(f"controller failed at t = {time:.3f} s: {reason}")
        self.time, self.reason = time, reason


@dataclass
class ControllerSpec:
    """A checked controller FMU and its wiring to the vehicle (:func:`load_controller`)."""

    path: Path
    model_description: object
    vehicle_inputs: list[tuple[str, str]] = field(default_factory=list)    # (controller input, vehicle output)
    operator_inputs: list[tuple[str, str]] = field(default_factory=list)   # (controller input, operator name)
    outputs: list[tuple[str, str]] = field(default_factory=list)           # (controller output, vehicle input)

    @property
    def name(self) -> str:
        return self.path.name

    @property
    def writes(self) -> tuple[str, ...]:
        """The vehicle inputs the controller drives."""
        return tuple(target for _, target in self.outputs)

    def variable_names(self) -> set[str]:
        return {v.name for v in self.model_description.modelVariables}


def load_controller(path: str | Path, vehicle_md, vehicle_name: str = "the vehicle FMU",
                    connections: dict | None = None) -> ControllerSpec:
    """Open and check the controller FMU at ``path`` against the vehicle's model description;
    ``connections`` ({controller input: vehicle output} and {controller output: vehicle input}
    of a system file) wire names that differ.  ControllerError / FMUError: one line."""
    from .archive import check_fmu

    path = Path(path)
    md = check_fmu(path)                         # archive, model description, binary (probed)
    where = f"controller {path}"
    if md.coSimulation is None:
        raise ControllerError(f"{where}: no co-simulation interface (a controller is an FMI 2.0 or "
                              "3.0 co-simulation FMU; this one is model exchange only)")
    vehicle = {v.name: v for v in vehicle_md.modelVariables}
    vehicle_outputs = {n for n, v in vehicle.items() if v.causality == "output" and fmi2_type(v.type) == "Real"}
    wired = dict(connections or {})
    spec = ControllerSpec(path, md)
    for v in md.modelVariables:
        kind = fmi2_type(v.type)
        if v.causality == "input":
            source = wired.get(v.name)
            if source is None and v.name in OPERATOR_INPUTS:
                allowed = ("Real", "Boolean") if v.name in HOLDS else ("Real",)
                if kind not in allowed:
                    raise ControllerError(f"{where}: input {v.name!r} is {v.type}; the operator's "
                                          f"{v.name} is {' or '.join(allowed)}")
                spec.operator_inputs.append((v.name, OPERATOR_INPUTS[v.name]))
                continue
            source = source or v.name
            if source in vehicle_outputs:
                if kind != "Real":
                    raise ControllerError(f"{where}: input {v.name!r} is {v.type}; the vehicle's "
                                          f"{source} is Real")
                spec.vehicle_inputs.append((v.name, source))
                continue
            if source in vehicle:
                raise ControllerError(f"{where}: input {v.name!r}: {source} is the {vehicle[source].causality} "
                                      f"{source} of {vehicle_name}, not an output a controller can read")
            raise ControllerError(f"{where}: input {v.name!r} is neither an output of {vehicle_name} nor "
                                  "an operator set-point (depth_ref, heading_ref, depth_hold, heading_hold, "
                                  "V1_pad .. V4_pad, V1_cmd .. V4_cmd): nothing can drive it")
        elif v.causality == "output":
            target = wired.get(v.name, v.name)
            if target not in CONTROLLER_OUTPUTS:
                hint = (f" ({target} is the vehicle's: read it as an input)" if target in vehicle else "")
                raise ControllerError(f"{where}: output {v.name!r}: a controller writes only V1_cmd .. "
                                      f"V4_cmd, the thruster voltages{hint}")
            if kind != "Real":
                raise ControllerError(f"{where}: output {v.name!r} is {v.type}; the vehicle's {target} is Real")
            if target not in vehicle or vehicle[target].causality != "input":
                raise ControllerError(f"{where}: output {v.name!r}: {vehicle_name} has no input {target}")
            spec.outputs.append((v.name, target))
    if not spec.outputs:
        raise ControllerError(f"{where}: writes none of V1_cmd .. V4_cmd: it controls nothing")
    return spec


class _InProcess:
    """The controller FMU in this process (an FMUSession); its failures become ControllerFault."""

    def __init__(self, spec: ControllerSpec, step_size, start_values: dict, tolerance, slot):
        from .session import FMUSession

        self.session = FMUSession(spec.path, step_size=step_size, start_values=start_values, required=None,
                                  tolerance=tolerance, instance_name="controller",
                                  model_description=spec.model_description)
        self.slot = slot
        self._exchange = self.session.exchanger([name for name, _ in spec.vehicle_inputs],
                                                [name for name, _ in spec.outputs])
        self._set_operator = (self.session.setter([name for name, _ in spec.operator_inputs])
                              if spec.operator_inputs else None)
        from fmpy.fmi1 import FMICallException

        self._call_exception = FMICallException
        self.can_save_state = self.session.can_save_state

    @property
    def time(self) -> float:
        return self.session.time

    def exchange(self, inputs: list, operator: list | None, h: float) -> list:
        """The vehicle's values at t (and the operator's, when they changed) in, the outputs at t
        back; then the controller steps to t + h."""
        slot = self.slot
        t0 = time.perf_counter() if slot is not None else 0.0
        try:
            if operator is not None and self._set_operator is not None:
                self._set_operator(operator)
            outputs = self._exchange(inputs, h)
        except FMUStepError as exc:
            raise ControllerFault(self.session.time, str(exc)) from None
        except self._call_exception as exc:
            raise ControllerFault(self.session.time, f"{exc}{self._said()}") from None
        if slot is not None:
            took = time.perf_counter() - t0
            if took > slot:
                raise ControllerFault(self.session.time, f"took {took * 1e3:.1f} ms for a step, longer than "
                                                         f"its real-time slot of {slot * 1e3:.1f} ms")
        return outputs

    def _said(self) -> str:
        said = self.session.last_error()
        return f" (the controller says: {said})" if said else ""

    def reset(self, start_values: dict, **experiment) -> None:
        self.session.reset(start_values, **experiment)

    def save_state(self):
        return self.session.save_state()

    def restore_state(self, state) -> None:
        self.session.restore_state(state)

    def free_state(self, state) -> None:
        self.session.free_state(state)

    def get(self, name: str):
        return self.session.get(name)

    def close(self) -> None:
        self.session.close()


class ControlledSession:
    """The vehicle (an FMUSession or a CoSimulation: the *plant*) with a controller FMU driving
    some of its thruster inputs (module docstring).  Offers the FMUSession calls the runner and the
    sweeps use, so a controlled vehicle flies and sweeps where a vehicle does.

    ``start_values`` are the plant's (unqualified names: the vehicle); the controller gets those of
    its own names (its parameters, ``z_start`` ..., the operator's set-points: ``depth_ref``,
    ``Vk_cmd`` as ``Vk_pad``) too. ``isolate``: the controller runs in a process of its own
    (:mod:`.isolated`), so that a crash or a hang of it is a ControllerFault, not the runner's end.
    ``slot``: the wall time [s] a controller step may take (None: :data:`DEFAULT_TIMEOUT` in
    its own process, unlimited in this one).  ``controller_values``: start values of the
    controller's own names on top (a system file's initial values, a scenario's parameters).
    """

    def __init__(self, plant, spec: ControllerSpec, step_size: float | None = None,
                 start_values: dict | None = None, tolerance: float | None = None,
                 isolate: bool = False, slot: float | None = None, controller_values: dict | None = None,
                 name: str = "controller"):
        self.plant = plant
        self.spec = spec
        self.name = name                      # "<name>.<variable>" names its own variables
        self.step_size = step_size or getattr(plant, "step_size", None)
        self.isolated = isolate
        self.slot = slot
        self.active = True
        self.sensor_bias = {name: 0.0 for name in SENSORS}
        #: asked to fly on the pilot's instruments (a scenario's [controller] sensors = true,
        #: kaxan run --controller-sensors); ``sensors`` is then the run's instruments: anything with
        #: ``held(name)``, the last good reading standing in for the output ``name`` of SENSED
        self.read_sensors = False
        self.sensors = None
        vehicle_names = {v.name for v in plant.model_description.modelVariables}
        self._vehicle_names = vehicle_names
        self._controller_names = spec.variable_names()
        start = dict(start_values or {})
        self._operator = {name: 0.0 for name in set(OPERATOR_INPUTS.values())}
        self._operator.update(depth_hold=False, heading_hold=False)
        self._operator_changed = True
        self._take_operator(start)
        # its own: routed from the plant's start values, then a system file's or a scenario's
        self._controller_start = {**self._controller_values(start), **(controller_values or {})}
        self._take_operator({OPERATOR_INPUTS[k]: v for k, v in (controller_values or {}).items()
                             if k in OPERATOR_INPUTS})
        if isolate:
            from .isolated import IsolatedController

            self.controller = IsolatedController(spec, self.step_size, self._controller_start, tolerance,
                                                 slot if slot is not None else DEFAULT_TIMEOUT)
        else:
            self.controller = _InProcess(spec, self.step_size, self._controller_start, tolerance, slot)
        try:
            self._wire()
            self._force_holds_off()
        except Exception:
            self.controller.close()
            raise

    # -- names ------------------------------------------------------------------------
    def _take_operator(self, values: dict) -> None:
        self._operator_changed = True
        for name, value in values.items():
            if name in self._operator:
                self._operator[name] = bool(value) if name in HOLDS else float(value)
            elif name in SENSORS.values():
                sensor = next(k for k, v in SENSORS.items() if v == name)
                self.sensor_bias[sensor] = float(value)

    def _controller_values(self, values: dict) -> dict:
        """The start values of the controller's own names: parameters and inputs it has, the
        operator's voltages also under the pad's names, and ``<name>.<variable>`` for it alone."""
        names = self._controller_names
        out = {k: v for k, v in values.items() if k in names and k not in self.spec.writes}
        prefix = self.name + "."
        out.update({k[len(prefix):]: v for k, v in values.items() if k.startswith(prefix)})
        for pad, cmd in zip(PAD_INPUTS, CONTROLLER_OUTPUTS):
            if pad in names and cmd in values:
                out[pad] = values[cmd]
        return out

    def _wire(self) -> None:
        spec = self.spec
        self._vehicle_sources = [source for _, source in spec.vehicle_inputs]
        self._sources_are_states = all(src in STATE_OUTPUTS for src in self._vehicle_sources)
        self._read_vehicle = self.plant.reader(self._vehicle_sources)
        self._pending = None                 # (merged setter, setter, values) for the next step
        self._seen, self._seen_at, self._steps = None, -1, 0
        bias = [(i, sensor) for i, (_, source) in enumerate(spec.vehicle_inputs)
                for sensor in (source,) if sensor in SENSORS]
        self._biased = bias
        self._sensed = [(i, source) for i, (_, source) in enumerate(spec.vehicle_inputs) if source in SENSED]
        self._operator_sources = [source for _, source in spec.operator_inputs]
        self._set_commands = self.plant.setter(list(spec.writes))
        self._writes = set(spec.writes)
        isfinite = math.isfinite
        names = [name for name, _ in spec.outputs]

        def check(values):
            if not all(map(isfinite, values)):
                bad = ", ".join(f"{n} = {v}" for n, v in zip(names, values) if not isfinite(v))
                raise ControllerFault(self.time, f"a non-finite output: {bad}")
        self._check = check

    def _force_holds_off(self) -> None:
        held = [h for h in HOLDS if h in self._vehicle_names]
        if held:
            self.plant.setter(held)([False] * len(held))

    # -- FMUSession-like API ----------------------------------------------------------
    @property
    def model_description(self):
        return self.plant.model_description

    @property
    def time(self) -> float:
        return self.plant.time

    @property
    def start_values(self) -> dict:
        return self.plant.start_values

    def __getattr__(self, name):              # a system's sessions, system ... (TetherLink)
        if name == "plant":
            raise AttributeError(name)
        return getattr(self.plant, name)

    def setter(self, names, check_finite: bool = False):
        """Set the operator's values and the vehicle's other inputs by name (a system's
        ``sim.name`` too). While the controller drives, the voltages it writes and the holds are
        the operator's only (the controller reads them), and the rest reaches the vehicle with the
        controller's voltages in one call at :meth:`step` (or before anything reads it)."""
        names = tuple(names)
        operator_idx = [i for i, n in enumerate(names) if n in self._operator]
        sensor_idx = [(i, n) for i, n in enumerate(names) if n in SENSORS.values()]
        plant_active = [i for i, n in enumerate(names)
                        if n not in self._writes and n not in HOLDS and (n in self._vehicle_names or n not in self._operator)]
        plant_all = [i for i, n in enumerate(names) if n in self._vehicle_names or n not in self._operator]
        active_names = [names[i] for i in plant_active]
        set_active = self.plant.setter(active_names, check_finite) if plant_active else None
        merged = self.plant.setter(active_names + list(self.spec.writes), check_finite)
        set_all = self.plant.setter([names[i] for i in plant_all], check_finite) if plant_all else None
        operator = self._operator
        biases = {name: sensor for sensor, name in SENSORS.items()}
        pick_operator = _picker(operator_idx)
        pick_active, pick_all = _picker(plant_active, list), _picker(plant_all, list)
        operator_names = [names[i] for i in operator_idx]
        last = [None]                     # the operator's values of the last call: set-points change seldom

        def set_values(values) -> None:
            now = pick_operator(values)
            if now != last[0]:
                last[0] = now
                operator.update(zip(operator_names, now))
                self._operator_changed = True
            for i, n in sensor_idx:
                self.sensor_bias[biases[n]] = values[i]
            if self.active:
                if set_active is not None:
                    self._pending = (merged, set_active, pick_active(values))
            elif set_all is not None:
                set_all(pick_all(values))

        set_values.names = names
        return set_values

    def _flush(self) -> None:
        """Set the vehicle inputs a setter left for the next step (something reads first)."""
        pending, self._pending = self._pending, None
        if pending is not None:
            pending[1](pending[2])

    def set_inputs(self, values: dict) -> None:
        self.setter(tuple(values), check_finite=True)(tuple(values.values()))
        self._flush()

    def set_values(self, values: dict) -> None:
        if values:
            self.setter(tuple(values))(tuple(values.values()))
            self._flush()

    def reader(self, names, numpy: bool = False):
        """Reals by name: the vehicle's (a system's ``sim.name``), or ``controller.<name>`` of the
        controller.  A reader of every state output the controller reads also hands them to the
        next step (they are what the controller would read again)."""
        names = tuple(names)
        if any(n.startswith("controller.") for n in names):
            plain = [n for n in names if not n.startswith("controller.")]
            read_plant = self.plant.reader(plain) if plain else (lambda: [])

            def read_mixed():
                self._flush()
                values = iter(read_plant())
                return [float(self.controller.get(n.split(".", 1)[1])) if n.startswith("controller.")
                        else next(values) for n in names]
            if numpy:
                import numpy as np

                return lambda: np.asarray(read_mixed())
            return read_mixed
        inner = self.plant.reader(names, numpy=numpy)
        sources = self._vehicle_sources
        keep = [names.index(src) for src in sources if src in names]
        if numpy or not self._sources_are_states or len(keep) != len(sources) or not keep:
            def read():
                if self._pending is not None:
                    self._flush()
                return inner()
            return read
        pick = _picker(keep, list)

        def read_and_keep():
            if self._pending is not None:
                self._flush()
            values = inner()
            self._seen = pick(values)
            self._seen_at = self._steps
            return values
        return read_and_keep

    def get(self, name: str):
        self._flush()
        if name.startswith("controller."):
            return self.controller.get(name.split(".", 1)[1])
        if name in self._operator and self.active:
            return self._operator[name]
        return self.plant.get(name)

    def step(self, h: float | None = None) -> float:
        """One step: the controller at t (module docstring), then the plant.  ControllerFault:
        the controller failed and the plant has not stepped."""
        h = self.step_size if h is None else h
        if self.active:
            if self._seen_at == self._steps:      # the states the runner read after the last step
                inputs, self._seen = self._seen, None
            else:
                inputs = self._read_vehicle()
            bias = self.sensor_bias
            if self.sensors is not None:         # the instruments (the bias is in their readings)
                held = self.sensors.held
                for i, source in self._sensed:
                    inputs[i] = held(source)
            elif self._biased and (bias["z"] or bias["psi"]):
                for i, sensor in self._biased:
                    inputs[i] += bias[sensor]
            operator = None
            if self._operator_changed:       # the set-points change seldom: set them when they do
                operator = [self._operator[n] for n in self._operator_sources]
                self._operator_changed = False
            outputs = self.controller.exchange(inputs, operator, h)
            self._check(outputs)
            pending, self._pending = self._pending, None
            if pending is not None:          # the operator's inputs and the controller's, one call
                pending[0](pending[2] + outputs)
            else:
                self._set_commands(outputs)
        else:
            self._flush()
        self._steps += 1
        return self.plant.step(h)

    def recorder(self, names, dense: bool = False):
        """``record(out, h)``: len(out) steps, the Reals ``names`` after each (a Python loop: the
        controller exchanges values at every step)."""
        read = self.reader(names)

        def record(out, h: float | None = None) -> float:
            for j in range(len(out)):
                self.step(h)
                out[j] = read()
            return self.time

        record.names = tuple(names)
        return record

    def detach(self) -> None:
        """The controller stops driving (a failsafe): the operator's voltages and holds go to the
        vehicle again, as they are now."""
        if not self.active:
            return
        self._flush()
        self.active = False
        names = [n for n in ("V1_cmd", "V2_cmd", "V3_cmd", "V4_cmd", "depth_hold", "heading_hold")
                 if n in self._vehicle_names]
        self.plant.setter(names)([self._operator[n] for n in names])

    # -- state ------------------------------------------------------------------------
    @property
    def can_save_state(self) -> bool:
        """The plant can (the controller's state goes with it when it can too; else a rewind
        restarts the controller)."""
        return bool(getattr(self.plant, "can_save_state", False))

    def save_state(self):
        self._flush()
        controller = self.controller.save_state() if self.controller.can_save_state and self.active else None
        return _ControlledState(self.plant.save_state(), controller, dict(self._operator),
                                dict(self.sensor_bias), self.active)

    def restore_state(self, state: "_ControlledState") -> None:
        self._flush()
        self._seen_at = -1
        self.plant.restore_state(state.plant)
        self._operator.update(state.operator)
        self._operator_changed = True
        self.sensor_bias.update(state.sensor_bias)
        if self.active:
            if state.controller is not None:
                self.controller.restore_state(state.controller)
            else:                        # it cannot save its state: it starts again from here
                self.controller.reset({**self._controller_start, **self._controller_values(self._operator_as_start())},
                                      start_time=self.plant.time)
            self._force_holds_off()

    def _operator_as_start(self) -> dict:
        return {n: v for n, v in self._operator.items()}

    def free_state(self, state: "_ControlledState") -> None:
        self.plant.free_state(state.plant)
        if state.controller is not None and self.active:
            self.controller.free_state(state.controller)

    @property
    def controller_state_saved(self) -> bool:
        return bool(self.controller.can_save_state)

    def last_error(self) -> str:
        return self.plant.last_error() if hasattr(self.plant, "last_error") else ""

    def reset(self, start_values: dict | None = None, **experiment) -> None:
        """Plant and controller re-initialised; the controller drives again."""
        self._restart("reset", start_values, experiment)

    def reinstantiate(self, start_values: dict | None = None, **experiment) -> None:
        self._restart("reinstantiate", start_values, experiment)

    def _plant_values(self, values):
        """The start values that are not the controller's alone (``<name>.x``, or a name only it has)."""
        if values is None:
            return None
        prefix = self.name + "."
        return {k: v for k, v in values.items() if not k.startswith(prefix)
                and (k in self._vehicle_names or k not in self._controller_names or "." in k)}

    def _restart(self, how: str, start_values, experiment) -> None:
        self._pending, self._seen_at = None, -1
        getattr(self.plant, how)(self._plant_values(start_values), **experiment)
        values = start_values if start_values is not None else self.plant.start_values
        self._take_operator(values)
        self.controller.reset({**self._controller_start, **self._controller_values(values)},
                              **{k: v for k, v in experiment.items() if k == "start_time"})
        self.active = True
        self._force_holds_off()

    def close(self) -> None:
        try:
            self.controller.close()
        finally:
            self.plant.close()

    def __enter__(self) -> "ControlledSession":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _picker(indices: list, kind=tuple):
    """values -> the items at ``indices`` (a tuple, or ``kind``): operator.itemgetter, as it should
    be for 0 and 1 of them too."""
    import operator

    if not indices:
        return lambda values: kind()
    get = operator.itemgetter(*indices)
    if len(indices) == 1:
        return (lambda values: kind((get(values),))) if kind is not tuple else (lambda values: (get(values),))
    return get if kind is tuple else (lambda values: kind(get(values)))


@dataclass
class _ControlledState:
    plant: object
    controller: object
    operator: dict
    sensor_bias: dict
    active: bool

    @property
    def time(self) -> float:
        return self.plant.time
