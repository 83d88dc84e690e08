"""The pilot's instruments (issue 25): depth, heading, altimeter and DVL readings with noise, bias,
dropouts, drift, ranges and the instructor's failures; in the telemetry beside the truth, on the
stream and the HUD, and what a controller reads when it flies on the sensors.

References: the configured figures (a white noise's sample standard deviation, a dropout's share,
a drift's slope over time) and geometry (an altimeter's range is the height over the seabed; a
vehicle whose depth sensor reads 1 m deep and is held at Z_d by it sits 1 m shallower).
"""
from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from kaxan.runner.fmi.session import CONTACT_OUTPUTS, OUTPUTS
from kaxan.runner.formats.scenario import ScenarioError, load_scenario
from kaxan.runner.formats.sensors import (COLUMNS, SENSOR_SIZE, SensorConfig, SensorFormatError, SensorMessage,
                                          decode_sensors, encode_sensors)
from kaxan.runner.formats.telemetry import read_events, read_telemetry
from kaxan.runner.training.sensors import SensorSuite
from runner_helpers import REPO

NAMES = OUTPUTS + CONTACT_OUTPUTS
H = 0.01


def truth(**values) -> list:
    out = [0.0] * len(NAMES)
    for k, v in values.items():
        out[NAMES.index(k)] = v
    return out


def row(suite: SensorSuite) -> list[float]:
    """The telemetry row of the readings, as the CSV reader gives it back."""
    return [float(v) for v in suite.row()]


def readings(suite: SensorSuite, out, steps: int, start: int = 0) -> np.ndarray:
    rows = []
    for k in range(start, start + steps):
        suite.update(k * H, out)
        rows.append(row(suite))
    return np.array(rows)


def test_each_sensor_has_the_noise_and_bias_it_is_given():
    cfg = SensorConfig()
    cfg.specs["depth"].noise, cfg.specs["depth"].bias = 0.05, 0.3
    cfg.specs["heading"].noise = math.radians(2.0)
    cfg.specs["dvl"].noise, cfg.specs["dvl"].bias = 0.02, -0.01
    suite = SensorSuite(cfg, H, NAMES)
    n = 20000
    r = readings(suite, truth(z=5.0, psi=1.0, altitude=10.0, u=0.4, v=-0.1), n)
    for col, mean, sigma in ((0, 5.3, 0.05), (1, 1.0, math.radians(2.0)), (3, 0.39, 0.02), (4, -0.11, 0.02)):
        x = r[:, col]
        assert abs(x.mean() - mean) < 4 * sigma / math.sqrt(n), col
        assert abs(x.std() / sigma - 1) < 4 / math.sqrt(2 * n), col       # std of a sample std
    # white: no correlation from one step to the next
    x = r[:, 0] - r[:, 0].mean()
    assert abs(np.mean(x[1:] * x[:-1]) / x.var()) < 4 / math.sqrt(n)
    assert np.all(r[:, 6] == 15)                                       # every reading there


def test_the_same_seed_and_step_give_the_same_noise_a_rewind_reads_it_again():
    out = truth(z=5.0, altitude=10.0)
    a = readings(SensorSuite(SensorConfig(seed=4), H, NAMES), out, 2000)
    again = SensorSuite(SensorConfig(seed=4), H, NAMES)
    readings(again, out, 1500)
    b = readings(again, out, 1000, start=1000)            # back to t = 10 s, as a rewind does
    c = readings(SensorSuite(SensorConfig(seed=5), H, NAMES), out, 2000)
    assert a[1000:].tobytes() == b.tobytes()
    assert not np.allclose(a[:, 0], c[:, 0])


