"""The runner's end of the instructor port (wire format: :mod:`kaxan.runner.formats.instructor`).

Usage (``kaxan run``)::

    port = InstructorPort("127.0.0.1", 47802, log=log)   # prints nothing; port.token, port.address
    port.poll(sim)          # every loop iteration (sim None between attempts: commands refused)
    port.publish(sim)       # state to the consoles, STATE_RATE times a second at most
    port.close("run ended")

A connection must say ``hello`` with the token first; anything else, a wrong token or no hello
within HELLO_TIMEOUT s is answered ``refused`` and closed.  After that each ``command`` gets a
``reply``: done (with the simulated time and the event's text) or refused with the reason,
nothing changed.  Unreadable lines get an ``error`` (MAX_ERRORS of them, or refused commands,
close the connection), more than MAX_MESSAGES_PER_SECOND messages a second close it, at most
MAX_CONSOLES connections are open at once, a read takes at most 256 KiB: a console cannot hold
up, flood or crash the trainee's run, and when it goes away the run goes on.
"""
from __future__ import annotations

import hmac
import math
import os
import secrets
import time

from ..formats.control import INVALID, ControlServer
from ..formats.instructor import (HELLO_TIMEOUT, MAX_CONSOLES, MAX_ERRORS, MAX_LINE,
                                  MAX_MESSAGES_PER_SECOND, STATE_RATE, TOKEN_ENV, VERSION, CommandError,
                                  parse_command, remove_discovery, write_discovery)


#: a console connected this long is said in the runner's log (one-shot calls are not) [s]
ANNOUNCE_AFTER = 2.0


class _Console:
    def __init__(self, now: float):
        self.since = now
        self.authed = False
        self.errors = 0
        self.window_start = now
        self.in_window = 0
        self.announced = False        # said in the runner's log (a console that stays, not a one-shot call)


def new_token() -> str:
    """A random console token (96 bits) of letters and digits only: a token_urlsafe one began
    with "-" one time in 64, and `kaxan instructor --token -x...` reads that as an option."""
    return secrets.token_hex(12)


