"""A connection to a run's instructor port: hello with the token, commands and their replies.

Usage::

    client = InstructorClient.connect("127.0.0.1", 47802)      # token: $KAXAN_INSTRUCTOR_TOKEN,
    reply = client.command(command_from_words("fault 3 efficiency 0.2"))   # or the run's file
    reply["ok"], reply.get("text"), reply.get("error")
    for msg in client.poll(): ...                              # state, bye, ...
    client.close()

Every way of not getting through is a :class:`ConsoleError` with one line: no run listening,
no token, the token refused, no answer in time.
"""
from __future__ import annotations

import os
import socket
import time

from ..common.errors import InputError
from ..formats.control import ControlClient
from ..formats.instructor import (DEFAULT_HOST, DEFAULT_PORT, TOKEN_ENV, VERSION, Command,
                                  discovery_file, read_discovery)

REPLY_TIMEOUT = 5.0      # s for the runner to answer (it answers within one loop iteration)


class ConsoleError(InputError, ConnectionError):
    """The console cannot talk to a run (one line: which address and why)."""


def find_token(port: int, token: str | None = None) -> str:
    """The token to use: given, else $KAXAN_INSTRUCTOR_TOKEN, else the run's discovery file."""
    if token:
        return token
    env = os.environ.get(TOKEN_ENV)
    if env:
        return env
    found = read_discovery(port)
    if found is None:
        raise ConsoleError(f"no token for the run on port {port}: give --token (kaxan run prints it at "
                           f"start), set ${TOKEN_ENV}, or run as the user of that run "
                           f"({discovery_file(port)} is not there)")
    return found["token"]


class InstructorClient:
    def __init__(self, client: ControlClient, welcome: dict, backlog: list):
        self._client = client
        self.welcome = welcome
        self.run = welcome.get("run")
        self._backlog = backlog
        self._next_id = 1
        self.closed_reason = ""

    @classmethod
    def connect(cls, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT, token: str | None = None,
                timeout: float = REPLY_TIMEOUT) -> "InstructorClient":
        where = f"{host}:{port}"
        try:                 # first whether a run listens there: that is what is wrong when none does
            client = ControlClient(host, port, timeout=timeout)
        except ConnectionRefusedError:
            raise ConsoleError(f"no run is listening on {where} (start one with `kaxan run`; "
                               "it prints the instructor port and token)") from None
        except socket.timeout:
            raise ConsoleError(f"{where}: no answer within {timeout:g} s") from None
        except OSError as exc:
            raise ConsoleError(f"cannot connect to {where}: {exc.strerror or exc}") from None
        try:
            token = find_token(port, token)
        except ConsoleError:
            client.close()
            raise
        client.send({"type": "hello", "version": VERSION, "role": "instructor", "token": token})
        backlog: list = []
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            for msg in client.poll():
                if msg["type"] == "welcome":
                    return cls(client, msg, backlog)
                if msg["type"] == "refused":
                    client.close()
                    raise ConsoleError(f"{where} refused the console: {msg.get('error', '?')}")
                backlog.append(msg)
            if client.closed:
                raise ConsoleError(f"{where} closed the connection (is it a kaxan run's instructor port?)")
            time.sleep(0.01)
        client.close()
        raise ConsoleError(f"{where}: no welcome within {timeout:g} s (is it a kaxan run's instructor port?)")

    @property
    def closed(self) -> bool:
        return self._client.closed

    def send(self, cmd: Command) -> int:
        """Send a command; returns its id (the reply comes through :meth:`poll`)."""
        msg_id = self._next_id
        self._next_id += 1
        self._client.send(cmd.message(msg_id))
        return msg_id

    def poll(self) -> list[dict]:
        msgs, self._backlog = self._backlog + self._client.poll(), []
        for msg in msgs:
            if msg["type"] in ("bye", "refused"):
                self.closed_reason = str(msg.get("reason") or msg.get("error") or "")
        return msgs

    def command(self, cmd: Command, timeout: float = REPLY_TIMEOUT) -> dict:
        """Send a command and wait for its reply (other messages are kept for :meth:`poll`)."""
        msg_id = self.send(cmd)
        t0 = time.monotonic()
        kept = []
        try:
            while time.monotonic() - t0 < timeout:
                for msg in self._client.poll():
                    if msg["type"] == "reply" and msg.get("id") == msg_id:
                        return msg
                    if msg["type"] in ("bye", "refused"):
                        raise ConsoleError(f"the run closed the connection: "
                                           f"{msg.get('reason') or msg.get('error') or ''}".rstrip(": "))
                    kept.append(msg)
                if self._client.closed:
                    raise ConsoleError("the run closed the connection before it answered")
                time.sleep(0.005)
        finally:
            self._backlog += kept
        raise ConsoleError(f"no reply within {timeout:g} s")

    def close(self) -> None:
        self._client.close()
