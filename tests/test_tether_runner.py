"""`kaxan run --system`: the live runner flies systems/kaxan-tether.xml (issue 16).

References: the winch's stated rate (controls.keymap.WINCH_RATE, 0.5 m/s) for the paid-out
length; the geometry of the file (surface end at (-10, 0, 0), the attachment point r_a of
fmus/KaxanROV.md) for the points; the first run of the same commands for a rewound one (bit
for bit); the v1 wire format (188 bytes) for a run without a tether."""
from __future__ import annotations

import math
import os
import socket

import numpy as np
import pytest

from conftest import REPO
from kaxan.runner import cli
from kaxan.runner.fmi.system import CoSimulation, load_system

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

SYSTEM = REPO / "systems" / "kaxan-tether.xml"
R_A = np.array([-0.3, 0.0, -0.25])        # attach_rx .. attach_rz, fmus/KaxanROV.md


@pytest.fixture(scope="module")
def system():
    return load_system(SYSTEM)


def _test_scenario(duration=20.0):
    from kaxan.runner.formats.scenario import default_scenario
    sc = default_scenario("test")
    sc.duration = duration
    return sc


# ---- the system behind the runner -----------------------------------------------------------
def test_a_vehicle_started_elsewhere_takes_the_tether_end_with_it(system):
    """A scenario's start pose moves the tether's vehicle end (rov_x0 ..) to the attachment
    point; the runner's winch then pays out enough for the distance: no jerk at t = 0."""
    from kaxan.runner.live.tether import START_SLACK, TetherLink

    with CoSimulation(system, start_values={"x_start": 8.0, "y_start": -3.0}) as sim:
        attach = np.array([sim.get(f"attach_{a}") for a in "xyz"])
        assert attach == pytest.approx(np.array([8.0, -3.0, 5.0]) + R_A, abs=1e-12)
        assert [sim.get(f"tether.rov_{a}0") for a in "xyz"] == list(attach)
        tether = TetherLink.find(sim, log=lambda m: None)
        distance = np.linalg.norm(attach - np.array([-10.0, 0.0, 0.0]))
        assert tether.distance == pytest.approx(distance, abs=1e-9)
        assert tether.paid_out >= START_SLACK * distance > 15.0        # the file's 15 m would be taut
        tensions = []
        for _ in range(100):
            tether.before_step(0.0, 0.01, (0.0, 0.0, 0.0))
            sim.step()
            tether.after_step()
            tensions.append(tether.tension_rov)
        assert max(tensions) < 20.0                                    # slack: its weight, no jerk


def test_every_fmu_state_goes_back_together_and_the_run_repeats_bit_for_bit(system):
    names = ["x", "y", "z", "psi", "u", "tether.tension_rov", "tether.node_z[5]", "tether.rov_x"]
    for coupling in ("jacobi", "gauss-seidel"):
        with CoSimulation(system, coupling=coupling, start_values={"V1_cmd": 4.0, "V2_cmd": 4.0}) as sim:
            assert sim.can_save_state
            read = sim.reader(names)
            for _ in range(500):
                sim.step()
            state = sim.save_state()
            first = []
            for _ in range(300):               # the cable goes taut in here (about 5.4 s)
                sim.step()
                first.append(read())
            sim.restore_state(state)
            assert sim.time == pytest.approx(5.0)
            again = []
            for _ in range(300):
                sim.step()
                again.append(read())
            sim.free_state(state)
        assert again == first, coupling


def test_rewind_in_the_runner_restores_both_fmus_and_the_winch(system):
    from kaxan.runner.live.app import RunConfig, Simulator

    sc = _test_scenario()
    session = CoSimulation(system, coupling="gauss-seidel", step_size=sc.step, start_values=sc.start_values())
    sim = Simulator(RunConfig(fmu=system.simulators[0].source, scenario=sc, speed=0.0, use_input=False,
                              checkpoint_every=5.0), session=session, log=lambda m: None)
    h = sc.step
    try:
        assert sim.tether is not None and sim._checkpointing
        trace = {}
        sim.checkpoint()
        for k in range(round(12.0 / h)):
            sim.winch = 1.0 if 300 <= k < 600 or k >= 1000 else 0.0   # pay out 3-6 s and from 10 s
            sim._update()
            trace[round(sim.t / h)] = (list(sim.out), sim.tether.row())
            if sim.t >= sim._next_checkpoint - 1e-9:
                sim.checkpoint()
        assert trace[1200][1][0] == pytest.approx(15.0 + 0.5 * (3.0 + 2.0), abs=1e-9)   # 0.5 m/s for 5 s
        sim.rewind()                                    # 12 s -> the 10 s checkpoint
        assert round(sim.t / h) == 1000
        assert sim.tether.paid_out == trace[1000][1][0] == pytest.approx(16.5, abs=1e-9)
        for k in range(1000, 1200):
            sim.winch = 1.0
            sim._update()
            assert (sim.out, sim.tether.row()) == trace[round(sim.t / h)]   # bit for bit
    finally:
        sim.close()


