"""The trainee's simulator loop: input -> FMU step -> telemetry + stream, paced in real time.

Usage::

    sim = Simulator(RunConfig(fmu="fmus/KaxanROV.fmu", scenario=default_scenario("test")))
    result = sim.run()            # RunResult: stop reason, pacing stats, final outputs

One iteration, split into three methods (input / model / output):

* ``_process_events()`` -- operator input: the application window's pad and keyboard over
  the control channel (:mod:`.remote`), or pygame events read here (pads, scripted pads)
* ``_update()``         -- operator command -> set-points and voltages (thesis App. C.2),
  faults, NaN/Inf guard, ``fmi2DoStep`` of one communication step, outputs, the exercise
  judged on the new sample (:mod:`kaxan.runner.training`), telemetry row with its events
* ``_draw()``           -- state datagram to the viewer (runner/formats/stream.py), exercise
  status to the window (about 10 Hz)

Modes (thesis §3.6.5): *test* holds the scenario's commands (default Z_d = 5 m,
psi_d = 0, V1 = V2 = 2.5 V at 100 Hz) for ``duration``; *normal* runs until stopped (or
the exercise ends) and takes commands from the pad, the keyboard or, with no input device
at all, from the scenario (thesis: 2.5 V on thrusters 1-3).  Depth hold is on in both
modes; heading hold is on by default (§3.6.4) and toggled by button 1, psi_d becoming the
current heading at switch-on.  With heading hold on the lateral stick / A-D turn psi_d at
:data:`kaxan.runner.controls.keymap.YAW_RATE` deg/s; with it off they are V3 (App. C.2).
Unplugging the driving pad is a *failsafe*: operator voltages 0 and depth hold at the
depth of that instant, until a pad is plugged in again (or Enter is pressed to drive with
the keyboard).  *Pause* stops simulated time; on resume the pacer re-anchors its deadlines,
so there is no burst of catch-up steps.

Checkpoints (FMUs with canGetAndSetFMUstate): the loop saves the FMU state and the
operator's set-points at t = 0 and every ``checkpoint_every`` seconds of simulated time;
the *rewind* action (Backspace, or the pad's rewind button: X / square in the shipped
mappings) restores the newest checkpoint at least :data:`REWIND_MIN_AGE` old, so pressing
it again goes further back. The run continues from there bit-identically to how it went
the first time under the same commands; telemetry rows and stream messages follow the
restored time (the CSV's time then steps back).

Systems (``kaxan run --system``): the session may be a
:class:`~kaxan.runner.fmi.system.CoSimulation` (the vehicle is its first simulator and gets
the inputs above); with a tether in it (:mod:`.tether`) the winch keys pay it out and in, the
telemetry carries its tension, distance and points and the stream its datagram.  A checkpoint
saves every FMU's state together (the winch's length is the tether's input, saved with it).
"""
from __future__ import annotations

import math
import signal
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from ..common.angles import compass_deg, compass_text, wrap_pi
from ..controls.keymap import VOLT_MAX, YAW_RATE
from ..fmi.session import (BOOLEAN_INPUTS, CONTACT_OUTPUTS, FAULT_BOOLEAN_INPUTS, FAULT_REAL_INPUTS,
                           KAXAN_INTERFACE, OUTPUTS, REAL_INPUTS, VOLTAGES, FMUSession, FMUStepError)
from ..fmi.guard import StateGuard
from .realtime import Pacer, PacingStats
from ..formats.exercise import ROV_HALF_HEIGHT
from ..formats.instructor import CommandError
from ..formats.scenario import Scenario
from ..formats.telemetry import CONTACT_COLUMNS, format_events
from .injects import Injects, apply as apply_inject
from ..training.exercise import REWIND_EVENT_PREFIX, ExerciseRun, describe_current
from .tether import TetherLink
from ..formats.stream import (FLAG_CAMERA_RESET, FLAG_DEPTH_HOLD, FLAG_FAILSAFE,
                           FLAG_HEADING_HOLD, FLAG_PAD_CONNECTED, FLAG_TEST_MODE,
                           StateMessage, StreamSender)

CAMERA_ANGLE0 = 45.0    # deg, thesis App. C.2 reset: eye_angle = 45
CAMERA_HEIGHT0 = -3.0   # m (NED z of the camera relative to the ROV), App. C.2 eye_z = -3
CHECKPOINT_EVERY = 10.0  # s of simulated time between checkpoints
MAX_CHECKPOINTS = 30    # kept (5 min at 10 s); the oldest is dropped, t = 0 is kept
REWIND_MIN_AGE = 2.0    # s: a rewind goes to a checkpoint at least this old

#: the FMU inputs in the order the loop sets them (= telemetry's INPUT_COLUMNS); an FMU with
#: the fault inputs gets FAULT_INPUTS after them
INPUT_NAMES = REAL_INPUTS + BOOLEAN_INPUTS
FAULT_INPUTS = FAULT_REAL_INPUTS + FAULT_BOOLEAN_INPUTS
_NAN = math.nan
#: contact marks kept for the window (where the ROV touched)
MAX_MARKS = 20
_V0 = OUTPUTS.index(VOLTAGES[0])
_Z = OUTPUTS.index("z")
_PSI = OUTPUTS.index("psi")
_isfinite = math.isfinite
#: Z_d may go this far below the touch-down depth, so that a landing touches down [m]
SEABED_SETPOINT_MARGIN = 0.05
STATUS_PERIOD = 0.1      # s of wall time between exercise status messages to the window


