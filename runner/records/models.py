"""The tables of the trainee records (SQLAlchemy 2 declarative models).

Every change here comes with a migration in ``migrations/versions/`` (``tools/new-migration
"what changed"`` writes its first draft); ``tests/test_records.py`` checks that the migrations
at head make exactly these tables, on SQLite and on PostgreSQL.

An attempt (``attempt``) is one flight of one exercise by one trainee at one station, keyed by
the id the station gave it (a UUID: an upload repeated after a timeout finds it and stores
nothing).  Its score breakdown (``score_term``), its events (``attempt_event``), the files
(``attempt_file``: the telemetry CSV and the report card's PNG and HTML, compressed where that
pays) and the competences its exercise assesses (``attempt_competence``) hang off it and go
with it.  Names are kept as given (``name``) and compared case-blind (``key``).
"""
from __future__ import annotations

import datetime as dt

from sqlalchemy import (Boolean, CheckConstraint, DateTime, Float, ForeignKey, Index, Integer,
                        LargeBinary, MetaData, String, Text, TypeDecorator)
from sqlalchemy.orm import DeclarativeBase, Mapped, deferred, mapped_column, relationship

#: names of constraints and indexes, so that a migration and the models name them alike on
#: every database (Alembic's batch mode on SQLite needs named constraints)
NAMING = {
    "ix": "ix_%(column_0_label)s",
    "uq": "uq_%(table_name)s_%(column_0_name)s",
    "ck": "ck_%(table_name)s_%(constraint_name)s",
    "fk": "fk_%(table_name)s_%(column_0_name)s_%(referred_table_name)s",
    "pk": "pk_%(table_name)s",
}
RESULTS = ("PASS", "FAIL", "INCOMPLETE")
FILE_KINDS = ("telemetry", "card_png", "card_html")
NAME_MAX = 64


class UTCDateTime(TypeDecorator):
    """A point in time, stored as UTC; read back timezone-aware on every database (SQLite keeps
    no zone)."""

    impl = DateTime(timezone=True)
    cache_ok = True

    def process_bind_param(self, value, dialect):
        if value is None:
            return None
        if value.tzinfo is None:
            raise ValueError("a naive datetime: give the time zone (UTC)")
        value = value.astimezone(dt.timezone.utc)
        return value.replace(tzinfo=None) if dialect.name == "sqlite" else value

    def process_result_value(self, value, dialect):
        if value is None:
            return None
        if value.tzinfo is None:
            return value.replace(tzinfo=dt.timezone.utc)
        return value.astimezone(dt.timezone.utc)


def utcnow() -> dt.datetime:
    return dt.datetime.now(dt.timezone.utc)


class Base(DeclarativeBase):
    metadata = MetaData(naming_convention=NAMING)


class Trainee(Base):
    __tablename__ = "trainee"
    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    name: Mapped[str] = mapped_column(String(NAME_MAX))
    key: Mapped[str] = mapped_column(String(NAME_MAX), unique=True)
    created: Mapped[dt.datetime] = mapped_column(UTCDateTime())
    attempts: Mapped[list[Attempt]] = relationship(back_populates="trainee")


class Station(Base):
    __tablename__ = "station"
    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    name: Mapped[str] = mapped_column(String(NAME_MAX))
    key: Mapped[str] = mapped_column(String(NAME_MAX), unique=True)
    #: sha256 of the station's token (a random 192-bit secret: a fast hash is enough), or None
    #: for a station that has only ever uploaded to an open (loopback) server
    token_hash: Mapped[str | None] = mapped_column(String(64), unique=True)
    created: Mapped[dt.datetime] = mapped_column(UTCDateTime())


class Instructor(Base):
    __tablename__ = "instructor"
    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    name: Mapped[str] = mapped_column(String(NAME_MAX))
    key: Mapped[str] = mapped_column(String(NAME_MAX), unique=True)
    password_hash: Mapped[str] = mapped_column(String(255))     # argon2id, with its parameters
    created: Mapped[dt.datetime] = mapped_column(UTCDateTime())


class Setting(Base):
    """The server's own values (the secret that signs its session cookies)."""
    __tablename__ = "setting"
    key: Mapped[str] = mapped_column(String(64), primary_key=True)
    value: Mapped[str] = mapped_column(Text)


