"""The station's side as a trainee and an instructor meet it: `kaxan run --trainee` into the local
records, into a server that is down and then comes up, the instructor's commands through the
server to a run, and `kaxan server`'s own refusals (a 200 MB body, an open address)."""
from __future__ import annotations

import json
import os
import socket
import subprocess
import time
import uuid

import httpx
import pytest
from centre_helpers import (EXERCISE, GOOD_PILOT, KAXAN, ServerProcess, flown, record_of,  # noqa: F401
                            synthetic_record)

from kaxan.runner.records import store
from kaxan.runner.records.db import open_database

pytestmark = pytest.mark.slow      # stations and servers in processes of their own


def _env(tmp_path, name):
    env = dict(os.environ, KAXAN_DATA_DIR=str(tmp_path / name))
    env.pop("KAXAN_DB", None)
    env.pop("KAXAN_STATION_TOKEN", None)
    return env


def _fly(tmp_path, env, *extra, telemetry="run.csv", speed="0", timeout=300, pilot=GOOD_PILOT):
    args = KAXAN + ["run", "--scenario", str(EXERCISE), "--headless", "--speed", speed, "--pad-script", str(pilot),
                    "--telemetry", str(tmp_path / telemetry), "--no-stream", "--instructor", "127.0.0.1:0", *extra]
    return subprocess.run(args, env=env, capture_output=True, text=True, timeout=timeout)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_a_trainee_s_attempt_goes_into_the_local_records(tmp_path):
    env = _env(tmp_path, "station")
    proc = _fly(tmp_path, env, "--trainee", "ana")
    assert proc.returncode == 0, proc.stderr
    assert "of ana stored in sqlite:///" in proc.stderr
    db = open_database(f"sqlite:///{tmp_path / 'station' / 'records.sqlite'}")
    try:
        (a,) = store.attempts(db, trainee="ana")
        assert a["exercise"] == "Descend and hold 8 m" and a["result"] == "PASS" and a["score"] > 90
        full = store.attempt(db, a["id"])
        assert full["competences"] == ["depth-control"]
        assert full["exercise_file"] == "scenarios/exercises/01-descend-hold.toml"
        assert store.file_content(db, a["id"], "telemetry")[0] == (tmp_path / "run.csv").read_bytes()
        assert set(full["files"]) == {"telemetry", "card_png", "card_html"}
    finally:
        db.close()


def test_without_trainee_nothing_is_recorded_and_nothing_is_said(tmp_path):
    env = _env(tmp_path, "station")
    proc = _fly(tmp_path, env)
    assert proc.returncode == 0, proc.stderr
    assert "records:" not in proc.stderr and "centre" not in proc.stderr
    assert not (tmp_path / "station").exists()          # no database, no queue


@pytest.mark.parametrize("args, says", [
    (["--trainee", "../../etc"], "--trainee"),
    (["--trainee", "ana", "--server", "ftp://centre"], "--server"),
    (["--server", "http://127.0.0.1:9"], "--server needs --trainee"),
    (["--trainee", "ana", "--db", "mysql://x/y"], "only sqlite"),
    (["--trainee", "ana", "--station", "a/b"], "--station"),
])
def test_bad_records_options_are_one_line_and_exit_2(tmp_path, args, says):
    proc = _fly(tmp_path, _env(tmp_path, "station"), *args)
    assert proc.returncode == 2, proc.stderr
    assert says in proc.stderr and "Traceback" not in proc.stderr
    assert not (tmp_path / "run.csv").exists()          # refused before anything flew


