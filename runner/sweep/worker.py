"""What runs inside a sweep worker: one FMU instance per process, reset between runs.

:func:`make_job` (in the parent) checks a :class:`~kaxan.runner.sweep.spec.SweepSpec`
against the FMU's modelDescription and turns it into a small picklable
:class:`Job`.  :func:`run_batch` (in a worker process, local pool or Dask) runs
a list of runs on that job and returns one result row per run.

Per worker process (per thread of a multi-threaded Dask worker) the FMU is extracted once
and instantiated once, as a
:class:`kaxan.runner.fmi.session.FMUSession` (the project's one FMU2Slave driver); each
run is ``FMUSession.reset()`` with the run's experiment and start values (fmi2Reset,
as in FMPy's ``efficient_loops.py``, except before the first run), then
``FMUSession.recorder`` steps it, copying the recorded signals into a numpy array.
After a failed run the next one starts with ``FMUSession.reinstantiate()`` (a new
instance), because an FMU in the error state need not accept fmi2Reset.

A run never raises out of :func:`run_batch`: a failing FMU call gives status
``"error"``, NaN/inf or a signal beyond ``diverge_limit`` gives ``"diverged"``,
both with the message in the ``error`` column.

A spec with ``system = ...`` runs a :class:`kaxan.runner.fmi.system.CoSimulation` instead
(the same calls: reset, reinstantiate, reader, recorder, set_values); its names are checked
against every FMU of the file ("tether.EA", unqualified for the first simulator), and the
system file and its FMUs are snapshot together (the file rewritten to name the copies).
"""
from __future__ import annotations

import atexit
import hashlib
import math
import os
import shutil
import signal
import socket
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..common import metrics as _metrics
from ..common.errors import KaxanError, ModelError
from ..common.osutil import private_tempdir
from ..fmi.session import FMUInitError, FMUSession, FMUStepError, fmi2_type
from .spec import RUN_SETTINGS, RunBatch, SpecError, SweepSpec



@dataclass
class Job:
    """Everything a worker needs, picklable (FMU bytes only when shipped to remote workers)."""
    fmu_path: str                           # private snapshot of the spec's FMU
    fmu_sha256: str
    model_identifier: str
    guid: str
    variables: dict[str, tuple[int, str]]   # name -> (value reference, FMI type)
    defaults: dict[str, Any]                # FMU start values of referenced names
    settings: dict
    start: dict
    scenario: dict
    events: list                            # [(time ref, {name: value ref})]
    metrics: list                           # [MetricSpec]
    signals: list[str]                      # recorded Real variables
    fmu_names: list[str]                    # swept names that are FMU variables
    diverge_limit: float
    run_timeout: float
    fmu_bytes: bytes | None = None
    system_path: str | None = None          # a system: its snapshot (fmu_path is its vehicle)
    coupling: str = "gauss-seidel"
    recording: str = "steps"                # "dense": FMUSession.recorder(dense=True) for single-FMU runs
    table: Any = None                       # the sweep's RunTable.shape(): RunBatch -> runs (run_sweep)


class Diverged(RuntimeError):
    """The simulation produced NaN/inf or left the diverge_limit bound."""


class WorkerError(ModelError, RuntimeError):
    """A worker could not open the job's FMU; carries the cause as text, so it always
    pickles back to the parent (a third-party exception class need not)."""


