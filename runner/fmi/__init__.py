"""Opening and stepping FMUs and systems at run time: ``archive`` (the one safe way to open an
FMU file: entries, model description and binary checked before anything unpacks or loads it),
``session`` (the one fmpy driver every command steps FMUs through, FMI 2.0 or 3.0, and the
KaxanROV interface), ``guard`` (plausible magnitudes of the outputs: a diverging run stops) and
``system`` (OSP-IS system files and the fixed-step co-simulation master, Jacobi or Gauss-Seidel),
``ssp`` (SSP 1.0 archives read into and written from the same systems), ``units`` (SI base units
of FMU unit strings, for SSP) and ``interface`` (what the shipped FMUs are: GUIDs, versions, the interface digest tied to
the package version; `kaxan --version --verbose`).

Building FMUs from Modelica is ``kaxan.runner.build``; checking them in other tools is
``kaxan.runner.crosscheck``; packing a system for other tools (``kaxan export``) is
``kaxan.runner.export``.

May import ``common``.
"""
