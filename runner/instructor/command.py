"""`kaxan instructor`: the instructor's console for a running `kaxan run`.

Examples::

    kaxan instructor                          # the console: live state, injects, events, a command line
    kaxan instructor current 0.4 90           # sea current 0.4 m/s towards 090°, ramped over 10 s
    kaxan instructor current 0.2 180 30       # ... ramped over 30 s
    kaxan instructor fault 3 efficiency 0.2   # the lateral thruster gives 20 % of its thrust
    kaxan instructor fault 2 stuck            # thruster 2 keeps the command it has (stuck off, clear)
    kaxan instructor bias depth 0.5           # the depth sensor reads 0.5 m too deep
    kaxan instructor padloss on               # the pad's link is lost: failsafe (padloss off)
    kaxan instructor freeze on                # simulated time stops (freeze off)
    kaxan instructor teleport 0 0 5 90        # the ROV at x 0, y 0, z 5 m, heading 090°, at rest
    kaxan instructor reset                    # back to the start of the attempt
    kaxan instructor fog 8                    # 8 m visibility in the trainee's window (fog default)
    kaxan instructor mark "lost sight of the leg"
    kaxan instructor status                   # the run's state

The run prints its port and token at start; a console of the same user finds the token by
itself (the run's discovery file), else give --token or set $KAXAN_INSTRUCTOR_TOKEN.  Options
come before the command's words.  Every command lands in the run's telemetry as an event.
"""
from __future__ import annotations

import argparse
import json
import sys

from ..common.errors import InputError


def add_arguments(p) -> None:
    from ..formats.instructor import DEFAULT_HOST, DEFAULT_PORT
    from ..formats.stream import parse_host_port

    p.description = (__doc__ or "").split("\n\n")[0]
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.epilog = "examples:\n" + "\n".join(line[4:] for line in (__doc__ or "").split("::", 1)[1]
                                          .split("\n\n")[1].splitlines()) + (
        "\n\nexit status: 0 done, 2 refused (the reason is printed), a bad command, no run listening, "
        "a wrong token, no reply")
    p.add_argument("--connect", type=parse_host_port, default=(DEFAULT_HOST, DEFAULT_PORT), metavar="HOST:PORT",
                   help=f"the run's instructor port (default {DEFAULT_HOST}:{DEFAULT_PORT})")
    p.add_argument("--token", help="the token the run printed at start (default: $KAXAN_INSTRUCTOR_TOKEN, "
                                   "else the run's discovery file)")
    p.add_argument("--timeout", type=_timeout, default=5.0, metavar="S",
                   help="seconds to wait for the run's answer (default 5)")
    p.add_argument("--json", action="store_true", help="one-shot: print the reply (and state) as JSON")
    p.add_argument("words", nargs=argparse.REMAINDER, metavar="COMMAND ...",
                   help="a command for a one-shot call (none: the interactive console)")


def _timeout(text: str) -> float:
    from ..common.cliargs import number

    return number(above=0, at_most=600)(text)


def main(args) -> int:
    from ..formats.instructor import command_from_words
    from .client import InstructorClient

    host, port = args.connect
    if not args.words:
        if not (sys.stdin.isatty() and sys.stdout.isatty()):
            raise InputError("the console needs a terminal; for scripts give a command "
                             "(e.g. `kaxan instructor status`)")
        from .console import Console

        return Console(host, port, args.token).run()
    cmd = command_from_words(args.words)                # CommandError: exit 2, nothing sent
    client = InstructorClient.connect(host, port, args.token, timeout=args.timeout)
    try:
        reply = client.command(cmd, timeout=args.timeout)
        state = None
        if cmd.name == "status" and reply.get("ok"):
            import time

            t0 = time.monotonic()
            while state is None and time.monotonic() - t0 < args.timeout:
                state = next((m for m in client.poll() if m.get("type") == "state"), None)
                time.sleep(0.01)
    finally:
        client.close()
    if args.json:
        print(json.dumps({"reply": reply, "state": state} if state is not None else reply))
    if not reply.get("ok"):
        raise InputError(f"refused: {reply.get('error', '?')}")
    if not args.json:
        if state is not None:
            from .console import state_text

            print(state_text(state))
        else:
            print(f"t = {reply.get('t', 0.0):.2f} s: {reply.get('text', '')}")
    return 0