# ------------------------------------------------------------------------ parent side
def make_job(spec: SweepSpec) -> Job:
    """Check every name of ``spec`` against the FMU and build the worker job."""
    from ..fmi.archive import FMUError, check_fmu

    where = str(spec.path) if spec.path else "<spec>"

    def err(key: str, msg: str) -> SpecError:
        return SpecError(f"{where}: {key}: {msg}", key=key, detail=msg)

    if spec.controller is not None:
        spec = _with_controller(spec, err)
    if spec.system is not None:
        return _system_job(spec, err)
    if not spec.fmu.is_file():
        raise err("fmu", f"{spec.fmu} does not exist (run `kaxan build`?)")
    fmu_path, fmu_sha = _snapshot(spec.fmu)
    try:
        try:       # the one FMU opener: archive, model description, binary probed
            md = check_fmu(fmu_path)
        except FMUError as exc:
            raise err("fmu", f"{spec.fmu}: {str(exc).split(': ', 1)[-1]}") from None
        return _check(spec, fmu_path, fmu_sha, md, err)
    except BaseException:
        _drop_snapshot(fmu_path)  # a bad spec leaves no temp copy behind
        raise


class _SystemModel:
    """The model description a system offers a spec: the first simulator's variables by their
    names, every other simulator's as "<simulator>.<name>"."""

    def __init__(self, structure, models: list):
        import copy

        first = models[0]
        self.coSimulation = first.coSimulation
        self.fmiVersion = "2.0" if all(str(m.fmiVersion).startswith("2") for m in models) else \
            ("3.0" if all(str(m.fmiVersion).startswith("3") for m in models) else "mixed")
        self.guid = first.guid
        self.modelVariables = list(first.modelVariables)
        for sim, md in zip(structure.simulators[1:], models[1:]):
            for v in md.modelVariables:
                q = copy.copy(v)
                q.name = f"{sim.name}.{v.name}"
                self.modelVariables.append(q)


def _system_job(spec: SweepSpec, err) -> Job:
    """Snapshot the system file and its FMUs, check every name against them."""
    from ..fmi.archive import FMUError, check_fmu
    from ..fmi.system import SystemStructureError, load_system

    try:
        structure = load_system(spec.system)
    except SystemStructureError as exc:
        raise err("system", str(exc)) from None
    tmp = private_tempdir("kaxan-sweep-system-")
    atexit.register(shutil.rmtree, tmp, True)
    try:
        digest = hashlib.sha256(spec.system.read_bytes())
        models = []
        for i, sim in enumerate(structure.simulators):
            copy = os.path.join(tmp, f"{i}-{sim.source.name}")
            data = sim.source.read_bytes()
            digest.update(data)
            with open(copy, "wb") as f:
                f.write(data)
            try:
                models.append(check_fmu(copy))
            except FMUError as exc:
                raise err("system", f"{spec.system}: {sim.name}: {sim.source}: "
                                    f"{str(exc).split(': ', 1)[-1]}") from None
        snapshot = _rewrite_sources(structure, tmp)
        job = _check(spec, os.path.join(tmp, f"0-{structure.simulators[0].source.name}"),
                     digest.hexdigest(), _SystemModel(structure, models), err)
        job.system_path = snapshot
        job.coupling = spec.coupling
        return job
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def _with_controller(spec: SweepSpec, err) -> SweepSpec:
    """The spec with its controller FMU as a system: the vehicle (or the spec's system, an OSP-IS
    file or an SSP archive) and the controller, connected by name
    (kaxan.runner.fmi.controller.load_controller checks it); the worker takes the controller out
    again and steps it as a ControlledSession."""
    import dataclasses

    from ..fmi.archive import FMUError, read_model
    from ..fmi.controller import ControllerError, load_controller
    from ..fmi.system import (Connection, Simulator, SystemStructure, SystemStructureError, load_system,
                              split_controller, write_osp)

    structure = None
    if spec.system is not None:
        try:
            structure = load_system(spec.system)
            if split_controller(structure)[1] is not None:
                raise err("controller", f"{spec.system} has a controller of its own: one at a time")
        except SystemStructureError as exc:
            raise err("system", str(exc)) from None
    try:
        vehicle_md = read_model(spec.fmu)
        ctrl = load_controller(spec.controller, vehicle_md, spec.fmu.name)
    except (FMUError, ControllerError) as exc:
        raise err("controller", str(exc)) from None
    if structure is None:
        structure = SystemStructure(path=spec.fmu, start_time=0.0, step_size=spec.settings["step"],
                                    simulators=[Simulator("vehicle", spec.fmu.resolve())], connections=[])
    vehicle = structure.simulators[0].name
    structure.simulators.append(Simulator("controller", Path(spec.controller).resolve()))
    structure.connections += [Connection((vehicle, source), ("controller", name))
                              for name, source in ctrl.vehicle_inputs]
    structure.connections += [Connection(("controller", name), (vehicle, target)) for name, target in ctrl.outputs]
    folder = private_tempdir("kaxan-sweep-controlled-")
    atexit.register(shutil.rmtree, folder, True)
    path = write_osp(structure, Path(folder) / "controlled.xml")
    return dataclasses.replace(spec, system=path, controller=None)


