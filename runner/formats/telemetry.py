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

Reading is streamed (pyarrow's CSV reader, one block at a time, only the columns asked
for), so memory is the arrays returned, not the text: :func:`iter_telemetry` yields blocks,
:func:`read_telemetry` fills preallocated arrays (``dtype`` per column, e.g. float32 for
display).  Anything that is not a telemetry CSV -- binary, bad UTF-8, a directory, a line
too long, a non-numeric cell, a short row -- is a :class:`TelemetryError` naming the file,
and a row whose ``time`` is empty, nan or infinite one naming the file and the line (every
reader of a recording, `kaxan plot`, `kaxan report`, `kaxan view --replay`, reads it here).
Writing goes through :func:`kaxan.runner.common.outputs.open_locked`: a second process
writing the same file is refused, an input of the run (``--fmu``) is never overwritten, and
a write error (full disk) is a :class:`TelemetryWriteError` saying what is on disk.

Column names are the FMI variable names of fmus/KaxanROV.md: ``time`` for the
simulated time, the outputs, and the inputs -- the set-points Z_d and psi_d are
the FMU inputs ``depth_ref`` and ``heading_ref`` (Z_d/psi_d are only plot labels).
Booleans are written as 0/1; floats with the shortest digits that read back exactly (the digits
``repr`` gives), NaN as an empty cell.

The FMU's contact outputs (``seabed_force``, ``seabed_contact``, ``structure_clearance``,
``structure_force``, ``structure_contact``: NaN from an FMU without them) and its fault inputs
(``thruster1_efficiency`` .. ``heading_bias``, ``thruster1_stuck`` .. ``thruster4_reversed``,
as the runner set them) follow the status columns.  Two columns serve the training
exercises: ``altitude`` (height of the skids above the seabed [m], the FMU's own where it has
one; NaN when unknown) and ``event`` -- empty on most rows, else the events of that
step as ``kind: text`` entries joined by `` | `` (objective reached, gate passed, current
change, heading hold toggled, failsafe, contact, pause, an instructor's ``inject`` or
``mark``, ...).  :func:`read_telemetry` returns the numeric columns only; :func:`read_events`
the events as (time, kind, text).

A run with an umbilical (``kaxan run --system``) appends the tether's columns
(:func:`tether_columns`): ``tether.paid_out`` [m], ``tether.tension_top`` and
``tether.tension_rov`` [N], ``tether.distance`` [m], then the points to draw it, from the
surface end (``tether.x0``, ``tether.y0``, ``tether.z0``) through the cable's nodes to the
vehicle's attachment point, NED [m], written to the millimetre (a drawing needs no more; a row
grows by about 300 bytes).  :func:`tether_points` reads them back for a replay.
"""
from __future__ import annotations

import csv
import io
import math
import os
import time
from itertools import chain
from pathlib import Path

from ..common.config import regular_file
from ..common.errors import InputError
from ..common.outputs import OutputError, open_locked
from ..fmi.session import (BOOLEAN_INPUTS, CONTACT_OUTPUTS, FAULT_BOOLEAN_INPUTS, FAULT_REAL_INPUTS,
                           OUTPUTS, REAL_INPUTS)

#: longest line (bytes) the reader accepts (a telemetry row is under 2 KiB); also the block
#: pyarrow parses at a time, which bounds the reader's own memory
MAX_LINE = 1 << 18

TIME_COLUMN = "time"
#: every FMU input, Reals first (V1_cmd..V4_cmd, depth_ref, heading_ref, current_*)
INPUT_COLUMNS = REAL_INPUTS + BOOLEAN_INPUTS
STATUS_COLUMNS = ("pad_connected", "failsafe", "camera_angle", "camera_height", "wall_time")
#: the FMU's contact outputs but its altitude (the exercise column below); NaN from an FMU
#: without the contact model
CONTACT_COLUMNS = tuple(n for n in CONTACT_OUTPUTS if n != "altitude")
#: the fault inputs as the runner set them (exercise faults and instructor injects)
FAULT_COLUMNS = FAULT_REAL_INPUTS + FAULT_BOOLEAN_INPUTS
EXERCISE_COLUMNS = ("altitude", "event")
COLUMNS = (TIME_COLUMN,) + OUTPUTS + INPUT_COLUMNS + STATUS_COLUMNS + CONTACT_COLUMNS + FAULT_COLUMNS \
    + EXERCISE_COLUMNS
#: columns holding text, left out of read_telemetry's numeric arrays
TEXT_COLUMNS = ("event",)
#: the umbilical's readings (runs with a tether), before its points
TETHER_SCALARS = ("tether.paid_out", "tether.tension_top", "tether.tension_rov", "tether.distance")
EVENT_SEPARATOR = " | "
#: colours of the event kinds (report card plots, the replay timeline)
EVENT_COLORS = {"objective": "#1a9850", "pass": "#1a9850", "fail": "#d73027", "gate": "#4575b4",
                "look": "#4575b4", "touchdown": "#762a83", "current": "#35978f", "hold": "#fdae61",
                "failsafe": "#d73027", "contact": "#f46d43", "fault": "#a50026", "pause": "#999999",
                "resume": "#999999", "start": "#555555", "band": "#fee08b", "station": "#fee08b",
                "circle": "#4575b4", "rewind": "#999999", "inject": "#e7298a", "mark": "#7570b3",
                "window": "#d73027", "recover": "#d73027"}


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


def tether_columns(points: int) -> tuple[str, ...]:
    """The tether's columns for ``points`` points (surface end .. vehicle end), after COLUMNS."""
    return TETHER_SCALARS + tuple(f"tether.{a}{i}" for i in range(points) for a in "xyz")


