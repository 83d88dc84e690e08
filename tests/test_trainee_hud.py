"""The pilot's HUD: panels that never overlap, texts that stay in their panels, and rendered
frames (offscreen, EGL or Xvfb) that show each element at three window sizes; the F1 help, the
Esc menu, the exercise picker and the debrief card render."""
from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from kaxan.runner.formats.stream import FLAG_DEPTH_HOLD, FLAG_HEADING_HOLD, StateMessage

SIZES = [(800, 600), (1280, 720), (1920, 1080)]


def session(failsafe=False):
    return {"t": 23.4, "name": "Descend and hold 8 m", "state": "running", "input": "pad", "pad": "Xbox 360 pad",
            "failsafe": failsafe, "failsafe_reason": "gamepad disconnected", "heading_hold": True, "yaw_rate": 20,
            "altitude": 11.95, "seabed": 20.0, "current": {"speed": 0.3, "towards": 90.0, "text": ""},
            "exercise": {"t": 23.4, "time_limit": 90, "step": "1/1", "objective": "Hold 8.0 m ±0.2 m for 30 s "
                         "without a break, a long objective that has to wrap onto a second line and then some",
                         "progress": "held  8.2/30 s, z 7.80 m", "distance": 8.4, "bearing": 45.0,
                         "depth_to_go": 0.2, "score_estimate": (62.0, 100.0), "contacts": 1, "state": "running"},
            "events": [[10.0, "gate", "gate 1 passed, 0.4 m off centre and a long text that must be cut"]],
            "message": "", "thruster_failed": [1]}


def state():
    # psi 389.1 deg (the unwrapped heading the first trainee saw), V2 = -0.001 ("-0.00 V")
    return StateMessage(t=23.4, eta=(3.0, 1.0, 7.8, 0.0, 0.0, math.radians(389.1)), voltages=(2.5, -0.001, -1.2, 0.8),
                        depth_ref=8.0, heading_ref=math.radians(390.0), flags=FLAG_DEPTH_HOLD | FLAG_HEADING_HOLD)


def test_panels_never_overlap_and_stay_in_the_window():
    from kaxan.viewer.hud import PANELS, layout
    sizes = [(w, h) for w in range(800, 1921, 80) for h in range(600, 1081, 60)] + [(700, 800), (640, 480),
                                                                                   (2560, 1440), (1024, 768)]
    for w, h in sizes:
        lay = layout(w, h)
        rects = {k: lay[k] for k in PANELS}
        for k, (x, y, rw, rh) in rects.items():
            assert x >= 0 and y >= 0 and x + rw <= w and y + rh <= h and rw > 0 and rh > 0, (w, h, k)
        for (a, ra), (b, rb) in itertools.combinations(rects.items(), 2):
            ax, ay, aw, ah = ra
            bx, by, bw, bh = rb
            apart = ax + aw <= bx or bx + bw <= ax or ay + ah <= by or by + bh <= ay
            assert apart, f"{a} {ra} overlaps {b} {rb} at {w}x{h}"
        sx, sy, sw, sh = lay["status"]
        for led in ("led_depth", "led_heading"):
            cx, cy, r, _ = lay[led]
            assert sx <= cx - r and cx + r <= sx + sw and sy <= cy - r and cy + r <= sy + sh


def info(**kw):
    from kaxan.viewer.hud import HudInfo
    base = dict(state=state(), link="LIVE 127.0.0.1:47800", link_ok=True, fps=45.0, rtf=1.0, session=session(),
                labels=["ORBIT 45° -3.0 m"], help="F1 help   Esc menu   P pause   V view",
                timeline={"start": 0.0, "end": 90.0, "t": 23.4, "events": [(10.0, "gate", "g"), (30.0, "fail", "f")]})
    base.update(kw)
    return HudInfo(**base)


@pytest.mark.parametrize("size", SIZES)
def test_every_text_stays_inside_its_panel(ctx, size):
    from kaxan.viewer.hud import Hud, layout
    hud = Hud(ctx, size)
    hud.render_surface(info(session=session(failsafe=True)))
    lay = layout(*size)
    panels = {p for p, _ in hud.text_rects}
    assert {"status", "tape", "link", "exercise", "banner", "bars", "current", "footer", "timeline"} <= panels
    for panel, r in hud.text_rects:
        x, y, w, h = lay[panel]
        assert x <= r.left and r.right <= x + w and y <= r.top and r.bottom <= y + h, (size, panel, r, lay[panel])
    assert not any("-0.00" in t for _, t in hud.last_texts)


def test_headings_just_west_of_north_read_000(ctx):
    """psi = -0.2 deg, psi_d = -0.3 deg, the target bearing 359.6 deg, the current towards
    359.7 deg: every reading is 000, none 360 (the README: 000-359)."""
    from kaxan.viewer.hud import Hud
    st = StateMessage(t=1.0, eta=(0.0, 0.0, 5.0, 0.0, 0.0, math.radians(-0.2)), depth_ref=5.0,
                      heading_ref=math.radians(-0.3), flags=FLAG_DEPTH_HOLD | FLAG_HEADING_HOLD)
    ses = session()
    ses["exercise"]["bearing"] = 359.6
    ses["current"] = {"speed": 0.3, "towards": 359.7, "text": ""}
    hud = Hud(ctx, (1280, 720))
    hud.render_surface(info(state=st, session=ses))
    texts = [t for _, t in hud.last_texts]
    assert "HDG 000°" in texts, texts
    assert not any("360°" in t for t in texts), [t for t in texts if "360°" in t]
    assert any("brg 000°" in t for t in texts) and any("m/s 000°" in t for t in texts), texts


