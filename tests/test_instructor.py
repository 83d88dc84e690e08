"""The instructor's port and console (issue 14): each inject changes the run as it must and lands in
the telemetry on the row of the step that first runs with it; the port refuses bad tokens,
malformed commands, floods and anything a fuzzer sends, changing nothing; one-shot calls of
`kaxan instructor` against a headless run; a console that goes away leaves the run going; the
terminal UI sends what is typed.

The runs here are stepped by hand (the loop's own methods, as ``Simulator.run`` calls them), so
each command arrives at a known step; the one-shot test drives a real `kaxan run` process.
"""
from __future__ import annotations

import json
import math
import os
import random
import re
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

from kaxan.runner.formats.control import ControlClient
from kaxan.runner.formats.instructor import (MAX_CONSOLES, MAX_ERRORS, MAX_MESSAGES_PER_SECOND, CommandError,
                                             command_from_words, parse_command, parse_schedule)
from kaxan.runner.formats.scenario import ScenarioError, load_scenario
from kaxan.runner.formats.telemetry import read_events, read_telemetry
from runner_helpers import REPO, require_kaxan_fmu

H = 0.016
TOKEN = "test-token-0123456789"

SCENARIO = """
[scenario]
name = "instructor test"
mode = "normal"
step = 0.016
[initial]
z = 5.0
[inputs]
V1 = {v}
V2 = {v}
V3 = 0.0
depth_ref = 5.0
heading_ref = 0.0
depth_hold = true
heading_hold = true
[viewer]
seabed_depth = 12.0
{extra}
"""


def scenario(tmp_path, v=0.0, extra="", name="sc.toml"):
    p = tmp_path / name
    p.write_text(SCENARIO.format(v=v, extra=extra))
    return load_scenario(p)


class Run:
    """A Simulator stepped by hand, as Simulator.run() steps it (events, update, checkpoints)."""

    def __init__(self, tmp_path, sc, port=None, name="run"):
        from kaxan.runner.live.app import RunConfig, Simulator

        fmu = require_kaxan_fmu()
        self.csv = tmp_path / f"{name}.csv"
        self.sim = Simulator(RunConfig(fmu=fmu, scenario=sc, speed=0, telemetry=self.csv, use_input=False,
                                       quiet=True, instructor=port), log=lambda m: None)
        sim = self.sim
        sim._process_events()
        values = sim.input_values()
        sim._record(values, sim._judge(values))
        if sim._checkpointing:
            sim.checkpoint()

    def step(self, n=1):
        sim = self.sim
        for _ in range(n):
            sim._process_events()
            if sim.paused:
                sim._keep_alive()
                continue
            sim._update()
            if sim._checkpointing and sim.t >= sim._next_checkpoint - 1e-9:
                sim.checkpoint()
            sim._draw()

    def y(self, name):
        return self.sim.outputs[name]

    def close(self):
        self.sim.close()


class Console:
    """A raw console on the port, pumped together with the run (one thread)."""

    def __init__(self, run: Run, token=TOKEN):
        self.run = run
        self.c = ControlClient(*run.sim.instructor.address)
        self.c.send({"type": "hello", "version": 1, "role": "instructor", "token": token})
        self.seen = []
        self._id = 0
        self.welcome = self.wait(lambda m: m["type"] in ("welcome", "refused"))

    def wait(self, want, polls=400):
        for _ in range(polls):
            self.run.sim._process_events()
            for m in self.c.poll():
                self.seen.append(m)
                if want(m):
                    return m
            time.sleep(0.002)
        raise AssertionError(f"no answer; seen {self.seen[-5:]}")

    def send(self, words):
        self._id += 1
        self.c.send(command_from_words(words).message(self._id))
        i = self._id
        return self.wait(lambda m: m["type"] == "reply" and m.get("id") == i)

    def close(self):
        self.c.close()


@pytest.fixture
def port():
    from kaxan.runner.live.instructor import InstructorPort

    p = InstructorPort("127.0.0.1", 0, token=TOKEN, log=lambda m: None, discovery=False)
    yield p
    p.close()


def event_row(csv, text):
    """(row time, kind) of the event whose text starts with ``text``."""
    hits = [(t, k) for t, k, x in read_events(csv) if x.startswith(text)]
    assert len(hits) == 1, (text, read_events(csv))
    return hits[0]


