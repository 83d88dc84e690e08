"""`kaxan calibrate`: fit the KAXAN's yaw and heave coefficients to thesis tables 4.1-5.3.

The thesis does not publish the hydrodynamic coefficients of its C# plant; its controller tables
are what is left of them.  This command fits the coefficients those tables depend on, with
``scipy.optimize.least_squares``, by running the table sweeps themselves
(``sweeps/table_4_*.toml``, ``sweeps/table_5_*.toml``: the test conditions of
``sweeps/RESULTS.md``) on ``fmus/KaxanROV.fmu`` with the parameters as start values::

    kaxan calibrate                    # both fits, report on stdout (about 2 min on one core)
    kaxan calibrate --fit heading      # one fit only
    kaxan calibrate --max-evaluations 1   # one evaluation per fit: the path, in seconds
    kaxan calibrate --write            # also write the fitted values into Data/Kaxan.mo

Two independent fits (the tables of one hardly depend on the parameters of the other):

* ``heading``: I_z (with N_rdot held, see :data:`FIXED`) and N_r to Tables 5.1-5.3
  (undershoot, overshoot, "no error" time).  Roll and pitch enter the heading runs only
  through their coupling into psi (eq. 2.18 and J2 of eq. 2.9): ringing spoils the
  +-0.005 deg "no error" band, so the tables bound their damping from below but do not pin it
  (a fit of K_p runs to its bound); K_p and M_q are set to critical damping instead
  (:data:`DAMPING_RATIO`, :func:`critical_damping`) and held in both fits.
* ``depth``: Z_wdot, Z_w, Z_ww to Tables 4.1-4.4 (rise time, settling time, overshoot), with
  the heading result held (the depth runs keep the heading hold on).

Each residual is (model - thesis) / sigma, sigma the acceptance tolerance of that metric
(:data:`SIGMA`), so a residual of 1 is "at the tolerance".  A few thesis entries are left out
of the fits (:data:`EXCLUDED`, each with its reason) and settling times whose band-crossing
topology differs from the thesis' are replaced by the distance to the band edge (see
:func:`_settling_residual`): a settling time jumps by seconds when an extreme of the response
crosses the band edge, which a least-squares fit cannot follow.

Uncertainties: cov = s^2 (J^T J)^-1 with the Jacobian J of the weighted residuals at the
optimum and s^2 = sum(r^2) / (n - p): the scatter of the misfit, not measurement noise (the
thesis values are deterministic simulation outputs), so they say how well the tables pin each
parameter, given this model structure.  The correlation matrix shows which parameters trade.

Runs use a 10 ms communication step (``--step``): the FMU integrates with its own error-
controlled solver (tolerance 1e-6) inside each step and the metrics interpolate crossing
times; the stationary error averages the last 0.1 s whatever the step.  Exit status: 0 done,
1 a table run failed, 2 bad options or files, 130 / 143 Ctrl-C / SIGTERM.
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import re
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..common.cliargs import input_path, integer, number
from ..common.errors import InputError, ModelError
from ..common.paths import CHECKOUT, GET_CHECKOUT, KAXAN_FMU, SWEEPS, shown

SPEC_DIR = SWEEPS              # the shipped table specs, wherever installed
#: the parameter record --write edits: in the checkout's sources (None for an installed wheel)
DATA_RECORD = CHECKOUT / "modelica" / "KaxanROV" / "Data" / "Kaxan.mo" if CHECKOUT else None
STEP = 0.01          # [s] communication step of the fit runs (the specs: 0.001)

# Acceptance tolerances of issue 10, used as the residual scale: heading undershoot 5 % of the
# thesis value, heading overshoot 0.05 points, "no error" time 0.2 s; depth rise / settling /
# overshoot at the mean misfit the heave calibration had reached on Table 4.4 (0.11 s, 0.24 s,
# 0.34 points) -- a depth residual of 1 is "as good as that".
SIGMA = {
    "heading": {"undershoot": ("relative", 0.05), "overshoot": ("absolute", 0.05),
                "no_error_time": ("absolute", 0.2)},
    "depth": {"rise_time": ("absolute", 0.11), "settling_time": ("absolute", 0.24),
              "overshoot": ("absolute", 0.34)},
}
BAND = 5.0           # [%] the +-5 % settling band of ch. 4
# The rebound hinge of Table 4.1 (see _settling_residual): margin and scale in % of Z_d
REBOUND_MARGIN, REBOUND_SIGMA = 0.002, 0.002


@dataclass(frozen=True)
class Parameter:
    name: str           # FMU parameter = Data.Kaxan field (see RECORD_FIELD)
    start: float        # starting point of the fit (reproducible: no randomness anywhere)
    bounds: tuple[float, float]
    unit: str


@dataclass(frozen=True)
class Table:
    key: str            # sweeps/table_<key>.toml
    label: str          # thesis table number
    swept: str          # the swept column (for the report)
    vary: dict | None = None      # [vary] replacements (Table 4.3: the thesis' plain integral)


@dataclass(frozen=True)
class Fit:
    name: str
    parameters: tuple[Parameter, ...]
    tables: tuple[Table, ...]
    metrics: tuple[str, ...]


# Starting points: heading from a second-order yaw loop matched by hand to Table 5.1 (the ratio
# undershoot/stationary error gives the damping ratio at two K_p, UsersGuide.Calibration), roll
# and pitch damping near critical; heave at the previous calibration to Table 4.4.
FITS = {
    "heading": Fit("heading", (
        Parameter("Iz", 3.5, (0.5, 30.0), "kg.m2"),
        Parameter("N_r", -30.0, (-300.0, -0.1), "N.m.s/rad"),
    ), (
        Table("5_1", "5.1", "heading_Kp"),
        Table("5_2", "5.2", "heading_Ki"),
        Table("5_3", "5.3", "heading_Kd"),
    ), ("undershoot", "overshoot", "no_error_time")),
    "depth": Fit("depth", (
        Parameter("Z_wdot", -79.6, (-300.0, -30.0), "kg"),
        Parameter("Z_w", -86.1, (-300.0, -1.0), "N.s/m"),
        Parameter("Z_ww", -10.0, (-500.0, -10.0), "N.s2/m2"),
    ), (
        Table("4_1", "4.1", "depth_Kp"),
        Table("4_2", "4.2", "depth_Kd"),
        Table("4_3", "4.3", "depth_Ki", vary={"depth_Ki": [0, 0.1, 0.2, 0.5, 1, 5],
                                              "pid_antiwindup": [False]}),
        Table("4_4_old", "4.4 old", "depth_ref"),
        Table("4_4_new", "4.4 new", "depth_ref"),
    ), ("rise_time", "settling_time", "overshoot")),
}

# Not fitted, but set with the fit (Data.Kaxan): N_rdot only adds to I_z in yaw, so the two
# cannot be told apart; it takes the potential-flow ellipsoid value, the lower bound of
# UsersGuide.ParameterEstimation §3 (with the strip-theory -9.9 kg.m2 no I_z >= 0 fits).
FIXED = {"heading": {"N_rdot": -2.0}, "depth": {}}

# Roll and pitch damping: the heading tables see them only as a lower bound (ringing spoils the
# +-0.005 deg band; a fit of K_p runs to its bound, 1-sigma larger than the value), so they are
# set to critical damping of the linearised roll and pitch oscillators (damping ratio 1, the
# thesis' "very stable" KAXAN, no ringing): K_p = -2 zeta sqrt((Ix - K_pdot) W BG_z), likewise M_q.
DAMPING_RATIO = 1.0

# Thesis entries left out of the fits: (table key, swept value, metric) -> reason.
EXCLUDED = {
    **{("4_2", kd, m): "pitch-induced sinking at V1 = V2 = 2.5 V leaves the PD (K_i = 0) a "
                       "~0.1 % steady offset that the thesis' response does not have"
       for kd in (70.0, 80.0, 100.0) for m in ("rise_time", "overshoot")},
}

# Table 4.1 for K_p >= 20: the thesis' settling time says on which side of the -5 % band edge
# the swing back after the overshoot ends (Fig. 4.1b: 11.0-11.4 s = it leaves the band and
# comes back, 9.59 s = it stays in).  True = it leaves the band.
REBOUND_LEAVES_BAND = {kp: kp <= 60.0 for kp in (20.0, 30.0, 40.0, 50.0, 60.0, 65.0, 70.0,
                                                 80.0, 90.0, 100.0, 150.0, 200.0)}

# Data.Kaxan field of each fitted or fixed FMU parameter (the names agree)
RECORD_FIELD = {"Iz": "Iz", "N_rdot": "N_rdot", "N_r": "N_r", "K_p": "K_p", "M_q": "M_q",
                "Z_wdot": "Z_wdot", "Z_w": "Z_w", "Z_ww": "Z_ww"}


# ----------------------------------------------------------------------------- running tables
class TableRuns:
    """One table spec turned into a sweep job once; :meth:`rows` runs it with given parameters."""

    def __init__(self, table: Table, fmu: Path, step: float, parameters: dict, fixed: dict):
        from ..thesis.tables import read_table
        from .spec import expand, parse_spec
        from .worker import make_job
        from ..common.osutil import read_toml
        from .spec import SpecError

        self.table = table
        path = SPEC_DIR / f"table_{table.key}.toml"
        raw = read_toml(path, SpecError, missing="table spec not found")
        raw["fmu"] = str(fmu)
        raw["step"] = step
        if table.vary is not None:
            raw["vary"] = dict(table.vary)
        for m in raw.get("metric", []):
            if m["name"] == "stationary_error":    # the thesis' last 100 samples at 1 kHz = 0.1 s
                m["options"] = {**m.get("options", {}), "n": max(1, round(0.1 / step))}
        if table.key == "4_1":
            raw["metric"].append({"name": "rebound", "signal": "z", "setpoint": "depth_ref"})
        # the fitted names must be in [start] for the job to know them (checked against the
        # FMU's min/max like any start value: the fit's starting points); values set per run
        raw["start"] = {**raw["start"], **parameters, **fixed}
        self.spec = parse_spec(raw, path)
        self.job = make_job(self.spec)
        self.runs = expand(self.spec)
        ref = self.spec.reference
        rows = read_table(ref["file"]) if ref else []
        self.thesis = [self._match(run, rows) for run in self.runs]

    def _match(self, run: dict, rows: list[dict]) -> dict:
        from .report import _key_match

        keys = [k for k in rows[0] if k in run or k in self.spec.start] if rows else []
        for r in rows:
            if all(_key_match(r[k], run.get(k, self.spec.start.get(k))) for k in keys):
                return r
        raise ValueError(f"{self.spec.path}: no thesis row for run {run}")

    def close(self) -> None:
        from .worker import release_job

        release_job(self.job)


class Evaluator:
    """Runs the tables of a fit for a parameter vector through a sweep backend (in this process
    with ``workers = 0``); counts simulations."""

    def __init__(self, fit: Fit, fmu: Path, step: float, workers: int, fixed: dict):
        from .backends import make_backend

        starts = {p.name: p.start for p in fit.parameters}
        self.fit = fit
        self.tables = [TableRuns(t, fmu, step, starts, fixed) for t in fit.tables]
        self.backend = make_backend(workers)
        self.workers = max(1, workers)
        self.simulations = 0

    def rows(self, params: dict) -> list[list[dict]]:
        """The result rows of every table (in run order) with ``params`` as start values."""
        from .worker import run_batch

        futures = []
        for tr in self.tables:
            job = dataclasses.replace(tr.job, start={**tr.job.start, **params})
            handle = self.backend.share(job)
            n = len(tr.runs)
            chunk = max(1, math.ceil(n / self.workers))
            futures.append([self.backend.submit(run_batch, handle, tr.runs[i:i + chunk])
                            for i in range(0, n, chunk)])
        out = []
        for tr, futs in zip(self.tables, futures):
            rows = [r for f in futs for r in f.result()]
            bad = [r for r in rows if r["status"] != "ok"]
            if bad:
                raise ModelError(f"table {tr.table.label}: run failed: {bad[0]['error']}")
            out.append(rows)
            self.simulations += len(rows)
        return out

    def close(self) -> None:
        for tr in self.tables:
            tr.close()
        self.backend.close()


# ----------------------------------------------------------------------------- residuals
@dataclass
class Residual:
    table: str
    swept: float
    metric: str
    thesis: float
    model: float
    value: float         # weighted residual (0 when not used)
    used: bool
    note: str = ""


def _sigma(kind: str, metric: str, thesis: float) -> float:
    how, s = SIGMA[kind][metric]
    return s * abs(thesis) if how == "relative" else s


def residuals(fit: Fit, tables: list[TableRuns], rows: list[list[dict]]) -> list[Residual]:
    """Every thesis entry of the fit's tables beside the model value, weighted."""
    out = []
    for tr, table_rows in zip(tables, rows):
        key = tr.table.key
        for run, row, thesis in zip(tr.runs, table_rows, tr.thesis):
            swept = float(run[tr.table.swept])
            for metric in fit.metrics:
                want = thesis.get(metric, math.nan)
                if not isinstance(want, float) or math.isnan(want):
                    continue                        # not given by the thesis (blank cell)
                got = row[metric]
                reason = EXCLUDED.get((key, swept, metric))
                if reason:
                    out.append(Residual(tr.table.label, swept, metric, want, got, 0.0, False, reason))
                    continue
                if metric == "settling_time" and fit.name == "depth":
                    value, note = _settling_residual(key, swept, row, thesis)
                else:
                    if math.isnan(got):             # never reached: the record length
                        got_r = float(tr.spec.settings["stop_time"])
                    else:
                        got_r = got
                    value, note = (got_r - want) / _sigma(fit.name, metric, want), ""
                out.append(Residual(tr.table.label, swept, metric, want, got, value, True, note))
    return out


