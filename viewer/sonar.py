"""A forward-looking imaging sonar (multibeam FLS) drawn from the scene's geometry on the GPU.

Usage::

    sonar = Sonar(ctx, scene, SonarConfig(range=30.0, fov=90.0))
    sonar.draw(fbo, (0, 0, 1280, 720), eta, now=time.monotonic())   # the fan into the viewport
    sonar.image                                                      # the last ping, (bins, beams) 0..1

What a real sonar does, and here (each step one small GPU pass; numbers are SonarConfig's):

1. **Insonify**: the scene (seabed, the platform's legs, exercise markers, the tether, the surface;
   not the ROV, which carries the sonar) is rendered from the sonar head -- on the bow, tilted
   ``tilt`` degrees down, ``fov`` wide and ``aperture`` high (a fan of beams 20° tall) -- into a
   small float target: per pixel the slant range (the distance from the head, "depth from the
   sonar's pose"), the bearing, and the backscattered intensity, reflectivity x cos^2 of the
   incidence angle (Lambert's law for rough surfaces: the leg's face towards the sonar is bright,
   its flanks and the seabed far away at grazing angles dim); the depth test leaves what lies
   behind an object in its acoustic shadow.
2. **Beamform**: each pixel is a point splatted additively into a polar image of ``beams`` x
   ``bins`` (bearing x range): all echoes of one bearing at one range add up, whatever their
   elevation, which is why a sonar cannot tell height (the seabed appears as a band beginning at
   the range where the lower edge of the fan meets it: altitude / sin(tilt + aperture / 2)).
3. **Ping**: the polar image is smoothed across the beam width, compressed logarithmically,
   multiplied by speckle (an exponentially distributed intensity per bin and ping: fully developed
   speckle, a hash of bin and ping number, so a ping repeats) and given a noise floor.  Pings come
   ``rate`` times a second (a real FLS: 10-40 Hz); between them the last ping is shown.
4. **Display**: every frame the fan is drawn from the polar image, origin at the bottom centre,
   range rings every 5 m and bearing lines every 15°, in the amber palette of sonar consoles.

The two first passes touch a 512 x 64 target and 32768 points, the ping a 256 x 384 one; the display
one pixel lookup per fragment: a frame costs far less than the 3D view on a software rasterizer
(``kaxan bench --only sonar_fps``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import camera as cam

#: the sonar head on the ROV: body frame (bow, on the top frame), m
SONAR_POSITION = (0.55, 0.0, -0.15)
#: reflectivities (fraction of the incident energy scattered back, relative): steel legs and the
#: tether are strong targets, sand moderate, the surface (from below) strong
REFLECTIVITY = {"seabed": 0.6, "platform": 1.0, "markers": 0.6, "tether": 0.8, "surface": 0.7}
RING_STEP = 5.0          # m between range rings
BACKGROUND = (0.015, 0.025, 0.035)
BEARING_STEP = 15.0      # deg between bearing lines


@dataclass
class SonarConfig:
    range: float = 30.0        # m: the longest slant range shown
    fov: float = 90.0          # deg: horizontal width of the fan
    aperture: float = 20.0     # deg: vertical beam width
    tilt: float = 15.0         # deg: the head's look down from the body's x axis
    beams: int = 256           # bearings of the polar image
    bins: int = 384            # ranges of the polar image
    rate: float = 10.0         # pings a second
    gain: float = 1.0
    seed: int = 1

    def __post_init__(self):
        if not 1.0 <= self.range <= 500.0:
            raise ValueError(f"sonar range must be within 1 .. 500 m, got {self.range:g}")
        if not 10.0 <= self.fov <= 170.0:
            raise ValueError(f"sonar field of view must be within 10 .. 170 degrees, got {self.fov:g}")


ECHO_W, ECHO_H = 256, 128

ECHO_VS = """
#version 330
uniform mat4 u_model;
uniform mat4 u_view;
uniform mat4 u_proj;
in vec3 in_pos;
in vec3 in_normal;
out vec3 v_eye;
out vec3 v_normal;
out vec2 v_xy;
void main() {
    vec4 w = u_model * vec4(in_pos, 1.0);
    vec4 e = u_view * w;
    v_eye = e.xyz;
    v_xy = w.xy;
    v_normal = mat3(u_view) * mat3(u_model) * in_normal;
    gl_Position = u_proj * e;
}
"""

ECHO_FS = """
#version 330
uniform float u_reflectivity;
uniform float u_range;
uniform bool u_textured;
uniform sampler2D u_texture;
uniform float u_tile;
in vec3 v_eye;
in vec3 v_normal;
in vec2 v_xy;
out vec4 f_echo;
void main() {
    float r = length(v_eye);
    if (r > u_range) discard;
    vec3 n = normalize(v_normal);
    float c = abs(dot(n, -v_eye / r));              // cos(incidence)
    float k = u_reflectivity;
    if (u_textured) {                               // the sand's grain: brighter and darker patches
        vec3 t = texture(u_texture, v_xy / u_tile).rgb;
        k *= 0.4 + 1.2 * dot(t, vec3(0.333));
    }
    float bearing = atan(v_eye.x, -v_eye.z);
    f_echo = vec4(r, bearing, k * c * c, 1.0);
}
"""

SPLAT_VS = """
#version 330
uniform sampler2D u_echo;
uniform float u_range;
uniform float u_half_fov;
uniform vec2 u_tan;          // tan(half fov), tan(half aperture): the pixel's solid angle
out float v_value;
void main() {
    ivec2 size = textureSize(u_echo, 0);
    ivec2 p = ivec2(gl_VertexID % size.x, gl_VertexID / size.x);
    vec4 e = texelFetch(u_echo, p, 0);
    vec2 ndc = (vec2(p) + 0.5) / vec2(size) * 2.0 - 1.0;
    vec2 q = ndc * u_tan;                               // the pixel's direction on the image plane
    float solid = pow(1.0 + dot(q, q), -1.5);           // its solid angle, relative
    v_value = e.z * solid;
    if (e.w < 0.5) { gl_Position = vec4(2.0, 2.0, 0.0, 1.0); return; }
    gl_Position = vec4(e.y / u_half_fov, e.x / u_range * 2.0 - 1.0, 0.0, 1.0);
    gl_PointSize = 1.0;
}
"""

SPLAT_FS = """
#version 330
in float v_value;
out float f_sum;
void main() { f_sum = v_value; }
"""

QUAD_VS = """
#version 330
in vec2 in_pos;
out vec2 v_uv;
void main() { v_uv = in_pos * 0.5 + 0.5; gl_Position = vec4(in_pos, 0.0, 1.0); }
"""

PING_FS = """
#version 330
uniform sampler2D u_sum;     // beams x bins, additive
uniform float u_gain;
uniform float u_ping;
uniform float u_seed;
uniform float u_norm;
in vec2 v_uv;
out float f_level;
float hash(vec3 p) {          // a white number in (0, 1) per bin and ping
    p = fract(p * vec3(0.1031, 0.1030, 0.0973));
    p += dot(p, p.yxz + 33.33);
    return fract((p.x + p.y) * p.z);
}
void main() {
    ivec2 size = textureSize(u_sum, 0);
    ivec2 c = ivec2(v_uv * vec2(size));
    // the beam pattern: a 3-beam-wide main lobe
    float s = 0.0;
    s += 0.25 * texelFetch(u_sum, clamp(c + ivec2(-1, 0), ivec2(0), size - 1), 0).r;
    s += 0.50 * texelFetch(u_sum, c, 0).r;
    s += 0.25 * texelFetch(u_sum, clamp(c + ivec2(1, 0), ivec2(0), size - 1), 0).r;
    float u = max(hash(vec3(vec2(c), u_ping + u_seed * 17.0)), 1e-6);
    float speckle = -log(u);                          // exponential intensity: fully developed speckle
    float floor_noise = 0.02 * -log(max(hash(vec3(vec2(c) + 0.5, u_ping + 91.0)), 1e-6));
    float level = log(1.0 + u_gain * u_norm * s * speckle + floor_noise) / log(1.0 + u_gain * 8.0);
    f_level = clamp(level, 0.0, 1.0);
}
"""

FAN_VS = """
#version 330
in vec2 in_pos;              // NDC of the viewport
in vec2 in_uv;               // (bearing 0..1 port to starboard, range 0..1)
out vec2 v_uv;
void main() { v_uv = in_uv; gl_Position = vec4(in_pos, 0.0, 1.0); }
"""

FAN_FS = """
#version 330
uniform sampler2D u_image;   // ping: beams x bins, 0..1
uniform sampler2D u_palette; // 256 x 1: black - copper - amber - white, as sonar consoles draw
in vec2 v_uv;
out vec4 f_color;
void main() { f_color = texture(u_palette, vec2(texture(u_image, v_uv).r, 0.5)); }
"""

COPY_FS = """
#version 330
uniform sampler2D u_picture;
out vec4 f_color;
void main() { f_color = texelFetch(u_picture, ivec2(gl_FragCoord.xy), 0); }
"""

LINE_VS = """
#version 330
in vec2 in_pos;
void main() { gl_Position = vec4(in_pos, 0.0, 1.0); }
"""

LINE_FS = """
#version 330
uniform vec3 u_color;
out vec4 f_color;
void main() { f_color = vec4(u_color, 1.0); }
"""

GRID_COLOR = (0.30, 0.45, 0.42)


def palette(n: int = 256) -> np.ndarray:
    """The display's colours for echo levels 0..1 (n x 3, uint8): black, copper, amber, white."""
    x = np.linspace(0.0, 1.0, n)
    smooth = lambda a, b: np.clip((x - a) / (b - a), 0, 1) ** 2 * (3 - 2 * np.clip((x - a) / (b - a), 0, 1))  # noqa: E731
    rgb = np.stack([smooth(0.0, 0.55), 0.78 * smooth(0.12, 0.85), 0.85 * smooth(0.55, 1.0)], axis=1)
    return (255 * rgb).astype(np.uint8)


