"""An attempt as it travels from a station to the records, and the checks it passes on the way.

Usage::

    rec = AttemptRecord.from_json(json.loads(body))      # RecordError naming the field
    files = check_files({"telemetry": csv_bytes, "card_png": png, "card_html": page})
    rec.to_json()                                         # what a station sends

Everything from outside is hostile: a name is 1..64 characters of letters, digits, spaces and
``. ' _ -`` that starts with a letter or digit (no ``/``, no ``..``, no control characters:
:func:`check_name`); an attempt id is a UUID; every number is finite, every text bounded, every
list bounded; the telemetry must read as a telemetry CSV with the columns a report card needs,
the PNG must be a PNG, the HTML UTF-8.  A :class:`RecordError` says which field is wrong and why.
"""
from __future__ import annotations

import datetime as dt
import hashlib
import json
import math
import re
import unicodedata
import uuid
from dataclasses import asdict, dataclass, field

from ..common.errors import InputError
from .models import FILE_KINDS, NAME_MAX, RESULTS

MAX_EVENTS = 20_000
MAX_TERMS = 64
MAX_COMPETENCES = 32
TEXT_MAX = 1000
#: decoded size limits of the files [bytes] (an exercise's telemetry is a few MB)
FILE_LIMITS = {"telemetry": 256 << 20, "card_png": 16 << 20, "card_html": 32 << 20}
MEDIA_TYPES = {"telemetry": "text/csv", "card_png": "image/png", "card_html": "text/html"}
#: the columns a recorded attempt must have (a report card can be rebuilt from them)
TELEMETRY_COLUMNS = ("time", "x", "y", "z", "psi", "u", "v", "w", "V1", "V2", "V3", "V4",
                     "depth_ref", "heading_ref")

_NAME = re.compile(r"[^\W_](?:[\w .'-]*[^\W_])?\Z")
_COMPETENCE = re.compile(r"[a-z0-9](?:[a-z0-9-]{0,62}[a-z0-9])?\Z")
_SHA256 = re.compile(r"[0-9a-f]{64}\Z")


class RecordError(InputError, ValueError):
    """An attempt record, a name or a file that is not acceptable (names the field)."""


def check_name(value, what: str = "name") -> str:
    """A trainee's, station's or instructor's name, NFC-normalised; RecordError otherwise."""
    if not isinstance(value, str):
        raise RecordError(f"{what}: expected a text, got {type(value).__name__}")
    name = unicodedata.normalize("NFC", value.strip())
    if not 1 <= len(name) <= NAME_MAX:
        raise RecordError(f"{what}: 1..{NAME_MAX} characters, got {len(name)}")
    if ".." in name or "  " in name or not _NAME.match(name):
        raise RecordError(f"{what} {name[:80]!r}: letters, digits, spaces and . ' _ - only, starting and "
                          "ending with a letter or digit (no '/', '..' or control characters)")
    return name


def name_key(name: str) -> str:
    """The case-blind key a name is found by ("Ana" and "ana" are one trainee)."""
    return unicodedata.normalize("NFC", name).casefold()


def check_competence(value, what: str = "competence") -> str:
    if not isinstance(value, str) or not _COMPETENCE.match(value):
        raise RecordError(f"{what}: expected an id of a-z, 0-9 and '-' (1..64 characters), got "
                          f"{str(value)[:80]!r}")
    return value


def _text(d: dict, key: str, limit: int = TEXT_MAX, empty: bool = True) -> str:
    v = d.get(key, "" if empty else None)
    if not isinstance(v, str):
        raise RecordError(f"{key}: expected a text, got {type(v).__name__}")
    if len(v) > limit:
        raise RecordError(f"{key}: at most {limit} characters, got {len(v)}")
    if not empty and not v.strip():
        raise RecordError(f"{key}: must not be empty")
    if any(unicodedata.category(c) == "Cc" and c not in "\n\t" for c in v):
        raise RecordError(f"{key}: control characters are not allowed")
    return v