def row_of(data, t):
    return int(np.argmin(np.abs(data["time"] - t)))


# --------------------------------------------------------------------------------------------
# commands as words and as wire messages
# --------------------------------------------------------------------------------------------
def test_words_and_messages_are_checked_field_by_field():
    c = command_from_words("current 0.4 90")
    assert (c.name, c.values) == ("current", {"speed": 0.4, "towards_deg": 90.0, "ramp": 10.0})
    assert parse_command(c.message(3)).values == c.values
    assert command_from_words(["fault", "3", "efficiency", "0.2"]).values == {"thruster": 3, "mode": "efficiency",
                                                                              "value": 0.2}
    assert command_from_words("fault 2 stuck").values["value"] is True
    assert command_from_words("fault 2 stuck off").values["value"] is False
    assert command_from_words("bias heading -10").values["value"] == pytest.approx(math.radians(-10))
    assert command_from_words("padloss").values == {"on": True}
    assert command_from_words("fog default").values == {"distance": None}
    assert command_from_words('mark "lost the leg"').values == {"text": "lost the leg"}
    bad = {"warp 9": "unknown command 'warp'", "current 3 90": "speed = 3 out of range 0..2",
           "current 0.4": "usage: current SPEED", "fault 5 efficiency 0.5": "thruster must be 1, 2, 3 or 4",
           "fault 1 efficiency 1.5": "value = 1.5 out of range 0..1", "fault 1 wobbly": "mode must be one of",
           "bias depth nan": "must be finite", "bias pressure 1": "sensor must be depth or heading",
           "fog 0.5": "distance = 0.5 out of range", "freeze maybe": "expected on or off",
           "mark a|b": "may not hold", "teleport 0 0 -1": "z = -1 out of range", "": "no command"}
    for words, message in bad.items():
        with pytest.raises(CommandError) as err:
            command_from_words(words)
        assert message in str(err.value), (words, str(err.value))
    wire = {'{"command": "current", "speed": "fast", "towards_deg": 0}': "speed must be a number, got \"fast\"",
            '{"command": "current", "speed": true, "towards_deg": 0}': "speed must be a number, got true",
            '{"command": "current", "speed": 1e400, "towards_deg": 0}': "must be finite",
            '{"command": "fault", "thruster": 1.0, "mode": "clear"}': "thruster must be 1, 2, 3 or 4",
            '{"command": "fault", "thruster": 1, "mode": "clear", "value": 1}': "clear takes no value",
            '{"command": "freeze", "on": "yes"}': "on must be true or false",
            '{"command": "mark", "text": ["a"]}': "text must be a string",
            '{"command": "reset", "now": true}': "unknown field(s) \"now\"",
            '{"command": 7}': "no command name", '[1, 2]': "must be a JSON object"}
    for text, message in wire.items():
        with pytest.raises(CommandError) as err:
            parse_command(json.loads(text))
        assert message in str(err.value), (text, str(err.value))


def test_a_scenario_schedules_the_same_commands_checked_by_the_reader(tmp_path):
    sc = scenario(tmp_path, extra="""
[[inject]]
t = 2.0
command = "current"
speed = 0.3
towards_deg = 180
ramp = 0
[[inject]]
t = 1.0
command = "fault"
thruster = 3
mode = "efficiency"
value = 0.3
""")
    assert [(s.t, s.command.name) for s in sc.injects] == [(1.0, "fault"), (2.0, "current")]
    for body, message in [('[[inject]]\nt = 1\ncommand = "freeze"', "freeze cannot be scheduled"),
                          ('[[inject]]\nt = -1\ncommand = "mark"\ntext = "x"', "t: expected a time >= 0"),
                          ('[[inject]]\nt = 1\ncommand = "bias"\nsensor = "depth"\nvalue = 99',
                           "value = 99 out of range"),
                          ('[[inject]]\nt = 1\ncommand = "launch"', "unknown command"),
                          ('inject = 3', "inject must be an array of tables")]:
        p = tmp_path / "bad.toml"
        text = SCENARIO.format(v=0.0, extra=body)
        p.write_text(body + "\n" + SCENARIO.format(v=0.0, extra="") if body.startswith("inject =") else text)
        with pytest.raises(ScenarioError) as err:
            load_scenario(p)
        assert str(p) in str(err.value) and message in str(err.value), str(err.value)
    problems = []
    assert parse_schedule([{"t": 1, "command": "mark", "text": "ok"}, 5], "f.toml", problems)[0].t == 1.0
    assert problems == ["f.toml: [[inject]] #2: must be a table"]