def test_a_station_whose_server_is_down_queues_the_attempt_and_sends_it_with_the_next(tmp_path):
    port = _free_port()
    url = f"http://127.0.0.1:{port}"
    station = _env(tmp_path, "station")
    proc = _fly(tmp_path, station, "--trainee", "ana", "--server", url)
    assert proc.returncode == 0, proc.stderr                     # the trainee's flight is not hurt
    assert "cannot be reached" in proc.stderr and "nothing is lost" in proc.stderr
    queued = [p for p in (tmp_path / "station" / "outbox").glob("*/*") if not p.name.startswith(".")]
    assert len(queued) == 1
    first_id = queued[0].name
    db_url = f"sqlite:///{tmp_path / 'server' / 'records.sqlite'}"
    server = ServerProcess(db_url, _env(tmp_path, "server"), port=port)
    try:
        proc = _fly(tmp_path, station, "--trainee", "ana", "--server", url, telemetry="run2.csv")
        assert proc.returncode == 0, proc.stderr
        assert "queued for" in proc.stderr and "from earlier runs" in proc.stderr
        got = httpx.get(f"{url}/api/attempts", params={"trainee": "ana"}).json()
        assert len(got) == 2 and first_id in {a["id"] for a in got}
        assert {a["result"] for a in got} == {"PASS"}
        assert not [p for p in (tmp_path / "station" / "outbox").glob("*/*") if p.name != "rejected"]
    finally:
        log = server.stop()
    assert "Traceback" not in log


def test_the_queue_empties_when_the_server_comes_back_without_a_new_attempt(tmp_path, monkeypatch, flown):
    from kaxan.runner.centre import link, station as st

    monkeypatch.setenv("KAXAN_DATA_DIR", str(tmp_path / "station"))
    monkeypatch.setattr(st, "RETRY_MAX", 0.5)
    monkeypatch.setattr(link, "RETRY_MAX", 0.5)
    port = _free_port()
    url = f"http://127.0.0.1:{port}"
    s = st.Station("ana", "sim-1", server=url, log=lambda m: None)
    try:
        ids = [s.hand_over(flown["card"], flown["scenario"], flown["csv"]) for _ in range(3)]
        time.sleep(1.0)
        assert len(s.outbox.pending()) == 3                  # down: all kept
        server = ServerProcess(f"sqlite:///{tmp_path / 'server.sqlite'}", _env(tmp_path, "server"), port=port)
        try:
            t0 = time.monotonic()
            while s.outbox.pending() and time.monotonic() - t0 < 20:    # the retry alone sends them
                time.sleep(0.1)
            assert s.outbox.pending() == []
            got = httpx.get(f"{url}/api/attempts").json()
            assert sorted(a["id"] for a in got) == sorted(ids)           # each once
        finally:
            server.stop()
    finally:
        s.close()


def test_an_upload_whose_answer_was_lost_is_stored_once(tmp_path, monkeypatch, flown):
    from kaxan.runner.centre.outbox import Outbox
    from kaxan.runner.centre.station import Uploader

    monkeypatch.setenv("KAXAN_DATA_DIR", str(tmp_path / "station"))
    server = ServerProcess(f"sqlite:///{tmp_path / 'server.sqlite'}", _env(tmp_path, "server"))
    try:
        box = Outbox.for_server(server.url)
        rec, files = record_of(flown)
        entry = box.put(rec, files)
        # the first upload reached the server, but the station never saw the answer
        parts = dict(entry.parts().items())
        assert httpx.put(f"{server.url}/api/attempts/{entry.id}", data={"record": json.dumps(entry.record())},
                         files=parts).status_code == 201
        up = Uploader(box, server.url, None, log=lambda m: None)
        with httpx.Client() as http:
            assert up._drain(http) is True                       # sent again: the server has it
        assert box.pending() == []
        got = httpx.get(f"{server.url}/api/attempts").json()
        assert [a["id"] for a in got] == [rec["id"]]
    finally:
        server.stop()


