"""Opening the records database by URL, its schema brought to this version by the migrations.

Usage::

    from kaxan.runner.records.db import open_database

    db = open_database()                                   # SQLite in the user's data folder
    db = open_database("postgresql://kaxan@db.centre/kaxan")   # a centre's server (psycopg 3)
    with db.session() as s, s.begin(): ...                 # one transaction
    db.close()

URLs: ``sqlite:///PATH`` or a plain file path (SQLite), ``postgresql://...`` (psycopg 3 is the
driver: ``postgresql+psycopg://`` is the same).  The default is ``$KAXAN_DB`` or
``records.sqlite`` in the user's data folder (platformdirs: ``~/.local/share/kaxan`` on Linux).
:func:`open_database` upgrades the schema to the newest migration (``upgrade=False`` only
checks it): a database made by an older kaxan keeps its data and gains the new tables; one made
by a newer kaxan is refused, naming both versions.  Two processes opening a new database at
once migrate it once (an advisory lock on PostgreSQL, a file lock beside an SQLite file).
Every failure to open is a :class:`DatabaseError` naming the URL (password hidden) and why.
"""
from __future__ import annotations

import contextlib
import fcntl
import os
from pathlib import Path

from ..common.errors import InputError

ENV_URL = "KAXAN_DB"
MIGRATIONS = Path(__file__).resolve().parent / "migrations"
#: pg_advisory_lock key of the migrations ("kaxanrec")
_PG_LOCK = 0x6B6178616E726563 & 0x7FFFFFFFFFFFFFFF


class DatabaseError(InputError):
    """A database that cannot be opened or used (its URL, password hidden, and why)."""


def data_dir() -> Path:
    """The user's data folder of kaxan ($KAXAN_DATA_DIR, else platformdirs' user data dir)."""
    own = os.environ.get("KAXAN_DATA_DIR")
    if own:
        return Path(own)
    import platformdirs

    return Path(platformdirs.user_data_dir("kaxan", appauthor=False))


def default_url() -> str:
    return os.environ.get(ENV_URL) or f"sqlite:///{data_dir() / 'records.sqlite'}"


def make_url(text: str | None):
    """A database URL (sqlalchemy URL) from what a user typed; DatabaseError if it is none we use."""
    from sqlalchemy.engine import make_url as parse
    from sqlalchemy.exc import ArgumentError

    text = default_url() if text in (None, "") else str(text)
    if "://" not in text:                       # a plain path: an SQLite file
        text = f"sqlite:///{Path(text).expanduser().resolve()}"
    try:
        url = parse(text)
    except (ArgumentError, ValueError) as exc:
        raise DatabaseError(f"--db {text}: not a database URL ({exc})") from None
    backend = url.get_backend_name()
    if backend == "postgresql":
        if url.get_driver_name() not in ("psycopg", "psycopg2", ""):
            pass
        return url.set(drivername="postgresql+psycopg")
    if backend == "sqlite":
        if url.database in (None, "", ":memory:"):
            raise DatabaseError(f"--db {text}: an SQLite database needs a file (sqlite:///PATH)")
        return url.set(drivername="sqlite")
    raise DatabaseError(f"--db {shown(url)}: only sqlite:///PATH and postgresql://... are supported")


def shown(url) -> str:
    return url.render_as_string(hide_password=True)


def _sqlite_pragmas(dbapi_conn, _record):
    # the driver's own transaction handling issues BEGIN late and lets a RELEASE SAVEPOINT
    # commit: SQLAlchemy begins the transactions itself instead (_sqlite_begin), so a failed
    # attempt rolls back whole, savepoints included
    dbapi_conn.isolation_level = None
    cur = dbapi_conn.cursor()
    cur.execute("PRAGMA foreign_keys=ON")
    cur.execute("PRAGMA journal_mode=WAL")        # readers do not wait for the writer
    cur.execute("PRAGMA synchronous=NORMAL")
    cur.execute("PRAGMA busy_timeout=30000")      # a second writer waits, it does not fail
    cur.close()


def _sqlite_begin(conn):
    # a writing session takes the write lock at once (waiting for it up to busy_timeout): a
    # transaction that read first and writes later could not wait for it, only fail
    immediate = conn.get_execution_options().get("kaxan_write")
    conn.exec_driver_sql("BEGIN IMMEDIATE" if immediate else "BEGIN")