# ---- the command ----------------------------------------------------------------------------
def test_headless_test_mode_flies_the_system_and_records_the_tether(tmp_path, capsys):
    from kaxan.runner.formats.telemetry import read_telemetry, tether_points

    csv = tmp_path / "run.csv"
    rc = cli.main(["run", "--system", str(SYSTEM), "--test", "--headless", "--duration", "4",
                   "--speed", "0", "--telemetry", str(csv), "--no-plots", "--no-stream", "--quiet"])
    out = capsys.readouterr().out
    assert rc == 0, out
    assert "tether: 15.00 m paid out" in out
    data = read_telemetry(csv)
    scalars, points = tether_points(data)
    assert points.shape == (401, 11, 3)
    assert np.all(scalars["tether.paid_out"] == 15.0)
    assert np.abs(points[:, 0] - [-10.0, 0.0, 0.0]).max() == 0.0          # the surface end
    # the vehicle end is the attachment point: eta1 + J1 r_a (angles stay small here)
    end = np.stack([data["x"], data["y"], data["z"]], axis=1) + R_A
    tilt = max(np.abs(data["phi"]).max(), np.abs(data["theta"]).max(), np.abs(data["psi"]).max())
    assert np.abs(points[:, -1] - end).max() < 0.4 * tilt + 1e-3
    # the nodes hang between the ends: below the straight line, never above the surface
    assert np.all(points[:, 1:-1, 2] > 0.0)


def test_the_first_row_follows_the_scenario_inputs_not_the_system_files(tmp_path, capsys):
    """Exercise 1 starts at rest at its set-point (0.5 m): the depth PID's output is zero (error,
    integral and derivative all zero), although the system file starts the vehicle at depth_ref 5 m."""
    from kaxan.runner.formats.telemetry import read_telemetry

    csv = tmp_path / "run.csv"
    rc = cli.main(["run", "--system", str(SYSTEM), "--scenario", str(REPO / "scenarios" / "exercises" /
                   "01-descend-hold.toml"), "--headless", "--duration", "0.5", "--speed", "0",
                   "--telemetry", str(csv), "--no-plots", "--no-stream", "--no-card", "--quiet"])
    assert rc == 0, capsys.readouterr().out
    data = read_telemetry(csv)
    assert data["time"][0] == 0.0 and data["depth_ref"][0] == 0.5 and data["z"][0] == 0.5
    assert data["V4"][0] == 0.0 and data["F4"][0] == 0.0


def test_the_winch_pays_out_and_in_at_its_stated_rate_from_a_scripted_pad(tmp_path, capsys):
    from kaxan.runner.controls.keymap import WINCH_RATE
    from kaxan.runner.controls.gamepad import load_mapping
    from kaxan.runner.formats.telemetry import read_telemetry

    buttons = {a: b for b, a in load_mapping("xbox360").buttons.items()}
    script = tmp_path / "winch.toml"
    script.write_text(f"""name = "winch out 4 s, in 2 s"
[[event]]
t = 0.0
connect = true
[[event]]
t = 1.0
button_down = {buttons['winch_out']}
[[event]]
t = 5.0
button_up = {buttons['winch_out']}
[[event]]
t = 6.0
button_down = {buttons['winch_in']}
[[event]]
t = 8.0
button_up = {buttons['winch_in']}
""")
    csv = tmp_path / "run.csv"
    rc = cli.main(["run", "--system", str(SYSTEM), "--headless", "--pad-script", str(script),
                   "--duration", "9", "--speed", "0", "--telemetry", str(csv), "--no-plots",
                   "--no-stream", "--quiet", "--scenario", str(REPO / "scenarios" / "normal-mode.toml")])
    assert rc == 0, capsys.readouterr()
    data = read_telemetry(csv, columns=["time", "tether.paid_out"])
    t, paid = data["time"], data["tether.paid_out"]
    h = t[1] - t[0]
    at = lambda s: paid[np.searchsorted(t, s - 1e-9)]          # noqa: E731
    assert at(1.0) == 15.0
    assert at(5.5) - at(1.0) == pytest.approx(WINCH_RATE * 4.0, abs=WINCH_RATE * h * 1.01)
    assert at(5.5) - at(8.5) == pytest.approx(WINCH_RATE * 2.0, abs=WINCH_RATE * h * 1.01)
    assert paid[-1] == at(8.5)


