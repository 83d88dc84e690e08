"""What runs inside a sweep worker: one FMU instance per process, reset between runs.

:func:`make_job` (in the parent) checks a :class:`~runner.sweep_spec.SweepSpec`
against the FMU's modelDescription and turns it into a small picklable
:class:`Job`.  :func:`run_batch` (in a worker process, local pool or Dask) runs
a list of runs on that job and returns one result row per run.

Per worker process the FMU is extracted once and instantiated once
(``fmpy.fmi2.FMU2Slave``); between runs ``fmu.reset()`` returns it to the
instantiated state, as in FMPy's ``efficient_loops.py``.  After a failed run the
instance is freed and re-created, because an FMU in the error state need not
accept ``reset()``.

A run never raises out of :func:`run_batch`: a failing FMU call gives status
``"error"``, NaN/inf or a signal beyond ``diverge_limit`` gives ``"diverged"``,
both with the message in the ``error`` column.
"""
from __future__ import annotations

import atexit
import ctypes
import hashlib
import math
import os
import shutil
import socket
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from . import metrics as _metrics
from .sweep_spec import RUN_SETTINGS, SpecError, SweepSpec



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


class Diverged(RuntimeError):
    """The simulation produced NaN/inf or left the diverge_limit bound."""


# ------------------------------------------------------------------------ parent side
def make_job(spec: SweepSpec) -> Job:
    """Check every name of ``spec`` against the FMU and build the worker job."""
    from fmpy import read_model_description

    where = str(spec.path) if spec.path else "<spec>"
    if not spec.fmu.is_file():
        raise SpecError(f"{where}: fmu: {spec.fmu} does not exist (run `kaxan build`?)")
    fmu_path, fmu_sha = _snapshot(spec.fmu)
    md = read_model_description(fmu_path)
    if md.coSimulation is None:
        raise SpecError(f"{where}: fmu: {spec.fmu} has no co-simulation interface")
    mvars = {v.name: v for v in md.modelVariables}

    def var(name: str, key: str, causalities=None):
        v = mvars.get(name)
        if v is None:
            raise SpecError(f"{where}: {key}: {name!r} is not a variable of {spec.fmu.name}")
        if causalities and v.causality not in causalities:
            raise SpecError(f"{where}: {key}: {name!r} has causality {v.causality!r}, "
                            f"expected {' or '.join(causalities)}")
        return v

    settable = ("parameter", "input")
    variables: dict[str, tuple[int, str]] = {}
    for name in spec.start:
        v = var(name, f"start.{name}", settable)
        variables[name] = (v.valueReference, v.type)
    fmu_names = []
    for name in spec.swept_names:
        if name in RUN_SETTINGS or name in spec.scenario:
            continue
        v = var(name, f"vary.{name}", settable)
        variables[name] = (v.valueReference, v.type)
        fmu_names.append(name)
    known = set(variables) | set(spec.scenario) | set(RUN_SETTINGS)
    defaults = {}

    def ref(value, key):
        """A reference: number/bool as is, or the name of a variable/scenario field."""
        if isinstance(value, str):
            if value not in known:
                v = var(value, key)
                if v.start is None:
                    raise SpecError(f"{where}: {key}: {value!r} has no start value to refer to; "
                                    "fix it in [start] or [vary]")
                defaults[value] = _parse_start(v.start, v.type)
            return value
        return value

    events = []
    for i, ev in enumerate(spec.events):
        tref = ref(ev.time, f"event[{i}].time")
        sets = {}
        for name, value in ev.set.items():
            v = var(name, f"event[{i}].set.{name}", ("input",))
            variables[name] = (v.valueReference, v.type)
            sets[name] = ref(value, f"event[{i}].set.{name}")
        events.append((tref, sets))
    signals = []
    for i, m in enumerate(spec.metrics):
        v = var(m.signal, f"metric[{i}].signal")
        if v.type != "Real":
            raise SpecError(f"{where}: metric[{i}].signal: {m.signal!r} is {v.type}, not Real")
        if m.signal not in signals:
            signals.append(m.signal)
        if m.setpoint is not None:
            ref(m.setpoint, f"metric[{i}].setpoint")
    for name in spec.record:
        v = var(name, "record")
        if name not in signals:
            signals.append(name)
    for name in signals:
        variables[name] = (mvars[name].valueReference, mvars[name].type)
    return Job(
        fmu_path=fmu_path, fmu_sha256=fmu_sha,
        model_identifier=md.coSimulation.modelIdentifier, guid=md.guid,
        variables=variables, defaults=defaults, settings=dict(spec.settings),
        start=dict(spec.start), scenario=dict(spec.scenario), events=events,
        metrics=list(spec.metrics), signals=signals, fmu_names=fmu_names,
        diverge_limit=spec.diverge_limit, run_timeout=spec.run_timeout)


