"""Storing attempts once, and the questions a training centre asks of its records.

Usage::

    outcome = store_attempt(db, record, files)    # "stored" | "exists"; RecordError: "conflict"
    roster(db)                 # every trainee: attempts, exercises passed, last attempt
    progress(db)               # trainee x exercise: best score, attempts, passed, trend
    attempts(db, trainee="ana", exercise=None, limit=500)
    attempt(db, attempt_id)    # one attempt with its terms, events, files (no content)
    file_content(db, attempt_id, "telemetry")  # (bytes, media type) decoded
    logbook(db, "ana", competences)   # competence -> the passed attempts that show it

One attempt is one transaction: its record, terms, events, files and competences are stored
together or not at all.  The attempt id is the primary key, so an upload repeated after a
timeout (or two at once) stores nothing the second time: the same content is ``"exists"``,
other content under the same id is a :class:`AttemptConflict`.
"""
from __future__ import annotations

import gzip
import hashlib
import math
from dataclasses import dataclass

from sqlalchemy import func, select
from sqlalchemy.exc import IntegrityError

from .models import (Attempt, AttemptCompetence, AttemptEvent, AttemptFile, ScoreTerm, Station,
                     Trainee, utcnow)
from .record import MEDIA_TYPES, AttemptRecord, RecordError, name_key

#: files stored gzip-compressed (text compresses 3-10x; a PNG does not)
COMPRESSED = ("telemetry", "card_html")
#: attempts of a trainee at an exercise that the trend is fitted over (the latest ones)
TREND_WINDOW = 5


class AttemptConflict(RecordError):
    """An attempt id that is already stored with other content."""


def _get_or_create(session, model, name: str):
    """The row of ``model`` (Trainee, Station) with this name's key, made when missing.  A
    concurrent insert of the same name is caught by the unique key (savepoint) and read back."""
    key = name_key(name)
    row = session.scalars(select(model).where(model.key == key)).first()
    if row is not None:
        return row
    try:
        with session.begin_nested():
            row = model(name=name, key=key, created=utcnow())
            session.add(row)
            session.flush()
        return row
    except IntegrityError:
        row = session.scalars(select(model).where(model.key == key)).first()
        if row is None:          # not the name's key that clashed: a real error
            raise
        return row


def store_attempt(db, rec: AttemptRecord, files: dict, station: str | None = None) -> str:
    """Store ``rec`` and its files ({kind: bytes}, checked by record.check_files) in one
    transaction; ``station`` (the authenticated station's name) overrides the record's.
    Returns "stored" or "exists"; AttemptConflict for the same id with other content."""
    digest = rec.content_hash(files)
    station_name = station or rec.station
    try:
        with db.session(write=True) as s, s.begin():
            existing = s.get(Attempt, rec.id)
            if existing is not None:
                return _same_or_conflict(existing, digest, rec.id)
            trainee = _get_or_create(s, Trainee, rec.trainee)
            st = _get_or_create(s, Station, station_name) if station_name else None
            a = Attempt(id=rec.id, trainee=trainee, station=st, exercise=rec.exercise,
                        exercise_file=rec.exercise_file, exercise_sha256=rec.exercise_sha256,
                        started=rec.started, ended=rec.ended, duration=rec.duration, result=rec.result,
                        reason=rec.reason, score=rec.score, max_points=rec.max_points,
                        counted=rec.counted, received=utcnow(), content_sha256=digest)
            a.terms = [ScoreTerm(position=i, metric=t.metric, name=t.name, value=t.value,
                                 value_text=t.value_text, points=t.points, max_points=t.max_points,
                                 good=t.good, bad=t.bad) for i, t in enumerate(rec.terms)]
            a.events = [AttemptEvent(seq=i, t=e.t, kind=e.kind, text=e.text) for i, e in enumerate(rec.events)]
            a.competences = [AttemptCompetence(competence=c) for c in rec.competences]
            a.files = [_file(kind, data) for kind, data in files.items()]
            s.add(a)
    except IntegrityError:           # the same id stored meanwhile by a concurrent upload
        with db.session() as s:
            existing = s.get(Attempt, rec.id)
            if existing is None:
                raise
            return _same_or_conflict(existing, digest, rec.id)
    return "stored"


def _same_or_conflict(existing, digest: str, attempt_id: str) -> str:
    if existing.content_sha256 == digest:
        return "exists"
    raise AttemptConflict(f"attempt {attempt_id}: already stored with other content (an attempt id "
                          "is used once)")


def _file(kind: str, data: bytes) -> AttemptFile:
    packed = gzip.compress(data, compresslevel=6, mtime=0) if kind in COMPRESSED else data
    return AttemptFile(kind=kind, media_type=MEDIA_TYPES[kind], encoding="gzip" if kind in COMPRESSED else "identity",
                       size=len(data), sha256=hashlib.sha256(data).hexdigest(), content=packed)


