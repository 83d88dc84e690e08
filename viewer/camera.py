"""Camera math for the viewer: NED world, OpenGL eye space, orbit and front cameras.

Usage::

    cam = orbit_camera(eta, angle_deg=45.0, height=-3.0, aspect=16 / 9)
    clip = cam.proj @ cam.view @ [x, y, z, 1]      # NED point -> clip space

The whole scene (ROV, seabed, water surface, platform) is kept in the NED
world frame of thesis §2.1 (x north, y east, z down) and the ROV model in its
body frame (z down, as §3.2.1 recommends for the CAD axes).  The one and only
change of axes to OpenGL's convention (x right, y up, z towards the viewer) is
:data:`NED_TO_GL`, applied in :func:`view_matrix`; nothing else in the viewer
converts axes.

Orbit camera (thesis §3.3, §3.6.1, App. C.2): the eye sits
``r = sqrt(18)`` m from the ROV's centre in the XY plane at the angle
``eye_angle`` and at the height offset ``eye_z`` (NED, negative = above)::

    eye_x = -r cos(eye_angle),  eye_y = r sin(eye_angle),  eye_z = height

(default angle 45 deg, height -3 m: eye offset (-3, 3, -3)), with an
orthographic projection.  Front camera (§3.6.1, Fig. 3.40b): a perspective
view from the ROV's front camera, rigidly attached to the body.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..runner.thesis.reference_model import Rzyx  # body -> NED rotation J1(eta2), thesis eq. 2.4

#: Orbit radius in the XY plane, thesis §3.6.1: sqrt(18) ~= 4.2426 m.
ORBIT_RADIUS = math.sqrt(18.0)
#: Default orbit angle [deg] and height offset [m, NED] (App. C.2 reset values).
ORBIT_ANGLE_DEG = 45.0
ORBIT_HEIGHT = -3.0
#: Half the height of the orthographic view volume [m] at zoom 1.
ORTHO_HALF_HEIGHT = 1.5
#: Front camera: position in the body frame [m], vertical field of view [deg].
FRONT_CAMERA_POSITION = (0.58, 0.0, 0.02)
FRONT_CAMERA_FOVY_DEG = 60.0
NEAR, FAR = 0.05, 250.0

#: The single NED -> OpenGL change of axes: GL x = east, GL y = up (-z_NED),
#: GL z = south (-x_NED).  A proper rotation (det = +1).
NED_TO_GL = np.array([[0.0, 1.0, 0.0, 0.0],
                      [0.0, 0.0, -1.0, 0.0],
                      [-1.0, 0.0, 0.0, 0.0],
                      [0.0, 0.0, 0.0, 1.0]])


def model_matrix(eta) -> np.ndarray:
    """4x4 body -> NED transform for eta = (x, y, z, phi, theta, psi)."""
    m = np.eye(4)
    m[:3, :3] = Rzyx(eta[3], eta[4], eta[5])
    m[:3, 3] = eta[:3]
    return m


def _normalize(v: np.ndarray) -> np.ndarray:
    n = float(np.linalg.norm(v))
    if not n > 1e-12:
        raise ValueError("degenerate camera: zero-length direction")
    return v / n


def look_at_gl(eye, target, up) -> np.ndarray:
    """gluLookAt: GL world -> eye space (camera looks down -z, y up)."""
    eye = np.asarray(eye, float)
    f = _normalize(np.asarray(target, float) - eye)
    up = np.asarray(up, float)
    if abs(float(np.dot(_normalize(up), f))) > 0.9999:  # looking straight along up
        up = np.array([0.0, 0.0, -1.0]) if abs(f[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    s = _normalize(np.cross(f, up))
    u = np.cross(s, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u, -f
    m[:3, 3] = -m[:3, :3] @ eye
    return m


def view_matrix(eye_ned, target_ned, up_ned=(0.0, 0.0, -1.0)) -> np.ndarray:
    """NED world -> OpenGL eye space; the only place the axes are converted."""
    c = NED_TO_GL[:3, :3]
    return look_at_gl(c @ np.asarray(eye_ned, float), c @ np.asarray(target_ned, float),
                      c @ np.asarray(up_ned, float)) @ NED_TO_GL


def ortho(half_width: float, half_height: float, near: float, far: float) -> np.ndarray:
    """glOrtho(-w, w, -h, h, near, far)."""
    m = np.eye(4)
    m[0, 0] = 1.0 / half_width
    m[1, 1] = 1.0 / half_height
    m[2, 2] = -2.0 / (far - near)
    m[2, 3] = -(far + near) / (far - near)
    return m


def perspective(fovy_deg: float, aspect: float, near: float, far: float) -> np.ndarray:
    """gluPerspective(fovy, aspect, near, far)."""
    f = 1.0 / math.tan(math.radians(fovy_deg) / 2.0)
    m = np.zeros((4, 4))
    m[0, 0] = f / aspect
    m[1, 1] = f
    m[2, 2] = (far + near) / (near - far)
    m[2, 3] = 2.0 * far * near / (near - far)
    m[3, 2] = -1.0
    return m


@dataclass
class Camera:
    """A ready camera: NED eye position, view and projection matrices."""

    eye: np.ndarray
    view: np.ndarray
    proj: np.ndarray
    orthographic: bool

    def project(self, point_ned, width: int, height: int) -> tuple[float, float]:
        """Pixel (column, row from the top) of a NED point in a width x height viewport."""
        clip = self.proj @ self.view @ np.append(np.asarray(point_ned, float), 1.0)
        ndc = clip[:3] / clip[3]
        return (ndc[0] + 1.0) * 0.5 * width, (1.0 - ndc[1]) * 0.5 * height


def orbit_eye(center, angle_deg: float, height: float, radius: float = ORBIT_RADIUS) -> np.ndarray:
    """Orbit eye position in NED, thesis App. C.2 (eye_x = -r cos a, eye_y = r sin a)."""
    a = math.radians(angle_deg)
    return np.asarray(center, float) + np.array([-radius * math.cos(a), radius * math.sin(a), height])


def orbit_camera(center, angle_deg: float = ORBIT_ANGLE_DEG, height: float = ORBIT_HEIGHT,
                 aspect: float = 16 / 9, zoom: float = 1.0) -> Camera:
    """Orthographic orbit camera looking at `center` (NED, usually the ROV's position)."""
    center = np.asarray(center, float)[:3]
    eye = orbit_eye(center, angle_deg, height)
    hh = ORTHO_HALF_HEIGHT / max(zoom, 1e-3)
    return Camera(eye, view_matrix(eye, center), ortho(hh * aspect, hh, NEAR, FAR), True)


def front_camera(eta, aspect: float = 16 / 9, fovy_deg: float = FRONT_CAMERA_FOVY_DEG) -> Camera:
    """Perspective camera on the ROV's nose looking along body x, body -z up."""
    m = model_matrix(eta)
    r = m[:3, :3]
    eye = m[:3, 3] + r @ np.asarray(FRONT_CAMERA_POSITION)
    view = view_matrix(eye, eye + r[:, 0], -r[:, 2])
    return Camera(eye, view, perspective(fovy_deg, aspect, NEAR, FAR), False)


def gl_bytes(m: np.ndarray) -> bytes:
    """A row-major numpy 4x4 as the column-major float32 bytes GLSL expects."""
    return np.ascontiguousarray(m.T, dtype="f4").tobytes()
