"""kaxan validate: every committed FMU is clean in fmpy and libcosim; broken FMUs are reported."""
from __future__ import annotations

import zipfile
from pathlib import Path

import pytest

from kaxan.runner.build import command as build
from kaxan.runner.crosscheck import validate

FMUS = [build.REPO / "fmus" / build.fmu_filename(s.name, fmi) for s in build.read_manifest() for fmi in s.fmi]


@pytest.mark.slow
@pytest.mark.parametrize("fmu", FMUS, ids=lambda p: p.name)
def test_committed_fmu_validates_in_every_importer(fmu):
    start = ({"depth_hold": True, "depth_ref": 2.0, "V1_cmd": 2.5, "V2_cmd": 2.5, "heading_ref": 0.3,
              "heading_hold": True, "current_speed": 0.4} if fmu.name.startswith("KaxanROV") else
             {"depth_hold": True, "depth_ref": 2.0, "z": 1.9, "heading_hold": True, "heading_ref": 0.3,
              "psi": 0.29} if "Autopilot" in fmu.name else {})
    report = validate.validate(fmu, steps=50, start_values=start)
    assert report.problems == []
    assert report.fmpy_outputs
    assert "C host (linux64)" in report.importers
    if fmu.name.endswith("-fmi3.fmu"):
        assert any(line.startswith("libcosim: skipped (FMI 3.0") for line in report.skipped)
    else:
        assert report.cosim_outputs and set(report.fmpy_outputs) == set(report.cosim_outputs)
        if validate.shared_tool("fmuCheck.linux64"):
            assert {"fmuCheck (cs)", "fmuCheck (me)"} <= set(report.importers)
            assert report.compared["fmuCheck"] == len(report.fmpy_outputs)
    if validate.shared_tool("fmusim"):
        assert {"fmusim (cs)", "fmusim (state file)", "fmusim (me, cvode)"} <= set(report.importers)
        assert report.compared["fmusim"] == len(report.fmpy_outputs)
    assert report.compared["C host (linux64)"] == len(report.fmpy_outputs)


def test_absent_importers_are_skipped_with_a_line(monkeypatch, tmp_path, capsys):
    import argparse

    monkeypatch.setattr(validate, "SHARED_BIN", tmp_path)            # nothing there
    monkeypatch.setenv("PATH", "/usr/bin:/bin")
    monkeypatch.setattr("kaxan.runner.crosscheck.chost.wine_command", lambda: None)
    parser = argparse.ArgumentParser()
    validate.add_arguments(parser)
    status = validate.main(parser.parse_args([str(build.REPO / "fmus" / "MassSpringDamper.fmu"), "--steps", "10"]))
    out = capsys.readouterr().out
    assert status == 0, out
    assert f"fmuCheck: skipped (not found at {tmp_path / 'fmuCheck.linux64'}" in out
    assert f"fmusim: skipped (not found at {tmp_path / 'fmusim'}" in out
    assert "C host (win64): skipped (wine64 is not installed" in out


def test_a_binary_without_libm_is_a_problem_in_the_c_host_and_fmucheck(tmp_path):
    import shutil

    from kaxan.runner.build import binaries

    unpacked = tmp_path / "msd"
    with zipfile.ZipFile(build.REPO / "fmus" / "MassSpringDamper.fmu") as zf:
        zf.extractall(unpacked)
    shutil.rmtree(unpacked / "binaries")
    no_libm = binaries.Platform("linux64", "x86_64-linux", "cc", ".so", ("-std=c99", "-O0", "-fPIC", "-shared"),
                                (), "gcc")
    binaries.compile_binary(unpacked, "MassSpringDamper", "2.0", no_libm)
    broken = tmp_path / "MassSpringDamper.fmu"
    build.write_fmu(unpacked, broken)
    report = validate.validate(broken, steps=5)
    assert any(p.startswith("C host (linux64): could not load the binary") and "undefined symbol" in p
               for p in report.problems), report.problems
    if validate.shared_tool("fmuCheck.linux64"):
        assert any(p.startswith("fmuCheck (cs)") for p in report.problems), report.problems


def _copy_with(fmu: Path, target: Path, edit) -> Path:
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(target, "w") as dst:
        for name in src.namelist():
            data = src.read(name)
            if name == "modelDescription.xml":
                data = edit(data.decode()).encode()
            dst.writestr(name, data)
    return target


