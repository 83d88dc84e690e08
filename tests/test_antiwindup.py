"""The PIDs' anti-windup switch: with it off the FMU reproduces thesis Table 4.3 (depth Ki sweep).

The thesis' depth PID had no anti-windup: during the ~6 s saturated descent to Z_d = 5 m its
integral winds up, hence overshoots of 10 % (Ki = 1) and 34 % (Ki = 5). With
``pid_antiwindup = false`` the FMU must show the same; with the default (true) the conditional
integration keeps Ki from mattering much. Reference values: the thesis table, and the
independent numpy model for the trajectory itself.
"""
from __future__ import annotations

import numpy as np
import pytest

from kaxan.runner.common import metrics
from kaxan.runner.thesis import reference_model as rm
from kaxan.runner.thesis.tables import read_table
from conftest import FMUS

FMU = FMUS / "KaxanROV.fmu"
TEST_MODE = {"V1_cmd": 2.5, "V2_cmd": 2.5, "depth_ref": 5.0, "heading_ref": 0.0,
             "depth_hold": True, "heading_hold": True}


def depth_step(ki: float, antiwindup: bool, stop_time: float = 25.0):
    from fmpy import simulate_fmu

    result = simulate_fmu(str(FMU), fmi_type="CoSimulation", stop_time=stop_time,
                          output_interval=0.01, relative_tolerance=1e-6, output=["z", "V4"],
                          start_values={**TEST_MODE, "depth_Ki": ki, "pid_antiwindup": antiwindup})
    return result["time"], result["z"], result["V4"]


@pytest.mark.parametrize("row", [r for r in read_table("thesis_table_4_3.csv") if r["depth_Ki"] > 0],
                         ids=lambda r: f"Ki={r['depth_Ki']:g}")
def test_without_antiwindup_the_thesis_table_4_3_is_reproduced(row):
    t, z, _ = depth_step(row["depth_Ki"], antiwindup=False)
    # Overshoot within 1 point: the thesis' own wind-up at Ki = 5 is 33.94 %, ours ~33 %.
    assert metrics.overshoot(t, z, 5.0, y0=0.0) == pytest.approx(row["overshoot"], abs=1.0)
    # Rise time (0-100 %) within 0.15 s: the calibration of the heave model (table 4.4).
    assert metrics.rise_time(t, z, 5.0, y0=0.0) == pytest.approx(row["rise_time"], abs=0.15)


def test_with_antiwindup_the_integral_cannot_wind_up():
    t, z, v4 = depth_step(5.0, antiwindup=True)
    assert np.max(np.abs(v4)) <= 5.0 + 1e-9
    # Thesis (no anti-windup): 33.94 %; conditional integration keeps it near the PD's 4 %.
    assert metrics.overshoot(t, z, 5.0, y0=0.0) < 6.0


@pytest.mark.slow
def test_switch_matches_the_independent_reference():
    model = rm.KaxanReference.from_fmu(str(FMU), {"depth_Ki": 1.0, "pid_antiwindup": 0.0})
    ref = rm.simulate(model, TEST_MODE, stop_time=12.0, step_size=0.01, rtol=1e-9, atol=1e-9)
    from fmpy import simulate_fmu

    fmu = simulate_fmu(str(FMU), fmi_type="CoSimulation", stop_time=12.0, output_interval=0.01,
                       relative_tolerance=1e-9, output=["z", "w"],
                       start_values={**TEST_MODE, "depth_Ki": 1.0, "pid_antiwindup": False})
    np.testing.assert_allclose(fmu["z"], ref["z"], atol=1e-4)
    np.testing.assert_allclose(fmu["w"], ref["w"], atol=1e-4)
