"""Sweep results: one row per run in CSV (the journal) and Parquet, written as runs finish.

For an output stem ``out/table_4_1`` the store writes

* ``out/table_4_1.csv`` -- appended as batches finish, one line per run, one
  ``write()`` per batch.  This is the journal ``--resume`` reads: a line
  without its newline (the process was killed mid-write) is dropped, and so
  is any second row of a run id, so a resumed sweep neither loses nor
  duplicates runs;
* ``out/table_4_1.parquet`` -- the whole table sorted by run id, rewritten atomically (temp
  file + rename) from the journal every ``parquet_every`` seconds (less often when a rewrite
  takes more than 1/20 of that: a big table costs the workers no more than 5 % of a core) and
  on close, so it is always a complete, readable file;
* ``out/table_4_1.meta.json`` -- spec digest, FMU sha256, columns and run
  count; ``--resume`` refuses to continue a sweep of another spec or FMU.

One sweep at a time writes a stem: ``out/table_4_1.lock`` is held (``flock``) while the
store is open, and a second ``kaxan sweep`` on the same ``--out`` is refused.  A damaged
journal line (binary garbage, a short row, a non-numeric cell, a run id that is not one of
this sweep's) is dropped on ``--resume`` -- that run is simply run again -- and the
journal as it was is kept beside it as ``out/table_4_1.csv.damaged`` first, so nothing is lost.

The store holds no rows in memory: which runs are done is a bitmap (a bit per run), the
counts per status are counters, the journal is read and rewritten line by line on
``--resume``, and the Parquet file is made from the journal by pyarrow in buckets of
:data:`BUCKET` run ids (each sorted on its own, spilled to a temporary Arrow file beside the
results when the table is bigger), so a sweep of 10^6 runs needs no more memory than one of
10^3.  :meth:`ResultStore.read_rows` reads the finished table back.
"""
from __future__ import annotations

import contextlib
import csv
import io
import json
import math
import os
import shutil
import sys
import time
from pathlib import Path

from ..common.config import read_bytes, regular_file
from ..common.errors import InputError, describe_os_error
from ..common.outputs import OutputError, exclusive

BASE_COLUMNS = ("status", "error", "wall_time", "worker")


class StoreError(InputError, RuntimeError):
    """Result files exist and cannot be continued (or overwritten) as asked."""


def column_types(runs, swept: list[str], metric_columns: list[str]) -> dict[str, type]:
    """Column -> Python type (int, float, bool, str) for CSV read-back and Parquet; ``runs`` is
    a :class:`~kaxan.runner.sweep.spec.RunTable` (or a list of run dicts)."""
    if hasattr(runs, "types"):
        seen_types = runs.types()
    else:
        seen_types = {name: {type(r[name]) for r in runs} for name in swept}
    types: dict[str, type] = {"run_id": int}
    for name in swept:
        seen = seen_types[name]
        if seen <= {bool}:
            types[name] = bool
        elif seen <= {int}:
            types[name] = int
        elif seen <= {int, float}:
            types[name] = float
        else:
            types[name] = str
    for name in metric_columns:
        types[name] = float
    types.update(status=str, error=str, wall_time=float, worker=str)
    return types


#: run ids per sorted piece of the Parquet file (the rows held in memory at once)
BUCKET = 1 << 13
STATUSES = ("ok", "error", "diverged")


