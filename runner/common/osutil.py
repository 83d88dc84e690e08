"""Small OS helpers shared by the runner, the build and the viewer.

* :func:`redirected_output` -- send the process' C-level stdout/stderr (file
  descriptors 1 and 2, e.g. a native library's log) to a file for a while;
* :func:`display_available` -- can SDL probably open a window here?
* :func:`read_toml` -- a TOML file as a dict, errors naming the file
  (:func:`kaxan.runner.common.config.read_toml`, the one config reader).
"""
from __future__ import annotations

import contextlib
import os
import sys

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
