"""Objectives, contacts, events and scores judged on synthetic tracks with known answers."""
from __future__ import annotations

import math

import numpy as np
import pytest

from kaxan.runner.common import metrics
from kaxan.runner.common.angles import compass_deg, relative_deg, wrap_pi
from kaxan.runner.formats.exercise import ScoreTerm
from kaxan.runner.formats.scenario import ScenarioError, load_scenario
from kaxan.runner.training.exercise import ExerciseRun, describe_current
from kaxan.runner.training.scoring import score

H = 0.016


def sample(t, x=0.0, y=0.0, z=5.0, psi=0.0, u=0.0, v=0.0, w=0.0, **kw):
    s = dict(t=t, x=x, y=y, z=z, phi=0.0, theta=0.0, psi=psi, u=u, v=v, w=w, V1=0.0, V2=0.0, V3=0.0,
             V4=0.0, depth_ref=z, heading_ref=psi, heading_hold=1, depth_hold=1, failsafe=0,
             current_speed=0.0, current_alpha=0.0, current_beta=0.0)
    s.update(kw)
    return s


def exercise(tmp_path, objectives: str, extra: str = "", viewer: str = "seabed_depth = 20.0", head: str = ""):
    p = tmp_path / "ex.toml"
    p.write_text(f"""
[scenario]
name = "t"
mode = "normal"
[viewer]
{viewer}
[exercise]
briefing = "a briefing for the test"
time_limit = 100.0
{head}
{objectives}
[[exercise.score]]
metric = "time"
points = 50
good = 10.0
bad = 60.0
[[exercise.score]]
metric = "path_deviation"
points = 50
good = 0.0
bad = 2.0
{extra}
""")
    return ExerciseRun(load_scenario(p))


def fly(run, samples):
    events = []
    for s in samples:
        events += [(s["t"], k, x) for k, x in run.update(s)]
    return events


def test_angles_are_wrapped():
    assert wrap_pi(math.radians(389.1)) == pytest.approx(math.radians(29.1))
    assert wrap_pi(math.pi) == pytest.approx(math.pi) and wrap_pi(-math.pi) == pytest.approx(math.pi)
    assert compass_deg(math.radians(-10.0)) == pytest.approx(350.0)
    assert relative_deg(math.radians(350.0), math.radians(10.0)) == pytest.approx(20.0)
    assert "towards 090°" in describe_current(0.3, 0.0, math.radians(90.0))


@pytest.mark.parametrize("degrees,reads", [(-0.2, "000"), (359.5, "000"), (359.99, "000"), (360.0, "000"),
                                           (0.49, "000"), (0.5, "001"), (2.5, "003"), (-0.51, "359"),
                                           (359.49, "359"), (90.0, "090"), (389.1, "029")])
def test_a_compass_reads_000_to_359(degrees, reads):
    """The README's 000-359: compass_deg is in [0, 360), but its '03.0f' text rounded 359.5 ..
    360 up to '360' (the HUD showed HDG 360° for psi = -0.2°)."""
    from kaxan.runner.common.angles import compass_reading, compass_text

    assert compass_reading(degrees) == reads
    assert compass_text(math.radians(degrees)) == reads
    assert "towards 000°" in describe_current(0.3, 0.0, math.radians(-0.2))


def test_path_deviation_against_hand_computed_distances():
    t = np.linspace(0.0, 10.0, 101)
    # parallel to the segment (0,0)-(10,0) at 2 m: 2 m
    assert metrics.path_deviation(t, t, np.full_like(t, 2.0), [(0, 0), (10, 0)]) == pytest.approx(2.0)
    # beyond the end of the segment the distance is to its end point: x = 10 + t, y = 0 -> mean t = 5
    assert metrics.path_deviation(t, 10 + t, 0 * t, [(0, 0), (10, 0)]) == pytest.approx(5.0)
    # a single vertex is a point: a circle of radius 3 around it
    a = t / 10 * 2 * math.pi
    assert metrics.path_deviation(t, 3 * np.cos(a), 3 * np.sin(a), [(0, 0)]) == pytest.approx(3.0)


def test_hold_depth_needs_the_band_held_without_a_break(tmp_path):
    run = exercise(tmp_path, """[[exercise.objective]]
type = "hold_depth"
depth = 8.0
tolerance = 0.2
duration = 10.0""")
    samples = [sample(k * 0.1, z=8.1) for k in range(60)]                       # in band from 0 ...
    samples += [sample(6.0 + k * 0.1, z=8.5) for k in range(10)]                # ... out at 6 s: restart
    samples += [sample(7.0 + k * 0.1, z=7.85) for k in range(120)]
    events = fly(run, samples)
    assert run.state == "passed"
    assert run.t_end == pytest.approx(17.0)                                     # 7.0 + 10 s
    assert [x for _, k, x in events if k == "band"] == ["left the depth band after 6.0 s"]


