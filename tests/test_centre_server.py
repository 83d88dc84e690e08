"""`kaxan server`'s application (runner/centre/server.py) through Starlette's test client: the API,
who may do what, hostile uploads, the stations' link and the instructor's commands through it."""
from __future__ import annotations

import base64
import gzip
import json
import threading
import uuid

import warnings

import pytest
from centre_helpers import db, db_url, flown, record_of, small_telemetry, synthetic_record  # noqa: F401
with warnings.catch_warnings():         # starlette's note about httpx versions
    warnings.simplefilter("ignore")
    from starlette.testclient import TestClient

from kaxan.runner.formats.competences import load_competences
from kaxan.runner.records import accounts, store
from kaxan.runner.centre.server import create_app


def client_of(db, auth=False, **kw):
    return TestClient(create_app(db, load_competences(), auth=auth, **kw), base_url="http://127.0.0.1")


def upload(client, rec, files, headers=None):
    parts = {k: (f"{k}.bin", v) for k, v in files.items()}
    return client.put(f"/api/attempts/{rec['id']}", data={"record": json.dumps(rec)}, files=parts,
                      headers=headers or {})


@pytest.mark.slow
def test_an_uploaded_attempt_is_listed_with_its_result_and_repeating_the_upload_stores_nothing(db, flown):
    c = client_of(db)
    rec, files = record_of(flown, trainee="ana")
    r = upload(c, rec, files)
    assert r.status_code == 201, r.text
    assert r.json() == {"id": rec["id"], "stored": True}
    r = upload(c, rec, files)                        # the station's retry after a lost answer
    assert r.status_code == 200 and r.json()["stored"] is False
    got = c.get("/api/attempts", params={"trainee": "ana"}).json()
    assert len(got) == 1
    card = flown["card"]
    assert got[0]["exercise"] == card.name == "Descend and hold 8 m"
    assert got[0]["result"] == card.result == "PASS"
    assert got[0]["score"] == pytest.approx(card.score.total)
    assert got[0]["started"] == rec["started"]
    one = c.get(f"/api/attempts/{rec['id']}").json()
    assert [t["value_text"] for t in one["terms"]] == [t.value_text() for t in card.score.terms]
    assert one["competences"] == ["depth-control"]
    csv = c.get(f"/attempts/{rec['id']}/telemetry.csv")
    assert csv.status_code == 200 and csv.content == flown["csv"].read_bytes()
    assert "attachment" in csv.headers["content-disposition"]
    assert c.get(f"/attempts/{rec['id']}/card.png").content[:8] == b"\x89PNG\r\n\x1a\n"
    page = c.get(f"/attempts/{rec['id']}/card.html")
    assert "default-src 'none'" in page.headers["content-security-policy"]


def test_a_gzipped_telemetry_is_unpacked(db):
    c = client_of(db)
    rec = synthetic_record()
    raw = small_telemetry()
    r = upload(c, rec, {"telemetry": gzip.compress(raw)})
    assert r.status_code == 201, r.text
    assert store.file_content(db, rec["id"], "telemetry")[0] == raw


@pytest.mark.parametrize("change, status, says", [
    ({"trainee": "../../etc/passwd"}, 422, "trainee"),
    ({"trainee": "x'); DROP TABLE attempt;--"}, 422, "trainee"),
    ({"station": "a/b"}, 422, "station"),
    ({"result": "WON"}, 422, "result"),
    ({"score": float("nan")}, 422, "score: expected a finite number"),
    ({"score": 1e300}, 422, "score"),
    ({"started": "yesterday"}, 422, "started"),
    ({"started": "2026-05-04T09:00:00"}, 422, "time zone"),
    ({"events": [{"t": 1.0, "kind": "x" * 40, "text": ""}]}, 422, "kind"),
    ({"events": [{"t": 1.0}] * 3}, 422, "events #1"),
    ({"reason": "a\x00b"}, 422, "control characters"),
    ({"sneaky": 1}, 422, "unknown field"),
    ({"id": str(uuid.uuid4())}, 422, "not the id of the address"),
])
def test_hostile_records_get_one_clear_4xx_and_nothing_is_stored(db, change, status, says):
    c = client_of(db)
    rec = synthetic_record()
    bad = dict(rec, **change)
    r = c.put(f"/api/attempts/{rec['id']}", data={"record": json.dumps(bad)}, files={"telemetry": ("t.csv", small_telemetry())})
    assert r.status_code == status, r.text
    assert says in r.json()["error"]
    assert store.counts(db) == {"trainees": 0, "attempts": 0}


