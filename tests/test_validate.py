"""kaxan validate: every committed FMU is clean in fmpy and libcosim; broken FMUs are reported."""
from __future__ import annotations

import zipfile
from pathlib import Path

import pytest

from kaxan.runner.fmi import build, validate

FMUS = [build.REPO / "fmus" / f"{s.name}.fmu" for s in build.read_manifest()]


@pytest.mark.parametrize("fmu", FMUS, ids=lambda p: p.name)
def test_committed_fmu_validates_in_fmpy_and_libcosim(fmu):
    report = validate.validate(fmu, steps=50)
    assert report.problems == []
    assert report.fmpy_outputs and report.cosim_outputs
    assert set(report.fmpy_outputs) == set(report.cosim_outputs)


def _copy_with(fmu: Path, target: Path, edit) -> Path:
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(target, "w") as dst:
        for name in src.namelist():
            data = src.read(name)
            if name == "modelDescription.xml":
                data = edit(data.decode()).encode()
            dst.writestr(name, data)
    return target


def test_wrong_guid_is_a_problem_in_both_importers(tmp_path):
    fmu = build.REPO / "fmus" / "MassSpringDamper.fmu"
    broken = _copy_with(fmu, tmp_path / "Broken.fmu",
                        lambda text: text.replace('guid="{', 'guid="{0', 1))
    report = validate.validate(broken, steps=5)
    assert any(p.startswith("fmpy: instantiate failed") for p in report.problems), report.problems
    assert any(p.startswith("libcosim") for p in report.problems), report.problems


def test_schema_violation_is_reported(tmp_path):
    fmu = build.REPO / "fmus" / "MassSpringDamper.fmu"
    broken = _copy_with(fmu, tmp_path / "Bad.fmu",
                        lambda text: text.replace('fmiVersion="2.0"', 'fmiVersion="2.0" bogus="1"', 1))
    report = validate.validate(broken, steps=5)
    assert any(p.startswith("fmpy validation:") and "bogus" in p for p in report.problems), report.problems


def test_missing_file_counts_as_problem(tmp_path, capsys):
    import argparse

    parser = argparse.ArgumentParser()
    validate.add_arguments(parser)
    status = validate.main(parser.parse_args([str(tmp_path / "none.fmu")]))
    assert status == 1
    assert "no such file" in capsys.readouterr().out


def test_exit_status_is_the_problem_count_capped_at_255(monkeypatch, capsys):
    import argparse

    def many_problems(path, steps, step_size, start_values=None):
        return validate.Report(problems=[f"problem {i}" for i in range(300)])

    monkeypatch.setattr(validate, "validate", many_problems)
    parser = argparse.ArgumentParser()
    validate.add_arguments(parser)
    assert validate.main(parser.parse_args(["a.fmu"])) == 255     # 300 % 256 would be 44
    assert "300 problem(s)" in capsys.readouterr().out
    assert "255" in parser.format_help()                          # documented in --help
