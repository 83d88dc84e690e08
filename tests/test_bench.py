"""`kaxan bench`: the measurement registry and the two runner measurements."""
from __future__ import annotations

import io
import json

import numpy as np
import pytest

from kaxan.runner import bench, cli
from runner_helpers import require_kaxan_fmu


def fake_measure(ctx):
    return {"answer": (42.0, "units"), "seconds": (ctx.seconds, "s")}


def broken_measure(ctx):
    raise RuntimeError("no GPU")


def bare_number():
    return 59.5


def test_registry_is_one_line_per_measurement(monkeypatch):
    monkeypatch.setattr(bench, "MEASUREMENTS", dict(bench.MEASUREMENTS))
    assert {"fmu_vs_numpy", "realtime_lateness"} <= set(bench.MEASUREMENTS)
    bench.register("fake", "test_bench:fake_measure", "a fake")
    bench.register("broken", "test_bench:broken_measure", "raises")
    bench.register("viewer_fps", "test_bench:bare_number", "a function without ctx", unit="frames/s")
    out = io.StringIO()
    figures, failures = bench.run_measurements(bench.BenchContext(seconds=3.0),
                                               ["fake", "broken", "nope", "viewer_fps"], out)
    assert figures["viewer_fps"] == {"value": 59.5, "unit": "frames/s", "measurement": "viewer_fps"}
    assert figures["answer"] == {"value": 42.0, "unit": "units", "measurement": "fake"}
    assert figures["seconds"]["value"] == 3.0
    assert "RuntimeError: no GPU" in failures["broken"] and "unknown measurement" in failures["nope"]
    assert "FAILED" in out.getvalue()
    with pytest.raises(ValueError):
        bench.register("bad", "no_colon", "x")


@pytest.mark.slow
def test_bench_figures_on_the_kaxan_fmu(tmp_path, capsys):
    fmu = require_kaxan_fmu()
    out = tmp_path / "bench.json"
    rc = cli.main(["bench", "--fmu", str(fmu), "--seconds", "0.5", "--realtime-seconds", "0.3",
                   "--only", "fmu_vs_numpy", "loop_overhead", "realtime_lateness",
                   "--json", str(out)])
    assert rc == 0, capsys.readouterr().out
    fig = json.loads(out.read_text())["figures"]
    for key in ("fmu_steps_per_s", "numpy_steps_per_s", "fmu_over_numpy", "rt_lateness_p50",
                "rt_lateness_p99", "rt_late_steps", "loop_us_per_step", "fmu_do_step_us", "fmu_set_step_get_us",
                "runner_overhead_us", "runner_overhead_one_by_one_us", "loop_blocks_speedup"):
        assert key in fig
    # the overhead is the loop beyond the FMU's own set + step + get, measured in the same run
    assert fig["loop_us_per_step"]["value"] > 0 and fig["fmu_do_step_us"]["value"] > 0
    assert fig["runner_overhead_us"]["value"] == pytest.approx(
        fig["loop_us_per_step"]["value"] - fig["fmu_set_step_get_us"]["value"])
    assert fig["rt_steps"]["value"] == 30
    # the baselines of the same run: the FMU's own share after a sleep, the least Python loop
    assert 0 < fig["rt_fmu_cpu_percent"]["value"] and 0 < fig["rt_minimal_loop_cpu_percent"]["value"]
    assert fig["rt_cpu_beyond_fmu_percent"]["value"] == pytest.approx(
        fig["rt_cpu_percent"]["value"] - fig["rt_fmu_cpu_percent"]["value"])
    # both models stepped through the same 0.5 s of the thesis test mode
    assert fig["z_end_fmu"]["value"] == pytest.approx(fig["z_end_numpy"]["value"], abs=1e-3)


def test_registry_holds_the_sweep_and_viewer_measurements():
    import inspect

    from kaxan.runner.sweep import bench as sweep_bench

    assert bench.MEASUREMENTS["sweep_throughput"][0] == "kaxan.runner.sweep.bench:measure_sweep_throughput"
    assert list(inspect.signature(sweep_bench.measure_sweep_throughput).parameters) == ["ctx"]
    target, _, unit = bench.MEASUREMENTS["viewer_fps"]
    assert target == "kaxan.viewer.bench:orbit_fps" and unit == "frames/s"


