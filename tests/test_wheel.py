"""The wheel a training centre installs: built with `pip wheel --no-deps` from the checkout's
files, installed into a fresh virtualenv outside the checkout, and used from an empty folder.

The virtualenv gets the wheel alone (``--no-deps``) and sees the dependencies already in this
test's environment through a .pth file, so the test needs no network; the package itself
comes from the wheel only (checked).  The wheel is built from a copy of the checkout's files
(``git ls-files``), so a stale ``build/`` folder of an earlier build cannot leak into it and
the checkout is not written to.
"""
from __future__ import annotations

import csv
import os
import re
import shutil
import subprocess
import sys
import sysconfig
import tomllib
import zipfile
from pathlib import Path

import pytest

from conftest import REPO

pytestmark = pytest.mark.slow

#: wheel folder -> checkout folder (pyproject.toml's package-dir)
with open(REPO / "pyproject.toml", "rb") as _f:
    _PYPROJECT = tomllib.load(_f)
PACKAGE_DIR = {package.replace(".", "/"): folder
               for package, folder in _PYPROJECT["tool"]["setuptools"]["package-dir"].items()}
DATA_FOLDERS = [folder for package, folder in PACKAGE_DIR.items() if package.startswith("kaxan/data/")]
VERSION = _PYPROJECT["project"]["version"]
STRAY = "fmus/__pycache__/__init__.cpython-311.pyc"       # a byte-code cache: never shipped


def _checkout_files() -> list[str]:
    """The checkout's files a build sees: tracked and new (not ignored), relative paths."""
    if shutil.which("git") and (REPO / ".git").exists():
        out = subprocess.run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
                             cwd=REPO, capture_output=True, check=True).stdout.decode()
        return sorted(f for f in out.split("\0") if f and (REPO / f).is_file())
    skip = {".venv", "build", ".git", "__pycache__", ".pytest_cache"}
    return sorted(p.relative_to(REPO).as_posix() for p in REPO.rglob("*")
                  if p.is_file() and not skip & set(p.relative_to(REPO).parts)
                  and not p.name.endswith((".pyc", ".egg-info")))


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    source = tmp_path_factory.mktemp("checkout-copy")
    for rel in _checkout_files():
        (source / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(REPO / rel, source / rel)
    (source / STRAY).parent.mkdir(parents=True, exist_ok=True)
    (source / STRAY).write_bytes(b"not package data")
    out = tmp_path_factory.mktemp("dist")
    proc = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
                           "--no-index", "-w", str(out), str(source)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    # the layout adds no setuptools warning (a data sub-folder taken for a package, ...)
    assert "kaxan.data" not in proc.stdout + proc.stderr, proc.stderr[-3000:]
    wheels = list(out.glob("kaxan_rov_simulator-*.whl"))
    assert len(wheels) == 1, sorted(p.name for p in out.iterdir())
    return wheels[0]


@pytest.fixture(scope="module")
def station(wheel, tmp_path_factory):
    """A fresh virtualenv outside the checkout with the wheel installed; yields (bin, purelib)."""
    venv = tmp_path_factory.mktemp("station") / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=300)
    python = venv / "bin" / "python"
    proc = subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "--no-deps",
                           "--no-index", "--quiet", str(wheel)], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    purelib = Path(subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                                  capture_output=True, text=True, check=True).stdout.strip())
    # after the install, so pip never saw the checkout's editable kaxan: the dependencies only
    # (a path listed in a .pth is not a site folder: the editable install's own .pth stays unread)
    (purelib / "kaxan-test-dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    where = subprocess.run([str(python), "-c", "import kaxan.runner, kaxan.data.fmus as f; "
                            "print(kaxan.runner.__file__); print(f.__file__)"],
                           capture_output=True, text=True, cwd=venv, timeout=60)
    assert where.returncode == 0, where.stderr
    assert all(Path(p).is_relative_to(purelib / "kaxan") for p in where.stdout.split()), where.stdout
    yield venv / "bin", purelib


def _tree(folder: Path) -> dict:
    return {p.relative_to(folder).as_posix(): p.stat().st_mtime_ns for p in folder.rglob("*")
            if "__pycache__" not in p.parts}


def _kaxan(station, *argv, cwd, timeout=300):
    bin_dir, _ = station
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["PATH"] = f"{bin_dir}{os.pathsep}{env.get('PATH', '')}"
    return subprocess.run([str(bin_dir / "kaxan"), *argv], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=timeout)


