"""The tether's inputs ramped over a co-simulation step (kaxan build's patch "input-ramps",
fmus/manifest.toml interpolate_inputs = true; runner/build/csrc/fmi2/ramps.c), and the
Gauss-Seidel master that hands it the ramps (CoSimulation's interpolate_inputs).

The reference of the FMU's ramps is the analytic solution of the cable end's own equation,
b' = v(t) + (x - b) / T (fmus/Tether.md), which no other equation of the model enters; the
master's is the converged trajectory (every FMU integrated exactly, at 1.25 ms).
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from conftest import REPO
from kaxan.runner.bench import system as system_bench
from kaxan.runner.bench.fmu import _evaluation_counts
from kaxan.runner.fmi.session import FMUSession
from kaxan.runner.fmi.system import CoSimulation, load_system

TETHER = REPO / "fmus" / "Tether.fmu"
VEHICLE = REPO / "fmus" / "KaxanROV.fmu"
SYSTEM = REPO / "systems" / "kaxan-tether.xml"
pytestmark = pytest.mark.skipif(not TETHER.is_file(), reason="not built: fmus/Tether.fmu")
H = 0.01
RATE = 1.0                   # m/s^2: the vehicle end's velocity ramp
#: the integrator's: RKC at tolerance 1e-10 on a state of |b| ~ 0.3 m errs by 4e-10 m in a step
#: (a fiftieth of the 2.5e-5 m that tells the ramp from a hold, 1e-5 of the offset itself)
ERROR = 1e-9


@pytest.fixture
def tether():
    with FMUSession(TETHER, step_size=H, required=None, tolerance=1e-10) as fmu:
        yield fmu


def _ramp(fmu, names, rates, orders=None):
    fmu._fmu.setRealInputDerivatives(fmu.refs(names), orders or [1] * len(names), rates)


def _end_offset(fmu) -> float:
    """The cable's vehicle end ahead of the held attachment point, north [m]."""
    return fmu.get("bottom[1]") - fmu.get("rov_x")


def test_only_the_tether_says_it_interpolates_its_inputs():
    """The manifest's choice: the cable's end moves continuously; the vehicle's voltages are a
    controller's sample-and-hold and stay held."""
    with FMUSession(TETHER, step_size=H, required=None) as cable, FMUSession(VEHICLE, step_size=H) as vehicle:
        assert cable.can_interpolate_inputs and not vehicle.can_interpolate_inputs
    fmi3 = REPO / "fmus" / "Tether-fmi3.fmu"
    if fmi3.is_file():
        with FMUSession(fmi3, step_size=H, required=None) as cable3:
            assert not cable3.can_interpolate_inputs      # FMI 3.0 has no input derivatives


def test_a_ramped_velocity_moves_the_cable_end_as_the_analytic_solution(tether):
    """v(t) = RATE t with the position held: e = b - x obeys e' = RATE t - e / T, e(0) = 0, so
    e(h) = RATE T (h - T (1 - exp(-h/T))). Held at the step's start (v = 0) e stays 0; held at
    its end (v = RATE h) it is twice as far. After the step the input holds its end value and
    the ramp is over: the next step holds it (e relaxes towards RATE h T)."""
    T = tether.get("follow_time")
    assert _end_offset(tether) == 0.0 and tether.get("rov_vx") == 0.0
    _ramp(tether, ["rov_vx"], [RATE])
    tether.step()
    expected = RATE * T * (H - T * (1.0 - math.exp(-H / T)))
    assert _end_offset(tether) == pytest.approx(expected, abs=ERROR)
    assert tether.get("rov_vx") == pytest.approx(RATE * H, rel=1e-12)     # the input at the step's end
    tether.step()                                                           # no ramp set: held
    steady = RATE * H * T
    assert _end_offset(tether) == pytest.approx(steady + (expected - steady) * math.exp(-H / T), abs=ERROR)
    assert tether.get("rov_vx") == pytest.approx(RATE * H, rel=1e-12)


