"""`kaxan validate --system FILE`: one system file in OSP libcosim (and, for an SSP archive, in
Ecos and FMPy's SSP master: :mod:`.ssp_tools`) and in the fmpy master.

libcosim (libcosimpy ``CosimExecution.from_osp_config_file``) reads the same
``OspSystemStructure.xml`` as :mod:`kaxan.runner.fmi.system` and runs its fixed-step algorithm,
which is Jacobi coupling: every FMU steps from t with the others' outputs of t, the outputs read
right after the step, before any input changes. The fmpy master runs the file with
``coupling="jacobi"`` and no tolerance (``default_tolerance=False``: libcosim calls
fmi2SetupExperiment with toleranceDefined = false). Both record every scalar Real output and
every connected input of every simulator after each step, at the same instant (before the
exchange; libcosim's time-series observer, :attr:`CoSimulation.observer` here), and the
trajectories are compared.

An SSP archive (``.ssp``) runs in libcosim through ``CosimExecution.from_ssp_file`` (its SSP
reader), in Ecos and in FMPy; with ``--start`` values the archive is first written again
with them (:func:`kaxan.runner.fmi.ssp.write_ssp`), so every tool reads the same file.  Each
tool is compared with the fmpy master run by its own rule (:mod:`.ssp_tools`: FMPy starts the
connected inputs at 0) and must agree within the same tolerance.

Tolerance. The two masters do not hand the FMUs bit-identical communication points: libcosim
counts time in integer nanoseconds (t_k = k * 10^7 ns), the fmpy master in doubles (t0 + k h).
rumoca's FMUs integrate each step with error-controlled Dormand-Prince substeps (local error
<= tol (1 + |y|), tol = 10^-6 when the importer defines none), and the substep sequences
diverge from the last bit on: each trajectory carries its own integration error of the order
of tol. A variable agrees when its largest difference over the run stays within
``RTOL * (1 + max |value|)`` with RTOL = 10^-4 = 100 tol: a hundred local errors of tolerance
size, far below any coupling effect (one communication step of lag moves the vehicle by
h u ~ 7 mm at 0.7 m/s; coupling errors are in the 10^-3..10^-2 of kaxan bench).
"""
from __future__ import annotations

import math
import multiprocessing
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from ..common.osutil import redirected_output, result_of_child, temporary_folder

#: tol = 10^-6 (rumoca's default when toleranceDefined = false) times 100: see the module docstring
RTOL = 1e-4
DEFAULT_STEPS = 2000
LIBCOSIM_TIMEOUT = 600.0


@dataclass
class Variable:
    simulator: str
    name: str
    reference: int
    connected_input: bool = False

    @property
    def label(self) -> str:
        return f"{self.simulator}.{self.name}"


@dataclass
class SystemReport:
    """What ``validate_system`` found: problems, the worst differences, what ran."""

    path: Path
    steps: int = 0
    step_size: float = 0.0
    problems: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    compared: int = 0
    #: libcosim's (variable label, max |difference|, its allowance, time of the max [s]), worst
    #: ratio first
    worst: list[tuple[str, float, float, float]] = field(default_factory=list)
    #: the same for each tool that ran: {"libcosim": [...], "Ecos": [...], "FMPy": [...]}
    worst_by_tool: dict = field(default_factory=dict)
    #: variables compared per tool
    compared_by_tool: dict = field(default_factory=dict)
    #: the fmpy master's trajectories {label: [value after step 0..steps]}
    master: dict = field(default_factory=dict)


def _variables(system) -> list[Variable]:
    """Every scalar Real output and every connected input of every simulator."""
    from ..fmi.archive import read_model
    from ..fmi.session import fmi2_type

    inputs = {c.target for c in system.connections}
    out = []
    for sim in system.simulators:
        md = read_model(sim.source)
        for v in md.modelVariables:
            if fmi2_type(v.type) != "Real" or getattr(v, "dimensions", None):
                continue
            connected = (sim.name, v.name) in inputs
            if v.causality == "output" or connected:
                out.append(Variable(sim.name, v.name, v.valueReference, connected))
    return out


