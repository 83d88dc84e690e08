"""The stations connected to the server now: their live state, and the instructor's commands to them.

A station dials out to the server (a WebSocket at ``/api/stations/link``) and keeps the
connection; the server binds nothing on the stations.  Over it the station reports its run's
state (what its instructor port publishes, :mod:`kaxan.runner.live.instructor`), and the server
sends the instructor's commands, which the station hands to its own instructor port: the same
checks, the same events in the telemetry, the same replies as ``kaxan instructor`` on that
machine.

Messages (JSON, one per WebSocket message, at most :data:`MAX_MESSAGE` bytes)::

    station -> server  {"type": "hello", "version": 1, "station": NAME, "trainee": NAME,
                        "instructor": true|false}     first; the station's name comes from its
                                                      token where the server asks for one
                       {"type": "state", "state": {...}|null}   the run's state (null: no run)
                       {"type": "reply", "id": N, "reply": {"ok": ..., "text"|"error": ...}}
    server -> station  {"type": "welcome", "version": 1}
                       {"type": "command", "id": N, "command": {wire command}}

Only the fields a page shows are kept of a state (:func:`summarize`), each checked for its type.
"""
from __future__ import annotations

import asyncio
import math
import time

VERSION = 1
MAX_MESSAGE = 64 * 1024
REPLY_TIMEOUT = 5.0          # s for a station to answer a command
FORGET_AFTER = 600.0         # s an offline station stays on the page
MAX_STATIONS = 200


def _num(v, lo=-1e9, hi=1e9):
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) \
        and lo <= v <= hi else None


def _str(v, limit=200):
    return v[:limit] if isinstance(v, str) else None


def summarize(state) -> dict | None:
    """The fields of a station's state that the pages show, type-checked (None: no run)."""
    if not isinstance(state, dict):
        return None
    ex = state.get("exercise") if isinstance(state.get("exercise"), dict) else None
    t = _num(state.get("t"))
    out = {"t": t, "name": _str(state.get("name")), "state": _str(state.get("state"), 20),
           "input": _str(state.get("input"), 20), "failsafe": state.get("failsafe") is True,
           "z": _num(state.get("z")), "x": _num(state.get("x")), "y": _num(state.get("y")),
           "heading": _num(state.get("heading")), "depth_ref": _num(state.get("depth_ref")),
           "speed": _num(state.get("speed")), "altitude": _num(state.get("altitude")),
           "frozen": state.get("frozen") is True, "pad_loss": state.get("pad_loss") is True,
           "exercise": None, "events": []}
    if ex is not None:
        limit = _num(ex.get("time_limit"), 0, 1e7)
        out["exercise"] = {"state": _str(ex.get("state"), 20), "objective": _str(ex.get("objective")),
                           "progress": _str(ex.get("progress")), "step": _str(ex.get("step"), 20),
                           "contacts": _num(ex.get("contacts"), 0, 1e6), "time_limit": limit,
                           "time_left": None if limit is None or t is None else max(0.0, limit - t)}
    events = state.get("events") if isinstance(state.get("events"), list) else []
    for e in events[-5:]:
        if isinstance(e, list) and len(e) == 3:
            out["events"].append([_num(e[0]), _str(e[1], 32), _str(e[2])])
    return out


class LiveStation:
    def __init__(self, name: str, trainee: str | None, instructor: bool, send):
        self.name = name
        self.trainee = trainee
        self.instructor = instructor     # the station has an instructor port to command
        self.send = send                 # async (dict) -> None
        self.connected = time.time()
        self.last_seen = time.time()
        self.online = True
        self.state = None
        self.pending: dict[int, asyncio.Future] = {}
        self.next_id = 1
        self.states = 0

    def view(self) -> dict:
        return {"station": self.name, "trainee": self.trainee, "online": self.online,
                "instructor": self.instructor, "connected": self.connected, "last_seen": self.last_seen,
                "state": self.state}


class Hub:
    def __init__(self):
        self.stations: dict[str, LiveStation] = {}
        self.version = 0
        self._changed: asyncio.Event | None = None

    def _event(self) -> asyncio.Event:
        if self._changed is None:
            self._changed = asyncio.Event()
        return self._changed

    def touch(self) -> None:
        self.version += 1
        ev = self._event()
        ev.set()
        self._changed = asyncio.Event()

    async def wait_change(self, version: int, timeout: float) -> None:
        if self.version != version:
            return
        try:
            await asyncio.wait_for(self._event().wait(), timeout)
        except asyncio.TimeoutError:
            pass

    def join(self, name: str, trainee, instructor: bool, send) -> LiveStation:
        old = self.stations.get(name)
        if old is not None:
            for fut in old.pending.values():
                if not fut.done():
                    fut.set_result({"ok": False, "error": "the station connected again"})
        self._forget_old()
        if len(self.stations) >= MAX_STATIONS and name not in self.stations:
            raise OverflowError(f"more than {MAX_STATIONS} stations")
        st = self.stations[name] = LiveStation(name, trainee, instructor, send)
        self.touch()
        return st

    def leave(self, st: LiveStation) -> None:
        if self.stations.get(st.name) is st:
            st.online = False
            st.last_seen = time.time()
            for fut in st.pending.values():
                if not fut.done():
                    fut.set_result({"ok": False, "error": "the station went offline"})
            self.touch()

    def update(self, st: LiveStation, state) -> None:
        st.state = summarize(state)
        st.last_seen = time.time()
        st.states += 1
        self.touch()

    def reply(self, st: LiveStation, msg_id, reply) -> None:
        fut = st.pending.pop(msg_id, None) if isinstance(msg_id, int) else None
        if fut is not None and not fut.done():
            fut.set_result(reply if isinstance(reply, dict) else {"ok": False, "error": "a malformed reply"})

    def _forget_old(self) -> None:
        now = time.time()
        for name, st in list(self.stations.items()):
            if not st.online and now - st.last_seen > FORGET_AFTER:
                del self.stations[name]

    def snapshot(self) -> list[dict]:
        self._forget_old()
        return [st.view() for st in sorted(self.stations.values(), key=lambda s: s.name.casefold())]

    async def command(self, name: str, message: dict) -> tuple[int, dict]:
        """Send a checked command's wire message to a station; (HTTP status, reply)."""
        st = self.stations.get(name)
        if st is None or not st.online:
            return 404, {"ok": False, "error": f"station {name!r} is not connected"}
        if not st.instructor:
            return 409, {"ok": False, "error": f"station {name!r} runs without an instructor port "
                                               "(kaxan run --no-instructor): it takes no commands"}
        msg_id = st.next_id
        st.next_id += 1
        fut = asyncio.get_running_loop().create_future()
        st.pending[msg_id] = fut
        try:
            await st.send({"type": "command", "id": msg_id, "command": message})
            reply = await asyncio.wait_for(fut, REPLY_TIMEOUT)
        except asyncio.TimeoutError:
            return 504, {"ok": False, "error": f"station {name!r} did not answer within {REPLY_TIMEOUT:g} s"}
        except Exception as exc:  # noqa: BLE001 - the link broke while sending
            return 502, {"ok": False, "error": f"station {name!r}: the link broke ({type(exc).__name__})"}
        finally:
            st.pending.pop(msg_id, None)
        return (200 if reply.get("ok") else 409), reply
