"""The window as the trainee's application: pad and keyboard read here, sent to the runner.

``kaxan run`` starts ``python -m kaxan.viewer --control HOST:PORT``; :class:`TraineeLink`
connects to that control channel (:mod:`kaxan.runner.formats.control`), reads the pad and the
flight keys with :class:`kaxan.runner.controls.gamepad.GamepadInput` (so one window, one key
map: :mod:`kaxan.runner.controls.keymap`), sends the operator's command every frame and the
actions as they happen, and keeps what the runner says: the exercise status for the HUD, the
exercise list for the picker, the debrief card.  The runner steps the FMU; this process only
draws and reads the operator.
"""
from __future__ import annotations

import math

from ..runner.controls.gamepad import KEY_ACTIONS, GamepadInput, load_mapping
from ..runner.formats.control import VERSION, ControlClient

#: actions the window forwards to the runner as they are
FORWARD = ("toggle_heading_hold", "reset_camera", "resume", "rewind", "pad_added", "pad_removed")


class TraineeLink:
    def __init__(self, host: str, port: int, mapping=None, log=print, client=None):
        self.client = client or ControlClient(host, port)
        self.client.send({"type": "hello", "version": VERSION, "role": "window"})
        self.mapping = mapping if mapping is not None and not isinstance(mapping, str) else \
            load_mapping(mapping) if mapping else load_mapping()
        self.log = log
        self.pad: GamepadInput | None = None
        self.status: dict | None = None
        self.catalog: list | None = None
        self.debrief: dict | None = None
        self.started: dict | None = None
        self.errors: list[str] = []
        self.need_ready = True
        self.closed = False

    def open_pads(self) -> None:
        """After pygame's display is up: the joystick subsystem and the reader."""
        import pygame
        pygame.joystick.init()
        self.pad = GamepadInput(self.mapping, keyboard=True, log=self.log)

    # -- from the runner ----------------------------------------------------------------------
    def poll(self) -> list[dict]:
        msgs = self.client.poll()
        for msg in msgs:
            kind = msg["type"]
            if kind == "status":
                self.status = msg
            elif kind == "catalog":
                self.catalog = msg.get("entries", [])
                self.debrief = None
            elif kind == "started":
                self.started = msg
                self.debrief = None
                self.status = None
                self.need_ready = True
            elif kind == "debrief":
                self.debrief = msg.get("card", {})
            elif kind == "error":
                self.errors.append(str(msg.get("text", "")))
        if self.client.closed and not self.closed:
            self.closed = True
        return msgs

    # -- to the runner -----------------------------------------------------------------------------
    def action(self, action: str, **extra) -> None:
        self.client.send({"type": "action", "action": action, **extra})

    def ready(self) -> None:
        if self.need_ready:
            self.need_ready = False
            self.client.send({"type": "ready"})

    def send_input(self, active: bool) -> None:
        """The operator's command now (zero while a menu is open)."""
        pad = self.pad
        if pad is None:
            return
        cmd = pad.command() if active else None
        values = (cmd.surge, cmd.sway, cmd.depth_rate, cmd.orbit_rate, cmd.height_rate,
                  cmd.winch) if cmd else (0.0,) * 6
        values = [v if math.isfinite(v) else 0.0 for v in values]
        self.client.send({"type": "input", "source": "pad" if pad.connected else "keyboard",
                          "pad": pad.pad_name, "connected": pad.connected,
                          "surge": values[0], "sway": values[1], "depth_rate": values[2],
                          "orbit_rate": values[3], "height_rate": values[4], "winch": values[5]})

    def handle(self, event, modal: bool) -> list[str]:
        """Feed one pygame event to the pad/keyboard reader; returns its actions.  While a menu
        is open (``modal``) key presses are the menu's, but releases, pad axes and hot-plug
        still reach the reader (a key let go in a menu must not stay pressed)."""
        pad = self.pad
        if pad is None:
            return []
        import pygame
        if modal and event.type in (pygame.KEYDOWN, pygame.JOYBUTTONDOWN):
            return []
        if event.type == getattr(pygame, "WINDOWFOCUSLOST", -1):
            pad.keys_down.clear()          # no key-up events come while another window has the focus
            return []
        return pad.handle(event)

    def close(self) -> None:
        self.client.close()


__all__ = ["TraineeLink", "FORWARD", "KEY_ACTIONS"]
