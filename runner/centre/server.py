"""The training centre's web server: JSON API, the instructor's pages, the stations' link.

Usage::

    app = create_app(db, competences, auth=False)       # a Starlette (ASGI) application
    uvicorn.run(app, ...)                               # what `kaxan server` does

Who may do what (:class:`Access`):

* ``auth=False`` (``kaxan server`` bound to a loopback address, the default): anyone who can
  reach the port is on this machine and may do everything, without credentials;
* ``auth=True`` (any other address, or ``--auth``): every request needs credentials.  An
  instructor (a session cookie from ``/login``, or HTTP Basic for scripts) sees and manages
  everything; a station (``Authorization: Bearer TOKEN`` from ``kaxan server --add-station``)
  may only upload attempts and keep its live link; nothing else answers without them.

Wrong credentials are refused in either mode.  Every request body is at most ``max_body``
bytes (413 before it is read when it says its length, as soon as it passes it otherwise), an
upload is checked whole (:mod:`kaxan.runner.records.record`) before one transaction stores it,
and every refusal is one status with one line saying why (``{"error": ...}``).

Routes: pages ``/`` (roster), ``/progress``, ``/trainees/{name}`` (logbook and attempts),
``/attempts/{id}`` (the report card), ``/stations`` (live), ``/login``; files
``/attempts/{id}/telemetry.csv | card.png | card.html``; API ``GET /api/attempts?trainee=``,
``GET /api/attempts/{id}``, ``PUT /api/attempts/{id}`` (multipart: ``record`` JSON,
``telemetry`` CSV or gzip'd CSV, ``card_png``, ``card_html``), ``GET /api/trainees``,
``GET /api/progress``, ``GET /api/stations``, ``GET /api/stations/events`` (server-sent
events), ``POST /api/stations/{name}/commands`` ({"command": "current 0.4 90"} or a wire
command), WebSocket ``/api/stations/link`` (:mod:`kaxan.runner.centre.hub`).
"""
from __future__ import annotations

import asyncio
import base64
import binascii
import json
import zlib
from dataclasses import dataclass
from pathlib import Path

from starlette.applications import Starlette
from starlette.concurrency import run_in_threadpool
from starlette.exceptions import HTTPException
from starlette.middleware import Middleware
from starlette.middleware.sessions import SessionMiddleware
from starlette.requests import Request
from starlette.responses import JSONResponse, RedirectResponse, Response, StreamingResponse
from starlette.routing import Mount, Route, WebSocketRoute
from starlette.staticfiles import StaticFiles
from starlette.templating import Jinja2Templates
from starlette.websockets import WebSocket, WebSocketDisconnect

from ..records import accounts, store
from ..records.record import (FILE_LIMITS, AttemptRecord, RecordError, check_attempt_id, check_files,
                              check_name)
from .hub import MAX_MESSAGE, VERSION, Hub

HERE = Path(__file__).resolve().parent
MAX_BODY = 64 << 20        # bytes of one request (an upload: compressed telemetry + card)
SESSION_COOKIE = "kaxan_session"
SESSION_AGE = 12 * 3600    # s: one training day


# -- the body limit -----------------------------------------------------------------------------------
class BodyLimit:
    """ASGI middleware: a request body over ``limit`` bytes is answered 413 (before it is read
    when Content-Length says so; else when the count passes it) and never reaches the app."""

    def __init__(self, app, limit: int):
        self.app, self.limit = app, limit

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        length = dict(scope.get("headers") or []).get(b"content-length")
        if length is not None:
            try:
                n = int(length)
            except ValueError:
                n = -1
            if n < 0 or n > self.limit:
                return await _too_big(send, self.limit) if n > self.limit else await _bad_length(send)
        seen = 0
        started = False

        async def counted():
            nonlocal seen
            msg = await receive()
            if msg["type"] == "http.request":
                seen += len(msg.get("body", b""))
                if seen > self.limit:
                    raise _TooBig()
            return msg

        async def sending(msg):
            nonlocal started
            if msg["type"] == "http.response.start":
                started = True
            await send(msg)

        try:
            await self.app(scope, counted, sending)
        except _TooBig:
            if not started:
                await _too_big(send, self.limit)


class _TooBig(Exception):
    pass


async def _plain_json(send, status: int, body: dict) -> None:
    data = json.dumps(body).encode()
    await send({"type": "http.response.start", "status": status,
                "headers": [(b"content-type", b"application/json"), (b"content-length", str(len(data)).encode()),
                            (b"connection", b"close")]})
    await send({"type": "http.response.body", "body": data})