def _number(d: dict, key: str, optional: bool = False, lo: float = -1e12, hi: float = 1e12):
    v = d.get(key)
    if v is None and optional:
        return None
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise RecordError(f"{key}: expected a number, got {type(v).__name__ if v is not None else 'nothing'}")
    v = float(v)
    if not math.isfinite(v) or not lo <= v <= hi:
        raise RecordError(f"{key}: expected a finite number in {lo:g}..{hi:g}, got {v!r}")
    return v


def _time(d: dict, key: str) -> dt.datetime:
    v = d.get(key)
    if not isinstance(v, str) or len(v) > 40:
        raise RecordError(f"{key}: expected an ISO 8601 time with its zone, got {str(v)[:40]!r}")
    try:
        t = dt.datetime.fromisoformat(v)
    except ValueError:
        raise RecordError(f"{key}: not an ISO 8601 time: {v!r}") from None
    if t.tzinfo is None:
        raise RecordError(f"{key}: {v!r} has no time zone (give UTC, e.g. +00:00)")
    return t.astimezone(dt.timezone.utc)


def _list(d: dict, key: str, limit: int) -> list:
    v = d.get(key, [])
    if not isinstance(v, list):
        raise RecordError(f"{key}: expected a list, got {type(v).__name__}")
    if len(v) > limit:
        raise RecordError(f"{key}: at most {limit} entries, got {len(v)}")
    return v


def check_attempt_id(value) -> str:
    try:
        u = uuid.UUID(str(value))
    except (ValueError, TypeError, AttributeError):
        raise RecordError(f"attempt id {str(value)[:60]!r}: expected a UUID") from None
    if str(value).lower() != str(u):
        raise RecordError(f"attempt id {str(value)[:60]!r}: write it as {u}")
    return str(u)


@dataclass
class Term:
    metric: str
    name: str
    value: float | None
    value_text: str
    points: float
    max_points: float
    good: float
    bad: float


@dataclass
class Event:
    t: float
    kind: str
    text: str


@dataclass
class AttemptRecord:
    """What a station reports of an attempt (the files travel beside it)."""

    id: str
    trainee: str
    exercise: str
    exercise_file: str
    exercise_sha256: str
    started: dt.datetime
    ended: dt.datetime
    duration: float
    result: str
    reason: str = ""
    score: float | None = None
    max_points: float | None = None
    counted: bool = False
    station: str | None = None
    competences: list = field(default_factory=list)
    terms: list = field(default_factory=list)
    events: list = field(default_factory=list)

    def to_json(self) -> dict:
        d = asdict(self)
        d["started"] = self.started.isoformat()
        d["ended"] = self.ended.isoformat()
        return d

    @classmethod
    def from_json(cls, d) -> AttemptRecord:
        if not isinstance(d, dict):
            raise RecordError(f"the attempt record must be a JSON object, got {type(d).__name__}")
        known = set(cls.__dataclass_fields__)
        extra = sorted(set(d) - known)
        if extra:
            raise RecordError(f"unknown field(s) {', '.join(repr(e[:40]) for e in extra[:5])}")
        result = d.get("result")
        if result not in RESULTS:
            raise RecordError(f"result: one of {', '.join(RESULTS)}, got {str(result)[:40]!r}")
        sha = d.get("exercise_sha256")
        if not isinstance(sha, str) or not _SHA256.match(sha):
            raise RecordError("exercise_sha256: expected 64 hex digits (sha256 of the exercise file)")
        counted = d.get("counted", False)
        if not isinstance(counted, bool):
            raise RecordError("counted: expected true or false")
        station = d.get("station")
        terms = []
        for i, t in enumerate(_list(d, "terms", MAX_TERMS), start=1):
            if not isinstance(t, dict) or set(t) - set(Term.__dataclass_fields__):
                raise RecordError(f"terms #{i}: expected an object with {', '.join(Term.__dataclass_fields__)}")
            try:
                terms.append(Term(metric=_text(t, "metric", 32, empty=False), name=_text(t, "name", 80),
                                  value=_number(t, "value", optional=True), value_text=_text(t, "value_text", 40),
                                  points=_number(t, "points"), max_points=_number(t, "max_points"),
                                  good=_number(t, "good"), bad=_number(t, "bad")))
            except RecordError as exc:
                raise RecordError(f"terms #{i} {exc}") from None
        events = []
        for i, e in enumerate(_list(d, "events", MAX_EVENTS), start=1):
            if not isinstance(e, dict) or set(e) != {"t", "kind", "text"}:
                raise RecordError(f"events #{i}: expected an object with t, kind, text")
            try:
                events.append(Event(t=_number(e, "t", lo=-1e9, hi=1e9), kind=_text(e, "kind", 32, empty=False),
                                    text=_text(e, "text", TEXT_MAX)))
            except RecordError as exc:
                raise RecordError(f"events #{i} {exc}") from None
        competences = [check_competence(c, f"competences #{i}")
                       for i, c in enumerate(_list(d, "competences", MAX_COMPETENCES), start=1)]
        if len(set(competences)) != len(competences):
            raise RecordError("competences: a competence is named twice")
        rec = cls(id=check_attempt_id(d.get("id")), trainee=check_name(d.get("trainee"), "trainee"),
                  station=None if station is None else check_name(station, "station"),
                  exercise=_text(d, "exercise", 120, empty=False),
                  exercise_file=_text(d, "exercise_file", 255, empty=False), exercise_sha256=sha,
                  started=_time(d, "started"), ended=_time(d, "ended"),
                  duration=_number(d, "duration", lo=0.0, hi=1e7), result=result,
                  reason=_text(d, "reason", 500), score=_number(d, "score", optional=True, lo=0.0, hi=1e6),
                  max_points=_number(d, "max_points", optional=True, lo=0.0, hi=1e6), counted=counted,
                  competences=competences, terms=terms, events=events)
        if rec.ended < rec.started:
            raise RecordError("ended: before started")
        return rec

    def content_hash(self, files: dict) -> str:
        """sha256 of the record and its files (the same id with other content is a conflict)."""
        h = hashlib.sha256(json.dumps(self.to_json(), sort_keys=True, separators=(",", ":")).encode())
        for kind in sorted(files):
            h.update(kind.encode() + b"\0" + hashlib.sha256(files[kind]).digest())
        return h.hexdigest()


