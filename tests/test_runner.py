"""`kaxan run`: FMU session, interface check, loop, faults, SIGKILL, stream.

Generic FMU-session behaviour is checked on fmus/MassSpringDamper.fmu against the analytic
solution of m x'' + c x' + k x = f (thesis §3.4); the loop on fmus/KaxanROV.fmu (or any FMU
with the interface of fmus/KaxanROV.md named by $KAXAN_FMU).
"""
from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time

import pytest

from kaxan.runner import cli
from kaxan.runner.live.app import RunConfig, Simulator
from kaxan.runner.fmi.session import (KAXAN_INTERFACE, OUTPUTS, FMUInterfaceError, FMUParameterError,
                                FMUSession, FMUStepError, check_interface, require_interface)
from kaxan.runner.formats.scenario import default_scenario, load_scenario
from kaxan.runner.formats.stream import (FLAG_DEPTH_HOLD, FLAG_TEST_MODE, StreamReceiver, decode, encode)
from kaxan.runner.formats.telemetry import read_telemetry
from runner_helpers import REPO, FakeSession, require_kaxan_fmu

MSD = REPO / "fmus" / "MassSpringDamper.fmu"


def msd_exact(t, m=1.0, c=10.0, k=20.0, f=50.0):
    """x(t) of m x'' + c x' + k x = f from rest (overdamped: two real roots)."""
    d = math.sqrt(c * c - 4 * m * k)
    s1, s2 = (-c + d) / (2 * m), (-c - d) / (2 * m)
    return f / k * (1 + (s2 * math.exp(s1 * t) - s1 * math.exp(s2 * t)) / (s1 - s2))


@pytest.fixture
def msd():
    if not MSD.is_file():
        pytest.skip("MassSpringDamper.fmu not built")
    return MSD


# ---- FMU session ---------------------------------------------------------------------
def test_session_steps_match_the_analytic_solution(msd):
    with FMUSession(msd, step_size=0.01, required=None) as s:
        for _ in range(100):
            s.step()
        assert s.time == pytest.approx(1.0)
        assert s.get("x") == pytest.approx(msd_exact(1.0), abs=1e-6)
        # reset + new start value: the same instance, linear in f
        s.reset({"f": 100.0})
        assert s.time == 0.0 and s.get("x") == 0.0
        for _ in range(100):
            s.step()
        assert s.get("x") == pytest.approx(msd_exact(1.0, f=100.0), abs=1e-6)


def test_session_refuses_non_finite_inputs_and_bad_start_values(msd):
    with pytest.raises(FMUParameterError, match="m = -1.0 outside"):
        FMUSession(msd, required=None, start_values={"m": -1.0})
    with pytest.raises(FMUParameterError, match="plant.m: not a tunable parameter"):
        FMUSession(msd, required=None, start_values={"plant.m": 2.0})
    with pytest.raises(FMUParameterError, match=r"controllerType = 5 outside \[0, 3\]"):
        FMUSession(msd, required=None, start_values={"controllerType": 5})
    with pytest.raises(FMUParameterError, match="controllerType: expected an integer"):
        FMUSession(msd, required=None, start_values={"controllerType": 1.5})
    with FMUSession(msd, step_size=0.01, required=None) as s:
        with pytest.raises(ValueError, match="non-finite"):
            s.set_inputs({"f": math.nan})


def test_step_error_is_reported_with_time_and_status(msd):
    with FMUSession(msd, step_size=0.01, required=None) as s:
        s.step()
        with pytest.raises(FMUStepError) as e:
            s.step(-0.01)          # the FMU answers fmi2Error
        assert e.value.status == 3 and "t = 0.01" in str(e.value) and "Error" in str(e.value)


