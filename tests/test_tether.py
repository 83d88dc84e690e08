"""The umbilical (fmus/Tether.fmu) and the coupled system systems/kaxan-tether.xml (issue 16).

References: the analytic elastic catenary (Irvine, "Cable Structures", 1981, eq. 2.12-2.13) for
a hanging cable; the single KaxanROV.fmu for the system with the tether detached; the expected
first order of zero-order-hold coupling for step halving.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import FMUS, REPO
from kaxan.runner.claims import published
from kaxan.runner.claims.measurements import hanging_tether
from kaxan.runner.fmi.session import FMUSession
from kaxan.runner.fmi.system import CoSimulation, SystemStructureError, load_system
from kaxan.runner.thesis.reference_model import thrust_520

SYSTEM = REPO / "systems" / "kaxan-tether.xml"
TETHER = FMUS / "Tether.fmu"
VEHICLE_OUTPUTS = ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r",
                   "F1", "F2", "F3", "F4", "V1", "V2", "V3", "V4")


@pytest.fixture(scope="module")
def system():
    if not TETHER.is_file():
        pytest.skip("fmus/Tether.fmu not built (kaxan build)")
    return load_system(SYSTEM)


def test_hanging_tether_takes_the_elastic_catenary(system):
    """Both ends held (surface at the origin, the other end 20 m away and 10 m down), 30 m paid
    out, no current: after the cable has settled its nodes lie on the analytic catenary
    (kaxan.runner.claims.measurements.hanging_tether), as close as fmus/Tether.md says."""
    got = hanging_tether(TETHER)
    print(f"catenary: H = {got['H']:.3f} N, nodes within {got['node_error'] * 100:.1f} cm, tensions within "
          f"{100 * max(got['tension_top_rel'], got['tension_rov_rel']):.3f} %")
    assert got["node_error"] * 100.0 <= published("tether.catenary")            # cm on a 30 m cable (n = 10)
    # a segment's tension is the catenary's at the segment's middle
    assert 100.0 * max(got["tension_top_rel"], got["tension_rov_rel"]) <= published("tether.tension")
    # the end force is the cable's tension at the very end: (H, V0 + w L) pulls towards the cable
    assert got["force"] == pytest.approx(got["force_expected"], rel=1e-2)


def test_detached_tether_leaves_the_vehicle_alone(system):
    """tether.attached = false: the coupled vehicle is the single KaxanROV.fmu to 1e-12."""
    vehicle = system.simulators[0]
    inputs = {"V1_cmd": 3.0, "V2_cmd": 3.0}
    with CoSimulation(system, start_values={"tether.attached": False, **inputs}) as sim:
        read = sim.reader(VEHICLE_OUTPUTS)
        coupled = []
        for _ in range(500):
            sim.step()
            coupled.append(read())
    with FMUSession(vehicle.source, step_size=system.step_size,
                    start_values={**vehicle.initial_values, **inputs}) as fmu:
        read = fmu.reader(VEHICLE_OUTPUTS)
        alone = []
        for _ in range(500):
            fmu.step()
            alone.append(read())
    assert np.abs(np.array(coupled) - np.array(alone)).max() <= 1e-12


def _pull_back_run(system, coupling: str, h: float, seconds: float):
    """The vehicle starts 15.05 m from the surface end with 15 m paid out (taut), thrusters
    off: the cable pulls it back. Returns x, y, z, tension at the end."""
    xs = 4.58                                                     # attachment 15.05 m away
    start = {"x_start": xs, "tether.rov_x0": xs - 0.3, "tether.rov_x": xs - 0.3}
    with CoSimulation(system, coupling=coupling, step_size=h, start_values=start) as sim:
        read = sim.reader(["x", "y", "z", "tether.tension_rov"])
        for _ in range(int(round(seconds / h))):
            sim.step(h)
        return np.array(read())


@pytest.mark.parametrize("coupling", ["jacobi", "gauss-seidel"])
def test_coupling_step_halving_converges_at_first_order(system, coupling):
    """Zero-order hold coupling is first-order: halving the step halves the difference."""
    hs = (0.02, 0.01, 0.005, 0.0025)
    ends = [_pull_back_run(system, coupling, h, 4.0)[:3] for h in hs]
    diffs = [np.abs(a - b).max() for a, b in zip(ends, ends[1:])]
    orders = [math.log2(a / b) for a, b in zip(diffs, diffs[1:])]
    print(f"{coupling}: differences {['%.2e' % d for d in diffs]}, orders {['%.2f' % o for o in orders]}")
    # 1 cm between 5 and 2.5 ms (Jacobi: 6.3 mm, Gauss-Seidel: 0.7 mm); first order, so about
    # the 2.5 ms run's own error
    assert diffs[-1] < 1e-2
    assert all(0.6 < o < 1.6 for o in orders)


def test_a_taut_tether_pulls_the_vehicle_back(system):
    """Full ahead away from the surface end: the vehicle stops where the 15 m are paid out."""
    start = {"V1_cmd": 4.0, "V2_cmd": 4.0}
    with CoSimulation(system, start_values=start) as sim:
        read = sim.reader(["x", "u", "tether.distance", "tether.tension_rov"])
        rows = []
        for _ in range(3000):
            sim.step()
            rows.append(read())
    x, u, distance, tension = np.array(rows).T
    assert distance.max() < 15.0 * 1.01                          # the cable stretches 1 % at most
    assert abs(u[-500:]).max() < 0.02                            # and holds the vehicle
    # at rest the cable holds the back thrusters' pull (thesis eq. 3.13 at 4 V, twice)
    assert tension[-1] == pytest.approx(2 * thrust_520(4.0), rel=0.15)
    with FMUSession(system.simulators[0].source, step_size=0.01,
                    start_values={**system.simulators[0].initial_values, **start}) as fmu:
        for _ in range(3000):
            fmu.step()
        assert fmu.get("x") > x[-1] + 5.0                        # without the tether it flies on


BAD_SYSTEMS = {
    "not xml": ("<OspSystemStructure", "not valid XML"),
    "wrong root": ("<Foo/>", "not <OspSystemStructure>"),
    "no simulators": ('<OspSystemStructure xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure"/>', "no <Simulators>"),
    "missing fmu": ('<OspSystemStructure><Simulators><Simulator name="a" source="nothing.fmu"/></Simulators></OspSystemStructure>', "does not exist"),
    "bad step": ('<OspSystemStructure><BaseStepSize>-1</BaseStepSize><Simulators><Simulator name="a" source="{fmu}"/></Simulators></OspSystemStructure>', "BaseStepSize"),
    "ecco": ('<OspSystemStructure><Algorithm>ecco</Algorithm><Simulators><Simulator name="a" source="{fmu}"/></Simulators></OspSystemStructure>', "fixedStep"),
    "unknown simulator": ('<OspSystemStructure><Simulators><Simulator name="a" source="{fmu}"/></Simulators><Connections><VariableConnection><Variable simulator="a" name="x"/><Variable simulator="b" name="y"/></VariableConnection></Connections></OspSystemStructure>', "names no simulator"),
    "twice connected": ('<OspSystemStructure><Simulators><Simulator name="a" source="{fmu}"/></Simulators><Connections>' + '<VariableConnection><Variable simulator="a" name="x"/><Variable simulator="a" name="V1_cmd"/></VariableConnection>' * 2 + '</Connections></OspSystemStructure>', "connected twice"),
    "bad initial value": ('<OspSystemStructure><Simulators><Simulator name="a" source="{fmu}"><InitialValues><InitialValue variable="m"><Real value="heavy"/></InitialValue></InitialValues></Simulator></Simulators></OspSystemStructure>', "not a number"),
}


@pytest.mark.parametrize("case", list(BAD_SYSTEMS))
def test_a_bad_system_file_is_one_clear_error(tmp_path, case):
    text, message = BAD_SYSTEMS[case]
    path = tmp_path / "OspSystemStructure.xml"
    path.write_text(text.replace("{fmu}", str(FMUS / "KaxanROV.fmu")))
    with pytest.raises(SystemStructureError, match=message) as info:
        load_system(path)
    assert str(path) in str(info.value)


def test_a_connection_to_a_missing_variable_is_refused(tmp_path, system):
    text = SYSTEM.read_text().replace('name="rov_vz"', 'name="rov_speed"').replace(
        'source="../fmus/', f'source="{FMUS}/')
    path = tmp_path / "s.xml"
    path.write_text(text)
    with pytest.raises(SystemStructureError, match=r"Tether.fmu \(tether\) has no variable 'rov_speed'"):
        load_system(path)          # when the file is read, before any FMU is instantiated
