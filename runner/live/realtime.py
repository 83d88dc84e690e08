"""Wall-clock pacing of a fixed-step simulation with absolute deadlines.

Usage::

    pacer = Pacer(step=0.01, speed=1.0)        # 1 = real time, 0 = as fast as possible
    while running:
        fmu.step(0.01)
        pacer.wait()                            # sleeps until t0 + k*step/speed
    print(pacer.stats().summary())

Step k's deadline is ``t0 + k*step/speed`` (absolute, so sleep overshoot does not
accumulate: no drift).  A step whose work finished after its deadline is *late*;
the loop then continues at once without sleeping so it catches up.  If it falls
more than ``max_lag`` seconds behind (machine suspended, debugger), the deadlines
are re-anchored at the present instead of racing through hundreds of steps; each
re-anchoring is counted.  ``clock`` and ``sleep`` are injectable for tests.

The wait sleeps until the deadline itself (Python's sleep is clock_nanosleep on Linux): no
busy-wait, so a 100 Hz loop does not burn a core between its steps. The kernel's timer slack
(50 us by default) is the wake-up's lateness on an idle machine; the pacer lowers it to
``timer_slack`` for the process where Linux allows (prctl PR_SET_TIMERSLACK). ``spin`` > 0
brings back a final busy-wait of that many seconds, for machines whose sleep wakes late.
"""
from __future__ import annotations

import ctypes
import ctypes.util
import math
import sys
import time
from dataclasses import dataclass

_PR_SET_TIMERSLACK = 29