def fan_mesh(size, fov_deg: float, segments: int = 96, rings: int = 12):
    """(triangles: x, y NDC + u, v per vertex; grid lines: x, y NDC pairs) of the fan in a view of
    ``size``: quads between ``segments`` bearings and ``rings`` ranges (the texture coordinates are
    exact at the corners and interpolated within, an error far below a pixel), the range rings
    every RING_STEP of a config's range (the caller's), the bearing lines every BEARING_STEP."""
    w, h = size
    (ox, oy), radius = fan_geometry(w, h, fov_deg)
    half = math.radians(fov_deg) / 2
    b = np.linspace(-half, half, segments + 1)
    r = np.linspace(0.0, 1.0, rings + 1)

    def ndc(rr, bb):
        px = ox + rr * radius * np.sin(bb)
        py = oy - rr * radius * np.cos(bb)
        return np.stack([px / w * 2 - 1, 1 - py / h * 2], axis=-1)

    rr, bb = np.meshgrid(r, b, indexing="ij")
    pos = ndc(rr, bb)
    uv = np.stack([(bb + half) / (2 * half), rr], axis=-1)
    vert = np.concatenate([pos, uv], axis=-1)
    quads = []
    for i in range(rings):
        for j in range(segments):
            a, c, d, e = vert[i, j], vert[i + 1, j], vert[i + 1, j + 1], vert[i, j + 1]
            quads += [a, c, d, a, d, e]
    return np.array(quads, dtype="f4"), (ox, oy), radius