def test_the_noise_of_step_k_is_row_k_of_its_blocks_seeded_draws():
    """The noise's definition (training/sensors.py): steps come in blocks of 4096, block b draws
    standard_normal((4096, 6)) from default_rng([seed, b]); the depth reading of step k is
    z + bias + noise * row k % 4096, column 0.  Steps on both sides of the chunk and block
    boundaries, in order and jumping back (a rewind), against those draws made here."""
    cfg = SensorConfig(seed=11)
    cfg.specs["depth"].noise, cfg.specs["depth"].bias = 0.05, 0.3
    suite = SensorSuite(cfg, H, NAMES)
    out = truth(z=5.0, altitude=10.0)
    draws = {b: np.random.default_rng([11, b]).standard_normal((4096, 6)) for b in (0, 1, 2)}
    for k in (0, 1, 255, 256, 257, 4095, 4096, 4351, 4352, 8200, 300, 0, 4097):
        suite.update(k * H, out)
        assert suite.values[0] == 5.0 + 0.3 + 0.05 * draws[k // 4096][k % 4096, 0], k


def test_a_dropout_loses_that_share_of_the_samples():
    cfg = SensorConfig()
    cfg.specs["depth"].dropout = 0.2
    suite = SensorSuite(cfg, H, NAMES)
    n = 20000
    r = readings(suite, truth(z=5.0, altitude=10.0), n)
    lost = np.isnan(r[:, 0])
    assert abs(lost.mean() - 0.2) < 4 * math.sqrt(0.2 * 0.8 / n)
    assert np.all((r[lost, 6].astype(int) & 1) == 0) and np.all((r[~lost, 6].astype(int) & 1) == 1)
    assert not np.isnan(r[:, 1]).any()                                 # the others unaffected


def test_a_gyro_drifts_by_its_rate():
    cfg = SensorConfig()
    cfg.specs["heading"].noise = 0.0
    cfg.specs["heading"].drift = math.radians(3.0) / 60.0               # 3 deg/min
    r = readings(SensorSuite(cfg, H, NAMES), truth(psi=0.5, altitude=10.0), 12000)   # 2 minutes
    assert r[-1, 1] - 0.5 == pytest.approx(math.radians(3.0 * 119.99 / 60.0), abs=1e-4)   # to 4 decimals
    slope = np.polyfit(np.arange(12000) * H, r[:, 1], 1)[0]
    assert math.degrees(slope) * 60 == pytest.approx(3.0, rel=1e-4)


def test_an_instructors_drift_accumulates_from_its_inject_and_ok_realigns():
    cfg = SensorConfig()
    cfg.specs["heading"].noise = 0.0
    suite = SensorSuite(cfg, H, NAMES)
    out = truth(psi=0.5, altitude=10.0)
    readings(suite, out, 1000)                                         # 10 s without drift
    suite.inject("heading", "drift", math.radians(6.0) / 60.0)         # 6 deg/min from t = 9.99 s
    r = readings(suite, out, 1001, start=1000)
    assert math.degrees(r[-1, 1] - 0.5) == pytest.approx(6.0 * (20.0 - 9.99) / 60.0, abs=0.01)
    suite.inject("heading", "ok")
    assert readings(suite, out, 1, start=2001)[0, 1] == pytest.approx(0.5, abs=1e-4)


@pytest.mark.parametrize("altitude, alt_ok, dvl_ok", [(0.1, False, False), (5.0, True, True),
                                                       (40.0, False, True), (60.0, False, False)])
def test_altimeter_and_dvl_give_readings_only_within_their_range(altitude, alt_ok, dvl_ok):
    """Defaults: altimeter 0.3 .. 30 m, DVL bottom lock 0.3 .. 50 m."""
    suite = SensorSuite(None, H, NAMES)
    suite.update(0.0, truth(z=3.0, altitude=altitude, u=0.5))
    values, valid = row(suite)[:6], int(row(suite)[6])
    assert (not math.isnan(values[2])) == alt_ok and bool(valid & 4) == alt_ok
    assert (not math.isnan(values[3])) == dvl_ok and bool(valid & 8) == dvl_ok
    if alt_ok:
        assert values[2] == pytest.approx(altitude, abs=0.1)
    if dvl_ok:
        assert values[3] == pytest.approx(0.5, abs=0.05)


def test_the_altimeter_measures_along_the_tilted_body():
    cfg = SensorConfig()
    cfg.specs["altimeter"].noise = 0.0
    suite = SensorSuite(cfg, H, NAMES)
    suite.update(0.0, truth(altitude=4.0, phi=math.radians(20), theta=math.radians(10)))
    assert row(suite)[2] == pytest.approx(4.0 / (math.cos(math.radians(20)) * math.cos(math.radians(10))), abs=1e-4)


def test_the_instructors_failures_and_ok():
    suite = SensorSuite(None, H, NAMES)
    out = truth(z=5.0, psi=0.2, altitude=10.0, u=0.3)
    suite.update(0.0, out)
    suite.inject("dvl", "fail")
    suite.inject("depth", "stuck")
    frozen = row(suite)[0]
    suite.update(H, truth(z=8.0, psi=0.2, altitude=7.0, u=0.3))
    r = row(suite)
    assert math.isnan(r[3]) and not int(r[6]) & 8                      # DVL failed
    assert r[0] == frozen and int(r[6]) & 1                            # depth stuck, "valid"
    assert suite.state("dvl") == "FAILED" and suite.state("depth") == "STUCK"
    suite.inject("altimeter", "range", 5.0)
    suite.update(2 * H, out)
    assert math.isnan(row(suite)[2])                                  # 10 m: beyond 5 m now
    for name in ("dvl", "depth", "altimeter"):
        suite.inject(name, "ok")
    suite.update(3 * H, out)
    assert row(suite)[6] == 15 and abs(row(suite)[0] - 5.0) < 0.1
    assert suite.state("altimeter") == "ok"


def test_the_datagram_round_trips_and_junk_is_refused():
    msg = SensorMessage(seq=7, t=1.5, depth=4.2, heading=-0.3, altitude=12.0, dvl=(0.1, -0.2, 0.0),
                        valid=11, failed=4, flags=1)
    data = encode_sensors(msg)
    assert len(data) == SENSOR_SIZE == 76
    assert decode_sensors(data) == msg
    for bad in (data[:-1], b"KXAN" + data[4:], data[:4] + b"\x02\x00" + data[6:]):
        with pytest.raises(SensorFormatError):
            decode_sensors(bad)
    nan = encode_sensors(SensorMessage(depth=math.nan))                # a missing reading goes as 0
    assert decode_sensors(nan).depth == 0.0


def test_a_receiver_attaches_the_sensors_to_their_state():
    from kaxan.runner.formats.stream import StateMessage, StreamReceiver, StreamSender
    import time

    rx = StreamReceiver("127.0.0.1", 0)
    tx = StreamSender(*rx.address)
    try:
        tx.send(StateMessage(t=1.0, sensors=SensorMessage(t=1.0, depth=3.0, valid=1, flags=1)))
        tx.send(StateMessage(t=2.0))
        time.sleep(0.05)
        got = rx.poll()
    finally:
        tx.close()
        rx.close()
    assert len(got) == 2 and rx.rejected == 0
    assert got[0].sensors.depth == 3.0 and got[0].sensors.hud and got[1].sensors is None


# -- scenario files ----------------------------------------------------------------------------
def test_a_sensors_section_sets_the_instruments(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text("""
[sensors]
hud = true
seed = 9
[sensors.depth]
noise = 0.05
bias = 0.5
dropout = 0.1
[sensors.heading]
noise_deg = 2
drift_deg_per_min = 1.5
[sensors.altimeter]
range = 10
[sensors.dvl]
range = 20
min_range = 0.5
""")
    sc = load_scenario(p)
    s = sc.sensors
    assert s.on and s.hud and s.seed == 9
    assert (s.specs["depth"].noise, s.specs["depth"].bias, s.specs["depth"].dropout) == (0.05, 0.5, 0.1)
    assert s.specs["heading"].noise == pytest.approx(math.radians(2))
    assert s.specs["heading"].drift == pytest.approx(math.radians(1.5) / 60)
    assert s.specs["altimeter"].range == 10 and (s.specs["dvl"].range, s.specs["dvl"].min_range) == (20, 0.5)


@pytest.mark.parametrize("text, fragment", [
    ("[sensors]\nhud = 1\n", "[sensors] hud: expected true or false"),
    ("[sensors]\nseed = -1\n", "[sensors] seed: expected a whole number"),
    ("[sensors]\nsonar = 3\n", "[sensors] sonar: unknown key"),
    ("[sensors.depth]\nnoise = -1\n", "[sensors.depth] noise: must be within 0 .. 10 m"),
    ("[sensors.depth]\ndropout = 2\n", "[sensors.depth] dropout: must be within 0 .. 1"),
    ("[sensors.dvl]\nrange = 0.1\n", "[sensors.dvl] range: 0.1 m is below min_range 0.3 m"),
    ("[sensors.heading]\ndrift_deg_per_min = 100\n", "[sensors.heading] drift_deg_per_min: must be within"),
    ("[sensors.altimeter]\ndrift = 1\n", "[sensors.altimeter] drift: unknown key"),
    ("[sensors]\ndepth = 3\n", "[sensors.depth] must be a table"),
])
def test_bad_sensor_sections_name_the_file_and_key(tmp_path, text, fragment):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(ScenarioError) as err:
        load_scenario(p)
    assert str(p) in str(err.value) and fragment in str(err.value), str(err.value)


# -- in a run -----------------------------------------------------------------------------------
def kaxan(*argv, timeout=600) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "kaxan.runner.cli", *map(str, argv)], capture_output=True,
                          text=True, timeout=timeout)


