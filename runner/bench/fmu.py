"""``kaxan bench`` measurements of the FMU's speed beside its Python peers (issue 11).

``fmu_speed`` -- in one run, on the thesis test mode (10 ms steps):

* the runner's step from Python: set the 11 inputs the runner sets (kaxan.runner.live.app
  INPUT_NAMES), fmi2DoStep, get the 32 outputs it reads (kaxan.runner.fmi.session.OUTPUTS),
  through FMUSession's fast path;
* the sweep's recorder path: FMUSession.recorder, one call per batch (kaxan_fmi2Record), and
  its dense form (kaxan_fmi2RecordDense: the samples from the integrator's continuous
  extension, the integrator not stopped at each), recording states only (z, psi) and with an
  output that is not a state (F4, one settle per sample); the z of both recorders against the
  FMU stepped at every sample at tolerance 1e-10;
* fmi2DoStep alone and set + step + get in the plain C harness (csrc/host/fmu_bench.c), no
  interpreter around the calls (minimum and median over rounds);
* the peers: the reference model as numpy RK4 (kaxan.runner.thesis.reference_model), as a
  numba-compiled RK4 (kaxan.runner.bench.peers; skipped with a line without numba), scipy's
  solve_ivp; and the ratios FMU / peer, per core (everything here runs on one thread). The
  runner step, the recorder and numba run in three alternating rounds; each figure is the
  best round (the machines are shared and noisy; the C harness reports min and median);
* with ``--baseline-fmu OLD.fmu``: the same runner step and C harness on that FMU, and the
  ratios new / old (e.g. the FMU before a change, ``git show REV:fmus/KaxanROV.fmu``).

``trajectory`` -- builds, with rumoca, two references of the same Modelica sources in a temporary
folder: rumoca's code without the post-processing patches (``kaxan build --no-patches``) and,
also unpatched, the rigid body in its implicit form (``M*der(nu) + C_RB(nu)*nu = loads``, the
equation before Mechanics.RigidBody was solved for der(nu)); and reports max |dz| and |dpsi| of
the shipped FMU against each over 25 s of the test mode (and against ``--baseline-fmu``).
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..common.osutil import temporary_folder


ROUNDS = 3


def _test_mode():
    from ..formats.scenario import default_scenario

    return default_scenario("test").all_inputs()


def _runner_rate(path: Path, n: int, h: float) -> tuple[float, float, float]:
    """(steps/s of set 11 + doStep + get 32 from Python, z and psi at the end): the runner's step."""
    from ..fmi.session import OUTPUTS, FMUSession
    from ..live.app import INPUT_NAMES

    inputs = _test_mode()
    values = [inputs[name] for name in INPUT_NAMES]
    with FMUSession(path, step_size=h) as fmu:
        set_inputs, read = fmu.setter(INPUT_NAMES), fmu.reader(OUTPUTS)
        t0 = time.perf_counter()
        for _ in range(n):
            set_inputs(values)
            fmu.step()
            out = read()
        wall = time.perf_counter() - t0
    return n / wall, out[OUTPUTS.index("z")], out[OUTPUTS.index("psi")]


def _evaluation_counts(fmu) -> tuple[int, int] | None:
    """(settles, derivative evaluations) since instantiation, from the kaxan_evaluation_counts
    extension of a kaxan-built FMI 2.0 FMU (runner/build/csrc/common/cache.c); None without it."""
    import ctypes

    func = getattr(getattr(fmu._fmu, "dll", None), "kaxan_evaluation_counts", None)
    if func is None or fmu.fmi != 2:
        return None
    func.argtypes = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_ulonglong * 2)]
    func.restype = None
    counts = (ctypes.c_ulonglong * 2)()
    func(fmu._fmu.component, ctypes.byref(counts))
    return int(counts[0]), int(counts[1])


def _recorder_rate(path: Path, n: int, h: float, dense: bool = False, names=("z", "psi"),
                   tolerance: float | None = None) -> tuple[float, np.ndarray, float | None]:
    """(steps/s of FMUSession.recorder over n steps in batches of 256, (n, len(names)) of the
    names (z and psi), evaluations of the model per step: derivatives plus settles, or None if
    not counted); ``dense``: the recorder that samples the continuous extension."""
    from ..fmi.session import FMUSession

    with FMUSession(path, step_size=h, start_values=_test_mode(), tolerance=tolerance) as fmu:
        record = fmu.recorder(names, dense=dense)
        Y = np.empty((n, len(names)))
        before = _evaluation_counts(fmu)
        t0 = time.perf_counter()
        for i in range(0, n, 256):
            record(Y[i:i + 256])
        wall = time.perf_counter() - t0
        after = _evaluation_counts(fmu)
    per_step = None if before is None else (sum(after) - sum(before)) / n
    return n / wall, Y, per_step


