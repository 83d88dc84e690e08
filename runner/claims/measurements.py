"""The measurements behind the published numbers, each from the FMU given (cached per process).

Every function takes the vehicle FMU's path and returns what a claim needs; the heavy ones (the
thesis-table sweeps, the parity runs) run once per process whatever number of claims read them.
"""
from __future__ import annotations

import dataclasses
import functools
import math
from pathlib import Path

import numpy as np

from ..common.osutil import temporary_folder
from ..common.paths import REPO

SWEEPS = REPO / "sweeps"


# -- the thesis tables (sweeps/table_*.toml at their conditions, as sweeps/RESULTS.md) ----------
@functools.lru_cache(maxsize=4)
def tables(fmu: Path) -> dict:
    """{spec name: rows paired with the thesis}, and "table44": table44's rows."""
    from ..sweep import results

    run = results.run_tables(workers=2, fmu=None if _default(fmu) else str(fmu))
    return {name: (value if name == "table44" else value[1]) for name, value in run.items()}


def _default(fmu: Path) -> bool:
    from ..common.paths import KAXAN_FMU

    return Path(fmu).resolve() == KAXAN_FMU.resolve()


@functools.lru_cache(maxsize=8)
def variant(fmu: Path, spec_name: str, overrides: tuple) -> list[dict]:
    """The rows of ``sweeps/<spec_name>.toml`` with start values ``overrides`` ((name, value)
    pairs) on top of its own: what a table would be under other conditions."""
    from ..sweep.backends import make_backend
    from ..sweep.engine import run_sweep
    from ..sweep.report import pair_with_reference
    from ..sweep.spec import load_spec

    spec = load_spec(SWEEPS / f"{spec_name}.toml")
    spec = dataclasses.replace(spec, fmu=Path(fmu), start={**spec.start, **dict(overrides)})
    backend = make_backend(2)
    try:
        with temporary_folder("kaxan-claims-") as tmp:
            result = run_sweep(spec, Path(tmp) / spec_name, backend, progress=False)
    finally:
        backend.close()
    return pair_with_reference(spec, sorted(result.rows, key=lambda r: r["run_id"]))[0]


def rows(fmu: Path, table: str, where=None) -> list[dict]:
    got = [r for r in tables(fmu)[table] if where is None or where(r)]
    if not got:
        raise ValueError(f"{table}: no row matches")
    return got


def max_abs_diff(fmu, table, metric, where=None) -> float:
    """max |ours - thesis| of ``metric`` over the rows (both finite)."""
    return max(abs(r[metric] - r[metric + "@ref"]) for r in rows(fmu, table, where)
               if math.isfinite(r[metric]) and math.isfinite(r[metric + "@ref"]))


def max_rel_diff_percent(fmu, table, metric, where=None) -> float:
    """max |ours / thesis - 1| in % of ``metric`` over the rows."""
    return 100.0 * max(abs(r[metric] / r[metric + "@ref"] - 1.0) for r in rows(fmu, table, where)
                       if r[metric + "@ref"] != 0)


def early(fmu, table, metric, stat, where=None) -> float:
    """min or max of (thesis - ours): how much earlier ours is."""
    values = [r[metric + "@ref"] - r[metric] for r in rows(fmu, table, where)]
    return min(values) if stat == "min" else max(values)


def value_at(fmu, table, metric, key: str, at: float, where=None, thesis: bool = False) -> float:
    row = next(r for r in rows(fmu, table, where) if math.isclose(float(r[key]), at))
    return row[metric + "@ref" if thesis else metric]


def table44_mean(fmu, metric: str) -> float:
    diffs = [abs(r[f"{metric}_fmu"] - r[metric]) for r in tables(fmu)["table44"]]
    return sum(diffs) / len(diffs)


def table44_diff(fmu, controller: str, zd: float, metric: str) -> float:
    r = next(r for r in tables(fmu)["table44"] if r["controller"] == controller and r["Zd"] == zd)
    return r[f"{metric}_fmu"] - r[metric]


def table44_value(fmu, controller: str, zd: float, metric: str, thesis: bool = False) -> float:
    r = next(r for r in tables(fmu)["table44"] if r["controller"] == controller and r["Zd"] == zd)
    return r[metric] if thesis else r[f"{metric}_fmu"]


def antiwindup_off(r) -> bool:
    return not r["pid_antiwindup"]


# -- the model against the numpy reference and the thesis' MSD benchmark ------------------------
def parity(fmu, holds: bool) -> float:
    from ..thesis import agreement

    return agreement.worst_parity(str(fmu), holds)


def parity_volts(fmu) -> float:
    from ..thesis import agreement

    return agreement.worst_hold_voltage_error(str(fmu))


