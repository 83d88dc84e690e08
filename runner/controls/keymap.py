"""The one key map of the trainee application (the viewer window is the application).

Every key and pad control is listed once here; the window's F1 overlay, the README table and
the keyboard handling of :class:`kaxan.runner.controls.gamepad.GamepadInput` are all made from
:data:`BINDINGS`, and ``tests/test_keymap.py`` checks that no key means two things in one mode.

Modes: ``live`` (flying: ``kaxan run``) and ``replay`` (``kaxan view --replay``).  Menus (Esc,
the exercise picker, the debrief) are modal: while one is open the flight keys do nothing and
:data:`MENU_KEYS` move and choose (pad: d-pad or left stick, A chooses, B goes back).

Heading (thesis §3.3, §3.6.4, App. C.2).  The thesis maps the pad's x axis to thruster 3
(+-5 V) and gives thruster 3 to the heading PID while heading hold is on, so the x axis then
does nothing, and a new heading needs hold off -> turn -> hold on (psi_d := psi).  Here, with
heading hold ON the lateral stick / A-D turn the set-point psi_d at :data:`YAW_RATE` deg/s at
full deflection (the PID turns the ROV; psi_d is kept wrapped in (-180, 180] deg); with heading
hold OFF they command V3 = +-5 V exactly as App. C.2.  Switching hold on still takes the current
heading as psi_d (§3.6.4).
"""
from __future__ import annotations

from dataclasses import dataclass

#: deg/s of psi_d at full lateral deflection while heading hold is on
YAW_RATE = 20.0
VOLT_MAX = 5.0          # thesis App. C.2: +-5 V on thrusters 1-3
DEPTH_RATE = 0.6        # m/s of Z_d at full Z deflection (App. C.2: 0.6 * sample time)
ORBIT_RATE = 90.0       # deg/s camera orbit (App. C.2: 90 * sample time)
HEIGHT_RATE = 3.0       # m/s camera height (App. C.2: 3 * sample time)
WINCH_RATE = 0.5        # m/s of tether paid out or in while held (`kaxan run --system`)

LIVE, REPLAY = "live", "replay"


@dataclass(frozen=True)
class Binding:
    """One action: its keys (pygame key names), the pad control that does the same, where."""

    action: str
    keys: tuple
    label: str
    group: str
    pad: str = ""
    modes: tuple = (LIVE,)


BINDINGS: tuple[Binding, ...] = (
    # flight (the runner acts on these)
    Binding("surge+", ("w", "up"), "ahead: V1 = V2 = +5 V", "Flight", "left stick up"),
    Binding("surge-", ("s", "down"), "astern: V1 = V2 = -5 V", "Flight", "left stick down"),
    Binding("sway-", ("a", "left"), f"left: psi_d -{YAW_RATE:g}°/s (hold on), V3 -5 V (off)", "Flight",
            "left stick left"),
    Binding("sway+", ("d", "right"), f"right: psi_d +{YAW_RATE:g}°/s (hold on), V3 +5 V (off)", "Flight",
            "left stick right"),
    Binding("depth+", ("f", "page down"), "deeper: Z_d + 0.6 m/s", "Flight", "right trigger"),
    Binding("depth-", ("r", "page up"), "shallower: Z_d - 0.6 m/s",
            "Flight", "left trigger"),
    Binding("toggle_heading_hold", ("h",), "heading hold on/off (on: psi_d := psi)", "Flight",
            "B / circle"),
    Binding("resume", ("return",), "after FAILSAFE: take over (the keyboard; after a controller failed)",
            "Flight", "left stick press, or plug in again"),
    Binding("rewind", ("backspace",), "rewind to the last checkpoint", "Flight", "X / square"),
    Binding("winch_out", ("o",), f"tether winch: pay out {WINCH_RATE:g} m/s (held)", "Flight", "RB / R1"),
    Binding("winch_in", ("i",), f"tether winch: pay in {WINCH_RATE:g} m/s (held)", "Flight", "LB / L1"),
    # camera (orbit view; the runner integrates the thesis' rates and streams them back)
    Binding("orbit-", ("q",), "orbit camera left 90°/s", "Camera", "right stick left", (LIVE, REPLAY)),
    Binding("orbit+", ("e",), "orbit camera right 90°/s", "Camera", "right stick right", (LIVE, REPLAY)),
    Binding("height-", ("t",), "camera up 3 m/s", "Camera", "right stick up", (LIVE, REPLAY)),
    Binding("height+", ("g",), "camera down 3 m/s", "Camera", "right stick down", (LIVE, REPLAY)),
    Binding("reset_camera", ("c",), "reset the camera (45°, 3 m above)", "Camera", "A / cross",
            (LIVE, REPLAY)),
    # the window
    Binding("next_view", ("v", "tab"), "next view: orbit, front camera, split, sonar", "View", "Y / triangle",
            (LIVE, REPLAY)),
    Binding("view_orbit", ("1",), "orbit view", "View", "", (LIVE, REPLAY)),
    Binding("view_front", ("2",), "front-camera view", "View", "", (LIVE, REPLAY)),
    Binding("view_split", ("3",), "split view", "View", "", (LIVE, REPLAY)),
    Binding("view_sonar", ("4",), "forward-looking sonar view", "View", "", (LIVE, REPLAY)),
    Binding("help", ("f1",), "this help", "View", "Back / share", (LIVE, REPLAY)),
    Binding("toggle_hud", ("f2",), "HUD on/off", "View", "", (LIVE, REPLAY)),
    Binding("screenshot", ("f12",), "save a screenshot (PNG)", "View", "", (LIVE, REPLAY)),
    Binding("pause", ("p", "break"), "pause / resume (simulated time stops)", "Session", ""),
    Binding("menu", ("escape",), "menu: resume, restart, exercise list, quit", "Session",
            "Start / options", (LIVE, REPLAY)),
    # replay
    Binding("replay_pause", ("space", "p", "break"), "pause / play", "Replay", "", (REPLAY,)),
    Binding("faster", ("+", "=", "[+]", "]"), "faster", "Replay", "", (REPLAY,)),
    Binding("slower", ("-", "[-]", "["), "slower", "Replay", "", (REPLAY,)),
    Binding("seek+", (".",), "5 s ahead", "Replay", "", (REPLAY,)),
    Binding("seek-", (",",), "5 s back", "Replay", "", (REPLAY,)),
    Binding("next_event", ("n",), "jump to the next event", "Replay", "", (REPLAY,)),
    Binding("previous_event", ("b",), "jump to the previous event", "Replay", "", (REPLAY,)),
    Binding("replay_start", ("home",), "back to the start", "Replay", "", (REPLAY,)),
)