# --------------------------------------------------------------------------------------------
# each inject, through the port, against the real FMU
# --------------------------------------------------------------------------------------------
def test_thruster_faults_and_sensor_biases_change_the_run_from_their_step(tmp_path, port):
    """A: commanded by the console; B: the same run without injects (the reference)."""
    a = Run(tmp_path, scenario(tmp_path, v=3.0), port, "a")
    b = Run(tmp_path, scenario(tmp_path, v=3.0, name="b.toml"), None, "b")
    con = Console(a)
    assert con.welcome["type"] == "welcome" and con.welcome["run"]["fault_inputs"] is True
    replies = {}

    def both(n):
        a.step(n)
        b.step(n)

    def inject(words):
        r = con.send(words)
        assert r["ok"], r
        assert r["t"] == pytest.approx(a.sim.t)
        replies[words] = r
        return r

    both(30)
    inject("fault 1 efficiency 0.25")
    both(190)                       # 3 s: the thrust has settled
    assert a.y("F1") == pytest.approx(0.25 * b.y("F1"), rel=1e-3) and b.y("F1") > 10.0
    assert abs(a.y("F3")) > 3 * abs(b.y("F3"))            # heading hold fights the yaw of the weak thruster
    inject("fault 1 clear")
    inject("fault 2 reversed")
    both(190)
    assert a.y("F1") == pytest.approx(b.y("F1"), rel=1e-3)
    # it gets -3 V and pushes backwards (less: the Tecnadyne's backward curve, thesis table 3.18)
    assert a.y("V2") == pytest.approx(-3.0) and b.y("V2") == pytest.approx(3.0)
    assert a.y("F2") < -10.0 and b.y("F2") > 20.0
    inject("fault 2 clear")
    both(190)
    inject("fault 1 stuck")
    a.sim.V_cmd[:2] = b.sim.V_cmd[:2] = [1.0, 1.0]      # the pilot eases off
    both(120)
    assert b.y("V1") == pytest.approx(1.0) and a.y("V1") == pytest.approx(3.0, abs=0.01)   # it kept 3 V
    assert a.y("V2") == pytest.approx(1.0)
    inject("fault 1 clear")
    a.sim.V_cmd[:2] = b.sim.V_cmd[:2] = [0.0, 0.0]
    inject("bias depth 0.5")
    inject("bias heading 10")
    both(1900)                      # 30 s: the holds settle on what the sensors say
    assert a.y("z") == pytest.approx(4.5, abs=0.03) and b.y("z") == pytest.approx(5.0, abs=0.03)
    assert math.degrees(a.y("psi")) == pytest.approx(-10.0, abs=0.5)
    assert math.degrees(b.y("psi")) == pytest.approx(0.0, abs=0.5)
    status = a.sim.status()
    assert status["sensor_bias"] == {"depth": 0.5, "heading": pytest.approx(math.radians(10))}
    assert status["thruster_faults"] == {}              # the instructor's faults are not on the trainee's HUD
    con.close()
    a.close()
    b.close()
    d = read_telemetry(a.csv)
    for words, column, before, after in [("fault 1 efficiency 0.25", "thruster1_efficiency", 1.0, 0.25),
                                         ("fault 2 reversed", "thruster2_reversed", 0.0, 1.0),
                                         ("fault 1 stuck", "thruster1_stuck", 0.0, 1.0),
                                         ("bias depth 0.5", "depth_bias", 0.0, 0.5)]:
        text = command_from_words(words).text()
        t, kind = event_row(a.csv, text + " (console)")
        assert kind == "inject" and t == pytest.approx(replies[words]["t"] + H, abs=1e-9)   # the step it is in
        k = row_of(d, t)
        assert d[column][k - 1] == before and d[column][k] == after, (words, d[column][k - 1:k + 1])
    assert set(d["structure_contact"]) == {0.0} and set(d["seabed_contact"]) == {0.0}