def energy_drift(fmu) -> float:
    from ..thesis import agreement

    return agreement.fmu_energy_drift(str(fmu))


@functools.lru_cache(maxsize=2)
def _msd(msd_fmu: Path) -> dict:
    from ..thesis import msd

    return msd.worst_errors(msd.compare(msd_fmu))


def msd_error(fmu, controllers: tuple) -> float:
    """max |MassSpringDamper.fmu - exact| over tables 3.1-3.15 of ``controllers``."""
    worst = _msd(Path(fmu).with_name("MassSpringDamper.fmu"))
    return max(worst[c] for c in controllers)


# -- the FMU's defaults (Data.Kaxan) ----------------------------------------------------------
@functools.lru_cache(maxsize=4)
def _defaults(fmu: Path) -> dict:
    from ..fmi.archive import read_model

    return {v.name: float(v.start) for v in read_model(fmu).modelVariables
            if v.causality == "parameter" and v.start is not None and v.type == "Real"}


def default(fmu, name: str) -> float:
    return _defaults(Path(fmu))[name]


# -- steady states the thesis describes but does not tabulate ----------------------------------
@functools.lru_cache(maxsize=8)
def full_ahead_pitch_deg(fmu: Path, zB: float | None = None) -> float:
    """Pitch after 60 s at full ahead (V1 = V2 = 5 V), depth hold at 5 m, heading hold on;
    ``zB`` another centre of buoyancy (BG = -zB)."""
    from ..fmi.session import FMUSession

    start = dict(depth_hold=True, heading_hold=True, depth_ref=5.0, heading_ref=0.0, z_start=5.0,
                 V1_cmd=5.0, V2_cmd=5.0, V3_cmd=0.0, V4_cmd=0.0)
    if zB is not None:
        start["zB"] = zB
    with FMUSession(fmu, tolerance=1e-6, required=None, start_values=start) as s:
        record = s.recorder(("theta",))
        Y = np.empty((6000, 1))
        record(Y, 0.01)
    return abs(math.degrees(float(Y[-1, 0])))


# -- the umbilical ------------------------------------------------------------------------------
def elastic_catenary(span: float, rise: float, length: float, w: float, EA: float):
    """Shape x(s), z(s) (z up) of an elastic cable of unstretched length ``length`` and weight in
    water ``w`` per metre, from (0, 0) to (span, rise) (Irvine, "Cable Structures", 1981,
    eq. 2.12-2.13); returns (shape, H, V0): the horizontal and vertical tension at s = 0."""
    from scipy.optimize import fsolve

    def shape(H, V0, s):
        x = H * s / EA + H / w * (np.arcsinh((V0 + w * s) / H) - np.arcsinh(V0 / H))
        z = (V0 * s + w * s ** 2 / 2) / EA + H / w * (np.sqrt(1 + ((V0 + w * s) / H) ** 2)
                                                      - np.sqrt(1 + (V0 / H) ** 2))
        return x, z

    H, V0 = fsolve(lambda v: np.subtract(shape(v[0], v[1], length), (span, rise)),
                   [w * length, -w * length / 2])
    return (lambda s: shape(H, V0, s)), H, V0


@functools.lru_cache(maxsize=2)
def hanging_tether(tether_fmu: Path) -> dict:
    """Tether.fmu with both ends held (surface end at the origin, the other 20 m away and 10 m
    down), 30 m paid out, no current, 400 s to settle; beside the analytic catenary: the
    nodes' largest distance from it [m], the end tensions' relative errors against the
    catenary's tension at the end segments' middles, and the end force against (H, V0 + wL)."""
    from ..fmi.session import FMUSession

    n, span, rise, length = 10, 20.0, -10.0, 30.0
    start = {"top_x0": 0.0, "top_x": 0.0, "rov_x0": span, "rov_x": span, "rov_z0": -rise,
             "rov_z": -rise, "paid_out": length}
    with FMUSession(tether_fmu, step_size=0.05, start_values=start, required=None) as fmu:
        p = {v.name: v.start for v in fmu.model_description.modelVariables}
        for _ in range(8000):
            fmu.step()
        nodes = np.array([[fmu.get(f"node_x[{i}]"), fmu.get(f"node_z[{i}]")] for i in range(1, n)])
        T_top, T_rov = fmu.get("tension_top"), fmu.get("tension_rov")
        force = np.array([fmu.get("force_x"), fmu.get("force_z")])
    d, mu, rho, g, EA = (float(p[k]) for k in ("diameter", "mass_per_length", "rho", "g", "EA"))
    w = (mu - rho * math.pi * d ** 2 / 4) * g                    # weight in water per metre
    shape, H, V0 = elastic_catenary(span, rise, length, w, EA)
    s = np.arange(1, n) * length / n                             # node i sits at s = i L0
    x, z = shape(s)
    tension = lambda s_: math.hypot(H, V0 + w * s_)
    segment = length / n
    return {"node_error": float(np.hypot(nodes[:, 0] - x, -nodes[:, 1] - z).max()),
            "tension_top_rel": abs(T_top / tension(segment / 2) - 1.0),
            "tension_rov_rel": abs(T_rov / tension(length - segment / 2) - 1.0),
            "force": force, "force_expected": np.array([-H, V0 + w * length]), "H": H}