class RunSet:
    """Run ids 0 .. n-1 done so far, as a bitmap (a bit per run): ``i in s``, ``s.add(i)``,
    ``len(s)``."""

    def __init__(self, n: int):
        self.n = n
        self._bits = bytearray((n + 7) // 8)
        self._count = 0

    def __contains__(self, i) -> bool:
        return 0 <= i < self.n and bool(self._bits[i >> 3] & (1 << (i & 7)))

    def add(self, i: int) -> None:
        byte, bit = i >> 3, 1 << (i & 7)
        if not self._bits[byte] & bit:
            self._bits[byte] |= bit
            self._count += 1

    def update(self, ids) -> None:
        for i in ids:
            self.add(i)

    def __len__(self) -> int:
        return self._count


class ResultStore:
    def __init__(self, stem: str | Path, types: dict[str, type], meta: dict, *,
                 resume: bool = False, overwrite: bool = False, retry_failed: bool = False,
                 parquet_every: float = 5.0):
        self.stem = Path(stem)
        self.csv_path = self.stem.with_name(self.stem.name + ".csv")
        self.parquet_path = self.stem.with_name(self.stem.name + ".parquet")
        self.meta_path = self.stem.with_name(self.stem.name + ".meta.json")
        self.types = dict(types)
        self.columns = list(types)
        self.meta = dict(meta, columns=self.columns)
        self.parquet_every = parquet_every
        runs = meta.get("runs")
        self.done_ids = RunSet(runs if isinstance(runs, int) and runs >= 0 else 0)
        self.counts: dict[str, int] = {}
        self._last_parquet = 0.0
        self._parquet_cost = 0.0        # seconds the last Parquet rewrite took
        self._fd = None
        self.warnings: list[str] = []
        for p in (self.csv_path, self.parquet_path, self.meta_path):
            if p.is_dir():
                raise StoreError(f"{p}: is a directory, not a result file; choose another --out")
        self._lock = exclusive(self.stem.with_name(self.stem.name + ".lock"))
        try:
            self._lock.__enter__()        # OutputError: another sweep writes this stem
        except OutputError as exc:
            raise StoreError(f"{exc} (another `kaxan sweep` with this --out?)") from None
        try:
            if self.csv_path.exists() and resume:
                self._load_existing(retry_failed)
            elif self.csv_path.exists() and not overwrite:
                raise StoreError(f"{self.csv_path} exists: pass --resume to continue that sweep "
                                 "or --overwrite to start again")
            else:
                self._write_file(self.csv_path, self._csv_text([], header=True))
                self._write_file(self.meta_path, json.dumps(self.meta, indent=2) + "\n")
                self.parquet_path.unlink(missing_ok=True)
            self._fd = os.open(self.csv_path, os.O_WRONLY | os.O_APPEND)
        except OSError as exc:
            self._lock.__exit__(None, None, None)
            raise StoreError(describe_os_error(exc)) from None
        except BaseException:
            self._lock.__exit__(None, None, None)
            raise

    # ------------------------------------------------------------------ resume
    def _load_existing(self, retry_failed: bool) -> None:
        try:
            old = json.loads(read_bytes(self.meta_path, StoreError, missing="missing",
                                        what="sweep meta.json"))
        except ValueError as exc:          # JSON or UTF-8 errors; StoreError passes through
            if isinstance(exc, StoreError):
                raise StoreError(f"cannot resume: {exc}") from None
            raise StoreError(f"cannot resume: {self.meta_path} is not valid JSON ({exc}); "
                             "use --overwrite or another --out") from None
        if not isinstance(old, dict):
            raise StoreError(f"cannot resume: {self.meta_path} holds a {type(old).__name__}, "
                             "not the sweep's description; use --overwrite or another --out")
        for key in ("spec_digest", "fmu_sha256", "columns", "runs"):
            if old.get(key) != self.meta.get(key):
                raise StoreError(f"cannot resume {self.csv_path}: its {key} differs from this sweep "
                                 f"({old.get(key)!r} vs {self.meta.get(key)!r}); "
                                 "use --overwrite or another --out")
        regular_file(self.csv_path, StoreError, what="sweep journal")
        runs = old.get("runs") if isinstance(old.get("runs"), int) else None
        clean = self.csv_path.with_name(self.csv_path.name + ".tmp")
        damaged: list[int] = []
        try:
            with open(self.csv_path, "rb") as f, open(clean, "wb") as out:
                out.write(self._csv_text([], header=True).encode())
                first = f.readline()
                if first.endswith(b"\n"):     # else empty, or a header cut by a kill: no rows
                    try:
                        header = next(csv.reader([first[:-1].decode("utf-8")]))
                    except (UnicodeDecodeError, csv.Error, StopIteration):
                        header = None
                    if header != self.columns:
                        raise StoreError(f"cannot resume {self.csv_path}: its header is not "
                                         f"{','.join(self.columns)}; use --overwrite or another --out")
                    # line by line: a line without its newline is the one a kill cut, dropped
                    for number, raw in enumerate(f, start=2):
                        if not raw.endswith(b"\n"):
                            break
                        row = self._parse_line(raw[:-1], runs)
                        if row is None:
                            damaged.append(number)
                            continue
                        if row["run_id"] in self.done_ids or (retry_failed and row["status"] != "ok"):
                            continue
                        self.done_ids.add(row["run_id"])
                        self.counts[row["status"]] = self.counts.get(row["status"], 0) + 1
                        out.write(self._csv_text([row]).encode())
            if damaged:
                backup = self.csv_path.with_name(self.csv_path.name + ".damaged")
                try:
                    shutil.copyfile(self.csv_path, backup)
                except OSError as exc:
                    raise StoreError(f"cannot keep a copy of the damaged journal: "
                                     f"{describe_os_error(exc, backup)}") from None
                shown = ", ".join(map(str, damaged[:10])) + (" ..." if len(damaged) > 10 else "")
                self.warnings.append(f"{self.csv_path}: dropped {len(damaged)} damaged line(s) "
                                     f"({shown}); those runs run again; the journal as it was: "
                                     f"{backup}")
                print(f"kaxan sweep: warning: {self.warnings[-1]}", file=sys.stderr)
            # the journal clean (no cut line, no dropped rows), atomically
            os.replace(clean, self.csv_path)
        except OSError as exc:
            raise StoreError(f"cannot resume: {describe_os_error(exc, self.csv_path)}") from None
        finally:
            with contextlib.suppress(OSError):
                clean.unlink()

    def _parse_line(self, raw: bytes, runs: int | None) -> dict | None:
        """One journal line as a typed row, or None when it is damaged (see module docstring)."""
        try:
            fields = next(csv.reader([raw.decode("utf-8")]))
        except (UnicodeDecodeError, csv.Error, StopIteration):
            return None
        if len(fields) != len(self.columns):
            return None
        try:
            row = self._parse(dict(zip(self.columns, fields)))
        except (ValueError, OverflowError):
            return None
        if runs is not None and not 0 <= row["run_id"] < runs:
            return None
        if row["status"] not in ("ok", "error", "diverged"):
            return None
        return row

    def _parse(self, line: dict) -> dict:
        row = {}
        for name, typ in self.types.items():
            text = line[name]
            if typ is bool:
                if text not in ("True", "False"):
                    raise ValueError(f"{name}: {text!r} is not True/False")
                row[name] = text == "True"
            elif typ is int:
                row[name] = int(text)
            elif typ is float:
                row[name] = float(text) if text != "" else math.nan
            else:
                row[name] = text
        return row

    # ------------------------------------------------------------------ writing
    def _csv_text(self, rows: list[dict], header: bool = False) -> str:
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        if header:
            w.writerow(self.columns)
        for r in rows:
            w.writerow([_cell(r.get(c)) for c in self.columns])
        return buf.getvalue()

    @staticmethod
    def _write_file(path: Path, text: str) -> None:
        tmp = path.with_name(path.name + ".tmp")
        try:
            tmp.write_text(text, encoding="utf-8")
            os.replace(tmp, path)
        except OSError as exc:
            with contextlib.suppress(OSError):
                tmp.unlink()
            raise StoreError(f"cannot write {path}: {describe_os_error(exc, path)}") from None

    def append(self, rows: list[dict]) -> None:
        """Record finished runs (one write to the CSV journal)."""
        rows = [r for r in rows if r["run_id"] not in self.done_ids]
        if not rows:
            return
        data = self._csv_text(rows).encode()
        try:
            written = os.write(self._fd, data)
            if written != len(data):       # a short write: the disk filled up mid-line
                raise OSError(28, os.strerror(28))
        except OSError as exc:
            raise StoreError(f"cannot append to {self.csv_path}: "
                             f"{describe_os_error(exc, self.csv_path).split(': ', 1)[-1]}; "
                             "the runs so far are kept: free space and --resume") from None
        for r in rows:
            self.done_ids.add(r["run_id"])
            self.counts[r["status"]] = self.counts.get(r["status"], 0) + 1
        if time.monotonic() - self._last_parquet >= max(self.parquet_every, 20.0 * self._parquet_cost):
            self.write_parquet()

    def _arrow_schema(self):
        import pyarrow as pa

        arrow = {int: pa.int64(), float: pa.float64(), bool: pa.bool_(), str: pa.string()}
        return pa.schema([(c, arrow[t]) for c, t in self.types.items()])

    def _journal_batches(self, schema, chunk: int = 1 << 20):
        """The journal's rows as Arrow tables of about ``chunk`` bytes of it each (pyarrow's
        CSV parser on whole lines read here: its streaming reader reads ahead, so its memory
        grows with the file): empty float cells are NaN as in :meth:`_parse`, True/False are
        booleans."""
        import pyarrow as pa
        import pyarrow.compute as pc
        import pyarrow.csv as pcsv

        read = pcsv.ReadOptions(column_names=self.columns, use_threads=False)
        convert = pcsv.ConvertOptions(column_types=schema, null_values=[""], strings_can_be_null=False,
                                      true_values=["True"], false_values=["False"])
        floats = [i for i, f in enumerate(schema) if pa.types.is_floating(f.type)]
        with open(self.csv_path, "rb") as f:
            f.readline()                                   # the header
            rest = b""
            while True:
                block = f.read(chunk)
                data, _, rest = (rest + block).rpartition(b"\n")
                if data:
                    table = pcsv.read_csv(pa.py_buffer(data + b"\n"), read_options=read,
                                          convert_options=convert)
                    columns = list(table.columns)
                    for i in floats:
                        columns[i] = pc.fill_null(columns[i], math.nan)
                    yield pa.Table.from_arrays(columns, schema=schema)
                if not block:
                    return

    def _sorted_pieces(self, schema, spill: Path):
        """The journal as tables sorted by run id, one per bucket of :data:`BUCKET` run ids,
        in run-id order; a journal of more rows than one bucket is spilled into one Arrow
        file per bucket in ``spill`` first, so memory holds one bucket at a time."""
        import pyarrow as pa
        import pyarrow.compute as pc

        if len(self.done_ids) <= BUCKET:
            yield pa.concat_tables(list(self._journal_batches(schema)) or [schema.empty_table()]).sort_by("run_id")
            return
        writers: dict = {}
        try:
            for table in self._journal_batches(schema):
                keys = pc.divide(table.column(0), BUCKET)      # int64 // BUCKET
                for key in pc.unique(keys).to_pylist():
                    if key not in writers:
                        writers[key] = pa.ipc.new_file(str(spill / f"{key}.arrow"), schema)
                    writers[key].write_table(table.filter(pc.equal(keys, key)))
        finally:
            for w in writers.values():
                w.close()
        for key in sorted(writers):
            with pa.memory_map(str(spill / f"{key}.arrow")) as source:
                yield pa.ipc.open_file(source).read_all().sort_by("run_id")
            os.unlink(spill / f"{key}.arrow")

    def write_parquet(self) -> None:
        """Rewrite the Parquet file from the journal (atomically; module docstring)."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        started = time.monotonic()
        schema = self._arrow_schema()
        tmp = self.parquet_path.with_name(self.parquet_path.name + ".tmp")
        # the sorted buckets spill beside the output (not into $TMPDIR: a big sweep's rows),
        # in a folder of this process's, removed however this ends; one a killed writer of
        # this store left is removed first
        spill = self.stem.parent / f".{self.stem.name}-sort-{os.getpid()}"
        try:
            for stale in self.stem.parent.glob(f".{self.stem.name}-sort-*"):
                shutil.rmtree(stale, ignore_errors=True)
            spill.mkdir()
            with pq.ParquetWriter(tmp, schema) as writer:
                for piece in self._sorted_pieces(schema, spill):
                    writer.write_table(piece)
            os.replace(tmp, self.parquet_path)
        except (OSError, pa.ArrowException) as exc:
            with contextlib.suppress(OSError):
                tmp.unlink()
            reason = describe_os_error(exc) if isinstance(exc, OSError) else str(exc)
            raise StoreError(f"cannot write {self.parquet_path}: {reason}; the CSV journal "
                             "holds every run") from None
        finally:
            shutil.rmtree(spill, ignore_errors=True)
            pa.default_memory_pool().release_unused()    # the pool keeps freed blocks otherwise
        self._last_parquet = time.monotonic()
        self._parquet_cost = self._last_parquet - started

    def read_rows(self) -> list[dict]:
        """Every row of the table (from the Parquet file: after :meth:`close`)."""
        return read_results(self.parquet_path)

    def close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None
            try:
                self.write_parquet()
            finally:
                self._lock.__exit__(None, None, None)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _cell(value):
    if value is None:
        return ""
    if isinstance(value, str):
        return value.replace("\r", " ").replace("\n", " | ")  # one run = one line
    if hasattr(value, "item"):  # numpy scalar: its repr is not a number in numpy 2
        return value.item()
    return value


def read_results(stem: str | Path) -> list[dict]:
    """Rows of a finished sweep from its Parquet file (sorted by run id)."""
    import pyarrow.parquet as pq

    stem = Path(stem)
    path = stem if stem.suffix == ".parquet" else stem.with_name(stem.name + ".parquet")
    return pq.read_table(path).to_pylist()
