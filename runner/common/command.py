"""How every command ends: one error line, one exit status, on every path (Ctrl-C and SIGTERM too).

Usage::

    from kaxan.runner.common.command import run_command

    status = run_command("kaxan view", lambda: main(args))     # sys.exit(status)

``kaxan VERB`` (:func:`kaxan.runner.cli.main`) and the window ``python -m kaxan.viewer``
run their body through :func:`run_command`, so every command behaves the same:

* while the body runs, SIGINT raises ``KeyboardInterrupt`` and SIGTERM raises
  :class:`~kaxan.runner.common.errors.Terminated` (a KeyboardInterrupt) in the main thread,
  so ``with`` and ``finally`` blocks -- temporary folders, telemetry files, child processes,
  sweep pools -- clean up on a signal exactly as on an error;
* a :class:`~kaxan.runner.common.errors.KaxanError` becomes ``PREFIX: message`` on stderr
  and its exit status (2 bad input, 1 the model failed); an ``OSError`` names the file (2);
  ``MemoryError`` is 2; any other exception is an internal error (70, the traceback with
  ``debug``); Ctrl-C is 130 and SIGTERM 143 (``interrupted`` / ``terminated`` on stderr);
* a signal that the body swallowed (a library that catches KeyboardInterrupt, a ctypes
  callback that drops it, a command that returned 0 after cleaning up) still makes the
  exit status 130 or 143: the handler records every signal it sees;
* stdout is flushed before the status is returned, so a full disk or a closed pipe behind
  it is this command's error, not an "Exception ignored" at interpreter exit; a name that
  is not UTF-8 is printed escaped there, as on stderr.

A SIGINT or SIGTERM that the parent ignores (a job started in the background) stays ignored.
"""
from __future__ import annotations

import os
import signal
import sys
from typing import Callable

from . import errors

_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class _Signals:
    """SIGINT / SIGTERM as exceptions in the main thread while installed; remembers the last."""

    def __init__(self):
        self.received: int | None = None
        self._previous: dict = {}

    def _handler(self, signum, frame):
        self.received = signum
        if signum == signal.SIGTERM:
            raise errors.Terminated()
        raise KeyboardInterrupt()

    def install(self) -> None:
        for signum in _SIGNALS:
            try:
                current = signal.getsignal(signum)
                if current is signal.SIG_IGN:
                    continue
                self._previous[signum] = signal.signal(signum, self._handler)
            except ValueError:      # not the main thread (a test calling main in a thread)
                return

    def restore(self) -> None:
        for signum, handler in self._previous.items():
            try:
                signal.signal(signum, handler if handler is not None else signal.SIG_DFL)
            except ValueError:
                pass
        self._previous.clear()


def run_command(prefix: str, body: Callable[[], int | None], debug: bool = False) -> int:
    """Run ``body`` (returns an exit status, None = 0) and return the command's exit status,
    reporting any error as one line ``PREFIX: message`` (see the module docstring)."""
    signals = _Signals()
    status = errors.EXIT_INTERNAL
    _printable_stdout()
    try:
        signals.install()
        status = int(body() or 0)
        terminated = signals.received == signal.SIGTERM
        if signals.received is not None and status != (errors.EXIT_TERMINATED if terminated
                                                       else errors.EXIT_INTERRUPTED):
            # the body (or a library under it) swallowed the signal: the status still says so
            raise errors.Terminated() if terminated else KeyboardInterrupt()
    except SystemExit as exc:             # argparse: --help (0) or a bad option (2, message printed)
        status = exc.code if isinstance(exc.code, int) else errors.EXIT_INPUT
    except KeyboardInterrupt as exc:      # Ctrl-C (130) or SIGTERM (143)
        print("terminated" if isinstance(exc, errors.Terminated) else "interrupted", file=sys.stderr)
        status = errors.interrupt_status(exc)
    except BrokenPipeError:               # `kaxan ... | head`: the reader left; not an error of ours
        _silence_stdout()
        status = errors.EXIT_OK
    except BaseException as exc:  # noqa: BLE001 - the one place errors become one line
        status = report_error(prefix, exc, debug)
    finally:
        signals.restore()
    return _flush_stdout(prefix, status)


def report_error(prefix: str, exc: BaseException, debug: bool = False) -> int:
    """Print ``exc`` as ``PREFIX: message`` (plus the traceback with ``debug``); its status."""
    if debug:
        import traceback

        traceback.print_exception(exc)
    if isinstance(exc, errors.KaxanError):
        status = exc.exit_status
        message = str(exc)
    elif isinstance(exc, OSError):
        status = errors.EXIT_INPUT
        message = errors.describe_os_error(exc, "standard output" if exc.filename is None
                                           and _stdout_broken() else None)
    elif isinstance(exc, MemoryError):
        status = errors.EXIT_INPUT
        message = "out of memory (an input asks for too much: a grid, a duration, a file?)"
    elif isinstance(exc, Exception):
        status = errors.EXIT_INTERNAL
        message = (f"internal error: {type(exc).__name__}: {exc}"
                   + ("" if debug else " (a bug; `kaxan --debug ...` shows where)"))
    else:
        raise exc
    print(f"{prefix}: {errors.one_line(message)}", file=sys.stderr)
    return status


def _printable_stdout() -> None:
    """A file name that is not UTF-8 (its bytes kept as surrogates) is printed escaped, as
    stderr does it, not an internal error of the line that names it (strict in a UTF-8 locale)."""
    stream = sys.stdout
    if getattr(stream, "errors", None) == "strict" and hasattr(stream, "reconfigure"):
        try:
            stream.reconfigure(errors="backslashreplace")
        except (OSError, ValueError):
            pass


def _stdout_broken() -> bool:
    """True when writing to stdout fails (so an OSError without a file name was about it)."""
    try:
        sys.stdout.flush()
        return False
    except (OSError, ValueError):
        _silence_stdout()
        return True


def _silence_stdout() -> None:
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError):
        pass


def _flush_stdout(prefix: str, status: int) -> int:
    """Flush stdout now: a full disk or closed pipe behind it is an error of this command,
    not an 'Exception ignored' at interpreter exit."""
    try:
        sys.stdout.flush()
    except BrokenPipeError:
        _silence_stdout()
    except OSError as exc:
        _silence_stdout()
        print(f"{prefix}: standard output: {errors.describe_os_error(exc, '<stdout>')}", file=sys.stderr)
        return status or errors.EXIT_INPUT
    return status