#: keys inside a menu (modal): move, choose, back
MENU_KEYS = {"up": ("up", "w"), "down": ("down", "s"), "choose": ("return", "enter", "space"),
             "back": ("escape",)}
#: mouse in the 3D view (not keys; shown in the help)
MOUSE_HELP = (("drag", "orbit camera offset"), ("wheel", "zoom"))

#: the continuous flight/camera axes driven by key pairs: name -> (plus action, minus action)
KEY_AXES = {"surge": ("surge+", "surge-"), "sway": ("sway+", "sway-"), "depth": ("depth+", "depth-"),
            "camera_orbit": ("orbit+", "orbit-"), "camera_height": ("height+", "height-"),
            "winch": ("winch_out", "winch_in")}
#: actions the runner acts on (the window forwards them on the control channel)
RUNNER_ACTIONS = ("toggle_heading_hold", "reset_camera", "resume", "rewind", "pad_added",
                  "pad_removed", "pause", "unpause", "restart", "quit", "pick", "menu_list")


def bindings(mode: str = LIVE) -> list[Binding]:
    return [b for b in BINDINGS if mode in b.modes]


def by_action(action: str) -> Binding:
    for b in BINDINGS:
        if b.action == action:
            return b
    raise KeyError(action)


def key_table(mode: str = LIVE) -> dict[str, str]:
    """pygame key name -> action in ``mode`` (raises ValueError on a key bound twice)."""
    table: dict[str, str] = {}
    for b in bindings(mode):
        for key in b.keys:
            if key in table:
                raise ValueError(f"key {key!r} bound to both {table[key]} and {b.action} in {mode} mode")
            table[key] = b.action
    return table


def key_codes(mode: str = LIVE) -> dict[int, str]:
    """pygame key code -> action (needs pygame)."""
    import pygame

    return {pygame.key.key_code(name): action for name, action in key_table(mode).items()}


def pretty_key(name: str) -> str:
    special = {"up": "Up", "down": "Down", "left": "Left", "right": "Right", "page up": "PgUp", "page down": "PgDn",
               "return": "Enter", "escape": "Esc", "backspace": "Backspace", "break": "Pause",
               "space": "Space", "tab": "Tab", "home": "Home", "[+]": "keypad +", "[-]": "keypad -"}
    if name in special:
        return special[name]
    return name.upper() if len(name) <= 3 else name.title()


def help_rows(mode: str = LIVE) -> list[tuple[str, str, str, str]]:
    """(group, keys, pad, what it does) for the F1 overlay and the README."""
    rows = []
    for b in bindings(mode):
        rows.append((b.group, " / ".join(pretty_key(k) for k in b.keys), b.pad, b.label))
    return rows


def markdown_table(mode: str = LIVE) -> str:
    """The key map as a Markdown table (README: `python -m kaxan.runner.controls.keymap`)."""
    lines = ["| group | keys | pad (Xbox 360 layout) | action |", "|---|---|---|---|"]
    for group, keys, pad, label in help_rows(mode):
        lines.append(f"| {group} | {keys} | {pad} | {label} |")
    return "\n".join(lines)


if __name__ == "__main__":
    print(markdown_table(LIVE))
    print()
    print(markdown_table(REPLAY))
