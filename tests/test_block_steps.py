"""An unpaced run flies its steps in blocks (kaxan.runner.live.app.BLOCK_STEPS): the FMU steps a
block, the guard checks it at once, then each step is judged, recorded and streamed in order, a
free flight's quiet samples passed by the judge.  The reference is the same run one step at a
time (``block_steps = 1``, the loop as it always ran): the same telemetry byte for byte (but the
wall clock's column), the same stream, events, stop reason, time and final state -- in test
mode, with a scheduled current and touch-downs, an exercise that ends inside a block, a model
that diverges inside one, a doStep that fails inside one (and one after the exercise's end), and
step counts and durations that are no multiple of the block.
"""
from __future__ import annotations

import socket

import pytest

from kaxan.runner.fmi.session import KAXAN_INTERFACE, FMUSession, FMUStepError
from kaxan.runner.formats.scenario import default_scenario, load_scenario
from kaxan.runner.formats.stream import decode
from kaxan.runner.formats.telemetry import read_events
from kaxan.runner.live.app import BLOCK_STEPS, RunConfig, Simulator
from kaxan.runner.live.instructor import InstructorPort
from runner_helpers import REPO, require_kaxan_fmu

FREE_FLIGHT = """
[scenario]
name = "block steps"
mode = "normal"
step = 0.016
[initial]
z = 10.0
[inputs]
V1 = 1.5
V2 = 1.5
V3 = 0.0
depth_ref = {depth_ref}
heading_ref = 0.3
depth_hold = true
heading_hold = true
[viewer]
seabed_depth = {seabed}
[[inject]]
t = 1.3
command = "current"
speed = 0.3
towards_deg = 120
ramp = 0.7
[[inject]]
t = 2.9
command = "fault"
thruster = 2
mode = "efficiency"
value = 0.5
"""
DIVERGING = """
[scenario]
name = "diverges"
mode = "test"
[parameters]
Ix = 1e-6
K_pdot = 0.0
K_p = 0.0
K_pp = 0.0
"""


class FailingAt:
    """An FMUSession whose doStep from ``t_fail`` on fails (as a Discard would)."""

    def __init__(self, session, t_fail: float):
        self._session, self._t_fail = session, t_fail

    def __getattr__(self, name):
        return getattr(self._session, name)

    def step(self, h=None):
        if self._session.time >= self._t_fail - 1e-9:
            raise FMUStepError(self._session.time, 2, f"doStep at t = {self._session.time:.3f} s refused")
        return self._session.step(h)


def fly(tmp_path, scenario, block_steps: int, duration: float | None = None, max_steps: int | None = None,
        name: str = "run", fail_at: float | None = None, instructor: bool = False):
    """(RunResult, telemetry lines with the wall clock blanked, states streamed, events, the
    end: time, outputs read again, judge's state and altitude, the inputs set, rejections)."""
    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    rx.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 22)
    rx.bind(("127.0.0.1", 0))
    rx.setblocking(False)
    path = tmp_path / f"{name}-{block_steps}.csv"
    session = None
    if fail_at is not None:
        from kaxan.runner.fmi.archive import read_model

        fmu = require_kaxan_fmu()
        session = FailingAt(FMUSession(fmu, step_size=scenario.step, required=KAXAN_INTERFACE,
                                       start_values=scenario.fmu_start_values(read_model(fmu))), fail_at)
    port = InstructorPort("127.0.0.1", 0, log=lambda m: None) if instructor else None
    sim = Simulator(RunConfig(fmu=require_kaxan_fmu(), scenario=scenario, speed=0.0, duration=duration,
                              telemetry=path, stream=rx.getsockname(), stream_wall_rate=None,
                              use_input=False, quiet=True, block_steps=block_steps, instructor=port),
                    session=session, log=lambda m: None)
    try:
        result = sim.run(max_steps=max_steps)
        final = (sim.session.time, list(sim.plant.read()), sim.judge.run.state, sim.judge.altitude,
                 list(sim.plant.last_reals), sim.plant.rejected)
        result.flew_blocks = sim._block is not None        # (the block's array is made by the first)
    finally:
        sim.close()
        if port is not None:
            port.close()
    states = []
    try:
        while True:
            data = rx.recv(65536)
            try:
                m = decode(data)
            except ValueError:
                continue                              # a sensor or tether datagram
            states.append((m.t, m.eta, m.nu, m.voltages, m.depth_ref, m.heading_ref, m.flags))
    except BlockingIOError:
        pass
    rx.close()
    lines = path.read_text().splitlines()
    wall = lines[0].split(",").index("wall_time")
    blanked = []
    for line in lines:
        cells = line.split(",")
        cells[wall] = ""
        blanked.append(",".join(cells))
    return result, blanked, states, read_events(path), final


