"""`kaxan validate FMU`: check any FMI 2.0 or 3.0 co-simulation FMU in independent importers.

1. fmpy.validation.validate_fmu: the modelDescription against the FMI schema and rules;
2. fmpy FMU2Slave / FMU3Slave: instantiate, set up, initialise and step it as co-simulation;
3. OSP libcosim (libcosimpy, FMI 2.0): load and step the same FMU, compare outputs with fmpy's;
4. the plain-C host (runner/crosscheck/chost.py): every binary the FMU carries, loaded with
   dlopen(RTLD_NOW) by a process without libm (win64: cross-compiled, under wine64), stepped
   through the FMI C API, outputs compared with fmpy's; with canGetAndSetFMUstate also its
   save/step/restore/step and serialize-into-a-new-instance round trips (bit-identical);
5. the FMU Compliance Checker (../shared/bin/fmuCheck.linux64, FMI 2.0): its warnings and
   errors, co-simulation and model exchange, its trajectory against fmpy's;
6. the Reference-FMUs' fmusim (../shared/bin/fmusim): co-simulation against fmpy, model
   exchange with CVODE against fmpy's co-simulation (loosely: another integrator), and its
   serialized-state round trip (stop half-way with --final-fmu-state-file, go on from it).

Before any importer sees the file, :func:`kaxan.runner.fmi.archive.check_fmu` checks the
archive (no entry may unpack outside its folder: libcosim uses its own unzip), the model
description and the binary (complete ELF, loaded first in a probe process); an FMU that
fails there is one problem and neither importer runs.

Every problem is printed as one plain sentence; the exit status is the number of
problems, at most 255 (exit statuses are 8 bits: 256 problems would read as success).

An importer that is not installed here is skipped with a line saying so.
"""
from __future__ import annotations

import argparse
import csv
import math
import os
import re
import shutil
import subprocess
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from ..common.cliargs import input_path, integer, number
from ..common.config import regular_file
from ..common.errors import InputError
from ..common.osutil import redirected_output, result_of_child, temporary_folder
from ..common.paths import CHECKOUT

DEFAULT_STEPS = 100
# Same FMU, same steps, same (default) tolerance in both importers: outputs should agree closely.
AGREEMENT_RTOL = 1e-9
# fmusim's model exchange integrates with CVODE (tolerance ME_TOLERANCE), not the FMU's own
# Dormand-Prince: it is compared with fmpy's co-simulation at REFERENCE_TOLERANCE, loosely.
ME_TOLERANCE = 1e-8
REFERENCE_TOLERANCE = 1e-10
ME_AGREEMENT = 1e-4
#: the team's tool folder beside a checkout (fmuCheck, fmusim); an installed package: PATH only
SHARED_BIN = CHECKOUT.parent / "shared" / "bin" if CHECKOUT is not None else None


@dataclass
class Report:
    """Problems found, and the output values each importer ended with."""

    problems: list[str] = field(default_factory=list)
    fmpy_outputs: dict[str, float] = field(default_factory=dict)
    cosim_outputs: dict[str, float] = field(default_factory=dict)
    steps: int = 0
    step_size: float = 0.0
    start_values: dict = field(default_factory=dict)        # set before initialisation everywhere
    importers: list[str] = field(default_factory=list)      # what stepped the FMU
    skipped: list[str] = field(default_factory=list)        # "<importer>: skipped (<why>)"
    compared: dict[str, int] = field(default_factory=dict)  # importer -> outputs compared with fmpy
    trajectory: list = field(default_factory=list)          # fmpy's outputs after each step k (t = k h)


def _real_outputs(model_description) -> list:
    """The scalar Real outputs (FMI 3.0 array outputs are not compared)."""
    from ..fmi.session import fmi2_type

    return [v for v in model_description.modelVariables
            if v.causality == "output" and fmi2_type(v.type) == "Real" and not getattr(v, "dimensions", None)]


def _is_fmi3(model_description) -> bool:
    return str(model_description.fmiVersion).startswith("3")