def tether_points(data: dict):
    """(scalars {name: array}, points array of shape (rows, n, 3)) from :func:`read_telemetry`'s
    arrays, or None if the run had no tether."""
    import numpy as np

    n = 0
    while f"tether.x{n}" in data and f"tether.z{n}" in data:
        n += 1
    if n < 2 or any(c not in data for c in TETHER_SCALARS):
        return None
    points = np.stack([np.stack([data[f"tether.{a}{i}"] for a in "xyz"], axis=-1) for i in range(n)], axis=1)
    return {c: data[c] for c in TETHER_SCALARS}, points


_INF = math.inf


class TelemetryError(InputError, ValueError):
    """A file that cannot be read as telemetry; the message names it."""


class TelemetryWriteError(OutputError):
    """Telemetry could not be written (full disk, I/O error); rows flushed before are on disk."""


class TelemetryWriter:
    """Streaming CSV writer with periodic flushes (see module docstring).

    A row is given as its numbers (every column but the text ones, :data:`TEXT_COLUMNS`) and its
    text cells.  The numbers are formatted by orjson (its shortest round-trip digits: the value
    ``repr`` gives, read back exactly; Python's own float formatting is 7x slower, pyarrow's CSV
    writer 7x too) and kept until a flush: every ``flush_rows`` rows and every ``flush_interval``
    s of wall time the rows go to the OS in one write (and to the disk with ``fsync``).

    ``inputs`` ({label: path}): files the run reads, which the telemetry must not replace."""

    def __init__(self, path: str | Path, columns=COLUMNS, flush_interval: float = 0.2,
                 flush_rows: int = 100, fsync: bool = False, clock=time.monotonic,
                 inputs: dict | None = None, append: tuple[int, int] | None = None):
        """``append``: (bytes, rows) -- go on writing the file after its first ``bytes`` (which
        hold its header and ``rows`` rows, e.g. at a checkpoint), its header checked."""
        import orjson

        self._dumps = orjson.dumps
        self.path = Path(path)
        self._failed: str | None = None
        self.columns = tuple(columns)
        self.flush_interval = flush_interval
        self.flush_rows = flush_rows
        self.fsync = fsync
        self.clock = clock
        self.rows = 0                 # rows written
        self._written = 0             # ... of them handed to the OS
        self.bytes_written = 0        # ... and their bytes, with the header
        self._text_at = [i for i, c in enumerate(self.columns) if c in TEXT_COLUMNS]
        self._n_numbers = len(self.columns) - len(self._text_at)
        # a row's layout: ("n", first, last) number runs and ("t", k) text cells, in column order
        layout, first = [], 0
        for k, i in enumerate(self._text_at):
            if i - k > first:
                layout.append(("n", first, i - k))
            layout.append(("t", k))
            first = i - k
        if self._n_numbers > first:
            layout.append(("n", first, self._n_numbers))
        self._layout = layout
        self._simple = [p[0] for p in layout] in (["n"], ["n", "t"])   # the loop's rows: one join
        # the loop's rows with a tether's or the sensors' columns after the event: two runs
        self._split = layout[0][2] if [p[0] for p in layout] == ["n", "t", "n"] else None
        self._pending: list[bytes] = []      # the cells of the rows not yet written, in order
        # the loop's rows (one text cell) not yet formatted, (numbers, text, numbers after it or
        # None): formatted together when they go to the OS, one orjson run for them all (1 to 2
        # us a row less)
        self._queued: list[tuple] = []
        if append is not None:
            names, header_bytes, _ = _header(self.path)
            if tuple(names) != self.columns:
                raise TelemetryError(f"{self.path}: its columns are not this run's: cannot append")
            if append[0] < header_bytes:
                raise TelemetryError(f"{self.path}: cannot append after byte {append[0]}: the header is longer")
        self._file = open_locked(self.path, inputs, keep=append[0] if append else None)
        self._raw = self._file.buffer
        if append is None:
            header = io.StringIO()
            csv.writer(header).writerow(self.columns)
            data = header.getvalue().encode("utf-8")
            self._guarded(self._raw.write, data)
            self._guarded(self._raw.flush)
            self.bytes_written = len(data)
        else:
            self.bytes_written, self.rows = append
            self._written = self.rows
        self._last_flush = clock()

    # -- rows ---------------------------------------------------------------------------
    def write(self, row: dict) -> None:
        """Write one row given by name (convenience; a missing number is NaN, a missing text empty)."""
        self.write_row([row.get(c, "" if c in TEXT_COLUMNS else math.nan) for c in self.columns])

    def write_row(self, values) -> None:
        """Write one row given as a sequence in ``self.columns`` order: numbers (bools as 0/1)
        in the numeric columns, str in the text columns."""
        if len(values) != len(self.columns):
            raise ValueError(f"{self.path}: a telemetry row of {len(values)} values for "
                             f"{len(self.columns)} columns")
        texts = tuple(values[i] for i in self._text_at)
        numbers = tuple(int(v) if isinstance(v, bool) else v
                        for i, v in enumerate(values) if i not in self._text_at)
        self.write_numbers(numbers, texts)

    def write_numbers(self, numbers, texts=()) -> None:
        """The loop's fast path: one row as its numeric cells (every column but the text ones,
        in order: floats and ints, booleans as 0/1 ints) and its text cells.  The loop's layouts
        (numbers and one text cell, and numbers after it) are queued and formatted together
        when they go to the OS (:meth:`_send`): the same bytes, in the same order."""
        if self._failed:
            raise TelemetryWriteError(self._failed)
        if not self.rows & 1023:                # the contract, checked now and then (it costs)
            self._check_types(numbers, texts)
        if self._split is not None:
            k = self._split
            self._queued.append((numbers[:k], texts[0] if texts else "", numbers[k:]))
        elif self._simple and self._text_at:       # (kept until they go to the OS: not a list to change)
            self._queued.append((numbers if type(numbers) is tuple else tuple(numbers), texts[0] if texts else "", None))
        elif self._simple:
            self._pending += (self._cells(numbers), b"\n")
        else:
            self._pending += (b",".join(self._cells(numbers[p[1]:p[2]]) if p[0] == "n" else _text_cell(texts[p[1]])
                                        for p in self._layout), b"\n")
        self._counted()

    def _counted(self) -> None:
        """One row more; to the OS when flush_rows are waiting or the flush interval is up."""
        self.rows += 1
        if self.rows - self._written >= self.flush_rows or self.clock() - self._last_flush >= self.flush_interval:
            self._send()

    def write_split(self, head, text: str, tail) -> None:
        """``write_numbers((*head, *tail), (text,))`` for a row of numbers, the one text cell
        and numbers after it (the loop's rows with the sensors' or a tether's columns), the
        two runs of numbers as they come, not joined into one row first.  They are kept as
        they are until the row goes to the OS: sequences nobody changes after this call."""
        if self._failed:
            raise TelemetryWriteError(self._failed)
        if self._split is not None and len(head) == self._split:
            queued = (head, text, tail)
        elif self._simple and self._text_at and not tail:       # no numbers after the text cell
            queued = (head, text, None)
        else:
            self.write_numbers((*head, *tail), (text,))
            return
        if not self.rows & 1023:
            self._check_types((*head, *tail), (text,))
        self._queued.append(queued)
        self._counted()

    def _check_types(self, numbers, texts) -> None:
        if len(numbers) != self._n_numbers or len(texts) != len(self._text_at):
            raise ValueError(f"{self.path}: a telemetry row of {len(numbers)} numbers and {len(texts)} texts "
                             f"for {self._n_numbers} numeric and {len(self._text_at)} text columns")
        bad = [v for v in numbers if isinstance(v, bool) or not isinstance(v, (int, float))]
        if bad:
            raise TypeError(f"{self.path}: telemetry numbers must be int or float (booleans as 0/1), "
                            f"got {bad[0]!r}")

    def _format_queued(self) -> None:
        """The queued rows' bytes (:attr:`_queued`), the same as one by one."""
        queued, self._queued = self._queued, []
        try:
            self._pending += self._lines(queued)
        except (TypeError, ValueError):     # a value orjson cannot take: row by row, as they came,
            for row in queued:              # so the rows before it are kept and it is the one named
                self._pending += self._lines([row])

    def _lines(self, queued: list) -> tuple[bytes, bytes]:
        texts = [text for _, text, _ in queued]
        cells = [b"," + _text_cell(text) if text else b"," for text in texts] if any(texts) else None
        heads = self._cells_of_rows([head for head, _, _ in queued])
        if self._split is None:            # numbers, then the text cell
            lines = (map(b",".join, zip(heads, [b""] * len(heads))) if cells is None else
                     map(bytes.__add__, heads, cells))
        else:                              # numbers, the text cell, numbers
            tails = self._cells_of_rows([tail for _, _, tail in queued])
            lines = (map(b",,".join, zip(heads, tails)) if cells is None else
                     map(b"".join, zip(heads, cells, [b","] * len(heads), tails)))
        return b"\n".join(lines), b"\n"

    def _cells_of_rows(self, rows: list) -> list[bytes]:
        """:meth:`_cells` of each of ``rows``, in one orjson run (NaN and infinity are both its
        null: with an infinity among them, row by row)."""
        data = self._dumps(rows)
        if b"null" in data:
            if any(map(math.isinf, chain.from_iterable(rows))):
                return [self._cells(numbers) for numbers in rows]
            data = data.replace(b"null", b"")
        return data[2:-2].split(b"],[")

    def _cells(self, numbers) -> bytes:
        """``numbers`` as comma-separated CSV cells: exact digits, NaN an empty cell."""
        if math.isfinite(sum(numbers)):        # one pass; NaN and inf spoil the sum
            return self._dumps(numbers)[1:-1]
        if _INF not in numbers and -_INF not in numbers:   # NaN only (no contact outputs): orjson's null
            return self._dumps(numbers)[1:-1].replace(b"null", b"")
        return ",".join("" if v != v else repr(v) if isinstance(v, float) else str(int(v)) for v in numbers).encode()

    # -- to the OS ----------------------------------------------------------------------
    def _send(self) -> None:
        self._last_flush = self.clock()
        if self._queued:
            self._format_queued()
        if not self._pending:
            return
        data = b"".join(self._pending)
        self._pending = []
        self._guarded(self._raw.write, data)
        self._guarded(self._raw.flush)
        if self.fsync:
            self._guarded(os.fsync, self._raw.fileno())
        self._written = self.rows
        self.bytes_written += len(data)

    def _describe(self, exc: OSError) -> str:
        reason = exc.strerror or str(exc)
        if exc.errno == 28:
            reason += " (the disk is full)"
        return (f"{self.path}: cannot write telemetry: {reason}; the rows flushed before "
                f"(about {self._written} of {self.rows}) are on disk")

    def _guarded(self, call, *args):
        try:
            return call(*args)
        except OSError as exc:
            self._failed = self._describe(exc)
            raise TelemetryWriteError(self._failed) from None

    @property
    def rows_written(self) -> int:
        """Rows handed to the OS (all of them after :meth:`flush`)."""
        return self._written

    @property
    def failed(self) -> bool:
        """A write failed (said once, by the call that raised)."""
        return bool(self._failed)

    def tick(self) -> None:
        """Without a new row: the rows go out if the flush interval is up (a paused run)."""
        if (self._pending or self._queued) and self.clock() - self._last_flush >= self.flush_interval:
            self._send()

    def flush(self) -> None:
        """Everything written so far to the OS (and the disk with ``fsync``)."""
        if self._failed:
            raise TelemetryWriteError(self._failed)
        self._send()

    def close(self) -> None:
        if self._file.closed:
            return
        try:
            if not self._failed:
                self.flush()
        finally:
            try:
                self._file.close()
            except OSError:
                pass

    def __enter__(self) -> "TelemetryWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _text_cell(text: str) -> bytes:
    """A text cell as the csv module writes it (quoted when it has a comma, quote or newline)."""
    if not text:
        return b""
    if any(c in text for c in ',"\r\n') or text != text.strip():
        text = '"' + text.replace('"', '""') + '"'
    return text.encode("utf-8")


