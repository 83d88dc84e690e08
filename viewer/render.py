"""One frame of the viewer: the chosen view(s) of the scene plus the HUD.

Usage::

    frame = FrameRenderer(ctx, (1280, 720), SceneConfig())
    frame.render(fbo, msg, ViewSettings(mode="split"), HudInfo(...))

Views (thesis §3.6.1, Fig. 3.40): ``orbit`` the orthographic orbit camera
around the ROV, ``front`` the perspective view from the ROV's front camera,
``split`` both side by side (orbit left, front right), ``sonar`` the forward-looking
imaging sonar's fan (:mod:`kaxan.viewer.sonar`; drawn at the window's full size: it costs a
fraction of a 3D view).
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..runner.thesis.reference_model import ssa

from . import camera as cam
from .hud import Hud, HudInfo
from .scene import Scene, SceneConfig

MODES = ("orbit", "front", "split", "sonar")
POSITION_LIMIT = 1.0e5  # m; states beyond this are clamped for drawing


@dataclass
class ViewSettings:
    """What the operator chose to look at (local additions to the stream's camera commands)."""

    mode: str = "orbit"
    angle_offset: float = 0.0      # deg, added to the stream's camera_angle
    height_offset: float = 0.0     # m, added to the stream's camera_height
    zoom: float = 1.0
    orbit_center: tuple[float, float, float] | None = None  # None: the ROV's position

    def __post_init__(self):
        if self.mode not in MODES:
            raise ValueError(f"view mode must be one of {', '.join(MODES)}, got {self.mode!r}")

    def next_mode(self) -> None:
        self.mode = MODES[(MODES.index(self.mode) + 1) % len(MODES)]


def drawable_eta(msg) -> tuple[float, ...]:
    """eta of a message, clamped to what float32 matrices can draw."""
    x, y, z, phi, theta, psi = (float(v) for v in msg.eta)
    lim = POSITION_LIMIT
    clamp = lambda v: max(-lim, min(lim, v))  # noqa: E731
    return clamp(x), clamp(y), clamp(z), ssa(phi), ssa(theta), ssa(psi)


def drawable_tether(msg):
    """The tether points of a message, clamped like :func:`drawable_eta`; None without one."""
    tether = getattr(msg, "tether", None)
    if tether is None or len(tether.points) < 2:
        return None
    return np.clip(np.asarray(tether.points, dtype=float), -POSITION_LIMIT, POSITION_LIMIT)


def cameras(msg, settings: ViewSettings, size: tuple[int, int]):
    """[(camera, viewport (x, y, w, h) GL-style from bottom left, label)] for the view mode."""
    w, h = size
    eta = drawable_eta(msg)
    angle = float(msg.camera_angle) + settings.angle_offset
    angle = float(np.remainder(angle, 360.0)) if np.isfinite(angle) else cam.ORBIT_ANGLE_DEG
    height = float(np.clip(float(msg.camera_height) + settings.height_offset, -100.0, 100.0))
    center = settings.orbit_center if settings.orbit_center is not None else eta[:3]
    out = []
    if settings.mode == "sonar":          # no 3D camera: the sonar draws its fan (FrameRenderer)
        return out
    if settings.mode == "split":
        half = w // 2
        vp_o, vp_f = (0, 0, half, h), (half, 0, w - half, h)
    else:
        vp_o = vp_f = (0, 0, w, h)
    if settings.mode in ("orbit", "split"):
        c = cam.orbit_camera(center, angle, height, vp_o[2] / vp_o[3], settings.zoom)
        out.append((c, vp_o, f"ORBIT {angle:.0f}° {height:+.1f} m" if settings.mode == "orbit" else "ORBIT (left)"))
    if settings.mode in ("front", "split"):
        out.append((cam.front_camera(eta, vp_f[2] / vp_f[3]), vp_f,
                    "FRONT CAMERA" if settings.mode == "front" else "FRONT CAMERA (right)"))
    return out


UPSCALE_VS = """
#version 330
in vec2 in_pos;
out vec2 v_uv;
void main() { v_uv = in_pos * 0.5 + 0.5; gl_Position = vec4(in_pos, 0.0, 1.0); }
"""
UPSCALE_FS = """
#version 330
uniform sampler2D u_scene;
in vec2 v_uv;
out vec4 f_color;
void main() { f_color = vec4(texture(u_scene, v_uv).rgb, 1.0); }
"""


class FrameRenderer:
    """Scene + HUD for one framebuffer size.

    ``render_scale`` < 1 draws the 3D views into a smaller offscreen buffer
    that is stretched (bilinear) onto the target, the HUD staying sharp: a
    knob for software rasterizers (Mesa llvmpipe), whose cost is per pixel.
    """

    def __init__(self, ctx, size: tuple[int, int], config: SceneConfig | None = None,
                 render_scale: float = 1.0):
        if not (0.1 <= render_scale <= 1.0):
            raise ValueError(f"render scale must be in 0.1..1, got {render_scale}")
        self.ctx = ctx
        self.render_scale = render_scale
        self.scene = Scene(ctx, config)
        self.hud = Hud(ctx, (int(size[0]), int(size[1])))
        self._sonar = None                 # made when the sonar view is first shown
        self._low = None
        self._upscale = None
        self.resize(size)

    def resize(self, size) -> None:
        self.size = (int(size[0]), int(size[1]))
        self.hud.resize(self.size)
        if self._low is not None:
            for obj in self._low:
                obj.release()
            self._low = None
        if self.render_scale < 1.0:
            low = (max(16, int(self.size[0] * self.render_scale)), max(16, int(self.size[1] * self.render_scale)))
            tex = self.ctx.texture(low, 4)
            depth = self.ctx.depth_renderbuffer(low)
            self._low = (self.ctx.framebuffer(color_attachments=[tex], depth_attachment=depth), tex, depth)
            if self._upscale is None:
                import numpy as np
                prog = self.ctx.program(vertex_shader=UPSCALE_VS, fragment_shader=UPSCALE_FS)
                quad = np.array([-1, -1, 1, -1, 1, 1, -1, -1, 1, 1, -1, 1], dtype="f4")
                self._upscale = self.ctx.vertex_array(prog, [(self.ctx.buffer(quad.tobytes()), "2f", "in_pos")])

    @property
    def sonar(self):
        """The scene's sonar (:class:`kaxan.viewer.sonar.Sonar`), made on first use."""
        if self._sonar is None:
            from .sonar import Sonar, SonarConfig

            c = self.scene.config
            self._sonar = Sonar(self.ctx, self.scene, SonarConfig(range=c.sonar_range, fov=c.sonar_fov))
        return self._sonar

    def render(self, fbo, msg, settings: ViewSettings, info: HudInfo | None = None, hud: bool = True,
               now: float | None = None) -> None:
        """One frame; ``now`` (the window's clock) paces the sonar's pings, without it every frame pings."""
        from ..runner.formats.stream import StateMessage
        if msg is None:
            msg = StateMessage()
        info = info or HudInfo(state=msg)
        if settings.mode == "sonar":
            self.scene.set_tether(drawable_tether(msg))
            sonar = self.sonar
            sonar.draw(fbo, (0, 0) + self.size, drawable_eta(msg), now=now)
            c = sonar.config
            if hud:
                self.hud.draw(fbo, replace(info, labels=list(info.labels) + [f"SONAR {c.fov:g}° {c.range:g} m"],
                                           sonar_labels=sonar.labels(self.size)))
            return
        target, size = fbo, self.size
        if self._low is not None:
            target, size = self._low[0], self._low[1].size
        views = cameras(msg, settings, size)
        eta = drawable_eta(msg)
        self.scene.set_tether(drawable_tether(msg))
        labels = list(info.labels)
        for camera, vp, label in views:
            self.scene.draw(camera, eta, target, vp)
            labels.append(label)
        if self._low is not None:
            import moderngl
            fbo.use()
            fbo.viewport = (0, 0) + self.size
            self.ctx.disable(moderngl.DEPTH_TEST | moderngl.BLEND | moderngl.CULL_FACE)
            self._low[1].filter = (moderngl.LINEAR, moderngl.LINEAR)
            self._low[1].use(0)
            self._upscale.render()
        if hud:
            self.hud.draw(fbo, replace(info, labels=labels))