def test_current_freeze_pad_loss_teleport_fog_mark_and_reset(tmp_path, port):
    run = Run(tmp_path, scenario(tmp_path), port)
    con = Console(run)
    sim = run.sim
    run.step(10)
    r = con.send("current 0.5 90 2")
    run.step(5 * 62)
    assert run.y("y") > 0.5 and abs(run.y("x")) < 0.2          # carried east
    # freeze: time stands still and the trainee cannot resume it
    r_freeze = con.send("freeze on")
    t0 = sim.t
    run.step(50)
    sim._act("unpause")
    run.step(50)
    assert sim.t == t0 and sim.paused
    con.send("freeze off")
    run.step(5)
    assert sim.t == pytest.approx(t0 + 5 * H)
    # pad loss: failsafe until the instructor gives the link back (the trainee's Enter does not)
    con.send("padloss on")
    run.step(20)
    sim._act("resume")
    assert sim.failsafe and sim.failsafe_reason.startswith("pad link lost")
    con.send("padloss off")
    run.step(5)
    assert not sim.failsafe
    # teleport: at rest, where asked, the clock going on; set-points follow
    t_before = sim.t
    r_tel = con.send("teleport 3 4 6 90")
    run.step(1)
    assert sim.t == pytest.approx(t_before + H)
    assert (run.y("x"), run.y("y"), run.y("z")) == pytest.approx((3.0, 4.0, 6.0), abs=0.01)
    assert math.degrees(run.y("psi")) == pytest.approx(90.0, abs=0.2) and abs(run.y("u")) < 0.02
    assert sim.depth_ref == 6.0 and math.degrees(sim.heading_ref) == pytest.approx(90.0)
    refused = con.send("teleport 0 0 11.9")                   # seabed at 12 m
    assert not refused["ok"] and "not above the seabed" in refused["error"]
    con.send("fog 8")
    assert sim.status()["fog"] == 8.0
    con.send("fog default")
    assert sim.status()["fog"] is None
    con.send('mark "trainee looked away"')
    run.step(60)
    con.send("reset")
    run.step(3)
    assert sim.t == pytest.approx(3 * H) and abs(run.y("x")) < 0.01 and abs(run.y("z") - 5.0) < 0.01
    con.close()
    run.close()
    d = read_telemetry(run.csv)
    t, _ = event_row(run.csv, "current 0.50 m/s towards 090° over 2 s (console)")
    k = row_of(d, t)
    assert t == pytest.approx(r["t"] + H)
    assert d["current_speed"][k - 1] == 0.0 and d["current_speed"][k] == pytest.approx(0.5 * H / 2.0)
    end = row_of(d, r["t"] + 2.0)
    assert d["current_speed"][end] == pytest.approx(0.5) and d["current_beta"][end] == pytest.approx(math.pi / 2)
    assert d["current_speed"][k:end + 1].tolist() == pytest.approx(np.linspace(0.5 * H / 2, 0.5, end - k + 1))
    assert event_row(run.csv, "frozen (console)")[0] == pytest.approx(r_freeze["t"] + H)
    t_fs, _ = event_row(run.csv, "pad link lost (failsafe) (console)")
    assert d["failsafe"][row_of(d, t_fs)] == 1 and d["failsafe"][row_of(d, t_fs) - 1] == 0
    t_tp, _ = event_row(run.csv, "teleport to x 3.00 m")
    assert t_tp == pytest.approx(r_tel["t"] + H) and d["x"][row_of(d, t_tp)] == pytest.approx(3.0, abs=0.01)
    assert event_row(run.csv, "trainee looked away")[1] == "mark"
    kinds = [k for _, k, _ in read_events(run.csv)]
    assert "rewind" in kinds and kinds.count("inject") == 9       # the refused teleport is not there
    # the report card of the recording has the injects (session events) and judges it through
    from kaxan.runner.training.report import judge
    card, _, _ = judge(run.csv)
    assert sorted((t, x) for t, k, x in card.events if k == "inject") == \
        sorted((t, x) for t, k, x in read_events(run.csv) if k == "inject")    # (the card sorts by time)


