"""Headless renders of known states, checked by pixels against independently computed cameras.

The orbit eye is 3 m above the ROV, so the ROV is kept deeper than ~5 m:
the orthographic view volume must stay under the (translucent) surface.
The expected pixel positions are computed here from the thesis' camera
description (App. C.2: eye = centre + (-r cos a, r sin a, h), r = sqrt(18),
orthographic; front camera a pinhole on the nose) with a look-at written
directly in NED, not with kaxan.viewer.camera's matrices.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import require_gl_context

from kaxan.runner.formats.stream import FLAG_DEPTH_HOLD, FLAG_HEADING_HOLD, StateMessage

W, H = 320, 180
R_ORBIT = math.sqrt(18.0)   # thesis §3.6.1
ROV_HALF = (0.55, 0.325, 0.25)  # 1.1 x 0.65 x 0.5 m, thesis §2.5


@pytest.fixture(scope="module")
def off():
    from kaxan.viewer.offscreen import Offscreen
    from kaxan.viewer.scene import SceneConfig
    require_gl_context()
    o = Offscreen((W, H), SceneConfig(seabed_depth=20.0))
    yield o
    o.release()


def settings(**kw):
    from kaxan.viewer.render import ViewSettings
    return ViewSettings(**kw)


def yellow_mask(img: np.ndarray) -> np.ndarray:
    r, g, b = (img[..., i].astype(int) for i in range(3))
    return (r > 110) & (g > 80) & (b < 60) & (r - b > 80)


def rot(phi, theta, psi):
    """Rz(psi) Ry(theta) Rx(phi), body -> NED (Fossen)."""
    cx, sx, cy, sy, cz, sz = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi)
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rz @ ry @ rx


def ortho_pixel(points, center, angle_deg, height, half_h=None):
    """Project NED points with the orbit camera, computed in NED (no GL axes)."""
    from kaxan.viewer.camera import ORTHO_HALF_HEIGHT  # the documented view-volume size, a setting
    half_h = half_h or ORTHO_HALF_HEIGHT
    half_w = half_h * W / H
    a = math.radians(angle_deg)
    c = np.asarray(center, float)
    eye = c + np.array([-R_ORBIT * math.cos(a), R_ORBIT * math.sin(a), height])
    f = (c - eye) / np.linalg.norm(c - eye)
    up = np.array([0.0, 0.0, -1.0])       # NED up
    s = np.cross(f, up)
    s /= np.linalg.norm(s)                # screen right
    u = np.cross(s, f)                    # screen up
    d = np.atleast_2d(points) - eye
    cols = (d @ s / half_w + 1) / 2 * W
    rows = (1 - d @ u / half_h) / 2 * H
    return cols, rows


def box_corners(eta):
    r = rot(*eta[3:])
    hx, hy, hz = ROV_HALF
    pts = np.array([[sx * hx, sy * hy, sz * hz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    return pts @ r.T + np.asarray(eta[:3])


def render(off, eta, hud=False, **kw):
    msg = StateMessage(eta=tuple(eta), camera_angle=kw.pop("angle", 45.0), camera_height=kw.pop("height", -3.0),
                       flags=kw.pop("flags", 0), depth_ref=eta[2])
    off.draw(msg, settings(**kw), hud=hud)
    return off.pixels()


def yellow_stats(img):
    m = yellow_mask(img)
    rows, cols = np.nonzero(m)
    assert len(rows) > 50, "the ROV's yellow frame is not visible"
    return cols.mean(), rows.mean(), (cols.min(), cols.max(), rows.min(), rows.max())


def test_rov_centred_in_orbit_view(off):
    eta = (3.0, -2.0, 7.0, 0.0, 0.0, 0.3)
    img = render(off, eta)
    cx, cy, _ = yellow_stats(img)
    col, row = ortho_pixel(eta[:3], eta[:3], 45.0, -3.0)
    assert abs(cx - col[0]) < 8 and abs(cy - row[0]) < 10


@pytest.mark.parametrize("eta", [(0.6, -0.4, 6.0, 0.0, 0.0, 0.0), (-0.5, 0.7, 6.3, 0.0, 0.0, 1.2),
                                 (0.2, 0.9, 5.7, 0.1, -0.1, -2.0)])
def test_rov_where_camera_math_predicts(off, eta):
    center = (0.0, 0.0, 6.0)          # orbit a fixed point so the ROV moves on screen
    img = render(off, eta, orbit_center=center)
    cx, cy, (c0, c1, r0, r1) = yellow_stats(img)
    col, row = ortho_pixel(eta[:3], center, 45.0, -3.0)
    assert abs(cx - col[0]) < 8 and abs(cy - row[0]) < 10
    cols, rows = ortho_pixel(box_corners(eta), center, 45.0, -3.0)
    # the yellow frame lies inside the projected bounding box (2 px for rasterization)
    assert c0 >= cols.min() - 2 and c1 <= cols.max() + 2
    assert r0 >= rows.min() - 2 and r1 <= rows.max() + 2
    # and fills most of it
    assert (c1 - c0) > 0.8 * (cols.max() - cols.min())


def test_rov_moves_with_x_y(off):
    center = (0.0, 0.0, 6.0)
    a = yellow_stats(render(off, (0.0, 0.0, 6.0, 0, 0, 0), orbit_center=center))
    b = yellow_stats(render(off, (0.8, 0.5, 6.0, 0, 0, 0), orbit_center=center))
    pa = ortho_pixel([(0.0, 0.0, 6.0), (0.8, 0.5, 6.0)], center, 45.0, -3.0)
    expected = (pa[0][1] - pa[0][0], pa[1][1] - pa[1][0])
    assert abs((b[0] - a[0]) - expected[0]) < 2.0
    assert abs((b[1] - a[1]) - expected[1]) < 2.0
    assert math.hypot(*expected) > 20   # the move is large on screen


def test_rov_turns_with_psi(off):
    # orbit angle 0: the eye is south of the ROV, so heading north shows the 0.65 m beam,
    # heading east the 1.1 m length across the screen
    widths = []
    for psi in (0.0, math.pi / 2):
        eta = (0.0, 0.0, 6.0, 0.0, 0.0, psi)
        _, _, (c0, c1, _, _) = yellow_stats(render(off, eta, angle=0.0))
        cols, _ = ortho_pixel(box_corners(eta), eta[:3], 0.0, -3.0)
        assert abs((c1 - c0) - (cols.max() - cols.min())) < 4
        widths.append(c1 - c0)
    assert widths[1] > 1.5 * widths[0]


def test_camera_angle_from_stream_turns_view(off):
    eta = (0.0, 0.0, 6.0, 0.0, 0.0, 0.0)
    for angle in (0.0, 90.0):
        _, _, (c0, c1, _, _) = yellow_stats(render(off, eta, angle=angle))
        cols, _ = ortho_pixel(box_corners(eta), eta[:3], angle, -3.0)
        assert abs((c1 - c0) - (cols.max() - cols.min())) < 4


def test_front_camera_sees_platform_leg_where_pinhole_predicts(off):
    """ROV in the middle of the platform jacket looking at one leg, then turned 10 degrees."""
    from kaxan.viewer.camera import FRONT_CAMERA_FOVY_DEG, FRONT_CAMERA_POSITION
    from kaxan.viewer.offscreen import Offscreen
    from kaxan.viewer.scene import SceneConfig
    size = 240
    sq = Offscreen((size, size), SceneConfig(seabed_depth=20.0, platform=True, platform_position=(16.0, 8.0)),
                   ctx=off.ctx)
    f_px = (size / 2) / math.tan(math.radians(FRONT_CAMERA_FOVY_DEG) / 2)
    leg = np.array([22.0, 14.0])           # platform legs at centre +-6 m
    for turn in (0.0, 10.0):
        psi = math.radians(45.0 + turn)
        eta = (16.0, 8.0, 8.0, 0.0, 0.0, psi)
        sq.draw(StateMessage(eta=eta), settings(mode="front"), hud=False)
        img = sq.pixels().astype(int)
        cam = np.asarray(eta[:2]) + FRONT_CAMERA_POSITION[0] * np.array([math.cos(psi), math.sin(psi)])
        d = leg - cam
        fwd = d @ np.array([math.cos(psi), math.sin(psi)])
        right = d @ np.array([-math.sin(psi), math.cos(psi)])
        col = size / 2 + f_px * right / fwd
        half = f_px * 0.6 / fwd              # leg radius 0.6 m
        row = size // 2
        is_leg = lambda c: img[row, int(round(c)), 0] > 25   # noqa: E731  grey leg; water has R = 0
        assert is_leg(col), f"leg expected at column {col:.1f} (turn {turn})"
        assert not is_leg(col - 2 * half) and not is_leg(col + 2 * half)
    assert abs(col - size / 2) > 30


def test_fog_darkens_deep_scene(off):
    from kaxan.viewer.scene import fog_params
    assert fog_params(0.0) == (25.0, 50.0, (0.0, 0.0, 0.3))   # thesis §3.2.5 at the surface
    s_shallow, e_shallow, _ = fog_params(3.0)
    s_deep, e_deep, _ = fog_params(80.0)
    assert s_deep < s_shallow and e_deep < e_shallow           # thicker with depth
    off.frame.scene.config.seabed_depth = 20.0
    shallow = render(off, (0, 0, 3.0, 0, 0, 0), mode="front").mean()
    off.frame.scene.config.seabed_depth = 100.0
    deep = render(off, (0, 0, 80.0, 0, 0, 0), mode="front").mean()
    deep_orbit = render(off, (0, 0, 80.0, 0, 0, 0)).astype(float)
    off.frame.scene.config.seabed_depth = 20.0
    shallow_orbit = render(off, (0, 0, 3.0, 0, 0, 0)).astype(float)
    assert deep < 0.6 * shallow
    assert deep_orbit.mean() < 0.6 * shallow_orbit.mean()
    # the ROV itself is dimmer at depth
    ys = yellow_mask(shallow_orbit.astype(np.uint8))
    assert deep_orbit[ys].mean() < shallow_orbit[ys].mean()


def test_split_view_has_both(off):
    img = render(off, (0, 0, 6.0, 0, 0, 0), mode="split")
    assert yellow_mask(img[:, : W // 2]).sum() > 50            # orbit on the left
    assert yellow_mask(img[:, W // 2:]).sum() == 0             # the front camera does not see its own frame


def test_hud_regions_and_leds(off):
    from kaxan.viewer.hud import LED_OFF, LED_ON, HudInfo, layout
    lay = layout(W * 2, H * 2)
    from kaxan.viewer.offscreen import Offscreen
    big = Offscreen((W * 2, H * 2), ctx=off.ctx)

    def shot(flags, link_ok):
        msg = StateMessage(eta=(0, 0, 5, 0, 0, 0), voltages=(5.0, -5.0, 0.0, 2.5), flags=flags)
        big.draw(msg, settings(), HudInfo(state=msg, link="LIVE" if link_ok else "NO SIGNAL", link_ok=link_ok))
        return big.pixels().astype(int)

    def led(img, key):
        cx, cy, _, _ = lay[key]
        return img[cy - 1:cy + 2, cx - 1:cx + 2].reshape(-1, 3).mean(0)

    def close(c, ref):
        return np.abs(c - np.array(ref)).max() < 40

    img = shot(FLAG_DEPTH_HOLD, True)
    assert close(led(img, "led_depth"), LED_ON) and close(led(img, "led_heading"), LED_OFF)
    img2 = shot(FLAG_HEADING_HOLD, False)
    assert close(led(img2, "led_depth"), LED_OFF) and close(led(img2, "led_heading"), LED_ON)
    for key in ("status", "bars", "link"):
        x, y, w, h = lay[key]
        region = img[y:y + h, x:x + w]
        assert (region.min(axis=2) > 180).sum() > 40, f"no text in HUD panel {key}"
    # link panel: green text when live, red "NO SIGNAL" when not
    x, y, w, h = lay["link"]
    g1 = ((img[y:y + h, x:x + w, 1] > 150) & (img[y:y + h, x:x + w, 0] < 80)).sum()
    r2 = ((img2[y:y + h, x:x + w, 0] > 180) & (img2[y:y + h, x:x + w, 1] < 100)).sum()
    assert g1 > 30 and r2 > 30
    # V1 = +5 V fills the right half of its bar (orange), V2 = -5 V the left half (blue)
    bx, by, bw, bh = lay["bars"]
    bars = img[by:by + bh, bx:bx + bw]
    orange = (bars[..., 0] > 200) & (bars[..., 1] > 100) & (bars[..., 2] < 60)
    blue = (bars[..., 2] > 200) & (bars[..., 0] < 60)
    rows_o = np.nonzero(orange.any(axis=1))[0]
    rows_b = np.nonzero(blue.any(axis=1))[0]
    assert rows_o.min() < rows_b.min()                       # V1 row above V2 row
    big.fbo.release()


def test_half_resolution_rendering_matches(off):
    """render_scale 0.5 (the window's default on llvmpipe) puts the ROV where full resolution does."""
    from kaxan.viewer.offscreen import Offscreen
    half = Offscreen((W, H), ctx=off.ctx, render_scale=0.5)
    eta = (0.6, -0.4, 6.0, 0.0, 0.0, 0.4)
    full = yellow_stats(render(off, eta, orbit_center=(0.0, 0.0, 6.0)))
    low = yellow_stats(render(half, eta, orbit_center=(0.0, 0.0, 6.0)))
    assert abs(full[0] - low[0]) < 2 and abs(full[1] - low[1]) < 2
    half.fbo.release()