async def _too_big(send, limit: int) -> None:
    await _plain_json(send, 413, {"error": f"request body over {limit} bytes"})


async def _bad_length(send) -> None:
    await _plain_json(send, 400, {"error": "Content-Length is not a number of bytes"})


# -- who is asking ----------------------------------------------------------------------------------
@dataclass
class Principal:
    kind: str          # "instructor" | "station" | "open"
    name: str | None

    @property
    def may_read(self) -> bool:
        return self.kind in ("instructor", "open")


class Denied(Exception):
    """A request refused for who sent it (401: no or wrong credentials, 403: not allowed)."""

    def __init__(self, status: int, message: str):
        super().__init__(status, message)          # both in args: it pickles
        self.status, self.message = status, message

    def __str__(self) -> str:
        return self.message


class Access:
    def __init__(self, db, auth: bool):
        self.db, self.auth = db, auth

    async def who(self, conn) -> Principal | None:
        """The caller, from its credentials; Denied(401) for wrong ones; None for none."""
        header = conn.headers.get("authorization", "")
        scheme, _, value = header.partition(" ")
        scheme = scheme.lower()
        if scheme == "bearer":
            name = await run_in_threadpool(accounts.check_station, self.db, value.strip())
            if name is None:
                raise Denied(401, "unknown station token")
            return Principal("station", name)
        if scheme == "basic":
            try:
                user, _, password = base64.b64decode(value.strip(), validate=True).decode("utf-8").partition(":")
            except (binascii.Error, UnicodeDecodeError, ValueError):
                raise Denied(401, "unreadable Basic credentials") from None
            name = await run_in_threadpool(accounts.check_instructor, self.db, user, password)
            if name is None:
                raise Denied(401, "wrong instructor name or password")
            return Principal("instructor", name)
        if header:
            raise Denied(401, f"unknown authorization scheme {scheme[:20]!r} (Bearer or Basic)")
        session = conn.scope.get("session") or {}
        if session.get("instructor"):
            return Principal("instructor", session["instructor"])
        return None if self.auth else Principal("open", None)

    async def reader(self, request: Request) -> Principal:
        p = await self.who(request)
        if p is None:
            raise Denied(401, "log in as an instructor (/login) or give credentials")
        if not p.may_read:
            raise Denied(403, "a station token may only upload attempts and report its state")
        if request.method not in ("GET", "HEAD") and p.kind == "instructor" and "authorization" not in request.headers:
            _same_origin(request)
        return p

    async def uploader(self, request) -> Principal:
        p = await self.who(request)
        if p is None:
            raise Denied(401, "a station token (Authorization: Bearer ...) or an instructor login is required")
        return p


def _same_origin(request: Request) -> None:
    """A cookie-authenticated write must come from this server's own pages."""
    origin = request.headers.get("origin")
    if origin is not None and origin.rstrip("/") != f"{request.url.scheme}://{request.url.netloc}":
        raise Denied(403, f"cross-site request from {origin[:80]} refused")


def _json_error(status: int, message: str) -> JSONResponse:
    return JSONResponse({"error": message}, status_code=status)