# -- questions -------------------------------------------------------------------------------------
def trainee(db, name: str):
    with db.session() as s:
        return s.scalars(select(Trainee).where(Trainee.key == name_key(name))).first()


def roster(db) -> list[dict]:
    """Every trainee, by name: attempts, distinct exercises passed, last attempt's time."""
    with db.session() as s:
        names = dict(s.execute(select(Trainee.id, Trainee.name)).all())
        stats = {tid: (k, last) for tid, k, last in s.execute(
            select(Attempt.trainee_id, func.count(), func.max(Attempt.started)).group_by(Attempt.trainee_id))}
        passed = dict(s.execute(select(Attempt.trainee_id, func.count(func.distinct(Attempt.exercise)))
                                .where(Attempt.result == "PASS").group_by(Attempt.trainee_id)).all())
    out = [{"name": n, "attempts": stats.get(tid, (0, None))[0], "last": stats.get(tid, (0, None))[1],
            "passed": passed.get(tid, 0)} for tid, n in names.items()]
    out.sort(key=lambda r: name_key(r["name"]))
    return out


def exercises(db) -> list[str]:
    with db.session() as s:
        return sorted(s.scalars(select(Attempt.exercise).distinct()).all())


def trend(scores: list[float]) -> float | None:
    """Least-squares slope of the scores over the attempt number (points per attempt), of the
    last TREND_WINDOW attempts; None with fewer than two."""
    ys = [y for y in scores[-TREND_WINDOW:]]
    n = len(ys)
    if n < 2:
        return None
    mx, my = (n - 1) / 2.0, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in range(n))
    return sum((x - mx) * (y - my) for x, y in enumerate(ys)) / sxx


@dataclass
class Cell:
    attempts: int
    best: float | None          # best counted score (passed attempts), None if none passed
    passed: bool
    scores: list                # the latest attempts' scores, oldest first (a failed one scores 0)
    last: str                   # result of the latest attempt

    @property
    def trend(self) -> float | None:
        return trend(self.scores)


#: attempts per cell whose scores the matrix shows (the sparkline; the trend takes TREND_WINDOW)
RECENT = 8


def progress(db, trainee_name: str | None = None) -> dict:
    """{"exercises": [...], "rows": [{"trainee": name, "cells": {exercise: Cell}}]}: the counts
    and best scores aggregated by the database, the scores of the RECENT latest attempts of
    each cell (oldest first) for the trend."""
    from sqlalchemy import case

    where = [] if trainee_name is None else [Trainee.key == name_key(trainee_name)]
    passed = case((Attempt.result == "PASS", 1), else_=0)
    agg = (select(Attempt.trainee_id, Attempt.exercise, func.count(), func.max(passed),
                  func.max(case((Attempt.result == "PASS", Attempt.score), else_=None)))
           .join(Trainee, Trainee.id == Attempt.trainee_id).where(*where)
           .group_by(Attempt.trainee_id, Attempt.exercise))
    rank = func.row_number().over(partition_by=(Attempt.trainee_id, Attempt.exercise),
                                  order_by=(Attempt.started.desc(), Attempt.id.desc())).label("rank")
    ranked = (select(Attempt.trainee_id, Attempt.exercise, Attempt.score, Attempt.result, rank)
              .join(Trainee, Trainee.id == Attempt.trainee_id).where(*where).subquery())
    recent = select(ranked.c.trainee_id, ranked.c.exercise, ranked.c.score, ranked.c.result, ranked.c.rank) \
        .where(ranked.c.rank <= RECENT)
    with db.session() as s:
        names = dict(s.execute(select(Trainee.id, Trainee.name).where(*where)).all())
        counts = s.execute(agg).all()
        latest = s.execute(recent).all()
    # the two queries may see different attempts (an upload between them, on a database that
    # reads committed rows): each cell is made from what its own query saw
    recent_of: dict = {}
    for tid, exercise, score, result, r in latest:
        recent_of.setdefault((tid, exercise), []).append((r, score if score is not None else 0.0, result))
    cells: dict = {}
    for tid, exercise, k, was_passed, best in counts:
        cells.setdefault(tid, {})[exercise] = Cell(k, best, bool(was_passed), [], "")
    for (tid, exercise), ranked_rows in recent_of.items():
        ranked_rows.sort(reverse=True)                        # oldest first
        c = cells.setdefault(tid, {}).setdefault(exercise, Cell(len(ranked_rows), None, False, [], ""))
        c.scores = [score for _, score, _ in ranked_rows]
        c.last = ranked_rows[-1][2]
    rows = sorted(names.items(), key=lambda kv: name_key(kv[1]))
    if trainee_name is not None:
        rows = [kv for kv in rows if kv[0] in cells]
    return {"exercises": sorted({e for c in cells.values() for e in c}),
            "rows": [{"trainee": n, "cells": cells.get(tid, {})} for tid, n in rows]}


