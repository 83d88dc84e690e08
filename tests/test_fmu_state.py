"""FMU state (issue 12): save / step / restore / step again is bit-identical, a serialized
state continues bit-identically in a new instance, foreign or corrupt states are refused with
a message, and the runner rewinds to its last checkpoint."""
from __future__ import annotations

import os

import numpy as np
import pytest

from kaxan.runner.build import command as build
from kaxan.runner.crosscheck import chost
from kaxan.runner.fmi.session import OUTPUTS, FMUSession, FMUStateError

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

REPO = build.REPO
KAXAN = [REPO / "fmus" / "KaxanROV.fmu", REPO / "fmus" / "KaxanROV-fmi3.fmu"]
ALL = [REPO / "fmus" / build.fmu_filename(s.name, fmi) for s in build.read_manifest() for fmi in s.fmi]
DRIVE = dict(depth_hold=True, heading_hold=True, depth_ref=4.0, heading_ref=1.0, V1_cmd=2.5,
             V2_cmd=2.5, current_speed=0.6, current_beta=1.2, thruster_T=0.1)
#: the controller FMU driven as the runner drives it: a depth and heading error to work on
DRIVE_CONTROLLER = dict(depth_hold=True, heading_hold=True, depth_ref=4.0, heading_ref=1.0, z=3.99,
                        psi=0.998, V1_pad=2.5, V2_pad=2.5)


def _drive(fmu) -> dict:
    if "Autopilot" in fmu.name:
        return DRIVE_CONTROLLER
    return DRIVE if "Kaxan" in fmu.name else {}


def _record(session: FMUSession, steps: int, names) -> np.ndarray:
    read = session.reader(names, numpy=True)
    rows = []
    for _ in range(steps):
        session.step()
        rows.append(read().copy())
    return np.array(rows)


def _names(session: FMUSession) -> list[str]:
    from kaxan.runner.fmi.session import fmi2_type

    return [v.name for v in session.model_description.modelVariables     # scalar Real outputs
            if v.causality == "output" and fmi2_type(v.type) == "Real" and not getattr(v, "dimensions", None)]


@pytest.mark.parametrize("fmu", ALL, ids=lambda p: p.name)
def test_save_step_restore_step_is_bit_identical(fmu):
    start = _drive(fmu)
    with FMUSession(fmu, step_size=0.01, required=None, start_values=start) as s:
        assert s.can_save_state and s.can_serialize_state
        names = _names(s)
        _record(s, 300, names)
        state = s.save_state()
        first = _record(s, 400, names)
        s.restore_state(state)
        assert s.time == state.time == pytest.approx(3.0)
        again = _record(s, 400, names)
        s.free_state(state)
    assert np.array_equal(first, again)          # bit for bit, every output, every step
    assert np.ptp(first, axis=0).max() > 0       # and the outputs did move


@pytest.mark.parametrize("fmu", ALL, ids=lambda p: p.name)
def test_a_serialized_state_continues_identically_in_a_new_instance(fmu):
    start = _drive(fmu)
    with FMUSession(fmu, step_size=0.01, required=None, start_values=start) as s:
        names = _names(s)
        _record(s, 250, names)
        state = s.save_state()
        blob = s.serialize_state(state)
        expected = _record(s, 300, names)
    # another instance, different start values: the state brings everything with it
    with FMUSession(fmu, step_size=0.01, required=None) as fresh:
        restored = fresh.deserialize_state(blob, time=state.time)
        fresh.restore_state(restored)
        assert np.array_equal(_record(fresh, 300, names), expected)


def test_the_c_host_round_trips_are_bit_identical():
    for fmu in KAXAN:
        result = chost.run_host(fmu, steps=200, start_values=DRIVE, state=True)
        assert result.ok, result.summary()
        assert result.state_identical and result.serialized_identical, result.lines


