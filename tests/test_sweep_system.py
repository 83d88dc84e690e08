"""`kaxan sweep` on a system file: a spec naming `system = ...` sweeps qualified names.

Reference: the geometry of the taut cable. Full ahead, the vehicle stops where the cable of
paid-out length L, nearly straight from the surface end (-10, 0, 0) to the attachment point
4.75 m deep and 0.3 m aft of the CG, holds it: x = -10 + sqrt(L^2 - 4.75^2) + 0.3, the thrust
(twice thesis eq. 3.13 at 4 V) in the tension."""
from __future__ import annotations

import csv
import math

import pytest

from conftest import REPO
from kaxan.runner import cli
from kaxan.runner.thesis.reference_model import thrust_520

SPEC = """name = "pull"
system = "{system}"
coupling = "{coupling}"
stop_time = 20.0
step = 0.01
[start]
V1_cmd = 4.0
V2_cmd = 4.0
"tether.EA" = 2e5
[vary]
"tether.paid_out" = [12.0, 15.0]
[[metric]]
name = "last_value"
column = "x_end"
signal = "x"
[[metric]]
name = "last_value"
column = "tension_end"
signal = "tether.tension_rov"
"""


def _spec(tmp_path, coupling="gauss-seidel", **replace):
    text = SPEC.format(system=REPO / "systems" / "kaxan-tether.xml", coupling=coupling)
    for old, new in replace.items():
        text = text.replace(old, new)
    path = tmp_path / "pull.toml"
    path.write_text(text)
    return path


@pytest.mark.slow
def test_a_system_sweep_stops_the_vehicle_where_the_cable_reaches(tmp_path, capsys):
    out = tmp_path / "res"
    assert cli.main(["sweep", str(_spec(tmp_path)), "--out", str(out), "--no-progress"]) == 0, capsys.readouterr()
    with open(out.with_suffix(".csv")) as f:
        rows = list(csv.DictReader(f))
    assert [r["status"] for r in rows] == ["ok", "ok"]
    for r in rows:
        L = float(r["tether.paid_out"])
        expected = -10.0 + math.sqrt(L ** 2 - 4.75 ** 2) + 0.3
        assert float(r["x_end"]) == pytest.approx(expected, abs=0.05)          # 5 cm: sag, stretch
        assert float(r["tension_end"]) == pytest.approx(2 * thrust_520(4.0), rel=0.15)


def test_system_spec_errors_name_the_key(tmp_path, capsys):
    cases = {"vary.tether.nope": {'"tether.paid_out"': '"tether.nope"'},
             "fmu/system": {'name = "pull"': 'name = "pull"\nfmu = "x.fmu"'},
             "coupling": {"coupling = \"gauss-seidel\"": "coupling = \"newton\""}}
    for key, change in cases.items():
        path = _spec(tmp_path, **change)
        assert cli.main(["sweep", str(path), "--out", str(tmp_path / "r"), "--no-progress"]) == 2
        err = capsys.readouterr().err
        assert key in err and len(err.strip().splitlines()) == 1, (key, err)
