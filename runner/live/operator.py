"""The trainee's side of the loop: pad and keyboard commands turned into set-points (thesis App. C.2).

Usage (:class:`~kaxan.runner.live.app.Simulator` owns one)::

    op = Operator(scenario.inputs, max_depth_ref=19.8, keyboard=False, log=print)
    op.apply(command, h, psi)        # a pad/keyboard Command -> V_cmd, Z_d, psi_d, camera, winch
    op.toggle_heading_hold(psi)      # psi_d := psi (thesis §3.6.4)
    op.enter_failsafe("gamepad disconnected", z)   # operator voltages 0, depth held where it is
    saved = op.snapshot(); op.restore(saved)

Depth hold is always on (the triggers move Z_d at up to 0.6 m/s, never above the surface, never
below the seabed); with heading hold on the lateral stick turns psi_d at
:data:`~kaxan.runner.controls.keymap.YAW_RATE` deg/s and thruster 3 is the controller's, with it
off the stick is V3 (App. C.2).  *Failsafe*: the operator's voltages 0 and depth hold at the depth
of that instant, until the pad (or the keyboard, or the trainee after a controller's failure)
takes over again; whatever drives the thrusters -- the vehicle's holds or a controller FMU --
reads these set-points.
"""
from __future__ import annotations

import math

from ..common.angles import compass_text, wrap_pi
from ..controls.keymap import VOLT_MAX, YAW_RATE

CAMERA_ANGLE0 = 45.0    # deg, thesis App. C.2 reset: eye_angle = 45
CAMERA_HEIGHT0 = -3.0   # m (NED z of the camera relative to the ROV), App. C.2 eye_z = -3


