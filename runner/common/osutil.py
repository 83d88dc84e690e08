"""Small OS helpers shared by the runner, the build and the viewer.

* :func:`redirected_output` -- send the process' C-level stdout/stderr (file
  descriptors 1 and 2, e.g. a native library's log) to a file for a while;
* :func:`display_available` -- can SDL probably open a window here?
* :func:`private_tempdir` -- a temporary folder named after this process, after removing
  those left by killed processes (SIGKILL, a crash: no cleanup ran);
* :func:`temporary_folder` -- the one way a command makes a temporary folder: a
  :func:`private_tempdir` that a ``with`` block removes on every way out (an error,
  Ctrl-C, SIGTERM: :mod:`kaxan.runner.common.command` raises those as exceptions), and
  that the next command removes if the process was killed;
* :func:`cache_dir` -- the folder for what is worth keeping between commands (a compiled
  host, the wine prefix of the win64 checks), outside the temporary folder;
* :func:`read_toml` -- a TOML file as a dict, errors naming the file
  (:func:`kaxan.runner.common.config.read_toml`, the one config reader).
"""
from __future__ import annotations

import contextlib
import os
import sys
from pathlib import Path

from .config import read_toml  # noqa: F401  (re-exported: the readers import it from here)


@contextlib.contextmanager
def redirected_output(file):
    """Send this process' C-level stdout/stderr (fds 1 and 2) to ``file`` (has fileno())."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    try:
        os.dup2(file.fileno(), 1)
        os.dup2(file.fileno(), 2)
        yield
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        os.close(saved[0])
        os.close(saved[1])


def display_available() -> bool:
    """True if SDL can probably open a window: not the dummy/offscreen video driver, and
    on X11/Wayland systems (posix other than macOS) a $DISPLAY or $WAYLAND_DISPLAY."""
    if os.environ.get("SDL_VIDEODRIVER") in ("dummy", "offscreen"):
        return False
    if os.name != "posix" or sys.platform == "darwin":
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def private_tempdir(prefix: str) -> str:
    """``tempfile.mkdtemp`` named ``<prefix><pid>-XXXX``; first removes the folders of that
    prefix whose process no longer exists, so a killed run leaves nothing behind for long."""
    import shutil
    import tempfile

    base = tempfile.gettempdir()
    try:
        entries = list(os.scandir(base))
    except OSError:
        entries = []
    for entry in entries:
        rest = entry.name[len(prefix):] if entry.name.startswith(prefix) else ""
        pid = rest.split("-", 1)[0]
        if not pid.isdigit() or int(pid) == os.getpid():
            continue
        try:
            os.kill(int(pid), 0)
            continue                      # still running (or not ours to signal): leave it
        except ProcessLookupError:
            pass
        except (PermissionError, OverflowError):
            continue
        try:
            if entry.is_dir(follow_symlinks=False) and entry.stat(follow_symlinks=False).st_uid == os.getuid():
                shutil.rmtree(entry.path, ignore_errors=True)
        except OSError:
            pass
    return tempfile.mkdtemp(prefix=f"{prefix}{os.getpid()}-")


@contextlib.contextmanager
def temporary_folder(prefix: str = "kaxan-"):
    """``with temporary_folder("kaxan-probe-") as tmp:`` -- a :func:`private_tempdir`
    (``str``), removed with everything in it when the block ends, however it ends."""
    import shutil

    folder = private_tempdir(prefix)
    try:
        yield folder
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def cache_dir(name: str) -> Path:
    """``$KAXAN_CACHE_DIR/<name>`` (else ``$XDG_CACHE_HOME/kaxan``, else ``~/.cache/kaxan``),
    created: kept between commands, never in the temporary folder."""
    root = os.environ.get("KAXAN_CACHE_DIR")
    if not root:
        xdg = os.environ.get("XDG_CACHE_HOME")
        root = os.path.join(xdg, "kaxan") if xdg else os.path.join(os.path.expanduser("~"), ".cache", "kaxan")
    folder = Path(root) / name
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def start_child(process) -> None:
    """``process.start()`` (multiprocessing) with SIGINT blocked while it starts, as CPython's
    own resource tracker is started: the child inherits the mask, so the terminal's Ctrl-C, which
    reaches the whole process group, does not interrupt a child Python still importing ``site``
    ('Fatal Python error' and a traceback on the user's terminal); this process gets the signal
    as soon as the child is started, and ends the child itself (the callers kill it in a
    ``finally``)."""
    import signal

    previous = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        process.start()
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)



def result_of_child(process, results, timeout: float):
    """Start the multiprocessing ``process`` (:func:`start_child`) and wait for the one result it
    puts on the queue ``results``: (the result or None, whether it was still running after
    ``timeout`` s). The queue is read before the child is joined (its feeder cannot finish a
    large result into a full pipe); a child still running at the end, or when this process is
    interrupted (the child does not get SIGINT), is killed."""
    import queue as queues
    import time

    deadline = time.monotonic() + timeout
    result = None
    try:
        start_child(process)
        while result is None and time.monotonic() < deadline:
            try:
                result = results.get(timeout=0.5)
            except queues.Empty:
                if not process.is_alive():
                    break
        process.join(timeout=10)
        timed_out = process.is_alive()
    finally:
        if process.is_alive():
            process.kill()
            process.join()
    return result, timed_out