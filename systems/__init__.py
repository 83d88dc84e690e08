"""Package data, no code: the OSP-IS system files (their ``source=`` paths are relative to
them: ``../fmus/``), installed as ``kaxan.data.systems`` (pyproject.toml).  The simulator finds
them through ``kaxan.runner.common.paths`` (importlib.resources), in this checkout and in an
installed wheel.

Imports nothing.
"""
