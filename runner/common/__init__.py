"""Building blocks shared by every part of the simulator: OS helpers (``osutil``), the one
reader of input files (``config``), the error types and exit statuses every command uses
(``errors``), CLI argument types: finite numbers, input files (``cliargs``), locked and atomic
output files (``outputs``), where the shipped data and the checkout are (``paths``), the
thesis' step-response metrics and the path deviation (``metrics``), wrapped angles (``angles``).

Imports nothing else of kaxan.
"""
