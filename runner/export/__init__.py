"""Systems that travel: ``kaxan export SYSTEM --ssp OUT.ssp`` (an SSP 1.0 archive, written by
``kaxan.runner.fmi.ssp``) and ``kaxan export SYSTEM --fmu OUT.fmu`` (the whole system as one
co-simulation FMU: ``container``, fmu-manipulation-toolbox's FMU container).

May import ``common`` and ``fmi``.
"""