def _summary(a: Attempt, trainee_name: str, station_name: str | None) -> dict:
    return {"id": a.id, "trainee": trainee_name, "station": station_name, "exercise": a.exercise,
            "result": a.result, "score": a.score, "max_points": a.max_points, "counted": a.counted,
            "started": a.started.isoformat(), "ended": a.ended.isoformat(), "duration": a.duration,
            "reason": a.reason}


def attempts(db, trainee: str | None = None, exercise: str | None = None, limit: int = 500,
             offset: int = 0) -> list[dict]:
    """Attempts, newest first, as API summaries."""
    q = (select(Attempt, Trainee.name, Station.name).join(Trainee, Attempt.trainee_id == Trainee.id)
         .outerjoin(Station, Attempt.station_id == Station.id)
         .order_by(Attempt.started.desc(), Attempt.id).limit(limit).offset(offset))
    if trainee is not None:
        q = q.where(Trainee.key == name_key(trainee))
    if exercise is not None:
        q = q.where(Attempt.exercise == exercise)
    with db.session() as s:
        return [_summary(a, tn, sn) for a, tn, sn in s.execute(q).all()]


def attempt(db, attempt_id: str) -> dict | None:
    """One attempt: its summary plus terms, events, competences and files (without content)."""
    from sqlalchemy.orm import selectinload

    with db.session() as s:
        a = s.scalars(select(Attempt).where(Attempt.id == attempt_id)
                      .options(selectinload(Attempt.terms), selectinload(Attempt.events),
                               selectinload(Attempt.files), selectinload(Attempt.competences),
                               selectinload(Attempt.trainee), selectinload(Attempt.station))).first()
        if a is None:
            return None
        out = _summary(a, a.trainee.name, a.station.name if a.station else None)
        out.update(exercise_file=a.exercise_file, exercise_sha256=a.exercise_sha256,
                   received=a.received.isoformat(),
                   terms=[{"metric": t.metric, "name": t.name, "value": t.value, "value_text": t.value_text,
                           "points": t.points, "max_points": t.max_points, "good": t.good, "bad": t.bad}
                          for t in a.terms],
                   events=[{"t": e.t, "kind": e.kind, "text": e.text} for e in a.events],
                   competences=[c.competence for c in a.competences],
                   files={f.kind: {"media_type": f.media_type, "size": f.size, "sha256": f.sha256} for f in a.files})
        return out


def file_content(db, attempt_id: str, kind: str):
    """(decoded bytes, media type) of one of an attempt's files, or None."""
    with db.session() as s:
        f = s.get(AttemptFile, (attempt_id, kind))
        if f is None:
            return None
        data = f.content
        return (gzip.decompress(data) if f.encoding == "gzip" else data), f.media_type


def logbook(db, name: str, competences) -> list[dict]:
    """The trainee's logbook: for each competence of the centre's list (then any other an
    attempt named), the passed attempts that show it, oldest first, and the attempts tried."""
    q = (select(AttemptCompetence.competence, Attempt.id, Attempt.exercise, Attempt.started, Attempt.result,
                Attempt.score, Attempt.max_points)
         .join(Attempt, Attempt.id == AttemptCompetence.attempt_id)
         .join(Trainee, Trainee.id == Attempt.trainee_id)
         .where(Trainee.key == name_key(name)).order_by(Attempt.started, Attempt.id))
    with db.session() as s:
        rows = s.execute(q).all()
    by: dict = {}
    for comp, aid, exercise, started, result, score, max_points in rows:
        e = by.setdefault(comp, {"shown_by": [], "tried": 0})
        e["tried"] += 1
        if result == "PASS":
            e["shown_by"].append({"id": aid, "exercise": exercise, "started": started, "score": score,
                                  "max_points": max_points})
    out = []
    listed = []
    for c in competences:
        listed.append(c.id)
        e = by.get(c.id, {"shown_by": [], "tried": 0})
        out.append({"id": c.id, "title": c.title, "description": c.description, "listed": True,
                    "shown": bool(e["shown_by"]), "first": e["shown_by"][0]["started"] if e["shown_by"] else None,
                    **e})
    for comp in sorted(set(by) - set(listed)):
        e = by[comp]
        out.append({"id": comp, "title": comp, "description": "not in this centre's competence list",
                    "listed": False, "shown": bool(e["shown_by"]),
                    "first": e["shown_by"][0]["started"] if e["shown_by"] else None, **e})
    return out


def counts(db) -> dict:
    with db.session() as s:
        return {"trainees": s.scalar(select(func.count()).select_from(Trainee)),
                "attempts": s.scalar(select(func.count()).select_from(Attempt))}


def finite_or_none(v):
    return v if isinstance(v, float) and math.isfinite(v) else None
