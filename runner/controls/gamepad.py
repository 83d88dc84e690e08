"""Operator input: a pygame joystick with the thesis mapping, hot-plug, keyboard fallback.

Usage::

    pad = GamepadInput(load_mapping("xbox360"))
    for event in pygame.event.get():
        for action in pad.handle(event):     # "pad_added", "pad_removed", "reset_camera",
            ...                              # "toggle_heading_hold", "menu", "help", ...
    cmd = pad.command()                      # OperatorCommand: volts and rates

The same class reads the pad and keyboard in the application window (the viewer, which
forwards the command over the control channel) and in a runner without a window
(``--headless``/``--no-viewer``, scripted pads).  Thesis mapping (§3.3, Appendix C.2),
scaled to the full stick deflection:

* left stick Y  -> V1 = V2 (thrusters 1 and 2, surge), +-5 V, stick forward = ahead
* left stick X  -> ``sway`` +-5 V: V3 (thruster 3) with heading hold off; with it on the
  runner turns psi_d instead (:data:`kaxan.runner.controls.keymap.YAW_RATE`)
* Z axis (or the two triggers) -> rate of the depth set-point Z_d, 0.6 m/s at full
  deflection (the caller integrates it and keeps Z_d >= 0)
* right stick X -> camera orbit angle, 90 deg/s;  right stick Y -> camera height, 3 m/s
* buttons (mapping file): reset the camera, heading hold, rewind, next view, help, menu;
  ``winch_out`` / ``winch_in`` are held (shoulder buttons in the shipped mappings): the tether
  winch pays out or in while they are down (``OperatorCommand.winch``)

Axis state is kept from ``JOYAXISMOTION`` events (so scripted pads in tests are just
posted events).  Pads are kept in a dict keyed by ``instance_id`` (pygame's
``examples/joystick.py``); the first pad added drives.  Removing it produces
``"pad_removed"`` and the runner goes failsafe.  Without a pad the keyboard drives; its keys
are those of :mod:`kaxan.runner.controls.keymap`.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path

from ..common.config import section, tables
from ..common.errors import InputError
from ..common.osutil import read_toml
from . import keymap
from .keymap import DEPTH_RATE, HEIGHT_RATE, ORBIT_RATE, VOLT_MAX

MAPPINGS_DIR = Path(__file__).with_name("mappings")
DEFAULT_MAPPING = "xbox360"
ACTIONS = ("surge", "sway", "depth", "camera_orbit", "camera_height")
#: what a pad button may do ("quit" ends a run without a window at once; with the window
#: the Start button is bound to "menu", which offers quit)
BUTTON_ACTIONS = ("reset_camera", "heading_hold", "rewind", "next_view", "help", "menu", "quit",
                  "winch_out", "winch_in", "resume")
#: buttons that act while held (not one action per press)
HELD_BUTTON_ACTIONS = ("winch_out", "winch_in")
#: keyboard actions GamepadInput reports (flight and camera); the window handles the rest
KEY_ACTIONS = ("toggle_heading_hold", "reset_camera", "resume", "rewind")


def key_help() -> str:
    """The flight and camera keys as text (runner messages, --help)."""
    rows = [r for r in keymap.help_rows(keymap.LIVE) if r[0] in ("Flight", "Camera")]
    width = max(len(keys) for _, keys, _, _ in rows)
    return "keyboard (application window focused, no pad driving):\n" + "\n".join(
        f"  {keys:<{width}}  {label}" for _, keys, _, label in rows)


KEY_HELP = key_help()


class MappingError(InputError, ValueError):
    """A gamepad mapping file that cannot be used."""


@dataclass
class AxisBinding:
    """One pad axis feeding an action: value = scale * axis (trigger: (axis + 1) / 2)."""

    axis: int
    scale: float = 1.0
    trigger: bool = False


@dataclass
class Mapping:
    name: str = "default"
    deadzone: float = 0.1
    axes: dict = field(default_factory=dict)      # action -> [AxisBinding, ...]
    buttons: dict = field(default_factory=dict)   # button index -> action
    source: str = "<built-in>"


@dataclass
class OperatorCommand:
    """What the operator asks for this instant (before failsafe and set-point logic)."""

    surge: float = 0.0          # V on thrusters 1 and 2
    sway: float = 0.0           # V on thruster 3
    depth_rate: float = 0.0     # m/s, dZ_d/dt (NED: + is deeper)
    orbit_rate: float = 0.0     # deg/s
    height_rate: float = 0.0    # m/s, d(camera NED z)/dt
    winch: float = 0.0          # tether winch: +1 pay out, -1 pay in (keymap.WINCH_RATE)


def apply_deadzone(value: float, deadzone: float) -> float:
    """0 inside |value| < deadzone, then rescaled so full deflection is still +-1."""
    if not math.isfinite(value):
        return 0.0
    value = max(-1.0, min(1.0, value))
    a = abs(value)
    if a <= deadzone:
        return 0.0
    return math.copysign((a - deadzone) / (1.0 - deadzone), value)


def _mapping_path(name_or_path: str | Path) -> Path:
    p = Path(name_or_path)
    if p.suffix == ".toml" or p.exists():
        return p
    return MAPPINGS_DIR / f"{name_or_path}.toml"


def available_mappings() -> list[str]:
    return sorted(p.stem for p in MAPPINGS_DIR.glob("*.toml"))


def load_mapping(name_or_path: str | Path = DEFAULT_MAPPING) -> Mapping:
    """Read a mapping TOML (a shipped name such as ``xbox360`` or a path); see mappings/README."""
    path = _mapping_path(name_or_path)
    src = str(path)
    if path.parent == MAPPINGS_DIR and Path(name_or_path) != path and not path.exists():
        raise MappingError(f"{name_or_path}: no such mapping: not a file, nor a shipped mapping "
                           f"({', '.join(available_mappings())})")
    doc = read_toml(path, MappingError,
                    missing=f"no such mapping (shipped: {', '.join(available_mappings())})")
    problems = []
    for key in doc:
        if key not in ("name", "description", "deadzone", "axes", "buttons"):
            problems.append(f"{src}: unknown key {key!r}")
    dz = doc.get("deadzone", 0.1)
    if isinstance(dz, bool) or not isinstance(dz, (int, float)) or not 0 <= dz < 1:
        problems.append(f"{src}: deadzone: expected a number in [0, 1), got {dz!r}")
        dz = 0.1
    mapping = Mapping(name=str(doc.get("name", path.stem)), deadzone=float(dz), source=src)
    for action, spec in section(doc, "axes", src, MappingError).items():
        where = f"{src}: [axes] {action}"
        if action not in ACTIONS:
            problems.append(f"{where}: unknown action (known: {', '.join(ACTIONS)})")
            continue
        specs = spec if isinstance(spec, list) else [spec]
        bindings = []
        for s in specs:
            if not isinstance(s, dict) or not isinstance(s.get("axis"), int) or isinstance(s.get("axis"), bool) \
                    or s["axis"] < 0:
                problems.append(f"{where}: expected {{axis = N, scale = k, trigger = false}}, got {s!r}")
                continue
            extra = set(s) - {"axis", "scale", "trigger"}
            if extra:
                problems.append(f"{where}: unknown key(s) {', '.join(sorted(extra))}")
            scale = s.get("scale", 1.0)
            if isinstance(scale, bool) or not isinstance(scale, (int, float)) or not math.isfinite(scale):
                problems.append(f"{where}: scale must be a number, got {scale!r}")
                continue
            trig = s.get("trigger", False)
            if not isinstance(trig, bool):
                problems.append(f"{where}: trigger must be true or false, got {trig!r}")
                continue
            bindings.append(AxisBinding(s["axis"], float(scale), trig))
        mapping.axes[action] = bindings
    for action, button in section(doc, "buttons", src, MappingError).items():
        where = f"{src}: [buttons] {action}"
        if action not in BUTTON_ACTIONS:
            problems.append(f"{where}: unknown action (known: {', '.join(BUTTON_ACTIONS)})")
        elif isinstance(button, bool) or not isinstance(button, int) or button < 0:
            problems.append(f"{where}: expected a button index >= 0, got {button!r}")
        elif button in mapping.buttons:
            problems.append(f"{where}: button {button} already bound to {mapping.buttons[button]}")
        else:
            mapping.buttons[button] = action
    if problems:
        raise MappingError("\n".join(problems))
    return mapping


@dataclass
class _Pad:
    instance_id: int
    name: str
    joystick: object = None
    axes: dict = field(default_factory=dict)
    seen: set = field(default_factory=set)      # axes that sent at least one motion event
    held: set = field(default_factory=set)      # HELD_BUTTON_ACTIONS whose button is down


def _open_pygame_joystick(device_index: int):
    if device_index == SCRIPT_DEVICE_INDEX:
        return ScriptedJoystick()
    import pygame

    js = pygame.joystick.Joystick(device_index)
    js.init()
    return js


class GamepadInput:
    """Pads (hot-plugged) and keyboard turned into :class:`OperatorCommand` (module docstring).

    ``open_joystick(device_index)`` returns an object with ``get_instance_id()``,
    ``get_name()``, ``get_numaxes()`` and ``get_axis(i)``; tests inject a fake.
    """

    def __init__(self, mapping: Mapping | None = None, open_joystick=_open_pygame_joystick,
                 keyboard: bool = True, log=print):
        import pygame

        self._pg = pygame
        self.mapping = mapping or load_mapping()
        self.open_joystick = open_joystick
        self.keyboard = keyboard
        self.log = log
        self.pads: dict[int, _Pad] = {}
        self.active: int | None = None
        self.keys_down: set[int] = set()
        self.rejected = 0           # non-finite axis values dropped
        codes = keymap.key_codes(keymap.LIVE)           # key code -> action
        by_action: dict[str, tuple] = {}
        for code, action in codes.items():
            by_action[action] = by_action.get(action, ()) + (code,)
        self._key_axes = {axis: (by_action[plus], by_action[minus])
                          for axis, (plus, minus) in keymap.KEY_AXES.items()}
        self._key_actions = {code: action for code, action in codes.items() if action in KEY_ACTIONS}
        self._key_menu = {code for code, action in codes.items() if action == "menu"}

    @property
    def connected(self) -> bool:
        return self.active is not None

    @property
    def pad_name(self) -> str:
        return self.pads[self.active].name if self.active is not None else ""

    # -- events ----------------------------------------------------------------------
    def handle(self, event) -> list[str]:
        """Update state from one pygame event; return the actions it triggers."""
        pg = self._pg
        t = event.type
        if t == pg.JOYDEVICEADDED:
            return self._added(event.device_index)
        if t == pg.JOYDEVICEREMOVED:
            return self._removed(event.instance_id)
        if t == pg.JOYAXISMOTION:
            pad = self.pads.get(event.instance_id)
            if pad is not None:
                v = float(event.value)
                if math.isfinite(v):
                    pad.axes[event.axis] = max(-1.0, min(1.0, v))
                    pad.seen.add(event.axis)
                else:
                    self.rejected += 1
            return []
        if t == pg.JOYBUTTONDOWN:
            if event.instance_id != self.active:
                return []
            action = self.mapping.buttons.get(event.button)
            if action in HELD_BUTTON_ACTIONS:
                self.pads[self.active].held.add(action)
                return []
            return ["toggle_heading_hold" if action == "heading_hold" else action] if action else []
        if t == pg.JOYBUTTONUP:
            pad = self.pads.get(event.instance_id)
            if pad is not None:
                pad.held.discard(self.mapping.buttons.get(event.button))
            return []
        if t == pg.KEYDOWN and self.keyboard:
            self.keys_down.add(event.key)
            action = self._key_actions.get(event.key)
            if event.key in self._key_menu:
                action = "menu"
            return [action] if action else []
        if t == pg.KEYUP and self.keyboard:
            self.keys_down.discard(event.key)
            return []
        if t == pg.QUIT:
            return ["quit"]
        return []

    def _added(self, device_index: int) -> list[str]:
        try:
            js = self.open_joystick(device_index)
        except Exception as exc:  # a pad that vanished again, or a bad driver
            self.log(f"gamepad {device_index}: cannot open ({exc})")
            return []
        iid = js.get_instance_id()
        if iid in self.pads:
            return []
        pad = _Pad(iid, js.get_name(), js)
        try:
            for i in range(js.get_numaxes()):
                pad.axes[i] = float(js.get_axis(i))
        except Exception:
            pass
        self.pads[iid] = pad
        if self.active is None:
            self.active = iid
            self.log(f"gamepad connected: {pad.name} (instance {iid}), mapping {self.mapping.name}")
            return ["pad_added"]
        self.log(f"gamepad {pad.name} (instance {iid}) connected; {self.pad_name} keeps driving")
        return []

    def _removed(self, instance_id: int) -> list[str]:
        pad = self.pads.pop(instance_id, None)
        if pad is None:
            return []
        if instance_id != self.active:
            return []
        self.active = None
        self.keys_down.clear()
        return ["pad_removed"]

    # -- command ---------------------------------------------------------------------
    def _axis_value(self, action: str) -> float:
        pad = self.pads.get(self.active)
        total = 0.0
        for b in self.mapping.axes.get(action, ()):
            raw = pad.axes.get(b.axis, 0.0)
            if b.trigger:
                # A trigger rests at -1; SDL may report 0 until its first event.
                v = (raw + 1.0) / 2.0 if b.axis in pad.seen else 0.0
                v = 0.0 if v <= self.mapping.deadzone else (v - self.mapping.deadzone) / (1 - self.mapping.deadzone)
            else:
                v = apply_deadzone(raw, self.mapping.deadzone)
            total += b.scale * v
        return max(-1.0, min(1.0, total))

    def _key_value(self, action: str) -> float:
        plus, minus = self._key_axes[action]
        return float(any(k in self.keys_down for k in plus)) - float(any(k in self.keys_down for k in minus))

    def _held_value(self, action: str) -> float:
        held = self.pads[self.active].held
        return float("winch_out" in held) - float("winch_in" in held)

    def command(self) -> OperatorCommand:
        """The operator's demand now: from the active pad, else from held keys."""
        if self.active is not None:
            value, winch = self._axis_value, self._held_value
        elif self.keyboard:
            value = winch = self._key_value
        else:
            return OperatorCommand()
        return OperatorCommand(surge=VOLT_MAX * value("surge"), sway=VOLT_MAX * value("sway"),
                               depth_rate=DEPTH_RATE * value("depth"),
                               orbit_rate=ORBIT_RATE * value("camera_orbit"),
                               height_rate=HEIGHT_RATE * value("camera_height"),
                               winch=winch("winch"))


