"""3D viewer of the KAXAN simulator: the thesis' training-platform views driven by the runner's stream.

``kaxan view`` (module :mod:`kaxan.viewer.view`) opens a pygame/moderngl window;
``python -m kaxan.viewer`` does the same so the runner can spawn it.  Modules:
camera (NED world, the single NED -> GL conversion, orbit and front cameras),
objloader, textures, scene, hud, render (one frame), live (stream +
interpolation), replay (telemetry CSV), offscreen (headless PNGs), app (window
loop), bench (frames/s).

May import ``kaxan.runner.formats`` (stream, telemetry, scenario) and the kinematics of
``kaxan.runner.thesis.reference_model``; installed as ``kaxan.viewer``.
"""
import os as _os

_os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
