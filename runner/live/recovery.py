"""Crash-safe attempts: a checkpoint on disk beside the telemetry, and ``kaxan run --resume``.

Usage (:class:`~kaxan.runner.live.app.Simulator` writes, :mod:`.run` reads)::

    path = checkpoint_path("runs/01.csv")            # runs/01.checkpoint
    write_checkpoint(sim, path)                      # every DISK_CHECKPOINT_EVERY s of simulated time
    doc = load_checkpoint(path)                      # CheckpointError (exit 2): names file and field
    check_telemetry(doc, "runs/01.csv")              # long enough; the rows after the checkpoint
    restore_fmu(session, doc)                        # the FMU as it was (Simulator, first)
    restore(sim, doc)                                # the rest, before sim.run()

Every :data:`DISK_CHECKPOINT_EVERY` seconds of simulated time the runner flushes the telemetry
and writes, atomically (a temporary file renamed over the last one), a JSON document: the FMU
state serialized by the FMU itself (``fmi2SerializeFMUstate``, base64), the session's clock,
the operator's set-points and switches, the instructor's injects, the pilot's instruments (what
the instructor did to them, a drifted gyro, held samples: :meth:`SensorSuite.checkpoint`; their
noise is a function of the seed and the step), where the scripted pad is,
the telemetry's length at that moment (bytes and rows) and what identifies the run (the FMU's
and the scenario's sha256).  The exercise judge is not stored: it is judged again from the
telemetry up to the checkpoint (:func:`kaxan.runner.training.report.judge`, what ``kaxan
report`` does), so it is the judge the card would have.  A run that ends (the exercise is
over, the duration reached, the trainee quits) removes its checkpoint; one that is killed,
interrupted or loses its window keeps it.

``kaxan run --resume RUN.csv`` checks the document and that the FMU and the scenario are the
files it was made with, cuts the telemetry back to the checkpoint, restores everything and
goes on, appending; the first row it writes carries a ``recover`` event (the report card says
the attempt was interrupted).  Flown by a pad script, the resumed attempt is the one an
uninterrupted run would have flown, bit for bit (the FMU state is the FMU's own bytes).
Only a run of one FMU is checkpointed on disk (the vehicle, no system, no controller: their
FMUs need not be able to serialize their state); rewind works for all of them in memory.
"""
from __future__ import annotations

import base64
import binascii
import hashlib
import json
import math
import os
from pathlib import Path

from ..common.errors import InputError

FORMAT = "kaxan-checkpoint"
VERSION = 1
CHECKPOINT_SUFFIX = ".checkpoint"
#: seconds of simulated time between two checkpoints on disk
DISK_CHECKPOINT_EVERY = 5.0
#: the largest checkpoint file read (a rumoca FMU's state is a few kB)
MAX_BYTES = 64 << 20


class CheckpointError(InputError, ValueError):
    """A checkpoint that cannot be resumed from; the message names the file and what is wrong."""


def checkpoint_path(telemetry: str | Path) -> Path:
    return Path(telemetry).with_suffix(CHECKPOINT_SUFFIX)


def file_sha256(path: str | Path) -> str:
    with open(path, "rb") as f:
        return hashlib.file_digest(f, "sha256").hexdigest()


def can_checkpoint(session) -> bool:
    """The session is one FMU that can serialize its state."""
    from ..fmi.session import FMUSession

    return isinstance(session, FMUSession) and session.can_save_state and session.can_serialize_state


# -- writing --------------------------------------------------------------------------------------
def capture(sim) -> dict:
    """The document of a checkpoint of ``sim`` now (its telemetry flushed first)."""
    session = sim.session
    state = session.save_state()
    try:
        blob = session.serialize_state(state)
    finally:
        session.free_state(state)
    sim.recorder.flush()                # the rows before the newest one: on disk
    writer = sim.recorder.writer
    op = sim.operator
    inj = sim.injects
    pad = sim.config.pad_script
    return {
        "format": FORMAT, "version": VERSION,
        "time": session.time, "grid": [session._grid_t0, session._grid_h, session._grid_k],
        "steps": sim.steps, "rewinds": sim.rewinds,
        "fmu": {"path": str(Path(session.path).resolve()), "sha256": sim.fmu_sha256,
                "guid": session.model_description.guid},
        "scenario": {"path": str(Path(sim.scenario.source).resolve()),
                     "sha256": file_sha256(sim.scenario.source)},
        "pad_script": None if pad is None else {"path": str(Path(pad.source).resolve()),
                                                "sha256": file_sha256(pad.source), "next": pad._next},
        "telemetry": {"path": str(Path(writer.path).resolve()), "bytes": writer.bytes_written,
                      "rows": writer.rows_written},
        "fmu_state": base64.b64encode(blob).decode("ascii"),
        "operator": op.state(),
        "last_reals": list(sim.plant.last_reals),
        "injects": inj.state(),
        "sensors": None if sim.sensors is None else sim.sensors.checkpoint(),
        "controller_failed": sim.stage.kind == "failsafe",
    }


