"""The viewer window: pygame + moderngl, rendering at the display rate.

Usage::

    source = LiveSource.listen("127.0.0.1", 47800)      # or ReplaySource(...), DemoSource()
    App(source, size=(1280, 720)).run()

The loop follows the split of pygame's examples: ``_process_events()``
(keys, mouse, window), ``_update()`` (drain the stream, interpolate the state
for this frame's time, local camera controls), ``_draw()`` (views + HUD),
then ``pygame.display.flip()`` (vsync where the driver offers it).  Frames
are not tied to the stream: the state is interpolated for every frame.

Keys: V or Tab next view (orbit / front / split), 1 2 3 choose it;
arrows orbit angle and height (90 deg/s, 3 m/s as App. C.2's joystick),
mouse drag the same, wheel zoom, R reset the camera (the runner's
camera-reset flag does too), H hide the HUD, Esc/Q quit; replay: Space
pause, + / - speed, , / . seek -5 / +5 s, Home restart.  Ctrl-C closes
like Esc and :meth:`App.run` returns 130 (:data:`INTERRUPTED`).
"""
from __future__ import annotations

import math
import time

from ..runner.formats.stream import StateMessage

from . import INTERRUPTED
from .hud import HudInfo
from .render import MODES, ViewSettings
from .scene import SceneConfig

HELP = "V view  arrows/drag camera  wheel zoom  R reset  H hud  Esc quit"
REPLAY_HELP = "Space pause  +/- speed  ,/. seek  " + HELP


class DemoSource:
    """A scripted run (the bench's orbit, looped) for trying the viewer without the runner."""

    def __init__(self, period_frames: int = 1800, rate: float = 50.0):
        self.n = period_frames
        self.rate = rate
        self.start: float | None = None
        self.rejected = 0
        self.camera_resets = 0

    def update(self, now: float) -> int:
        if self.start is None:
            self.start = now
        return 0

    def state(self, now: float) -> StateMessage:
        from .bench import scripted_state
        k = (now - (self.start or now)) * 60.0
        a = scripted_state(int(k) % self.n, self.n)
        b = scripted_state((int(k) + 1) % self.n, self.n)
        from .live import interpolate
        msg = interpolate(a, b, k - int(k))
        msg.camera_angle, msg.t = 45.0, now - (self.start or now)
        return msg

    def link_ok(self, now: float) -> bool:
        return True

    def real_time_factor(self) -> float:
        return 1.0

    def label(self) -> str:
        return "DEMO"


