"""A station's queue of attempts not yet on its server: one folder per attempt, on disk.

Usage::

    box = Outbox.for_server("http://centre:47810")   # in the user's data folder
    box.put(record_json, files)                     # atomic: the whole attempt or nothing
    for entry in box.pending(): ...                 # oldest first
    with box.claim(entry) as mine: ...              # one uploader at a time per entry
    box.done(entry) / box.reject(entry, reason)

An attempt is written into a hidden temporary folder (``.tmp-ID-PID``), each file flushed to
disk, and the folder renamed to ``ID`` in one step, so the queue never holds half an attempt
(a kill or a full disk leaves only the temporary folder, removed at the next start).  It leaves
the queue only when the server has confirmed it (``done``), or when the server refused it for
good (``reject``: moved to ``rejected/`` with the reason, kept for a person to look at).
"""
from __future__ import annotations

import contextlib
import fcntl
import gzip
import hashlib
import json
import os
import shutil
import time
from dataclasses import dataclass
from pathlib import Path

from ..common.errors import InputError
from ..records.db import data_dir

#: file name of each part in an entry (telemetry and HTML are gzip'd: 3x smaller uploads)
PARTS = {"telemetry": "telemetry.csv.gz", "card_png": "card.png", "card_html": "card.html.gz"}
RECORD = "record.json"


@dataclass
class Entry:
    path: Path

    @property
    def id(self) -> str:
        return self.path.name

    def record(self) -> dict:
        return json.loads((self.path / RECORD).read_text(encoding="utf-8"))

    def parts(self) -> dict:
        """{kind: (file name, bytes)} as they are uploaded (compressed where stored so)."""
        return {kind: (name, (self.path / name).read_bytes()) for kind, name in PARTS.items()
                if (self.path / name).is_file()}


class Outbox:
    def __init__(self, folder: Path):
        self.folder = Path(folder)
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise InputError(f"{self.folder}: cannot create the upload queue: {exc.strerror or exc}") from None
        self._sweep()

    @classmethod
    def for_server(cls, server: str) -> Outbox:
        key = hashlib.sha256(server.rstrip("/").encode()).hexdigest()[:16]
        return cls(data_dir() / "outbox" / key)

    def _sweep(self) -> None:
        """Remove temporary folders of writers that died (not of a live process)."""
        for tmp in self.folder.glob(".tmp-*"):
            pid = tmp.name.rsplit("-", 1)[-1]
            if pid.isdigit() and _alive(int(pid)):
                continue
            shutil.rmtree(tmp, ignore_errors=True)

    def put(self, record: dict, files: dict) -> Entry:
        attempt_id = record["id"]
        tmp = self.folder / f".tmp-{attempt_id}-{os.getpid()}"
        final = self.folder / attempt_id
        try:
            tmp.mkdir()
            _write(tmp / RECORD, json.dumps(record, ensure_ascii=False).encode("utf-8"))
            for kind, data in files.items():
                name = PARTS[kind]
                _write(tmp / name, gzip.compress(data, 6, mtime=0) if name.endswith(".gz") else data)
            _fsync_dir(tmp)
            os.rename(tmp, final)
            _fsync_dir(self.folder)
        except OSError as exc:
            shutil.rmtree(tmp, ignore_errors=True)
            raise InputError(f"{final}: cannot queue the attempt: {exc.strerror or exc}") from None
        return Entry(final)

    def pending(self) -> list[Entry]:
        out = []
        for p in self.folder.iterdir():
            if p.is_dir() and not p.name.startswith(".") and p.name != "rejected" and (p / RECORD).is_file():
                out.append((p.stat().st_mtime, Entry(p)))
        return [e for _, e in sorted(out, key=lambda x: (x[0], x[1].id))]

    @contextlib.contextmanager
    def claim(self, entry: Entry):
        """True while this process holds the entry (another uploader skips it), else False."""
        try:
            fd = os.open(entry.path / RECORD, os.O_RDONLY)
        except OSError:
            yield False
            return
        try:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                yield False
                return
            yield entry.path.is_dir()
        finally:
            os.close(fd)

    def done(self, entry: Entry) -> None:
        shutil.rmtree(entry.path, ignore_errors=True)

    def reject(self, entry: Entry, reason: str) -> Path:
        target = self.folder / "rejected" / entry.id
        target.parent.mkdir(exist_ok=True)
        if target.exists():
            target = target.with_name(f"{entry.id}-{int(time.time())}")
        os.rename(entry.path, target)
        (target / "REJECTED.txt").write_text(reason + "\n", encoding="utf-8")
        return target


def _write(path: Path, data: bytes) -> None:
    with open(path, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())


def _fsync_dir(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
