"""Package data, no code: the sweep specs (their ``fmu =`` paths are relative to them:
``../fmus/``) and their documentation, installed as ``kaxan.data.sweeps`` (pyproject.toml).
The simulator finds them through ``kaxan.runner.common.paths`` (importlib.resources), in this
checkout and in an installed wheel.  Results go to the current folder (``sweep-results/``).

Imports nothing.
"""