def _rewrite_sources(structure, folder: str) -> str:
    """The system (an OSP-IS file or an SSP archive, as loaded) as an OSP-IS file whose
    simulators' sources name their snapshot copies."""
    from ..fmi.system import write_osp

    sources = {s.name: f"{i}-{s.source.name}" for i, s in enumerate(structure.simulators)}
    return str(write_osp(structure, os.path.join(folder, "system.xml"), sources))


def _check(spec: SweepSpec, fmu_path: str, fmu_sha: str, md, err) -> Job:
    if md.coSimulation is None:
        raise err("fmu", f"{spec.fmu} has no co-simulation interface")
    if str(md.fmiVersion) not in ("2.0", "3.0"):  # what kaxan.runner.fmi.session steps
        raise err("fmu", f"{spec.fmu} is an FMI {md.fmiVersion} FMU; sweeps step FMI 2.0 and 3.0 "
                         "co-simulation FMUs")
    mvars = {v.name: v for v in md.modelVariables}

    def var(name: str, key: str, causalities=None):
        v = mvars.get(name)
        if v is None:
            raise err(key, f"{name!r} is not a variable of {spec.fmu.name}")
        if causalities and v.causality not in causalities:
            raise err(key, f"{name!r} has causality {v.causality!r}, "
                           f"expected {' or '.join(causalities)}")
        return v

    settable = ("parameter", "input")
    variables: dict[str, tuple[int, str]] = {}
    for name in spec.start:
        v = var(name, f"start.{name}", settable)
        variables[name] = (v.valueReference, fmi2_type(v.type))
    fmu_names = []
    for name in spec.swept_names:
        if name in RUN_SETTINGS or name in spec.scenario:
            continue
        v = var(name, f"vary.{name}", settable)
        variables[name] = (v.valueReference, fmi2_type(v.type))
        fmu_names.append(name)
    known = set(variables) | set(spec.scenario) | set(RUN_SETTINGS)
    defaults = {}

    def ref(value, key):
        """A reference: number/bool as is, or the name of a variable/scenario field."""
        if isinstance(value, str):
            if value not in known:
                v = var(value, key)
                if v.start is None:
                    raise err(key, f"{value!r} has no start value to refer to; "
                                   "fix it in [start] or [vary]")
                defaults[value] = _parse_start(v.start, fmi2_type(v.type))
            return value
        return value

    def typed(value, v, key):
        """A literal given for the FMU variable v must be of its type (no silent int(2.5))."""
        if isinstance(value, str):
            ref(value, key)
            target = spec.start.get(value, spec.scenario.get(value))
            if isinstance(target, str):
                raise err(key, f"{value!r} refers to {target!r}, itself a name: refer to a value")
            return
        kind = "Integer" if v.type in ("Integer", "Enumeration") else v.type
        ok = {"Real": not isinstance(value, bool),
              "Integer": not isinstance(value, bool) and float(value).is_integer(),
              "Boolean": isinstance(value, bool)}.get(kind, True)
        if not ok:
            want = {"Real": "a number", "Integer": "an integer", "Boolean": "true or false"}[kind]
            raise err(key, f"{v.name} is {v.type}: expected {want}, got {value!r}")

    def within(value, v, key):
        """A [start] value or a bounded distribution's end inside the variable's [min, max] of
        the model description: the FMU refuses the rest, and every run (or every run sampled
        beyond the end) would fail the same way. A [vary] list value outside fails only its
        own runs, which are recorded."""
        if isinstance(value, str) or v.type == "Boolean":
            return
        lo = float(v.min) if v.min is not None else -math.inf
        hi = float(v.max) if v.max is not None else math.inf
        if not lo <= float(value) <= hi:
            raise err(key, f"{v.name} = {float(value):g} is outside [{v.min}, {v.max}] "
                           f"({spec.fmu.name}'s model description)")

    for name, value in spec.start.items():
        typed(value, mvars[name], f"start.{name}")
        within(value, mvars[name], f"start.{name}")
    for axis in spec.axes:
        if axis.name in mvars and axis.name in fmu_names:
            if axis.values is not None:
                for value in axis.values:
                    typed(value, mvars[axis.name], f"vary.{axis.name}")
            elif mvars[axis.name].type == "Boolean":
                raise err(f"vary.{axis.name}", f"{axis.name} is Boolean: a list [true, false], "
                                               "not a distribution")
            elif axis.distribution in ("uniform", "loguniform", "randint"):
                for end in axis.args:        # bounded: samples beyond an end would all fail
                    within(end, mvars[axis.name], f"vary.{axis.name}")

    events = []
    for i, ev in enumerate(spec.events):
        tref = ref(ev.time, f"event[{i}].time")
        sets = {}
        for name, value in ev.set.items():
            v = var(name, f"event[{i}].set.{name}", ("input",))
            variables[name] = (v.valueReference, fmi2_type(v.type))
            typed(value, v, f"event[{i}].set.{name}")
            sets[name] = value
        events.append((tref, sets))
    signals = []
    for i, m in enumerate(spec.metrics):
        v = var(m.signal, f"metric[{i}].signal")
        if fmi2_type(v.type) != "Real":
            raise err(f"metric[{i}].signal", f"{m.signal!r} is {fmi2_type(v.type)}, not Real")
        if m.signal not in signals:
            signals.append(m.signal)
        if m.setpoint is not None:
            ref(m.setpoint, f"metric[{i}].setpoint")
    for name in spec.record:
        v = var(name, "record")
        if name not in signals:
            signals.append(name)
    for name in signals:
        variables[name] = (mvars[name].valueReference, fmi2_type(mvars[name].type))
    return Job(
        fmu_path=fmu_path, fmu_sha256=fmu_sha,
        model_identifier=md.coSimulation.modelIdentifier, guid=md.guid,
        variables=variables, defaults=defaults, settings=dict(spec.settings),
        start=dict(spec.start), scenario=dict(spec.scenario), events=events,
        metrics=list(spec.metrics), signals=signals, fmu_names=fmu_names,
        diverge_limit=spec.diverge_limit, run_timeout=spec.run_timeout, recording=spec.recording)


