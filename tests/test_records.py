"""The trainee records (runner/records): migrations, storing once and whole, the centre's questions,
accounts -- on SQLite and on PostgreSQL."""
from __future__ import annotations

import datetime as dt
import threading
import uuid

import numpy as np
import pytest
from centre_helpers import db, db_url, flown, record_of, small_telemetry, synthetic_record  # noqa: F401
from sqlalchemy import text

from kaxan.runner.records import accounts, store
from kaxan.runner.records.db import DatabaseError, Database, make_url, open_database, upgrade
from kaxan.runner.records.record import AttemptRecord, RecordError, check_files, check_name


def _store(db, rec, files=None, station=None):
    return store.store_attempt(db, AttemptRecord.from_json(rec), check_files(files or {"telemetry": small_telemetry()}),
                               station)


def test_the_migrations_make_exactly_the_models_tables(db):
    from alembic.autogenerate import compare_metadata
    from alembic.runtime.migration import MigrationContext

    from kaxan.runner.records.models import Base

    with db.engine.connect() as conn:
        diff = compare_metadata(MigrationContext.configure(conn, opts={"compare_type": True}), Base.metadata)
    assert diff == [], f"models and migrations differ (write a migration: tools/new-migration): {diff}"


def test_a_database_of_the_first_version_upgrades_and_keeps_its_data(db_url):
    d = Database(make_url(db_url))
    upgrade(d, "0001")              # the schema as the first records release made it
    t0 = dt.datetime(2026, 3, 2, 10, 0, tzinfo=dt.timezone.utc)
    aid = str(uuid.uuid4())
    with d.engine.begin() as c:
        c.execute(text("INSERT INTO trainee (id, name, key, created) VALUES (1, 'Ana', 'ana', :t)"), {"t": t0})
        c.execute(text("INSERT INTO station (id, name, key, created) VALUES (1, 'sim-1', 'sim-1', :t)"), {"t": t0})
        c.execute(text("INSERT INTO attempt (id, trainee_id, station_id, exercise, exercise_file, exercise_sha256, "
                       "started, ended, duration, result, reason, score, max_points, counted, received, "
                       "content_sha256) VALUES (:id, 1, 1, 'Descend and hold 8 m', 'x.toml', :sha, :t, :t, 46.1, "
                       "'PASS', 'done', 95.9, 100, :yes, :t, :sha)"), {"id": aid, "sha": "c" * 64, "t": t0, "yes": True})
        c.execute(text("INSERT INTO score_term VALUES (:id, 0, 'time', 'time to complete', 46.1, '46.10 s', 28.6, "
                       "30, 44, 90)"), {"id": aid})
        c.execute(text("INSERT INTO attempt_event VALUES (:id, 0, 46.1, 'pass', 'all objectives done')"), {"id": aid})
        c.execute(text("INSERT INTO attempt_file VALUES (:id, 'card_png', 'image/png', 'identity', 4, :sha, :blob)"),
                  {"id": aid, "sha": "d" * 64, "blob": b"\x89PNG"})
    d.close()
    d = open_database(db_url)       # upgrades to head
    try:
        a = store.attempt(d, aid)
        assert a["trainee"] == "Ana" and a["station"] == "sim-1" and a["result"] == "PASS" and a["score"] == 95.9
        assert a["started"] == t0.isoformat()
        assert a["terms"][0]["value_text"] == "46.10 s" and a["events"][0]["kind"] == "pass"
        assert store.file_content(d, aid, "card_png") == (b"\x89PNG", "image/png")
        assert a["competences"] == []                       # 0002 added them; an old attempt has none
        with d.engine.connect() as c:
            assert c.execute(text("SELECT version_num FROM alembic_version")).scalar() == "0002"
    finally:
        d.close()


def test_a_database_of_a_newer_kaxan_is_refused_naming_both_versions(db_url):
    open_database(db_url).close()
    d = Database(make_url(db_url))
    with d.engine.begin() as c:
        c.execute(text("UPDATE alembic_version SET version_num = '0099'"))
    d.close()
    with pytest.raises(DatabaseError, match=r"revision 0099.*newer kaxan.*0002"):
        open_database(db_url)


