"""`kaxan table44`: thesis table 4.4 (depth step, 'old' vs 'new' depth PD gains) beside the FMU.

Thesis ch. 4.4: the depth controller of [12] ("old", Kp = 100, Ki = 0, Kd = 10) and the one
tuned in ch. 4 ("new", Kp = 65, Ki = 0, Kd = 30), for depth steps Zd = 1, 3, 5, 10, 20 m from
the surface.  The two halves are the sweep specs ``sweeps/table_4_4_old.toml`` and
``sweeps/table_4_4_new.toml``; this command is a thin wrapper that runs both through the
sweep engine (``kaxan.runner.sweep.engine``, the same code as ``kaxan sweep``) and prints them as one
table beside the thesis.  The test conditions are the specs' (the chapter-4 conditions shared
by every ``sweeps/table_4_*.toml``, see ``sweeps/README.md``): thrusters 1 and 2 at 2.5 V,
depth hold on, heading hold on with psi_d = 0, 25 s record at a 1 ms step, FMU tolerance 1e-6.

Metrics (kaxan.runner.common.metrics, the thesis' definitions): rise time 0->100 % (the first time z reaches
Zd; the thesis lists rise times longer than settling times, e.g. 6.79 s vs 6.41 s, which only a
0->100 % rise time allows), settling time into the +-5 % band of Zd, overshoot in % of Zd.
The thesis numbers are in ``runner/thesis/data/thesis_table_4_4.csv`` (kaxan.runner.thesis.tables).

Exit status: 0 all runs ok, 1 some runs failed, 2 bad options (unknown --set name, no FMU).
"""
from __future__ import annotations

import argparse
import csv
import io
import math
import sys
from pathlib import Path

from ..common.cliargs import input_path, integer, number
from ..common.errors import InputError
from ..common.osutil import temporary_folder
from ..common.paths import KAXAN_FMU, SWEEPS, shown

SPECS = {"old": SWEEPS / "table_4_4_old.toml",      # the shipped specs, wherever installed
         "new": SWEEPS / "table_4_4_new.toml"}
THESIS = "thesis_table_4_4.csv"      # in runner/thesis/data/
FMU = KAXAN_FMU
METRICS = ("rise_time", "settling_time", "overshoot")
UNITS = {"rise_time": "s", "settling_time": "s", "overshoot": "%"}


def load_thesis(name_or_path: str | Path = THESIS) -> list[dict]:
    """Rows of table 4.4: controller, depth_Kp, depth_Ki, depth_Kd, depth_ref (Zd) and the
    metric columns (kaxan.runner.thesis.tables.read_table)."""
    from ..thesis.tables import read_table

    rows = read_table(name_or_path)
    if not rows:
        raise ValueError(f"{name_or_path}: no rows of thesis table 4.4")
    return rows


def load_specs(fmu: str | Path | None = None, sets: dict | None = None, *,
               stop_time: float | None = None, step: float | None = None,
               tolerance: float | None = None, controller: str | Path | None = None) -> dict:
    """The two table-4.4 sweep specs ({"old": spec, "new": spec}) with the command-line
    overrides applied: ``fmu`` (a path relative to the working directory), ``sets``
    (extra/replaced [start] values) and the run settings.  Raises SpecError."""
    from .spec import SpecError, parse_spec

    specs = {}
    for label, path in SPECS.items():
        from ..common.osutil import read_toml

        raw = read_toml(path, SpecError, missing="the table 4.4 sweep spec is missing")
        if fmu is not None:
            raw["fmu"] = str(Path(fmu).resolve())
        if controller is not None:
            raw["controller"] = str(Path(controller).resolve())
        for key, value in (("stop_time", stop_time), ("step", step), ("tolerance", tolerance)):
            if value is not None:
                raw[key] = value
        swept = set(raw.get("vary", {}))
        for name in sets or {}:
            if name in swept:
                raise SpecError(f"--set {name}: swept by table 4.4 (its rows), cannot be fixed",
                                key=f"start.{name}", detail="swept by table 4.4 (its rows), "
                                                            "cannot be fixed")
        raw["start"] = {**raw.get("start", {}), **(sets or {})}
        specs[label] = parse_spec(raw, path)
    return specs


def run_table(fmu: str | Path | None = None, *, sets: dict | None = None,
              stop_time: float | None = None, step: float | None = None,
              tolerance: float | None = None, workers: int = 0, progress: bool = False,
              thesis: str | Path = THESIS, controller: str | Path | None = None) -> list[dict]:
    """Every row of table 4.4 with the thesis values and the FMU's (keys '<metric>_fmu',
    'status', 'error').  ``workers`` = 0 runs in this process, N a local pool of N."""
    from .backends import make_backend
    from .engine import run_sweep
    from .worker import make_job, release_job

    specs = load_specs(fmu, sets, stop_time=stop_time, step=step, tolerance=tolerance, controller=controller)
    for spec in specs.values():          # every name against the modelDescription, before a run
        release_job(make_job(spec))
    ref = load_thesis(thesis)
    out = []
    backend = make_backend(workers)
    try:
        with temporary_folder("kaxan-table44-") as tmp:
            for label, spec in specs.items():
                result = run_sweep(spec, Path(tmp) / spec.name, backend, progress=progress)
                for run in result.rows:
                    zd = float(run["depth_ref"])
                    row = next((r for r in ref if r["controller"] == label
                                and math.isclose(r["depth_ref"], zd)), None)
                    if row is None:
                        raise ValueError(f"{thesis}: no thesis row for {label} Zd = {zd:g} m "
                                         f"({spec.path})")
                    out.append({"controller": label, "Kp": row["depth_Kp"], "Ki": row["depth_Ki"],
                                "Kd": row["depth_Kd"], "Zd": zd,
                                **{m: row[m] for m in METRICS},
                                **{f"{m}_fmu": run[m] for m in METRICS},
                                "status": run["status"], "error": run["error"]})
    finally:
        backend.close()
    return out