def tether(fmu, key: str) -> float:
    return hanging_tether(Path(fmu).with_name("Tether.fmu"))[key]


# -- the thrusters against the datasheet ------------------------------------------------------
@functools.lru_cache(maxsize=2)
def datasheet_fit_l2(fmu: Path) -> float:
    """sqrt(sum (F_fmu(V_i) - F_i)^2) over the Tecnadyne 520 forward datasheet (thesis Table 3.16),
    thruster 1 at the datasheet's 0.75 V dead band, static (thruster_T = 0): thesis §3.5.1's fit
    error of its degree-5 polynomial (eq. 3.13)."""
    from ..fmi.session import FMUSession
    from ..thesis.tables import read_table

    table = read_table(Path(__file__).resolve().parent.parent / "thesis" / "data"
                       / "tecnadyne520_forward_table_3_16.csv")
    start = {"thruster_T": 0.0, **{f"thruster{i}_deadband": 0.75 for i in range(1, 5)}}
    err = []
    with FMUSession(fmu, step_size=1e-3, start_values=start, required=None) as s:
        set_v, read_f = s.setter(("V1_cmd",)), s.reader(("F1",))
        for row in table:
            set_v([float(row["V"])])
            s.step()
            err.append(read_f()[0] - float(row["N"]))
    return math.sqrt(sum(e * e for e in err))


# -- the thesis' own solutions of the MSD benchmark ------------------------------------------
@functools.lru_cache(maxsize=1)
def _msd_rows():
    from ..thesis import msd

    rows = msd.thesis_rows()
    return [(r, float(msd.exact_response(r.controller, np.array([r.time]))[r.quantity][0])) for r in rows]


def msd_thesis_off(table: str, column: str) -> float:
    """max |thesis ``column`` (csharp, simulink) - exact| in one of tables 3.1-3.15."""
    return max(abs(getattr(r, column) - exact) for r, exact in _msd_rows() if r.table == table)


# -- dense recording (sweeps/README.md) --------------------------------------------------------
@functools.lru_cache(maxsize=2)
def recording(fmu: Path) -> dict:
    """25 s of test mode at 10 ms samples: model evaluations per sample of the stepped and the
    dense recorder (z, psi: states; with V4, an output that needs the model settled), and z's
    largest difference of each from the FMU stepped at every sample at tolerance 1e-10."""
    from ..bench.fmu import _recorder_rate

    n, h = 2500, 0.01
    _, stepped, stepped_evaluations = _recorder_rate(Path(fmu), n, h)
    _, dense, dense_evaluations = _recorder_rate(Path(fmu), n, h, dense=True)
    _, _, dense_settled = _recorder_rate(Path(fmu), n, h, dense=True, names=("z", "psi", "V4"))
    _, tight, _ = _recorder_rate(Path(fmu), n, h, tolerance=1e-10)
    return {"stepped_evaluations": stepped_evaluations, "dense_evaluations": dense_evaluations,
            "dense_settled_evaluations": dense_settled,
            "dense_vs_tight_dz": float(np.abs(dense[:, 0] - tight[:, 0]).max()),
            "stepped_vs_tight_dz": float(np.abs(stepped[:, 0] - tight[:, 0]).max())}


# -- the tethered system in libcosim and in our master (README, kaxan validate --system) --------
@functools.lru_cache(maxsize=1)
def libcosim_vs_master(fmu: Path) -> dict:
    """systems/kaxan-tether.xml, full ahead (V1 = V2 = 4 V) for 30 s, in libcosim and in the fmpy
    master (Jacobi): the worst difference as a fraction of its allowance, the tension at the ROV's
    difference [N] and the vehicle's x difference [m]."""
    from ..crosscheck.validate_system import validate_system

    report = validate_system(REPO / "systems" / "kaxan-tether.xml", 3000, {"V1_cmd": 4.0, "V2_cmd": 4.0})
    if report.problems:
        raise RuntimeError("; ".join(report.problems))
    worst = {label: (diff, allowed) for label, diff, allowed, *_ in report.worst}
    label = max(worst, key=lambda k: worst[k][0] / worst[k][1])
    return {"worst_fraction": worst[label][0] / worst[label][1], "worst_label": label,
            "worst_diff": worst[label][0], "tension_rov": worst["tether.tension_rov"][0],
            "vehicle_x": worst["vehicle.x"][0]}