class Attempt(Base):
    __tablename__ = "attempt"
    __table_args__ = (
        CheckConstraint("result IN ('PASS', 'FAIL', 'INCOMPLETE')", name="result"),
        Index("ix_attempt_trainee_exercise", "trainee_id", "exercise"),
    )
    id: Mapped[str] = mapped_column(String(36), primary_key=True)          # the station's UUID
    trainee_id: Mapped[int] = mapped_column(ForeignKey("trainee.id"))
    station_id: Mapped[int | None] = mapped_column(ForeignKey("station.id"))
    exercise: Mapped[str] = mapped_column(String(120))                     # the exercise's name
    exercise_file: Mapped[str] = mapped_column(String(255))                # as the station has it
    exercise_sha256: Mapped[str] = mapped_column(String(64))
    started: Mapped[dt.datetime] = mapped_column(UTCDateTime(), index=True)
    ended: Mapped[dt.datetime] = mapped_column(UTCDateTime())
    duration: Mapped[float] = mapped_column(Float)                         # simulated s
    result: Mapped[str] = mapped_column(String(16))
    reason: Mapped[str] = mapped_column(String(500))
    score: Mapped[float | None] = mapped_column(Float)
    max_points: Mapped[float | None] = mapped_column(Float)
    counted: Mapped[bool] = mapped_column(Boolean)
    received: Mapped[dt.datetime] = mapped_column(UTCDateTime())
    #: sha256 over the record and its files as uploaded: the same id with other content is refused
    content_sha256: Mapped[str] = mapped_column(String(64))

    trainee: Mapped[Trainee] = relationship(back_populates="attempts")
    station: Mapped[Station | None] = relationship()
    terms: Mapped[list[ScoreTerm]] = relationship(order_by="ScoreTerm.position", cascade="all, delete-orphan")
    events: Mapped[list[AttemptEvent]] = relationship(order_by="AttemptEvent.seq", cascade="all, delete-orphan")
    files: Mapped[list[AttemptFile]] = relationship(cascade="all, delete-orphan")
    competences: Mapped[list[AttemptCompetence]] = relationship(cascade="all, delete-orphan")


class ScoreTerm(Base):
    __tablename__ = "score_term"
    attempt_id: Mapped[str] = mapped_column(ForeignKey("attempt.id", ondelete="CASCADE"), primary_key=True)
    position: Mapped[int] = mapped_column(Integer, primary_key=True)
    metric: Mapped[str] = mapped_column(String(32))
    name: Mapped[str] = mapped_column(String(80))
    value: Mapped[float | None] = mapped_column(Float)
    value_text: Mapped[str] = mapped_column(String(40))
    points: Mapped[float] = mapped_column(Float)
    max_points: Mapped[float] = mapped_column(Float)
    good: Mapped[float] = mapped_column(Float)
    bad: Mapped[float] = mapped_column(Float)


class AttemptEvent(Base):
    __tablename__ = "attempt_event"
    attempt_id: Mapped[str] = mapped_column(ForeignKey("attempt.id", ondelete="CASCADE"), primary_key=True)
    seq: Mapped[int] = mapped_column(Integer, primary_key=True)
    t: Mapped[float] = mapped_column(Float)
    kind: Mapped[str] = mapped_column(String(32))
    text: Mapped[str] = mapped_column(String(1000))


class AttemptFile(Base):
    __tablename__ = "attempt_file"
    attempt_id: Mapped[str] = mapped_column(ForeignKey("attempt.id", ondelete="CASCADE"), primary_key=True)
    kind: Mapped[str] = mapped_column(String(16), primary_key=True)       # FILE_KINDS
    media_type: Mapped[str] = mapped_column(String(64))
    encoding: Mapped[str] = mapped_column(String(16))                     # "gzip" or "identity"
    size: Mapped[int] = mapped_column(Integer)                            # bytes, decoded
    sha256: Mapped[str] = mapped_column(String(64))                       # of the decoded bytes
    content: Mapped[bytes] = deferred(mapped_column(LargeBinary, nullable=False))


class AttemptCompetence(Base):
    """A competence the attempt's exercise assesses (as the exercise file named it then)."""
    __tablename__ = "attempt_competence"
    attempt_id: Mapped[str] = mapped_column(ForeignKey("attempt.id", ondelete="CASCADE"), primary_key=True)
    competence: Mapped[str] = mapped_column(String(NAME_MAX), primary_key=True, index=True)
