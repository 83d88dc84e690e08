"""Sweep results: one row per run in CSV (the journal) and Parquet, written as runs finish.

For an output stem ``out/table_4_1`` the store writes

* ``out/table_4_1.csv`` -- appended as batches finish, one line per run, one
  ``write()`` per batch.  This is the journal ``--resume`` reads: a line
  without its newline (the process was killed mid-write) is dropped, and so
  is any second row of a run id, so a resumed sweep neither loses nor
  duplicates runs;
* ``out/table_4_1.parquet`` -- the whole table, rewritten atomically (temp
  file + rename) every ``parquet_every`` seconds and on close, so it is always
  a complete, readable file;
* ``out/table_4_1.meta.json`` -- spec digest, FMU sha256, columns and run
  count; ``--resume`` refuses to continue a sweep of another spec or FMU.
"""
from __future__ import annotations

import csv
import io
import json
import math
import os
import time
from pathlib import Path

BASE_COLUMNS = ("status", "error", "wall_time", "worker")


class StoreError(RuntimeError):
    """Result files exist and cannot be continued (or overwritten) as asked."""


def column_types(runs: list[dict], swept: list[str], metric_columns: list[str]) -> dict[str, type]:
    """Column -> Python type (int, float, bool, str) for CSV read-back and Parquet."""
    types: dict[str, type] = {"run_id": int}
    for name in swept:
        seen = {type(r[name]) for r in runs}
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
        self.rows: list[dict] = []
        self._last_parquet = 0.0
        self.stem.parent.mkdir(parents=True, exist_ok=True)

        if self.csv_path.exists() and resume:
            self._load_existing(retry_failed)
        elif self.csv_path.exists() and not overwrite:
            raise StoreError(f"{self.csv_path} exists: pass --resume to continue that sweep "
                             "or --overwrite to start again")
        else:
            self._write_file(self.csv_path, self._csv_text([], header=True))
            self._write_file(self.meta_path, json.dumps(self.meta, indent=2) + "\n")
            self.parquet_path.unlink(missing_ok=True)
        self.done_ids = {r["run_id"] for r in self.rows}
        self._fd = os.open(self.csv_path, os.O_WRONLY | os.O_APPEND)

    # ------------------------------------------------------------------ resume
    def _load_existing(self, retry_failed: bool) -> None:
        try:
            old = json.loads(self.meta_path.read_text())
        except (FileNotFoundError, json.JSONDecodeError) as exc:
            raise StoreError(f"cannot resume: {self.meta_path} missing or unreadable ({exc})") from None
        for key in ("spec_digest", "fmu_sha256", "columns", "runs"):
            if old.get(key) != self.meta.get(key):
                raise StoreError(f"cannot resume {self.csv_path}: its {key} differs from this sweep "
                                 f"({old.get(key)!r} vs {self.meta.get(key)!r}); "
                                 "use --overwrite or another --out")
        text = self.csv_path.read_text()
        if text and not text.endswith("\n"):
            text = text[: text.rfind("\n") + 1]  # drop a line cut by a kill
        reader = csv.DictReader(io.StringIO(text))
        if reader.fieldnames is not None and list(reader.fieldnames) != self.columns:
            raise StoreError(f"cannot resume {self.csv_path}: header {reader.fieldnames} "
                             f"is not {self.columns}")
        seen = set()
        for line in reader:
            row = self._parse(line)
            if row["run_id"] in seen or (retry_failed and row["status"] != "ok"):
                continue
            seen.add(row["run_id"])
            self.rows.append(row)
        # rewrite the journal clean (no cut line, no dropped rows), atomically
        self._write_file(self.csv_path, self._csv_text(self.rows, header=True))

    def _parse(self, line: dict) -> dict:
        row = {}
        for name, typ in self.types.items():
            text = line[name]
            if typ is bool:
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
        tmp.write_text(text)
        os.replace(tmp, path)

    def append(self, rows: list[dict]) -> None:
        """Record finished runs (one write to the CSV journal)."""
        rows = [r for r in rows if r["run_id"] not in self.done_ids]
        if not rows:
            return
        os.write(self._fd, self._csv_text(rows).encode())
        self.rows.extend(rows)
        self.done_ids.update(r["run_id"] for r in rows)
        if time.monotonic() - self._last_parquet >= self.parquet_every:
            self.write_parquet()

    def write_parquet(self) -> None:
        import pyarrow as pa
        import pyarrow.parquet as pq

        arrow = {int: pa.int64(), float: pa.float64(), bool: pa.bool_(), str: pa.string()}
        schema = pa.schema([(c, arrow[t]) for c, t in self.types.items()])
        rows = sorted(self.rows, key=lambda r: r["run_id"])
        table = pa.Table.from_pylist([{c: r.get(c) for c in self.columns} for r in rows], schema=schema)
        tmp = self.parquet_path.with_name(self.parquet_path.name + ".tmp")
        pq.write_table(table, tmp)
        os.replace(tmp, self.parquet_path)
        self._last_parquet = time.monotonic()

    def close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None
            self.write_parquet()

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
