"""Package data, no code: the FMUs that `kaxan build` writes here from modelica/ and their
readmes, installed as ``kaxan.data.fmus`` (pyproject.toml).  The simulator finds them through
``kaxan.runner.common.paths`` (importlib.resources), in this checkout and in an installed wheel.

Imports nothing.
"""
