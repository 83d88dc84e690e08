"""The errors every command reports the same way: one line naming the culprit, one exit status.

Usage::

    from kaxan.runner.common.errors import InputError, ModelError

    raise InputError(f"{path}: not a telemetry CSV (no 'time' column)")   # exit 2
    raise ModelError(f"model diverged at t = {t:g} s: p = {p:g} rad/s")  # exit 1

:func:`kaxan.runner.common.command.run_command` (which ``kaxan`` and ``python -m
kaxan.viewer`` run every command through) is the one place that turns a :class:`KaxanError`
(and an ``OSError``, see :func:`describe_os_error`) into ``kaxan VERB: message`` on stderr and
:attr:`KaxanError.exit_status`, and a Ctrl-C or SIGTERM into 130 or 143
(:func:`interrupt_status`); a module's own exception classes derive from these
(``class ScenarioError(InputError, ValueError)``), so callers that catch ValueError keep
working.  Every subclass pickles, whatever its ``__init__`` takes, so an error raised in a
worker process reaches the parent as itself (not as ``BrokenProcessPool``).

Exit statuses (:data:`EXIT_STATUS`): 0 done, 1 the model failed (an FMU call failed, the
state diverged), 2 bad input (a file, an option, a full disk, a second writer), 70 an
internal error (a bug: ``kaxan --debug`` shows the traceback), 130 Ctrl-C, 143 SIGTERM.
"""
from __future__ import annotations

import errno
import os

EXIT_OK = 0
EXIT_MODEL = 1
EXIT_INPUT = 2
EXIT_INTERNAL = 70      # sysexits.h EX_SOFTWARE
EXIT_INTERRUPTED = 130  # 128 + SIGINT, as a shell reports it
EXIT_TERMINATED = 143   # 128 + SIGTERM

EXIT_STATUS = {EXIT_OK: "done", EXIT_MODEL: "the model failed", EXIT_INPUT: "bad input",
               EXIT_INTERNAL: "internal error (a bug)", EXIT_INTERRUPTED: "interrupted (Ctrl-C)",
               EXIT_TERMINATED: "terminated (SIGTERM)"}


def _rebuild(cls, args, state):
    """Unpickle an error without calling its ``__init__`` (whose signature may differ)."""
    exc = cls.__new__(cls)
    exc.args = args
    exc.__dict__.update(state)
    return exc


def one_line(message: str) -> str:
    """A message of several lines (a file's problems, one per line) as one line: "; " between
    them, so that every error a command prints is one line however it was put together."""
    lines = [line.strip() for line in str(message).splitlines() if line.strip()]
    return "; ".join(lines).replace(":; ", ": ")


class KaxanError(Exception):
    """A failure a command reports as one message (one line: :func:`one_line`); ``exit_status``
    says which kind."""

    exit_status = EXIT_INPUT

    def __str__(self) -> str:
        return one_line(super().__str__())

    def __reduce__(self):
        return _rebuild, (type(self), self.args, dict(self.__dict__))


class InputError(KaxanError):
    """Bad input: a file, an option, an address, an output that cannot be written (exit 2)."""

    exit_status = EXIT_INPUT


class ModelError(KaxanError):
    """The model failed: an FMU call returned an error, or the state diverged (exit 1)."""

    exit_status = EXIT_MODEL


class SetupError(KaxanError):
    """This machine cannot do what was asked: no OpenGL context, no display for a window,
    a tool that is not installed (exit 1, like a failure that is not the input's fault)."""

    exit_status = EXIT_MODEL


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread so ``finally`` blocks run (exit 143).

    A KeyboardInterrupt, so the code that already cleans up after Ctrl-C does so here too."""


def interrupt_status(exc: BaseException) -> int:
    """The exit status of a command stopped by ``exc``: 143 for :class:`Terminated` (SIGTERM),
    130 for any other KeyboardInterrupt (Ctrl-C).  Code that catches KeyboardInterrupt to
    return a status returns this one, so a SIGTERM never reads as a Ctrl-C."""
    return EXIT_TERMINATED if isinstance(exc, Terminated) else EXIT_INTERRUPTED


def describe_os_error(exc: OSError, path=None) -> str:
    """``"PATH: No space left on device"``: the file and the reason, without ``[Errno 28]``."""
    name = path if path is not None else (exc.filename if exc.filename is not None else None)
    reason = exc.strerror or (os.strerror(exc.errno) if exc.errno else None) or str(exc)
    if exc.errno == errno.ENOSPC:
        reason += " (the disk is full)"
    if exc.filename2 is not None and path is None:
        return f"{name} -> {exc.filename2}: {reason}"
    return f"{name}: {reason}" if name is not None else reason
