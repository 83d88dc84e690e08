"""The trainee's simulator loop: input -> FMU step -> telemetry + stream, paced in real time.

Usage::

    sim = Simulator(RunConfig(fmu="fmus/KaxanROV.fmu", scenario=default_scenario("test")))
    result = sim.run()            # RunResult: stop reason, pacing stats, final outputs

One iteration, split into three methods (input / model / output):

* ``_process_events()`` -- pygame events: pad hot-plug, buttons, keys (thesis §3.3)
* ``_update()``         -- operator command -> set-points and voltages (thesis App. C.2),
  NaN/Inf guard, ``fmi2DoStep`` of one communication step, outputs, telemetry row
* ``_draw()``           -- state datagram to the viewer (runner/formats/stream.py), status window

Modes (thesis §3.6.5): *test* holds the scenario's commands (default Z_d = 5 m,
psi_d = 0, V1 = V2 = 2.5 V at 100 Hz) for ``duration``; *normal* runs until stopped
and takes commands from the pad, the keyboard (runner window focused) or, with no
input device at all, from the scenario (thesis: 2.5 V on thrusters 1-3).  Depth hold
is on in both modes; heading hold is on by default (§3.6.4) and toggled by button 1,
psi_d becoming the current heading at switch-on.  Unplugging the driving pad is a
*failsafe*: operator voltages 0 and depth hold at the depth of that instant, until a
pad is plugged in again (or Enter is pressed to drive with the keyboard).

Checkpoints (FMUs with canGetAndSetFMUstate): the loop saves the FMU state and the
operator's set-points at t = 0 and every ``checkpoint_every`` seconds of simulated time;
the *rewind* action (Backspace, or the pad's rewind button: Back/Share in the shipped
mappings) restores the newest checkpoint at least :data:`REWIND_MIN_AGE` old, so pressing
it again goes further back. The run continues from there bit-identically to how it went
the first time under the same commands; telemetry rows and stream messages follow the
restored time (the CSV's time then steps back).
"""
from __future__ import annotations

import math
import signal
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from ..fmi.session import (BOOLEAN_INPUTS, KAXAN_INTERFACE, OUTPUTS, REAL_INPUTS, VOLTAGES,
                                FMUSession, FMUStepError)
from ..fmi.guard import StateGuard
from .realtime import Pacer, PacingStats
from ..formats.scenario import Scenario
from ..formats.stream import (FLAG_CAMERA_RESET, FLAG_DEPTH_HOLD, FLAG_FAILSAFE,
                           FLAG_HEADING_HOLD, FLAG_PAD_CONNECTED, FLAG_TEST_MODE,
                           StateMessage, StreamSender)

CAMERA_ANGLE0 = 45.0    # deg, thesis App. C.2 reset: eye_angle = 45
CAMERA_HEIGHT0 = -3.0   # m (NED z of the camera relative to the ROV), App. C.2 eye_z = -3
CHECKPOINT_EVERY = 10.0  # s of simulated time between checkpoints
MAX_CHECKPOINTS = 30    # kept (5 min at 10 s); the oldest is dropped, t = 0 is kept
REWIND_MIN_AGE = 2.0    # s: a rewind goes to a checkpoint at least this old

#: the FMU inputs in the order the loop sets them (= telemetry's INPUT_COLUMNS)
INPUT_NAMES = REAL_INPUTS + BOOLEAN_INPUTS
_V0 = OUTPUTS.index(VOLTAGES[0])
_Z = OUTPUTS.index("z")
_PSI = OUTPUTS.index("psi")
_isfinite = math.isfinite