# -- the application ----------------------------------------------------------------------------------
def create_app(db, competences=(), auth: bool = False, max_body: int = MAX_BODY,
               secret: str | None = None) -> Starlette:
    access = Access(db, auth)
    hub = Hub()
    templates = Jinja2Templates(directory=str(HERE / "templates"))   # autoescapes .html
    from . import views

    views.setup(templates)
    competences = list(competences)

    def page(request, name, status_code: int = 200, **ctx):
        ctx.setdefault("user", request.scope.get("session", {}).get("instructor"))
        ctx.setdefault("auth", auth)
        if name == "error.html":
            status_code = ctx["status"]
        return templates.TemplateResponse(request, name, ctx, status_code=status_code)

    async def guard_page(request):
        """The principal of a page request, or a redirect to the login page."""
        try:
            return await access.reader(request), None
        except Denied as exc:
            if exc.status == 401 and "authorization" not in request.headers:
                return None, RedirectResponse(f"/login?next={request.url.path}", status_code=303)
            return None, page(request, "error.html", status=exc.status, message=exc.message)

    # -- pages ----------------------------------------------------------------------------------
    async def roster_page(request):
        _, deny = await guard_page(request)
        if deny:
            return deny
        rows = await run_in_threadpool(store.roster, db)
        return page(request, "roster.html", rows=rows, counts=await run_in_threadpool(store.counts, db))

    async def progress_page(request):
        _, deny = await guard_page(request)
        if deny:
            return deny
        return page(request, "progress.html", matrix=await run_in_threadpool(store.progress, db))

    async def trainee_page(request):
        _, deny = await guard_page(request)
        if deny:
            return deny
        name = request.path_params["name"]
        t = await run_in_threadpool(store.trainee, db, name)
        if t is None:
            return page(request, "error.html", status=404, message=f"no trainee {name[:80]!r}")
        book = await run_in_threadpool(store.logbook, db, t.name, competences)
        rows = await run_in_threadpool(lambda: store.attempts(db, trainee=t.name, limit=1000))
        matrix = await run_in_threadpool(store.progress, db, t.name)
        return page(request, "trainee.html", trainee=t.name, logbook=book, attempts=rows,
                    cells=matrix["rows"][0]["cells"] if matrix["rows"] else {})

    async def attempt_page(request):
        _, deny = await guard_page(request)
        if deny:
            return deny
        a = await run_in_threadpool(store.attempt, db, request.path_params["id"])
        if a is None:
            return page(request, "error.html", status=404, message="no such attempt")
        titles = {c.id: c.title for c in competences}
        return page(request, "attempt.html", a=a, titles=titles)

    async def attempt_file(request):
        _, deny = await guard_page(request)
        if deny:
            return deny
        kind = {"telemetry.csv": "telemetry", "card.png": "card_png", "card.html": "card_html"}.get(
            request.path_params["file"])
        if kind is None:
            return page(request, "error.html", status=404, message="no such file")
        got = await run_in_threadpool(store.file_content, db, request.path_params["id"], kind)
        if got is None:
            return _json_error(404, "no such file")
        data, media = got
        headers = {"x-content-type-options": "nosniff"}
        if kind == "telemetry":
            headers["content-disposition"] = f'attachment; filename="attempt-{request.path_params["id"]}.csv"'
        if kind == "card_html":         # an uploaded page: shown, but it may run nothing here
            headers["content-security-policy"] = "default-src 'none'; img-src data:; style-src 'unsafe-inline'"
        return Response(data, media_type=media, headers=headers)

    async def stations_page(request):
        _, deny = await guard_page(request)
        if deny:
            return deny
        return page(request, "stations.html", stations=hub.snapshot())

    async def login_page(request):
        if request.method == "GET":
            return page(request, "login.html", error=None, next=_safe_next(request.query_params.get("next")))
        form = await request.form(max_files=0, max_fields=4, max_part_size=4096)
        name, password = form.get("name", ""), form.get("password", "")
        nxt = _safe_next(form.get("next"))
        user = await run_in_threadpool(accounts.check_instructor, db, name, password)
        if user is None:
            return page(request, "login.html", error="wrong name or password", next=nxt, status_code=401)
        request.session.clear()
        request.session["instructor"] = user
        return RedirectResponse(nxt, status_code=303)

    async def logout(request):
        request.session.clear()
        return RedirectResponse("/login" if auth else "/", status_code=303)

    # -- API --------------------------------------------------------------------------------------
    async def api_attempts(request):
        await access.reader(request)
        q = request.query_params
        trainee = q.get("trainee")
        try:
            limit = min(max(int(q.get("limit", "500")), 1), 5000)
            offset = max(int(q.get("offset", "0")), 0)
        except ValueError:
            return _json_error(400, "limit and offset must be integers")
        if trainee is not None and len(trainee) > 200:
            return _json_error(400, "trainee: at most 200 characters")
        rows = await run_in_threadpool(lambda: store.attempts(db, trainee=trainee, exercise=q.get("exercise"),
                                                              limit=limit, offset=offset))
        return JSONResponse(rows)

    async def api_attempt(request):
        if request.method == "PUT":
            return await upload(request)
        await access.reader(request)
        a = await run_in_threadpool(store.attempt, db, request.path_params["id"])
        return JSONResponse(a) if a is not None else _json_error(404, "no such attempt")

    async def upload(request):
        principal = await access.uploader(request)
        try:
            attempt_id = check_attempt_id(request.path_params["id"])
        except RecordError as exc:
            return _json_error(400, str(exc))
        ctype = request.headers.get("content-type", "")
        if not ctype.startswith("multipart/form-data"):
            return _json_error(415, "an upload is multipart/form-data: record (JSON), telemetry, card_png, card_html")
        try:
            form = await request.form(max_files=3, max_fields=1, max_part_size=1 << 20)
        except HTTPException as exc:
            return _json_error(400, f"unreadable upload: {exc.detail}")
        try:
            raw = form.get("record")
            if not isinstance(raw, str):
                raise RecordError("record: the attempt record (a JSON field) is missing")
            try:
                doc = json.loads(raw)
            except ValueError as exc:
                raise RecordError(f"record: not JSON: {exc}") from None
            rec = AttemptRecord.from_json(doc)
            if rec.id != attempt_id:
                raise RecordError(f"record id {rec.id} is not the id of the address ({attempt_id})")
            if principal.kind == "station":
                rec.station = principal.name
            files = {}
            for key, value in form.multi_items():
                if key == "record":
                    continue
                if isinstance(value, str):
                    raise RecordError(f"{key[:40]}: expected a file part")
                if key in files:
                    raise RecordError(f"{key[:40]}: given twice")
                files[key] = await _read_file(key, value)
            await run_in_threadpool(check_files, files)
            outcome = await run_in_threadpool(store.store_attempt, db, rec, files,
                                              principal.name if principal.kind == "station" else None)
        except store.AttemptConflict as exc:
            return _json_error(409, str(exc))
        except RecordError as exc:
            return _json_error(422, str(exc))
        finally:
            await form.close()
        return JSONResponse({"id": rec.id, "stored": outcome == "stored"},
                            status_code=201 if outcome == "stored" else 200)

    async def api_trainees(request):
        await access.reader(request)
        rows = await run_in_threadpool(store.roster, db)
        return JSONResponse([dict(r, last=r["last"].isoformat() if r["last"] else None) for r in rows])

    async def api_progress(request):
        await access.reader(request)
        m = await run_in_threadpool(store.progress, db)
        return JSONResponse({"exercises": m["exercises"], "rows": [
            {"trainee": r["trainee"], "cells": {ex: {"attempts": c.attempts, "best": c.best, "passed": c.passed,
                                                      "trend": c.trend, "scores": c.scores, "last": c.last}
                                                 for ex, c in r["cells"].items()}} for r in m["rows"]]})

    async def api_stations(request):
        await access.reader(request)
        return JSONResponse(hub.snapshot())

    async def api_station_events(request):
        await access.reader(request)

        async def events():
            version = -1
            while True:
                if await request.is_disconnected():
                    return
                if hub.version != version:
                    version = hub.version
                    yield f"data: {json.dumps(hub.snapshot())}\n\n"
                    await asyncio.sleep(0.25)          # at most 4 updates a second
                else:
                    yield ": keep-alive\n\n"
                await hub.wait_change(version, 10.0)

        return StreamingResponse(events(), media_type="text/event-stream",
                                 headers={"cache-control": "no-store", "x-accel-buffering": "no"})

    async def api_station_command(request):
        await access.reader(request)
        from ..formats.instructor import CommandError, command_from_words, parse_command

        name = request.path_params["name"]
        try:
            body = await request.json()
        except ValueError:
            return _json_error(400, "the body must be JSON: {\"command\": \"current 0.4 90\"} or a wire command")
        try:
            if isinstance(body, dict) and isinstance(body.get("command"), str) and set(body) == {"command"}:
                cmd = command_from_words(body["command"])       # the words of `kaxan instructor`
            else:
                cmd = parse_command(dict(body, type="command") if isinstance(body, dict) else body)
        except CommandError as exc:
            return JSONResponse({"ok": False, "error": str(exc)}, status_code=422)
        status, reply = await hub.command(name, cmd.message())
        return JSONResponse(reply, status_code=status)

    async def station_link(ws: WebSocket):
        try:
            principal = await access.uploader(ws)
        except Denied as exc:
            await ws.close(code=4401 if exc.status == 401 else 4403, reason=exc.message[:120])
            return
        await ws.accept()
        st = None
        lock = asyncio.Lock()

        async def send(msg):
            async with lock:
                await ws.send_text(json.dumps(msg))

        try:
            hello = await asyncio.wait_for(ws.receive_text(), 10.0)
            msg = json.loads(hello) if len(hello) <= MAX_MESSAGE else None
            if not isinstance(msg, dict) or msg.get("type") != "hello" or msg.get("version") != VERSION:
                await ws.close(code=4400, reason=f"say hello first (version {VERSION})")
                return
            name = principal.name if principal.kind == "station" else check_name(msg.get("station"), "station")
            trainee = msg.get("trainee")
            trainee = check_name(trainee, "trainee") if trainee is not None else None
            st = hub.join(name, trainee, msg.get("instructor") is True, send)
            await send({"type": "welcome", "version": VERSION, "station": name})
            while True:
                text = await ws.receive_text()
                if len(text) > MAX_MESSAGE:
                    continue
                try:
                    msg = json.loads(text)
                except ValueError:
                    continue
                if not isinstance(msg, dict):
                    continue
                kind = msg.get("type")
                if kind == "state":
                    hub.update(st, msg.get("state"))
                    if isinstance(msg.get("trainee"), str):
                        try:
                            st.trainee = check_name(msg["trainee"], "trainee")
                        except RecordError:
                            pass
                elif kind == "reply":
                    hub.reply(st, msg.get("id"), msg.get("reply"))
        except (WebSocketDisconnect, asyncio.TimeoutError):
            pass
        except (RecordError, OverflowError, ValueError) as exc:
            try:
                await ws.close(code=4422, reason=str(exc)[:120])
            except RuntimeError:
                pass
        finally:
            if st is not None:
                hub.leave(st)

    async def denied(request, exc: Denied):
        headers = {"www-authenticate": 'Basic realm="kaxan"'} if exc.status == 401 else None
        return JSONResponse({"error": exc.message}, status_code=exc.status, headers=headers)

    async def internal(request, exc: Exception):      # logged by uvicorn; the client gets one line
        import traceback

        traceback.print_exception(exc)
        return JSONResponse({"error": f"internal error of the server: {type(exc).__name__} (a bug; see its log)"},
                            status_code=500)

    async def http_error(request, exc: HTTPException):
        return JSONResponse({"error": str(exc.detail)}, status_code=exc.status_code)

    routes = [
        Route("/", roster_page), Route("/progress", progress_page),
        Route("/trainees/{name}", trainee_page), Route("/attempts/{id}", attempt_page),
        Route("/attempts/{id}/{file}", attempt_file),
        Route("/stations", stations_page), Route("/login", login_page, methods=["GET", "POST"]),
        Route("/logout", logout, methods=["POST"]),
        Route("/api/attempts", api_attempts), Route("/api/attempts/{id}", api_attempt, methods=["GET", "PUT"]),
        Route("/api/trainees", api_trainees), Route("/api/progress", api_progress),
        Route("/api/stations", api_stations), Route("/api/stations/events", api_station_events),
        Route("/api/stations/{name}/commands", api_station_command, methods=["POST"]),
        WebSocketRoute("/api/stations/link", station_link),
        Mount("/static", StaticFiles(directory=str(HERE / "static")), name="static"),
    ]
    secret = secret or accounts.session_secret(db)
    app = Starlette(routes=routes, middleware=[
        Middleware(BodyLimit, limit=max_body),
        Middleware(SessionMiddleware, secret_key=secret, session_cookie=SESSION_COOKIE, max_age=SESSION_AGE,
                   same_site="strict"),
    ], exception_handlers={Denied: denied, HTTPException: http_error, Exception: internal})
    app.state.hub = hub
    app.state.db = db
    return app


