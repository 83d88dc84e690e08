"""FMI 3.0 FMUs (issue 12): the same interface as the FMI 2.0 ones, the same trajectories, and
the runner and the sweeps take either through --fmu."""
from __future__ import annotations

import random

import numpy as np
import pytest

from kaxan.runner.build import command as build
from kaxan.runner.fmi.session import KAXAN_INTERFACE, OUTPUTS, FMUSession, check_interface, fmi2_type

REPO = build.REPO
PAIRS = [(REPO / "fmus" / f"{s.name}.fmu", REPO / "fmus" / f"{s.name}-fmi3.fmu") for s in build.read_manifest()]


@pytest.mark.parametrize("fmi2,fmi3", PAIRS, ids=lambda p: p.name)
def test_same_interface_as_the_fmi2_fmu(fmi2, fmi3):
    from fmpy import read_model_description

    def interface(path):
        """Top-level scalars by name; arrays (FMI 3.0 keeps them whole) by base name."""
        md = read_model_description(str(path))
        top = [v for v in md.modelVariables if v.causality in ("input", "output", "parameter")
               and "." not in v.name]
        scalars = {v.name: (v.causality, v.variability, fmi2_type(v.type), v.start,
                            getattr(v, "unit", None)) for v in top
                   if "[" not in v.name and not getattr(v, "dimensions", None)}
        arrays = {v.name.split("[")[0] for v in top if "[" in v.name or getattr(v, "dimensions", None)}
        return scalars, arrays

    assert interface(fmi3) == interface(fmi2)
    md3 = read_model_description(str(fmi3))
    assert md3.fmiVersion == "3.0" and md3.coSimulation.canGetAndSetFMUstate
    if fmi3.name.startswith("KaxanROV"):
        assert check_interface(md3, KAXAN_INTERFACE) == []


def _random_case(rng: random.Random) -> dict:
    return {"depth_hold": rng.random() < 0.7, "heading_hold": rng.random() < 0.7,
            "V1_cmd": rng.uniform(-5, 5), "V2_cmd": rng.uniform(-5, 5), "V3_cmd": rng.uniform(-5, 5),
            "V4_cmd": rng.uniform(-5, 5), "depth_ref": rng.uniform(0, 10), "heading_ref": rng.uniform(-3, 3),
            "current_speed": rng.uniform(0, 1.2), "current_beta": rng.uniform(-3, 3),
            "m": rng.uniform(90, 130), "thruster_T": rng.choice([0.0, 0.1, 0.3]),
            "heading_Ki": rng.uniform(0, 400), "z_start": rng.uniform(0, 10), "psi_start": rng.uniform(-1, 1)}


@pytest.mark.parametrize("seed", range(4))
def test_fmi3_and_fmi2_kaxan_give_the_same_trajectory(seed):
    rng = random.Random(seed)
    start = _random_case(rng)
    changes = [(rng.randrange(50, 450), {"V1_cmd": rng.uniform(-5, 5), "heading_ref": rng.uniform(-3, 3)})
               for _ in range(3)]
    runs = []
    for path in PAIRS[1]:
        with FMUSession(path, step_size=0.01, start_values=start, tolerance=1e-7) as s:
            read = s.reader(OUTPUTS, numpy=True)
            rows = []
            for k in range(500):
                for at, change in changes:
                    if k == at:
                        s.set_inputs(change)
                s.step()
                rows.append(read().copy())
            runs.append(np.array(rows))
    assert np.array_equal(runs[0], runs[1])       # the same C kernel: bit for bit
    assert np.ptp(runs[0], axis=0).max() > 0.1


def test_fmi3_msd_matches_fmi2():
    runs = []
    for path in PAIRS[0]:
        with FMUSession(path, step_size=0.001, required=None, start_values={"controllerType": 3}) as s:
            rec = s.recorder(("x", "v", "a", "F"))
            out = np.empty((100, 4))
            rec(out)
            runs.append(out)
    assert np.array_equal(runs[0], runs[1])


def test_the_runner_takes_the_fmi3_fmu():
    from kaxan.runner.formats.scenario import default_scenario
    from kaxan.runner.live.app import RunConfig, Simulator

    finals = []
    for path in PAIRS[1]:
        sim = Simulator(RunConfig(fmu=path, scenario=default_scenario("test"), speed=0.0, duration=5.0,
                                  use_input=False), log=lambda m: None)
        try:
            result = sim.run()
        finally:
            sim.close()
        assert result.ok and result.reason == "duration reached"
        finals.append(result.outputs)
    assert finals[0] == finals[1]


def test_kaxan_run_command_line_takes_the_fmi3_fmu(tmp_path):
    from kaxan.runner.cli import main

    status = main(["run", "--test", "--fmu", str(PAIRS[1][1]), "--duration", "2", "--headless",
                   "--speed", "0", "--no-stream", "--no-plots", "--quiet",
                   "--telemetry", str(tmp_path / "t.csv")])
    assert status == 0
    assert (tmp_path / "t.csv").stat().st_size > 0


@pytest.mark.slow
def test_a_sweep_takes_the_fmi3_fmu_and_gives_the_fmi2_metrics(tmp_path):
    import csv

    from kaxan.runner.cli import main

    spec = tmp_path / "spec.toml"
    spec.write_text(f'''name = "fmi3-check"
fmu = "{PAIRS[1][0]}"
stop_time = 8.0
step = 0.01

[start]
depth_hold = true
V1_cmd = 2.5
V2_cmd = 2.5

[vary]
depth_ref = [2.0, 4.0]

[[metric]]
name = "overshoot"
signal = "z"
setpoint = "depth_ref"
''')
    rows = {}
    for label, fmu in (("fmi2", None), ("fmi3", PAIRS[1][1])):
        args = ["sweep", str(spec), "--out", str(tmp_path / label), "--no-progress", "--no-table"]
        if fmu:
            args += ["--fmu", str(fmu)]
        assert main(args) == 0
        with open(tmp_path / f"{label}.csv") as f:
            rows[label] = [(r["depth_ref"], r["overshoot"], r["status"]) for r in csv.DictReader(f)]
    assert rows["fmi3"] == rows["fmi2"] and all(r[2] == "ok" for r in rows["fmi3"])


def test_sweep_fmu_option_names_a_missing_file(tmp_path, capsys):
    from kaxan.runner.cli import main

    assert main(["sweep", str(REPO / "sweeps" / "table_4_1.toml"), "--fmu", str(tmp_path / "none.fmu")]) == 2
    assert "none.fmu: no such FMU" in capsys.readouterr().err