def _snapshot(path: Path) -> tuple[str, str]:
    """Copy the FMU to a private temp file (removed at exit) and hash it: workers
    read the copy, so a `kaxan build` replacing fmus/*.fmu mid-sweep cannot mix
    two models in one result table."""
    data = Path(path).read_bytes()
    digest = hashlib.sha256(data).hexdigest()
    tmp = tempfile.mkdtemp(prefix="kaxan-sweep-fmu-")
    atexit.register(shutil.rmtree, tmp, True)
    copy = os.path.join(tmp, Path(path).name)
    with open(copy, "wb") as f:
        f.write(data)
    return copy, digest


def _parse_start(text: str, typ: str):
    if typ == "Real":
        return float(text)
    if typ in ("Integer", "Enumeration"):
        return int(text)
    if typ == "Boolean":
        return text in ("true", "1")
    return text


# ------------------------------------------------------------------------ worker side
_SESSIONS: dict[str, "_Session"] = {}


def run_batch(job: Job, runs: list[dict]) -> list[dict]:
    """Run ``runs`` on this process's FMU instance; one row per run, never raises
    for a failing run."""
    session = _SESSIONS.get(job.fmu_sha256)
    if session is None:
        session = _SESSIONS[job.fmu_sha256] = _Session(job)
    return [session.run(job, run) for run in runs]


def _close_sessions() -> None:
    for s in list(_SESSIONS.values()):
        s.close()
    _SESSIONS.clear()


atexit.register(_close_sessions)


