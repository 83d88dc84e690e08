"""Operator controls shared by the application window (the viewer) and the runner: the one
key map (``keymap``: keys, pad controls, help text), pad mappings (``mappings/*.toml``), the
pygame pad/keyboard reader and scripted pads (``gamepad``).

May import ``kaxan.runner.common``.
"""