def _snapshot(path: Path) -> tuple[str, str]:
    """Copy the FMU to a private temp file (removed at exit) and hash it: workers
    read the copy, so a `kaxan build` replacing fmus/*.fmu mid-sweep cannot mix
    two models in one result table."""
    data = Path(path).read_bytes()
    digest = hashlib.sha256(data).hexdigest()
    tmp = private_tempdir("kaxan-sweep-fmu-")
    atexit.register(shutil.rmtree, tmp, True)
    copy = os.path.join(tmp, Path(path).name)
    with open(copy, "wb") as f:
        f.write(data)
    return copy, digest


def release_job(job: Job) -> None:
    """Delete the job's FMU snapshot once no more batches will be submitted (the
    workers keep their own extracted copy; otherwise it goes at exit)."""
    _drop_snapshot(job.fmu_path)


def _drop_snapshot(fmu_path: str) -> None:
    shutil.rmtree(os.path.dirname(fmu_path), ignore_errors=True)


def _parse_start(text: str, typ: str):
    if typ == "Real":
        return float(text)
    if typ in ("Integer", "Enumeration"):
        return int(text)
    if typ == "Boolean":
        return text in ("true", "1")
    return text


# ------------------------------------------------------------------------ worker side
@dataclass
class _Worker:
    """This process's :class:`~kaxan.runner.fmi.session.FMUSession` for one FMU (by sha256)."""
    fmu: FMUSession
    tmp: str                        # kaxan-sweep-*: the extracted FMU (and shipped bytes)
    name: str                       # "host:pid", the rows' worker column
    new_instance: bool = False      # the last run failed: re-create the instance first
    io: dict = field(default_factory=dict)   # (signals, dense) -> (reader, recorder), made once