# the viewer draws at the display rate, interpolating 60 ms behind the newest state
# (viewer/live.py): 50 states a second give it three in that window; more is CPU for nothing
DEFAULT_STREAM_RATE = 50.0    # Hz (a slower step rate: every step)


@dataclass
class RunConfig:
    fmu: str | Path
    scenario: Scenario
    speed: float = 1.0                    # 1 = real time, 0 = as fast as possible
    duration: float | None = None         # overrides scenario.duration
    telemetry: str | Path | None = None
    stream: tuple[str, int] | None = None
    stream_rate: float | None = None      # Hz; None: DEFAULT_STREAM_RATE; 0: every step
    use_input: bool = True                # normal mode: read pads/keyboard
    keyboard: bool = False                # keyboard fallback (needs a focused window)
    mapping: object = None                # gamepad.Mapping
    pad_script: object = None             # gamepad.PadScript: timed pad events to replay
    remote: object = None                 # remote.RemoteInput: the application window's input
    instructor: object = None             # instructor.InstructorPort: the instructor's consoles
    quiet: bool = False
    checkpoint_every: float | None = CHECKPOINT_EVERY   # None: no checkpoints, no rewind


@dataclass
class RunResult:
    reason: str
    ok: bool
    time: float
    steps: int
    pacing: PacingStats
    outputs: dict = field(default_factory=dict)
    rejected_inputs: int = 0
    telemetry: str | None = None
    stream_sent: int = 0
    exercise_state: str = "running"       # running | passed | failed (ExerciseRun.state)
    next: str = ""                        # what the operator asked for: restart, menu_list
    rewinds: int = 0

    def summary(self) -> str:
        o = self.outputs
        lines = [f"stopped: {self.reason}",
                 f"simulated {self.time:.3f} s in {self.steps} steps; {self.pacing.summary()}"]
        if o:
            lines.append("final eta: x {x:.3f} m, y {y:.3f} m, z {z:.3f} m, phi {phi_d:.2f} deg, "
                         "theta {theta_d:.2f} deg, psi {psi_d_:.2f} deg".format(
                             phi_d=math.degrees(wrap_pi(o["phi"])), theta_d=math.degrees(wrap_pi(o["theta"])),
                             psi_d_=math.degrees(wrap_pi(o["psi"])), **o))
            volts = " ".join(f"{v + 0.0:.2f}" if round(v, 2) != 0 else "0.00" for v in (o[k] for k in VOLTAGES))
            lines.append(f"final nu: u {o['u']:.3f} m/s, v {o['v']:.3f} m/s, w {o['w']:.3f} m/s; "
                         f"V = {volts} V")
            if "depth_ref" in o:
                lines.append(f"depth {o['z']:.3f} m vs Z_d {o['depth_ref']:.3f} m; heading "
                             f"{math.degrees(wrap_pi(o['psi'])):.2f} deg vs psi_d "
                             f"{math.degrees(wrap_pi(o['heading_ref'])):.2f} deg")
        if "tether.paid_out" in o:
            lines.append(f"tether: {o['tether.paid_out']:.2f} m paid out, ends {o['tether.distance']:.2f} m "
                         f"apart, tension {o['tether.tension_top']:.1f} N at the surface, "
                         f"{o['tether.tension_rov']:.1f} N at the ROV")
        if self.rejected_inputs:
            lines.append(f"rejected {self.rejected_inputs} non-finite input value(s)")
        if self.rewinds:
            lines.append(f"rewound to a checkpoint {self.rewinds} time(s)")
        if self.telemetry:
            lines.append(f"telemetry: {self.telemetry}")
        return "\n".join(lines)


