"""`python -m kaxan.viewer [options]`: the same as `kaxan view` (for the runner to spawn).

Run through the commands' one ending (:func:`kaxan.runner.common.command.run_command`): an
error is one line ``kaxan view: ...``, Ctrl-C exits 130 and SIGTERM 143, also while the heavy
modules import (no traceback).
"""
import signal
import sys

from ..runner.common.errors import Terminated, interrupt_status


def _terminated(signum, frame):
    raise Terminated()


if signal.getsignal(signal.SIGTERM) is signal.SIG_DFL:      # until run_command takes over
    signal.signal(signal.SIGTERM, _terminated)
try:
    from ..runner.common.command import run_command
    from .view import build_parser, main
    status = run_command("kaxan view", lambda: main(build_parser().parse_args()))
except KeyboardInterrupt as exc:
    status = interrupt_status(exc)
sys.exit(status)