def test_system_option_errors_are_one_line_and_exit_2(tmp_path, capsys):
    assert cli.main(["run", "--system", str(SYSTEM), "--fmu", "fmus/KaxanROV.fmu", "--headless", "--test"]) == 2
    assert "--fmu and --system" in capsys.readouterr().err
    bad = tmp_path / "s.xml"
    bad.write_text("<OspSystemStructure><Simulators/></OspSystemStructure>")
    assert cli.main(["run", "--system", str(bad), "--headless", "--test"]) == 2
    err = capsys.readouterr().err
    assert str(bad) in err and "no <Simulators>" in err and len(err.strip().splitlines()) == 1
    assert cli.main(["run", "--coupling", "jacobi", "--headless", "--test"]) == 2
    assert "--coupling needs --system" in capsys.readouterr().err


@pytest.mark.parametrize("edit, culprit", [
    (('name="force_x"', 'name="nope"'), "has no variable 'nope'"),
    (('name="attach_Fx"', 'name="x_start"'), "vehicle.x_start is a Real parameter, not a Real input"),
    (('name="attach_x"', 'name="V1_cmd"'), "vehicle.V1_cmd is a Real input, not a Real output"),
    (('variable="depth_ref"', 'variable="depth_rfe"'), "<InitialValue variable='depth_rfe'>: KaxanROV.fmu has no such variable"),
])
def test_a_system_file_naming_a_wrong_variable_is_refused_by_every_command(edit, culprit, tmp_path, capsys):
    """The file's names are checked against the FMUs' model descriptions when it is read: one
    line naming the file and the culprit, exit 2, from run, validate and sweep alike."""
    systems = tmp_path / "systems"
    systems.mkdir()
    text = SYSTEM.read_text()
    assert edit[0] in text
    bad = systems / "bad.xml"
    bad.write_text(text.replace(edit[0], edit[1], 1).replace('source="../fmus/', f'source="{REPO / "fmus"}/'))
    spec = tmp_path / "spec.toml"
    spec.write_text(f'system = "{bad}"\nstop_time = 1.0\n[[metric]]\nname = "last_value"\nsignal = "z"\n')
    for argv in (["run", "--system", str(bad), "--headless", "--test"],
                 ["validate", "--system", str(bad)],
                 ["sweep", str(spec), "--workers", "1", "--out", str(tmp_path / "out"), "--no-progress"]):
        assert cli.main(argv) == 2, argv
        captured = capsys.readouterr()
        err = captured.err.strip()
        assert str(bad) in err and culprit in err and len(err.splitlines()) == 1, (argv, err)
        assert "Traceback" not in captured.out + captured.err
    assert not (tmp_path / "out.csv").exists()


