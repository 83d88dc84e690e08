"""Scripted pads: posted pygame events under SDL_VIDEODRIVER=dummy drive the runner loop.

Expected values come from the thesis mapping (§3.3, App. C.2: +-5 V, 0.6 m/s, 90 deg/s,
3 m/s at full deflection) and the dead-zone definition, not from the code under test.
"""
from __future__ import annotations

import math
import os

import pytest

os.environ["SDL_VIDEODRIVER"] = "dummy"
pygame = pytest.importorskip("pygame")

from kaxan.runner.live.app import RunConfig, Simulator  # noqa: E402
from kaxan.runner.controls.gamepad import (GamepadInput, MappingError, apply_deadzone,  # noqa: E402
                            available_mappings, load_mapping)
from kaxan.runner.formats.scenario import default_scenario  # noqa: E402
from kaxan.runner.formats.stream import FLAG_FAILSAFE, FLAG_HEADING_HOLD, FLAG_PAD_CONNECTED, decode, encode  # noqa: E402
from runner_helpers import REPO, fake_joystick, FakeSession  # noqa: E402

REPO_SCRIPTS = REPO / "scenarios" / "pad-scripts"

H = 0.016  # normal mode step (thesis §3.6.5)


@pytest.fixture
def pg():
    pygame.display.init()
    pygame.joystick.init()
    pygame.event.clear()
    yield pygame
    pygame.event.clear()


def make_sim(mapping="xbox360", keyboard=True, outputs=None, log=None):
    pad = GamepadInput(load_mapping(mapping), open_joystick=lambda i: fake_joystick(10 + i),
                       keyboard=keyboard, log=lambda m: None)
    session = FakeSession(outputs)
    sc = default_scenario("normal")
    messages = []
    sim = Simulator(RunConfig(fmu="fake.fmu", scenario=sc, speed=0.0, use_input=True,
                              keyboard=keyboard), session=session, gamepad=pad,
                    log=log or messages.append)
    sim.messages = messages
    return sim, session


def post(*events):
    for etype, attrs in events:
        pygame.event.post(pygame.event.Event(etype, **attrs))


def plug(device_index=0):
    post((pygame.JOYDEVICEADDED, {"device_index": device_index, "guid": "scripted"}))


def axis(value, index, iid=10):
    post((pygame.JOYAXISMOTION, {"instance_id": iid, "joy": iid, "axis": index, "value": value}))


def button(index, iid=10):
    post((pygame.JOYBUTTONDOWN, {"instance_id": iid, "joy": iid, "button": index}),
         (pygame.JOYBUTTONUP, {"instance_id": iid, "joy": iid, "button": index}))


def tick(sim, n=1):
    for _ in range(n):
        sim._process_events()
        sim._update()


def test_deadzone_definition():
    assert apply_deadzone(0.0, 0.1) == 0.0
    assert apply_deadzone(0.1, 0.1) == 0.0
    assert apply_deadzone(-0.09, 0.1) == 0.0
    assert apply_deadzone(1.0, 0.1) == 1.0
    assert apply_deadzone(-1.0, 0.1) == -1.0
    assert apply_deadzone(0.55, 0.1) == pytest.approx(0.5)
    assert apply_deadzone(2.0, 0.1) == 1.0           # out-of-range axis clamps
    assert apply_deadzone(math.nan, 0.1) == 0.0


def test_thesis_mapping_full_deflection(pg):
    """App. C.2 with heading hold off: y -> V1 = V2 = +-5 V, x -> V3 = +-5 V."""
    sim, session = make_sim()
    sim.heading_hold = False
    plug()
    axis(-1.0, 1)     # left stick fully forward
    axis(1.0, 0)      # left stick fully right
    tick(sim)
    last = session.inputs_log[-1]
    assert last["V1_cmd"] == pytest.approx(5.0) and last["V2_cmd"] == pytest.approx(5.0)
    assert last["V3_cmd"] == pytest.approx(5.0)
    assert last["V4_cmd"] == 0.0 and last["depth_hold"] is True
    axis(1.0, 1)      # full astern
    axis(-1.0, 0)
    tick(sim)
    last = session.inputs_log[-1]
    assert last["V1_cmd"] == pytest.approx(-5.0) and last["V3_cmd"] == pytest.approx(-5.0)