class InstructorPort:
    def __init__(self, host: str, port: int, token: str | None = None, log=print,
                 clock=time.monotonic, discovery: bool = True):
        self.server = ControlServer(host, port, max_line=MAX_LINE, max_peers=MAX_CONSOLES,
                                    report_invalid=True)
        self.address = self.server.address
        self.token = token or os.environ.get(TOKEN_ENV) or new_token()
        self.log = log
        self.clock = clock
        self.consoles: dict[int, _Console] = {}
        self.refused = 0             # connections refused (token, flood, errors, no hello)
        self.errors = 0              # unreadable lines and refused commands
        self.commands = 0            # commands done
        self._last_state = -1e9
        self._said: set[str] = set()
        self.discovery = write_discovery(self.address[0], self.address[1], self.token) if discovery else None

    # -- helpers ------------------------------------------------------------------------------
    def _say_once(self, key: str, msg: str) -> None:
        if key not in self._said:
            self._said.add(key)
            self.log(msg)

    def _refuse(self, pid: int, why: str) -> None:
        self.refused += 1
        self.server.send({"type": "refused", "error": why}, to=pid)
        self.server.disconnect(pid)
        self.consoles.pop(pid, None)
        self._say_once(f"refused:{why}", f"instructor port: refused a connection ({why})")

    def _error(self, pid: int, console: _Console, msg: dict) -> None:
        self.errors += 1
        console.errors += 1
        self.server.send(msg, to=pid)
        if console.errors > MAX_ERRORS:
            self._refuse(pid, f"more than {MAX_ERRORS} bad messages")

    @property
    def connected(self) -> int:
        return sum(1 for c in self.consoles.values() if c.authed)

    # -- the loop's calls -----------------------------------------------------------------------
    def poll(self, sim) -> None:
        """Read and answer what the consoles sent; commands are carried out on ``sim`` now."""
        now = self.clock()
        for pid, msg in self.server.poll():
            console = self.consoles.get(pid)
            kind = msg.get("type")
            if kind == "closed":
                gone = self.consoles.pop(pid, None)
                if gone is not None and gone.announced:
                    self.log("instructor console disconnected (the run goes on)")
                continue
            if console is None:
                console = self.consoles[pid] = _Console(now)
            if now - console.window_start >= 1.0:
                console.window_start, console.in_window = now, 0
            console.in_window += 1
            if console.in_window > MAX_MESSAGES_PER_SECOND:
                self._refuse(pid, f"flood: more than {MAX_MESSAGES_PER_SECOND} messages a second")
                continue
            if kind == INVALID:
                self._error(pid, console, {"type": "error", "error": msg.get("error", "unreadable line")})
                continue
            if not console.authed:
                self._hello(pid, console, msg, sim)
                continue
            if kind == "command":
                self._command(pid, console, msg, sim)
            else:
                self._error(pid, console, {"type": "error", "error": f"unknown message type {str(kind)[:40]!r} "
                                                                    "(send command messages)"})
        for pid in self.server.peers:            # a connection that says nothing times out too
            if pid not in self.consoles:
                self.consoles[pid] = _Console(now)
        for pid, console in list(self.consoles.items()):
            if not console.authed and now - console.since > HELLO_TIMEOUT:
                self._refuse(pid, f"no hello within {HELLO_TIMEOUT:g} s")
            elif console.authed and not console.announced and now - console.since > ANNOUNCE_AFTER:
                console.announced = True
                self.log("instructor console connected")

    def _hello(self, pid: int, console: _Console, msg: dict, sim) -> None:
        if msg.get("type") != "hello":
            self._refuse(pid, "say hello with the token first")
            return
        if msg.get("role") != "instructor":
            self._refuse(pid, "this is the instructor port (role must be \"instructor\")")
            return
        if msg.get("version") != VERSION:
            self._refuse(pid, f"protocol version {str(msg.get('version'))[:20]}, this runner speaks {VERSION}")
            return
        token = msg.get("token")
        if not isinstance(token, str) or not hmac.compare_digest(token.encode("utf-8", "replace"),
                                                                 self.token.encode("utf-8")):
            self._refuse(pid, "wrong token")
            return
        console.authed = True
        self.server.send({"type": "welcome", "version": VERSION, "run": run_info(sim)}, to=pid)
        if sim is not None:
            self.server.send(state_message(sim), to=pid)

    def _command(self, pid: int, console: _Console, msg: dict, sim) -> None:
        msg_id = msg.get("id")
        if not (msg_id is None or (isinstance(msg_id, int) and not isinstance(msg_id, bool)
                                   and abs(msg_id) < 2 ** 53)):
            msg_id = None
        reply = {"type": "reply", "id": msg_id}
        try:
            cmd = parse_command(msg)
            if sim is None:
                raise CommandError(f"{cmd.name}: no run in progress (the window shows a menu)")
            text = sim.inject(cmd, "console")
        except CommandError as exc:
            reply.update(ok=False, error=str(exc))
            self._error(pid, console, reply)
            return
        except Exception as exc:  # noqa: BLE001 - a console's command must not end the trainee's run
            reply.update(ok=False, error=f"internal error: {type(exc).__name__}: {exc}")
            self.log(f"instructor port: {reply['error']} (a bug: the command did nothing)")
            self._error(pid, console, reply)
            return
        self.commands += 1
        reply.update(ok=True, t=sim.t, text=text)
        self.server.send(reply, to=pid)
        if cmd.name == "status":
            self.server.send(state_message(sim), to=pid)

    def publish(self, sim) -> None:
        """The run's state to every console, at most STATE_RATE times a second (wall clock)."""
        now = self.clock()
        if now - self._last_state < 1.0 / STATE_RATE or not self.connected:
            return
        self._last_state = now
        msg = state_message(sim)
        for pid, console in self.consoles.items():
            if console.authed:
                self.server.send(msg, to=pid)

    def idle(self) -> None:
        """Between attempts (the window's menus): answer the consoles, no run to command."""
        self.poll(None)

    def close(self, reason: str = "run ended") -> None:
        for pid, console in list(self.consoles.items()):
            if console.authed:
                self.server.send({"type": "bye", "reason": reason}, to=pid)
        self.server.close()
        self.consoles.clear()
        if self.discovery is not None:
            remove_discovery(self.address[1])


