"""Building blocks shared by every part of the simulator: OS helpers and the TOML reader
(``osutil``), the thesis' step-response metrics (``metrics``).

Imports nothing else of kaxan.
"""
