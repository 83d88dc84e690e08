"""The FMUs and the tools around them: ``session`` (the one fmpy FMU2Slave driver every
command steps FMUs through, and the KaxanROV interface), ``build`` (``kaxan build``: rumoca,
post-processing, binary, zip) and ``validate`` (``kaxan validate``: fmpy and libcosim).

May import ``common``.
"""