def _settling_residual(key: str, swept: float, row: dict, thesis: dict) -> tuple[float, str]:
    """(weighted residual, note) of a depth settling time.

    The settling time is the last exit from the +-5 % band, so it jumps when an extreme of the
    response crosses the band edge: the peak (overshoot 5 %) or, in Table 4.1, the swing back
    after it (:func:`kaxan.runner.common.metrics.rebound`, -5 %).  Where the thesis value
    shows the extreme on the other side of the edge than ours, the residual is the distance of
    our extreme from the edge (plus a small margin) instead, so the fit moves it across.
    """
    sigma = SIGMA["depth"]["settling_time"][1]
    if key == "4_1" and swept in REBOUND_LEAVES_BAND:
        leaves = REBOUND_LEAVES_BAND[swept]
        rb = row["rebound"]
        if leaves and not rb < -BAND - REBOUND_MARGIN:
            return (rb + BAND + REBOUND_MARGIN) / REBOUND_SIGMA, f"rebound {rb:.4f} % must pass -5 %"
        if not leaves and not rb > -BAND + REBOUND_MARGIN:
            return (-BAND + REBOUND_MARGIN - rb) / REBOUND_SIGMA, f"rebound {rb:.4f} % must stay above -5 %"
    if (row["overshoot"] > BAND) != (thesis["overshoot"] > BAND):
        os_sigma = SIGMA["depth"]["overshoot"][1]
        return (row["overshoot"] - BAND) / os_sigma, "overshoot on the other side of 5 %"
    return (row["settling_time"] - thesis["settling_time"]) / sigma, ""