def _c_harness(path: Path, steps: int, rounds: int, h: float):
    from ..crosscheck.chost import time_steps
    from ..fmi.session import OUTPUTS
    from ..live.app import INPUT_NAMES

    inputs = _test_mode()
    return time_steps(path, steps=steps, rounds=rounds, step_size=h, start_values=inputs,
                      inputs={name: inputs[name] for name in INPUT_NAMES}, outputs=list(OUTPUTS))


def measure_fmu_speed(ctx) -> dict:
    """See the module docstring: FMU step costs and FMU / peer ratios in one run."""
    from ..thesis.reference_model import KaxanReference
    from . import fmu_path, peers

    path = fmu_path(ctx)
    h = ctx.step
    n = max(1, int(round(ctx.seconds / h)))
    inputs = _test_mode()
    fig: dict = {}
    model = KaxanReference.from_fmu(str(path))
    peer = peers.NumbaRK4(model, inputs) if peers.numba_available() else None
    # the machine is shared: ROUNDS alternating rounds of the FMU paths and the numba peer, the
    # best of each (the least disturbed), so that a busy second does not decide a ratio
    runner = recorder = dense = dense_algebraic = numba_rate = 0.0
    for _ in range(ROUNDS):
        rate, z_end, _ = _runner_rate(path, n, h)
        runner = max(runner, rate)
        rate, Y_fmu, evaluations = _recorder_rate(path, n, h)
        recorder = max(recorder, rate)
        rate, Y_dense, dense_evaluations = _recorder_rate(path, n, h, dense=True)
        dense = max(dense, rate)
        # an output that is not a state settles the model at every sample
        rate, _, algebraic_evaluations = _recorder_rate(path, n, h, dense=True, names=("z", "psi", "F4"))
        dense_algebraic = max(dense_algebraic, rate)
        if peer is not None:
            t0 = time.perf_counter()
            Y_nb = peer.run(n, h)
            numba_rate = max(numba_rate, n / (time.perf_counter() - t0))
    c = _c_harness(path, max(50, n // 4), 8, h)
    fig["fmu_runner_steps_per_s"] = (runner, "steps/s")
    fig["fmu_recorder_steps_per_s"] = (recorder, "steps/s")
    fig["fmu_dense_recorder_steps_per_s"] = (dense, "steps/s (z, psi)")
    fig["fmu_dense_recorder_algebraic_steps_per_s"] = (dense_algebraic, "steps/s (z, psi, F4)")
    # accuracy: both recorders against the FMU stepped at every sample at tolerance 1e-10
    _, Y_tight, _ = _recorder_rate(path, n, h, tolerance=1e-10)
    fig["fmu_recorder_vs_tight_max_dz"] = (float(np.abs(Y_fmu[:, 0] - Y_tight[:, 0]).max()), "m (tolerance 1e-6 vs 1e-10)")
    fig["fmu_dense_vs_tight_max_dz"] = (float(np.abs(Y_dense[:, 0] - Y_tight[:, 0]).max()), "m (tolerance 1e-6 vs 1e-10)")
    fig["fmu_dense_vs_recorder_max_dz"] = (float(np.abs(Y_dense[:, 0] - Y_fmu[:, 0]).max()), "m")
    fig["c_do_step_us"] = (c.do_step_ns[0] / 1e3, "us (min of 8 rounds)")
    fig["c_do_step_median_us"] = (c.do_step_ns[1] / 1e3, "us")
    fig["c_set_step_get_us"] = (c.io_ns[0] / 1e3, "us (min of 8 rounds)")
    fig["c_set_step_get_median_us"] = (c.io_ns[1] / 1e3, "us")
    n_np = max(1, n // 10)                 # the numpy reference is slow: a tenth of the steps
    t0 = time.perf_counter()
    Y_np = peers.reference_rk4(model, inputs, n_np, h)
    numpy_rate = n_np / (time.perf_counter() - t0)
    fig["numpy_rk4_steps_per_s"] = (numpy_rate, "steps/s")
    fig["fmu_runner_over_numpy"] = (runner / numpy_rate, "x")
    t0 = time.perf_counter()
    peers.solve_ivp_peer(model, inputs, n, h)
    ivp_rate = n / (time.perf_counter() - t0)
    fig["solve_ivp_steps_per_s"] = (ivp_rate, "steps/s")
    fig["fmu_runner_over_solve_ivp"] = (runner / ivp_rate, "x")
    if peer is not None:
        fig["numba_rk4_steps_per_s"] = (numba_rate, "steps/s")
        fig["fmu_runner_over_numba"] = (runner / numba_rate, "x")
        fig["fmu_recorder_over_numba"] = (recorder / numba_rate, "x (per core)")
        fig["fmu_dense_recorder_over_numba"] = (dense / numba_rate, "x (per core)")
        fig["fmu_dense_recorder_algebraic_over_numba"] = (dense_algebraic / numba_rate, "x (per core)")
        if dense_evaluations:
            fig["fmu_dense_evaluations_per_step"] = (dense_evaluations, "(z, psi)")
            fig["fmu_dense_algebraic_evaluations_per_step"] = (algebraic_evaluations, "(z, psi, F4)")
        if evaluations:
            # the FMU's Dormand-Prince step evaluates the model ~7 times (6 stages + the end
            # values), RK4 4 times: the same ratio per evaluation of the equations
            fig["fmu_evaluations_per_step"] = (evaluations, "(derivatives + settles; RK4: 4)")
            fig["fmu_recorder_over_numba_per_evaluation"] = (recorder / numba_rate * evaluations / 4.0, "x")
        fig["numba_vs_numpy_max_dz"] = (float(np.abs(Y_nb[:n_np, 0] - Y_np[:, 0]).max()), "m (same RK4)")
        fig["fmu_vs_numba_max_dz"] = (float(np.abs(Y_nb[:, 0] - Y_fmu[:, 0]).max()), "m (DOPRI5 1e-6 vs RK4)")
    else:
        print("  numba is not installed (pip install 'kaxan-rov-simulator[bench]'): "
              "numba RK4 peer skipped", flush=True)
    fig["z_end_fmu"] = (z_end, "m")
    baseline = getattr(ctx, "baseline_fmu", None)
    if baseline:
        from ..common.paths import existing_fmu

        old = existing_fmu(baseline)
        n_old = max(50, n // 10)
        old_runner, _, _ = _runner_rate(old, n_old, h)
        old_c = _c_harness(old, max(20, n_old // 4), 4, h)
        fig["baseline_runner_steps_per_s"] = (old_runner, "steps/s")
        fig["baseline_c_do_step_us"] = (old_c.do_step_ns[0] / 1e3, "us")
        fig["baseline_c_set_step_get_us"] = (old_c.io_ns[0] / 1e3, "us")
        fig["runner_over_baseline"] = (runner / old_runner, "x")
        fig["c_do_step_over_baseline"] = (old_c.do_step_ns[0] / c.do_step_ns[0], "x faster")
    return fig


# ---- trajectory against reference builds of the same sources ------------------------------
IMPLICIT_FROM = "  nuDot = Minv*(tau + tauAddedMassCoriolis + tauDamping + tauRestoring + tauExternal - tauCoriolis);"
IMPLICIT_TO = "  M*nuDot + tauCoriolis = tau + tauAddedMassCoriolis + tauDamping + tauRestoring + tauExternal;"


def implicit_rigid_body(package_dir: Path) -> None:
    """Rewrite Mechanics/RigidBody.mo of a copy of the library back to the implicit eq. 2.18."""
    path = package_dir / "Mechanics" / "RigidBody.mo"
    text = path.read_text()
    if text.count(IMPLICIT_FROM) != 1:
        raise RuntimeError(f"{path}: the explicit equation {IMPLICIT_FROM.strip()!r} is not there "
                           "once: update kaxan.runner.bench.fmu.IMPLICIT_FROM")
    path.write_text(text.replace(IMPLICIT_FROM, IMPLICIT_TO))


def z_psi(path: Path, n: int, h: float = 0.01) -> np.ndarray:
    """(n, 2) z and psi of the test mode after each step, stepped and read one step at a time."""
    from ..fmi.session import FMUSession

    with FMUSession(path, step_size=h, required=None, start_values=_test_mode()) as fmu:
        read = fmu.reader(("z", "psi"), numpy=True)
        Y = np.empty((n, 2))
        for k in range(n):
            fmu.step()
            Y[k] = read()
    return Y


def measure_trajectory(ctx) -> dict:
    """max |dz|, |dpsi| of the shipped FMU against the unpatched and the implicit-form builds."""

    from ..build import command as build
    from ..common.paths import CHECKOUT
    from . import fmu_path

    path = fmu_path(ctx)
    if CHECKOUT is None:       # an installed package: no Modelica sources to build the references
        print("  the reference builds need the Modelica sources of a checkout (an installed "
              "package has none): trajectory skipped", flush=True)
        return {}
    rumoca = build.find_rumoca()
    n = int(round(25.0 / ctx.step))
    fig = {}
    shipped = z_psi(path, n, ctx.step)
    with temporary_folder("kaxan-bench-ref-") as tmp:
        unpatched = build.build_reference("KaxanROV", Path(tmp) / "unpatched", rumoca)
        implicit = build.build_reference("KaxanROV", Path(tmp) / "implicit", rumoca,
                                         rewrite=implicit_rigid_body)
        others = [("unpatched", unpatched), ("implicit", implicit)]
        if getattr(ctx, "baseline_fmu", None):
            from ..common.paths import existing_fmu

            others.append(("baseline", existing_fmu(ctx.baseline_fmu)))
        for label, fmu in others:
            d = np.abs(shipped - z_psi(fmu, n, ctx.step)).max(axis=0)
            fig[f"vs_{label}_max_dz"] = (float(d[0]), "m over 25 s")
            fig[f"vs_{label}_max_dpsi"] = (float(d[1]), "rad over 25 s")
    return fig
