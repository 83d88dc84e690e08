"""A day of training in one measurement: 10^6 paced steps with everything a station has on.

``kaxan bench --only soak [--soak-steps N --soak-speed S]``: the trainee's loop
(:class:`~kaxan.runner.live.app.Simulator`, normal mode, 16 ms steps) paced at ``S`` times real
time (so that 10^6 steps, 4.4 h of flying, take minutes), with

* telemetry written to a file (every row),
* the state stream read by a window: the real 3D window (``kaxan.viewer --control``, as
  ``kaxan run`` starts it) when there is a display, else a stand-in process that says what
  the window says (hello, ready, a pad's input at 60 Hz that swings the surge stick) and reads
  the stream and the status,
* an instructor console connected to the instructor port, asking for the status every second,
* the crash-safe checkpoints on disk (``scenarios/normal-mode.toml``, every 5 s of simulated time),

and reports, at the start (after :data:`WARM_UP` steps) and at the end: the runner's resident
memory (its growth, also per 10^5 steps), its open file descriptors and threads, the window's
resident memory, and the p99 step lateness of the first and last :data:`WINDOW` steps (the
pacer's histogram of each stretch).  Nothing of these may grow with the length of the run.
"""
from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

#: steps before the "start" figures (imports, first blocks, pyarrow's pool)
WARM_UP = 10_000
#: steps of each lateness window (start and end)
WINDOW = 20_000

STAND_IN_WINDOW = r"""
import math, socket, sys, time
from kaxan.runner.formats.control import ControlClient
host, port, stream_port = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
udp.bind(("127.0.0.1", stream_port))
udp.setblocking(False)
c = ControlClient(host, port)
c.send({"type": "hello", "version": 1, "role": "window"})
c.send({"type": "ready"})
t0 = time.monotonic()
while not c.closed:
    c.poll()
    while True:
        try:
            udp.recv(4096)
        except BlockingIOError:
            break
    surge = 2.5 * math.sin(0.3 * (time.monotonic() - t0))
    c.send({"type": "input", "source": "pad", "pad": "soak", "connected": True, "surge": surge,
            "sway": 0.0, "depth_rate": 0.0, "orbit_rate": 0.0, "height_rate": 0.0, "winch": 0.0})
    time.sleep(1 / 60)
"""

CONSOLE = r"""
import sys, time
from kaxan.runner.instructor.client import InstructorClient
from kaxan.runner.formats.instructor import parse_command
client = InstructorClient.connect("127.0.0.1", int(sys.argv[1]), sys.argv[2])
last = 0.0
while not client.closed:
    client.poll()
    if time.monotonic() - last >= 1.0:
        last = time.monotonic()
        client.send(parse_command({"command": "status"}))
    time.sleep(0.05)
"""


