"""The local control channel between the application window and the runner.

``kaxan run`` steps the FMU in its own process and opens one window, the viewer
(``python -m kaxan.viewer --control HOST:PORT``).  The window reads the pad and the keyboard
and sends the operator's commands here; the runner sends the exercise status back.  The
state itself still travels on the UDP stream (:mod:`kaxan.runner.formats.stream`).

Transport: TCP on 127.0.0.1 (``--control`` to change), one JSON object per line (UTF-8,
``\\n``-terminated, at most :data:`MAX_LINE` bytes).  TCP because commands must not be lost
or reordered (a heading-hold toggle sent twice is undone) and because the runner learns at
once that the window was closed (the connection ends).  Every message has a ``type``:

window -> runner
    ``hello``   {version, role: "window"}
    ``ready``   the window has drawn its first frame (the runner starts the clock then)
    ``input``   {source: "pad"|"keyboard", pad: name, connected: bool, surge [V], sway [V],
                depth_rate [m/s], orbit_rate [deg/s], height_rate [m/s], winch (+1 pay out,
                -1 pay in, 0; optional)} -- sent every frame;
                ``sway`` is the lateral stick/A-D as V3 (+-5 V) for the runner to interpret
    ``action``  {action, ...}: toggle_heading_hold, reset_camera, pad_added, pad_removed,
                resume (keyboard takes over after a failsafe), pause, unpause, restart,
                rewind, pick {scenario: path}, menu (back to the exercise list), quit
runner -> window
    ``catalog`` {entries: [{path, name, briefing, time_limit, objectives: [label]}]}
    ``started`` {scenario: path | null, name}: a run began (the window loads its scene)
    ``status``  {t, state, exercise fields ...} about 10 times a second
    ``debrief`` {card}: the report card at the end of an attempt
    ``error``   {text}

Unreadable lines (not JSON, not an object, too long) are counted and dropped.
"""
from __future__ import annotations

import json
import socket

VERSION = 1
DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 47801
MAX_LINE = 1 << 16
MAX_BACKLOG = 1 << 20      # bytes queued for a peer that does not read; beyond: dropped
MAX_READ = 1 << 18         # bytes read from one peer per poll (a flood waits for the next one)
#: the ``type`` of the message a server with ``report_invalid`` makes of an unreadable line
INVALID = "_invalid"


def encode(msg: dict) -> bytes:
    return (json.dumps(msg, separators=(",", ":"), allow_nan=False) + "\n").encode("utf-8")


class _Peer:
    """One connection: non-blocking socket, input line buffer, output backlog.

    A read takes at most ``max_read`` bytes (a peer that floods cannot hold the runner's loop);
    a line longer than ``max_line`` is dropped whole (also the rest of it still to come).
    Unreadable lines are counted in ``rejected``; with ``report`` they also come back from
    :meth:`read` as ``{"type": INVALID, "error": why}``, so the server can answer them."""

    def __init__(self, sock: socket.socket, address, max_line: int = MAX_LINE,
                 max_read: int = MAX_READ, report: bool = False):
        sock.setblocking(False)
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.sock = sock
        self.address = address
        self.max_line = max_line
        self.max_read = max_read
        self.report = report
        self.inbuf = b""
        self.outbuf = b""
        self.closed = False
        self.rejected = 0
        self.dropped = 0
        self._discarding = False          # inside a line that was too long

    def read(self) -> list[dict]:
        msgs: list[dict] = []
        got = 0
        while not self.closed and got < self.max_read:
            try:
                data = self.sock.recv(min(65536, self.max_read - got))
            except (BlockingIOError, InterruptedError):
                break
            except OSError:
                self.closed = True
                break
            if not data:
                self.closed = True
                break
            got += len(data)
            self._feed(data, msgs)
        return msgs

    def _feed(self, data: bytes, msgs: list) -> None:
        if self._discarding:
            nl = data.find(b"\n")
            if nl < 0:
                return
            data, self._discarding = data[nl + 1:], False
        *lines, self.inbuf = (self.inbuf + data).split(b"\n")
        for line in lines:
            if len(line) > self.max_line:
                self._invalid(msgs, f"line longer than {self.max_line} bytes")
                continue
            msg = self._decode(line, msgs)
            if msg is not None:
                msgs.append(msg)
        if len(self.inbuf) > self.max_line:
            self.inbuf, self._discarding = b"", True
            self._invalid(msgs, f"line longer than {self.max_line} bytes")

    def _invalid(self, msgs: list, why: str) -> None:
        self.rejected += 1
        if self.report:
            msgs.append({"type": INVALID, "error": why})

    def _decode(self, line: bytes, msgs: list):
        if not line.strip():
            return None
        try:
            msg = json.loads(line.decode("utf-8"))
        except (UnicodeDecodeError, ValueError):
            self._invalid(msgs, "not a JSON line (one JSON object per line, UTF-8)")
            return None
        except RecursionError:
            self._invalid(msgs, "JSON nested too deeply")
            return None
        if not isinstance(msg, dict) or not isinstance(msg.get("type"), str):
            self._invalid(msgs, "not a JSON object with a \"type\" string")
            return None
        return msg

    def send(self, data: bytes) -> None:
        if self.closed:
            return
        if len(self.outbuf) + len(data) > MAX_BACKLOG:
            self.dropped += 1
            return
        self.outbuf += data
        self.flush()

    def flush(self) -> None:
        while self.outbuf and not self.closed:
            try:
                n = self.sock.send(self.outbuf)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                self.closed = True
                return
            self.outbuf = self.outbuf[n:]

    def close(self) -> None:
        self.closed = True
        try:
            self.sock.close()
        except OSError:
            pass


