"""Dense recording (issue 11): kaxan_fmi*RecordDense samples a batch from the Dormand-Prince
continuous extension instead of stopping the integrator at every sample.

References: the exact solution of the mass-spring-damper benchmark (matrix exponential,
kaxan.runner.thesis.msd), the FMU stepped at every sample at a tolerance 10^4 times tighter, and
the FMU's own settled outputs (an output that is a copy of a state must read the same bits
whether it is taken from the interpolated state or from a settle there).
"""
from __future__ import annotations

import ctypes

import numpy as np
import pytest

from kaxan.runner.bench.fmu import _evaluation_counts, _test_mode
from kaxan.runner.build import command as build
from kaxan.runner.fmi.session import FMUSession
from kaxan.runner.thesis import msd

REPO = build.REPO
KAXAN = {"2.0": REPO / "fmus" / "KaxanROV.fmu", "3.0": REPO / "fmus" / "KaxanROV-fmi3.fmu"}
STATES = ("vehicle.kinematics.eta[3]", "vehicle.kinematics.eta[6]")      # z and psi, the states
N = 2500                                                                  # 25 s of test mode


def _record(path, names, dense, n=N, tolerance=None, start=None, batch=256):
    """(n, len(names)) samples at 10 ms, the FMU's time after them, evaluations per sample."""
    with FMUSession(path, step_size=0.01, start_values=_test_mode() if start is None else start,
                    tolerance=tolerance, required=None) as s:
        record = s.recorder(names, dense=dense)
        Y = np.empty((n, len(names)))
        before = _evaluation_counts(s)
        for i in range(0, n, batch):
            record(Y[i:i + batch])
        after = _evaluation_counts(s)
        per_sample = None if before is None else (sum(after) - sum(before)) / n
        return Y, s.time, per_sample


@pytest.mark.parametrize("fmi", ["2.0", "3.0"])
def test_dense_samples_are_as_accurate_as_stepping_at_each(fmi):
    """Against the FMU stepped at every sample at tolerance 1e-10, the dense samples of z and psi
    (1e-6) are within the same order as the samples stepped at 1e-6, in far fewer evaluations."""
    tight, _, _ = _record(KAXAN[fmi], ("z", "psi"), dense=False, tolerance=1e-10)
    stepped, t_stepped, evals_stepped = _record(KAXAN[fmi], ("z", "psi"), dense=False)
    dense, t_dense, evals_dense = _record(KAXAN[fmi], ("z", "psi"), dense=True)
    err_stepped = np.abs(stepped - tight).max(axis=0)
    err_dense = np.abs(dense - tight).max(axis=0)
    print(f"FMI {fmi}: max |dz|, |dpsi| stepped {err_stepped}, dense {err_dense}")
    assert err_dense[0] < 1e-4 and err_dense[1] < 1e-6
    assert np.all(err_dense <= 5 * err_stepped + 1e-9)
    assert t_dense == t_stepped == pytest.approx(25.0)
    if fmi == "2.0":                     # kaxan_evaluation_counts is an FMI 2.0 extension
        assert evals_dense < 0.5 * evals_stepped


def test_the_mass_spring_damper_follows_its_exact_solution():
    """Closed-loop PID benchmark (thesis §3.4): dense x and v within the FMU's own 1e-5 target of
    the matrix-exponential solution at every 10 ms sample."""
    start = {"controllerType": msd.CONTROLLER_TYPE["PID"]}
    n = 300
    dense, _, _ = _record(msd.FMU, ("x", "v"), dense=True, n=n, start=start, batch=100)
    exact = msd.exact_response("PID", 0.01 * np.arange(1, n + 1))
    error = np.abs(dense - np.column_stack([exact["x"], exact["v"]])).max(axis=0)
    print(f"max |x - exact| {error[0]:.2e} m, |v - exact| {error[1]:.2e} m/s")
    assert error[0] < msd.TOLERANCE["PID"] and error[1] < 10 * msd.TOLERANCE["PID"]


def test_states_read_directly_give_the_settled_bits():
    """Recording the states themselves reads the interpolated state; the outputs that copy them
    (z = eta[3], psi = eta[6]) must give exactly the same bits. (FMI 2.0: the FMI 3.0 FMU has
    eta as one array variable.)"""
    direct, _, _ = _record(KAXAN["2.0"], STATES, dense=True, n=1000)
    copies, _, _ = _record(KAXAN["2.0"], ("z", "psi"), dense=True, n=1000)
    assert direct.tobytes() == copies.tobytes()


