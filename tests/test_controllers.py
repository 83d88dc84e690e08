"""Controllers in the loop (README "Controllers"): a controller FMU connected by name in place of
the vehicle's built-in holds, in kaxan run, exercises, sweeps and the thesis tables; checked before
it runs; a failing one trips the failsafe and the trainee flies on.

References: the built-in holds of KaxanROV.fmu (the same PID blocks, inside the vehicle's
integrator) for the autopilot FMU; the exercises' own judges for the flights.
"""
from __future__ import annotations

import math
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import numpy as np
import pytest

from conftest import FMUS, REPO, require_tool
from kaxan.runner import cli
from kaxan.runner.fmi.archive import read_model
from kaxan.runner.fmi.controller import ControlledSession, load_controller
from kaxan.runner.fmi.session import FMUSession
from kaxan.runner.formats.telemetry import read_events, read_telemetry

VEHICLE = FMUS / "KaxanROV.fmu"
AUTOPILOT = FMUS / "KaxanAutopilot.fmu"
EXAMPLES = REPO / "examples" / "controllers"
SCRIPTS = REPO / "scenarios" / "pad-scripts" / "exercises"


def kaxan(*argv) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "kaxan.runner.cli", *map(str, argv)], capture_output=True,
                          text=True, timeout=600)