def test_the_wheel_carries_the_checkouts_files_byte_for_byte(wheel):
    """Every file of the wheel is the checkout's file (through pyproject's package-dir), and
    every file of the data folders is in it; byte-code caches are not."""
    tracked = set(_checkout_files())
    shipped, differ, unknown = set(), [], []
    with zipfile.ZipFile(wheel) as zf:
        for name in zf.namelist():
            if ".dist-info/" in name:
                continue
            package = max((p for p in PACKAGE_DIR if name.startswith(p + "/")), key=len, default=None)
            if package is None:
                unknown.append(name)
                continue
            rel = PACKAGE_DIR[package] + name[len(package):]
            shipped.add(rel)
            if rel not in tracked or zf.read(name) != (REPO / rel).read_bytes():
                differ.append(rel)
    assert not unknown and not differ, (unknown, differ)
    data = {f for f in tracked if f.split("/", 1)[0] in DATA_FOLDERS}
    assert data and data <= shipped, sorted(data - shipped)
    assert STRAY not in shipped
    assert {"fmus/KaxanROV.fmu", "scenarios/exercises/01-descend-hold.toml",
            "scenarios/pad-scripts/exercises/01-descend-hold-good.toml",
            "systems/kaxan-tether.xml", "sweeps/table_4_1.toml"} <= shipped
    assert not {f for f in shipped if f.startswith(("modelica/", "tests/"))}


def test_a_station_flies_from_an_empty_folder(station, tmp_path):
    """--version, the thesis' test mode headless, the exercise list and an exercise flown by its
    good scripted pilot to PASS, from a folder with nothing in it; the outputs land there and
    nothing is written into the installed package."""
    bin_dir, purelib = station
    before = _tree(purelib / "kaxan")

    proc = _kaxan(station, "--version", cwd=tmp_path)
    assert (proc.returncode, proc.stdout) == (0, f"kaxan {VERSION}\n"), proc.stderr
    proc = _kaxan(station, "--version", "--verbose", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert f"installed, data in {purelib / 'kaxan' / 'data'}" in proc.stdout
    with zipfile.ZipFile(REPO / "fmus" / "KaxanROV.fmu") as zf:
        guid = re.search(r'guid="(\{[^}]+\})"', zf.read("modelDescription.xml").decode()).group(1)
    assert guid in proc.stdout

    proc = _kaxan(station, "run", "--test", "--headless", "--duration", "2", "--speed", "0",
                  "--no-instructor", "--no-stream", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert f"thesis test mode ({purelib / 'kaxan' / 'data' / 'fmus' / 'KaxanROV.fmu'})" in proc.stdout
    telemetry = list((tmp_path / "runs").glob("test-*.csv"))
    assert len(telemetry) == 1
    with open(telemetry[0], newline="") as f:
        times = [float(row["time"]) for row in csv.DictReader(line for line in f if not line.startswith("#"))]
    assert len(times) == 201 and times[-1] == pytest.approx(2.0)          # 10 ms steps, t = 0 .. 2 s

    proc = _kaxan(station, "run", "--list", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    listed = re.findall(r"^(scenarios/exercises/\S+\.toml) ", proc.stdout, re.M)
    assert listed == sorted(f"scenarios/exercises/{p.name}"
                            for p in (REPO / "scenarios" / "exercises").glob("*.toml"))

    exercise = "05-soft-landing"
    proc = _kaxan(station, "run", "--scenario", f"scenarios/exercises/{exercise}.toml", "--headless",
                  "--speed", "0", "--pad-script", f"scenarios/pad-scripts/exercises/{exercise}-good.toml",
                  "--no-instructor", "--no-stream", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert re.search(r"^result: PASS", proc.stdout, re.M), proc.stdout[-2000:]
    assert len(list((tmp_path / "runs").glob(f"{exercise}-*_report.html"))) == 1
    recording = next((tmp_path / "runs").glob(f"{exercise}-*[0-9].csv"))
    assert f"scenario=scenarios/exercises/{exercise}.toml " in recording.read_text()   # not site-packages
    elsewhere = tmp_path.parent / "instructor-desk"          # the card rebuilt from another folder
    elsewhere.mkdir()
    proc = _kaxan(station, "report", str(recording), "--no-files", cwd=elsewhere)
    assert proc.returncode == 0 and re.search(r"^result: PASS", proc.stdout, re.M), proc.stderr[-2000:]
    assert "changed since the recording" not in proc.stdout + proc.stderr

    proc = _kaxan(station, "build", cwd=tmp_path)
    assert proc.returncode == 2 and "needs the Modelica sources" in proc.stderr, proc.stderr

    assert sorted(p.name for p in tmp_path.iterdir()) == ["runs"]
    assert _tree(purelib / "kaxan") == before, "a command wrote into the installed package"