def test_gates_passed_in_order_and_misses_named_by_side(tmp_path):
    run = exercise(tmp_path, """[[exercise.objective]]
type = "gates"
gates = [ { x = 10.0, y = 0.0, z = 5.0, heading_deg = 0.0, width = 3.0, height = 2.0 },
          { x = 10.0, y = 10.0, z = 5.0, heading_deg = 90.0, width = 3.0, height = 2.0 } ]""")
    # north along y = 0.5 through gate 1, then east along x = 12.5 (2.5 m right of gate 2's centre
    # seen heading east: right is south, x smaller... here x larger is to the left)
    track = [sample(k * 0.1, x=k * 0.1, y=0.5) for k in range(121)]
    track += [sample(12.1 + k * 0.1, x=12.0, y=0.5 + k * 0.1) for k in range(120)]
    events = fly(run, track)
    kinds = [(k, x) for _, k, x in events]
    assert ("gate", "gate 1 passed, 0.5 m off centre") in kinds
    missed = [x for k, x in kinds if x.startswith("gate 2 missed")]
    assert missed and "0.5 m too far left" in missed[0]
    assert run.state == "running"
    track = [sample(30 + k * 0.1, x=10.3, y=8.0 + k * 0.1) for k in range(40)]   # through it now
    events = fly(run, track)
    assert run.state == "passed" and any("gate 2 passed" in x for _, _, x in events)


def test_station_keeping_and_reach(tmp_path):
    run = exercise(tmp_path, """[[exercise.objective]]
type = "station_keep"
x = 0.0
y = 0.0
z = 5.0
radius = 1.5
duration = 20.0""")
    drift = [sample(k * H, x=0.0, y=0.3 * k * H) for k in range(int(10 / H))]   # 0.3 m/s off the marker
    events = fly(run, drift)
    assert run.state == "running" and any(k == "station" for _, k, _ in events)
    on = [sample(10 + k * H, x=0.2, y=-0.3) for k in range(int(21 / H))]
    fly(run, on)
    assert run.state == "passed" and run.t_end == pytest.approx(30.0, abs=H)
    # mean distance from the marker over the run: analytic pieces (the drift is 1.5 m on average)
    vals = run.metric_values()
    d_drift = 0.3 * 10 / 2
    assert vals["path_deviation"] == pytest.approx((d_drift * 10 + math.hypot(0.2, 0.3) * 20) / 30, rel=0.01)


def test_landing_soft_hard_and_off_target(tmp_path):
    obj = """[[exercise.objective]]
type = "land"
x = 0.0
y = 0.0
radius = 1.0
max_speed = 0.2"""
    for w, x0, state in ((0.1, 0.0, "passed"), (0.3, 0.0, "failed"), (0.1, 3.0, "running")):
        run = exercise(tmp_path, obj)
        z0 = 19.0
        track = [sample(k * H, x=x0, z=z0 + w * k * H, w=w) for k in range(int(1.5 / w / H))]
        events = fly(run, track)
        td = [x for _, k, x in events if k == "touchdown"]
        assert run.state == state and len(td) == 1, events
        if state == "passed":
            assert "soft touch-down at 0.10 m/s" in td[0]
            assert run.metric_values()["touchdown_speed"] == pytest.approx(0.1)
        elif state == "failed":
            assert "hard" in run.reason and "0.30" in run.reason
        else:
            assert "3.0 m from the target" in td[0]
        assert run.penalty_contacts == 0            # the seabed is the goal of a landing


def test_circle_needs_the_sweep_and_the_looks(tmp_path):
    run = exercise(tmp_path, """[[exercise.objective]]
type = "circle"
x = 0.0
y = 0.0
standoff_min = 3.0
standoff_max = 6.0
looks = 4
look_time = 3.0
look_half_angle_deg = 20.0""")
    # round the point at r = 5 with the point abeam (not in view), stopping at four places to
    # face it for 3.2 s: at the start (south), then after each quarter
    t, samples = 0.0, []
    for q in range(4):
        theta = math.pi - q * math.pi / 2
        x, y = 5 * math.cos(theta), 5 * math.sin(theta)
        facing = math.atan2(-y, -x)
        for _ in range(int(3.2 / H)):
            samples.append(sample(t, x=x, y=y, psi=facing))
            t += H
        for k in range(int(5 / H)):
            a = theta - (k + 1) / int(5 / H) * math.pi / 2
            samples.append(sample(t, x=5 * math.cos(a), y=5 * math.sin(a), psi=a - math.pi / 2))
            t += H
    events = fly(run, samples)
    looks = [x for _, k, x in events if k == "look"]
    assert len(looks) == 4 and run.state == "passed", events
    # in view: the 4 x 3.2 s facing the point out of 4 x 8.2 s in the band
    assert run.metric_values()["in_view"] == pytest.approx(3.2 / 8.2, abs=0.01)


