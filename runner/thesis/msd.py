"""`kaxan msd`: thesis tables 3.1-3.15 beside fmus/MassSpringDamper.fmu and the exact solution.

The benchmark (thesis §3.4): m x'' + c x' + k x = F from rest, m = 1 kg, c = 10 N.s/m,
k = 20 N/m; open loop F = 50 N; closed loop F = Kp e + Ki int(e) + Kd de/dt, e = x_d - x,
x_d = 1 m, Kp = 350, Ki = 300, Kd = 50 (eq. 3.10-3.12).

The exact solution is computed here, independently of the FMU: the closed loop is the linear
system z' = A z + b in z = (x, v, int e), solved by the matrix exponential of the augmented
matrix [[A, b], [0, 0]] (exact up to rounding). Open loop it reduces to thesis eq. 3.7-3.9.
"""
from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..common.cliargs import input_path
from ..common.paths import FMUS, shown
from .tables import read_table

DATA = Path(__file__).resolve().parent / "data" / "thesis_msd_tables.csv"
FMU = FMUS / "MassSpringDamper.fmu"

M, C, K = 1.0, 10.0, 20.0            # kg, N.s/m, N/m
F_OPEN, X_D = 50.0, 1.0              # N, m
GAINS = {"open": (0.0, 0.0, 0.0), "P": (350.0, 0.0, 0.0),
         "PI": (350.0, 300.0, 0.0), "PID": (350.0, 300.0, 50.0)}
CONTROLLER_TYPE = {"open": 0, "P": 1, "PI": 2, "PID": 3}   # the FMU's controllerType
QUANTITIES = {"x": "Position [m]", "v": "Velocity [m/s]", "a": "Acceleration [m/s2]", "F": "Force [N]"}
# Targets of the foundation issue: |FMU - exact| for the open-loop and the controlled tables.
TOLERANCE = {"open": 1e-6, "P": 1e-5, "PI": 1e-5, "PID": 1e-5}


def exact_response(controller: str, times: np.ndarray) -> dict[str, np.ndarray]:
    """x, v, a, F of the benchmark at the given times, from the matrix exponential."""
    from scipy.linalg import expm

    kp, ki, kd = GAINS[controller]
    f0 = F_OPEN if controller == "open" else 0.0
    x_d = 0.0 if controller == "open" else X_D
    # z = (x, v, I) with I = int(x_d - x) dt;  F = f0 + kp (x_d - x) + ki I - kd v
    a_matrix = np.array([[0.0, 1.0, 0.0],
                         [-(K + kp) / M, -(C + kd) / M, ki / M],
                         [-1.0, 0.0, 0.0]])
    b = np.array([0.0, (f0 + kp * x_d) / M, x_d])
    augmented = np.zeros((4, 4))
    augmented[:3, :3] = a_matrix
    augmented[:3, 3] = b
    z = np.array([expm(augmented * t)[:3, 3] for t in times])   # z(0) = 0
    x, v, integral = z.T
    force = f0 + kp * (x_d - x) + ki * integral - kd * v
    return {"x": x, "v": v, "a": (force - C * v - K * x) / M, "F": force}


def open_loop_closed_form(t: np.ndarray) -> dict[str, np.ndarray]:
    """Thesis eq. 3.7-3.9: x, v, a of the open-loop benchmark in closed form."""
    r5 = math.sqrt(5.0)
    slow, fast = np.exp(t * (r5 - 5.0)), np.exp(-t * (r5 + 5.0))
    x = 2.5 - r5 * (r5 - 5.0) / 4.0 * fast - r5 * (r5 + 5.0) / 4.0 * slow
    v = r5 * (r5 - 5.0) * (r5 + 5.0) / 4.0 * (fast - slow)
    a = -r5 * (r5 - 5.0) * (r5 + 5.0) ** 2 / 4.0 * fast - r5 * (r5 - 5.0) ** 2 * (r5 + 5.0) / 4.0 * slow
    return {"x": x, "v": v, "a": a}


@dataclass
class ThesisRow:
    table: str
    controller: str
    quantity: str
    time: float
    simulink: float
    csharp: float
    real: float


def thesis_rows(path: Path = DATA) -> list[ThesisRow]:
    """The transcribed thesis tables 3.1-3.15."""
    return [ThesisRow(r["table"], r["controller"], r["quantity"], float(r["time"]),
                      float(r["simulink"]), float(r["csharp"]), float(r["real"]))
            for r in read_table(path, text=("table", "controller", "quantity"))]


def simulate_fmu_response(fmu: Path, controller: str, stop_time: float = 0.1,
                          interval: float = 0.01, tolerance: float = 1e-10) -> dict[str, np.ndarray]:
    """Co-simulate the MassSpringDamper FMU with fmpy for one controller."""
    from fmpy import simulate_fmu

    result = simulate_fmu(str(fmu), fmi_type="CoSimulation", stop_time=stop_time,
                          output_interval=interval, relative_tolerance=tolerance,
                          start_values={"controllerType": CONTROLLER_TYPE[controller]},
                          output=["x", "v", "a", "F"])
    return {name: result[name] for name in ("time", "x", "v", "a", "F")}