def grid_lines(size, fov_deg: float, range_m: float, arc: int = 96) -> np.ndarray:
    """GL line segments (pairs of NDC points) of the range rings, the bearing lines and the fan's edge."""
    w, h = size
    (ox, oy), radius = fan_geometry(w, h, fov_deg)
    half = math.radians(fov_deg) / 2

    def ndc(rr, bb):
        return ((ox + rr * radius * math.sin(bb)) / w * 2 - 1, 1 - (oy - rr * radius * math.cos(bb)) / h * 2)

    segs = []
    ring = RING_STEP
    while ring <= range_m + 1e-9:
        k = ring / range_m
        pts = [ndc(k, -half + 2 * half * i / arc) for i in range(arc + 1)]
        segs += [p for a, b in zip(pts, pts[1:]) for p in (a, b)]
        ring += RING_STEP
    bearing = -math.floor(math.degrees(half) / BEARING_STEP) * BEARING_STEP
    lines = sorted({-math.degrees(half), math.degrees(half)} | set(
        np.arange(bearing, math.degrees(half) + 1e-9, BEARING_STEP).tolist()))
    for deg in lines:
        segs += [ndc(0.0, math.radians(deg)), ndc(1.0, math.radians(deg))]
    return np.array(segs, dtype="f4")


def fan_geometry(width: int, height: int, fov_deg: float) -> tuple[tuple[float, float], float]:
    """(origin (x, y) from the top left, radius) of the fan in a width x height view: the origin at
    the bottom centre above the HUD's footer, the fan between the HUD's top and side panels."""
    from .hud import layout

    lay = layout(width, height)
    half = math.radians(fov_deg) / 2
    top = max(lay["status"][1] + lay["status"][3], lay["tape"][1] + lay["tape"][3]) + 8
    oy = lay["timeline"][1] - 8                        # above the footer and a replay's timeline
    ox = width / 2
    radius = oy - top
    # the fan's corners stay clear of the side panels (nav on the left, exercise on the right)
    side = min(lay["exercise"][0] - ox, ox - (lay["status"][0] + lay["status"][2])) - 8
    if math.sin(half) > 0:
        radius = min(radius, side / math.sin(half)) if half < math.pi / 2 else radius
    # and of the bottom panels (voltages left, compass right)
    radius = max(radius, 40.0)
    return (ox, oy), radius