#: (FMU sha256, thread) -> its session: a Dask worker with several threads runs as many
#: batches at once, each on an FMU instance of its own (an instance is not thread-safe)
_SESSIONS: dict[tuple[str, int], _Worker] = {}
_OPENING: set[str] = set()          # temporary folders of a worker being opened


def run_batch(job: Job, runs) -> list[dict]:
    """Run ``runs`` (a list of run dicts, or a :class:`~kaxan.runner.sweep.spec.RunBatch` of
    ``job.table``) on this thread's FMU instance; one row per run, never raises for a
    failing run."""
    if isinstance(runs, RunBatch):
        runs = job.table.runs(runs)
    key = (job.fmu_sha256, threading.get_ident())
    w = _SESSIONS.get(key)
    if w is None:
        try:
            w = _SESSIONS[key] = _open(job)
        except KaxanError:            # picklable by construction (kaxan.runner.common.errors)
            raise
        except Exception as exc:
            raise WorkerError(f"{type(exc).__name__}: {exc}") from None
    return [_run(w, job, run) for run in runs]


def _open(job: Job) -> _Worker:
    """Extract the job's FMU once into a private temp dir and instantiate it (not yet
    initialised: each run's reset() sets its experiment and start values)."""
    tmp = private_tempdir("kaxan-sweep-")
    _OPENING.add(tmp)               # a signal now removes it too (stop_on_signals)
    try:
        fmu_file = job.fmu_path
        if job.fmu_bytes is not None:  # shipped to a (possibly remote) Dask worker
            fmu_file = os.path.join(tmp, "model.fmu")
            with open(fmu_file, "wb") as f:
                f.write(job.fmu_bytes)
        elif not os.path.isfile(fmu_file):
            raise FileNotFoundError(f"{fmu_file} not found on worker {socket.gethostname()}")
        # required=None: make_job checked every name; validate=False: start values go to
        # the FMU as given (a run with, e.g., an out-of-range mass records what it does);
        # tolerance: each run's own (None = not defined), not the DefaultExperiment's.
        if job.system_path is not None:
            fmu = _open_system(job, tmp)
        else:
            fmu = FMUSession(fmu_file, required=None, instance_name="sweep",
                             unzipdir=os.path.join(tmp, "fmu"), default_tolerance=False,
                             validate=False, initialize=False)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    finally:
        _OPENING.discard(tmp)
    return _Worker(fmu, tmp, f"{socket.gethostname()}:{os.getpid()}")


