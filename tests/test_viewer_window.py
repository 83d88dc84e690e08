"""The real window loop: `python -m viewer` under Xvfb (or the current display) fed by the runner's sender."""
from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

from runner.stream import FLAG_DEPTH_HOLD, StateMessage, StreamSender


def _command():
    if os.environ.get("DISPLAY"):
        return []
    xvfb = shutil.which("xvfb-run")
    if xvfb is None:
        pytest.skip("no display and no xvfb-run (Debian package xvfb) for the window test")
    return [xvfb, "-a", "-s", "-screen 0 640x480x24"]


def test_window_shows_live_stream_then_no_signal(tmp_path):
    prefix = _command()
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    shot = tmp_path / "window.png"
    env = dict(os.environ)
    env.pop("SDL_VIDEODRIVER", None)          # conftest's dummy driver has no OpenGL
    proc = subprocess.Popen(prefix + [sys.executable, "-m", "viewer", "--listen", f"127.0.0.1:{port}",
                                      "--size", "320x180", "--duration", "6", "--save-on-exit", str(shot)],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    tx = StreamSender("127.0.0.1", port)
    try:
        t0 = time.monotonic()
        k = 0
        while proc.poll() is None and time.monotonic() - t0 < 3.5:   # then silence: "no signal"
            now = time.monotonic()
            tx.send(StateMessage(t=0.02 * k, eta=(0.01 * k, 0.0, 6.0, 0.0, 0.0, 0.0), voltages=(2.5, 2.5, 0, 0),
                                 depth_ref=6.0, wall_time=now, flags=FLAG_DEPTH_HOLD))
            k += 1
            time.sleep(0.02)
        out, _ = proc.communicate(timeout=30)
    finally:
        tx.close()
        if proc.poll() is None:
            proc.kill()
    if proc.returncode != 0 and ("cannot open" in out or "no OpenGL" in out or "GLX" in out):
        pytest.skip(f"no OpenGL window here: {out.strip()[-300:]}")
    assert proc.returncode == 0, out
    assert "frames/s" in out
    received = int(out.split("stream 127.0.0.1:")[1].split(":")[1].split()[0])
    assert received > 10, out
    from PIL import Image
    img = np.asarray(Image.open(shot).convert("RGB")).astype(int)
    assert img.shape == (180, 320, 3)
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    yellow = (r > 110) & (g > 80) & (b < 60) & (r - b > 80)
    rows, cols = np.nonzero(yellow)
    assert len(rows) > 50, "ROV not drawn"
    assert abs(cols.mean() - 160) < 15 and abs(rows.mean() - 90) < 20   # orbit view: ROV in the centre
    from viewer.hud import layout
    x, y, w, h = layout(320, 180)["link"]
    link = img[y:y + h, x:x + w]
    red = (link[..., 0] > 180) & (link[..., 1] < 100)
    assert red.sum() > 10, "stream stopped 2.5 s before the end: link must read NO SIGNAL in red"
