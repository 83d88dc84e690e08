"""State stream from the runner to the viewer: one UDP datagram per message.

Wire format, version 1 (all little-endian, 188 bytes, no padding)::

    offset  type       field
    0       4 bytes    magic  b"KXAN"
    4       uint16     version (1)
    6       uint16     flags: bit0 depth_hold, bit1 heading_hold,
                       bit2 camera_reset (set on the message after the
                       reset button was pressed), bit3 pad_connected,
                       bit4 failsafe, bit5 test_mode
    8       uint32     seq: sequence number, +1 per message, wraps at 2**32
    12      float64    t: simulation time [s]
    20      6*float64  eta = x, y, z [m] (NED), phi, theta, psi [rad]
    68      6*float64  nu  = u, v, w [m/s], p, q, r [rad/s] (body frame)
    116     4*float64  V1..V4: applied thruster voltages [V]
    148     float64    depth_ref Z_d [m]
    156     float64    heading_ref psi_d [rad]
    164     float64    camera_angle: orbit camera angle [deg] (thesis App. C.2)
    172     float64    camera_height: orbit camera height offset [m], NED z
    180     float64    wall_time: sender's monotonic clock [s], for the
                       viewer's real-time factor

Anything that is not exactly this size, or carries another magic or version,
is rejected by :func:`decode` with :class:`StreamFormatError`; receivers count
and drop such datagrams.

Tether datagram, version 1 (``kaxan run --system`` with an umbilical; little-endian,
52 + 24 n bytes), sent just *before* the state message it belongs to, with its seq::

    offset  type       field
    0       4 bytes    magic  b"KXTE"
    4       uint16     version (1)
    6       uint16     n: number of points, 2..256 (surface end, the cable's nodes,
                       the vehicle's attachment point)
    8       uint32     seq of the state message it goes with
    12      float64    t: simulation time [s]
    20      float64    paid_out: unstretched length paid out by the winch [m]
    28      float64    tension_top: tension at the surface end [N]
    36      float64    tension_rov: tension at the vehicle end [N]
    44      float64    distance: straight distance between the ends [m]
    52      n*3*float64  the points x, y, z [m] (NED), surface end first

:class:`StreamReceiver` attaches it to the state message with the same seq
(``StateMessage.tether``).  A single-FMU run sends none, so its stream is byte for byte
the v1 stream; a viewer that predates the tether counts the tether datagrams as
rejected ("datagram has 316 bytes, expected 188") and draws the vehicle as before.

Sensor datagram (the pilot's instruments, :mod:`kaxan.runner.formats.sensors`: magic ``KXSE``,
76 bytes), sent just before the state message it belongs to, with its seq, like the tether's;
:class:`StreamReceiver` attaches it as ``StateMessage.sensors``.

Addresses are resolved once, up front, with a time limit (:func:`resolve_address`): an
unknown host or an address this machine cannot listen on is a :class:`NetworkError`
naming ``HOST:PORT`` and the reason, never a silent stall or a bare errno.
"""
from __future__ import annotations

import math
import socket
import struct
import threading
from dataclasses import dataclass, field

from ..common.errors import InputError
from .sensors import SENSOR_MAGIC, SensorFormatError, decode_sensors, encode_sensors

MAGIC = b"KXAN"
VERSION = 1
DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 47800

_FORMAT = struct.Struct("<4sHHI" + "d" * 22)
MESSAGE_SIZE = _FORMAT.size

FLAG_DEPTH_HOLD = 1 << 0
FLAG_HEADING_HOLD = 1 << 1
FLAG_CAMERA_RESET = 1 << 2
FLAG_PAD_CONNECTED = 1 << 3
FLAG_FAILSAFE = 1 << 4
FLAG_TEST_MODE = 1 << 5