def run_info(sim) -> dict | None:
    if sim is None:
        return None
    sc = sim.scenario
    return {"name": sc.name, "scenario": sc.source, "mode": sc.mode, "step": sim.h,
            "fault_inputs": sim.fault_inputs, "contact": bool(sim.contact_outputs),
            "save_state": bool(sim.checkpoints), "seabed": sim.exercise.env.seabed_depth,
            "exercise": sc.exercise is not None}


def _num(v, digits: int = 4):
    return round(v, digits) if isinstance(v, float) and math.isfinite(v) else None


def state_message(sim) -> dict:
    """What a console shows (module docstring of :mod:`kaxan.runner.formats.instructor`)."""
    from ..common.angles import compass_deg

    o = sim.outputs
    inj = sim.injects
    speed, alpha, beta = inj.current_at(sim.t)
    eff, stuck, rev = inj.thruster_state(sim.t, sim.exercise_faults)
    ex = sim.exercise
    state = "frozen" if inj.frozen else ("paused" if sim.paused else
                                         ("running" if not ex.finished else ex.state))
    exercise = None
    if sim.scenario.exercise is not None:
        cur = ex.current
        exercise = {"state": ex.state, "reason": ex.reason, "objective": cur.label if cur else "",
                    "progress": cur.progress() if cur else "", "step": f"{min(ex.index + 1, len(ex.objectives))}"
                    f"/{len(ex.objectives)}", "contacts": ex.penalty_contacts,
                    "time_limit": sim.scenario.exercise.time_limit}
    contact = sim.contact_state()
    return {
        "type": "state", "t": _num(sim.t), "name": sim.scenario.name, "mode": sim.scenario.mode, "state": state,
        "input": sim.input_source, "failsafe": sim.failsafe, "failsafe_reason": sim.failsafe_reason,
        "x": _num(o["x"], 3), "y": _num(o["y"], 3), "z": _num(o["z"], 3),
        "heading": _num(compass_deg(o["psi"]), 1), "speed": _num(math.sqrt(o["u"] ** 2 + o["v"] ** 2 + o["w"] ** 2), 3),
        "depth_ref": _num(sim.depth_ref, 3), "heading_ref": _num(compass_deg(sim.heading_ref), 1),
        "depth_hold": sim.depth_hold, "heading_hold": sim.heading_hold,
        "voltages": [_num(o[f"V{i}"], 2) for i in range(1, 5)],
        "thrust": [_num(o[f"F{i}"], 1) for i in range(1, 5)],
        "altitude": _num(contact.get("altitude"), 3), "contact": contact,
        "current": {"speed": _num(speed, 3), "towards": _num(compass_deg(math.atan2(
            math.sin(beta), math.cos(alpha) * math.cos(beta))), 1),
            "target": list(inj.current_target) if inj.current_target else None,
            "ramp_left": _num(inj.ramp_left(sim.t), 1)},
        "thrusters": [{"efficiency": _num(eff[i], 3), "stuck": stuck[i], "reversed": rev[i],
                       "injected": inj.efficiency[i] != 1.0 or inj.stuck[i] or inj.reversed[i]}
                      for i in range(4)],
        "bias": {"depth": _num(inj.depth_bias, 3), "heading": _num(math.degrees(inj.heading_bias), 2)},
        "pad_loss": inj.pad_loss, "frozen": inj.frozen, "fog": inj.fog,
        "sensors": ({n: sim.sensors.state(n) for n in ("depth", "heading", "altimeter", "dvl")}
                    if getattr(sim, "sensors", None) is not None else None),
        "fault_inputs": sim.fault_inputs, "exercise": exercise,
        "events": [[_num(t, 2), k, x] for t, k, x in sim.recent_events[-10:]],
    }