def test_scheduled_injects_fire_at_their_time(tmp_path):
    sc = scenario(tmp_path, v=2.0, extra="""
[[inject]]
t = 0.5
command = "fault"
thruster = 2
mode = "efficiency"
value = 0.0
[[inject]]
t = 1.0
command = "mark"
text = "scheduled note"
""")
    run = Run(tmp_path, sc)
    run.step(100)
    assert run.y("F2") == 0.0 and run.y("F1") > 3.0          # (2 V)
    run.close()
    d = read_telemetry(run.csv)
    t, kind = event_row(run.csv, "thruster 2 efficiency 0.00 (schedule)")
    k = row_of(d, t)
    # the first step that starts at t = 0.5 s or later runs with it (its row: the end of that step)
    assert kind == "inject" and d["time"][k - 2] < 0.5 <= d["time"][k - 1]
    assert d["thruster2_efficiency"][k - 1] == 1.0 and d["thruster2_efficiency"][k] == 0.0
    assert event_row(run.csv, "scheduled note (schedule)")[0] == pytest.approx(1.0 + H, abs=H)


def test_without_fault_inputs_only_a_dead_thruster_1_or_2_is_emulated(tmp_path, port):
    """An FMU built before the fault inputs: the 0 V fallback, and a clear refusal for the rest."""
    from kaxan.runner.live.app import RunConfig, Simulator
    from runner_helpers import FakeSession

    sc = scenario(tmp_path, v=2.0)
    sim = Simulator(RunConfig(fmu="x.fmu", scenario=sc, speed=0, use_input=False, quiet=True, instructor=port),
                    session=FakeSession({"z": 5.0}), log=lambda m: None)
    assert not sim.fault_inputs and not sim.contact_outputs

    class R:          # enough of Run for Console
        pass
    r = R()
    r.sim = sim
    con = Console(r)
    refused = con.send("fault 3 efficiency 0.5")
    assert not refused["ok"] and "no fault inputs" in refused["error"]
    assert not con.send("bias depth 1")["ok"]
    assert con.send("fault 1 efficiency 0")["ok"]
    assert sim.input_values()[:4] == [0.0, 2.0, 0.0, 0.0] and len(sim.input_values()) == 11
    con.close()
    sim.close()
    # and a scenario that needs them is refused up front by validate()
    from fmpy import read_model_description
    md = read_model_description(str(require_kaxan_fmu()))
    md.modelVariables = [v for v in md.modelVariables if not v.name.startswith(("thruster", "depth_bias",
                                                                                 "heading_bias"))]
    bad = scenario(tmp_path, extra='[[inject]]\nt = 1\ncommand = "fault"\nthruster = 3\nmode = "stuck"', name="n.toml")
    with pytest.raises(ScenarioError, match="no fault inputs"):
        bad.validate(md)


# --------------------------------------------------------------------------------------------
# the port under attack
# --------------------------------------------------------------------------------------------
def _raw(port):
    s = socket.create_connection(port.address, timeout=5)
    s.setblocking(False)
    return s


def _drain(sim, socks, rounds=60):
    """Poll the port and read what each socket got: {socket: [messages]}, and which were closed."""
    got = {s: b"" for s in socks}
    closed = set()
    for _ in range(rounds):
        sim._process_events()
        for s in socks:
            if s in closed:
                continue
            try:
                data = s.recv(1 << 20)
                if not data:
                    closed.add(s)
                got[s] += data
            except BlockingIOError:
                pass
            except OSError:
                closed.add(s)
        time.sleep(0.005)
    return {s: [json.loads(x) for x in got[s].splitlines() if x.strip()] for s in socks}, closed