def check_files(files: dict) -> dict:
    """{kind: bytes} of an attempt, each checked for what it must be; RecordError otherwise.
    The telemetry is required, the card's PNG and HTML are optional."""
    extra = sorted(set(files) - set(FILE_KINDS))
    if extra:
        raise RecordError(f"unknown file(s) {', '.join(repr(e[:40]) for e in extra)} "
                          f"(known: {', '.join(FILE_KINDS)})")
    if "telemetry" not in files:
        raise RecordError("telemetry: the attempt's telemetry CSV is missing")
    for kind, data in files.items():
        if len(data) > FILE_LIMITS[kind]:
            raise RecordError(f"{kind}: {len(data)} bytes, at most {FILE_LIMITS[kind]}")
    check_telemetry(files["telemetry"])
    png = files.get("card_png")
    if png is not None and not png.startswith(b"\x89PNG\r\n\x1a\n"):
        raise RecordError("card_png: not a PNG file")
    page = files.get("card_html")
    if page is not None:
        try:
            page.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise RecordError(f"card_html: not UTF-8 text (byte {exc.start})") from None
    return files


def check_telemetry(data: bytes) -> int:
    """The number of rows of a telemetry CSV given as bytes; RecordError naming what is wrong."""
    import os
    import tempfile

    from ..formats.telemetry import read_telemetry

    fd, tmp = tempfile.mkstemp(prefix="kaxan-upload-", suffix=".csv")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        try:
            cols = read_telemetry(tmp, columns=list(TELEMETRY_COLUMNS))
        except (ValueError, KeyError, UnicodeDecodeError, InputError) as exc:
            msg = str(exc).replace(tmp, "telemetry")
            raise RecordError(f"telemetry: not a telemetry CSV: {msg}") from None
    finally:
        os.unlink(tmp)
    missing = [c for c in TELEMETRY_COLUMNS if c not in cols]
    if missing:
        raise RecordError(f"telemetry: lacks column(s) {', '.join(missing)}")
    rows = len(cols["time"])
    if rows == 0:
        raise RecordError("telemetry: no rows")
    return rows