def test_contacts_with_the_seabed_and_a_leg_count_once_per_touch(tmp_path):
    run = exercise(tmp_path, """[[exercise.objective]]
type = "reach"
x = 50.0
y = 50.0
radius = 1.0""", viewer="seabed_depth = 10.0\nplatform = true\nplatform_x = 20.0\nplatform_y = 0.0",
                   head="max_contacts = 2")
    bottom = 10.0 - 0.25                          # skids touch at z = 9.75
    track = [sample(k * H, z=bottom - 0.2 + 0.01 * k, w=0.1) for k in range(40)]     # down to the bottom
    track += [sample(1.0 + k * H, z=bottom - 0.01 * (k % 3)) for k in range(30)]      # scraping: one contact
    events = fly(run, track)
    assert [x for _, k, x in events if k == "contact"] == ["seabed at 0.10 m/s"]
    # leg 1 at (14, -6), radius 0.6; the ROV counts 0.45 m: a contact when 1.05 m from its axis
    track = [sample(2.0 + k * H, x=14.0 - 2.0 + 0.02 * k, y=-6.0, u=0.5) for k in range(80)]
    events = fly(run, track)
    assert [x for _, k, x in events if k == "contact"] == ["platform leg 1 at 0.50 m/s"]
    assert run.penalty_contacts == 2 and run.state == "running"
    events = fly(run, [sample(5.0, z=bottom - 1.0), sample(5.1, z=bottom + 0.1, w=0.2)])
    assert run.state == "failed" and "3 contacts" in run.reason


def test_operator_events_and_limits(tmp_path):
    run = exercise(tmp_path, """[[exercise.objective]]
type = "reach"
x = 50.0
y = 0.0
radius = 1.0""", head="area_radius = 20.0")
    on = dict(heading_hold=1, heading_ref=math.radians(-10))
    fs = dict(on, failsafe=1)
    cur = dict(fs, current_speed=0.3, current_beta=math.pi / 2)
    events = fly(run, [sample(0.0), sample(1.0, heading_hold=0), sample(2.0, **on), sample(3.0, **fs),
                       sample(4.0, **cur), sample(5.0, x=25.0, **cur)])
    assert [(k, x) for _, k, x in events] == [
        ("hold", "heading hold off"), ("hold", "heading hold on, psi_d 350°"),
        ("failsafe", "FAILSAFE: operator voltages 0 V, depth held"), ("current", "current 0.30 m/s towards 090°"),
        ("fail", "left the exercise area (20 m around the start)")]
    run = exercise(tmp_path, """[[exercise.objective]]
type = "reach"
x = 50.0
y = 0.0
radius = 1.0""")
    fly(run, [sample(k * 1.0) for k in range(102)])
    assert run.state == "failed" and run.reason == "time limit 100 s reached" and run.t_end == 100.0


def test_score_terms_are_linear_and_a_fail_scores_nothing(tmp_path):
    term = ScoreTerm("time", 30.0, good=40.0, bad=100.0)
    assert (term.award(30.0), term.award(40.0), term.award(70.0), term.award(100.0), term.award(150.0)) == \
        (30.0, 30.0, 15.0, 0.0, 0.0)
    assert term.award(math.nan) == 0.0
    run = exercise(tmp_path, """[[exercise.objective]]
type = "reach"
x = 0.0
y = 0.0
radius = 1.0
dwell = 2.0""")
    fly(run, [sample(k * 0.5) for k in range(10)])            # at rest on the marker: done at 2 s
    assert run.state == "passed" and run.t_end == pytest.approx(2.0)
    vals = run.metric_values()
    sc = score(run.exercise, vals, True)
    assert [round(t.points, 6) for t in sc.terms] == [50.0, 50.0] and sc.total == 100.0
    assert score(run.exercise, vals, False).total == 0.0


@pytest.mark.parametrize("body, message", [
    ('[exercise]\ntime_limit = 10.0\n[[exercise.objective]]\ntype = "reach"\nx = 0\ny = 0\nradius = 1\n'
     '[[exercise.score]]\nmetric = "time"\npoints = 1\ngood = 1\nbad = 2', "[exercise] briefing: a text is required"),
    ('[exercise]\nbriefing = "b"\ntime_limit = 10.0\n[[exercise.objective]]\ntype = "orbit"\n'
     '[[exercise.score]]\nmetric = "time"\npoints = 1\ngood = 1\nbad = 2', "[[exercise.objective]] #1 type"),
    ('[exercise]\nbriefing = "b"\ntime_limit = 10.0\n[[exercise.objective]]\ntype = "reach"\nx = 0\ny = 0\nradius = 1\n'
     '[[exercise.score]]\nmetric = "time"\npoints = 1\ngood = 1\nbad = 2\n[[exercise.fault]]\nt = 0\nthruster = 5',
     "[[exercise.fault]] #1 thruster"),
    ('[exercise]\nbriefing = "b"\ntime_limit = 10.0\n[[exercise.objective]]\ntype = "gates"\n'
     'gates = [{ x = 1.0 }]\n[[exercise.score]]\nmetric = "speed"\npoints = 1\ngood = 1\nbad = 2',
     "gates #1"),
])
def test_bad_exercise_files_name_file_and_key(tmp_path, body, message):
    p = tmp_path / "bad.toml"
    p.write_text('[scenario]\nmode = "normal"\n' + body)
    with pytest.raises(ScenarioError) as err:
        load_scenario(p)
    assert str(p) in str(err.value) and message in str(err.value)
