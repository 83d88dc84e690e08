"""Head-up display: the thesis GUI's status area (§3.6.1, Fig. 3.42-3.45) over the 3D view.

Usage::

    hud = Hud(ctx, (1280, 720))
    hud.draw(fbo, HudInfo(state=msg, link="LIVE 127.0.0.1:47800", link_ok=True, fps=60.0))

Drawn with pygame (fonts, shapes) into a transparent surface that is uploaded
as a texture and blended over the frame.  Panels (see :func:`layout`):

* status (top left): depth z and Z_d, heading psi and psi_d, x/y, roll/pitch
  (angles in degrees, positions in metres, as the thesis' status area), and
  the two hold LEDs, green = on, red = off (Fig. 3.43b);
* thrusters (bottom left): V1..V4 bars, -5..+5 V;
* link (top right): simulation time, real-time factor, the viewer's fps, link
  status ("NO SIGNAL" in red when the stream stops), rejected datagrams.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..runner.thesis.reference_model import ssa

LED_ON = (0, 210, 0)
LED_OFF = (220, 0, 0)
PANEL = (0, 0, 0, 150)
TEXT = (235, 235, 235)
DIM = (160, 170, 180)
V_MAX = 5.0


@dataclass
class HudInfo:
    """Everything the HUD shows besides the vehicle state."""

    state: object = None                 # kaxan.runner.formats.stream.StateMessage or None
    link: str = ""
    link_ok: bool = False
    fps: float | None = None
    rtf: float | None = None
    rejected: int = 0
    labels: list = field(default_factory=list)   # [(text, (x, y)), ...] view titles, pixels
    help: str = ""


def layout(width: int, height: int) -> dict[str, tuple[int, int, int, int]]:
    """HUD rectangles (x, y, w, h) in pixels from the top left; LED entries are (cx, cy, r, 0)."""
    s = height / 720.0
    px = lambda v: int(round(v * s))  # noqa: E731
    status = (px(10), px(10), px(390), px(150))
    bars = (px(10), height - px(140), px(330), px(130))
    link = (width - px(270), px(10), px(260), px(120))
    led_y = status[1] + px(130)
    return {
        "status": status,
        "bars": bars,
        "link": link,
        "led_depth": (status[0] + px(20), led_y, px(8), 0),
        "led_heading": (status[0] + px(200), led_y, px(8), 0),
    }


def _deg(a: float) -> float:
    """Angle [rad] in degrees wrapped to [-180, 180] (kaxan.runner.thesis.reference_model.ssa)."""
    return math.degrees(ssa(a))


def _f(v: float, spec: str) -> str:
    """format(v, spec), falling back to 3 significant digits for absurd magnitudes."""
    return format(v, spec) if abs(v) < 1e7 else format(v, ".3g")


class Hud:
    """Builds the HUD surface and blends it over a framebuffer."""

    def __init__(self, ctx, size: tuple[int, int]):
        import pygame

        from ..runner.formats.stream import FLAG_DEPTH_HOLD, FLAG_HEADING_HOLD
        self._flags = (FLAG_DEPTH_HOLD, FLAG_HEADING_HOLD)
        self._pg = pygame
        if not pygame.font.get_init():
            pygame.font.init()
        self.ctx = ctx
        self._prog = ctx.program(
            vertex_shader="""
                #version 330
                in vec2 in_pos;
                out vec2 v_uv;
                void main() { v_uv = in_pos * 0.5 + 0.5; gl_Position = vec4(in_pos, 0.0, 1.0); }""",
            fragment_shader="""
                #version 330
                uniform sampler2D u_hud;
                in vec2 v_uv;
                out vec4 f_color;
                void main() { f_color = texture(u_hud, v_uv); }""")
        self._vbo = ctx.buffer(reserve=64 * 12 * 4, dynamic=True)
        self._vao = ctx.vertex_array(self._prog, [(self._vbo, "2f", "in_pos")])
        self._tex = None
        self.resize(size)

    def resize(self, size: tuple[int, int]) -> None:
        pg = self._pg
        self.size = (int(size[0]), int(size[1]))
        s = self.size[1] / 720.0
        self._font = pg.font.Font(None, max(12, int(24 * s)))
        self._small = pg.font.Font(None, max(10, int(19 * s)))
        self._big = pg.font.Font(None, max(14, int(30 * s)))
        self._surface = pg.Surface(self.size, pg.SRCALPHA, 32)
        if self._tex is not None:
            self._tex.release()
        self._tex = self.ctx.texture(self.size, 4)

    # -- drawing into the pygame surface --------------------------------------------------
    def _text(self, text, pos, color=TEXT, font=None, track=False):
        surf = (font or self._font).render(text, True, color)
        rect = self._surface.blit(surf, pos)
        if track:
            self.rects.append(rect)
        return surf.get_width()

    def render_surface(self, info: HudInfo):
        """Draw the HUD for `info` into the (transparent) pygame surface and return it."""
        pg = self._pg
        surf = self._surface
        surf.fill((0, 0, 0, 0))
        w, h = self.size
        self.rects = []
        s = h / 720.0
        lay = layout(w, h)
        line = int(24 * s)
        st = info.state
        for key in ("status", "bars", "link"):
            pg.draw.rect(surf, PANEL, pg.Rect(lay[key]), border_radius=int(6 * s))
            self.rects.append(pg.Rect(lay[key]))

        x0, y0 = lay["status"][0] + int(10 * s), lay["status"][1] + int(8 * s)
        if st is not None:
            x, y, z, phi, theta, psi = st.eta
            rows = [f"DEPTH  z {_f(z, '7.2f')} m    Z_d {_f(st.depth_ref, '7.2f')} m",
                    f"HEADING  psi {_deg(psi):7.1f}°   psi_d {_deg(st.heading_ref):7.1f}°",
                    f"x {_f(x, '8.2f')} m    y {_f(y, '8.2f')} m",
                    f"roll {_deg(phi):6.1f}°   pitch {_deg(theta):6.1f}°"]
            depth_on = bool(st.flags & self._flags[0])
            heading_on = bool(st.flags & self._flags[1])
            volts = st.voltages
        else:
            rows = ["DEPTH  z   --      Z_d   --", "HEADING  psi  --    psi_d  --", "x  --   y  --",
                    "roll  --   pitch  --"]
            depth_on = heading_on = False
            volts = (0.0,) * 4
        for i, row in enumerate(rows):
            self._text(row, (x0, y0 + i * line))
        for key, on, label in (("led_depth", depth_on, "depth hold"), ("led_heading", heading_on, "heading hold")):
            cx, cy, r, _ = lay[key]
            pg.draw.circle(surf, LED_ON if on else LED_OFF, (cx, cy), r)
            self._text(label, (cx + r + int(6 * s), cy - int(8 * s)))

        bx, by, bw, bh = lay["bars"]
        row_h = (bh - int(10 * s)) // 4
        bar_x, bar_w = bx + int(40 * s), bw - int(130 * s)
        for i, v in enumerate(volts):
            ry = by + int(5 * s) + i * row_h
            self._text(f"V{i + 1}", (bx + int(8 * s), ry + int(4 * s)))
            rect = pg.Rect(bar_x, ry + int(4 * s), bar_w, row_h - int(10 * s))
            pg.draw.rect(surf, (60, 60, 70, 220), rect)
            frac = max(-1.0, min(1.0, v / V_MAX))
            mid = rect.x + rect.w // 2
            fill = int(round(frac * rect.w / 2))
            color = (255, 150, 0) if frac >= 0 else (0, 190, 255)
            pg.draw.rect(surf, color + (255,), pg.Rect(min(mid, mid + fill), rect.y, abs(fill), rect.h))
            pg.draw.line(surf, TEXT, (mid, rect.y), (mid, rect.bottom - 1))
            self._text(f"{_f(v, '+5.2f')} V", (rect.right + int(8 * s), ry + int(4 * s)))

        lx, ly = lay["link"][0] + int(10 * s), lay["link"][1] + int(8 * s)
        if st is not None:
            self._text(f"t {_f(st.t, '9.2f')} s", (lx, ly))
        else:
            self._text("t    --", (lx, ly))
        self._text("RTF  --" if info.rtf is None else f"RTF {_f(info.rtf, '5.2f')}", (lx + int(140 * s), ly))
        self._text("fps  --" if info.fps is None else f"fps {_f(info.fps, '5.1f')}", (lx, ly + line))
        self._text(info.link, (lx, ly + 2 * line), LED_ON if info.link_ok else (255, 60, 60), self._big)
        extra = f"rejected {info.rejected}" if info.rejected else ""
        if extra:
            self._text(extra, (lx, ly + 3 * line + int(6 * s)), DIM, self._small)
        for text, pos in info.labels:
            self._text(text, pos, TEXT, self._small, track=True)
        if info.help:
            tw = self._small.size(info.help)[0]
            self._text(info.help, (w - tw - int(10 * s), h - int(24 * s)), DIM, self._small, track=True)
        return surf

    def draw(self, fbo, info: HudInfo) -> None:
        """Render the HUD and blend it over `fbo`; only the drawn rectangles are uploaded and blended."""
        import moderngl
        surf = self.render_surface(info)
        w, h = self.size
        screen = self._pg.Rect(0, 0, w, h)
        quads = []
        for rect in self.rects:
            r = rect.clip(screen)
            if r.w <= 0 or r.h <= 0:
                continue
            gl_y = h - r.bottom   # GL rows count from the bottom
            self._tex.write(self._pg.image.tobytes(surf.subsurface(r), "RGBA", True),
                            viewport=(r.x, gl_y, r.w, r.h))
            x0, x1 = 2 * r.x / w - 1, 2 * r.right / w - 1
            y0, y1 = 2 * gl_y / h - 1, 2 * (gl_y + r.h) / h - 1
            quads += [x0, y0, x1, y0, x1, y1, x0, y0, x1, y1, x0, y1]
        if not quads:
            return
        data = np.array(quads, dtype="f4").tobytes()
        if self._vbo.size < len(data):
            self._vbo.orphan(len(data) * 2)
        self._vbo.write(data)
        fbo.use()
        fbo.viewport = (0, 0) + self.size
        self.ctx.enable(moderngl.BLEND)
        self.ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        self.ctx.blend_func = moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA
        self._tex.use(0)
        self._prog["u_hud"].value = 0
        self._vao.render(vertices=len(quads) // 2)
        self.ctx.disable(moderngl.BLEND)
