"""`kaxan bench --only centre_load`: one `kaxan server` under a classroom's load.

``STATIONS`` simulated stations keep their live link open (a state every 0.5 s, as
:mod:`.link` sends) and upload an attempt every UPLOAD_PERIOD s (a few hundred times faster
than trainees finish exercises; an exercise's telemetry of UPLOAD_ROWS rows), one upload in
ten repeated as after a lost answer, retried until the server confirms it, as the station's
queue does; two instructors load the pages and the API in turn meanwhile.  The server's
database holds STORED attempts before the load starts.  Figures per backend (SQLite, and
PostgreSQL when a server URL is given: ``--postgres URL`` or $KAXAN_TEST_POSTGRES_URL):
p50/p99 latency of the pages, of the API reads and of the uploads, uploads and states per
second, and the uploads lost (confirmed but not stored, or never confirmed: must be 0) and
stored twice (must be 0), checked in the database afterwards.
"""
from __future__ import annotations

import asyncio
import datetime as dt
import gzip
import json
import os
import random
import re
import subprocess
import sys
import time
import uuid
from pathlib import Path

from ..common.osutil import temporary_folder

STATIONS = 20
STORED = 10_000
UPLOAD_PERIOD = 5.0        # s between one station's uploads
UPLOAD_ROWS = 1000         # rows of each uploaded telemetry (~16 s of flight at 16 ms)
STATE_PERIOD = 0.5
EXERCISES = ("Descend and hold 8 m", "Pass the gates", "Keep station in a current", "Circle the platform leg",
             "Soft landing", "Return home with thruster 1 failed")
PAGES = ("/", "/progress", "/trainees/{trainee}", "/attempts/{attempt}", "/stations")
API = ("/api/attempts?trainee={trainee}", "/api/progress", "/api/attempts/{attempt}", "/api/stations")


