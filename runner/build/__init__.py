"""``kaxan build``: FMUs from the Modelica library. ``command`` (rumoca, normalisation to
byte-identical builds, the zip), ``patches`` (edits of rumoca's generated C, each checked at its
anchor; their C fragments in ``csrc/``, notes for upstreaming in ``PATCHES.md``) and
``binaries`` (linux64 and win64 binaries compiled from the FMU's own sources, exports checked).

A tool of the developer's, not of the simulator's run time: nothing in ``fmi``, ``live`` or
``sweep`` needs it.

May import ``common``.
"""