class Database:
    """An engine and its sessions (``expire_on_commit=False``: objects stay readable after)."""

    def __init__(self, url):
        from sqlalchemy import create_engine, event
        from sqlalchemy.orm import sessionmaker

        self.url = url
        self.dialect = url.get_backend_name()
        if self.dialect == "sqlite":
            path = Path(url.database)
            try:
                path.parent.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise DatabaseError(f"--db {shown(url)}: cannot create {path.parent}: {exc.strerror or exc}") from None
            self.engine = create_engine(url, connect_args={"timeout": 30, "check_same_thread": False},
                                        pool_size=8, max_overflow=16)
            event.listen(self.engine, "connect", _sqlite_pragmas)
            event.listen(self.engine, "begin", _sqlite_begin)
        else:
            self.engine = create_engine(url, pool_size=10, max_overflow=20, pool_pre_ping=True)
        self.Session = sessionmaker(self.engine, expire_on_commit=False)
        self.WriteSession = sessionmaker(self.engine.execution_options(kaxan_write=True), expire_on_commit=False)

    @property
    def name(self) -> str:
        return shown(self.url)

    def session(self, write: bool = False):
        """A session; ``write``: one that will write (on SQLite it takes the write lock first)."""
        return self.WriteSession() if write else self.Session()

    def close(self) -> None:
        self.engine.dispose()


def alembic_config(connection=None):
    """An Alembic configuration of the shipped migrations (no alembic.ini needed)."""
    from alembic.config import Config

    from .models import Base

    cfg = Config()
    cfg.set_main_option("script_location", str(MIGRATIONS))
    cfg.attributes["metadata"] = Base.metadata
    if connection is not None:
        cfg.attributes["connection"] = connection
    return cfg


def head_revision() -> str:
    from alembic.script import ScriptDirectory

    return ScriptDirectory.from_config(alembic_config()).get_current_head()


def current_revision(connection) -> str | None:
    from alembic.runtime.migration import MigrationContext

    return MigrationContext.configure(connection).get_current_revision()


@contextlib.contextmanager
def _migration_lock(db: Database, connection):
    if db.dialect == "postgresql":
        from sqlalchemy import text

        connection.execute(text("SELECT pg_advisory_lock(:k)"), {"k": _PG_LOCK})
        connection.commit()
        try:
            yield
        finally:
            connection.execute(text("SELECT pg_advisory_unlock(:k)"), {"k": _PG_LOCK})
            connection.commit()
        return
    lock = Path(db.url.database + ".migrate.lock")
    fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o600)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)       # blocking: the other process finishes first
        yield
    finally:
        os.close(fd)


def upgrade(db: Database, revision: str = "head") -> None:
    """Bring the schema to ``revision`` (default the newest) under the migration lock."""
    from alembic import command

    with db.engine.connect() as conn, _migration_lock(db, conn):
        command.upgrade(alembic_config(conn), revision)
        conn.commit()


def open_database(url: str | None = None, upgrade_schema: bool = True) -> Database:
    """The records database at ``url`` (see module docstring), its schema at this version."""
    from alembic.script import ScriptDirectory
    from sqlalchemy.exc import DBAPIError, SQLAlchemyError

    parsed = make_url(url)
    db = Database(parsed)
    try:
        with db.engine.connect() as conn:
            have = current_revision(conn)
        known = {s.revision for s in ScriptDirectory.from_config(alembic_config()).walk_revisions()}
        if have is not None and have not in known:
            raise DatabaseError(f"--db {db.name}: the schema is at revision {have}, which this kaxan does "
                                f"not know (a newer kaxan made it; this one reaches {head_revision()})")
        if upgrade_schema and have != head_revision():
            upgrade(db)
        elif not upgrade_schema and have != head_revision():
            raise DatabaseError(f"--db {db.name}: the schema is at revision {have or 'none'}, "
                                f"not {head_revision()} (open it with upgrade)")
    except DatabaseError:
        db.close()
        raise
    except DBAPIError as exc:
        db.close()
        reason = str(exc.orig).strip().splitlines()[0] if exc.orig is not None else str(exc)
        raise DatabaseError(f"--db {db.name}: cannot open: {reason}") from None
    except (SQLAlchemyError, OSError) as exc:
        db.close()
        raise DatabaseError(f"--db {db.name}: cannot open: {exc}") from None
    return db
