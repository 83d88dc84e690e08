"""The instructor's commands to a running simulation: wire format, words, schedule, discovery.

``kaxan run`` listens for an instructor console on a second local TCP port (default
127.0.0.1:47802, ``kaxan run --instructor HOST:PORT``), apart from the window's control
channel (:mod:`kaxan.runner.formats.control`): it is there in every run, with or without a
window, at a port a console can find, and it speaks only this vocabulary, behind a token.
Framing is the control channel's: one JSON object per line (UTF-8, at most :data:`MAX_LINE`
bytes), every message with a ``type``.

console -> runner
    ``hello``    {version, role: "instructor", token}: first, within :data:`HELLO_TIMEOUT` s;
                 a wrong or missing token gets ``refused`` and the connection is closed
    ``command``  {id, command, ...fields}: one of :data:`COMMANDS` (fields below)
runner -> console
    ``welcome``  {version, run: {name, scenario, mode, step, fault_inputs, contact, save_state}}
    ``reply``    {id, ok: true, t, text} -- done at simulated time t (the event's text) --
                 or {id, ok: false, error}: refused, nothing changed
    ``state``    the run as the console shows it, about :data:`STATE_RATE` times a second
                 (see ``kaxan.runner.live.instructor``)
    ``error``    {error}: a line that is not a message (not JSON, too long, ...)
    ``refused``  {error}: the connection is closed after it (wrong token, flood, too many errors)
    ``bye``      {reason}: the run ended

Commands (``command`` and its fields; the words of ``kaxan instructor`` in brackets)::

    current   speed [m/s] 0..2, towards_deg (compass direction it flows to), ramp [s] 0..600
              (default 10: the current changes linearly over that much simulated time)
                                                    [current 0.4 90 [RAMP]]
    fault     thruster 1..4, mode efficiency (value 0..1) | stuck (value true/false) |
              reversed (value true/false) | clear   [fault 3 efficiency 0.2] [fault 2 stuck]
    bias      sensor depth (value [m] -10..10) | heading (value [deg] -180..180), seen by the
              PIDs and on the pilot's HUD, not by the plant   [bias depth 0.5] [bias heading -10]
    pad_loss  on true/false: the trainee's pad stops reaching the ROV (failsafe) [padloss on]
    freeze    on true/false: simulated time stops (the trainee cannot resume) [freeze on]
    teleport  x, y [m], z [m] >= 0 and above the seabed, heading_deg (optional): the ROV is put
              there at rest, set-points with it   [teleport 0 0 5 90]
    reset     back to the start of the attempt (the t = 0 checkpoint)   [reset]
    fog       distance [m] 2..500 (where the fog becomes opaque), or null: the scene's own
              [fog 12] [fog default]
    sensor    sensor depth | heading | altimeter | dvl, mode fail | stuck | ok (back to the
              scenario's figures) | bias | noise | dropout | drift (heading, deg/min) | range
              (altimeter, dvl: m), value for the last five (depth, altimeter [m], heading [deg],
              dvl [m/s]; dropout 0..1): the pilot's instruments (kaxan.runner.training.sensors)
              [sensor dvl fail] [sensor heading drift 2] [sensor altimeter range 5]
    mark      text (1..200 characters, no control characters or "|"): a note in the telemetry
              [mark "trainee lost the leg"]
    status    nothing changes: the reply and the next ``state`` message  [status]

Every command but ``status`` lands in the telemetry as an event (kind ``inject``, or
``mark``) on the row of the step that first runs with it.  A scenario schedules the same
commands in ``[[inject]]`` tables: ``t`` [s of simulated time] plus the fields above
(:func:`parse_schedule`; not ``freeze``, ``reset`` or ``status``, which need a person).

Discovery: the runner writes ``instructor-PORT.json`` ({host, port, token, pid}, mode 0600) to
:func:`discovery_dir` ($KAXAN_RUNTIME_DIR, else $XDG_RUNTIME_DIR/kaxan, else ~/.cache/kaxan), so
a console of the same user finds the token; $KAXAN_INSTRUCTOR_TOKEN fixes the token of a run
(and is what a console uses first).
"""
from __future__ import annotations

import json
import math
import os
import shlex
from dataclasses import dataclass, field
from pathlib import Path

