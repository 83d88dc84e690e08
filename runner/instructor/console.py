"""The instructor's terminal UI (prompt_toolkit): the run's live state, the injects, the events,
and a command line with completion and history.

Usage::

    Console("127.0.0.1", 47802, token=None).run()        # until F10 / Ctrl-C / "quit"

Screen, top to bottom: a title bar (run, address, link), the RUN panel (time, state, input,
position, depth and heading with their set-points and what the sensors say, altitude and
contact, the current, the exercise) beside the INJECTS panel (per thruster: efficiency,
stuck, reversed, voltage, thrust; sensor biases; pad link; fog), the last events of the run,
the console's own messages (replies, refusals), the command line and a key line.  Commands
are the words of ``kaxan instructor`` (:func:`kaxan.runner.formats.instructor.command_from_words`);
``help`` lists them.  Keys: F2 freeze on/off, F3 pad loss on/off, F4 types ``mark ``, F5
status, F10 or Ctrl-C quits (the run goes on).  When the run ends the console says so and
connects again to the next run on the same port.
"""
from __future__ import annotations

import asyncio
import time

from ..common.angles import compass_reading
from ..formats.instructor import COMMANDS, CommandError, command_from_words
from .client import ConsoleError, InstructorClient

RECONNECT_EVERY = 2.0        # s between connection attempts while no run answers
POLL_EVERY = 0.05            # s between reads of the connection


def _f(v, spec: str, none: str = "--") -> str:
    return none if v is None else format(v, spec)


def run_lines(s: dict) -> list[tuple[str, str]]:
    """The RUN panel: (style, text) lines of a ``state`` message."""
    if not s:
        return [("class:dim", "no state yet")]
    state = s.get("state", "?").upper()
    style = {"RUNNING": "class:good", "PAUSED": "class:warn", "FROZEN": "class:bad",
             "PASSED": "class:good", "FAILED": "class:bad"}.get(state, "")
    src = "FAILSAFE: " + s.get("failsafe_reason", "") if s.get("failsafe") else (s.get("input") or "").upper()
    bias = s.get("bias") or {}
    lines = [(style, f"t {_f(s.get('t'), '8.2f')} s   {state}   input {src}"),
             ("", f"x {_f(s.get('x'), '7.2f')}  y {_f(s.get('y'), '7.2f')}  z {_f(s.get('z'), '6.2f')} m   "
                  f"speed {_f(s.get('speed'), '4.2f')} m/s")]
    z, zb = s.get("z"), bias.get("depth") or 0.0
    hdg, hb = s.get("heading"), bias.get("heading") or 0.0
    lines.append(("", f"depth hold {'ON ' if s.get('depth_hold') else 'off'}  Z_d {_f(s.get('depth_ref'), '6.2f')} m"))
    lines.append(("", f"heading {compass_reading(hdg)}°  hold {'ON ' if s.get('heading_hold') else 'off'}  "
                      f"psi_d {compass_reading(s.get('heading_ref'))}°"))
    if zb or hb:
        lines.append(("class:warn", f"the trainee's gauges read depth {_f(None if z is None else z + zb, '.2f')} m, "
                                    f"heading {compass_reading(None if hdg is None else hdg + hb)}° (bias)"))
    c = s.get("contact") or {}
    touching = [w for w, on in (("SEABED", c.get("seabed")), ("PLATFORM LEG", c.get("structure"))) if on]
    force = max((f for f in (c.get("seabed_force"), c.get("structure_force")) if f is not None), default=None)
    contact = ("CONTACT " + " + ".join(touching) + (f" {force:.0f} N" if force is not None else "")) if touching \
        else "no contact"
    clear = f"   leg {_f(c.get('clearance'), '.2f')} m" if c.get("clearance") is not None else ""
    lines.append(("class:bad" if touching else "", f"altitude {_f(s.get('altitude'), '6.2f')} m   {contact}{clear}"
                  + ("" if c.get("fmu", True) else "   (no FMU contact model)")))
    cur = s.get("current") or {}
    ramp = cur.get("ramp_left") or 0.0
    target = cur.get("target")
    tail = f"   -> {target[0]:.2f} m/s {compass_reading(target[1])}° in {ramp:.1f} s" if ramp > 0 and target else ""
    lines.append(("", f"current {_f(cur.get('speed'), '4.2f')} m/s towards {compass_reading(cur.get('towards'))}°{tail}"))
    ex = s.get("exercise")
    if ex:
        lines.append(("class:title", f"{s.get('name', '')}  [{ex.get('step', '')}]  {ex.get('state', '').upper()}"
                                     f"  contacts {ex.get('contacts', 0)}"))
        lines.append(("", ex.get("reason") or ex.get("objective") or ""))
        lines.append(("class:dim", f"{ex.get('progress') or ''}   (limit {_f(ex.get('time_limit'), '.0f')} s)"))
    else:
        lines.append(("class:title", f"{s.get('name', '')} (free flight, {s.get('mode', '')} mode)"))
    return lines


