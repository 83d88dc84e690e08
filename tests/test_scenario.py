"""Scenario TOML parsing and validation: every error names the file and the key."""
from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace

import pytest

from kaxan.runner.fmi.session import KAXAN_INTERFACE
from kaxan.runner.formats.scenario import ScenarioError, default_scenario, load_scenario
from runner_helpers import REPO, kaxan_fmu_path

SCENARIOS = sorted((REPO / "scenarios").glob("*.toml"))


def fake_md(extra=()):
    """A model description with the fmus/KaxanROV.md interface: m has min 0, depth_Kp in [0, 1000],
    plus a calculatedParameter and a constant to test 'not tunable'."""
    variables = []
    for name, (causality, vtype) in KAXAN_INTERFACE.items():
        variables.append(SimpleNamespace(name=name, causality=causality, type=vtype,
                                         variability="tunable" if causality == "parameter" else "continuous",
                                         min=None, max=None, start="0"))
    by_name = {v.name: v for v in variables}
    by_name["m"].min = "0.0"
    by_name["depth_Kp"].min, by_name["depth_Kp"].max = "0", "1000"
    variables.append(SimpleNamespace(name="M_total", causality="calculatedParameter", type="Real",
                                     variability="fixed", min=None, max=None, start=None))
    variables.append(SimpleNamespace(name="n_thrusters", causality="parameter", type="Real",
                                     variability="constant", min=None, max=None, start="4"))
    return SimpleNamespace(modelName="KaxanROV", modelVariables=variables,
                           coSimulation=SimpleNamespace(modelIdentifier="KaxanROV"))