from ..common.angles import compass_reading
from ..common.errors import InputError

VERSION = 1
DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 47802
MAX_LINE = 4096            # bytes: a command is under 300
HELLO_TIMEOUT = 5.0        # s for a new connection to send its hello
MAX_CONSOLES = 4           # connections at once (more are closed at accept)
MAX_MESSAGES_PER_SECOND = 50   # per connection; a flood beyond that is refused and closed
MAX_ERRORS = 20            # unreadable lines or refused commands before the connection is closed
STATE_RATE = 5.0           # Hz of ``state`` messages
TOKEN_ENV = "KAXAN_INSTRUCTOR_TOKEN"

CURRENT_MAX = 2.0          # m/s: twice the KAXAN's top speed
RAMP_MAX = 600.0           # s
RAMP_DEFAULT = 10.0        # s
DEPTH_BIAS_MAX = 10.0      # m
HEADING_BIAS_MAX = 180.0   # deg
FOG_RANGE = (2.0, 500.0)   # m
POSITION_MAX = 1000.0      # m from the origin (x, y)
MARK_MAX = 200             # characters
THRUSTERS = (1, 2, 3, 4)
FAULT_MODES = ("efficiency", "stuck", "reversed", "clear")
SENSORS = ("depth", "heading")
#: the pilot's instruments (kaxan.runner.formats.sensors.SENSORS) and what `sensor` does to them
INSTRUMENTS = ("depth", "heading", "altimeter", "dvl")
INSTRUMENT_MODES = ("fail", "stuck", "ok", "bias", "noise", "dropout", "drift", "range")
INSTRUMENT_UNITS = {"depth": "m", "heading": "deg", "altimeter": "m", "dvl": "m/s"}
INSTRUMENT_LIMITS = {"bias": {"depth": 100.0, "heading": 180.0, "altimeter": 100.0, "dvl": 10.0},
                     "noise": {"depth": 10.0, "heading": 180.0, "altimeter": 10.0, "dvl": 10.0}}
DRIFT_MAX = 60.0           # deg/min
RANGE_MAX = 1000.0         # m

#: command -> (fields: name -> kind, help line).  Kinds: number, bool, int, str, choice.
COMMANDS: dict[str, str] = {
    "current": "current SPEED TOWARDS_DEG [RAMP_S]   sea current (m/s, compass deg it flows to), ramped",
    "fault": "fault N efficiency 0..1 | fault N stuck [on|off] | fault N reversed [on|off] | fault N clear",
    "bias": "bias depth METRES | bias heading DEGREES   sensor bias seen by the PIDs and the HUD",
    "pad_loss": "padloss [on|off]   the trainee's pad stops reaching the ROV (failsafe)",
    "freeze": "freeze [on|off]   stop simulated time (the trainee cannot resume it)",
    "teleport": "teleport X Y Z [HEADING_DEG]   put the ROV there, at rest",
    "reset": "reset   back to the start of the attempt (t = 0)",
    "fog": "fog METRES | fog default   visibility in the window",
    "sensor": "sensor depth|heading|altimeter|dvl fail|stuck|ok|bias V|noise V|dropout P|drift DEG_PER_MIN|range M"
              "   the pilot's instruments",
    "mark": "mark TEXT   a note in the telemetry",
    "status": "status   print the run's state (changes nothing)",
}
#: the words typed for a command where they differ from its wire name
WORDS = {"padloss": "pad_loss", "pad-loss": "pad_loss", "pad_loss": "pad_loss"}
#: commands a scenario's [[inject]] schedule may not hold (they need a person at the console)
NOT_SCHEDULED = ("freeze", "reset", "status")

_FIELDS = {
    "current": {"speed", "towards_deg", "ramp"},
    "fault": {"thruster", "mode", "value"},
    "bias": {"sensor", "value"},
    "pad_loss": {"on"},
    "freeze": {"on"},
    "teleport": {"x", "y", "z", "heading_deg"},
    "reset": set(),
    "fog": {"distance"},
    "sensor": {"sensor", "mode", "value"},
    "mark": {"text"},
    "status": set(),
}
_ENVELOPE = {"type", "id", "command"}


class CommandError(InputError, ValueError):
    """A command that cannot be carried out as given; the message says which field and why."""