def parse_host_port(text: str, allow_zero: bool = False) -> tuple[str, int]:
    """``"HOST:PORT"`` -> (host, port); usable as an argparse ``type=``.

    The port is 1..65535 (0, "any free port", too with ``allow_zero``); an IPv6
    host may be written in brackets (``[::1]:47800``).  Raises
    ``argparse.ArgumentTypeError`` (a plain sentence) otherwise.
    """
    import argparse

    host, sep, port = str(text).rpartition(":")
    if host.startswith("[") and host.endswith("]"):
        host = host[1:-1]
    if not sep or not host:
        raise argparse.ArgumentTypeError(f"expected HOST:PORT, got {text!r}")
    if not port.isdigit():
        raise argparse.ArgumentTypeError(f"port {port!r} is not a number (in {text!r})")
    p = int(port)
    lo = 0 if allow_zero else 1
    if not lo <= p <= 65535:
        raise argparse.ArgumentTypeError(f"port {p} out of range {lo}..65535 (in {text!r})")
    return host, p


class NetworkError(InputError, OSError):
    """An address that cannot be resolved, or bound to; the message names HOST:PORT."""


#: seconds a name lookup may take before the address counts as unresolvable
RESOLVE_TIMEOUT = 3.0
_resolved: dict[tuple[str, int, bool], tuple] = {}


def _show(host: str, port: int) -> str:
    return f"[{host}]:{port}" if ":" in host else f"{host}:{port}"


def resolve_address(host: str, port: int, passive: bool = False,
                    timeout: float = RESOLVE_TIMEOUT) -> tuple[int, tuple]:
    """(address family, socket address) of HOST:PORT for UDP, resolved once per process.

    The lookup runs in a helper thread so a resolver that hangs costs ``timeout`` seconds
    at most; an unknown host raises :class:`NetworkError`."""
    key = (host, int(port), passive)
    if key in _resolved:
        return _resolved[key]
    box: dict = {}

    def lookup():
        try:
            box["result"] = socket.getaddrinfo(host, port, type=socket.SOCK_DGRAM,
                                               flags=socket.AI_PASSIVE if passive else 0)
        except (OSError, UnicodeError) as exc:
            box["error"] = exc

    worker = threading.Thread(target=lookup, daemon=True, name="kaxan-resolve")
    worker.start()
    worker.join(timeout)
    if worker.is_alive():
        raise NetworkError(f"{_show(host, port)}: cannot resolve host {host!r} "
                           f"(no answer within {timeout:g} s)")
    if "error" in box:
        exc = box["error"]
        reason = getattr(exc, "strerror", None) or str(exc)
        raise NetworkError(f"{_show(host, port)}: cannot resolve host {host!r} ({reason})")
    family, _, _, _, sockaddr = box["result"][0]
    _resolved[key] = (family, sockaddr)
    return _resolved[key]


class StreamFormatError(ValueError):
    """A datagram that is not a valid version-1 state message (or tether datagram)."""


TETHER_MAGIC = b"KXTE"
TETHER_VERSION = 1
MAX_TETHER_POINTS = 256
_TETHER_HEAD = struct.Struct("<4sHHI5d")
TETHER_HEADER_SIZE = _TETHER_HEAD.size


@dataclass
class TetherMessage:
    """The umbilical at one instant (module docstring): readings and the points to draw."""

    seq: int = 0
    t: float = 0.0
    paid_out: float = 0.0
    tension_top: float = 0.0
    tension_rov: float = 0.0
    distance: float = 0.0
    points: tuple = ()          # ((x, y, z), ...) NED, surface end first, vehicle end last


def encode_tether(msg: TetherMessage) -> bytes:
    """Pack a tether datagram (52 + 24 n bytes)."""
    n = len(msg.points)
    if not 2 <= n <= MAX_TETHER_POINTS or any(len(p) != 3 for p in msg.points):
        raise ValueError(f"a tether needs 2..{MAX_TETHER_POINTS} points of 3 coordinates, got {n}")
    head = _TETHER_HEAD.pack(TETHER_MAGIC, TETHER_VERSION, n, msg.seq & 0xFFFFFFFF, msg.t, msg.paid_out,
                             msg.tension_top, msg.tension_rov, msg.distance)
    return head + struct.pack(f"<{3 * n}d", *(c for p in msg.points for c in p))