def test_communication_points_are_k_times_h(msd):
    """t_k = k*h, not a running sum: 1000 steps of 1 ms end at exactly 1.0 s (a sum of
    0.001 a thousand times is 1.0000000000000007)."""
    assert sum([0.001] * 1000) != 1.0            # the round-off this guards against
    seen = []
    with FMUSession(msd, step_size=0.001, required=None) as s:
        do_step = s._cfunc("fmi2DoStep")          # what step() calls, straight into the binary

        def spy(component, t, h, flag):
            seen.append(t)
            return do_step(component, t, h, flag)

        s._cfuncs["fmi2DoStep"] = spy
        for _ in range(1000):
            s.step()
        assert s.time == 1.0
    assert seen == [k * 0.001 for k in range(1000)]


def test_setter_and_reader_fast_path(msd):
    """Precomputed setters/readers give what set-by-name/get give: linear in f, typed sets."""
    with FMUSession(msd, step_size=0.01, required=None, stop_time=1.0, tolerance=1e-8) as s:
        assert (s.stop_time, s.tolerance) == (1.0, 1e-8)
        set_f = s.setter(("f",))
        read = s.reader(("x", "v"))
        read_np = s.reader(("x", "v"), numpy=True)
        set_f([100.0])
        for _ in range(100):
            s.step()
        x, v = read()
        assert x == pytest.approx(msd_exact(1.0, f=100.0), abs=1e-6)
        assert list(read_np()) == [x, v] and x == s.get("x")
        with pytest.raises(ValueError, match="non-finite input f = nan"):
            s.setter(("f",), check_finite=True)([math.nan])
        with pytest.raises(KeyError, match="no variable 'nope'"):
            s.setter(("nope",))
        with pytest.raises(TypeError, match="controllerType is Integer"):
            s.reader(("controllerType",))
        # Integer + Real start values through reset, one FMI call per type; new experiment
        s.reset({"controllerType": 0, "f": 25.0}, stop_time=2.0, tolerance=None)
        assert (s.stop_time, s.tolerance) == (2.0, None)
        assert s.time == 0.0 and s.get("controllerType") == 0
        for _ in range(100):
            s.step()
        assert read()[0] == pytest.approx(msd_exact(1.0, f=25.0), abs=1e-6)
        # after a failed step: a fresh instance, same start values, same result
        with pytest.raises(FMUStepError):
            s.step(-0.01)
        s.reinstantiate()
        for _ in range(100):
            s.step()
        assert read()[0] == pytest.approx(msd_exact(1.0, f=25.0), abs=1e-6)


def test_recorder_steps_like_step_and_reader(msd):
    """recorder(): the same communication points and outputs as step() + reader(), in
    chunks of any size; a failed step is an FMUStepError with the time at that step."""
    import numpy as np

    with FMUSession(msd, step_size=0.001, required=None) as s:
        read = s.reader(("x", "F"), numpy=True)
        ref = np.empty((1001, 2))
        ref[0] = read()
        for i in range(1000):
            s.step()
            ref[i + 1] = read()
        s.reset()
        seen = []
        do_step = s._cfunc("fmi2DoStep")

        def spy(component, t, h, flag):
            seen.append(t)
            return do_step(component, t, h, flag)

        s._cfuncs["fmi2DoStep"] = spy
        record = s.recorder(("x", "F"), batch=False)     # the loop in Python, spied on
        Y = np.empty((1001, 2))
        Y[0] = read()
        assert record(Y[1:257]) == 0.256 and s.time == 0.256
        s.step()                                  # step() and recorder share the grid
        Y[257] = read()
        assert record(Y[258:]) == 1.0 and s.time == 1.0
        assert np.array_equal(Y, ref)
        assert seen == [k * 0.001 for k in range(1000)]
        s.reset()                                 # the binary's own loop (kaxan_fmi2Record)
        assert s._batch_function() is not None
        record = s.recorder(("x", "F"))
        B = np.empty((1001, 2))
        B[0] = read()
        assert record(B[1:257]) == 0.256
        s.step()
        B[257] = read()
        assert record(B[258:]) == 1.0 and s.time == 1.0
        assert np.array_equal(B, ref)             # bit for bit
        assert len(seen) == 1001                  # only the one step() went through Python
        with pytest.raises(ValueError, match=r"shape \(n, 2\)"):
            record(np.empty((3, 1)))
        with pytest.raises(TypeError, match="controllerType is Integer"):
            s.recorder(("controllerType",))
        with pytest.raises(FMUStepError) as e:
            record(np.empty((3, 2)), -0.01)       # the FMU answers fmi2Error
        assert e.value.status == 3 and e.value.time == 1.0 and "t = 1 s" in str(e.value)