# ----------------------------------------------------------------------------- fitting
@dataclass
class FitResult:
    fit: Fit
    names: list[str]
    x0: np.ndarray
    x: np.ndarray
    stderr: np.ndarray
    correlation: np.ndarray
    cost0: float
    cost: float
    n: int
    nfev: int
    simulations: int
    seconds: float
    residuals: list[Residual]
    status: str
    fixed: dict

    @property
    def values(self) -> dict[str, float]:
        """The fitted values as written to Data.Kaxan (4 significant digits)."""
        return {n: _sig(float(x)) for n, x in zip(self.names, self.x)}


def fmu_defaults(fmu: Path) -> dict[str, float]:
    """Start values of the FMU's Real parameters (the archive checked first: FMUError); an
    FMU without the parameters the fits and the roll/pitch damping need is a SpecError."""
    from ..fmi.archive import check_fmu
    from .spec import SpecError

    md = check_fmu(fmu)
    values = {v.name: float(v.start) for v in md.modelVariables
              if v.causality == "parameter" and v.type == "Real" and v.start is not None}
    needed = {p.name for fit in FITS.values() for p in fit.parameters} | {
        "m", "g", "zG", "zB", "Ix", "Iy", "K_pdot", "M_qdot", *FIXED["heading"]}
    missing = sorted(needed - set(values))
    if missing:
        raise SpecError(f"{fmu}: not a KaxanROV FMU: no Real parameter {', '.join(missing)}")
    return values