def _render(ctx, size, hud_info):
    from kaxan.viewer.offscreen import Offscreen
    from kaxan.viewer.render import ViewSettings
    from kaxan.viewer.scene import SceneConfig
    off = Offscreen(size, SceneConfig(seabed_depth=20.0), ctx=ctx)
    try:
        off.draw(hud_info.state, ViewSettings(mode="orbit"), hud_info)
        return off.pixels().astype(int), off.frame.hud
    finally:
        off.fbo.release()


def _count(region, lo, hi):
    lo, hi = np.array(lo), np.array(hi)
    return int(np.all((region >= lo) & (region <= hi), axis=-1).sum())


@pytest.mark.parametrize("size", SIZES)
def test_rendered_hud_shows_each_element(ctx, size):
    from kaxan.viewer.hud import layout
    img, hud = _render(ctx, size, info(session=session(failsafe=True)))
    lay = layout(*size)

    def region(key):
        x, y, w, h = lay[key]
        return img[y:y + h, x:x + w]

    s = min(size[0] / 1280, size[1] / 720)
    text_px = 25 * s * s                         # a few characters' worth of pixels
    for key in ("status", "tape", "link", "exercise", "bars", "footer", "timeline"):
        white = _count(region(key), (200, 200, 200), (255, 255, 255))
        dark = _count(region(key), (0, 0, 0), (60, 60, 70))
        assert white > text_px and dark > region(key).shape[0] * region(key).shape[1] * 0.3, (size, key, white, dark)
    assert _count(region("tape"), (230, 120, 0), (255, 180, 40)) > 10 * s * s       # psi_d marker (orange)
    assert _count(region("tape"), (40, 190, 230), (90, 230, 255)) > 10 * s * s      # target bearing (cyan)
    assert _count(region("current"), (230, 190, 0), (255, 235, 40)) > 20 * s * s    # the ROV's heading (yellow)
    assert _count(region("current"), (70, 150, 230), (110, 190, 255)) > 20 * s * s  # the current (blue)
    assert _count(region("banner"), (70, 0, 0), (120, 20, 20)) > region("banner").size / 3 * 0.5   # FAILSAFE
    assert _count(region("exercise"), (230, 170, 20), (255, 210, 70)) > text_px     # the objective (amber)
    # the HUD's texts: wrapped angles and no "-0.00"
    words = [t for _, t in getattr(hud, "last_texts", [])]
    assert any("HDG   029°" in t for t in words) and any("psi_d 030°" in t for t in words)
    assert not any("389" in t or "-0.00" in t for t in words), words
    assert any("+0.00 V" in t for t in words) and any("FAILED" == t for t in words)


def test_help_overlay_lists_the_whole_key_map(ctx):
    from kaxan.runner.controls.keymap import bindings
    from kaxan.viewer.hud import Hud, Overlay
    for size in ((800, 600), (1920, 1080)):
        hud = Hud(ctx, size)
        hud.render_surface(info(overlay=Overlay("help", mode="live")))
        drawn = [t for _, t in hud.last_texts]
        for b in bindings("live"):
            assert any(t == b.label or (t.endswith("…") and b.label.startswith(t[:-1])) for t in drawn), b.label
        assert all(p == "overlay" or p in ("status", "tape", "link", "exercise", "bars", "current", "footer",
                                            "timeline", "banner") for p, _ in hud.text_rects)
        box = [r for p, r in hud.text_rects if p == "overlay"]
        assert box and all(r.right <= size[0] and r.bottom <= size[1] for r in box)
    img, _ = _render(ctx, (1280, 720), info(overlay=Overlay("help", mode="live")))
    assert _count(img, (0, 0, 0), (40, 40, 50)) > img.shape[0] * img.shape[1] * 0.5   # the dimmed, boxed screen


def test_picker_menu_and_debrief_render(ctx):
    from kaxan.runner.training.catalog import exercises
    from kaxan.viewer.hud import Hud, Overlay
    entries = exercises()
    hud = Hud(ctx, (800, 600))
    hud.render_surface(info(overlay=Overlay("picker", data={"entries": entries}, selected=3)))
    drawn = [t for _, t in hud.last_texts]
    for k, e in enumerate(entries, start=1):
        assert any(t.startswith(f"{k}. {e['name'][:12]}") for t in drawn), e["name"]
    assert any(entries[3]["briefing"].split()[0] in t for t in drawn)
    img, _ = _render(ctx, (800, 600), info(overlay=Overlay("picker", data={"entries": entries}, selected=3)))
    assert _count(img, (35, 85, 135), (45, 95, 145)) > 1000                           # the selected row
    menu = Overlay("menu", items=["Resume", "Restart exercise", "Exercise list", "Quit"], selected=1)
    hud.render_surface(info(overlay=menu))
    assert [t for _, t in hud.last_texts if t.strip().endswith(("Resume", "Restart exercise", "Exercise list", "Quit"))]
    card = {"name": "Gate course", "result": "PASS", "reason": "all objectives done in 51.1 s", "score": "90.9 / 100",
            "counted": True, "terms": [["time to complete", "51.06 s", 34.6, 35]],
            "events": [[10.8, "gate", "gate 1 passed"]], "files": ["runs/x_report.html"]}
    hud.render_surface(info(overlay=Overlay("debrief", items=["Restart exercise", "Quit"], data={"card": card})))
    drawn = [t for _, t in hud.last_texts]
    assert "Gate course: PASS" in drawn and "SCORE 90.9 / 100" in drawn