class Simulator:
    """The loop of the module docstring; collaborators are injectable for tests."""

    def __init__(self, config: RunConfig, session: FMUSession | None = None, gamepad=None,
                 pacer: Pacer | None = None, wall_clock=time.monotonic, log=None):
        self.config = config
        sc = self.scenario = config.scenario
        self.h = sc.step
        self.test_mode = sc.mode == "test"
        self.duration = config.duration if config.duration is not None else sc.duration
        self.log = log or (lambda msg: print(msg, file=sys.stderr))
        if session is None:
            from ..fmi.archive import read_model

            session = FMUSession(config.fmu, step_size=self.h,
                                 start_values=sc.fmu_start_values(read_model(config.fmu)),
                                 required=KAXAN_INTERFACE)
        self.session = session
        self.pacer = pacer or Pacer(self.h, config.speed)
        self.wall_clock = wall_clock
        self.gamepad = gamepad
        self.remote = config.remote
        self._pygame = None
        if self.remote is not None and self.gamepad is None and config.pad_script is None:
            self.gamepad = self.remote           # the window's pad and keyboard
        if not self.test_mode and config.use_input and self.gamepad is None:
            from ..controls.gamepad import GamepadInput

            self.gamepad = GamepadInput(config.mapping, keyboard=config.keyboard, log=self.log)
        if self.gamepad is not None and self.gamepad is not self.remote:
            import pygame

            self._pygame = pygame
        # operator / set-point state
        inputs = sc.inputs
        self.V_cmd = [float(inputs["V1_cmd"]), float(inputs["V2_cmd"]),
                      float(inputs["V3_cmd"]), float(inputs["V4_cmd"])]
        self.depth_ref = float(inputs["depth_ref"])
        self.heading_ref = float(inputs["heading_ref"])
        self.depth_hold = bool(inputs["depth_hold"])
        self.heading_hold = bool(inputs["heading_hold"])
        if self.gamepad is not None and self.gamepad.keyboard:
            self.V_cmd = [0.0, 0.0, 0.0, 0.0]   # the keyboard drives: nothing pressed yet
        self.camera_angle = CAMERA_ANGLE0
        self.camera_height = CAMERA_HEIGHT0
        self.camera_reset = False
        self.failsafe = False
        self.failsafe_reason = ""
        self.keyboard_takeover = False
        self.paused = False
        self.stop_reason: str | None = None
        self.next = ""
        self.notice = ""                   # a line for the window's HUD (rewind, ...)
        self.exercise = ExerciseRun(sc)
        self.max_depth_ref = self.exercise.env.touchdown_depth + SEABED_SETPOINT_MARGIN
        self._faults = sc.exercise.faults if sc.exercise is not None else []
        # the optional interface (fmus/KaxanROV.md "Contact", "Faults"): used when the FMU has it
        md = getattr(self.session, "model_description", None)
        names = {v.name for v in md.modelVariables} if md is not None else set()
        self.contact_outputs = CONTACT_OUTPUTS if all(n in names for n in CONTACT_OUTPUTS) else ()
        self.fault_inputs = all(n in names for n in FAULT_INPUTS)
        self.output_names = OUTPUTS + self.contact_outputs
        self.input_names = INPUT_NAMES + (FAULT_INPUTS if self.fault_inputs else ())
        self.injects = Injects(sc, self.fault_inputs)
        self.instructor = config.instructor
        self.marks: list = []              # (t, obstacle, x, y, z) of the touches, for the window
        self._touches_seen = 0
        self._session_events: list = []
        self._recent: list = []            # the last events (t, kind, text) for the HUD
        self._last_status = -1.0
        self.rejected = 0
        self._rejected_names: set[str] = set()
        self._last_reals = [0.0] * len(REAL_INPUTS)
        # fast path: value references resolved once, outputs as a list in output_names order
        # (OUTPUTS first, the contact outputs after them)
        self._set_inputs = self.session.setter(self.input_names)
        self.read_outputs = self.session.reader(self.output_names)
        self.guard = StateGuard(self.output_names)      # a diverging model stops the run (exit 1)
        self.out: list[float] = self.read_outputs()
        self.tether = TetherLink.find(self.session, log=self.say)   # None: no umbilical
        self.winch = 0.0                   # +1 paying out, -1 paying in
        self.telemetry = None
        if config.telemetry:
            from ..formats.telemetry import COLUMNS, TelemetryWriter

            assert COLUMNS[1:1 + len(OUTPUTS) + len(INPUT_NAMES)] == OUTPUTS + INPUT_NAMES
            self.telemetry = TelemetryWriter(config.telemetry, columns=COLUMNS + (
                self.tether.columns if self.tether is not None else ()))
        # checkpoints: (FMU state, operator set-points), oldest first
        self.checkpoints: list[tuple] = []
        self.rewinds = 0
        self._checkpointing = bool(config.checkpoint_every) and getattr(self.session, "can_save_state", False)
        self._next_checkpoint = 0.0
        self.sender = StreamSender(*config.stream) if config.stream else None
        rate = DEFAULT_STREAM_RATE if config.stream_rate is None else config.stream_rate
        self._stream_period = 1.0 / rate if rate else 0.0
        self._next_stream = 0.0
        if sc.source != "<defaults>":
            from ..training.report import start_event_text

            self._session_events.append(("start", start_event_text(sc)))

    # -- state helpers -------------------------------------------------------------------
    @property
    def t(self) -> float:
        return self.session.time

    @property
    def outputs(self) -> dict:
        """The last outputs by name (built on demand; the loop works on ``self.out``)."""
        return dict(zip(self.output_names, self.out))

    @property
    def exercise_faults(self) -> list:
        return self._faults

    @property
    def recent_events(self) -> list:
        """The last events (t, kind, text) of the run."""
        return self._recent

    @property
    def pad_connected(self) -> bool:
        return self.gamepad is not None and self.gamepad.connected

    @property
    def input_source(self) -> str:
        if self.test_mode:
            return "test"
        if self.failsafe:
            return "failsafe"
        if self.pad_connected:
            return "pad"
        if self.gamepad is not None and self.gamepad.keyboard:
            return "keyboard"
        return "scenario"

    def say(self, msg: str) -> None:
        if not self.config.quiet:
            self.log(msg)

    def enter_failsafe(self, why: str) -> None:
        """Operator voltages 0, depth hold at the current depth (thesis: Z_d >= 0)."""
        self.failsafe = True
        self.failsafe_reason = why
        self.V_cmd = [0.0, 0.0, 0.0, 0.0]
        self.depth_hold = True
        self.depth_ref = min(max(0.0, self.out[_Z]), self.max_depth_ref)
        self.log(f"FAILSAFE at t = {self.t:.2f} s: {why}; operator voltages 0 V, holding depth "
                 f"Z_d = {self.depth_ref:.2f} m" + (", heading hold on" if self.heading_hold else ""))

    def leave_failsafe(self, why: str) -> None:
        if self.failsafe and self.injects.pad_loss:
            self.say(f"failsafe stays: the instructor took the pad link away ({why})")
            return
        if self.failsafe:
            self.failsafe = False
            self.log(f"failsafe cleared at t = {self.t:.2f} s: {why}")

    def toggle_heading_hold(self) -> None:
        self.heading_hold = not self.heading_hold
        if self.heading_hold:
            self.heading_ref = wrap_pi(self.out[_PSI])   # thesis §3.6.4: psi_d := current heading
        self.say(f"heading hold {'ON, psi_d = ' + compass_text(self.heading_ref) + ' deg' if self.heading_hold else 'OFF'}")

    def start_paused(self) -> None:
        """Begin paused on the briefing (the window shows it); the first resume starts the clock."""
        self.paused = True
        self._briefing = True
        self._paused_at = self.wall_clock()

    def pause(self, on: bool, event: bool = True) -> None:
        """Stop or restart simulated time; ``event``: a pause/resume event in the telemetry
        (an instructor's freeze has its own)."""
        if on == self.paused or self.test_mode:
            return
        if not on and self.injects.frozen:
            self.notice, self._notice_until = "frozen by the instructor", self.wall_clock() + 3.0
            return
        self.paused = on
        if getattr(self, "_briefing", False):        # the start after the briefing: no event
            self._briefing = False
            self.pacer.resume()
            return
        if on:
            self._paused_at = self.wall_clock()
            if event:
                self._session_events.append(("pause", f"paused at t = {self.t:.2f} s"))
        else:
            if event:
                self._session_events.append(("resume", f"resumed after {self.wall_clock() - self._paused_at:.1f} s"))
            self.pacer.resume()
        self.say("paused" if on else "resumed")

    def reset_camera(self) -> None:
        self.camera_angle, self.camera_height = CAMERA_ANGLE0, CAMERA_HEIGHT0
        self.camera_reset = True

    # -- checkpoints ---------------------------------------------------------------------
    def _setpoints(self) -> tuple:
        """What goes back with the FMU state: the operator's set-points and the exercise judge
        (objectives reached, timers, score records), so a rewound exercise is judged as flown."""
        return (list(self.V_cmd), self.depth_ref, self.heading_ref, self.depth_hold,
                self.heading_hold, list(self._last_reals), self.exercise.snapshot())

    def checkpoint(self) -> None:
        """Save the FMU state and the set-points now (kept: the last MAX_CHECKPOINTS and t = 0)."""
        self.checkpoints.append((self.session.save_state(), self._setpoints()))
        if len(self.checkpoints) > MAX_CHECKPOINTS:
            state, _ = self.checkpoints.pop(1)
            self.session.free_state(state)
        self._schedule_checkpoint()

    def _schedule_checkpoint(self) -> None:
        every = self.config.checkpoint_every    # on the grid k * every, not drifting by steps
        self._next_checkpoint = (math.floor(self.t / every + 1e-9) + 1) * every

    def rewind(self) -> None:
        """Back to the newest checkpoint at least REWIND_MIN_AGE old (else the first one)."""
        if not self.checkpoints:
            self.say("rewind: no checkpoint (this FMU cannot save its state)"
                     if not self._checkpointing else "rewind: no checkpoint yet")
            return
        keep = max([i for i, (state, _) in enumerate(self.checkpoints)
                    if state.time <= self.t - REWIND_MIN_AGE + 1e-9] or [0])
        self._go_back(keep)

    def reset_to_start(self) -> None:
        """Back to the t = 0 checkpoint (the instructor's reset); CommandError without one."""
        if not self.checkpoints:
            raise CommandError("reset: no checkpoint to go back to (this FMU cannot save its state: "
                               "canGetAndSetFMUstate is false)" if not self._checkpointing else
                               "reset: no checkpoint yet")
        self._go_back(0)

    def _go_back(self, keep: int) -> None:
        now = self.t
        for state, _ in self.checkpoints[keep + 1:]:
            self.session.free_state(state)
        del self.checkpoints[keep + 1:]
        state, setpoints = self.checkpoints[keep]
        self.session.restore_state(state)
        V, self.depth_ref, self.heading_ref, self.depth_hold, self.heading_hold, last, judge = setpoints
        self.V_cmd, self._last_reals = list(V), list(last)
        self.exercise = judge.snapshot()         # a copy: the checkpoint can be returned to again
        self.out = self.read_outputs()
        if self.tether is not None:
            self.tether.restored()
        self._schedule_checkpoint()
        self.injects.rewound(self.t)
        self._touches_seen = self.exercise.contacts.count
        self.rewinds += 1
        # in the next telemetry row; kaxan report reads the target time from it
        self._session_events.append(("rewind", f"{REWIND_EVENT_PREFIX}{self.t:.9g} s from t = {now:.2f} s"))
        self.say(f"rewound from t = {now:.2f} s to the checkpoint at t = {self.t:.2f} s "
                 f"({len(self.checkpoints) - 1} earlier checkpoint(s) left)")

    # -- the instructor ------------------------------------------------------------------
    def inject(self, cmd, source: str = "console") -> str:
        """Carry out an instructor's command now (:mod:`.injects`); the event text, or CommandError."""
        return apply_inject(self, cmd, source)

    def note_inject(self, kind: str, text: str) -> None:
        """An inject's event: on the next telemetry row (the first step that runs with it)."""
        self._session_events.append((kind, text))
        self.say(f"t = {self.t:7.2f} s  {kind}: {text}")

    def contact_state(self) -> dict:
        """Altitude and contact now, from the FMU's contact outputs (else as the exercise computes them)."""
        s = self.outputs
        env = self.exercise.env
        alt = getattr(self, "_altitude", None)
        out = {"altitude": alt if alt is not None and math.isfinite(alt) else None, "fmu": bool(self.contact_outputs)}
        if self.contact_outputs:
            out.update(seabed=s["seabed_contact"] > 0.5, structure=s["structure_contact"] > 0.5,
                       seabed_force=s["seabed_force"], structure_force=s["structure_force"],
                       clearance=s["structure_clearance"] if s["structure_clearance"] < 1e5 else None)
        else:
            out.update(seabed=alt is not None and alt <= 0.0, structure=False,
                       seabed_force=None, structure_force=None, clearance=None)
            gaps = [g for name, g in env.gaps(s)[1:]]
            if gaps:
                out["clearance"] = min(gaps)
                out["structure"] = out["clearance"] <= 0.0
        return out

    def _mark_touches(self) -> None:
        """New touches of the judge's contact tracker become marks: where the ROV touched."""
        tracker = self.exercise.contacts
        if tracker.count < self._touches_seen:          # a rewound judge
            self._touches_seen = tracker.count
        if tracker.count == self._touches_seen:
            return
        self._touches_seen = tracker.count
        s = self.outputs
        env = self.exercise.env
        for name in sorted(tracker.touching):
            if any(m[1] == name and self.t - m[0] < 0.5 for m in self.marks):
                continue
            if name == "seabed":
                point = (s["x"], s["y"], env.seabed_depth)
            else:
                lx, ly = env.legs[env.nearest_leg(s) - 1]
                d = math.hypot(s["x"] - lx, s["y"] - ly) or 1.0
                r = env.leg_radius
                point = (lx + (s["x"] - lx) * r / d, ly + (s["y"] - ly) * r / d, s["z"])
            self.marks.append((self.t, name, *point))
        del self.marks[:-MAX_MARKS]

    # -- loop parts ----------------------------------------------------------------------
    def _process_events(self) -> None:
        if self.instructor is not None:
            self.instructor.poll(self)
        if self.remote is not None:
            for action in self.remote.poll():
                if self.gamepad is self.remote or action not in ("pad_added", "pad_removed"):
                    self._act(action)
        if self._pygame is None:
            return
        if self.config.pad_script is not None:
            self.config.pad_script.due(self.t)
        for event in self._pygame.event.get():
            for action in self.gamepad.handle(event):
                self._act(action)

    def _act(self, action: str) -> None:
        if action == "quit" or (action == "menu" and self.remote is None):
            # without a window there is no menu: the pad's Start button stops the run
            self.stop_reason = self.stop_reason or "stopped by the operator"
        elif action == "window_closed":
            self.stop_reason = self.stop_reason or "window closed"
        elif action in ("restart", "menu_list"):
            self.next = action
            self.stop_reason = self.stop_reason or ("restart requested" if action == "restart"
                                                    else "back to the exercise list")
        elif action == "pause":
            self.pause(True)
        elif action == "unpause":
            self.pause(False)            # not while the instructor has frozen the run
        elif action == "rewind" and not self.test_mode:
            self.rewind()
        elif action == "input_lost":
            if not self.test_mode and not self.failsafe:
                self.enter_failsafe("no input from the application window")
        elif action == "input_back":
            if self.failsafe and self.failsafe_reason.startswith("no input"):
                self.leave_failsafe("the window's input is back")
        elif action == "pad_removed":
            if not self.test_mode:
                self.enter_failsafe("gamepad disconnected")
            else:
                self.log("gamepad disconnected (test mode: commands unaffected)")
        elif action == "pad_added":
            self.leave_failsafe(f"gamepad {self.gamepad.pad_name} connected")
        elif action == "resume":
            if self.failsafe and self.gamepad is not None and self.gamepad.keyboard:
                self.leave_failsafe("keyboard takes over")
        elif action == "reset_camera":
            self.reset_camera()
        elif action == "toggle_heading_hold" and not self.test_mode:
            self.toggle_heading_hold()

    def _operator(self) -> None:
        """Normal mode: turn the operator's command into voltages and set-points (App. C.2)."""
        source = self.input_source
        self.winch = 0.0
        if source == "failsafe":
            self.V_cmd = [0.0, 0.0, 0.0, 0.0]
            return
        if source not in ("pad", "keyboard"):
            return  # scenario commands stay as they are
        cmd = self.gamepad.command()
        winch = getattr(cmd, "winch", 0.0)
        self.winch = max(-1.0, min(1.0, winch)) if math.isfinite(winch) else 0.0
        values = (cmd.surge, cmd.sway, cmd.depth_rate, cmd.orbit_rate, cmd.height_rate)
        if not all(math.isfinite(v) for v in values):
            self._reject("operator command", values)
            return
        if self.heading_hold:
            # lateral stick turns psi_d (module docstring); thruster 3 belongs to the PID
            rate = math.radians(YAW_RATE) * max(-1.0, min(1.0, cmd.sway / VOLT_MAX))
            self.heading_ref = wrap_pi(self.heading_ref + rate * self.h)
            self.V_cmd = [cmd.surge, cmd.surge, 0.0, 0.0]
        else:
            self.V_cmd = [cmd.surge, cmd.surge, cmd.sway, 0.0]
        # Z_d between the surface (thesis: Z_d >= 0) and just below touch-down on the seabed
        self.depth_ref = min(max(0.0, self.depth_ref + cmd.depth_rate * self.h), self.max_depth_ref)
        self.camera_angle = (self.camera_angle + cmd.orbit_rate * self.h) % 360.0
        self.camera_height += cmd.height_rate * self.h

    def _reject(self, name: str, value) -> None:
        self.rejected += 1
        if name not in self._rejected_names:
            self._rejected_names.add(name)
            self.log(f"rejected non-finite {name} = {value} at t = {self.t:.3f} s "
                     "(previous value kept; further rejections counted silently)")

    def input_values(self) -> list:
        """The FMU inputs for the next step in :attr:`input_names` order (:data:`INPUT_NAMES`,
        then with an FMU that has them the fault inputs), every Real finite (a non-finite one is
        replaced by its last good value and counted)."""
        t = self.t
        speed, alpha, beta = self.injects.current_at(t, self.h)
        V = self.V_cmd
        if self.fault_inputs:
            faults = self.injects.fault_values(t, self._faults)
        else:
            faults = None
            if self._faults or self.injects.count:
                dead = self.injects.dead(t, self._faults)
                if dead:            # an FMU without fault inputs: a failed thruster gets 0 V
                    V = list(V)
                    for k in dead:
                        V[k - 1] = 0.0
        reals = [V[0], V[1], V[2], V[3], self.depth_ref, self.heading_ref, speed, alpha, beta]
        try:
            ok = all(map(_isfinite, reals))           # the one finiteness check per step
        except TypeError:
            ok = False
        if not ok:
            reals = self._repair(reals)
        self._last_reals = reals
        values = reals + [bool(self.depth_hold), bool(self.heading_hold)]
        return values + faults if faults is not None else values

    def _repair(self, reals: list) -> list:
        fixed = []
        for name, v, last in zip(REAL_INPUTS, reals, self._last_reals):
            try:
                good = _isfinite(float(v))
            except (TypeError, ValueError):
                good = False
            if not good:
                self._reject(name, v)
                v = last
            fixed.append(v)
        return fixed

    def fmu_inputs(self) -> dict:
        """:meth:`input_values` by name (for inspection; the loop uses the list)."""
        return dict(zip(self.input_names, self.input_values()))

    def _update(self) -> None:
        if self.injects.schedule:
            for cmd in self.injects.due(self.t):          # the scenario's [[inject]] schedule
                try:
                    self.inject(cmd, "schedule")
                except CommandError as exc:
                    self.log(f"scheduled inject at t = {self.t:.2f} s not done: {exc}")
        if not self.test_mode:
            self._operator()
        values = self.input_values()
        self._set_inputs(values)
        if self.tether is not None:
            self.tether.before_step(self.winch, self.h, self._last_reals[6:9])   # current_*
        self.session.step(self.h)
        out = self.out = self.read_outputs()
        if self.tether is not None:
            self.tether.after_step()
        problem = self.guard.check(out)           # also NaN and infinity
        if problem:
            said = getattr(self.session, "last_error", lambda: "")()
            self.stop_reason = (f"FMU produced a diverging state at t = {self.t:.3f} s: {problem}"
                                " (the model blew up: check its parameters)"
                                + (f"; the FMU says: {said}" if said else ""))
            self._record(values, [])
            return
        self._record(values, self._judge(values))

    def sample(self, values: list) -> dict:
        """The state the exercise is judged on: outputs, FMU inputs, status (as in the telemetry)."""
        s = dict(zip(self.output_names, self.out))
        s.update(zip(INPUT_NAMES, values))
        s["t"] = self.t
        s["failsafe"] = int(self.failsafe)
        s["pad_connected"] = int(self.pad_connected)
        return s

    def _judge(self, values: list) -> list:
        """Feed the exercise this step's sample; returns its events (plus pending session events)."""
        s = self._sample = self.sample(values)
        self._altitude = self.exercise.env.altitude(s)
        events = self._session_events
        if any(k == "inject" and x.startswith("teleport to ") for k, x in events):
            self.exercise.jump()        # (again: kaxan report does it on this row too)
        events = events + self.exercise.update(s)
        self._session_events = []
        self._mark_touches()
        if events:
            for kind, text in events:
                if kind not in ("start",):
                    self._recent.append((self.t, kind, text))
                    if kind in ("objective", "pass", "fail", "gate", "touchdown", "contact", "fault", "look"):
                        self.say(f"t = {self.t:7.2f} s  {kind}: {text}")
            del self._recent[:-6]
        if self.exercise.finished and self.stop_reason is None:
            self.stop_reason = f"exercise {self.exercise.state}: {self.exercise.reason}"
        return events

    def _record(self, values: list, events: list) -> None:
        """One telemetry row in kaxan.runner.formats.telemetry.COLUMNS order: time, outputs,
        inputs, status, altitude, events."""
        if self.telemetry is None:
            return
        n_in = len(INPUT_NAMES)
        row = [self.t]
        row += self.out[:len(OUTPUTS)]
        row += values[:n_in]
        row[-2:] = (int(values[n_in - 2]), int(values[n_in - 1]))     # booleans as 0/1
        row += (int(self.pad_connected), int(self.failsafe), self.camera_angle,
                self.camera_height, self.wall_clock())
        if self.contact_outputs:
            row += self.out[len(OUTPUTS) + 1:]           # CONTACT_COLUMNS: the outputs after altitude
        else:
            row += [_NAN] * len(CONTACT_COLUMNS)
        faults = values[n_in:] if self.fault_inputs else self.injects.fault_values(self.t, self._faults)
        row += faults[:6]
        row += [int(b) for b in faults[6:]]
        row += (getattr(self, "_altitude", math.nan), format_events(events))
        if self.tether is not None:
            row += self.tether.row()
        self.telemetry.write_row(row)

    def flags(self) -> int:
        f = 0
        f |= FLAG_DEPTH_HOLD if self.depth_hold else 0
        f |= FLAG_HEADING_HOLD if self.heading_hold else 0
        f |= FLAG_CAMERA_RESET if self.camera_reset else 0
        f |= FLAG_PAD_CONNECTED if self.pad_connected else 0
        f |= FLAG_FAILSAFE if self.failsafe else 0
        f |= FLAG_TEST_MODE if self.test_mode else 0
        return f

    def _keep_alive(self) -> None:
        """While paused: the same state at 10 Hz, so the viewer's link stays up, and the status."""
        now = self.wall_clock()
        if self.instructor is not None:
            self.instructor.publish(self)
        if self.sender is not None and now - getattr(self, "_last_alive", -1.0) >= 0.1:
            self._last_alive = now
            self.sender.send(self.message())
        if self.remote is not None and now - self._last_status >= STATUS_PERIOD:
            self._last_status = now
            self.remote.send(self.status())

    def message(self) -> StateMessage:
        o = self.out       # OUTPUTS order: eta, nu, ..., voltages
        return StateMessage(t=self.t, eta=tuple(o[0:6]), nu=tuple(o[6:12]),
                            voltages=tuple(o[_V0:_V0 + 4]),
                            depth_ref=self.depth_ref, heading_ref=self.heading_ref,
                            camera_angle=self.camera_angle, camera_height=self.camera_height,
                            wall_time=self.wall_clock(), flags=self.flags(),
                            tether=self.tether.message(self.t) if self.tether is not None else None)

    def _draw(self) -> None:
        period, due = self._stream_period, self._next_stream
        # due, or simulated time went back (a rewind): send, and keep to the grid t = k*period
        # unless the steps are longer than the period (then every step)
        if self.sender is not None and (self.t + 1e-9 >= due or self.t + period < due - 1e-9):
            self.sender.send(self.message())
            self.camera_reset = False
            following = due + period
            self._next_stream = (following if self.t < following <= self.t + period + 1e-9
                                 else self.t + period)
        if self.remote is not None:
            now = self.wall_clock()
            if now - self._last_status >= STATUS_PERIOD:
                self._last_status = now
                self.remote.send(self.status())
        if self.instructor is not None:
            self.instructor.publish(self)

    def status(self) -> dict:
        """The exercise status for the window's HUD (formats/control.py ``status``)."""
        s = getattr(self, "_sample", None)
        speed, alpha, beta = self._last_reals[6:9]          # the current the FMU got last
        ex = self.exercise.status(s)
        if self.scenario.exercise is not None and not self.exercise.finished:
            from ..training.scoring import score

            if self.wall_clock() - getattr(self, "_score_at", -10.0) >= 2.0:
                self._score_at = self.wall_clock()
                values = self.exercise.metric_values()
                est = score(self.scenario.exercise, values, True)
                self._score_estimate = (est.total, est.max_points)
            ex["score_estimate"] = getattr(self, "_score_estimate", None)
        return {"type": "status", "t": self.t, "name": self.scenario.name,
                "state": "paused" if self.paused else ("running" if not self.exercise.finished
                                                       else self.exercise.state),
                "input": self.input_source, "pad": self.gamepad.pad_name if self.pad_connected else "",
                "failsafe": self.failsafe, "failsafe_reason": self.failsafe_reason,
                "heading_hold": self.heading_hold, "yaw_rate": YAW_RATE,
                "altitude": getattr(self, "_altitude", None), "seabed": self.exercise.env.seabed_depth,
                "current": {"speed": speed, "text": describe_current(speed, alpha, beta),
                            "towards": compass_deg(math.atan2(math.sin(beta), math.cos(alpha) * math.cos(beta)))},
                "exercise": ex if self.scenario.exercise is not None else None,
                "events": [list(e) for e in self._recent],
                "message": self.notice if self.wall_clock() < getattr(self, "_notice_until", 0.0) else "",
                "thruster_failed": [f.thruster for f in self._faults if self.t >= f.t - 1e-9
                                    and f.efficiency == 0.0 and not (f.stuck or f.reversed)],
                # the briefed faults by thruster (the instructor's injects are not the trainee's to see)
                "thruster_faults": {str(f.thruster): _fault_label(f) for f in self._faults if self.t >= f.t - 1e-9},
                "contact": self.contact_state(), "marks": [list(m) for m in self.marks],
                "fog": self.injects.fog,
                "sensor_bias": {"depth": self.injects.depth_bias, "heading": self.injects.heading_bias}}

    # -- run ------------------------------------------------------------------------------
    def _install_signals(self):
        def handler(signum, frame):
            self.stop_reason = "interrupted (Ctrl-C)" if signum == signal.SIGINT else "terminated (SIGTERM)"
        try:
            return {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
        except ValueError:  # not the main thread
            return {}

    def run(self, max_steps: int | None = None) -> RunResult:
        """Run until the duration, a stop request, an FMU failure or max_steps."""
        previous = self._install_signals()
        n_end = None
        if self.duration is not None:
            n_end = int(round(self.duration / self.h))
        steps = 0
        ok = True
        try:
            self.say(f"{'test' if self.test_mode else 'normal'} mode, step {self.h * 1e3:g} ms, "
                     f"speed {self.config.speed:g}" + (f", {self.duration:g} s" if self.duration else
                                                       ", until stopped")
                     + f", input: {self.input_source}")
            self._process_events()
            values = self.input_values()
            # the t = 0 row's outputs follow the inputs it records, not the FMU's own start
            # values (a system file's depth_ref = 5 m showed V4 = 5 V for a 0.5 m set-point)
            self._set_inputs(values)
            self.out = self.read_outputs()
            self._record(values, self._judge(values))    # the initial state, t = 0
            if self._checkpointing:
                self.checkpoint()                # t = 0 (judged): the first place to rewind to
            self._draw()
            self.pacer.restart()
            while self.stop_reason is None:
                # the duration is simulated time (a rewind takes it back), not a count of steps
                if (n_end is not None and self.t >= (n_end - 0.5) * self.h) or \
                        (max_steps is not None and steps >= max_steps):
                    self.stop_reason = "duration reached"
                    break
                self._process_events()
                if self.stop_reason is not None:
                    break
                if self.paused:                  # simulated time stands still
                    self._keep_alive()
                    self.pacer.sleep(0.01)
                    continue
                try:
                    self._update()
                except FMUStepError as exc:
                    self.stop_reason = f"FMU step failed: {exc}"
                    ok = False
                    break
                steps += 1
                if self._checkpointing and self.t >= self._next_checkpoint - 1e-9:
                    self.checkpoint()
                self._draw()
                self.pacer.wait()
            if self.stop_reason and self.stop_reason.startswith("FMU produced"):
                ok = False
        finally:
            for s, h in previous.items():
                signal.signal(s, h)
            if self.telemetry is not None:
                self.telemetry.close()
        outputs = self.outputs
        outputs.update(depth_ref=self.depth_ref, heading_ref=self.heading_ref)
        if self.tether is not None:
            outputs.update(self.tether.final())
        return RunResult(reason=self.stop_reason, ok=ok, time=self.t, steps=steps,
                         pacing=self.pacer.stats(), outputs=outputs, rejected_inputs=self.rejected,
                         telemetry=str(self.config.telemetry) if self.config.telemetry else None,
                         stream_sent=self.sender.sent if self.sender else 0,
                         exercise_state=self.exercise.state, next=self.next, rewinds=self.rewinds)

    def close(self) -> None:
        for state, _ in self.checkpoints:
            self.session.free_state(state)
        self.checkpoints.clear()
        if self.sender is not None:
            self.sender.close()
        if self.telemetry is not None:
            self.telemetry.close()
        self.session.close()


def _fault_label(fault) -> str:
    """A briefed exercise fault as the HUD's thruster bar says it."""
    if fault.reversed:
        return "REVERSED"
    if fault.stuck:
        return "STUCK"
    return "FAILED" if fault.efficiency == 0.0 else f"WEAK {fault.efficiency * 100:.0f}%"