def critical_damping(p: dict[str, float], zeta: float = DAMPING_RATIO) -> dict[str, float]:
    """K_p, M_q for damping ratio ``zeta`` of the linearised roll and pitch oscillators
    (eq. 2.18 at rest: (I - K_pdot) phi'' - K_p phi' + W BG_z phi = 0), parameters ``p`` by
    FMU name.  BG_z = z_G - z_B (B above G: z_B < z_G)."""
    weight_bg = p["m"] * p["g"] * (p["zG"] - p["zB"])
    if not weight_bg > 0:
        raise ValueError(f"z_B = {p['zB']} is not above z_G = {p['zG']}: roll and pitch have no "
                         "restoring moment, no critical damping")
    return {"K_p": -2.0 * zeta * math.sqrt((p["Ix"] - p["K_pdot"]) * weight_bg),
            "M_q": -2.0 * zeta * math.sqrt((p["Iy"] - p["M_qdot"]) * weight_bg)}


def run_fit(fit: Fit, fmu: Path, fixed: dict[str, float], *, step: float = STEP,
            workers: int = 0, max_nfev: int = 60, progress=None) -> FitResult:
    """Fit ``fit``'s parameters with ``fixed`` (other FMU parameters) held; see the module doc."""
    from scipy.optimize import least_squares

    names = [p.name for p in fit.parameters]
    x0 = np.array([p.start for p in fit.parameters])
    lo = np.array([p.bounds[0] for p in fit.parameters])
    hi = np.array([p.bounds[1] for p in fit.parameters])
    ev = Evaluator(fit, fmu, step, workers, fixed)
    t0 = time.perf_counter()
    cache: dict[tuple, list[Residual]] = {}

    def evaluate(x) -> list[Residual]:
        key = tuple(float(v) for v in x)
        if key not in cache:
            params = {**fixed, **dict(zip(names, key))}
            cache[key] = residuals(fit, ev.tables, ev.rows(params))
            if progress:
                used = [r.value for r in cache[key] if r.used]
                progress(f"  {fit.name}: " + " ".join(f"{n}={v:.5g}" for n, v in zip(names, key))
                         + f"  sum r^2 = {sum(v * v for v in used):.4g}")
        return cache[key]

    def fun(x):
        return np.array([r.value for r in evaluate(x) if r.used])

    try:
        r0 = fun(x0)
        sol = least_squares(fun, x0, bounds=(lo, hi), x_scale=np.abs(x0), diff_step=1e-3,
                            max_nfev=max_nfev, method="trf")
        final = evaluate(sol.x)
    finally:
        seconds = time.perf_counter() - t0
        ev.close()
    r = np.array([q.value for q in final if q.used])
    n, p = r.size, len(names)
    s2 = float(r @ r) / max(1, n - p)
    J = sol.jac
    cov = s2 * np.linalg.pinv(J.T @ J)
    stderr = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(stderr, stderr)
    return FitResult(fit, names, x0, sol.x, stderr, corr, float(r0 @ r0), float(r @ r), n,
                     int(sol.nfev), ev.simulations, seconds, final, sol.message, dict(fixed))


