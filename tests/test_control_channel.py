"""The window <-> runner control channel and the runner's side of it (no window needed)."""
from __future__ import annotations

import math
import socket
import time

import pytest

from kaxan.runner.formats.control import ControlClient, ControlServer
from kaxan.runner.live.remote import RemoteInput


def pump(remote, want, timeout=3.0):
    t0, got = time.monotonic(), []
    while time.monotonic() - t0 < timeout:
        got += remote.poll()
        if want(got):
            return got
        time.sleep(0.01)
    return got


def test_input_actions_watchdog_and_closing():
    srv = ControlServer("127.0.0.1", 0)
    clock = [0.0]
    remote = RemoteInput(srv, log=lambda m: None, watchdog=2.0, clock=lambda: clock[0])
    cl = ControlClient(*srv.address)
    try:
        cl.send({"type": "hello", "version": 1, "role": "window"})
        cl.send({"type": "input", "source": "pad", "pad": "Pad", "connected": True, "surge": 9.0, "sway": -2.5,
                 "depth_rate": 0.3, "orbit_rate": 0.0, "height_rate": 0.0})
        cl.send({"type": "action", "action": "toggle_heading_hold"})
        cl.send({"type": "action", "action": "format_disk"})
        got = pump(remote, lambda a: "toggle_heading_hold" in a)
        # the window's hello makes it the window (window_opened), then its action; format_disk dropped
        assert got == ["window_opened", "toggle_heading_hold"] and remote.rejected == 1
        cmd = remote.command()
        assert (cmd.surge, cmd.sway, cmd.depth_rate) == (5.0, -2.5, 0.3)      # clamped to +-5 V
        assert remote.connected and remote.pad_name == "Pad"
        with pytest.raises(ValueError, match="JSON|compliant|inf"):          # JSON refuses inf ...
            cl.send({"type": "input", "surge": math.inf})
        cl._peer.send(b'{"type": "input", "surge": NaN}\nnot json\n')           # ... a peer may not
        pump(remote, lambda a: remote.rejected >= 3, 1.0)
        assert remote.rejected == 3 and remote.command().surge == 5.0           # the last good command
        clock[0] = 2.5                                                          # 2.5 s without input
        assert "input_lost" in remote.poll()
        cl.send({"type": "input", "surge": 1.0, "sway": 0.0, "depth_rate": 0.0, "orbit_rate": 0.0,
                 "height_rate": 0.0})
        assert "input_back" in pump(remote, lambda a: "input_back" in a)
        remote.send({"type": "status", "t": 1.0})
        msgs = []
        t0 = time.monotonic()
        while not msgs and time.monotonic() - t0 < 2:
            msgs = cl.poll()
        assert msgs == [{"type": "status", "t": 1.0}]
        cl.close()
        assert pump(remote, lambda a: "window_closed" in a) == ["window_closed"]
    finally:
        srv.close()


def test_the_control_port_listens_on_loopback_only():
    srv = ControlServer()
    try:
        assert srv.address[0] == "127.0.0.1"
    finally:
        srv.close()
