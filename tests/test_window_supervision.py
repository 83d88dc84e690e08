"""A window that dies is not a window that was closed (issue 24): the runner pauses, says how the
window ended, starts a new one straight into the attempt, and gives up after too many deaths;
closing it on purpose ends the run as before."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

from kaxan.runner.controls.gamepad import OperatorCommand
from kaxan.runner.formats.scenario import default_scenario
from kaxan.runner.formats.telemetry import read_events, read_telemetry
from kaxan.runner.live.app import RunConfig, Simulator
from kaxan.runner.live.realtime import Pacer
from kaxan.runner.live.window import MAX_RESTARTS, RESTART_PERIOD, WindowSupervisor, describe_exit
from runner_helpers import REPO, FakeClock, FakeSession, require_kaxan_fmu

H = 0.016


class FakeProc:
    """A window's process: running until ``die(returncode)``."""

    def __init__(self):
        self.returncode = None
        self.terminated = False

    def poll(self):
        return self.returncode

    def wait(self, timeout=None):
        if self.returncode is None:
            raise subprocess.TimeoutExpired("viewer", timeout)
        return self.returncode

    def die(self, returncode):
        self.returncode = returncode

    def terminate(self):
        self.terminated = True
        self.returncode = -signal.SIGTERM

    kill = terminate


class FakeRemote:
    """RemoteInput's face to the supervisor and the loop: actions at given (fake) wall times."""

    keyboard = True
    pad_name = ""

    def __init__(self, clock, script=()):
        self.clock, self.script, self.sent = clock, list(script), []
        self.closed = False
        self.quit_requested = False
        self.connected = True
        self.cmd = OperatorCommand(surge=5.0)         # full ahead when the window dies
        self.expected = 0

    def poll(self):
        due = [(t, a) for t, a in self.script if t <= self.clock.now]
        self.script = [(t, a) for t, a in self.script if t > self.clock.now]
        actions = []
        for _, action in due:
            if callable(action):
                action = action()
            if action == "window_closed":
                self.closed = True
                self.connected = False
                self.cmd = OperatorCommand()         # as RemoteInput: the pad goes with the window
            if action == "quit":
                self.quit_requested = True
            actions.append(action)
        return actions

    def expect_window(self):
        self.expected += 1
        self.closed = False

    def command(self):
        return self.cmd

    def send(self, msg):
        self.sent.append(msg)


def _supervised(clock, script, deaths=()):
    """(remote, supervisor) whose windows die with the returncodes ``deaths`` in turn."""
    remote = FakeRemote(clock, script)
    procs = []

    def start():
        procs.append(FakeProc())
        return procs[-1]

    window = WindowSupervisor(start, remote, log=lambda m: None, clock=clock.clock)
    window.open()
    codes = iter(deaths)

    def kill():          # the current window dies, with the next return code
        procs[-1].die(next(codes))
        return "window_closed"
    return remote, window, procs, kill


def _simulator(clock, remote, window, csv, duration=3.0):
    return Simulator(RunConfig(fmu="x", scenario=default_scenario("normal"), speed=1.0, duration=duration,
                               telemetry=csv, remote=remote, window=window),
                     session=FakeSession(), pacer=Pacer(H, 1.0, clock=clock.clock, sleep=clock.sleep, spin=0.0),
                     wall_clock=clock.clock, log=lambda m: None)


def test_how_a_window_ended_is_said_by_its_signal_or_status():
    assert describe_exit(-signal.SIGKILL) == "killed by SIGKILL"
    assert describe_exit(-signal.SIGSEGV) == "killed by SIGSEGV"
    assert describe_exit(3) == "exit status 3"
    assert describe_exit(139) == "exit status 139 (SIGSEGV)"
    assert "control channel" in describe_exit(None)


def test_a_window_that_dies_pauses_the_attempt_and_a_new_one_comes_straight_into_it(tmp_path):
    clock = FakeClock()
    t0 = clock.now
    remote, window, procs, kill = _supervised(clock, [], deaths=[-signal.SIGKILL])
    remote.script = [(t0 + 1.0, kill), (t0 + 3.0, "window_opened"), (t0 + 5.0, "unpause")]
    window.show({"type": "started", "scenario": "s.toml", "name": "S", "attempt": 1})
    csv = tmp_path / "w.csv"
    session_steps = []
    sim = _simulator(clock, remote, window, csv)
    step = sim.session.step
    sim.session.step = lambda h=None: (session_steps.append(clock.now), step(h))[1]
    res = sim.run()
    assert res.ok and res.reason == "duration reached" and res.steps == round(3.0 / H)
    assert not [w for w in session_steps if t0 + 1.0 + H < w < t0 + 5.0]     # paused meanwhile
    assert len(procs) == 2 and remote.expected == 1                          # a new window
    restarted = [m for m in remote.sent if m.get("type") == "started"]
    assert restarted and restarted[-1]["resumed"] is True and restarted[-1]["attempt"] == 1
    events = read_events(csv)
    kinds = [k for _, k, _ in events]
    assert kinds == ["window", "resume"], events
    text = events[0][2]
    assert "killed by SIGKILL" in text and "t = 1.0" in text
    d = read_telemetry(csv)
    t = d["time"]
    assert (t[1:] > t[:-1]).all()
    died = t >= events[0][0]
    assert set(d["V1_cmd"][~died & (t > 0)]) == {5.0} and set(d["V1_cmd"][died]) == {0.0}   # its pad went with it
    status = [m for m in remote.sent if m.get("type") == "status" and m.get("state") == "paused"]
    assert status and "P / Start resumes" in status[-1]["message"]


