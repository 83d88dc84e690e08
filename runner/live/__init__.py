"""The trainee's simulator (``kaxan run``, ``kaxan plot``): the real-time loop that steps the
FMU and judges the exercise each step (``app``), its pacing (``realtime``), the application
window's input over the control channel (``remote``), the instructor port (``instructor``) and
what its commands do to the run (``injects``), the verb with the exercise picker, restarts and
the report card (``run``) and the figures of a run (``plot``).

May import ``common``, ``fmi``, ``formats``, ``controls`` and ``training``; only ``cli`` and
``bench`` import it.
"""
