"""Building blocks shared by every part of the simulator: OS helpers and the TOML reader
(``osutil``), repository paths (``paths``), the thesis' step-response metrics and the path
deviation (``metrics``), wrapped angles (``angles``).

Imports nothing else of kaxan.
"""
