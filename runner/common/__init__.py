"""Building blocks shared by every part of the simulator: OS helpers (``osutil``), the one
reader of input files (``config``), the error types and exit statuses every command uses
(``errors``), finite-number CLI argument types (``cliargs``), locked and atomic output
files (``outputs``), the thesis' step-response metrics (``metrics``).

Imports nothing else of kaxan.
"""
