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
import signal
import subprocess
import sys
import sysconfig
import time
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


def test_dask_workers_of_a_station_run_the_checkouts_sweep(station, tmp_path):
    """A Dask scheduler and two workers started in an empty folder from the station (the
    wheel's package only: no checkout on their path) run sweeps sent by this checkout's client
    (`--dask SCHEDULER.json`): the FMU, and a system's FMUs, travel with the job (the workers
    open the bytes they were sent), and the rows are those of the local process pool."""
    from kaxan.runner.sweep.backends import DaskBackend, make_backend
    from kaxan.runner.sweep.engine import run_sweep
    from kaxan.runner.sweep.spec import load_spec

    bin_dir, purelib = station
    python = str(bin_dir / "python")
    folder = tmp_path / "worker-station"
    folder.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    scheduler_file = folder / "scheduler.json"
    started = []
    try:
        started.append(subprocess.Popen(
            [python, "-m", "dask", "scheduler", "--host", "127.0.0.1", "--port", "0",
             "--dashboard-address", "127.0.0.1:0", "--scheduler-file", str(scheduler_file)],
            cwd=folder, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True))
        deadline = time.monotonic() + 120
        while not scheduler_file.is_file() and time.monotonic() < deadline:
            assert started[0].poll() is None, started[0].stderr.read().decode()[-2000:]
            time.sleep(0.2)
        started.append(subprocess.Popen(
            [python, "-m", "dask", "worker", "--scheduler-file", str(scheduler_file), "--nworkers", "2",
             "--nthreads", "1", "--host", "127.0.0.1", "--no-dashboard",
             "--local-directory", str(folder / "dask-scratch")],
            cwd=folder, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True))
        backend = DaskBackend(str(scheduler_file))
        try:
            backend.client.wait_for_workers(2, timeout=120)
            # the workers' package is the station's, their folder the empty one, no checkout in sight
            where = backend.client.run(lambda: (__import__("kaxan.runner").runner.__file__, os.getcwd(), sys.path))
            assert len(where) == 2
            for module, cwd, path in where.values():
                assert Path(module).is_relative_to(purelib / "kaxan") and Path(cwd) == folder, (module, cwd)
                assert not any(p and Path(p).resolve() == REPO for p in path), path
            spec = tmp_path / "remote.toml"
            spec.write_text(f'fmu = "{REPO / "fmus" / "MassSpringDamper.fmu"}"\nstop_time = 1.0\nstep = 0.001\n'
                            '[start]\ncontrollerType = 3\n[vary]\nKp = [200, 350]\nKd = [30, 50]\nKi = [0, 300]\n'
                            '[[metric]]\nname = "overshoot"\nsignal = "x"\nsetpoint = "x_d"\n'
                            '[[metric]]\nname = "iae"\nsignal = "x"\nsetpoint = "x_d"\n')
            system = tmp_path / "tether.toml"
            system.write_text(f'system = "{REPO / "systems" / "kaxan-tether.xml"}"\nstop_time = 1.0\nstep = 0.01\n'
                              '[start]\nV1_cmd = 4.0\n[vary]\n"tether.EA" = [5e4, 2e5]\n'
                              '[[metric]]\nname = "last_value"\ncolumn = "x_end"\nsignal = "x"\n'
                              '[[metric]]\nname = "last_value"\ncolumn = "tension_end"\nsignal = "tether.tension_rov"\n')
            remote = {p.stem: run_sweep(load_spec(p), tmp_path / f"remote-{p.stem}", backend, progress=False)
                      for p in (spec, system)}
            opened = backend.client.run(lambda: sorted(
                str(getattr(w.fmu, "path", None) or getattr(getattr(w.fmu, "system", None), "path", ""))
                for w in __import__("kaxan.runner.sweep.worker").runner.sweep.worker._SESSIONS.values()))
        finally:
            backend.close()
    finally:
        for proc in reversed(started):           # the workers, then the scheduler: ours only
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGTERM)
                try:
                    proc.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    os.killpg(proc.pid, signal.SIGKILL)
                    proc.wait(timeout=30)
    # each worker opened what it was sent, in its own scratch folder, never the checkout's files
    paths = [p for answer in opened.values() for p in answer]
    assert paths and all(not Path(p).is_relative_to(REPO) for p in paths), paths
    assert any(p.endswith("model.fmu") for p in paths) and any(p.endswith("system.xml") for p in paths), paths
    for name, path in (("remote", spec), ("tether", system)):
        pool = make_backend(2)
        try:
            local = run_sweep(load_spec(path), tmp_path / f"local-{name}", pool, progress=False)
        finally:
            pool.close()
        assert local.counts == remote[name].counts == {"ok": len(local.rows)}
        assert _same_rows(local.rows) == _same_rows(remote[name].rows)
    assert len({r["worker"] for r in remote["remote"].rows}) == 2         # both workers ran


def _same_rows(rows):
    return [{k: v for k, v in r.items() if k not in ("wall_time", "worker")} for r in rows]
