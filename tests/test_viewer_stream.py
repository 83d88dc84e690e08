"""The viewer's live source: fuzzed datagrams are counted and dropped, interpolation, link status."""
from __future__ import annotations

import math
import random
import socket
import struct

import numpy as np
import pytest

from conftest import require_gl_context

from kaxan.runner.formats.stream import (FLAG_CAMERA_RESET, MAGIC, MESSAGE_SIZE, VERSION, StateMessage, StreamReceiver,
                           encode)
from kaxan.viewer.live import LiveSource, interpolate

# The wire layout written out here from the stream.py docstring (offsets), not taken from its Struct.
LAYOUT = struct.Struct("<4sHHI22d")


def valid_datagram(rng: random.Random, seq: int) -> bytes:
    values = [rng.choice([rng.uniform(-1e3, 1e3), rng.uniform(-1e300, 1e300), 0.0, -0.0, 5e-324])
              for _ in range(22)]
    return LAYOUT.pack(MAGIC, VERSION, rng.randrange(65536), seq, *values)


def invalid_datagram(rng: random.Random) -> bytes:
    good = valid_datagram(rng, rng.randrange(2 ** 32))
    kind = rng.randrange(7)
    if kind == 0:                                    # truncated
        return good[:rng.randrange(MESSAGE_SIZE)]
    if kind == 1:                                    # oversized
        return good + bytes(rng.randrange(1, 2000))
    if kind == 2:                                    # wrong version
        return good[:4] + struct.pack("<H", rng.choice([0, 2, 3, 255, 65535])) + good[6:]
    if kind == 3:                                    # wrong magic
        return b"KXAM" + good[4:]
    if kind == 4:                                    # non-finite value
        k = 12 + 8 * rng.randrange(22)
        return good[:k] + struct.pack("<d", rng.choice([math.nan, math.inf, -math.inf])) + good[k + 8:]
    if kind == 5:                                    # random junk of any length but the right one
        n = rng.choice([0, 1, 4, 187, 189, 376, rng.randrange(1, 1400)])
        n = n if n != MESSAGE_SIZE else n + 1
        return bytes(rng.randrange(256) for _ in range(n))
    return b"\x00" * 9000                            # large junk datagram


def test_fuzz_datagrams_counted_and_never_crash():
    rng = random.Random(20261214)
    recv = StreamReceiver("127.0.0.1", 0)
    source = LiveSource(recv)
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    n_valid = n_invalid = 0
    now = 100.0
    try:
        for i in range(3000):
            if rng.random() < 0.3:
                tx.sendto(valid_datagram(rng, i), recv.address)
                n_valid += 1
            else:
                tx.sendto(invalid_datagram(rng), recv.address)
                n_invalid += 1
            if i % 20 == 19:  # drain often: localhost UDP drops when the buffer fills
                now += 0.01
                source.update(now)
                msg = source.state(now)
                assert msg is None or isinstance(msg, StateMessage)
        for _ in range(50):
            now += 0.01
            source.update(now)
            if source.received + source.rejected == n_valid + n_invalid:
                break
        assert source.received == n_valid
        assert source.rejected == n_invalid
        assert source.state(now) is not None
    finally:
        tx.close()
        recv.close()


def test_extreme_states_render_without_error():
    """Finite but absurd values (1e300 m, 1e300 rad) are drawable: clamped, not crashing."""
    from kaxan.viewer.hud import HudInfo
    from kaxan.viewer.offscreen import Offscreen
    from kaxan.viewer.render import ViewSettings
    require_gl_context()
    off = Offscreen((96, 64))
    rng = random.Random(5)
    try:
        for k in range(12):
            vals = [rng.choice([1e300, -1e300, 1e-300, 0.0, 7.0]) for _ in range(22)]
            msg = StateMessage(t=vals[0], eta=tuple(vals[1:7]), nu=tuple(vals[7:13]), voltages=tuple(vals[13:17]),
                               depth_ref=vals[17], heading_ref=vals[18], camera_angle=vals[19],
                               camera_height=vals[20], wall_time=vals[21], flags=rng.randrange(65536))
            for mode in ("orbit", "front", "split"):
                off.draw(msg, ViewSettings(mode=mode), HudInfo(state=msg, link="X", rtf=vals[5], fps=vals[6]))
        assert off.pixels().shape == (64, 96, 3)
    finally:
        off.release()


class _FakeReceiver:
    address = ("127.0.0.1", 0)
    received = rejected = 0

    def __init__(self):
        self.queue = []

    def poll(self):
        out, self.queue = self.queue, []
        return out


def msg_at(t, x, psi, seq, wall=None, flags=0):
    return StateMessage(seq=seq, t=t, eta=(x, 0.0, 2.0, 0.0, 0.0, psi), wall_time=t if wall is None else wall,
                        flags=flags, camera_angle=350.0 if seq % 2 else 10.0)


