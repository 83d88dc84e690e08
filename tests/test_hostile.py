"""Hostile input against every `kaxan` command (issue 15).

Each case of the tables below runs the real command line (``kaxan.runner.cli.main``, in this
process unless the case could crash it) in an empty work folder with a private $TMPDIR, and
asserts:

* the exit status (2 bad input, 1 model failure; `validate`/`bench`: their problem count),
* one short message that names the culprit (the file, option or address),
* no Python traceback,
* nothing written outside the work folder: the inputs' folder is byte-for-byte unchanged,
  $TMPDIR is empty again (no leaked temporary folders), nothing escaped a zip to /tmp.

The inputs come from tests/hostile_corpus.py, made from the committed files.  Further tests:
a full disk (/dev/full and a small tmpfs filling up mid-run), concurrent writers, a sweep
killed (SIGTERM) and resumed, Ctrl-C early in a run, unresolvable and busy addresses, errors
that must survive pickling, and a diverging model.
"""
from __future__ import annotations

import argparse
import contextlib
import csv
import importlib
import inspect
import os
import pickle
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

import hostile_corpus as hc
from kaxan.runner import cli

REPO = hc.REPO
MSD = hc.MSD_FMU
KAXAN = hc.KAXAN_FMU
AUTOPILOT = REPO / "fmus" / "KaxanAutopilot.fmu"
pytestmark = pytest.mark.skipif(not (MSD.is_file() and KAXAN.is_file()),
                                reason="fmus/*.fmu not built")


# ------------------------------------------------------------------------------- corpus
@pytest.fixture(scope="module")
def corpus(tmp_path_factory) -> dict:
    """Every hostile input, made once, in a folder no case may change."""
    d = tmp_path_factory.mktemp("inputs")
    c: dict = {"dir": d}
    c["fmu"] = {
        "zip-slip": hc.zip_slip(d), "absolute-entry": hc.absolute_entry(d),
        "symlink-entry": hc.symlink_entry(d), "truncated-binary": hc.truncated_binary(d),
        "garbage-binary": hc.garbage_binary(d), "empty-binary": hc.empty_binary(d),
        "no-binary": hc.no_binary(d), "not-a-zip": hc.not_a_zip(d), "empty": hc.empty_file(d),
        "truncated-zip": hc.truncated_zip(d), "no-model-description": hc.no_description(d),
        "malformed-xml": hc.malformed_xml(d), "step-size-0": hc.bad_step_size(d, "0"),
        "step-size-negative": hc.bad_step_size(d, "-1"), "step-size-nan": hc.bad_step_size(d, "nan"),
        "inconsistent-index": hc.inconsistent_index(d), "path-identifier": hc.evil_identifier(d),
        "directory": hc.directory(d, "folder.fmu"), "dev-zero": Path("/dev/zero"),
        "fifo": hc.fifo(d, "fifo.fmu"), "missing": d / "missing.fmu",
    }
    c["toml"] = hc.text_file_classes(d, "cfg")
    c["csv"] = csv_classes(d)
    # a sweep spec per hostile FMU (the FMU is the only thing wrong with it)
    c["fmu_spec"] = {k: hc.write(d, f"spec-{k}.toml", f'fmu = "{p}"\nstop_time = 0.1\nstep = 0.01\n'
                                 '[[metric]]\nname = "last_value"\nsignal = "z"\n')
                     for k, p in c["fmu"].items()}
    c["scenario_file_spec"] = {k: hc.write(d, f"spec-scenario-{k}.toml",
                                           f'fmu = "{MSD}"\nscenario_file = "{p}"\n'
                                           'stop_time = 0.1\nstep = 0.01\n[[metric]]\n'
                                           'name = "last_value"\nsignal = "x"\n')
                               for k, p in c["toml"].items()}
    c["scenario"] = hc.write(d, "ok-scenario.toml", '[scenario]\nname = "ok"\n')
    c["telemetry"] = good_telemetry(d / "run.csv")
    c["msd_spec"] = hc.write(d, "msd.toml", f'fmu = "{MSD}"\nstop_time = 0.05\nstep = 0.01\n'
                             '[vary]\nKp = [100, 200, 300, 400]\n'
                             '[[metric]]\nname = "last_value"\nsignal = "x"\n')
    c["afile"] = hc.write(d, "afile", "a file, not a folder\n")
    return c


def good_telemetry(path: Path, rows: int = 50) -> Path:
    from kaxan.runner.formats.telemetry import COLUMNS, TelemetryWriter

    with TelemetryWriter(path) as tel:
        for k in range(rows):
            tel.write_row([k * 0.01] + [0.0] * (len(COLUMNS) - 1))
    return path


def csv_classes(d: Path) -> dict[str, Path]:
    from kaxan.runner.formats.telemetry import COLUMNS

    header = ",".join(COLUMNS) + "\n"
    row = ",".join(["0.0"] * len(COLUMNS)) + "\n"
    return {
        "binary": hc.write(d, "bin.csv", hc.BINARY),
        "bad-utf8-header": hc.write(d, "latin1.csv", "t\xe9mps,x\n".encode("latin-1")),
        "nul": hc.write(d, "nul.csv", header.encode() + b"\0" * 64 + b"\n"),
        "empty": hc.write(d, "empty.csv", ""),
        "header-only": hc.write(d, "header.csv", header),
        "no-time-column": hc.write(d, "notime.csv", "x,y,z\n1,2,3\n"),
        "short-row": hc.write(d, "short.csv", header + row + "0.0,1.0\n" + row),
        "non-numeric": hc.write(d, "text.csv", header + row.replace("0.0", "abc", 3)),
        "huge-line": hc.write(d, "huge.csv", "time," + "x" * (2 * 1024 * 1024) + "\n0,1\n"),
        "duplicate-columns": hc.write(d, "dupe.csv", "time,x,x\n0,1,2\n"),
        "nan-time": hc.write(d, "nantime.csv", header + row + row.replace("0.0", "nan", 1) + row),
        "nan-rows": hc.write(d, "nanrows.csv", header + row + ",".join(["nan"] * len(COLUMNS)) + "\n" + row),
        "directory": hc.directory(d, "folder.csv"),
        "dev-zero": Path("/dev/zero"),
        "fifo": hc.fifo(d, "fifo.csv"),
        "missing": d / "missing.csv",
    }


class Sandbox:
    def __init__(self, tmp_path: Path):
        self.work = tmp_path / "work"
        self.tmp = tmp_path / "tmp"
        self.work.mkdir()
        self.tmp.mkdir()


@pytest.fixture
def sandbox(tmp_path, monkeypatch) -> Sandbox:
    box = Sandbox(tmp_path)
    monkeypatch.chdir(box.work)
    monkeypatch.setenv("TMPDIR", str(box.tmp))
    monkeypatch.setattr(tempfile, "tempdir", str(box.tmp))
    return box


def _escaped() -> list[str]:
    return [n for n in hc.ESCAPE_NAMES if Path("/tmp", n).exists()]


