"""Fixtures of the records and centre tests: a database on each backend, a flown attempt, a
server process.

PostgreSQL: a test database is made on the server of $KAXAN_TEST_POSTGRES_URL (.ci/run starts
one with tools/postgres-test-server); without it the PostgreSQL half of each test skips with a
line saying so.
"""
from __future__ import annotations

import datetime as dt
import os
import re
import subprocess
import sys
import threading
import time
import uuid
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
PG_ENV = "KAXAN_TEST_POSTGRES_URL"
EXERCISE = REPO / "scenarios" / "exercises" / "01-descend-hold.toml"
GOOD_PILOT = REPO / "scenarios" / "pad-scripts" / "exercises" / "01-descend-hold-good.toml"
KAXAN = [sys.executable, "-m", "kaxan.runner.cli"]


def postgres_server_url() -> str:
    url = os.environ.get(PG_ENV)
    if not url:
        pytest.skip(f"PostgreSQL: ${PG_ENV} is not set (start a server with "
                    "`eval \"$(tools/postgres-test-server start)\"`; CI does)")
    return url


def new_postgres_database(server_url: str) -> tuple[str, callable]:
    """A fresh database on the server; (its URL, a function that drops it)."""
    import psycopg
    from sqlalchemy.engine import make_url

    base = make_url(server_url).set(drivername="postgresql")
    name = f"kaxan_test_{uuid.uuid4().hex[:12]}"
    conninfo = base.render_as_string(hide_password=False)
    with psycopg.connect(conninfo, autocommit=True) as conn:
        conn.execute(f'CREATE DATABASE "{name}"')

    def drop():
        with psycopg.connect(conninfo, autocommit=True) as conn:
            conn.execute(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')

    return base.set(database=name).render_as_string(hide_password=False), drop


@pytest.fixture(params=["sqlite", "postgresql"])
def db_url(request, tmp_path):
    """An empty database URL on each backend (a new SQLite file; a new PostgreSQL database)."""
    if request.param == "sqlite":
        yield f"sqlite:///{tmp_path / 'records.sqlite'}"
        return
    url, drop = new_postgres_database(postgres_server_url())
    try:
        yield url
    finally:
        drop()


@pytest.fixture
def db(db_url):
    from kaxan.runner.records.db import open_database

    d = open_database(db_url)
    yield d
    d.close()


@pytest.fixture(scope="session")
def flown(tmp_path_factory):
    """Exercise 01 flown by its good pilot once (headless, fastest), no records: the telemetry,
    the card files and the card, for the tests that need a real attempt."""
    from kaxan.runner.formats.scenario import load_scenario
    from kaxan.runner.training.report import build_card

    out = tmp_path_factory.mktemp("flown")
    csv = out / "run.csv"
    proc = subprocess.run(KAXAN + ["run", "--scenario", str(EXERCISE), "--headless", "--speed", "0",
                                   "--pad-script", str(GOOD_PILOT), "--telemetry", str(csv), "--no-instructor",
                                   "--no-stream", "--quiet"], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    card = build_card(csv)
    return {"csv": csv, "card": card, "scenario": load_scenario(EXERCISE)}


def record_of(flown, trainee="ana", station="sim-1", attempt_id=None, **changes):
    """(record JSON, files) of the flown attempt under another id/trainee (and fields changed)."""
    from kaxan.runner.centre.station import attempt_record

    rec, files = attempt_record(flown["card"], flown["scenario"], flown["csv"], trainee, station,
                                attempt_id=attempt_id or str(uuid.uuid4()))
    rec.update(changes)
    return rec, files


def small_telemetry(rows: int = 20) -> bytes:
    """A short telemetry CSV written by the runner's own writer (every column)."""
    import tempfile

    from kaxan.runner.formats.telemetry import COLUMNS, TelemetryWriter

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "t.csv"
        with TelemetryWriter(path) as tel:
            for k in range(rows):
                row = {c: 0.0 for c in COLUMNS if c != "event"}
                row.update(time=k * 0.016, z=0.5 + 0.01 * k, wall_time=100.0 + k * 0.016, event="")
                tel.write(row)
        return path.read_bytes()


def synthetic_record(trainee="ana", exercise="Descend and hold 8 m", result="PASS", score=80.0,
                     started=None, competences=("depth-control",), attempt_id=None, station="sim-1"):
    started = started or dt.datetime(2026, 5, 4, 9, 0, tzinfo=dt.timezone.utc)
    return {"id": attempt_id or str(uuid.uuid4()), "trainee": trainee, "station": station, "exercise": exercise,
            "exercise_file": "scenarios/exercises/01-descend-hold.toml", "exercise_sha256": "ab" * 32,
            "started": started.isoformat(), "ended": (started + dt.timedelta(seconds=60)).isoformat(),
            "duration": 46.1, "result": result, "reason": "", "score": score if result == "PASS" else 0.0,
            "max_points": 100.0, "counted": result == "PASS", "competences": list(competences),
            "terms": [{"metric": "time", "name": "time to complete", "value": 46.1, "value_text": "46.10 s",
                       "points": 28.6, "max_points": 30.0, "good": 44.0, "bad": 90.0}],
            "events": [{"t": 46.1, "kind": "pass", "text": "all objectives done"}]}


class ServerProcess:
    """`kaxan server` in a child process on a free port; .url, .stop(). The database and data
    folder are the caller's."""

    def __init__(self, db_url: str, env: dict, extra=(), port: int = 0):
        self.db_url, self.env = db_url, env
        args = KAXAN + ["server", "--db", db_url, "--port", str(port), "--quiet", *extra]
        self.proc = subprocess.Popen(args, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        line = ""
        t0 = time.monotonic()
        while time.monotonic() - t0 < 60:
            line = self.proc.stderr.readline()
            m = re.search(r"http://([\d.]+):(\d+)/", line)
            if m:
                self.port = int(m.group(2))
                self.url = f"http://127.0.0.1:{self.port}"
                self.lines = []         # read on in a thread: a full pipe would stop the server
                threading.Thread(target=lambda: self.lines.extend(self.proc.stderr), daemon=True).start()
                return
            if self.proc.poll() is not None:
                break
        self.stop()
        raise AssertionError(f"kaxan server did not start: {line}")

    def stop(self) -> str:
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        time.sleep(0.1)
        return "".join(getattr(self, "lines", []))