def format_table(rows: list[dict]) -> str:
    head = f"{'ctrl':<5}{'Zd':>5} |" + "|".join(
        f"{m.replace('_time', '') + ' [' + UNITS[m] + ']':^26}" for m in METRICS)
    sub = f"{'':<5}{'[m]':>5} |" + "|".join(f"{'thesis':>8}{'fmu':>9}{'diff':>9}" for _ in METRICS)
    lines = [head, sub, "-" * len(sub)]
    for r in rows:
        cells = []
        for m in METRICS:
            a, b = r[m], r[f"{m}_fmu"]
            cells.append(f"{a:8.2f}{b:9.2f}{b - a:+9.2f}" if not math.isnan(b) else f"{a:8.2f}{'n/a':>9}{'':>9}")
        lines.append(f"{r['controller']:<5}{r['Zd']:5.0f} |" + "|".join(cells))
    for m in METRICS:
        d = [abs(r[f'{m}_fmu'] - r[m]) for r in rows if not math.isnan(r[f'{m}_fmu'])]
        if d:
            lines.append(f"mean |diff| {m}: {sum(d) / len(d):.2f} {UNITS[m]} (max {max(d):.2f})")
    for r in rows:
        if r.get("status", "ok") != "ok":
            lines.append(f"{r['controller']} Zd = {r['Zd']:g} m: {r['status']}: {r['error']}")
    return "\n".join(lines)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--fmu", type=input_path, default=None,
                        help=f"KaxanROV FMU (default: the specs', {shown(FMU)})")
    parser.add_argument("--controller", type=input_path, default=None, metavar="FMU",
                        help="a controller FMU in place of the vehicle's built-in depth hold, gains by the "
                             "same names (fmus/KaxanAutopilot.fmu: the thesis' PIDs)")
    parser.add_argument("--stop-time", type=number(above=0, at_most=1e9), help="record length [s] (spec/thesis: 25)")
    parser.add_argument("--step", "--interval", dest="step", type=number(above=0, at_most=1e6),
                        help="communication/sampling step [s] (spec/thesis: 0.001)")
    parser.add_argument("--tolerance", type=number(above=0, below=1),
                        help="FMU integrator tolerance (spec: 1e-6)")
    parser.add_argument("--no-heading-hold", action="store_true",
                        help="heading hold off, V3 = 0 (same as --set heading_hold=false)")
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                        help="override an FMU parameter or input, e.g. --set Z_ww=-120 (repeatable)")
    parser.add_argument("--workers", type=integer(at_least=0, at_most=64), default=1, metavar="N",
                        help="worker processes (default 1; 0 = run in this process)")
    parser.add_argument("--csv", type=Path, help="also write the comparison to this CSV file")


def _parse_sets(items: list[str]) -> dict:
    values: dict = {}
    for item in items:
        name, sep, value = item.partition("=")
        name, value = name.strip(), value.strip()
        if not sep or not name:
            raise InputError(f"--set expects NAME=VALUE, got {item!r}")
        if value.lower() in ("true", "false"):
            values[name] = value.lower() == "true"
            continue
        try:
            values[name] = float(value)
        except ValueError:
            raise InputError(f"--set {name}: {value!r} is not a number (or true/false)") from None
        if not math.isfinite(values[name]):
            raise InputError(f"--set {name}: {value!r} is not a finite number")
    return values


def _option_error(exc, sets: dict) -> str:
    """A SpecError in the words of this command: name the option, not the spec file."""
    key = getattr(exc, "key", None) or ""
    if key.startswith("start.") and key[len("start."):] in sets:
        return f"--set {key[len('start.'):]}: {exc.detail}"
    if key == "fmu":
        return f"--fmu: {exc.detail}"
    if key == "controller":
        return f"--controller: {exc.detail}"
    return str(exc)


def main(args: argparse.Namespace) -> int:
    from .spec import SpecError

    sets = _parse_sets(args.set)                 # InputError naming the --set
    if args.no_heading_hold:
        sets["heading_hold"] = False
    try:
        rows = run_table(args.fmu, sets=sets, stop_time=args.stop_time, step=args.step,
                         tolerance=args.tolerance, workers=args.workers,   # --workers >= 0: its type
                         progress=sys.stderr.isatty(), controller=args.controller)
    except SpecError as exc:                     # in this command's words: the option, not the spec
        raise InputError(_option_error(exc, sets)) from None
    hold = load_specs(args.fmu, sets)["new"].start.get("heading_hold", False)
    print(f"Thesis table 4.4 vs {args.fmu or shown(FMU)} (V1 = V2 = 2.5 V, heading hold "
          f"{'on' if hold else 'off'}, rise time 0->100 %, settling +-5 % of Zd)")
    print(format_table(rows))
    if args.csv:
        from ..common.outputs import write_atomic

        text = io.StringIO(newline="")
        w = csv.DictWriter(text, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
        write_atomic(args.csv, text.getvalue(), {"--fmu": args.fmu or FMU})
    return 0 if all(r["status"] == "ok" for r in rows) else 1
