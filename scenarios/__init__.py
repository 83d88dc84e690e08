"""Package data, no code: the scenarios, the exercises (``exercises/``) and the scripted pads
(``pad-scripts/``), installed as ``kaxan.data.scenarios`` (pyproject.toml).  The simulator finds
them through ``kaxan.runner.common.paths`` (importlib.resources), in this checkout and in an
installed wheel.

Imports nothing.
"""