def _split_starts(system, start_values: dict) -> list[tuple[str, str, object]]:
    """(simulator, variable, value); an unqualified name belongs to the first simulator."""
    names = {s.name for s in system.simulators}
    out = []
    for name, value in start_values.items():
        sim, dot, var = name.partition(".")
        out.append((sim, var, value) if dot and sim in names else (system.simulators[0].name, name, value))
    return out


def run_master(system, variables: list[Variable], steps: int, start_values: dict,
               coupling: str = "jacobi", initial_exchange: bool = True, after_exchange: bool = False):
    """The fmpy master's trajectories: {label: [value at step 0..steps]}, sampled where
    libcosim's observer samples (after the step, before the exchange), or ``after_exchange``
    (an output with direct feedthrough then reflects the new inputs: Ecos)."""
    from ..fmi.system import CoSimulation

    labels = [v.label for v in variables]
    rows = []
    # inputs held over a step (no ramps into an FMU that can interpolate them): what the tools do
    with CoSimulation(system, coupling=coupling, default_tolerance=False, match_initial=False,
                      start_values=start_values, initial_exchange=initial_exchange,
                      interpolate_inputs=False) as sim:
        read = sim.reader(labels)
        rows.append(read())
        if not after_exchange:
            sim.observer = lambda s: rows.append(read())
        for _ in range(steps):
            sim.step()
            if after_exchange:
                rows.append(read())
    return {v.label: [row[i] for row in rows] for i, v in enumerate(variables)}


def run_libcosim(system, variables: list[Variable], steps: int, start_values: dict, report: SystemReport,
                 path=None):
    """libcosim's trajectories in a child process (a crash there is a problem, not ours);
    ``path``: the file it reads (default the system's own; an SSP archive through its SSP reader)."""
    context = multiprocessing.get_context("spawn")
    queue = context.Queue()
    starts = _split_starts(system, start_values)
    child = context.Process(target=_libcosim_child,
                            args=(str(path or system.path), [(v.simulator, v.name, v.label) for v in variables],
                                  steps, starts, queue))
    result, timed_out = result_of_child(child, queue, LIBCOSIM_TIMEOUT)
    if timed_out and result is None:
        report.problems.append(f"libcosim: did not finish {steps} steps within {LIBCOSIM_TIMEOUT:g} s")
        return None
    if result is None:
        report.problems.append(f"libcosim: the importer crashed (exit code {child.exitcode}) "
                               "while loading or stepping the system")
        return None
    problems, skipped, series = result
    report.problems.extend(problems)
    report.skipped.extend(skipped)
    return series


def _libcosim_child(path: str, variables, steps: int, starts, queue) -> None:
    problems, skipped, series = [], [], None
    with tempfile.TemporaryFile(mode="w+") as log:
        with redirected_output(log):
            try:
                series = _run_libcosim(path, variables, steps, starts, problems, skipped)
            except Exception as exc:  # an error of libcosimpy's: reported, not a crash
                problems.append(f"libcosim: {type(exc).__name__}: {exc}")
        log.seek(0)
        for line in log:
            if "[error]" in line or "[fatal]" in line:
                problems.append("libcosim reported: " + line.split("]", 2)[-1].strip())
    queue.put((problems, skipped, series))


