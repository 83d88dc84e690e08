"""Pacing against an injected clock: absolute deadlines, late-step counting, speed factor."""
from __future__ import annotations

import pytest

from kaxan.runner.live.realtime import Pacer, percentile
from runner_helpers import FakeClock


def run(pacer, clock, work):
    pacer.restart()
    start = clock.now
    for k in range(len(work)):
        clock.work(work[k])
        pacer.wait()
    return clock.now - start


def test_real_time_wall_time_equals_simulated_time():
    c = FakeClock()
    p = Pacer(0.01, 1.0, clock=c.clock, sleep=c.sleep, spin=0.0)
    wall = run(p, c, [0.003] * 100)
    assert wall == pytest.approx(1.0, abs=1e-9)
    assert p.late == 0 and p.stats().lateness_p99 == pytest.approx(0.0, abs=1e-12)


def test_absolute_deadlines_do_not_accumulate_sleep_overshoot():
    # every sleep wakes 0.4 ms late: relative sleeps would drift 100 * 0.4 ms = 40 ms
    c = FakeClock(overshoot=0.0004)
    p = Pacer(0.01, 1.0, clock=c.clock, sleep=c.sleep, spin=0.0)
    wall = run(p, c, [0.002] * 100)
    assert wall == pytest.approx(1.0 + 0.0004, abs=1e-9)
    assert p.stats().lateness_p50 == pytest.approx(0.0004, abs=1e-9)


def test_late_steps_are_counted_and_the_schedule_catches_up():
    # step 5 takes 25 ms: it ends 15 ms late, steps 6 and 7 are late by 8 and 1 ms,
    # step 8 is back on schedule (hand-computed from 10 ms deadlines, 3 ms work)
    work = [0.003] * 100
    work[4] = 0.025
    c = FakeClock()
    p = Pacer(0.01, 1.0, clock=c.clock, sleep=c.sleep, spin=0.0)
    wall = run(p, c, work)
    assert p.late == 3
    assert sorted(p.lateness)[-3:] == pytest.approx([0.001, 0.008, 0.015], abs=1e-9)
    assert wall == pytest.approx(1.0, abs=1e-9)      # no drift after the hiccup
    assert p.resyncs == 0


def test_long_stall_reanchors_instead_of_racing():
    work = [0.003] * 50
    work[10] = 2.0          # e.g. the process was suspended
    c = FakeClock()
    p = Pacer(0.01, 1.0, clock=c.clock, sleep=c.sleep, spin=0.0, max_lag=0.5)
    wall = run(p, c, work)
    assert p.resyncs == 1 and p.late == 1
    # 10 paced steps + the 2 s stall + 39 paced steps after re-anchoring
    assert wall == pytest.approx(0.1 + 2.0 + 0.39, abs=1e-9)


def test_speed_factor_and_as_fast_as_possible():
    c = FakeClock()
    p = Pacer(0.01, 2.0, clock=c.clock, sleep=c.sleep, spin=0.0)
    assert run(p, c, [0.001] * 100) == pytest.approx(0.5, abs=1e-9)
    c = FakeClock()
    p = Pacer(0.01, 0.0, clock=c.clock, sleep=c.sleep, spin=0.0)
    assert run(p, c, [0.001] * 100) == pytest.approx(0.1, abs=1e-9)
    assert c.sleeps == [] and p.steps == 100


def test_bad_arguments():
    with pytest.raises(ValueError):
        Pacer(0.0)
    with pytest.raises(ValueError):
        Pacer(0.01, -1.0)


def test_percentile_nearest_rank():
    assert percentile([], 50) == 0.0
    assert percentile([5.0, 1.0, 3.0, 2.0, 4.0], 50) == 3.0
    assert percentile(list(range(1, 101)), 99) == 99
    assert percentile(list(range(1, 101)), 100) == 100


def test_the_default_wait_sleeps_to_the_deadline_without_busy_waiting():
    """One sleep per step, for the whole remaining time, and two clock reads: the 100 Hz loop
    costs its own work, not a spinning core (issue 11)."""
    c = FakeClock()
    reads, sleeps = [0], []

    def clock():
        reads[0] += 1
        return c.clock()

    def sleep(seconds):
        sleeps.append(seconds)
        c.sleep(seconds)

    p = Pacer(0.01, 1.0, clock=clock, sleep=sleep)
    assert p.spin == 0.0
    p.restart()
    reads[0] = 0
    for _ in range(50):
        c.work(0.004)
        p.wait()
    assert len(sleeps) == 50 and sleeps == pytest.approx([0.006] * 50)
    assert reads[0] == 100
    assert p.late == 0
