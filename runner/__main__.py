"""`python -m kaxan.runner ...`: the `kaxan` command."""
import sys

from .cli import main

sys.exit(main())