SCENARIO = """
[scenario]
mode = "normal"
duration = 30
[initial]
z = 4.0
[inputs]
depth_ref = 4.0
V1 = 1.5
V2 = 1.5
V3 = 0.0
[viewer]
seabed_depth = 40.0
[sensors]
seed = 3
[sensors.depth]
noise = 0.02
[[inject]]
t = 10.0
command = "sensor"
sensor = "dvl"
mode = "fail"
[[inject]]
t = 20.0
command = "sensor"
sensor = "dvl"
mode = "ok"
"""


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    """A headless run: 4 m deep over a 40 m seabed (DVL in range, altimeter not), the DVL failed
    from 10 s to 20 s by the scenario's schedule."""
    folder = tmp_path_factory.mktemp("sensors")
    sc = folder / "s.toml"
    sc.write_text(SCENARIO)
    csv = folder / "run.csv"
    proc = kaxan("run", "--scenario", sc, "--headless", "--speed", "0", "--no-stream", "--no-instructor",
                 "--telemetry", csv)
    assert proc.returncode == 0, proc.stderr
    return read_telemetry(csv), read_events(csv)


def test_the_telemetry_records_the_sensors_beside_the_truth(flown):
    data, _ = flown
    assert all(c in data for c in COLUMNS)
    t = data["time"]
    depth_error = data["sensor.depth"] - data["z"]
    assert abs(np.nanstd(depth_error) / 0.02 - 1) < 0.1 and abs(np.nanmean(depth_error)) < 0.005
    assert np.isnan(data["sensor.altitude"]).all()                      # 35 m above the seabed: beyond 30 m
    heading_error = data["sensor.heading"] - data["psi"]
    assert abs(np.std(heading_error) / math.radians(0.5) - 1) < 0.1