def test_a_queue_entry_is_whole_or_absent(tmp_path, monkeypatch, flown):
    from kaxan.runner.centre import outbox as ob

    box = ob.Outbox(tmp_path / "box")
    rec, files = record_of(flown)
    real_write = ob._write
    calls = []

    def failing(path, data):
        calls.append(path.name)
        if len(calls) == 3:
            raise OSError(28, "No space left on device")
        real_write(path, data)

    monkeypatch.setattr(ob, "_write", failing)
    with pytest.raises(Exception, match="cannot queue the attempt"):
        box.put(rec, files)
    assert box.pending() == [] and list((tmp_path / "box").iterdir()) == []
    monkeypatch.setattr(ob, "_write", real_write)
    entry = box.put(rec, files)
    assert [e.id for e in box.pending()] == [rec["id"]] and entry.record() == rec
    import gzip

    assert gzip.decompress(entry.parts()["telemetry"][1]) == files["telemetry"]


def test_an_instructor_commands_a_flying_station_through_the_server(tmp_path):
    port = _free_port()
    url = f"http://127.0.0.1:{port}"
    server = ServerProcess(f"sqlite:///{tmp_path / 'server.sqlite'}", _env(tmp_path, "server"), port=port)
    args = KAXAN + ["run", "--scenario", str(EXERCISE), "--headless", "--speed", "1", "--duration", "9",
                    "--pad-script", str(GOOD_PILOT), "--telemetry", str(tmp_path / "run.csv"), "--no-stream",
                    "--instructor", "127.0.0.1:0", "--trainee", "ana", "--station", "sim-4", "--server", url]
    run = subprocess.Popen(args, env=_env(tmp_path, "station"), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                           text=True)
    try:
        t0 = time.monotonic()
        live = []
        while time.monotonic() - t0 < 60:
            live = httpx.get(f"{url}/api/stations").json()
            if live and live[0]["state"] and live[0]["state"]["state"] == "running":
                break
            time.sleep(0.1)
        assert live and live[0]["station"] == "sim-4" and live[0]["trainee"] == "ana", live
        assert live[0]["state"]["exercise"]["time_limit"] == 90.0
        r = httpx.post(f"{url}/api/stations/sim-4/commands", json={"command": "current 0.4 90"}, timeout=10)
        assert r.status_code == 200, r.text
        assert r.json()["text"] == "current 0.40 m/s towards 090° over 10 s"
        r = httpx.post(f"{url}/api/stations/sim-4/commands", json={"command": "teleport 0 0 25"}, timeout=10)
        assert r.status_code == 409 and "seabed" in r.json()["error"]            # the run's own rule
        r = httpx.post(f"{url}/api/stations/sim-4/commands", json={"command": "mark from the centre"}, timeout=10)
        assert r.status_code == 200
        out, err = run.communicate(timeout=120)
        assert run.returncode == 0, err
    finally:
        if run.poll() is None:
            run.kill()
        server_log = server.stop()
    from kaxan.runner.formats.telemetry import read_events

    events = [(k, x) for _, k, x in read_events(tmp_path / "run.csv")]
    assert ("inject", "current 0.40 m/s towards 090° over 10 s (console)") in events
    assert ("mark", "from the centre (console)") in events
    assert not any("teleport" in x for _, x in events)                            # refused: nothing changed
    assert "stored on" in err                                                     # INCOMPLETE, still recorded
    assert "Traceback" not in server_log


def _reply(s) -> str:
    """The server's answer on a raw socket, up to its end (it closes the connection)."""
    data = b""
    t0 = time.monotonic()
    while time.monotonic() - t0 < 10:
        try:
            more = s.recv(65536)
        except (ConnectionResetError, socket.timeout):
            break
        if not more:
            break
        data += more
        head, _, body = data.partition(b"\r\n\r\n")
        length = [int(h.split(b":")[1]) for h in head.split(b"\r\n") if h.lower().startswith(b"content-length:")]
        if length and len(body) >= length[0]:
            break
    return data.decode("latin-1")


