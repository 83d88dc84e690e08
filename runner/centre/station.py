"""The station's side of the records: ``kaxan run --trainee NAME [--server URL]``.

Usage (runner/live/run.py, the only place the live loop meets the records)::

    station = open_station(args, instructor, log)     # None without --trainee; InputError: exit 2
    station.hand_over(card, scenario, telemetry)      # after each attempt's report card
    station.close()                                   # at the end of the run

Without ``--server`` the attempt goes into the local records database (``--db``, default the
SQLite file in the user's data folder) at once, checked as the server would check it.  With
``--server URL`` it is written to the station's upload queue on disk (:mod:`.outbox`) and a
background thread uploads it (``PUT /api/attempts/ID``); when the server cannot be reached it
stays queued and goes with the next try (every RETRY_MAX s at most, when the live link finds
the server again, at the start of the next ``kaxan run --server`` at the latest).  The id is
made once, when the attempt is queued: an upload repeated after a timeout stores nothing twice.
The station's token (``$KAXAN_STATION_TOKEN``, from ``kaxan server --add-station``) is needed
when the server is not on a loopback address.  The live link (:mod:`.link`) reports the run's
state and carries the instructor's commands to the run's instructor port.
"""
from __future__ import annotations

import datetime as dt
import hashlib
import os
import socket
import sys
import threading
import time
import uuid
from pathlib import Path

from ..common.errors import InputError
from ..common.paths import shown

TOKEN_ENV = "KAXAN_STATION_TOKEN"
UPLOAD_TIMEOUT = 30.0       # s for one upload (connect: CONNECT_TIMEOUT)
CONNECT_TIMEOUT = 5.0
RETRY_MIN, RETRY_MAX = 2.0, 30.0
CLOSE_TIMEOUT = 10.0        # s the end of a run waits for the queue to empty


def add_arguments(p) -> None:
    """The records' options of `kaxan run`."""
    p.add_argument("--trainee", metavar="NAME", help="record each exercise attempt for this trainee "
                   "(the local records, or --server)")
    p.add_argument("--server", metavar="URL", help="with --trainee: send the attempts to a centre's "
                   "`kaxan server` (queued on disk while it cannot be reached; token: $" + TOKEN_ENV + ")")
    p.add_argument("--station", metavar="NAME", help="this station's name (default the host name)")
    p.add_argument("--db", metavar="URL", help="with --trainee and no --server: the records database "
                   "(default $KAXAN_DB, else records.sqlite in the user's data folder)")


def check_server_url(url: str) -> str:
    import httpx

    try:
        u = httpx.URL(url)
    except Exception as exc:  # noqa: BLE001 - httpx's URL errors have several types
        raise InputError(f"--server {url}: not a URL ({exc})") from None
    if u.scheme not in ("http", "https") or not u.host:
        raise InputError(f"--server {url}: expected http://HOST:PORT (a kaxan server)")
    if u.query or u.fragment:
        raise InputError(f"--server {url}: no query or fragment, just http://HOST:PORT[/PATH]")
    return str(u).rstrip("/")


def default_station_name() -> str:
    import re

    name = re.sub(r"[^\w.-]+", "-", socket.gethostname()).strip(".-_") or "station"
    return name[:64]


def open_station(args, instructor=None, log=print):
    """A :class:`Station` for ``kaxan run``'s options, or None without --trainee."""
    from ..records.record import check_name

    trainee = getattr(args, "trainee", None)
    server = getattr(args, "server", None)
    if trainee is None:
        for opt in ("server", "station", "db"):
            if getattr(args, opt, None):
                raise InputError(f"--{opt} needs --trainee NAME (whose attempts they are)")
        return None
    trainee = check_name(trainee, "--trainee")
    station = check_name(args.station or default_station_name(), "--station")
    if server:
        if args.db:
            raise InputError("--db and --server: the server keeps the records (give --db to `kaxan server`)")
        return Station(trainee, station, server=check_server_url(server), instructor=instructor, log=log)
    from ..records.db import open_database

    return Station(trainee, station, db=open_database(args.db), log=log)


def _relative(path: Path) -> str:
    """A shipped exercise by its place in the data (``scenarios/exercises/01-...toml``)."""
    return shown(path)


