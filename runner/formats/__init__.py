"""What the parts of the simulator exchange, with their readers and writers: scenario files
(``scenario``), the telemetry CSV (``telemetry``) and the runner -> viewer UDP stream (``stream``).

May import ``common`` and ``fmi``; used by ``live``, ``sweep`` and the viewer.
"""