def test_interpolates_between_samples_on_sender_clock():
    rx = _FakeReceiver()
    src = LiveSource(rx, delay=0.05, drift=0.0)
    # sender at 50 Hz; the viewer's clock is 1000 s ahead of the sender's, arrival jitter up to 30 ms
    jitter = [0.0, 0.03, 0.01, 0.0, 0.02, 0.0, 0.025, 0.0]
    for k in range(8):
        rx.queue.append(msg_at(0.02 * k, 0.1 * k, math.pi - 0.01 + 0.004 * k, k))
        src.update(1000.0 + 0.02 * k + jitter[k])
    # offset = minimum (arrival - wall) = 1000 s; display time = now - 1000 - 0.05
    now = 1000.0 + 0.11 + 0.05
    src.update(now)
    s = src.state(now)
    assert s.t == pytest.approx(0.11, abs=1e-6)   # (jitter never shifts the display clock)
    assert s.eta[0] == pytest.approx(0.55, abs=1e-6)
    # psi crosses +pi between samples 2 and 3: interpolated along the short arc
    a, b = math.pi - 0.01 + 0.004 * 5, math.pi - 0.01 + 0.004 * 6
    expected = a + (b - a) * 0.5
    assert math.remainder(s.eta[5] - expected, 2 * math.pi) == pytest.approx(0.0, abs=1e-9)


def test_interpolate_angles_short_arc():
    a = StateMessage(eta=(0, 0, 0, 0, 0, math.radians(170)), camera_angle=350.0)
    b = StateMessage(eta=(0, 0, 0, 0, 0, math.radians(-170)), camera_angle=10.0)
    m = interpolate(a, b, 0.5)
    assert abs(math.remainder(m.eta[5] - math.pi, 2 * math.pi)) < 1e-9
    assert math.remainder(m.camera_angle, 360.0) == pytest.approx(0.0, abs=1e-9)


def test_holds_newest_and_link_timeout():
    rx = _FakeReceiver()
    src = LiveSource(rx, timeout=1.0)
    assert src.state(5.0) is None and not src.link_ok(5.0)
    rx.queue.append(msg_at(1.0, 3.0, 0.0, 1))
    src.update(5.0)
    assert src.link_ok(5.5)
    assert src.state(9.0).eta[0] == 3.0            # no newer data: hold the last state
    assert not src.link_ok(6.01)                   # "no signal" after 1 s of silence


def test_restart_clears_buffer_and_camera_reset_counted():
    rx = _FakeReceiver()
    src = LiveSource(rx)
    for k in range(5):
        rx.queue.append(msg_at(10.0 + 0.1 * k, float(k), 0.0, 100 + k))
    src.update(50.0)
    rx.queue.append(msg_at(0.05, 9.0, 0.0, 0, flags=FLAG_CAMERA_RESET))  # runner restarted
    rx.queue.append(msg_at(0.1, 9.0, 0.0, 1, flags=FLAG_CAMERA_RESET))
    src.update(51.0)
    assert src.restarts == 1
    assert len(src.samples) == 2
    assert src.camera_resets == 1                  # the flag counted once per press (rising edge)
    assert src.state(60.0).eta[0] == 9.0


def test_real_time_factor():
    rx = _FakeReceiver()
    src = LiveSource(rx)
    for k in range(40):   # simulation runs at half speed: 0.01 s simulated per 0.02 s sent
        rx.queue.append(StateMessage(seq=k, t=0.01 * k, wall_time=5.0 + 0.02 * k))
    src.update(10.0)
    assert src.real_time_factor() == pytest.approx(0.5, rel=1e-9)


def test_listens_on_localhost_by_default():
    src = LiveSource.listen("127.0.0.1", 0)
    try:
        assert src.receiver.address[0] == "127.0.0.1"
    finally:
        src.close()
    from kaxan.viewer.view import build_parser
    args = build_parser().parse_args([])
    assert args.listen is None   # -> kaxan.runner.formats.stream defaults 127.0.0.1:47800 in view.window()


def test_live_stream_end_to_end():
    """Messages from the runner's StreamSender arrive through the real socket."""
    from kaxan.runner.formats.stream import StreamSender
    src = LiveSource.listen("127.0.0.1", 0, delay=0.0)
    tx = StreamSender(*src.receiver.address[:2])
    try:
        for k in range(5):
            tx.send(StateMessage(t=0.1 * k, eta=(k, 0, 1, 0, 0, 0), wall_time=1.0 + 0.1 * k))
        got = 0
        for _ in range(100):
            got += src.update(20.0)
            if got == 5:
                break
        assert got == 5 and src.state(1e9).eta[0] == 4
        assert len(encode(StateMessage())) == MESSAGE_SIZE == LAYOUT.size
    finally:
        tx.close()
        src.close()
    assert np.isfinite(src.offset)


def test_slow_stream_gets_longer_playout_delay():
    rx = _FakeReceiver()
    src = LiveSource(rx, delay=0.06, drift=0.0)
    for k in range(30):                      # a 10 Hz stream
        rx.queue.append(msg_at(0.1 * k, float(k), 0.0, k))
        src.update(50.0 + 0.1 * k)
    assert src.playout_delay == pytest.approx(0.15, rel=1e-6)
    now = 50.0 + 2.9 + 0.001
    s = src.state(now)                       # between two samples, not stuck on the newest
    assert 27.0 < s.eta[0] < 28.0
