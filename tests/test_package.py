"""The simulator as an installed tool: its shipped data found from any folder, the paths a user
types relative to their folder, and what needs a checkout saying so.

The wheel itself (built, installed into a fresh virtualenv outside the checkout, flown from an
empty folder) is tests/test_wheel.py.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import REPO
from kaxan.runner.common import paths

EXERCISE = "scenarios/exercises/01-descend-hold.toml"


def test_a_path_means_the_users_folder_first_then_the_shipped_file(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert paths.shipped(EXERCISE) == REPO / EXERCISE              # none here: the shipped one
    mine = tmp_path / EXERCISE
    mine.parent.mkdir(parents=True)
    mine.write_text("# the user's own file of that name\n")
    assert paths.shipped(EXERCISE) == Path(EXERCISE)                # theirs, relative to here
    assert paths.shipped("scenarios/no-such.toml") == Path("scenarios/no-such.toml")   # as typed
    assert paths.shipped("fmus/../pyproject.toml") == Path("fmus/../pyproject.toml")   # not out of the data
    assert paths.shipped("tests/conftest.py") == Path("tests/conftest.py")   # only the data folders
    assert paths.shipped(REPO / "README.md") == REPO / "README.md"
    assert paths.shown(REPO / EXERCISE) == EXERCISE and paths.shown(mine) == str(mine)


def _kaxan(*argv, cwd, timeout=300):
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    return subprocess.run([sys.executable, "-m", "kaxan.runner.cli", *argv], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=timeout)


@pytest.mark.slow
def test_every_default_and_readme_path_works_from_another_folder(tmp_path):
    """Commands with a default file, and the README's relative file names, from a folder that
    holds none of them (an editable install here; tests/test_wheel.py: the same from a wheel)."""
    proc = _kaxan("run", "--list", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    for exercise in sorted((REPO / "scenarios" / "exercises").glob("*.toml")):
        assert f"scenarios/exercises/{exercise.name}" in proc.stdout
    proc = _kaxan("msd", cwd=tmp_path)                            # default fmus/MassSpringDamper.fmu
    assert proc.returncode == 0 and "worst |FMU - exact|" in proc.stdout, proc.stderr
    proc = _kaxan("validate", "fmus/MassSpringDamper.fmu", "--steps", "20", cwd=tmp_path)
    assert "fmus/MassSpringDamper.fmu: 0 problem(s)" in proc.stdout, proc.stdout + proc.stderr
    proc = _kaxan("sweep", "sweeps/msd_pid_grid.toml", "--workers", "0", "--stop-time", "0.2",
                  "--no-progress", "--no-table", cwd=tmp_path)   # spec-relative ../fmus/
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "sweep-results" / "msd_pid_grid.csv").is_file()    # results here, not in sweeps/
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sweep-results"]


def test_kaxan_build_says_what_an_installed_package_lacks(tmp_path, monkeypatch, capsys):
    """Without modelica/ beside fmus/ (a wheel's kaxan/data), one line: the sources, rumoca, and
    how to get a checkout; exit 2 before anything is read or written."""
    from kaxan.runner import cli
    from kaxan.runner.build import command as build

    installed = tmp_path / "site-packages" / "kaxan" / "data"
    shutil.copytree(REPO / "fmus", installed / "fmus")
    monkeypatch.setattr(build, "REPO", installed)
    monkeypatch.setenv("RUMOCA", str(tmp_path / "no-rumoca"))
    monkeypatch.setenv("PATH", str(tmp_path))
    for argv in (["build"], ["build", "--check", "--no-rumoca"], ["build", "KaxanROV"]):
        assert cli.main(argv) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and err.startswith("kaxan build: needs the Modelica sources")
        assert f"({installed} has the built FMUs only)" in err and "rumoca 0.10.2 is not found" in err
        assert "make fmus" in err
    assert sorted(p.name for p in (installed / "fmus").iterdir()) == sorted(
        p.name for p in (REPO / "fmus").iterdir() if p.name != "__pycache__")      # nothing written


def test_calibrate_write_refuses_early_without_the_sources(monkeypatch, capsys):
    from kaxan.runner import cli
    from kaxan.runner.sweep import calibrate

    monkeypatch.setattr(calibrate, "DATA_RECORD", None)
    assert cli.main(["calibrate", "--write"]) == 2
    err = capsys.readouterr().err
    assert "--write edits modelica/KaxanROV/Data/Kaxan.mo" in err and "clone" in err


@pytest.mark.parametrize("argv", [["run", "--scenario", ""], ["sweep", ""]])
def test_an_empty_file_name_is_one_line_and_exit_2(argv, tmp_path):
    proc = _kaxan(*argv, cwd=tmp_path, timeout=60)
    assert proc.returncode == 2 and "expected a file name, got ''" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


def test_a_users_own_spec_and_system_file_name_the_shipped_fmus(tmp_path):
    """Paths inside a file are relative to it; fmus/... with no such file there is the shipped
    one, so a spec or system file of the user's own works in any folder."""
    from kaxan.runner.fmi.system import load_system
    from kaxan.runner.sweep.spec import load_spec

    system = (REPO / "systems" / "kaxan-tether.xml").read_text().replace('source="../fmus/', 'source="fmus/')
    (tmp_path / "mine.xml").write_text(system)
    loaded = load_system(tmp_path / "mine.xml")
    assert [s.source for s in loaded.simulators] == [REPO / "fmus" / "KaxanROV.fmu", REPO / "fmus" / "Tether.fmu"]
    spec = (REPO / "sweeps" / "table_4_1.toml").read_text().replace('"../fmus/', '"fmus/')
    (tmp_path / "mine.toml").write_text(spec)
    assert load_spec(tmp_path / "mine.toml").fmu == REPO / "fmus" / "KaxanROV.fmu"
    (tmp_path / "fmus").mkdir()
    shutil.copy(REPO / "fmus" / "KaxanROV.fmu", tmp_path / "fmus" / "KaxanROV.fmu")
    assert load_spec(tmp_path / "mine.toml").fmu == tmp_path / "fmus" / "KaxanROV.fmu"    # theirs first
