"""The runner with the FMU's contact model (issue 14): the scenario's site ([viewer]) is the FMU's,
so the ROV stops on the seabed and at the legs the window draws; contacts are the FMU's touches
(one event each, with the approach speed and the force); the landing exercise is judged on the
FMU's touch-down; the window shows contacts (flash, marks, CONTACT on the HUD)."""
from __future__ import annotations

import math
import re

import numpy as np
import pytest

from kaxan.runner import cli
from kaxan.runner.formats.scenario import load_scenario
from kaxan.runner.formats.telemetry import read_events, read_telemetry
from kaxan.runner.training.objectives import sink_rate
from runner_helpers import REPO, require_kaxan_fmu

SITE = """
[scenario]
name = "contact"
mode = "normal"
step = 0.016
[initial]
z = {z}
[inputs]
V1 = {v}
V2 = {v}
V3 = 0.0
depth_ref = {zd}
heading_ref = 0.0
depth_hold = true
heading_hold = true
[viewer]
seabed_depth = 8.0
platform = true
platform_x = 10.0
platform_y = 6.0
"""


def fly(tmp_path, seconds, **kw):
    from kaxan.runner.live.app import RunConfig, Simulator

    p = tmp_path / "site.toml"
    p.write_text(SITE.format(**{"z": 5.0, "v": 0.0, "zd": 5.0, **kw}))
    csv = tmp_path / "run.csv"
    sim = Simulator(RunConfig(fmu=require_kaxan_fmu(), scenario=load_scenario(p), speed=0, telemetry=csv,
                              use_input=False, quiet=True, duration=seconds), log=lambda m: None)
    try:
        assert sim.contact_outputs and sim.fault_inputs
        assert (sim.session.get("seabed_depth"), sim.session.get("platform"), sim.session.get("platform_x"),
                sim.session.get("platform_y"), sim.session.get("leg_radius[1]")) == (8.0, True, 10.0, 6.0, 0.6)
        sim.run()
    finally:
        sim.close()
    return read_telemetry(csv), read_events(csv)


def test_diving_into_the_seabed_stops_on_it_with_one_contact_event(tmp_path):
    d, events = fly(tmp_path, 20.0, zd=20.0)          # the depth PID drives it down into the 8 m seabed
    # a hard impact (about 1 m/s) presses the box in by < 2 cm (the model's own limit,
    # test_contact_faults.py); resting it is pressed in by < 1 mm
    assert d["altitude"].min() > -0.02 and d["altitude"][-60:].min() > -0.001
    assert d["z"].max() < 8.0 - 0.25 + 0.02
    assert d["seabed_contact"][-1] == 1.0 and d["seabed_force"][-1] > 50.0
    contacts = [(t, x) for t, k, x in events if k == "contact"]
    assert len(contacts) == 1, contacts
    t, text = contacts[0]
    k = int(np.argmin(np.abs(d["time"] - t)))
    assert d["seabed_contact"][k] == 1.0 and d["seabed_contact"][k - 1] == 0.0     # the FMU's touch
    before = {n: d[n][k - 1] for n in ("u", "v", "w", "phi", "theta")}
    m = re.fullmatch(r"seabed at (\d+\.\d\d) m/s, (\d+) N", text)
    assert m and float(m.group(1)) == pytest.approx(abs(sink_rate(before)), abs=0.006), text
    assert float(m.group(1)) > 0.3 and int(m.group(2)) == round(d["seabed_force"][k])
    # a replay of the recording marks the touch from its time on
    from kaxan.viewer.replay import Replay, ReplaySource
    src = ReplaySource(Replay.load(tmp_path / "run.csv"), start=t - 0.5)
    assert src.contact_marks() == []
    src.seek(1.0)
    (mt, obstacle, x, y, _), = src.contact_marks()
    assert (mt, obstacle) == (t, "seabed") and (x, y) == pytest.approx((d["x"][k], d["y"][k]), abs=1e-4)


def test_flying_into_a_leg_of_the_drawn_platform_does_not_go_through_it(tmp_path):
    """Leg 1 stands at (10 - 6, 6 - 6) = (4, 0), radius 0.6: straight ahead of the ROV, which hits
    it at full ahead, is turned by it and slides round it (friction 0.3), pushing on."""
    d, events = fly(tmp_path, 25.0, v=5.0)
    axis = np.hypot(d["x"] - 4.0, d["y"] - 0.0)
    assert axis.min() > 0.6 + 0.325 - 0.02           # the box (half beam 0.325 m) never in the leg
    assert d["structure_clearance"].min() > -0.02 and d["structure_contact"].max() == 1.0
    contacts = [(t, x) for t, k, x in events if k == "contact"]
    assert len(contacts) == 1 and contacts[0][1].startswith("platform leg 1 at "), contacts
    k = int(np.argmin(np.abs(d["time"] - contacts[0][0])))
    speed = float(contacts[0][1].split(" at ")[1].split(" m/s")[0])
    assert speed == pytest.approx(math.hypot(d["u"][k - 1], d["v"][k - 1]), abs=0.006) and speed > 0.8