def test_a_ramp_is_kept_by_an_fmu_state_and_forgotten_by_a_reset(tether):
    _ramp(tether, ["rov_vx", "rov_vz"], [RATE, -RATE])
    state = tether.save_state()
    tether.step()
    first = (tether.get("bottom[1]"), tether.get("bottom[3]"), tether.get("force_x"))
    tether.restore_state(state)
    tether.step()
    assert (tether.get("bottom[1]"), tether.get("bottom[3]"), tether.get("force_x")) == first
    assert first[0] != tether.get("rov_x")
    tether.free_state(state)
    _ramp(tether, ["rov_vx"], [RATE])
    tether.reset()
    tether.step()
    assert abs(_end_offset(tether)) < 1e-12


@pytest.mark.parametrize("names, orders, rates, says", [
    (["rov_vx"], [2], [1.0], "order 2 (this FMU interpolates its inputs to first order"),
    (["rov_vx"], [0], [1.0], "order 0"),
    (["force_x"], [1], [1.0], "is not a Real input"),
    (["EA"], [1], [1.0], "is not a Real input"),
    (["rov_vx"], [1], [math.nan], "is not finite"),
    (["rov_vx"], [1], [math.inf], "is not finite"),
])
def test_what_a_ramp_cannot_be_is_an_error_naming_it(tether, names, orders, rates, says):
    before = tether.get("rov_vx")
    with pytest.raises(FMICallException):
        _ramp(tether, names, rates, orders)
    said = tether.last_error()
    assert "fmi2SetRealInputDerivatives" in said and says in said, said
    assert f"value reference {tether.refs(names)[0]}" in said
    tether.step()                                          # nothing was taken: the input held
    assert abs(_end_offset(tether)) < 1e-12 and tether.get("rov_vx") == before


def _ramp_to(fmu, names, ends, h=H):
    """kaxan_fmi2RampInputs: the inputs ``names`` from where they are held to ``ends`` over h."""
    import ctypes

    k = len(names)
    func = fmu._ramp_extension()
    status = func(fmu._instance(), (ctypes.c_uint * k)(*fmu.refs(names)), ctypes.c_size_t(k),
                  (ctypes.c_double * k)(*ends), ctypes.c_double(h))
    if status > 1:
        raise fmu._call_exception("kaxan_fmi2RampInputs", status)


def test_a_ramp_to_an_end_value_is_the_derivative_the_master_would_set(tether):
    """kaxan_fmi2RampInputs (one call of the Gauss-Seidel master's three): the step it ramps ends
    where one ramped by fmi2SetRealInputDerivatives with the rate (end - held) * (1/h) does, bit
    for bit, and the input holds the end value afterwards."""
    assert tether._ramp_extension() is not None
    start = tether.save_state()
    held = tether.get("rov_vx"), tether.get("rov_z")
    ends = [0.37, 4.9]
    _ramp(tether, ["rov_vx", "rov_z"], [(e - v) * (1.0 / H) for e, v in zip(ends, held)])
    tether.step()
    by_derivatives = [tether.get(n) for n in ("bottom[1]", "bottom[3]", "force_x", "rov_vx", "rov_z")]
    tether.restore_state(start)
    _ramp_to(tether, ["rov_vx", "rov_z"], ends)
    tether.step()
    assert [tether.get(n) for n in ("bottom[1]", "bottom[3]", "force_x", "rov_vx", "rov_z")] == by_derivatives
    assert by_derivatives[3:] == pytest.approx(ends, rel=1e-12)             # the inputs hold the end values
    tether.free_state(start)


