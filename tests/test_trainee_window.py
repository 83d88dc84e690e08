"""The one window under a real X server (Xvfb): keys typed into it with xdotool, a pad that is
plugged in, moved and pulled out of it (SDL's virtual joystick, through pygame's real event
path), and quitting it ends the run with complete telemetry (a window that dies instead is
restarted: tests/test_window_supervision.py)."""
from __future__ import annotations

import json
import os
import socket
import stat
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from kaxan.runner.controls.keymap import DEPTH_RATE, YAW_RATE
from kaxan.runner.formats.telemetry import read_events, read_telemetry
from conftest import free_port, require_tool
from runner_helpers import REPO, require_kaxan_fmu

pytestmark = [pytest.mark.slow, pytest.mark.window]


@pytest.fixture
def display(xvfb):
    """A private Xvfb with OpenGL (conftest's xvfb), and the tools that find and type into a window."""
    require_tool("xdotool", "xdotool")
    require_tool("xwininfo", "x11-utils")
    return xvfb


def _free_port(kind=socket.SOCK_DGRAM) -> int:
    return free_port(kind)


def _window_id(env, title="KAXAN ROV trainer"):
    out = subprocess.run(["xwininfo", "-root", "-tree"], env=env, capture_output=True, text=True).stdout
    for line in out.splitlines():
        if f'"{title}"' in line:
            return line.split()[0]
    return None


