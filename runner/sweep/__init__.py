"""Batch runs of an FMU (``kaxan sweep``, ``kaxan table44``): TOML specs (``spec``), their
expansion and execution (``engine``) on a process pool or Dask (``backends``) by FMU workers
(``worker``), results written as runs finish (``store``), tables beside the thesis (``report``),
figures (``plot``), throughput (``bench``); ``command`` is the verb, ``table44`` thesis Table 4.4.

May import ``common``, ``fmi``, ``thesis`` and ``formats``.
"""
