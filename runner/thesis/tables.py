"""The transcribed thesis tables shipped in ``runner/thesis/data/``, and their one reader.

Every reference table (thesis tables 3.1-3.15, 4.1-4.4, 5.1-5.3) is a CSV file
in ``runner/thesis/data/`` (package data, see ``runner/thesis/data/README_thesis_tables.md``):
optional ``#`` comment lines, one header line, one row per thesis row.
:func:`read_table` reads any of them::

    from kaxan.runner.thesis.tables import read_table
    rows = read_table("thesis_table_4_4.csv")      # a name in runner/thesis/data/
    rows = read_table("some/dir/my_values.csv")    # or a path

Cells that parse as numbers are floats, empty cells are NaN ("not given", e.g.
the blank No-error cell of Table 5.2), any other cell is kept as text (e.g.
the ``controller`` column of Table 4.4); columns named in ``text=`` are always
kept as text (Table "3.10" is not the number 3.1).
"""
from __future__ import annotations

import csv
import math
from pathlib import Path

from ..common.config import read_text
from ..common.errors import InputError


class TableError(InputError, ValueError):
    """A reference table that cannot be read; the message names the file."""

DATA_DIR = Path(__file__).resolve().parent / "data"


def resolve(name_or_path: str | Path, base: str | Path | None = None) -> Path:
    """The file a table reference names.

    With ``base`` (a spec file's directory): a path relative to ``base``; when no
    such file exists and the value is a bare file name (no directory part, e.g.
    ``"thesis_table_4_1.csv"``), the table of that name shipped in ``runner/thesis/data/``.
    Without ``base``: a bare file name is a table in ``runner/thesis/data/``, anything else
    a path (relative to the working directory).  Absolute paths are used as given.
    """
    p = Path(name_or_path)
    if p.is_absolute():
        return p
    bare = len(p.parts) == 1 and str(name_or_path) == p.name
    if base is not None:
        local = (Path(base) / p).resolve()
        return DATA_DIR / p if bare and not local.is_file() else local
    return DATA_DIR / p if bare else p.resolve()


def read_table(name_or_path: str | Path, *, text: tuple[str, ...] = ()) -> list[dict]:
    """Rows of a reference CSV as dicts: ``#`` comment lines and blank lines skipped,
    numeric cells as float, empty cells as NaN, other cells (and ``text`` columns)
    as stripped strings.  Raises FileNotFoundError / ValueError (no header)."""
    path = resolve(name_or_path)
    if not path.exists():
        raise FileNotFoundError(f"thesis table {name_or_path!s} not found ({path})")
    content = read_text(path, TableError, what="reference table (CSV)")
    lines = [ln for ln in content.splitlines(keepends=True)
             if ln.strip() and not ln.lstrip().startswith("#")]
    reader = csv.DictReader(lines)
    try:
        fieldnames = reader.fieldnames
    except csv.Error as exc:
        raise TableError(f"{path}: not a CSV table ({exc})") from None
    if not fieldnames:
        raise TableError(f"{path}: no header line")
    header = [h.strip() for h in reader.fieldnames]
    reader.fieldnames = header
    rows = []
    try:
        records = list(reader)
    except csv.Error as exc:
        raise TableError(f"{path}: not a CSV table ({exc})") from None
    for i, rec in enumerate(records, start=1):
        if None in rec:
            raise TableError(f"{path}: row {i}: more cells than header columns")
        rows.append({k: (v or "").strip() if k in text else _cell(v) for k, v in rec.items()})
    return rows


def _cell(value: str | None):
    value = (value or "").strip()
    if value == "":
        return math.nan
    try:
        return float(value)
    except ValueError:
        return value