def test_heading_hold_on_the_lateral_stick_turns_psi_d_at_20_deg_per_s(pg):
    """With heading hold on thruster 3 is the PID's; the stick turns psi_d at the stated 20 deg/s
    (README, keymap docstring), half deflection half as fast, wrapped through +-180 deg."""
    sim, session = make_sim(outputs={"psi": math.radians(170.0)})
    assert sim.heading_hold
    sim.heading_ref = math.radians(170.0)
    plug()
    axis(1.0, 0)                              # full right
    n = 125                                   # 2 s at 16 ms
    tick(sim, n)
    last = session.inputs_log[-1]
    assert last["V3_cmd"] == 0.0 and last["heading_hold"] is True
    expected = 170.0 + 20.0 * n * H          # 210 deg = -150 deg wrapped
    assert math.degrees(last["heading_ref"]) == pytest.approx(expected - 360.0, abs=1e-9)
    axis(-0.55, 0)                            # (0.55 - 0.1) / 0.9 = half deflection to the left
    tick(sim, n)
    assert math.degrees(session.inputs_log[-1]["heading_ref"]) == pytest.approx(expected - 360.0 - 10.0 * n * H,
                                                                              abs=1e-9)
    for i in session.inputs_log:
        assert -math.pi < i["heading_ref"] <= math.pi


def test_deadzone_on_the_stick_and_rescaling(pg):
    sim, session = make_sim()   # xbox360.toml: deadzone 0.1
    plug()
    axis(-0.08, 1)
    axis(0.05, 0)
    tick(sim)
    assert session.inputs_log[-1]["V1_cmd"] == 0.0 and session.inputs_log[-1]["V3_cmd"] == 0.0
    axis(-0.55, 1)    # (0.55 - 0.1) / 0.9 = 0.5 of full -> 2.5 V
    tick(sim)
    assert session.inputs_log[-1]["V1_cmd"] == pytest.approx(2.5)


def test_depth_setpoint_rate_from_triggers_and_clamp_at_surface(pg):
    sim, session = make_sim()
    sim.depth_ref = 0.0
    plug()
    axis(1.0, 5)      # right trigger fully pressed: deeper at 0.6 m/s
    n = 125           # 125 * 16 ms = 2 s
    tick(sim, n)
    assert sim.depth_ref == pytest.approx(0.6 * n * H, rel=1e-9)
    assert session.inputs_log[-1]["depth_ref"] == pytest.approx(0.6 * n * H)
    axis(-1.0, 5)     # release
    axis(1.0, 2)      # left trigger: shallower for 4 s -> clamps at the surface, Z_d >= 0
    tick(sim, 250)
    assert sim.depth_ref == 0.0
    assert min(i["depth_ref"] for i in session.inputs_log) >= 0.0


def test_untouched_trigger_counts_as_released(pg):
    """SDL reports 0 (= half pressed) for a trigger until it first moves."""
    sim, session = make_sim()
    sim.depth_ref = 2.0
    plug()
    tick(sim, 10)
    assert sim.depth_ref == 2.0


def test_thesis_combined_z_axis_layout(pg):
    sim, _ = make_sim("thesis-directinput")
    sim.depth_ref = 1.0
    plug()
    axis(1.0, 2)     # App. C.2: z > 0 (zp = -32639) -> Z_d decreases
    tick(sim, 50)
    assert sim.depth_ref == pytest.approx(1.0 - 0.6 * 50 * H)