def test_a_window_that_keeps_dying_ends_the_run_not_ok_with_a_line_saying_so(tmp_path):
    clock = FakeClock()
    t0 = clock.now
    remote, window, procs, kill = _supervised(clock, [], deaths=[1, -signal.SIGSEGV, -signal.SIGKILL, 3])
    script = []
    for k in range(MAX_RESTARTS + 1):                 # dies, comes back, dies ... within the period
        script += [(t0 + 1.0 + 3 * k, kill), (t0 + 2.0 + 3 * k, "window_opened"), (t0 + 2.5 + 3 * k, "unpause")]
    remote.script = script
    csv = tmp_path / "g.csv"
    res = _simulator(clock, remote, window, csv, duration=60.0).run()
    assert not res.ok
    assert "giving up" in res.reason and f"{MAX_RESTARTS + 1} times in {RESTART_PERIOD:g} s" in res.reason
    assert "exit status 3" in res.reason
    texts = [x for _, k, x in read_events(csv) if k == "window"]
    assert len(texts) == MAX_RESTARTS + 1 and "giving up" in texts[-1]      # the last one too, in the file
    assert [x.split("(")[1].split(")")[0] for x in texts[:3]] == ["exit status 1", "killed by SIGSEGV",
                                                                   "killed by SIGKILL"]


def test_restarts_are_counted_over_a_sliding_period():
    clock = FakeClock()
    remote, window, procs, _ = _supervised(clock, [])
    for _ in range(MAX_RESTARTS):
        assert window.restart()
        clock.now += 1.0
    assert not window.restart() and window.gave_up
    clock2 = FakeClock()
    remote, window, procs, _ = _supervised(clock2, [])
    for _ in range(3 * MAX_RESTARTS):                 # one death a period apart: never given up
        clock2.now += RESTART_PERIOD / MAX_RESTARTS + 0.1
        assert window.restart()
    assert window.gave_up is None and len(procs) == 1 + 3 * MAX_RESTARTS


def test_closing_the_window_on_purpose_ends_the_run_as_before(tmp_path):
    clock = FakeClock()
    t0 = clock.now
    remote, window, procs, _ = _supervised(clock, [])

    def closes_cleanly():
        procs[-1].die(0)
        return "window_closed"
    for script, reason in (([(t0 + 1.0, "quit"), (t0 + 1.05, "window_closed")], "stopped by the operator"),
                           ([(t0 + 1.0, closes_cleanly)], "window closed")):
        remote.script = script
        sim = _simulator(clock, remote, window, tmp_path / "q.csv")
        res = sim.run()
        assert res.ok and res.reason == reason
        assert len(procs) == 1                      # no new window
        assert "window" not in [k for _, k, _ in read_events(tmp_path / "q.csv")]
        remote.quit_requested = remote.closed = False


def test_a_restarted_window_is_shown_the_screen_the_old_one_had():
    clock = FakeClock()
    remote, window, procs, _ = _supervised(clock, [])
    window.show({"type": "catalog", "entries": [1]})
    window.show({"type": "started", "scenario": "a.toml", "attempt": 2})
    window.show({"type": "debrief", "card": {"result": "PASS"}})
    remote.sent.clear()
    window.greet()
    assert [m["type"] for m in remote.sent] == ["catalog", "started", "debrief"]
    assert remote.sent[1]["resumed"] is True
    window.show({"type": "catalog", "entries": [1]})   # back to the list: the attempt is over
    remote.sent.clear()
    window.greet()
    assert [m["type"] for m in remote.sent] == ["catalog"]


def test_the_runner_end_of_the_channel_drops_a_dead_windows_pad_and_takes_the_next_window():
    """RemoteInput over a real control channel: a window that goes without "quit" leaves no
    thrust behind; after expect_window() the next window's hello makes it the window."""
    from kaxan.runner.formats.control import ControlClient, ControlServer
    from kaxan.runner.live.remote import RemoteInput

    server = ControlServer("127.0.0.1", 0)
    remote = RemoteInput(server, log=lambda m: None)

    def poll_until(want, timeout=5.0):
        got = []
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            got += remote.poll()
            if want(got):
                return got
            time.sleep(0.01)
        raise AssertionError(f"not seen; got {got}")
    try:
        first = ControlClient(*server.address)
        first.send({"type": "hello", "version": 1, "role": "window"})
        first.send({"type": "input", "surge": 5.0, "sway": 0.0, "depth_rate": 0.0, "orbit_rate": 0.0,
                    "height_rate": 0.0, "winch": 0.0, "connected": True, "pad": "pad"})
        poll_until(lambda a: "window_opened" in a and remote.command().surge == 5.0)
        first.close()                                     # gone, without a "quit"
        poll_until(lambda a: "window_closed" in a)
        assert remote.command().surge == 0.0 and not remote.connected and not remote.quit_requested
        assert remote.last_input is None                  # no watchdog failsafe while none is there
        remote.expect_window()
        second = ControlClient(*server.address)
        second.send({"type": "hello", "version": 1, "role": "window"})
        poll_until(lambda a: "window_opened" in a)
        assert not remote.closed and remote.window is not None
        second.send({"type": "action", "action": "quit"})
        poll_until(lambda a: "quit" in a)
        assert remote.quit_requested
        second.close()
    finally:
        server.close()