def test_keys_typed_into_the_one_window_fly_the_rov_and_closing_it_ends_the_run(display, tmp_path):
    """`kaxan run` opens one window; F (deeper), D (turn psi_d right 20 deg/s), W (ahead) typed
    there reach the FMU; quitting in the window ends the run cleanly, telemetry complete."""
    fmu = require_kaxan_fmu()
    csv = tmp_path / "keys.csv"
    proc = subprocess.Popen([sys.executable, "-m", "kaxan.runner.cli", "run", "--fmu", str(fmu),
                             "--scenario", str(REPO / "scenarios" / "exercises" / "01-descend-hold.toml"),
                             "--control", "127.0.0.1:0", "--stream", f"127.0.0.1:{_free_port()}",
                             "--telemetry", str(csv), "--no-card"],
                            env=display, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        wid = None
        t0 = time.monotonic()
        while wid is None and proc.poll() is None and time.monotonic() - t0 < 60:
            time.sleep(0.3)
            wid = _window_id(display)
        if wid is None:                # the display has GL (probed): our window failed to open
            out, err = proc.communicate(timeout=20)
            pytest.fail(f"no window: {err[-2000:]}")
        assert len([ln for ln in subprocess.run(["xwininfo", "-root", "-tree"], env=display, capture_output=True,
                                                 text=True).stdout.splitlines() if "KAXAN" in ln]) == 1  # one window

        def xdo(*args):
            subprocess.run(["xdotool", *args], env=display, check=True)

        time.sleep(2.0)                           # the briefing is up: the exercise waits, paused
        xdo("key", "--window", wid, "Return")      # start
        time.sleep(1.0)
        for key, seconds in (("f", 2.0), ("d", 1.5), ("w", 1.5)):
            xdo("keydown", "--window", wid, key)
            time.sleep(seconds)
            xdo("keyup", "--window", wid, key)
        time.sleep(0.5)
        xdo("key", "--window", wid, "Escape")      # the menu: Resume ... Quit
        time.sleep(1.0)
        xdo("key", "--window", wid, "Up")          # (wraps round to Quit)
        xdo("key", "--window", wid, "Return")      # closed on purpose (a crash: test_window_supervision)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, err[-2000:]
    assert "stopped: stopped by the operator" in out, out
    d = read_telemetry(csv)
    t = d["time"]
    assert (t[1:] > t[:-1]).all() and t[-1] > 5.0
    assert f"simulated {t[-1]:.3f} s" in out           # every step that ran is in the file
    # While F was held Z_d rose at the key map's 0.6 m/s, while D was held psi_d turned at its
    # 20 deg/s (per simulated second, whatever the machine's load did to the wall-clock holds);
    # W: V1 = V2 = 5 V
    dt = np.diff(t)
    dz = np.diff(d["depth_ref"])
    deeper = dz > 0
    assert deeper.sum() >= 20 and d["depth_ref"].max() > d["depth_ref"][0] + 0.3
    np.testing.assert_allclose(dz[deeper] / dt[deeper], DEPTH_RATE, rtol=1e-6)
    dpsi = np.diff(np.unwrap(d["heading_ref"]))
    turning = np.abs(dpsi) > 1e-12
    assert turning.sum() >= 20 and (dpsi[turning] > 0).all()          # D: to starboard
    np.testing.assert_allclose(np.degrees(dpsi[turning] / dt[turning]), YAW_RATE, rtol=1e-6)
    assert d["V1_cmd"].max() == 5.0 and d["V2"].max() == 5.0
    assert set(d["heading_hold"]) == {1.0} and set(d["failsafe"]) == {0.0}


PAD_SCRIPT = textwrap.dedent("""
    import ctypes, glob, json, os, sys, threading, time
    import pygame
    from kaxan.runner.formats.control import ControlServer
    from kaxan.runner.fmi.session import FMUSession
    from kaxan.runner.formats.scenario import load_scenario
    from kaxan.runner.live.app import RunConfig, Simulator
    from kaxan.runner.live.remote import RemoteInput
    from kaxan.viewer.app import App
    from kaxan.viewer.live import LiveSource
    from kaxan.viewer.trainee import TraineeLink

    fmu, csv, port = sys.argv[1], sys.argv[2], int(sys.argv[3])
    sc = load_scenario(sys.argv[4])
    server = ControlServer("127.0.0.1", 0)
    sim = Simulator(RunConfig(fmu=fmu, scenario=sc, speed=1.0, telemetry=csv, stream=("127.0.0.1", port),
                              remote=RemoteInput(server)),
                    session=FMUSession(fmu, step_size=sc.step, start_values=sc.start_values()))
    app = App(LiveSource.listen("127.0.0.1", port), (480, 270), link=TraineeLink(*server.address))
    sdl = ctypes.CDLL(glob.glob(os.path.join(os.path.dirname(pygame.__file__), "..", "pygame.libs", "libSDL2-*"))[0])
    sdl.SDL_JoystickOpen.restype = ctypes.c_void_p
    sdl.SDL_JoystickSetVirtualAxis.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_int16]
    sdl.SDL_JoystickSetVirtualButton.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_uint8]
    marks = {}

    def pad():
        time.sleep(4.0)                           # the window is up and drawing
        marks["plug"] = sim.t
        index = sdl.SDL_JoystickAttachVirtual(0, 6, 11, 1)    # a plain joystick: xpad-like axes
        js = sdl.SDL_JoystickOpen(index)
        for trigger in (2, 5):                    # triggers rest fully out
            sdl.SDL_JoystickSetVirtualAxis(js, trigger, -32768)
        time.sleep(0.5)
        sdl.SDL_JoystickSetVirtualAxis(js, 1, -32767)          # left stick fully forward
        time.sleep(2.0)
        marks["ahead"] = sim.t
        sdl.SDL_JoystickSetVirtualButton(js, 1, 1)             # B: heading hold off
        time.sleep(0.3)
        sdl.SDL_JoystickSetVirtualButton(js, 1, 0)
        sdl.SDL_JoystickSetVirtualAxis(js, 0, 32767)           # left stick right: V3 = +5 V
        time.sleep(1.5)
        marks["unplug"] = sim.t
        sdl.SDL_JoystickDetachVirtual(index)                   # pulled out: FAILSAFE
        time.sleep(1.5)
        pygame.event.post(pygame.event.Event(pygame.QUIT))     # close the window

    result = {}

    def runner():
        result["reason"] = sim.run().reason
        sim.close()

    threading.Thread(target=runner, daemon=True).start()
    threading.Thread(target=pad, daemon=True).start()
    status = app.run(duration=40)
    t0 = time.monotonic()
    while "reason" not in result and time.monotonic() - t0 < 10:
        time.sleep(0.05)
    print(json.dumps({"status": status, "marks": marks, **result}))
""")


def test_a_pad_plugged_into_the_window_drives_and_pulling_it_out_is_failsafe(display, tmp_path):
    fmu = require_kaxan_fmu()
    csv = tmp_path / "pad.csv"
    proc = subprocess.run([sys.executable, "-c", PAD_SCRIPT, str(fmu), str(csv), str(_free_port()),
                           str(REPO / "scenarios" / "normal-mode.toml")],
                          env=display, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-3000:]      # the display has GL (probed)
    res = json.loads(proc.stdout.strip().splitlines()[-1])
    assert res["reason"] in ("stopped by the operator", "window closed"), res
    d = read_telemetry(csv)
    t = d["time"]
    m = res["marks"]
    plugged = (t > m["plug"] + 0.3) & (t < m["unplug"])
    # before the pad: keyboard (nothing pressed) -> 0 V; with it: full ahead, then B and V3 = +5 V
    assert set(d["pad_connected"][t < m["plug"]]) == {0.0} and d["pad_connected"][plugged].min() == 1.0
    ahead = (t > m["plug"] + 1.0) & (t < m["ahead"])
    assert ahead.any() and set(d["V1_cmd"][ahead]) == {5.0}
    turning = (t > m["ahead"] + 0.5) & (t < m["unplug"])
    assert set(d["heading_hold"][turning]) == {0.0} and d["V3_cmd"][turning].max() == 5.0
    after = t > m["unplug"] + 0.3
    assert set(d["failsafe"][after]) == {1.0} and set(d["V1_cmd"][after]) == {0.0}
    kinds = [k for _, k, _ in read_events(csv)]
    assert "hold" in kinds and "failsafe" in kinds


def test_f12_saves_a_screenshot_in_the_picker_and_the_briefing_beside_the_runs(display, tmp_path):
    """F12 wrote kaxan-view-*.png into the viewer's working folder (the checkout's root:
    untracked, not ignored) and did nothing in the picker or the briefing.  Now it works in
    every screen and writes into runs/ of the folder `kaxan run` was started in (where its
    telemetry goes), with the outputs' file mode."""
    fmu = require_kaxan_fmu()
    in_checkout = set(REPO.glob("kaxan-view-*.png"))
    proc = subprocess.Popen([sys.executable, "-m", "kaxan.runner.cli", "run", "--fmu", str(fmu),
                             "--control", "127.0.0.1:0", "--stream", f"127.0.0.1:{_free_port()}",
                             "--no-instructor", "--no-card"],
                            env=display, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: os.umask(0o022))
    shots = tmp_path / "runs"
    try:
        wid = None
        t0 = time.monotonic()
        while wid is None and proc.poll() is None and time.monotonic() - t0 < 60:
            time.sleep(0.3)
            wid = _window_id(display)
        if wid is None:                # the display has GL (probed): our window failed to open
            out, err = proc.communicate(timeout=20)
            pytest.fail(f"no window: {err[-2000:]}")

        def xdo(*args):
            subprocess.run(["xdotool", *args], env=display, check=True)

        def wait_for(n):
            deadline = time.monotonic() + 20
            while len(list(shots.glob("kaxan-view-*.png"))) < n and time.monotonic() < deadline:
                time.sleep(0.1)
            return sorted(shots.glob("kaxan-view-*.png"))

        time.sleep(2.0)                            # the exercise picker is up (no --scenario)
        xdo("key", "--window", wid, "F12")
        assert len(wait_for(1)) == 1, proc.stderr.read1(4096) if hasattr(proc.stderr, "read1") else ""
        xdo("key", "--window", wid, "Return")      # the first exercise: its briefing, paused
        time.sleep(3.0)
        xdo("key", "--window", wid, "F12")
        files = wait_for(2)
        proc.terminate()               # the run ends (a killed window would be restarted)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert len(files) == 2, err[-2000:]
    assert set(REPO.glob("kaxan-view-*.png")) == in_checkout, "a screenshot went into the checkout"
    from PIL import Image
    for f in files:
        assert stat.S_IMODE(f.stat().st_mode) == 0o644
        with Image.open(f) as img:
            assert img.size[0] > 100 and img.size[1] > 100