def test_camera_orbit_height_and_reset(pg):
    sim, _ = make_sim()
    plug()
    axis(1.0, 3)      # right stick X: 90 deg/s
    axis(1.0, 4)      # right stick Y down: +3 m/s (NED z of the camera)
    tick(sim, 50)     # 0.8 s
    assert sim.camera_angle == pytest.approx(45.0 + 90.0 * 50 * H)
    assert sim.camera_height == pytest.approx(-3.0 + 3.0 * 50 * H)
    axis(0.0, 3)
    axis(0.0, 4)
    button(0)         # cross / A
    tick(sim)
    assert (sim.camera_angle, sim.camera_height) == (45.0, -3.0)
    msg = decode(encode(sim.message()))
    from kaxan.runner.formats.stream import FLAG_CAMERA_RESET
    assert msg.has(FLAG_CAMERA_RESET)


def test_heading_hold_toggle_takes_current_heading(pg):
    sim, session = make_sim(outputs={"psi": 0.7})
    plug()
    assert sim.heading_hold is True           # on by default (thesis §3.6.4)
    button(1)
    tick(sim)
    assert sim.heading_hold is False and session.inputs_log[-1]["heading_hold"] is False
    session.values["psi"] = -1.2              # the operator turned the ROV
    tick(sim)
    button(1)
    tick(sim, 2)
    assert sim.heading_hold is True
    assert session.inputs_log[-1]["heading_ref"] == pytest.approx(-1.2)
    assert decode(encode(sim.message())).has(FLAG_HEADING_HOLD)


def test_hot_unplug_goes_failsafe_at_once_and_says_so(pg):
    sim, session = make_sim(outputs={"z": 3.25})
    sim.depth_ref = 5.0
    plug()
    axis(-1.0, 1)
    axis(0.7, 0)
    tick(sim, 3)
    assert session.inputs_log[-1]["V1_cmd"] == pytest.approx(5.0)
    assert decode(encode(sim.message())).has(FLAG_PAD_CONNECTED)
    post((pygame.JOYDEVICEREMOVED, {"instance_id": 10}))
    tick(sim)   # the very next step after the event
    last = session.inputs_log[-1]
    assert (last["V1_cmd"], last["V2_cmd"], last["V3_cmd"], last["V4_cmd"]) == (0.0, 0.0, 0.0, 0.0)
    assert last["depth_hold"] is True and last["depth_ref"] == pytest.approx(3.25)
    assert sim.failsafe
    assert any("FAILSAFE" in m and "disconnected" in m for m in sim.messages)
    msg = decode(encode(sim.message()))
    assert msg.has(FLAG_FAILSAFE) and not msg.has(FLAG_PAD_CONNECTED)
    # keys do nothing while failsafe (until Enter) ...
    post((pygame.KEYDOWN, {"key": pygame.K_w, "mod": 0}))
    tick(sim, 5)
    assert session.inputs_log[-1]["V1_cmd"] == 0.0
    # ... and plugging a pad in again gives control back
    plug(1)
    axis(-1.0, 1, iid=11)
    tick(sim)
    assert not sim.failsafe and session.inputs_log[-1]["V1_cmd"] == pytest.approx(5.0)


def test_keyboard_fallback_without_pad(pg):
    sim, session = make_sim()
    assert sim.input_source == "keyboard"
    post((pygame.KEYDOWN, {"key": pygame.K_w, "mod": 0}), (pygame.KEYDOWN, {"key": pygame.K_a, "mod": 0}))
    psi_d0 = sim.heading_ref
    tick(sim)
    last = session.inputs_log[-1]
    # heading hold on (default): A turns psi_d left at 20 deg/s, thruster 3 stays the PID's
    assert last["V1_cmd"] == 5.0 and last["V2_cmd"] == 5.0 and last["V3_cmd"] == 0.0
    assert math.degrees(last["heading_ref"] - psi_d0) == pytest.approx(-20.0 * H)
    post((pygame.KEYDOWN, {"key": pygame.K_h, "mod": 0}))     # heading hold off: A is V3 = -5 V
    tick(sim)
    assert session.inputs_log[-1]["heading_hold"] is False and session.inputs_log[-1]["V3_cmd"] == -5.0
    post((pygame.KEYUP, {"key": pygame.K_w, "mod": 0}), (pygame.KEYUP, {"key": pygame.K_a, "mod": 0}),
         (pygame.KEYDOWN, {"key": pygame.K_f, "mod": 0}))
    z0 = sim.depth_ref
    tick(sim, 10)
    assert session.inputs_log[-1]["V1_cmd"] == 0.0
    assert sim.depth_ref == pytest.approx(z0 + 0.6 * 10 * H)
    post((pygame.KEYDOWN, {"key": pygame.K_ESCAPE, "mod": 0}))
    sim._process_events()
    assert sim.stop_reason == "stopped by the operator"


