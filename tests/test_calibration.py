"""fmus/KaxanROV.fmu's calibration (kaxan calibrate) against the thesis' controller tables.

The tables run through their sweep specs (sweeps/table_*.toml, the conditions of sweeps/RESULTS.md)
at a 10 ms communication step instead of 1 ms: the FMU integrates with its own error-controlled
solver inside each step and the metrics interpolate crossing times, so the metrics agree with the
1 ms ones to about 0.001 s (compare sweeps/RESULTS.md), at a tenth of the cost.  These checks do
not re-run the fit; they check what its result does beyond the published agreement.
"""
from __future__ import annotations

import math
import re
import subprocess
import sys

import numpy as np
import pytest

from kaxan.runner.sweep import calibrate
from conftest import REPO

FMU = REPO / "fmus" / "KaxanROV.fmu"
STEP = 0.01
pytestmark = pytest.mark.skipif(not FMU.is_file(), reason="fmus/KaxanROV.fmu not built")


def _table(key: str, vary: dict | None = None) -> list[tuple[float, dict, dict]]:
    """(swept value, model row, thesis row) for each run of sweeps/table_<key>.toml."""
    spec = calibrate.Table(key, key, _swept(key), vary)
    ev = calibrate.Evaluator(calibrate.Fit("check", (), (spec,), ()), FMU, STEP, 0, {})
    try:
        (rows,) = ev.rows({})
        tr = ev.tables[0]
        return [(float(run[spec.swept]), row, th) for run, row, th in zip(tr.runs, rows, tr.thesis)]
    finally:
        ev.close()


def _swept(key: str) -> str:
    return {"5_1": "heading_Kp", "5_2": "heading_Ki", "5_3": "heading_Kd", "4_1": "depth_Kp",
            "4_2": "depth_Kd", "4_3": "depth_Ki"}[key]


# How close each table comes to the thesis is published in sweeps/RESULTS.md and measured again,
# at the tables' own 1 ms step, by tests/test_claims.py (kaxan claims).  What is checked here is
# what the numbers alone do not say.

def test_table_4_1_step_is_the_swing_back_crossing_the_band_edge():
    """The thesis' 1.4 s settling step between K_p = 60 and 65 is the swing back after the
    overshoot crossing the -5 % band edge: outside it at 60, inside from 65 on."""
    by_kp = {kp: row for kp, row, _ in _table("4_1")}
    assert by_kp[60.0]["rebound"] < -5.0 < by_kp[65.0]["rebound"]


def test_table_5_1_stationary_error_is_the_statics():
    """K_p |stationary error| is the thruster 3 voltage that balances the yaw moment of thrusters
    1 and 2 at 2.5 V: the same for every K_p (the error falls as 1/K_p)."""
    rows = _table("5_1")
    balance = [kp * row["stationary_error"] for kp, row, _ in rows]
    assert max(balance) - min(balance) <= 1e-3 * abs(balance[0])


def test_roll_and_pitch_do_not_ring():
    """Released at 5 deg roll and pitch, thrusters off: critically damped (Data.Kaxan K_p, M_q),
    phi and theta decay without crossing zero (the light box-estimate damping rang for 25 s)."""
    from kaxan.runner.fmi.session import FMUSession

    tilt = math.radians(5.0)
    with FMUSession(FMU, tolerance=1e-8, required=None,
                    start_values={"phi_start": tilt, "theta_start": tilt}) as s:
        record = s.recorder(("phi", "theta"))
        Y = np.empty((2500, 2))
        record(Y, 0.01)
    assert np.all(Y > -1e-6 * tilt)                     # never swings through to the other side
    assert np.all(np.abs(Y[-1]) < 0.01 * tilt)          # and has come back within 25 s


def test_critical_damping_is_damping_ratio_one():
    p = {"m": 108.0, "g": 9.81, "zG": 0.0, "zB": -0.05, "Ix": 6.05, "K_pdot": -4.3,
         "Iy": 13.14, "M_qdot": -9.5}
    d = calibrate.critical_damping(p)
    k = 108.0 * 9.81 * 0.05
    for name, inertia in (("K_p", 10.35), ("M_q", 22.64)):
        assert -d[name] / (2.0 * math.sqrt(inertia * k)) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="not above"):
        calibrate.critical_damping({**p, "zB": 0.01})