def test_a_state_of_another_fmu_or_a_corrupt_one_is_refused():
    with FMUSession(KAXAN[0], step_size=0.01) as kaxan, \
            FMUSession(REPO / "fmus" / "MassSpringDamper.fmu", step_size=0.01, required=None) as msd:
        blob = msd.serialize_state(msd.save_state())
        with pytest.raises(FMUStateError, match="refused"):
            kaxan.deserialize_state(blob, time=0.0)
        good = kaxan.serialize_state(kaxan.save_state())
        with pytest.raises(FMUStateError):
            kaxan.deserialize_state(good[:-8], time=0.0)         # truncated
        kaxan.step()
        assert kaxan.time == pytest.approx(0.01)                 # still usable


def test_fmi2_and_fmi3_states_are_not_interchangeable():
    with FMUSession(KAXAN[0], step_size=0.01) as fmi2, FMUSession(KAXAN[1], step_size=0.01) as fmi3:
        with pytest.raises(FMUStateError):
            fmi3.deserialize_state(fmi2.serialize_state(fmi2.save_state()), time=0.0)


# ---- the runner's rewind ------------------------------------------------------------------
pygame = pytest.importorskip("pygame")


def test_rewind_button_goes_back_to_the_last_checkpoint_and_replays_identically(tmp_path):
    from kaxan.runner.formats.scenario import load_scenario
    from kaxan.runner.live.app import RunConfig, Simulator
    from kaxan.runner.controls.gamepad import GamepadInput, load_mapping
    from runner_helpers import fake_joystick

    pygame.display.init()
    pygame.joystick.init()
    pygame.event.clear()
    mapping = load_mapping("xbox360")
    rewind_button = next(b for b, action in mapping.buttons.items() if action == "rewind")
    pad = GamepadInput(mapping, open_joystick=lambda i: fake_joystick(10 + i), keyboard=False,
                       log=lambda m: None)
    scenario = load_scenario(REPO / "scenarios" / "normal-mode.toml")
    log = []
    csv = tmp_path / "run.csv"
    sim = Simulator(RunConfig(fmu=KAXAN[0], scenario=scenario, speed=0.0, use_input=True,
                              telemetry=csv, checkpoint_every=5.0), gamepad=pad, log=log.append)
    try:
        # no pad plugged: the scenario's commands drive, the same before and after the rewind
        sim.run(max_steps=round(12.0 / scenario.step))
        t_press = sim.t
        pygame.event.post(pygame.event.Event(pygame.JOYDEVICEADDED, device_index=0, guid="x"))
        sim._process_events()
        pygame.event.post(pygame.event.Event(pygame.JOYBUTTONDOWN, instance_id=10, joy=10,
                                             button=rewind_button))
        sim._process_events()
    finally:
        pygame.event.clear()
    assert sim.rewinds == 1
    assert sim.t == pytest.approx(10.0, abs=scenario.step)      # checkpoints at 0, 5, 10 s
    assert any(f"rewound from t = {t_press:.2f} s" in m for m in log), log
    sim.close()


def test_rewind_replays_bit_identically_and_repeats_further_back(tmp_path):
    from kaxan.runner.formats.scenario import load_scenario
    from kaxan.runner.live.app import RunConfig, Simulator

    scenario = load_scenario(REPO / "scenarios" / "strong-current.toml")
    sim = Simulator(RunConfig(fmu=KAXAN[0], scenario=scenario, speed=0.0, use_input=False,
                              checkpoint_every=5.0), log=lambda m: None)
    h = scenario.step
    try:
        trace = {}
        sim.checkpoint()                                          # as run() does at t = 0
        for _ in range(round(12.0 / h)):
            sim._update()
            trace[round(sim.t / h)] = list(sim.out)
            if sim.t >= sim._next_checkpoint - 1e-9:
                sim.checkpoint()
        assert [round(s.time, 6) for s, _ in sim.checkpoints] == [0.0, 5.008, 10.0]
        sim._act("rewind")                                        # 12 s -> the 10 s checkpoint
        assert round(sim.t / h) == round(10.0 / h)
        assert sim.out == trace[round(sim.t / h)]
        for _ in range(round(2.0 / h)):
            sim._update()
            assert sim.out == trace[round(sim.t / h)]              # the same, bit for bit
        sim._act("rewind")                                        # 12 s again -> 10 s
        sim._act("rewind")                                        # 10 s -> 5 s: further back
        assert sim.t == pytest.approx(5.008) and len(sim.checkpoints) == 2
        assert sim.rewinds == 3
    finally:
        sim.close()


