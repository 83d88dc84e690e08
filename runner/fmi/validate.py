"""`kaxan validate FMU`: check any FMI 2.0 co-simulation FMU in two independent importers.

1. fmpy.validation.validate_fmu: the modelDescription against the FMI schema and rules;
2. fmpy FMU2Slave: instantiate, set up, initialise and step it as co-simulation;
3. OSP libcosim (libcosimpy): load and step the same FMU, then compare its outputs with fmpy's.

Before either importer sees the file, :func:`kaxan.runner.fmi.archive.check_fmu` checks the
archive (no entry may unpack outside its folder: libcosim uses its own unzip), the model
description and the binary (complete ELF, loaded first in a probe process); an FMU that
fails there is one problem and neither importer runs.

Every problem is printed as one plain sentence; the exit status is the number of
problems, at most 255 (exit statuses are 8 bits: 256 problems would read as success).
"""
from __future__ import annotations

import argparse
import math
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from ..common.cliargs import integer, number
from ..common.osutil import redirected_output

DEFAULT_STEPS = 100
# Same FMU, same steps, same (default) tolerance in both importers: outputs should agree closely.
AGREEMENT_RTOL = 1e-9


@dataclass
class Report:
    """Problems found, and the output values each importer ended with."""

    problems: list[str] = field(default_factory=list)
    fmpy_outputs: dict[str, float] = field(default_factory=dict)
    cosim_outputs: dict[str, float] = field(default_factory=dict)
    steps: int = 0
    step_size: float = 0.0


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
    from .session import FMUInitError, FMUSession, FMUStepError

    if model_description.coSimulation is None:
        report.problems.append("fmpy: the FMU offers no co-simulation interface")
        return
    outputs = [v.name for v in model_description.modelVariables
               if v.causality == "output" and v.type == "Real"]
    try:
        session = FMUSession(path, step_size=step_size, required=None, instance_name="validate",
                             model_description=model_description, default_tolerance=False)
    except FMUInitError as exc:      # "instantiate failed: ...", "setupExperiment failed: ..."
        report.problems.append(f"fmpy: {exc}")
        return
    except Exception as exc:         # cannot extract or load the binary
        report.problems.append(f"fmpy: instantiate failed: {exc}")
        return
    with session:
        read = session.reader(outputs)
        for i in range(steps):
            try:
                session.step()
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

    context = multiprocessing.get_context("spawn")
    queue = context.Queue()
    outputs = [(v.name, v.valueReference) for v in model_description.modelVariables
               if v.causality == "output" and v.type == "Real"]
    child = context.Process(target=_libcosim_child, args=(str(path), outputs, step_size, steps, queue))
    child.start()
    child.join(timeout=600)
    if child.is_alive():
        child.kill()
        report.problems.append("libcosim: did not finish within 600 s")
        return
    if child.exitcode != 0 or queue.empty():
        report.problems.append(f"libcosim: the importer crashed (exit code {child.exitcode}) "
                               "while loading or stepping the FMU")
        return
    problems, outputs = queue.get()
    report.problems.extend(problems)
    report.cosim_outputs = outputs
    for name, fmpy_value in report.fmpy_outputs.items():
        cosim_value = outputs.get(name)
        if cosim_value is None or not math.isfinite(fmpy_value):
            continue
        if not math.isclose(fmpy_value, cosim_value, rel_tol=AGREEMENT_RTOL, abs_tol=1e-12):
            report.problems.append(f"fmpy and libcosim disagree on output {name} after {steps} "
                                   f"steps: {fmpy_value!r} vs {cosim_value!r}")


def _libcosim_child(path: str, outputs: list[tuple[str, int]], step_size: float, steps: int,
                    queue) -> None:
    child_report = Report()
    with tempfile.TemporaryFile(mode="w+") as log:
        with redirected_output(log):
            _run_libcosim(path, outputs, step_size, steps, child_report)
        log.seek(0)
        for line in log:
            if "[error]" in line or "[fatal]" in line:
                child_report.problems.append("libcosim reported: " + line.split("]", 2)[-1].strip())
    queue.put((child_report.problems, child_report.cosim_outputs))


def _run_libcosim(path: str, outputs: list[tuple[str, int]], step_size: float, steps: int,
                  report: Report) -> None:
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


def validate(path: Path, steps: int = DEFAULT_STEPS, step_size: float | None = None) -> Report:
    """Run all three checks on one FMU and return what they found."""
    from .archive import FMUError, check_fmu

    report = Report()
    if not path.is_file() and not path.exists():
        report.problems.append(f"{path}: no such file")
        return report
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
    return report


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.description = ("Check FMI 2.0 co-simulation FMUs: the FMI schema (fmpy), then "
                          "stepping in fmpy and in OSP libcosim, whose outputs must agree.")
    parser.epilog = ("exit status: the number of problems found over all FMUs, capped at 255 "
                     "(0 = all clean)")
    parser.add_argument("fmus", nargs="+", type=Path, help="FMU files to check")
    parser.add_argument("--steps", type=integer(at_least=1, at_most=10_000_000), default=DEFAULT_STEPS,
                        help=f"co-simulation steps to take in each importer (default {DEFAULT_STEPS})")
    parser.add_argument("--step-size", type=number(above=0, at_most=1e6), default=None,
                        help="communication step [s] (default: the FMU's DefaultExperiment stepSize, else 0.01)")


def main(args: argparse.Namespace) -> int:
    total = 0
    for path in args.fmus:
        report = validate(path, args.steps, args.step_size)
        for problem in report.problems:
            print(f"{path}: {problem}")
        compared = len(set(report.fmpy_outputs) & set(report.cosim_outputs))
        print(f"{path}: {len(report.problems)} problem(s); stepped {report.steps} x "
              f"{report.step_size:g} s in fmpy and libcosim, {compared} output(s) compared")
        total += len(report.problems)
    return min(total, 255)   # exit statuses are 8 bits: 256 problems must not read as 0
