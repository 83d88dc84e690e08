"""Pause freezes simulated time; resuming does not race through the missed steps."""
from __future__ import annotations

import pytest

from kaxan.runner.controls.gamepad import OperatorCommand
from kaxan.runner.formats.scenario import default_scenario
from kaxan.runner.formats.telemetry import read_events, read_telemetry
from kaxan.runner.live.app import RunConfig, Simulator
from kaxan.runner.live.realtime import Pacer
from runner_helpers import FakeClock, FakeSession

H = 0.016


class ScriptedWindow:
    """Stands in for RemoteInput: actions at given (fake) wall times, no stick deflection."""

    keyboard = True
    connected = False
    pad_name = ""

    def __init__(self, clock, script):
        self.clock, self.script, self.sent = clock, list(script), []

    def poll(self):
        due = [a for t, a in self.script if t <= self.clock.now]
        self.script = [(t, a) for t, a in self.script if t > self.clock.now]
        return due

    def command(self):
        return OperatorCommand()

    def send(self, msg):
        self.sent.append(msg)


def test_pause_stops_simulated_time_and_resume_has_no_catch_up_burst(tmp_path):
    clock = FakeClock()
    t0 = clock.now
    window = ScriptedWindow(clock, [(t0 + 1.0, "pause"), (t0 + 6.0, "unpause")])
    session = FakeSession()
    steps = []                                     # (simulated time, wall time) of every step
    step = session.step
    session.step = lambda h=None: (steps.append((session.time, clock.now)), step(h))[1]
    csv = tmp_path / "p.csv"
    sim = Simulator(RunConfig(fmu="x", scenario=default_scenario("normal"), speed=1.0, duration=3.0,
                              telemetry=csv, remote=window),
                    session=session, pacer=Pacer(H, 1.0, clock=clock.clock, sleep=clock.sleep, spin=0.0),
                    wall_clock=clock.clock, log=lambda m: None)
    res = sim.run()
    assert res.steps == round(3.0 / H)
    wall = [w - t0 for _, w in steps]
    before = [w for w in wall if w < 1.0]
    during = [w for w in wall if 1.0 + H < w < 6.0]
    after = [w for w in wall if 6.0 <= w < 6.5]
    assert not during                               # nothing stepped while paused
    assert len(before) == pytest.approx(1.0 / H, abs=2)
    assert len(after) == pytest.approx(0.5 / H, abs=2)   # the normal pace: no burst of 5 s of steps
    assert res.pacing.late == 0 and res.pacing.resyncs == 0
    assert any(m["state"] == "paused" for m in window.sent)
    kinds = [k for _, k, _ in read_events(csv)]
    assert kinds == ["pause", "resume"]
    t = read_telemetry(csv)["time"]
    assert (t[1:] > t[:-1]).all() and t[-1] == pytest.approx(3.0, abs=H)


def test_restart_and_window_closed_end_the_attempt():
    clock = FakeClock()
    for action, reason, nxt in (("restart", "restart requested", "restart"),
                                ("window_closed", "window closed", ""), ("menu_list", "back to the exercise list",
                                                                        "menu_list")):
        window = ScriptedWindow(clock, [(clock.now + 0.5, action)])
        sim = Simulator(RunConfig(fmu="x", scenario=default_scenario("normal"), speed=1.0, duration=5.0, remote=window),
                        session=FakeSession(), pacer=Pacer(H, 1.0, clock=clock.clock, sleep=clock.sleep, spin=0.0),
                        wall_clock=clock.clock, log=lambda m: None)
        res = sim.run()
        assert res.reason == reason and res.next == nxt and res.time == pytest.approx(0.5, abs=2 * H)
