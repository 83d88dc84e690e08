"""No endless Discard (issue 12): the case that made rumoca's doStep answer Discard without
progress finishes at every tolerance in fmpy and in fmusim; a step the error control cannot
finish within its budget is an Error naming time, step and reason; model exchange works under
an integrator without events (CVODE) for every shipped scenario."""
from __future__ import annotations

import json
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from kaxan.runner.build import command as build
from kaxan.runner.crosscheck.validate import shared_tool

REPO = build.REPO
KAXAN = REPO / "fmus" / "KaxanROV.fmu"
KAXAN3 = REPO / "fmus" / "KaxanROV-fmi3.fmu"
# The case: 13 start values (holds on, V1 = V2 = 2.5 V, a current, thruster_T = 0.1,
# start depth and heading). rumoca's hard anti-windup switch made the heading integral slide
# along V3's limit; its doStep answered Discard at t = 13.57 s for tolerances <= 1e-8.
CASE = {"depth_hold": True, "heading_hold": True, "V1_cmd": 2.5, "V2_cmd": 2.5, "V3_cmd": 0.0,
        "current_speed": 0.77, "current_alpha": -0.28, "current_beta": 0.89, "thruster_T": 0.1,
        "z_start": 7.9, "psi_start": 0.46, "depth_ref": 6.4, "heading_ref": 0.79}
TOLERANCES = (1e-6, 1e-7, 1e-8, 1e-9, 1e-10)
TIME_LIMIT = 120.0      # s of wall time per 25 s run (about 1 s on the 2-core machine)

RUN = """
import json, sys, time
from kaxan.runner.fmi.session import FMUSession, FMUStepError
fmu, tolerance, start = sys.argv[1], float(sys.argv[2]), json.loads(sys.argv[3])
t0 = time.perf_counter()
with FMUSession(fmu, step_size=0.01, start_values=start, tolerance=tolerance) as s:
    try:
        for _ in range(2500):
            s.step()
        print(json.dumps({"ok": True, "t": s.time, "z": s.get("z"), "V3": s.get("V3"),
                          "wall": time.perf_counter() - t0}))
    except FMUStepError as exc:
        print(json.dumps({"ok": False, "t": s.time, "status": exc.status, "error": str(exc)}))
"""


def _run_case(fmu: Path, tolerance: float) -> dict:
    done = subprocess.run([sys.executable, "-c", RUN, str(fmu), repr(tolerance), json.dumps(CASE)],
                          capture_output=True, text=True, timeout=TIME_LIMIT)
    lines = [ln for ln in done.stdout.splitlines() if ln.startswith("{")]
    assert lines, done.stdout + done.stderr
    return json.loads(lines[-1]) | {"log": done.stdout + done.stderr}


@pytest.mark.slow
@pytest.mark.parametrize("tolerance", TOLERANCES)
def test_the_discard_case_finishes_at_every_tolerance(tolerance):
    result = _run_case(KAXAN, tolerance)
    assert result["ok"], result
    print(f"tolerance {tolerance:g}: 25 s in {result['wall']:.2f} s of wall time")   # pytest -s
    assert result["t"] == pytest.approx(25.0)
    assert abs(result["V3"]) <= 5.0 and math.isfinite(result["z"])


@pytest.mark.slow
def test_the_discard_case_finishes_in_the_fmi3_fmu_at_the_tightest_tolerance():
    assert _run_case(KAXAN3, 1e-10)["ok"]


@pytest.mark.skipif(shared_tool("fmusim") is None, reason="fmusim not found in ../shared/bin or on PATH")
@pytest.mark.parametrize("tolerance", (1e-8, 1e-10))
def test_fmusim_runs_the_discard_case_to_the_end(tolerance, tmp_path):
    """fmusim retried rumoca's Discard forever; now it reaches 25 s."""
    args = [str(shared_tool("fmusim")), "--interface-type", "cs", "--tolerance", repr(tolerance),
            "--output-interval", "0.01", "--stop-time", "25", "--output-file", str(tmp_path / "out.csv")]
    for name, value in CASE.items():
        args += ["--start-value", name, str(int(value)) if isinstance(value, bool) else repr(value)]
    t0 = time.perf_counter()
    done = subprocess.run(args + [str(KAXAN)], capture_output=True, text=True, timeout=TIME_LIMIT)
    assert done.returncode == 0, done.stdout + done.stderr
    last = (tmp_path / "out.csv").read_text().splitlines()[-1].split(",")
    assert float(last[0]) == pytest.approx(25.0)
    assert time.perf_counter() - t0 < TIME_LIMIT


# ---- a step the error control cannot finish: Error with time, step and reason --------------
SLIDING = '''within Sliding;
model M "der(x) switches sign at x = 0: the solution slides along x = 0 from t = 1 s"
  Real x(start = 1, fixed = true) "State";
  output Real y "Output";
equation
  der(x) = noEvent(if x > 0 then -1 else 1);
  y = x;
  annotation(experiment(StopTime = 2, Interval = 0.01, Tolerance = 1e-6));
end M;
'''