def test_the_server_refuses_a_200_mb_body_before_reading_it(tmp_path):
    server = ServerProcess(f"sqlite:///{tmp_path / 'server.sqlite'}", _env(tmp_path, "server"))
    try:
        aid = str(uuid.uuid4())
        with socket.create_connection(("127.0.0.1", server.port), timeout=10) as s:
            s.sendall(f"PUT /api/attempts/{aid} HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: multipart/form-data; "
                      f"boundary=x\r\nContent-Length: {200 << 20}\r\n\r\n".encode() + b"--x\r\n" + b"\0" * 65536)
            t0 = time.monotonic()
            reply = _reply(s)
            assert time.monotonic() - t0 < 5
        assert reply.startswith("HTTP/1.1 413"), reply
        assert "request body over" in reply
        # and one that does not say its length (chunked) is cut off when it passes the limit
        with socket.create_connection(("127.0.0.1", server.port), timeout=20) as s:
            s.sendall(f"PUT /api/attempts/{aid} HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: multipart/form-data; "
                      "boundary=x\r\nTransfer-Encoding: chunked\r\n\r\n".encode())
            chunk = b"%x\r\n" % (1 << 20) + b"\0" * (1 << 20) + b"\r\n"
            try:
                for _ in range(200):
                    s.sendall(chunk)
            except (BrokenPipeError, ConnectionResetError):
                pass
            reply = _reply(s)
        assert reply.startswith("HTTP/1.1 413"), reply
        assert "request body over" in reply
        assert httpx.get(f"{server.url}/api/attempts").json() == []
    finally:
        log = server.stop()
    assert "Traceback" not in log


def test_a_server_others_can_reach_needs_an_instructor_first(tmp_path):
    env = _env(tmp_path, "server")
    db = f"sqlite:///{tmp_path / 'server.sqlite'}"
    proc = subprocess.run(KAXAN + ["server", "--db", db, "--host", "0.0.0.0", "--port", "0"], env=env,
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and "--add-instructor" in proc.stderr, proc.stderr
    proc = subprocess.run(KAXAN + ["server", "--db", db, "--add-instructor", "maria"], env=dict(env, KAXAN_PASSWORD="pw"),
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and "password" in proc.stderr
    proc = subprocess.run(KAXAN + ["server", "--db", db, "--add-instructor", "maria"], capture_output=True, text=True,
                          env=dict(env, KAXAN_PASSWORD="correct horse"), timeout=60, stdin=subprocess.DEVNULL)
    assert proc.returncode == 0, proc.stderr
    proc = subprocess.run(KAXAN + ["server", "--db", db, "--add-station", "sim-1"], env=env, capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 0 and "token" in proc.stdout
    token = proc.stdout.split("token ")[1].split()[0]
    server = ServerProcess(db, env, extra=["--auth"])
    try:
        assert httpx.get(f"{server.url}/api/attempts").status_code == 401
        rec = synthetic_record()
        from centre_helpers import small_telemetry

        r = httpx.put(f"{server.url}/api/attempts/{rec['id']}", data={"record": json.dumps(rec)},
                      files={"telemetry": ("t.csv", small_telemetry())}, headers={"authorization": f"Bearer {token}"})
        assert r.status_code == 201, r.text
        assert httpx.get(f"{server.url}/api/attempts", auth=("maria", "correct horse")).json()[0]["station"] == "sim-1"
    finally:
        server.stop()


@pytest.mark.parametrize("sig, status, says", [("SIGTERM", 143, "terminated"), ("SIGINT", 130, "interrupted")])
def test_the_server_stops_cleanly_on_a_signal(tmp_path, sig, status, says):
    import signal

    from conftest import default_sigint

    proc = subprocess.Popen(KAXAN + ["server", "--db", f"sqlite:///{tmp_path / 's.sqlite'}", "--port", "0"],
                            env=_env(tmp_path, "server"), stderr=subprocess.PIPE, text=True, preexec_fn=default_sigint)
    try:
        assert "kaxan server: http://127.0.0.1:" in proc.stderr.readline()
        proc.send_signal(getattr(signal, sig))
        proc.wait(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == status
    assert proc.stderr.read().strip().splitlines()[-1] == says
