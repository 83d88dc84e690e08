"""Shared fixtures: repository paths, committed FMUs, the rumoca CLI when present."""
from __future__ import annotations

import os
import signal
from pathlib import Path

import pytest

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


@pytest.fixture(scope="module")
def ctx():
    """A headless OpenGL context (EGL/Mesa) for rendering tests; skips without one."""
    from kaxan.viewer.offscreen import NoContextError, create_context
    try:
        c = create_context()
    except NoContextError as exc:
        pytest.skip(f"no OpenGL context: {exc}")
    yield c
    c.release()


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