# -- the tethered system against its converged trajectory (README, kaxan bench system_*) --------
@functools.lru_cache(maxsize=1)
def tethered_system(fmu: Path) -> dict:
    """systems/kaxan-tether.xml's full-ahead manoeuvre: kaxan bench system_trajectory's figures
    (30 s; positions in mm, tensions in N), and the tether's model evaluations per 10 ms step
    over the first 10 s under Gauss-Seidel with its inputs ramped and held."""
    from ..bench import system as system_bench
    from ..bench.fmu import _evaluation_counts
    from ..fmi.system import CoSimulation, load_system

    figures = {k: v for k, (v, _) in system_bench.system_trajectory(30.0).items()}
    for key in list(figures):
        if key.endswith("_position_m"):
            figures[key[:-2] + "_mm"] = 1e3 * figures[key]
    for name, interpolate in (("ramped", True), ("held", False)):
        with CoSimulation(load_system(system_bench.SYSTEM), coupling="gauss-seidel",
                          start_values=system_bench.MANOEUVRE, interpolate_inputs=interpolate) as sim:
            tether = sim.sessions["tether"]
            before = _evaluation_counts(tether)[1]
            for _ in range(1000):
                sim.step()
            figures[f"{name}_evaluations"] = (_evaluation_counts(tether)[1] - before) / 1000
    return figures


# -- the thesis' PIDs as a controller FMU against the built-in holds (fmus/KaxanAutopilot.md) ----
@functools.lru_cache(maxsize=2)
def autopilot_test_mode(fmu: Path) -> dict:
    """Thesis test mode (25 s, 10 ms) flown by the built-in holds and by KaxanAutopilot.fmu: the
    largest differences of z [m] and psi [deg], and the 5 m step's overshoot [%] of each."""
    from ..common import metrics
    from ..fmi.archive import read_model
    from ..fmi.controller import ControlledSession, load_controller
    from ..fmi.session import FMUSession

    names = ("V1_cmd", "V2_cmd", "V3_cmd", "V4_cmd", "depth_ref", "heading_ref", "depth_hold", "heading_hold")

    def fly(session):
        setter, read = session.setter(names), session.reader(("z", "psi"))
        rows = []
        for _ in range(2500):
            setter([2.5, 2.5, 0.0, 0.0, 5.0, 0.0, True, True])
            session.step(0.01)
            rows.append(read())
        return np.array(rows)

    autopilot = Path(fmu).with_name("KaxanAutopilot.fmu")
    with FMUSession(fmu, step_size=0.01, required=None) as alone:
        builtin = fly(alone)
    with ControlledSession(FMUSession(fmu, step_size=0.01, required=None),
                           load_controller(autopilot, read_model(fmu)), step_size=0.01) as controlled:
        flown = fly(controlled)
    t = 0.01 * np.arange(1, 2501)
    return {"dz": float(np.abs(flown[:, 0] - builtin[:, 0]).max()),
            "dpsi": math.degrees(float(np.abs(flown[:, 1] - builtin[:, 1]).max())),
            "overshoot": metrics.overshoot(t, flown[:, 0], 5.0, 0.0),
            "builtin_overshoot": metrics.overshoot(t, builtin[:, 0], 5.0, 0.0)}


@functools.lru_cache(maxsize=2)
def autopilot_table44(fmu: Path) -> list[dict]:
    """Table 4.4 at its 1 ms step flown by KaxanAutopilot.fmu: the rows of table44.run_table."""
    from ..sweep import table44

    return table44.run_table(fmu, workers=2, controller=Path(fmu).with_name("KaxanAutopilot.fmu"))


def autopilot_vs_builtin(fmu, metric: str, stat: str = "mean") -> float:
    """mean or max |autopilot - built-in| of ``metric`` over Table 4.4's rows (1 ms)."""
    flown = autopilot_table44(Path(fmu))
    builtin = tables(fmu)["table44"]
    diffs = [abs(a[f"{metric}_fmu"] - b[f"{metric}_fmu"]) for a, b in zip(flown, builtin)]
    return max(diffs) if stat == "max" else sum(diffs) / len(diffs)


def autopilot_row(fmu, controller: str, zd: float, metric: str) -> float:
    r = next(r for r in autopilot_table44(Path(fmu)) if r["controller"] == controller and r["Zd"] == zd)
    return r[f"{metric}_fmu"]
