"""A whole system as one FMI 2.0 co-simulation FMU: fmu-manipulation-toolbox's FMU container
(PyPI ``fmu-manipulation-toolbox``; its container is a C runtime that loads the embedded FMUs
from its ``resources/`` and steps them), for tools that run single FMUs only (Simulink,
Dymola, fmusim, a HIL rig).

Usage::

    from kaxan.runner.fmi.system import load_system
    from kaxan.runner.export.container import write_container
    write_container(load_system("systems/kaxan-tether.xml"), "KaxanTether.fmu")

What the container is (:func:`write_container`):

* every simulator of the system embedded, every connection of the file a link;
* the first simulator's (the vehicle's) outputs, unconnected inputs and parameters exposed
  under their own names (``z``, ``V1_cmd``, ``z_start``), so the container has the vehicle's
  interface; another simulator's as ``<simulator>.<name>`` (``tether.tension_rov``,
  ``tether.paid_out``, ``tether.EA``); an output that feeds a link is a local variable of the
  container already (``tether.force_x``), so only the vehicle's are exposed a second time;
* the default start values are the system file's (its initial values on top of each FMU's own
  start values): an importer that sets nothing flies the system as its file says;
* the DefaultExperiment's stepSize is the system's step (the container steps its FMUs with it,
  inside any longer communication step of the importer), startTime the file's, stopTime the
  vehicle FMU's;
* coupling ``jacobi`` (the container's parallel mode: every FMU steps from t with the outputs
  of t, the fmpy master's and libcosim's algorithm) or ``gauss-seidel`` (its sequential mode:
  the FMUs in the file's order, each with the newest outputs of those before it).
"""
from __future__ import annotations

import logging
import shutil
from pathlib import Path

from ..common.errors import InputError
from ..common.osutil import temporary_folder
from ..fmi.system import SystemStructure

COUPLINGS = ("jacobi", "gauss-seidel")


class ContainerError(InputError, ValueError):
    """The system cannot be packed as one FMU (the message names the variable or the FMU)."""


def _value_text(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def container_plan(system: SystemStructure) -> dict:
    """What :func:`write_container` exposes: {"inputs": [(name, simulator, variable)],
    "outputs": [...], "starts": [(simulator, variable, value)]}."""
    from ..fmi.archive import read_model
    from ..fmi.session import fmi2_type

    connected_inputs = {c.target for c in system.connections}
    linked_outputs = {c.source for c in system.connections}
    primary = system.simulators[0].name
    plan = {"inputs": [], "outputs": [], "starts": []}
    for sim in system.simulators:
        md = read_model(sim.source)
        for v in md.modelVariables:
            if getattr(v, "dimensions", None) or fmi2_type(v.type) not in ("Real", "Integer", "Boolean"):
                continue
            exposed = v.name if sim.name == primary else f"{sim.name}.{v.name}"
            if v.causality == "output" and (sim.name == primary or (sim.name, v.name) not in linked_outputs):
                plan["outputs"].append((exposed, sim.name, v.name))
            elif (v.causality == "input" and (sim.name, v.name) not in connected_inputs) or (
                    v.causality == "parameter" and v.variability in ("fixed", "tunable")):
                plan["inputs"].append((exposed, sim.name, v.name))
                # FMI 2.0 wants a start value on every input and parameter: the system's, else
                # the FMU's own
                value = sim.initial_values.get(v.name, v.start)
                if value is not None:
                    plan["starts"].append((sim.name, v.name, value))
        for var, value in sim.initial_values.items():
            if (sim.name, var) not in connected_inputs and not any(
                    s == sim.name and n == var for s, n, _ in plan["starts"]):
                plan["starts"].append((sim.name, var, value))
    return plan


def write_container(system: SystemStructure, path: str | Path, coupling: str = "jacobi",
                    inputs: dict | None = None) -> Path:
    """Pack ``system`` into the FMU ``path`` (module docstring), written atomically."""
    if coupling not in COUPLINGS:
        raise ValueError(f"coupling must be one of {', '.join(COUPLINGS)}, not {coupling!r}")
    try:
        from fmu_manipulation_toolbox.container import FMUContainer, FMUContainerError
    except ImportError as exc:
        raise ContainerError(f"fmu-manipulation-toolbox is not installed ({exc}): pip install "
                             "fmu-manipulation-toolbox") from None
    from ..common.outputs import atomic_output
    from ..fmi.archive import read_model

    path = Path(path)
    identifier = path.stem
    if not identifier.isidentifier():
        raise ContainerError(f"{path}: the file name must be a C identifier and .fmu (it names the "
                             f"container's binary), e.g. {''.join(c if c.isalnum() else '_' for c in identifier) or 'System'}.fmu")
    plan = container_plan(system)
    stop_time = getattr(read_model(system.simulators[0].source).defaultExperiment, "stopTime", None)
    with temporary_folder("kaxan-container-") as tmp:
        folder = Path(tmp)
        names = {}
        for i, sim in enumerate(system.simulators):
            copy = folder / f"{i}-{sim.source.name}"
            shutil.copyfile(sim.source, copy)
            names[sim.name] = copy.name
        toolbox = logging.getLogger("fmu_manipulation_toolbox")
        level, toolbox_propagates = toolbox.level, toolbox.propagate
        toolbox.setLevel(logging.ERROR)      # its INFO/WARNING lines per unexposed port
        try:
            container = FMUContainer(identifier, folder, fmi_version=2)
            for sim in system.simulators:
                container.get_fmu(names[sim.name], sim.name)
            for c in system.connections:
                container.add_link(c.source[0], c.source[1], c.target[0], c.target[1])
            for exposed, sim, var in plan["outputs"]:
                container.add_output(sim, var, exposed)
            for exposed, sim, var in plan["inputs"]:
                container.add_input(exposed, sim, var)
            for sim, var, value in plan["starts"]:
                container.add_start_value(sim, var, _value_text(value))
            container.start_time = system.start_time
            if stop_time is not None:
                container.stop_time = float(stop_time)
            built = folder / f"{identifier}.fmu"
            container.make_fmu(built, system.step_size, sequential=coupling == "gauss-seidel")
        except FMUContainerError as exc:
            raise ContainerError(f"{system.path}: cannot pack the system as one FMU: "
                                 f"{getattr(exc, 'reason', exc)}") from None
        finally:
            toolbox.setLevel(level)
            toolbox.propagate = toolbox_propagates
        with atomic_output(path, inputs, shared=True) as out:
            shutil.copyfile(built, out)
    return path