def set_timer_slack(seconds: float) -> bool:
    """Linux: let the kernel wake this process's sleeps within ``seconds`` of their deadline
    (prctl PR_SET_TIMERSLACK); False elsewhere or if refused."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        return libc.prctl(_PR_SET_TIMERSLACK, ctypes.c_ulong(max(1, int(seconds * 1e9))), 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


@dataclass
class PacingStats:
    steps: int
    late: int
    resyncs: int
    lateness_p50: float
    lateness_p99: float
    lateness_max: float
    wall_time: float

    def summary(self) -> str:
        return (f"{self.steps} steps, {self.late} late ({100.0 * self.late / max(self.steps, 1):.2f} %), "
                f"{self.resyncs} re-anchored; wake-up lateness p50 {1e3 * self.lateness_p50:.3f} ms, "
                f"p99 {1e3 * self.lateness_p99:.3f} ms, max {1e3 * self.lateness_max:.3f} ms")


def percentile(values: list[float], q: float) -> float:
    """Nearest-rank percentile (q in [0, 100]) of a list; 0.0 if empty."""
    if not values:
        return 0.0
    s = sorted(values)
    k = max(0, min(len(s) - 1, math.ceil(q / 100.0 * len(s)) - 1))
    return s[k]


class LatenessRecord:
    """Every step's lateness in bounded memory, whatever the length of the run (a training day
    is millions of steps): the last ``keep`` samples as they were, and a histogram of all of them
    (log-spaced bins, :data:`BIN_RATIO` wide, from 1 us to 10 s; a zero lateness is its own bin).
    Percentiles are exact while the run has at most ``keep`` samples, then read from the
    histogram (within 1 % of the value)."""

    BIN_RATIO = 1.02
    LOWEST = 1e-6                  # s: the first bin's lower edge (below: the first bin)
    BINS = 1 + math.ceil(math.log(10.0 / LOWEST) / math.log(BIN_RATIO)) + 1   # zero, ..., beyond 10 s

    def __init__(self, keep: int = 1 << 16):
        from array import array

        self.keep = max(1, int(keep))
        self._ring = array("d", bytes(8 * self.keep))
        self.count = 0
        self.max = 0.0
        self.histogram = [0] * self.BINS
        self._log_ratio = math.log(self.BIN_RATIO)

    def add(self, lateness: float) -> None:
        self._ring[self.count % self.keep] = lateness
        self.count += 1
        if lateness > self.max:
            self.max = lateness
        self.histogram[self.bin(lateness)] += 1

    def bin(self, lateness: float) -> int:
        if lateness <= 0.0:
            return 0
        if lateness < self.LOWEST:
            return 1
        return min(self.BINS - 1, 1 + int(math.log(lateness / self.LOWEST) / self._log_ratio))

    def samples(self) -> list[float]:
        """The last ``keep`` samples, oldest first."""
        n = min(self.count, self.keep)
        start = self.count - n
        return [self._ring[(start + i) % self.keep] for i in range(n)]

    def percentile(self, q: float, histogram: list[int] | None = None) -> float:
        """Of the whole run (or of ``histogram``, e.g. a window's: the difference of two
        :attr:`histogram` copies)."""
        if histogram is None and self.count <= self.keep:
            return percentile(self.samples(), q)
        return self.histogram_percentile(histogram or self.histogram, q)

    @classmethod
    def histogram_percentile(cls, histogram: list[int], q: float) -> float:
        total = sum(histogram)
        if not total:
            return 0.0
        rank = max(1, math.ceil(q / 100.0 * total))
        seen = 0
        for i, n in enumerate(histogram):
            seen += n
            if seen >= rank:
                if i == 0:
                    return 0.0
                return cls.LOWEST * cls.BIN_RATIO ** (i - 0.5)    # the bin's geometric middle
        return math.inf


class Pacer:
    """Absolute-deadline pacer (see module docstring)."""

    def __init__(self, step: float, speed: float = 1.0, clock=time.perf_counter,
                 sleep=time.sleep, max_lag: float = 0.5, spin: float = 0.0,
                 keep_samples: int = 1 << 16, timer_slack: float | None = 1e-6):
        if step <= 0:
            raise ValueError(f"step must be > 0, got {step}")
        if speed < 0:
            raise ValueError(f"speed must be >= 0 (0 = as fast as possible), got {speed}")
        self.step = step
        self.speed = speed
        self.clock = clock
        self.sleep = sleep
        self.max_lag = max_lag
        self.spin = spin
        self.steps = 0
        self.late = 0
        self.resyncs = 0
        self.record = LatenessRecord(keep_samples)     # bounded: a day of steps costs no memory
        self._t0 = clock()
        self._k = 0
        self._start = self._t0
        if timer_slack is not None and speed > 0 and sleep is time.sleep:
            set_timer_slack(timer_slack)

    @property
    def period(self) -> float:
        """Wall-clock seconds per step (0 when running as fast as possible)."""
        return self.step / self.speed if self.speed > 0 else 0.0

    def restart(self) -> None:
        """Anchor step 0 at the present (call right before the loop starts)."""
        self._t0 = self._start = self.clock()
        self._k = 0

    def resume(self) -> None:
        """After a pause: the next step is due one period from now (no catch-up burst, no
        late steps counted for the pause); the statistics carry on."""
        self._t0 = self.clock()
        self._k = 0

    def wait(self) -> float:
        """Mark one step done and wait for the next deadline; return the lateness [s]."""
        self.steps += 1
        if self.speed == 0:
            return 0.0
        self._k += 1
        deadline = self._t0 + self._k * self.period
        now = self.clock()
        if now > deadline:
            self.late += 1
            if now - deadline > self.max_lag:
                self.resyncs += 1
                self._t0, self._k = now, 0
            lateness = now - deadline
        else:
            remaining = deadline - now
            if remaining > self.spin:
                self.sleep(remaining - self.spin)
            while True:  # spin > 0: busy-wait the last `spin` seconds; else sleep what is left
                now = self.clock()
                if now >= deadline:
                    break
                if not self.spin:
                    self.sleep(deadline - now)
            lateness = now - deadline
        self.record.add(lateness)
        return lateness

    @property
    def lateness(self) -> list[float]:
        """The last steps' lateness [s] (at most ``keep_samples`` of them), oldest first."""
        return self.record.samples()

    def stats(self) -> PacingStats:
        rec = self.record
        return PacingStats(steps=self.steps, late=self.late, resyncs=self.resyncs,
                           lateness_p50=rec.percentile(50), lateness_p99=rec.percentile(99),
                           lateness_max=rec.max, wall_time=self.clock() - self._start)