@dataclass
class Command:
    """A checked command: ``name`` (a key of :data:`COMMANDS`) and its fields in SI units
    (speed m/s, angles rad except the ``*_deg`` fields kept for the text, times s)."""

    name: str
    values: dict = field(default_factory=dict)

    @property
    def kind(self) -> str:
        """The telemetry event kind of this command."""
        return "mark" if self.name == "mark" else "inject"

    def text(self) -> str:
        """What the telemetry's event says (without the source)."""
        v = self.values
        n = self.name
        if n == "current":
            return (f"current {v['speed']:.2f} m/s towards {compass_reading(v['towards_deg'])}°"
                    + (f" over {v['ramp']:g} s" if v["ramp"] > 0 else " at once"))
        if n == "fault":
            mode = v["mode"]
            if mode == "efficiency":
                return f"thruster {v['thruster']} efficiency {v['value']:.2f}"
            if mode == "clear":
                return f"thruster {v['thruster']} healthy again"
            return f"thruster {v['thruster']} {mode}" + ("" if v["value"] else " off")
        if n == "bias":
            if v["sensor"] == "depth":
                return f"depth sensor bias {v['value']:+.2f} m"
            return f"heading sensor bias {math.degrees(v['value']):+.1f}°"
        if n == "pad_loss":
            return "pad link lost (failsafe)" if v["on"] else "pad link back"
        if n == "freeze":
            return "frozen" if v["on"] else "unfrozen"
        if n == "teleport":
            head = f", heading {compass_reading(v['heading_deg'])}°" if v.get("heading_deg") is not None else ""
            return f"teleport to x {v['x']:.2f} m, y {v['y']:.2f} m, z {v['z']:.2f} m{head}"
        if n == "reset":
            return "reset to the start"
        if n == "fog":
            return "fog as the scene has it" if v["distance"] is None else f"fog: {v['distance']:g} m visibility"
        if n == "sensor":
            name, mode = v["sensor"], v["mode"]
            if mode in ("fail", "stuck"):
                return f"{name} sensor {'failed' if mode == 'fail' else 'stuck'}"
            if mode == "ok":
                return f"{name} sensor healthy again"
            if mode == "dropout":
                return f"{name} sensor loses {v['value'] * 100:g} % of its samples"
            if mode == "drift":
                return f"heading sensor drifts {math.degrees(v['value']) * 60:+g}°/min"
            if mode == "range":
                return f"{name} range {v['value']:g} m"
            unit = INSTRUMENT_UNITS[name]
            shown = math.degrees(v["value"]) if name == "heading" else v["value"]
            return f"{name} sensor {mode} {shown:+g} {unit}" if mode == "bias" else f"{name} sensor {mode} {shown:g} {unit}"
        if n == "mark":
            return v["text"]
        return "status"

    def message(self, msg_id: int | None = None) -> dict:
        """The wire message of this command (inverse of :func:`parse_command`)."""
        out = {"type": "command", "command": self.name}
        if msg_id is not None:
            out["id"] = msg_id
        for key, value in self.values.items():
            if key == "value" and self.name == "bias" and self.values["sensor"] == "heading":
                value = math.degrees(value)
            if key == "value" and self.name == "sensor" and value is not None:
                if self.values["mode"] == "drift":
                    value = math.degrees(value) * 60.0
                elif self.values["sensor"] == "heading" and self.values["mode"] in ("bias", "noise"):
                    value = math.degrees(value)
            out[key] = value
        return out


def _number(name: str, cmd: str, v, lo: float, hi: float) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise CommandError(f"{cmd}: {name} must be a number, got {_show(v)}")
    v = float(v)
    if not math.isfinite(v):
        raise CommandError(f"{cmd}: {name} must be finite, got {v}")
    if not lo <= v <= hi:
        raise CommandError(f"{cmd}: {name} = {v:g} out of range {lo:g}..{hi:g}")
    return v


def _bool(name: str, cmd: str, v) -> bool:
    if not isinstance(v, bool):
        raise CommandError(f"{cmd}: {name} must be true or false, got {_show(v)}")
    return v


def _show(v, limit: int = 40) -> str:
    text = json.dumps(v) if isinstance(v, (str, int, float, bool, type(None))) else type(v).__name__
    return text if len(text) <= limit else text[:limit] + "..."