def _run_libcosim(path: str, variables, steps: int, starts, problems: list, skipped: list):
    try:
        from libcosimpy.CosimEnums import CosimVariableType
        from libcosimpy.CosimExecution import CosimExecution
        from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
        from libcosimpy.CosimObserver import CosimObserver
    except ImportError as exc:
        skipped.append(f"libcosim: skipped (libcosimpy is not installed: {exc})")
        return None
    log_output_level(CosimLogLevel.WARNING)
    if path.lower().endswith(".ssp"):
        execution = CosimExecution.from_ssp_file(ssp_path=path)
    else:
        execution = CosimExecution.from_osp_config_file(osp_path=path)
    index = {}
    refs: dict[str, dict[str, tuple[int, object]]] = {}
    for sim in {s for s, _, _ in variables} | {s for s, _, _ in starts}:
        i = execution.slave_index_from_instance_name(sim)
        if i is None or i < 0:
            problems.append(f"libcosim: no simulator {sim!r} in the execution it built from the file")
            return None
        index[sim] = i
        refs[sim] = {(v.name.decode() if isinstance(v.name, bytes) else v.name): (v.reference, v.type)
                     for v in execution.slave_variables(i)}
    for sim, name, value in starts:
        ref, vtype = refs[sim].get(name, (None, None))
        if ref is None:
            problems.append(f"libcosim: {sim} has no variable {name!r} (--start)")
            return None
        if isinstance(value, bool):
            execution.boolean_initial_value(slave_index=index[sim], variable_reference=ref, value=value)
        elif vtype == CosimVariableType.INTEGER:
            execution.integer_initial_value(slave_index=index[sim], variable_reference=ref, value=int(value))
        else:
            execution.real_initial_value(slave_index=index[sim], variable_reference=ref, value=float(value))
    observer = CosimObserver.create_time_series()
    execution.add_observer(observer=observer)
    for sim, name, _ in variables:
        observer.start_time_series(slave_index=index[sim], value_reference=refs[sim][name][0],
                                   variable_type=CosimVariableType.REAL)
    if not execution.step(step_count=steps):
        problems.append(f"libcosim: stepping {steps} steps failed")
        return None
    series = {}
    for sim, name, label in variables:
        _, step_numbers, values = observer.time_series_real_samples(
            slave_index=index[sim], value_reference=refs[sim][name][0], from_step=0, sample_count=steps + 1)
        series[label] = (list(step_numbers), list(values))
    return series


def validate_system(path: str | Path, steps: int = DEFAULT_STEPS, start_values: dict | None = None,
                    rtol: float = RTOL, coupling: str = "jacobi") -> SystemReport:
    """Run the system file in libcosim (and an SSP archive in Ecos and FMPy) and in the fmpy
    master and compare (module docstring); ``coupling`` of the master: "jacobi", the tools'
    algorithm (another one should disagree).  A malformed file raises
    :class:`~kaxan.runner.fmi.system.SystemStructureError`."""
    from ..fmi.session import FMUParameterError
    from ..fmi.ssp import is_ssp
    from ..fmi.system import SystemStructureError, load_system

    from . import ssp_tools

    system = load_system(path)
    start_values = dict(start_values or {})
    report = SystemReport(Path(path), steps=steps, step_size=system.step_size)
    variables = _variables(system)
    try:
        master = report.master = run_master(system, variables, steps, start_values, coupling)
    except (FMUParameterError, SystemStructureError) as exc:
        said = str(exc)     # the file's own errors name it already
        raise SystemStructureError(said if said.startswith(f"{system.path}:") else f"{path}: {said}") from None
    with temporary_folder("kaxan-validate-") as tmp:
        archive = None
        if is_ssp(path):
            archive = _with_starts(system, start_values, Path(tmp)) if start_values else Path(path)
        try:
            import libcosimpy  # noqa: F401
        except ImportError as exc:
            report.skipped.append(f"libcosim: skipped (libcosimpy is not installed: {exc})")
        else:
            series = run_libcosim(system, variables, steps, {} if archive else start_values, report, archive)
            if series is not None:
                _compare("libcosim", series, master, variables, system, rtol, coupling, report)
                report.worst = report.worst_by_tool["libcosim"]
        if archive is None:
            return report
        outputs = [v for v in variables if not v.connected_input]
        for tool in ("Ecos", "FMPy"):
            why = ssp_tools.available(tool)
            if why:
                report.skipped.append(why)
                continue
            series = ssp_tools.run(tool, str(archive), [(v.simulator, v.name, v.label) for v in outputs],
                                   steps, system.step_size, report.problems)
            if series is None:
                continue
            reference = run_master(system, variables, steps, start_values, coupling,
                                   initial_exchange=tool != "FMPy", after_exchange=tool == "Ecos")
            _compare(tool, series, reference, outputs, system, rtol, coupling, report)
    return report