#: what init_pygame_input found in the environment before it set its SDL variables
_ENV_BEFORE: dict[str, str | None] = {}
_ENV_SET = ("PYGAME_HIDE_SUPPORT_PROMPT", "SDL_JOYSTICK_ALLOW_BACKGROUND_EVENTS", "SDL_VIDEODRIVER")


def child_environment() -> dict:
    """The environment for a process this one starts (the window): the user's, without the
    variables :func:`init_pygame_input` set for this process's own headless pygame (a window
    started with SDL_VIDEODRIVER=dummy has no display)."""
    env = dict(os.environ)
    for name, value in _ENV_BEFORE.items():
        if value is None:
            env.pop(name, None)
        else:
            env[name] = value
    return env


def init_pygame_input(headless: bool) -> None:
    """Initialise pygame's event system and joysticks (dummy video when headless)."""
    if not _ENV_BEFORE:
        _ENV_BEFORE.update({name: os.environ.get(name) for name in _ENV_SET})
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    # Pads keep working while the viewer window, not ours, has the focus.
    os.environ.setdefault("SDL_JOYSTICK_ALLOW_BACKGROUND_EVENTS", "1")
    if headless:
        os.environ["SDL_VIDEODRIVER"] = "dummy"
    import pygame

    pygame.display.init()
    pygame.joystick.init()