def parse_command(msg) -> Command:
    """A ``command`` message (a dict) -> :class:`Command`, or :class:`CommandError` saying what
    is wrong (unknown command, unknown or missing field, wrong type, out of range)."""
    if not isinstance(msg, dict):
        raise CommandError(f"a command must be a JSON object, got {_show(msg)}")
    name = msg.get("command")
    if not isinstance(name, str):
        raise CommandError(f"no command name (\"command\": one of {', '.join(COMMANDS)})")
    name = WORDS.get(name, name)
    if name not in COMMANDS:
        raise CommandError(f"unknown command {_show(name)} (known: {', '.join(COMMANDS)})")
    extra = sorted(set(msg) - _ENVELOPE - _FIELDS[name])
    if extra:
        raise CommandError(f"{name}: unknown field(s) {', '.join(_show(e) for e in extra)} "
                           f"(it takes {', '.join(sorted(_FIELDS[name])) or 'none'})")

    def need(key):
        if key not in msg:
            raise CommandError(f"{name}: {key} missing")
        return msg[key]

    v: dict = {}
    if name == "current":
        v["speed"] = _number("speed", name, need("speed"), 0.0, CURRENT_MAX)
        v["towards_deg"] = _number("towards_deg", name, need("towards_deg"), -1e6, 1e6) % 360.0
        v["ramp"] = _number("ramp", name, msg.get("ramp", RAMP_DEFAULT), 0.0, RAMP_MAX)
    elif name == "fault":
        thruster = need("thruster")
        if isinstance(thruster, bool) or not isinstance(thruster, int) or thruster not in THRUSTERS:
            raise CommandError(f"fault: thruster must be 1, 2, 3 or 4, got {_show(thruster)}")
        v["thruster"] = thruster
        mode = need("mode")
        if mode not in FAULT_MODES:
            raise CommandError(f"fault: mode must be one of {', '.join(FAULT_MODES)}, got {_show(mode)}")
        v["mode"] = mode
        if mode == "efficiency":
            v["value"] = _number("value", name, need("value"), 0.0, 1.0)
        elif mode in ("stuck", "reversed"):
            v["value"] = _bool("value", name, msg.get("value", True))
        elif "value" in msg:
            raise CommandError("fault: clear takes no value")
    elif name == "bias":
        sensor = need("sensor")
        if sensor not in SENSORS:
            raise CommandError(f"bias: sensor must be depth or heading, got {_show(sensor)}")
        v["sensor"] = sensor
        if sensor == "depth":
            v["value"] = _number("value", name, need("value"), -DEPTH_BIAS_MAX, DEPTH_BIAS_MAX)
        else:
            v["value"] = math.radians(_number("value", name, need("value"), -HEADING_BIAS_MAX, HEADING_BIAS_MAX))
    elif name in ("pad_loss", "freeze"):
        v["on"] = _bool("on", name, msg.get("on", True))
    elif name == "teleport":
        v["x"] = _number("x", name, need("x"), -POSITION_MAX, POSITION_MAX)
        v["y"] = _number("y", name, need("y"), -POSITION_MAX, POSITION_MAX)
        v["z"] = _number("z", name, need("z"), 0.0, POSITION_MAX)
        h = msg.get("heading_deg")
        v["heading_deg"] = None if h is None else _number("heading_deg", name, h, -1e6, 1e6) % 360.0
    elif name == "fog":
        d = need("distance")
        v["distance"] = None if d is None else _number("distance", name, d, *FOG_RANGE)
    elif name == "sensor":
        sensor = need("sensor")
        if sensor not in INSTRUMENTS:
            raise CommandError(f"sensor: sensor must be one of {', '.join(INSTRUMENTS)}, got {_show(sensor)}")
        mode = need("mode")
        if mode not in INSTRUMENT_MODES:
            raise CommandError(f"sensor: mode must be one of {', '.join(INSTRUMENT_MODES)}, got {_show(mode)}")
        v["sensor"], v["mode"] = sensor, mode
        if mode in ("fail", "stuck", "ok"):
            if msg.get("value") is not None:
                raise CommandError(f"sensor: {mode} takes no value")
        elif mode == "drift":
            if sensor != "heading":
                raise CommandError("sensor: only the heading sensor drifts")
            v["value"] = math.radians(_number("value", name, need("value"), -DRIFT_MAX, DRIFT_MAX)) / 60.0
        elif mode == "range":
            if sensor not in ("altimeter", "dvl"):
                raise CommandError("sensor: only the altimeter and the dvl have a range")
            v["value"] = _number("value", name, need("value"), 0.0, RANGE_MAX)
        elif mode == "dropout":
            v["value"] = _number("value", name, need("value"), 0.0, 1.0)
        else:                                   # bias, noise
            limit = INSTRUMENT_LIMITS[mode][sensor]
            value = _number("value", name, need("value"), 0.0 if mode == "noise" else -limit, limit)
            v["value"] = math.radians(value) if sensor == "heading" else value
    elif name == "mark":
        text = need("text")
        if not isinstance(text, str):
            raise CommandError(f"mark: text must be a string, got {_show(text)}")
        text = text.strip()
        if not 1 <= len(text) <= MARK_MAX:
            raise CommandError(f"mark: text must have 1..{MARK_MAX} characters, got {len(text)}")
        if any(ord(c) < 32 or ord(c) == 127 for c in text) or "|" in text:
            raise CommandError("mark: text may not hold control characters or '|' "
                               "(it separates the events of a telemetry row)")
        v["text"] = text
    return Command(name, v)