def inject_lines(s: dict) -> list[tuple[str, str]]:
    """The INJECTS panel: (style, text) lines of a ``state`` message."""
    if not s:
        return []
    lines = [("class:dim", "thr  effic  stuck  rev     V       F")]
    volts = s.get("voltages") or [None] * 4
    thrust = s.get("thrust") or [None] * 4
    for i, th in enumerate(s.get("thrusters") or []):
        faulty = th.get("efficiency", 1.0) != 1.0 or th.get("stuck") or th.get("reversed")
        mark = "*" if th.get("injected") else " "
        lines.append(("class:bad" if faulty else "",
                      f" {i + 1}{mark}  {_f(th.get('efficiency'), '4.2f')}   {'YES' if th.get('stuck') else ' - '}"
                      f"   {'YES' if th.get('reversed') else ' - '}  {_f(volts[i], '+5.2f')}  {_f(thrust[i], '+6.1f')} N"))
    b = s.get("bias") or {}
    lines.append(("class:bad" if (b.get("depth") or b.get("heading")) else "",
                  f"bias depth {_f(b.get('depth'), '+.2f')} m  heading {_f(b.get('heading'), '+.1f')}°"))
    lines.append(("class:bad" if s.get("pad_loss") else "", f"pad link {'LOST' if s.get('pad_loss') else 'ok'}"
                  f"   {'FROZEN' if s.get('frozen') else ''}"))
    fog = s.get("fog")
    lines.append(("", f"fog {'as the scene has it' if fog is None else f'{fog:g} m'}"))
    sensors = s.get("sensors")
    if sensors:
        lines.append(("class:bad" if any(v != "ok" for v in sensors.values()) else "",
                      "sensors " + "  ".join(f"{k} {v}" for k, v in sensors.items())))
    if not s.get("fault_inputs", True):
        lines.append(("class:warn", "this FMU has no fault inputs"))
    lines.append(("class:dim", "* = injected by the instructor"))
    return lines


def state_text(s: dict) -> str:
    """A state message as plain text (`kaxan instructor status`)."""
    return "\n".join(text for _, text in run_lines(s) + [("", "")] + inject_lines(s)) + "\n" + "\n".join(
        f"{_f(t, '8.2f')} s  {k:<9} {x}" for t, k, x in (s.get("events") or []))


HELP = ["commands (Tab completes, Up/Down history):"] + [f"  {line}" for line in COMMANDS.values()] + \
    ["  help   this list;  quit   leave the console (the run goes on)"]