def free_udp_port() -> int:
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _rss_mb(pid="self") -> float:
    try:
        with open(f"/proc/{pid}/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1e6
    except (OSError, ValueError, IndexError):
        return float("nan")


def _python_heap() -> float:
    """Bytes the interpreter holds for Python objects now, when tracemalloc traces (the test
    does: exact where resident memory moves with the allocators' whims); else NaN."""
    import tracemalloc

    return float(tracemalloc.get_traced_memory()[0]) if tracemalloc.is_tracing() else float("nan")


def _count(folder: str) -> int:
    try:
        return len(os.listdir(folder))
    except OSError:
        return -1


def measure_soak(ctx) -> dict:
    from ..common.osutil import display_available, temporary_folder
    from ..fmi.session import KAXAN_INTERFACE, FMUSession
    from ..formats.control import ControlServer
    from ..common.paths import SCENARIOS
    from ..formats.scenario import load_scenario
    from ..live.app import RunConfig, Simulator
    from ..live.instructor import InstructorPort
    from ..live.realtime import LatenessRecord
    from ..live.remote import RemoteInput
    from ..live.run import start_viewer

    steps = int(getattr(ctx, "soak_steps", 1_000_000))
    speed = float(getattr(ctx, "soak_speed", 20.0))
    warm = min(WARM_UP, steps // 4)
    window = min(WINDOW, max(1, (steps - warm) // 2))
    sc = load_scenario(SCENARIOS / "normal-mode.toml")      # a file: the crash-safe checkpoints are on too
    stream_port = free_udp_port()
    server = ControlServer("127.0.0.1", 0)
    remote = RemoteInput(server, log=lambda m: None)
    instructor = InstructorPort("127.0.0.1", 0, log=lambda m: None, discovery=False)
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    real = display_available() and not getattr(ctx, "soak_stand_in", False)
    helpers = []
    with temporary_folder("kaxan-soak-") as tmp:
        try:
            if real:
                win = start_viewer("127.0.0.1", stream_port, log=lambda m: None, control=server.address)
            else:
                win = subprocess.Popen([sys.executable, "-c", STAND_IN_WINDOW, *map(str, server.address),
                                        str(stream_port)], env=env, stdout=subprocess.DEVNULL)
            if win is None:
                raise RuntimeError("the window could not be started")
            helpers.append(win)
            t0 = time.monotonic()
            while not remote.ready and time.monotonic() - t0 < 120:
                remote.poll()
                if win.poll() is not None:
                    raise RuntimeError(f"the window ended at once (exit status {win.returncode})")
                time.sleep(0.02)
            if not remote.ready:
                raise RuntimeError("the window did not say ready within 120 s")
            if real:
                remote.send({"type": "started", "scenario": str(sc.source), "name": sc.name, "attempt": 1})
            console = subprocess.Popen([sys.executable, "-c", CONSOLE, str(instructor.address[1]), instructor.token],
                                       env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
            helpers.append(console)
            session = FMUSession(Path(ctx.fmu), step_size=sc.step, start_values=sc.start_values(),
                                 required=KAXAN_INTERFACE)
            sim = Simulator(RunConfig(fmu=ctx.fmu, scenario=sc, speed=speed, telemetry=Path(tmp) / "soak.csv",
                                      stream=("127.0.0.1", stream_port), remote=remote, instructor=instructor,
                                      quiet=True, checkpoint_file=Path(tmp) / "soak.checkpoint"),
                            session=session, log=lambda m: None)
            marks: dict = {}
            wait = sim.pacer.wait

            def sampled_wait():
                lateness = wait()
                n = sim.pacer.steps
                if n in (warm, warm + window, steps - window, steps):
                    marks[n] = {"rss": _rss_mb(), "fds": _count("/proc/self/fd"), "heap": _python_heap(),
                                "threads": _count("/proc/self/task"), "window_rss": _rss_mb(win.pid),
                                "histogram": list(sim.pacer.record.histogram), "time": time.monotonic()}
                return lateness
            sim.pacer.wait = sampled_wait
            try:
                result = sim.run(max_steps=steps)
            finally:
                sim.close()
            if result.steps < steps:
                raise RuntimeError(f"the run stopped after {result.steps} steps: {result.reason}")
        finally:
            for proc in helpers:
                if proc.poll() is None:
                    proc.terminate()
                    try:
                        proc.wait(timeout=10)
                    except subprocess.TimeoutExpired:
                        proc.kill()
            instructor.close("the soak ended")
            server.close()
    a, a2, b, e = marks[warm], marks[warm + window], marks[steps - window], marks[steps]

    def p99(h1, h0):
        return LatenessRecord.histogram_percentile([x - y for x, y in zip(h1, h0)], 99) * 1e3
    start_p99, end_p99 = p99(a2["histogram"], a["histogram"]), p99(e["histogram"], b["histogram"])
    per = (steps - warm) / 1e5
    return {
        "soak_steps": (float(steps), "steps"),
        "soak_speed": (speed, "x real time"),
        "soak_window_real": (1.0 if real else 0.0, "1 = the 3D window, 0 = stand-in"),
        "soak_wall_s": (e["time"] - a["time"], "s (after the warm-up)"),
        "soak_rss_start_mb": (a["rss"], "MB"),
        "soak_rss_growth_mb": (e["rss"] - a["rss"], "MB"),
        "soak_rss_growth_per_1e5_steps_mb": ((e["rss"] - a["rss"]) / per, "MB"),
        "soak_window_rss_growth_mb": (e["window_rss"] - a["window_rss"], "MB"),
        "soak_python_heap_growth_kb": ((e["heap"] - a["heap"]) / 1e3, "kB (tracemalloc; NaN when off)"),
        "soak_fds_start": (float(a["fds"]), "fds"),
        "soak_fds_end": (float(e["fds"]), "fds"),
        "soak_threads_start": (float(a["threads"]), "threads"),
        "soak_threads_end": (float(e["threads"]), "threads"),
        "soak_p99_lateness_start_ms": (start_p99, "ms"),
        "soak_p99_lateness_end_ms": (end_p99, "ms"),
        "soak_p99_end_over_start": (end_p99 / start_p99 if start_p99 > 0 else float("nan"), "x"),
    }
