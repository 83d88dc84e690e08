"""`kaxan sweep`: spec expansion, execution backends, result store, resume, plots.

Runs use fmus/MassSpringDamper.fmu (thesis §3.4) with short stop times; the
engine is generic, nothing here is specific to that model.
"""
from __future__ import annotations

import csv
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from kaxan.runner.common import metrics
from kaxan.runner.sweep.spec import SpecError, expand, load_spec, parse_spec

REPO = Path(__file__).resolve().parent.parent
MSD = REPO / "fmus" / "MassSpringDamper.fmu"
needs_msd = pytest.mark.skipif(not MSD.is_file(), reason="fmus/MassSpringDamper.fmu not built")

METRICS_TOML = """
[[metric]]
name = "rise_time"
signal = "x"
setpoint = "x_d"
[[metric]]
name = "overshoot"
signal = "x"
setpoint = "x_d"
[[metric]]
name = "settling_time"
signal = "x"
setpoint = "x_d"
options = {never = "end"}
"""


def write_spec(tmp_path: Path, body: str, name: str = "spec") -> Path:
    p = tmp_path / f"{name}.toml"
    p.write_text(f'fmu = "{MSD}"\n' + body)
    return p


def base(**kw) -> dict:
    raw = {"fmu": "x.fmu", "stop_time": 1.0, "step": 0.01,
           "metric": [{"name": "last_value", "signal": "x"}]}
    raw.update(kw)
    return raw


# ------------------------------------------------------------------ expansion
def test_grid_full_factorial_in_spec_order():
    spec = parse_spec(base(vary={"a": [1, 2, 3],
                                 "b": {"from": 0, "to": 1, "step": 0.25},
                                 "c": {"from": 1, "to": 100, "num": 3, "scale": "log"}}))
    runs = expand(spec)
    assert len(runs) == 3 * 5 * 3
    assert [r["run_id"] for r in runs] == list(range(45))
    assert runs[0] == {"run_id": 0, "a": 1, "b": 0.0, "c": 1.0}
    assert runs[1]["c"] == pytest.approx(10.0)          # last axis fastest
    assert [r["b"] for r in runs[:15:3]] == [0.0, 0.25, 0.5, 0.75, 1.0]  # `to` included
    combos = {(r["a"], r["b"], round(r["c"], 9)) for r in runs}
    assert len(combos) == 45
    # binary noise cleaned: 0.1 * 3 is written as 0.3
    spec = parse_spec(base(vary={"k": {"from": 0, "to": 0.3, "step": 0.1}}))
    assert [r["k"] for r in expand(spec)] == [0.0, 0.1, 0.2, 0.3]


def test_no_axes_is_one_run():
    assert expand(parse_spec(base())) == [{"run_id": 0}]


def test_random_sampling_seeded_and_bounded():
    vary = {"u": {"distribution": "uniform", "low": 2.0, "high": 3.0},
            "lu": {"distribution": "loguniform", "low": 1e-3, "high": 1e1},
            "n": {"distribution": "normal", "mean": 5.0, "std": 0.5},
            "i": {"distribution": "randint", "low": 1, "high": 4},
            "l": [10, 20, 30],
            "r": {"from": 0, "to": 1, "step": 0.5}}
    spec = parse_spec(base(sampling="random", samples=4000, seed=7, vary=vary))
    runs = expand(spec)
    again = expand(parse_spec(base(sampling="random", samples=4000, seed=7, vary=vary)))
    other = expand(parse_spec(base(sampling="random", samples=4000, seed=8, vary=vary)))
    assert runs == again and runs != other
    col = {k: np.array([r[k] for r in runs]) for k in vary}
    assert col["u"].min() >= 2 and col["u"].max() < 3 and abs(col["u"].mean() - 2.5) < 0.02
    assert col["lu"].min() >= 1e-3 and col["lu"].max() < 10
    assert abs(np.log10(col["lu"]).mean() - (-1.0)) < 0.1  # uniform in log10 over [-3, 1]
    assert abs(col["n"].mean() - 5.0) < 0.05 and abs(col["n"].std() - 0.5) < 0.05
    assert set(col["i"]) == {1, 2, 3, 4}                     # inclusive bounds
    assert set(col["l"]) == {10, 20, 30} and set(col["r"]) == {0.0, 0.5, 1.0}
    assert all(type(r["u"]) is float and type(r["i"]) is int for r in runs[:5])


