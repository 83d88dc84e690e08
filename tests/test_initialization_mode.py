"""FMI 2.0 §3.2.3 / FMI 3.0 §3.2.2: in Initialization Mode the getters return values consistent
with the start values set (kaxan-build patch "initial-states"). rumoca's FMUs computed them from
the states' default zeros until fmi2ExitInitializationMode, so a master that reads outputs
there (libcosim's initialisation) saw KaxanROV at z = 0 instead of z_start.

References: the start values themselves (z = z_start), the straight initial cable of
fmus/Tether.md (node i at top + i/n (vehicle - top)), and the outputs right after
fmi2ExitInitializationMode (no time passes in between: every output must be the same)."""
from __future__ import annotations

import ctypes

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Model, FMU2Slave
from fmpy.fmi3 import FMU3Slave

from conftest import FMUS

KAXAN_START = {"z_start": 5.0, "x_start": 1.5, "psi_start": 0.3, "depth_ref": 5.0, "V1_cmd": 2.0}
TETHER_START = {"top_x0": -10.0, "rov_x0": 3.0, "rov_z0": 10.0, "rov_x": 3.0, "rov_z": 10.0,
                "paid_out": 20.0}


class _Instance:
    """One FMU instance driven call by call (FMUSession does the whole initialisation at once)."""

    def __init__(self, path, kind="cs"):
        self.md = read_model_description(str(path))
        self.fmi3 = self.md.fmiVersion.startswith("3")
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.dir = extract(str(path))
        iface = self.md.coSimulation if kind == "cs" else self.md.modelExchange
        cls = FMU3Slave if self.fmi3 else (FMU2Slave if kind == "cs" else FMU2Model)
        self.fmu = cls(guid=self.md.guid, unzipDirectory=self.dir,
                       modelIdentifier=iface.modelIdentifier, instanceName="init")
        self.fmu.instantiate()

    def enter(self, start: dict) -> None:
        """Initialization Mode, the start values set inside it (as libcosim does)."""
        if self.fmi3:
            self.fmu.enterInitializationMode(startTime=0.0)
        else:
            self.fmu.setupExperiment(startTime=0.0)
            self.fmu.enterInitializationMode()
        set_real = self.fmu.setFloat64 if self.fmi3 else self.fmu.setReal
        set_real([self.vars[n].valueReference for n in start], list(start.values()))

    def get(self, names) -> np.ndarray:
        get_real = self.fmu.getFloat64 if self.fmi3 else self.fmu.getReal
        return np.array(get_real([self.vars[n].valueReference for n in names]))

    def real_outputs(self) -> list[str]:
        return [v.name for v in self.md.modelVariables
                if v.causality == "output" and v.type in ("Real", "Float64")]

    def close(self) -> None:
        self.fmu.freeInstance()
        import shutil
        shutil.rmtree(self.dir, ignore_errors=True)


@pytest.mark.parametrize("name", ["KaxanROV.fmu", "KaxanROV-fmi3.fmu"])
def test_the_vehicle_is_at_its_start_pose_in_initialization_mode(name):
    fmu = _Instance(FMUS / name)
    try:
        fmu.enter(KAXAN_START)
        z, x, psi, *attach = fmu.get(["z", "x", "psi", "attach_x", "attach_y", "attach_z"])
        r_a = np.array([float(fmu.vars[f"attach_r{a}"].start) for a in "xyz"])
        outputs = fmu.real_outputs()
        during = fmu.get(outputs)
        fmu.fmu.exitInitializationMode()
        after = fmu.get(outputs)
    finally:
        fmu.close()
    assert (z, x, psi) == (5.0, 1.5, 0.3)           # not the states' default 0
    c, s = np.cos(0.3), np.sin(0.3)                 # attach = eta1 + J1(psi) r_a (fmus/KaxanROV.md)
    expected = np.array([1.5, 0.0, 5.0]) + np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ r_a
    assert np.abs(np.array(attach) - expected).max() < 1e-12
    differ = [n for n, a, b in zip(outputs, during, after) if a != b]
    assert differ == [], f"outputs that change at exitInitializationMode: {differ}"


@pytest.mark.parametrize("name", ["Tether.fmu", "Tether-fmi3.fmu"])
def test_the_cable_is_straight_between_its_start_ends_in_initialization_mode(name):
    fmu = _Instance(FMUS / name)
    try:
        fmu.enter(TETHER_START)
        if fmu.fmi3:                          # FMI 3.0: node_x .. node_z are arrays of 9
            nodes = np.array([fmu.fmu.getFloat64([fmu.vars[f"node_{a}"].valueReference], nValues=9)
                              for a in "xyz"]).T
        else:
            nodes = np.array([fmu.get([f"node_{a}[{i}]" for a in "xyz"]) for i in range(1, 10)])
        outputs = fmu.real_outputs()          # scalars (FMI 2.0): all compared
        during = fmu.get(outputs) if not fmu.fmi3 else None
        distance = fmu.get(["distance"])[0]
        fmu.fmu.exitInitializationMode()
        after = fmu.get(outputs) if not fmu.fmi3 else None
    finally:
        fmu.close()
    top, rov = np.array([-10.0, 0.0, 0.0]), np.array([3.0, 0.0, 10.0])
    straight = top + np.arange(1, 10)[:, None] / 10 * (rov - top)
    assert np.abs(nodes - straight).max() < 1e-12
    assert distance == pytest.approx(np.linalg.norm(rov - top), abs=1e-12)
    if during is not None:
        assert [n for n, a, b in zip(outputs, during, after) if a != b] == []


def test_model_exchange_states_are_the_start_values_in_initialization_mode():
    fmu = _Instance(FMUS / "KaxanROV.fmu", kind="me")
    try:
        fmu.enter(KAXAN_START)
        n = fmu.md.numberOfContinuousStates
        x = (ctypes.c_double * n)()
        fmu.fmu.getContinuousStates(x, n)
        names = [d.variable.derivative.name for d in fmu.md.derivatives]
    finally:
        fmu.close()
    state = dict(zip(names, x))
    eta = [state[f"vehicle.kinematics.eta[{i}]"] for i in range(1, 7)]
    assert eta == [1.5, 0.0, 5.0, 0.0, 0.0, 0.3]
