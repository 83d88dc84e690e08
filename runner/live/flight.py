"""What ``kaxan run`` flies: the vehicle FMU, or a system file, and the controller, made into one session.

Usage (runner/live/run.py)::

    flight = Flight(args, vehicle_md, system, system_controller, wiring)   # checks the controller
    flight.prepare(scenario)          # a system file's step and start values where the scenario is silent
    session = flight.session(scenario, log)   # FMUSession, CoSimulation, or a ControlledSession of them

The controller is ``--controller FMU``, a scenario's ``[controller]``, or the controller a system
file couples to the vehicle (:func:`kaxan.runner.fmi.system.split_controller`): one of them, checked
against the vehicle (:func:`kaxan.runner.fmi.controller.load_controller`) before anything runs.

A system file's own values count (``kaxan run --system``): its base step, unless ``--step`` or
the scenario sets one, and the initial values its vehicle and controller give the operator's
inputs (``depth_ref``, ``heading_ref``, the holds, ``V1_cmd .. V4_cmd`` / ``Vk_pad``), unless the
scenario sets them; its other initial values are the FMUs' start values, under the scenario's.
"""
from __future__ import annotations

from pathlib import Path

from ..fmi.controller import OPERATOR_INPUTS, ControllerError, ControlledSession, load_controller

#: a system file's initial values that are the operator's, by the scenario's input name
OPERATOR_NAMES = ("V1_cmd", "V2_cmd", "V3_cmd", "V4_cmd", "depth_ref", "heading_ref", "depth_hold",
                  "heading_hold")
DEFAULT_COUPLING = "gauss-seidel"
DEFAULT_TIMEOUT = 5.0      # s a controller step may take as fast as possible (a hang)
ISOLATED_MIN_SLOT = 0.05   # s: a reply through the OS scheduler can take some ms on a loaded machine


class Flight:
    def __init__(self, args, vehicle_md, system=None, system_controller=None, wiring=None):
        self.args = args
        self.md = vehicle_md
        self.system = system                        # without its controller
        self.system_controller = system_controller  # its Simulator, or None
        self.wiring = wiring or {}
        self.resume = None                          # a checkpoint to go on from (--resume)
        self._given = getattr(args, "controller", None)
        if self._given and system_controller is not None:
            raise ControllerError(f"--controller {self._given} and {system.path}'s controller "
                                  f"{system_controller.name}: one controller at a time")
        self._specs: dict = {}
        if self._given:
            self.spec_for(Path(self._given))
        elif system_controller is not None:
            self.spec_for(system_controller.source)

    # -- which controller ------------------------------------------------------------------
    def controller_of(self, scenario) -> tuple[Path | None, dict, bool]:
        """(the controller FMU for ``scenario`` or None, its own start values, isolate)."""
        own = scenario.controller
        isolate = bool(getattr(self.args, "isolate_controller", False))
        if self._given:
            if own is not None:
                raise ControllerError(f"--controller {self._given} and {scenario.source}'s [controller] "
                                      f"{own['fmu']}: one controller at a time")
            return Path(self._given), {}, isolate
        if self.system_controller is not None:
            if own is not None:
                raise ControllerError(f"{self.system.path}'s controller {self.system_controller.name} and "
                                      f"{scenario.source}'s [controller]: one controller at a time")
            return self.system_controller.source, dict(self.system_controller.initial_values), isolate
        if own is not None:
            return Path(own["fmu"]), dict(own["parameters"]), isolate or own["isolate"]
        return None, {}, isolate

    def spec_for(self, path: Path):
        key = Path(path).resolve()
        if key not in self._specs:
            vehicle = self.system.simulators[0].source.name if self.system is not None else "the vehicle FMU"
            wiring = self.wiring if self.system_controller is not None and \
                Path(path).resolve() == self.system_controller.source.resolve() else None
            self._specs[key] = load_controller(path, self.md, vehicle, connections=wiring)
        return self._specs[key]

    # -- the scenario ----------------------------------------------------------------------
    def prepare(self, scenario) -> None:
        """Check the scenario's controller; a system file's step and operator start values where
        the scenario and the command line are silent (module docstring)."""
        path, values, _ = self.controller_of(scenario)
        if path is None and getattr(self.args, "controller_sensors", False):
            raise ControllerError("--controller-sensors: there is no controller to fly on the sensors (give "
                                  "--controller FMU, a scenario's [controller] or a system file with one)")
        if path is not None:
            spec = self.spec_for(path)
            from ..fmi.session import check_start_values

            problems = check_start_values(spec.model_description, values, where=f"controller {spec.name}",
                                          inputs=True)
            if problems:
                raise ControllerError("; ".join(problems))
        if self.system is None:
            return
        if "step" not in scenario.explicit and getattr(self.args, "step", None) is None:
            scenario.step = self.system.step_size
        given = dict(self.system.simulators[0].initial_values)
        if self.system_controller is not None:
            for name, value in self.system_controller.initial_values.items():
                operator = OPERATOR_INPUTS.get(name)
                if operator is not None:
                    given[operator] = value
        for name in OPERATOR_NAMES:
            if name in given and name not in scenario.explicit:
                value = given[name]
                scenario.inputs[name] = bool(value) if name in ("depth_hold", "heading_hold") else float(value)

    # -- the session of an attempt ---------------------------------------------------------
    def slot(self, scenario, isolate: bool) -> float | None:
        """Wall time one controller step may take: the step's real-time slot (step / speed)."""
        timeout = getattr(self.args, "controller_timeout", None)
        if timeout is not None:
            return timeout
        speed = getattr(self.args, "speed", 1.0)
        if not speed:
            return DEFAULT_TIMEOUT
        slot = scenario.step / speed
        return max(slot, ISOLATED_MIN_SLOT) if isolate else slot

    def session(self, scenario, fmu_path: Path, log):
        """The FMU session of one attempt (FMUParameterError / InputError: one line)."""
        from ..fmi.session import FMUSession

        start = scenario.fmu_start_values(self.md)
        system = self.system
        if system is not None and len(system.simulators) > 1:
            from ..fmi.system import CoSimulation

            plant = CoSimulation(system, coupling=self.args.coupling or DEFAULT_COUPLING,
                                 step_size=scenario.step, start_values=start)
            log(f"system {system.path.name}: {', '.join(s.name for s in system.simulators)}, "
                f"{plant.coupling} coupling, step {scenario.step * 1e3:g} ms")
        else:
            if system is not None:              # one FMU is left of the file: the vehicle
                start = {**system.simulators[0].initial_values, **start}
            plant = FMUSession(fmu_path, step_size=scenario.step, start_values=start,
                               required=None, model_description=self.md)
        path, values, isolate = self.controller_of(scenario)
        if path is None:
            return plant
        spec = self.spec_for(path)
        try:
            session = ControlledSession(plant, spec, step_size=scenario.step, start_values=start,
                                        controller_values=values, isolate=isolate,
                                        slot=self.slot(scenario, isolate))
        except Exception:
            plant.close()
            raise
        session.read_sensors = bool(getattr(self.args, "controller_sensors", False)
                                    or (scenario.controller or {}).get("sensors"))
        log(f"controller {spec.name}{' in its own process' if isolate else ''}: drives "
            f"{', '.join(spec.writes)}; the vehicle's built-in holds are off"
            + ("; it reads the pilot's sensors, not the true state" if session.read_sensors else ""))
        return session