def test_unknown_measurement_is_named_with_the_list(capsys):
    rc = cli.main(["bench", "--only", "nope"])
    out = capsys.readouterr().out
    assert rc == 1
    assert "nope" in out and "unknown measurement" in out
    for name in bench.MEASUREMENTS:
        assert name in out


def test_exit_status_is_capped_at_255(monkeypatch, capsys):
    monkeypatch.setattr(bench, "MEASUREMENTS", {})
    names = [f"missing{i}" for i in range(300)]
    assert cli.main(["bench", "--only", *names]) == 255


@pytest.mark.slow
def test_fmu_speed_figures_and_ratios(tmp_path, capsys):
    """fmu_speed in one short run: the runner's step, the recorder, the C harness and the peers;
    every figure positive and the FMU's end depth the peers' (same 0.5 s of the test mode)."""
    fmu = require_kaxan_fmu()
    out = tmp_path / "bench.json"
    rc = cli.main(["bench", "--fmu", str(fmu), "--seconds", "0.5", "--only", "fmu_speed",
                   "--json", str(out)])
    printed = capsys.readouterr().out
    assert rc == 0, printed
    fig = json.loads(out.read_text())["figures"]
    for key in ("fmu_runner_steps_per_s", "fmu_recorder_steps_per_s", "c_do_step_us",
                "c_set_step_get_us", "numpy_rk4_steps_per_s", "solve_ivp_steps_per_s",
                "fmu_runner_over_numpy", "fmu_runner_over_solve_ivp", "fmu_dense_recorder_steps_per_s",
                "fmu_dense_recorder_algebraic_steps_per_s", "fmu_dense_vs_tight_max_dz"):
        assert fig[key]["value"] > 0, key
    # both recorders against the FMU at tolerance 1e-10: the dense one as accurate, to its order
    assert fig["fmu_dense_vs_tight_max_dz"]["value"] < 5 * fig["fmu_recorder_vs_tight_max_dz"]["value"] + 1e-9
    from kaxan.runner.bench.peers import numba_available

    if numba_available():
        assert fig["numba_vs_numpy_max_dz"]["value"] < 1e-12       # the same RK4 of the same RHS
        assert fig["fmu_vs_numba_max_dz"]["value"] < 1e-3
    else:
        assert "numba RK4 peer skipped" in printed


@pytest.mark.slow
def test_the_numba_peer_computes_the_reference_rhs():
    """NumbaRK4 against the numpy reference's RK4Stepper with contact (seabed and a platform
    leg), faults, a current, external loads and thruster lag: the same trajectory."""
    pytest.importorskip("numba")
    from kaxan.runner.bench.peers import NumbaRK4, reference_rk4
    from kaxan.runner.thesis.reference_model import KaxanReference

    model = KaxanReference(dict(z_start=29.4, x_start=14.2, y_start=2.5, platform=1.0,
                                thruster_T=0.1, seabed_slope=0.1, seabed_slope_direction=0.7))
    inputs = dict(V1_cmd=2.5, V2_cmd=2.0, V3_cmd=2.0, depth_ref=31.0, depth_hold=True,
                  heading_hold=True, heading_ref=0.5, thruster2_stuck=True, thruster1_reversed=True,
                  thruster3_efficiency=0.5, attach_Fx=5.0, tau_ext_N=2.0, current_speed=0.4,
                  current_beta=1.0, current_alpha=0.1, depth_bias=0.2, heading_bias=-0.1)
    n = 300
    numba = NumbaRK4(model, inputs).run(n, 0.01)
    numpy = reference_rk4(model, inputs, n, 0.01)
    assert np.abs(numba - numpy).max() < 1e-9
    assert np.ptp(numpy[:, 0]) > 0.1 and np.ptp(numpy[:, 1]) > 0.01
