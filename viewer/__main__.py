"""`python -m kaxan.viewer [options]`: the same as `kaxan view` (for the runner to spawn).

Ctrl-C at any point (also while the heavy modules import) exits with status 130, no traceback.
"""
import sys

from . import INTERRUPTED

try:
    from .view import build_parser, main
    status = main(build_parser().parse_args())
except KeyboardInterrupt:
    status = INTERRUPTED
sys.exit(status)