class Console:
    """The terminal UI around an :class:`InstructorClient` (see module docstring)."""

    def __init__(self, host: str, port: int, token: str | None = None, input=None, output=None,
                 connect=InstructorClient.connect):
        self.host, self.port, self.token = host, port, token
        self._connect = connect
        self.client: InstructorClient | None = None
        self.state: dict = {}
        self.messages: list[tuple[str, str]] = []
        self.link = "connecting"
        self._next_try = 0.0
        self._input, self._output = input, output
        self.app = self._build()

    # -- the connection ----------------------------------------------------------------------
    def say(self, text: str, style: str = "") -> None:
        stamp = time.strftime("%H:%M:%S")
        for line in str(text).splitlines() or [""]:
            self.messages.append((style, f"{stamp} {line}"))
        del self.messages[:-200]

    def _ensure_client(self) -> None:
        if self.client is not None and not self.client.closed:
            return
        if self.client is not None:
            self.say("disconnected", "class:warn")
            self.client = None
            self.link = "disconnected"
        now = time.monotonic()
        if now < self._next_try:
            return
        self._next_try = now + RECONNECT_EVERY
        try:
            self.client = self._connect(self.host, self.port, self.token, timeout=2.0)
        except ConsoleError as exc:
            if self.link != f"waiting: {exc}":
                self.say(str(exc), "class:warn")
                self.say(f"waiting for a run on {self.host}:{self.port} (F10 quits)", "class:dim")
            self.link = f"waiting: {exc}"
            return
        run = self.client.run or {}
        self.link = "connected"
        self.say(f"connected to {self.host}:{self.port}: {run.get('name', 'no run yet')}"
                 + ("" if run.get("fault_inputs", True) else " (this FMU has no fault inputs)"), "class:good")

    def pump(self) -> None:
        """Read the connection once (the UI calls this every POLL_EVERY s)."""
        self._ensure_client()
        if self.client is None:
            return
        for msg in self.client.poll():
            kind = msg.get("type")
            if kind == "state":
                self.state = msg
            elif kind == "reply":
                if msg.get("ok"):
                    self.say(f"t = {msg.get('t', 0):.2f} s: {msg.get('text', '')}", "class:good")
                else:
                    self.say(f"refused: {msg.get('error', '')}", "class:bad")
            elif kind == "error":
                self.say(f"error: {msg.get('error', '')}", "class:bad")
            elif kind == "welcome":
                pass
            elif kind == "bye":
                self.say(str(msg.get("reason") or "the run ended"), "class:warn")
            elif kind == "refused":
                self.say(f"refused: {msg.get('error')}", "class:bad")

    def submit(self, text: str) -> None:
        """A line typed at the prompt."""
        text = text.strip()
        if not text:
            return
        if text in ("quit", "exit", "q"):
            self.app.exit()
            return
        if text in ("help", "?"):
            for line in HELP:
                self.say(line, "class:dim")
            return
        try:
            cmd = command_from_words(text)
        except CommandError as exc:
            self.say(f"not sent: {exc}", "class:bad")
            return
        if self.client is None or self.client.closed:
            self.say(f"not sent (no run connected): {text}", "class:bad")
            return
        self.client.send(cmd)
        self.say(f"> {text}", "class:dim")

    # -- the screen ------------------------------------------------------------------------------
    def _build(self):
        from prompt_toolkit.application import Application
        from prompt_toolkit.completion import WordCompleter
        from prompt_toolkit.history import InMemoryHistory
        from prompt_toolkit.key_binding import KeyBindings
        from prompt_toolkit.layout import HSplit, Layout, VSplit, Window
        from prompt_toolkit.layout.controls import FormattedTextControl
        from prompt_toolkit.styles import Style
        from prompt_toolkit.widgets import Frame, TextArea

        words = [w if w != "pad_loss" else "padloss" for w in COMMANDS] + [
            "efficiency", "stuck", "reversed", "clear", "on", "off", "depth", "heading", "default", "help", "quit"]
        self.entry = TextArea(height=1, prompt="> ", multiline=False, wrap_lines=False,
                              completer=WordCompleter(words, sentence=True), history=InMemoryHistory(),
                              accept_handler=self._accept)

        def fragments(lines):
            out = []
            for style, text in lines:
                out += [(style, text), ("", "\n")]
            return out

        def title():
            run = (self.client.run or {}) if self.client else {}
            name = self.state.get("name") or run.get("name") or "no run"
            style = "class:good" if self.link == "connected" else "class:bad"
            return [("class:title", " KAXAN instructor "), ("", f"  {name}  "),
                    ("class:dim", f"{self.host}:{self.port}  "), (style, self.link)]

        def events():
            ev = self.state.get("events") or []
            return fragments([("class:dim" if k in ("start",) else ("class:bad" if k in ("contact", "fail", "failsafe")
                                                                      else ("class:warn" if k in ("inject", "mark") else "")),
                               f"{_f(t, '8.2f')} s  {k:<9} {x}") for t, k, x in ev[-10:]] or [("class:dim", "no events yet")])

        panels = VSplit([
            Frame(Window(FormattedTextControl(lambda: fragments(run_lines(self.state))), wrap_lines=True),
                  title="RUN"),
            Frame(Window(FormattedTextControl(lambda: fragments(inject_lines(self.state))), width=44), title="INJECTS"),
        ], height=13)
        keys = [("class:key", " F1 "), ("", "help "), ("class:key", " F2 "), ("", "freeze "),
                ("class:key", " F3 "), ("", "pad loss "), ("class:key", " F4 "), ("", "mark "),
                ("class:key", " F5 "), ("", "status "), ("class:key", " F10 "), ("", "quit   Tab completes")]
        root = HSplit([
            Window(FormattedTextControl(title), height=1, style="class:bar"),
            panels,
            Frame(Window(FormattedTextControl(events), wrap_lines=False), title="EVENTS"),
            Frame(Window(FormattedTextControl(lambda: fragments(self.messages[-6:])), wrap_lines=True),
                  title="CONSOLE", height=8),
            self.entry,
            Window(FormattedTextControl(keys), height=1, style="class:bar"),
        ])
        kb = KeyBindings()

        @kb.add("f10")
        @kb.add("c-c")
        @kb.add("c-q")
        def _quit(event):
            event.app.exit()

        @kb.add("f1")
        def _help(event):
            for line in HELP:
                self.say(line, "class:dim")

        @kb.add("f2")
        def _freeze(event):
            self.submit("freeze " + ("off" if self.state.get("frozen") else "on"))

        @kb.add("f3")
        def _pad(event):
            self.submit("padloss " + ("off" if self.state.get("pad_loss") else "on"))

        @kb.add("f4")
        def _mark(event):
            self.entry.text = "mark "
            self.entry.buffer.cursor_position = len(self.entry.text)

        @kb.add("f5")
        def _status(event):
            self.submit("status")

        style = Style.from_dict({"title": "bold", "bar": "reverse", "good": "ansigreen", "warn": "ansiyellow",
                                 "bad": "ansired bold", "dim": "ansibrightblack", "key": "reverse bold",
                                 "frame.label": "bold"})
        kwargs = {}
        if self._input is not None:
            kwargs["input"] = self._input
        if self._output is not None:
            kwargs["output"] = self._output
        return Application(layout=Layout(root, focused_element=self.entry), key_bindings=kb, style=style,
                           full_screen=True, mouse_support=False, refresh_interval=0.25, **kwargs)

    def _accept(self, buffer) -> bool:
        self.submit(buffer.text)
        return False                       # clear the line (history keeps it)

    async def _poller(self) -> None:
        while True:
            try:
                self.pump()
            except Exception as exc:  # noqa: BLE001 - the screen stays up; say what went wrong
                self.say(f"console: {type(exc).__name__}: {exc}", "class:bad")
                self.client = None
            self.app.invalidate()
            await asyncio.sleep(POLL_EVERY)

    def run(self) -> int:
        async def main():
            task = asyncio.ensure_future(self._poller())
            try:
                await self.app.run_async()
            finally:
                task.cancel()
        try:
            asyncio.run(main())
        finally:
            if self.client is not None:
                self.client.close()
        return 0
