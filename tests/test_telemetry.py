"""Telemetry CSV: written as it goes, readable after the writer is SIGKILLed."""
from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time

from kaxan.runner.formats.telemetry import COLUMNS, TelemetryWriter, read_telemetry
from runner_helpers import REPO


def test_columns_cover_the_thesis_record():
    # thesis §3.6.5 saves eta, nu, nu_dot, tau, time, Z_d, psi_d; the issue adds F, V, inputs.
    # Columns carry the FMI names (fmus/KaxanROV.md): Z_d, psi_d are the inputs depth_ref,
    # heading_ref, and the time column is "time".
    for name in ("time", "x", "psi", "u", "r", "u_dot", "r_dot", "tau_X", "tau_N", "F1", "F4",
                 "V1", "V4", "depth_ref", "heading_ref", "V1_cmd", "V4_cmd", "depth_hold",
                 "heading_hold", "current_speed", "current_alpha", "current_beta"):
        assert name in COLUMNS
    for label in ("t", "Z_d", "psi_d"):      # plot labels only, never data columns
        assert label not in COLUMNS
    assert len(set(COLUMNS)) == len(COLUMNS)


def test_round_trip_exact(tmp_path):
    p = tmp_path / "run.csv"
    rows = [{"time": 0.01 * k, "x": math.sin(k) / 3.0, "depth_hold": True, "heading_hold": False}
            for k in range(50)]
    with TelemetryWriter(p) as tel:
        for r in rows:
            tel.write(r)
    data = read_telemetry(p)
    assert len(data["time"]) == 50
    assert list(data["x"]) == [r["x"] for r in rows]          # repr() round-trips exactly
    assert set(data["depth_hold"]) == {1.0} and set(data["heading_hold"]) == {0.0}
    assert all(math.isnan(v) for v in data["y"])               # not given -> empty -> NaN


def test_write_row_fast_path_round_trips_non_finite_and_exact_floats(tmp_path):
    p = tmp_path / "rows.csv"
    values = [1.0 / 3.0, math.nan, math.inf, -math.inf, 1e-300, 1]
    with TelemetryWriter(p, columns=("a", "b", "c", "d", "e", "f")) as tel:
        tel.write_row(values)
    data = read_telemetry(p)
    assert data["a"][0] == 1.0 / 3.0 and math.isnan(data["b"][0])
    assert data["c"][0] == math.inf and data["d"][0] == -math.inf
    assert data["e"][0] == 1e-300 and data["f"][0] == 1.0


def test_rows_with_nan_only_and_with_infinity_read_back(tmp_path):
    """The three ways a row is formatted: all finite, NaN only (an FMU without contact outputs:
    empty cells), and with an infinity ('inf'); each reads back to the same values."""
    p = tmp_path / "rows.csv"
    rows = [(0.0, 0.1, 1e-300, 7), (0.01, math.nan, -0.0, 2), (0.02, math.inf, math.nan, -3),
            (0.03, -math.inf, 2.5e17, 0)]
    with TelemetryWriter(p, columns=("time", "a", "b", "c", "event")) as tel:
        for row in rows:
            tel.write_numbers(row, ("",))
    data = read_telemetry(p)
    for k, row in enumerate(rows):
        got = tuple(data[c][k] for c in ("time", "a", "b", "c"))
        assert all((math.isnan(x) and math.isnan(y)) or (x == y and math.copysign(1, x) == math.copysign(1, y))
                   for x, y in zip(got, row)), (k, got, row)
    assert "null" not in p.read_text()