@pytest.mark.slow
def test_the_port_refuses_bad_tokens_malformed_commands_and_floods_and_nothing_changes(tmp_path, port):
    run = Run(tmp_path, scenario(tmp_path), port)
    sim = run.sim
    before = (list(sim.injects.efficiency), sim.injects.depth_bias, sim.injects.ramp, sim.paused, sim.failsafe,
              sim.t, list(sim._session_events))
    hello = {"type": "hello", "version": 1, "role": "instructor"}
    wrong, untyped, early, window = (_raw(port) for _ in range(MAX_CONSOLES))
    wrong.sendall(json.dumps({**hello, "token": "guess"}).encode() + b"\n")
    untyped.sendall(json.dumps({**hello, "token": 12345}).encode() + b"\n")
    early.sendall(b'{"type": "command", "command": "freeze"}\n')
    window.sendall(json.dumps({**hello, "role": "window", "token": TOKEN}).encode() + b"\n")
    got, closed = _drain(sim, [wrong, untyped, early, window])
    old = _raw(port)
    old.sendall(json.dumps({**hello, "version": 0, "token": TOKEN}).encode() + b"\n")
    got2, closed2 = _drain(sim, [old])
    got.update(got2)
    assert closed | closed2 == {wrong, untyped, early, window, old}
    reasons = [got[s][0]["error"] for s in (wrong, untyped, early, window, old)]
    assert reasons[0] == reasons[1] == "wrong token" and "hello with the token first" in reasons[2]
    assert "role must be" in reasons[3] and "protocol version" in reasons[4]
    # an authenticated console sending junk: each line answered, the connection kept
    good = _raw(port)
    good.sendall(json.dumps({**hello, "token": TOKEN}).encode() + b"\n")
    rng = random.Random(14)
    junk = [bytes(rng.randrange(256) for _ in range(rng.randrange(1, 300))).replace(b"\n", b"") + b"\n"
            for _ in range(6)]
    junk += [b"x" * 100_000 + b"\n",                                    # a huge line
             b'{"type": "command", "command": "current", "speed": "0.4", "towards_deg": 90}\n',
             b'{"type": "command", "command": "fault", "thruster": 3, "mode": "efficiency", "value": NaN}\n',
             b'{"type": "command", "command": "bias", "sensor": "depth", "value": Infinity}\n',
             b'[' * 50_000 + b'\n',                                     # nested too deeply / too long
             b'{"type": "command", "command": "fault", "thruster": true, "mode": "clear"}\n',
             b'{"type": "order", "command": "freeze"}\n', b'"just a string"\n', b'{"no": "type"}\n']
    good.sendall(b"".join(junk))
    got, closed = _drain(sim, [good], rounds=120)
    answers = got[good]
    assert good not in closed and answers[0]["type"] == "welcome"
    errors = [m for m in answers[1:] if m["type"] in ("error", "reply")]
    assert len(errors) == len(junk), [m for m in answers]
    assert all(m.get("ok") is not True for m in errors)
    assert any("longer than 4096 bytes" in m.get("error", "") for m in errors)
    assert any("value must be finite" in m.get("error", "") for m in errors)
    assert sum(1 for m in answers if m["type"] == "refused") == 0
    after = (list(sim.injects.efficiency), sim.injects.depth_bias, sim.injects.ramp, sim.paused, sim.failsafe,
             sim.t, list(sim._session_events))
    assert after == before                                            # nothing changed
    # more errors than MAX_ERRORS: the connection is closed
    good.sendall(b"nonsense\n" * (MAX_ERRORS - len(junk) + 2))
    got, closed = _drain(sim, [good])
    assert good in closed and got[good][-1]["type"] == "refused"
    # a flood: closed once it passes MAX_MESSAGES_PER_SECOND
    flood = _raw(port)
    flood.sendall(json.dumps({**hello, "token": TOKEN}).encode() + b"\n"
                  + b'{"type": "command", "command": "status"}\n' * (3 * MAX_MESSAGES_PER_SECOND))
    got, closed = _drain(sim, [flood])
    assert flood in closed and got[flood][-1] == {"type": "refused",
                                                  "error": f"flood: more than {MAX_MESSAGES_PER_SECOND} messages a second"}
    # too many connections: the extra ones are closed at once; a silent one times out
    many = []
    for _ in range(MAX_CONSOLES + 2):
        many.append(_raw(port))
        sim._process_events()                                       # accepted (or turned away)
    _, closed = _drain(sim, many, rounds=20)
    assert len(closed) == 2
    for s in many:
        s.close()
    _drain(sim, [], rounds=5)
    silent = _raw(port)
    _, closed = _drain(sim, [silent], rounds=5)
    assert not closed
    port.clock = lambda: time.monotonic() + 60.0                    # HELLO_TIMEOUT later
    got, closed = _drain(sim, [silent], rounds=5)
    port.clock = time.monotonic
    assert silent in closed and "no hello within" in got[silent][-1]["error"]
    assert after == (list(sim.injects.efficiency), sim.injects.depth_bias, sim.injects.ramp, sim.paused,
                     sim.failsafe, sim.t, list(sim._session_events))
    # and the port still works for a good console
    con = Console(run)
    assert con.send("fault 4 efficiency 0.5")["ok"] and sim.injects.efficiency[3] == 0.5
    con.close()
    assert port.refused >= 9
    run.close()