def sonar_pose(eta, config: SonarConfig) -> cam.Camera:
    """The sonar head's camera: on the bow, looking along body x tilted down, body -z up;
    perspective over the fan (horizontal fov, vertical aperture)."""
    m = cam.model_matrix(eta)
    r = m[:3, :3]
    eye = m[:3, 3] + r @ np.asarray(SONAR_POSITION)
    t = math.radians(config.tilt)
    look = r @ np.array([math.cos(t), 0.0, math.sin(t)])       # body frame: x ahead, z down
    up = r @ np.array([-math.sin(t), 0.0, -math.cos(t)])
    view = cam.view_matrix(eye, eye + look, up)
    tan_h, tan_v = math.tan(math.radians(config.fov) / 2), math.tan(math.radians(config.aperture) / 2)
    proj = cam.perspective(config.aperture, tan_h / tan_v, 0.1, config.range * 1.05)
    return cam.Camera(eye, view, proj, False)


class Sonar:
    """GPU resources of the sonar of one Scene, and its draw call (module docstring)."""

    def __init__(self, ctx, scene, config: SonarConfig | None = None):
        import moderngl

        self.ctx = ctx
        self.scene = scene
        self.config = config or SonarConfig()
        self._mgl = moderngl
        self._echo_prog = ctx.program(vertex_shader=ECHO_VS, fragment_shader=ECHO_FS)
        self._splat_prog = ctx.program(vertex_shader=SPLAT_VS, fragment_shader=SPLAT_FS)
        self._ping_prog = ctx.program(vertex_shader=QUAD_VS, fragment_shader=PING_FS)
        self._fan_prog = ctx.program(vertex_shader=FAN_VS, fragment_shader=FAN_FS)
        self._copy_prog = ctx.program(vertex_shader=QUAD_VS, fragment_shader=COPY_FS)
        self._line_prog = ctx.program(vertex_shader=LINE_VS, fragment_shader=LINE_FS)
        self._palette = ctx.texture((256, 1), 3, palette().tobytes())
        self._palette.filter = (moderngl.LINEAR, moderngl.LINEAR)
        self._palette.repeat_x = self._palette.repeat_y = False
        self._fan = None                       # (size, fan VAO and VBO, vertices, grid VAO and VBO, vertices)
        self._picture = None                   # (texture, framebuffer): the fan of the last ping, drawn
        self._shown = -1                       # the ping it shows
        self._echo_tex = ctx.texture((ECHO_W, ECHO_H), 4, dtype="f4")
        self._echo_depth = ctx.depth_renderbuffer((ECHO_W, ECHO_H))
        self._echo_fbo = ctx.framebuffer(color_attachments=[self._echo_tex], depth_attachment=self._echo_depth)
        c = self.config
        self._sum_tex = ctx.texture((c.beams, c.bins), 1, dtype="f4")
        self._sum_fbo = ctx.framebuffer(color_attachments=[self._sum_tex])
        self._ping_tex = ctx.texture((c.beams, c.bins), 1, dtype="f4")
        self._ping_tex.filter = (moderngl.LINEAR, moderngl.LINEAR)
        self._ping_tex.repeat_x = self._ping_tex.repeat_y = False
        self._ping_fbo = ctx.framebuffer(color_attachments=[self._ping_tex])
        quad = np.array([-1, -1, 1, -1, 1, 1, -1, -1, 1, 1, -1, 1], dtype="f4")
        self._quad_vbo = ctx.buffer(quad.tobytes())
        self._ping_quad = ctx.vertex_array(self._ping_prog, [(self._quad_vbo, "2f", "in_pos")])
        self._copy_quad = ctx.vertex_array(self._copy_prog, [(self._quad_vbo, "2f", "in_pos")])
        self._points = ctx.vertex_array(self._splat_prog, [])
        plane = np.array([[-1, -1, 0, 0, 0, -1], [1, -1, 0, 0, 0, -1], [1, 1, 0, 0, 0, -1],
                          [-1, -1, 0, 0, 0, -1], [1, 1, 0, 0, 0, -1], [-1, 1, 0, 0, 0, -1]], dtype="f4")
        self._plane_vbo = ctx.buffer(plane.tobytes())
        self._plane = ctx.vertex_array(self._echo_prog, [(self._plane_vbo, "3f 3f", "in_pos", "in_normal")])
        self._vaos: dict = {}                  # the scene's meshes bound to the echo program
        self.pings = 0
        self._last_ping = None
        self.image = None                      # the last ping read back (only when asked: read_image)

    # -- the scene's meshes, bound to the echo shader --------------------------------------------
    def _echo_vao(self, vao):
        key = id(vao)
        bound = self._vaos.get(key)
        if bound is None or bound[0] is not vao:
            vbo = getattr(vao, "_kaxan_vbo", None)
            if vbo is None:
                return None
            bound = (vao, self.ctx.vertex_array(self._echo_prog, [(vbo, "3f 3f", "in_pos", "in_normal")]))
            self._vaos[key] = bound
        return bound[1]

    # -- one ping -------------------------------------------------------------------------------
    def ping(self, eta) -> None:
        """Insonify the scene from the ROV at ``eta`` and form the polar image of one ping."""
        mgl, ctx, c, scene = self._mgl, self.ctx, self.config, self.scene
        camera = sonar_pose(eta, c)
        prog = self._echo_prog
        self._echo_fbo.use()
        self._echo_fbo.viewport = (0, 0, ECHO_W, ECHO_H)
        self._echo_fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        ctx.enable(mgl.DEPTH_TEST)
        ctx.disable(mgl.CULL_FACE | mgl.BLEND)
        prog["u_view"].write(cam.gl_bytes(camera.view))
        prog["u_proj"].write(cam.gl_bytes(camera.proj))
        prog["u_range"].value = float(c.range)
        prog["u_textured"].value = False
        cfg = scene.config
        # the seabed: a plane around the head, as far as the range reaches
        ext = c.range + 5.0
        ex, ey = float(camera.eye[0]), float(camera.eye[1])
        for z, what in ((cfg.seabed_depth, "seabed"), (0.0, "surface")):
            model = np.diag([ext, ext, 1.0, 1.0])
            model[:3, 3] = (ex, ey, z)
            prog["u_model"].write(cam.gl_bytes(model))
            prog["u_reflectivity"].value = REFLECTIVITY[what]
            prog["u_textured"].value = what == "seabed"
            if what == "seabed":
                scene._sand.use(0)
                prog["u_texture"].value = 0
                prog["u_tile"].value = float(cfg.sand_tile)
            self._plane.render()
        prog["u_textured"].value = False
        if cfg.platform:
            px, py = cfg.platform_position
            prog["u_model"].write(cam.gl_bytes(cam.model_matrix((px, py, 0, 0, 0, 0))))
            prog["u_reflectivity"].value = REFLECTIVITY["platform"]
            vao = self._echo_vao(scene._platform)
            if vao is not None:
                vao.render()
        prog["u_model"].write(cam.gl_bytes(np.eye(4)))
        prog["u_reflectivity"].value = REFLECTIVITY["markers"]
        for vao, _ in scene._markers:
            bound = self._echo_vao(vao)
            if bound is not None:
                bound.render()
        if scene._tube_vertices:
            prog["u_reflectivity"].value = REFLECTIVITY["tether"]
            tube = self._vaos.get("tube")
            if tube is None:
                tube = self._vaos["tube"] = ("tube", ctx.vertex_array(prog, [(scene._tube_vbo, "3f 3f", "in_pos", "in_normal")]))
            tube[1].render(vertices=scene._tube_vertices)
        ctx.disable(mgl.DEPTH_TEST)
        # beamforming: every echo pixel into its (bearing, range) bin
        self._sum_fbo.use()
        self._sum_fbo.viewport = (0, 0, c.beams, c.bins)
        self._sum_fbo.clear(0.0, 0.0, 0.0, 0.0)
        ctx.enable(mgl.BLEND)
        ctx.blend_func = mgl.ONE, mgl.ONE
        self._echo_tex.use(0)
        sp = self._splat_prog
        sp["u_echo"].value = 0
        sp["u_range"].value = float(c.range)
        sp["u_half_fov"].value = math.radians(c.fov) / 2
        sp["u_tan"].value = (math.tan(math.radians(c.fov) / 2), math.tan(math.radians(c.aperture) / 2))
        self._points.render(mode=mgl.POINTS, vertices=ECHO_W * ECHO_H)
        ctx.disable(mgl.BLEND)
        # the ping: beam pattern, speckle, compression
        self._ping_fbo.use()
        self._ping_fbo.viewport = (0, 0, c.beams, c.bins)
        self._sum_tex.use(0)
        pp = self._ping_prog
        pp["u_sum"].value = 0
        pp["u_gain"].value = float(c.gain)
        pp["u_ping"].value = float(self.pings % 4096)
        pp["u_seed"].value = float(c.seed % 1000)
        # a flat target filling one bin at normal incidence gives about 1 (pixels per bin)
        pp["u_norm"].value = float(c.beams * c.bins) / float(ECHO_W * ECHO_H) * 4.0
        self._ping_quad.render()
        self.pings += 1

    def read_image(self) -> np.ndarray:
        """The last ping as an array (bins, beams), 0..1; row 0 the nearest range, column 0 port."""
        c = self.config
        data = np.frombuffer(self._ping_tex.read(), dtype="f4").reshape(c.bins, c.beams)
        self.image = data.copy()
        return self.image

    def read_sum(self) -> np.ndarray:
        """The beamformed echo energy of the last ping (bins, beams), before speckle and compression."""
        c = self.config
        return np.frombuffer(self._sum_tex.read(), dtype="f4").reshape(c.bins, c.beams).copy()

    # -- the display ----------------------------------------------------------------------------
    def draw(self, fbo, viewport, eta, now: float | None = None) -> None:
        """Ping when one is due (``rate``; always without ``now``), then draw the fan into
        ``viewport`` (x, y, w, h, GL-style from the bottom left) of ``fbo``."""
        c = self.config
        if now is None or self._last_ping is None or now - self._last_ping >= 1.0 / c.rate or now < self._last_ping:
            self.ping(eta)
            self._last_ping = now
        x, y, w, h = viewport
        pinged = self._shown != self.pings
        if (x, y) == (0, 0) and tuple(fbo.size) == (w, h):
            # the fan changes with a ping only: drawn once into a picture of its own, copied each frame
            if self._picture is None or self._picture[0].size != (w, h):
                self._release_picture()
                tex = self.ctx.texture((w, h), 4)
                self._picture = (tex, self.ctx.framebuffer(color_attachments=[tex]))
                pinged = True
            if pinged:
                self._draw_fan(self._picture[1], (0, 0, w, h))
                self._shown = self.pings
            # the picture's fan onto the frame: its bounding box texel for texel, the rest cleared
            # (cheaper on a software rasterizer than a blit of the whole frame)
            fbo.use()
            fbo.viewport = viewport
            fbo.clear(*BACKGROUND, 1.0, viewport=viewport)
            fbo.viewport = self._fan_box((w, h))
            self.ctx.disable(self._mgl.DEPTH_TEST | self._mgl.BLEND | self._mgl.CULL_FACE)
            self._picture[0].use(0)
            self._copy_prog["u_picture"].value = 0
            self._copy_quad.render()
            fbo.viewport = viewport
            return
        self._draw_fan(fbo, viewport)

    def _draw_fan(self, fbo, viewport) -> None:
        x, y, w, h = viewport
        fbo.use()
        fbo.viewport = viewport
        fbo.clear(*BACKGROUND, 1.0, viewport=viewport)
        mgl = self._mgl
        self.ctx.disable(mgl.DEPTH_TEST | mgl.BLEND | mgl.CULL_FACE)
        fan = self._fan_for((w, h))
        self._ping_tex.use(0)
        self._palette.use(1)
        self._fan_prog["u_image"].value = 0
        self._fan_prog["u_palette"].value = 1
        fan[1].render(vertices=fan[3])
        self._line_prog["u_color"].value = GRID_COLOR
        fan[4].render(mode=mgl.LINES, vertices=fan[6])

    def _fan_box(self, size) -> tuple[int, int, int, int]:
        """The fan's bounding box in a view of ``size``, GL-style (x, y from the bottom, w, h)."""
        w, h = size
        (ox, oy), radius = fan_geometry(w, h, self.config.fov)
        half = min(math.radians(self.config.fov) / 2, math.pi / 2)
        x0 = max(0, int(ox - radius * math.sin(half)) - 2)
        x1 = min(w, int(math.ceil(ox + radius * math.sin(half))) + 2)
        y0 = max(0, int(h - oy) - 2)
        y1 = min(h, int(math.ceil(h - oy + radius)) + 2)
        return x0, y0, max(1, x1 - x0), max(1, y1 - y0)

    def _release_picture(self) -> None:
        if self._picture is not None:
            self._picture[1].release()
            self._picture[0].release()
            self._picture = None

    def _fan_for(self, size):
        """The fan's mesh and grid for a view of ``size`` (made again when the size changes)."""
        if self._fan is None or self._fan[0] != size:
            if self._fan is not None:
                for obj in self._fan[1:]:
                    if hasattr(obj, "release"):
                        obj.release()
            tris, _, _ = fan_mesh(size, self.config.fov)
            lines = grid_lines(size, self.config.fov, self.config.range)
            tvbo, lvbo = self.ctx.buffer(tris.tobytes()), self.ctx.buffer(lines.tobytes())
            self._fan = (size, self.ctx.vertex_array(self._fan_prog, [(tvbo, "2f 2f", "in_pos", "in_uv")]), tvbo,
                         len(tris), self.ctx.vertex_array(self._line_prog, [(lvbo, "2f", "in_pos")]), lvbo,
                         len(lines))
        return self._fan

    def pixel_of(self, rng: float, bearing_deg: float, size: tuple[int, int]) -> tuple[float, float]:
        """Where (column, row from the top) a return at slant range ``rng`` and ``bearing_deg``
        (+ starboard) is drawn in a view of ``size``."""
        (ox, oy), radius = fan_geometry(size[0], size[1], self.config.fov)
        b = math.radians(bearing_deg)
        k = rng / self.config.range * radius
        return ox + k * math.sin(b), oy - k * math.cos(b)

    def labels(self, size: tuple[int, int]) -> list[tuple[str, tuple[float, float]]]:
        """Texts for the HUD: each range ring's metres at the fan's port edge."""
        c = self.config
        out = []
        ring = RING_STEP
        while ring <= c.range + 1e-9:
            x, y = self.pixel_of(ring, -c.fov / 2, size)
            out.append((f"{ring:g} m", (x - 34, y - 8)))
            ring += RING_STEP
        return out

    def release(self) -> None:
        for obj in (self._echo_fbo, self._echo_tex, self._echo_depth, self._sum_fbo, self._sum_tex,
                    self._ping_fbo, self._ping_tex, self._quad_vbo, self._plane_vbo, self._palette):
            obj.release()
        if self._fan is not None:
            for obj in self._fan[1:]:
                if hasattr(obj, "release"):
                    obj.release()
        self._release_picture()
