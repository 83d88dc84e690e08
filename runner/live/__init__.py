"""The trainee's simulator (``kaxan run``, ``kaxan plot``): the real-time loop that steps the
FMU (``app``), its pacing (``realtime``), pads and keyboard (``gamepad``, ``mappings/``), the
verb (``run``) and the figures of a run (``plot``).

May import ``common``, ``fmi`` and ``formats``; only ``cli`` and ``bench`` import it.
"""