def test_lazy_initialisation_and_unchecked_start_values(msd, monkeypatch):
    """initialize=False: instantiate only, the first reset() initialises without fmi2Reset;
    validate=False: start values reach the FMU unchecked (here m = 0, refused by the FMU)."""
    from fmpy.fmi2 import FMU2Slave

    from kaxan.runner.fmi.session import FMUInitError

    calls = []
    for name in ("reset", "setupExperiment", "exitInitializationMode"):
        real = getattr(FMU2Slave, name)
        monkeypatch.setattr(FMU2Slave, name,
                            (lambda n, f: lambda self, *a, **k: (calls.append(n), f(self, *a, **k))[1])(name, real))
    with FMUSession(msd, step_size=0.01, required=None, validate=False, initialize=False,
                    default_tolerance=False) as s:
        assert calls == [] and s.tolerance is None
        s.reset({"f": 100.0}, stop_time=1.0)
        assert calls == ["setupExperiment", "exitInitializationMode"]
        for _ in range(100):
            s.step()
        assert s.get("x") == pytest.approx(msd_exact(1.0, f=100.0), abs=1e-6)
        s.reset({"f": 50.0})
        assert calls[2:] == ["reset", "setupExperiment", "exitInitializationMode"]
        with pytest.raises(FMUInitError, match="exitInitializationMode failed") as e:
            s.reset({"m": 0.0})                   # outside [1e-6, inf): the FMU itself refuses
        assert "fmi2ExitInitializationMode failed" in str(e.value.__cause__)
        s.reinstantiate({"k": 10.0})              # a new instance, initialised at once
        for _ in range(100):
            s.step()
        assert s.get("x") == pytest.approx(msd_exact(1.0, k=10.0), abs=1e-6)
    with FMUSession(msd, required=None, initialize=False) as s:
        with pytest.raises(FMUParameterError, match="m = 0.0 outside"):
            s.reset({"m": 0.0})                   # validated by default


def test_failed_initialisation_frees_the_instance(msd, monkeypatch):
    from fmpy.fmi2 import FMU2Slave

    from kaxan.runner.fmi.session import FMUInitError

    freed, dirs = [], []
    real_free = FMU2Slave.freeInstance

    def exit_fails(self):
        dirs.append(self.unzipDirectory)
        raise RuntimeError("model equations have no solution")

    def free(self):
        freed.append(True)
        real_free(self)

    monkeypatch.setattr(FMU2Slave, "exitInitializationMode", exit_fails)
    monkeypatch.setattr(FMU2Slave, "freeInstance", free)
    with pytest.raises(FMUInitError, match="exitInitializationMode failed: model equations") as e:
        FMUSession(msd, required=None)
    assert e.value.stage == "exitInitializationMode"
    assert freed == [True]                            # fmi2FreeInstance was called
    assert dirs and not os.path.exists(dirs[0])       # and the extracted files are gone


def test_interface_check_lists_everything_missing(msd):
    from fmpy import read_model_description

    md = read_model_description(str(msd))
    problems = check_interface(md, KAXAN_INTERFACE, source="MSD")
    text = "\n".join(problems)
    for name in ("V1_cmd", "depth_hold", "heading_ref", "psi", "tau_N", "x_start", "pid_umax"):
        assert name in text
    assert "m" not in [p.split()[1] for p in problems]   # m exists as a Real parameter
    wrong = check_interface(md, {"controllerType": ("parameter", "Real"), "x": ("input", "Real")})
    assert any("controllerType is Integer, expected Real" in p for p in wrong)
    assert any("x has causality output, expected input" in p for p in wrong)
    with pytest.raises(FMUInterfaceError, match="does not offer the interface") as e:
        FMUSession(msd)
    assert "V1_cmd" in str(e.value) and "fmus/KaxanROV.md" in str(e.value)
    with pytest.raises(FMUInterfaceError, match="x has causality output, expected input"):
        require_interface(md, "MSD", {"x": ("input", "Real")})
    require_interface(md, "MSD", {"x": ("output", "Real"), "m": ("parameter", "Real")})  # fits