def _header(path: Path) -> tuple[list[str], int, int]:
    """(column names, bytes of the header line, bytes up to the last complete line)."""
    regular_file(path, TelemetryError, missing="no such file", what="telemetry CSV")
    try:
        with open(path, "rb") as f:
            first = f.readline(MAX_LINE + 1)
            size = f.seek(0, os.SEEK_END)
            end = size
            while end > len(first):          # the last newline: a row cut by a kill is dropped
                chunk_start = max(len(first), end - 65536)
                f.seek(chunk_start)
                chunk = f.read(end - chunk_start)
                nl = chunk.rfind(b"\n")
                if nl >= 0:
                    end = chunk_start + nl + 1
                    break
                end = chunk_start
    except OSError as exc:
        raise TelemetryError(f"{path}: cannot read: {exc.strerror or exc}") from None
    if not first:
        raise TelemetryError(f"{path}: empty telemetry file (no header)")
    if not first.endswith(b"\n"):
        what = f"longer than {MAX_LINE // 1024} KiB" if len(first) > MAX_LINE else "not terminated"
        raise TelemetryError(f"{path}: the header line is {what}: not a telemetry CSV")
    try:
        text = first.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise TelemetryError(f"{path}: the header is not UTF-8 text: not a telemetry CSV") from None
    try:
        names = [n.strip() for n in next(csv.reader([text]))]
    except (csv.Error, StopIteration) as exc:
        raise TelemetryError(f"{path}: the header is not a CSV line ({exc})") from None
    if not names or any(not n for n in names):
        raise TelemetryError(f"{path}: the header has an empty column name: not a telemetry CSV")
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        raise TelemetryError(f"{path}: column(s) {', '.join(dupes)} appear twice in the header")
    return names, len(first), max(end, len(first))