class App:
    """Window, loop and controls around a state source."""

    def __init__(self, source, size=(1280, 720), config: SceneConfig | None = None,
                 settings: ViewSettings | None = None, fullscreen: bool = False, vsync: bool = True,
                 fps_cap: float = 0.0, title: str = "KAXAN ROV viewer", render_scale: float | None = None):
        self.source = source
        self.size = (int(size[0]), int(size[1]))
        self.config = config or SceneConfig()
        self.settings = settings or ViewSettings()
        self.fullscreen = fullscreen
        self.vsync = vsync
        self.fps_cap = fps_cap
        self.title = title
        self.render_scale = render_scale     # None: auto (0.5 on a software rasterizer, else 1)
        self.running = False
        self.renderer = "?"
        self.show_hud = True
        self.frames = 0
        self.fps: float | None = None
        self.measured_fps = 0.0
        self._dt_avg: float | None = None
        self._resets_seen = getattr(source, "camera_resets", 0)
        self._drag: tuple[int, int] | None = None

    # -- setup ---------------------------------------------------------------------------
    def _open_window(self):
        from .offscreen import signals_to_main_thread
        with signals_to_main_thread():
            self._create_window_and_context()

    def _create_window_and_context(self):
        import moderngl
        import pygame

        pygame.display.init()
        pygame.font.init()
        pygame.display.gl_set_attribute(pygame.GL_CONTEXT_MAJOR_VERSION, 3)
        pygame.display.gl_set_attribute(pygame.GL_CONTEXT_MINOR_VERSION, 3)
        pygame.display.gl_set_attribute(pygame.GL_CONTEXT_PROFILE_MASK, pygame.GL_CONTEXT_PROFILE_CORE)
        pygame.display.gl_set_attribute(pygame.GL_CONTEXT_FORWARD_COMPATIBLE_FLAG, 1)
        flags = pygame.OPENGL | pygame.DOUBLEBUF | pygame.RESIZABLE
        if self.fullscreen:
            flags |= pygame.FULLSCREEN
        import warnings
        try:
            with warnings.catch_warnings():  # "regular vsync not available": not an error
                warnings.simplefilter("ignore")
                pygame.display.set_mode(self.size, flags, vsync=1 if self.vsync else 0)
        except pygame.error:  # no vsync on this driver
            pygame.display.set_mode(self.size, flags)
        pygame.display.set_caption(self.title)
        self.size = pygame.display.get_window_size()
        self.ctx = moderngl.create_context(require=330)
        self.renderer = str(self.ctx.info.get("GL_RENDERER", "?"))
        from .render import FrameRenderer
        if self.render_scale is None:
            big = self.size[0] * self.size[1] > 640 * 360
            self.render_scale = SOFTWARE_RENDER_SCALE if big and is_software(self.ctx) else 1.0
        self.frame = FrameRenderer(self.ctx, self.size, self.config, self.render_scale)
        self._pg = pygame

    # -- loop ------------------------------------------------------------------------------
    def run(self, duration: float | None = None, frames: int | None = None, save_on_exit=None) -> int:
        """Run until closed (or `duration` s / `frames` frames); returns an exit status.

        0 when closed (window, Esc/Q, SIGTERM via SDL's quit event, duration/frames),
        :data:`INTERRUPTED` (130) on Ctrl-C (KeyboardInterrupt); either way the window,
        the GL context and the source are closed.  `save_on_exit`: PNG path for the last
        frame shown.
        """
        status = 0
        t_start = t_first = time.monotonic()
        frames_first = 0
        try:
            self._open_window()
            pg = self._pg
            self.running = True
            t_start = last = t_first = time.monotonic()
            clock = pg.time.Clock()
            while self.running:
                now = time.monotonic()
                dt, last = now - last, now
                self._process_events()
                self._update(now, dt)
                self._draw(now)
                if save_on_exit is not None and (not self.running or (duration is not None and now - t_start >= duration)
                                                 or (frames is not None and self.frames + 1 >= frames)):
                    self.save_screenshot(save_on_exit)
                pg.display.flip()
                self.frames += 1
                if self.frames == 1:          # the first frame pays for shaders and textures
                    t_first, frames_first = now, 1
                elif dt > 0:
                    self._dt_avg = dt if self._dt_avg is None else 0.9 * self._dt_avg + 0.1 * dt
                    self.fps = 1.0 / self._dt_avg
                if self.fps_cap > 0:
                    clock.tick(self.fps_cap)
                if duration is not None and now - t_start >= duration:
                    break
                if frames is not None and self.frames >= frames:
                    break
        except KeyboardInterrupt:             # Ctrl-C: close as Esc does, no traceback
            status = INTERRUPTED
        finally:
            self.running = False
            end = time.monotonic()
            if self.frames > 2:
                self.measured_fps = (self.frames - frames_first) / max(end - t_first, 1e-9)
            else:
                self.measured_fps = self.frames / max(end - t_start, 1e-9)
            self.close()
        return status

    def close(self) -> None:
        """Close the source, release the GL context and close the window (safe to call twice)."""
        import sys
        close = getattr(self.source, "close", None)
        if close:
            close()
        ctx, self.ctx = getattr(self, "ctx", None), None
        if ctx is not None:
            ctx.release()
        display = getattr(sys.modules.get("pygame"), "display", None)  # None: interrupted while importing
        if display is not None and display.get_init():
            display.quit()

    def _process_events(self) -> None:
        pg = self._pg
        s = self.settings
        for ev in pg.event.get():
            if ev.type == pg.QUIT:
                self.running = False
            elif ev.type == pg.VIDEORESIZE or ev.type == getattr(pg, "WINDOWSIZECHANGED", -1):
                self.size = pg.display.get_window_size()
                self.frame.resize(self.size)
            elif ev.type == pg.KEYDOWN:
                k = ev.key
                if k in (pg.K_ESCAPE, pg.K_q):
                    self.running = False
                elif k in (pg.K_v, pg.K_TAB):
                    s.next_mode()
                elif k in (pg.K_1, pg.K_2, pg.K_3):
                    s.mode = MODES[k - pg.K_1]
                elif k == pg.K_r:
                    self.reset_camera()
                elif k == pg.K_h:
                    self.show_hud = not self.show_hud
                elif k == pg.K_F12:
                    print(f"wrote {self.save_screenshot(time.strftime('kaxan-view-%Y%m%d-%H%M%S.png'))}")
                elif hasattr(self.source, "toggle_pause"):
                    if k == pg.K_SPACE:
                        self.source.toggle_pause()
                    elif k in (pg.K_PLUS, pg.K_EQUALS, pg.K_KP_PLUS, pg.K_RIGHTBRACKET):
                        self.source.faster(1)
                    elif k in (pg.K_MINUS, pg.K_KP_MINUS, pg.K_LEFTBRACKET):
                        self.source.faster(-1)
                    elif k == pg.K_PERIOD:
                        self.source.seek(5.0)
                    elif k == pg.K_COMMA:
                        self.source.seek(-5.0)
                    elif k == pg.K_HOME:
                        self.source.seek(-math.inf)
            elif ev.type == pg.MOUSEBUTTONDOWN and ev.button == 1:
                self._drag = ev.pos
            elif ev.type == pg.MOUSEBUTTONUP and ev.button == 1:
                self._drag = None
            elif ev.type == pg.MOUSEMOTION and self._drag is not None:
                dx, dy = ev.pos[0] - self._drag[0], ev.pos[1] - self._drag[1]
                self._drag = ev.pos
                s.angle_offset += 0.3 * dx
                s.height_offset += 0.02 * dy
            elif ev.type == pg.MOUSEWHEEL:
                s.zoom = min(max(s.zoom * (1.1 ** ev.y), 0.1), 20.0)

    def save_screenshot(self, path) -> str:
        """Write what the window shows now as a PNG."""
        import numpy as np
        from PIL import Image
        w, h = self.size
        data = self.ctx.screen.read(viewport=(0, 0, w, h), components=3, alignment=1)
        Image.fromarray(np.frombuffer(data, np.uint8).reshape(h, w, 3)[::-1]).save(path)
        return str(path)

    def reset_camera(self) -> None:
        """Back to the stream's camera commands (thesis App. C.2 cross button)."""
        self.settings.angle_offset = self.settings.height_offset = 0.0
        self.settings.zoom = 1.0

    def _update(self, now: float, dt: float) -> None:
        pg = self._pg
        self.source.update(now)
        resets = getattr(self.source, "camera_resets", 0)
        if resets != self._resets_seen:
            self._resets_seen = resets
            self.reset_camera()
        keys = pg.key.get_pressed()
        dt = min(dt, 0.1)
        s = self.settings
        s.angle_offset += 90.0 * dt * (keys[pg.K_RIGHT] - keys[pg.K_LEFT])
        s.height_offset += 3.0 * dt * (keys[pg.K_DOWN] - keys[pg.K_UP])
        self.state = self.source.state(now)

    def hud_info(self, now: float) -> HudInfo:
        src = self.source
        if hasattr(src, "label"):
            link, ok = src.label(), True
        elif src.link_ok(now):
            link, ok = f"LIVE {src.address}", True
        else:
            link, ok = f"NO SIGNAL  {src.address}", False
        rtf = src.real_time_factor() if ok else None
        return HudInfo(state=self.state, link=link, link_ok=ok, fps=self.fps, rtf=rtf,
                       rejected=getattr(src, "rejected", 0),
                       help=REPLAY_HELP if hasattr(src, "toggle_pause") else HELP)

    def _draw(self, now: float) -> None:
        self.frame.render(self.ctx.screen, self.state, self.settings, self.hud_info(now), hud=self.show_hud)


SOFTWARE_RENDER_SCALE = 0.5


def is_software(ctx) -> bool:
    """True for Mesa's CPU rasterizers (llvmpipe, softpipe, swrast), which pay per pixel."""
    renderer = str(ctx.info.get("GL_RENDERER", "")).lower()
    return any(name in renderer for name in ("llvmpipe", "softpipe", "swrast", "software"))