def test_an_instructors_sensor_failure_is_in_the_telemetry_from_its_step(flown):
    data, events = flown
    t = data["time"]
    failed = (t > 10.0 + 1e-9) & (t <= 20.0 + 1e-9)
    assert np.isnan(data["sensor.dvl_u"][failed]).all()
    assert not np.isnan(data["sensor.dvl_u"][~failed]).any()
    assert np.all((data["sensor.valid"][failed].astype(int) & 8) == 0)
    assert np.abs(data["sensor.dvl_u"][~failed] - data["u"][~failed]).max() < 0.06
    texts = [x for _, kind, x in events if kind == "inject"]
    assert any("dvl sensor failed (schedule)" in x for x in texts)
    assert any("dvl sensor healthy again (schedule)" in x for x in texts)


def test_a_hud_that_flies_by_the_instruments_gets_them_at_10_hz(tmp_path):
    from kaxan.runner.formats.scenario import default_scenario
    from kaxan.runner.formats.stream import StreamReceiver
    from kaxan.runner.live.app import RunConfig, Simulator
    import time

    sc = default_scenario("test")
    sc.sensors = SensorConfig(hud=True)
    rx = StreamReceiver("127.0.0.1", 0)
    try:
        sim = Simulator(RunConfig(fmu=REPO / "fmus" / "KaxanROV.fmu", scenario=sc, speed=0.0, duration=1.0,
                                  use_input=False, stream=rx.address, stream_rate=0, telemetry=tmp_path / "h.csv"),
                        log=lambda m: None)
        sim.run()
        sim.close()
        time.sleep(0.05)
        msgs = rx.poll()
    finally:
        rx.close()
    data = read_telemetry(tmp_path / "h.csv")
    with_sensors = [m for m in msgs if m.sensors is not None]
    assert len(msgs) == 101 and len(with_sensors) == 11            # 0.0, 0.1, ... 1.0 s
    for m in with_sensors:
        k = int(round(m.t / 0.01))
        assert m.sensors.hud and m.sensors.t == m.t
        assert m.sensors.depth == pytest.approx(data["sensor.depth"][k], abs=5e-5)     # to 4 decimals
        assert m.sensors.heading == pytest.approx(data["sensor.heading"][k], abs=5e-5)