def test_run_batches_carry_the_runs_compactly():
    """A RunBatch (ids + numpy draws) turns back into the very runs of expand(), on the table or
    on its shape without draws (what a worker gets); table[i] is run i of the product/draws."""
    import itertools
    import pickle

    from kaxan.runner.sweep.spec import RunTable

    grid = parse_spec(base(vary={"a": [1, 2, 3], "b": [True, False], "c": {"from": 0, "to": 1, "step": 0.5}}))
    product = [{"run_id": i, "a": a, "b": b, "c": c}
               for i, (a, b, c) in enumerate(itertools.product([1, 2, 3], [True, False], [0.0, 0.5, 1.0]))]
    rnd = parse_spec(base(sampling="random", samples=50, seed=4,
                          vary={"u": {"distribution": "uniform", "low": 0.0, "high": 1.0},
                                "i": {"distribution": "randint", "low": 1, "high": 9}, "l": [2, 3.5]}))
    rng = np.random.default_rng(4)
    draws = [a.sample(rng, 50) for a in rnd.axes]             # Axis.sample, the draws of old
    drawn = [{"run_id": i, "u": draws[0][i], "i": draws[1][i], "l": draws[2][i]} for i in range(50)]
    for spec, runs in ((grid, product), (rnd, drawn)):
        table = RunTable(spec)
        assert len(table) == len(runs) and list(table) == runs == expand(spec)
        ids = [5, 0, 17] if len(runs) > 17 else [5, 0, 7]
        batch = table.batch(ids)
        shape = pickle.loads(pickle.dumps(table.shape()))
        assert shape.columns is None and len(pickle.dumps(shape)) < 2000
        assert shape.runs(pickle.loads(pickle.dumps(batch))) == [runs[i] for i in ids] == table.runs(batch)
        assert all(type(a) is type(b) for r in table.runs(batch) for a, b in zip(r.values(), runs[r["run_id"]].values()))
    assert RunTable(rnd).types() == {"u": {float}, "i": {int}, "l": {int, float}}