# ----------------------------------------------------------------------------- report
def _sig(value: float, digits: int = 4) -> float:
    """``value`` rounded to ``digits`` significant digits (the defaults written to Data.Kaxan)."""
    if value == 0 or not math.isfinite(value):
        return value
    return round(value, digits - 1 - int(math.floor(math.log10(abs(value)))))


def format_fit(res: FitResult) -> str:
    lines = [f"fit '{res.fit.name}': {len(res.names)} parameters, {res.n} residuals "
             f"(tables {', '.join(t.label for t in res.fit.tables)}), {res.nfev} evaluations, "
             f"{res.simulations} simulations in {res.seconds:.0f} s; {res.status}",
             f"sum of squared weighted residuals: {res.cost0:.4g} at the start -> {res.cost:.4g}",
             "", f"{'parameter':<10}{'start':>11}{'fitted':>11}{'1-sigma':>10}  unit"]
    for p, x0, x, se in zip(res.fit.parameters, res.x0, res.x, res.stderr):
        lines.append(f"{p.name:<10}{x0:>11.4g}{_sig(x):>11.4g}{se:>10.2g}  {p.unit}"
                     + ("  (at a bound)" if np.isclose(x, p.bounds).any() else ""))
    for name, value in res.fixed.items():
        lines.append(f"{name:<10}{'':>11}{value:>11.4g}{'held':>10}")
    lines += ["", "correlation:", " " * 10 + "".join(f"{n:>9}" for n in res.names)]
    for n, row in zip(res.names, res.correlation):
        lines.append(f"{n:<10}" + "".join(f"{c:>9.3f}" for c in row))
    lines += ["", f"{'table':<8}{'swept':>7} {'metric':<14}{'thesis':>10}{'model':>10}"
                  f"{'resid.':>8}  note"]
    for q in res.residuals:
        val = f"{q.value:>+8.2f}" if q.used else f"{'-':>8}"
        lines.append(f"{q.table:<8}{q.swept:>7g} {q.metric:<14}{q.thesis:>10.4g}{q.model:>10.4g}"
                     f"{val}  {q.note}")
    return "\n".join(lines)