def test_sensors_off_leave_no_columns(tmp_path):
    sc = tmp_path / "off.toml"
    sc.write_text("[scenario]\nduration = 0.5\n[sensors]\non = false\n")
    csv = tmp_path / "off.csv"
    proc = kaxan("run", "--scenario", sc, "--headless", "--speed", "0", "--no-stream", "--no-instructor",
                 "--no-plots", "--telemetry", csv)
    assert proc.returncode == 0, proc.stderr
    assert "sensor.depth" not in read_telemetry(csv)


@pytest.mark.slow
def test_a_controller_flying_on_the_sensors_holds_what_they_read(tmp_path):
    """KaxanAutopilot holds its depth input at Z_d: on a depth sensor reading 1 m deep it holds the
    vehicle 1 m shallower than on the truth."""
    autopilot = REPO / "fmus" / "KaxanAutopilot.fmu"
    sc = tmp_path / "bias.toml"
    sc.write_text("[scenario]\nmode = \"test\"\nduration = 40\n[inputs]\ndepth_ref = 6.0\nV1 = 0\nV2 = 0\n"
                  "[sensors.depth]\nbias = 1.0\nnoise = 0.0\n")
    ends = {}
    for flag in ((), ("--controller-sensors",)):
        csv = tmp_path / f"run{len(flag)}.csv"
        proc = kaxan("run", "--scenario", sc, "--controller", autopilot, *flag, "--headless", "--speed", "0",
                     "--no-stream", "--no-instructor", "--no-plots", "--telemetry", csv)
        assert proc.returncode == 0, proc.stderr
        ends[bool(flag)] = read_telemetry(csv)["z"][-1]
        if flag:
            assert "it reads the pilot's sensors" in proc.stderr + proc.stdout
    assert ends[False] == pytest.approx(6.0, abs=0.02)
    assert ends[True] == pytest.approx(5.0, abs=0.02)


def test_the_instructors_sensor_command_is_refused_with_sensors_off():
    from types import SimpleNamespace

    from kaxan.runner.formats.instructor import CommandError, command_from_words
    from kaxan.runner.live.injects import Injects, apply

    sim = SimpleNamespace(injects=Injects(SimpleNamespace(), True), t=0.0, test_mode=False, sensors=None)
    with pytest.raises(CommandError, match="no sensors"):
        apply(sim, command_from_words("sensor dvl fail"), "console")


@pytest.mark.parametrize("words, fragment", [
    ("sensor sonar fail", "sensor must be one of depth, heading, altimeter, dvl"),
    ("sensor depth drift 2", "only the heading sensor drifts"),
    ("sensor heading range 5", "only the altimeter and the dvl have a range"),
    ("sensor dvl dropout 1.5", "out of range 0..1"),
    ("sensor depth bias", "bias needs a value"),
    ("sensor depth fail 2", "fail takes no value"),
    ("sensor depth explode", "mode must be one of"),
])
def test_bad_sensor_commands_say_why(words, fragment):
    from kaxan.runner.formats.instructor import CommandError, command_from_words

    with pytest.raises(CommandError, match=fragment):
        command_from_words(words)


# -- the HUD flies by the instruments when the run says so --------------------------------------
def _hud_texts(ctx, msg) -> list[str]:
    from kaxan.viewer.hud import Hud, HudInfo

    hud = Hud(ctx, (1280, 720))
    hud.render_surface(HudInfo(state=msg, link="TEST", link_ok=True, seabed=20.0))
    return [text for panel, text in hud.last_texts if panel in ("status", "tape")]


