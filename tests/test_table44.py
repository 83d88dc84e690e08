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

from kaxan.runner.claims import published
from kaxan.runner.sweep import table44
from kaxan.runner.thesis.tables import read_table

REPO = Path(__file__).resolve().parent.parent
FMU = REPO / "fmus" / "KaxanROV.fmu"
STEP = 0.01
needs_fmu = pytest.mark.skipif(not FMU.is_file(), reason="fmus/KaxanROV.fmu not built")

# Held to what sweeps/RESULTS.md publishes about Table 4.4 (kaxan claims checks the text against
# the 1 ms tables): the means of |ours - thesis| and the largest row differences, within one unit
# of their printed digits plus the 10 ms step's own difference (STEP_ALLOWANCE).
STEP_ALLOWANCE = 0.005


def _published_unit(claim_id: str) -> tuple[float, float]:
    from kaxan.runner.claims import find_published, unit

    text = find_published()[claim_id][0].text
    return published(claim_id), unit(text)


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
    for m in ("rise_time", "settling_time", "overshoot"):
        assert all(math.isfinite(r[f"{m}_fmu"]) for r in rows), m
        mean = sum(abs(r[f"{m}_fmu"] - r[m]) for r in rows) / len(rows)
        claim, u = _published_unit(f"t44.mean_{m.split('_')[0]}")
        assert abs(mean - claim) <= u + STEP_ALLOWANCE, (m, mean, claim)
    # the largest differences: old/1 m overshoot, and the 20 m rise and settling times
    worst_overshoot = max(rows, key=lambda r: abs(r["overshoot_fmu"] - r["overshoot"]))
    assert (worst_overshoot["controller"], worst_overshoot["Zd"]) == ("old", 1.0)
    claim, u = _published_unit("t44.old1_overshoot")
    assert abs(worst_overshoot["overshoot_fmu"] - worst_overshoot["overshoot"] - claim) <= u + STEP_ALLOWANCE
    deep, u = _published_unit("t44.deep_max")
    for r in rows:
        for m in ("rise_time", "settling_time"):
            assert abs(r[f"{m}_fmu"] - r[m]) <= deep + u + STEP_ALLOWANCE, (r["controller"], r["Zd"], m)
    # new gains, Z_d = 3 m: the thesis' 5.16 % overshoot is just outside the 5 % band, so its
    # response settles only on its return (5.71 s); ours must be on the same side of the edge
    (out,) = [r for r in rows if (r["controller"], r["Zd"]) == ("new", 3.0)]
    assert out["overshoot_fmu"] > 5.0 and out["settling_time_fmu"] > out["rise_time_fmu"]


@pytest.mark.slow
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