# ---- input: the winch keys and buttons ------------------------------------------------------
def test_the_winch_key_and_button_are_held_and_reach_the_runner_through_the_window():
    pygame = pytest.importorskip("pygame")
    from kaxan.runner.controls.gamepad import GamepadInput, load_mapping
    from kaxan.runner.live.remote import RemoteInput
    from runner_helpers import fake_joystick

    pygame.display.init()
    mapping = load_mapping("xbox360")
    keys = GamepadInput(mapping, keyboard=True, log=lambda m: None)
    down = pygame.event.Event(pygame.KEYDOWN, key=pygame.key.key_code("o"))
    assert keys.handle(down) == [] and keys.command().winch == 1.0
    keys.handle(pygame.event.Event(pygame.KEYUP, key=pygame.key.key_code("o")))
    keys.handle(pygame.event.Event(pygame.KEYDOWN, key=pygame.key.key_code("i")))
    assert keys.command().winch == -1.0
    pad = GamepadInput(mapping, open_joystick=lambda i: fake_joystick(7), keyboard=False, log=lambda m: None)
    pad.handle(pygame.event.Event(pygame.JOYDEVICEADDED, device_index=0))
    out = next(b for b, a in mapping.buttons.items() if a == "winch_out")
    assert pad.handle(pygame.event.Event(pygame.JOYBUTTONDOWN, instance_id=7, joy=7, button=out)) == []
    assert pad.command().winch == 1.0                           # held ...
    pad.handle(pygame.event.Event(pygame.JOYBUTTONUP, instance_id=7, joy=7, button=out))
    assert pad.command().winch == 0.0                           # ... until released

    class Server:
        rejected = 0

        def __init__(self, msgs):
            self.msgs = msgs

        def poll(self):
            out, self.msgs = self.msgs, []
            return out

    base = {"type": "input", "surge": 0.0, "sway": 0.0, "depth_rate": 0.0, "orbit_rate": 0.0,
            "height_rate": 0.0}
    remote = RemoteInput(Server([(1, {"type": "hello", "role": "window"}), (1, {**base, "winch": -1.0})]),
                         log=lambda m: None)
    remote.poll()
    assert remote.command().winch == -1.0
    remote.server.msgs = [(1, base)]                            # a window that knows no winch
    remote.poll()
    assert remote.command().winch == 0.0 and remote.rejected == 0


# ---- the stream -----------------------------------------------------------------------------
def test_the_stream_carries_the_tether_and_a_single_fmu_stream_stays_v1():
    from kaxan.runner.formats.stream import (MESSAGE_SIZE, StateMessage, StreamReceiver, StreamSender,
                                             TetherMessage)

    recv = StreamReceiver("127.0.0.1", 0)
    raw = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    raw.bind(("127.0.0.1", 0))
    raw.setblocking(False)
    try:
        points = tuple((-10.0 + i, 0.0, 0.5 * i) for i in range(11))
        for address, poll in ((recv.address, None), (raw.getsockname(), raw)):
            tx = StreamSender(*address[:2])
            tx.send(StateMessage(t=1.0))                              # no tether: one v1 datagram
            tx.send(StateMessage(t=2.0, tether=TetherMessage(t=2.0, paid_out=15.0, tension_top=3.0,
                                                             tension_rov=4.0, distance=12.0, points=points)))
            tx.close()
            if poll is not None:
                sizes = []
                for _ in range(200):
                    try:
                        sizes.append(len(raw.recv(65536)))
                    except BlockingIOError:
                        if len(sizes) == 3:
                            break
                        import time
                        time.sleep(0.005)
                assert sizes == [MESSAGE_SIZE, 52 + 24 * 11, MESSAGE_SIZE] == [188, 316, 188]
        import time
        msgs = []
        for _ in range(100):
            msgs += recv.poll()
            if len(msgs) == 2:
                break
            time.sleep(0.005)
        assert [m.t for m in msgs] == [1.0, 2.0]
        assert msgs[0].tether is None
        tether = msgs[1].tether
        assert tether.seq == msgs[1].seq and tether.points == points and tether.paid_out == 15.0
        assert recv.rejected == 0 and recv.received == 2 and recv.tethers == 1
    finally:
        recv.close()
        raw.close()


def test_a_malformed_tether_datagram_is_counted_and_dropped():
    from kaxan.runner.formats.stream import (StreamFormatError, TetherMessage, decode, decode_tether,
                                             encode_tether)

    good = encode_tether(TetherMessage(points=((0.0, 0.0, 0.0), (1.0, 2.0, 3.0))))
    for bad in (good[:-8], good + b"\0" * 8, good[:4] + b"\x02\x00" + good[6:],
                good[:6] + b"\x01\x01" + good[8:], good[:-8] + b"\0\0\0\0\0\0\xf8\x7f"):
        with pytest.raises(StreamFormatError):
            decode_tether(bad)
    with pytest.raises(StreamFormatError, match="expected 188"):
        decode(good)                                 # what a viewer before the tether says
    assert math.isfinite(decode_tether(good).points[1][2])