# ---- scripted pads: a TOML list of timed pad events replayed through pygame's queue ----------
SCRIPT_DEVICE_INDEX = 1000   # device_index of the JOYDEVICEADDED a script posts
SCRIPT_INSTANCE_ID = 1000


class ScriptedJoystick:
    """The joystick object GamepadInput opens for a scripted pad (axes at rest).

    ``instance_id`` and ``numaxes`` let tests stand in several pads.
    """

    def __init__(self, name: str = "scripted pad", instance_id: int = SCRIPT_INSTANCE_ID,
                 numaxes: int = 6):
        self._name = name
        self._iid = instance_id
        self._n = numaxes

    def get_instance_id(self) -> int:
        return self._iid

    def get_name(self) -> str:
        return self._name

    def get_numaxes(self) -> int:
        return self._n

    def get_axis(self, i: int) -> float:
        return 0.0


@dataclass
class PadScript:
    """Timed pad events (simulation time); :meth:`due` posts those reached as pygame events.

    File format (``kaxan run --pad-script FILE``)::

        name = "ahead and dive"
        [[event]]  t = 0.0  connect = true        # JOYDEVICEADDED
        [[event]]  t = 0.5  axis = 1  value = -1.0  # JOYAXISMOTION (raw SDL axis, -1..1)
        [[event]]  t = 3.0  button = 1            # JOYBUTTONDOWN + JOYBUTTONUP
        [[event]]  t = 4.0  button_down = 5       # JOYBUTTONDOWN: held (the winch) ...
        [[event]]  t = 6.0  button_up = 5         # ... until JOYBUTTONUP
        [[event]]  t = 9.0  disconnect = true     # JOYDEVICEREMOVED
    """

    name: str
    events: list          # [(t, kind, value dict)], sorted by t
    source: str = "<script>"
    _next: int = 0

    def due(self, t: float) -> int:
        """Post every event with time <= t (to the pygame queue); return how many."""
        n = 0
        while self._next < len(self.events) and self.events[self._next][0] <= t + 1e-9:
            self._post(*self.events[self._next][1:])
            self._next += 1
            n += 1
        return n

    def replay(self, count: int) -> None:
        """Post the first ``count`` events again, from the start (a resumed attempt: the pad as it
        was at its checkpoint; the caller drops what the buttons did, which it restores itself)."""
        self._next = 0
        while self._next < min(count, len(self.events)):
            self._post(*self.events[self._next][1:])
            self._next += 1

    def _post(self, kind: str, v: dict) -> None:
        import pygame

        iid = SCRIPT_INSTANCE_ID
        if kind == "connect":
            pygame.event.post(pygame.event.Event(pygame.JOYDEVICEADDED, device_index=SCRIPT_DEVICE_INDEX))
        elif kind == "disconnect":
            pygame.event.post(pygame.event.Event(pygame.JOYDEVICEREMOVED, instance_id=iid))
        elif kind == "axis":
            pygame.event.post(pygame.event.Event(pygame.JOYAXISMOTION, instance_id=iid, joy=iid,
                                                 axis=v["axis"], value=v["value"]))
        elif kind == "button":
            for etype in (pygame.JOYBUTTONDOWN, pygame.JOYBUTTONUP):
                pygame.event.post(pygame.event.Event(etype, instance_id=iid, joy=iid, button=v["button"]))
        elif kind in ("button_down", "button_up"):
            etype = pygame.JOYBUTTONDOWN if kind == "button_down" else pygame.JOYBUTTONUP
            pygame.event.post(pygame.event.Event(etype, instance_id=iid, joy=iid, button=v["button"]))