def shared_tool(name: str) -> Path | None:
    """../shared/bin/<name> beside the checkout, else <name> on PATH, else None."""
    candidate = SHARED_BIN / name if SHARED_BIN is not None else None
    if candidate is not None and candidate.is_file() and os.access(candidate, os.X_OK):
        return candidate
    found = shutil.which(name)
    return Path(found) if found else None


def _where(name: str) -> str:
    """Where :func:`shared_tool` looked, for a message."""
    return f"at {SHARED_BIN / name} or on PATH" if SHARED_BIN is not None else "on PATH"


def _compare(report: Report, importer: str, values: dict[str, float], rtol: float = AGREEMENT_RTOL,
             atol: float = 1e-12) -> None:
    """Problems for every output ``importer`` ended with that differs from fmpy's."""
    n = 0
    for name, fmpy_value in report.fmpy_outputs.items():
        value = values.get(name)
        if value is None or not math.isfinite(fmpy_value):
            continue
        n += 1
        if not math.isclose(fmpy_value, value, rel_tol=rtol, abs_tol=atol):
            report.problems.append(f"fmpy and {importer} disagree on output {name} after "
                                   f"{report.steps} steps: {fmpy_value!r} vs {value!r}")
    report.compared[importer] = n


def _step_size(model_description, requested: float | None) -> float:
    if requested:
        return requested
    experiment = model_description.defaultExperiment
    if experiment is not None and experiment.stepSize:
        return float(experiment.stepSize)
    return 0.01


def check_schema(path: Path, report: Report) -> None:
    from fmpy.validation import validate_fmu

    try:
        problems = validate_fmu(str(path))
    except Exception as exc:  # fmpy's validator itself gave up on this file
        problems = [f"the validator failed: {type(exc).__name__}: {exc}"]
    for problem in problems:
        report.problems.append(f"fmpy validation: {problem}")


def run_fmpy(path: Path, model_description, step_size: float, steps: int, report: Report) -> None:
    """Step the FMU with fmpy's FMU2Slave (kaxan.runner.fmi.session) and record its final Real outputs.

    No interface is required (any FMU), no tolerance is set (as libcosim), and the
    communication points are k*h, as in libcosim's fixed-step algorithm.
    """
    from ..fmi.session import FMUInitError, FMUSession, FMUStepError

    if model_description.coSimulation is None:
        report.problems.append("fmpy: the FMU offers no co-simulation interface")
        return
    outputs = [v.name for v in _real_outputs(model_description)]
    try:
        session = FMUSession(path, step_size=step_size, required=None, instance_name="validate",
                             model_description=model_description, default_tolerance=False,
                             start_values=report.start_values)
    except FMUInitError as exc:      # "instantiate failed: ...", "setupExperiment failed: ..."
        report.problems.append(f"fmpy: {exc}")
        return
    except ValueError as exc:        # a --start name or value the model description refuses
        report.problems.append(f"fmpy: {exc}")
        return
    except Exception as exc:         # cannot extract or load the binary
        report.problems.append(f"fmpy: instantiate failed: {exc}")
        return
    with session:
        read = session.reader(outputs)
        report.trajectory = [read() if outputs else []]
        for i in range(steps):
            try:
                session.step()
                report.trajectory.append(read() if outputs else [])
            except FMUStepError as exc:
                report.problems.append(f"fmpy: doStep {i + 1} at t = {exc.time:g} s failed: {exc}")
                return
            except Exception as exc:
                report.problems.append(f"fmpy: doStep {i + 1} at t = {session.time:g} s "
                                       f"failed: {exc}")
                return
        try:
            values = read() if outputs else []
        except Exception as exc:
            report.problems.append(f"fmpy: getReal failed: {exc}")
            return
        report.fmpy_outputs = dict(zip(outputs, values))
        report.importers.append("fmpy")
        bad = [n for n, x in report.fmpy_outputs.items() if not math.isfinite(x)]
        if bad:
            report.problems.append(f"fmpy: outputs not finite after {steps} steps: {', '.join(bad)}")
        try:
            session.terminate()
        except Exception as exc:
            report.problems.append(f"fmpy: terminate failed: {exc}")