def decode_tether(data: bytes) -> TetherMessage:
    """Unpack a tether datagram; StreamFormatError naming what is wrong."""
    if len(data) < TETHER_HEADER_SIZE:
        raise StreamFormatError(f"tether datagram has {len(data)} bytes, fewer than its header")
    magic, version, n, seq, *values = _TETHER_HEAD.unpack_from(data)
    if magic != TETHER_MAGIC:
        raise StreamFormatError(f"bad magic {magic!r}")
    if version != TETHER_VERSION:
        raise StreamFormatError(f"unsupported tether version {version}, this build reads {TETHER_VERSION}")
    if not 2 <= n <= MAX_TETHER_POINTS or len(data) != TETHER_HEADER_SIZE + 24 * n:
        raise StreamFormatError(f"tether datagram has {len(data)} bytes for {n} points")
    coords = struct.unpack_from(f"<{3 * n}d", data, TETHER_HEADER_SIZE)
    if not all(math.isfinite(v) for v in values) or not all(math.isfinite(c) for c in coords):
        raise StreamFormatError("non-finite value in tether datagram")
    points = tuple(coords[i:i + 3] for i in range(0, 3 * n, 3))
    return TetherMessage(seq, values[0], values[1], values[2], values[3], values[4], points)


@dataclass
class StateMessage:
    """One vehicle state sample as sent to the viewer (see module docstring)."""

    seq: int = 0
    t: float = 0.0
    eta: tuple[float, ...] = (0.0,) * 6
    nu: tuple[float, ...] = (0.0,) * 6
    voltages: tuple[float, ...] = (0.0,) * 4
    depth_ref: float = 0.0
    heading_ref: float = 0.0
    camera_angle: float = 45.0
    camera_height: float = -3.0
    wall_time: float = 0.0
    flags: int = 0
    version: int = field(default=VERSION)
    tether: TetherMessage | None = None   # sent as its own datagram (module docstring)
    sensors: object = None                # formats.sensors.SensorMessage, its own datagram too

    def has(self, flag: int) -> bool:
        """True if the given FLAG_* bit is set."""
        return bool(self.flags & flag)


def encode(msg: StateMessage) -> bytes:
    """Pack a message into its 188-byte datagram."""
    if len(msg.eta) != 6 or len(msg.nu) != 6 or len(msg.voltages) != 4:
        raise ValueError("eta and nu need 6 values, voltages 4")
    return _FORMAT.pack(
        MAGIC, VERSION, msg.flags & 0xFFFF, msg.seq & 0xFFFFFFFF, msg.t,
        *msg.eta, *msg.nu, *msg.voltages, msg.depth_ref, msg.heading_ref,
        msg.camera_angle, msg.camera_height, msg.wall_time)


def decode(data: bytes) -> StateMessage:
    """Unpack a datagram; raise StreamFormatError naming what is wrong."""
    if len(data) != MESSAGE_SIZE:
        raise StreamFormatError(f"datagram has {len(data)} bytes, expected {MESSAGE_SIZE}")
    magic, version, flags, seq, *values = _FORMAT.unpack(data)
    if magic != MAGIC:
        raise StreamFormatError(f"bad magic {magic!r}")
    if version != VERSION:
        raise StreamFormatError(f"unsupported version {version}, this build reads {VERSION}")
    if not all(math.isfinite(v) for v in values):
        raise StreamFormatError("non-finite value in message")
    return StateMessage(seq=seq, t=values[0], eta=tuple(values[1:7]), nu=tuple(values[7:13]),
                        voltages=tuple(values[13:17]), depth_ref=values[17],
                        heading_ref=values[18], camera_angle=values[19],
                        camera_height=values[20], wall_time=values[21], flags=flags,
                        version=version)