def check(box: Sandbox, corpus: dict, argv: list, status, culprit: str, capfd, where: str = "err",
          max_lines: int = 3) -> str:
    """Run ``kaxan argv`` in the sandbox and assert everything of the module docstring."""
    before = hc.snapshot(corpus["dir"])
    rc = cli.main([str(a) for a in argv])
    out, err = capfd.readouterr()
    text = err if where == "err" else out
    statuses = status if isinstance(status, (set, tuple)) else {status}
    assert rc in statuses, f"exit {rc}, expected {status}\nstdout: {out[-2000:]}\nstderr: {err[-2000:]}"
    assert "Traceback" not in out + err, err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) <= max_lines, f"more than {max_lines} lines on stderr:\n{err}"
    assert any(culprit in ln for ln in text.splitlines()), f"{culprit!r} not named in:\n{text}"
    if where == "err" and rc != 0:      # the one error line comes from one place: "kaxan VERB: ..."
        assert lines and lines[-1].startswith(f"kaxan {argv[0]}: "), f"not a `kaxan {argv[0]}:` line:\n{err}"
    assert hc.snapshot(corpus["dir"]) == before, "an input was changed or a file was written beside it"
    assert sorted(os.listdir(box.tmp)) == [], f"left in $TMPDIR: {os.listdir(box.tmp)}"
    assert not _escaped(), "a zip entry escaped its folder"
    return text


def _name(p: Path) -> str:
    return "/dev/zero" if str(p) == "/dev/zero" else p.name


# --------------------------------------------------------------------------- FMU x command
FMU_CLASSES = ["zip-slip", "absolute-entry", "symlink-entry", "truncated-binary",
               "garbage-binary", "empty-binary", "no-binary", "not-a-zip", "empty",
               "truncated-zip", "no-model-description", "malformed-xml", "step-size-0",
               "step-size-negative", "step-size-nan", "inconsistent-index", "path-identifier",
               "directory", "dev-zero", "fifo", "missing"]
RUN = ["run", "--test", "--headless", "--no-viewer", "--no-stream", "--no-plots", "--quiet",
       "--duration", "0.05", "--speed", "0", "--telemetry", "t.csv"]


#: not a file at all: bad input for every command (exit 2), `kaxan validate` too (it finds
#: problems in FMUs; a name that is no file is not one)
NOT_A_FILE = ("directory", "dev-zero", "fifo", "missing")


def _fmu_argv(command: str, corpus: dict, kind: str):
    fmu = corpus["fmu"][kind]
    return {
        "run": (RUN + ["--fmu", fmu], 2, "err"),
        "validate": ((["validate", fmu], 2, "err") if kind in NOT_A_FILE else
                     (["validate", fmu], 1, "out")),          # exit status = problems found
        "sweep": (["sweep", corpus["fmu_spec"][kind], "--workers", "0", "--no-progress",
                   "--out", "res/x"], 2, "err"),
        "msd": (["msd", "--fmu", fmu], 2, "err"),
        "table44": (["table44", "--fmu", fmu, "--workers", "0", "--stop-time", "0.05",
                     "--step", "0.01"], 2, "err"),
        "bench": (["bench", "--fmu", fmu, "--only", "fmu_vs_numpy", "--seconds", "0.05"], 1, "out"),
        "run --controller": (RUN + ["--controller", fmu], 2, "err"),
        "compare": (["compare", "--fmu", fmu, "--no-builtin", "--controller", AUTOPILOT, "--no-exercises",
                     "--out", "c"], 2, "err"),
        "compare --controller": (["compare", "--controller", fmu, "--no-exercises", "--out", "c"], 2, "err"),
        "claims": (["claims", "--fmu", fmu, "--only", "data.Iz"], 2, "err"),
        "sweep --controller": (["sweep", corpus["msd_spec"], "--controller", fmu, "--workers", "0",
                                "--no-progress", "--out", "res/x"], 2, "err"),
    }[command]


@pytest.mark.parametrize("kind", FMU_CLASSES)
@pytest.mark.parametrize("command", ["run", "validate", "sweep", "msd", "table44", "bench", "run --controller",
                                     "compare", "compare --controller", "claims", "sweep --controller"])
def test_hostile_fmu(command, kind, corpus, sandbox, capfd):
    argv, status, where = _fmu_argv(command, corpus, kind)
    if kind == "missing" and command == "sweep":
        culprit = "missing.fmu"
    else:
        culprit = _name(corpus["fmu"][kind])
    check(sandbox, corpus, argv, status, culprit, capfd, where)


@pytest.mark.parametrize("kind", ["truncated-binary", "garbage-binary"])
@pytest.mark.parametrize("command", ["run", "validate"])
def test_bad_binary_is_a_message_not_a_crash(command, kind, corpus, sandbox):
    """In a child process of its own: a regression here would be a SIGBUS, not a failure."""
    argv, status, where = _fmu_argv(command, corpus, kind)
    proc = subprocess.run([sys.executable, "-m", "kaxan.runner.cli", *map(str, argv)],
                          capture_output=True, text=True, timeout=120, cwd=sandbox.work,
                          env={**os.environ, "TMPDIR": str(sandbox.tmp)})
    assert proc.returncode == status, (proc.returncode, proc.stderr)
    text = proc.stderr if where == "err" else proc.stdout
    assert "KaxanROV.so" in text and "Traceback" not in proc.stderr
    assert os.listdir(sandbox.tmp) == []