def test_batches_are_guided_and_about_a_second_long():
    """The first task is one run; then a task is ~TASK_SECONDS of the mean run, but never more
    than 1/(GUIDE x workers) of the runs left, nor MAX_BATCH; --batch fixes it."""
    from kaxan.runner.sweep.engine import GUIDE, MAX_BATCH, TASK_SECONDS, BatchSizer

    sizer = BatchSizer()
    assert sizer.size(10_000, 2) == 1
    sizer.learn([{"wall_time": 0.010}, {"wall_time": 0.030}, {"wall_time": math.nan}])
    assert sizer.size(10_000, 2) == int(TASK_SECONDS / 0.020)              # 50 runs of 20 ms
    assert sizer.size(120, 2) == -(-120 // (GUIDE * 2))                      # the tail shrinks
    assert sizer.size(1, 2) == 1
    sizer.learn([{"wall_time": 1e-7}] * 10_000)
    assert sizer.size(10**7, 2) == MAX_BATCH
    assert BatchSizer(7).size(10_000, 2) == 7


def test_a_dask_worker_of_another_version_is_refused_by_name():
    from kaxan.runner.fmi.interface import package_version
    from kaxan.runner.sweep.backends import DaskBackend

    class Client:
        def __init__(self, answers):
            self.answers, self.closed = answers, False

        def run(self, func, on_error):
            assert on_error == "return"
            return self.answers

        def close(self):
            self.closed = True

    backend = DaskBackend.__new__(DaskBackend)
    backend.address, backend.cluster, backend._scratch = "tcp://10.0.0.5:8786", None, None
    backend.client = Client({"tcp://10.0.0.7:40001": package_version(), "tcp://10.0.0.9:40001": "0.0.1"})
    with pytest.raises(OSError, match=r"--dask tcp://10.0.0.5:8786: worker tcp://10.0.0.9:40001 has version 0.0.1"):
        backend._check_workers()
    assert backend.client.closed
    backend.client = Client({"tcp://10.0.0.7:40001": ModuleNotFoundError("No module named 'kaxan'")})
    with pytest.raises(OSError, match=r"worker tcp://10.0.0.7:40001 cannot run the sweep \(ModuleNotFoundError"):
        backend._check_workers()
    backend.client = Client({"tcp://10.0.0.7:40001": package_version()})
    backend._check_workers()
    assert not backend.client.closed


@pytest.mark.parametrize("address, message", [
    ("nowhere.json", "--dask nowhere.json: no such scheduler file"),
    ("localhost:8786", "--dask must be 'local', a scheduler address like tcp://127.0.0.1:8786 or a scheduler file"),
])
def test_a_bad_dask_address_is_one_line(tmp_path, capsys, address, message):
    from kaxan.runner import cli

    spec = tmp_path / "s.toml"
    spec.write_text(f'fmu = "{MSD}"\nstop_time = 0.1\nstep = 0.01\n[[metric]]\nname = "last_value"\nsignal = "x"\n')
    assert cli.main(["sweep", str(spec), "--dask", address, "--out", str(tmp_path / "o"), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1, err


@pytest.mark.parametrize("raw,match", [
    (base(bogus=1), "bogus: unknown key"),
    ({"stop_time": 1.0, "step": 0.1, "metric": [{"name": "iae", "signal": "x"}]}, "fmu: missing"),
    (base(vary={"k": {"distribution": "uniform", "low": 0, "high": 1}}), "needs sampling = 'random'"),
    (base(sampling="random", samples=3), "needs a seed"),
    (base(metric=[{"name": "peak_time", "signal": "x"}]), "unknown metric 'peak_time'"),
    (base(metric=[{"name": "iae", "signal": "x"}, {"name": "iae", "signal": "v"}]), "duplicate column"),
    (base(vary={"k": []}), "vary.k: empty list"),
    (base(step=0.0), "step: must be > 0"),
    (base(start={"k": 1}, vary={"k": [1, 2]}), "both fixed and swept"),
])
def test_spec_errors_name_the_key(raw, match):
    with pytest.raises(SpecError, match=match):
        parse_spec(raw, "bad.toml")


@needs_msd
def test_unknown_fmu_variable_is_a_spec_error(tmp_path):
    from kaxan.runner.sweep.worker import make_job

    spec = load_spec(write_spec(tmp_path, "stop_time = 0.1\nstep = 0.01\n[vary]\nKq = [1, 2]\n"
                                + METRICS_TOML))
    with pytest.raises(SpecError, match=r"vary.Kq: 'Kq' is not a variable"):
        make_job(spec)
    spec = load_spec(write_spec(tmp_path, "stop_time = 0.1\nstep = 0.01\n[vary]\nx = [1, 2]\n"
                                + METRICS_TOML))
    with pytest.raises(SpecError, match="causality 'output'"):
        make_job(spec)


# ------------------------------------------------------------------ execution
def _run(spec_path, out, backend_args=(0, None), **kw):
    from kaxan.runner.sweep.backends import make_backend
    from kaxan.runner.sweep.engine import run_sweep

    backend = make_backend(*backend_args)
    try:
        return run_sweep(load_spec(spec_path), out, backend, progress=False, **kw)
    finally:
        backend.close()


GRID = """stop_time = 1.5
step = 0.001
[start]
controllerType = 3
[vary]
Kp = [200, 350]
Kd = [30, 50]
Ki = [0, 300]
""" + METRICS_TOML


@needs_msd
@pytest.mark.parametrize("recording, tolerance", [("steps", 1e-9), ("dense", 1e-5)])
def test_rows_match_an_independent_fmpy_simulation(tmp_path, recording, tolerance):
    """The engine's metrics for one run equal those of fmpy.simulate_fmu on the same settings:
    to the last digits when it steps at every sample as fmpy does (the default), to the order
    of the FMU's tolerance when it samples the integrator's continuous extension."""
    from fmpy import simulate_fmu

    res = _run(write_spec(tmp_path, f'recording = "{recording}"\n' + GRID), tmp_path / "grid")
    assert res.counts == {"ok": 8} and res.new_runs == 8
    row = next(r for r in res.rows if (r["Kp"], r["Kd"], r["Ki"]) == (350, 50, 300))
    sim = simulate_fmu(str(MSD), stop_time=1.5, output_interval=0.001, fmi_type="CoSimulation",
                       start_values={"controllerType": 3, "Kp": 350, "Kd": 50, "Ki": 300},
                       output=["x"])
    t, x = sim["time"], sim["x"]
    assert len(t) == 1501
    assert row["rise_time"] == pytest.approx(metrics.rise_time(t, x, 1.0), abs=tolerance)
    assert row["overshoot"] == pytest.approx(metrics.overshoot(t, x, 1.0), abs=tolerance)
    assert row["settling_time"] == pytest.approx(metrics.settling_time(t, x, 1.0, never="end"), abs=tolerance)
    # runs differ, i.e. each run really got its own gains after reset()
    assert len({round(r["overshoot"], 9) for r in res.rows}) == 8


@needs_msd
def test_failing_and_diverging_runs_are_recorded(tmp_path):
    body = """stop_time = 0.5
step = 0.01
[start]
controllerType = 3
[vary]
c = [10.0, -1e4]
m = [1.0, -1.0, 0.0]
""" + METRICS_TOML
    res = _run(write_spec(tmp_path, body), tmp_path / "fail")
    by = {(r["c"], r["m"]): r for r in res.rows}
    assert len(res.rows) == 6
    assert by[(10.0, 1.0)]["status"] == "ok" and not math.isnan(by[(10.0, 1.0)]["overshoot"])
    assert by[(10.0, -1.0)]["status"] == "diverged"          # negative mass: x grows without bound
    assert "diverged" in by[(10.0, -1.0)]["error"]
    assert by[(10.0, 0.0)]["status"] == "error"              # m = 0: the FMU refuses to initialise
    assert "FMICallException" in by[(10.0, 0.0)]["error"]
    assert by[(-1e4, 1.0)]["status"] == "error"              # the integrator gives up in doStep
    assert math.isnan(by[(-1e4, 1.0)]["rise_time"])
    # the runs after a failure are fine again (the instance was re-created)
    assert res.counts["ok"] >= 1 and sum(res.counts.values()) == 6


@needs_msd
def test_a_start_value_outside_the_model_description_range_is_refused_before_any_run(tmp_path, capsys):
    """[start] m = 0 is outside MassSpringDamper.fmu's m (min 1e-6): every run would fail the
    same way, so the sweep stops at once, one line naming the key, exit 2, no results file
    (a [vary] list value outside fails only its own runs: test above); so does a uniform
    distribution reaching below it."""
    from kaxan.runner import cli

    spec = write_spec(tmp_path, "stop_time = 0.5\nstep = 0.01\n[start]\nm = 0.0\n[vary]\nc = [1.0, 2.0]\n"
                      + METRICS_TOML)
    assert cli.main(["sweep", str(spec), "--workers", "1", "--out", str(tmp_path / "out"), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert "start.m: m = 0 is outside [0.000001, None]" in err and str(spec) in err and len(err.splitlines()) == 1
    assert not (tmp_path / "out.csv").exists()
    spec = write_spec(tmp_path, "stop_time = 0.5\nstep = 0.01\nsampling = 'random'\nsamples = 4\nseed = 1\n[vary]\n"
                      "m = {distribution = 'uniform', low = -1.0, high = 2.0}\n" + METRICS_TOML)
    assert cli.main(["sweep", str(spec), "--workers", "1", "--out", str(tmp_path / "out"), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert "vary.m: m = -1 is outside [0.000001, None]" in err and len(err.splitlines()) == 1


@needs_msd
def test_a_lost_worker_is_retried_run_by_run(tmp_path):
    """A task that dies (e.g. its process crashed) is re-run one run per task,
    once; a run that kills its worker twice is recorded as an error."""
    from kaxan.runner.sweep.backends import InlineBackend
    from kaxan.runner.sweep.engine import run_sweep

    class Flaky(InlineBackend):
        @staticmethod
        def capacity():
            return 2

        def submit(self, fn, job, runs):       # runs: a RunBatch (ids, retried)
            ids = set(runs.ids.tolist())
            if 5 in ids or (2 in ids and not runs.retried):
                return _Raise()
            return super().submit(fn, job, runs)

    class _Raise:
        def result(self):
            raise RuntimeError("worker process died")

    res = run_sweep(load_spec(write_spec(tmp_path, GRID)), tmp_path / "flaky", Flaky(),
                    batch=3, progress=False)
    by = {r["run_id"]: r for r in res.rows}
    assert sorted(by) == list(range(8))
    assert by[5]["status"] == "error" and "worker process died" in by[5]["error"]
    assert all(by[i]["status"] == "ok" for i in by if i != 5)   # 2 and 3, 4 re-ran fine
    assert all("_retried" not in r for r in res.rows)


@needs_msd
def test_csv_and_parquet_hold_the_same_rows(tmp_path):
    from kaxan.runner.sweep.store import read_results

    res = _run(write_spec(tmp_path, GRID), tmp_path / "grid")
    pq_rows = read_results(tmp_path / "grid")
    with open(tmp_path / "grid.csv", newline="") as f:
        csv_rows = list(csv.DictReader(f))
    assert [r["run_id"] for r in pq_rows] == list(range(8))
    assert len(csv_rows) == 8
    for a, b in zip(sorted(csv_rows, key=lambda r: int(r["run_id"])), pq_rows):
        assert float(a["overshoot"]) == b["overshoot"]  # repr round-trip: exact
        assert int(a["Kp"]) == b["Kp"] and a["status"] == b["status"]
    assert _nan_safe(pq_rows) == _nan_safe(sorted(res.rows, key=lambda r: r["run_id"]))


@needs_msd
def test_a_parquet_file_bigger_than_a_bucket_is_the_journal_sorted(tmp_path, monkeypatch):
    """Beyond BUCKET rows the Parquet file is made in sorted buckets spilled to disk: the same
    table as the journal read by the store's own parser, sorted (NaN, inf, empty cells, texts
    with commas and quotes kept), and no spill file is left."""
    from kaxan.runner.sweep import store as store_module
    from kaxan.runner.sweep.store import ResultStore, read_results

    monkeypatch.setattr(store_module, "BUCKET", 4)
    types = {"run_id": int, "k": float, "flag": bool, "m": float, "status": str, "error": str,
             "wall_time": float, "worker": str}
    rows = [{"run_id": i, "k": i / 7, "flag": i % 2 == 0, "m": [math.nan, math.inf, -1e-300, 0.1][i % 4],
             "status": "ok" if i % 3 else "error", "error": "" if i % 3 else 'a, "b" | c', "wall_time": 0.5,
             "worker": "h:1"} for i in range(23)]
    order = [rows[i] for i in np.random.default_rng(0).permutation(23)]
    with ResultStore(tmp_path / "b", types, {"runs": 23}) as st:
        for k in range(0, 23, 5):
            st.append(order[k:k + 5])
    table = read_results(tmp_path / "b")
    assert [r["run_id"] for r in table] == list(range(23))
    assert _nan_safe(table) == _nan_safe(rows)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b.csv", "b.meta.json", "b.parquet"]


def _nan_safe(rows):
    """NaN != NaN: compare rows with NaN replaced by a marker."""
    return [{k: "NaN" if isinstance(v, float) and math.isnan(v) else v for k, v in r.items()}
            for r in rows]


def _comparable(rows):
    return _nan_safe({k: v for k, v in r.items() if k not in ("wall_time", "worker")}
                     for r in sorted(rows, key=lambda r: r["run_id"]))


@pytest.mark.slow
@needs_msd
def test_dask_gives_the_same_rows_as_the_local_pool(tmp_path):
    """--workers 2, --dask local and --dask tcp://... (a running scheduler) agree."""
    from distributed import LocalCluster

    spec = write_spec(tmp_path, GRID)
    local = _run(spec, tmp_path / "local", (2, None), batch=1)
    dask_local = _run(spec, tmp_path / "dask", (2, "local"), batch=3)
    assert local.counts == {"ok": 8}
    assert _comparable(local.rows) == _comparable(dask_local.rows)
    assert len({r["worker"] for r in dask_local.rows}) <= 2
    cluster = LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                           dashboard_address=None, silence_logs=40)
    try:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        remote = _run(spec, tmp_path / "remote", (1, cluster.scheduler_address))
    finally:
        cluster.close()
    assert _comparable(remote.rows) == _comparable(local.rows)


@needs_msd
def test_existing_results_need_resume_or_overwrite(tmp_path):
    from kaxan.runner.sweep.store import StoreError

    spec = write_spec(tmp_path, GRID)
    _run(spec, tmp_path / "r")
    with pytest.raises(StoreError, match="--resume"):
        _run(spec, tmp_path / "r")
    assert _run(spec, tmp_path / "r", resume=True).new_runs == 0
    # another spec may not be resumed into these files
    other = write_spec(tmp_path, GRID.replace("Kp = [200, 350]", "Kp = [200, 351]"), "other")
    with pytest.raises(StoreError, match="spec_digest differs"):
        _run(other, tmp_path / "r", resume=True)


@needs_msd
def test_resume_drops_a_cut_line_and_retries_failed(tmp_path):
    spec = write_spec(tmp_path, GRID)
    _run(spec, tmp_path / "r")
    path = tmp_path / "r.csv"
    lines = path.read_text().splitlines(keepends=True)
    # keep header + 3 rows, then half of the 4th row without its newline (a kill mid-write)
    path.write_text("".join(lines[:4]) + lines[4][: len(lines[4]) // 2])
    res = _run(spec, tmp_path / "r", resume=True)
    assert res.new_runs == 5
    assert sorted(r["run_id"] for r in res.rows) == list(range(8))
    # mark a row failed by hand: --retry-failed runs it again
    text = path.read_text().replace(",ok,", ",error,", 1)
    path.write_text(text)
    res = _run(spec, tmp_path / "r", resume=True, retry_failed=True)
    assert res.new_runs == 1 and res.counts == {"ok": 8}


@pytest.mark.slow
@needs_msd
def test_resume_after_killing_the_sweep_process(tmp_path):
    """Really kill a `kaxan sweep` subprocess mid-sweep, resume: every run once."""
    n = 40
    body = f"""stop_time = 2.0
step = 0.0001
[start]
controllerType = 3
[vary]
Kp = {{from = 100, to = {100 + 10 * (n - 1)}, step = 10}}
""" + METRICS_TOML
    spec = write_spec(tmp_path, body)
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "kaxan.runner.cli", "sweep", str(spec), "--out", str(out),
           "--workers", "1", "--batch", "1", "--no-progress", "--no-table"]
    proc = subprocess.Popen(cmd, cwd=REPO, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    csv_path = out.with_name(out.name + ".csv")
    deadline = time.monotonic() + 90
    rows_at_kill = 0
    try:
        while time.monotonic() < deadline:
            if csv_path.exists():
                rows_at_kill = csv_path.read_text().count("\n") - 1
                if rows_at_kill >= 4:
                    break
            assert proc.poll() is None, proc.stderr.read().decode()
            time.sleep(0.05)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the sweep and its worker process
        proc.wait(timeout=30)
    assert 4 <= rows_at_kill < n, "the sweep must be killed mid-way"
    before = {r["run_id"]: r for r in csv.DictReader(open(csv_path, newline=""))}

    res = _run(spec, out, (1, None), resume=True)
    ids = sorted(r["run_id"] for r in res.rows)
    assert ids == list(range(n))                       # nothing lost, nothing twice
    assert res.new_runs == n - len(before)
    with open(csv_path, newline="") as f:
        final = list(csv.DictReader(f))
    assert sorted(int(r["run_id"]) for r in final) == list(range(n))
    for r in final:                                    # rows written before the kill kept as is
        if r["run_id"] in before:
            assert r == before[r["run_id"]]


@pytest.mark.slow
@needs_msd
def test_a_dask_sweep_resumes_losslessly_after_its_client_is_killed(tmp_path):
    """SIGKILL the client of `kaxan sweep --dask local --workers 2` (only that process) mid-way:
    its LocalCluster's workers go away with it, and --resume gives every run once, with the
    rows of the sweep run without a break."""
    import psutil

    n = 400
    body = f"""stop_time = 1.0
step = 0.0002
sampling = "random"
samples = {n}
seed = 11
[start]
controllerType = 3
[vary]
Kp = {{distribution = "uniform", low = 100.0, high = 500.0}}
Kd = {{distribution = "uniform", low = 10.0, high = 50.0}}
""" + METRICS_TOML
    spec = write_spec(tmp_path, body)
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "kaxan.runner.cli", "sweep", str(spec), "--out", str(out),
           "--dask", "local", "--workers", "2", "--no-progress", "--no-table"]
    proc = subprocess.Popen(cmd, cwd=REPO, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    csv_path = out.with_name(out.name + ".csv")
    deadline = time.monotonic() + 180
    rows_at_kill, workers = 0, []
    try:
        while time.monotonic() < deadline:
            if csv_path.exists():
                rows_at_kill = csv_path.read_text().count("\n") - 1
                if rows_at_kill >= 20:
                    break
            assert proc.poll() is None, proc.stderr.read().decode()
            time.sleep(0.05)
        workers = psutil.Process(proc.pid).children(recursive=True)
        os.kill(proc.pid, signal.SIGKILL)                    # the client alone
        proc.wait(timeout=30)
        gone, alive = psutil.wait_procs(workers, timeout=30)
        assert not alive, f"workers outlived their client: {alive}"
    finally:
        for p in workers:                                    # ours, if they did not go
            if p.is_running():
                p.kill()
    assert 20 <= rows_at_kill < n, "the sweep must be killed mid-way"
    res = _run(spec, out, (2, "local"), resume=True)
    assert res.total == n and res.counts == {"ok": n} and res.new_runs < n
    assert [r["run_id"] for r in res.rows] == list(range(n))     # nothing lost, nothing twice
    whole = _run(spec, tmp_path / "whole", (2, None))
    assert _comparable(res.rows) == _comparable(whole.rows)


@pytest.mark.slow
@needs_msd
def test_a_sweep_of_100000_runs_needs_the_memory_of_one_of_10000(tmp_path):
    """`kaxan sweep --dask local --workers 2` of 10^5 runs completes with every row in the
    Parquet file, and its client's peak resident memory is that of a sweep of 10^4 runs (the
    runs are made and the rows stored one batch at a time; the Parquet file is made from the
    journal in buckets), within a few MB: the draws of the random sweep (16 bytes a run here)
    and the allocator's slack."""
    import pyarrow.parquet as pq

    from kaxan.runner.sweep.bench import TINY_SPEC, _peak_rss_tree

    spec = tmp_path / "tiny.toml"
    spec.write_text(TINY_SPEC.format(fmu=json.dumps(str(MSD)), samples=100_000))
    peaks = {}
    for n in (10_000, 100_000):
        peaks[n], worker, _ = _peak_rss_tree(["sweep", str(spec), "--samples", str(n), "--dask", "local",
                                              "--workers", "2", "--out", f"tiny-{n}", "--no-progress"],
                                             str(tmp_path))
        table = pq.read_table(tmp_path / f"tiny-{n}.parquet", columns=["run_id", "status"])
        assert table.column("run_id").to_pylist() == list(range(n))
        assert set(table.column("status").to_pylist()) == {"ok"}
        assert worker < 250, worker
    assert peaks[100_000] - peaks[10_000] < 15, peaks


# ------------------------------------------------------------------ reporting
@needs_msd
def test_cli_table_reference_and_plots(tmp_path, capsys):
    from kaxan.runner.cli import main

    ref = tmp_path / "ref.csv"
    ref.write_text("Kp,overshoot\n200,1.5\n350,\n")
    body = """name = "demo"
stop_time = 1.0
step = 0.001
[start]
controllerType = 3
[vary]
Kp = [200, 350]
[reference]
file = "ref.csv"
title = "Demo table"
""" + METRICS_TOML
    spec = write_spec(tmp_path, body)
    rc = main(["sweep", str(spec), "--out", str(tmp_path / "demo"), "--workers", "0",
               "--no-progress", "--plot"])
    out = capsys.readouterr().out
    assert rc == 0
    assert "Demo table" in out and "thesis" in out and "1.5" in out
    pngs = sorted((tmp_path / "demo-plots").glob("*.png"))
    assert [p.name for p in pngs] == ["demo_Kp.png"]
    assert pngs[0].stat().st_size > 5000 and pngs[0].read_bytes()[:4] == b"\x89PNG"
    assert main(["sweep", str(tmp_path / "missing.toml")]) == 2


# ------------------------------------------------------------------ shipped specs
SPECS = sorted((REPO / "sweeps").glob("*.toml"))


@pytest.mark.parametrize("path", SPECS, ids=[p.stem for p in SPECS])
def test_shipped_specs_parse_and_match_their_reference(path):
    from kaxan.runner.sweep.report import reference_rows
    from kaxan.runner.thesis.tables import DATA_DIR

    spec = load_spec(path)
    runs = expand(spec)
    assert runs and spec.fmu.parent == REPO / "fmus"
    if spec.reference:
        assert spec.reference["file"].parent == DATA_DIR       # shipped package data
        ref, keys = reference_rows(spec)
        # the reference is keyed on swept variables; a spec may sweep more (e.g. table 4.3
        # runs each thesis row with and without anti-windup)
        assert ref and keys and set(keys) <= set(spec.swept_names)
        labels = {k for k, v in ref[0].items() if isinstance(v, str)}   # e.g. "controller"
        assert set(ref[0]) <= set(spec.swept_names) | set(spec.metric_columns) | set(spec.start) | labels
        # every thesis row is one of our runs (same swept values), and vice versa
        for var in keys:
            assert sorted({float(r[var]) for r in ref}) == sorted({float(r[var]) for r in runs})


CHAPTER_4 = sorted((REPO / "sweeps").glob("table_4_*.toml"))
THESIS_TABLES = sorted((REPO / "sweeps").glob("table_*.toml"))


def test_chapter_4_specs_share_one_set_of_test_conditions():
    """Tables 4.1-4.4: the same start values (but for the controller gains and Z_d each
    table sets or sweeps), record, step and tolerance."""
    gains_and_zd = {"depth_Kp", "depth_Ki", "depth_Kd", "depth_ref"}
    specs = [load_spec(p) for p in CHAPTER_4]
    assert len(specs) == 5
    conditions = [{k: v for k, v in s.start.items() if k not in gains_and_zd} for s in specs]
    assert all(c == conditions[0] for c in conditions), conditions
    assert conditions[0] == {"depth_hold": True, "heading_hold": True, "heading_ref": 0.0,
                             "V1_cmd": 2.5, "V2_cmd": 2.5, "V3_cmd": 0.0, "V4_cmd": 0.0,
                             "current_speed": 0.0}
    for s in [load_spec(p) for p in THESIS_TABLES]:   # every thesis table, chapters 4 and 5
        assert s.settings == {"start_time": 0.0, "stop_time": 25.0, "step": 0.001,
                              "tolerance": 1e-6}, s.name


def test_product_code_does_not_read_tests_data():
    """Specs, sweep code and the thesis data name shipped files only (no tests/data, no
    private paths)."""
    mine = [*(REPO / "runner" / "sweep").glob("*.py"),
            REPO / "runner" / "thesis" / "tables.py", *(REPO / "sweeps").iterdir(),
            *(REPO / "runner" / "thesis" / "data").glob("thesis_*"),
            REPO / "runner" / "thesis" / "data" / "README_thesis_tables.md"]
    for path in mine:
        text = path.read_text(encoding="utf-8")
        for bad in ("tests/data", "SPEC.md", "/work/", "shared/"):
            assert bad not in text, f"{path.name} mentions {bad}"


# ------------------------------------------------------------------ thesis data
def test_read_table_comments_numbers_text_and_empty_cells(tmp_path):
    from kaxan.runner.thesis.tables import read_table

    p = tmp_path / "t.csv"
    p.write_text("# a comment\ntable,name,x,y\n\n3.10,old,1.5,\n  # indented comment\n3.2,new,-2e-3,7\n")
    rows = read_table(p)
    assert rows[0]["table"] == 3.1 and rows[0]["name"] == "old" and rows[0]["x"] == 1.5
    assert math.isnan(rows[0]["y"]) and rows[1]["x"] == -0.002 and rows[1]["y"] == 7.0
    assert read_table(p, text=("table",))[0]["table"] == "3.10"      # kept as written
    with pytest.raises(FileNotFoundError, match="no_such_table.csv"):
        read_table("no_such_table.csv")


def test_reference_names_resolve_to_package_data_or_the_spec_dir(tmp_path):
    from kaxan.runner.thesis.tables import DATA_DIR, read_table, resolve

    assert resolve("thesis_table_4_1.csv") == DATA_DIR / "thesis_table_4_1.csv"
    assert resolve("thesis_table_4_1.csv", tmp_path) == DATA_DIR / "thesis_table_4_1.csv"
    (tmp_path / "thesis_table_4_1.csv").write_text("depth_Kp,rise_time\n5,1\n")
    assert resolve("thesis_table_4_1.csv", tmp_path) == tmp_path / "thesis_table_4_1.csv"
    assert resolve("../x/y.csv", tmp_path / "s") == tmp_path / "x" / "y.csv"
    assert read_table("thesis_table_4_4.csv")[0]["controller"] == "old"
    spec = parse_spec(base(reference={"file": "thesis_table_4_2.csv"}), tmp_path / "s.toml")
    assert spec.reference["file"] == DATA_DIR / "thesis_table_4_2.csv"
    with pytest.raises(SpecError, match="reference.file: .*missing.csv not found"):
        parse_spec(base(reference={"file": "missing.csv"}), tmp_path / "s.toml")


def test_reference_rows_are_picked_by_the_fixed_start_values(tmp_path):
    from kaxan.runner.sweep.report import format_table, pair_with_reference

    (tmp_path / "ref.csv").write_text("controller,Kp,Kd,Zd,last_value\nold,100,10,1,1.1\n"
                                      "old,100,10,3,3.3\nnew,65,30,1,-1.1\nnew,65,30,3,-3.3\n")
    spec = parse_spec(base(start={"Kp": 65.0, "Kd": 30}, vary={"Zd": [1, 3]},
                           reference={"file": "ref.csv"}), tmp_path / "s.toml")
    rows = [dict(r, last_value=0.0, status="ok", error="") for r in expand(spec)]
    paired, cols = pair_with_reference(spec, rows)
    assert cols == ["last_value"] and [p["last_value@ref"] for p in paired] == [-1.1, -3.3]
    assert "-3.3" in format_table(spec, rows)


@needs_msd
def test_sweep_throughput_figures():
    from kaxan.runner.sweep.bench import sweep_throughput

    figs = sweep_throughput(MSD, runs=4, stop_time=0.2, step=0.001, configs=(("local", 1),))
    value, unit = figs["sweep_local_1w_runs_per_s"]
    assert unit == "runs/s" and value > 0
    assert figs["sweep_runs"] == (4, "runs")
    assert 0 < figs["sweep_local_1w_utilisation"][0] <= 1.05


def test_training_scenario_file_gives_start_values_and_events(tmp_path):
    scen = REPO / "scenarios" / "strong-current.toml"
    if not scen.is_file():
        pytest.skip("scenarios/strong-current.toml not present")
    spec = parse_spec(base(scenario_file=str(scen), start={"depth_ref": 12.0},
                           vary={"depth_Kp": [30, 65], "z_start": [5.0]}), tmp_path / "s.toml")
    assert spec.start["depth_ref"] == 12.0                    # [start] wins over the scenario
    assert spec.start["current_speed"] == pytest.approx(0.2)  # [current] speed = 0.2 m/s
    assert spec.start["current_beta"] == pytest.approx(math.pi)
    assert "z_start" not in spec.start                        # swept: not fixed any more
    times = [e.time for e in spec.events]
    assert times == [20.0, 40.0, 70.0]
    assert spec.events[1].set["current_speed"] == pytest.approx(0.9)
    assert spec.settings["stop_time"] == 1.0                  # the spec's own stop_time wins


KAXAN_EVENT_SPEC = """fmu = "{fmu}"
recording = "{recording}"
stop_time = 20.0
step = 0.01
[start]
depth_hold = true
heading_hold = true
depth_ref = 1.0
[vary]
depth_Kp = [40.0, 80.0]
[[event]]
time = 6.0
set = {{depth_ref = 3.0}}
[[metric]]
name = "last_value"
signal = "z"
[[metric]]
name = "iae"
signal = "z"
setpoint = 3.0
"""


def test_dense_recording_follows_events_like_stepping(tmp_path):
    """A dense run's batches end at its events (the inputs change between them): the set-point
    step at 6 s is followed and the metrics equal the stepped run's to the FMU's tolerance."""
    fmu = REPO / "fmus" / "KaxanROV.fmu"
    rows = {}
    for recording in ("steps", "dense"):
        spec = tmp_path / f"{recording}.toml"
        spec.write_text(KAXAN_EVENT_SPEC.format(fmu=fmu, recording=recording))
        res = _run(spec, tmp_path / recording)
        assert res.counts == {"ok": 2}
        rows[recording] = sorted(res.rows, key=lambda r: r["depth_Kp"])
    for stepped, dense in zip(rows["steps"], rows["dense"]):
        assert stepped["last_value"] == pytest.approx(3.0, abs=0.05)          # the event took effect
        assert dense["last_value"] == pytest.approx(stepped["last_value"], abs=1e-4)
        assert dense["iae"] == pytest.approx(stepped["iae"], abs=1e-4)
