"""The umbilical's co-simulation steps: Runge-Kutta-Chebyshev (kaxan build's patch
"chebyshev-steps", fmus/manifest.toml integrator = "rkc"; runner/build/csrc/common/rkc.c).

The reference is the same FMU with rumoca's Dormand-Prince 5(4) (the kaxan_integrator switch)
at tolerance 1e-10, every other FMU at 1e-10 too: the model's equations integrated as exactly as
doubles allow, by an integrator that is not the one under test. The coupling error that the
tolerance is measured against is that exact system at the 10 ms step against it at 1.25 ms.
"""
from __future__ import annotations

import ctypes

import numpy as np
import pytest

from conftest import REPO
from kaxan.runner.bench import system as system_bench
from kaxan.runner.fmi.session import FMUSession
from kaxan.runner.fmi.system import CoSimulation, load_system

TETHER = REPO / "fmus" / "Tether.fmu"
SYSTEM = REPO / "systems" / "kaxan-tether.xml"
pytestmark = pytest.mark.skipif(not TETHER.is_file(), reason="fmus/Tether.fmu not built")


def _evaluations(session) -> int:
    from kaxan.runner.bench.fmu import _evaluation_counts

    return _evaluation_counts(session)[1]


def _tether_run(tolerance: float | None, seconds: float, dormand_prince: bool = False):
    """The manoeuvre with the tether at ``tolerance`` (None: its DefaultExperiment's), and
    with Dormand-Prince if asked; the vehicle at 1e-10. Returns (rows of TRAJECTORY, the
    tether's model evaluations per step)."""
    n = int(round(seconds / 0.01))
    with CoSimulation(load_system(SYSTEM), coupling="gauss-seidel", start_values=system_bench.MANOEUVRE,
                      tolerance=1e-10) as sim:
        tether = sim.sessions["tether"]
        if tolerance is None:
            tolerance = float(tether.model_description.defaultExperiment.tolerance)
        tether.reset(tether.start_values, tolerance=tolerance)
        sim._exchange_all()
        if dormand_prince:
            assert system_bench.dormand_prince(tether)
        read = sim.reader(system_bench.TRAJECTORY)
        before = _evaluations(tether)
        rows = []
        for _ in range(n):
            sim.step()
            rows.append(read())
        return np.array(rows), (_evaluations(tether) - before) / n


@pytest.fixture(scope="module")
def exact_10s():
    return _tether_run(1e-10, 10.0, dormand_prince=True)[0]


def test_the_tether_steps_with_chebyshev_stages_at_a_third_of_the_evaluations(exact_10s):
    """At its default tolerance (1e-3) the umbilical's 10 ms steps of the snap-taut manoeuvre
    take at most a third of the model evaluations Dormand-Prince takes at that tolerance (its
    stability holds it to about 100 a step once the cable is taut), and the trajectory is as
    close to the converged one (exact, 1.25 ms) as the exact FMUs' at the same 10 ms step, within
    the tenth kaxan bench system_trajectory states (ERROR_TOLERANCE); the integrator's own part
    in the vehicle's position is a twentieth of what the coupling leaves."""
    rkc, rkc_evaluations = _tether_run(None, 10.0)
    _, dopri_evaluations = _tether_run(1e-3, 10.0, dormand_prince=True)
    assert dopri_evaluations > 60
    assert rkc_evaluations < dopri_evaluations / 3, (rkc_evaluations, dopri_evaluations)
    fine = system_bench.trajectory(0.00125, 10.0, exact=True, every=0.01)

    def errors(a, b):
        return np.linalg.norm(a[:, :3] - b[:, :3], axis=1).max(), np.abs(a[:, 3:] - b[:, 3:]).max()

    coupling_position, coupling_tension = errors(exact_10s, fine)
    position, tension = errors(rkc, fine)
    integration_position, _ = errors(rkc, exact_10s)
    assert coupling_position > 1e-4 and coupling_tension > 0.1      # the coupling: a tenth of a mm, of a N
    assert position <= system_bench.ERROR_TOLERANCE * coupling_position, (position, coupling_position)
    assert tension <= system_bench.ERROR_TOLERANCE * coupling_tension, (tension, coupling_tension)
    assert integration_position < 0.05 * coupling_position, (integration_position, coupling_position)