def write_record(values: dict[str, float], path: Path = DATA_RECORD) -> list[str]:
    """Set the defaults of the calibrated fields in Data/Kaxan.mo; returns 'old -> new' lines.
    Only the number after ``name =`` changes; the descriptions (sources) stay."""
    text = path.read_text(encoding="utf-8")
    changes = []
    for name, value in values.items():
        field = RECORD_FIELD[name]
        pattern = re.compile(rf"(parameter\s+[\w.]+\s+{re.escape(field)}\s*=\s*)([-+0-9.eE]+)")
        m = pattern.search(text)
        if m is None:
            raise ValueError(f"{path}: no field {field} with a numeric default")
        literal = f"{value:g}"
        if not any(c in literal for c in ".en"):
            literal += ".0"                      # a Real literal, as the record writes them
        changes.append(f"{field}: {m.group(2)} -> {literal}")
        text = text[:m.start(2)] + literal + text[m.end(2):]
    path.write_text(text, encoding="utf-8")
    return changes


# ----------------------------------------------------------------------------- checks
def checks(fmu: Path, values: dict[str, float]) -> list[str]:
    """Two numbers the thesis describes but does not tabulate, with ``values`` as start values:
    the heading in test mode (§3.6.5; "a very stable ROV", §2.2) and the steady pitch at full
    ahead with depth hold on (what z_B sets)."""
    from ..fmi.session import FMUSession

    lines = []
    test_mode = dict(depth_hold=True, heading_hold=True, depth_ref=5.0, heading_ref=0.0,
                     V1_cmd=2.5, V2_cmd=2.5, V3_cmd=0.0, V4_cmd=0.0)
    full_ahead = dict(depth_hold=True, heading_hold=True, depth_ref=5.0, heading_ref=0.0,
                      z_start=5.0, V1_cmd=5.0, V2_cmd=5.0, V3_cmd=0.0, V4_cmd=0.0)
    with FMUSession(fmu, tolerance=1e-6, required=None, start_values={**values, **test_mode}) as s:
        record = s.recorder(("psi", "theta", "u", "z", "V4"))
        h, n = 0.01, 2500
        Y = np.empty((n, 5))
        record(Y, h)
        t = h * np.arange(1, n + 1)
        psi = np.degrees(Y[:, 0])
        lines.append(f"test mode (Z_d = 5 m, V1 = V2 = 2.5 V, holds on, 25 s): max |psi| after 5 s "
                     f"{np.abs(psi[t >= 5.0]).max():.4f} deg (after 1 s {np.abs(psi[t >= 1.0]).max():.4f}, "
                     f"overall {np.abs(psi).max():.4f}); pitch at 25 s {math.degrees(Y[-1, 1]):.2f} deg")
        s.reset({**values, **full_ahead})
        n = 6000
        Y = np.empty((n, 5))
        record(Y, h)
        lines.append(f"full ahead (V1 = V2 = 5 V, depth hold at 5 m, 60 s): pitch "
                     f"{math.degrees(Y[-1, 1]):.2f} deg (nose {'down' if Y[-1, 1] < 0 else 'up'}), "
                     f"u {Y[-1, 2]:.3f} m/s, z {Y[-1, 3]:.3f} m, V4 {Y[-1, 4]:.2f} V; "
                     f"pitch change over the last 10 s {math.degrees(np.ptp(Y[-1000:, 1])):.1e} deg")
    return lines