# -- the real window under Xvfb ----------------------------------------------------------------
def _viewer_pids(port: int) -> list[int]:
    out = subprocess.run(["pgrep", "-f", f"kaxan.viewer --listen 127.0.0.1:{port}"], capture_output=True,
                         text=True).stdout
    return [int(p) for p in out.split()]


@pytest.mark.slow
@pytest.mark.window
def test_sigkill_of_the_window_mid_exercise_then_resume_and_pass(xvfb, tmp_path):
    """Exercise 01 with its good pad script: the window is SIGKILLed 4 s in (a driver crash);
    the runner pauses, starts a new window, which shows the attempt (no picker); P there resumes
    and the exercise passes; the card and the telemetry say how the first window ended."""
    from conftest import free_port, require_tool

    require_tool("xdotool", "xdotool")
    require_tool("xwininfo", "x11-utils")
    fmu = require_kaxan_fmu()
    port = free_port()
    csv = tmp_path / "w.csv"
    exercise = REPO / "scenarios" / "exercises" / "01-descend-hold.toml"
    pads = REPO / "scenarios" / "pad-scripts" / "exercises" / "01-descend-hold-good.toml"
    proc = subprocess.Popen([sys.executable, "-m", "kaxan.runner.cli", "run", "--fmu", str(fmu),
                             "--scenario", str(exercise), "--pad-script", str(pads), "--no-instructor",
                             "--control", "127.0.0.1:0", "--stream", f"127.0.0.1:{port}",
                             "--telemetry", str(csv)],
                            env=xvfb, cwd=tmp_path, stdout=open(tmp_path / "out.txt", "w"),
                            stderr=subprocess.PIPE, text=True)

    def xdo(*args):
        subprocess.run(["xdotool", *args], env=xvfb, check=True)

    def window_id(timeout=90):
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout and proc.poll() is None:
            tree = subprocess.run(["xwininfo", "-root", "-tree"], env=xvfb, capture_output=True,
                                  text=True).stdout
            found = [ln.split()[0] for ln in tree.splitlines() if '"KAXAN ROV trainer"' in ln]
            if found:
                return found[0]
            time.sleep(0.3)
        return None

    def rows():
        try:
            return read_telemetry(csv)["time"]
        except Exception:
            return []

    try:
        wid = window_id()
        assert wid is not None, proc.stderr.read()[-2000:] if proc.poll() is not None else "no window"
        time.sleep(2.0)                                   # the briefing is up
        xdo("key", "--window", wid, "Return")
        t0 = time.monotonic()
        while time.monotonic() - t0 < 60:
            t = rows()
            if len(t) and t[-1] >= 4.0:
                break
            time.sleep(0.2)
        first = _viewer_pids(port)
        assert len(first) == 1
        os.kill(first[0], signal.SIGKILL)
        t0 = time.monotonic()
        while (not _viewer_pids(port) or _viewer_pids(port) == first) and time.monotonic() - t0 < 30:
            time.sleep(0.2)
        assert _viewer_pids(port) and _viewer_pids(port) != first    # a new window
        wid = window_id()
        assert wid is not None, proc.communicate(timeout=30) if proc.poll() is not None else "no new window"
        time.sleep(3.0)
        stood = rows()
        time.sleep(1.5)
        assert len(rows()) == len(stood)                  # paused: simulated time stands still
        xdo("key", "--window", wid, "p")                  # the trainee resumes
        t0 = time.monotonic()                             # the card is made, then the debrief shown
        while "REPORT CARD" not in (tmp_path / "out.txt").read_text() and time.monotonic() - t0 < 180:
            time.sleep(0.5)
        time.sleep(3.0)
        xdo("key", "--window", window_id(), "Escape")     # the debrief's back: Quit
        _, err = proc.communicate(timeout=60)
        out = (tmp_path / "out.txt").read_text()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, err[-3000:]
    assert "result: PASS" in out, out[-3000:]
    events = read_events(csv)
    window = [x for _, k, x in events if k == "window"]
    assert len(window) == 1 and "killed by SIGKILL" in window[0], events
    assert [k for _, k, _ in events].count("resume") == 1
    assert "window" in out and "killed by SIGKILL" in out        # the card's events