def test_the_landing_exercise_is_judged_on_the_fmus_touch_down(tmp_path, capsys):
    csv = tmp_path / "land.csv"
    rc = cli.main(["run", "--fmu", str(require_kaxan_fmu()), "--scenario",
                   str(REPO / "scenarios/exercises/05-soft-landing.toml"), "--headless", "--speed", "0",
                   "--no-stream", "--no-card", "--quiet", "--no-instructor", "--telemetry", str(csv),
                   "--pad-script", str(REPO / "scenarios/pad-scripts/exercises/05-soft-landing-good.toml")])
    out = capsys.readouterr().out
    assert rc == 0 and "result: PASS" in out, out
    d = read_telemetry(csv)
    (t, text), = [(t, x) for t, k, x in read_events(csv) if k == "touchdown"]
    k = int(np.argmin(np.abs(d["time"] - t)))
    assert d["seabed_contact"][k] == 1.0 and d["seabed_contact"][:k].max() == 0.0
    assert d["altitude"][k] <= 0.0 < d["altitude"][k - 1]        # the FMU's own altitude
    approach = abs(sink_rate({n: d[n][k - 1] for n in ("u", "v", "w", "phi", "theta")}))
    assert f"soft touch-down at {approach:.2f} m/s" in text
    assert abs(sink_rate({n: d[n][k] for n in ("u", "v", "w", "phi", "theta")})) < approach   # stopped by the seabed


# --------------------------------------------------------------------------------------------
# what the window draws
# --------------------------------------------------------------------------------------------
def test_a_contact_flashes_marks_the_seabed_and_shows_on_the_hud(ctx):
    from kaxan.runner.formats.stream import FLAG_DEPTH_HOLD, StateMessage
    from kaxan.viewer.hud import HudInfo
    from kaxan.viewer.offscreen import Offscreen
    from kaxan.viewer.render import ViewSettings
    from kaxan.viewer.scene import SceneConfig

    size = (960, 540)
    msg = StateMessage(t=12.0, eta=(0.0, 0.0, 7.74, 0.0, 0.0, 0.0), depth_ref=7.8, flags=FLAG_DEPTH_HOLD)
    status = {"t": 12.0, "state": "running", "input": "pad", "seabed": 8.0, "altitude": -0.0004,
              "contact": {"altitude": -0.0004, "seabed": True, "structure": False, "seabed_force": 88.4,
                          "structure_force": 0.0, "fmu": True},
              "sensor_bias": {"depth": 0.5, "heading": math.radians(10.0)}, "events": []}

    def render(flash, marks):
        off = Offscreen(size, SceneConfig(seabed_depth=8.0), ctx=ctx)
        try:
            off.frame.scene.set_contacts(marks)
            off.draw(msg, ViewSettings(mode="orbit"),
                     HudInfo(state=msg, link="LIVE", link_ok=True, session=status, flash=flash,
                             flash_text="seabed"))
            return off.pixels().astype(int), list(off.frame.hud.last_texts)
        finally:
            off.fbo.release()

    def red(img):
        return (img[..., 0] > 180) & (img[..., 1] < 90) & (img[..., 2] < 80)

    plain, texts = render(0.0, [])
    flashed, flash_texts = render(1.0, [[11.9, "seabed", 0.0, 0.0, 8.0]])
    edge = np.zeros(plain.shape[:2], bool)
    edge[:6, :] = edge[-6:, :] = edge[:, :6] = edge[:, -6:] = True
    assert red(flashed)[edge].mean() > 0.9 and red(plain)[edge].mean() < 0.05     # the red frame
    middle = (slice(size[1] // 2 - 60, size[1] // 2 + 60), slice(size[0] // 2 - 90, size[0] // 2 + 90))
    assert red(flashed[middle]).sum() > 300 + red(plain[middle]).sum()           # the mark under the ROV
    assert any(t == "SEABED 88 N" for _, t in texts), [t for p, t in texts if p == "status"]
    assert any(t == "CONTACT: seabed" for _, t in flash_texts)
    assert any("DEPTH   8.24 m" in t for _, t in texts)       # 7.74 m + the 0.5 m sensor bias
    assert any("HDG   010°" in t for _, t in texts)           # 0° + the 10° sensor bias