def test_unusable_database_urls_are_one_line_errors(tmp_path):
    with pytest.raises(DatabaseError, match="only sqlite"):
        open_database("mysql://x@y/z")
    with pytest.raises(DatabaseError, match="cannot open"):
        open_database("postgresql://nobody@/nothing?host=" + str(tmp_path))     # no server there
    (tmp_path / "f").write_text("x")
    with pytest.raises(DatabaseError, match="cannot"):
        open_database(f"sqlite:///{tmp_path / 'f' / 'db.sqlite'}")               # a file in the way


def test_the_default_database_is_in_the_users_data_folder(monkeypatch, tmp_path):
    monkeypatch.delenv("KAXAN_DATA_DIR", raising=False)
    monkeypatch.delenv("KAXAN_DB", raising=False)
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "xdg"))
    d = open_database()
    try:
        assert d.url.database == str(tmp_path / "xdg" / "kaxan" / "records.sqlite")
        assert (tmp_path / "xdg" / "kaxan" / "records.sqlite").is_file()
    finally:
        d.close()


@pytest.mark.slow
def test_an_attempt_is_stored_once_and_its_id_cannot_be_reused(db, flown):
    rec, files = record_of(flown)
    assert _store(db, rec, files) == "stored"
    assert _store(db, rec, files) == "exists"                      # the upload repeated after a timeout
    other = dict(rec, score=12.0)
    with pytest.raises(store.AttemptConflict, match="other content"):
        _store(db, other, files)
    assert store.counts(db) == {"trainees": 1, "attempts": 1}
    got = store.attempt(db, rec["id"])
    assert got["score"] == pytest.approx(flown["card"].score.total)
    csv, media = store.file_content(db, rec["id"], "telemetry")
    assert csv == flown["csv"].read_bytes() and media == "text/csv"
    assert [e["kind"] for e in got["events"]] == [k for _, k, _ in flown["card"].events]


