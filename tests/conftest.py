"""Shared fixtures: repository paths, committed FMUs, the rumoca CLI when present."""
from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
from pathlib import Path

import pytest

pytest_plugins = ["skip_policy"]      # CI's skip allow-list (tests/skip_policy.py)

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
os.environ.setdefault("MPLBACKEND", "Agg")
# the runs of the tests leave their instructor-port files here, not in the user's runtime dir
if "KAXAN_RUNTIME_DIR" not in os.environ:
    import atexit
    import shutil
    import tempfile

    os.environ["KAXAN_RUNTIME_DIR"] = tempfile.mkdtemp(prefix="kaxan-test-runtime-")
    atexit.register(shutil.rmtree, os.environ["KAXAN_RUNTIME_DIR"], True)

# ... and the records and upload queues of `kaxan run --trainee` go here, not to the user's data folder
if "KAXAN_DATA_DIR" not in os.environ:
    import atexit
    import shutil
    import tempfile

    os.environ["KAXAN_DATA_DIR"] = tempfile.mkdtemp(prefix="kaxan-test-data-")
    atexit.register(shutil.rmtree, os.environ["KAXAN_DATA_DIR"], True)

REPO = Path(__file__).resolve().parent.parent
FMUS = REPO / "fmus"


# ------------------------------------------------------------------------------------------------
# What a test needs from the machine.  A skip says what is missing, in words the allow-list of
# CI (tests/skips-allowed.txt, KAXAN_STRICT_SKIPS=1) can tell apart: "missing tool: ...", "no
# OpenGL ...", "not built: ...".  Only the machine's part skips: once the tool, display or GL is
# there, a failure of our program is a failure of the test.
# ------------------------------------------------------------------------------------------------
def require_tool(name: str, package: str) -> str:
    """The path of the program ``name``, or skip naming it and its Debian package."""
    path = shutil.which(name)
    if path is None:
        pytest.skip(f"missing tool: {name} (Debian package {package})")
    return path


def free_port(kind: int = socket.SOCK_DGRAM) -> int:
    """A loopback port free right now (UDP by default), for a test's own listener."""
    with socket.socket(socket.AF_INET, kind) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


_GL_CONTEXT: list = []


def require_gl_context() -> None:
    """Skip unless a standalone OpenGL 3.3 context (EGL, else GLX) can be made here (probed once)."""
    if not _GL_CONTEXT:
        from kaxan.viewer.offscreen import NoContextError, create_context
        try:
            create_context().release()
            _GL_CONTEXT.append("")
        except NoContextError as exc:
            _GL_CONTEXT.append(str(exc))
    if _GL_CONTEXT[0]:
        pytest.skip(f"no OpenGL 3.3 context here: {_GL_CONTEXT[0]}")


@pytest.fixture(scope="module")
def ctx():
    """A headless OpenGL context (EGL/Mesa) for rendering tests; skips without one."""
    from kaxan.viewer.offscreen import create_context

    require_gl_context()
    c = create_context()
    yield c
    c.release()


# an OpenGL 3.3 core window, made the way the viewer makes one but without any of its code: what
# tells "this display has no GL" from "our window failed to open"
GL_WINDOW_PROBE = """
import pygame, moderngl
pygame.display.init()
for attribute, value in ((pygame.GL_CONTEXT_MAJOR_VERSION, 3), (pygame.GL_CONTEXT_MINOR_VERSION, 3),
                         (pygame.GL_CONTEXT_PROFILE_MASK, pygame.GL_CONTEXT_PROFILE_CORE)):
    pygame.display.gl_set_attribute(attribute, value)
pygame.display.set_mode((64, 64), pygame.OPENGL | pygame.DOUBLEBUF)
print(moderngl.create_context(require=330).info["GL_RENDERER"])
"""
_GL_WINDOW: list = []


@pytest.fixture
def xvfb():
    """The environment of a private Xvfb (1024x768) on which an OpenGL 3.3 window opens, probed
    independently of the viewer; skips, saying which, when the machine has no Xvfb or no GL."""
    require_tool("Xvfb", "xvfb")
    r, w = os.pipe()
    server = subprocess.Popen(["Xvfb", "-displayfd", str(w), "-screen", "0", "1024x768x24", "-nolisten", "tcp"],
                              pass_fds=(w,), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    os.close(w)
    try:
        with os.fdopen(r) as f:
            number = f.readline().strip()
        if not number:
            server.kill()
            pytest.fail(f"Xvfb did not start: {server.communicate(timeout=10)[1][-500:]!r}")
        env = dict(os.environ, DISPLAY=f":{number}")
        env.pop("SDL_VIDEODRIVER", None)          # the dummy driver (above) has no OpenGL
        if not _GL_WINDOW:
            probe = subprocess.run([sys.executable, "-c", GL_WINDOW_PROBE], env=env, capture_output=True,
                                   text=True, timeout=120)
            _GL_WINDOW.append("" if probe.returncode == 0 else (probe.stderr.strip().splitlines() or ["?"])[-1])
        if _GL_WINDOW[0]:
            pytest.skip(f"no OpenGL 3.3 window on Xvfb here: {_GL_WINDOW[0]}")
        yield env
    finally:
        server.terminate()
        server.wait(timeout=10)
@pytest.fixture(scope="session")
def repo() -> Path:
    return REPO


@pytest.fixture(scope="session")
def rumoca():
    """Path of the rumoca CLI, or skip the test when it is not on this machine."""
    from kaxan.runner.build.command import BuildError, find_rumoca

    try:
        return find_rumoca()
    except BuildError as exc:
        pytest.skip(str(exc))


def default_sigint() -> None:
    """preexec_fn for child processes that must react to Ctrl-C: a job started in the
    background (e.g. CI under a non-interactive shell) inherits SIGINT ignored, and Python
    then installs no KeyboardInterrupt handler."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
