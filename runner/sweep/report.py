"""Sweep results as text tables, beside reference values (the thesis tables).

A spec's ``[reference]`` table names a CSV (read by
:func:`kaxan.runner.thesis.tables.read_table`; the thesis tables are shipped in
``runner/thesis/data/``, e.g. ``thesis_table_4_1.csv``) whose columns are FMU names
(the row keys) and metric column names (the values)::

    depth_Kp,rise_time,settling_time,overshoot
    5,6.74,10.87,14.52

A reference row belongs to a run when it agrees with the run on every key
column the spec sets: the swept variables, and the fixed ``[start]`` values
(so one CSV can hold several sweeps, e.g. Table 4.4's "old" and "new" gains,
each spec picking its rows).  Other text columns (``controller``) are labels.
Empty cells are "not given" (the blank No-error cells of Table 5.2).
:func:`format_table` prints ``ours`` and ``thesis`` side by side.
"""
from __future__ import annotations

import math
from pathlib import Path

from .spec import SweepSpec
from ..thesis.tables import read_table


def load_reference(path: str | Path) -> list[dict]:
    """Rows of a reference CSV; numeric cells as float, empty cells as NaN."""
    return read_table(path)


def reference_rows(spec: SweepSpec) -> tuple[list[dict], list[str]]:
    """The reference rows of ``spec`` (those whose fixed-start-value columns agree
    with the spec's [start]) and the swept names they are matched on."""
    if not spec.reference:
        return [], []
    ref = load_reference(spec.reference["file"])
    if not ref:
        return [], []
    fixed = [k for k in ref[0] if k in spec.start and k not in spec.swept_names]
    ref = [r for r in ref if all(_key_match(r[k], spec.start[k]) for k in fixed)]
    return ref, [n for n in spec.swept_names if n in (ref[0] if ref else {})]


def _key_match(a, b) -> bool:
    try:
        return math.isclose(float(a), float(b), rel_tol=1e-9, abs_tol=1e-12)
    except (TypeError, ValueError):
        return str(a) == str(b)


def pair_with_reference(spec: SweepSpec, rows: list[dict]) -> tuple[list[dict], list[str]]:
    """Each result row plus ``<metric>@ref`` cells from the reference, matched on
    the swept variables present in the reference file.  Returns (rows, ref columns)."""
    if not spec.reference:
        return rows, []
    ref, keys = reference_rows(spec)
    ref_cols = [c for c in spec.metric_columns if ref and c in ref[0]]
    paired = []
    for r in rows:
        match = next((x for x in ref if all(_key_match(x[k], r[k]) for k in keys)), None)
        p = dict(r)
        for c in ref_cols:
            p[c + "@ref"] = match[c] if match is not None else math.nan
        paired.append(p)
    return paired, ref_cols


def format_table(spec: SweepSpec, rows: list[dict], *, digits: int = 4) -> str:
    """Plain-text table: swept variables, then each metric (and its reference
    value when the spec has one), then the status."""
    rows, ref_cols = pair_with_reference(spec, sorted(rows, key=lambda r: r["run_id"]))
    ref_name = (spec.reference or {}).get("label", "thesis")
    header, cols = [], []
    for n in spec.swept_names:
        header.append(n)
        cols.append((n, "key"))
    for c in spec.metric_columns:
        header.append(c)
        cols.append((c, "val"))
        if c in ref_cols:
            header.append(ref_name)
            cols.append((c + "@ref", "val"))
    header.append("status")
    cols.append(("status", "str"))
    body = [[_fmt(r.get(name), kind, digits) for name, kind in cols] for r in rows]
    widths = [max(len(h), *(len(b[i]) for b in body)) if body else len(h) for i, h in enumerate(header)]
    lines = []
    title = (spec.reference or {}).get("title")
    if title:
        lines.append(title)
    lines.append("  ".join(h.rjust(w) for h, w in zip(header, widths)))
    lines.append("  ".join("-" * w for w in widths))
    for b in body:
        lines.append("  ".join(c.rjust(w) for c, w in zip(b, widths)))
    failed = [r for r in rows if r["status"] != "ok"]
    for r in failed[:10]:
        lines.append(f"run {r['run_id']}: {r['status']}: {r['error']}")
    if len(failed) > 10:
        lines.append(f"... and {len(failed) - 10} more failed runs")
    return "\n".join(lines)


def _fmt(v, kind: str, digits: int) -> str:
    if v is None:
        return ""
    if kind == "str" or isinstance(v, (str, bool)):
        return str(v)
    if kind == "key":
        return f"{v:g}"
    if isinstance(v, float) and math.isnan(v):
        return "-"
    if v != 0 and (abs(v) < 1e-3 or abs(v) >= 1e5):
        return f"{v:.{digits - 1}e}"
    return f"{v:.{digits}g}" if abs(v) >= 1 else f"{v:.{digits}f}".rstrip("0").rstrip(".") or "0"


def format_stats(spec: SweepSpec, table) -> str:
    """Per metric column: finite count, min, median, max over the ok rows (for big sweeps).
    ``table``: the rows, or the Parquet file of the results (read a column at a time)."""
    import numpy as np

    if isinstance(table, (str, Path)):
        import pyarrow.compute as pc
        import pyarrow.parquet as pq

        def read(c):          # a row group at a time: no more memory than the column's values
            with pq.ParquetFile(table) as f:
                return [b.column(0) for b in f.iter_batches(columns=[c], use_threads=False)]

        ok = np.concatenate([pc.equal(b, "ok").to_numpy(zero_copy_only=False) for b in read("status")] or [[]]).astype(bool)

        def column(c):
            return np.concatenate([b.to_numpy() for b in read(c)] or [np.zeros(0)])[ok]
    else:
        rows = [r for r in table if r["status"] == "ok"]

        def column(c):
            return np.array([r[c] for r in rows if isinstance(r[c], float)], dtype=float)
    lines = [f"{'metric':>18s}  {'n':>6s}  {'min':>11s}  {'median':>11s}  {'max':>11s}"]
    for c in spec.metric_columns:
        v = column(c)
        v = v[np.isfinite(v)]
        if v.size:
            lines.append(f"{c:>18s}  {v.size:6d}  {v.min():11.4g}  {float(np.median(v)):11.4g}  {v.max():11.4g}")
        else:
            lines.append(f"{c:>18s}  {0:6d}")
    return "\n".join(lines)


def summary(result, backend_description: str) -> str:
    counts = ", ".join(f"{k} {v}" for k, v in sorted(result.counts.items()))
    util = f", worker utilisation {100 * result.utilisation:.0f} %" if result.new_runs else ""
    return (f"{result.total} rows ({counts}); {result.new_runs} runs now in "
            f"{result.elapsed:.2f} s = {result.runs_per_second:.2f} runs/s on {backend_description}"
            f"{util}\n"
            f"results: {result.csv_path}  {result.parquet_path}")
