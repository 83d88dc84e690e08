"""The real window loop: `python -m kaxan.viewer` under Xvfb (or the current display) fed by the runner's sender."""
from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

from conftest import default_sigint, free_port
from kaxan.runner.formats.stream import FLAG_DEPTH_HOLD, StateMessage, StreamSender

pytestmark = [pytest.mark.slow, pytest.mark.window]


def test_window_shows_live_stream_then_no_signal(tmp_path, xvfb):
    port = free_port()
    shot = tmp_path / "window.png"
    proc = subprocess.Popen([sys.executable, "-m", "kaxan.viewer", "--listen", f"127.0.0.1:{port}",
                                      "--size", "320x180", "--duration", "6", "--save-on-exit", str(shot)],
                            env=xvfb, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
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
    assert proc.returncode == 0, out          # the display has GL (probed by the fixture)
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
    from kaxan.viewer.hud import layout
    x, y, w, h = layout(320, 180)["link"]
    link = img[y:y + h, x:x + w]
    red = (link[..., 0] > 180) & (link[..., 1] < 100)
    assert red.sum() > 10, "stream stopped 2.5 s before the end: link must read NO SIGNAL in red"


def _port_taken(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return True
    return False


@pytest.mark.parametrize("entry", ["python -m kaxan.viewer", "kaxan view"])
@pytest.mark.parametrize("signum,status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)], ids=["SIGINT", "SIGTERM"])
def test_ctrl_c_in_the_window_exits_130_and_sigterm_143_without_traceback(xvfb, signum, status, entry):
    """SIGINT (Ctrl-C; the runner starts the viewer in its own session) or SIGTERM (what the
    runner sends it at the end; SIGTERM exited 130) while the window runs (a private Xvfb: the
    viewer is our direct child and gets our signals)."""
    port = free_port()
    program = [sys.executable, "-m", "kaxan.viewer"] if entry.startswith("python") else \
        [sys.executable, "-m", "kaxan.runner.cli", "view"]
    proc = subprocess.Popen([*program, "--listen", f"127.0.0.1:{port}", "--size", "320x180",
                             "--duration", "60"], env=xvfb, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True,
                            preexec_fn=default_sigint)
    try:
        t0 = time.monotonic()
        while not _port_taken(port) and proc.poll() is None and time.monotonic() - t0 < 30:
            time.sleep(0.05)                  # the viewer binds the stream port just before the window opens
        time.sleep(1.5)                       # window open, frames drawn
        assert proc.poll() is None, proc.communicate()[0]
        proc.send_signal(signum)
        out, _ = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == status, out
    assert "Traceback" not in out and "KeyboardInterrupt" not in out, out
    assert "frames/s" in out and f"stream 127.0.0.1:{port}" in out, out   # the normal shutdown summary


def test_ctrl_c_headless_exits_130_without_traceback(tmp_path):
    """SIGINT early (while the heavy modules import or the first PNGs render): 130, no traceback."""
    env = dict(os.environ, PYTHONFAULTHANDLER="1")
    interrupted = 0
    for delay in (0.2, 0.6, 1.0):
        proc = subprocess.Popen([sys.executable, "-m", "kaxan.viewer", "--screenshots", str(tmp_path / f"s{delay}")],
                                env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                start_new_session=True, preexec_fn=default_sigint)
        try:
            time.sleep(delay)
            proc.send_signal(signal.SIGINT)
            out, _ = proc.communicate(timeout=30)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.communicate()
        if proc.returncode in (0, -signal.SIGINT):
            # finished before the signal, or the signal came before the interpreter had
            # installed its Ctrl-C handler (slow start-up on a loaded machine): the viewer's
            # own handling was not exercised, so nothing to check for this delay
            continue
        assert proc.returncode == 130, out
        assert "Traceback" not in out and "KeyboardInterrupt" not in out, out
        interrupted += 1
    assert interrupted, "no run was interrupted inside the viewer: nothing was tested"
