"""Training on top of the simulator: what happens around the vehicle (altitude, contacts:
``environment``), the objectives of an exercise and its events (``objectives``, ``exercise``),
the score built from the thesis metrics (``scoring``), the report card and `kaxan report`
(``report``), the list of shipped exercises for the picker (``catalog``), and the pilot's
instruments made from the true state (``sensors``).

The same code judges a live run (the runner feeds it each step) and a recording
(`kaxan report RUN.csv` feeds it the telemetry rows), so a recording always gets the same
score.  May import ``kaxan.runner.common`` and ``kaxan.runner.formats``.
"""