def write(tmp_path, text, name="s.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def test_defaults_are_the_thesis_modes():
    t = default_scenario("test")
    assert (t.step, t.duration) == (0.01, 25.0)
    assert t.inputs["depth_ref"] == 5.0 and t.inputs["heading_ref"] == 0.0
    assert t.inputs["V1_cmd"] == t.inputs["V2_cmd"] == 2.5
    assert t.inputs["depth_hold"] and t.inputs["heading_hold"]
    n = default_scenario("normal")
    assert n.step == 0.016 and n.duration is None
    assert n.inputs["V1_cmd"] == n.inputs["V2_cmd"] == n.inputs["V3_cmd"] == 2.5


def test_full_scenario_parses(tmp_path):
    p = write(tmp_path, """
[scenario]
name = "x"
mode = "normal"
duration = 12
step = 0.02
[initial]
z = 3.0
psi_deg = 90
[inputs]
V1 = 1.5
heading_ref_deg = -45
heading_hold = false
[current]
speed = 0.5
beta_deg = 90
[[current.schedule]]
t = 5.0
speed = 1.0
[[current.schedule]]
t = 8.0
alpha = 0.1
[gains]
depth = { Kp = 70.0, Kd = 20.0 }
[parameters]
m = 120.0
""")
    sc = load_scenario(p)
    assert (sc.mode, sc.duration, sc.step) == ("normal", 12.0, 0.02)
    assert sc.initial == {"z_start": 3.0, "psi_start": pytest.approx(math.pi / 2)}
    assert sc.inputs["V1_cmd"] == 1.5 and sc.inputs["heading_ref"] == pytest.approx(-math.pi / 4)
    assert sc.inputs["heading_hold"] is False
    assert sc.gains == {"depth_Kp": 70.0, "depth_Kd": 20.0}
    assert sc.start_values() == {"m": 120.0, "depth_Kp": 70.0, "depth_Kd": 20.0,
                                 "z_start": 3.0, "psi_start": pytest.approx(math.pi / 2)}
    assert sc.current_at(0.0) == (0.5, 0.0, pytest.approx(math.pi / 2))
    assert sc.current_at(5.0)[0] == 1.0 and sc.current_at(7.9)[1] == 0.0
    assert sc.current_at(100.0) == (1.0, 0.1, pytest.approx(math.pi / 2))
    sc.validate(fake_md())
    assert load_scenario(p, mode="test").mode == "test"   # kaxan run --test wins


@pytest.mark.parametrize("text, fragment", [
    ("[scenario]\nmode = 'fast'\n", "[scenario] mode: expected 'test' or 'normal'"),
    ("[scenario]\nduration = -3\n", "[scenario] duration: must be > 0"),
    ("[scenario]\nstep = 'x'\n", "[scenario] step: expected a number"),
    ("[scenario]\nspeed = 2\n", "[scenario] speed: unknown key"),
    ("[weather]\nrain = 1\n", "unknown section [weather]"),
    ("[initial]\npsi = 1.0\npsi_deg = 2.0\n", "[initial] psi: give psi or psi_deg, not both"),
    ("[initial]\nz = -2.0\n", "[initial] z: must be within 0 .. 11000 m (NED z >= 0 under water"),
    ("[inputs]\ndepth_ref = -1.0\n", "[inputs] depth_ref: must be within 0 .. 11000 m"),
    ("[inputs]\nV1 = -1e308\n", "[inputs] V1: must be within -5 .. 5 V, the thrusters' command range"),
    ("[inputs]\nV4 = 5.5\n", "[inputs] V4: must be within -5 .. 5 V"),
    ("[initial]\nx = 1e300\n", "[initial] x: must be within -1000 .. 1000 m, got 1e+300"),
    ("[current]\nspeed = 1e3\n", "[current] speed: must be within 0 .. 2 m/s, got 1000"),
    ("[gains.depth]\nKp = 1e30\n", "[gains.depth] Kp: must be within -1e+06 .. 1e+06, got 1e+30"),
    ("[viewer]\nseabed_depth = 1e9\n", "[viewer] seabed_depth: must be within 0 .. 11000 m"),
    ("[inputs]\ndepth_hold = 1\n", "[inputs] depth_hold: expected true or false"),
    ("[inputs]\nV5 = 1.0\n", "[inputs] V5: unknown key"),
    ("[inputs]\nV1 = nan\n", "[inputs] V1: nan is not finite"),
    ("[current]\nspeed = -1\n", "[current] speed: must be within 0 .. 2 m/s"),
    ("[[current.schedule]]\nt = 5\nspeed = 1\n[[current.schedule]]\nt = 2\nspeed = 2\n",
     "[current.schedule #2] t: times must be >= 0 and increasing"),
    ("[[current.schedule]]\nspeed = 1\n", "[current.schedule #1] t: missing"),
    ("[[current.schedule]]\nt = 1\n", "[current.schedule #1]: no speed, alpha or beta"),
    ("[gains]\ndepth = { Kq = 1.0 }\n", "[gains.depth] Kq: unknown key"),
    ("[gains]\npitch = { Kp = 1.0 }\n", "[gains] pitch: unknown key"),
    ("[gains]\ndepth = { Kp = 1.0 }\n[parameters]\ndepth_Kp = 2.0\n",
     "[parameters] depth_Kp: also set by [gains]"),
    ("[scenario\n", "not valid TOML"),
    ("[viewer]\nplatform = 1\n", "[viewer] platform: expected true or false"),
    ("[viewer]\nplatform_x = 'east'\n", "[viewer] platform_x: expected a number"),
    ("[viewer]\nplatform_y = inf\n", "[viewer] platform_y: inf is not finite"),
    ("[viewer]\nseabed_depth = 0\n", "[viewer] seabed_depth: must be > 0"),
    ("[viewer]\nseabed_depth = -30.0\n", "[viewer] seabed_depth: must be > 0"),
    ("[viewer]\nhaze = true\n", "[viewer] haze: unknown key"),
    ("[viewer]\nfog = true\n", "[viewer] fog: expected a number, got True"),
    ("[viewer]\nfog = 1\n", "[viewer] fog: must be within 2 .. 500 m"),
    ("[viewer]\nsonar_fov = 200\n", "[viewer] sonar_fov: must be within 10 .. 170 degrees"),
    ("viewer = 3\n", "[viewer] must be a table"),
])
def test_structural_errors_name_file_and_key(tmp_path, text, fragment):
    p = write(tmp_path, text)
    with pytest.raises(ScenarioError) as e:
        load_scenario(p)
    assert str(p) in str(e.value)
    assert fragment in str(e.value)


def test_viewer_section_is_exposed(tmp_path):
    p = write(tmp_path, """
[viewer]
platform = true
platform_x = 20.0
platform_y = -8
seabed_depth = 25
""")
    sc = load_scenario(p)
    assert sc.viewer == {"platform": True, "platform_x": 20.0, "platform_y": -8.0,
                         "seabed_depth": 25.0}
    assert sc.start_values() == {}                 # viewer settings are not FMU values
    assert load_scenario(write(tmp_path, "[scenario]\nname = 'x'\n", "n.toml")).viewer == {}
    assert default_scenario("normal").viewer == {}


def test_current_schedule_lookup_matches_a_linear_scan(tmp_path):
    """The indexed current_at against the definition: apply every entry with t_i <= t."""
    p = write(tmp_path, """
[current]
speed = 0.1
alpha = 0.0
beta = 1.0
[[current.schedule]]
t = 1.0
speed = 0.2
[[current.schedule]]
t = 2.0
beta = 2.0
[[current.schedule]]
t = 3.5
alpha = 0.3
speed = 0.4
""")
    sc = load_scenario(p)
    entries = [(1.0, {"speed": 0.2}), (2.0, {"beta": 2.0}), (3.5, {"alpha": 0.3, "speed": 0.4})]

    def scan(t):
        state = {"speed": 0.1, "alpha": 0.0, "beta": 1.0}
        for t_i, change in entries:
            if t_i <= t:
                state.update(change)
        return state["speed"], state["alpha"], state["beta"]

    for t in (-1.0, 0.0, 0.999, 1.0, 1.5, 2.0, 3.4999, 3.5, 9.0, 2.5, 0.5):   # not monotonic too
        assert sc.current_at(t) == scan(t), t
    sc.schedule.append((5.0, {"speed": 0.9}))     # edited after loading: the index follows
    assert sc.current_at(6.0) == (0.9, 0.3, 2.0)
    assert sc.all_inputs(6.0)["current_speed"] == 0.9


def test_missing_file():
    with pytest.raises(ScenarioError, match="no such scenario file"):
        load_scenario("/nonexistent/x.toml")


@pytest.mark.parametrize("text, fragment", [
    ("[parameters]\nmass = 1.0\n", "[parameters]: mass: no such variable"),
    ("[parameters]\nM_total = 1.0\n", "[parameters]: M_total: not a tunable parameter"),
    ("[parameters]\nn_thrusters = 5.0\n", "[parameters]: n_thrusters: not a tunable parameter"),
    ("[parameters]\nx = 1.0\n", "[parameters]: x: not a tunable parameter (causality=output"),
    ("[parameters]\nm = -5.0\n", "[parameters]: m = -5.0 outside [0.0, None]"),
    ("[parameters]\nm = 'heavy'\n", "[parameters]: m: expected a number"),
    ("[gains]\ndepth = { Kp = 5000.0 }\n", "[gains]: depth_Kp = 5000.0 outside [0, 1000]"),
])
def test_parameter_overrides_checked_against_model_description(tmp_path, text, fragment):
    p = write(tmp_path, text)
    sc = load_scenario(p)
    with pytest.raises(ScenarioError) as e:
        sc.validate(fake_md())
    assert str(p) in str(e.value) and fragment in str(e.value)


def test_validation_against_a_real_model_description(tmp_path, repo):
    """fmus/MassSpringDamper.fmu: m has min = 1e-6, plant.m is a calculatedParameter."""
    fmu = repo / "fmus" / "MassSpringDamper.fmu"
    if not fmu.is_file():
        pytest.skip("MassSpringDamper.fmu not built")
    from fmpy import read_model_description

    md = read_model_description(str(fmu))
    p = write(tmp_path, "[parameters]\nm = 0.0\n'plant.m' = 2.0\nk = 30.0\n")
    with pytest.raises(ScenarioError) as e:
        load_scenario(p).validate(md)
    text = str(e.value)
    assert "m = 0.0 outside" in text and "plant.m: not a tunable parameter" in text
    assert text.count(str(p)) == 2 and len(text.splitlines()) == 1    # two problems, one line; k = 30 is fine


@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_shipped_scenarios_load(path):
    sc = load_scenario(path)
    sc.validate(fake_md())
    assert sc.step in (0.01, 0.016)


def test_shipped_scenarios_are_the_thesis_cases():
    by = {p.stem: load_scenario(p) for p in SCENARIOS}
    assert {"thesis-test-mode", "constant-force", "depth-controller", "orientation-controller",
            "normal-mode", "strong-current"} <= set(by)
    o = by["orientation-controller"]
    assert o.inputs["heading_ref"] == pytest.approx(math.radians(10.0)) and o.inputs["depth_ref"] == 5.0
    d = by["depth-controller"]
    assert d.inputs["heading_hold"] is False and d.inputs["V3_cmd"] == 0.0
    c = by["constant-force"]
    assert not c.inputs["depth_hold"] and not c.inputs["heading_hold"]
    assert by["normal-mode"].step == 0.016 and by["normal-mode"].inputs["depth_ref"] == 0.0
    s = by["strong-current"]
    assert s.current_at(100.0)[0] == 1.2 and s.initial["z_start"] == 10.0


def test_shipped_scenarios_validate_against_the_kaxan_fmu():
    fmu = kaxan_fmu_path()
    if not fmu.is_file():
        pytest.skip(f"{fmu} not built yet")
    from fmpy import read_model_description

    md = read_model_description(str(fmu))
    for p in SCENARIOS:
        load_scenario(p).validate(md)