def _open_system(job: Job, tmp: str):
    """The job's CoSimulation (from the shipped bytes: a zip of the snapshot folder)."""
    from ..fmi.system import CoSimulation, load_system, split_controller

    path = job.system_path
    if job.fmu_bytes is not None:
        import io
        import zipfile

        with zipfile.ZipFile(io.BytesIO(job.fmu_bytes)) as zf:
            for name in zf.namelist():         # flat: system.xml and the numbered FMUs
                if os.path.basename(name) != name or name.startswith("."):
                    raise ValueError(f"unexpected entry {name!r} in the shipped system")
            zf.extractall(os.path.join(tmp, "system"))
        path = os.path.join(tmp, "system", "system.xml")
    elif not os.path.isfile(path):
        raise FileNotFoundError(f"{path} not found on worker {socket.gethostname()}")
    options = dict(required=None, default_tolerance=False, validate=False, initialize=False)
    structure, controller, wiring = split_controller(load_system(path))
    if controller is None:
        return CoSimulation(structure, coupling=job.coupling, **options)
    # a controller FMU drives the vehicle (spec `controller = ...`, or the system file's own)
    from ..fmi.controller import ControlledSession, load_controller

    if len(structure.simulators) > 1:
        plant = CoSimulation(structure, coupling=job.coupling, **options)
    else:
        vehicle = structure.simulators[0]
        plant = FMUSession(vehicle.source, start_values=vehicle.initial_values, instance_name=vehicle.name,
                           **options)
    try:
        spec = load_controller(controller.source, plant.model_description, connections=wiring)
        return ControlledSession(plant, spec, controller_values=controller.initial_values, name=controller.name)
    except BaseException:
        plant.close()
        raise


def job_payload(job: Job) -> bytes:
    """What a remote worker needs of the job's model: the FMU, or a zip of the system snapshot."""
    if job.system_path is None:
        return Path(job.fmu_path).read_bytes()
    import io
    import zipfile

    folder = os.path.dirname(job.system_path)
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_STORED) as zf:
        for name in sorted(os.listdir(folder)):
            zf.write(os.path.join(folder, name), name)
    return buf.getvalue()


def _close_sessions() -> None:
    for w in list(_SESSIONS.values()):
        w.fmu.close()
        shutil.rmtree(w.tmp, ignore_errors=True)
    _SESSIONS.clear()


atexit.register(_close_sessions)


def stop_on_signals() -> None:
    """A pool worker's initializer (:class:`kaxan.runner.sweep.backends.LocalBackend`): Ctrl-C
    (a terminal sends it to the whole process group, the workers too) or SIGTERM ends this
    worker at once, its extracted FMU removed first.  Its parent, interrupted as well, stops the
    sweep with 130 / 143 (the journal keeps every finished run); a worker that alone is killed
    is a crashed worker to it.  Without this the `kaxan` script's own early handler ended the
    worker with os._exit, and its kaxan-sweep-* folder stayed in $TMPDIR until the next sweep."""
    def stop(signum, frame):
        for w in list(_SESSIONS.values()):
            shutil.rmtree(w.tmp, ignore_errors=True)
        for folder in list(_OPENING):
            shutil.rmtree(folder, ignore_errors=True)
        os._exit(128 + signum)

    for signum in (signal.SIGINT, signal.SIGTERM):
        if signal.getsignal(signum) is not signal.SIG_IGN:
            signal.signal(signum, stop)


def _run(w: _Worker, job: Job, run: dict) -> dict:
    """One run -> one result row (status ok / diverged / error, never raises)."""
    wall = time.perf_counter()
    row = dict(run)
    for m in job.metrics:
        row[m.column] = math.nan
    env = {**job.defaults, **job.start, **job.settings, **job.scenario,
           **{k: v for k, v in run.items() if k != "run_id"}}
    status, error = "ok", ""
    try:
        t, Y = _simulate(w, job, run, env)
        notes = []
        for m in job.metrics:
            y = Y[:, job.signals.index(m.signal)] * m.scale
            sp = _resolve(m.setpoint, env)
            sp = None if sp is None else float(sp) * m.scale
            try:
                row[m.column] = float(_metrics.compute(m.name, t, y, sp, None, **m.options))
            except ValueError as exc:
                notes.append(f"{m.column}: {exc}")
        error = "; ".join(notes)
    except Diverged as exc:
        status, error = "diverged", str(exc)
        w.new_instance = True
    except Exception as exc:  # an FMU call failed, a timeout, ...: record, go on
        exc = _fmi_cause(exc)
        status, error = "error", f"{type(exc).__name__}: {exc}"
        w.new_instance = True   # an FMU in the error state need not accept fmi2Reset
    row.update(status=status, error=error, wall_time=time.perf_counter() - wall,
               worker=w.name)
    return row


