"""The station's live link to its server: the run's state up, the instructor's commands down.

The station dials out (a WebSocket to ``/api/stations/link``, :mod:`.hub` has the messages) and
binds nothing new: on its own side it is one more console of the run's instructor port on
127.0.0.1 (:class:`kaxan.runner.instructor.client.InstructorClient`, with the run's token), so
a command from the server is checked, carried out and recorded exactly as one typed into
``kaxan instructor`` on that machine, and its reply (done, or refused with the reason) goes
back to the instructor who sent it.  The link reconnects by itself (RETRY_MIN .. RETRY_MAX s
apart) and never holds up the run: it is a daemon thread, and every wait in it is bounded.
"""
from __future__ import annotations

import json
import threading
import time

from .hub import MAX_MESSAGE, VERSION

STATE_PERIOD = 0.5          # s between state reports
RETRY_MIN, RETRY_MAX = 1.0, 15.0
CONSOLE_RETRY = 2.0         # s between tries to reach the run's instructor port


def ws_url(server: str) -> str:
    return ("wss://" + server[len("https://"):] if server.startswith("https://")
            else "ws://" + server[len("http://"):]) + "/api/stations/link"


class LiveLink(threading.Thread):
    def __init__(self, server: str, token, station: str, trainee: str, instructor_address=None,
                 instructor_token=None, log=print, on_connect=None):
        super().__init__(name="kaxan-live-link", daemon=True)
        self.server, self.token, self.station, self.trainee = server, token, station, trainee
        self.instructor_address, self.instructor_token = instructor_address, instructor_token
        self.log = log
        self.on_connect = on_connect
        self._halt = threading.Event()
        self.connected = threading.Event()
        self.commands = 0
        self._said = None

    def stop(self, timeout: float = 2.0) -> None:
        self._halt.set()
        self.join(timeout)

    def run(self) -> None:
        from websockets.exceptions import InvalidStatus, WebSocketException
        from websockets.sync.client import connect

        backoff = RETRY_MIN
        headers = {"Authorization": f"Bearer {self.token}"} if self.token else {}
        while not self._halt.is_set():
            try:
                with connect(ws_url(self.server), additional_headers=headers, open_timeout=5,
                             close_timeout=1, max_size=MAX_MESSAGE) as ws:
                    ws.send(json.dumps({"type": "hello", "version": VERSION, "station": self.station,
                                        "trainee": self.trainee, "instructor": self.instructor_address is not None}))
                    welcome = json.loads(ws.recv(timeout=5))
                    if welcome.get("type") != "welcome":
                        raise ConnectionError(f"no welcome: {str(welcome)[:100]}")
                    self.connected.set()
                    if self._said != "up":
                        self.log(f"centre: live link to {self.server} up (station {self.station})")
                        self._said = "up"
                    if self.on_connect is not None:
                        self.on_connect()
                    backoff = RETRY_MIN
                    self._serve(ws)
            except InvalidStatus as exc:
                self._down(f"refused ({exc.response.status_code})")
            except (OSError, TimeoutError, WebSocketException, ValueError, ConnectionError) as exc:
                why = str(exc) or type(exc).__name__
                self._down(why)
            self.connected.clear()
            self._halt.wait(backoff)
            backoff = min(backoff * 2, RETRY_MAX)

    def _down(self, why: str) -> None:
        if self._said != "down":
            self.log(f"centre: no live link to {self.server} ({why}); retrying")
            self._said = "down"

    def _serve(self, ws) -> None:
        from ..formats.instructor import CommandError, parse_command
        from ..instructor.client import ConsoleError, InstructorClient

        console = None
        last_try = -1e9
        state = None
        sent = -1e9
        waiting: dict[int, int] = {}         # console's command id -> server's command id
        try:
            while not self._halt.is_set():
                now = time.monotonic()
                if console is None and self.instructor_address and now - last_try > CONSOLE_RETRY:
                    last_try = now
                    try:
                        console = InstructorClient.connect(*self.instructor_address, token=self.instructor_token,
                                                           timeout=2.0)
                    except ConsoleError:
                        console = None
                if console is not None:
                    for msg in console.poll():
                        kind = msg.get("type")
                        if kind == "state":
                            state = msg
                        elif kind == "reply" and msg.get("id") in waiting:
                            ws.send(json.dumps({"type": "reply", "id": waiting.pop(msg["id"]),
                                                "reply": {k: msg.get(k) for k in ("ok", "t", "text", "error")
                                                          if k in msg}}))
                        elif kind in ("bye", "refused"):
                            console.close()
                    if console.closed:
                        for sid in waiting.values():
                            ws.send(json.dumps({"type": "reply", "id": sid,
                                                "reply": {"ok": False, "error": "the run ended before it answered"}}))
                        waiting.clear()
                        console, state = None, None
                if now - sent >= STATE_PERIOD:
                    ws.send(json.dumps({"type": "state", "state": state, "trainee": self.trainee}))
                    sent = now
                try:
                    text = ws.recv(timeout=0.05)
                except TimeoutError:
                    continue
                msg = json.loads(text)
                if not isinstance(msg, dict) or msg.get("type") != "command":
                    continue
                sid = msg.get("id")
                try:
                    if console is None:
                        raise CommandError("no run in progress on this station")
                    cmd = parse_command(dict(msg.get("command") or {}, type="command"))
                    waiting[console.send(cmd)] = sid
                    self.commands += 1
                except CommandError as exc:
                    ws.send(json.dumps({"type": "reply", "id": sid, "reply": {"ok": False, "error": str(exc)}}))
        finally:
            if console is not None:
                console.close()