def attempt_record(card, scenario, telemetry, trainee: str, station: str, attempt_id: str | None = None,
                   clock=time.time, monotonic=time.monotonic) -> tuple[dict, dict]:
    """(record JSON, {kind: bytes}) of a finished attempt, from its report card.

    The telemetry's ``wall_time`` is this process's monotonic clock, so the attempt's start and
    end in UTC are now minus how long ago its first and last rows were written."""
    from ..formats.telemetry import read_telemetry

    telemetry = Path(telemetry)
    wall = read_telemetry(telemetry, columns=["wall_time"]).get("wall_time")
    now, mono = clock(), monotonic()
    if wall is not None and len(wall) and all(map(lambda v: v == v, (wall[0], wall[-1]))) and wall[-1] <= mono:
        started, ended = now - (mono - float(wall[0])), now - (mono - float(wall[-1]))
    else:
        ended = telemetry.stat().st_mtime
        started = ended - card.duration
    src = Path(scenario.source)
    digest = hashlib.sha256(src.read_bytes()).hexdigest() if src.is_file() else "0" * 64
    score = card.score
    utc = dt.timezone.utc
    record = {
        "id": attempt_id or str(uuid.uuid4()), "trainee": trainee, "station": station,
        "exercise": card.name[:120], "exercise_file": _relative(src)[-255:], "exercise_sha256": digest,
        "started": dt.datetime.fromtimestamp(started, utc).isoformat(),
        "ended": dt.datetime.fromtimestamp(max(ended, started), utc).isoformat(),
        "duration": float(card.duration), "result": card.result, "reason": card.reason[:500],
        "score": float(score.total) if score is not None else None,
        "max_points": float(score.max_points) if score is not None else None,
        "counted": bool(score.counted) if score is not None else False,
        "competences": list(getattr(scenario.exercise, "competences", ()) or ()),
        "terms": [{"metric": t.metric, "name": t.name, "value": t.value if t.value == t.value else None,
                   "value_text": t.value_text(), "points": float(t.points), "max_points": float(t.max_points),
                   "good": float(t.good), "bad": float(t.bad)} for t in (score.terms if score else [])],
        "events": [{"t": float(t), "kind": str(k)[:32], "text": str(x)[:1000]} for t, k, x in card.events][-20000:],
    }
    files = {"telemetry": telemetry.read_bytes()}
    for f in card.files:
        kind = "card_png" if str(f).endswith(".png") else "card_html" if str(f).endswith(".html") else None
        if kind and Path(f).is_file():
            files[kind] = Path(f).read_bytes()
    return record, files


class Station:
    def __init__(self, trainee: str, name: str, server: str | None = None, db=None, instructor=None, log=print):
        self.trainee, self.name, self.server, self.db, self.log = trainee, name, server, db, log
        self.token = os.environ.get(TOKEN_ENV) or None
        self.uploader = self.link = None
        if server is not None:
            from .outbox import Outbox

            self.outbox = Outbox.for_server(server)
            self.uploader = Uploader(self.outbox, server, self.token, log)
            waiting = len(self.outbox.pending())
            if waiting:
                log(f"records: {waiting} attempt(s) queued for {server} from earlier runs: sending them")
            self.uploader.start()
            from .link import LiveLink

            address = instructor.address if instructor is not None else None
            self.link = LiveLink(server, self.token, name, trainee, address,
                                 instructor.token if instructor is not None else None, log,
                                 on_connect=self.uploader.wake)
            self.link.start()
            _say(f"records: attempts of {trainee} go to {server} (station {name})")
        else:
            _say(f"records: attempts of {trainee} go to {db.name} (station {name})")

    def hand_over(self, card, scenario, telemetry) -> str | None:
        """Record one attempt (a finished or interrupted exercise); its id, or None if not."""
        if card is None or card.result not in ("PASS", "FAIL", "INCOMPLETE"):
            return None
        try:
            record, files = attempt_record(card, scenario, telemetry, self.trainee, self.name)
        except (OSError, ValueError) as exc:
            _say(f"records: the attempt could not be read for the records: {exc}")
            return None
        if self.server is None:
            return self._store_locally(record, files)
        entry = self.outbox.put(record, files)
        self.uploader.wake()
        self.log(f"records: attempt {entry.id} queued for {self.server}")
        return entry.id

    def _store_locally(self, record, files) -> str | None:
        from ..records.record import AttemptRecord, RecordError, check_files
        from ..records.store import store_attempt

        try:
            rec = AttemptRecord.from_json(record)
            store_attempt(self.db, rec, check_files(files))
        except RecordError as exc:
            _say(f"records: attempt not recorded: {exc}")
            return None
        _say(f"records: attempt {rec.id} ({rec.exercise}: {rec.result}) of {rec.trainee} stored in {self.db.name}")
        return rec.id

    def close(self) -> None:
        if self.link is not None:
            self.link.stop()
        if self.uploader is not None:
            left = self.uploader.finish(CLOSE_TIMEOUT)
            if left:
                _say(f"records: {left} attempt(s) wait in {self.outbox.folder} for {self.server}; they are "
                     "sent with the next `kaxan run --server` (nothing is lost)")
        if self.db is not None:
            self.db.close()


