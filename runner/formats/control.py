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


def encode(msg: dict) -> bytes:
    return (json.dumps(msg, separators=(",", ":"), allow_nan=False) + "\n").encode("utf-8")


class _Peer:
    """One connection: non-blocking socket, input line buffer, output backlog."""

    def __init__(self, sock: socket.socket, address):
        sock.setblocking(False)
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.sock = sock
        self.address = address
        self.inbuf = b""
        self.outbuf = b""
        self.closed = False
        self.rejected = 0
        self.dropped = 0

    def read(self) -> list[dict]:
        msgs = []
        while not self.closed:
            try:
                data = self.sock.recv(65536)
            except (BlockingIOError, InterruptedError):
                break
            except OSError:
                self.closed = True
                break
            if not data:
                self.closed = True
                break
            self.inbuf += data
        while b"\n" in self.inbuf:
            line, self.inbuf = self.inbuf.split(b"\n", 1)
            msg = self._decode(line)
            if msg is not None:
                msgs.append(msg)
        if len(self.inbuf) > MAX_LINE:
            self.inbuf = b""
            self.rejected += 1
        return msgs

    def _decode(self, line: bytes):
        if not line.strip():
            return None
        try:
            msg = json.loads(line.decode("utf-8"))
        except (UnicodeDecodeError, ValueError):
            self.rejected += 1
            return None
        if not isinstance(msg, dict) or not isinstance(msg.get("type"), str):
            self.rejected += 1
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

    def __init__(self, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT):
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self._sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self._sock.bind((host, port))
        self._sock.listen(4)
        self._sock.setblocking(False)
        self.address = self._sock.getsockname()[:2]
        self.peers: dict[int, _Peer] = {}
        self._next_id = 1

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
            self.peers[self._next_id] = _Peer(sock, addr)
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