@pytest.mark.parametrize("files, says", [
    ({"telemetry": b"time,x\n1,2\n3\n"}, "telemetry"),                            # short row, few columns
    ({"telemetry": b"\x00\x01binary" * 100}, "telemetry"),
    ({"telemetry": b"\nzero,".join(small_telemetry().split(b"\n0", 1))}, "telemetry"),          # a word for a number
    ({"telemetry": small_telemetry()[:200]}, "telemetry"),                       # cut inside the header
    ({"telemetry": "BOMB"}, "unpacks to more than"),                             # a gzip bomb
    ({"telemetry": b"\x1f\x8b\x08garbage"}, "gzip"),
    ({"card_png": b"<svg/>"}, "telemetry"),                                       # no telemetry at all
    ({"telemetry": None, "card_png": b"GIF89a"}, "card_png"),
    ({"telemetry": None, "card_html": b"\xff\xfe broken"}, "card_html"),
    ({"telemetry": None, "evil": b"x"}, "unknown file"),
])
def test_hostile_files_get_one_clear_4xx_and_nothing_is_stored(db, files, says):
    c = client_of(db)
    rec = synthetic_record()
    bomb = lambda: gzip.compress(b"\0" * (300 << 20), 1)  # noqa: E731 - 300 MB of zeros in 300 kB
    files = {k: (small_telemetry() if v is None else bomb() if v == "BOMB" else v) for k, v in files.items()}
    r = upload(c, rec, files)
    assert r.status_code == 422, r.text
    assert says in r.json()["error"]
    assert store.counts(db) == {"trainees": 0, "attempts": 0}


def test_malformed_requests_are_refused(db):
    c = client_of(db, max_body=1 << 20)
    rec = synthetic_record()
    assert c.put("/api/attempts/not-a-uuid", content=b"x").status_code == 400
    r = c.put(f"/api/attempts/{rec['id']}", json=rec)
    assert r.status_code == 415 and "multipart" in r.json()["error"]
    r = c.put(f"/api/attempts/{rec['id']}", data={"record": "{not json"}, files={"telemetry": ("t", b"x")})
    assert r.status_code == 422 and "not JSON" in r.json()["error"]
    r = c.put(f"/api/attempts/{rec['id']}", files={"telemetry": ("t", small_telemetry())})
    assert r.status_code == 422 and "record" in r.json()["error"]
    r = upload(c, rec, {"telemetry": b"x" * (2 << 20)})
    assert r.status_code == 413 and "over" in r.json()["error"]
    assert c.get("/api/attempts", params={"limit": "many"}).status_code == 400
    assert store.counts(db)["attempts"] == 0


def test_sql_metacharacters_in_the_query_find_nothing_and_break_nothing(db):
    c = client_of(db)
    rec = synthetic_record("O'Brien")
    assert upload(c, rec, {"telemetry": small_telemetry()}).status_code == 201
    for q in ("' OR '1'='1", "'; DROP TABLE attempt; --", "%", "_"):
        r = c.get("/api/attempts", params={"trainee": q})
        assert r.status_code == 200 and r.json() == [], q
    assert [a["trainee"] for a in c.get("/api/attempts", params={"trainee": "o'brien"}).json()] == ["O'Brien"]


def test_an_open_server_still_refuses_wrong_credentials(db):
    c = client_of(db)
    assert c.get("/api/attempts").status_code == 200
    assert c.get("/api/attempts", headers={"authorization": "Bearer " + "0" * 48}).status_code == 401
    basic = base64.b64encode(b"nobody:wrong").decode()
    assert c.get("/api/attempts", headers={"authorization": f"Basic {basic}"}).status_code == 401


def test_with_auth_nothing_answers_without_credentials_and_a_station_may_only_upload(db, flown):
    accounts.add_instructor(db, "maria", "correct horse")
    token = accounts.add_station(db, "sim-7")
    c = client_of(db, auth=True)
    rec, files = record_of(flown, station="claimed-name")
    for path in ("/api/attempts", "/api/trainees", "/api/progress", "/api/stations", f"/api/attempts/{rec['id']}"):
        assert c.get(path).status_code == 401, path
    r = c.get("/", follow_redirects=False)
    assert r.status_code == 303 and r.headers["location"].startswith("/login")
    assert upload(c, rec, files).status_code == 401
    assert c.post("/api/stations/sim-7/commands", json={"command": "status"}).status_code == 401
    station = {"authorization": f"Bearer {token}"}
    r = upload(c, rec, files, headers=station)
    assert r.status_code == 201, r.text
    for path in ("/api/attempts", "/api/trainees", "/", "/progress", f"/attempts/{rec['id']}/telemetry.csv"):
        assert c.get(path, headers=station).status_code == 403, path
    assert c.post("/api/stations/sim-7/commands", json={"command": "status"}, headers=station).status_code == 403
    assert store.attempt(db, rec["id"])["station"] == "sim-7"     # the token's station, not the claimed one
    basic = {"authorization": "Basic " + base64.b64encode(b"maria:correct horse").decode()}
    assert c.get("/api/attempts", headers=basic).json()[0]["id"] == rec["id"]
    r = c.post("/login", data={"name": "maria", "password": "wrong"})
    assert r.status_code == 401 and "wrong name or password" in r.text
    r = c.post("/login", data={"name": "maria", "password": "correct horse", "next": "//evil.example/x"},
               follow_redirects=False)
    assert r.status_code == 303 and r.headers["location"] == "/"            # no open redirect
    assert c.get("/").status_code == 200 and "maria" in c.get("/").text    # the session cookie
    r = c.post("/api/stations/sim-7/commands", json={"command": "status"}, headers={"origin": "http://evil.example"})
    assert r.status_code == 403 and "cross-site" in r.json()["error"]
    c.post("/logout")
    assert c.get("/api/attempts").status_code == 401


