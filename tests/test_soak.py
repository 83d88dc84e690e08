"""A long day must not cost more than a short one (issue 24): the soak measurement of
`kaxan bench`, shortened, with a stand-in window; and the pacer's record of every step's
lateness is bounded."""
from __future__ import annotations

import math
import random
import tracemalloc

import numpy as np
import pytest

from kaxan.runner.live.realtime import LatenessRecord, Pacer
from runner_helpers import require_kaxan_fmu


def test_the_lateness_record_is_bounded_and_its_percentiles_hold():
    rng = random.Random(3)
    samples = [rng.lognormvariate(math.log(2e-4), 1.0) for _ in range(50_000)] + [0.0] * 1000
    rng.shuffle(samples)
    rec = LatenessRecord(keep=4096)
    for x in samples[:4096]:
        rec.add(x)
    assert rec.percentile(99) == np.percentile(samples[:4096], 99, method="inverted_cdf")   # exact while it fits
    for x in samples[4096:]:
        rec.add(x)
    assert len(rec.samples()) == 4096 and rec.samples() == samples[-4096:]
    assert rec.count == len(samples) and rec.max == max(samples)
    for q in (50, 90, 99, 99.9):                            # then from the histogram, within a bin
        assert rec.percentile(q) == pytest.approx(np.percentile(samples, q, method="inverted_cdf"), rel=0.015)


def test_a_pacer_keeps_the_same_memory_after_any_number_of_steps():
    class Clock:                  # (runner_helpers' FakeClock keeps every sleep: not for this)
        now = 100.0

        def clock(self):
            return self.now

        def sleep(self, dt):
            self.now += dt + 1e-4          # each wake-up 0.1 ms late
    clock = Clock()
    pacer = Pacer(0.016, 1.0, clock=clock.clock, sleep=clock.sleep, keep_samples=1000)
    for _ in range(2000):
        pacer.wait()
    tracemalloc.start()
    try:
        before = tracemalloc.get_traced_memory()[0]
        for _ in range(20_000):
            pacer.wait()
        grown = tracemalloc.get_traced_memory()[0] - before
    finally:
        tracemalloc.stop()
    assert grown < 2_000                 # bytes, for 20000 steps (a list of them: 640 kB)
    assert pacer.stats().lateness_p50 == pytest.approx(1e-4, rel=0.015)


@pytest.mark.slow
def test_a_shortened_soak_keeps_memory_fds_and_threads_flat(tmp_path, monkeypatch):
    """30 000 paced steps (20x real time) with telemetry, stream, a window (stand-in) and an
    instructor console: the Python heap, the open files and the threads at the end are those
    of the start (the lateness figures are measured, not judged: kaxan bench)."""
    from kaxan.runner.bench import BenchContext
    from kaxan.runner.bench.soak import measure_soak

    fmu = require_kaxan_fmu()
    monkeypatch.chdir(tmp_path)
    tracemalloc.start()
    try:
        fig = measure_soak(BenchContext(fmu=fmu, soak_steps=30_000, soak_speed=20.0, soak_stand_in=True))
    finally:
        tracemalloc.stop()
    v = {k: value for k, (value, _) in fig.items()}
    assert v["soak_steps"] == 30_000 and v["soak_window_real"] == 0.0
    assert v["soak_fds_end"] == v["soak_fds_start"]
    assert v["soak_threads_end"] == v["soak_threads_start"]
    assert v["soak_python_heap_growth_kb"] < 150, v     # 20 000 steps; a leak of 8 bytes a step is 160 kB
    assert math.isfinite(v["soak_p99_lateness_start_ms"]) and math.isfinite(v["soak_p99_lateness_end_ms"])
