"""The trainee's simulator loop, paced in real time: a few parts, each one concern.

Usage::

    sim = Simulator(RunConfig(fmu="fmus/KaxanROV.fmu", scenario=default_scenario("test")))
    result = sim.run()            # RunResult: stop reason, pacing stats, final outputs

One step of the loop, part by part::

    operator input  -- the pad, the keyboard, the window (.remote) or a scripted pad -> .operator.Operator:
                       voltages, Z_d, psi_d, holds, camera, winch, failsafe (thesis App. C.2)
    controller      -- .control.ControllerStage: the vehicle's built-in holds, a controller FMU
                       (kaxan.runner.fmi.controller) or the failsafe decide the thrusters
    plant           -- .plant.Plant: the vehicle's inputs (the instructor's current and faults,
                       .injects), one fmi2DoStep (a system: every FMU), its outputs, the state guard
    judge           -- .judge.Judge: the exercise on the new sample, the session's events, marks
    recorder        -- .recorder.Recorder: the telemetry row
    stream          -- the viewer's state datagram (formats/stream.py), the window's status (10 Hz),
                       the instructor's consoles (.instructor)

:class:`Simulator` owns the parts and what spans them: the modes, pause, checkpoints and rewind.
Unpaced, with nothing outside the loop to act between two steps, it flies :data:`BLOCK_STEPS`
steps at a time, the same steps as one by one (:meth:`Simulator._fly_block`).

Modes (thesis §3.6.5): *test* holds the scenario's commands (default Z_d = 5 m,
psi_d = 0, V1 = V2 = 2.5 V at 100 Hz) for ``duration``; *normal* runs until stopped (or
the exercise ends) and takes commands from the pad, the keyboard or, with no input device
at all, from the scenario (thesis: 2.5 V on thrusters 1-3).  Depth hold is on in both
modes; heading hold is on by default (§3.6.4) and toggled by button 1, psi_d becoming the
current heading at switch-on.  With heading hold on the lateral stick / A-D turn psi_d at
:data:`kaxan.runner.controls.keymap.YAW_RATE` deg/s; with it off they are V3 (App. C.2).
Unplugging the driving pad is a *failsafe*: operator voltages 0 and depth hold at the depth
of that instant, until a pad is plugged in again (or Enter is pressed to drive with
the keyboard).  A controller FMU that fails is a failsafe too (.control).  *Pause* stops
simulated time; on resume the pacer re-anchors its deadlines, so there is no burst of
catch-up steps.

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

from ..common.angles import compass_deg, wrap_pi
from ..controls.keymap import YAW_RATE
from ..fmi.controller import ControllerFault
from ..fmi.session import KAXAN_INTERFACE, OUTPUTS, VOLTAGES, FMUSession, FMUStepError
from .realtime import Pacer, PacingStats
from ..formats.instructor import CommandError
from ..formats.scenario import Scenario
from .injects import Injects, apply as apply_inject
from ..training.exercise import REWIND_EVENT_PREFIX, describe_current
from ..formats.stream import (FLAG_CAMERA_RESET, FLAG_DEPTH_HOLD, FLAG_FAILSAFE,
                           FLAG_HEADING_HOLD, FLAG_PAD_CONNECTED, FLAG_TEST_MODE,
                           StateMessage, StreamSender)
from .control import ControllerStage
from .judge import Judge
from .operator import CAMERA_ANGLE0, CAMERA_HEIGHT0, Operator  # noqa: F401 (re-exported)
from .plant import FAULT_INPUTS, INPUT_NAMES, Plant  # noqa: F401 (re-exported)
from .recorder import Recorder
from ..training.sensors import SensorSuite

CHECKPOINT_EVERY = 10.0  # s of simulated time between checkpoints
MAX_CHECKPOINTS = 30    # kept (5 min at 10 s); the oldest is dropped, t = 0 is kept
REWIND_MIN_AGE = 2.0    # s: a rewind goes to a checkpoint at least this old
_V0 = OUTPUTS.index(VOLTAGES[0])
_Z = OUTPUTS.index("z")
_PSI = OUTPUTS.index("psi")
_N_INPUTS = len(INPUT_NAMES)
_CURRENT = INPUT_NAMES.index("current_speed")       # ... _alpha, _beta after it
_HEADING_HOLD = INPUT_NAMES.index("heading_hold")
#: Z_d may go this far below the touch-down depth, so that a landing touches down [m]
SEABED_SETPOINT_MARGIN = 0.05
STATUS_PERIOD = 0.1      # s of wall time between exercise status messages to the window
# the viewer draws at the display rate, interpolating 60 ms behind the newest state
# (viewer/live.py): 50 states a second give it three in that window; more is CPU for nothing
DEFAULT_STREAM_RATE = 50.0    # Hz (a slower step rate: every step)
#: `kaxan run`'s cap of the stream per second of wall time: at --speed 0 the simulated 50 Hz are
#: thousands of datagrams a second, which no window draws (it shows 60 frames a second, three
#: states behind); in real time the cap is never reached
DEFAULT_STREAM_WALL_RATE = 200.0   # Hz
#: an unpaced run (--speed 0) in which nothing outside the loop can act between two steps (no
#: pad, keyboard, window or controller FMU; no tether; an instructor's console is heard between
#: blocks) flies this many steps at a time: the FMU steps them, the guard checks them at once,
#: then each is judged, recorded and streamed in order, as one by one (Simulator._fly_block)
BLOCK_STEPS = 64


@dataclass
class RunConfig:
    fmu: str | Path
    scenario: Scenario
    speed: float = 1.0                    # 1 = real time, 0 = as fast as possible
    duration: float | None = None         # overrides scenario.duration
    telemetry: str | Path | None = None
    stream: tuple[str, int] | None = None
    stream_rate: float | None = None      # Hz; None: DEFAULT_STREAM_RATE; 0: every step
    stream_wall_rate: float | None = None  # at most this many states a second of wall time (None: no cap)
    use_input: bool = True                # normal mode: read pads/keyboard
    keyboard: bool = False                # keyboard fallback (needs a focused window)
    mapping: object = None                # gamepad.Mapping
    pad_script: object = None             # gamepad.PadScript: timed pad events to replay
    remote: object = None                 # remote.RemoteInput: the application window's input
    instructor: object = None             # instructor.InstructorPort: the instructor's consoles
    window: object = None                 # window.WindowSupervisor: restarts a window that died
    checkpoint_file: str | Path | None = None   # crash-safe checkpoints on disk (.recovery), this path
    resume: dict | None = None            # a checkpoint (recovery.load_checkpoint) to go on from
    quiet: bool = False
    checkpoint_every: float | None = CHECKPOINT_EVERY   # None: no checkpoints, no rewind
    block_steps: int = BLOCK_STEPS        # an unpaced run's steps at a time (1: one by one; Simulator.run)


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
    controller: str = ""                  # what drove the thrusters at the end (ControllerStage.label)

    def interruption(self) -> KeyboardInterrupt | None:
        """The Ctrl-C (KeyboardInterrupt) or SIGTERM (errors.Terminated) that stopped the run,
        None if none did: what a caller raises once it has kept what the run made, so the
        command still ends 130 / 143 (the run's own handler took the signal)."""
        from ..common.errors import Terminated

        if self.reason.startswith("interrupted"):
            return KeyboardInterrupt()
        if self.reason.startswith("terminated"):
            return Terminated()
        return None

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
        if self.controller and self.controller != "built-in holds":
            lines.append(f"thrusters driven by: {self.controller}")
        if self.rejected_inputs:
            lines.append(f"rejected {self.rejected_inputs} non-finite input value(s)")
        if self.rewinds:
            lines.append(f"rewound to a checkpoint {self.rewinds} time(s)")
        if self.telemetry:
            lines.append(f"telemetry: {self.telemetry}")
        return "\n".join(lines)


def _operator_field(name: str):
    """A Simulator attribute that is the operator's (the loop's parts own their state)."""
    return property(lambda self: getattr(self.operator, name),
                    lambda self, value: setattr(self.operator, name, value))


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
        # -- operator input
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
        self.judge = Judge(sc, say=self.say)
        self.max_depth_ref = self.judge.env.touchdown_depth + SEABED_SETPOINT_MARGIN
        self.operator = Operator(sc.inputs, self.max_depth_ref,
                                 keyboard=self.gamepad is not None and self.gamepad.keyboard,
                                 log=self.log, say=self.say)
        # -- controller and plant
        self.stage = ControllerStage(session)
        self.plant = Plant(session, log=self.log)
        self.injects = Injects(sc, self.plant.fault_inputs)
        self.sensors = SensorSuite.for_run(sc, self.plant, self.h)   # the pilot's instruments (None: off)
        if self.sensors is not None and getattr(self.stage.controlled, "read_sensors", False):
            self.stage.controlled.sensors = self.sensors            # the controller flies on them
            self.sensors.track_held = True
        self._faults = sc.exercise.faults if sc.exercise is not None else []
        self.instructor = config.instructor
        # -- session state
        self.paused = False
        self.stop_reason: str | None = None
        self.next = ""
        self.notice = ""                   # a line for the window's HUD (rewind, ...)
        self._last_status = -1.0
        self._sample_keys = None           # sample(): the judge's names (the plant's outputs may change)
        self.window_failed = False         # the window kept dying: the run ended without one
        # -- recorder and stream
        self.recorder = None
        resume = config.resume
        if resume is not None:              # before the recorder cuts the telemetry back
            from .recovery import restore_fmu

            restore_fmu(session, resume)
        if config.telemetry:
            tether = self.plant.tether
            self.recorder = Recorder(config.telemetry, (tether.columns if tether is not None else ())
                                     + (self.sensors.columns if self.sensors is not None else ()),
                                     append=(resume["telemetry"]["bytes"], resume["telemetry"]["rows"])
                                     if resume else None)
        self.steps = 0                           # steps flown (a resumed attempt: since its start)
        self._disk = None                        # where the crash-safe checkpoints go
        if config.checkpoint_file and self.recorder is not None:
            from .recovery import can_checkpoint, file_sha256

            if can_checkpoint(session) and Path(sc.source).is_file():
                self._disk = Path(config.checkpoint_file)
                self.fmu_sha256 = file_sha256(config.fmu)
            else:
                self.say("crash-safe checkpoints: off (only a run of one FMU that serializes its "
                         "state, from a scenario file, is checkpointed on disk; rewind still works)")
        self._next_disk = 0.0
        self.checkpoints: list[tuple] = []       # (FMU state, set-points), oldest first
        self.rewinds = 0
        self._checkpointing = bool(config.checkpoint_every) and getattr(self.session, "can_save_state", False)
        self._next_checkpoint = 0.0
        self.sender = StreamSender(*config.stream) if config.stream else None
        rate = DEFAULT_STREAM_RATE if config.stream_rate is None else config.stream_rate
        self._stream_period = 1.0 / rate if rate else 0.0
        self._wall_gap = 1.0 / config.stream_wall_rate if config.stream_wall_rate else 0.0
        self._last_sent = -math.inf
        self._next_stream = 0.0
        self._block = None                       # _fly_block's outputs array and its reader
        if resume is not None:
            from .recovery import restore

            restore(self, resume)
            self.notice, self._notice_until = "resumed after an interruption", self.wall_clock() + 10.0
            self.judge.note("recover", f"resumed from the checkpoint at t = {self.t:.2f} s after an "
                                       "interruption (kaxan run --resume)"
                            + (f"; the {resume['redone']} row(s) after it are flown again"
                               if resume.get("redone") else ""))
        elif sc.source != "<defaults>":
            from ..training.report import start_event_text

            self.judge.note("start", start_event_text(sc))
        if self.stage.kind == "controller":
            self.judge.note("controller", f"{self.stage.label} drives "
                                          f"{', '.join(self.stage.controlled.spec.writes)}")

    # -- the parts' state, by the names the loop has always had ---------------------------
    V_cmd = _operator_field("V_cmd")
    depth_ref = _operator_field("depth_ref")
    heading_ref = _operator_field("heading_ref")
    depth_hold = _operator_field("depth_hold")
    heading_hold = _operator_field("heading_hold")
    camera_angle = _operator_field("camera_angle")
    camera_height = _operator_field("camera_height")
    camera_reset = _operator_field("camera_reset")
    winch = _operator_field("winch")
    failsafe = _operator_field("failsafe")
    failsafe_reason = _operator_field("failsafe_reason")

    @property
    def t(self) -> float:
        return self.session.time

    @property
    def out(self) -> list:
        return self.plant.out

    @out.setter
    def out(self, values) -> None:
        self.plant.out = values

    @property
    def read_outputs(self):
        return self.plant.read

    @property
    def output_names(self):
        return self.plant.output_names

    @property
    def input_names(self):
        return self.plant.input_names

    @property
    def contact_outputs(self):
        return self.plant.contact_outputs

    @property
    def fault_inputs(self) -> bool:
        return self.plant.fault_inputs

    @property
    def tether(self):
        return self.plant.tether

    @property
    def guard(self):
        return self.plant.guard

    @property
    def rejected(self) -> int:
        return self.plant.rejected

    @property
    def exercise(self):
        return self.judge.run

    @property
    def marks(self) -> list:
        return self.judge.marks

    @property
    def telemetry(self):
        return self.recorder.writer if self.recorder is not None else None

    @property
    def _session_events(self) -> list:
        return self.judge.pending

    @property
    def outputs(self) -> dict:
        """The last outputs by name (built on demand; the loop works on ``self.out``)."""
        return dict(zip(self.plant.output_names, self.plant.out))

    @property
    def exercise_faults(self) -> list:
        return self._faults

    @property
    def recent_events(self) -> list:
        """The last events (t, kind, text) of the run."""
        return self.judge.recent

    @property
    def pad_connected(self) -> bool:
        return self.gamepad is not None and self.gamepad.connected

    @property
    def input_source(self) -> str:
        if self.test_mode:
            return "test"
        if self.operator.failsafe:
            return "failsafe"
        if self.pad_connected:
            return "pad"
        if self.gamepad is not None and self.gamepad.keyboard:
            return "keyboard"
        return "scenario"

    def say(self, msg: str) -> None:
        if not self.config.quiet:
            self.log(msg)

    # -- operator actions that span the parts ---------------------------------------------
    def enter_failsafe(self, why: str) -> None:
        """Operator voltages 0, depth hold at the current depth (thesis: Z_d >= 0)."""
        self.operator.enter_failsafe(why, self.plant.out[_Z], self.t)

    def leave_failsafe(self, why: str) -> None:
        if self.operator.failsafe and self.injects.pad_loss:
            self.say(f"failsafe stays: the instructor took the pad link away ({why})")
            return
        if self.stage.take_over():
            self.judge.note("controller", f"the trainee took over at t = {self.t:.2f} s "
                                          "(the vehicle's own holds)")
        self.operator.leave_failsafe(why, self.t)

    def toggle_heading_hold(self) -> None:
        self.operator.toggle_heading_hold(self.plant.out[_PSI])

    def reset_camera(self) -> None:
        self.operator.reset_camera()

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
                self.judge.note("pause", f"paused at t = {self.t:.2f} s")
        else:
            if event:
                self.judge.note("resume", f"resumed after {self.wall_clock() - self._paused_at:.1f} s")
            self.pacer.resume()
        self.say("paused" if on else "resumed")

    # -- checkpoints ---------------------------------------------------------------------
    def _setpoints(self) -> tuple:
        """What goes back with the FMU state: the operator's set-points and the exercise judge
        (objectives reached, timers, score records), so a rewound exercise is judged as flown."""
        return (self.operator.snapshot(), list(self.plant.last_reals), self.judge.run.snapshot())

    def checkpoint(self) -> None:
        """Save the FMU state and the set-points now (kept: the last MAX_CHECKPOINTS and t = 0)."""
        self.checkpoints.append((self.session.save_state(), self._setpoints()))
        if len(self.checkpoints) > MAX_CHECKPOINTS:
            state, _ = self.checkpoints.pop(1)
            self.session.free_state(state)
        self._schedule_checkpoint()

    def _schedule_checkpoint(self) -> None:
        every = self.config.checkpoint_every    # on the grid k * every, not drifting by steps
        if every:
            self._next_checkpoint = (math.floor(self.t / every + 1e-9) + 1) * every
        if self._disk is not None:
            from .recovery import DISK_CHECKPOINT_EVERY as every
            self._next_disk = (math.floor(self.t / every + 1e-9) + 1) * every

    def write_checkpoint(self) -> None:
        """A crash-safe checkpoint on disk now (:mod:`.recovery`); scheduled every few seconds."""
        from .recovery import write_checkpoint

        write_checkpoint(self, self._disk)
        self._schedule_checkpoint()

    def _attempt_over(self) -> bool:
        """The attempt ended (passed, failed, the duration, the trainee quit or restarted); not
        an interruption (Ctrl-C, SIGTERM, the window lost for good), which can be resumed."""
        reason = self.stop_reason or ""
        return not (reason.startswith(("interrupted", "terminated")) or self.window_failed)

    def replay_pad(self, pad, count: int) -> None:
        """The scripted pad as it was after its first ``count`` events (a resumed attempt): the
        events go through the pad reader, what its buttons did is the checkpoint's already."""
        pad.replay(count)
        if self._pygame is not None:
            for event in self._pygame.event.get():
                self.gamepad.handle(event)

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
        state, (operator, last_reals, judge) = self.checkpoints[keep]
        self.session.restore_state(state)
        self.operator.restore(operator)
        self.plant.last_reals = last_reals
        self.judge.rewound(judge)         # a copy: the checkpoint can be returned to again
        self.plant.refresh(restored=True)
        self._schedule_checkpoint()
        self.injects.rewound(self.t)
        self.rewinds += 1
        # in the next telemetry row; kaxan report reads the target time from it
        self.judge.note("rewind", f"{REWIND_EVENT_PREFIX}{self.t:.9g} s from t = {now:.2f} s")
        self.say(f"rewound from t = {now:.2f} s to the checkpoint at t = {self.t:.2f} s "
                 f"({len(self.checkpoints) - 1} earlier checkpoint(s) left)")

    # -- the instructor ------------------------------------------------------------------
    def inject(self, cmd, source: str = "console") -> str:
        """Carry out an instructor's command now (:mod:`.injects`); the event text, or CommandError."""
        return apply_inject(self, cmd, source)

    def note_inject(self, kind: str, text: str) -> None:
        """An inject's event: on the next telemetry row (the first step that runs with it)."""
        self.judge.note(kind, text)
        self.say(f"t = {self.t:7.2f} s  {kind}: {text}")

    def contact_state(self) -> dict:
        """Altitude and contact now, from the FMU's contact outputs (else as the exercise computes them)."""
        s = self.outputs
        env = self.judge.env
        alt = self.judge.altitude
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

    # -- operator input ------------------------------------------------------------------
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
            window = self.config.window
            if window is None or self.stop_reason or window.on_purpose():
                self.stop_reason = self.stop_reason or "window closed"
            else:
                self.window_lost(window)
        elif action == "window_opened" and self.config.window is not None:
            self.config.window.greet()           # a restarted window: straight into this attempt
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
            if self.failsafe and (self.stage.kind == "failsafe"
                                  or (self.gamepad is not None and self.gamepad.keyboard)):
                self.leave_failsafe("the trainee takes over" if self.stage.kind == "failsafe"
                                    else "keyboard takes over")
        elif action == "reset_camera":
            self.reset_camera()
        elif action == "toggle_heading_hold" and not self.test_mode:
            self.toggle_heading_hold()

    def window_lost(self, window) -> None:
        """The window died (not closed on purpose): pause here (simulated time stands still, the
        pad's thrust is zero), say so in the telemetry, and start a new window, which comes
        straight into this attempt; the trainee resumes with P / Start.  Too many deaths in a
        short time end the run (not ok: exit status 1)."""
        how = window.ended() or "its control channel closed"
        was_paused = self.paused
        self.pause(True, event=False)
        self.log(f"the window ended ({how}) at t = {self.t:.2f} s")
        restarted = window.restart()
        self.judge.note("window", f"the window ended ({how}) at t = {self.t:.2f} s; "
                                  + ("simulation paused, a new window is starting" if restarted
                                     else window.gave_up))
        if not restarted:
            self.stop_reason = f"the window ended ({how}): {window.gave_up}"
            self.window_failed = True
            return
        self.notice, self._notice_until = ("the window restarted: P / Start resumes" if not was_paused
                                           else "the window restarted"), self.wall_clock() + 30.0

    def _operator(self) -> None:
        """Normal mode: turn the operator's command into voltages and set-points (App. C.2)."""
        op = self.operator
        source = self.input_source
        op.winch = 0.0
        if source == "failsafe":
            op.V_cmd = [0.0, 0.0, 0.0, 0.0]
            return
        if source not in ("pad", "keyboard"):
            return  # scenario commands stay as they are
        cmd = self.gamepad.command()
        if not op.apply(cmd, self.h):
            self.plant.reject("operator command", (cmd.surge, cmd.sway, cmd.depth_rate, cmd.orbit_rate,
                                                   cmd.height_rate), self.t)

    def _reject(self, name: str, value) -> None:
        self.plant.reject(name, value, self.t)

    # -- controller and plant ------------------------------------------------------------
    def input_values(self) -> list:
        """The FMU inputs for the next step in :attr:`input_names` order (:data:`INPUT_NAMES`,
        then with an FMU that has them the fault inputs), every Real finite (a non-finite one is
        replaced by its last good value and counted)."""
        t = self.session.time
        op = self.operator
        V, holds = self.stage.commands(op)
        if self.plant.fault_inputs:
            faults = self.injects.fault_values(t, self._faults)
        elif self._faults or self.injects.count:
            faults = self.injects.dead(t, self._faults)
        else:
            faults = []
        return self.plant.inputs(V, holds, op.depth_ref, op.heading_ref, self.injects.current_at(t, self.h),
                                 faults, t)

    def fmu_inputs(self) -> dict:
        """:meth:`input_values` by name, Booleans as bool (for inspection; the loop uses the
        list, with the Booleans as 0/1 as the telemetry has them)."""
        from ..fmi.session import BOOLEAN_INPUTS, FAULT_BOOLEAN_INPUTS

        booleans = set(BOOLEAN_INPUTS + FAULT_BOOLEAN_INPUTS)
        return {n: bool(v) if n in booleans else v for n, v in zip(self.input_names, self.input_values())}

    def _update(self) -> None:
        if self.injects.schedule:
            for cmd in self.injects.due(self.t):          # the scenario's [[inject]] schedule
                try:
                    self.inject(cmd, "schedule")
                except CommandError as exc:
                    self.log(f"scheduled inject at t = {self.t:.2f} s not done: {exc}")
        if not self.test_mode:
            self._operator()
        self._sync_sensor_bias()
        values = self.input_values()
        self.plant.set(values)
        try:
            out = self.plant.step(self.h, self.operator.winch)
        except ControllerFault as fault:       # the plant has not stepped: fly the step failsafe
            self._controller_failed(fault)
            values = self.input_values()
            self.plant.set(values)
            out = self.plant.step(self.h, self.operator.winch)
        problem = self.plant.guard.check(out)           # also NaN and infinity
        if problem:
            self._diverged(self.t, problem)
            self._record(values, [])
            return
        self._record(values, self._judge(values))

    def _diverged(self, t: float, problem: str) -> None:
        said = getattr(self.session, "last_error", lambda: "")()
        self.stop_reason = (f"FMU produced a diverging state at t = {t:.3f} s: {problem}"
                            " (the model blew up: check its parameters)"
                            + (f"; the FMU says: {said}" if said else ""))

    def _sync_sensor_bias(self) -> None:
        controlled = self.stage.controlled
        if controlled is not None and self.stage.kind == "controller":
            controlled.sensor_bias["z"] = self.injects.depth_bias
            controlled.sensor_bias["psi"] = self.injects.heading_bias

    def _controller_failed(self, fault: ControllerFault) -> None:
        text = self.stage.trip(fault)
        self.judge.note("controller", text)
        self.enter_failsafe(f"controller failed: {fault.reason}")
        self.notice, self._notice_until = "controller failed: take over with the pad (Enter / Start)", \
            self.wall_clock() + 10.0

    # -- judge ---------------------------------------------------------------------------
    def sample(self, values: list) -> dict:
        """The state the exercise is judged on: outputs, FMU inputs, status (as in the telemetry)."""
        return self._sample(self.plant.out, values, self.session.time)

    def _sample(self, out: list, values: list, t: float) -> dict:
        keys = self._sample_keys
        if keys is None:
            keys = self._sample_keys = self.plant.output_names + INPUT_NAMES + ("t", "failsafe", "pad_connected")
            self._sample_template = dict.fromkeys(keys)
        s = self._sample_template.copy()       # already its size: no growing while filled (1/4 of the cost)
        s.update(zip(keys, (*out, *values[:_N_INPUTS], t, int(self.operator.failsafe), int(self.pad_connected))))
        return s

    def _judge(self, values: list) -> list:
        """Feed the exercise this step's sample; returns its events (plus pending session events)."""
        return self._judge_row(self.plant.out, values, self.session.time)

    def _judge_row(self, out: list, values: list, t: float) -> list:
        events = self.judge.update(self._sample(out, values, t), t)
        if self.judge.finished and self.stop_reason is None:
            run = self.judge.run
            self.stop_reason = f"exercise {run.state}: {run.reason}"
        return events

    # -- recorder ------------------------------------------------------------------------
    def _record(self, values: list, events: list) -> None:
        """One telemetry row in kaxan.runner.formats.telemetry.COLUMNS order."""
        self._record_row(self.session.time, self.plant.out, values, events, None, self.judge.altitude)

    def _record_row(self, t: float, out: list, values: list, events: list, wall: float | None, altitude) -> None:
        """The row of the state ``out`` at ``t`` after ``values`` (``wall``: its wall clock, None: now)."""
        if self.sensors is not None:            # the readings at t, for the row, the stream, a controller
            self.sensors.update(t, out, self.injects.depth_bias, self.injects.heading_bias)
        if self.recorder is None:
            return
        op = self.operator
        faults = self.injects.fault_numbers(t, self._faults)   # = the FMU's, as 0/1
        tether = self.plant.tether
        self.recorder.row(t, out, values,
                          (int(self.pad_connected), int(op.failsafe), op.camera_angle, op.camera_height,
                           self.wall_clock() if wall is None else wall),
                          bool(self.plant.contact_outputs), faults, altitude, events,
                          (tether.row() if tether is not None else [])
                          + (self.sensors.row() if self.sensors is not None else []))

    def _record_pending(self) -> None:
        """Session events noted after the last step (the run ended paused: a window that died,
        a pause) join the last row, so the telemetry and the card have them."""
        events, self.judge.pending = self.judge.pending, []
        self.recorder.amend(events)

    # -- stream --------------------------------------------------------------------------
    def flags(self) -> int:
        op = self.operator
        f = 0
        f |= FLAG_DEPTH_HOLD if op.depth_hold else 0
        f |= FLAG_HEADING_HOLD if op.heading_hold else 0
        f |= FLAG_CAMERA_RESET if op.camera_reset else 0
        f |= FLAG_PAD_CONNECTED if self.pad_connected else 0
        f |= FLAG_FAILSAFE if op.failsafe else 0
        f |= FLAG_TEST_MODE if self.test_mode else 0
        return f

    def _keep_alive(self) -> None:
        """While paused: the same state at 10 Hz, so the viewer's link stays up, and the status."""
        now = self.wall_clock()
        if self.recorder is not None:
            self.recorder.tick()
        if self.instructor is not None:
            self.instructor.publish(self)
        if self.sender is not None and now - getattr(self, "_last_alive", -1.0) >= 0.1:
            self._last_alive = now
            self.sender.send(self.message())
        if self.remote is not None and now - self._last_status >= STATUS_PERIOD:
            self._last_status = now
            self.remote.send(self.status())

    def message(self) -> StateMessage:
        o = self.plant.out       # OUTPUTS order: eta, nu, ..., voltages
        op = self.operator
        tether = self.plant.tether
        return StateMessage(t=self.t, eta=tuple(o[0:6]), nu=tuple(o[6:12]),
                            voltages=tuple(o[_V0:_V0 + 4]),
                            depth_ref=op.depth_ref, heading_ref=op.heading_ref,
                            camera_angle=op.camera_angle, camera_height=op.camera_height,
                            wall_time=self.wall_clock(), flags=self.flags(),
                            tether=tether.message(self.t) if tether is not None else None,
                            sensors=self.sensors.message(self.t) if self.sensors is not None else None)

    def _draw(self) -> None:
        self._stream_state(self.session.time)
        if self.remote is not None:
            now = self.wall_clock()
            if now - self._last_status >= STATUS_PERIOD:
                self._last_status = now
                self.remote.send(self.status())
        if self.instructor is not None:
            self.instructor.publish(self)

    def _stream_state(self, t: float) -> None:
        """The viewer's state datagram of the state at ``t`` (the plant's outputs), when due."""
        period, due = self._stream_period, self._next_stream
        # due, or simulated time went back (a rewind): send, and keep to the grid t = k*period
        # unless the steps are longer than the period (then every step)
        if self.sender is not None and (t + 1e-9 >= due or t + period < due - 1e-9):
            now = self.wall_clock()
            # at most stream_wall_rate a second of wall time (an unpaced run would send thousands
            # a second, more than any display draws); a rewind's state goes at once
            if now - self._last_sent >= self._wall_gap or t + period < due - 1e-9:
                self._last_sent = now
                o, op, tether = self.plant.out, self.operator, self.plant.tether    # = self.message()
                self.sender.send_state(t, o[:12], o[_V0:_V0 + 4], op.depth_ref, op.heading_ref,
                                       op.camera_angle, op.camera_height, now, self.flags(),
                                       tether.message(t) if tether is not None else None,
                                       self.sensors.message(t) if self.sensors is not None else None)
                op.camera_reset = False
            following = due + period
            self._next_stream = (following if t < following <= t + period + 1e-9
                                 else t + period)

    def status(self) -> dict:
        """The exercise status for the window's HUD (formats/control.py ``status``)."""
        s = self.judge.sample
        speed, alpha, beta = self.plant.current          # the current the FMU got last
        felt = self.sensors.felt_current() if self.sensors is not None else None
        if felt is not None:                             # with the profile and the variation: the vehicle's
            speed, alpha, beta = felt
        run = self.judge.run
        ex = run.status(s)
        if self.scenario.exercise is not None and not run.finished:
            from ..training.scoring import score

            if self.wall_clock() - getattr(self, "_score_at", -10.0) >= 2.0:
                self._score_at = self.wall_clock()
                values = run.metric_values()
                est = score(self.scenario.exercise, values, True)
                self._score_estimate = (est.total, est.max_points)
            ex["score_estimate"] = getattr(self, "_score_estimate", None)
        op = self.operator
        return {"type": "status", "t": self.t, "name": self.scenario.name,
                "state": "paused" if self.paused else ("running" if not run.finished else run.state),
                "input": self.input_source, "pad": self.gamepad.pad_name if self.pad_connected else "",
                "failsafe": op.failsafe, "failsafe_reason": op.failsafe_reason,
                "heading_hold": op.heading_hold, "yaw_rate": YAW_RATE,
                "controller": self.stage.label,
                "altitude": self.judge.altitude, "seabed": self.judge.env.seabed_depth,
                "current": {"speed": speed, "text": describe_current(speed, alpha, beta),
                            "towards": compass_deg(math.atan2(math.sin(beta), math.cos(alpha) * math.cos(beta)))},
                "exercise": ex if self.scenario.exercise is not None else None,
                "events": [list(e) for e in self.judge.recent],
                "message": self.notice if self.wall_clock() < getattr(self, "_notice_until", 0.0) else "",
                "thruster_failed": [f.thruster for f in self._faults if self.t >= f.t - 1e-9
                                    and f.efficiency == 0.0 and not (f.stuck or f.reversed)],
                # the briefed faults by thruster (the instructor's injects are not the trainee's to see)
                "thruster_faults": {str(f.thruster): _fault_label(f) for f in self._faults if self.t >= f.t - 1e-9},
                "contact": self.contact_state(), "marks": [list(m) for m in self.judge.marks],
                "fog": self.injects.fog,
                "sensor_bias": {"depth": self.injects.depth_bias, "heading": self.injects.heading_bias}}

    # -- blocks of steps (an unpaced run nothing outside acts on) -------------------------
    def _blocks_allowed(self) -> bool:
        """Nothing outside the loop can act between two steps, and a block can be undone (the
        FMU state saved at its start): :data:`BLOCK_STEPS`.  An instructor's console is heard
        between blocks: at full speed when its command comes, in simulated time, is the
        machine's doing anyway (a block is a millisecond or two of wall time)."""
        return (self.config.block_steps > 1 and self.pacer.period == 0.0 and self._pygame is None
                and self.remote is None and self.config.window is None
                and self.stage.kind == "holds" and self.stage.controlled is None and self.plant.tether is None
                and bool(getattr(self.session, "can_save_state", False)))

    def _block_end(self, end_time: float) -> float:
        """The simulated time a block stops at: the duration's end, the next checkpoint (on
        disk) or scheduled inject, each of which the loop sees to between two steps."""
        until = end_time
        if self._checkpointing:
            until = min(until, self._next_checkpoint - 1e-9)
        if self._disk is not None:
            until = min(until, self._next_disk - 1e-9)
        if self.injects.schedule:
            due = self.injects.next_due()
            if due is not None:
                until = min(until, due - 1e-9)
        return until

    def _fly_block(self, most: int, until: float) -> tuple[int, FMUStepError | None]:
        """Up to ``most`` steps, the last the first to reach ``until``: the FMU steps them all,
        the guard checks their outputs at once, then each is judged, recorded and streamed in
        order as :meth:`_update` and :meth:`_draw` would one by one (a free flight's samples
        that cannot have an event pass by the judge: Judge.quiet).  The run stopping at a step
        (the exercise ended, a diverging state, a signal) takes the FMU back to the block's
        start and steps it again to there, so the run ends where one by one it would.
        Returns the steps flown and the error of a step that failed after them."""
        session, plant, h = self.session, self.plant, self.h
        if self._block is None:                  # (most <= block_steps: run() caps it)
            self._block = plant.block_reader(self.config.block_steps)
        block, read_into = self._block
        start = session.save_state()
        rejected = plant.rejected
        steps, error = [], None
        step, set_inputs, wall = session.step, plant.set, self.wall_clock
        try:
            try:
                held = None                   # the inputs set last (the same again: not set)
                for i in range(most):
                    values = self.input_values()
                    if values != held:
                        set_inputs(values)
                        held = values
                    else:
                        values = held         # (the same list: the judge sees the inputs did not change)
                    step(h)
                    read_into(i)
                    steps.append((values, session.time, wall()))
                    if session.time >= until:
                        break
            except FMUStepError as exc:       # the steps before it are flown; the loop stops after them
                error = exc
            flown = block[:len(steps)]
            rows = [(values, out, t, at) for (values, t, at), out in zip(steps, flown.tolist())]
            failing = plant.guard.first_failing(flown) if rows else None
            last = self._judge_and_record(rows, len(rows) if failing is None else failing[0])
            if last is None and failing is not None:
                last = failing[0]
                values, out, t, wall_time = rows[last]
                plant.out = out
                self._diverged(t, failing[1])
                self._record_row(t, out, values, [], wall_time, self.judge.altitude)   # as _update
            if last is not None and (last < len(rows) - 1 or error is not None):
                # stopped inside the block (or at its last good step, a failed one after it):
                # back to that step, which one by one is where the run ends
                error = None
                session.restore_state(start)
                plant.rejected = rejected            # (the steps after it were never flown)
                for values, _, _, _ in rows[:last + 1]:
                    set_inputs(values)
                    step(h)
                plant.last_reals = rows[last][0][:len(plant.last_reals)]
                rows = rows[:last + 1]
            if rows:
                plant.out = rows[-1][1]
            return len(rows), error
        finally:
            session.free_state(start)

    def _judge_and_record(self, rows: list, count: int) -> int | None:
        """Judge, record and stream the first ``count`` of a block's ``rows`` in order; the index
        of the row the run stopped at (the exercise ended, a signal), or None."""
        plant, judge, operator = self.plant, self.judge, self.operator
        names = plant.output_names
        seabed = names.index("seabed_contact") if "seabed_contact" in names else None
        structure = names.index("structure_contact") if "structure_contact" in names else None
        given = names.index("altitude") if "altitude" in names else None
        env, failsafe = judge.env, operator.failsafe
        passed = None               # the last row the judge let pass (Judge.quiet), not yet told
        previous = None             # the current of the row before
        previous_values = None
        steady = False              # the row before passed with the inputs of the one before it
        for i in range(count):
            values, out, t, wall = rows[i]
            plant.out = out
            current = (values[_CURRENT], values[_CURRENT + 1], values[_CURRENT + 2])
            contact = seabed is None or not out[seabed] <= 0.5 or (structure is not None and not out[structure] <= 0.5)
            same = values is previous_values
            # the inputs of a steady row again: quiet as it was (the judge has not changed since)
            if (not contact and steady and same) or judge.quiet(current, values[_HEADING_HOLD], failsafe, contact,
                                                                 previous if passed is not None else None):
                steady = same
                passed = i
                altitude = env.altitude_at(out[_Z], out[given] if given is not None else None)
                events = []
            else:
                if passed is not None:
                    self._pass_judge(rows[passed])
                    passed = None
                events = self._judge_row(out, values, t)
                altitude = judge.altitude
                steady = False
            previous, previous_values = current, values
            self._record_row(t, out, values, events, wall, altitude)
            self._stream_state(t)
            if self.stop_reason is not None:
                if passed is not None:
                    self._pass_judge(rows[passed])
                return i
        if passed is not None:
            self._pass_judge(rows[passed])
        return None

    def _pass_judge(self, row) -> None:
        values, out, t, _ = row
        self.judge.passed_quietly(self._sample(out, values, t))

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
        steps = first = self.steps       # a resumed attempt counts its duration from its start
        ok = True
        try:
            self.say(f"{'test' if self.test_mode else 'normal'} mode, step {self.h * 1e3:g} ms, "
                     f"speed {self.config.speed:g}" + (f", {self.duration:g} s" if self.duration else
                                                       ", until stopped")
                     + f", input: {self.input_source}"
                     + (f", {self.stage.label}" if self.stage.kind == "controller" else ""))
            self._process_events()
            self._sync_sensor_bias()
            values = self.input_values()
            # the t = 0 row's outputs follow the inputs it records, not the FMU's own start
            # values (a system file's depth_ref = 5 m showed V4 = 5 V for a 0.5 m set-point)
            self.plant.set(values)
            self.plant.refresh()
            self._record(values, self._judge(values))    # the initial state, t = 0
            if self._checkpointing:
                self.checkpoint()                # t = 0 (judged): the first place to rewind to
            self._schedule_checkpoint()          # (and the first one on disk)
            self._draw()
            self.pacer.restart()
            blocks = self._blocks_allowed()
            end_time = (n_end - 0.5) * self.h if n_end is not None else math.inf
            while self.stop_reason is None:
                # the duration is simulated time (a rewind takes it back), not a count of steps
                if (n_end is not None and self.session.time >= (n_end - 0.5) * self.h) or \
                        (max_steps is not None and steps - first >= max_steps):
                    self.stop_reason = "duration reached"
                    break
                self._process_events()
                if self.stop_reason is not None:
                    break
                if self.paused:                  # simulated time stands still
                    self._keep_alive()
                    self.pacer.sleep(0.01)
                    continue
                most = self.config.block_steps if max_steps is None else \
                    min(self.config.block_steps, max_steps - (steps - first))
                until = self._block_end(end_time) if blocks and most > 1 else -math.inf
                if until > self.session.time:
                    if not self.test_mode:
                        self._operator()         # (no device: the scenario's commands or the failsafe's)
                    done, error = self._fly_block(most, until)
                    steps += done
                    self.steps = steps
                    self.pacer.steps += done
                    if error is not None:
                        self.stop_reason = f"FMU step failed: {error}"
                        ok = False
                        break
                    t = self.session.time
                    if self._checkpointing and t >= self._next_checkpoint - 1e-9:
                        self.checkpoint()
                    if self._disk is not None and t >= self._next_disk - 1e-9:
                        self.write_checkpoint()
                    if self.instructor is not None:
                        self.instructor.publish(self)     # (the stream went out step by step)
                    continue
                try:
                    self._update()
                except FMUStepError as exc:
                    self.stop_reason = f"FMU step failed: {exc}"
                    ok = False
                    break
                steps += 1
                self.steps = steps
                t = self.session.time
                if self._checkpointing and t >= self._next_checkpoint - 1e-9:
                    self.checkpoint()
                if self._disk is not None and t >= self._next_disk - 1e-9:
                    self.write_checkpoint()
                self._draw()
                self.pacer.wait()
            if (self.stop_reason and self.stop_reason.startswith("FMU produced")) or self.window_failed:
                ok = False
        finally:
            for s, h in previous.items():
                signal.signal(s, h)
            if self.recorder is not None:
                self._record_pending()
                self.recorder.close()
            if self._disk is not None and self._attempt_over():
                self._disk.unlink(missing_ok=True)      # nothing left to resume
        outputs = self.outputs
        outputs.update(depth_ref=self.operator.depth_ref, heading_ref=self.operator.heading_ref)
        if self.plant.tether is not None:
            outputs.update(self.plant.tether.final())
        return RunResult(reason=self.stop_reason, ok=ok, time=self.t, steps=steps,
                         pacing=self.pacer.stats(), outputs=outputs, rejected_inputs=self.plant.rejected,
                         telemetry=str(self.config.telemetry) if self.config.telemetry else None,
                         stream_sent=self.sender.sent if self.sender else 0,
                         exercise_state=self.judge.run.state, next=self.next, rewinds=self.rewinds,
                         controller=self.stage.label)

    def close(self) -> None:
        for state, _ in self.checkpoints:
            self.session.free_state(state)
        self.checkpoints.clear()
        if self.sender is not None:
            self.sender.close()
        if self.recorder is not None:
            self.recorder.close()
        self.session.close()


def _fault_label(fault) -> str:
    """A briefed exercise fault as the HUD's thruster bar says it."""
    if fault.reversed:
        return "REVERSED"
    if fault.stuck:
        return "STUCK"
    return "FAILED" if fault.efficiency == 0.0 else f"WEAK {fault.efficiency * 100:.0f}%"