def write_checkpoint(sim, path: str | Path) -> None:
    """Write :func:`capture` atomically to ``path`` (the last checkpoint stays whole until then)."""
    from ..common.outputs import write_atomic

    write_atomic(path, json.dumps(capture(sim), separators=(",", ":")))


# -- reading --------------------------------------------------------------------------------------
def _number(doc, key, where):
    v = doc.get(key)
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise CheckpointError(f"{where}{key}: not a finite number ({v!r})")
    return float(v)


def _integer(doc, key, where, low=0):
    v = doc.get(key)
    if isinstance(v, bool) or not isinstance(v, int) or v < low:
        raise CheckpointError(f"{where}{key}: not an integer >= {low} ({v!r})")
    return v


def _table(doc, key, where):
    v = doc.get(key)
    if not isinstance(v, dict):
        raise CheckpointError(f"{where}{key}: missing or not an object")
    return v


def _text(doc, key, where):
    v = doc.get(key)
    if not isinstance(v, str) or not v:
        raise CheckpointError(f"{where}{key}: missing or not a string")
    return v


def load_checkpoint(path: str | Path) -> dict:
    """The checked document at ``path``; CheckpointError naming the file and the field."""
    path = Path(path)
    where = f"{path}: "
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise CheckpointError(f"{path}: no checkpoint (a run that ended removes its own; "
                              "only an interrupted one can be resumed)") from None
    except OSError as exc:
        raise CheckpointError(f"{path}: cannot read: {exc.strerror or exc}") from None
    if not os.path.isfile(path):
        raise CheckpointError(f"{path}: not a regular file")
    if st.st_size > MAX_BYTES:
        raise CheckpointError(f"{path}: {st.st_size} bytes, more than a checkpoint has ({MAX_BYTES})")
    try:
        doc = json.loads(path.read_bytes().decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise CheckpointError(f"{path}: not a checkpoint (not JSON: {exc})") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise CheckpointError(f"{path}: not a kaxan checkpoint (no \"format\": \"{FORMAT}\")")
    if doc.get("version") != VERSION:
        raise CheckpointError(f"{path}: checkpoint version {doc.get('version')!r}, this kaxan reads {VERSION}")
    _number(doc, "time", where)
    grid = doc.get("grid")
    if not (isinstance(grid, list) and len(grid) == 3 and all(isinstance(g, (int, float)) and not isinstance(g, bool)
                                                             for g in grid[:2]) and isinstance(grid[2], int)):
        raise CheckpointError(f"{where}grid: not [t0, h, k]")
    _integer(doc, "steps", where)
    _integer(doc, "rewinds", where)
    for section in ("fmu", "scenario", "telemetry"):
        t = _table(doc, section, where)
        _text(t, "path", f"{where}{section}.")
    for section in ("fmu", "scenario"):
        _text(doc[section], "sha256", f"{where}{section}.")
    tel = doc["telemetry"]
    _integer(tel, "bytes", f"{where}telemetry.", low=1)
    _integer(tel, "rows", f"{where}telemetry.")
    pad = doc.get("pad_script")
    if pad is not None:
        if not isinstance(pad, dict):
            raise CheckpointError(f"{where}pad_script: not an object")
        _text(pad, "path", f"{where}pad_script.")
        _text(pad, "sha256", f"{where}pad_script.")
        _integer(pad, "next", f"{where}pad_script.")
    try:
        doc["fmu_state_bytes"] = base64.b64decode(_text(doc, "fmu_state", where), validate=True)
    except (binascii.Error, ValueError):
        raise CheckpointError(f"{where}fmu_state: not base64") from None
    from .injects import Injects
    from .operator import Operator

    doc["operator"] = Operator.check_state(_table(doc, "operator", where), f"{where}operator.", CheckpointError)
    doc["injects"] = Injects.check_state(_table(doc, "injects", where), f"{where}injects.", CheckpointError)
    if "sensors" not in doc:
        raise CheckpointError(f"{where}sensors: missing (the pilot's instruments, null for a run without them)")
    if doc["sensors"] is not None:
        from ..training.sensors import SensorSuite

        SensorSuite.check_checkpoint(doc["sensors"], f"{where}sensors.", CheckpointError)
    reals = doc.get("last_reals")
    if not (isinstance(reals, list) and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                            and math.isfinite(v) for v in reals)):
        raise CheckpointError(f"{where}last_reals: not a list of finite numbers")
    doc["path"] = str(path)
    return doc


