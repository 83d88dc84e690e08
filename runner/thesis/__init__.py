"""What the thesis says, kept independent of the Modelica model: its transcribed tables
(``data/``, read by ``tables``), an independent numpy implementation of eq. 2.18
(``reference_model``) and its mass-spring-damper tables 3.1-3.15 (``msd``, ``kaxan msd``).

May import ``common`` and ``fmi``.
"""