# -- words: the command line of `kaxan instructor` and of its console ------------------------------
_ON = {"on": True, "true": True, "yes": True, "1": True, "off": False, "false": False, "no": False, "0": False}


def _word_number(word: str, what: str, cmd: str) -> float:
    try:
        v = float(word)
    except ValueError:
        raise CommandError(f"{cmd}: {what} must be a number, got {word!r}") from None
    if not math.isfinite(v):
        raise CommandError(f"{cmd}: {what} must be finite, got {word!r}")
    return v


def _word_on(words: list[str], cmd: str, default: bool = True) -> bool:
    if not words:
        return default
    if len(words) > 1 or words[0].lower() not in _ON:
        raise CommandError(f"{cmd}: expected on or off, got {' '.join(words)!r}")
    return _ON[words[0].lower()]


def command_from_words(words) -> Command:
    """``["current", "0.4", "90"]`` (or one string, split like a shell) -> a checked Command."""
    if isinstance(words, str):
        try:
            words = shlex.split(words)
        except ValueError as exc:
            raise CommandError(f"cannot read the command: {exc}") from None
    words = list(words)
    if not words:
        raise CommandError(f"no command (known: {', '.join(_typed(c) for c in COMMANDS)})")
    head, rest = words[0].lower(), words[1:]
    name = WORDS.get(head, head)
    if name not in COMMANDS:
        raise CommandError(f"unknown command {head!r} (known: {', '.join(_typed(c) for c in COMMANDS)})")
    usage = f"usage: {COMMANDS[name].split('   ')[0]}"
    msg: dict = {"command": name}

    def count(lo, hi):
        if not lo <= len(rest) <= hi:
            raise CommandError(f"{_typed(name)}: {usage}")

    if name == "current":
        count(2, 3)
        msg["speed"] = _word_number(rest[0], "speed", name)
        msg["towards_deg"] = _word_number(rest[1], "direction", name)
        if len(rest) == 3:
            msg["ramp"] = _word_number(rest[2], "ramp", name)
    elif name == "fault":
        count(2, 3)
        try:
            msg["thruster"] = int(rest[0])
        except ValueError:
            raise CommandError(f"fault: thruster must be 1, 2, 3 or 4, got {rest[0]!r}") from None
        msg["mode"] = rest[1].lower()
        if msg["mode"] == "efficiency":
            count(3, 3)
            msg["value"] = _word_number(rest[2], "efficiency", name)
        elif msg["mode"] in ("stuck", "reversed"):
            msg["value"] = _word_on(rest[2:], name)
        elif len(rest) > 2:
            raise CommandError(f"fault: {usage}")
    elif name == "bias":
        count(2, 2)
        msg["sensor"] = rest[0].lower()
        msg["value"] = _word_number(rest[1], "bias", name)
    elif name in ("pad_loss", "freeze"):
        count(0, 1)
        msg["on"] = _word_on(rest, _typed(name))
    elif name == "teleport":
        count(3, 4)
        for key, word in zip(("x", "y", "z", "heading_deg"), rest):
            msg[key] = _word_number(word, key, name)
    elif name == "fog":
        count(1, 1)
        msg["distance"] = None if rest[0].lower() in ("default", "off", "none") else \
            _word_number(rest[0], "distance", name)
    elif name == "sensor":
        count(2, 3)
        msg["sensor"], msg["mode"] = rest[0].lower(), rest[1].lower()
        if len(rest) == 3:
            msg["value"] = _word_number(rest[2], "value", name)
        elif msg["mode"] in ("bias", "noise", "dropout", "drift", "range"):
            raise CommandError(f"sensor: {msg['mode']} needs a value ({usage})")
    elif name == "mark":
        if not rest:
            raise CommandError(f"mark: {usage}")
        msg["text"] = " ".join(rest)
    else:
        count(0, 0)
    return parse_command(msg)