def load_pad_script(path: str | Path) -> PadScript:
    """Read a pad script (see :class:`PadScript`); errors name the file and the event."""
    path = Path(path)
    src = str(path)
    doc = read_toml(path, MappingError, missing="no such pad script")
    problems, events = [], []
    for key in doc:
        if key not in ("name", "description", "event"):
            problems.append(f"{src}: unknown key {key!r}")
    last = -math.inf
    for i, e in enumerate(tables(doc, "event", src, MappingError), start=1):
        where = f"{src}: [[event]] #{i}"
        t = e.get("t") if isinstance(e, dict) else None
        if isinstance(t, bool) or not isinstance(t, (int, float)) or not math.isfinite(t) or t < 0:
            problems.append(f"{where}: t must be a time >= 0, got {t!r}")
            continue
        if t < last:
            problems.append(f"{where}: t = {t} is before the previous event ({last})")
        last = t
        keys = set(e) - {"t"}
        if keys == {"connect"} and e["connect"] is True:
            events.append((float(t), "connect", {}))
        elif keys == {"disconnect"} and e["disconnect"] is True:
            events.append((float(t), "disconnect", {}))
        elif keys == {"axis", "value"} and isinstance(e["axis"], int) and not isinstance(e["axis"], bool) \
                and e["axis"] >= 0 and isinstance(e["value"], (int, float)) and not isinstance(e["value"], bool) \
                and math.isfinite(e["value"]):
            events.append((float(t), "axis", {"axis": e["axis"], "value": float(e["value"])}))
        elif len(keys) == 1 and next(iter(keys)) in ("button", "button_down", "button_up") \
                and isinstance(e[next(iter(keys))], int) and not isinstance(e[next(iter(keys))], bool) \
                and e[next(iter(keys))] >= 0:
            kind = next(iter(keys))
            events.append((float(t), kind, {"button": e[kind]}))
        else:
            problems.append(f"{where}: expected one of connect = true, disconnect = true, "
                            f"axis = N + value = x, button = N, button_down = N, button_up = N; "
                            f"got {sorted(keys)}")
    if problems:
        raise MappingError("\n".join(problems))
    return PadScript(name=str(doc.get("name", path.stem)), events=events, source=src)
