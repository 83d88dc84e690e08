"""`python -m viewer [options]`: the same as `kaxan view` (for the runner to spawn)."""
import sys

from viewer.view import build_parser, main

sys.exit(main(build_parser().parse_args()))
