"""Crash-safe attempts (issue 24): a checkpoint beside the telemetry every few seconds of
simulated time, and `kaxan run --resume RUN.csv` goes on with a killed attempt -- to the same
telemetry, bit for bit, that the attempt would have had without the kill."""
from __future__ import annotations

import base64
import json
import os
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from kaxan.runner.formats.telemetry import TelemetryError, read_events, read_telemetry
from kaxan.runner.live.recovery import DISK_CHECKPOINT_EVERY, checkpoint_path, load_checkpoint
from runner_helpers import REPO, require_kaxan_fmu

EXERCISE = REPO / "scenarios" / "exercises" / "01-descend-hold.toml"
GOOD = REPO / "scenarios" / "pad-scripts" / "exercises" / "01-descend-hold-good.toml"
KAXAN = [sys.executable, "-m", "kaxan.runner.cli"]


def _run(*args, cwd, check_rc=None, timeout=300):
    proc = subprocess.run([*KAXAN, "run", *map(str, args)], cwd=cwd, capture_output=True, text=True,
                          timeout=timeout)
    if check_rc is not None:
        assert proc.returncode == check_rc, proc.stdout[-2000:] + proc.stderr[-2000:]
    return proc


def _flying(csv, cwd, speed="4"):
    """`kaxan run` of exercise 01 with its good pad script, headless, paced (a Popen)."""
    return subprocess.Popen([*KAXAN, "run", "--scenario", str(EXERCISE), "--pad-script", str(GOOD), "--headless",
                             "--speed", speed, "--telemetry", str(csv), "--no-instructor", "--no-stream"],
                            cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for_checkpoint(proc, csv, at_least: float, timeout=120.0) -> dict:
    path = checkpoint_path(csv)
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout and proc.poll() is None:
        try:
            doc = load_checkpoint(path)
            if doc["time"] >= at_least:
                return doc
        except Exception:
            pass
        time.sleep(0.1)
    raise AssertionError(f"no checkpoint at t >= {at_least}: {proc.poll()} {proc.stderr.read() if proc.poll() is not None else ''}")


@pytest.fixture(scope="module")
def interrupted(tmp_path_factory):
    """A telemetry file and its checkpoint left by an attempt stopped by SIGTERM mid-exercise."""
    require_kaxan_fmu()
    folder = tmp_path_factory.mktemp("interrupted")
    csv = folder / "run.csv"
    proc = _flying(csv, folder)
    try:
        _wait_for_checkpoint(proc, csv, 2 * DISK_CHECKPOINT_EVERY)
        proc.send_signal(signal.SIGTERM)
        proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 143
    assert checkpoint_path(csv).is_file()          # an interrupted attempt keeps its checkpoint
    return csv


def _copy(interrupted, tmp_path):
    csv = tmp_path / "run.csv"
    shutil.copy(interrupted, csv)
    shutil.copy(checkpoint_path(interrupted), checkpoint_path(csv))
    doc = json.loads(checkpoint_path(csv).read_text())      # it names its telemetry: this copy
    doc["telemetry"]["path"] = str(csv.resolve())
    checkpoint_path(csv).write_text(json.dumps(doc))
    return csv, doc


@pytest.mark.slow
def test_sigkill_mid_exercise_then_resume_passes_with_the_telemetry_of_an_unbroken_run(tmp_path):
    require_kaxan_fmu()
    killed = tmp_path / "killed.csv"
    proc = _flying(killed, tmp_path)
    try:
        doc = _wait_for_checkpoint(proc, killed, 3 * DISK_CHECKPOINT_EVERY)
        time.sleep(1.0)                                  # rows after the checkpoint: flown again
        os.kill(proc.pid, signal.SIGKILL)
        proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == -signal.SIGKILL
    rows_at_kill = len(read_telemetry(killed)["time"])
    assert rows_at_kill > doc["telemetry"]["rows"] + 1
    resumed = _run("--resume", killed, "--headless", "--speed", "0", "--no-instructor", "--no-stream",
                   cwd=tmp_path, check_rc=0)
    assert "result: PASS" in resumed.stdout, resumed.stdout[-3000:]
    assert "interrupted and resumed from a checkpoint" in resumed.stdout      # the card says so
    assert not checkpoint_path(killed).exists()            # over: nothing left to resume
    unbroken = tmp_path / "unbroken.csv"
    _run("--scenario", EXERCISE, "--pad-script", GOOD, "--headless", "--speed", "0", "--no-instructor",
         "--no-stream", "--no-card", "--telemetry", unbroken, cwd=tmp_path, check_rc=0)
    a, b = read_telemetry(killed), read_telemetry(unbroken)
    assert len(a["time"]) == len(b["time"])
    differ = [c for c in a if c != "wall_time" and not np.array_equal(a[c], b[c], equal_nan=True)]
    assert differ == []                                   # bit for bit, every column but the clock
    kinds = [k for _, k, _ in read_events(killed)]
    assert kinds.count("start") == 1 and kinds.count("recover") == 1 and "pass" in kinds
    assert [k for _, k, _ in read_events(unbroken)] == [k for k in kinds if k != "recover"]


@pytest.mark.slow
def test_a_finished_attempt_removes_its_checkpoint_and_test_mode_writes_none(tmp_path):
    require_kaxan_fmu()
    done = tmp_path / "done.csv"
    _run("--scenario", EXERCISE, "--pad-script", GOOD, "--headless", "--speed", "0", "--no-instructor",
         "--no-stream", "--no-card", "--telemetry", done, cwd=tmp_path, check_rc=0)
    assert not checkpoint_path(done).exists()
    refused = _run("--resume", done, "--headless", cwd=tmp_path, check_rc=2)
    assert refused.stderr.count("\n") == 1 and "no checkpoint" in refused.stderr
    test = tmp_path / "test.csv"
    proc = subprocess.Popen([*KAXAN, "run", "--test", "--headless", "--speed", "4", "--duration", "25",
                             "--telemetry", str(test), "--no-instructor", "--no-stream", "--no-plots"],
                            cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    t0 = time.monotonic()
    while time.monotonic() - t0 < 120 and proc.poll() is None:
        try:
            if test.is_file() and len(read_telemetry(test)["time"]) > 1.5 * DISK_CHECKPOINT_EVERY / 0.01:
                break
        except TelemetryError:                  # created, its header not yet written
            pass
        time.sleep(0.2)
    proc.send_signal(signal.SIGTERM)
    proc.communicate(timeout=60)
    assert read_telemetry(test)["time"][-1] > DISK_CHECKPOINT_EVERY
    assert not checkpoint_path(test).exists()


def test_a_checkpoint_is_replaced_whole_or_not_at_all(tmp_path, monkeypatch):
    """A checkpoint whose writing fails (here: the disk refuses the sync) leaves the last one as it was."""
    from kaxan.runner.common import outputs
    from kaxan.runner.formats.scenario import load_scenario
    from kaxan.runner.controls.gamepad import init_pygame_input, load_pad_script
    from kaxan.runner.fmi.session import FMUSession
    from kaxan.runner.live.app import RunConfig, Simulator

    fmu = require_kaxan_fmu()
    init_pygame_input(True)
    sc = load_scenario(EXERCISE)
    csv = tmp_path / "a.csv"
    sim = Simulator(RunConfig(fmu=fmu, scenario=sc, speed=0.0, telemetry=csv, use_input=True,
                              pad_script=load_pad_script(GOOD), checkpoint_file=checkpoint_path(csv), quiet=True),
                    session=FMUSession(fmu, step_size=sc.step, start_values=sc.start_values()),
                    log=lambda m: None)
    sim._attempt_over = lambda: False                     # (as if interrupted: the checkpoint stays)
    try:
        sim.run(max_steps=round(1.5 * DISK_CHECKPOINT_EVERY / sc.step))
        first = load_checkpoint(checkpoint_path(csv))
        assert first["time"] == pytest.approx(DISK_CHECKPOINT_EVERY, abs=sc.step)
        sim.recorder = type(sim.recorder)(csv, sim.sensors.columns,      # (the pilot's instruments' columns)
                                          append=(first["telemetry"]["bytes"], first["telemetry"]["rows"]))

        def full(fd):
            raise OSError(28, "No space left on device")
        monkeypatch.setattr(outputs.os, "fsync", full)
        with pytest.raises(outputs.OutputError, match="disk is full|No space"):
            sim.write_checkpoint()
        again = load_checkpoint(checkpoint_path(csv))
        assert again["time"] == first["time"] and again["fmu_state"] == first["fmu_state"]
        assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []   # no temporary left
    finally:
        sim.close()


@pytest.mark.parametrize("spoil, says", [
    (lambda d, raw: raw[: len(raw) // 2], "not JSON"),
    (lambda d, raw: json.dumps(dict(d, format="other")), "not a kaxan checkpoint"),
    (lambda d, raw: json.dumps(dict(d, version=99)), "version 99"),
    (lambda d, raw: json.dumps(dict(d, time="soon")), "time: not a finite number"),
    (lambda d, raw: json.dumps(dict(d, fmu_state="**not base64**")), "fmu_state: not base64"),
    (lambda d, raw: json.dumps(dict(d, fmu_state=base64.b64encode(b"garbage" * 50).decode())), "fmu_state"),
    (lambda d, raw: json.dumps(dict(d, operator=dict(d["operator"], depth_ref=None))), "operator.depth_ref"),
    (lambda d, raw: json.dumps(dict(d, injects=dict(d["injects"], stuck=[1, 2]))), "injects.stuck"),
    (lambda d, raw: json.dumps({k: v for k, v in d.items() if k != "sensors"}), "sensors: missing"),
    (lambda d, raw: json.dumps(dict(d, sensors=dict(d["sensors"], failed={"depth": 1}))), "sensors.failed.depth"),
    (lambda d, raw: json.dumps(dict(d, sensors=dict(d["sensors"], drift="far"))), "sensors.drift"),
    (lambda d, raw: json.dumps(dict(d, sensors=[])), "sensors"),
    (lambda d, raw: json.dumps(dict(d, scenario=dict(d["scenario"], sha256="0" * 64))), "not the one the attempt"),
    (lambda d, raw: json.dumps(dict(d, telemetry=dict(d["telemetry"], bytes=10 ** 12))), "fewer than"),
    (lambda d, raw: json.dumps(dict(d, telemetry=dict(d["telemetry"], path="/elsewhere.csv"))), "not of"),
    (lambda d, raw: "[]", "not a kaxan checkpoint"),
    (lambda d, raw: b"\xff\xfe\x00", "not JSON"),
])
@pytest.mark.slow
def test_a_checkpoint_that_cannot_be_resumed_is_one_line_and_exit_2_and_the_telemetry_stays(interrupted, tmp_path,
                                                                                            spoil, says):
    csv, doc = _copy(interrupted, tmp_path)
    raw = checkpoint_path(csv).read_text()
    bad = spoil(doc, raw)
    checkpoint_path(csv).write_bytes(bad if isinstance(bad, bytes) else bad.encode())
    before = csv.read_bytes()
    proc = _run("--resume", csv, "--headless", "--speed", "0", "--no-instructor", "--no-stream", cwd=tmp_path,
                check_rc=2)
    assert proc.stderr.count("\n") == 1 and says in proc.stderr, proc.stderr
    assert "Traceback" not in proc.stderr
    assert csv.read_bytes() == before                  # nothing cut, nothing appended


def test_resume_takes_the_attempt_as_it_was_flown(interrupted, tmp_path):
    csv, _ = _copy(interrupted, tmp_path)
    for extra in (["--scenario", EXERCISE], ["--test"], ["--telemetry", tmp_path / "x.csv"],
                  ["--pad-script", GOOD]):
        proc = _run("--resume", csv, "--headless", *extra, cwd=tmp_path, check_rc=2)
        assert proc.stderr.count("\n") == 1 and extra[0] in proc.stderr


@pytest.mark.slow
def test_an_interrupted_attempt_resumed_then_interrupted_again_goes_on_from_the_newer_checkpoint(interrupted, tmp_path):
    csv, doc = _copy(interrupted, tmp_path)
    proc = subprocess.Popen([*KAXAN, "run", "--resume", str(csv), "--headless", "--speed", "4", "--no-instructor",
                             "--no-stream"], cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        newer = _wait_for_checkpoint(proc, csv, doc["time"] + DISK_CHECKPOINT_EVERY - 0.5)
        proc.send_signal(signal.SIGINT)
        proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130 and newer["steps"] > doc["steps"]
    final = _run("--resume", csv, "--headless", "--speed", "0", "--no-instructor", "--no-stream", "--no-card",
                 cwd=tmp_path, check_rc=0)
    assert "result: PASS" in final.stdout
    t = read_telemetry(csv)["time"]
    assert (np.diff(t) > 0).all()                      # one attempt: the time never steps back
    assert [k for _, k, _ in read_events(csv)].count("recover") == 2


SENSOR_SEA = """
[sensors]
seed = 3
[sensors.depth]
dropout = 0.2             # a fifth of the samples lost, drawn by the step number
[sensors.altimeter]
rate = 3.0                # Hz: held between samples (the checkpoint keeps the held one)
[sensors.heading]
drift_deg_per_min = 2.0

[[inject]]
t = 2.0
command = "sensor"
sensor = "heading"
mode = "drift"
value = 30.0              # deg/min from t = 2 s: 2.5 deg by the checkpoint at 5 s

[[inject]]
t = 3.0
command = "sensor"
sensor = "dvl"
mode = "fail"

[[inject]]
t = 4.0
command = "sensor"
sensor = "depth"
mode = "stuck"

[[inject]]
t = 6.5
command = "sensor"
sensor = "depth"
mode = "ok"

[[inject]]
t = 8.0
command = "sensor"
sensor = "heading"
mode = "ok"
"""


@pytest.mark.slow
def test_the_pilots_instruments_resume_as_they_were_failures_drift_and_held_samples(tmp_path):
    """The sensors' state the instructor and the scenario gave them before the checkpoint (a
    failed DVL, a frozen depth gauge, a drifting gyro, a slow altimeter's held sample) is in the
    checkpoint, and a killed attempt resumed writes the sensor columns of the unbroken one, bit
    for bit -- also after the injects that come after the checkpoint (the frozen gauge released,
    the gyro re-aligned)."""
    require_kaxan_fmu()
    scenario = tmp_path / "sensors.toml"
    scenario.write_text(EXERCISE.read_text() + SENSOR_SEA)
    killed = tmp_path / "killed.csv"
    proc = subprocess.Popen([*KAXAN, "run", "--scenario", str(scenario), "--pad-script", str(GOOD), "--headless",
                             "--speed", "3", "--telemetry", str(killed), "--no-instructor", "--no-stream"],
                            cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        doc = _wait_for_checkpoint(proc, killed, DISK_CHECKPOINT_EVERY)
        os.kill(proc.pid, signal.SIGKILL)
        proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert doc["time"] < 6.5                            # the later injects come after it
    s = doc["sensors"]
    assert s["failed"]["dvl"] is True and s["stuck"]["depth"] is not None and s["failed"]["depth"] is False
    assert s["specs"]["heading"]["drift"] == pytest.approx(np.radians(30.0) / 60.0)
    # the gyro's drift so far: 2 deg/min from 0 s folded in at 2 s, then 30 deg/min from there
    drift_so_far = s["drift"][0] + s["specs"]["heading"]["drift"] * (doc["time"] - s["drift"][1])
    assert np.degrees(drift_so_far) == pytest.approx(2.0 * 2.0 / 60 + 30.0 * (doc["time"] - 2.0) / 60, abs=2e-3)
    assert s["last_sample"]["altimeter"] == int(np.floor(doc["time"] * 3.0 + 1e-9))
    resumed = _run("--resume", killed, "--headless", "--speed", "0", "--no-instructor", "--no-stream", "--no-card",
                   cwd=tmp_path, check_rc=0)
    assert "result: PASS" in resumed.stdout, resumed.stdout[-3000:]
    unbroken = tmp_path / "unbroken.csv"
    _run("--scenario", scenario, "--pad-script", GOOD, "--headless", "--speed", "0", "--no-instructor",
         "--no-stream", "--no-card", "--telemetry", unbroken, cwd=tmp_path, check_rc=0)
    a, b = read_telemetry(killed), read_telemetry(unbroken)
    assert len(a["time"]) == len(b["time"])
    differ = [c for c in a if c != "wall_time" and not np.array_equal(a[c], b[c], equal_nan=True)]
    assert differ == []
    # and the columns say what was done to the instruments, on both sides of the checkpoint
    t, depth, dvl, heading, psi = b["time"], b["sensor.depth"], b["sensor.dvl_u"], b["sensor.heading"], b["psi"]
    after = (t > doc["time"]) & (t < 6.5)
    assert np.isnan(dvl[t > 3.0 + 0.1]).all() and np.isfinite(dvl[t < 3.0]).all()
    assert len(np.unique(depth[(t > 4.1) & (t < 6.5)])) == 1 and after.any()       # frozen
    assert np.isnan(depth[t > 6.6]).mean() == pytest.approx(0.2, abs=0.03)           # the dropouts again
    late = (t > 8.1) & (t < 9.0)           # re-aligned at 8 s: the scenario's 2 deg/min from there
    assert np.degrees(np.median(heading[late] - psi[late])) == pytest.approx(2.0 * 0.55 / 60, abs=0.1)
    before = (t > 7.5) & (t < 8.0)
    assert np.degrees(np.median(heading[before] - psi[before])) == pytest.approx(
        2.0 * 2.0 / 60 + 30.0 * (7.75 - 2.0) / 60, abs=0.2)