class StreamSender:
    """Non-blocking UDP sender; a missing listener is not an error."""

    def __init__(self, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT):
        self.address = (host, port)
        self.sent = 0
        self.tethers_sent = 0
        self.dropped = 0
        self._seq = 0
        family, self._sockaddr = resolve_address(host, port)   # once: sendto must not look up
        self._sock = socket.socket(family, socket.SOCK_DGRAM)
        self._sock.setblocking(False)

    def send(self, msg: StateMessage) -> None:
        """Stamp the next sequence number on msg and send it; never blocks."""
        msg.seq = self._seq
        self._seq = (self._seq + 1) & 0xFFFFFFFF
        if msg.sensors is not None:          # first, as the tether's
            msg.sensors.seq = msg.seq
            try:
                self._sock.sendto(encode_sensors(msg.sensors), self._sockaddr)
            except (BlockingIOError, ConnectionRefusedError, OSError):
                self.dropped += 1
        if msg.tether is not None:           # first: the receiver attaches it to the state
            msg.tether.seq = msg.seq
            self._send_tether(msg.tether)
        self._send(encode(msg))

    def send_state(self, t: float, eta_nu, voltages, depth_ref: float, heading_ref: float,
                   camera_angle: float, camera_height: float, wall_time: float, flags: int,
                   tether: TetherMessage | None = None, sensors=None) -> None:
        """:meth:`send` of a StateMessage with these fields, without making one (the loop's
        path, 50 times a second): ``eta_nu`` the 12 values eta then nu, ``voltages`` 4;
        ``sensors`` a formats.sensors.SensorMessage or None."""
        seq = self._seq
        self._seq = (seq + 1) & 0xFFFFFFFF
        if sensors is not None:              # first, as the tether's
            sensors.seq = seq
            try:
                self._sock.sendto(encode_sensors(sensors), self._sockaddr)
            except (BlockingIOError, ConnectionRefusedError, OSError):
                self.dropped += 1
        if tether is not None:
            tether.seq = seq
            self._send_tether(tether)
        self._send(_FORMAT.pack(MAGIC, VERSION, flags & 0xFFFF, seq, t, *eta_nu, *voltages, depth_ref,
                                heading_ref, camera_angle, camera_height, wall_time))

    def _send_tether(self, tether: TetherMessage) -> None:
        try:
            self._sock.sendto(encode_tether(tether), self._sockaddr)
            self.tethers_sent += 1
        except (BlockingIOError, ConnectionRefusedError, OSError):
            self.dropped += 1

    def _send(self, datagram: bytes) -> None:
        try:
            self._sock.sendto(datagram, self._sockaddr)
            self.sent += 1
        except (BlockingIOError, ConnectionRefusedError, OSError):
            # Full socket buffer or ICMP port-unreachable: drop, never stall the loop.
            self.dropped += 1

    def close(self) -> None:
        self._sock.close()


class StreamReceiver:
    """Non-blocking UDP receiver that counts and drops malformed datagrams."""

    def __init__(self, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT):
        family, sockaddr = resolve_address(host, port, passive=True)
        self._sock = socket.socket(family, socket.SOCK_DGRAM)
        try:
            self._sock.bind(sockaddr)
        except OSError as exc:
            self._sock.close()
            hint = {98: " (another viewer or program listens there: choose another port)",
                    99: " (not an address of this machine)",
                    13: " (ports below 1024 need privileges)"}.get(exc.errno, "")
            raise NetworkError(f"cannot listen on {_show(host, port)}: "
                               f"{exc.strerror or exc}{hint}") from None
        self._sock.setblocking(False)
        self.address = self._sock.getsockname()
        self.received = 0
        self.rejected = 0
        self.tethers = 0                 # tether datagrams taken
        self.last_error = ""
        self._tether: TetherMessage | None = None   # waiting for its state message
        self._sensors = None                         # likewise (formats.sensors.SensorMessage)
        self.sensors = 0                             # sensor datagrams taken

    def poll(self) -> list[StateMessage]:
        """Return every valid message waiting in the socket (possibly none)."""
        messages = []
        while True:
            try:
                data = self._sock.recv(65536)
            except (BlockingIOError, InterruptedError):
                break
            except OSError as exc:  # e.g. ICMP errors surfaced on some platforms
                self.last_error = str(exc)
                break
            try:
                if data[:4] == TETHER_MAGIC:
                    self._tether = decode_tether(data)
                    self.tethers += 1
                    continue
                if data[:4] == SENSOR_MAGIC:
                    self._sensors = decode_sensors(data)
                    self.sensors += 1
                    continue
                msg = decode(data)
                if self._tether is not None and self._tether.seq == msg.seq:
                    msg.tether, self._tether = self._tether, None
                if self._sensors is not None and self._sensors.seq == msg.seq:
                    msg.sensors, self._sensors = self._sensors, None
                messages.append(msg)
                self.received += 1
            except (StreamFormatError, SensorFormatError) as exc:
                self.rejected += 1
                self.last_error = str(exc)
        return messages

    def close(self) -> None:
        self._sock.close()