async def _read_file(key: str, upload) -> bytes:
    """The bytes of an uploaded file part (a gzip'd telemetry is unpacked), within its limit."""
    limit = FILE_LIMITS.get(key)
    if limit is None:
        raise RecordError(f"unknown file {key[:40]!r} (telemetry, card_png, card_html)")
    data = await upload.read(limit + 1)
    if data[:2] == b"\x1f\x8b" and key in ("telemetry", "card_html"):
        rest = await upload.read()
        data = _gunzip(data + rest, limit, key)
    if len(data) > limit:
        raise RecordError(f"{key}: over {limit} bytes")
    return data


def _gunzip(data: bytes, limit: int, key: str) -> bytes:
    d = zlib.decompressobj(16 + zlib.MAX_WBITS)
    try:
        out = d.decompress(data, limit + 1)
    except zlib.error as exc:
        raise RecordError(f"{key}: broken gzip data ({exc})") from None
    if len(out) > limit or d.unconsumed_tail:
        raise RecordError(f"{key}: unpacks to more than {limit} bytes")
    if not d.eof:
        raise RecordError(f"{key}: the gzip data is cut short")
    return out


def _safe_next(value) -> str:
    """Only a path of this server (no //host, no scheme) is a place to go after the login."""
    if isinstance(value, str) and value.startswith("/") and not value.startswith("//") and "\\" not in value \
            and len(value) < 300:
        return value
    return "/"