def test_cli_refuses_an_fmu_without_the_interface(msd, capsys):
    rc = cli.main(["run", "--fmu", str(msd), "--test", "--headless", "--duration", "1",
                   "--speed", "0", "--no-stream"])
    assert rc == 2
    err = capsys.readouterr().err
    assert "does not offer the interface" in err and "V1_cmd" in err


def test_cli_missing_fmu(tmp_path, capsys):
    assert cli.main(["run", "--fmu", str(tmp_path / "none.fmu"), "--test", "--headless"]) == 2
    assert capsys.readouterr().err.startswith(f"kaxan run: {tmp_path / 'none.fmu'}: no such FMU")


def test_duration_is_simulated_time_across_a_rewind(tmp_path, capsys):
    """`--duration 8` with a rewind at t = 5 s (back to the t = 0 checkpoint) ended at 2.99 s
    simulated: the duration counted 500 steps.  It is simulated time: the run ends at t = 8 s,
    after 5 + 8 s of steps."""
    fmu = require_kaxan_fmu()
    script = tmp_path / "rewind.toml"
    script.write_text("[[event]]\nt = 0.0\nconnect = true\n[[event]]\nt = 5.0\nbutton = 2\n")  # X: rewind
    csv = tmp_path / "rewind.csv"
    assert cli.main(["run", "--fmu", str(fmu), "--headless", "--no-stream", "--no-instructor", "--speed", "0",
                     "--duration", "8", "--pad-script", str(script), "--telemetry", str(csv)]) == 0
    out = capsys.readouterr().out
    t = read_telemetry(csv, ["time"])["time"]
    assert t.max() == pytest.approx(8.0, abs=0.016) and t[-1] == pytest.approx(8.0, abs=0.016)
    back = int((t[1:] < t[:-1]).sum())
    assert back == 1, "one rewind"
    assert "rewound to a checkpoint 1 time(s)" in out
    h = 0.016                                       # normal mode's step
    assert len(t) - 1 == pytest.approx((5.0 + 8.0) / h, abs=3)


# ---- the loop with a fake session -------------------------------------------------------
def test_fmu_failure_stops_cleanly_with_telemetry_flushed(tmp_path):
    session = FakeSession({"z": 1.0})
    session.fail_at = 0.5
    sc = default_scenario("test")
    sim = Simulator(RunConfig(fmu="fake", scenario=sc, speed=0.0, telemetry=tmp_path / "f.csv",
                              use_input=False), session=session, log=lambda m: None)
    res = sim.run()
    sim.close()
    assert not res.ok and "FMU step failed" in res.reason and "Error" in res.reason
    assert res.steps == 50
    data = read_telemetry(tmp_path / "f.csv")
    assert len(data["time"]) == 51 and data["time"][-1] == pytest.approx(0.5)
    assert session.closed


def test_test_mode_sends_the_thesis_commands():
    session = FakeSession()
    sim = Simulator(RunConfig(fmu="fake", scenario=default_scenario("test"), speed=0.0,
                              duration=0.1, use_input=False), session=session, log=lambda m: None)
    res = sim.run()
    assert res.steps == 10 and sim.h == 0.01
    for i in session.inputs_log:
        assert (i["V1_cmd"], i["V2_cmd"], i["depth_ref"], i["heading_ref"]) == (2.5, 2.5, 5.0, 0.0)
        assert i["depth_hold"] is True and i["heading_hold"] is True