@pytest.mark.parametrize("command", ["run", "validate", "sweep"])
def test_binary_that_crashes_on_instantiate_is_a_message(command, tmp_path):
    """A binary that loads but segfaults in fmi2Instantiate: the probe process takes the hit."""
    fmu = hc.crashing_binary(tmp_path)
    if fmu is None:
        pytest.skip("no C compiler")
    spec = hc.write(tmp_path, "crash.toml", f'fmu = "{fmu}"\nstop_time = 0.1\nstep = 0.01\n'
                    '[[metric]]\nname = "last_value"\nsignal = "x"\n')
    argv = {"run": RUN + ["--fmu", fmu], "validate": ["validate", fmu],
            "sweep": ["sweep", spec, "--workers", "0", "--no-progress", "--out", "r/x"]}[command]
    proc = subprocess.run([sys.executable, "-m", "kaxan.runner.cli", *map(str, argv)],
                          capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert proc.returncode == (1 if command == "validate" else 2), (proc.returncode, proc.stderr)
    text = proc.stdout if command == "validate" else proc.stderr
    assert "crashed" in text and "SIGSEGV" in text and "crashing-so.fmu" in text, text
    assert "Traceback" not in proc.stderr


# ------------------------------------------------------------------------- TOML x reader
TOML_CLASSES = ["binary", "bad-utf8", "nul", "deep", "syntax", "directory", "dev-zero", "fifo",
                "missing", "huge"]


def _toml_argv(reader: str, corpus: dict, kind: str):
    p = corpus["toml"][kind]
    normal = ["run", "--headless", "--no-viewer", "--no-stream", "--no-plots", "--quiet",
              "--duration", "0.05", "--speed", "0", "--telemetry", "t.csv"]
    return {
        "run --scenario": RUN + ["--scenario", p],
        "run --mapping": normal + ["--mapping", p],
        "run --pad-script": normal + ["--pad-script", p],
        "sweep spec": ["sweep", p, "--workers", "0", "--no-progress"],
        "sweep scenario_file": ["sweep", corpus["scenario_file_spec"][kind], "--workers", "0",
                                "--no-progress", "--out", "res/x"],
        "view --scenario": ["view", "--screenshot", "x.png", "--state", "x=1", "--scenario", p],
        "server --competences": ["server", "--db", "sqlite:///records.sqlite", "--port", "0", "--competences", p],
    }[reader]


@pytest.mark.parametrize("kind", TOML_CLASSES)
@pytest.mark.parametrize("reader", ["run --scenario", "run --mapping", "run --pad-script",
                                    "sweep spec", "sweep scenario_file", "view --scenario",
                                    "server --competences"])
def test_hostile_toml(reader, kind, corpus, sandbox, capfd):
    check(sandbox, corpus, _toml_argv(reader, corpus, kind), 2, _name(corpus["toml"][kind]), capfd)


# wrong-typed sections and values: (reader, file text, culprit key)
TYPED = [
    ("run --scenario", "scenario = 5\n", "[scenario]"),
    ("run --scenario", "inputs = [1, 2]\n", "[inputs]"),
    ("run --scenario", "[current]\nschedule = 5\n", "schedule"),
    ("run --scenario", "[current]\nspeed = nan\n", "speed"),
    ("run --scenario", "[gains]\ndepth = 5\n", "gains.depth"),
    ("run --scenario", "parameters = 'x'\n", "[parameters]"),
    ("run --scenario", "[scenario]\nduration = inf\n", "duration"),
    ("run --scenario", "[scenario]\nstep = 1979-05-27\n", "step"),
    ("run --scenario", "[parameters]\nm = 1e300\n", "m = 1e+300"),
    ("run --scenario", "[scenario]\nstep = 1e-300\n", "step"),
    ("run --scenario", "[scenario]\nduration = 1e300\n", "duration"),
    ("run --mapping", "axes = 5\n", "axes"),
    ("run --mapping", "buttons = 'x'\n", "buttons"),
    ("run --mapping", "[axes]\nsurge = 5\n", "[axes] surge"),
    ("run --mapping", "deadzone = nan\n", "deadzone"),
    ("run --pad-script", "event = 5\n", "event"),
    ("run --pad-script", "event = [5]\n", "#1"),
    ("run --pad-script", "[[event]]\nt = nan\nconnect = true\n", "#1"),
    ("run --pad-script", "[[event]]\nt = 0\naxis = 1\nvalue = inf\n", "#1"),
    ("view --scenario", "viewer = 5\n", "[viewer]"),
    ("view --scenario", "[viewer]\nseabed_depth = -1\n", "seabed_depth"),
]


@pytest.mark.parametrize("reader,text,culprit", TYPED, ids=[f"{r}:{t.strip()[:30]}" for r, t, _ in TYPED])
def test_wrong_typed_config(reader, text, culprit, corpus, sandbox, capfd):
    path = sandbox.work / "typed.toml"
    path.write_text(text)
    argv = _toml_argv(reader, corpus, "binary")
    argv[argv.index(corpus["toml"]["binary"])] = path
    err = check(sandbox, corpus, argv, 2, culprit, capfd, max_lines=4)
    assert "typed.toml" in err


# ------------------------------------------------------------------------ sweep specs
SPEC_HEAD = 'fmu = "{msd}"\nstop_time = 0.1\nstep = 0.01\n'
SPEC_METRIC = '[[metric]]\nname = "last_value"\nsignal = "x"\n'
SPECS = [  # (body replacing parts of a good spec, culprit key)
    ("fmu = 5\nstop_time = 1\nstep = 0.1\n" + SPEC_METRIC, "fmu"),
    (SPEC_HEAD + '[vary]\nKp = {{from = 0, to = nan, step = 1}}\n' + SPEC_METRIC, "vary.Kp.to"),
    (SPEC_HEAD + '[vary]\nKp = {{from = 0, to = 1, step = 1e-12}}\n' + SPEC_METRIC, "vary.Kp"),
    (SPEC_HEAD + '[vary]\nKp = {{from = 0, to = 1, num = 1000000000}}\n' + SPEC_METRIC, "vary.Kp.num"),
    (SPEC_HEAD + '[vary]\nKp = {{from = 0, to = 1, num = 1000}}\nKi = {{from = 0, to = 1, num = 1000}}\n'
     'Kd = {{from = 0, to = 1, num = 1000}}\n' + SPEC_METRIC, "vary"),
    ('fmu = "{msd}"\nstop_time = 0.1\nstep = 0.01\nsampling = "random"\nsamples = 10000000000\n'
     'seed = 1\n[vary]\nKp = {{distribution = "uniform", low = 0, high = 1}}\n' + SPEC_METRIC, "samples"),
    ('fmu = "{msd}"\nstop_time = 0.1\nstep = 0.01\nsampling = "random"\nsamples = 3\nseed = -1\n'
     + SPEC_METRIC, "seed"),
    ('fmu = "{msd}"\nstop_time = 25\nstep = inf\n' + SPEC_METRIC, "step"),
    ('fmu = "{msd}"\nstop_time = 25\nstep = 1e-9\n' + SPEC_METRIC, "step"),
    ('fmu = "{msd}"\nstop_time = 0.1\nstep = 0.5\n' + SPEC_METRIC, "step"),
    (SPEC_HEAD + "diverge_limit = nan\n" + SPEC_METRIC, "diverge_limit"),
    (SPEC_HEAD + "diverge_limit = -1\n" + SPEC_METRIC, "diverge_limit"),
    (SPEC_HEAD + "run_timeout = nan\n" + SPEC_METRIC, "run_timeout"),
    (SPEC_HEAD + '[vary]\nKp = ["a", "b"]\n' + SPEC_METRIC, "vary.Kp"),
    (SPEC_HEAD + '[vary]\ncontrollerType = [0.5, 1]\n' + SPEC_METRIC, "vary.controllerType"),
    (SPEC_HEAD + '[start]\nKp = "nothing"\n' + SPEC_METRIC, "start.Kp"),
    (SPEC_HEAD + "event = 5\n" + SPEC_METRIC, "event"),
    (SPEC_HEAD + '[[event]]\ntime = nan\nset = {{F_ext = 1.0}}\n' + SPEC_METRIC, "event[0].time"),
    (SPEC_HEAD + '[[metric]]\nname = "rise_time"\nsignal = "x"\noptions = {{bogus = 1}}\n', "options"),
    (SPEC_HEAD + '[[metric]]\nname = "last_value"\nsignal = "x"\nscale = inf\n', "scale"),
    ('name = "../../escape"\n' + SPEC_HEAD + SPEC_METRIC, "name"),
    (SPEC_HEAD + "batch = true\n" + SPEC_METRIC, "batch"),
    (SPEC_HEAD + 'recording = "fast"\n' + SPEC_METRIC, "recording"),
    (SPEC_HEAD + "recording = [1]\n" + SPEC_METRIC, "recording"),
    (SPEC_HEAD + "[scenario]\nt_off = nan\n" + SPEC_METRIC, "scenario.t_off"),
    (SPEC_HEAD + '[vary]\nKp = {{distribution = "randint", low = 0, high = 1e300}}\n'
     'sampling = "random"\n' + SPEC_METRIC, "vary.Kp"),
]


@pytest.mark.parametrize("body,culprit", SPECS, ids=[c + f"-{i}" for i, (_, c) in enumerate(SPECS)])
def test_hostile_sweep_spec(body, culprit, corpus, sandbox, capfd):
    spec = sandbox.work / "spec.toml"
    spec.write_text(body.format(msd=MSD))
    start = time.monotonic()
    err = check(sandbox, corpus, ["sweep", spec, "--workers", "0", "--no-progress", "--out", "r/x"],
                2, culprit, capfd)
    assert "spec.toml" in err
    assert time.monotonic() - start < 20, "an absurd spec must be refused up front, not tried"
    assert not (sandbox.work / "r").exists() or not list((sandbox.work / "r").iterdir())


# --------------------------------------------------------------------------- CSV x reader
CSV_CLASSES = ["binary", "bad-utf8-header", "nul", "empty", "header-only", "no-time-column",
               "short-row", "non-numeric", "huge-line", "duplicate-columns", "nan-time", "nan-rows",
               "directory", "dev-zero", "fifo", "missing"]


@pytest.mark.parametrize("kind", CSV_CLASSES)
@pytest.mark.parametrize("reader", ["plot", "view --replay"])
def test_hostile_csv(reader, kind, corpus, sandbox, capfd):
    p = corpus["csv"][kind]
    argv = (["plot", p, "--out", "plots"] if reader == "plot" else
            ["view", "--screenshot", "x.png", "--replay", p, "--size", "64x64"])
    check(sandbox, corpus, argv, 2, _name(p), capfd)
    assert not (sandbox.work / "x.png").exists()
    assert not (sandbox.work / "plots").exists() or not list((sandbox.work / "plots").iterdir())


# ------------------------------------------------------------------- every CLI number
def _number_options():
    """(verb, option, nargs) of every float option of every command: from the parser itself."""
    parser = cli.build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    found = []
    for verb, p in sub.choices.items():
        for action in p._actions:
            if getattr(action.type, "__name__", "") == "number" and action.option_strings:
                found.append((verb, action.option_strings[0], action.nargs))
    return found


NEEDS = {"validate": lambda c: [MSD], "plot": lambda c: [c["telemetry"]],
         "sweep": lambda c: [c["msd_spec"]], "export": lambda c: [REPO / "systems" / "kaxan-tether.xml"]}


def test_no_command_takes_a_plain_float():
    """Every float option is a finite number type (cliargs.number); harden() guarantees it."""
    parser = cli.build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    plain = [(verb, a.option_strings) for verb, p in sub.choices.items() for a in p._actions
             if a.type is float]
    assert plain == []
    assert len(_number_options()) >= 20


@pytest.mark.parametrize("value", ["nan", "inf", "-inf", "1e999"])
@pytest.mark.parametrize("verb,option,nargs", _number_options(),
                         ids=[f"{v}{o}" for v, o, _ in _number_options()])
def test_non_finite_cli_numbers(verb, option, nargs, value, corpus, sandbox, capfd):
    values = [value] * (nargs if isinstance(nargs, int) else 1)
    argv = [verb, *NEEDS.get(verb, lambda c: [])(corpus), option, *values]
    check(sandbox, corpus, argv, 2, option, capfd, max_lines=1)


ABSURD = [  # integers and ranges out of bounds
    (["sweep", "{spec}", "--workers", "1000000"], "--workers"),
    (["sweep", "{spec}", "--batch", "0"], "--batch"),
    (["sweep", "{spec}", "--seed", "-1"], "--seed"),
    (["validate", str(MSD), "--steps", "-1"], "--steps"),
    (["validate", str(MSD), "--steps", "1000000000000"], "--steps"),
    (["run", "--step", "1e-300"], "--step"),
    (["run", "--duration", "-1"], "--duration"),
    (["run", "--stream", "127.0.0.1:0"], "--stream"),
    (["run", "--stream", "127.0.0.1:99999"], "--stream"),
    (["view", "--size", "100000x100000"], "--size"),
    (["view", "--screenshot", "x.png", "--replay", "{telemetry}", "--at", "1e308"], "--at"),
    (["view", "--screenshot", "x.png", "--replay", "{telemetry}", "--at", "1e6"], "--at"),
    (["run", "--telemetry", ""], "--telemetry"),
    (["sweep", "{spec}", "--out", ""], "--out"),
    (["plot", ""], "csv"),
    (["table44", "--set", "Z_ww=nan"], "--set Z_ww"),
    (["table44", "--workers", "-3"], "--workers"),
    (["server", "--port", "65536"], "--port"),
    (["server", "--port", "-1"], "--port"),
    (["server", "--host", ""], "--host"),
    (["server", "--db", ""], "--db"),
    (["server", "--competences", ""], "--competences"),
    (["run", "--trainee", ""], "--trainee"),
    (["run", "--trainee", "a\nb"], "--trainee"),
    (["run", "--controller-timeout", "1e9"], "--controller-timeout"),
    (["export", "{system}", "--ssp", ""], "--ssp"),
    (["export", "{system}", "--fmu", "a\tb.fmu"], "--fmu"),
    (["export", ""], "system"),
    (["compare", "--out", ""], "--out"),
    (["claims", "--fmu", ""], "--fmu"),
]


@pytest.mark.parametrize("argv,culprit", ABSURD, ids=[" ".join(a[:1] + a[2:3]) + c for a, c in ABSURD])
def test_absurd_cli_values(argv, culprit, corpus, sandbox, capfd):
    argv = [a.format(spec=corpus["msd_spec"], telemetry=corpus["telemetry"],
                     system=REPO / "systems" / "kaxan-tether.xml") for a in argv]
    check(sandbox, corpus, argv, 2, culprit, capfd, max_lines=1)
    assert os.listdir(sandbox.work) == [], "an output was written (`--telemetry ''` went to runs/)"


# ----------------------------------------------------------------------- output paths
def _outputs(corpus, box):
    afile = corpus["afile"]
    tel = corpus["telemetry"]
    return [
        (RUN[:-1] + ["/dev/full"], "/dev/full"),
        (RUN[:-1] + [afile / "t.csv"], "afile"),
        (RUN[:-1] + [corpus["dir"]], "is a directory"),
        (RUN[:-1] + [KAXAN, "--fmu", KAXAN], "--fmu"),
        (RUN[:-1] + [corpus["scenario"], "--scenario", corpus["scenario"]], "--scenario"),
        (["plot", tel, "--out", afile], "afile"),
        (["plot", tel, "--out", afile / "sub"], "afile"),
        (["sweep", corpus["msd_spec"], "--workers", "0", "--no-progress", "--out", afile / "x"], "afile"),
        (["view", "--screenshot", "/dev/full", "--state", "x=1", "--size", "64x64"], "/dev/full"),
        (["view", "--screenshot", afile / "x.png", "--state", "x=1", "--size", "64x64"], "afile"),
        (["view", "--screenshot", "x.weird", "--state", "x=1", "--size", "64x64"], "x.weird"),
        (["view", "--screenshot", tel, "--replay", tel, "--size", "64x64"], "--replay"),
        (["bench", "--only", "nothing", "--json", "/dev/full"], "/dev/full"),
        (["view", "--screenshots", afile], "afile"),
        (RUN[:-1] + [hc.fifo(box.work, "pipe.csv")], "pipe.csv"),
        (["view", "--screenshot", hc.fifo(box.work, "pipe.png"), "--state", "x=1",
          "--size", "64x64"], "pipe.png"),
        (["export", REPO / "systems" / "kaxan-tether.xml", "--ssp", afile / "t.ssp"], "afile"),
        (["export", REPO / "systems" / "kaxan-tether.xml", "--fmu", "/dev/full/T.fmu"], "/dev/full"),
        (["export", REPO / "systems" / "kaxan-tether.xml", "--fmu", KAXAN], "KaxanROV.fmu"),
        (["compare", "--controller", AUTOPILOT, "--no-exercises", "--out", afile], "afile"),
    ]


@pytest.mark.parametrize("index", range(20))
def test_unwritable_outputs(index, corpus, sandbox, capfd):
    argv, culprit = _outputs(corpus, sandbox)[index]
    check(sandbox, corpus, argv, 2, culprit, capfd)
    assert Path("/dev/full").is_char_device(), "/dev/full must never be replaced by a file"


@pytest.fixture
def tmpfs(tmp_path):
    """A small tmpfs (a disk that fills up), or skip when this machine cannot mount one."""
    mnt = tmp_path / "small-disk"
    mnt.mkdir()
    proc = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=256k", "tmpfs", str(mnt)],
                          capture_output=True, text=True)
    if proc.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {proc.stderr.strip()}")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", "-l", str(mnt)], capture_output=True)