@pytest.fixture(scope="module")
def sliding_fmu(rumoca, tmp_path_factory):
    """A patched FMU of a model whose right-hand side jumps on a sliding surface."""
    root = tmp_path_factory.mktemp("sliding")
    package = root / "modelica" / "Sliding"
    package.mkdir(parents=True)
    (package / "package.mo").write_text('within;\npackage Sliding "test"\nend Sliding;\n')
    (package / "package.order").write_text("M\n")
    (package / "M.mo").write_text(SLIDING)
    spec = build.FmuSpec("Sliding", "Sliding.M", package / "package.mo")
    saved = build.REPO
    build.REPO = root                    # source hashes are relative to the repository
    try:
        return build.build(spec, root / "fmus", rumoca, platforms=("linux64",))
    finally:
        build.REPO = saved


def _sliding_run(fmu: Path, tolerance: float):
    """(outcome, y or time of failure, wall time): outcome "ok" or the FMUStepError."""
    from kaxan.runner.fmi.session import FMUSession, FMUStepError

    with FMUSession(fmu, step_size=0.01, required=None, tolerance=tolerance) as session:
        t0 = time.perf_counter()
        try:
            for _ in range(200):
                session.step()
            return "ok", session.get("y"), time.perf_counter() - t0
        except FMUStepError as exc:
            return exc, session.time, time.perf_counter() - t0


@pytest.mark.slow
def test_a_sliding_mode_adapts_at_a_loose_tolerance(sliding_fmu):
    outcome, y, wall = _sliding_run(sliding_fmu, 1e-6)
    assert outcome == "ok" and abs(y) < 1e-3 and wall < TIME_LIMIT


def test_a_step_beyond_the_substep_budget_is_an_error_with_a_message(sliding_fmu, capfd):
    outcome, t, wall = _sliding_run(sliding_fmu, 1e-10)
    assert isinstance(outcome, Exception) and outcome.status == 3       # Error, not Discard
    assert 0.9 <= t <= 1.1 and wall < TIME_LIMIT                          # where the sliding starts
    # the FMU's message: printed by fmpy's default logger, or carried by the error itself
    log = capfd.readouterr().out + "\n" + str(outcome)
    line = next(ln for ln in log.splitlines() if "fmi2DoStep(currentCommunicationPoint" in ln)
    assert "communicationStepSize = 0.01 s" in line and "did not reach the end of the step" in line
    assert "budget 11000" in line and "largest local error in x" in line and "rolled back" in line


def test_a_failing_dense_batch_fails_at_the_step_stepping_fails(sliding_fmu, capfd):
    """kaxan_fmi2RecordDense (csrc/common/dense.c): a chunk the error control cannot finish is
    rolled back and stepped again sample by sample, so the error has the time and the one
    message of the stepped recorder (10 ms step), not of the long dense step."""
    from kaxan.runner.fmi.session import FMUSession, FMUStepError

    stepped, _, _ = _sliding_run(sliding_fmu, 1e-10)
    capfd.readouterr()
    with FMUSession(sliding_fmu, step_size=0.01, required=None, tolerance=1e-10) as session:
        record = session.recorder(("y",), dense=True)
        Y = np.full((200, 1), np.nan)
        with pytest.raises(FMUStepError) as failed:
            record(Y)
        assert failed.value.status == 3 and session.time == pytest.approx(stepped.time)
        done = int(round(session.time / 0.01))
        assert np.isfinite(Y[:done]).all() and abs(Y[done - 1, 0]) < 0.02   # rows before it kept
    log = capfd.readouterr().out + "\n" + str(failed.value)
    lines = {ln for ln in log.splitlines() if "fmi2DoStep(currentCommunicationPoint" in ln}
    assert len(lines) == 1 and "communicationStepSize = 0.01 s" in lines.pop()


# ---- model exchange under CVODE ---------------------------------------------------------
def _scenario_inputs(scenario, stop: float) -> np.ndarray:
    """The scenario's current schedule as an fmpy input table (steps: duplicate times)."""
    rows = [(0.0, *scenario.current_at(0.0))]
    for t_i, _ in scenario.schedule:
        rows += [(t_i, *scenario.current_at(t_i - 1e-9)), (t_i, *scenario.current_at(t_i))]
    rows.append((stop, *scenario.current_at(stop)))
    return np.array(rows, dtype=[("time", float), ("current_speed", float), ("current_alpha", float),
                                 ("current_beta", float)])


SCENARIOS = sorted((REPO / "scenarios").glob("*.toml"))


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_model_exchange_runs_every_scenario_under_cvode(path):
    from fmpy import simulate_fmu

    from kaxan.runner.formats.scenario import load_scenario

    scenario = load_scenario(path)
    stop = scenario.duration or max([t for t, _ in scenario.schedule], default=0.0) + 20.0
    current = ("current_speed", "current_alpha", "current_beta")
    start = {**scenario.start_values(), **{k: v for k, v in scenario.inputs.items() if k not in current}}
    common = dict(stop_time=stop, start_values=start, input=_scenario_inputs(scenario, stop),
                  output=["z", "psi"])
    t0 = time.perf_counter()
    me = simulate_fmu(str(KAXAN), fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-6,
                      output_interval=0.1, **common)
    assert time.perf_counter() - t0 < TIME_LIMIT
    assert me["time"][-1] == pytest.approx(stop)
    cs = simulate_fmu(str(KAXAN), fmi_type="CoSimulation", output_interval=scenario.step, **common)
    assert me["z"][-1] == pytest.approx(cs["z"][-1], abs=1e-3)
    assert me["psi"][-1] == pytest.approx(cs["psi"][-1], abs=1e-3)