def test_rows_formatted_together_read_back_exactly(tmp_path):
    """The loop's rows (numbers, the event cell, and for the sensors' or a tether's columns more
    numbers after it) are formatted together when they go to the OS: Python's csv module reads
    back every value exactly (NaN an empty cell, infinity 'inf', integers without a point) and
    every event (commas, quotes), with finite, NaN-only and infinite rows mixed, across flushes
    of every size, written as one row of numbers or as the two runs around the text cell."""
    import csv
    import random

    rng = random.Random(3)
    specials = [math.nan, math.inf, -math.inf, -0.0, 1e-300, 2.5e17]
    for after in (0, 3):                    # the simple layout, and numbers after the event
        columns = ("time", "a", "b", "event") + tuple(f"s{i}" for i in range(after))
        rows = []
        for k in range(400):
            numbers = [0.01 * k, rng.uniform(-1, 1), rng.randrange(-3, 4)] + [rng.random() for _ in range(after)]
            if rng.random() < 0.2:
                numbers[rng.choice([1] + list(range(3, 3 + after)))] = rng.choice(specials)
            text = rng.choice(["", "", "", "gate 1, passed", 'say "hi"', "contact: seabed"])
            rows.append((tuple(numbers), text))
        p = tmp_path / f"rows{after}.csv"
        with TelemetryWriter(p, columns=columns, flush_rows=rng.choice((1, 7, 100))) as tel:
            for numbers, text in rows:
                if rng.random() < 0.5:
                    tel.write_numbers(numbers, (text,))
                else:                       # the recorder's way: the numbers before and after the text
                    tel.write_split(numbers[:3], text, list(numbers[3:]))
                if rng.random() < 0.02:
                    tel.flush()
        with open(p, newline="") as f:
            read = list(csv.reader(f))
        assert tuple(read[0]) == columns and len(read) == len(rows) + 1
        for (numbers, text), cells in zip(rows, read[1:]):
            assert cells[3] == text
            values = cells[:3] + cells[4:]
            for v, c in zip(numbers, values):
                if isinstance(v, int):
                    assert c == str(v)
                elif math.isnan(v):
                    assert c == ""
                else:
                    assert float(c) == v and math.copysign(1, float(c)) == math.copysign(1, v), (c, v)


def test_a_value_the_writer_cannot_format_keeps_the_rows_before_it(tmp_path):
    """Rows are formatted when they go to the OS: one that cannot be (past the writer's check,
    made every 1024 rows) is named then, and the rows before it still reach the file."""
    import pytest

    p = tmp_path / "bad.csv"
    tel = TelemetryWriter(p, columns=("time", "a", "event"), flush_rows=100)
    tel.write_numbers((0.0, 1.0), ("",))
    tel.write_numbers((0.01, 2.0), ("gate 1",))
    tel.write_numbers((0.02, object()), ("",))
    with pytest.raises(TypeError, match="object"):
        tel.flush()
    tel.close()
    assert p.read_text().splitlines()[1:] == ["0.0,1.0,", "0.01,2.0,gate 1"]


def test_truncated_last_line_is_ignored(tmp_path):
    p = tmp_path / "run.csv"
    with TelemetryWriter(p, columns=("t", "x")) as tel:
        for k in range(10):
            tel.write({"t": k * 0.1, "x": float(k)})
    with open(p, "a") as f:
        f.write("1.0,9")        # a row cut mid-write, no newline
    data = read_telemetry(p)
    assert len(data["t"]) == 10 and data["x"][-1] == 9.0


WRITER = """
import sys, time
from kaxan.runner.formats.telemetry import TelemetryWriter
tel = TelemetryWriter(sys.argv[1], flush_interval=0.05)
k = 0
while True:
    tel.write({"time": k * 0.01, "x": float(k)})
    k += 1
    if k == 20:
        print("ready", flush=True)
    time.sleep(0.001)
"""


def test_sigkilled_writer_leaves_a_readable_file(tmp_path):
    p = tmp_path / "killed.csv"
    proc = subprocess.Popen([sys.executable, "-c", WRITER, str(p)], cwd=str(REPO),
                            stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "ready"
        time.sleep(0.5)
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    assert proc.returncode == -signal.SIGKILL
    data = read_telemetry(p)
    n = len(data["time"])
    assert n >= 20
    assert list(data["x"]) == [float(k) for k in range(n)]    # every row complete, in order