def _remount(mnt: Path, size: str = "8m", ro: bool = False) -> None:
    opts = f"remount,size={size}" + (",ro" if ro else ",rw")
    subprocess.run(["mount", "-o", opts, str(mnt)], check=True, capture_output=True)


def test_disk_filling_mid_run_stops_cleanly_and_keeps_the_rows(tmpfs, corpus, sandbox, capfd):
    from kaxan.runner.formats.telemetry import read_telemetry

    tel = tmpfs / "run.csv"
    check(sandbox, corpus, RUN[:RUN.index("--duration")] + ["--duration", "60", "--speed", "0",
                                                             "--telemetry", tel],
          2, "run.csv", capfd)
    data = read_telemetry(tel)                         # what was flushed is a readable CSV
    assert len(data["time"]) > 100 and data["time"][0] == 0.0


def test_read_only_outputs(tmpfs, corpus, sandbox, capfd):
    _remount(tmpfs, ro=True)
    for argv, culprit in [(RUN[:-1] + [tmpfs / "t.csv"], "t.csv"),
                          (["plot", corpus["telemetry"], "--out", tmpfs / "p"], "small-disk"),
                          (["sweep", corpus["msd_spec"], "--workers", "0", "--no-progress",
                            "--out", tmpfs / "s"], "small-disk"),
                          (["view", "--screenshot", tmpfs / "x.png", "--state", "x=1",
                            "--size", "64x64"], "x.png")]:
        err = check(sandbox, corpus, argv, 2, culprit, capfd)
        assert "Read-only" in err