def _fmi_cause(exc: Exception) -> Exception:
    """The fmpy exception an FMUInitError / FMUStepError wraps: the error column keeps
    fmpy's own message ("fmi2DoStep failed with status 3 (error)." etc.)."""
    if isinstance(exc, (FMUInitError, FMUStepError)) and exc.__cause__ is not None:
        return exc.__cause__
    return exc


def _simulate(w: _Worker, job: Job, run: dict, env: dict) -> tuple[np.ndarray, np.ndarray]:
    s = {k: float(env[k]) if env.get(k) is not None else None for k in RUN_SETTINGS}
    t0, t_end, h = s["start_time"], s["stop_time"], s["step"]
    if not (h > 0 and t_end > t0):
        raise ValueError(f"bad time grid start={t0} stop={t_end} step={h}")
    values = {name: _resolve(value, env)
              for name, value in {**job.start, **{n: run[n] for n in job.fmu_names}}.items()}
    fmu = w.fmu
    # fmi2Reset (or, after a failed run, a new instance), setupExperiment, start values
    # by type, enter/exitInitializationMode -- all in FMUSession
    start = fmu.reinstantiate if w.new_instance else fmu.reset
    w.new_instance = False
    start(values, start_time=t0, stop_time=t_end, tolerance=s["tolerance"])

    n = int(round((t_end - t0) / h))
    events = sorted(((float(_resolve(tr, env)), sets) for tr, sets in job.events),
                    key=lambda e: e[0])
    ev_steps = [max(0, int(math.ceil((te - t0) / h - 1e-9))) for te, _ in events]
    key = tuple(job.signals)
    dense = job.recording == "dense"
    if (key, dense) not in w.io:
        w.io[key, dense] = fmu.reader(key, numpy=True), fmu.recorder(key, dense=dense)
    read, record = w.io[key, dense]
    Y = np.empty((n + 1, len(key)))
    Y[0] = read()
    limit, deadline = job.diverge_limit, time.perf_counter() + job.run_timeout
    i = ev = 0
    while i < n:
        while ev < len(events) and ev_steps[ev] <= i:   # events due before step i
            fmu.set_values({name: _resolve(v, env) for name, v in events[ev][1].items()})
            ev += 1
        stop = min(n, (i // _CHECK_EVERY + 1) * _CHECK_EVERY)
        if ev < len(events):
            stop = min(stop, ev_steps[ev])
        record(Y[i + 1:stop + 1], h)   # steps i .. stop-1 at t0 + k*h, outputs after each
        i = stop
        if i % _CHECK_EVERY == 0:
            _check_finite(Y[i - _CHECK_EVERY:i + 1], limit, job.signals, t0 + i * h)
            if time.perf_counter() > deadline:
                raise TimeoutError(f"run exceeded run_timeout = {job.run_timeout} s "
                                   f"at t = {t0 + i * h:g} s")
    _check_finite(Y, limit, job.signals, t_end)
    t = t0 + h * np.arange(n + 1)
    return t, Y


_CHECK_EVERY = 256   # steps between the divergence / run_timeout checks


def _resolve(value, env: dict):
    if isinstance(value, str):
        return env[value]
    return value


def _check_finite(Y: np.ndarray, limit: float, names: list[str], t: float) -> None:
    bad = ~np.isfinite(Y) | (np.abs(Y) > limit)
    if bad.any():
        col = int(np.flatnonzero(bad.any(axis=0))[0])
        raise Diverged(f"{names[col]} diverged (non-finite or |value| > {limit:g}) by t = {t:g} s")
