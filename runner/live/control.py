"""The controller stage: the one place that decides what drives the thrusters.

Usage (:class:`~kaxan.runner.live.app.Simulator`)::

    stage = ControllerStage(session)           # a ControlledSession: "controller", else "holds"
    V, holds = stage.commands(operator)        # what the vehicle's V1..V4_cmd and holds get
    try:
        session.step(h)
    except ControllerFault as fault:
        text = stage.trip(fault)               # "failsafe": 0 V on every thruster, holds off
    stage.take_over()                          # the trainee flies on: "holds" (the vehicle's own PIDs)

Three kinds:

* ``holds`` -- the vehicle FMU's built-in depth and heading PIDs (thesis ch. 4-5): the operator's
  voltages and hold switches go to the vehicle;
* ``controller`` -- a controller FMU (:class:`~kaxan.runner.fmi.controller.ControlledSession`): it
  reads the operator's set-points and writes some thruster voltages; the vehicle's holds are off;
* ``failsafe`` -- the controller failed (an error, NaN, an overrun, its process crashed): every
  thruster at 0 V and no hold, until the trainee takes over with the pad (Enter / Start, or a pad
  plugged in), from then on with the vehicle's own holds; the controller stays out for the rest of
  the attempt (a restart brings it back).
"""
from __future__ import annotations

from ..fmi.controller import ControlledSession, ControllerFault

ZERO = [0.0, 0.0, 0.0, 0.0]
OFF = (False, False)


class ControllerStage:
    def __init__(self, session):
        self.session = session
        self.controlled = session if isinstance(session, ControlledSession) else None
        self.kind = "controller" if self.controlled is not None else "holds"
        self.fault: ControllerFault | None = None

    @property
    def label(self) -> str:
        """What drives, for the HUD and the summary."""
        if self.kind == "controller":
            return f"controller {self.controlled.spec.name}" + (" (own process)" if self.controlled.isolated else "")
        if self.kind == "failsafe":
            return "FAILSAFE: controller out"
        return "built-in holds" + (f" (controller {self.controlled.spec.name} failed)" if self.controlled else "")

    def commands(self, operator) -> tuple[list, tuple]:
        """The thruster voltages and hold switches the vehicle's inputs get from the operator."""
        if self.kind == "failsafe":
            return ZERO, OFF
        return operator.V_cmd, (operator.depth_hold, operator.heading_hold)

    def trip(self, fault: ControllerFault) -> str:
        """The controller failed: out of the loop, thrusters to 0 V; the event's text."""
        self.fault = fault
        self.kind = "failsafe"
        self.controlled.detach()
        return f"controller {self.controlled.spec.name} failed at t = {fault.time:.2f} s: {fault.reason}; " \
               "thrusters 0 V until the trainee takes over"

    def take_over(self) -> bool:
        """The trainee flies on with the pad and the vehicle's own holds; True if it was the failsafe."""
        if self.kind != "failsafe":
            return False
        self.kind = "holds"
        return True