@dataclass
class RunConfig:
    fmu: str | Path
    scenario: Scenario
    speed: float = 1.0                    # 1 = real time, 0 = as fast as possible
    duration: float | None = None         # overrides scenario.duration
    telemetry: str | Path | None = None
    stream: tuple[str, int] | None = None
    stream_rate: float | None = None      # Hz; None = every step
    use_input: bool = True                # normal mode: read pads/keyboard
    keyboard: bool = False                # keyboard fallback (needs a focused window)
    status_window: bool = False
    mapping: object = None                # gamepad.Mapping
    pad_script: object = None             # gamepad.PadScript: timed pad events to replay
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
    rewinds: int = 0

    def summary(self) -> str:
        o = self.outputs
        lines = [f"stopped: {self.reason}",
                 f"simulated {self.time:.3f} s in {self.steps} steps; {self.pacing.summary()}"]
        if o:
            lines.append("final eta: x {x:.3f} m, y {y:.3f} m, z {z:.3f} m, phi {phi_d:.2f} deg, "
                         "theta {theta_d:.2f} deg, psi {psi_d_:.2f} deg".format(
                             phi_d=math.degrees(o["phi"]), theta_d=math.degrees(o["theta"]),
                             psi_d_=math.degrees(o["psi"]), **o))
            lines.append(f"final nu: u {o['u']:.3f} m/s, v {o['v']:.3f} m/s, w {o['w']:.3f} m/s; "
                         f"V = {o['V1']:.2f} {o['V2']:.2f} {o['V3']:.2f} {o['V4']:.2f} V")
            if "depth_ref" in o:
                lines.append(f"depth {o['z']:.3f} m vs Z_d {o['depth_ref']:.3f} m; heading "
                             f"{math.degrees(o['psi']):.2f} deg vs psi_d "
                             f"{math.degrees(o['heading_ref']):.2f} deg")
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
        self.session = session or FMUSession(config.fmu, step_size=self.h,
                                             start_values=sc.start_values(),
                                             required=KAXAN_INTERFACE)
        self.pacer = pacer or Pacer(self.h, config.speed)
        self.wall_clock = wall_clock
        self.gamepad = gamepad
        self._pygame = None
        self._screen = None
        self._font = None
        self._last_draw = -1.0
        if not self.test_mode and config.use_input and self.gamepad is None:
            from .gamepad import GamepadInput

            self.gamepad = GamepadInput(config.mapping, keyboard=config.keyboard, log=self.log)
        if self.gamepad is not None or config.status_window:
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
        self.keyboard_takeover = False
        self.stop_reason: str | None = None
        self.rejected = 0
        self._rejected_names: set[str] = set()
        self._last_reals = [0.0] * len(REAL_INPUTS)
        # fast path: value references resolved once, outputs as a list in OUTPUTS order
        self._set_inputs = self.session.setter(INPUT_NAMES)
        self.read_outputs = self.session.reader(OUTPUTS)
        self.guard = StateGuard(OUTPUTS)      # a diverging model stops the run (exit 1)
        self.out: list[float] = self.read_outputs()
        self.telemetry = None
        if config.telemetry:
            from ..formats.telemetry import COLUMNS, TelemetryWriter

            assert COLUMNS[1:1 + len(OUTPUTS) + len(INPUT_NAMES)] == OUTPUTS + INPUT_NAMES
            self.telemetry = TelemetryWriter(config.telemetry, columns=COLUMNS)
        # checkpoints: (FMU state, operator set-points), oldest first
        self.checkpoints: list[tuple] = []
        self.rewinds = 0
        self._checkpointing = bool(config.checkpoint_every) and getattr(self.session, "can_save_state", False)
        self._next_checkpoint = 0.0
        self.sender = StreamSender(*config.stream) if config.stream else None
        self._stream_period = (1.0 / config.stream_rate) if config.stream_rate else 0.0
        self._next_stream = 0.0
        if config.status_window:
            self._open_window()

    # -- state helpers -------------------------------------------------------------------
    @property
    def t(self) -> float:
        return self.session.time

    @property
    def outputs(self) -> dict:
        """The last outputs by name (built on demand; the loop works on ``self.out``)."""
        return dict(zip(OUTPUTS, self.out))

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
        self.V_cmd = [0.0, 0.0, 0.0, 0.0]
        self.depth_hold = True
        self.depth_ref = max(0.0, self.out[_Z])
        self.log(f"FAILSAFE at t = {self.t:.2f} s: {why}; operator voltages 0 V, holding depth "
                 f"Z_d = {self.depth_ref:.2f} m" + (", heading hold on" if self.heading_hold else ""))

    def leave_failsafe(self, why: str) -> None:
        if self.failsafe:
            self.failsafe = False
            self.log(f"failsafe cleared at t = {self.t:.2f} s: {why}")

    def toggle_heading_hold(self) -> None:
        self.heading_hold = not self.heading_hold
        if self.heading_hold:
            self.heading_ref = self.out[_PSI]   # thesis §3.6.4: psi_d := current heading
        self.say(f"heading hold {'ON, psi_d = %.1f deg' % math.degrees(self.heading_ref) if self.heading_hold else 'OFF'}")

    def reset_camera(self) -> None:
        self.camera_angle, self.camera_height = CAMERA_ANGLE0, CAMERA_HEIGHT0
        self.camera_reset = True

    # -- checkpoints ---------------------------------------------------------------------
    def _setpoints(self) -> tuple:
        return (list(self.V_cmd), self.depth_ref, self.heading_ref, self.depth_hold,
                self.heading_hold, list(self._last_reals))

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
        now = self.t
        keep = max([i for i, (state, _) in enumerate(self.checkpoints)
                    if state.time <= now - REWIND_MIN_AGE + 1e-9] or [0])
        for state, _ in self.checkpoints[keep + 1:]:
            self.session.free_state(state)
        del self.checkpoints[keep + 1:]
        state, setpoints = self.checkpoints[keep]
        self.session.restore_state(state)
        V, self.depth_ref, self.heading_ref, self.depth_hold, self.heading_hold, last = setpoints
        self.V_cmd, self._last_reals = list(V), list(last)
        self.out = self.read_outputs()
        self._schedule_checkpoint()
        self.rewinds += 1
        self.say(f"rewound from t = {now:.2f} s to the checkpoint at t = {self.t:.2f} s "
                 f"({len(self.checkpoints) - 1} earlier checkpoint(s) left)")

    # -- loop parts ----------------------------------------------------------------------
    def _process_events(self) -> None:
        if self._pygame is None:
            return
        if self.config.pad_script is not None:
            self.config.pad_script.due(self.t)
        for event in self._pygame.event.get():
            if self.gamepad is not None:
                actions = self.gamepad.handle(event)
            else:
                pg = self._pygame
                quit_key = event.type == pg.KEYDOWN and event.key == pg.K_ESCAPE
                actions = ["quit"] if event.type == pg.QUIT or quit_key else []
            for action in actions:
                self._act(action)

    def _act(self, action: str) -> None:
        if action == "quit":
            self.stop_reason = self.stop_reason or "stopped by the operator"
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
        elif action == "rewind" and not self.test_mode:
            self.rewind()

    def _operator(self) -> None:
        """Normal mode: turn the operator's command into voltages and set-points (App. C.2)."""
        source = self.input_source
        if source == "failsafe":
            self.V_cmd = [0.0, 0.0, 0.0, 0.0]
            return
        if source not in ("pad", "keyboard"):
            return  # scenario commands stay as they are
        cmd = self.gamepad.command()
        values = (cmd.surge, cmd.sway, cmd.depth_rate, cmd.orbit_rate, cmd.height_rate)
        if not all(math.isfinite(v) for v in values):
            self._reject("operator command", values)
            return
        self.V_cmd = [cmd.surge, cmd.surge, cmd.sway, 0.0]
        self.depth_ref = max(0.0, self.depth_ref + cmd.depth_rate * self.h)   # Z_d >= 0
        self.camera_angle = (self.camera_angle + cmd.orbit_rate * self.h) % 360.0
        self.camera_height += cmd.height_rate * self.h

    def _reject(self, name: str, value) -> None:
        self.rejected += 1
        if name not in self._rejected_names:
            self._rejected_names.add(name)
            self.log(f"rejected non-finite {name} = {value} at t = {self.t:.3f} s "
                     "(previous value kept; further rejections counted silently)")

    def input_values(self) -> list:
        """The FMU inputs for the next step in :data:`INPUT_NAMES` order, every Real finite
        (a non-finite one is replaced by its last good value and counted)."""
        speed, alpha, beta = self.scenario.current_at(self.t)
        V = self.V_cmd
        reals = [V[0], V[1], V[2], V[3], self.depth_ref, self.heading_ref, speed, alpha, beta]
        try:
            ok = all(map(_isfinite, reals))           # the one finiteness check per step
        except TypeError:
            ok = False
        if not ok:
            reals = self._repair(reals)
        self._last_reals = reals
        return reals + [bool(self.depth_hold), bool(self.heading_hold)]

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
        return dict(zip(INPUT_NAMES, self.input_values()))

    def _update(self) -> None:
        if not self.test_mode:
            self._operator()
        values = self.input_values()
        self._set_inputs(values)
        self.session.step(self.h)
        out = self.out = self.read_outputs()
        problem = self.guard.check(out)
        if problem:
            said = getattr(self.session, "last_error", lambda: "")()
            self.stop_reason = (f"FMU produced a diverging state at t = {self.t:.3f} s: {problem}"
                                " (the model blew up: check its parameters)"
                                + (f"; the FMU says: {said}" if said else ""))
        self._record(values)

    def _record(self, values: list) -> None:
        """One telemetry row in kaxan.runner.formats.telemetry.COLUMNS order: time, outputs, inputs, status."""
        if self.telemetry is None:
            return
        row = [self.t]
        row += self.out
        row += values
        row[-2:] = (int(values[-2]), int(values[-1]))     # booleans as 0/1
        row += (int(self.pad_connected), int(self.failsafe), self.camera_angle,
                self.camera_height, self.wall_clock())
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

    def message(self) -> StateMessage:
        o = self.out       # OUTPUTS order: eta, nu, ..., voltages
        return StateMessage(t=self.t, eta=tuple(o[0:6]), nu=tuple(o[6:12]),
                            voltages=tuple(o[_V0:_V0 + 4]),
                            depth_ref=self.depth_ref, heading_ref=self.heading_ref,
                            camera_angle=self.camera_angle, camera_height=self.camera_height,
                            wall_time=self.wall_clock(), flags=self.flags())

    def _draw(self) -> None:
        if self.sender is not None and self.t + 1e-9 >= self._next_stream:
            self.sender.send(self.message())
            self.camera_reset = False
            self._next_stream = (self._next_stream + self._stream_period
                                 if self._stream_period else self.t)
        if self._screen is not None:
            now = self.wall_clock()
            if now - self._last_draw >= 0.05:   # 20 Hz is plenty for a status panel
                self._last_draw = now
                self._draw_window()

    # -- status window -------------------------------------------------------------------
    def _open_window(self) -> None:
        pg = self._pygame
        pg.font.init()
        self._screen = pg.display.set_mode((640, 330))
        pg.display.set_caption("KAXAN runner")
        self._font = pg.font.Font(None, 20)

    def status_lines(self) -> list[str]:
        o = self.outputs
        st = self.pacer
        lines = [
            f"t = {self.t:8.2f} s   mode {'TEST' if self.test_mode else 'NORMAL'}   input: {self.input_source}"
            + (f" ({self.gamepad.pad_name})" if self.pad_connected else ""),
            f"x {o['x']:7.2f}  y {o['y']:7.2f}  z {o['z']:6.2f} m   psi {math.degrees(o['psi']):7.1f} deg",
            f"Z_d {self.depth_ref:6.2f} m (depth hold {'ON' if self.depth_hold else 'off'})   "
            f"psi_d {math.degrees(self.heading_ref):6.1f} deg (heading hold {'ON' if self.heading_hold else 'off'})",
            f"V applied  {o['V1']:5.2f} {o['V2']:5.2f} {o['V3']:5.2f} {o['V4']:5.2f} V",
            f"camera {self.camera_angle:5.1f} deg, height {self.camera_height:5.2f} m   late steps {st.late}",
        ]
        if self.checkpoints:
            lines.append(f"checkpoints {len(self.checkpoints)}, last at t = {self.checkpoints[-1][0].time:.1f} s "
                         "(Backspace / pad Back: rewind)")
        if self.failsafe:
            lines.append("FAILSAFE: pad unplugged - plug it in again, or Enter for keyboard")
        if self.input_source == "keyboard":
            from .gamepad import KEY_HELP

            lines += KEY_HELP.splitlines()[1:]
        return lines

    def _draw_window(self) -> None:
        pg = self._pygame
        self._screen.fill((10, 30, 50))
        for i, line in enumerate(self.status_lines()):
            color = (255, 90, 90) if line.startswith("FAILSAFE") else (220, 230, 240)
            self._screen.blit(self._font.render(line, True, color), (10, 8 + 20 * i))
        pg.display.flip()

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
            if self._checkpointing:
                self.checkpoint()                # t = 0: the first place to rewind to
            self._record(self.input_values())    # the initial state, t = 0
            self._draw()
            self.pacer.restart()
            while self.stop_reason is None:
                if (n_end is not None and steps >= n_end) or (max_steps is not None and steps >= max_steps):
                    self.stop_reason = "duration reached"
                    break
                self._process_events()
                if self.stop_reason is not None:
                    break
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
        return RunResult(reason=self.stop_reason, ok=ok, time=self.t, steps=steps,
                         pacing=self.pacer.stats(), outputs=outputs, rejected_inputs=self.rejected,
                         telemetry=str(self.config.telemetry) if self.config.telemetry else None,
                         stream_sent=self.sender.sent if self.sender else 0, rewinds=self.rewinds)

    def close(self) -> None:
        for state, _ in self.checkpoints:
            self.session.free_state(state)
        self.checkpoints.clear()
        if self.sender is not None:
            self.sender.close()
        if self.telemetry is not None:
            self.telemetry.close()
        self.session.close()
