"""`kaxan table44`: thesis table 4.4 (depth step, 'old' vs 'new' depth PD gains) beside the FMU.

Thesis ch. 4.4: the depth controller of [12] ("old", Kp = 100, Ki = 0, Kd = 10) and the one
tuned in ch. 4 ("new", Kp = 65, Ki = 0, Kd = 30), for depth steps Zd = 1, 3, 5, 10, 20 m from
the surface. The runs use the thesis' test conditions (§3.6.5, ch. 4): thrusters 1 and 2 at
2.5 V, depth hold on, heading hold on with psi_d = 0 (the training platform's default; switch it
off with --no-heading-hold), 25 s record sampled at 1 kHz.

Metrics (runner.metrics, the thesis' definitions): rise time 0->100 % (the first time z reaches
Zd; the thesis lists rise times longer than settling times, e.g. 6.79 s vs 6.41 s, which only a
0->100 % rise time allows), settling time into the +-5 % band of Zd, overshoot in % of Zd.
The thesis numbers are in runner/data/thesis_table_4_4.csv.
"""
from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
DATA = Path(__file__).resolve().parent / "data" / "thesis_table_4_4.csv"
FMU = REPO / "fmus" / "KaxanROV.fmu"
METRICS = ("rise_time", "settling_time", "overshoot")
UNITS = {"rise_time": "s", "settling_time": "s", "overshoot": "%"}


def load_thesis(path: Path = DATA) -> list[dict]:
    """Rows of table 4.4: controller, Kp, Ki, Kd, Zd, rise_time, settling_time, overshoot."""
    lines = [ln for ln in path.read_text().splitlines() if ln.strip() and not ln.startswith("#")]
    rows = []
    for rec in csv.DictReader(lines):
        rows.append({k: (v if k == "controller" else float(v)) for k, v in rec.items()})
    if not rows:
        raise ValueError(f"{path}: no rows of thesis table 4.4")
    return rows


def depth_step(fmu_dir: str, zd: float, kp: float, ki: float, kd: float, *, stop_time: float,
               interval: float, heading_hold: bool, tolerance: float,
               start_values: dict | None = None):
    """Simulate one depth step with the FMU (co-simulation); returns (t, z) numpy arrays."""
    from fmpy import simulate_fmu

    values = {"V1_cmd": 2.5, "V2_cmd": 2.5, "V3_cmd": 0.0, "V4_cmd": 0.0,
              "depth_ref": zd, "heading_ref": 0.0, "depth_hold": True, "heading_hold": heading_hold,
              "depth_Kp": kp, "depth_Ki": ki, "depth_Kd": kd}
    values.update(start_values or {})
    res = simulate_fmu(fmu_dir, fmi_type="CoSimulation", start_values=values, stop_time=stop_time,
                       output_interval=interval, step_size=interval, relative_tolerance=tolerance,
                       output=["z"])
    return res["time"], res["z"]


def achieved(t, z, zd: float) -> dict[str, float]:
    from runner import metrics

    return {"rise_time": metrics.rise_time(t, z, zd, y0=0.0),
            "settling_time": metrics.settling_time(t, z, zd, y0=0.0),
            "overshoot": metrics.overshoot(t, z, zd, y0=0.0)}


def run_table(fmu: Path, *, stop_time: float = 25.0, interval: float = 0.001,
              heading_hold: bool = True, tolerance: float = 1e-6,
              start_values: dict | None = None, thesis_path: Path = DATA) -> list[dict]:
    """Every row of table 4.4 with the thesis values and the FMU's (keys '<metric>_fmu')."""
    from fmpy import extract

    if not Path(fmu).is_file():
        raise FileNotFoundError(f"FMU not found: {fmu} (build it with `kaxan build KaxanROV`)")
    unzipped = extract(str(fmu))
    out = []
    for row in load_thesis(thesis_path):
        t, z = depth_step(unzipped, row["Zd"], row["Kp"], row["Ki"], row["Kd"], stop_time=stop_time,
                          interval=interval, heading_hold=heading_hold, tolerance=tolerance,
                          start_values=start_values)
        got = achieved(t, z, row["Zd"])
        out.append({**row, **{f"{k}_fmu": v for k, v in got.items()}})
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
    return "\n".join(lines)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--fmu", type=Path, default=FMU, help=f"KaxanROV FMU (default {FMU.relative_to(REPO)})")
    parser.add_argument("--stop-time", type=float, default=25.0, help="record length [s] (thesis: 25)")
    parser.add_argument("--interval", type=float, default=0.001,
                        help="communication/sampling interval [s] (thesis: 0.001)")
    parser.add_argument("--tolerance", type=float, default=1e-6, help="FMU integrator tolerance")
    parser.add_argument("--no-heading-hold", action="store_true",
                        help="heading hold off, V3 = 0 (as the thesis' Simulink depth check, §3.6.6)")
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                        help="override an FMU parameter, e.g. --set Z_ww=-120 (repeatable)")
    parser.add_argument("--csv", type=Path, help="also write the comparison to this CSV file")


def _parse_sets(items: list[str]) -> dict[str, float]:
    values = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise ValueError(f"--set expects NAME=VALUE, got {item!r}")
        try:
            values[name.strip()] = float(value)
        except ValueError:
            raise ValueError(f"--set {name}: {value!r} is not a number") from None
    return values


def main(args: argparse.Namespace) -> int:
    try:
        rows = run_table(args.fmu, stop_time=args.stop_time, interval=args.interval,
                         heading_hold=not args.no_heading_hold, tolerance=args.tolerance,
                         start_values=_parse_sets(args.set))
    except (FileNotFoundError, ValueError) as exc:
        print(f"kaxan table44: {exc}")
        return 1
    print(f"Thesis table 4.4 vs {args.fmu} (V1 = V2 = 2.5 V, heading hold "
          f"{'off' if args.no_heading_hold else 'on'}, rise time 0->100 %, settling +-5 % of Zd)")
    print(format_table(rows))
    if args.csv:
        keys = list(rows[0].keys())
        with open(args.csv, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=keys)
            w.writeheader()
            w.writerows(rows)
    return 0