def _say(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


class Uploader(threading.Thread):
    """Empties the outbox into the server (see module docstring); a daemon thread."""

    def __init__(self, outbox, server: str, token: str | None, log=print):
        super().__init__(name="kaxan-uploader", daemon=True)
        self.outbox, self.server, self.token, self.log = outbox, server, token, log
        self._wake = threading.Event()
        self._closing = False
        self._idle = threading.Event()
        self.uploaded = 0
        self.failures = 0
        self._said_down = False

    def wake(self) -> None:
        self._idle.clear()
        self._wake.set()

    def run(self) -> None:
        import httpx

        backoff = RETRY_MIN
        headers = {"authorization": f"Bearer {self.token}"} if self.token else {}
        with httpx.Client(timeout=httpx.Timeout(UPLOAD_TIMEOUT, connect=CONNECT_TIMEOUT), headers=headers) as http:
            while True:
                ok = self._drain(http)
                if ok:
                    backoff = RETRY_MIN
                    self._idle.set()
                else:
                    backoff = min(backoff * 2, RETRY_MAX)
                if self._closing:
                    self._idle.set()
                    return
                self._wake.wait(timeout=None if ok else backoff)
                self._wake.clear()

    def _drain(self, http) -> bool:
        """Upload every queued attempt; False when the server could not be reached."""
        import httpx

        for entry in self.outbox.pending():
            with self.outbox.claim(entry) as mine:
                if not mine:
                    continue
                try:
                    record = entry.record()
                    files = {kind: (name, data, "application/gzip" if name.endswith(".gz") else
                                    "image/png") for kind, (name, data) in entry.parts().items()}
                except (OSError, ValueError) as exc:
                    self.outbox.reject(entry, f"unreadable queue entry: {exc}")
                    continue
                import json

                try:
                    r = http.put(f"{self.server}/api/attempts/{entry.id}",
                                 data={"record": json.dumps(record)}, files=files)
                except httpx.HTTPError as exc:
                    self.failures += 1
                    if not self._said_down:
                        self._said_down = True
                        _say(f"records: {self.server} cannot be reached ({type(exc).__name__}: {exc}); "
                             f"the attempt waits in {self.outbox.folder} and is sent when it is back")
                    return False
            if r.status_code in (200, 201):
                self.outbox.done(entry)
                self.uploaded += 1
                self._said_down = False
                _say(f"records: attempt {entry.id} ({record.get('exercise')}: {record.get('result')}) "
                     f"of {record.get('trainee')} {'stored on' if r.status_code == 201 else 'was already on'} "
                     f"{self.server}")
            elif r.status_code in (401, 403):
                if not self._said_down:
                    self._said_down = True
                    _say(f"records: {self.server} refused the station ({r.status_code}: {_error(r)}); give the "
                         f"station's token in ${TOKEN_ENV} (kaxan server --add-station NAME); the attempt stays queued")
                return False
            elif 400 <= r.status_code < 500 and r.status_code not in (408, 429):
                where = self.outbox.reject(entry, f"{r.status_code}: {_error(r)}")
                _say(f"records: {self.server} refused attempt {entry.id} for good ({r.status_code}: {_error(r)}); "
                     f"kept in {where}")
            else:
                self.failures += 1
                return False
        return True

    def finish(self, timeout: float) -> int:
        """Try once more, wait up to ``timeout`` s; the number of attempts still queued."""
        self._closing = True
        self.wake()
        self.join(timeout)
        return len(self.outbox.pending())

    def wait_idle(self, timeout: float) -> bool:
        return self._idle.wait(timeout)


def _error(r) -> str:
    try:
        return str(r.json().get("error"))[:200]
    except Exception:  # noqa: BLE001 - any body
        return r.text[:200]
