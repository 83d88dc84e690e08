"""`kaxan validate --system`: systems/kaxan-tether.xml in OSP libcosim and in the fmpy master.

The reference is libcosim itself (an independent master reading the same OSP-IS file): its
fixed-step algorithm is Jacobi coupling, so the fmpy master's Jacobi trajectories must agree
within the stated tolerance (runner/crosscheck/validate_system.py: 10^-4 (1 + max |value|)), and a
different coupling (Gauss-Seidel) must not, or the comparison could not tell them apart."""
from __future__ import annotations

import pytest

from conftest import REPO
from kaxan.runner import cli

SYSTEM = REPO / "systems" / "kaxan-tether.xml"
#: full ahead from the file's start: the slack cable goes taut at about 5.4 s and holds the ROV
AHEAD = {"V1_cmd": 4.0, "V2_cmd": 4.0}
STEPS = 650

libcosimpy = pytest.importorskip("libcosimpy", reason="libcosimpy (OSP libcosim) is not installed: "
                                 "kaxan validate --system skips libcosim without it")


@pytest.mark.slow
def test_libcosim_and_the_jacobi_master_agree_on_the_tethered_rov():
    from kaxan.runner.crosscheck.validate_system import RTOL, validate_system

    report = validate_system(SYSTEM, STEPS, AHEAD)
    assert report.problems == [], report.problems
    assert report.compared >= 44 + 33 + 9       # every output of both FMUs and the 9 connected inputs
    labels = {label for label, *_ in report.worst}
    assert {"vehicle.x", "vehicle.attach_Fx", "tether.rov_vx", "tether.tension_rov"} <= labels
    worst = {label: (diff, allowed) for label, diff, allowed, _ in report.worst}
    assert worst["vehicle.x"][0] < 1e-6        # the vehicle's path: micrometres over 6.5 s
    # the cable was pulled taut in the run (otherwise nothing coupled was compared)
    assert max(report.master["tether.tension_rov"]) > 50.0
    assert RTOL == 1e-4


def test_gauss_seidel_is_not_what_libcosim_runs():
    from kaxan.runner.crosscheck.validate_system import validate_system

    report = validate_system(SYSTEM, STEPS, AHEAD, coupling="gauss-seidel")
    assert any("vehicle.x" in p for p in report.problems), report.problems


def test_the_command_reports_the_comparison(capsys):
    rc = cli.main(["validate", "--system", str(SYSTEM), "--steps", "200",
                   "--start", "V1_cmd=4", "--start", "tether.EA=2e5"])
    out = capsys.readouterr().out
    assert rc == 0, out
    assert "0 problem(s); 89 variable(s) compared at every step of 200 x 0.01 s" in out
    assert "largest differences, libcosim vs the fmpy master (Jacobi)" in out


def test_a_bad_system_file_or_start_value_is_one_line_and_exit_2(tmp_path, capsys):
    bad = tmp_path / "bad.xml"
    bad.write_text("<OspSystemStructure")
    assert cli.main(["validate", "--system", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "not valid XML" in err and str(bad) in err and len(err.strip().splitlines()) == 1
    assert cli.main(["validate", "--system", str(SYSTEM), "--start", "tether.EA=-5"]) == 2
    err = capsys.readouterr().err
    assert "tether (Tether.fmu): start values: EA = -5 outside" in err and len(err.strip().splitlines()) == 1, err