def _with_starts(system, start_values: dict, folder: Path) -> Path:
    """The SSP of ``system`` with ``start_values`` among its initial values, in ``folder``."""
    import dataclasses

    from ..fmi.ssp import write_ssp

    by_sim: dict[str, dict] = {}
    for sim, var, value in _split_starts(system, start_values):
        by_sim.setdefault(sim, {})[var] = value
    simulators = [dataclasses.replace(s, initial_values={**s.initial_values, **by_sim.get(s.name, {})})
                  for s in system.simulators]
    changed = dataclasses.replace(system, simulators=simulators)
    return write_ssp(changed, folder / system.path.name, stop_time=system.stop_time)


def _compare(tool: str, series: dict, master: dict, variables: list[Variable], system, rtol: float,
             coupling: str, report: SystemReport) -> None:
    ratios = []
    compared = 0
    for v in variables:
        step_numbers, values = series.get(v.label, ([], []))
        ours = master[v.label]
        pairs = [(k, x) for k, x in zip(step_numbers, values) if 0 <= k < len(ours)]
        if not pairs:
            if tool == "libcosim" or v.label in series:
                report.problems.append(f"{tool} recorded no samples of {v.label}")
            continue
        compared += 1
        scale = 1.0 + max(abs(ours[k]) for k, _ in pairs)
        diff, at = max((abs(x - ours[k]) if math.isfinite(x) else math.inf, k) for k, x in pairs)
        allowed = rtol * scale
        ratios.append((diff / allowed, v.label, diff, allowed, at * system.step_size))
        if not diff <= allowed:
            report.problems.append(f"{tool} and the fmpy master ({coupling}) disagree on {v.label}: "
                                   f"|difference| up to {diff:.3g} at t = {at * system.step_size:g} s, "
                                   f"more than {rtol:g} x (1 + max |value|) = {allowed:.3g}")
    if tool == "FMPy" and not compared:
        report.problems.append("FMPy recorded none of the outputs (are they connectors of the file?)")
    ratios.sort(reverse=True)
    report.worst_by_tool[tool] = [(label, diff, allowed, t) for _, label, diff, allowed, t in ratios]
    report.compared_by_tool[tool] = compared
    if tool == "libcosim":
        report.compared = compared


def print_report(report: SystemReport, show: int = 8) -> None:
    path = report.path
    for line in report.skipped:
        print(f"{path}: {line}")
    for problem in report.problems:
        print(f"{path}: {problem}")
    for tool, worst in report.worst_by_tool.items():
        if not worst:
            continue
        print(f"{path}: largest differences, {tool} vs the fmpy master (Jacobi), over "
              f"{report.steps} x {report.step_size:g} s (allowed {RTOL:g} x (1 + max |value|)):")
        width = max(len(label) for label, *_ in worst[:show])
        for label, diff, allowed, t in worst[:show]:
            print(f"  {label:<{width}}  {diff:10.3g}  (allowed {allowed:.3g}, at t = {t:g} s)")
    ran = [f"{n} in {tool}" for tool, n in report.compared_by_tool.items()]
    print(f"{path}: {len(report.problems)} problem(s); {report.compared} variable(s) compared at "
          f"every step of {report.steps} x {report.step_size:g} s in libcosim and the fmpy master"
          + (f" ({', '.join(ran)})" if len(ran) > 1 else ""))