@pytest.mark.slow
def test_wrong_guid_is_a_problem_in_both_importers(tmp_path):
    fmu = build.REPO / "fmus" / "MassSpringDamper.fmu"
    broken = _copy_with(fmu, tmp_path / "Broken.fmu",
                        lambda text: text.replace('guid="{', 'guid="{0', 1))
    report = validate.validate(broken, steps=5)
    assert any(p.startswith("fmpy: instantiate failed") for p in report.problems), report.problems
    assert any(p.startswith("libcosim") for p in report.problems), report.problems


@pytest.mark.slow
def test_schema_violation_is_reported(tmp_path):
    fmu = build.REPO / "fmus" / "MassSpringDamper.fmu"
    broken = _copy_with(fmu, tmp_path / "Bad.fmu",
                        lambda text: text.replace('fmiVersion="2.0"', 'fmiVersion="2.0" bogus="1"', 1))
    report = validate.validate(broken, steps=5)
    assert any(p.startswith("fmpy validation:") and "bogus" in p for p in report.problems), report.problems


def test_a_missing_file_is_bad_input_not_a_problem_found(tmp_path, capsys):
    """README: 2 for bad input; it was exit 1 with the path printed twice
    ("none.fmu: none.fmu: no such file"), and nothing else is validated first."""
    from kaxan.runner import cli

    missing = tmp_path / "none.fmu"
    assert cli.main(["validate", str(build.REPO / "fmus" / "MassSpringDamper.fmu"), str(missing)]) == 2
    out, err = capsys.readouterr()
    assert err == f"kaxan validate: {missing}: no such FMU\n" and out == ""


def test_exit_status_is_the_problem_count_capped_at_255(monkeypatch, capsys):
    import argparse

    def many_problems(path, steps, step_size, start_values=None):
        return validate.Report(problems=[f"problem {i}" for i in range(300)])

    monkeypatch.setattr(validate, "validate", many_problems)
    parser = argparse.ArgumentParser()
    validate.add_arguments(parser)
    fmu = str(build.REPO / "fmus" / "MassSpringDamper.fmu")
    assert validate.main(parser.parse_args([fmu])) == 255     # 300 % 256 would be 44
    assert "300 problem(s)" in capsys.readouterr().out
    assert "255" in parser.format_help()                          # documented in --help


def test_an_importer_trajectory_is_compared_at_every_step(tmp_path):
    """A CSV that agrees at the end but not half-way is a problem naming the output and time."""
    report = validate.Report(steps=4, step_size=0.5)
    report.fmpy_outputs = {"x": 4.0, "v": 1.0}
    report.trajectory = [[0.0, 1.0], [1.0, 1.0], [2.0, 1.0], [3.0, 1.0], [4.0, 1.0]]
    good = tmp_path / "good.csv"
    good.write_text('"time","x","v"\n0,0,1\n0.5,1,1\n1,2,1\n1.5,3,1\n2,4,1\n')
    validate._compare_trajectory(report, "other", good, 0.5)
    assert report.problems == [] and report.compared["other steps"] == 5
    bad = tmp_path / "bad.csv"
    bad.write_text('"time","x","v"\n0,0,1\n0.5,1,1\n1,2.001,1\n1.5,3,1\n2,4,1\n')
    validate._compare_trajectory(report, "other", bad, 0.5)
    assert report.problems == ["fmpy and other disagree on output x at t = 1 s: 2.0 vs 2.001 "
                               "(largest disagreement over 5 compared steps)"]


@pytest.mark.slow
def test_a_start_value_goes_to_the_fmus_that_have_it(capsys):
    """`validate fmus/*.fmu --start depth_hold=true` reported 5 problems for every FMU without
    that variable (exit 20): a start value is set in each FMU that has it and said skipped in
    the others; one that no FMU has is refused once (a typo)."""
    from kaxan.runner import cli

    kaxan, msd = build.REPO / "fmus" / "KaxanROV.fmu", build.REPO / "fmus" / "MassSpringDamper.fmu"
    assert cli.main(["validate", str(kaxan), str(msd), "--start", "depth_hold=true", "--steps", "5"]) == 0
    out = capsys.readouterr().out
    assert f"{msd}: --start depth_hold: not set (it has no variable of that name)" in out
    assert f"{kaxan}: --start" not in out and f"{kaxan}: 0 problem(s)" in out and f"{msd}: 0 problem(s)" in out
    assert cli.main(["validate", str(kaxan), str(msd), "--start", "depth_holt=true"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and err.startswith("kaxan validate: --start depth_holt: ")