def assert_same_run(tmp_path, scenario, **kwargs):
    """The run one step at a time and in blocks: the same in every way fly() sees."""
    one = fly(tmp_path, scenario, 1, **kwargs)
    block = fly(tmp_path, scenario, BLOCK_STEPS, **kwargs)
    (r1, lines1, states1, events1, final1), (r2, lines2, states2, events2, final2) = one, block
    assert r2.flew_blocks and not r1.flew_blocks
    assert lines2 == lines1
    assert states2 == states1
    assert events2 == events1
    assert final2 == final1
    assert (r2.reason, r2.ok, r2.time, r2.steps, r2.outputs, r2.exercise_state, r2.rejected_inputs) == \
        (r1.reason, r1.ok, r1.time, r1.steps, r1.outputs, r1.exercise_state, r1.rejected_inputs)
    assert r2.pacing.steps == r1.pacing.steps
    return one


@pytest.mark.parametrize("instructor", [False, True])     # kaxan run opens the instructor's port
def test_test_mode_flies_in_blocks_as_step_by_step(tmp_path, instructor):
    sc = default_scenario("test")
    result, lines, states, _, _ = assert_same_run(tmp_path, sc, duration=21.37,    # past two checkpoints
                                                  instructor=instructor)
    assert result.steps == 2137 and len(lines) == 2139 and len(states) > 1000


@pytest.mark.parametrize("depth_ref, seabed, told", [
    (12.0, 60.0, "current"),         # clear of the seabed: the ramped current is told once steady
    (40.0, 11.0, "contact"),         # down onto it: touch-downs
])
def test_a_free_flight_with_a_current_and_a_fault(tmp_path, depth_ref, seabed, told):
    path = tmp_path / "free.toml"
    path.write_text(FREE_FLIGHT.format(depth_ref=depth_ref, seabed=seabed))
    _, _, _, events, _ = assert_same_run(tmp_path, load_scenario(path), duration=9.0)
    told_at = [t for t, kind, _ in events if kind == told]
    assert told_at and all(t > 0.5 for t in told_at), events     # inside blocks, not at the start


def test_an_exercise_that_ends_inside_a_block_ends_at_the_same_step(tmp_path):
    sc = load_scenario(REPO / "scenarios" / "exercises" / "01-descend-hold.toml")
    sc.exercise.time_limit = 3.05                      # 190.6 steps of 16 ms: inside the third block
    result, _, _, events, final = assert_same_run(tmp_path, sc)
    assert result.exercise_state == "failed" and "time limit" in result.reason
    assert result.steps % BLOCK_STEPS != 0 and final[0] == pytest.approx(result.time)


def test_a_model_that_diverges_inside_a_block_stops_at_the_same_step(tmp_path):
    path = tmp_path / "diverge.toml"
    path.write_text(DIVERGING)
    result, lines, _, _, _ = assert_same_run(tmp_path, load_scenario(path), duration=25.0)
    assert not result.ok and "diverging state" in result.reason
    assert result.steps % BLOCK_STEPS != 0 and len(lines) == result.steps + 2


def test_a_step_that_fails_inside_a_block_fails_the_run_at_the_same_step(tmp_path):
    sc = default_scenario("test")
    t_fail = 150 * sc.step                              # inside the third block
    result, lines, *_ = assert_same_run(tmp_path, sc, duration=5.0, fail_at=t_fail)
    assert not result.ok and result.reason.startswith("FMU step failed") and result.steps == 150
    assert len(lines) == 152


def test_an_exercise_that_ends_the_step_before_a_failing_one_ends_with_the_exercise(tmp_path):
    """Inside a block the failing step is tried; one by one it never is: the exercise's end wins."""
    sc = load_scenario(REPO / "scenarios" / "exercises" / "01-descend-hold.toml")
    t_end = 150 * sc.step
    sc.exercise.time_limit = t_end
    result, *_ = assert_same_run(tmp_path, sc, fail_at=t_end)
    assert result.exercise_state == "failed" and "time limit" in result.reason and result.steps == 150


def test_max_steps_that_are_no_multiple_of_the_block(tmp_path):
    result, *_ = assert_same_run(tmp_path, default_scenario("test"), max_steps=3 * BLOCK_STEPS + 5)
    assert result.steps == 3 * BLOCK_STEPS + 5