class _Window(io.RawIOBase):
    """The bytes [start, end) of a file, as a stream (pyarrow reads blocks from it)."""

    def __init__(self, path: Path, start: int, end: int):
        self._f = open(path, "rb")
        self._f.seek(start)
        self._left = end - start

    def readable(self) -> bool:
        return True

    def readinto(self, buffer) -> int:
        n = min(len(buffer), self._left)
        if n <= 0:
            return 0
        got = self._f.readinto(memoryview(buffer)[:n])
        self._left -= got
        return got

    def close(self) -> None:
        self._f.close()
        super().close()


def write_synthetic(path: str | Path, rows: int, step: float = 0.01) -> Path:
    """A telemetry CSV of ``rows`` rows in :data:`COLUMNS`, written fast (for memory and
    speed measurements of the readers): a slow depth oscillation, a drift in x, a heading
    sine, the thesis' test-mode set-points; the other columns 0, as in a run at rest.
    Values are printed short (about 118 bytes a row, the size of the issue-15 file)."""
    index = {c: i for i, c in enumerate(COLUMNS)}
    path = Path(path)
    with open(path, "w", encoding="utf-8", newline="") as f:
        f.write(",".join(COLUMNS) + "\n")
        row = ["0"] * len(COLUMNS)
        row[index["depth_ref"]] = "5"
        row[index["depth_hold"]] = row[index["heading_hold"]] = "1"
        for k in range(rows):
            t = k * step
            row[0] = f"{t:.2f}"
            row[index["x"]] = f"{0.1 * t:.3f}"
            row[index["z"]] = f"{5 + math.sin(t):.3f}"
            row[index["psi"]] = f"{math.sin(0.1 * t):.3f}"
            f.write(",".join(row) + "\n")
    return path