def test_full_disk_for_plots_leaves_no_partial_file(tmpfs, corpus, sandbox, capfd):
    filler = tmpfs / "filler"
    with contextlib.suppress(OSError), open(filler, "wb") as f:
        f.write(b"\0" * (250 * 1024))
    check(sandbox, corpus, ["plot", corpus["telemetry"], "--out", tmpfs / "plots"], 2, "plots", capfd)
    assert [p.name for p in (tmpfs / "plots").iterdir() if p.name.startswith(".")] == []


def test_sweep_on_a_filling_disk_resumes_without_loss(tmpfs, corpus, sandbox, capfd):
    RUNS = 8000             # ~0.7 MB of results: the 256 KiB disk fills whatever a row's width
    spec = sandbox.work / "many.toml"
    spec.write_text(f'fmu = "{MSD}"\nstop_time = 0.02\nstep = 0.01\n'
                    f'[vary]\nKp = {{from = 1, to = {RUNS}, step = 1}}\n'
                    '[[metric]]\nname = "last_value"\nsignal = "x"\n')
    out = tmpfs / "res"
    argv = ["sweep", spec, "--workers", "0", "--no-progress", "--no-table", "--out", out]
    check(sandbox, corpus, argv, 2, "res.", capfd)
    _remount(tmpfs, "16m")                                     # free space, then continue
    assert cli.main([str(a) for a in argv + ["--resume"]]) == 0
    capfd.readouterr()
    with open(out.with_name("res.csv"), newline="") as f:
        ids = [int(r["run_id"]) for r in csv.DictReader(f)]
    assert sorted(ids) == list(range(RUNS))                    # nothing lost, nothing twice
    # the premise: the whole result is well beyond the 256 KiB the disk had at first
    assert sum(p.stat().st_size for p in tmpfs.iterdir()) > 2 * 256 * 1024


# ------------------------------------------------------------------ damaged journals
@pytest.fixture
def finished_sweep(sandbox, corpus, capfd):
    out = sandbox.work / "res" / "s"
    assert cli.main(["sweep", str(corpus["msd_spec"]), "--workers", "0", "--no-progress",
                     "--out", str(out)]) == 0
    capfd.readouterr()
    return out


DAMAGE = {
    "garbage-line": lambda t: t + "garbage garbage\n",
    "binary-line": lambda t: t + "\x00\x01\x02\xff\n",
    "short-row": lambda t: t.replace(t.splitlines()[2], "1,2"),
    "non-numeric-metric": lambda t: t.replace(t.splitlines()[2], t.splitlines()[2].replace(",ok,", ",ok,", 1)
                                              .split(",", 2)[0] + ",abc," + t.splitlines()[2].split(",", 2)[2]),
    "text-run-id": lambda t: t.replace(t.splitlines()[3], "three," + t.splitlines()[3].split(",", 1)[1]),
    "run-id-out-of-range": lambda t: t + "99," + t.splitlines()[1].split(",", 1)[1] + "\n",
}