@pytest.mark.parametrize("fmi", ["2.0", "3.0"])
def test_outputs_that_copy_states_need_no_settle_and_give_its_bits(fmi):
    """x .. r copy eta and nu (Export.KaxanROV: {x, ..., psi} = vehicle.eta, and nu): kaxan build
    finds them in the flat model (patches.state_aliases) and the dense recorder reads them from
    the interpolated state. Adding an output that is no copy (F4) makes every row settle the
    model at the sample: the copies must read the same bits, at one evaluation more per sample."""
    names = ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r")
    direct, _, evals_direct = _record(KAXAN[fmi], names, dense=True, n=1000)
    settled, _, evals_settled = _record(KAXAN[fmi], names + ("F4",), dense=True, n=1000)
    assert direct.tobytes() == np.ascontiguousarray(settled[:, :len(names)]).tobytes()
    if fmi == "2.0":
        assert evals_direct < evals_settled - 0.9


def _flat(equations, dims=None):
    """A flat model (rumoca --emit flat-json) of residual equations lhs - rhs."""
    def var(name, *subs):
        return {"VarRef": {"name": {"name": name}, "subscripts": [{"Index": {"value": i}} for i in subs]}}
    eqs = [{"residual": {"Binary": {"op": "Sub", "lhs": lhs(var), "rhs": rhs(var)}}} for lhs, rhs in equations]
    return {"variables": {n: {"dims": d} for n, d in (dims or {}).items()}, "equations": eqs}


def test_only_plain_copies_are_aliases():
    from kaxan.runner.build.patches import _copy_pairs

    flat = _flat([
        (lambda v: v("a"), lambda v: v("b")),                                   # a = b
        (lambda v: v("c"), lambda v: v("eta", 3)),                              # c = eta[3]
        (lambda v: v("w"), lambda v: v("eta")),                                 # w = eta, both [2]
        (lambda v: {"Array": {"elements": [v("p"), v("q")]}}, lambda v: v("nu")),   # {p, q} = nu
        (lambda v: v("n"), lambda v: {"Unary": {"op": "Minus", "rhs": v("b")}}),    # n = -b: no
        (lambda v: v("s"), lambda v: {"Binary": {"op": "Add", "lhs": v("a"), "rhs": v("b")}}),   # no
        (lambda v: {"Array": {"elements": [v("p")]}}, lambda v: v("nu")),       # sizes differ: no
    ], dims={"w": [2], "eta": [2], "nu": [2]})
    assert sorted(_copy_pairs(flat)) == sorted([
        ("a", "b"), ("c", "eta[3]"), ("w[1]", "eta[1]"), ("w[2]", "eta[2]"), ("p", "nu[1]"), ("q", "nu[2]")])


def test_a_dense_batch_leaves_the_instance_where_stepping_continues():
    """After dense batches, single steps, readers and FMU states work on: the end of a dense
    batch is the integrator's state at that time (compared with stepping all the way)."""
    with FMUSession(KAXAN["2.0"], step_size=0.01, start_values=_test_mode()) as s:
        record = s.recorder(("z",), dense=True)
        record(np.empty((300, 1)))                      # 3 s dense (one chunk of 64 and more)
        state = s.save_state()
        for _ in range(200):
            s.step()
        z_after = s.get("z")
        s.restore_state(state)
        for _ in range(200):
            s.step()
        assert s.get("z") == z_after                    # a state taken after a dense batch
        s.free_state(state)
    with FMUSession(KAXAN["2.0"], step_size=0.01, start_values=_test_mode()) as s:
        for _ in range(500):
            s.step()
        assert s.get("z") == pytest.approx(z_after, abs=1e-4)


def test_recorder_without_the_dense_function_steps_at_each_sample(tmp_path):
    """An FMU without kaxan_fmi2RecordDense (any other tool's) records as before: dense=True
    falls back to the stepped recorder, bit for bit."""
    stepped, _, _ = _record(KAXAN["2.0"], ("z",), dense=False, n=512)
    with FMUSession(KAXAN["2.0"], step_size=0.01, start_values=_test_mode()) as s:
        s._cfuncs["kaxan_fmi2RecordDense"] = None       # as if the binary did not export it
        record = s.recorder(("z",), dense=True)
        Y = np.empty((512, 1))
        record(Y[:256]); record(Y[256:])
    assert Y.tobytes() == stepped.tobytes()


def test_the_binary_exports_the_dense_recorder():
    with FMUSession(KAXAN["2.0"], step_size=0.01) as s:
        assert isinstance(getattr(s._fmu.dll, "kaxan_fmi2RecordDense"), ctypes._CFuncPtr)
