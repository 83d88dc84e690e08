"""The FMUs and the tools around them: ``archive`` (the one safe way to open an FMU file:
entries, model description and binary checked before anything unpacks or loads it),
``session`` (the one fmpy FMU2Slave driver every command steps FMUs through, and the
KaxanROV interface), ``guard`` (plausible magnitudes of the outputs: a diverging run stops),
``build`` (``kaxan build``: rumoca,
post-processing, binary, zip) and ``validate`` (``kaxan validate``: fmpy and libcosim).

May import ``common``.
"""