@pytest.mark.parametrize("kind", sorted(DAMAGE))
def test_resume_on_a_damaged_journal_loses_nothing(kind, finished_sweep, corpus, sandbox, capfd):
    journal = finished_sweep.with_name("s.csv")
    raw = journal.read_bytes().decode("utf-8", "surrogateescape")
    damaged = DAMAGE[kind](raw)
    journal.write_bytes(damaged.encode("utf-8", "surrogateescape"))
    argv = ["sweep", corpus["msd_spec"], "--workers", "0", "--no-progress", "--out",
            finished_sweep, "--resume"]
    err = check(sandbox, corpus, argv, 0, "s.csv", capfd)
    assert "damaged" in err
    with open(journal, newline="") as f:
        ids = sorted(int(r["run_id"]) for r in csv.DictReader(f))
    assert ids == [0, 1, 2, 3]
    assert journal.with_name("s.csv.damaged").read_bytes() == damaged.encode("utf-8", "surrogateescape")


META = {"list": "[1, 2]", "number": "5", "string": '"x"', "binary": "\x00\xff garbage",
        "empty": ""}


@pytest.mark.parametrize("kind", sorted(META))
def test_resume_with_a_bad_meta_json(kind, finished_sweep, corpus, sandbox, capfd):
    meta = finished_sweep.with_name("s.meta.json")
    meta.write_bytes(META[kind].encode("utf-8", "surrogateescape"))
    check(sandbox, corpus, ["sweep", corpus["msd_spec"], "--workers", "0", "--no-progress",
                            "--out", finished_sweep, "--resume"], 2, "s.meta.json", capfd)


@pytest.mark.parametrize("which", ["s.csv", "s.meta.json", "s.parquet"])
def test_result_path_is_a_directory(which, finished_sweep, corpus, sandbox, capfd):
    target = finished_sweep.with_name(which)
    target.unlink()
    target.mkdir()
    check(sandbox, corpus, ["sweep", corpus["msd_spec"], "--workers", "0", "--no-progress",
                            "--out", finished_sweep, "--resume"], 2, which, capfd)


# ------------------------------------------------------------------------ concurrency
def _kaxan() -> list[str]:
    script = Path(sys.executable).with_name("kaxan")
    return [str(script)] if script.is_file() else [sys.executable, "-m", "kaxan.runner.cli"]


@pytest.mark.slow
def test_second_runner_on_the_same_telemetry_is_refused(sandbox, corpus, capfd):
    from kaxan.runner.formats.telemetry import read_telemetry

    tel = sandbox.work / "same.csv"
    # the first runner flies until it is told to stop (no race against a duration): the second
    # is refused while it writes, and the first's file is complete when it stops
    first = subprocess.Popen(_kaxan() + RUN[:-1] + [str(tel), "--duration", "3600", "--speed", "1"],
                             cwd=sandbox.work, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True, env={**os.environ, "TMPDIR": str(sandbox.work)})
    try:
        deadline = time.monotonic() + 60
        while (not tel.exists() or tel.stat().st_size < 2000) and time.monotonic() < deadline:
            assert first.poll() is None, first.communicate()
            time.sleep(0.05)
        err = check(sandbox, corpus, RUN[:-1] + [tel], 2, "same.csv", capfd)
        assert "another process" in err
        assert first.poll() is None              # still writing: the refusal was the lock's
        first.send_signal(signal.SIGTERM)
    finally:
        out, err = first.communicate(timeout=60)
    assert first.returncode == 143, err
    data = read_telemetry(tel)
    assert f"simulated {data['time'][-1]:.3f} s" in out          # every step that ran is in the file
    assert (data["time"][1:] > data["time"][:-1]).all()


@pytest.mark.slow
def test_second_sweep_on_the_same_out_is_refused(sandbox, corpus, capfd):
    spec = sandbox.work / "slow.toml"
    spec.write_text(f'fmu = "{MSD}"\nstop_time = 2\nstep = 0.0001\n[vary]\nKp = [1, 2, 3, 4, 5, 6]\n'
                    '[[metric]]\nname = "last_value"\nsignal = "x"\n')
    out = sandbox.work / "shared"
    first = subprocess.Popen(_kaxan() + ["sweep", str(spec), "--workers", "1", "--batch", "1",
                                         "--no-progress", "--out", str(out)],
                             cwd=sandbox.work, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True, env={**os.environ, "TMPDIR": str(sandbox.work)})
    try:
        lock = out.with_name("shared.lock")
        deadline = time.monotonic() + 60
        while not lock.exists() and time.monotonic() < deadline:
            assert first.poll() is None, first.communicate()
            time.sleep(0.05)
        err = check(sandbox, corpus, ["sweep", spec, "--workers", "0", "--no-progress", "--out",
                                      out, "--overwrite"], 2, "shared.lock", capfd)
        assert "another" in err
    finally:
        first.communicate(timeout=120)
    assert first.returncode == 0
    with open(out.with_name("shared.csv"), newline="") as f:
        assert sorted(int(r["run_id"]) for r in csv.DictReader(f)) == list(range(6))


@pytest.mark.slow
def test_sigterm_mid_sweep_then_resume(sandbox, corpus, capfd):
    spec = sandbox.work / "slow.toml"
    n = 30
    spec.write_text(f'fmu = "{MSD}"\nstop_time = 1\nstep = 0.0001\n[vary]\n'
                    f'Kp = {{from = 1, to = {n}, step = 1}}\n'
                    '[[metric]]\nname = "last_value"\nsignal = "x"\n')
    out = sandbox.work / "t"
    journal = out.with_name("t.csv")
    proc = subprocess.Popen(_kaxan() + ["sweep", str(spec), "--workers", "1", "--batch", "1",
                                        "--no-progress", "--no-table", "--out", str(out)],
                            cwd=sandbox.work, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env={**os.environ, "TMPDIR": str(sandbox.tmp)})
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        if journal.exists() and journal.read_text().count("\n") >= 4:
            break
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    out_text, err = proc.communicate(timeout=60)
    assert proc.returncode == 143 and "Traceback" not in err, err
    done = journal.read_text().count("\n") - 1
    assert 3 <= done < n
    assert os.listdir(sandbox.tmp) == [], "temporary folders left behind"
    check(sandbox, corpus, ["sweep", spec, "--workers", "0", "--no-progress", "--no-table",
                            "--out", out, "--resume"], 0, "", capfd, where="out")
    with open(journal, newline="") as f:
        assert sorted(int(r["run_id"]) for r in csv.DictReader(f)) == list(range(n))


