"""The 3D scene drawn with moderngl: ROV, seabed, water surface, optional oil platform.

Usage::

    scene = Scene(ctx, SceneConfig(seabed_depth=30.0, platform=True))
    scene.draw(camera, eta, fbo, viewport=(0, 0, 1280, 720))

Thesis mapping:

* §3.2.1/§3.2.7: the ROV is two OBJ parts drawn in one colour each, frame
  yellow and thrusters black (``viewer/assets``), loaded with normals.
* §3.2.2: one directional white light, position vector (1, 1, -1, 0) taken in
  NED (from the north-east, above); material ambient 0.2-ish, diffuse 0.8,
  specular with shininess 25, colour tracking ambient and diffuse
  (``GL.ColorMaterial``).  Underwater the light weakens with the fragment's
  depth (exp(-z / 40 m), an assumption of this viewer).
* §3.2.3: a sand texture tiled over the seabed plane at ``seabed_depth``.
* §3.2.4: the sea surface at z = 0, drawn from both sides (the thesis' second,
  opposite polygon) and blended with alpha 0.9 (SrcAlpha, OneMinusSrcAlpha).  The
  orthographic orbit view of a submerged ROV is an underwater view even when its eye
  (3 m above the ROV) is above the surface: the surface is then not drawn and the fog is
  that of the water.  (Drawn, it covered the ROV with 0.9 alpha, and the image plane of the
  orthographic camera cut the surface: a hard seam across the picture, sky above it.)
* A red arrow on the foam and a red front edge mark the bow (``rov_bow.obj``); exercise
  markers (gates, buoys, the landing pad, the stand-off ring: :mod:`kaxan.viewer.markers`).
* Contacts: a red disc on the sand where the ROV touched the seabed, a red ball where it
  touched a leg (:meth:`Scene.set_contacts`, :func:`kaxan.viewer.markers.contact_meshes`).
* §3.2.5: linear fog, colour (0, 0, 0.3), start 25 m, end 50 m.  The thesis'
  fog is fixed; here it thickens with the camera's depth d:
  start, end = (25, 50) / (1 + d / 25 m) and the colour darkens as
  (0, 0, 0.3) * exp(-d / 80 m)  (:func:`fog_params`).  At the surface the
  thesis values hold exactly.  An instructor's fog (:attr:`Scene.fog_distance`, m), else the
  scenario's (``[viewer] fog``: turbid water, :attr:`SceneConfig.fog_distance`) replaces the
  distances: opaque at that distance, starting at half of it.
* §3.6.1 "Buildings": the oil platform of Fig. 3.3 (optional).
* The umbilical of a ``kaxan run --system`` run: an orange tube through the stream's tether
  points from a float at the surface end to the ROV (:mod:`kaxan.viewer.tether`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import camera as cam
from .objloader import load_obj

ASSETS = Path(__file__).resolve().parent / "assets"

YELLOW = (1.0, 0.85, 0.0)
BLACK = (0.06, 0.06, 0.06)
PLATFORM_GREY = (0.55, 0.55, 0.5)
SKY = (0.55, 0.75, 0.95)

FOG_START, FOG_END = 25.0, 50.0          # thesis §3.2.5
FOG_COLOR = (0.0, 0.0, 0.3)              # thesis §3.2.5
FOG_DEPTH_SCALE = 25.0                   # m: fog distances halve at 25 m depth
FOG_DARKEN_SCALE = 80.0                  # m: fog colour e-folding depth
LIGHT_DEPTH_SCALE = 40.0                 # m: light e-folding depth
LIGHT_DIRECTION_NED = (1.0, 1.0, -1.0)   # thesis §3.2.2 Light0 position (w = 0)
SURFACE_ALPHA = 0.9                      # thesis §3.2.4
BOW_RED = (0.9, 0.08, 0.05)
#: the ROV counts as submerged (underwater orbit view) below this depth of its CG [m]
SUBMERGED_DEPTH = 0.3
#: the orbit camera's image plane reaches this far from its eye (ORTHO_HALF_HEIGHT at zoom 1,
#: wider windows more): closer to the surface it is not drawn in an underwater orbit view [m]
SURFACE_CLEARANCE = 3.0


def fog_params(depth: float) -> tuple[float, float, tuple[float, float, float]]:
    """(start, end, colour) of the linear fog for a camera at `depth` m (see module docstring)."""
    d = max(float(depth), 0.0)
    s = 1.0 / (1.0 + d / FOG_DEPTH_SCALE)
    k = math.exp(-d / FOG_DARKEN_SCALE)
    return FOG_START * s, FOG_END * s, tuple(c * k for c in FOG_COLOR)


def _site() -> dict:
    from ..runner.formats.scenario import site_defaults

    return site_defaults()


@dataclass
class SceneConfig:
    """What the scene contains."""

    # the site's defaults are the vehicle FMU's start values (formats.scenario.site_defaults)
    seabed_depth: float = field(default_factory=lambda: _site()["seabed_depth"])  # m, NED z of the sea bottom
    platform: bool = field(default_factory=lambda: _site()["platform"])  # the oil platform (thesis "Buildings")
    platform_position: tuple[float, float] = field(          # NED x, y of its centre [m]
        default_factory=lambda: (_site()["platform_x"], _site()["platform_y"]))
    sand_tile: float = 2.0           # m per repetition of the sand texture
    sea_tile: float = 8.0            # m per repetition of the sea texture
    plane_extent: float = 200.0      # half-size of the seabed / surface planes [m]
    markers: tuple = ()              # exercise markers (kaxan.viewer.markers)
    fog_distance: float | None = None  # m: the scenario's visibility ([viewer] fog; None: the thesis' fog)
    sonar_range: float = 30.0        # m: the sonar view's range ([viewer] sonar_range)
    sonar_fov: float = 90.0          # deg: its width ([viewer] sonar_fov)

    def __post_init__(self):
        if not (math.isfinite(self.seabed_depth) and self.seabed_depth > 0):
            raise ValueError(f"seabed depth must be a positive number of metres, got {self.seabed_depth}")


_COMMON = """
uniform vec3 u_fog_color;
uniform float u_fog_start;
uniform float u_fog_end;
vec3 fogged(vec3 c, vec3 eye_pos) {
    float f = clamp((u_fog_end - length(eye_pos)) / (u_fog_end - u_fog_start), 0.0, 1.0);
    return mix(u_fog_color, c, f);
}
float light_at(float z) { return 0.3 + 0.7 * exp(-max(z, 0.0) / %(light_scale)f); }
""" % {"light_scale": LIGHT_DEPTH_SCALE}

LIT_VS = """
#version 330
uniform mat4 u_model;
uniform mat4 u_view;
uniform mat4 u_proj;
in vec3 in_pos;
in vec3 in_normal;
out vec3 v_eye;
out vec3 v_normal;
out float v_z;
void main() {
    vec4 w = u_model * vec4(in_pos, 1.0);
    vec4 e = u_view * w;
    v_eye = e.xyz;
    v_z = w.z;
    v_normal = mat3(u_view) * mat3(u_model) * in_normal;
    gl_Position = u_proj * e;
}
"""

LIT_FS = """
#version 330
uniform vec3 u_color;
uniform vec3 u_light_eye;   // unit vector towards the light, eye space
uniform bool u_ortho;
in vec3 v_eye;
in vec3 v_normal;
in float v_z;
out vec4 f_color;
""" + _COMMON + """
void main() {
    vec3 n = normalize(v_normal);
    if (!gl_FrontFacing) n = -n;
    vec3 view_dir = u_ortho ? vec3(0.0, 0.0, 1.0) : normalize(-v_eye);
    float k = light_at(v_z);
    float diff = max(dot(n, u_light_eye), 0.0);
    float spec = diff > 0.0 ? pow(max(dot(reflect(-u_light_eye, n), view_dir), 0.0), 25.0) : 0.0;
    vec3 c = k * (u_color * (0.35 + 0.8 * diff) + vec3(0.5 * spec));
    f_color = vec4(fogged(c, v_eye), 1.0);
}
"""

PLANE_VS = """
#version 330
uniform mat4 u_model;
uniform mat4 u_view;
uniform mat4 u_proj;
uniform float u_tile;
in vec2 in_pos;
out vec3 v_eye;
out vec2 v_uv;
void main() {
    vec4 w = u_model * vec4(in_pos, 0.0, 1.0);
    vec4 e = u_view * w;
    v_eye = e.xyz;
    v_uv = w.xy / u_tile;
    gl_Position = u_proj * e;
}
"""

PLANE_FS = """
#version 330
uniform sampler2D u_texture;
uniform float u_alpha;
uniform float u_brightness;
in vec3 v_eye;
in vec2 v_uv;
out vec4 f_color;
""" + _COMMON + """
void main() {
    if (length(v_eye) >= u_fog_end) { f_color = vec4(u_fog_color, u_alpha); return; }
    vec3 c = texture(u_texture, v_uv).rgb * u_brightness;  // light_at(z) of the plane folded in
    f_color = vec4(fogged(c, v_eye), u_alpha);
}
"""


class Scene:
    """GPU resources of the scene and its draw call."""

    def __init__(self, ctx, config: SceneConfig | None = None):
        import moderngl

        from . import textures

        self.ctx = ctx
        self.config = config or SceneConfig()
        self._lit = ctx.program(vertex_shader=LIT_VS, fragment_shader=LIT_FS)
        self._plane = ctx.program(vertex_shader=PLANE_VS, fragment_shader=PLANE_FS)
        self.rov_parts = [(self._mesh_vao(ASSETS / "rov_frame.obj"), YELLOW),
                          (self._mesh_vao(ASSETS / "rov_thrusters.obj"), BLACK),
                          (self._mesh_vao(ASSETS / "rov_bow.obj"), BOW_RED)]
        self._markers = []
        self._contacts = []
        self._contact_key = ()
        self.fog_distance = None          # m: an instructor's fog (None: the thesis' fog)
        self.set_config(self.config)
        from .markers import sphere
        from .objloader import Mesh
        from .tether import TUBE_SIDES

        self._tube_vbo = ctx.buffer(reserve=6 * TUBE_SIDES * 24 * 4 * 64, dynamic=True)
        self._tube = ctx.vertex_array(self._lit, [(self._tube_vbo, "3f 3f", "in_pos", "in_normal")])
        self._tube_vertices = 0
        self._float = self._mesh_vao(Mesh(*(a.astype("f4") for a in sphere((0.0, 0.0, 0.0), 1.0))))
        self._platform = self._mesh_vao(ASSETS / "platform.obj")
        quad = np.array([-1, -1, 1, -1, 1, 1, -1, -1, 1, 1, -1, 1], dtype="f4")
        self._quad = ctx.vertex_array(self._plane, [(ctx.buffer(quad.tobytes()), "2f", "in_pos")])
        self._sand = self._texture(textures.sand(256))
        self._sea = self._texture(textures.sea(256))
        self._moderngl = moderngl

    def _mesh_vao(self, path_or_mesh):
        mesh = load_obj(path_or_mesh) if not hasattr(path_or_mesh, "interleaved") else path_or_mesh
        vbo = self.ctx.buffer(mesh.interleaved().tobytes())
        vao = self.ctx.vertex_array(self._lit, [(vbo, "3f 3f", "in_pos", "in_normal")])
        vao._kaxan_vbo = vbo
        return vao

    def set_config(self, config: SceneConfig) -> None:
        """Show another scene (another exercise): seabed, platform, markers."""
        from .markers import marker_meshes
        for vao, _ in self._markers:
            vao._kaxan_vbo.release()
            vao.release()
        self.config = config
        self._markers = [(self._mesh_vao(mesh), colour)
                         for mesh, colour in marker_meshes(config.markers, config.seabed_depth)]

    def set_contacts(self, marks) -> None:
        """Show these contact marks ([t, obstacle, x, y, z] each); rebuilt only when they change."""
        from .markers import contact_meshes
        key = tuple(tuple(m) for m in marks)
        if key == self._contact_key:
            return
        self._contact_key = key
        for vao, _ in self._contacts:
            vao._kaxan_vbo.release()
            vao.release()
        self._contacts = [(self._mesh_vao(mesh), colour)
                          for mesh, colour in contact_meshes(marks, self.config.seabed_depth)]

    def _texture(self, rgb: np.ndarray):
        import moderngl
        tex = self.ctx.texture((rgb.shape[1], rgb.shape[0]), 3, np.ascontiguousarray(rgb).tobytes())
        tex.repeat_x = tex.repeat_y = True
        tex.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
        tex.build_mipmaps()   # no anisotropic filtering: llvmpipe pays ~20x for it
        return tex

    def _draw_plane(self, cx, cy, z, eye_z, fog_end, tile, alpha) -> None:
        """Horizontal textured plane at depth z around (cx, cy).

        Beyond the fog's end a fragment is exactly the clear colour, so the
        plane only needs to reach fog_end from the eye (software rasterizers
        pay per covered pixel): it is cut to that radius, or skipped.
        """
        dz = abs(z - eye_z)
        if dz >= fog_end:
            return
        ext = min(self.config.plane_extent, math.sqrt(fog_end ** 2 - dz ** 2) + 1.0)
        plane = np.diag([ext, ext, 1.0, 1.0])
        plane[:3, 3] = (cx, cy, z)
        self._plane["u_model"].write(cam.gl_bytes(plane))
        self._plane["u_tile"].value = tile
        self._plane["u_alpha"].value = alpha
        self._plane["u_brightness"].value = 0.3 + 0.7 * math.exp(-max(z, 0.0) / LIGHT_DEPTH_SCALE)
        self._quad.render()

    @staticmethod
    def underwater_view(camera: cam.Camera, eta) -> bool:
        """True when the picture is an underwater one: the eye is under the surface, or the
        orthographic orbit camera looks at a submerged ROV (module docstring)."""
        return camera.eye[2] >= 0.0 or (camera.orthographic and eta[2] > SUBMERGED_DEPTH)

    def clear_color(self, camera: cam.Camera, eta=None) -> tuple[float, float, float]:
        """Background: sky above the surface, otherwise the fog colour at the camera's depth."""
        above = camera.eye[2] < 0.0 if eta is None else not self.underwater_view(camera, eta)
        if above:
            return SKY
        return fog_params(max(camera.eye[2], 0.0))[2]

    def set_tether(self, points) -> None:
        """The umbilical to draw from now on: NED points, surface end first (None: none)."""
        from .tether import tube_mesh

        self._tether_top = None
        self._tube_vertices = 0
        if points is None or len(points) < 2:
            return
        positions, normals = tube_mesh(points)
        data = np.hstack([positions, normals]).astype("f4").tobytes()
        if len(data) > self._tube_vbo.size:
            self._tube_vbo.orphan(len(data) * 2)
        self._tube_vbo.write(data)
        self._tube_vertices = len(positions)
        self._tether_top = tuple(float(c) for c in points[0])

    def draw(self, camera: cam.Camera, eta, fbo, viewport: tuple[int, int, int, int]) -> None:
        """Draw the scene for `camera` with the ROV at `eta` into `viewport` of `fbo`."""
        mgl = self._moderngl
        ctx = self.ctx
        fbo.use()
        fbo.viewport = viewport
        under = self.underwater_view(camera, eta)
        fbo.clear(*self.clear_color(camera, eta), 1.0, depth=1.0, viewport=viewport)
        start, end, color = fog_params(max(camera.eye[2], 0.0))
        fog = self.fog_distance if self.fog_distance is not None else self.config.fog_distance
        if fog is not None:                  # an instructor's, else the scenario's turbid water
            end = float(fog)
            start = 0.5 * end
        if not under:  # above water: no underwater fog in the air
            start, end = 1e4, 2e4
        for prog in (self._lit, self._plane):
            prog["u_view"].write(cam.gl_bytes(camera.view))
            prog["u_proj"].write(cam.gl_bytes(camera.proj))
            prog["u_fog_color"].value = color
            prog["u_fog_start"].value = start
            prog["u_fog_end"].value = end
        light = camera.view[:3, :3] @ np.asarray(LIGHT_DIRECTION_NED, float)
        self._lit["u_light_eye"].value = tuple(light / np.linalg.norm(light))
        self._lit["u_ortho"].value = camera.orthographic

        ctx.enable(mgl.DEPTH_TEST | mgl.CULL_FACE)
        ctx.front_face = "ccw"
        m = cam.model_matrix(eta)
        self._lit["u_model"].write(cam.gl_bytes(m))
        for vao, rgb in self.rov_parts:
            self._lit["u_color"].value = rgb
            vao.render()
        if self.config.platform:
            px, py = self.config.platform_position
            self._lit["u_model"].write(cam.gl_bytes(cam.model_matrix((px, py, 0, 0, 0, 0))))
            self._lit["u_color"].value = PLATFORM_GREY
            self._platform.render()
        if self._markers or self._contacts:
            self._lit["u_model"].write(cam.gl_bytes(np.eye(4)))
            ctx.disable(mgl.CULL_FACE)
            for vao, rgb in self._markers + self._contacts:
                self._lit["u_color"].value = rgb
                vao.render()
        if self._tube_vertices:
            from .tether import FLOAT_COLOUR, FLOAT_RADIUS, TETHER_COLOUR

            ctx.enable(mgl.CULL_FACE)
            self._lit["u_model"].write(cam.gl_bytes(np.eye(4)))
            self._lit["u_color"].value = TETHER_COLOUR
            self._tube.render(vertices=self._tube_vertices)
            model = np.diag([FLOAT_RADIUS, FLOAT_RADIUS, FLOAT_RADIUS, 1.0])
            model[:3, 3] = self._tether_top
            self._lit["u_model"].write(cam.gl_bytes(model))
            self._lit["u_color"].value = FLOAT_COLOUR
            self._float.render()

        ctx.disable(mgl.CULL_FACE)
        cx, cy, cz = (float(v) for v in camera.eye)
        self._sand.use(0)
        self._plane["u_texture"].value = 0
        self._draw_plane(cx, cy, self.config.seabed_depth, cz, end, self.config.sand_tile, 1.0)
        if under and camera.orthographic and cz < SURFACE_CLEARANCE:
            # the orbit camera near or above the surface looking at a submerged ROV: its image
            # plane would cut the surface (the seam); underwater, the surface is not in view
            ctx.disable(mgl.DEPTH_TEST)
            return
        self._sea.use(0)
        ctx.enable(mgl.BLEND)
        ctx.blend_func = mgl.SRC_ALPHA, mgl.ONE_MINUS_SRC_ALPHA
        fbo.depth_mask = False
        self._draw_plane(cx, cy, 0.0, cz, end, self.config.sea_tile, SURFACE_ALPHA)
        fbo.depth_mask = True
        ctx.disable(mgl.BLEND | mgl.DEPTH_TEST)