def test_concurrent_uploads_of_one_attempt_store_it_once(db):
    rec = synthetic_record()
    files = {"telemetry": small_telemetry()}
    outcomes, errors = [], []
    barrier = threading.Barrier(6)

    def upload():
        barrier.wait()
        try:
            outcomes.append(_store(db, rec, files))
        except Exception as exc:  # noqa: BLE001 - reported below
            errors.append(exc)

    threads = [threading.Thread(target=upload) for _ in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors
    assert sorted(outcomes) == ["exists"] * 5 + ["stored"]
    assert store.counts(db) == {"trainees": 1, "attempts": 1}


def test_an_attempt_that_fails_to_store_leaves_nothing_behind(db):
    rec = AttemptRecord.from_json(synthetic_record(trainee="Nobody Yet"))
    rec.result = "BOGUS"            # past the checks: the database's own constraint refuses it
    from sqlalchemy.exc import IntegrityError

    with pytest.raises(IntegrityError):
        store.store_attempt(db, rec, {"telemetry": small_telemetry()})
    assert store.counts(db) == {"trainees": 0, "attempts": 0}    # not even the new trainee
    with db.engine.connect() as c:
        for table in ("score_term", "attempt_event", "attempt_file", "attempt_competence", "station"):
            assert c.execute(text(f"SELECT count(*) FROM {table}")).scalar() == 0, table


def test_progress_best_score_attempts_passed_and_trend(db):
    t0 = dt.datetime(2026, 5, 4, 9, 0, tzinfo=dt.timezone.utc)
    ana = [("FAIL", 0.0), ("PASS", 60.0), ("PASS", 80.0)]
    for k, (result, score) in enumerate(ana):
        _store(db, synthetic_record("Ana", result=result, score=score, started=t0 + dt.timedelta(hours=k)))
    _store(db, synthetic_record("bob", exercise="Gates", result="FAIL", started=t0))
    m = store.progress(db)
    assert m["exercises"] == ["Descend and hold 8 m", "Gates"]
    rows = {r["trainee"]: r["cells"] for r in m["rows"]}
    cell = rows["Ana"]["Descend and hold 8 m"]
    assert (cell.attempts, cell.best, cell.passed) == (3, 80.0, True)
    slope = np.polyfit([0, 1, 2], [0.0, 60.0, 80.0], 1)[0]             # independent least squares
    assert cell.trend == pytest.approx(slope)
    assert rows["bob"]["Gates"].passed is False and rows["bob"]["Gates"].best is None
    assert "Gates" not in rows["Ana"]
    assert [r["name"] for r in store.roster(db)] == ["Ana", "bob"]
    assert [a["result"] for a in store.attempts(db, trainee="ana")] == ["PASS", "PASS", "FAIL"]   # newest first


def test_the_logbook_says_which_attempts_showed_a_competence_and_when(db):
    from kaxan.runner.formats.competences import load_competences

    t0 = dt.datetime(2026, 5, 4, 9, 0, tzinfo=dt.timezone.utc)
    fail = synthetic_record("ana", result="FAIL", started=t0)
    first = synthetic_record("ana", started=t0 + dt.timedelta(days=1))
    second = synthetic_record("ana", started=t0 + dt.timedelta(days=2))
    land = synthetic_record("ana", exercise="Soft landing", competences=("landing", "centre-only-skill"),
                            started=t0 + dt.timedelta(days=3))
    for r in (fail, first, second, land):
        _store(db, r)
    book = {e["id"]: e for e in store.logbook(db, "Ana", load_competences())}
    depth = book["depth-control"]
    assert depth["shown"] and depth["tried"] == 3
    assert [a["id"] for a in depth["shown_by"]] == [first["id"], second["id"]]
    assert depth["first"] == t0 + dt.timedelta(days=1)
    assert not book["station-keeping"]["shown"] and book["station-keeping"]["tried"] == 0
    assert book["landing"]["shown"]
    assert book["centre-only-skill"]["listed"] is False      # named by an exercise, not in the list


@pytest.mark.parametrize("bad", ["", " ", "../etc/passwd", "a/b", "a\\b", "..", "x" * 65, "nul\x00byte",
                                 "tab\tname", "Robert'); DROP TABLE trainee;--", "-dash", "name.", "a  b"])
def test_hostile_names_are_refused(bad):
    with pytest.raises(RecordError):
        check_name(bad, "trainee")


@pytest.mark.parametrize("good", ["ana", "O'Brien", "José María", "Ana-Lucía", "sim-3.lab", "李雷", "x" * 64])
def test_real_names_are_kept(good):
    assert check_name(good) == good


def test_names_are_one_trainee_whatever_their_case(db):
    _store(db, synthetic_record("Ana"))
    _store(db, synthetic_record("ANA"))
    assert [r["name"] for r in store.roster(db)] == ["Ana"]
    assert len(store.attempts(db, trainee="ana")) == 2


def test_sql_metacharacters_in_a_query_are_only_text(db):
    _store(db, synthetic_record("O'Brien"))
    assert store.attempts(db, trainee="' OR '1'='1") == []
    assert store.attempts(db, trainee="x'; DROP TABLE attempt; --") == []
    assert len(store.attempts(db, trainee="o'brien")) == 1
    assert store.counts(db)["attempts"] == 1


def test_instructor_passwords_are_argon2_hashes_and_station_tokens_check(db):
    accounts.add_instructor(db, "Maria", "correct horse")
    with db.engine.connect() as c:
        stored = c.execute(text("SELECT password_hash FROM instructor")).scalar()
    assert stored.startswith("$argon2id$") and "correct horse" not in stored
    assert accounts.check_instructor(db, "maria", "correct horse") == "Maria"
    assert accounts.check_instructor(db, "maria", "wrong horse") is None
    assert accounts.check_instructor(db, "nobody", "correct horse") is None
    with pytest.raises(RecordError, match="already"):
        accounts.add_instructor(db, "MARIA", "another one")
    with pytest.raises(RecordError, match="password"):
        accounts.add_instructor(db, "short", "1234")
    token = accounts.add_station(db, "sim-3")
    assert accounts.check_station(db, token) == "sim-3"
    assert accounts.check_station(db, token[:-1] + ("0" if token[-1] != "0" else "1")) is None
    newer = accounts.add_station(db, "sim-3")            # a new token replaces the old one
    assert accounts.check_station(db, token) is None and accounts.check_station(db, newer) == "sim-3"
    with db.engine.connect() as c:
        assert token not in str(c.execute(text("SELECT token_hash FROM station")).all())