def test_the_chebyshev_steps_converge_to_the_exact_trajectory(exact_10s):
    """Second order, error controlled: tightening the tolerance brings the umbilical's
    trajectory to the Dormand-Prince one (an independent integrator) without bound."""
    errors = []
    for tolerance in (1e-3, 1e-5, 1e-7):
        got, _ = _tether_run(tolerance, 10.0)
        errors.append(max(np.linalg.norm(got[:, :3] - exact_10s[:, :3], axis=1).max() / 1e-3,   # mm
                          np.abs(got[:, 3:] - exact_10s[:, 3:]).max()))                          # N
    assert errors[0] > errors[1] > errors[2], errors
    # at 1e-7 the segments' stretch is right to about 1e-7 m, which a taut 1.5 m segment
    # (EA / L0 = 6.7e4 N/m) makes 7e-3 N of tension
    assert errors[2] < 0.05 * errors[0] and errors[2] < 1e-2, errors


def test_a_reset_instance_steps_as_a_new_one_bit_for_bit():
    """What RKC keeps between steps (the spectral radius, its eigenvector, the first substep's
    size) is forgotten by fmi2Reset: a run after another on a reset instance, as in a sweep's
    worker, has the bits of the same run on a new instance."""
    start = {"rov_x": 3.0, "rov_vx": 0.8, "paid_out": 15.0, "top_x": -10.0, "top_x0": -10.0}

    def run(session, values):
        session.reset(values)
        read = session.reader(["force_x", "force_z", "tension_rov", "node_z[5]"])
        out = []
        for _ in range(400):
            session.step()
            out.append(read())
        return np.array(out)

    with FMUSession(TETHER, step_size=0.01, required=None) as used, \
            FMUSession(TETHER, step_size=0.01, required=None) as new:
        run(used, {**start, "EA": 2e5})
        again = run(used, start)
        fresh = run(new, start)
    assert np.array_equal(again, fresh)


@pytest.mark.parametrize("EA", [1e7, 1e9])
def test_an_oscillatory_stiffness_is_left_to_dormand_prince(EA):
    """A cable of EA = 1e9 (the model description's max) held taut: its stiffness is
    oscillation far off the real axis (40,000 rad/s), where Chebyshev stages are no help. The
    RKC step gives up, starts again from where it began and Dormand-Prince takes it (and the
    next 100): the run completes, with Dormand-Prince's very bits while RKC keeps failing, and
    at EA = 1e7 costs no more than a fifth over Dormand-Prince's evaluations."""
    start = {"top_x0": 0.0, "top_x": 0.0, "rov_x0": 20.0, "rov_x": 20.0, "rov_z0": 10.0, "rov_z": 10.0,
             "paid_out": 22.0, "EA": EA}
    runs = {}
    for switch in (False, True):
        with FMUSession(TETHER, step_size=0.01, required=None, start_values=start) as fmu:
            if switch:
                assert system_bench.dormand_prince(fmu)
            read = fmu.reader(["tension_rov", "tension_top", "node_z[5]"])
            rows = []
            for _ in range(100):
                fmu.step()
                rows.append(read())
            runs[switch] = (np.array(rows), _evaluations(fmu))
    (rkc, rkc_evaluations), (dopri, dopri_evaluations) = runs[False], runs[True]
    assert np.isfinite(rkc).all() and rkc[-1, 0] > 1e4          # taut: tens of kN and more
    if EA == 1e9:
        assert np.array_equal(rkc, dopri)
    assert np.abs(rkc - dopri).max() <= 1e-5 * np.abs(dopri).max()
    assert rkc_evaluations <= 1.2 * dopri_evaluations


