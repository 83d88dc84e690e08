"""`kaxan server`: the training centre's server -- trainee records, the instructor's pages, the
stations' live link.

Examples::

    kaxan server                                   # http://127.0.0.1:47810/, records in the user's data folder
    kaxan server --db postgresql://kaxan@dbhost/kaxan --port 8080
    kaxan server --add-instructor maria            # asks for the password (or $KAXAN_PASSWORD)
    kaxan server --add-station sim-3               # prints the station's token, once
    kaxan server --host 0.0.0.0                    # for the classroom: logins and tokens required

Bound to a loopback address (the default) it answers everyone on this machine without
credentials.  Any other address needs an instructor account first: then every page and call
needs an instructor's login, and a station its token (``KAXAN_STATION_TOKEN`` for ``kaxan
run --server``).  The traffic is plain HTTP: put it behind a TLS proxy on a network you do not
trust.
"""
from __future__ import annotations

import os
import socket
import sys

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 47810
PASSWORD_ENV = "KAXAN_PASSWORD"


def add_arguments(p) -> None:
    import argparse

    from ..common.cliargs import input_path, integer, number

    p.description = (__doc__ or "").split("\n\n")[0]
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.epilog = "examples:\n" + "\n".join(line[4:] for line in (__doc__ or "").split("::", 1)[1]
                                          .split("\n\n")[1].splitlines())
    p.add_argument("--db", metavar="URL", help="records database: sqlite:///PATH or postgresql://... "
                   "(default $KAXAN_DB, else records.sqlite in the user's data folder)")
    p.add_argument("--host", default=DEFAULT_HOST, help=f"address to listen on (default {DEFAULT_HOST}; "
                   "any other needs an instructor account and makes every request authenticate)")
    p.add_argument("--port", type=integer(at_least=0, at_most=65535), default=DEFAULT_PORT, help=f"TCP port (default {DEFAULT_PORT}; 0 = any free one)")
    p.add_argument("--auth", action="store_true", help="require logins and tokens on a loopback address too")
    p.add_argument("--competences", type=input_path, metavar="TOML", help="the centre's competence list "
                   "(default scenarios/centre/competences.toml)")
    p.add_argument("--max-upload", type=number(above=0, at_most=4096), default=64, metavar="MB",
                   help="largest request body in MB (default 64: an exercise's compressed telemetry is ~1 MB)")
    p.add_argument("--add-instructor", metavar="NAME", help="add an instructor (password from "
                   f"${PASSWORD_ENV} or asked twice) and exit")
    p.add_argument("--replace", action="store_true", help="with --add-instructor: set a new password")
    p.add_argument("--add-station", metavar="NAME", help="give a station a new token, print it and exit")
    p.add_argument("--quiet", action="store_true", help="no request log")


def _password(name: str) -> str:
    import getpass

    from ..common.errors import InputError

    env = os.environ.get(PASSWORD_ENV)
    if env:
        return env
    if not sys.stdin.isatty():
        raise InputError(f"--add-instructor {name}: no terminal to ask the password on; set ${PASSWORD_ENV}")
    first = getpass.getpass(f"password for {name}: ")
    if getpass.getpass("again: ") != first:
        raise InputError("the two passwords differ")
    return first


def is_loopback(host: str) -> bool:
    import ipaddress

    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def main(args) -> int:
    from ..common.errors import InputError
    from ..formats.competences import load_competences
    from ..records import accounts
    from ..records.db import open_database

    competences = load_competences(args.competences)      # the port: 0..65535 by its type
    db = open_database(args.db)
    try:
        if args.add_instructor:
            name = accounts.add_instructor(db, args.add_instructor, _password(args.add_instructor), args.replace)
            print(f"instructor {name} added to {db.name}", file=sys.stderr)
            return 0
        if args.add_station:
            token = accounts.add_station(db, args.add_station)
            print(f"station {args.add_station}: token {token}\n(give it to the station as "
                  f"KAXAN_STATION_TOKEN; it replaces any earlier token)")
            return 0
        auth = args.auth or not is_loopback(args.host)
        if auth and not accounts.instructors(db):
            raise InputError(f"--host {args.host}: a server others can reach needs an instructor account "
                             "first: kaxan server --add-instructor NAME" + (f" --db {args.db}" if args.db else ""))
        return serve(db, competences, args.host, args.port, auth, int(args.max_upload * (1 << 20)), args.quiet)
    finally:
        db.close()


def serve(db, competences, host: str, port: int, auth: bool, max_body: int, quiet: bool = False) -> int:
    import uvicorn

    from ..common.errors import InputError
    from .hub import MAX_MESSAGE
    from .server import create_app

    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((host, port))
    except socket.gaierror as exc:
        sock.close()
        raise InputError(f"--host {host}: unknown address ({exc.strerror})") from None
    except OSError as exc:
        sock.close()
        raise InputError(f"--host {host} --port {port}: cannot listen: {exc.strerror or exc}") from None
    sock.listen(128)
    bound = sock.getsockname()[1]
    app = create_app(db, competences, auth=auth, max_body=max_body)
    config = uvicorn.Config(app, log_level="warning", access_log=not quiet, ws_max_size=MAX_MESSAGE,
                            lifespan="off", timeout_graceful_shutdown=3)
    shown = f"[{host}]" if ":" in host else host

    class Server(uvicorn.Server):
        async def startup(self, sockets=None):
            await super().startup(sockets=sockets)
            if self.started:      # said once it answers, and uvicorn's signal handlers are in place
                print(f"kaxan server: http://{shown}:{bound}/ (records: {db.name}; "
                      f"{'logins and station tokens required' if auth else 'open to this machine only'})",
                      file=sys.stderr, flush=True)

    server = Server(config)
    try:
        server.run(sockets=[sock])
    finally:
        sock.close()
    # a SIGINT / SIGTERM stopped uvicorn gracefully; it raises the signal again after run(), so
    # the command ends as every kaxan command does (130 / 143)
    return 0