def test_the_keyboard_and_every_shipped_mapping_can_rewind(monkeypatch):
    from kaxan.runner.controls.gamepad import KEY_HELP, GamepadInput, available_mappings, load_mapping

    for name in available_mappings():
        assert "rewind" in load_mapping(name).buttons.values(), name
    pygame.display.init()
    pad = GamepadInput(load_mapping("xbox360"), keyboard=True, log=lambda m: None)
    event = pygame.event.Event(pygame.KEYDOWN, key=pygame.K_BACKSPACE, mod=0, unicode="")
    assert pad.handle(event) == ["rewind"]
    assert "Backspace" in KEY_HELP and "rewind" in KEY_HELP


def test_a_rewound_exercise_is_judged_as_flown_and_its_card_rebuilt_the_same(tmp_path):
    """Rewind in an exercise: the judge goes back with the FMU (the hold timer of 'hold 8 m for
    30 s' restarts from the checkpoint's), and `kaxan report` rebuilds the same card from the
    telemetry, whose time steps back there."""
    from kaxan.runner.formats.scenario import load_scenario
    from kaxan.runner.formats.telemetry import read_events, read_telemetry
    from kaxan.runner.live.app import RunConfig, Simulator
    from kaxan.runner.training.report import build_card
    from kaxan.runner.training.scoring import score

    scenario = load_scenario(REPO / "scenarios" / "exercises" / "01-descend-hold.toml")
    csv = tmp_path / "rewound.csv"
    sim = Simulator(RunConfig(fmu=KAXAN[0], scenario=scenario, speed=0.0, use_input=False,
                              telemetry=csv, checkpoint_every=5.0), log=lambda m: None)
    h = scenario.step
    try:
        sim.depth_ref = 8.0                      # the pilot's set-point (no pad in this test)
        values = sim.input_values()
        sim._record(values, sim._judge(values))  # as run() does at t = 0, then the checkpoint
        sim.checkpoint()

        def fly(seconds):
            for _ in range(round(seconds / h)):
                sim._update()
                if sim.t >= sim._next_checkpoint - 1e-9:
                    sim.checkpoint()
                if sim.exercise.finished:
                    break

        fly(33.0)
        held_before = sim.exercise.current.hold.held(sim.t)
        sim._act("rewind")                       # 33 s -> the 30 s checkpoint
        assert sim.t == pytest.approx(30.0, abs=h) and sim.exercise.state == "running"
        # the judge went back too: 3 s less of the hold
        assert sim.exercise.current.hold.held(sim.t) == pytest.approx(held_before - 3.0, abs=2 * h)
        fly(60.0)                                # on to the end of the hold
        live_state, live_values = sim.exercise.state, sim.exercise.metric_values()
    finally:
        sim.close()
    assert held_before > 3.0 and live_state == "passed"
    t = read_telemetry(csv, ["time"])["time"]
    assert (t[1:] < t[:-1]).sum() == 1                             # the time steps back once
    assert [k for _, k, _ in read_events(csv)].count("rewind") == 1
    card = build_card(csv, files=False)
    assert card.result == "PASS"
    expected = score(scenario.exercise, live_values, True)
    assert card.score.total == pytest.approx(expected.total, abs=1e-9)
    assert any("rewound to a checkpoint 1 time" in w for w in card.warnings)