def fill(db, n: int, trainees: int = 250, seed: int = 1) -> tuple[list[str], list[str]]:
    """``n`` attempts of ``trainees`` trainees, written in bulk; (trainee names, some attempt ids)."""
    from sqlalchemy import insert

    from ..records.models import (Attempt, AttemptCompetence, AttemptEvent, AttemptFile, ScoreTerm, Trainee,
                                  utcnow)

    rng = random.Random(seed)
    names = [f"trainee-{k:03d}" for k in range(trainees)]
    now = utcnow()
    blob = gzip.compress(b"time,x,y,z\n" + b"".join(b"%d,0,0,5\n" % k for k in range(200)))
    ids = []
    with db.engine.begin() as c:
        c.execute(insert(Trainee), [{"name": nm, "key": nm, "created": now} for nm in names])
        from sqlalchemy import select

        tids = list(c.execute(select(Trainee.id)).scalars())
        for start in range(0, n, 1000):
            rows, terms, events, files, comps = [], [], [], [], []
            for k in range(start, min(n, start + 1000)):
                aid = str(uuid.UUID(int=rng.getrandbits(128), version=4))
                ids.append(aid)
                passed = rng.random() < 0.6
                score = round(rng.uniform(40, 100), 1) if passed else 0.0
                started = now - dt.timedelta(minutes=n - k)
                rows.append({"id": aid, "trainee_id": rng.choice(tids), "station_id": None,
                             "exercise": rng.choice(EXERCISES), "exercise_file": "bench.toml",
                             "exercise_sha256": "0" * 64, "started": started, "ended": started,
                             "duration": 60.0, "result": "PASS" if passed else "FAIL", "reason": "",
                             "score": score, "max_points": 100.0, "counted": passed, "received": now,
                             "content_sha256": "0" * 64})
                terms.append({"attempt_id": aid, "position": 0, "metric": "time", "name": "time to complete",
                              "value": 50.0, "value_text": "50.00 s", "points": 20.0, "max_points": 30.0,
                              "good": 44.0, "bad": 90.0})
                events += [{"attempt_id": aid, "seq": 0, "t": 0.0, "kind": "start", "text": "bench"},
                           {"attempt_id": aid, "seq": 1, "t": 60.0, "kind": "pass" if passed else "fail", "text": ""}]
                files.append({"attempt_id": aid, "kind": "telemetry", "media_type": "text/csv", "encoding": "gzip",
                              "size": 2000, "sha256": "0" * 64, "content": blob})
                comps.append({"attempt_id": aid, "competence": "depth-control"})
            c.execute(insert(Attempt), rows)
            c.execute(insert(ScoreTerm), terms)
            c.execute(insert(AttemptEvent), events)
            c.execute(insert(AttemptFile), files)
            c.execute(insert(AttemptCompetence), comps)
    return names, ids[:: max(1, n // 200)]


def _telemetry(rows: int) -> bytes:
    from ..formats.telemetry import write_synthetic

    with temporary_folder("kaxan-bench-centre-") as tmp:
        return gzip.compress(write_synthetic(Path(tmp) / "t.csv", rows, step=0.016).read_bytes(), 6)


def _record(station: str, trainee: str) -> dict:
    t = dt.datetime.now(dt.timezone.utc)
    return {"id": str(uuid.uuid4()), "trainee": trainee, "station": station, "exercise": EXERCISES[0],
            "exercise_file": "scenarios/exercises/01-descend-hold.toml", "exercise_sha256": "1" * 64,
            "started": (t - dt.timedelta(seconds=50)).isoformat(), "ended": t.isoformat(), "duration": 46.1,
            "result": "PASS", "reason": "", "score": 90.0, "max_points": 100.0, "counted": True,
            "competences": ["depth-control"],
            "terms": [{"metric": "time", "name": "time to complete", "value": 46.1, "value_text": "46.10 s",
                       "points": 28.6, "max_points": 30.0, "good": 44.0, "bad": 90.0}],
            "events": [{"t": 46.1, "kind": "pass", "text": "all objectives done"}]}


def _drain(stream) -> list:
    """Read a child's stderr to its end in a thread (a full pipe would stop the child); the lines."""
    import threading

    lines: list = []
    threading.Thread(target=lambda: lines.extend(stream), daemon=True).start()
    return lines


class Server:
    """`kaxan server` in a child process on a free loopback port (.log: its stderr lines)."""

    def __init__(self, db_url: str, env=None):
        cmd = [sys.executable, "-m", "kaxan.runner.cli", "server", "--db", db_url, "--port", "0", "--quiet"]
        self.proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                                     env=env or dict(os.environ))
        t0 = time.monotonic()
        while time.monotonic() - t0 < 60:
            line = self.proc.stderr.readline()
            m = re.search(r"http://127\.0\.0\.1:(\d+)/", line)
            if m:
                self.url = f"http://127.0.0.1:{m.group(1)}"
                self.log = _drain(self.proc.stderr)
                return
            if self.proc.poll() is not None:
                raise RuntimeError(f"kaxan server did not start: {line.strip()}")
        self.stop()
        raise RuntimeError("kaxan server did not start within 60 s")

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()


async def _load(url: str, seconds: float, stations: int, trainees: list[str], attempts: list[str],
                upload_period: float, rows: int) -> dict:
    import httpx
    import websockets

    telemetry = _telemetry(rows)
    stop_at = time.monotonic() + seconds
    out = {"page": [], "api": [], "upload": [], "states": 0, "confirmed": set(), "unconfirmed": set(),
           "repeats": 0, "errors": []}
    ws_url = url.replace("http://", "ws://") + "/api/stations/link"

    async def station(i: int, http):
        name = f"bench-{i:02d}"
        rng = random.Random(i)
        async with websockets.connect(ws_url, max_size=64 * 1024) as ws:
            await ws.send(json.dumps({"type": "hello", "version": 1, "station": name, "trainee": f"load-{i:02d}",
                                      "instructor": True}))
            await ws.recv()

            async def states():
                t = 0.0
                while time.monotonic() < stop_at:
                    await ws.send(json.dumps({"type": "state", "state": {
                        "t": t, "name": EXERCISES[0], "state": "running", "z": 5.0,
                        "exercise": {"state": "running", "time_limit": 90.0, "objective": "Hold 8.0 m"}}}))
                    out["states"] += 1
                    t += STATE_PERIOD
                    await asyncio.sleep(STATE_PERIOD)

            feeder = asyncio.create_task(states())
            await asyncio.sleep(min(rng.uniform(0, upload_period), seconds))
            while time.monotonic() < stop_at:
                rec = _record(name, f"load-{i:02d}")
                out["unconfirmed"].add(rec["id"])
                tries = 2 if rng.random() < 0.1 else 1          # a lost answer: the station sends it again
                done = 0
                while done < tries:
                    t0 = time.perf_counter()
                    try:
                        r = await http.put(f"{url}/api/attempts/{rec['id']}", data={"record": json.dumps(rec)},
                                           files={"telemetry": ("telemetry.csv.gz", telemetry, "application/gzip")})
                    except httpx.HTTPError as exc:
                        out["errors"].append(f"{type(exc).__name__}")
                        await asyncio.sleep(0.5)
                        continue
                    if r.status_code in (200, 201):
                        out["upload"].append(time.perf_counter() - t0)
                        out["confirmed"].add(rec["id"])
                        out["unconfirmed"].discard(rec["id"])
                        done += 1
                        if done == 2:
                            out["repeats"] += 1
                    else:
                        out["errors"].append(f"{r.status_code}: {r.text[:100]}")
                        await asyncio.sleep(0.5)
                await asyncio.sleep(min(rng.uniform(0.5, 1.5) * upload_period, max(0.0, stop_at - time.monotonic())))
            await feeder

    async def instructor(k: int, http):
        rng = random.Random(100 + k)
        while time.monotonic() < stop_at:
            kind = "page" if rng.random() < 0.5 else "api"
            path = rng.choice(PAGES if kind == "page" else API).format(trainee=rng.choice(trainees),
                                                                      attempt=rng.choice(attempts))
            t0 = time.perf_counter()
            r = await http.get(url + path)
            if r.status_code != 200:
                out["errors"].append(f"GET {path}: {r.status_code}")
            out[kind].append(time.perf_counter() - t0)
            await asyncio.sleep(0.05)

    limits = httpx.Limits(max_connections=stations + 8)
    async with httpx.AsyncClient(timeout=120, limits=limits) as http:
        await asyncio.gather(*(station(i, http) for i in range(stations)), *(instructor(k, http) for k in range(2)))
    return out


def _pct(values, q):
    import numpy as np

    return float(np.percentile(values, q)) * 1e3 if values else float("nan")


def run_load(db_url: str, seconds: float = 60.0, stations: int = STATIONS, stored: int = STORED,
             upload_period: float = UPLOAD_PERIOD, rows: int = UPLOAD_ROWS) -> dict:
    """One load run against a fresh database at ``db_url``; the figures and the check of the
    database afterwards (see module docstring)."""
    from sqlalchemy import func, select

    from ..records.db import open_database
    from ..records.models import Attempt

    db = open_database(db_url)
    try:
        t0 = time.perf_counter()
        trainees, attempts = fill(db, stored)
        fill_s = time.perf_counter() - t0
    finally:
        db.close()
    server = Server(db_url)
    try:
        t0 = time.perf_counter()
        out = asyncio.run(_load(server.url, seconds, stations, trainees, attempts, upload_period, rows))
        wall = time.perf_counter() - t0
    finally:
        server.stop()
    out["errors"] += [line.strip() for line in server.log if "Error" in line or "error" in line][-5:]
    db = open_database(db_url)
    try:
        sent = out["confirmed"] | out["unconfirmed"]
        with db.session() as s:
            total = s.scalar(select(func.count()).select_from(Attempt))
            found = set()
            ids = sorted(sent)
            for k in range(0, len(ids), 500):
                found |= set(s.scalars(select(Attempt.id).where(Attempt.id.in_(ids[k:k + 500]))).all())
    finally:
        db.close()
    lost = len(sent - found)
    return {"uploads": len(sent), "repeats": out["repeats"], "lost": lost,
            "stored_twice": total - stored - len(found), "total": total, "states": out["states"],
            "errors": out["errors"], "wall": wall, "fill_s": fill_s,
            "page_p50_ms": _pct(out["page"], 50), "page_p99_ms": _pct(out["page"], 99),
            "api_p50_ms": _pct(out["api"], 50), "api_p99_ms": _pct(out["api"], 99),
            "upload_p50_ms": _pct(out["upload"], 50), "upload_p99_ms": _pct(out["upload"], 99),
            "pages": len(out["page"]), "api_calls": len(out["api"])}


def _postgres_database(server_url: str):
    """A fresh database on a PostgreSQL server: (URL, drop function)."""
    import psycopg
    from sqlalchemy.engine import make_url

    base = make_url(server_url).set(drivername="postgresql")
    name = f"kaxan_bench_{uuid.uuid4().hex[:10]}"
    conninfo = base.render_as_string(hide_password=False)
    with psycopg.connect(conninfo, autocommit=True) as c:
        c.execute(f'CREATE DATABASE "{name}"')

    def drop():
        with psycopg.connect(conninfo, autocommit=True) as c:
            c.execute(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')

    return base.set(database=name).render_as_string(hide_password=False), drop


def centre_load(ctx) -> dict:
    seconds = getattr(ctx, "load_seconds", 60.0)
    backends = [("sqlite", None)]
    pg = getattr(ctx, "postgres_url", None) or os.environ.get("KAXAN_TEST_POSTGRES_URL")
    if pg:
        backends.append(("postgresql", pg))
    else:
        print("  (PostgreSQL skipped: no --postgres URL and no $KAXAN_TEST_POSTGRES_URL; "
              "tools/postgres-test-server start makes one)", flush=True)
    figures = {}
    for backend, server_url in backends:
        with temporary_folder("kaxan-bench-centre-") as tmp:
            drop = None
            if backend == "sqlite":
                url = f"sqlite:///{Path(tmp) / 'records.sqlite'}"
            else:
                url, drop = _postgres_database(server_url)
            try:
                r = run_load(url, seconds)
            finally:
                if drop is not None:
                    drop()
        if r["errors"]:
            print(f"  {backend}: {len(r['errors'])} refused or failed requests, e.g. {r['errors'][:3]}", flush=True)
        for key in ("page_p50_ms", "page_p99_ms", "api_p50_ms", "api_p99_ms", "upload_p50_ms", "upload_p99_ms"):
            figures[f"{backend}_{key}"] = (r[key], "ms")
        figures[f"{backend}_uploads_per_s"] = (r["uploads"] / r["wall"], "uploads/s")
        figures[f"{backend}_states_per_s"] = (r["states"] / r["wall"], "states/s")
        figures[f"{backend}_requests_read"] = (float(r["pages"] + r["api_calls"]), "requests")
        figures[f"{backend}_uploads_lost"] = (float(r["lost"]), "uploads")
        figures[f"{backend}_stored_twice"] = (float(r["stored_twice"]), "uploads")
        figures[f"{backend}_attempts_stored"] = (float(r["total"]), "attempts")
        if r["lost"] or r["stored_twice"]:
            raise AssertionError(f"{backend}: {r['lost']} uploads lost, {r['stored_twice']} stored twice")
    return figures
