"""The sea current in the model (issue 25): a depth profile and a Gauss-Markov variation of speed
and direction, in KaxanROV.fmu so that every FMI tool sees the same sea.

References are analytic: a vehicle held at a depth ends up drifting with the water there (at rest
relative to it, eq. 2.18 has no load left), so its drift velocity is the profile's value at that
depth, interpolated here by hand from the table; a stationary first-order Gauss-Markov process
has variance sigma^2 and autocorrelation sigma^2 exp(-|tau|/T) (its Lorentzian spectrum).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from kaxan.runner.fmi.session import FMUSession
from kaxan.runner.formats.scenario import ScenarioError, load_scenario
from runner_helpers import REPO

FMU = REPO / "fmus" / "KaxanROV.fmu"
FMU3 = REPO / "fmus" / "KaxanROV-fmi3.fmu"
N_COSINES = 24          # Environment.SeaCurrent: cosines per process
#: the cosines leave out the top 1/(2n) of the spectrum's power (Functions.gaussMarkovFrequency):
#: the mean correlation may differ from exp(-|tau|/T) by that much at any lag
TRUNCATION = 1.0 / (2 * N_COSINES)

#: (depth [m], speed [m/s], towards [deg]): a sheared current, east at the top, slack at depth
PROFILE = [(2.0, 0.40, 90.0), (6.0, 0.20, 0.0), (12.0, 0.0, 0.0)]


def _steps(f, read, n: int) -> np.ndarray:
    """n communication steps, the values read after each."""
    out = []
    for _ in range(n):
        f.step()
        out.append(read())
    return np.array(out)


def profile_parameters(rows=PROFILE) -> dict:
    out = {"profile_points": len(rows)}
    for k, (depth, speed, towards) in enumerate(rows, start=1):
        out.update({f"profile_depth_{k}": depth, f"profile_speed_{k}": speed,
                    f"profile_beta_{k}": math.radians(towards)})
    return out


def expected_current(z: float, rows=PROFILE) -> np.ndarray:
    """The table's NED current at depth z, by hand: row vectors, linear between rows, clamped."""
    vectors = [np.array([s * math.cos(math.radians(b)), s * math.sin(math.radians(b))]) for _, s, b in rows]
    depths = [d for d, _, _ in rows]
    if z <= depths[0]:
        return vectors[0]
    for (d0, v0), (d1, v1) in zip(zip(depths, vectors), zip(depths[1:], vectors[1:])):
        if z <= d1:
            return v0 + (z - d0) / (d1 - d0) * (v1 - v0)
    return vectors[-1]