def test_the_hud_shows_the_sensors_readings_instead_of_the_truth(ctx):
    from kaxan.runner.formats.stream import StateMessage

    truth = StateMessage(eta=(3.0, 4.0, 6.0, 0.0, 0.0, math.radians(30.0)), depth_ref=6.0)
    plain = _hud_texts(ctx, truth)
    assert any("DEPTH   6.00 m" in t for t in plain) and any("x    3.00 m" in t for t in plain)
    sensed = StateMessage(eta=truth.eta, depth_ref=6.0,
                          sensors=SensorMessage(depth=6.42, heading=math.radians(33.0), altitude=11.5,
                                                dvl=(0.31, -0.05, 0.0), valid=15, flags=1))
    texts = _hud_texts(ctx, sensed)
    assert any("DEPTH   6.42 m" in t for t in texts) and any("ALT    11.50 m" in t for t in texts)
    assert any("HDG   033" in t for t in texts) and any("HDG 033" in t for t in texts)   # nav panel, tape
    assert any("DVL fwd +0.31" in t for t in texts)
    assert not any(t.startswith("x ") for t in texts)             # a pilot has no position
    failed = StateMessage(eta=truth.eta, sensors=SensorMessage(depth=6.4, valid=1 | 2, failed=8, flags=1))
    texts = _hud_texts(ctx, failed)
    assert any("DVL  FAIL" in t for t in texts) and any("ALT  no echo" in t for t in texts)
    off = StateMessage(eta=truth.eta, depth_ref=6.0, sensors=SensorMessage(depth=6.42, valid=15, flags=0))  # hud off
    assert _hud_texts(ctx, off) == plain


def test_a_sensor_frozen_on_a_lost_sample_keeps_its_last_good_reading():
    cfg = SensorConfig()
    cfg.specs["depth"].noise, cfg.specs["depth"].dropout = 0.0, 0.5
    suite = SensorSuite(cfg, H, NAMES)
    k, last_good = 0, None
    while True:                                         # on until a sample is lost after a good one
        suite.update(k * H, truth(z=3.0 + 0.01 * k, altitude=10.0))
        if not math.isnan(suite.values[0]):
            last_good = 3.0 + 0.01 * k
        elif last_good is not None:
            break
        k += 1
    suite.inject("depth", "stuck")
    r = readings(suite, truth(z=9.0, altitude=10.0), 50, start=k + 1)
    assert np.all(r[:, 0] == pytest.approx(last_good)) and np.all(r[:, 6].astype(int) & 1)


def test_a_checkpointed_suite_reads_on_as_the_one_it_was_taken_from():
    """kaxan run --resume's share of the instruments: a suite loaded from another's checkpoint
    (through JSON, as on disk) gives the readings the first one goes on to give, bit for bit --
    a slow altimeter's held sample, dropouts, a failed DVL, a frozen compass, a changed drift."""
    import json

    from kaxan.runner.live.recovery import CheckpointError

    def config():
        cfg = SensorConfig(seed=9)
        cfg.specs["altimeter"].rate, cfg.specs["depth"].dropout = 2.0, 0.3
        return cfg
    out = truth(z=5.0, psi=0.3, altitude=12.0, u=0.2)
    a = SensorSuite(config(), H, NAMES)
    readings(a, out, 700)
    a.inject("dvl", "fail")
    a.inject("heading", "drift", math.radians(12.0) / 60.0)
    readings(a, out, 300, start=700)
    a.inject("heading", "stuck")
    a.inject("altimeter", "range", 50.0)
    readings(a, out, 77, start=1000)
    doc = json.loads(json.dumps(a.checkpoint(), allow_nan=False))       # strict JSON: no NaN, no inf
    b = SensorSuite(config(), H, NAMES)
    b.load_checkpoint(SensorSuite.check_checkpoint(doc, "x.", CheckpointError))
    a.inject("heading", "ok")
    b.inject("heading", "ok")
    ra, rb = readings(a, out, 900, start=1077), readings(b, out, 900, start=1077)
    assert ra.tobytes() == rb.tobytes()
    assert np.isnan(ra[:, 3]).all() and not np.isnan(ra[:, 2]).any()       # DVL failed, altimeter on
    fresh = readings(SensorSuite(config(), H, NAMES), out, 1977)[1077:]      # without the checkpoint
    assert fresh.tobytes() != ra.tobytes()
    bad = dict(doc, stuck=dict(doc["stuck"], heading=[1.0, 2.0]))
    with pytest.raises(CheckpointError, match=r"x\.stuck\.heading"):
        SensorSuite.check_checkpoint(bad, "x.", CheckpointError)
