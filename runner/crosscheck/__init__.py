"""``kaxan validate``: FMUs and systems checked in other FMI tools. ``validate`` (fmpy's schema
and rules, fmpy, OSP libcosim, the plain-C host, the FMU Compliance Checker and fmusim, every
output compared with fmpy's), ``validate_system`` (a system file in libcosim, an SSP archive also
in Ecos and FMPy's SSP master, ``ssp_tools``, against our own master) and ``chost`` (the plain-C host and timing harness of ``csrc/host``, also under wine).

May import ``common``, ``fmi`` and ``build`` (its compiler helpers, for the C host).
"""
