"""The FMUs and the tools around them: ``archive`` (the one safe way to open an FMU file:
entries, model description and binary checked before anything unpacks or loads it),
``session`` (the one fmpy driver every command steps FMUs through, FMI 2.0 or 3.0, and the
KaxanROV interface), ``guard`` (plausible magnitudes of the outputs: a diverging run stops),
``build`` (``kaxan build``: rumoca, normalisation, ``patches`` of the generated C with their
anchors, ``binaries`` for linux64 and win64, zip), ``chost`` (the plain-C host, csrc/host),
``validate`` (``kaxan validate``: fmpy, libcosim, the C host, fmuCheck, fmusim), ``system``
(OSP-IS system files and the fixed-step co-simulation master, Jacobi or Gauss-Seidel),
``validate_system`` (``kaxan validate --system``: libcosim vs that master) and
``system_bench`` (the coupled system's ``kaxan bench`` figures).

May import ``common``.
"""
