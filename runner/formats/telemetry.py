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

Two columns serve the training exercises: ``altitude`` (height of the skids above the
seabed [m]; NaN when unknown) and ``event`` -- empty on most rows, else the events of that
step as ``kind: text`` entries joined by `` | `` (objective reached, gate passed, current
change, heading hold toggled, failsafe, contact, pause, ...).  :func:`read_telemetry`
returns the numeric columns only; :func:`read_events` the events as (time, kind, text).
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
EXERCISE_COLUMNS = ("altitude", "event")
COLUMNS = (TIME_COLUMN,) + OUTPUTS + INPUT_COLUMNS + STATUS_COLUMNS + EXERCISE_COLUMNS
#: columns holding text, left out of read_telemetry's numeric arrays
TEXT_COLUMNS = ("event",)
EVENT_SEPARATOR = " | "
#: colours of the event kinds (report card plots, the replay timeline)
EVENT_COLORS = {"objective": "#1a9850", "pass": "#1a9850", "fail": "#d73027", "gate": "#4575b4",
                "look": "#4575b4", "touchdown": "#762a83", "current": "#35978f", "hold": "#fdae61",
                "failsafe": "#d73027", "contact": "#f46d43", "fault": "#a50026", "pause": "#999999",
                "resume": "#999999", "start": "#555555", "band": "#fee08b", "station": "#fee08b",
                "circle": "#4575b4", "rewind": "#999999"}


def format_events(events) -> str:
    """``[(kind, text), ...]`` -> the ``event`` cell (empty string for none)."""
    return EVENT_SEPARATOR.join(f"{kind}: {text}" for kind, text in events)


def parse_events(cell: str) -> list[tuple[str, str]]:
    """The ``event`` cell -> ``[(kind, text), ...]`` (inverse of :func:`format_events`)."""
    out = []
    for item in filter(None, (part.strip() for part in cell.split(EVENT_SEPARATOR))):
        kind, sep, text = item.partition(": ")
        out.append((kind, text) if sep else ("note", item))
    return out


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


def _rows(path: Path):
    """(header, [(line number, fields), ...]) of a telemetry CSV, an incomplete last row dropped."""
    with open(path, newline="", encoding="utf-8") as f:
        text = f.read()
    lines = text.split("\n")
    if not lines or not lines[0]:
        raise ValueError(f"{path}: empty telemetry file (no header)")
    header = next(csv.reader([lines[0]]))
    rows = []
    # After the last "\n" is either "" (complete file) or a row cut mid-write: skip it.
    # A quoted event text never holds a newline (format_events), so lines are rows.
    for i, line in enumerate(lines[1:-1], start=2):
        if not line:
            continue
        fields = next(csv.reader([line]))
        if len(fields) != len(header):
            raise ValueError(f"{path}:{i}: {len(fields)} fields, header has {len(header)}")
        rows.append((i, fields))
    return header, rows


def read_telemetry(path: str | Path) -> dict:
    """Read a telemetry CSV into {column: numpy float array} (numeric columns; the text
    columns :data:`TEXT_COLUMNS` are left out, see :func:`read_events`); drop an
    incomplete last row."""
    import numpy as np

    path = Path(path)
    header, rows = _rows(path)
    keep = [j for j, name in enumerate(header) if name not in TEXT_COLUMNS]
    values = []
    for i, fields in rows:
        try:
            values.append([float(fields[j]) if fields[j] != "" else math.nan for j in keep])
        except ValueError as exc:
            raise ValueError(f"{path}:{i}: {exc}") from None
    arr = np.array(values, dtype=float).reshape(len(values), len(keep))
    return {header[j]: arr[:, k] for k, j in enumerate(keep)}


def read_events(path: str | Path) -> list[tuple[float, str, str]]:
    """The events of a telemetry CSV as [(time, kind, text), ...] in file order (none
    if the file has no ``event`` column)."""
    path = Path(path)
    header, rows = _rows(path)
    if "event" not in header:
        return []
    j, jt = header.index("event"), header.index(TIME_COLUMN)
    out = []
    for i, fields in rows:
        if fields[j]:
            try:
                t = float(fields[jt])
            except ValueError:
                raise ValueError(f"{path}:{i}: time {fields[jt]!r} is not a number") from None
            out += [(t, kind, text) for kind, text in parse_events(fields[j])]
    return out