def test_the_dense_recorder_samples_the_chebyshev_steps_within_their_tolerance():
    """kaxan_fmi2RecordDense on the RKC-stepped tether, its vehicle end pulled away at 0.6 m/s
    (the cable jerked taut by an end that does not give): the samples inside a substep come from
    the cubic Hermite interpolant of its ends, with fewer model evaluations than stepping at
    every sample, and are as far from the exact solution (Dormand-Prince at 1e-10) as the
    stepped samples, within a small factor: the nodes to a millimetre, the tension (a stiff
    quantity: EA times the strain) to a few percent of its peak."""
    start = {"rov_x": 2.0, "rov_vx": 0.6, "paid_out": 15.0, "top_x": -10.0, "top_x0": -10.0}
    names = ("tension_rov", "node_x[5]", "node_z[5]")
    rows = {}
    for label, dense, exact in (("stepped", False, False), ("dense", True, False), ("exact", False, True)):
        with FMUSession(TETHER, step_size=0.01, required=None, start_values=start,
                        tolerance=1e-10 if exact else None) as fmu:
            if exact:
                assert system_bench.dormand_prince(fmu)
            out = np.empty((1000, len(names)))
            before = _evaluations(fmu)
            fmu.recorder(names, dense=dense)(out, 0.01)
            rows[label] = (out, _evaluations(fmu) - before)
    (stepped, stepped_evaluations), (dense, dense_evaluations) = rows["stepped"], rows["dense"]
    exact = rows["exact"][0]
    assert dense_evaluations < stepped_evaluations
    assert np.ptp(exact[:, 0]) > 100.0                                     # it did pull (N)
    for got in (stepped, dense):
        assert np.abs(got[:, 1:] - exact[:, 1:]).max() < 1e-3              # node positions [m]
    stepped_error = np.abs(stepped[:, 0] - exact[:, 0]).max()
    dense_error = np.abs(dense[:, 0] - exact[:, 0]).max()
    assert stepped_error < 0.05 * np.ptp(exact[:, 0]) and dense_error < 3.0 * stepped_error


def test_the_integrator_switch_is_refused_without_an_instance():
    lib = ctypes.CDLL(str(_binary()))
    lib.kaxan_integrator.argtypes, lib.kaxan_integrator.restype = [ctypes.c_void_p, ctypes.c_int], ctypes.c_int
    assert lib.kaxan_integrator(None, 1) == -1


def _binary():
    import tempfile
    import zipfile
    from pathlib import Path

    folder = Path(tempfile.mkdtemp(prefix="kaxan-test-tether-"))
    with zipfile.ZipFile(TETHER) as zf:
        zf.extract("binaries/linux64/Tether.so", folder)
    return folder / "binaries" / "linux64" / "Tether.so"


@pytest.mark.slow
def test_dormand_prince_mode_is_rumocas_integrator_bit_for_bit(rumoca, tmp_path):
    """The switch gives rumoca's own integrator: the shipped FMU in Dormand-Prince mode steps
    as a build of the same sources without the chebyshev-steps patch, bit for bit."""
    from kaxan.runner.build import command as build

    reference = build.build_reference("Tether", tmp_path, rumoca, skip_patches=("chebyshev-steps",))
    start = {"rov_x": 3.0, "rov_vx": 0.8, "paid_out": 15.0, "top_x": -10.0, "top_x0": -10.0}
    runs = []
    for path, switch in ((TETHER, True), (reference, False)):
        with FMUSession(path, step_size=0.01, required=None, start_values=start) as fmu:
            if switch:
                assert system_bench.dormand_prince(fmu)
            read = fmu.reader(["force_x", "force_z", "tension_rov", "node_x[3]"])
            out = []
            for _ in range(300):
                fmu.step()
                out.append(read())
            runs.append(np.array(out))
    assert np.array_equal(runs[0], runs[1])
