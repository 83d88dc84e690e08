"""fmus/KaxanROV.fmu (Modelica, rumoca) against the independent numpy reference and the thesis.

The reference (runner/thesis/reference_model.py) was written from the thesis and the interface and
equations of fmus/KaxanROV.md without reading the Modelica source.  The FMU runs as FMI 2.0 co-simulation with
fmi2SetupExperiment(tolerance=1e-8); inputs are held constant over each communication step.
Thesis data: the datasheet tables 3.16-3.20 in runner/thesis/data/, matrix_f_2_tau in tests/data/.

Set KAXAN_FMU=/path/to/KaxanROV.fmu to test another build; without an FMU the FMU tests skip.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from kaxan.runner.common import metrics
from kaxan.runner.claims import published
from kaxan.runner.thesis import agreement, reference_model as rm
from kaxan.runner.fmi.session import FMUSession, FMUStepError
from kaxan.runner.thesis.reference_model import KaxanReference, simulate
from kaxan.runner.formats.scenario import default_scenario
from runner_helpers import ZERO_DAMPING, FmuRunner, inputs_at, kaxan_fmu_path, load_table, neutral

FMU_PATH = kaxan_fmu_path()     # $KAXAN_FMU or fmus/KaxanROV.fmu

THESIS_GAINS = {"depth_Kp": 65.0, "depth_Ki": 0.0, "depth_Kd": 30.0,      # sec. 3.6.1, ch. 4
                "heading_Kp": 250.0, "heading_Ki": 300.0, "heading_Kd": 50.0}   # ch. 5
# voltages where the sec. 3.5 Matlab code switches branch (+ dead band and saturation)
BREAKPOINTS = (0.75, 1.5, 1.74, 1.77, 2.0, 2.13, 2.14, 2.39, 2.63, 2.87, 3.12, 3.14, 3.37,
               3.62, 3.75, 3.88, 3.89, 4.12, 4.13, 4.25, 4.36, 4.38, 4.64, 5.0)


@pytest.fixture(scope="module")
def fmu():
    if not FMU_PATH.exists():
        pytest.skip(f"{FMU_PATH} does not exist yet (build it with `kaxan build`)")
    runner = FmuRunner(FMU_PATH)
    yield runner
    unzipdir = runner.session.unzipdir
    runner.session.close()
    assert unzipdir is None or not Path(unzipdir).exists()   # extracted files removed


# ---------------------------------------------------------------------------------------------
# 1. trajectories: random inputs, currents, poses and parameter sets (thesis.agreement.parity_error)
# 2. energy balance: damping and restoring off, tau = 0 after a spin-up (agreement.fmu_energy)
# Each is held to the agreement the README publishes (kaxan claims checks that the published
# number is the measurement) with a margin of MARGIN: a change of the model that loses more
# than that fails here, whatever the README says.
# ---------------------------------------------------------------------------------------------
MARGIN = 3.0


@pytest.mark.slow
@pytest.mark.parametrize("seed,holds", agreement.PARITY_CASES)
def test_trajectory_matches_reference(fmu, seed, holds, record_property):
    worst, name, dV = agreement.parity_error(str(FMU_PATH), seed, holds)
    record_property("max_rel_error", float(worst))   # (plain floats: pytest-xdist sends them)
    print(f"seed {seed} holds {holds}: max relative error {worst:.3e} ({name}), max |dV| {dV:.3e} V")
    claim = published("model.parity_holds" if holds else "model.parity")
    assert worst <= MARGIN * claim, (name, worst, claim)
    if holds:
        assert dV <= MARGIN * published("model.parity_volts") * 1e-3


@pytest.mark.slow
def test_energy_conserved_fmu(fmu, record_property):
    drift, nu0 = agreement.fmu_energy(str(FMU_PATH))
    record_property("energy_drift", float(drift))
    print(f"FMU kinetic energy drift over 100 s: {drift:.3e}, nu(2 s) = {np.round(nu0, 4)}")
    assert np.abs(nu0[3:]).min() > 0.1    # rotating in p, q and r: the test is meaningful
    assert drift <= MARGIN * published("model.energy_drift")


def _defaults() -> dict:
    return rm.parameters_from_fmu(str(FMU_PATH)) if FMU_PATH.exists() else rm.make_parameters()


@pytest.mark.slow
@pytest.mark.parametrize("crb,r_G", [
    ("fossen", agreement.R_G_OFFSET),
    pytest.param("thesis_E1", (0.0, 0.0, 0.0), marks=pytest.mark.xfail(   # E.1 assumes r_G = 0
        strict=True, reason="thesis appendix E.1 C_RB is not skew-symmetric: energy not conserved"))])
def test_energy_conserved_reference(crb, r_G):
    """The same energy test on the reference: passes with Fossen's C_RB, fails (xfail strict)
    with the thesis' appendix E.1 C_RB (its lower-right block is symmetric, so
    nu^T C_RB nu = -2 (Ix + Iy + Iz) p q r != 0 and the energy blows up)."""
    drift = agreement.reference_energy_drift(_defaults(), crb, r_G)
    print(f"reference ({crb}, r_G = {r_G}) kinetic energy drift over 100 s: {drift:.3e}")
    assert drift <= MARGIN * published("model.energy_drift")


# ---------------------------------------------------------------------------------------------
# 3. thrusters vs the thesis Matlab curves and the datasheet tables
# ---------------------------------------------------------------------------------------------
def voltage_grid() -> np.ndarray:
    bp = np.array(BREAKPOINTS)
    grid = np.concatenate([np.linspace(-5.6, 5.6, 1121), bp, -bp, bp + 1e-9, -bp - 1e-9,
                           bp - 1e-9, -bp + 1e-9])
    return np.unique(grid)


DATASHEET_DEAD_BANDS = {f"thruster{i}_deadband": 0.75 for i in range(1, 5)}   # sec. 3.5 curves


def test_thrusters_match_thesis_matlab_curves(fmu, record_property):
    V = voltage_grid()
    assert len(V) >= 1000
    p = {**fmu.defaults, "thruster_T": 0.0, **DATASHEET_DEAD_BANDS}
    inputs = [{f"V{i}_cmd": float(v) for i in range(1, 5)} for v in V]
    res = fmu.run(p, inputs, len(V) * 1e-3, 1e-3)
    worst = 0.0
    for i, model in ((1, "520"), (2, "520"), (3, "540"), (4, "540")):
        expected = rm.thrust_curve(model, V)
        got = res[f"F{i}"][1:]
        np.testing.assert_allclose(res[f"V{i}"][1:], np.clip(V, -5, 5), rtol=0, atol=1e-12)
        assert np.abs(got).max() > 50.0     # the grid really drives the thruster
        err = np.abs(got - expected)
        worst = max(worst, err.max())
        assert err.max() <= 1e-9, f"F{i}: max error {err.max():.3e} at V = {V[np.argmax(err)]}"
    record_property("thruster_max_error", float(worst))
    print(f"thrusters: {len(V)} voltages, max |F_fmu - F_thesis| = {worst:.3e} N")


@pytest.mark.parametrize("dead_band", [0.0, 0.3])
def test_narrower_dead_band_shifts_the_curve(fmu, dead_band):
    """thrusterN_deadband = d < 0.75 V (fmus/KaxanROV.md): no thrust for |V| < d, else the sec. 3.5
    curve read 0.75 - d further out, and the full (5 V) thrust from 5 - (0.75 - d) V on."""
    V = voltage_grid()
    p = {**fmu.defaults, "thruster_T": 0.0, **{f"thruster{i}_deadband": dead_band for i in range(1, 5)}}
    res = fmu.run(p, [{f"V{i}_cmd": float(v) for i in range(1, 5)} for v in V], len(V) * 1e-3, 1e-3)
    Vs = np.clip(V, -5.0, 5.0)
    shifted = np.where(np.abs(Vs) < dead_band, 0.0,
                       np.clip(Vs + np.sign(Vs) * (0.75 - dead_band), -5.0, 5.0))
    for i, model in ((1, "520"), (2, "520"), (3, "540"), (4, "540")):
        expected = rm.thrust_curve(model, shifted)
        err = np.abs(res[f"F{i}"][1:] - expected)
        assert err.max() <= 1e-9, f"F{i}: max error {err.max():.3e} at V = {V[np.argmax(err)]}"
    F3 = res["F3"][1:]
    inside = np.abs(V) < dead_band
    assert np.all(F3[inside] == 0.0) and np.all(F3[(V > dead_band) & (V < 1.0)] > 0.0)
    full = 5.0 - (0.75 - dead_band)
    assert np.all(F3[V >= full] == pytest.approx(rm.thrust_540(5.0), abs=1e-9))


@pytest.mark.parametrize("table,model,backward,thesis_l2", [
    ("tecnadyne520_forward_table_3_16.csv", "520", False, 1.7552),   # Table 3.17, degree 5
    ("tecnadyne520_backward_table_3_18.csv", "520", True, None),
    ("tecnadyne540_forward_table_3_19.csv", "540", False, None),
    ("tecnadyne540_backward_table_3_20.csv", "540", True, None)])
def test_thrusters_vs_datasheet_tables(fmu, table, model, backward, thesis_l2, record_property):
    """Fit error of the model curves (read from the FMU) against the datasheet tables.

    error = sqrt(sum (f(a_i) - p(a_i))^2) as in sec. 3.5.1; the thesis reports 1.7552 for eq. 3.13
    on Table 3.16 and "a really good fit" (fig. 3.37, 3.38) for the piecewise codes.
    """
    t = load_table(table)
    V = -np.abs(t[:, 0]) if backward else t[:, 0]
    F_table = -t[:, 2] if backward else t[:, 2]
    thruster = 1 if model == "520" else 3
    res = fmu.run({**fmu.defaults, "thruster_T": 0.0, **DATASHEET_DEAD_BANDS},
                  [{f"V{thruster}_cmd": float(v)} for v in V], len(V) * 1e-3, 1e-3)
    err = res[f"F{thruster}"][1:] - F_table
    l2, rms, mx = math.sqrt(np.sum(err ** 2)), math.sqrt(np.mean(err ** 2)), np.abs(err).max()
    record_property("fit_error", {"L2": float(l2), "rms": float(rms), "max": float(mx)})
    print(f"{table}: L2 {l2:.4f} N, RMS {rms:.4f} N, max {mx:.4f} N")
    if thesis_l2 is not None:
        assert l2 == pytest.approx(thesis_l2, abs=1e-4)
    else:   # piecewise-linear codes: better than the degree-5 polynomial fit of the 520 forward
        assert l2 < 1.7552 and mx < 0.8


# ---------------------------------------------------------------------------------------------
# 4. allocation matrix
# ---------------------------------------------------------------------------------------------
def test_allocation_equals_thesis_matrix_f_2_tau(fmu):
    expected = load_table("matrix_f_2_tau.csv")
    p = {**fmu.defaults, "thruster_T": 0.0}   # the FMU's default thruster positions
    for i in range(4):
        res = fmu.run(p, {f"V{i + 1}_cmd": 5.0}, 1e-3, 1e-3)
        F = res[f"F{i + 1}"][1]
        assert abs(F) > 10
        column = np.array([res[n][1] for n in rm.TAU_NAMES]) / F
        np.testing.assert_allclose(column, expected[:, i], rtol=1e-12, atol=1e-14,
                                   err_msg=f"column {i + 1} (thruster F{i + 1})")


# ---------------------------------------------------------------------------------------------
# 5. statics and currents
# ---------------------------------------------------------------------------------------------
def test_neutral_buoyancy_holds_position(fmu):
    p = neutral(fmu.defaults, upright=True)   # B straight above (or at) G: upright equilibrium
    p.update(x_start=3.0, y_start=-4.0, z_start=12.0, phi_start=0.0, theta_start=0.0,
             psi_start=1.2)
    res = fmu.run(p, {}, 60.0, 0.5)
    for name, start in (("x", 3.0), ("y", -4.0), ("z", 12.0), ("phi", 0.0), ("theta", 0.0),
                        ("psi", 1.2)):
        assert np.abs(res[name] - start).max() < 1e-9, name
    for name in rm.NU_NAMES:
        assert np.abs(res[name]).max() < 1e-10, name


def test_current_drifts_rov_with_the_water(fmu):
    """No thrust, W = B: the earth-frame velocity J1 nu_1 tends to nu_c^E (thesis sec. 6.1)."""
    p = neutral(fmu.defaults, upright=True)
    Vc, alpha, beta = 0.5, 0.2, 0.7
    current = {"current_speed": Vc, "current_alpha": alpha, "current_beta": beta}
    res = fmu.run(p, current, 300.0, 1.0)
    eta_dot = np.column_stack([np.gradient(res[n], res["time"]) for n in ("x", "y", "z")])
    body = np.column_stack([res[n] for n in ("u", "v", "w")])
    ned = np.array([rm.Rzyx(res["phi"][k], res["theta"][k], res["psi"][k]) @ body[k]
                    for k in range(len(body))])
    nu_c_E = rm.current_velocity_ned(Vc, alpha, beta)
    assert np.linalg.norm(ned[-1] - nu_c_E) < 1e-3 * Vc
    assert np.linalg.norm(eta_dot[-5] - nu_c_E) < 1e-3 * Vc
    assert np.abs([res["p"][-1], res["q"][-1], res["r"][-1]]).max() < 1e-4


def test_pitch_settles_where_BG_is_vertical(fmu):
    """W = B, G aft of and below B: the stern sinks until BG is vertical,
    theta -> atan(-BG_x / BG_z) > 0 (nose up).  Checks the x_G row-5 term of eq. 2.16."""
    p = dict(fmu.defaults)
    p["volume"] = p["m"] / p["rho"]
    p.update(xG=-0.02, yG=0.0, zG=0.05, xB=0.0, yB=0.0, zB=-0.03)
    p["M_q"] = -30.0   # enough pitch damping to settle within 60 s
    res = fmu.run(p, {}, 60.0, 1.0)
    theta_eq = math.atan(-(p["xG"] - p["xB"]) / (p["zG"] - p["zB"]))
    assert res["theta"][-1] == pytest.approx(theta_eq, abs=1e-5)


# ---------------------------------------------------------------------------------------------
# 6. controllers (thesis ch. 4-5, test mode sec. 3.6.5)
# ---------------------------------------------------------------------------------------------
def test_depth_step_and_heading_hold_test_mode(fmu, record_property):
    p = {**fmu.defaults, **THESIS_GAINS, "x_start": 0.0, "y_start": 0.0, "z_start": 0.0,
         "phi_start": 0.0, "theta_start": 0.0, "psi_start": 0.0}
    u = dict(default_scenario("test").inputs)      # thesis test mode, sec. 3.6.5
    assert u["depth_ref"] == 5.0 and u["V1_cmd"] == u["V2_cmd"] == 2.5   # what is checked below
    res = fmu.run(p, u, 30.0, 0.01)   # 100 Hz, as the thesis test mode
    t, z, psi = res["time"], res["z"], np.degrees(res["psi"])
    # thesis ch. 4 definitions (kaxan.runner.common.metrics): overshoot in % of Z_d, 0-100 % rise time,
    # settling into the +-5 % band
    overshoot = metrics.overshoot(t, z, 5.0)
    rise = metrics.rise_time(t, z, 5.0)
    settling = metrics.settling_time(t, z, 5.0)
    record_property("depth", {k: float(v) for k, v in {
        "overshoot_percent": overshoot, "rise_time": rise, "settling_time_5pc": settling,
        "z_final": z[-1], "max_abs_psi_deg": np.abs(psi).max()}.items()})
    print(f"depth step: overshoot {overshoot:.2f} % (thesis 4.01), rise {rise:.2f} s, "
          f"settling {settling:.2f} s (thesis 6.41), z(30) {z[-1]:.4f} m, "
          f"max |psi| {np.abs(psi).max():.3f} deg")
    assert 0.0 < rise < 30.0                     # reaches Z_d within the record
    assert 0.0 < overshoot < 10.0                # approaches 5 m, small overshoot (thesis 4.01 %)
    assert settling < 15.0
    assert abs(z[-1] - 5.0) < 0.1                # PD (Ki = 0): small steady-state offset
    assert np.abs(z[-500:] - z[-1]).max() < 0.01  # settled
    assert np.abs(psi).max() < 2.0               # heading held near 0
    # and steady: the thesis' "very stable" KAXAN shows no swing; with the light roll/pitch
    # damping of the box estimate it swung +-0.27 deg for 15 s through J2 (issue 10)
    assert np.abs(psi[t >= 5.0]).max() <= 0.05
    for i in range(1, 5):
        assert np.abs(res[f"V{i}"]).max() <= 5.0 + 1e-12
    assert np.all(res["V1"] == 2.5) and np.all(res["V2"] == 2.5)


def test_heading_wrap_turns_the_short_way(fmu):
    p = {**fmu.defaults, **THESIS_GAINS, "psi_start": math.radians(-179.0)}
    res = fmu.run(p, {"heading_ref": math.radians(179.0), "heading_hold": True}, 10.0, 0.05)
    assert res["V3"][1] < -4.9   # e = ssa(179 - (-179)) = -2 deg: full negative voltage
    psi = np.degrees(np.unwrap(res["psi"]))
    assert psi.min() > -185.0 and psi.max() < -178.0      # 2 deg the short way, never 358 deg
    # then it holds within a degree (thruster 3 without dead band, as the thesis' plant)
    assert np.abs(np.degrees(rm.ssa(res["psi"][100:] - math.radians(179.0)))).max() < 1.0