# -- controllers written in Python (pythonfmu), as a student would --------------------------------
def pythonfmu_build(source: str, folder: Path) -> Path:
    """Build the pythonfmu class in ``source`` (its file name: the class name) into ``folder``."""
    exe = Path(sys.executable).parent / "pythonfmu"          # the test extra's (pyproject.toml)
    if not exe.is_file():
        exe = Path(require_tool("pythonfmu", "none: pip install pythonfmu (the test extra has it)"))
    name = source.split("class ", 1)[1].split("(", 1)[0]
    script = folder / f"{name}.py"
    script.write_text(textwrap.dedent(source))
    proc = subprocess.run([str(exe), "build", "-f", str(script), "--dest", str(folder)], capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return folder / f"{name}.fmu"


FAULTY = '''
import math, time
from pythonfmu import Fmi2Causality, Fmi2Slave, Real

class Faulty{mode}(Fmi2Slave):
    """A depth P controller that misbehaves from t = 1 s: {mode}"""
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.z = self.depth_ref = self.V4_cmd = 0.0
        self.register_variable(Real("z", causality=Fmi2Causality.input))
        self.register_variable(Real("depth_ref", causality=Fmi2Causality.input))
        self.register_variable(Real("V4_cmd", causality=Fmi2Causality.output))

    def do_step(self, t, h):
        if t >= 1.0:
            if "{mode}" == "error":
                return False
            if "{mode}" in ("nan", "inf"):
                self.V4_cmd = math.{mode}
                return True
            if "{mode}" == "slow":
                time.sleep(0.5)
            if "{mode}" == "hang":
                time.sleep(3600)
            if "{mode}" == "crash":
                import ctypes
                ctypes.string_at(0)
        self.V4_cmd = max(-5.0, min(5.0, 10.0 * (self.depth_ref - self.z)))
        return True
'''
MODES = ("error", "nan", "inf", "slow", "hang", "crash")


@pytest.fixture(scope="module")
def faulty(tmp_path_factory) -> dict:
    folder = tmp_path_factory.mktemp("faulty")
    return {mode: pythonfmu_build(FAULTY.format(mode=mode), folder) for mode in MODES}


NORMAL = """
[scenario]
mode = "normal"
duration = 6.0
step = 0.02
[inputs]
V1 = 0.0
V2 = 0.0
V3 = 0.0
depth_ref = 3.0
depth_hold = true
heading_hold = true
"""
TAKE_OVER = """
[[event]]
t = 0.0
connect = true

[[event]]
t = 3.0
button = 9        # the left stick's press: take over after the FAILSAFE
"""


@pytest.mark.slow
@pytest.mark.parametrize("mode, options, said", [
    ("error", (), "fmi2DoStep"),
    ("nan", (), "non-finite output: V4_cmd = nan"),
    ("inf", (), "non-finite output: V4_cmd = inf"),
    ("slow", ("--controller-timeout", "0.2"), "longer than its real-time slot of 200.0 ms"),
    ("hang", ("--isolate-controller", "--controller-timeout", "0.5"), "no answer within 500 ms"),
    ("crash", ("--isolate-controller",), "its process crashed (SIGSEGV)"),
])
def test_a_failing_controller_trips_the_failsafe_and_the_trainee_flies_on(faulty, tmp_path, mode, options, said):
    scenario, script, csv = tmp_path / "normal.toml", tmp_path / "pad.toml", tmp_path / "run.csv"
    scenario.write_text(NORMAL)
    script.write_text(TAKE_OVER)
    proc = kaxan("run", "--scenario", scenario, "--controller", faulty[mode], *options, "--headless", "--speed", "0",
                 "--no-stream", "--no-instructor", "--telemetry", csv, "--pad-script", script)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "Traceback" not in proc.stderr
    d = read_telemetry(csv)
    t = d["time"]
    events = [(tt, text) for tt, kind, text in read_events(csv) if kind == "controller"]
    failed = [(tt, text) for tt, text in events if "failed" in text]
    assert len(failed) == 1 and said in failed[0][1], events
    t_fail = failed[0][0]
    assert 1.0 <= t_fail <= 1.1
    assert any("took over" in text and tt >= 3.0 for tt, text in events), events
    out = (t > t_fail + 0.01) & (t < 3.0)        # FAILSAFE: every thruster at 0 V, the run goes on
    assert out.any() and set(d["failsafe"][out]) == {1.0}
    for k in range(1, 5):
        assert np.all(d[f"V{k}"][out] == 0.0), k
    after = t > 3.1                              # the trainee's: the vehicle's own depth hold
    assert set(d["failsafe"][after]) == {0.0} and np.abs(d["V4"][after]).max() > 0.5
    assert t[-1] == pytest.approx(6.0)           # to the end


def test_the_failsafe_is_on_the_hud(faulty, tmp_path):
    """The window's status names the failure (the HUD's FAILSAFE banner and its event list)."""
    from kaxan.runner.formats.scenario import load_scenario
    from kaxan.runner.live.app import RunConfig, Simulator

    scenario = tmp_path / "normal.toml"
    scenario.write_text(NORMAL)
    sc = load_scenario(scenario)
    md = read_model(VEHICLE)
    session = ControlledSession(FMUSession(VEHICLE, step_size=sc.step, required=None), load_controller(faulty["nan"], md),
                                step_size=sc.step)
    sim = Simulator(RunConfig(fmu=VEHICLE, scenario=sc, speed=0.0, use_input=False, quiet=True), session=session,
                    log=lambda m: None)
    try:
        sim.run(max_steps=60)
        status = sim.status()
    finally:
        sim.close()
    assert status["failsafe"] and status["failsafe_reason"].startswith("controller failed: ")
    assert status["controller"] == "FAILSAFE: controller out"
    assert any(kind == "controller" and "failed" in text for _, kind, text in status["events"])
    assert "take over" in status["message"]


# -- the interface, checked before anything runs -------------------------------------------------
BAD_INPUT = '''
from pythonfmu import Fmi2Causality, Fmi2Slave, Real
class UnknownInput(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.sonar_range = self.V4_cmd = 0.0
        self.register_variable(Real("sonar_range", causality=Fmi2Causality.input))
        self.register_variable(Real("V4_cmd", causality=Fmi2Causality.output))
    def do_step(self, t, h):
        return True
'''
BAD_OUTPUT = '''
from pythonfmu import Fmi2Causality, Fmi2Slave, Real
class WritesDepth(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.z = 0.0
        self.register_variable(Real("z", causality=Fmi2Causality.output))
    def do_step(self, t, h):
        return True
'''
INTEGER_INPUT = '''
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real
class IntegerDepth(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.z = 0
        self.V4_cmd = 0.0
        self.register_variable(Integer("z", causality=Fmi2Causality.input, variability=Fmi2Variability.discrete))
        self.register_variable(Real("V4_cmd", causality=Fmi2Causality.output))
    def do_step(self, t, h):
        return True
'''


def _model_exchange_only(tmp_path: Path) -> Path:
    """The autopilot with its CoSimulation element removed."""
    out = tmp_path / "MEOnly.fmu"
    with zipfile.ZipFile(AUTOPILOT) as src, zipfile.ZipFile(out, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                text = data.decode()
                start = text.index("<CoSimulation")
                end = text.index("/>", start) + 2 if text.find("</CoSimulation>", start) < 0 else \
                    text.index("</CoSimulation>") + len("</CoSimulation>")
                data = (text[:start] + text[end:]).encode()
            dst.writestr(item, data)
    return out


def _without_linux_binary(tmp_path: Path) -> Path:
    out = tmp_path / "NoLinux.fmu"
    with zipfile.ZipFile(AUTOPILOT) as src, zipfile.ZipFile(out, "w") as dst:
        for item in src.infolist():
            if not item.filename.startswith("binaries/linux64/"):
                dst.writestr(item, src.read(item))
    return out


@pytest.mark.parametrize("case, said", [
    ("not an FMU", "not an FMU: not a zip archive"),
    ("model exchange only", "no co-simulation interface"),
    ("no linux64 binary", "binaries/linux64/KaxanAutopilot.so: missing"),
    ("unknown input", "input 'sonar_range' is neither an output of"),
    ("writes the depth", "output 'z': a controller writes only V1_cmd .. V4_cmd"),
    ("integer input", "input 'z' is Integer; the vehicle's z is Real"),
])
def test_a_controller_that_cannot_be_connected_is_one_line_and_exit_2(tmp_path, case, said):
    if case == "not an FMU":
        path = tmp_path / "notes.fmu"
        path.write_text("my controller")
    elif case == "model exchange only":
        path = _model_exchange_only(tmp_path)
    elif case == "no linux64 binary":
        path = _without_linux_binary(tmp_path)
    else:
        source = {"unknown input": BAD_INPUT, "writes the depth": BAD_OUTPUT, "integer input": INTEGER_INPUT}[case]
        path = pythonfmu_build(source, tmp_path)
    proc = kaxan("run", "--controller", path, "--test", "--headless", "--speed", "0", "--duration", "1",
                 "--no-stream", "--no-instructor", "--telemetry", tmp_path / "x.csv")
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and said in lines[0] and str(path.name) in lines[0], proc.stderr
    assert not (tmp_path / "x.csv").exists()


def test_two_controllers_at_once_are_refused(tmp_path):
    proc = kaxan("run", "--system", REPO / "systems" / "kaxan-autopilot.xml", "--controller", AUTOPILOT, "--test",
                 "--headless", "--no-stream", "--no-instructor")
    assert proc.returncode == 2 and "one controller at a time" in proc.stderr


# -- the thesis' PIDs as a controller FMU reproduce the built-in holds ------------------------------
def _test_mode(session, steps=2500) -> np.ndarray:
    names = ("V1_cmd", "V2_cmd", "V3_cmd", "V4_cmd", "depth_ref", "heading_ref", "depth_hold", "heading_hold")
    setter, read = session.setter(names), session.reader(("z", "psi"))
    rows = []
    for _ in range(steps):
        setter([2.5, 2.5, 0.0, 0.0, 5.0, 0.0, True, True])
        session.step(0.01)
        rows.append(read())
    return np.array(rows)


@pytest.mark.parametrize("isolate", [False, True], ids=["in process", "own process"])
def test_the_autopilot_flies_test_mode_as_the_built_in_holds(isolate):
    """Thesis test mode (§3.6.5, 10 ms): the controller FMU sees the vehicle one step later than the
    built-in holds do; the published agreement (fmus/KaxanAutopilot.md, kaxan claims) holds."""
    from kaxan.runner.claims import published

    md = read_model(VEHICLE)
    with FMUSession(VEHICLE, step_size=0.01, required=None) as alone:
        builtin = _test_mode(alone)
    with ControlledSession(FMUSession(VEHICLE, step_size=0.01, required=None), load_controller(AUTOPILOT, md),
                           step_size=0.01, isolate=isolate) as controlled:
        flown = _test_mode(controlled)
    dz = np.abs(flown[:, 0] - builtin[:, 0]).max()
    dpsi = math.degrees(np.abs(flown[:, 1] - builtin[:, 1]).max())
    assert dz <= published("autopilot.test_mode_dz") * 1.01 and dpsi <= published("autopilot.test_mode_dpsi") * 1.01
    assert abs(flown[-1, 0] - 5.0) < 0.01 and dz > 0      # it does hold 5 m, and it is not the same FMU


@pytest.mark.slow
def test_the_system_file_flies_as_the_controller_option(tmp_path):
    """systems/kaxan-autopilot.xml (its step, its start values) = --controller with test mode's."""
    a, b = tmp_path / "system.csv", tmp_path / "option.csv"
    for args, csv in (((("--system", REPO / "systems" / "kaxan-autopilot.xml"),), a),
                      ((("--controller", AUTOPILOT),), b)):
        proc = kaxan("run", *args[0], "--test", "--headless", "--speed", "0", "--duration", "8", "--no-stream",
                     "--no-instructor", "--no-plots", "--telemetry", csv)
        assert proc.returncode == 0, proc.stderr
    da, db = read_telemetry(a), read_telemetry(b)
    assert np.array_equal(da["z"], db["z"]) and np.array_equal(da["V4"], db["V4"])


def test_a_normal_mode_system_run_keeps_the_files_step_and_start_values(tmp_path):
    """The issue's complaint: kaxan run --system in normal mode ran at 16 ms and Z_d = 0 instead of
    the file's 10 ms and Z_d = 5 m: the ROV started at 5 m and surfaced."""
    csv = tmp_path / "run.csv"
    proc = kaxan("run", "--system", REPO / "systems" / "kaxan-tether.xml", "--headless", "--speed", "0",
                 "--duration", "3", "--no-stream", "--no-instructor", "--no-card", "--telemetry", csv)
    assert proc.returncode == 0, proc.stderr
    d = read_telemetry(csv)
    assert np.diff(d["time"]) == pytest.approx(0.01)
    assert set(d["depth_ref"]) == {5.0} and abs(d["z"][-1] - 5.0) < 0.05


# -- the three ways of writing one, each built and flown --------------------------------------------
def _fly_test_mode(controller: Path, tmp_path: Path) -> dict:
    csv = tmp_path / f"{controller.stem}.csv"
    proc = kaxan("run", "--controller", controller, "--test", "--headless", "--speed", "0", "--no-stream",
                 "--no-instructor", "--no-plots", "--telemetry", csv)
    assert proc.returncode == 0, proc.stderr
    assert f"thrusters driven by: controller {controller.name}" in proc.stdout
    return read_telemetry(csv)


@pytest.mark.slow
def test_the_modelica_example_builds_and_flies(rumoca, tmp_path):
    proc = kaxan("build", "--source", EXAMPLES / "modelica" / "StudentControllers" / "package.mo", "--model",
                 "StudentControllers.SlidingModeDepth", "--out", tmp_path, "--fmi", "2.0")
    assert proc.returncode == 0, proc.stderr
    d = _fly_test_mode(tmp_path / "SlidingModeDepth.fmu", tmp_path)
    assert abs(d["z"][-1] - 5.0) < 0.02
    from kaxan.runner.common import metrics
    assert metrics.overshoot(d["time"], d["z"], 5.0) < 1.0      # the sliding mode's point: hardly any


@pytest.mark.slow
def test_the_python_example_builds_and_flies(tmp_path):
    source = (EXAMPLES / "python" / "lqr_autopilot.py").read_text()
    fmu = pythonfmu_build(source, tmp_path)
    assert fmu.name == "LqrAutopilot.fmu"
    d = _fly_test_mode(fmu, tmp_path)
    assert abs(d["z"][-1] - 5.0) < 0.02 and np.abs(np.degrees(d["psi"][1000:])).max() < 0.5


def test_build_source_needs_a_model_and_names_what_is_wrong(tmp_path):
    proc = kaxan("build", "--source", EXAMPLES / "modelica" / "StudentControllers" / "package.mo")
    assert proc.returncode == 2 and "--source and --model go together" in proc.stderr
    proc = kaxan("build", "--source", tmp_path / "nothing.mo", "--model", "A.B")
    assert proc.returncode == 2 and "no such Modelica file" in proc.stderr


# -- the whole product with a controller: exercises, rewind, sweeps --------------------------------
@pytest.mark.slow
def test_an_exercise_passes_with_the_autopilot(tmp_path):
    csv = tmp_path / "ex.csv"
    proc = kaxan("run", "--scenario", REPO / "scenarios" / "exercises" / "01-descend-hold.toml", "--controller",
                 AUTOPILOT, "--headless", "--speed", "0", "--no-stream", "--no-instructor", "--no-card",
                 "--telemetry", csv, "--pad-script", SCRIPTS / "01-descend-hold-good.toml")
    assert proc.returncode == 0, proc.stderr
    assert "result: PASS" in proc.stdout, proc.stdout[-2000:]
    assert "thrusters driven by: controller KaxanAutopilot.fmu" in proc.stdout


def test_a_rewind_with_a_controller_repeats_bit_for_bit():
    from kaxan.runner.formats.scenario import default_scenario
    from kaxan.runner.live.app import RunConfig, Simulator

    sc = default_scenario("normal")
    md = read_model(VEHICLE)
    session = ControlledSession(FMUSession(VEHICLE, step_size=sc.step, required=None),
                                load_controller(AUTOPILOT, md), step_size=sc.step)
    sim = Simulator(RunConfig(fmu=VEHICLE, scenario=sc, speed=0.0, use_input=False, quiet=True, checkpoint_every=2.0),
                    session=session, log=lambda m: None)
    try:
        assert sim._checkpointing
        sim.checkpoint()
        trace = {}
        for k in range(300):
            sim.depth_ref = 2.0 if k > 50 else 0.5
            sim._update()
            trace[round(sim.t / sim.h)] = list(sim.out)
            if sim.t >= sim._next_checkpoint - 1e-9:
                sim.checkpoint()
        sim.rewind()
        back = round(sim.t / sim.h)
        assert 0 < back < 300
        for k in range(back, 300):
            sim.depth_ref = 2.0 if k > 50 else 0.5
            sim._update()
            assert sim.out == trace[round(sim.t / sim.h)]
    finally:
        sim.close()


def test_a_sweep_with_a_controller_gives_the_table_44_rows(tmp_path):
    """`controller =` in a spec: the autopilot with the spec's gains (names shared with the vehicle),
    its own parameters as controller.<name>; the metrics of the test-mode depth step."""
    spec = tmp_path / "spec.toml"
    spec.write_text(f'''
fmu = "{VEHICLE}"
controller = "{AUTOPILOT}"
stop_time = 12.0
step = 0.01
[start]
depth_hold = true
heading_hold = true
V1_cmd = 2.5
V2_cmd = 2.5
depth_ref = 5.0
[vary]
depth_Kd = [10.0, 30.0]
"controller.pid_Tf" = [0.05]
[[metric]]
name = "overshoot"
signal = "z"
setpoint = "depth_ref"
''')
    rc = cli.main(["sweep", str(spec), "--workers", "0", "--no-progress", "--out", str(tmp_path / "res")])
    assert rc == 0
    import csv

    rows = {float(r["depth_Kd"]): float(r["overshoot"]) for r in csv.DictReader(open(tmp_path / "res.csv"))}
    assert rows[30.0] == pytest.approx(2.94, abs=0.01)       # the autopilot's test mode (above)
    assert rows[10.0] > rows[30.0] + 3.0                     # K_d reached the controller


@pytest.mark.slow
def test_compare_writes_the_table_the_csv_and_the_plot(tmp_path):
    proc = kaxan("compare", "--controller", AUTOPILOT, "--no-exercises", "--out", tmp_path)
    assert proc.returncode == 0, proc.stderr
    table = (tmp_path / "compare.md").read_text()
    assert "| built-in holds | depth step 0-5 m |" in table and "| KaxanAutopilot.fmu | heading step 0-45 deg |" in table
    rows = (tmp_path / "compare.csv").read_text().splitlines()
    assert rows[0] == "controller,test,result,score,rise_time,settling_time,overshoot,energy" and len(rows) == 5
    from PIL import Image
    assert Image.open(tmp_path / "compare.png").size[0] > 1000


@pytest.mark.slow
def test_the_examples_comparison_is_what_kaxan_compare_measures(rumoca, tmp_path):
    """examples/controllers/README.md's table: the three examples built as it says, flown by
    `kaxan compare` with every exercise, give the table it prints (to the last printed digit)."""
    fmu = pythonfmu_build((EXAMPLES / "python" / "lqr_autopilot.py").read_text(), tmp_path)
    proc = kaxan("build", "--source", EXAMPLES / "modelica" / "StudentControllers" / "package.mo", "--model",
                 "StudentControllers.SlidingModeDepth", "--out", tmp_path, "--fmi", "2.0")
    assert proc.returncode == 0, proc.stderr
    proc = kaxan("compare", "--controller", AUTOPILOT, "--controller", fmu, "--controller",
                 tmp_path / "SlidingModeDepth.fmu", "--out", tmp_path / "compare")
    assert proc.returncode == 0, proc.stderr
    measured = [ln for ln in proc.stdout.splitlines() if ln.startswith("| ")]
    published = [ln for ln in (EXAMPLES / "README.md").read_text().splitlines() if ln.startswith("| ")
                 and (" step " in ln or "| controller |" in ln or ln.split("|")[2].strip()[:2].isdigit())]
    assert len(measured) == 1 + 4 * 10 and published == measured