def run_libcosim(path: Path, model_description, step_size: float, steps: int,
                 report: Report) -> None:
    """Load and step the FMU in OSP libcosim, in a child process so a crash is a problem too.

    libcosim's logged errors count as problems; its outputs are compared with fmpy's.
    """
    import multiprocessing

    if _is_fmi3(model_description):
        report.skipped.append("libcosim: skipped (FMI 3.0; libcosim loads FMI 1.0 and 2.0 FMUs)")
        return
    context = multiprocessing.get_context("spawn")
    queue = context.Queue()
    outputs = [(v.name, v.valueReference) for v in _real_outputs(model_description)]
    variables = {v.name: v for v in model_description.modelVariables}
    starts = [(variables[n].valueReference, variables[n].type, value)
              for n, value in report.start_values.items() if n in variables]
    # libcosim unpacks the FMU into $TMPDIR (libcosim_<uuid>) and removes it only if the child
    # ends normally: the child's $TMPDIR is a folder of ours, removed whatever ends it (a crash,
    # a Ctrl-C that reached it too)
    with temporary_folder("kaxan-libcosim-") as scratch:
        child = context.Process(target=_libcosim_child,
                                args=(str(path), outputs, step_size, steps, queue, starts, scratch))
        result, timed_out = result_of_child(child, queue, 600.0)
    if timed_out:
        report.problems.append("libcosim: did not finish within 600 s")
        return
    if child.exitcode != 0 or result is None:
        report.problems.append(f"libcosim: the importer crashed (exit code {child.exitcode}) "
                               "while loading or stepping the FMU")
        return
    problems, outputs = result
    report.problems.extend(problems)
    report.cosim_outputs = outputs
    if outputs:
        report.importers.append("libcosim")
    _compare(report, "libcosim", outputs)


def _libcosim_child(path: str, outputs: list[tuple[str, int]], step_size: float, steps: int,
                    queue, starts: list = (), scratch: str | None = None) -> None:
    if scratch is not None:           # before libcosim is loaded: it reads $TMPDIR once
        os.environ["TMPDIR"] = scratch
        tempfile.tempdir = None
    child_report = Report()
    with tempfile.TemporaryFile(mode="w+") as log:
        with redirected_output(log):
            _run_libcosim(path, outputs, step_size, steps, child_report, starts)
        log.seek(0)
        for line in log:
            if "[error]" in line or "[fatal]" in line:
                child_report.problems.append("libcosim reported: " + line.split("]", 2)[-1].strip())
    queue.put((child_report.problems, child_report.cosim_outputs))


def _run_libcosim(path: str, outputs: list[tuple[str, int]], step_size: float, steps: int,
                  report: Report, starts: list = ()) -> None:
    """Load and step the FMU in OSP libcosim and read the given Real outputs."""
    try:
        from libcosimpy.CosimExecution import CosimExecution
        from libcosimpy.CosimObserver import CosimObserver
        from libcosimpy.CosimSlave import CosimLocalSlave
    except ImportError as exc:
        report.problems.append(f"libcosim: libcosimpy is not installed ({exc})")
        return
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

    log_output_level(CosimLogLevel.WARNING)
    nanos = round(step_size * 1e9)
    execution = CosimExecution.from_step_size(step_size=nanos)
    slave = CosimLocalSlave(fmu_path=path, instance_name="validate")
    if not slave.ptr():   # NULL: the FMU did not load or instantiate
        report.problems.append("libcosim: could not load or instantiate the FMU")
        return
    index = execution.add_local_slave(local_slave=slave)
    if index is None or index < 0:
        report.problems.append("libcosim: could not add the FMU to an execution")
        return
    for vr, vtype, value in starts:
        if vtype == "Boolean":
            execution.boolean_initial_value(slave_index=index, variable_reference=vr, value=bool(value))
        elif vtype == "Integer":
            execution.integer_initial_value(slave_index=index, variable_reference=vr, value=int(value))
        else:
            execution.real_initial_value(slave_index=index, variable_reference=vr, value=float(value))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer=observer)
    if not execution.step(step_count=steps):
        report.problems.append(f"libcosim: stepping {steps} steps of {step_size:g} s failed")
        return
    if outputs:
        values = observer.last_real_values(slave_index=index,
                                           variable_references=[vr for _, vr in outputs])
        report.cosim_outputs = {name: x for (name, _), x in zip(outputs, values)}
    bad = [n for n, x in report.cosim_outputs.items() if not math.isfinite(x)]
    if bad:
        report.problems.append(f"libcosim: outputs not finite after {steps} steps: {', '.join(bad)}")