def test_sigint_ends_the_loop_cleanly(tmp_path):
    session = FakeSession()
    sim = Simulator(RunConfig(fmu="fake", scenario=default_scenario("test"), speed=0.0,
                              duration=100.0, use_input=False, telemetry=tmp_path / "i.csv"),
                    session=session, log=lambda m: None)
    original = sim._update

    def update():
        original()
        if len(session.inputs_log) == 31:   # the t = 0 inputs, then 30 steps
            os.kill(os.getpid(), signal.SIGINT)

    sim._update = update
    before = signal.getsignal(signal.SIGINT)   # SIG_IGN when pytest runs as a background job
    res = sim.run()
    assert res.reason == "interrupted (Ctrl-C)" and res.ok and 30 <= res.steps <= 31
    assert len(read_telemetry(tmp_path / "i.csv")["time"]) == res.steps + 1
    assert signal.getsignal(signal.SIGINT) is before       # the runner put back what it found


# ---- the loop on the KaxanROV interface ---------------------------------------------------
@pytest.mark.slow
def test_headless_test_mode_writes_telemetry_and_plots(tmp_path, capsys):
    fmu = require_kaxan_fmu()
    csv = tmp_path / "test.csv"
    rc = cli.main(["run", "--fmu", str(fmu), "--test", "--duration", "2", "--headless",
                   "--speed", "0", "--no-stream", "--telemetry", str(csv)])
    out = capsys.readouterr().out
    assert rc == 0, out
    assert "duration reached" in out and "depth" in out
    data = read_telemetry(csv)
    assert len(data["time"]) == 201 and data["time"][-1] == pytest.approx(2.0)
    assert set(data["depth_ref"]) == {5.0} and set(data["heading_ref"]) == {0.0}
    assert set(data["V1_cmd"]) == {2.5} and set(data["depth_hold"]) == {1.0}
    plots = sorted(p.name for p in (tmp_path / "test_plots").glob("*.png"))
    assert plots == ["acceleration.png", "depth.png", "forces.png", "heading.png", "position.png",
                     "velocity.png", "voltages.png"]


def test_runner_stepping_equals_fmpy_simulate(tmp_path):
    """Our set-inputs/doStep loop gives what fmpy's own co-simulation loop gives."""
    fmu = require_kaxan_fmu()
    from fmpy import simulate_fmu

    sc = default_scenario("test")
    sim = Simulator(RunConfig(fmu=fmu, scenario=sc, speed=0.0, duration=1.0, use_input=False,
                              telemetry=tmp_path / "a.csv"), log=lambda m: None)
    sim.run()
    sim.close()
    ours = read_telemetry(tmp_path / "a.csv")
    start = {k: v for k, v in sc.inputs.items()}
    start.update(current_speed=0.0, current_alpha=0.0, current_beta=0.0)
    ref = simulate_fmu(str(fmu), stop_time=1.0, step_size=0.01, output_interval=0.01,
                       start_values=start, output=["z", "u", "psi"], fmi_type="CoSimulation")
    for name in ("z", "u", "psi"):
        assert ours[name][-1] == pytest.approx(ref[name][-1], rel=1e-9, abs=1e-12)


def test_scripted_pad_drives_the_rov():
    fmu = require_kaxan_fmu()
    os.environ["SDL_VIDEODRIVER"] = "dummy"
    import pygame

    from kaxan.runner.controls.gamepad import GamepadInput, load_mapping
    from runner_helpers import fake_joystick

    pygame.display.init()
    pygame.event.clear()
    pad = GamepadInput(load_mapping("xbox360"), open_joystick=lambda i: fake_joystick(3),
                       keyboard=False, log=lambda m: None)
    sc = load_scenario(REPO / "scenarios" / "normal-mode.toml")
    sim = Simulator(RunConfig(fmu=fmu, scenario=sc, speed=0.0, duration=4.0), gamepad=pad,
                    log=lambda m: None)
    pygame.event.post(pygame.event.Event(pygame.JOYDEVICEADDED, device_index=0))
    pygame.event.post(pygame.event.Event(pygame.JOYAXISMOTION, instance_id=3, joy=3, axis=1, value=-1.0))
    pygame.event.post(pygame.event.Event(pygame.JOYAXISMOTION, instance_id=3, joy=3, axis=5, value=1.0))
    try:
        res = sim.run()
    finally:
        sim.close()
        pygame.event.clear()
    o = res.outputs
    assert res.steps == 250 and o["V1"] == pytest.approx(5.0) and o["V2"] == pytest.approx(5.0)
    assert o["u"] > 0.1 and o["x"] > 0.2            # full ahead moved it forward
    assert o["depth_ref"] == pytest.approx(0.6 * 4.0)     # right trigger: Z_d grew at 0.6 m/s
    assert o["z"] > 0.05                             # and depth hold followed it down