def telemetry_columns(path: str | Path) -> list[str]:
    """The column names of a telemetry CSV (its header), or TelemetryError."""
    return _header(Path(path))[0]


def count_rows(path: str | Path) -> int:
    """Complete data lines of a telemetry CSV (fast: counts newlines, parses nothing)."""
    path = Path(path)
    _, start, end = _header(path)
    rows = 0
    with _Window(path, start, end) as w:
        buf = bytearray(1 << 20)
        while True:
            n = w.readinto(buf)
            if not n:
                break
            rows += buf.count(b"\n", 0, n)
    return rows


def iter_telemetry(path: str | Path, columns=None):
    """Yield blocks ``{column: float64 array}`` of a telemetry CSV, in file order.

    ``columns``: the names to read (default all; names the file lacks are left out).
    Empty cells and ``nan`` read as NaN; a line cut by a kill at the end is dropped."""
    import pyarrow as pa

    path = Path(path)
    names, start, end = _header(path)
    wanted = [n for n in names if n not in TEXT_COLUMNS and (columns is None or n in set(columns))]
    if end <= start or not wanted:
        return
    row = 0
    for batch in _batches(path, names, start, end, {n: pa.float64() for n in wanted},
                          ["", "nan", "NaN", "-nan"], strings_can_be_null=False):
        block = {n: batch.column(i).to_numpy(zero_copy_only=False)
                 for i, n in enumerate(batch.schema.names)}
        if TIME_COLUMN in block:
            _check_times(path, block[TIME_COLUMN], row)
        row += batch.num_rows
        yield block


