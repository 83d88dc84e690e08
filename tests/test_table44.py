"""Thesis Table 4.4 regression: `kaxan table44` (sweeps/table_4_4_{old,new}.toml through the
sweep engine) must stay close to the thesis values in runner/thesis/data/thesis_table_4_4.csv.

The runs use a 10 ms communication step instead of the specs' 1 ms: the FMU integrates with
its own solver (tolerance 1e-6) inside each step and the metrics interpolate the crossing
times, so the 10 ms metrics equal the 1 ms ones to within 0.001 s and 0.002 %-points on all
ten rows (checked when this test was written), at a tenth of the cost.
"""
from __future__ import annotations

import csv
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from kaxan.runner.sweep import table44
from kaxan.runner.thesis.tables import read_table

REPO = Path(__file__).resolve().parent.parent
FMU = REPO / "fmus" / "KaxanROV.fmu"
STEP = 0.01
needs_fmu = pytest.mark.skipif(not FMU.is_file(), reason="fmus/KaxanROV.fmu not built")

# Tolerances, |ours - thesis|, per row:
# * rise and settling time 0.5 s.  The heave model (Z_wdot, Z_w, Z_ww) is calibrated to Tables
#   4.1-4.4 (kaxan calibrate); the largest remaining difference is 0.23 s at Z_d = 20 m (the
#   thesis' descent is a little faster at full thrust).  0.5 s is ~2 % of the 20 m rise time and
#   still catches a real change of the loop: Table 4.2 shows that K_d = 30 -> 25 alone moves the
#   5 m settling time by 1.7 s.
# * overshoot 2 percentage points.  Largest difference now 1.5 %-points (old, 1 m: 30.85 vs
#   29.34 %, the price of the other rows); K_d = 30 -> 25 moves the 5 m overshoot by 1.5 points.
# And on average no worse than the previous heave calibration reached (issue 10: mean |diff|
# 0.11 s, 0.24 s, 0.34 points); now 0.08 s, 0.07 s, 0.27 points.
TOLERANCE = {"rise_time": 0.5, "settling_time": 0.5, "overshoot": 2.0}
MEAN_TOLERANCE = {"rise_time": 0.11, "settling_time": 0.24, "overshoot": 0.34}


@pytest.fixture(scope="module")
def rows():
    if not FMU.is_file():
        pytest.skip("fmus/KaxanROV.fmu not built")
    return table44.run_table(step=STEP, workers=0)


@needs_fmu
def test_table44_close_to_the_thesis(rows):
    thesis = read_table("thesis_table_4_4.csv")
    assert [(r["controller"], r["Zd"]) for r in rows] == \
        [(t["controller"], t["depth_ref"]) for t in thesis]          # every thesis row, in order
    assert all(r["status"] == "ok" for r in rows), [r["error"] for r in rows]
    bad = []
    for r in rows:
        for m, tol in TOLERANCE.items():
            got, want = r[f"{m}_fmu"], r[m]
            if not (math.isfinite(got) and abs(got - want) <= tol):
                bad.append(f"{r['controller']} Zd={r['Zd']:g} {m}: {got:.3f} vs thesis {want} (tol {tol})")
    assert not bad, "\n".join(bad)
    for m, tol in MEAN_TOLERANCE.items():
        mean = sum(abs(r[f"{m}_fmu"] - r[m]) for r in rows) / len(rows)
        assert mean <= tol, (m, mean)
    # new gains, Z_d = 3 m: the thesis' 5.16 % overshoot is just outside the 5 % band, so its
    # response settles only on its return (5.71 s); ours must be on the same side of the edge
    (out,) = [r for r in rows if (r["controller"], r["Zd"]) == ("new", 3.0)]
    assert out["overshoot_fmu"] > 5.0 and out["settling_time_fmu"] > out["rise_time_fmu"]


@needs_fmu
def test_cli_prints_the_table_and_leaves_no_temp_files(rows, tmp_path):
    """The command through a local worker pool (a separate process, as a user runs it):
    the same numbers as in-process, its layout, and an empty TMPDIR afterwards."""
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    out_csv = tmp_path / "t44.csv"
    env = dict(os.environ, TMPDIR=str(tmp))
    proc = subprocess.run([sys.executable, "-m", "kaxan.runner.cli", "table44", "--step", str(STEP),
                           "--workers", "1", "--csv", str(out_csv)],
                          cwd=REPO, env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[0].startswith("Thesis table 4.4 vs ") and "heading hold on" in lines[0]
    assert "rise [s]" in lines[1] and "settling [s]" in lines[1] and "overshoot [%]" in lines[1]
    assert lines[2].split() == ["[m]", "|"] + ["thesis", "fmu", "diff|"] * 2 + ["thesis", "fmu", "diff"]
    assert [ln.split()[:2] for ln in lines[4:14]] == [[r["controller"], f"{r['Zd']:.0f}"] for r in rows]
    assert lines[14].startswith("mean |diff| rise_time:")
    assert list(tmp.iterdir()) == []                 # FMU copies and extractions removed
    with open(out_csv, newline="") as f:
        written = list(csv.DictReader(f))
    for w, r in zip(written, rows, strict=True):
        for m in table44.METRICS:
            assert float(w[f"{m}_fmu"]) == pytest.approx(r[f"{m}_fmu"], abs=1e-9)
            assert float(w[m]) == r[m]


@needs_fmu
@pytest.mark.parametrize("argv,message", [
    (["--set", "Z_wwx=1"], "--set Z_wwx: 'Z_wwx' is not a variable of KaxanROV.fmu"),
    (["--set", "z=1"], "--set z: 'z' has causality 'output'"),
    (["--set", "depth_ref=2"], "--set depth_ref: swept by table 4.4"),
    (["--set", "Z_ww"], "--set expects NAME=VALUE"),
    (["--set", "Z_ww=abc"], "--set Z_ww: 'abc' is not a number"),
    (["--fmu", "no/such.fmu"], "--fmu: "),
])
def test_bad_options_are_errors_on_stderr(argv, message, capsys, tmp_path, monkeypatch):
    from kaxan.runner.cli import main

    monkeypatch.setenv("TMPDIR", str(tmp_path))
    monkeypatch.setattr("tempfile.tempdir", None)    # let tempfile see the new TMPDIR
    assert main(["table44", *argv]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.startswith("kaxan table44: ") and message in err, err
    assert list(tmp_path.iterdir()) == []            # validation left no FMU copy behind


def test_specs_match_the_thesis_rows():
    """The shipped specs hold the thesis' gains and depth steps (the table's source of truth)."""
    from kaxan.runner.sweep.spec import expand

    thesis = read_table("thesis_table_4_4.csv")
    for label, spec in table44.load_specs().items():
        mine = [t for t in thesis if t["controller"] == label]
        assert {(t["depth_Kp"], t["depth_Ki"], t["depth_Kd"]) for t in mine} == \
            {(spec.start["depth_Kp"], spec.start["depth_Ki"], spec.start["depth_Kd"])}
        assert [r["depth_ref"] for r in expand(spec)] == [t["depth_ref"] for t in mine]
        assert spec.settings["step"] == 0.001 and spec.settings["tolerance"] == 1e-6