def test_commands_are_checked_by_the_consoles_rules_before_they_travel(db):
    c = client_of(db)
    r = c.post("/api/stations/sim-1/commands", json={"command": "fault 7 stuck"})
    assert r.status_code == 422 and "thruster must be 1, 2, 3 or 4" in r.json()["error"]
    r = c.post("/api/stations/sim-1/commands", json={"command": "current 9 90"})
    assert r.status_code == 422 and "out of range" in r.json()["error"]
    r = c.post("/api/stations/sim-1/commands", json={"command": "current 0.4 90"})
    assert r.status_code == 404 and "not connected" in r.json()["error"]
    assert c.post("/api/stations/sim-1/commands", content=b"{oops").status_code == 400


def test_a_station_link_shows_its_state_and_carries_a_command_and_its_reply(db):
    with client_of(db) as c:          # one event loop for the requests and the link, as in uvicorn
        _link_and_command(c)


def _link_and_command(c):
    with c.websocket_connect("/api/stations/link") as ws:
        ws.send_json({"type": "hello", "version": 1, "station": "sim-2", "trainee": "ana", "instructor": True})
        assert ws.receive_json()["type"] == "welcome"
        ws.send_json({"type": "state", "state": {"t": 12.5, "name": "Descend and hold 8 m", "state": "running",
                                                 "z": 3.2, "exercise": {"objective": "Hold 8.0 m", "time_limit": 90.0,
                                                                        "state": "running"},
                                                 "junk": "x" * 1000}})
        import time

        for _ in range(50):
            live = c.get("/api/stations").json()
            if live and live[0]["state"]:
                break
            time.sleep(0.02)
        st = live[0]
        assert (st["station"], st["trainee"], st["online"]) == ("sim-2", "ana", True)
        assert st["state"]["exercise"]["time_left"] == pytest.approx(77.5)
        assert "junk" not in st["state"]
        result = {}

        def instructor():
            result["r"] = c.post("/api/stations/sim-2/commands", json={"command": "fault 3 efficiency 0.2"})

        t = threading.Thread(target=instructor)
        t.start()
        msg = ws.receive_json()
        while msg["type"] != "command":
            msg = ws.receive_json()
        assert msg["type"] == "command"
        assert msg["command"] == {"type": "command", "command": "fault", "thruster": 3, "mode": "efficiency",
                                  "value": 0.2}
        ws.send_json({"type": "reply", "id": msg["id"], "reply": {"ok": True, "t": 12.6,
                                                                   "text": "thruster 3 efficiency 0.20"}})
        t.join(10)
        assert result["r"].status_code == 200 and result["r"].json()["text"] == "thruster 3 efficiency 0.20"
        t = threading.Thread(target=instructor)
        t.start()
        msg = ws.receive_json()
        ws.send_json({"type": "reply", "id": msg["id"], "reply": {"ok": False, "error": "no run in progress"}})
        t.join(10)
        assert result["r"].status_code == 409 and result["r"].json()["error"] == "no run in progress"
    live = c.get("/api/stations").json()
    assert live[0]["online"] is False


def test_a_station_link_needs_a_hello_and_a_good_name(db):
    c = client_of(db)
    from starlette.websockets import WebSocketDisconnect

    with c.websocket_connect("/api/stations/link") as ws:
        ws.send_json({"type": "hello", "version": 1, "station": "../x"})
        with pytest.raises(WebSocketDisconnect) as exc:
            ws.receive_json()
        assert exc.value.code == 4422
    with c.websocket_connect("/api/stations/link") as ws:
        ws.send_json({"type": "state"})
        with pytest.raises(WebSocketDisconnect) as exc:
            ws.receive_json()
        assert exc.value.code == 4400
    assert c.get("/api/stations").json() == []