@pytest.mark.parametrize("names, ends, h, says", [
    (["force_x"], [1.0], H, "value reference {ref} is not a Real input"),
    (["EA"], [1.0], H, "value reference {ref} is not a Real input"),
    (["rov_vx"], [math.nan], H, "value reference {ref}: end value nan gives the derivative nan, not finite"),
    (["rov_vx"], [1e308], 1e-300, "not finite"),
    (["rov_vx"], [1.0], 0.0, "step 0 is not a positive finite number"),
    (["rov_vx"], [1.0], -H, "is not a positive finite number"),
    (["rov_vx"], [1.0], math.inf, "step inf is not a positive finite number"),
])
def test_what_a_ramp_to_an_end_cannot_be_is_an_error_naming_it(tether, names, ends, h, says):
    before = tether.get("rov_vx")
    with pytest.raises(FMICallException):
        _ramp_to(tether, names, ends, h)
    said = tether.last_error()
    assert "kaxan_fmi2RampInputs" in said and says.format(ref=tether.refs(names)[0]) in said, said
    tether.step()                                          # nothing was taken: the input held
    assert abs(_end_offset(tether)) < 1e-12 and tether.get("rov_vx") == before


def test_the_master_ramps_in_one_call_with_the_bits_of_three(monkeypatch):
    """CoSimulation's Gauss-Seidel step hands the tether its ramp through kaxan_fmi2RampInputs
    where the binary has it: the manoeuvre's trajectory and evaluations are those of the three
    FMI calls (fmi2GetReal, the rates, fmi2SetRealInputDerivatives), bit for bit."""
    with FMUSession(TETHER, step_size=H, required=None) as cable:
        assert cable._ramp_extension() is not None
    one_call, one_call_evaluations = _run(7.0)
    monkeypatch.setattr(FMUSession, "use_ramp_extension", False)
    three_calls, three_calls_evaluations = _run(7.0)
    assert np.array_equal(one_call, three_calls) and one_call_evaluations == three_calls_evaluations
    assert np.abs(np.diff(one_call[:, 3])).max() > 0.0                       # the cable did pull


def _run(seconds: float, step: float = H, **options):
    """The manoeuvre of kaxan bench's system figures: (rows of TRAJECTORY, tether evaluations a step)."""
    n = int(round(seconds / step))
    with CoSimulation(load_system(SYSTEM), coupling=options.pop("coupling", "gauss-seidel"), step_size=step,
                      start_values=system_bench.MANOEUVRE, **options) as sim:
        tether = sim.sessions["tether"]
        read = sim.reader(system_bench.TRAJECTORY)
        before = _evaluation_counts(tether)[1]
        rows = []
        for _ in range(n):
            sim.step()
            rows.append(read())
        return np.array(rows), (_evaluation_counts(tether)[1] - before) / n


def test_jacobi_holds_the_inputs_whatever_the_fmu_can():
    """Jacobi steps every FMU from the outputs of t: no value of t + h to ramp to."""
    jacobi, jacobi_evaluations = _run(1.0, coupling="jacobi")
    held, held_evaluations = _run(1.0, coupling="jacobi", interpolate_inputs=False)
    assert np.array_equal(jacobi, held) and jacobi_evaluations == held_evaluations


@pytest.mark.slow
def test_gauss_seidel_ramps_are_closer_to_the_converged_trajectory_at_fewer_evaluations():
    """The snap-taut manoeuvre (the cable taut from 5.4 s): the ramped coupling at 10 ms is
    several times closer to the converged trajectory than the held one, in the vehicle's
    position and the tensions, and the tether takes a third fewer model evaluations (the held
    velocity's jolts at every communication point are gone)."""
    ramped, ramped_evaluations = _run(8.0)
    held, held_evaluations = _run(8.0, interpolate_inputs=False)
    converged = system_bench.trajectory(0.00125, 8.0, exact=True, every=H)
    assert ramped_evaluations < 0.67 * held_evaluations, (ramped_evaluations, held_evaluations)

    def errors(rows):
        return (np.linalg.norm(rows[:, :3] - converged[:, :3], axis=1).max(), np.abs(rows[:, 3:] - converged[:, 3:]).max())

    (ramped_position, ramped_tension), (held_position, held_tension) = errors(ramped), errors(held)
    assert held_position > 1e-3 and held_tension > 10.0                  # what the held coupling costs
    assert ramped_position < held_position / 4 and ramped_tension < held_tension / 20, \
        (ramped_position, held_position, ramped_tension, held_tension)
