"""What every `kaxan` command does the same way, through one mechanism each (issues 24 and 28):

* the one ending (runner/common/command.py): Ctrl-C exits 130 and SIGTERM 143 -- also when the
  command or a library under it swallowed the signal -- and an error is one line "kaxan VERB:";
* every command's temporary folders are gone after it ends, however it ends (a signal too),
  and nothing of `kaxan validate`'s wine is left in $TMPDIR (runner/common/osutil.py);
* every number on the command line is bounded on both sides, every path is checked (an empty
  name is refused: `--telemetry ''`), every word is not empty (runner/common/cliargs.py);
* every output file gets one mode: what the umask gives, 0644 under 022 (common/outputs.py).

The commands run as a user runs them: `kaxan ...` in a subprocess, in an empty folder, with a
private $TMPDIR.
"""
from __future__ import annotations

import argparse
import contextlib
import math
import os
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import REPO, default_sigint
from kaxan.runner import cli
from kaxan.runner.common import errors
from kaxan.runner.common.command import run_command

KAXAN_FMU = REPO / "fmus" / "KaxanROV.fmu"
MSD_FMU = REPO / "fmus" / "MassSpringDamper.fmu"
pytestmark = pytest.mark.skipif(not (KAXAN_FMU.is_file() and MSD_FMU.is_file()), reason="fmus/*.fmu not built")


def _kaxan() -> list[str]:
    script = Path(sys.executable).with_name("kaxan")
    return [str(script)] if script.is_file() else [sys.executable, "-m", "kaxan.runner.cli"]


@pytest.fixture
def box(tmp_path):
    """An empty work folder and a private $TMPDIR; the environment for a command there."""
    work, tmp = tmp_path / "work", tmp_path / "tmp"
    work.mkdir()
    tmp.mkdir()
    env = dict(os.environ, TMPDIR=str(tmp), KAXAN_INSTRUCTOR_TOKEN="test-token")
    return argparse.Namespace(work=work, tmp=tmp, env=env)


def _left_in(tmp: Path, timeout: float = 5.0) -> list[str]:
    """What is left in ``tmp`` (a sweep's pool workers may need a moment after their parent)."""
    deadline = time.monotonic() + timeout
    while os.listdir(tmp) and time.monotonic() < deadline:
        time.sleep(0.1)
    return sorted(os.listdir(tmp))


