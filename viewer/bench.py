"""Viewer frame rate for ``kaxan bench``: a scripted orbit rendered offscreen.

Usage::

    from kaxan.viewer.bench import orbit_fps
    fps = orbit_fps(frames=240, size=(1280, 720))      # frames per second, float (<= 8 s of frames)

Every frame draws the full picture (scene, HUD text and bars, upload) and
waits for the GPU (``ctx.finish()``), so the number is what the window loop
could reach without vsync.  The script: the ROV circles at 8 m depth with a
5 m radius while the orbit camera turns once around it (camera_angle
45 deg -> 405 deg), the oil platform in view.
"""
from __future__ import annotations

import math
import time

from ..runner.formats.stream import FLAG_DEPTH_HOLD, FLAG_HEADING_HOLD, StateMessage


def scripted_state(k: int, n: int, dt: float = 1.0 / 60.0) -> StateMessage:
    """State k of an n-frame scripted orbit (also the viewer's --demo source)."""
    t = k * dt
    a = 2 * math.pi * k / max(n, 1)
    x, y = 5.0 * math.cos(a), 5.0 * math.sin(a)
    psi = a + math.pi / 2
    return StateMessage(
        seq=k, t=t, eta=(x, y, 8.0 + 0.5 * math.sin(3 * a), 0.03 * math.sin(5 * a), 0.02, psi),
        nu=(0.5, 0.0, 0.0, 0.0, 0.0, 2 * math.pi / (max(n, 1) * dt)),
        voltages=(2.5 + math.sin(a), 2.5 - math.sin(a), 1.5 * math.cos(2 * a), -0.8),
        depth_ref=8.0, heading_ref=psi, camera_angle=45.0 + 360.0 * k / max(n, 1),
        camera_height=-3.0, wall_time=t, flags=FLAG_DEPTH_HOLD | (FLAG_HEADING_HOLD if k % 120 < 60 else 0))


def orbit_fps(frames: int = 240, size=(1280, 720), mode: str = "orbit", warmup: int = 5,
              render_scale: float = 1.0, max_seconds: float = 8.0) -> float:
    """Frames per second of the scripted orbit rendered offscreen at `size` in view `mode`.

    Measures `frames` frames or for `max_seconds` s, whichever ends first (after `warmup`
    untimed frames), so the defaults finish in about 10 s even on a CPU rasterizer
    (llvmpipe).  Headless: EGL, else GLX (:func:`kaxan.viewer.offscreen.create_context`).
    """
    from .hud import HudInfo
    from .offscreen import Offscreen
    from .render import ViewSettings
    from .scene import SceneConfig

    if frames < 1:
        raise ValueError(f"frames must be >= 1, got {frames}")
    if not max_seconds > 0:
        raise ValueError(f"max_seconds must be > 0, got {max_seconds}")
    off = Offscreen(size, SceneConfig(seabed_depth=20.0, platform=True), render_scale=render_scale)
    settings = ViewSettings(mode=mode)
    try:
        for k in range(warmup):
            off.draw(scripted_state(k, frames), settings)
        off.ctx.finish()
        fps = None
        done = 0
        start = time.perf_counter()
        while done < frames:
            msg = scripted_state(done, frames)
            off.draw(msg, settings, HudInfo(state=msg, link="BENCH", link_ok=True, fps=fps))
            done += 1
            if done % 10 == 0:
                off.ctx.finish()
                elapsed = time.perf_counter() - start
                fps = done / elapsed
                if elapsed >= max_seconds:
                    break
        off.ctx.finish()
        return float(done / (time.perf_counter() - start))
    finally:
        off.release()


if __name__ == "__main__":
    import sys
    from .offscreen import context_description, create_context
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 240
    scale = float(sys.argv[2]) if len(sys.argv) > 2 else 1.0
    ctx = create_context()
    print(f"renderer: {context_description(ctx)}")
    ctx.release()
    for m in ("orbit", "front", "split"):
        print(f"{m}: {orbit_fps(n, mode=m, render_scale=scale):.1f} frames/s at 1280x720, render scale {scale:g}")