def test_settling_residual_follows_the_band_topology():
    thesis = {"settling_time": 11.0, "overshoot": 13.3}
    same = {"settling_time": 10.9, "overshoot": 13.2, "rebound": -5.1}
    value, note = calibrate._settling_residual("4_1", 60.0, same, thesis)
    assert value == pytest.approx((10.9 - 11.0) / 0.24) and note == ""
    wrong = {**same, "rebound": -4.9}                    # stays inside where the thesis' leaves
    value, note = calibrate._settling_residual("4_1", 60.0, wrong, thesis)
    assert value > 0 and "must pass" in note
    value, note = calibrate._settling_residual("4_4_new", 3.0, {"settling_time": 4.5, "overshoot": 4.8},
                                               {"settling_time": 5.71, "overshoot": 5.16})
    assert value < 0 and "5 %" in note


def test_write_record_changes_only_the_numbers(tmp_path):
    record = tmp_path / "Kaxan.mo"
    text = calibrate.DATA_RECORD.read_text(encoding="utf-8")
    record.write_text(text, encoding="utf-8")
    changes = calibrate.write_record({"Iz": 4.0, "Z_w": -90.5}, record)
    assert changes[0].startswith("Iz: ") and changes[0].endswith("-> 4.0")
    new = record.read_text(encoding="utf-8")
    assert "MomentOfInertia Iz = 4.0 \"" in new and "Z_w = -90.5 \"" in new
    assert len(new.splitlines()) == len(text.splitlines())
    assert [ln for ln in new.splitlines() if " Iz " not in ln and " Z_w " not in ln] == \
        [ln for ln in text.splitlines() if " Iz " not in ln and " Z_w " not in ln]


@pytest.mark.parametrize("argv,message", [
    (["--workers", "-1"], "argument --workers: expected an integer >= 0"),
    (["--step", "0"], "argument --step: expected a finite number > 0"),
    (["--max-evaluations", "0"], "argument --max-evaluations: expected an integer >= 1"),
    (["--fmu", "no/such.fmu"], "no/such.fmu: no such FMU"),
])
def test_bad_options_are_one_line_and_exit_2(argv, message):
    proc = subprocess.run([sys.executable, "-m", "kaxan.runner.cli", "calibrate", *argv],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert proc.stderr.startswith("kaxan calibrate: ") and message in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


def _thesis_entries(keys, metrics) -> int:
    """Non-blank thesis values of ``metrics`` in the transcribed tables (runner/thesis/data)."""
    from kaxan.runner.thesis.tables import read_table

    n = 0
    for key in keys:
        for row in read_table(REPO / "runner" / "thesis" / "data" / f"thesis_table_{key}.csv"):
            n += sum(1 for m in metrics if isinstance(row.get(m), float) and not math.isnan(row[m]))
    return n


@pytest.mark.parametrize("fit", ["all", "heading"])
@pytest.mark.slow
def test_the_default_fit_runs(fit, capsys):
    """`kaxan calibrate` (and --fit heading) exited 2 after 1.5 s: the run table filled [start]
    with zeros the spec check rejects (Iz = 0 is outside its min).  One evaluation per fit runs
    every table of the fit once at the starting point and its Jacobian: the whole path."""
    from kaxan.runner import cli

    argv = ["calibrate", "--max-evaluations", "1", "--quiet"] + ([] if fit == "all" else ["--fit", fit])
    assert cli.main(argv) == 0
    out = capsys.readouterr().out
    heading = _thesis_entries(("5_1", "5_2", "5_3"), ("undershoot", "overshoot", "no_error_time"))
    assert f"fit 'heading': 2 parameters, {heading} residuals (tables 5.1, 5.2, 5.3)" in out, out[:2000]
    assert "calibrated defaults (Data.Kaxan):" in out
    if fit == "all":
        depth = _thesis_entries(("4_1", "4_2", "4_3", "4_4"), ("rise_time", "settling_time", "overshoot"))
        # Table 4.4 holds the old and the new gains: both fitted; the excluded entries are listed
        assert re.search(r"fit 'depth': 3 parameters, (\d+) residuals", out)
        used = int(re.search(r"fit 'depth': 3 parameters, (\d+) residuals", out).group(1))
        assert used == depth - len(calibrate.EXCLUDED)
        assert "full ahead (V1 = V2 = 5 V, depth hold at 5 m, 60 s): pitch" in out