def _check_times(path: Path, times, first_row: int) -> None:
    """TelemetryError naming the file, line and row of the first time that is not a finite
    number (empty, nan, inf): a row without a time cannot be placed on the run's time axis
    (rows may go back in time, after a rewind, but every one has a time)."""
    import numpy as np

    bad = np.flatnonzero(~np.isfinite(np.asarray(times, dtype=float)))
    if len(bad):
        row = first_row + int(bad[0]) + 1              # 1 = the first row after the header
        value = float(times[bad[0]])
        shown = "empty or nan" if math.isnan(value) else f"{value!r}"
        raise TelemetryError(f"{path}: line {row + 1} (row {row}): {TIME_COLUMN} is {shown}, "
                             "not a finite number of seconds")


def _batches(path: Path, names: list[str], start: int, end: int, column_types: dict,
             null_values: list[str], strings_can_be_null: bool):
    """pyarrow record batches of the rows between byte offsets start and end of a telemetry
    CSV (header ``names``), only the columns of ``column_types``; a parse error is a
    TelemetryError naming the file."""
    import pyarrow as pa
    import pyarrow.csv as pacsv

    window = _Window(path, start, end)
    try:
        reader = pacsv.open_csv(
            window,
            read_options=pacsv.ReadOptions(column_names=names, block_size=MAX_LINE,
                                           use_threads=False),
            parse_options=pacsv.ParseOptions(newlines_in_values=False),
            convert_options=pacsv.ConvertOptions(
                column_types=column_types, include_columns=list(column_types),
                null_values=null_values, strings_can_be_null=strings_can_be_null),
            memory_pool=pa.system_memory_pool())
        while True:
            try:
                yield reader.read_next_batch()
            except StopIteration:
                break
    except (pa.ArrowInvalid, pa.ArrowException) as exc:
        text = " ".join(str(exc).split())
        raise TelemetryError(f"{path}: not a telemetry CSV: "
                             f"{text[:200] + ('...' if len(text) > 200 else '')}") from None
    finally:
        window.close()