# ----------------------------------------------------------------------------- command line
def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--fit", choices=("all", *FITS), default="all",
                        help="which fit to run (default: all)")
    parser.add_argument("--fmu", type=input_path, default=None,
                        help=f"KaxanROV FMU (default: the shipped {shown(KAXAN_FMU)})")
    parser.add_argument("--step", type=number(above=0, at_most=0.1), default=STEP,
                        help=f"communication step of the runs [s] (default {STEP})")
    parser.add_argument("--workers", type=integer(at_least=0, at_most=64), default=0, metavar="N",
                        help="worker processes (default 0: in this process)")
    parser.add_argument("--max-evaluations", type=integer(at_least=1, at_most=10000), default=60, metavar="N",
                        help="least_squares max_nfev per fit (default 60; 1 runs each fit's tables "
                             "once at the starting point and its Jacobian: seconds, not minutes)")
    parser.add_argument("--write", action="store_true",
                        help="write the fitted values into modelica/KaxanROV/Data/Kaxan.mo "
                             "(then `kaxan build`)")
    parser.add_argument("--quiet", action="store_true", help="no progress lines on stderr")


def main(args: argparse.Namespace) -> int:
    from ..common.paths import existing_fmu
    from .spec import SpecError

    if args.write and DATA_RECORD is None:        # before minutes of fitting, not after
        raise InputError("--write edits modelica/KaxanROV/Data/Kaxan.mo, the Modelica sources, "
                         f"which an installed package does not carry: {GET_CHECKOUT}")
    fmu = existing_fmu(args.fmu or KAXAN_FMU)       # NoSuchFMU; the numbers: bounded by their types
    progress = None if args.quiet else (lambda line: print(line, file=sys.stderr, flush=True))
    names = list(FITS) if args.fit == "all" else [args.fit]
    # errors are one line "kaxan calibrate: ..." (common.command): a spec or an FMU that is
    # bad input (2), a failed run (1), anything else a bug (70)
    defaults = fmu_defaults(fmu)
    print(f"kaxan calibrate: {fmu.name}, communication step {args.step} s, scipy least_squares (trf)")
    # roll/pitch damping and N_rdot first: every fit's runs use them
    try:
        calibrated = {**FIXED["heading"], **critical_damping(defaults)}
    except ValueError as exc:
        raise SpecError(f"{fmu}: {exc}") from None
    print(f"roll/pitch damping ratio {DAMPING_RATIO:g} (z_B = {defaults['zB']:g} m): "
          + ", ".join(f"{n} = {_sig(v):g}" for n, v in calibrated.items() if n in ("K_p", "M_q")))
    for name in names:
        fixed = {**calibrated, **FIXED[name]}
        res = run_fit(FITS[name], fmu, fixed, step=args.step, workers=args.workers,
                      max_nfev=args.max_evaluations, progress=progress)
        calibrated.update(res.values)     # the depth runs use the heading fit (heading hold on)
        print()
        print(format_fit(res))
    calibrated = {n: _sig(v) for n, v in calibrated.items()}
    print()
    print("calibrated defaults (Data.Kaxan): "
          + ", ".join(f"{n} = {v:g}" for n, v in calibrated.items()))
    if args.fit == "all":
        print()
        for line in checks(fmu, calibrated):
            print(line)
    if args.write:
        for line in write_record(calibrated):
            print(f"{DATA_RECORD.relative_to(CHECKOUT)}: {line}")
    return 0
