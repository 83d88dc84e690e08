"""An SSP archive in two more SSP tools than libcosim: Ecos (PyPI ``ecospy``) and FMPy's SSP
master (``fmpy.ssp.simulation.simulate_ssp``), each reading the archive itself.

The start values are the archive's (``kaxan validate --system X.ssp --start ...`` writes a copy
with them first).  Each runs in a child process (a crash of its native library is a problem reported, not the end
of ``kaxan validate``) and returns, for every requested scalar Real *output*, the values after
step 0 .. steps as ``{label: (step numbers, values)}``, the shape ``validate_system`` compares.

What each tool does with the file, and so which master rule ``validate_system`` compares it to:

* **Ecos** (``EcosSimulation(ssp_path=...)``, ``init(parameter_set="initialValues")``): the
  components, connections and the parameter set of each component, a fixed-step Jacobi master
  that starts the connected inputs from the connected outputs; read after a step, an output
  with direct feedthrough (the tether's end force) already reflects the inputs of the exchange
  that follows the step: the fmpy master's Jacobi, sampled after the exchange.
* **FMPy** (``simulate_ssp``): the components and connections, Jacobi; it applies no parameter
  binding by itself (its ``parameter_set`` argument is filled here from FMPy's own reading of
  the archive's bindings, ``fmpy.ssp.ssd.read_ssd``), holds every connected input at 0.0 in
  the first step and records the connectors after each step, before the exchange: the fmpy
  master's Jacobi with ``initial_exchange=False``.

Connected inputs are not compared for these two: both record them after the exchange (a copy
of the connected output, which is compared), not at the instant libcosim's observer samples.
"""
from __future__ import annotations

import multiprocessing
import tempfile

from ..common.osutil import redirected_output, result_of_child

TIMEOUT = 600.0
#: the name of the parameter set every component binds (kaxan.runner.fmi.ssp.PARAMETER_SET)
PARAMETER_SET = "initialValues"


def available(tool: str) -> str | None:
    """None when ``tool`` ("Ecos" or "FMPy") can run here, else why not (one line)."""
    try:
        if tool == "Ecos":
            import ecospy  # noqa: F401  (loads libecosc.so: needs Debian's libtbb12)
        else:
            import fmpy.ssp.simulation  # noqa: F401
    except ImportError as exc:
        package = "ecospy" if tool == "Ecos" else "fmpy"
        return f"{tool}: skipped ({package} is not installed: {exc})"
    except OSError as exc:
        return f"{tool}: skipped (its native library does not load: {exc}; Ecos needs libtbb12)"
    return None


def run(tool: str, ssp_path: str, outputs: list[tuple[str, str, str]], steps: int,
        step_size: float, problems: list):
    """``tool``'s trajectories of ``outputs`` [(simulator, variable, label)] in a child
    process, or None (the reason appended to ``problems``)."""
    context = multiprocessing.get_context("spawn")
    result_queue = context.Queue()
    child = context.Process(target=_child, args=(tool, ssp_path, outputs, steps, step_size, result_queue))
    result, _ = result_of_child(child, result_queue, TIMEOUT)
    if result is None:
        problems.append(f"{tool}: the tool crashed (exit code {child.exitcode}) or did not finish "
                        f"{steps} steps within {TIMEOUT:g} s")
        return None
    said, series = result
    problems.extend(said)
    return series


def _child(tool, ssp_path, outputs, steps, step_size, result_queue) -> None:
    said, series = [], None
    with tempfile.TemporaryFile(mode="w+") as log:
        with redirected_output(log):
            try:
                series = (_ecos if tool == "Ecos" else _fmpy)(ssp_path, outputs, steps, step_size, said)
            except Exception as exc:  # the tool's own error: reported, not a crash
                said.append(f"{tool}: {type(exc).__name__}: {str(exc).strip().splitlines()[0] if str(exc).strip() else ''}")
    result_queue.put((said, series))


def _ecos(ssp_path, outputs, steps, step_size, said):
    from ecospy import EcosSimulation

    series = {label: ([], []) for _, _, label in outputs}
    with EcosSimulation(ssp_path=ssp_path, step_size=step_size) as sim:
        if not sim.init(parameter_set=PARAMETER_SET):
            said.append("Ecos: init failed")
            return None

        def sample(k: int) -> None:
            for s, name, label in outputs:
                steps_list, values = series[label]
                steps_list.append(k)
                values.append(sim.get_real(f"{s}::{name}"))

        sample(0)
        for k in range(1, steps + 1):
            sim.step()
            sample(k)
    return series


def _fmpy(ssp_path, outputs, steps, step_size, said):
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssd

    ssd = read_ssd(ssp_path)          # FMPy's own reading (and schema check) of the archive
    literal = {"Real": float, "Integer": int, "String": str,
               "Boolean": lambda text: str(text).strip() in ("true", "1")}
    values = {}
    for component in ssd.system.elements:
        for binding in getattr(component, "parameterBindings", []):
            for pset in binding.parameterValues:
                for p in pset.parameters:
                    values[f"{component.name}.{p.name}"] = (p.type, literal[p.type](p.value))
    parameter_set = ParameterSet(name=PARAMETER_SET)
    for name, (kind, value) in values.items():
        parameter_set.parameters.append(Parameter(name=name, type=kind, value=value))
    # stop a little past the last step: simulate_ssp adds the step to its time each round
    result = simulate_ssp(ssp_path, start_time=0.0, stop_time=(steps + 0.5) * step_size,
                          step_size=step_size, parameter_set=parameter_set)
    recorded = set(result.dtype.names)
    series = {}
    for s, name, label in outputs:
        column = f"{s}.{name}"
        if column not in recorded:
            continue                   # not a connector of the file: FMPy does not record it
        rows = [float(v) for v in result[column][:steps]]
        series[label] = (list(range(1, len(rows) + 1)), rows)     # row k: after step k + 1
    return series
