"""Live state from the runner's UDP stream, interpolated for display-rate rendering.

Usage::

    source = LiveSource.listen("127.0.0.1", 47800)
    while running:
        now = time.monotonic()
        source.update(now)                 # drain the socket (never blocks)
        msg = source.state(now)            # StateMessage interpolated for this frame, or None

The runner sends at its communication rate (e.g. 50-100 Hz); the viewer draws
at the display rate.  Each message carries the sender's monotonic clock
(``wall_time``); the viewer plays the messages back ``delay`` seconds (or 1.5
message intervals, if longer: a slow stream) behind the newest one on that clock, so every frame falls between two received
samples and positions and angles are interpolated linearly (angles along the
shorter arc).  Offset between the two clocks: the smallest
``arrival - wall_time`` seen (network latency jitter only ever adds), allowed to
creep up slowly so clock drift does not freeze the picture.  A message whose
``wall_time`` or ``seq`` goes backwards (runner restarted) clears the buffer.

A run with a tether (``kaxan run --system``) sends its datagram with each state; its points
are interpolated too (when both samples have the same number), and a sample whose tether
datagram was lost keeps the previous one.  The pilot's instruments (a run whose HUD flies by
them) come at 10 Hz: a state without its sensor datagram keeps the last one.

Malformed datagrams are counted and dropped by
:class:`kaxan.runner.formats.stream.StreamReceiver`; the link is "no signal" when no valid
message arrived for ``timeout`` seconds.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import replace

from ..runner.thesis.reference_model import ssa
from ..runner.formats.stream import FLAG_CAMERA_RESET, StateMessage, StreamReceiver


def _lerp(a: float, b: float, s: float) -> float:
    return a + (b - a) * s


def _lerp_angle(a: float, b: float, s: float, period: float = 2 * math.pi) -> float:
    """From a towards b along the shorter arc (`period` 2 pi for radians, 360 for degrees)."""
    turn = 2 * math.pi / period
    return a + ssa((b - a) * turn) / turn * s


def _interpolate_tether(a, b, s: float):
    if a is None or b is None or len(a.points) != len(b.points):
        return (a if s < 0.5 else b) or a or b
    return replace(b if s >= 0.5 else a, t=_lerp(a.t, b.t, s), paid_out=_lerp(a.paid_out, b.paid_out, s),
                   tension_top=_lerp(a.tension_top, b.tension_top, s),
                   tension_rov=_lerp(a.tension_rov, b.tension_rov, s),
                   distance=_lerp(a.distance, b.distance, s),
                   points=tuple(tuple(_lerp(x, y, s) for x, y in zip(p, q)) for p, q in zip(a.points, b.points)))


def interpolate(a: StateMessage, b: StateMessage, s: float) -> StateMessage:
    """State between a (s = 0) and b (s = 1); angles along the shorter arc, flags from the nearer."""
    s = min(max(s, 0.0), 1.0)
    eta = tuple(_lerp(a.eta[i], b.eta[i], s) for i in range(3)) + \
        tuple(_lerp_angle(a.eta[i], b.eta[i], s) for i in range(3, 6))
    near = a if s < 0.5 else b
    return replace(
        near, t=_lerp(a.t, b.t, s), eta=eta,
        nu=tuple(_lerp(x, y, s) for x, y in zip(a.nu, b.nu)),
        voltages=tuple(_lerp(x, y, s) for x, y in zip(a.voltages, b.voltages)),
        depth_ref=_lerp(a.depth_ref, b.depth_ref, s),
        heading_ref=_lerp_angle(a.heading_ref, b.heading_ref, s),
        camera_angle=_lerp_angle(a.camera_angle, b.camera_angle, s, 360.0),
        camera_height=_lerp(a.camera_height, b.camera_height, s),
        wall_time=_lerp(a.wall_time, b.wall_time, s),
        tether=_interpolate_tether(a.tether, b.tether, s))


class LiveSource:
    """Buffer of received states with clock alignment, interpolation and link status."""

    def __init__(self, receiver, delay: float = 0.06, timeout: float = 1.0, buffer: int = 256,
                 drift: float = 0.002):
        self.receiver = receiver
        self.delay = delay
        self.timeout = timeout
        self.drift = drift          # s of offset creep allowed per s
        self.samples: deque = deque(maxlen=buffer)   # (sender time, StateMessage)
        self.offset: float | None = None
        self.last_arrival: float | None = None
        self.camera_resets = 0
        self.restarts = 0
        self.interval: float | None = None   # running mean of the sender's message interval [s]
        self._last_update: float | None = None

    @classmethod
    def listen(cls, host: str, port: int, **kwargs) -> "LiveSource":
        return cls(StreamReceiver(host, port), **kwargs)

    @property
    def address(self) -> str:
        host, port = self.receiver.address[:2]
        return f"{host}:{port}"

    @property
    def received(self) -> int:
        return self.receiver.received

    @property
    def rejected(self) -> int:
        return self.receiver.rejected

    def update(self, now: float) -> int:
        """Drain the receiver; returns the number of valid messages taken."""
        if self._last_update is not None and self.offset is not None:
            self.offset += self.drift * max(0.0, now - self._last_update)
        self._last_update = now
        msgs = self.receiver.poll()
        for msg in msgs:
            self.add(msg, now)
        return len(msgs)

    def add(self, msg: StateMessage, now: float) -> None:
        """Take one message that arrived at local time `now`."""
        key = msg.wall_time if msg.wall_time > 0.0 else now
        if self.samples:
            last_key, last = self.samples[-1]
            seq_back = ((msg.seq - last.seq) & 0xFFFFFFFF) > 0x7FFFFFFF
            if key < last_key - 1e-9 or seq_back:
                self.samples.clear()
                self.offset = None
                self.restarts += 1
            elif key <= last_key:  # same time stamp: keep the newer content
                self.samples.pop()
            else:
                if msg.tether is None and last.tether is not None:   # its datagram was lost
                    msg.tether = last.tether
                if msg.sensors is None and last.sensors is not None:  # they come at 10 Hz: the last holds
                    msg.sensors = last.sensors
                gap = min(key - last_key, 1.0)
                self.interval = gap if self.interval is None else 0.95 * self.interval + 0.05 * gap
        if msg.flags & FLAG_CAMERA_RESET:
            prev = self.samples[-1][1] if self.samples else None
            if prev is None or not prev.flags & FLAG_CAMERA_RESET:
                self.camera_resets += 1
        self.samples.append((key, msg))
        self.offset = now - key if self.offset is None else min(self.offset, now - key)
        self.last_arrival = now

    @property
    def playout_delay(self) -> float:
        """How far behind the newest sample frames are drawn: `delay`, or 1.5 sender intervals if longer."""
        return max(self.delay, 1.5 * self.interval) if self.interval is not None else self.delay

    def link_ok(self, now: float) -> bool:
        return self.last_arrival is not None and now - self.last_arrival <= self.timeout

    def state(self, now: float) -> StateMessage | None:
        """The interpolated state to draw at local time `now` (None before the first message)."""
        if not self.samples:
            return None
        target = now - self.offset - self.playout_delay
        first_key, first = self.samples[0]
        if target <= first_key:
            return first
        last_key, last = self.samples[-1]
        if target >= last_key:
            return last
        lo, hi = 0, len(self.samples) - 1       # binary search for the bracketing pair
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if self.samples[mid][0] <= target:
                lo = mid
            else:
                hi = mid
        (ka, a), (kb, b) = self.samples[lo], self.samples[hi]
        return interpolate(a, b, (target - ka) / (kb - ka))

    def real_time_factor(self, window: float = 1.0) -> float | None:
        """Simulated seconds per sender second over about the last `window` seconds."""
        if len(self.samples) < 2:
            return None
        k1, m1 = self.samples[-1]
        for k0, m0 in reversed(self.samples):
            if k1 - k0 >= window:
                break
        if k1 - k0 <= 0.05:
            return None
        return (m1.t - m0.t) / (k1 - k0)

    def close(self) -> None:
        self.receiver.close()