def read_telemetry(path: str | Path, columns=None, dtype=None) -> dict:
    """Read a telemetry CSV into {column: numpy array}; drop an incomplete last row.

    ``columns``: names to read (default all the numeric columns the file has: the text columns
    :data:`TEXT_COLUMNS` are read by :func:`read_events`); ``dtype``: one numpy dtype for all,
    or {name: dtype} (default float64).  Streamed into preallocated arrays (see module docstring)."""
    import numpy as np

    path = Path(path)
    names, _, _ = _header(path)
    wanted = [n for n in names if n not in TEXT_COLUMNS and (columns is None or n in set(columns))]
    n_rows = count_rows(path)

    def kind(name):
        if isinstance(dtype, dict):
            return dtype.get(name, np.float64)
        return dtype or np.float64

    out = {n: np.empty(n_rows, dtype=kind(n)) for n in wanted}
    at = 0
    for block in iter_telemetry(path, wanted):
        k = len(next(iter(block.values())))
        grew = at + k > n_rows       # the file grew while it was read (a run still writing it)
        k = min(k, n_rows - at)      # ... the rows counted first
        for n, a in block.items():
            out[n][at:at + k] = a[:k]
        at += k
        if grew:
            break
    _release_heap()
    return {n: a[:at] for n, a in out.items()}


def _release_heap() -> None:
    """Give the parser's freed blocks back to the OS (glibc keeps them otherwise: ~30 MB
    after a 10^6-row file, on top of whatever the caller allocates next)."""
    try:
        import ctypes

        ctypes.CDLL("libc.so.6").malloc_trim(0)
    except (OSError, AttributeError):
        pass


def read_events(path: str | Path) -> list[tuple[float, str, str]]:
    """The events of a telemetry CSV as [(time, kind, text), ...] in file order (none if the
    file has no ``event`` column); streamed like :func:`iter_telemetry`."""
    import pyarrow as pa

    path = Path(path)
    names, start, end = _header(path)
    if "event" not in names or TIME_COLUMN not in names or end <= start:
        return []
    out = []
    row = 0
    for batch in _batches(path, names, start, end, {TIME_COLUMN: pa.float64(), "event": pa.string()},
                          ["", "nan", "NaN", "-nan"], strings_can_be_null=True):
        column = batch.column(batch.schema.get_field_index(TIME_COLUMN))
        _check_times(path, column.to_numpy(zero_copy_only=False), row)
        row += batch.num_rows
        times = column.to_pylist()
        cells = batch.column(batch.schema.get_field_index("event")).to_pylist()
        for t, cell in zip(times, cells):
            if cell:
                out += [(t, kind, text) for kind, text in parse_events(cell)]
    return out
