"""The application window's pad and keyboard, as the runner receives them.

The window (``python -m kaxan.viewer --control HOST:PORT``) reads the pad and keyboard with
:class:`kaxan.runner.controls.gamepad.GamepadInput` and sends the resulting operator command
every frame and each action as it happens (:mod:`kaxan.runner.formats.control`).
:class:`RemoteInput` gives the runner loop the same face as a local ``GamepadInput``
(``connected``, ``keyboard``, ``pad_name``, ``command()``) plus ``poll()`` for the actions.

Actions it adds of its own: ``window_closed`` (the connection ended: the window was closed
or died; ``quit_requested`` tells which: a window closed on purpose says ``quit`` first),
``window_opened`` (a new window said hello after :meth:`RemoteInput.expect_window`: a restart,
:mod:`.window`), ``input_lost`` (no input message for ``watchdog`` seconds: a frozen window must
not keep the thrusters running; the runner goes failsafe) and ``input_back``.  When the window
goes, its last command goes with it: the pad's thrust is zero until a new window sends one.
"""
from __future__ import annotations

import math
import time

from ..controls.gamepad import OperatorCommand
from ..controls.keymap import RUNNER_ACTIONS

COMMAND_FIELDS = ("surge", "sway", "depth_rate", "orbit_rate", "height_rate", "winch")
LIMITS = {"surge": 5.0, "sway": 5.0, "depth_rate": 0.6, "orbit_rate": 90.0, "height_rate": 3.0,
          "winch": 1.0}


class RemoteInput:
    keyboard = True

    def __init__(self, server, log=print, watchdog: float = 2.0, clock=time.monotonic):
        self.server = server
        self.log = log
        self.watchdog = watchdog
        self.clock = clock
        self.cmd = OperatorCommand()
        self.connected = False          # the window reports a pad driving
        self.pad_name = ""
        self.window: int | None = None  # peer id of the application window
        self.ready = False
        self.closed = False
        self.picked: str | None = None
        self._rejected = 0
        self.last_input: float | None = None
        self.stale = False
        self.quit_requested = False     # the window said "quit" (closed on purpose)
        self._said: set[str] = set()

    def expect_window(self) -> None:
        """A new window is coming (the old one died): its hello makes it the window."""
        self.window = None
        self.closed = False
        self.ready = False
        self.quit_requested = False

    @property
    def rejected(self) -> int:
        """Messages dropped: unreadable lines (the server's count) and unusable messages."""
        return self._rejected + self.server.rejected

    def _bad(self, what: str) -> None:
        self._rejected += 1
        if what not in self._said:
            self._said.add(what)
            self.log(f"control: dropped {what} (further ones counted silently)")

    def poll(self) -> list[str]:
        actions: list[str] = []
        for pid, msg in self.server.poll():
            kind = msg["type"]
            if kind == "hello":
                if self.window is None and msg.get("role") == "window" and not self.closed:
                    self.window = pid
                    actions.append("window_opened")
                continue
            if kind == "closed":
                if pid == self.window:
                    self.closed = True
                    self._window_gone()
                    actions.append("window_closed")
                continue
            if pid != self.window:
                continue                 # other peers (an instructor console) come later
            if kind == "ready":
                self.ready = True
            elif kind == "input":
                self._input(msg)
            elif kind == "action":
                action = msg.get("action")
                if action not in RUNNER_ACTIONS:
                    self._bad(f"unknown action {action!r}")
                    continue
                if action == "pick":
                    scenario = msg.get("scenario")
                    if not isinstance(scenario, str):
                        self._bad("pick without a scenario path")
                        continue
                    self.picked = scenario
                if action == "quit":
                    self.quit_requested = True
                actions.append(action)
            else:
                self._bad(f"message type {kind!r}")
        now = self.clock()
        if self.last_input is not None:
            if not self.stale and now - self.last_input > self.watchdog:
                self.stale = True
                actions.append("input_lost")
            elif self.stale and now - self.last_input <= self.watchdog:
                self.stale = False
                actions.append("input_back")
        return actions

    def _input(self, msg: dict) -> None:
        values = []
        for name in COMMAND_FIELDS:
            v = msg.get(name, 0.0)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                self._bad(f"input with a non-finite or missing {name}")
                return
            values.append(max(-LIMITS[name], min(LIMITS[name], float(v))))
        self.cmd = OperatorCommand(*values)
        self.connected = bool(msg.get("connected", False))
        self.pad_name = str(msg.get("pad", ""))[:80]
        self.last_input = self.clock()

    def _window_gone(self) -> None:
        """The window's pad goes with it: no thrust, no pad, no watchdog until a new one talks."""
        self.cmd = OperatorCommand()
        self.connected = False
        self.pad_name = ""
        self.last_input = None
        self.stale = False

    def command(self) -> OperatorCommand:
        return self.cmd

    def send(self, msg: dict) -> None:
        if self.window is not None:
            self.server.send(msg, to=self.window)