def test_a_console_that_goes_away_mid_line_leaves_the_run_going(tmp_path, port):
    run = Run(tmp_path, scenario(tmp_path, v=2.0), port)
    con = Console(run)
    assert con.send("fault 3 efficiency 0.5")["ok"]
    con.c._peer.sock.sendall(b'{"type": "command", "command": "fre')     # half a line, then gone
    con.c._peer.sock.close()
    run.step(200)
    assert run.sim.t == pytest.approx(200 * H) and run.sim.stop_reason is None
    assert run.sim.injects.efficiency[2] == 0.5 and not run.sim.paused and port.connected == 0
    run.close()


# --------------------------------------------------------------------------------------------
# `kaxan instructor` one-shot calls against a headless `kaxan run`
# --------------------------------------------------------------------------------------------
def _kaxan(*args, env=None, timeout=30):
    return subprocess.run([sys.executable, "-m", "kaxan.runner", *args], capture_output=True, text=True,
                          env=env, timeout=timeout, cwd=REPO)


@pytest.mark.slow
def test_one_shot_calls_against_a_headless_run(tmp_path):
    fmu = require_kaxan_fmu()
    sc = tmp_path / "sc.toml"
    sc.write_text(SCENARIO.format(v=2.0, extra=""))
    csv = tmp_path / "run.csv"
    env = dict(os.environ, KAXAN_RUNTIME_DIR=str(tmp_path / "rt"))
    env.pop("KAXAN_INSTRUCTOR_TOKEN", None)
    proc = subprocess.Popen([sys.executable, "-m", "kaxan.runner", "run", "--fmu", str(fmu), "--scenario", str(sc),
                             "--headless", "--no-stream", "--duration", "30", "--instructor", "127.0.0.1:0",
                             "--telemetry", str(csv), "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=REPO)
    try:
        line = proc.stderr.readline()
        m = re.search(r"--connect 127\.0\.0\.1:(\d+) \(port 127\.0\.0\.1:\d+, token (\S+)\)", line)
        assert m, line
        where = ["--connect", f"127.0.0.1:{m.group(1)}"]
        ok = _kaxan("instructor", *where, "current", "0.4", "90", env=env)     # token from the run's file
        assert ok.returncode == 0 and re.fullmatch(r"t = \d+\.\d\d s: current 0\.40 m/s towards 090° over 10 s\n",
                                                   ok.stdout), (ok.stdout, ok.stderr)
        assert _kaxan("instructor", *where, "--token", m.group(2), "fault", "3", "stuck", env=env).returncode == 0
        bad = _kaxan("instructor", *where, "fault", "9", "stuck", env=env)
        assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "thruster must be 1, 2, 3 or 4" in bad.stderr
        wrong = _kaxan("instructor", *where, "--token", "nope", "status", env=env)
        assert wrong.returncode == 2 and "refused the console: wrong token" in wrong.stderr
        refused = _kaxan("instructor", *where, "teleport", "0", "0", "50", env=env)
        assert refused.returncode == 2 and "refused: teleport: z = 50 m is not above the seabed" in refused.stderr
        status = _kaxan("instructor", *where, "status", env=env)
        assert status.returncode == 0 and "RUNNING" in status.stdout and " 3*" in status.stdout
        js = _kaxan("instructor", *where, "--json", "mark", "from a script", env=env)
        assert js.returncode == 0 and json.loads(js.stdout)["ok"] is True
        none = _kaxan("instructor", "--connect", f"127.0.0.1:{_free_tcp_port()}", "--token", "x", "status", env=env)
        assert none.returncode == 2 and "no run is listening" in none.stderr
        assert proc.poll() is None                                         # the run goes on
        proc.terminate()
        proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 143
    texts = [x for _, k, x in read_events(csv) if k in ("inject", "mark")]
    assert texts == ["current 0.40 m/s towards 090° over 10 s (console)", "thruster 3 stuck (console)",
                     "from a script (console)"]
    assert not list((tmp_path / "rt").glob("instructor-*.json"))           # the run removed its file


@pytest.mark.slow
def test_a_console_commands_an_unpaced_run_between_its_blocks_of_steps(tmp_path):
    """kaxan run --speed 0 flies in blocks of steps (kaxan.runner.live.app.BLOCK_STEPS); the
    console's commands are carried out between them and reach the telemetry, and a bad one is
    refused in one line."""
    env = dict(os.environ, KAXAN_RUNTIME_DIR=str(tmp_path / "rt"))
    env.pop("KAXAN_INSTRUCTOR_TOKEN", None)
    csv = tmp_path / "run.csv"
    proc = subprocess.Popen([sys.executable, "-m", "kaxan.runner", "run", "--fmu", str(require_kaxan_fmu()),
                             "--test", "--headless", "--speed", "0", "--no-stream", "--duration", "100000",
                             "--instructor", "127.0.0.1:0", "--telemetry", str(csv), "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=REPO)
    try:
        m = re.search(r"--connect (127\.0\.0\.1:\d+)", proc.stderr.readline())
        assert m
        where = ["--connect", m.group(1)]
        current = _kaxan("instructor", *where, "current", "0.4", "90", env=env)
        assert current.returncode == 0, current.stderr
        at = float(re.match(r"t = (\d+\.\d\d) s", current.stdout).group(1))
        bad = _kaxan("instructor", *where, "fault", "9", "stuck", env=env)
        assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "thruster must be 1, 2, 3 or 4" in bad.stderr
        assert _kaxan("instructor", *where, "mark", "between blocks", env=env).returncode == 0
        proc.terminate()
        proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    events = [(t, k, x) for t, k, x in read_events(csv) if k in ("inject", "mark")]
    assert [x for _, _, x in events] == ["current 0.40 m/s towards 090° over 10 s (console)", "between blocks (console)"]
    assert events[0][0] == pytest.approx(at + 0.01)          # the row after the step it was heard at
    assert read_telemetry(csv)["current_speed"][-1] == pytest.approx(0.4)


def _free_tcp_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


# --------------------------------------------------------------------------------------------
# the terminal UI
# --------------------------------------------------------------------------------------------
def test_the_console_sends_what_is_typed_and_shows_the_run(tmp_path, port):
    import threading

    from prompt_toolkit.input import create_pipe_input
    from prompt_toolkit.output import DummyOutput

    from kaxan.runner.instructor.console import Console as TUI, inject_lines, run_lines

    run = Run(tmp_path, scenario(tmp_path, v=1.0), port)
    host, p = port.address
    done = threading.Event()
    with create_pipe_input() as keys:
        # the UI's own connect blocks for the welcome: the run's port is pumped meanwhile below
        tui = TUI(host, p, TOKEN, input=keys, output=DummyOutput())
        thread = threading.Thread(target=lambda: (tui.run(), done.set()), daemon=True)
        thread.start()

        def pump_until(cond, seconds=20.0):
            t0 = time.monotonic()
            while time.monotonic() - t0 < seconds:
                run.step(1)
                time.sleep(0.003)
                if cond():
                    return True
            return False

        assert pump_until(lambda: tui.link == "connected" and tui.state.get("t") is not None)
        keys.send_text("fault 3 efficiency 0.4\r")
        assert pump_until(lambda: run.sim.injects.efficiency[2] == 0.4)
        keys.send_text("\x1bOQ")                                    # F2: freeze
        assert pump_until(lambda: run.sim.injects.frozen)
        keys.send_text("warp 9\r")
        assert pump_until(lambda: any("unknown command 'warp'" in x for _, x in tui.messages))
        assert pump_until(lambda: tui.state.get("frozen"))
        text = "\n".join(x for _, x in run_lines(tui.state) + inject_lines(tui.state))
        assert "FROZEN" in text and " 3*  0.40" in text
        keys.send_text("quit\r")
        assert pump_until(lambda: done.is_set(), 10.0)
    assert pump_until(lambda: port.connected == 0, 5.0)
    run.close()


def test_generated_tokens_never_read_as_an_option():
    """`kaxan instructor --token TOKEN` with a token beginning with "-" is an argparse error (one
    token_urlsafe token in 64 began so, and CI met one): tokens are letters and digits."""
    from kaxan.runner.live.instructor import new_token

    tokens = {new_token() for _ in range(2000)}
    assert len(tokens) == 2000 and all(re.fullmatch(r"[0-9a-f]{24}", t) for t in tokens)