def _typed(name: str) -> str:
    return "padloss" if name == "pad_loss" else name


# -- the scenario's schedule ----------------------------------------------------------------------
@dataclass
class ScheduledInject:
    t: float
    command: Command


def parse_schedule(entries, source: str, problems: list) -> list[ScheduledInject]:
    """The ``[[inject]]`` tables of a scenario -> ScheduledInject list in time order;
    problems are appended as ``file: [[inject]] #i key: why``."""
    out = []
    for i, entry in enumerate(entries, start=1):
        where = f"{source}: [[inject]] #{i}"
        if not isinstance(entry, dict):
            problems.append(f"{where}: must be a table")
            continue
        t = entry.get("t")
        if isinstance(t, bool) or not isinstance(t, (int, float)) or not math.isfinite(t) or t < 0:
            problems.append(f"{where} t: expected a time >= 0 s, got {t!r}")
            continue
        body = {k: v for k, v in entry.items() if k != "t"}
        if "type" in body or "id" in body:
            problems.append(f"{where}: type and id are not scenario keys")
            continue
        name = WORDS.get(body.get("command"), body.get("command"))
        if name in NOT_SCHEDULED:
            problems.append(f"{where} command: {name} cannot be scheduled (it needs a person at the console)")
            continue
        try:
            cmd = parse_command(body)
        except CommandError as exc:
            problems.append(f"{where}: {exc}")
            continue
        out.append(ScheduledInject(float(t), cmd))
    out.sort(key=lambda s: s.t)
    return out


# -- discovery --------------------------------------------------------------------------------------
def discovery_dir() -> Path:
    """Where a run leaves its address and token for the consoles of the same user:
    $KAXAN_RUNTIME_DIR, else $XDG_RUNTIME_DIR/kaxan (a per-user tmpfs), else ~/.cache/kaxan."""
    own = os.environ.get("KAXAN_RUNTIME_DIR")
    if own:
        return Path(own)
    base = os.environ.get("XDG_RUNTIME_DIR")
    return (Path(base) if base else Path.home() / ".cache") / "kaxan"


def discovery_file(port: int) -> Path:
    return discovery_dir() / f"instructor-{int(port)}.json"


def write_discovery(host: str, port: int, token: str) -> Path | None:
    """Write {host, port, token, pid} for the consoles (mode 0600); None if it cannot be written
    (the token printed at start still works)."""
    path = discovery_file(port)
    try:
        path.parent.mkdir(parents=True, exist_ok=True, mode=0o700)
        tmp = path.with_name(path.name + f".{os.getpid()}.tmp")
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            json.dump({"host": host, "port": int(port), "token": token, "pid": os.getpid()}, f)
        os.replace(tmp, path)
        return path
    except OSError:
        return None


def read_discovery(port: int) -> dict | None:
    """The discovery record of a run on ``port`` if one is there and its process lives."""
    path = discovery_file(port)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or not isinstance(data.get("token"), str):
        return None
    pid = data.get("pid")
    if isinstance(pid, int) and pid > 0:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return None
        except PermissionError:
            pass
    return data


def remove_discovery(port: int) -> None:
    path = discovery_file(port)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        if isinstance(data, dict) and data.get("pid") == os.getpid():
            path.unlink()
    except (OSError, ValueError):
        pass