def run_c_host(path: Path, model_description, step_size: float, steps: int, report: Report) -> None:
    """Every binary of the FMU in the plain-C host (win64 under wine64 when installed)."""
    import zipfile

    from . import chost
    from ..build import binaries

    if model_description.coSimulation is None:
        return
    fmi = "3.0" if _is_fmi3(model_description) else "2.0"
    identifier = model_description.coSimulation.modelIdentifier
    with zipfile.ZipFile(path) as zf:
        members = set(zf.namelist())
    state = bool(getattr(model_description.coSimulation, "canGetAndSetFMUstate", False))
    outputs = [v.name for v in _real_outputs(model_description)]
    for name, platform in binaries.PLATFORMS.items():
        label = f"C host ({name})"
        if f"binaries/{platform.folder(fmi)}/{identifier}{platform.suffix}" not in members:
            report.skipped.append(f"{label}: skipped (the FMU has no {platform.folder(fmi)} binary)")
            continue
        if name == "win64" and chost.wine_command() is None:
            report.skipped.append(f"{label}: skipped (wine64 is not installed; Debian package wine64)")
            continue
        try:
            result = chost.run_host(path, steps=2 * (steps // 2) if state else steps, step_size=step_size,
                                    outputs=outputs, platform=name, state=state and steps >= 2,
                                    start_values=report.start_values)
        except chost.HostError as exc:
            if "not found" in str(exc):
                report.skipped.append(f"{label}: skipped ({exc})")
            else:
                report.problems.append(f"{label}: {exc}")
            continue
        if result.libm_before_load == "yes":
            report.problems.append(f"{label}: the host process had libm loaded before the FMU (the check proves nothing)")
        if not result.ok:
            report.problems.append(f"{label}: {result.summary()}")
            continue
        report.importers.append(label)
        if state and steps >= 2:
            if not result.state_identical:
                report.problems.append(f"{label}: save, step, restore, step again did not give bit-identical outputs")
            if not result.serialized_identical:
                report.problems.append(f"{label}: a serialized state restored in a new instance did not continue "
                                       "bit-identically")
        if state and steps % 2:
            continue    # the host stepped an even number of steps: nothing to compare at `steps`
        _compare(report, label, result.outputs)


def _compare_trajectory(report: Report, importer: str, path: Path, step_size: float,
                        rtol: float = AGREEMENT_RTOL, atol: float = 1e-12) -> None:
    """Every row of an importer's CSV (time, outputs) against fmpy's output at that step;
    the worst disagreement, if any, is one problem."""
    names = list(report.fmpy_outputs)
    with open(path, newline="") as f:
        rows = [row for row in csv.reader(f) if row]
    if len(rows) < 2 or not report.trajectory:
        return
    header = [h.strip() for h in rows[0]]
    columns = {n: header.index(n) for n in names if n in header}
    worst, rows_compared = None, 0
    for row in rows[1:]:
        t = _number(row[0])
        k = round(t / step_size) if t is not None else -1
        if not 0 <= k < len(report.trajectory) or abs(k * step_size - t) > 1e-6 * step_size:
            continue
        rows_compared += 1
        for j, name in enumerate(names):
            value = _number(row[columns[name]]) if name in columns else None
            expected = report.trajectory[k][j]
            if value is None or not math.isfinite(expected):
                continue
            excess = abs(value - expected) - (atol + rtol * abs(expected))
            if excess > 0 and (worst is None or excess > worst[0]):
                worst = (excess, name, t, expected, value)
    if worst is not None:
        _, name, t, expected, value = worst
        report.problems.append(f"fmpy and {importer} disagree on output {name} at t = {t:g} s: "
                               f"{expected!r} vs {value!r} (largest disagreement over {rows_compared} "
                               "compared steps)")
    report.compared[f"{importer} steps"] = rows_compared


def _number(cell: str) -> float | None:
    try:
        return float(cell)
    except ValueError:      # an array variable: fmusim writes its elements space-separated
        return None


def _final_values(path: Path) -> dict[str, float]:
    """The last row of an importer's CSV by column name (scalar columns only)."""
    with open(path, newline="") as f:
        rows = [row for row in csv.reader(f) if row]
    if len(rows) < 2:
        return {}
    values = {h.strip(): _number(cell) for h, cell in zip(rows[0], rows[-1])}
    return {name: value for name, value in values.items() if value is not None}


def run_fmucheck(path: Path, model_description, step_size: float, steps: int, report: Report) -> None:
    """The FMU Compliance Checker (FMI Library): warnings and errors in CS and ME, CS trajectory."""
    tool = shared_tool("fmuCheck.linux64")
    if tool is None:
        report.skipped.append(f"fmuCheck: skipped (not found {_where('fmuCheck.linux64')})")
        return
    if _is_fmi3(model_description):
        report.skipped.append("fmuCheck: skipped (FMI 3.0; the FMU Compliance Checker reads FMI 1.0 and 2.0)")
        return
    stop = steps * step_size
    kinds = [k for k, node in (("cs", model_description.coSimulation), ("me", model_description.modelExchange))
             if node is not None]
    causality = {v.name: v.causality for v in model_description.modelVariables}
    inputs = {n: v for n, v in report.start_values.items() if causality.get(n) == "input"}
    comparable = len(inputs) == len(report.start_values)   # fmuCheck sets inputs only (-i CSV)
    if not comparable:
        report.skipped.append("fmuCheck: trajectory not compared (it cannot set the parameter start "
                              "values given; it sets inputs only)")
    for kind in kinds:
        with temporary_folder("kaxan-validate-") as tmp:
            out = Path(tmp) / "out.csv"
            command = [str(tool), "-k", kind, "-l", "3", "-h", repr(step_size), "-s", repr(stop), "-n", "0",
                       "-o", str(out), "-t", tmp]
            if inputs:
                table = Path(tmp) / "inputs.csv"
                names = list(inputs)
                values = [str(int(inputs[n])) if isinstance(inputs[n], bool) else repr(float(inputs[n])) for n in names]
                table.write_text(",".join(["time", *names]) + "\n" + ",".join(["0", *values]) + "\n"
                                 + ",".join([repr(stop), *values]) + "\n")
                command += ["-i", str(table)]
            command.append(str(path))
            try:
                done = subprocess.run(command, capture_output=True, text=True, timeout=300)
            except subprocess.TimeoutExpired:
                report.problems.append(f"fmuCheck ({kind}): did not finish within 300 s")
                continue
            text = done.stdout + done.stderr
            summary = re.search(r"Checker reported:\s*(\d+) Warning\(s\)\s*(\d+) Error\(s\)", text)
            if summary is None:
                report.problems.append(f"fmuCheck ({kind}): no summary (exit status {done.returncode}): "
                                       + " | ".join(text.strip().splitlines()[-3:]))
                continue
            warnings, errors = int(summary.group(1)), int(summary.group(2))
            if warnings or errors or done.returncode:
                lines = [ln.strip() for ln in text.splitlines() if "[WARNING]" in ln or "[ERROR]" in ln or "[FATAL]" in ln]
                report.problems.append(f"fmuCheck ({kind}): {warnings} warning(s), {errors} error(s)"
                                       + (f": {lines[0]}" if lines else ""))
                continue
            report.importers.append(f"fmuCheck ({kind})")
            if kind == "cs" and out.is_file() and comparable:
                _compare(report, "fmuCheck", _final_values(out))
                _compare_trajectory(report, "fmuCheck", out, step_size)


def _fmpy_reference(path: Path, model_description, step_size: float, steps: int, report: Report,
                    tolerance: float) -> dict[str, float]:
    """fmpy's co-simulation outputs after ``steps`` at a tight tolerance ({} if it fails)."""
    from ..fmi.session import FMUSession

    names = [v.name for v in _real_outputs(model_description)]
    try:
        with FMUSession(path, step_size=step_size, required=None, instance_name="reference",
                        model_description=model_description, tolerance=tolerance,
                        start_values=report.start_values) as session:
            for _ in range(steps):
                session.step()
            return dict(zip(names, session.reader(names)()))
    except Exception:
        return {}


def _fmusim(tool: Path, path: Path, out: Path, *args: str) -> tuple[int, str]:
    command = [str(tool), *args, "--output-file", str(out), str(path)]
    try:
        done = subprocess.run(command, capture_output=True, text=True, timeout=300)
    except subprocess.TimeoutExpired:
        return -1, "did not finish within 300 s"
    return done.returncode, (done.stdout + done.stderr).strip()


def run_fmusim(path: Path, model_description, step_size: float, steps: int, report: Report) -> None:
    """Reference-FMUs' fmusim: CS against fmpy, ME with CVODE (loosely), serialized-state round trip."""
    tool = shared_tool("fmusim")
    if tool is None:
        report.skipped.append(f"fmusim: skipped (not found {_where('fmusim')})")
        return
    stop = steps * step_size
    starts = [a for n, v in report.start_values.items()
              for a in ("--start-value", n, str(int(v)) if isinstance(v, (bool, int)) else repr(float(v)))]
    grid = ["--output-interval", repr(step_size), "--stop-time", repr(stop), *starts]
    with temporary_folder("kaxan-validate-") as tmp:
        tmp = Path(tmp)
        if model_description.coSimulation is not None:
            status, text = _fmusim(tool, path, tmp / "cs.csv", "--interface-type", "cs", *grid)
            if status != 0:
                report.problems.append(f"fmusim (cs): exit status {status}: {text.splitlines()[-1] if text else ''}")
            else:
                report.importers.append("fmusim (cs)")
                _compare(report, "fmusim", _final_values(tmp / "cs.csv"))
                _compare_trajectory(report, "fmusim", tmp / "cs.csv", step_size)
                serializable = getattr(model_description.coSimulation, "canSerializeFMUstate", False)
                if serializable and steps >= 2:
                    half = repr((steps // 2) * step_size)
                    first = _fmusim(tool, path, tmp / "first.csv", "--interface-type", "cs", "--output-interval",
                                    repr(step_size), "--stop-time", half, *starts,
                                    "--final-fmu-state-file", str(tmp / "state.bin"))
                    second = _fmusim(tool, path, tmp / "second.csv", "--interface-type", "cs", "--output-interval",
                                     repr(step_size), "--start-time", half, "--stop-time", repr(stop),
                                     "--initial-fmu-state-file", str(tmp / "state.bin"))
                    if first[0] != 0 or second[0] != 0:
                        report.problems.append(f"fmusim: the serialized-state run failed: {(first if first[0] else second)[1]}")
                    else:
                        whole, resumed = _final_values(tmp / "cs.csv"), _final_values(tmp / "second.csv")
                        # fmusim's second run counts its steps from the restored time: the same
                        # points up to rounding of t, hence 1e-9 rather than bit-identical
                        bad = [n for n in whole if n != "time" and not math.isclose(
                            whole[n], resumed.get(n, math.nan), rel_tol=AGREEMENT_RTOL, abs_tol=1e-12)]
                        if bad:
                            report.problems.append(f"fmusim: continuing from the serialized state half-way "
                                                   f"differs from the uninterrupted run in {', '.join(bad)}")
                        else:
                            report.importers.append("fmusim (state file)")
        if model_description.modelExchange is not None:
            status, text = _fmusim(tool, path, tmp / "me.csv", "--interface-type", "me", "--solver", "cvode",
                                   "--tolerance", repr(ME_TOLERANCE), *grid)
            if status != 0:
                report.problems.append(f"fmusim (me, cvode): exit status {status}: "
                                       f"{text.splitlines()[-1] if text else ''}")
            else:
                report.importers.append("fmusim (me, cvode)")
                values = _final_values(tmp / "me.csv")
                reference = _fmpy_reference(path, model_description, step_size, steps, report,
                                            REFERENCE_TOLERANCE)
                bad = [f"{n} ({values[n]:.9g} vs {v:.9g})" for n, v in reference.items() if n in values
                       and abs(values[n] - v) > ME_AGREEMENT * (1.0 + abs(v))]
                if bad:
                    report.problems.append(f"fmusim model exchange (CVODE, tolerance {ME_TOLERANCE:g}) ends far "
                                           f"from fmpy's co-simulation at tolerance {REFERENCE_TOLERANCE:g} in "
                                           f"{', '.join(bad)} (more than {ME_AGREEMENT:g} x (1 + |value|))")


def validate(path: Path, steps: int = DEFAULT_STEPS, step_size: float | None = None,
             start_values: dict | None = None) -> Report:
    """Run every check on one FMU and return what they found (``start_values``: name -> value
    set before initialisation in every importer)."""
    from ..fmi.archive import FMUError, check_fmu

    report = Report(start_values=dict(start_values or {}))
    regular_file(path, InputError, missing="no such FMU", what="FMU")   # bad input, not a finding
    try:
        model_description = check_fmu(path, validate=False)
    except FMUError as exc:          # unsafe, corrupt or unloadable: no importer may see it
        text = str(exc)
        report.problems.append(text[len(f"{path}: "):] if text.startswith(f"{path}: ") else text)
        return report
    check_schema(path, report)
    report.steps = steps
    report.step_size = _step_size(model_description, step_size)
    run_fmpy(path, model_description, report.step_size, steps, report)
    run_libcosim(path, model_description, report.step_size, steps, report)
    run_c_host(path, model_description, report.step_size, steps, report)
    run_fmucheck(path, model_description, report.step_size, steps, report)
    run_fmusim(path, model_description, report.step_size, steps, report)
    return report


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.description = ("Check FMI 2.0 / 3.0 co-simulation FMUs: the FMI schema (fmpy), then "
                          "stepping in fmpy, OSP libcosim, the plain-C host (every binary; win64 "
                          "under wine64), the FMU Compliance Checker and fmusim "
                          "(../shared/bin), whose outputs must agree with fmpy's; importers not "
                          "installed are skipped with a line saying so.")
    parser.epilog = ("exit status: the number of problems found over all FMUs, capped at 255 "
                     "(0 = all clean); 2 bad input, before anything runs (a name that is not a "
                     "file, a --start that no FMU has)")
    from .validate_system import DEFAULT_STEPS as SYSTEM_STEPS, RTOL

    parser.add_argument("fmus", nargs="*", type=input_path, help="FMU files to check "
                        "(fmus/KaxanROV.fmu: the shipped one when there is no such file here)")
    parser.add_argument("--system", action="append", default=[], type=input_path, metavar="FILE",
                        help="a system file, OSP-IS (systems/kaxan-tether.xml) or SSP (.ssp: also in Ecos and FMPy's SSP master): run it in OSP libcosim "
                             "and in the fmpy master (Jacobi coupling) and compare every output and "
                             f"connected input at every step (agreement: {RTOL:g} x (1 + max |value|)); "
                             "repeatable; --start NAME=VALUE may name tether.NAME")
    parser.add_argument("--steps", type=integer(at_least=1, at_most=10_000_000), default=None,
                        help=f"co-simulation steps to take in each importer (default {DEFAULT_STEPS}; "
                             f"with --system {SYSTEM_STEPS})")
    parser.add_argument("--step-size", type=number(above=0, at_most=1e6), default=None,
                        help="communication step [s] (default: the FMU's DefaultExperiment stepSize, else 0.01)")
    parser.add_argument("--start", action="append", default=[], metavar="NAME=VALUE", type=_start_value,
                        help="start value set in every importer before initialisation (repeatable; "
                             "true/false for Booleans), e.g. --start depth_hold=true --start depth_ref=2")


def _start_value(text: str) -> tuple[str, object]:
    name, sep, value = text.partition("=")
    if not sep or not name:
        raise argparse.ArgumentTypeError(f"{text!r}: expected NAME=VALUE")
    if value.lower() in ("true", "false"):
        return name, value.lower() == "true"
    try:
        return name, int(value)          # an integer literal stays one (an Integer variable: a seed)
    except ValueError:
        pass
    try:
        number = float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: the value must be a number, true or false") from None
    if not math.isfinite(number):
        raise argparse.ArgumentTypeError(f"{text!r}: the value must be finite")
    return name, number


def variable_names(path: Path) -> set[str] | None:
    """The variable names of an FMU's model description, or None when it cannot be read (the
    archive check reports that FMU as a problem)."""
    from ..fmi.archive import FMUError, check_fmu

    try:
        return {v.name for v in check_fmu(path, validate=False).modelVariables}
    except FMUError:
        return None


def start_values_for(paths: list[Path], start: dict, system: bool = False) -> dict[Path, tuple[dict, list[str]]]:
    """{path: (the --start values that FMU has, a line for each it has not)}.

    A start value goes to every FMU that has a variable of its name (``kaxan validate
    fmus/*.fmu --start depth_hold=true`` sets it where it exists); a name that none of them
    has is an InputError (a typo), unless a ``--system`` may have it."""
    if not start:
        return {p: ({}, []) for p in paths}
    names = {p: variable_names(p) for p in paths}
    readable = [n for n in names.values() if n is not None]
    if not system and readable:
        unknown = [k for k in start if not any(k in n for n in readable)]
        if unknown:
            raise InputError(f"--start {unknown[0]}: no variable of that name in "
                             f"{', '.join(p.name for p, n in names.items() if n is not None)}")
    out = {}
    for p, n in names.items():
        given = {k: v for k, v in start.items() if n is None or k in n}
        skipped = [f"--start {k}: not set (it has no variable of that name)" for k in start if k not in given]
        out[p] = (given, skipped)
    return out


def main(args: argparse.Namespace) -> int:
    """Every input is checked first (exit 2, one line naming it); then the exit status is the
    number of problems the importers found, at most 255."""
    if not args.fmus and not args.system:
        raise InputError("name FMU files or --system FILE (see kaxan validate --help)")
    if args.system and args.step_size is not None:
        raise InputError(f"--step-size does not apply to --system (the file's BaseStepSize is "
                         f"used: {args.system[0]})")
    for path in args.fmus:                # a missing file, a folder, a device: bad input (exit 2)
        regular_file(path, InputError, missing="no such FMU", what="FMU")
    for path in args.system:
        regular_file(path, InputError, missing="no such system file", what="system file")
    starts = start_values_for(args.fmus, dict(args.start), system=bool(args.system))
    total = 0
    for path in args.system:
        from .validate_system import DEFAULT_STEPS as SYSTEM_STEPS, print_report, validate_system

        report = validate_system(path, args.steps or SYSTEM_STEPS, dict(args.start))
        print_report(report)
        total += len(report.problems)
    for path in args.fmus:
        given, skipped = starts[path]
        report = validate(path, args.steps or DEFAULT_STEPS, args.step_size, given)
        for line in skipped + report.skipped:
            print(f"{path}: {line}")
        for problem in report.problems:
            print(f"{path}: {problem}")
        compared = max((n for k, n in report.compared.items() if not k.endswith(" steps")), default=0)
        trajectories = [k.removesuffix(" steps") for k, n in report.compared.items() if k.endswith(" steps") and n]
        print(f"{path}: {len(report.problems)} problem(s); stepped {report.steps} x "
              f"{report.step_size:g} s in {', '.join(report.importers) or 'no importer'}; "
              f"{compared} output(s) compared with fmpy's"
              + (f", at every step in {' and '.join(trajectories)}" if trajectories else ""))
        total += len(report.problems)
    return min(total, 255)   # exit statuses are 8 bits: 256 problems must not read as 0