class Operator:
    def __init__(self, inputs: dict, max_depth_ref: float, keyboard: bool = False, log=print, say=None):
        self.V_cmd = [float(inputs["V1_cmd"]), float(inputs["V2_cmd"]),
                      float(inputs["V3_cmd"]), float(inputs["V4_cmd"])]
        if keyboard:
            self.V_cmd = [0.0, 0.0, 0.0, 0.0]   # the keyboard drives: nothing pressed yet
        self.depth_ref = float(inputs["depth_ref"])
        self.heading_ref = float(inputs["heading_ref"])
        self.depth_hold = bool(inputs["depth_hold"])
        self.heading_hold = bool(inputs["heading_hold"])
        self.max_depth_ref = max_depth_ref
        self.camera_angle = CAMERA_ANGLE0
        self.camera_height = CAMERA_HEIGHT0
        self.camera_reset = False
        self.winch = 0.0                   # +1 paying out, -1 paying in
        self.failsafe = False
        self.failsafe_reason = ""
        self.log = log
        self.say = say or log

    def apply(self, cmd, h: float) -> bool:
        """One pad/keyboard command for a step of ``h``; False (nothing changed) if it is not finite."""
        winch = getattr(cmd, "winch", 0.0)
        self.winch = max(-1.0, min(1.0, winch)) if math.isfinite(winch) else 0.0
        values = (cmd.surge, cmd.sway, cmd.depth_rate, cmd.orbit_rate, cmd.height_rate)
        if not all(math.isfinite(v) for v in values):
            return False
        if self.heading_hold:
            # the lateral stick turns psi_d (module docstring); thruster 3 belongs to the controller
            rate = math.radians(YAW_RATE) * max(-1.0, min(1.0, cmd.sway / VOLT_MAX))
            self.heading_ref = wrap_pi(self.heading_ref + rate * h)
            self.V_cmd = [cmd.surge, cmd.surge, 0.0, 0.0]
        else:
            self.V_cmd = [cmd.surge, cmd.surge, cmd.sway, 0.0]
        # Z_d between the surface (thesis: Z_d >= 0) and just below touch-down on the seabed
        self.depth_ref = min(max(0.0, self.depth_ref + cmd.depth_rate * h), self.max_depth_ref)
        self.camera_angle = (self.camera_angle + cmd.orbit_rate * h) % 360.0
        self.camera_height += cmd.height_rate * h
        return True

    def toggle_heading_hold(self, psi: float) -> None:
        self.heading_hold = not self.heading_hold
        if self.heading_hold:
            self.heading_ref = wrap_pi(psi)   # thesis §3.6.4: psi_d := current heading
        self.say(f"heading hold {'ON, psi_d = ' + compass_text(self.heading_ref) + ' deg' if self.heading_hold else 'OFF'}")

    def reset_camera(self) -> None:
        self.camera_angle, self.camera_height = CAMERA_ANGLE0, CAMERA_HEIGHT0
        self.camera_reset = True

    def enter_failsafe(self, why: str, z: float, t: float) -> None:
        """Operator voltages 0, depth hold at depth ``z`` (thesis: Z_d >= 0)."""
        self.failsafe = True
        self.failsafe_reason = why
        self.V_cmd = [0.0, 0.0, 0.0, 0.0]
        self.depth_hold = True
        self.depth_ref = min(max(0.0, z), self.max_depth_ref)
        self.log(f"FAILSAFE at t = {t:.2f} s: {why}; operator voltages 0 V, holding depth "
                 f"Z_d = {self.depth_ref:.2f} m" + (", heading hold on" if self.heading_hold else ""))

    def leave_failsafe(self, why: str, t: float) -> None:
        if self.failsafe:
            self.failsafe = False
            self.log(f"failsafe cleared at t = {t:.2f} s: {why}")

    # -- checkpoints ---------------------------------------------------------------------
    #: what a checkpoint on disk keeps (:mod:`.recovery`): name -> kind
    STATE = {"V_cmd": "numbers4", "depth_ref": "number", "heading_ref": "number", "depth_hold": "bool",
             "heading_hold": "bool", "camera_angle": "number", "camera_height": "number",
             "failsafe": "bool", "failsafe_reason": "text"}

    def state(self) -> dict:
        return {name: (list(getattr(self, name)) if kind == "numbers4" else getattr(self, name))
                for name, kind in self.STATE.items()}

    def load_state(self, state: dict) -> None:
        for name, kind in self.STATE.items():
            setattr(self, name, list(state[name]) if kind == "numbers4" else state[name])

    @classmethod
    def check_state(cls, state: dict, where: str, error) -> dict:
        """``state`` if it has every field of :data:`STATE` of the right kind; else ``error``."""
        return check_fields(state, cls.STATE, where, error)

    def snapshot(self) -> tuple:
        return (list(self.V_cmd), self.depth_ref, self.heading_ref, self.depth_hold, self.heading_hold)

    def restore(self, saved: tuple) -> None:
        V, self.depth_ref, self.heading_ref, self.depth_hold, self.heading_hold = saved
        self.V_cmd = list(V)


def check_fields(state: dict, fields: dict, where: str, error) -> dict:
    """``state`` if every name of ``fields`` is there with its kind (number, numbers4 [four],
    bool, bools4, text, optional number); else ``error`` naming the field."""
    def number(v):
        return not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v)

    kinds = {"number": number, "bool": lambda v: isinstance(v, bool), "text": lambda v: isinstance(v, str),
             "numbers4": lambda v: isinstance(v, list) and len(v) == 4 and all(map(number, v)),
             "bools4": lambda v: isinstance(v, list) and len(v) == 4 and all(isinstance(b, bool) for b in v),
             "integer": lambda v: isinstance(v, int) and not isinstance(v, bool) and v >= 0,
             "number?": lambda v: v is None or number(v)}
    for name, kind in fields.items():
        if name not in state or not kinds[kind](state[name]):
            raise error(f"{where}{name}: missing or not {kind.rstrip('?4')}{' (or null)' if kind.endswith('?') else ''}"
                        f"{' x 4' if kind.endswith('4') else ''} ({state.get(name)!r})")
    return state