class _Session:
    """One extracted FMU and one FMU2Slave instance in this process."""

    def __init__(self, job: Job):
        from fmpy import extract

        self.tmp = tempfile.mkdtemp(prefix="kaxan-sweep-")
        fmu_file = job.fmu_path
        if job.fmu_bytes is not None:  # shipped to a (possibly remote) Dask worker
            fmu_file = os.path.join(self.tmp, "model.fmu")
            with open(fmu_file, "wb") as f:
                f.write(job.fmu_bytes)
        elif not os.path.isfile(fmu_file):
            raise FileNotFoundError(f"{fmu_file} not found on worker {socket.gethostname()}")
        self.unzipdir = extract(fmu_file, unzipdir=os.path.join(self.tmp, "fmu"))
        self.fmu = None
        self.fresh = True
        self.worker = f"{socket.gethostname()}:{os.getpid()}"
        self._instantiate(job)

    def _instantiate(self, job: Job) -> None:
        from fmpy.fmi2 import FMU2Slave

        if self.fmu is not None:
            try:
                self.fmu.freeInstance()
            except Exception:
                pass
        self.fmu = FMU2Slave(guid=job.guid, unzipDirectory=self.unzipdir,
                             modelIdentifier=job.model_identifier, instanceName="sweep")
        self.fmu.instantiate()
        self.fresh = True

    def close(self) -> None:
        if self.fmu is not None:
            try:
                self.fmu.freeInstance()
            except Exception:
                pass
            self.fmu = None
        shutil.rmtree(self.tmp, ignore_errors=True)

    # -------------------------------------------------------------------- one run
    def run(self, job: Job, run: dict) -> dict:
        wall = time.perf_counter()
        row = dict(run)
        for m in job.metrics:
            row[m.column] = math.nan
        env = {**job.defaults, **job.start, **job.settings, **job.scenario,
               **{k: v for k, v in run.items() if k != "run_id"}}
        status, error = "ok", ""
        try:
            t, Y = self._simulate(job, run, env)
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
            self._instantiate(job)
        except Exception as exc:  # an FMU call failed, a timeout, ...: record, go on
            status, error = "error", f"{type(exc).__name__}: {exc}"
            self._instantiate(job)
        row.update(status=status, error=error, wall_time=time.perf_counter() - wall,
                   worker=self.worker)
        return row

    def _simulate(self, job: Job, run: dict, env: dict) -> tuple[np.ndarray, np.ndarray]:
        fmu = self.fmu
        if not self.fresh:
            fmu.reset()
        self.fresh = False
        s = {k: float(env[k]) if env.get(k) is not None else None for k in RUN_SETTINGS}
        t0, t_end, h = s["start_time"], s["stop_time"], s["step"]
        if not (h > 0 and t_end > t0):
            raise ValueError(f"bad time grid start={t0} stop={t_end} step={h}")
        fmu.setupExperiment(tolerance=s["tolerance"], startTime=t0, stopTime=t_end)
        values = {**job.start, **{n: run[n] for n in job.fmu_names}}
        self._set(job, values, env)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()

        n = int(round((t_end - t0) / h))
        events = sorted(((float(_resolve(tr, env)), sets) for tr, sets in job.events),
                        key=lambda e: e[0])
        ev_steps = [max(0, int(math.ceil((te - t0) / h - 1e-9))) for te, _ in events]
        k = len(job.signals)
        vr_arr = (ctypes.c_uint * k)(*[job.variables[name][0] for name in job.signals])
        Y = np.empty((n + 1, k))
        buf = (ctypes.c_double * k)()
        view = np.frombuffer(buf, dtype=np.float64)  # numpy view: Y[i] = view is a memcpy
        get_real, do_step, comp = fmu.fmi2GetReal, fmu.fmi2DoStep, fmu.component
        limit, deadline = job.diverge_limit, time.perf_counter() + job.run_timeout
        get_real(comp, vr_arr, k, buf)
        Y[0] = view
        ev = 0
        for i in range(n):
            while ev < len(events) and ev_steps[ev] <= i:
                self._set(job, events[ev][1], env)
                ev += 1
            do_step(comp, t0 + i * h, h, 1)  # fmpy raises FMICallException on error
            get_real(comp, vr_arr, k, buf)
            Y[i + 1] = view
            if i % 256 == 255:
                _check_finite(Y[i - 255:i + 2], limit, job.signals, t0 + (i + 1) * h)
                if time.perf_counter() > deadline:
                    raise TimeoutError(f"run exceeded run_timeout = {job.run_timeout} s "
                                       f"at t = {t0 + (i + 1) * h:g} s")
        _check_finite(Y, limit, job.signals, t_end)
        t = t0 + h * np.arange(n + 1)
        return t, Y

    def _set(self, job: Job, values: dict, env: dict) -> None:
        by_type: dict[str, tuple[list, list]] = {}
        for name, value in values.items():
            vr, typ = job.variables[name]
            value = _resolve(value, env)
            refs, vals = by_type.setdefault(typ, ([], []))
            refs.append(vr)
            vals.append(value)
        for typ, (refs, vals) in by_type.items():
            if typ == "Real":
                self.fmu.setReal(refs, [float(v) for v in vals])
            elif typ in ("Integer", "Enumeration"):
                self.fmu.setInteger(refs, [int(v) for v in vals])
            elif typ == "Boolean":
                self.fmu.setBoolean(refs, [bool(v) for v in vals])
            else:
                self.fmu.setString(refs, [str(v) for v in vals])


def _resolve(value, env: dict):
    if isinstance(value, str):
        return env[value]
    return value


def _check_finite(Y: np.ndarray, limit: float, names: list[str], t: float) -> None:
    bad = ~np.isfinite(Y) | (np.abs(Y) > limit)
    if bad.any():
        col = int(np.flatnonzero(bad.any(axis=0))[0])
        raise Diverged(f"{names[col]} diverged (non-finite or |value| > {limit:g}) by t = {t:g} s")
