"""The viewer draws the tether (issue 16): the tube through the stream's points, the HUD's
tether panel, the live interpolation and the replay of a tether run.

References: geometry (the tube's rings lie at its radius around the polyline, outward
normals); the recorded telemetry itself (the replay's points at a row's time are that row's);
pixel colours of an offscreen frame (orange where the cable runs, none without it)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import require_gl_context

from kaxan.runner.formats.stream import StateMessage, TetherMessage

POINTS = tuple((-10.0 + 1.03 * i, 0.1 * i, 4.75 * i / 10 + 0.8 * math.sin(math.pi * i / 10)) for i in range(11))


def test_the_tube_surrounds_the_polyline_at_its_radius_with_outward_normals():
    from kaxan.viewer.tether import TUBE_RADIUS, TUBE_SIDES, tube_mesh

    positions, normals = tube_mesh(POINTS)
    assert positions.shape == (6 * TUBE_SIDES * 10, 3) == normals.shape
    p = np.asarray(POINTS)
    # every vertex is TUBE_RADIUS from the cable's polyline, in the direction of its normal
    for q, n in zip(positions[::7], normals[::7]):
        d = [np.linalg.norm(np.cross(b - a, a - q)) / np.linalg.norm(b - a) for a, b in zip(p, p[1:])]
        assert min(d) < TUBE_RADIUS * 1.05
        assert np.linalg.norm(n) == pytest.approx(1.0, abs=1e-5)
    tri = positions.reshape(-1, 3, 3)
    face = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    assert np.all(np.sum(face * normals.reshape(-1, 3, 3).mean(axis=1), axis=1) > 0)   # outward
    assert tube_mesh([(0, 0, 0)])[0].shape == (0, 3)                   # nothing to draw
    assert tube_mesh([(0, 0, 0), (0, 0, 0), (0, 0, 1)])[0].shape == (6 * TUBE_SIDES, 3)


def test_live_interpolation_carries_the_tether_and_keeps_it_when_a_datagram_is_lost():
    from kaxan.viewer.live import LiveSource, interpolate

    a = StateMessage(seq=1, t=1.0, wall_time=1.0, tether=TetherMessage(t=1.0, paid_out=15.0, tension_rov=10.0,
                                                                       points=((0, 0, 0), (1, 0, 2))))
    b = StateMessage(seq=2, t=2.0, wall_time=2.0, tether=TetherMessage(t=2.0, paid_out=16.0, tension_rov=30.0,
                                                                       points=((0, 0, 0), (3, 0, 4))))
    mid = interpolate(a, b, 0.25)
    assert mid.tether.paid_out == 15.25 and mid.tether.tension_rov == 15.0
    assert mid.tether.points[1] == (1.5, 0.0, 2.5)

    class Receiver:
        address = ("127.0.0.1", 0)
        received = rejected = 0

        def poll(self):
            return []

    source = LiveSource(Receiver())
    source.add(a, 10.0)
    source.add(StateMessage(seq=2, t=2.0, wall_time=2.0), 11.0)        # its tether datagram lost
    assert source.samples[-1][1].tether is a.tether


def test_the_hud_tether_panel_keeps_its_texts_inside_and_warns_when_taut():
    pytest.importorskip("pygame")
    from kaxan.viewer.hud import PANELS, Hud, HudInfo, layout
    from kaxan.viewer.offscreen import create_context

    assert "tether" in PANELS           # so tests/test_trainee_hud.py's no-overlap check covers it
    require_gl_context()
    ctx = create_context()
    try:
        for size in ((640, 480), (800, 600), (1280, 720), (1920, 1080), (700, 800)):
            hud = Hud(ctx, size)
            for distance, word in ((12.6, "12.6 m apart"), (14.9, "TAUT")):
                msg = StateMessage(eta=(0, 0, 5, 0, 0, 0), tether=TetherMessage(
                    paid_out=15.0, distance=distance, tension_top=1234.0, tension_rov=98765.0, points=POINTS))
                hud.render_surface(HudInfo(state=msg, link="LIVE", link_ok=True))
                x, y, w, h = layout(*size)["tether"]
                texts = [(r, t) for (p, r), (_, t) in zip(hud.text_rects, hud.last_texts) if p == "tether"]
                assert texts, size
                for r, _ in texts:
                    assert x <= r.left and r.right <= x + w and y <= r.top and r.bottom <= y + h, (size, r)
                words = " ".join(t for _, t in texts)
                assert word in words and "15.0 m out" in words and "1234 N top" in words
        hud.render_surface(HudInfo(state=StateMessage(), link="LIVE", link_ok=True))
        assert not [p for p, _ in hud.text_rects if p == "tether"]        # no tether, no panel
    finally:
        ctx.release()


def _orange(img: np.ndarray) -> int:
    r, g, b = (img[..., k].astype(int) for k in range(3))
    return int(((r > 120) & (r > 1.6 * g) & (g > 25) & (b < 0.5 * g + 10)).sum())


def test_an_offscreen_frame_shows_the_cable_where_its_points_are():
    from kaxan.viewer.offscreen import Offscreen
    from kaxan.viewer.render import ViewSettings
    from kaxan.viewer.scene import SceneConfig

    require_gl_context()
    off = Offscreen((480, 270), SceneConfig())
    try:
        view = ViewSettings(zoom=0.25, orbit_center=(-5.0, 0.0, 2.5))
        base = StateMessage(eta=(0.3, 0.0, 5.0, 0.0, 0.0, 0.0))
        with_tether = StateMessage(eta=base.eta, tether=TetherMessage(paid_out=15, distance=11, points=POINTS))
        off.draw(base, view, hud=False)
        without = off.pixels().copy()
        off.draw(with_tether, view, hud=False)
        drawn = off.pixels().copy()
    finally:
        off.release()
    assert _orange(without) == 0
    # about 230 px long on screen (22.5 px/m at this zoom), 1-2 px wide: at least half of it orange
    assert _orange(drawn) > 115
    changed = np.any(drawn != without, axis=-1)
    cols = np.flatnonzero(changed.any(axis=0))
    assert cols.max() - cols.min() > 0.3 * drawn.shape[1]   # it spans the picture, not one spot


def test_a_replay_of_a_tether_run_draws_the_recorded_cable(tmp_path):
    from kaxan.runner.formats.telemetry import COLUMNS, TelemetryWriter, tether_columns
    from kaxan.viewer.replay import Replay

    csv = tmp_path / "run.csv"
    columns = COLUMNS + tether_columns(len(POINTS))
    with TelemetryWriter(csv, columns=columns) as tel:
        for k in range(3):
            row = {c: 0.0 for c in COLUMNS if c != "event"}
            row.update(time=k * 0.5, x=0.3 * k, z=5.0, event="")
            row.update({"tether.paid_out": 15.0 + k, "tether.tension_top": 1.0, "tether.tension_rov": 2.0 * k,
                        "tether.distance": 11.0})
            for i, (x, y, z) in enumerate(POINTS):
                row.update({f"tether.x{i}": x + k, f"tether.y{i}": y, f"tether.z{i}": z})
            tel.write(row)
    run = Replay.load(csv)
    assert run.tether_points == len(POINTS)
    at_row = run.at(0.5).tether
    assert at_row.paid_out == 16.0 and at_row.points[3] == pytest.approx((POINTS[3][0] + 1, POINTS[3][1], POINTS[3][2]),
                                                                          abs=1e-5)
    between = run.at(0.75).tether
    assert between.paid_out == pytest.approx(16.5) and between.points[0][0] == pytest.approx(-10.0 + 1.5)
    # a run without the columns replays as before: no tether
    plain = tmp_path / "plain.csv"
    with TelemetryWriter(plain) as tel:
        tel.write({"time": 0.0, "x": 0.0, "y": 0.0, "z": 1.0, "phi": 0.0, "theta": 0.0, "psi": 0.0})
    assert Replay.load(plain).at(0.0).tether is None