class ControlServer:
    """The runner's end: listens, accepts any number of peers, never blocks.

    ``poll()`` returns the messages received since the last call as (peer id, message);
    a peer whose connection ended yields ``{"type": "closed"}`` once.
    """

    def __init__(self, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT, *,
                 max_line: int = MAX_LINE, max_peers: int | None = None,
                 report_invalid: bool = False):
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self._sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            self._sock.bind((host, port))
            self._sock.listen(4)
        except OSError:
            self._sock.close()
            raise
        self._sock.setblocking(False)
        self.address = self._sock.getsockname()[:2]
        self.peers: dict[int, _Peer] = {}
        self._next_id = 1
        self.max_line = max_line
        self.max_peers = max_peers          # more connections at once are closed at accept
        self.report_invalid = report_invalid
        self.turned_away = 0

    @property
    def rejected(self) -> int:
        return sum(p.rejected for p in self.peers.values())

    def poll(self) -> list[tuple[int, dict]]:
        while True:
            try:
                sock, addr = self._sock.accept()
            except (BlockingIOError, InterruptedError):
                break
            except OSError:
                break
            if self.max_peers is not None and len(self.peers) >= self.max_peers:
                self.turned_away += 1
                sock.close()
                continue
            self.peers[self._next_id] = _Peer(sock, addr, self.max_line, report=self.report_invalid)
            self._next_id += 1
        out = []
        for pid, peer in list(self.peers.items()):
            out += [(pid, m) for m in peer.read()]
            peer.flush()
            if peer.closed:
                out.append((pid, {"type": "closed"}))
                peer.close()
                del self.peers[pid]
        return out

    def disconnect(self, pid: int) -> None:
        """Flush what is queued for a peer (as far as it goes now) and close its connection."""
        peer = self.peers.pop(pid, None)
        if peer is not None:
            peer.flush()
            peer.close()

    def send(self, msg: dict, to: int | None = None) -> None:
        """Send to one peer, or to every connected peer."""
        data = encode(msg)
        for pid, peer in self.peers.items():
            if to is None or pid == to:
                peer.send(data)

    def close(self) -> None:
        for peer in self.peers.values():
            peer.close()
        self.peers.clear()
        self._sock.close()


class ControlClient:
    """The window's end: connects once (blocking, with a timeout), then never blocks."""

    def __init__(self, host: str, port: int, timeout: float = 10.0):
        sock = socket.create_connection((host, port), timeout=timeout)
        self._peer = _Peer(sock, (host, port))
        self.address = (host, port)

    @property
    def closed(self) -> bool:
        return self._peer.closed

    def poll(self) -> list[dict]:
        msgs = self._peer.read()
        self._peer.flush()
        return msgs

    def send(self, msg: dict) -> None:
        self._peer.send(encode(msg))

    def close(self) -> None:
        self._peer.flush()
        self._peer.close()