def test_no_input_device_uses_scenario_commands(pg):
    """Thesis §3.6.5: with no joystick, thrusters 1-3 get 2.5 V."""
    sim, session = make_sim(keyboard=False)
    assert sim.input_source == "scenario"
    tick(sim)
    last = session.inputs_log[-1]
    assert (last["V1_cmd"], last["V2_cmd"], last["V3_cmd"]) == (2.5, 2.5, 2.5)


def test_non_finite_axis_values_never_reach_the_fmu(pg):
    sim, session = make_sim()
    plug()
    axis(-1.0, 1)
    tick(sim)
    axis(math.nan, 1)
    axis(math.inf, 0)
    tick(sim, 3)
    assert sim.gamepad.rejected == 2
    assert session.inputs_log[-1]["V1_cmd"] == pytest.approx(5.0)   # last finite value kept


def test_non_finite_command_is_rejected_before_the_fmu(pg):
    sim, session = make_sim()
    sim.heading_ref = math.nan      # e.g. a broken source upstream
    sim.depth_ref = math.inf
    tick(sim, 2)
    assert all(math.isfinite(i["heading_ref"]) and math.isfinite(i["depth_ref"])
               for i in session.inputs_log)
    assert sim.rejected >= 2
    assert any("rejected non-finite" in m for m in sim.messages)


def test_shipped_mappings_load():
    names = available_mappings()
    assert {"xbox360", "dualshock", "thesis-directinput"} <= set(names)
    for n in names:
        m = load_mapping(n)
        assert {"surge", "sway", "depth", "camera_orbit", "camera_height"} <= set(m.axes)
        assert m.buttons.get(0) == "reset_camera" and m.buttons.get(1) == "heading_hold"


def test_mapping_errors_name_file_and_key(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('deadzone = 1.5\n[axes]\nsurge = { axis = "one" }\nwarp = { axis = 3 }\n'
                   '[buttons]\nheading_hold = -1\n')
    with pytest.raises(MappingError) as e:
        load_mapping(bad)
    text = str(e.value)
    assert str(bad) in text
    for fragment in ("deadzone", "[axes] surge", "[axes] warp: unknown action", "[buttons] heading_hold"):
        assert fragment in text
    with pytest.raises(MappingError, match="no such mapping"):
        load_mapping("no-such-pad")


def test_pad_script_errors_name_file_and_event(tmp_path):
    from kaxan.runner.controls.gamepad import load_pad_script

    p = tmp_path / "script.toml"
    p.write_text("[[event]]\nt = 1.0\naxis = 1\n[[event]]\nt = 0.5\nbutton = 0\n[[event]]\nt = -1\nconnect = true\n")
    with pytest.raises(MappingError) as e:
        load_pad_script(p)
    text = str(e.value)
    assert f"{p}: [[event]] #1: expected one of" in text
    assert "#2: t = 0.5 is before the previous event" in text
    assert "#3: t must be a time >= 0" in text
    ok = load_pad_script(REPO_SCRIPTS / "drive-demo.toml")
    assert ok.events[0] == (0.0, "connect", {}) and ok.events[-1][1] == "disconnect"