# -------------------------------------------------------------------------------- signals
def _wait_until_loaded(pid: int, marker: str = "_multiarray_umath", timeout: float = 60) -> None:
    """Until the process has mapped ``marker`` (numpy's core: imported by the command modules
    once `kaxan` is running its main(), not by Python's own start-up)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        with contextlib.suppress(OSError):
            if marker in Path(f"/proc/{pid}/maps").read_text():
                return
        time.sleep(0.002)
    raise AssertionError(f"{marker} never loaded")


@pytest.mark.slow
@pytest.mark.parametrize("delay", [0.0, 0.05, 0.2, 0.5])
def test_ctrl_c_early_is_a_clean_130(delay, sandbox):
    """Ctrl-C while the command still imports its modules and opens the FMU (issue 15: 'the
    first 0.1 s'), timed from the moment the command's modules load, so machine load does
    not move it into Python's own start-up (before any kaxan code runs; Python's to handle)."""
    proc = subprocess.Popen(_kaxan() + RUN + ["--duration", "5", "--speed", "1"],
                            cwd=sandbox.work, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        _wait_until_loaded(proc.pid)
        time.sleep(delay)
    finally:
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, (proc.returncode, err, out)
    assert "Traceback" not in err and "KeyboardInterrupt" not in err
    assert "interrupted" in err or "stopped: interrupted" in out


# -------------------------------------------------------------------------------- network
def test_unresolvable_stream_host(corpus, sandbox, capfd):
    start = time.monotonic()
    check(sandbox, corpus, RUN[:RUN.index("--no-stream")] + RUN[RUN.index("--no-stream") + 1:]
          + ["--stream", "no-such-host.invalid:47800"], 2, "no-such-host.invalid", capfd)
    assert time.monotonic() - start < 15
    assert not (sandbox.work / "t.csv").exists(), "nothing is written before the address is known"


@pytest.mark.parametrize("address", ["busy", "192.0.2.1:47873"])
def test_listen_errors_name_the_address(address, corpus, sandbox, capfd):
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as busy:
        busy.bind(("127.0.0.1", 0))
        if address == "busy":
            address = f"127.0.0.1:{busy.getsockname()[1]}"
        check(sandbox, corpus, ["view", "--listen", address, "--duration", "0.2"], 2, address, capfd)


# ------------------------------------------------------------------ errors and the model
def _kaxan_exceptions():
    import kaxan.runner
    import kaxan.viewer

    seen = []
    for pkg in (kaxan.runner, kaxan.viewer):
        root = Path(pkg.__file__).parent
        for path in root.rglob("*.py"):
            rel = path.relative_to(root).with_suffix("")
            if "assets" in rel.parts or rel.name == "__main__":
                continue
            name = ".".join([pkg.__name__, *[p for p in rel.parts if p != "__init__"]])
            module = importlib.import_module(name)
            for obj in vars(module).values():
                if (inspect.isclass(obj) and issubclass(obj, BaseException)
                        and obj.__module__ == module.__name__ and obj not in seen):
                    seen.append(obj)
    return seen


def test_every_kaxan_error_survives_pickling():
    """A worker's error reaches the parent as itself (issue 15: 'BrokenProcessPool')."""
    classes = _kaxan_exceptions()
    assert len(classes) >= 15
    for cls in classes:
        params = [p for p in inspect.signature(cls.__init__).parameters.values()
                  if p.name != "self" and p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)
                  and p.default is p.empty]
        args = [1.5 if "time" in p.name else 3 if "status" in p.name else f"<{p.name}>"
                for p in params] or ["boom"]
        exc = cls(*args)
        back = pickle.loads(pickle.dumps(exc))
        assert type(back) is cls and str(back) == str(exc), cls
        assert vars(back) == vars(exc), cls


@pytest.mark.slow
def test_worker_errors_reach_the_parent_and_leave_no_temp_folders(corpus, sandbox, capfd):
    import re

    bad = sandbox.work / "guid.fmu"
    hc.rezip(MSD, bad, hc._md(lambda t: re.sub(r'guid="[^"]+"', 'guid="{0-0-0-0-0}"', t, count=1)))
    spec = sandbox.work / "guid.toml"
    spec.write_text(f'fmu = "{bad}"\nstop_time = 0.05\nstep = 0.01\n[vary]\nKp = [1, 2, 3, 4]\n'
                    '[[metric]]\nname = "last_value"\nsignal = "x"\n')
    check(sandbox, corpus, ["sweep", spec, "--workers", "2", "--no-progress", "--out", "r/g"],
          1, "FMUInitError", capfd, where="out")
    out = (sandbox.work / "r" / "g.csv").read_text()
    assert "BrokenProcessPool" not in out and out.count("FMUInitError") == 4


def test_diverging_model_stops_with_exit_1(corpus, sandbox, capfd):
    scenario = sandbox.work / "diverge.toml"
    scenario.write_text("[parameters]\nIx = 1e-6\nK_pdot = 0.0\nK_p = 0.0\nK_pp = 0.0\n")
    argv = RUN[:RUN.index("--quiet")] + RUN[RUN.index("--quiet") + 1:] + ["--scenario", scenario]
    argv[argv.index("0.05")] = "25"
    start = time.monotonic()
    rc = cli.main([str(a) for a in argv])
    out, err = capfd.readouterr()
    assert rc == 1 and "Traceback" not in out + err
    assert "diverging state" in out and "beyond" in out
    assert time.monotonic() - start < 20, "a diverging run must stop, not crawl"


def test_fmu_log_messages_reach_the_step_error():
    """What the FMU logs through its logger callback ends up in the step error.

    The KaxanROV FMU logs only rare integrator failures (substep budget, underflow), so the
    failing fmi2DoStep is played here: it calls the instance's logger exactly as the FMU's C
    code does (through the callbacks structure handed to fmi2Instantiate), then fails."""
    from fmpy.fmi1 import FMICallException

    from kaxan.runner.fmi.session import FMUSession, FMUStepError

    with FMUSession(KAXAN, step_size=0.01) as fmu:
        callbacks = fmu._callback_refs[0]

        def failing_step(component, t, h, no_set_prior):
            callbacks.logger(None, b"kaxan", 3, b"error", b"Co-Simulation substep underflowed")
            return 2                                    # fmi2Discard

        fmu._cfuncs["fmi2DoStep"] = failing_step        # what step() calls in the binary
        with pytest.raises(FMUStepError) as info:
            fmu.step()
    assert "returned Discard" in str(info.value)
    assert "the FMU says: Co-Simulation substep underflowed" in str(info.value)


def test_folders_of_killed_runs_are_cleaned_up(corpus, sandbox, capfd):
    """A SIGKILLed run cannot remove its temporary folders; the next command does."""
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    stale = [sandbox.tmp / f"kaxan-fmu-{dead.pid}-x1", sandbox.tmp / f"kaxan-sweep-fmu-{dead.pid}-x2"]
    for p in stale:
        p.mkdir()
        (p / "left.txt").write_text("by a killed run")
    alive = sandbox.tmp / f"kaxan-fmu-{os.getpid() + 0}-mine"     # a live process: kept
    alive.mkdir()
    assert cli.main([str(a) for a in RUN]) == 0
    assert cli.main(["sweep", str(corpus["msd_spec"]), "--workers", "0", "--no-progress",
                     "--out", "r/s"]) == 0
    capfd.readouterr()
    assert sorted(os.listdir(sandbox.tmp)) == [alive.name]
    alive.rmdir()