def _held_drift(fmu, z: float, start: dict, inputs: dict | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(drift velocity north/east over the last 20 s of 150 s held at depth z, the FMU's current output)."""
    with FMUSession(fmu, step_size=0.1, start_values={"z_start": z, **start}, required=None) as f:
        f.set_inputs({"depth_hold": True, "depth_ref": z, "heading_hold": True, "heading_ref": 0.0,
                      **(inputs or {})})
        read = f.reader(("x", "y", "z", "current_north", "current_east"))
        for _ in range(1300):
            f.step()
        a = read()
        for _ in range(200):
            f.step()
        b = read()
    assert abs(b[2] - z) < 0.01                      # the depth hold kept it there
    return np.array([(b[0] - a[0]) / 20.0, (b[1] - a[1]) / 20.0]), np.array(b[3:5])


@pytest.mark.parametrize("z", [1.0, 4.0, 8.0, 15.0], ids=["above", "between", "below-middle", "beyond"])
def test_a_vehicle_held_at_a_depth_drifts_with_the_current_of_that_depth(z):
    drift, felt = _held_drift(FMU, z, profile_parameters())
    want = expected_current(z)
    assert np.allclose(felt, want, atol=1e-12)        # the FMU's current output, exactly the table's
    assert np.allclose(drift, want, atol=2e-4), (z, drift, want)


def test_two_depths_two_drifts_and_the_uniform_current_adds_on_top():
    shallow, _ = _held_drift(FMU, 2.0, profile_parameters())
    deep, _ = _held_drift(FMU, 12.0, profile_parameters())
    assert np.allclose(shallow, [0.0, 0.4], atol=2e-4) and np.allclose(deep, [0.0, 0.0], atol=2e-4)
    # the scenario's schedule and the instructor move the uniform current: it adds to the profile
    deep_with, _ = _held_drift(FMU, 12.0, profile_parameters(), {"current_speed": 0.1, "current_beta": math.pi})
    assert np.allclose(deep_with, [-0.1, 0.0], atol=2e-4)


def test_a_profile_row_is_the_uniform_current_bit_for_bit():
    """One row = a current constant in depth: the same trajectory as that uniform current."""
    speed, beta = 0.3, math.radians(70)

    def run(start, inputs):
        with FMUSession(FMU, step_size=0.05, start_values={"z_start": 3.0, **start}, required=None) as f:
            f.set_inputs({"depth_hold": True, "depth_ref": 4.0, "V1_cmd": 2.0, "V2_cmd": 1.0, **inputs})
            read = f.reader(("x", "y", "z", "psi", "u", "v"))
            return _steps(f, read, 400)
    uniform = run({}, {"current_speed": speed, "current_beta": beta})
    profiled = run({"profile_points": 1, "profile_depth_1": 10.0, "profile_speed_1": speed,
                    "profile_beta_1": beta}, {})
    assert uniform.tobytes() == profiled.tobytes()
    assert np.ptp(uniform[:, 1]) > 1.0                # it did drift


# -- the Gauss-Markov variation ----------------------------------------------------------------
SIGMA_SPEED, SIGMA_BETA, TAU, MEAN = 0.08, 0.25, 20.0, 0.5
LAGS = (0.0, 5.0, 10.0, 20.0, 40.0)


@pytest.fixture(scope="module")
def ensemble():
    """Speed and direction variations of 1500 seeds at t = LAGS (the process is stationary from 0)."""
    seeds = 1500
    speed = np.zeros((seeds, len(LAGS)))
    beta = np.zeros((seeds, len(LAGS)))
    start = {"current_speed_sigma": SIGMA_SPEED, "current_beta_sigma": SIGMA_BETA,
             "current_time_constant": TAU}
    with FMUSession(FMU, step_size=5.0, start_values={**start, "current_seed": 1}, required=None) as f:
        read = f.reader(("current_north", "current_east"))
        for s in range(seeds):
            f.reset({**start, "current_seed": s + 1})
            f.set_inputs({"current_speed": MEAN})       # towards north
            t = 0.0
            for j, lag in enumerate(LAGS):
                while t < lag - 1e-9:
                    f.step()
                    t += 5.0
                north, east = read()
                speed[s, j] = math.hypot(north, east) - MEAN
                beta[s, j] = math.atan2(east, north)
    return speed, beta


@pytest.mark.slow
@pytest.mark.parametrize("which", ["speed", "direction"])
def test_the_variation_has_the_gauss_markov_variance_and_correlation(ensemble, which):
    data, sigma = (ensemble[0], SIGMA_SPEED) if which == "speed" else (ensemble[1], SIGMA_BETA)
    m = len(data)
    x0 = data[:, 0] / sigma
    # mean 0, variance 1 (standard errors 1/sqrt(m), sqrt(2/m))
    assert abs(x0.mean()) < 4 / math.sqrt(m)
    assert abs(x0.var() - 1.0) < 4 * math.sqrt(2 / m)
    # Gaussian: 68.3 % within one sigma, 95.4 % within two
    for k, p in ((1, 0.6827), (2, 0.9545)):
        share = np.mean(np.abs(x0) < k)
        assert abs(share - p) < 4 * math.sqrt(p * (1 - p) / m), (k, share)
    # the autocorrelation of a first-order Gauss-Markov process, exp(-|tau|/T)
    for j, lag in enumerate(LAGS[1:], start=1):
        rho = np.mean(x0 * data[:, j] / sigma)
        want = math.exp(-lag / TAU)
        stderr = math.sqrt((1 + want ** 2) / m)
        assert abs(rho - want) < TRUNCATION + 4 * stderr, (lag, rho, want)


@pytest.mark.slow
def test_speed_and_direction_vary_independently_of_each_other(ensemble):
    speed, beta = ensemble
    rho = np.mean(speed[:, 0] * beta[:, 0]) / (SIGMA_SPEED * SIGMA_BETA)
    assert abs(rho) < 4 / math.sqrt(len(speed))


def _variation_trace(fmu, seed: int, steps: int = 300) -> np.ndarray:
    with FMUSession(fmu, step_size=0.1, required=None,
                    start_values={"current_speed_sigma": 0.1, "current_beta_sigma": 0.3,
                                  "current_time_constant": 15.0, "current_seed": seed, "z_start": 2.0}) as f:
        f.set_inputs({"current_speed": 0.4, "depth_hold": True, "depth_ref": 2.0})
        read = f.reader(("current_north", "current_east", "x", "y", "psi"))
        return _steps(f, read, steps)


def test_the_same_seed_gives_the_same_sea_and_another_seed_another():
    a, b, c = _variation_trace(FMU, 7), _variation_trace(FMU, 7), _variation_trace(FMU, 8)
    assert a.tobytes() == b.tobytes()
    assert np.max(np.abs(a[:, :2] - c[:, :2])) > 0.02
    assert np.ptp(a[:, 0]) > 0.02                      # it varies within the run


def test_the_fmi3_fmu_has_the_same_sea():
    if not FMU3.is_file():
        pytest.skip("not built: fmus/KaxanROV-fmi3.fmu")
    a, b = _variation_trace(FMU, 11), _variation_trace(FMU3, 11)
    assert np.max(np.abs(a - b)) < 1e-12


def test_a_restored_state_repeats_the_sea_bit_for_bit():
    start = {"current_speed_sigma": 0.1, "current_beta_sigma": 0.3, "current_time_constant": 15.0,
             "current_seed": 3, "z_start": 2.0}
    with FMUSession(FMU, step_size=0.1, start_values=start, required=None) as f:
        f.set_inputs({"current_speed": 0.4})
        read = f.reader(("current_north", "current_east", "x", "y"))
        for _ in range(50):
            f.step()
        state = f.save_state()
        first = _steps(f, read, 100)
        f.restore_state(state)
        again = _steps(f, read, 100)
        f.free_state(state)
    assert first.tobytes() == again.tobytes()


# -- scenario files ----------------------------------------------------------------------------
def test_a_scenario_profile_and_variation_become_the_fmus_parameters(tmp_path):
    p = tmp_path / "sheared.toml"
    p.write_text("""
[current]
speed = 0.1
beta_deg = 180
speed_sigma = 0.05
beta_sigma_deg = 10
time_constant = 30
seed = 42
[[current.profile]]
depth = 2.0
speed = 0.4
beta_deg = 90
[[current.profile]]
depth = 12
speed = 0.0
""")
    sc = load_scenario(p)
    sv = sc.start_values()
    assert sv["profile_points"] == 2
    assert (sv["profile_depth_1"], sv["profile_speed_1"]) == (2.0, 0.4)
    assert sv["profile_beta_1"] == pytest.approx(math.pi / 2)
    assert (sv["profile_depth_2"], sv["profile_speed_2"]) == (12.0, 0.0)
    assert sv["current_speed_sigma"] == 0.05 and sv["current_seed"] == 42
    assert sv["current_beta_sigma"] == pytest.approx(math.radians(10))
    assert sc.current == (0.1, 0.0, pytest.approx(math.pi))
    from fmpy import read_model_description
    sc.validate(read_model_description(str(FMU)))     # every name is the FMU's, in range


@pytest.mark.parametrize("text, fragment", [
    ("[[current.profile]]\ndepth = 5\n[[current.profile]]\ndepth = 5\n",
     "[current.profile #2] depth: depths must increase"),
    ("[[current.profile]]\nspeed = 0.2\n", "[current.profile #1] depth: missing"),
    ("[[current.profile]]\ndepth = 2\nspeed = -1\n", "[current.profile #1] speed: must be within 0 .. 2"),
    ("[[current.profile]]\ndepth = 2\ntowards = 90\n", "[current.profile #1] towards: unknown key"),
    ("[current]\nprofile = 3\n", "[current] profile must be an array of tables"),
    ("".join(f"[[current.profile]]\ndepth = {d}\n" for d in range(9)), "at most 8 rows"),
    ("[current]\nseed = 1.5\n", "[current] seed: expected a whole number within 0 .. 1000000"),
    ("[current]\nseed = -3\n", "[current] seed: expected a whole number"),
    ("[current]\nspeed_sigma = 5\n", "[current] speed_sigma: must be within 0 .. 2"),
    ("[current]\ntime_constant = 0\n", "[current] time_constant: must be within 0.1"),
    ("[current]\nbeta_sigma = 1\nbeta_sigma_deg = 3\n", "give beta_sigma or beta_sigma_deg, not both"),
])
def test_bad_sea_sections_name_the_file_and_key(tmp_path, text, fragment):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(ScenarioError) as err:
        load_scenario(p)
    assert str(p) in str(err.value) and fragment in str(err.value), str(err.value)


def test_an_fmu_without_the_sea_parameters_is_named(tmp_path):
    from fmpy import read_model_description
    p = tmp_path / "s.toml"
    p.write_text("[[current.profile]]\ndepth = 3\nspeed = 0.2\n")
    sc = load_scenario(p)
    md = read_model_description(str(REPO / "fmus" / "Tether.fmu"))
    with pytest.raises(ScenarioError, match=r"s\.toml: \[current\]: KaxanROV.Export.Tether has no profile_"):
        sc.validate(md)


def test_parameters_may_not_set_the_sea_too(tmp_path):
    from fmpy import read_model_description
    p = tmp_path / "s.toml"
    p.write_text("[current]\nseed = 3\n[parameters]\ncurrent_seed = 4\n")
    with pytest.raises(ScenarioError, match=r"\[parameters\] current_seed: also set by \[current\]"):
        load_scenario(p).validate(read_model_description(str(FMU)))


# -- the same seed, the same sea: in a sweep and in other FMI tools ------------------------------
def test_a_sweep_over_seeds_repeats_what_a_session_flies(tmp_path):
    from kaxan.runner.sweep.backends import make_backend
    from kaxan.runner.sweep.engine import run_sweep
    from kaxan.runner.sweep.spec import load_spec

    spec = tmp_path / "seeds.toml"
    spec.write_text(f"""
fmu = "{FMU}"
stop_time = 20.0
step = 0.01
[start]
current_speed = 0.3
current_speed_sigma = 0.1
current_beta_sigma = 0.4
current_time_constant = 10.0
depth_hold = true
depth_ref = 3.0
z_start = 3.0
[vary]
current_seed = [3, 4]
[[metric]]
name = "last_value"
signal = "y"
column = "y_end"
[[metric]]
name = "last_value"
signal = "x"
column = "x_end"
""")
    backend = make_backend(0, None)
    try:
        result = run_sweep(load_spec(spec), tmp_path / "out", backend, progress=False)
    finally:
        backend.close()
    rows = {r["current_seed"]: r for r in result.rows}
    assert result.counts == {"ok": 2}
    start = {"current_speed_sigma": 0.1, "current_beta_sigma": 0.4, "current_time_constant": 10.0,
             "z_start": 3.0, "current_seed": 3}
    with FMUSession(FMU, step_size=0.01, start_values=start, required=None) as f:
        f.set_inputs({"current_speed": 0.3, "depth_hold": True, "depth_ref": 3.0})
        for _ in range(2000):
            f.step()
        x, y = f.reader(("x", "y"))()
    assert (rows[3]["x_end"], rows[3]["y_end"]) == (x, y)           # the same sea, bit for bit
    assert abs(rows[4]["y_end"] - rows[3]["y_end"]) > 0.05            # another seed, another sea


@pytest.mark.slow
def test_other_fmi_tools_see_the_same_varied_sheared_sea():
    """kaxan validate: libcosim, the plain C host (linux64 and win64 under wine), fmuCheck and
    fmusim step the FMU with the same seed, profile and variation as fmpy and agree at every step."""
    import subprocess
    import sys

    starts = ["current_speed=0.3", "current_speed_sigma=0.1", "current_beta_sigma=0.5",
              "current_time_constant=5", "current_seed=9", "profile_points=2", "profile_depth_1=0.5",
              "profile_speed_1=0.4", "profile_depth_2=5", "depth_hold=true", "depth_ref=3"]
    proc = subprocess.run([sys.executable, "-m", "kaxan.runner.cli", "validate", str(FMU),
                           *[a for s in starts for a in ("--start", s)]],
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "0 problem(s)" in proc.stdout and "output(s) compared with fmpy's" in proc.stdout