def check_files(doc: dict, fmu: str | Path) -> None:
    """The FMU, the scenario and the pad script are the files the checkpoint was made with."""
    where = doc["path"]
    for what, recorded, given in (("FMU", doc["fmu"], fmu), ("scenario", doc["scenario"], doc["scenario"]["path"]),
                                  ("pad script", doc.get("pad_script"), (doc.get("pad_script") or {}).get("path"))):
        if recorded is None:
            continue
        try:
            digest = file_sha256(given)
        except OSError as exc:
            raise CheckpointError(f"{where}: the {what} {given}: {exc.strerror or exc}") from None
        if digest != recorded["sha256"]:
            raise CheckpointError(f"{where}: the {what} {given} is not the one the attempt was flown with "
                                  f"(sha256 {digest[:12]}..., the checkpoint's {recorded['sha256'][:12]}...)")


def check_telemetry(doc: dict, telemetry: str | Path) -> int:
    """The telemetry is at least as long as at the checkpoint (its recorder cuts it back there:
    the rows after it are flown again); how many rows come after the checkpoint."""
    from ..formats.telemetry import TelemetryError, count_rows

    path = Path(telemetry)
    size = path.stat().st_size if path.is_file() else -1
    want = doc["telemetry"]["bytes"]
    if size < want:
        raise CheckpointError(f"{doc['path']}: {path} has {max(size, 0)} bytes, fewer than the "
                              f"{want} at the checkpoint: not the telemetry of this attempt")
    try:
        after = count_rows(path) - doc["telemetry"]["rows"]
    except TelemetryError as exc:
        raise CheckpointError(str(exc)) from None
    return max(after, 0)


# -- resuming -------------------------------------------------------------------------------------
def restore_fmu(session, doc: dict) -> None:
    """The FMU goes back to the checkpoint's state and clock (first: a state the FMU refuses is
    an error before anything is touched)."""
    from ..fmi.session import FMUStateError

    t0, h, k = doc["grid"]
    try:
        state = session.deserialize_state(doc["fmu_state_bytes"], doc["time"])
    except FMUStateError as exc:
        raise CheckpointError(f"{doc['path']}: fmu_state: {exc}") from None
    state.grid = (float(t0), float(h) if h is not None else None, int(k))
    try:
        session.restore_state(state)
    except FMUStateError as exc:
        raise CheckpointError(f"{doc['path']}: fmu_state: {exc}") from None
    finally:
        session.free_state(state)


def restore(sim, doc: dict) -> None:
    """Put ``sim`` (made for the checkpoint's scenario, FMU and telemetry, its FMU restored by
    :func:`restore_fmu`, not yet run) where the checkpoint was: the operator, the injects, the
    judge, the pad."""
    from ..training.report import ReportError, judge

    sim.operator.load_state(doc["operator"])
    sim.injects.load_state(doc["injects"])
    if (doc["sensors"] is None) != (sim.sensors is None):
        raise CheckpointError(f"{doc['path']}: sensors: the checkpoint was made "
                              f"{'without' if doc['sensors'] is None else 'with'} the pilot's instruments, "
                              f"this run has {'them' if sim.sensors is not None else 'none'}")
    if sim.sensors is not None:
        sim.sensors.load_checkpoint(doc["sensors"])
    sim.plant.last_reals = doc["last_reals"]
    sim.plant.refresh(restored=True)
    if doc.get("controller_failed"):
        sim.stage.kind = "failsafe"
    sim.steps = doc["steps"]
    sim.rewinds = doc["rewinds"]
    try:
        _, _, run = judge(doc["telemetry"]["path"], doc["scenario"]["path"])
    except ReportError as exc:
        raise CheckpointError(f"{doc['path']}: the telemetry up to it cannot be judged: {exc}") from None
    sim.judge.resumed(run)
    pad = sim.config.pad_script
    if pad is not None:
        sim.replay_pad(pad, doc["pad_script"]["next"])
