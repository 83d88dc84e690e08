"""Headless rendering: a standalone moderngl context and a framebuffer read back to a PNG.

Usage::

    off = Offscreen((640, 360), SceneConfig())
    image = off.render(msg, ViewSettings(mode="front"))     # PIL.Image (RGB)
    image.save("front.png")

The context comes from EGL first (no X server needed; Mesa's llvmpipe
works), then from the default backend (GLX, e.g. under Xvfb).
"""
from __future__ import annotations

import contextlib
import os
import signal

from .render import FrameRenderer, ViewSettings
from .scene import SceneConfig


class NoContextError(RuntimeError):
    """No OpenGL 3.3 context could be created on this machine."""


@contextlib.contextmanager
def signals_to_main_thread():
    """Block SIGINT and SIGTERM while GL driver threads are created (Mesa llvmpipe, xcb).

    The threads inherit the mask, so Ctrl-C / SIGTERM are always handled by the main
    thread (one landing in a driver thread can wedge the next buffer swap); a signal that
    arrives meanwhile fires on leaving the block.  SIGINT also gets SA_RESTART, so the
    driver's system calls are not cut short with EINTR; Python still raises
    KeyboardInterrupt.  Call from the main thread; a no-op where the calls do not exist.
    """
    masked = {signal.SIGINT, signal.SIGTERM}
    old = signal.pthread_sigmask(signal.SIG_BLOCK, masked) if hasattr(signal, "pthread_sigmask") else None
    try:
        if hasattr(signal, "siginterrupt") and signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            signal.siginterrupt(signal.SIGINT, False)
        yield
    finally:
        if old is not None:
            signal.pthread_sigmask(signal.SIG_SETMASK, old)


def create_context():
    """A standalone OpenGL >= 3.3 context: EGL, else the platform default (GLX/WGL/CGL)."""
    with signals_to_main_thread():
        return _create_context()


def _create_context():
    import moderngl
    errors = []
    backends = ["egl", None] if os.name == "posix" else [None]
    for backend in backends:
        try:
            kwargs = {"backend": backend} if backend else {}
            ctx = moderngl.create_standalone_context(require=330, **kwargs)
            return ctx
        except Exception as exc:  # each backend fails in its own way
            errors.append(f"{backend or 'default'}: {exc}")
    raise NoContextError("no OpenGL 3.3 context (" + "; ".join(errors) + ")")


def context_description(ctx) -> str:
    info = ctx.info
    return f"{info.get('GL_RENDERER', '?')} (GL {ctx.version_code})"


class Offscreen:
    """A FrameRenderer drawing into an offscreen framebuffer of a fixed size."""

    def __init__(self, size=(1280, 720), config: SceneConfig | None = None, ctx=None, render_scale: float = 1.0):
        self.size = (int(size[0]), int(size[1]))
        if self.size[0] < 16 or self.size[1] < 16:
            raise ValueError(f"render size {self.size} too small (at least 16 x 16)")
        # Shader compilation runs in LLVM on llvmpipe: a Ctrl-C landing there crashed Mesa
        # (seen in CI), so it is deferred past the driver work like the context creation.
        with signals_to_main_thread():
            self.ctx = ctx or _create_context()
            self.fbo = self.ctx.framebuffer(color_attachments=[self.ctx.renderbuffer(self.size, 4)],
                                            depth_attachment=self.ctx.depth_renderbuffer(self.size))
            self.frame = FrameRenderer(self.ctx, self.size, config, render_scale)

    def draw(self, msg, settings: ViewSettings | None = None, info=None, hud: bool = True) -> None:
        """Render one frame into the framebuffer (no read-back)."""
        self.frame.render(self.fbo, msg, settings or ViewSettings(), info, hud)

    def pixels(self):
        """The framebuffer as a (height, width, 3) uint8 array, row 0 at the top."""
        import numpy as np
        data = self.fbo.read(components=3, alignment=1)
        return np.frombuffer(data, np.uint8).reshape(self.size[1], self.size[0], 3)[::-1]

    def render(self, msg, settings: ViewSettings | None = None, info=None, hud: bool = True):
        """Render and return a PIL image."""
        from PIL import Image
        self.draw(msg, settings, info, hud)
        return Image.fromarray(self.pixels().copy())

    def release(self) -> None:
        self.fbo.release()
        self.ctx.release()