@dataclass
class Comparison:
    """One thesis row with this FMU's value and the exact value at the same time."""

    row: ThesisRow
    fmu: float
    exact: float


def compare(fmu: Path = FMU) -> list[Comparison]:
    """Every thesis row of tables 3.1-3.15 next to the FMU and the exact solution."""
    rows = thesis_rows()
    out = []
    for controller in GAINS:
        selected = [r for r in rows if r.controller == controller]
        response = simulate_fmu_response(fmu, controller)
        times = np.array(sorted({r.time for r in selected}))
        exact = exact_response(controller, times)
        for r in selected:
            i = int(np.argmin(np.abs(response["time"] - r.time)))
            if abs(response["time"][i] - r.time) > 1e-9:
                raise RuntimeError(f"FMU result has no sample at t = {r.time}")
            j = int(np.searchsorted(times, r.time))
            out.append(Comparison(r, float(response[r.quantity][i]), float(exact[r.quantity][j])))
    return out


def format_tables(comparisons: list[Comparison]) -> str:
    """Plain-text tables in the thesis' layout plus this FMU's columns."""
    lines = []
    tables = sorted({c.row.table for c in comparisons}, key=lambda t: int(t.split(".")[1]))
    for table in tables:
        group = [c for c in comparisons if c.row.table == table]
        first = group[0].row
        lines.append(f"Table {table}: {first.controller} - {QUANTITIES[first.quantity]}")
        lines.append(f"{'Time':>5} | {'Simulink':>10} | {'C#':>10} | {'Real':>10} | "
                     f"{'this FMU':>14} | {'|FMU-Real|':>10} | {'|FMU-exact|':>11}")
        for c in group:
            lines.append(f"{c.row.time:5.2f} | {c.row.simulink:10.6g} | {c.row.csharp:10.6g} | "
                         f"{c.row.real:10.6g} | {c.fmu:14.8f} | {abs(c.fmu - c.row.real):10.3g} | "
                         f"{abs(c.fmu - c.exact):11.2e}")
        lines.append("")
    return "\n".join(lines)


def worst_errors(comparisons: list[Comparison]) -> dict[str, float]:
    """max |FMU - exact| per controller."""
    return {ctrl: max(abs(c.fmu - c.exact) for c in comparisons if c.row.controller == ctrl)
            for ctrl in GAINS}


def plot(fmu: Path, path: Path) -> None:
    """x(t) of the four benchmark cases over 5 s: FMU (lines) and exact (dots)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    for ax, controller in zip(axes.flat, GAINS):
        response = simulate_fmu_response(fmu, controller, stop_time=5.0, interval=0.01)
        t = response["time"]
        dots = t[::25]
        ax.plot(t, response["x"], label="FMU (rumoca, fmpy co-simulation)")
        ax.plot(dots, exact_response(controller, dots)["x"], "o", ms=3, label="exact")
        ax.set_title("open loop, F = 50 N" if controller == "open" else f"{controller} control, x_d = 1 m")
        ax.set_ylabel("x [m]")
        ax.grid(True)
    for ax in axes[1]:
        ax.set_xlabel("time [s]")
    axes[0, 0].legend()
    fig.suptitle("Thesis §3.4 mass-spring-damper: fmus/MassSpringDamper.fmu vs exact solution")
    fig.tight_layout()
    from ..common.outputs import save_figure

    try:
        save_figure(fig, path, {"--fmu": fmu}, dpi=100)
    finally:
        plt.close(fig)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--fmu", type=input_path, default=FMU,
                        help=f"MassSpringDamper FMU (default: the shipped {shown(FMU)})")
    parser.add_argument("--plot", type=Path, help="also write x(t) of the four cases to this PNG")


def main(args: argparse.Namespace) -> int:
    from ..common.paths import existing_fmu
    from ..fmi.archive import FMUError, check_fmu

    fmu = existing_fmu(args.fmu)      # NoSuchFMU (exit 2)
    md = check_fmu(fmu)               # FMUError (exit 2) before fmpy loads anything
    names = {v.name for v in md.modelVariables}
    missing = sorted({"x", "v", "a", "F", "controllerType"} - names)
    if missing or md.coSimulation is None:
        raise FMUError(f"{args.fmu}: not the mass-spring-damper FMU (no co-simulation, or no "
                       f"{', '.join(missing)})")
    comparisons = compare(args.fmu)
    print(format_tables(comparisons))
    failures = 0
    for controller, error in worst_errors(comparisons).items():
        ok = error <= TOLERANCE[controller]
        failures += not ok
        print(f"worst |FMU - exact| {controller:>4}: {error:.2e}  (target <= {TOLERANCE[controller]:g}: "
              f"{'met' if ok else 'NOT met'})")
    if args.plot:
        plot(args.fmu, args.plot)
        print(f"wrote {args.plot}")
    return min(failures, 255)
