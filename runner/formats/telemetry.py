"""Run telemetry: one CSV row per communication step, written as it goes.

Usage::

    with TelemetryWriter("runs/test.csv") as tel:
        tel.write({"time": 0.01, "x": 0.0, ...})  # by name; missing columns are written empty
        tel.write_row(values)                      # fast path: one value per COLUMNS entry
    data = read_telemetry("runs/test.csv")         # dict name -> numpy array

The thesis (§3.6.5) saves eta, nu, nu_dot, tau, time, Z_d and psi_d at the end of a
run; here they are streamed to disk with the thruster forces F, the applied
voltages V and the operator's inputs, and flushed to the OS at least every
``flush_interval`` seconds of wall time and every ``flush_rows`` rows, so a run
that is killed (SIGKILL, power loss of the process) leaves a readable file up to
the last flush.  :func:`read_telemetry` ignores a truncated last line.

Column names are the FMI variable names of fmus/KaxanROV.md: ``time`` for the
simulated time, the outputs, and the inputs -- the set-points Z_d and psi_d are
the FMU inputs ``depth_ref`` and ``heading_ref`` (Z_d/psi_d are only plot labels).
Booleans are written as 0/1; floats with ``repr`` (exact round trip).
"""
from __future__ import annotations

import csv
import math
import os
import time
from pathlib import Path

from ..fmi.session import BOOLEAN_INPUTS, OUTPUTS, REAL_INPUTS

TIME_COLUMN = "time"
#: every FMU input, Reals first (V1_cmd..V4_cmd, depth_ref, heading_ref, current_*)
INPUT_COLUMNS = REAL_INPUTS + BOOLEAN_INPUTS
STATUS_COLUMNS = ("pad_connected", "failsafe", "camera_angle", "camera_height", "wall_time")
COLUMNS = (TIME_COLUMN,) + OUTPUTS + INPUT_COLUMNS + STATUS_COLUMNS


class TelemetryWriter:
    """Streaming CSV writer with periodic flushes (see module docstring)."""

    def __init__(self, path: str | Path, columns=COLUMNS, flush_interval: float = 0.2,
                 flush_rows: int = 100, fsync: bool = False, clock=time.monotonic):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.columns = tuple(columns)
        self.flush_interval = flush_interval
        self.flush_rows = flush_rows
        self.fsync = fsync
        self.clock = clock
        self.rows = 0
        self._pending = 0
        self._file = open(self.path, "w", newline="", encoding="utf-8")
        self._writer = csv.writer(self._file)
        self._writer.writerow(self.columns)
        self._last_flush = clock()
        self.flush()

    def write(self, row: dict) -> None:
        """Write one row given by name (convenience; missing columns are left empty)."""
        self.write_row([int(v) if isinstance(v, bool) else v
                        for v in (row.get(c, "") for c in self.columns)])

    def write_row(self, values) -> None:
        """Write one row given as a sequence in ``self.columns`` order (the loop's fast path).

        Floats are written by the csv module with ``repr`` (nan/inf as such); pass
        booleans as 0/1 ints -- ``True`` would be written as the word.
        """
        self._writer.writerow(values)
        self.rows += 1
        self._pending += 1
        if self._pending >= self.flush_rows or self.clock() - self._last_flush >= self.flush_interval:
            self.flush()

    def flush(self) -> None:
        self._file.flush()
        if self.fsync:
            os.fsync(self._file.fileno())
        self._pending = 0
        self._last_flush = self.clock()

    def close(self) -> None:
        if not self._file.closed:
            self.flush()
            self._file.close()

    def __enter__(self) -> "TelemetryWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def read_telemetry(path: str | Path) -> dict:
    """Read a telemetry CSV into {column: numpy float array}; drop an incomplete last row."""
    import numpy as np

    path = Path(path)
    with open(path, newline="", encoding="utf-8") as f:
        text = f.read()
    lines = text.split("\n")
    if not lines or not lines[0]:
        raise ValueError(f"{path}: empty telemetry file (no header)")
    header = next(csv.reader([lines[0]]))
    rows = []
    # After the last "\n" is either "" (complete file) or a row cut mid-write: skip it.
    body = lines[1:-1]
    for i, line in enumerate(body, start=2):
        if not line:
            continue
        fields = next(csv.reader([line]))
        if len(fields) != len(header):
            raise ValueError(f"{path}:{i}: {len(fields)} fields, header has {len(header)}")
        rows.append([float(x) if x != "" else math.nan for x in fields])
    arr = np.array(rows, dtype=float).reshape(len(rows), len(header))
    return {name: arr[:, j] for j, name in enumerate(header)}
