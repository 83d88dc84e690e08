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


def window_fps(mode: str, size=(1280, 720), seconds: float = 6.0, warmup: int = 5) -> float:
    """Frames per second of the scripted orbit drawn as the window draws it on this machine: the
    window's render scale (0.5 for the 3D view on a software rasterizer above 640x360; the sonar
    fan at full size), its HUD redrawn at 20 Hz and blended every frame, the sonar pinging at its
    rate against the clock; every frame waits for the GPU (``ctx.finish``)."""
    from .app import HUD_INTERVAL, SOFTWARE_RENDER_SCALE, is_software
    from .hud import HudInfo
    from .offscreen import Offscreen, create_context
    from .render import ViewSettings
    from .scene import SceneConfig

    ctx = create_context()
    scale = SOFTWARE_RENDER_SCALE if is_software(ctx) and size[0] * size[1] > 640 * 360 else 1.0
    off = Offscreen(size, SceneConfig(seabed_depth=20.0, platform=True), ctx=ctx, render_scale=scale)
    off.frame.hud.min_interval = HUD_INTERVAL
    settings = ViewSettings(mode=mode)
    n = 1000
    try:
        for k in range(warmup):
            off.frame.render(off.fbo, scripted_state(k, n), settings, now=time.perf_counter())
        off.ctx.finish()
        done, fps = 0, None
        start = time.perf_counter()
        while True:
            msg = scripted_state(done % n, n)
            now = time.perf_counter()
            off.frame.render(off.fbo, msg, settings, HudInfo(state=msg, link="BENCH", link_ok=True, fps=fps), now=now)
            off.ctx.finish()
            done += 1
            elapsed = time.perf_counter() - start
            fps = done / elapsed
            if elapsed >= seconds:
                break
        return float(fps)
    finally:
        off.release()


def sonar_fps(seconds: float = 6.0) -> dict:
    """`kaxan bench --only sonar_fps`: the sonar view beside the orbit view, the window's way
    (:func:`window_fps`) at 1280x720, interleaved in the same run, and a ping's own cost."""
    from .offscreen import Offscreen, context_description, create_context
    from .render import ViewSettings
    from .scene import SceneConfig

    rounds = {"orbit": [], "sonar": []}
    for _ in range(2):
        for mode in rounds:
            rounds[mode].append(window_fps(mode, seconds=seconds / 2))
    ctx = create_context()
    renderer = context_description(ctx)
    off = Offscreen((1280, 720), SceneConfig(seabed_depth=20.0, platform=True), ctx=ctx)
    try:
        off.frame.render(off.fbo, scripted_state(0, 100), ViewSettings(mode="sonar"), hud=False)
        sonar = off.frame.sonar
        off.ctx.finish()
        t0, pings = time.perf_counter(), 0
        while time.perf_counter() - t0 < 2.0:
            sonar.ping(scripted_state(pings % 100, 100).eta)
            off.ctx.finish()
            pings += 1
        ping_ms = (time.perf_counter() - t0) / pings * 1e3
        rate = sonar.config.rate
    finally:
        off.release()
    orbit, son = max(rounds["orbit"]), max(rounds["sonar"])
    return {
        "sonar_fps": (son, f"frames/s at 1280x720 ({renderer}; HUD at 20 Hz, {rate:g} pings/s)"),
        "sonar_orbit_fps": (orbit, "frames/s, the orbit view drawn the same way, same run"),
        "sonar_x_orbit": (son / orbit, "x"),
        "sonar_ping_ms": (ping_ms, "ms per ping (insonify, beamform, speckle)"),
    }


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