# ------------------------------------------------------------------ the one ending, in-process
@pytest.mark.parametrize("signum,status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_the_command_swallowed_still_sets_the_exit_status(signum, status, capfd):
    """A body that catches the KeyboardInterrupt (as a library's catch-all or a ctypes
    callback would) and returns 0, or 130 after a SIGTERM: the status still says what came."""
    def swallowing(returns):
        def body():
            try:
                os.kill(os.getpid(), signum)
                time.sleep(5)
            except KeyboardInterrupt:
                pass
            return returns
        return body

    assert run_command("kaxan test", swallowing(0)) == status
    assert run_command("kaxan test", swallowing(130)) == status
    assert ("terminated" if status == 143 else "interrupted") in capfd.readouterr().err


def test_errors_become_one_line_with_the_command_s_name(capfd):
    def bad_input():
        raise errors.InputError("runs/a.csv: is being written by another process")

    def bug():
        raise ValueError("cannot convert float NaN to integer")

    assert run_command("kaxan run", bad_input) == 2
    assert capfd.readouterr().err == "kaxan run: runs/a.csv: is being written by another process\n"
    assert run_command("kaxan view", bug) == 70          # a bug is never "bad input"
    err = capfd.readouterr().err
    assert err.startswith("kaxan view: internal error: ValueError") and err.count("\n") == 1


# ----------------------------------------------------------- signals to every long command
def _slow_spec(folder: Path) -> Path:
    spec = folder / "slow.toml"
    spec.write_text(f'fmu = "{MSD_FMU}"\nstop_time = 100\nstep = 0.0001\n[vary]\n'
                    'Kp = {from = 1, to = 40, step = 1}\n[[metric]]\nname = "last_value"\nsignal = "x"\n')
    return spec


def _telemetry_rows(path: Path) -> int:
    try:
        return path.read_bytes().count(b"\n")
    except OSError:
        return 0


# command -> (argv in the work folder, "it is running now" test, seconds it may take to stop)
LONG = {
    "run": (lambda w: ["run", "--test", "--headless", "--no-viewer", "--no-stream", "--no-plots",
                       "--no-instructor", "--duration", "60", "--speed", "1", "--telemetry", "t.csv"],
            lambda w, err: _telemetry_rows(w / "t.csv") > 20),
    "sweep": (lambda w: ["sweep", str(_slow_spec(w)), "--workers", "2", "--batch", "1", "--no-progress",
                         "--out", "r/s"],
              lambda w, err: _telemetry_rows(w / "r" / "s.csv") >= 2),
    "sweep-dask": (lambda w: ["sweep", str(_slow_spec(w)), "--dask", "local", "--workers", "2", "--batch", "1",
                              "--no-progress", "--out", "r/d"],
                   lambda w, err: _telemetry_rows(w / "r" / "d.csv") >= 2),
    "validate": (lambda w: ["validate", str(KAXAN_FMU), "--steps", "30000"],
                 lambda w, err: _has_child(w)),
    "table44": (lambda w: ["table44", "--workers", "0", "--stop-time", "3000", "--step", "0.001"],
                lambda w, err: _loaded(w, "_multiarray_umath", 2.0)),
    "calibrate": (lambda w: ["calibrate", "--fit", "heading", "--max-evaluations", "50"],
                  lambda w, err: "heading: Iz=" in err),
    "bench": (lambda w: ["bench", "--only", "fmu_vs_numpy", "--seconds", "100000"],
              lambda w, err: _loaded(w, "KaxanROV", 1.0)),
    "server": (lambda w: ["server", "--db", f"sqlite:///{w / 'records.sqlite'}", "--port", "0", "--quiet"],
               lambda w, err: "kaxan server: http://" in err),
    "compare": (lambda w: ["compare", "--controller", str(REPO / "fmus" / "KaxanAutopilot.fmu")],
                lambda w, err: _after(w, "built-in holds: ", err, 1.0)),
    "claims": (lambda w: ["claims", "--only", "model.parity"],
               lambda w, err: _after(w, "measuring model.parity", err, 1.0)),
}
_PIDS: dict = {}


def _loaded(work: Path, marker: str, then: float) -> bool:
    """The command's process has mapped ``marker`` (a module or an FMU's binary) ``then`` s ago."""
    pid = _PIDS[work]
    try:
        maps = Path(f"/proc/{pid}/maps").read_text()
    except OSError:
        return False
    if marker not in maps:
        return False
    first = _PIDS.setdefault((work, marker), time.monotonic())
    return time.monotonic() - first >= then


def _after(work: Path, marker: str, err: str, then: float) -> bool:
    """The command printed ``marker`` on stderr ``then`` s ago."""
    if marker not in err:
        return False
    first = _PIDS.setdefault((work, marker), time.monotonic())
    return time.monotonic() - first >= then


def _has_child(work: Path) -> bool:
    """`kaxan validate` has started an importer's process (libcosim's child, the C host, ...)."""
    pid = _PIDS[work]
    with contextlib.suppress(OSError):
        return bool(Path(f"/proc/{pid}/task/{pid}/children").read_text().split())
    return False


#: who gets the signal: Ctrl-C in a terminal reaches the whole process group (a sweep's
#: workers, validate's libcosim child, bench's commands); `kill PID` the command only; a
#: service manager stopping it, the group (systemd, docker stop)
SIGNALS = [(signal.SIGINT, "group", 130), (signal.SIGTERM, "process", 143), (signal.SIGTERM, "group", 143)]


def _group_and_default_sigint():
    os.setsid()                    # its own process group, as a terminal's foreground job
    default_sigint()


#: commands whose children are their own processes: the group's SIGTERM reaches those too
CHILDREN = {"sweep", "sweep-dask", "validate", "bench"}
CASES = [pytest.param(c, *sig, id=f"{c}-{name}") for c in LONG
         for sig, name in zip(SIGNALS, ("Ctrl-C", "SIGTERM", "SIGTERM-group"))
         if name != "SIGTERM-group" or c in CHILDREN]


@pytest.mark.parametrize("command,signum,target,status", CASES)
@pytest.mark.slow
def test_every_command_exits_130_on_ctrl_c_and_143_on_sigterm_and_cleans_up(command, signum, target, status, box):
    """The exit status, no traceback, and nothing left in $TMPDIR (a sweep's workers left their
    kaxan-sweep-* folders when Ctrl-C reached them, libcosim its libcosim_*, Dask its
    dask-scratch-space even when nothing went wrong)."""
    argv, running = LONG[command]
    proc = subprocess.Popen(_kaxan() + argv(box.work), cwd=box.work, env=box.env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, preexec_fn=_group_and_default_sigint)
    _PIDS[box.work] = proc.pid
    err_seen = ""
    os.set_blocking(proc.stderr.fileno(), False)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            assert proc.poll() is None, (proc.returncode, proc.communicate())
            with contextlib.suppress(TypeError, OSError):
                err_seen += proc.stderr.read() or ""
            if running(box.work, err_seen):
                break
            time.sleep(0.05)
        else:
            pytest.fail(f"{command} never got going: {err_seen[-2000:]}")
        if target == "group":
            os.killpg(proc.pid, signum)
        else:
            proc.send_signal(signum)
        os.set_blocking(proc.stderr.fileno(), True)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
    err = err_seen + err
    assert proc.returncode == status, (proc.returncode, err[-2000:], out[-2000:])
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err[-3000:]
    word = "terminated" if status == 143 else "interrupted"
    assert err.strip().splitlines()[-1] == word or f"stopped: {word}" in out, err[-2000:] + out[-2000:]
    assert _left_in(box.tmp) == [], "temporary folders left behind"


# ------------------------------------------------------------------- temporary folders
@pytest.mark.parametrize("argv", [
    ["export", "systems/kaxan-tether.xml", "--ssp", "t.ssp", "--fmu", "T.fmu"],
    ["compare", "--controller", "fmus/KaxanAutopilot.fmu", "--no-exercises", "--out", "c"],
    ["claims", "--only", "msd"],
], ids=["export", "compare", "claims"])
@pytest.mark.slow
def test_the_newer_commands_leave_nothing_in_the_temporary_folder(argv, box):
    """What export (the container's build folder), compare (its flights' telemetry) and claims
    (their sweeps) unpack is removed when they end (the shipped files, from an empty folder)."""
    proc = subprocess.run(_kaxan() + argv, cwd=box.work, env=box.env, capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert _left_in(box.tmp) == []


@pytest.mark.slow
def test_validate_leaves_nothing_in_the_temporary_folder(box):
    """Every importer, the win64 binary under wine included: its prefix and its server's
    folder are in the cache folder, not in $TMPDIR (they were kaxan-wine-*, wine-*)."""
    proc = subprocess.run(_kaxan() + ["validate", str(MSD_FMU), "--steps", "20"], cwd=box.work, env=box.env,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    assert "C host (linux64)" in proc.stdout
    assert _left_in(box.tmp) == []


def test_every_temporary_folder_comes_from_the_one_helper():
    """No module makes a temporary folder of its own (it would not be swept after a kill, and
    nothing says it is removed on every way out)."""
    import re
    offenders = []
    for folder in ("runner", "viewer"):
        for path in (REPO / folder).rglob("*.py"):
            if path.name == "osutil.py":
                continue
            for i, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
                if re.search(r"TemporaryDirectory|mkdtemp|gettempdir", line):
                    offenders.append(f"{path.relative_to(REPO)}:{i}: {line.strip()}")
    assert offenders == []


# ------------------------------------------------------------- every number, path and word
def _options():
    """(verb, option or dest, action) of every argument that takes a value, from the parser."""
    parser = cli.build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for verb, p in sub.choices.items():
        for action in p._actions:
            if action.nargs != 0 and not isinstance(action, argparse._SubParsersAction):
                yield verb, (action.option_strings or [action.dest])[0], action


def test_every_argument_has_a_checked_type():
    unchecked = [(v, o) for v, o, a in _options() if a.type in (None, str, float, int, Path)]
    assert unchecked == []


def test_every_number_is_bounded_on_both_sides():
    """`--at 1e308` went through as a finite number and overflowed the timeline (exit 70)."""
    loose = []
    for verb, option, action in _options():
        bounds = getattr(action.type, "bounds", None)
        if getattr(action.type, "__name__", "") in ("number", "integer"):
            if bounds is None or None in bounds or not all(math.isfinite(b) for b in bounds):
                loose.append((verb, option, bounds))
    assert loose == []


#: a path, or an input file that may be a shipped one (cliargs.input_path: the same checks)
PATHS = [(v, o) for v, o, a in _options() if getattr(a.type, "__name__", "") in ("path", "input_path")]
NEEDS = {"validate": [str(MSD_FMU)], "plot": ["t.csv"], "report": ["t.csv"], "sweep": ["s.toml"],
         "export": ["systems/kaxan-tether.xml"]}


def test_the_paths_are_all_there():
    assert {("run", "--telemetry"), ("run", "--fmu"), ("run", "--controller"), ("sweep", "spec"),
            ("plot", "csv"), ("view", "--replay"), ("validate", "fmus"), ("bench", "--json"),
            ("server", "--competences"), ("export", "system"), ("export", "--ssp"), ("export", "--fmu"),
            ("compare", "--fmu"), ("compare", "--out"), ("claims", "--fmu")} <= set(PATHS)


@pytest.mark.parametrize("value", ["", "   ", "a\nb.csv"], ids=["empty", "blank", "newline"])
@pytest.mark.parametrize("verb,option", PATHS, ids=[f"{v}-{o}" for v, o in PATHS])
def test_every_path_refuses_an_empty_or_broken_name(verb, option, value, tmp_path, monkeypatch, capfd):
    """`--telemetry ''` wrote a run into runs/ of the current folder."""
    monkeypatch.chdir(tmp_path)
    if option.startswith("-"):
        argv = [verb, *NEEDS.get(verb, []), option, value]
    else:                                     # the positional itself
        argv = [verb, value]
    assert cli.main(argv) == 2
    err = capfd.readouterr().err
    assert err.startswith(f"kaxan {verb}: ") and err.count("\n") == 1, err
    assert (option if option.startswith("-") else option) in err or "argument" in err, err
    assert os.listdir(tmp_path) == [], "something was written"


# -------------------------------------------------------------------------- file modes
def _outputs_of_every_command(work: Path, env: dict, umask: int, every: bool = True) -> list[Path]:
    """Run the commands that write files, with ``umask``; every file they wrote (not
    ``every``: the run, plot, report card and screenshot only)."""
    def kaxan(*argv):
        proc = subprocess.run(_kaxan() + list(argv), cwd=work, env=env, capture_output=True, text=True,
                              timeout=300, preexec_fn=lambda: os.umask(umask))
        assert proc.returncode == 0, (argv, proc.stderr[-2000:])

    exercise = REPO / "scenarios" / "exercises" / "01-descend-hold.toml"
    kaxan("run", "--scenario", str(exercise), "--headless", "--no-viewer", "--no-stream", "--no-instructor",
          "--speed", "0", "--duration", "2", "--telemetry", "run.csv", "--plots", "plots",
          "--pad-script", str(REPO / "scenarios" / "pad-scripts" / "exercises" / "01-descend-hold-good.toml"))
    kaxan("plot", "run.csv", "--out", "plot")
    kaxan("report", "run.csv", "--out", "report")
    kaxan("view", "--screenshot", "shot.png", "--replay", "run.csv", "--size", "64x64")
    spec = work / "spec.toml"
    if not every:
        return [p for p in work.rglob("*") if p.is_file()]
    spec.write_text(f'fmu = "{MSD_FMU}"\nstop_time = 0.05\nstep = 0.01\n[vary]\nKp = [1, 2]\n'
                    '[[metric]]\nname = "last_value"\nsignal = "x"\n')
    kaxan("sweep", str(spec), "--workers", "0", "--no-progress", "--out", "sweep/s", "--plot")
    kaxan("msd", "--plot", "msd.png")
    kaxan("bench", "--only", "fmu_vs_numpy", "--seconds", "0.1", "--json", "bench.json")
    return [p for p in work.rglob("*") if p.is_file() and p != spec]


@pytest.mark.parametrize("umask", [0o022, 0o077])
@pytest.mark.slow
def test_every_output_file_has_the_mode_the_umask_gives(umask, box, ctx):
    """Screenshots and plot PNGs were 0600 (a private temporary file renamed into place),
    CSVs and report cards 0644."""
    files = _outputs_of_every_command(box.work, box.env, umask, every=umask == 0o022)
    kinds = {p.suffix for p in files}
    assert {".csv", ".png", ".html"} | ({".parquet", ".json"} if umask == 0o022 else set()) <= kinds, kinds
    want = 0o666 & ~umask
    wrong = [(str(p.relative_to(box.work)), oct(stat.S_IMODE(p.stat().st_mode))) for p in files
             if stat.S_IMODE(p.stat().st_mode) != want]
    assert wrong == [], f"expected {oct(want)}"


def test_a_file_name_that_is_not_utf8_is_printed_not_a_crash(box, ctx):
    """Linux file names are bytes: one that is not UTF-8 reaches Python as surrogates, and
    printing it ("wrote ...") in a strict UTF-8 locale was an internal error after the work."""
    name = b"\xfcber.png"
    proc = subprocess.run([os.fsencode(a) for a in _kaxan()] + [b"view", b"--screenshot", name, b"--state",
                                                                 b"x=1", b"--size", b"64x64"],
                          cwd=box.work, env={**box.env, "PYTHONIOENCODING": "utf-8:strict"},
                          capture_output=True, timeout=120)
    assert proc.returncode == 0, proc.stderr.decode(errors="replace")
    assert (os.fsencode(box.work) + b"/" + name) in [os.fsencode(p) for p in box.work.iterdir()]
    assert b"wrote \\udcfcber.png" in proc.stdout