@pytest.mark.slow
def test_killed_run_leaves_readable_telemetry(tmp_path):
    fmu = require_kaxan_fmu()
    csv = tmp_path / "killed.csv"
    proc = subprocess.Popen([sys.executable, "-m", "kaxan.runner.cli", "run", "--fmu", str(fmu), "--test",
                             "--duration", "60", "--speed", "1", "--headless", "--no-stream",
                             "--no-plots", "--quiet", "--telemetry", str(csv)], cwd=str(REPO),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:
            if csv.exists() and csv.read_text().count("\n") > 80:
                break
            time.sleep(0.1)
        time.sleep(0.3)
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    assert proc.returncode == -signal.SIGKILL
    data = read_telemetry(csv)
    n = len(data["time"])
    assert n > 80
    assert data["time"] == pytest.approx([0.01 * k for k in range(n)], abs=1e-9)
    assert all(math.isfinite(v) for v in data["z"])


def test_stream_messages_parse_back_exactly(tmp_path):
    fmu = require_kaxan_fmu()
    rx = StreamReceiver("127.0.0.1", 0)
    try:
        sim = Simulator(RunConfig(fmu=fmu, scenario=default_scenario("test"), speed=0.0,
                                  duration=0.2, use_input=False, stream=rx.address, stream_rate=0,
                                  telemetry=tmp_path / "s.csv"), log=lambda m: None)
        res = sim.run()
        sim.close()
        time.sleep(0.05)
        msgs = rx.poll()
    finally:
        rx.close()
    data = read_telemetry(tmp_path / "s.csv")
    assert res.stream_sent == 21 and len(msgs) == 21 and rx.rejected == 0
    assert [m.seq for m in msgs] == list(range(21))
    for k, m in enumerate(msgs):
        assert m.t == data["time"][k]
        assert m.eta == tuple(data[n][k] for n in OUTPUTS[:6])
        assert m.nu == tuple(data[n][k] for n in OUTPUTS[6:12])
        assert m.voltages == tuple(data[f"V{i}"][k] for i in range(1, 5))
        assert m.depth_ref == 5.0 and m.heading_ref == 0.0
        assert m.has(FLAG_DEPTH_HOLD) and m.has(FLAG_TEST_MODE)
        assert m.sensors is None            # the instruments' datagram goes to a HUD that shows them only
        assert decode(encode(m)) == m


def test_the_default_stream_is_50_hz_and_follows_a_rewind():
    """At 100 Hz steps the runner sends every other state (DEFAULT_STREAM_RATE: the viewer plays
    60 ms behind the newest, three states at 50 Hz); after the clock goes back, at once."""
    from kaxan.runner.live.app import DEFAULT_STREAM_RATE
    from kaxan.viewer.live import LiveSource

    assert LiveSource(receiver=None).playout_delay >= 2.0 / DEFAULT_STREAM_RATE
    session = FakeSession()
    rx = StreamReceiver("127.0.0.1", 0)
    try:
        sim = Simulator(RunConfig(fmu="fake", scenario=default_scenario("test"), speed=0.0,
                                  duration=1.0, use_input=False, stream=rx.address),
                        session=session, log=lambda m: None)
        sim.run(max_steps=50)
        session.time, sim.stop_reason = 0.2, None  # as a rewind to t = 0.2 s leaves it
        sim.run(max_steps=3)
        time.sleep(0.05)
        times = [round(m.t, 9) for m in rx.poll()]
    finally:
        rx.close()
    assert times[:26] == [round(0.02 * k, 9) for k in range(26)]      # t = 0, 0.02, ..., 0.5
    assert times[26:] == [0.2, 0.22]                                  # right after going back


def test_stream_rate_decimates():
    session = FakeSession()
    rx = StreamReceiver("127.0.0.1", 0)
    try:
        sim = Simulator(RunConfig(fmu="fake", scenario=default_scenario("test"), speed=0.0,
                                  duration=1.0, use_input=False, stream=rx.address, stream_rate=20.0),
                        session=session, log=lambda m: None)
        res = sim.run()
        time.sleep(0.05)
        msgs = rx.poll()
    finally:
        rx.close()
    assert res.stream_sent == 21 == len(msgs)          # t = 0, 0.05, ..., 1.0
    assert [round(m.t, 9) for m in msgs] == [round(0.05 * k, 9) for k in range(21)]


def test_stream_wall_rate_caps_datagrams_per_wall_second():
    """An unpaced run sends at most stream_wall_rate states a wall second (here the wall clock
    moves 1 ms a reading: 100 steps in well under a second would be 101 datagrams), a rewind's
    state at once."""
    wall = [0.0]

    def clock():
        wall[0] += 0.001
        return wall[0]

    session = FakeSession()
    rx = StreamReceiver("127.0.0.1", 0)
    try:
        sim = Simulator(RunConfig(fmu="fake", scenario=default_scenario("test"), speed=0.0,
                                  duration=10.0, use_input=False, stream=rx.address, stream_rate=0,
                                  stream_wall_rate=50.0),
                        session=session, log=lambda m: None, wall_clock=clock)
        sim.run(max_steps=400)
        spent = wall[0]
        session.time, sim.stop_reason = 0.5, None      # a rewind
        sim.run(max_steps=1)
        time.sleep(0.05)
        msgs = rx.poll()
    finally:
        rx.close()
    times = [m.t for m in msgs]
    assert 0 < len(times) - 1 <= 50.0 * spent + 1, (len(times), spent)
    gaps = [b.wall_time - a.wall_time for a, b in zip(msgs[:-2], msgs[1:-1])]
    assert min(gaps) >= 1 / 50.0 - 1e-9
    assert times[-1] == pytest.approx(0.5)             # the rewind's state was not held back


def test_cli_scripted_pad_drives_then_unplug_failsafe(tmp_path, capsys):
    fmu = require_kaxan_fmu()
    csv = tmp_path / "pad.csv"
    rc = cli.main(["run", "--fmu", str(fmu), "--scenario", str(REPO / "scenarios" / "normal-mode.toml"),
                   "--pad-script", str(REPO / "scenarios" / "pad-scripts" / "drive-demo.toml"),
                   "--headless", "--speed", "0", "--duration", "16", "--no-stream", "--no-plots",
                   "--telemetry", str(csv)])
    assert rc == 0
    assert "FAILSAFE at t = 15.0" in capsys.readouterr().err
    d = read_telemetry(csv)
    t = d["time"]

    def at(name, time):
        return d[name][int(round(time / 0.016))]

    # script: ahead from 0.5 s, right trigger 1..6 s (0.6 m/s -> Z_d = 3 m), turn 8..11 s
    assert at("V1_cmd", 5.0) == 5.0 and at("V2_cmd", 5.0) == 5.0 and at("V1", 5.0) == 5.0
    assert at("depth_ref", 0.9) == 0.0
    assert at("depth_ref", 7.0) == pytest.approx(3.0, abs=0.6 * 0.016 + 1e-9)
    assert at("heading_hold", 9.0) == 0.0 and at("V3_cmd", 9.0) == 5.0 and at("V3", 9.0) == 5.0
    assert at("heading_hold", 12.0) == 1.0
    k11 = int(round(11.0 / 0.016)) + 1
    assert at("heading_ref", 12.0) == pytest.approx(d["psi"][k11 - 1], abs=1e-12)
    assert abs(at("heading_ref", 12.0)) > 0.3        # it did turn
    assert at("x", 14.0) > 1.0 and at("z", 14.0) > 1.0
    # unplugged at 15 s: failsafe, 0 V, Z_d = depth of that instant
    after = t > 15.02
    assert set(d["failsafe"][after]) == {1.0} and set(d["failsafe"][t < 14.9]) == {0.0}
    assert set(d["V1_cmd"][after]) == {0.0} and set(d["V3_cmd"][after]) == {0.0}
    k = int(round(15.0 / 0.016))
    zd_hold = d["depth_ref"][after][0]
    assert zd_hold == pytest.approx(d["z"][k], abs=0.01) and set(d["depth_ref"][after]) == {zd_hold}


def test_viewer_is_started_with_the_agreed_arguments(monkeypatch):
    """`kaxan run` spawns `python -m kaxan.viewer --listen HOST:PORT`; the viewer parses exactly that."""
    from kaxan.runner.live import run

    calls = []

    kwargs = []

    class FakePopen:
        def __init__(self, argv, cwd=None, **kw):
            calls.append(argv)
            kwargs.append(kw)

        def poll(self):
            return 0

    monkeypatch.setattr(run.subprocess, "Popen", FakePopen)
    proc = run.start_viewer("127.0.0.1", 47811, log=lambda m: None)
    assert proc is not None
    argv = calls[0]
    assert argv[:3] == [sys.executable, "-m", "kaxan.viewer"] and argv[3:] == ["--listen", "127.0.0.1:47811"]
    # own session: a terminal Ctrl-C reaches only the runner, which stops the viewer
    assert kwargs[0].get("start_new_session") is True
    view = pytest.importorskip("kaxan.viewer.view")
    assert view.build_parser().parse_args(argv[3:]).listen == ("127.0.0.1", 47811)
    run.stop_viewer(proc)
    # with a scenario file the viewer gets it too (its [viewer] section: platform, seabed)
    scenario = REPO / "scenarios" / "strong-current.toml"
    run.start_viewer("127.0.0.1", 47811, log=lambda m: None, scenario=scenario)
    assert calls[1][3:] == ["--listen", "127.0.0.1:47811", "--scenario", str(scenario.resolve())]
    assert kwargs[1].get("start_new_session") is True


@pytest.mark.slow
@pytest.mark.parametrize("signum, status, reason", [
    (signal.SIGINT, 130, "stopped: interrupted (Ctrl-C)"),
    (signal.SIGTERM, 143, "stopped: terminated (SIGTERM)"),     # 128 + 15, as a shell reports
])
def test_ctrl_c_or_sigterm_on_a_real_run_ends_cleanly(tmp_path, signum, status, reason):
    fmu = require_kaxan_fmu()
    csv = tmp_path / "int.csv"
    proc = subprocess.Popen([sys.executable, "-m", "kaxan.runner.cli", "run", "--fmu", str(fmu), "--test",
                             "--duration", "60", "--speed", "1", "--headless", "--no-stream",
                             "--telemetry", str(csv)], cwd=str(REPO),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and not (csv.exists() and csv.read_text().count("\n") > 50):
            time.sleep(0.1)
        proc.send_signal(signum)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == status, err
    assert reason in out and "Traceback" not in err
    assert "plots: 7 PNG" in out                     # the end-of-run work still happened
    text = csv.read_text()
    assert text.endswith("\n")                        # closed cleanly, no cut row
    assert len(read_telemetry(csv)["time"]) > 50


def test_plot_of_a_missing_file_is_a_plain_error(tmp_path, capsys):
    missing = tmp_path / "missing.csv"
    assert cli.main(["plot", str(missing)]) == 2
    err = capsys.readouterr().err
    assert err.strip() == f"kaxan plot: {missing}: no such file"


def test_parse_host_port():
    import argparse

    from kaxan.runner.formats.stream import parse_host_port

    assert parse_host_port("127.0.0.1:47800") == ("127.0.0.1", 47800)
    assert parse_host_port("[::1]:9") == ("::1", 9)
    assert parse_host_port("host:0", allow_zero=True) == ("host", 0)
    for bad in ("127.0.0.1", ":47800", "h:x", "h:65536", "h:0", "h:-1"):
        with pytest.raises(argparse.ArgumentTypeError):
            parse_host_port(bad)