@pytest.mark.slow
def test_big_telemetry_memory_does_not_follow_the_file(tmp_path):
    """`kaxan plot` and `kaxan view --replay` stream the CSV: 2e5 rows cost the plot almost
    nothing over 1000 rows, and the replay about 110 bytes a row (float32 signals), where
    reading the whole text took ~2.7 kB a row (issue 15: 2.7 GB for 1e6 rows)."""
    from kaxan.runner.bench import BenchContext, measure_big_telemetry

    rows = 200_000
    f = {k: v for k, (v, _) in measure_big_telemetry(BenchContext(csv_rows=rows)).items()}
    assert f["plot_big_peak_mb"] - f["plot_small_peak_mb"] < 40, f
    assert f["replay_big_peak_mb"] - f["replay_small_peak_mb"] < rows * 160 / 1e6 + 15, f


MISC = [  # other inputs of the commands: (argv, status, culprit)
    (["build", "NoSuchModel"], 2, "NoSuchModel"),
    (["msd", "--fmu", str(KAXAN)], 2, "not the mass-spring-damper FMU"),
    (["view", "--screenshot", "x.png", "--orbit-center", "nan,0,0"], 2, "--orbit-center"),
    (["view", "--screenshot", "x.png", "--state", "x=nan"], 2, "--state"),
    (["view", "--screenshot", "x.png", "--state", "warp=1"], 2, "warp"),
    (["sweep", "{spec}", "--dask", "bogus"], 2, "--dask"),
    (["table44", "--set", "bogus=1", "--workers", "0"], 2, "--set bogus"),
    (["sweep", "{refspec}", "--workers", "0", "--no-progress"], 2, "reference.file"),
    (["run", "--test", "--pad-script", "{scenario}"], 2, "--pad-script"),
    # a mode that ignores an input still checks it (test mode accepted --mapping foo)
    (["run", "--test", "--headless", "--mapping", "foo"], 2, "foo"),
    (["run", "--test", "--headless", "--mapping", "{scenario}"], 2, "ok-scenario.toml"),
    (["instructor", "--connect", "127.0.0.1:{free_port}", "status"], 2, "no run is listening on 127.0.0.1:"),
    (["validate", "{msd}", "--start", "no_such_variable=1"], 2, "--start no_such_variable"),
    (["view", "--screenshot", "x.png", "--replay", "{telemetry}", "--at", "0.5"], 2, "--at 0.5"),
    (["server", "--db", "mysql://nowhere/x", "--port", "0"], 2, "mysql"),
    (["server", "--db", "sqlite:///{afile}/x.sqlite", "--port", "0"], 2, "afile"),
    (["server", "--db", "sqlite:///records.sqlite", "--host", "no-such-host.invalid", "--port", "0"], 2,
     "no-such-host.invalid"),
    (["server", "--db", "sqlite:///records.sqlite", "--host", "0.0.0.0", "--port", "0"], 2, "--add-instructor"),
    (["run", "--test", "--headless", "--server", "http://127.0.0.1:9/"], 2, "--server"),
    (["export", "{scenario}", "--ssp", "x.ssp"], 2, "ok-scenario.toml"),
    (["export", "{system}"], 2, "--ssp"),
    (["export", "{system}", "--ssp", "x.zip"], 2, "x.zip"),
    (["compare", "--no-builtin"], 2, "--controller"),
    (["compare", "--controller", "{msd}", "--no-exercises"], 2, "MassSpringDamper.fmu"),
    (["compare", "--controller", "{autopilot}", "--exercise", "99", "--out", "c"], 2, "99"),
    (["claims", "--only", "no.such.claim"], 2, "no.such.claim"),
    (["build", "--source", "{scenario}", "--model", "A.B"], 2, "--source"),
    (["build", "--source", "{afile}", "--model", "not a class"], 2, "--source"),
]


@pytest.mark.parametrize("argv,status,culprit", MISC, ids=[" ".join(a[:2]) for a, _, _ in MISC])
def test_other_hostile_inputs(argv, status, culprit, corpus, sandbox, capfd):
    ref = sandbox.work / "table.csv"
    ref.write_bytes(b"\xff\xfe binary \x00")
    refspec = sandbox.work / "ref.toml"
    refspec.write_text(f'fmu = "{MSD}"\nstop_time = 0.05\nstep = 0.01\n[[metric]]\n'
                       f'name = "last_value"\nsignal = "x"\n[reference]\nfile = "{ref}"\n')
    with socket.socket() as s:              # a port no run listens on (bound, not listening)
        s.bind(("127.0.0.1", 0))
        argv = [a.format(spec=corpus["msd_spec"], refspec=refspec, scenario=corpus["scenario"],
                         telemetry=corpus["telemetry"], msd=MSD, free_port=s.getsockname()[1],
                         afile=corpus["afile"], system=REPO / "systems" / "kaxan-tether.xml",
                         autopilot=AUTOPILOT)
                for a in argv]
        check(sandbox, corpus, argv, status, culprit, capfd)


def test_zip_bomb_is_refused_from_its_directory(corpus, sandbox, capfd, monkeypatch):
    """The unpacked size is summed from the zip directory before anything is unpacked
    (the limit is lowered here so the test needs only an 8 MiB entry)."""
    from kaxan.runner.fmi import archive

    monkeypatch.setattr(archive, "MAX_UNPACKED_BYTES", 4 * 1024 * 1024)
    bomb = hc.zip_bomb_directory(sandbox.work)
    err = check(sandbox, corpus, RUN + ["--fmu", bomb], 2, "bomb.fmu", capfd)
    assert "zip bomb" in err


# --------------------------------------------------------------------------- SSP x command
SSP_CLASSES = ["zip-slip", "fmu-missing", "source-outside", "missing-variable", "unit-mismatch",
               "connector-unit", "schema", "malformed-ssd", "no-ssd", "not-a-zip", "directory",
               "missing"]


@pytest.fixture(scope="module")
def ssp_corpus(tmp_path_factory) -> dict:
    d = tmp_path_factory.mktemp("hostile-ssp")
    return {"dir": d, "ssp": hc.ssp_classes(d)}


@pytest.mark.parametrize("command", ["run", "export", "validate"])
@pytest.mark.parametrize("kind", SSP_CLASSES)
def test_hostile_ssp(command, kind, ssp_corpus, sandbox, capfd):
    """A bad SSP archive is one line naming the element (and the archive) and exit 2, whatever
    reads it; nothing unpacked is left behind and no entry escapes (the FMU archive rules)."""
    path, culprit = ssp_corpus["ssp"][kind]
    argv = {"run": RUN + ["--system", path], "export": ["export", path, "--ssp", "out.ssp"],
            "validate": ["validate", "--system", path, "--steps", "5"]}[command]
    err = check(sandbox, ssp_corpus, argv, 2, culprit, capfd)
    assert path.name in err, err
    assert not Path("out.ssp").exists()
