"""Unit tests of the independent numpy reference model (runner/thesis/reference_model.py).

Reference values come from the thesis text (eq. 2.1-2.19, sec. 3.5 tables, sec. 3.6.3
matrix_f_2_tau, appendix E) and from closed-form solutions, never from the code under test.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from kaxan.runner.thesis import reference_model as rm
from kaxan.runner.thesis.reference_model import (KaxanReference, RK4Stepper, Rzyx, Smtrx, Tzyx, gvect, m2c,
                                    simulate, simulate_fixed_step, ssa)
from runner_helpers import ZERO_DAMPING, load_table, neutral

RNG = np.random.default_rng(20261214)


def no_restoring(**extra) -> dict:
    """Default parameters with W = B and r_B = r_G, i.e. g(eta) = 0 (thesis eq. 2.16)."""
    return neutral(rm.make_parameters(extra))


# --- kinematics (thesis sec. 2.2) ---------------------------------------------------------------
def C_x(phi):   # eq. 2.1
    return np.array([[1, 0, 0], [0, math.cos(phi), math.sin(phi)], [0, -math.sin(phi), math.cos(phi)]])


def C_y(th):    # eq. 2.2
    return np.array([[math.cos(th), 0, -math.sin(th)], [0, 1, 0], [math.sin(th), 0, math.cos(th)]])


def C_z(psi):   # eq. 2.3
    return np.array([[math.cos(psi), math.sin(psi), 0], [-math.sin(psi), math.cos(psi), 0], [0, 0, 1]])


def test_smtrx_is_skew_and_cross_product():
    for _ in range(20):
        a, b = RNG.normal(size=3), RNG.normal(size=3)
        S = Smtrx(a)
        np.testing.assert_array_equal(S, -S.T)
        np.testing.assert_allclose(S @ b, np.cross(a, b), atol=1e-14)


def test_J1_is_orthonormal_and_equals_product_of_eq_2_1_to_2_3():
    for _ in range(50):
        phi, th, psi = RNG.uniform(-math.pi, math.pi, 3) * [1, 0.45, 1]
        R = Rzyx(phi, th, psi)
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-14)
        assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-14)
        np.testing.assert_allclose(R, C_z(psi).T @ C_y(th).T @ C_x(phi).T, atol=1e-14)


def test_J2_is_inverse_of_eq_2_7_matrix():
    for _ in range(50):
        phi, th = RNG.uniform(-math.pi, math.pi), RNG.uniform(-1.4, 1.4)
        J2inv = np.array([[1, 0, -math.sin(th)],
                          [0, math.cos(phi), math.cos(th) * math.sin(phi)],
                          [0, -math.sin(phi), math.cos(phi) * math.cos(th)]])   # eq. 2.7
        np.testing.assert_allclose(Tzyx(phi, th) @ J2inv, np.eye(3), atol=1e-12)
        # eq. 2.7 built from the rotation sequence itself
        e1, e2, e3 = np.eye(3)
        built = np.column_stack([e1, C_x(phi) @ e2, C_x(phi) @ C_y(th) @ e3])
        np.testing.assert_allclose(built, J2inv, atol=1e-14)


def test_J2_singularity_is_reported():
    with pytest.raises(ValueError, match="singularity"):
        Tzyx(0.1, math.pi / 2)


def test_ssa_wraps_into_minus_pi_pi():
    assert ssa(math.radians(179) - math.radians(-179)) == pytest.approx(math.radians(-2), abs=1e-14)
    assert ssa(math.radians(-358)) == pytest.approx(math.radians(2), abs=1e-14)
    assert ssa(math.pi) == pytest.approx(math.pi)
    assert ssa(1.5 * math.pi) == pytest.approx(-0.5 * math.pi, abs=1e-14)


# --- M, C, D, g (thesis sec. 2.3) ---------------------------------------------------------------
def model_with_cg():
    p = rm.make_parameters({"xG": 0.03, "yG": -0.02, "zG": 0.06, "xB": -0.01, "yB": 0.01,
                            "zB": -0.04})
    return KaxanReference(p)


def test_MRB_matches_eq_2_11():
    mdl = model_with_cg()
    p = mdl.params
    m, xg, yg, zg = p["m"], p["xG"], p["yG"], p["zG"]
    expected = np.array([[m, 0, 0, 0, m * zg, -m * yg],
                         [0, m, 0, -m * zg, 0, m * xg],
                         [0, 0, m, m * yg, -m * xg, 0],
                         [0, -m * zg, m * yg, p["Ix"], 0, 0],
                         [m * zg, 0, -m * xg, 0, p["Iy"], 0],
                         [-m * yg, m * xg, 0, 0, 0, p["Iz"]]])
    # eq. 2.11 as printed has +m x_G in row 3 col 5; mS(r_G)/-mS(r_G) blocks give -m x_G there
    # (and M_RB must be symmetric), so the block form of eq. 2.11 is what is checked.
    np.testing.assert_allclose(mdl.MRB, expected, atol=1e-14)
    np.testing.assert_allclose(mdl.MRB, mdl.MRB.T, atol=1e-14)
    assert np.all(np.linalg.eigvalsh(mdl.M) > 0)


def test_kirchhoff_coriolis_is_skew_symmetric():
    mdl = model_with_cg()
    for _ in range(20):
        nu = RNG.normal(size=6)
        for C in (mdl.CRB(nu), mdl.CA(nu)):
            np.testing.assert_allclose(C, -C.T, atol=1e-12)
            assert abs(nu @ C @ nu) < 1e-10


def test_m2c_of_a_general_symmetric_M_is_skew():
    A = RNG.normal(size=(6, 6))
    M = A @ A.T + 6 * np.eye(6)
    for _ in range(10):
        nu = RNG.normal(size=6)
        C = m2c(M, nu)
        np.testing.assert_allclose(C, -C.T, atol=1e-12)
        np.testing.assert_allclose(rm._kirchhoff_times(M, nu), C @ nu, atol=1e-10)


def test_CRB_kirchhoff_equals_eq_2_15_block_form_on_nu():
    """C_RB(nu) nu from M_RB (Kirchhoff) equals the thesis eq. 2.15 block form times nu."""
    mdl = model_with_cg()
    p = mdl.params
    m, rG, I0 = p["m"], mdl.r_G, np.diag([p["Ix"], p["Iy"], p["Iz"]])
    for _ in range(20):
        nu = RNG.normal(size=6)
        n1, n2 = nu[:3], nu[3:]
        C12 = -m * Smtrx(n1) - m * Smtrx(Smtrx(n2) @ rG)
        C22 = m * Smtrx(Smtrx(n1) @ rG) - Smtrx(I0 @ n2)
        C = np.block([[np.zeros((3, 3)), C12], [C12, C22]])
        np.testing.assert_allclose(mdl.CRB(nu) @ nu, C @ nu, atol=1e-11)
        np.testing.assert_allclose(mdl._coriolis_rb(nu), C @ nu, atol=1e-11)


def test_CA_equals_thesis_sec_2_3_5_matrix():
    mdl = KaxanReference()
    p = mdl.params
    Xu, Yv, Zw, Kp, Mq, Nr = (p[n] for n in ("X_udot", "Y_vdot", "Z_wdot", "K_pdot",
                                             "M_qdot", "N_rdot"))
    for _ in range(10):
        u, v, w, pp, q, r = nu = RNG.normal(size=6)
        CA = np.array([[0, 0, 0, 0, -Zw * w, Yv * v],
                       [0, 0, 0, Zw * w, 0, -Xu * u],
                       [0, 0, 0, -Yv * v, Xu * u, 0],
                       [0, -Zw * w, Yv * v, 0, -Nr * r, Mq * q],
                       [Zw * w, 0, -Xu * u, Nr * r, 0, -Kp * pp],
                       [-Yv * v, Xu * u, 0, -Mq * q, Kp * pp, 0]])
        np.testing.assert_allclose(mdl.CA(nu), CA, atol=1e-12)
        np.testing.assert_allclose(rm._kirchhoff_times(mdl._MA, nu), CA @ nu, atol=1e-11)


def test_thesis_E1_CRB_is_not_skew_symmetric():
    p = rm.make_parameters()
    nu = np.array([0.3, -0.2, 0.1, 0.2, -0.3, 0.4])
    C = rm.CRB_thesis_E1(nu, p["m"], p["Ix"], p["Iy"], p["Iz"])
    assert np.abs(C + C.T).max() > 1.0
    assert abs(nu @ C @ nu) > 0.1  # it does work on the vehicle: energy is not conserved


def test_damping_matrix_diagonal():
    mdl = KaxanReference()
    p = mdl.params
    nu = np.array([0.5, -0.4, 0.3, -0.2, 0.1, -0.6])
    lin = [p[n] for n in ("X_u", "Y_v", "Z_w", "K_p", "M_q", "N_r")]
    quad = [p[n] for n in ("X_uu", "Y_vv", "Z_ww", "K_pp", "M_qq", "N_rr")]
    np.testing.assert_allclose(np.diag(mdl.D(nu)), [-(a + b * abs(x)) for a, b, x in zip(lin, quad, nu)])


def test_gvect_equals_vector_form_and_thesis_neutral_case():
    for _ in range(20):
        W, B = RNG.uniform(900, 1100, 2)
        phi, th = RNG.uniform(-0.8, 0.8, 2)
        rG, rB = RNG.normal(scale=0.1, size=3), RNG.normal(scale=0.1, size=3)
        R = Rzyx(phi, th, RNG.uniform(-3, 3))
        fG = R.T @ [0, 0, W]
        fB = -R.T @ [0, 0, B]
        expected = -np.concatenate([fG + fB, np.cross(rG, fG) + np.cross(rB, fB)])
        np.testing.assert_allclose(gvect(W, B, th, phi, rG, rB), expected, atol=1e-10)
        # thesis: W = B special case below eq. 2.16, BG = r_G - r_B
        BG = rG - rB
        c, s = math.cos, math.sin
        neutral = [0, 0, 0,
                   -BG[1] * W * c(th) * c(phi) + BG[2] * W * c(th) * s(phi),
                   BG[2] * W * s(th) + BG[0] * W * c(th) * c(phi),
                   -BG[0] * W * c(th) * s(phi) - BG[1] * W * s(th)]
        np.testing.assert_allclose(gvect(W, W, th, phi, rG, rB), neutral, atol=1e-10)


def test_current_model_sec_2_4():
    Vc, a, b = 0.7, 0.3, -0.5
    ry = np.array([[math.cos(a), 0, -math.sin(a)], [0, 1, 0], [math.sin(a), 0, math.cos(a)]])
    rz = np.array([[math.cos(b), -math.sin(b), 0], [math.sin(b), math.cos(b), 0], [0, 0, 1]])
    np.testing.assert_allclose(rm.current_velocity_ned(Vc, a, b), ry @ rz @ [Vc, 0, 0], atol=1e-15)


def test_allocation_matrix_equals_thesis_matrix_f_2_tau():
    expected = load_table("matrix_f_2_tau.csv")
    mdl = KaxanReference()
    np.testing.assert_allclose(mdl.B, expected, rtol=0, atol=1e-15)


# --- thrusters (thesis sec. 3.5) ----------------------------------------------------------------
def test_eq_3_13_is_the_degree_5_polyfit_of_table_3_16():
    t = load_table("tecnadyne520_forward_table_3_16.csv")
    errors = dict(load_table("polyfit_errors_table_3_17.csv"))
    for n in range(1, 9):
        c = np.polyfit(t[:, 0], t[:, 2], n)
        err = math.sqrt(np.sum((np.polyval(c, t[:, 0]) - t[:, 2]) ** 2))
        assert err == pytest.approx(errors[n], abs=6e-4), n
    np.testing.assert_allclose(np.round(np.polyfit(t[:, 0], t[:, 2], 5), 4), rm.P5_520, atol=1e-12)


def test_thruster_dead_band_saturation_and_sign():
    for V in (0.0, 0.3, -0.74, 0.7499):
        for i in range(4):
            assert rm.thrust_static(i, V) == 0.0
    for i in range(4):
        assert rm.thrust_static(i, 7.0) == rm.thrust_static(i, 5.0) > 0
        assert rm.thrust_static(i, -9.0) == rm.thrust_static(i, -5.0) < 0
        assert rm.thrust_static(i, 2.5) > 0 > rm.thrust_static(i, -2.5)
    assert rm.thrust_520(0.75) == pytest.approx(rm.p5_520(0.75))
    with pytest.raises(ValueError, match="thruster model"):
        rm.thrust_curve("530", [1.0])


@pytest.mark.parametrize("table,model,backward", [
    ("tecnadyne520_forward_table_3_16.csv", "520", False),
    ("tecnadyne520_backward_table_3_18.csv", "520", True),
    ("tecnadyne540_forward_table_3_19.csv", "540", False),
    ("tecnadyne540_backward_table_3_20.csv", "540", True)])
def test_thruster_curves_fit_datasheet_tables(table, model, backward):
    t = load_table(table)
    V = -np.abs(t[:, 0]) if backward else t[:, 0]
    F_table = -t[:, 2] if backward else t[:, 2]
    err = rm.thrust_curve(model, V) - F_table
    # the piecewise-linear codes pass within 0.8 N of every table point; eq. 3.13 within 0.9 N
    assert np.abs(err).max() < 0.9
    if table.startswith("tecnadyne520_forward"):
        assert math.sqrt(np.sum(err ** 2)) == pytest.approx(1.7552, abs=1e-4)   # Table 3.17, N=5


# --- dynamics: closed-form cases ----------------------------------------------------------------
def surge_only(**extra):
    """Thrusters 1, 2 symmetric in y and at z = 0: tau = [F1 + F2, 0, 0, 0, 0, 0]."""
    return no_restoring(r1y=-0.2, r2y=0.2, r1z=0.0, r2z=0.0, **extra)


def test_pure_surge_linear_damping_closed_form():
    p = surge_only(**{**ZERO_DAMPING, "X_u": -20.0})
    mdl = KaxanReference(p)
    V = 3.0
    F = 2 * rm.p5_520(V)
    M11, d = p["m"] - p["X_udot"], -p["X_u"]
    res = simulate(mdl, {"V1_cmd": V, "V2_cmd": V}, 10.0, 0.5)
    t = res["time"]
    u_exact = F / d * (1 - np.exp(-d * t / M11))
    x_exact = F / d * (t - M11 / d * (1 - np.exp(-d * t / M11)))
    np.testing.assert_allclose(res["u"], u_exact, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(res["x"], x_exact, rtol=1e-9, atol=1e-12)
    for name in ("y", "z", "phi", "theta", "psi", "v", "w", "p", "q", "r"):
        assert np.abs(res[name]).max() < 1e-12, name
    np.testing.assert_allclose(res["tau_X"], F, rtol=1e-14)


def test_pure_surge_quadratic_damping_closed_form():
    p = surge_only(**{**ZERO_DAMPING, "X_uu": -50.0})
    mdl = KaxanReference(p)
    V = 4.0
    F = 2 * rm.p5_520(V)
    M11, k = p["m"] - p["X_udot"], -p["X_uu"]
    res = simulate(mdl, {"V1_cmd": V, "V2_cmd": V}, 8.0, 0.5)
    u_exact = math.sqrt(F / k) * np.tanh(math.sqrt(F * k) * res["time"] / M11)
    np.testing.assert_allclose(res["u"], u_exact, rtol=1e-9, atol=1e-12)


def test_heave_under_net_weight_closed_form():
    """W > B, no thrust: w = (W-B)/d (1 - exp(-d t / (m - Z_wdot))), z increases (NED)."""
    p = no_restoring(**{**ZERO_DAMPING, "Z_w": -50.0})
    p["volume"] *= 0.99
    mdl = KaxanReference(p)
    res = simulate(mdl, {}, 6.0, 0.5)
    net = mdl.W - mdl.B_buoy
    M33, d = p["m"] - p["Z_wdot"], -p["Z_w"]
    np.testing.assert_allclose(res["w"], net / d * (1 - np.exp(-d * res["time"] / M33)), rtol=1e-9)
    assert res["z"][-1] > 0


def test_pitch_settles_where_BG_is_vertical():
    """G aft of B (x_G < x_B): the stern sinks, nose up, theta -> atan(-BG_x / BG_z) > 0."""
    p = no_restoring(xG=-0.02, zG=0.05)
    p.update(xB=0.0, zB=-0.03)
    res = simulate(KaxanReference(p), {}, 40.0, 1.0)
    BGx, BGz = p["xG"] - p["xB"], p["zG"] - p["zB"]
    assert res["theta"][-1] == pytest.approx(math.atan(-BGx / BGz), abs=1e-6)
    assert res["theta"][-1] > 0


def kinetic_energy_drift(mdl: KaxanReference, seed: int = 7, stop_time: float = 40.0) -> float:
    """Spin up 2 s with random thrust, cut thrust, return max |T(t)/T(2 s) - 1| (inf on blow-up)."""
    rng = np.random.default_rng(seed)
    spin = {f"V{i}_cmd": float(rng.uniform(-3, 3)) for i in range(1, 5)}
    n = int(stop_time)
    try:
        with np.errstate(over="ignore", invalid="ignore"):
            res = simulate(mdl, [spin, spin] + [{}] * n, n + 2.0, 1.0, rtol=1e-12, atol=1e-12)
    except RuntimeError:          # solve_ivp gave up: the energy grew without bound
        return math.inf
    nu = res["states"][2:, 6:12]
    assert np.abs(nu[0, 3:]).min() > 1e-2   # rotating: the C_RB lower-right block matters
    T = np.array([mdl.kinetic_energy(n) for n in nu])
    return float(np.abs(T / T[0] - 1).max())


@pytest.mark.slow
def test_energy_conservation_reference():
    """Damping and restoring off, tau = 0: 1/2 nu^T M nu is constant with skew-symmetric C."""
    assert kinetic_energy_drift(KaxanReference(no_restoring(**ZERO_DAMPING))) < 1e-10


@pytest.mark.slow
def test_thesis_E1_CRB_does_not_conserve_energy():
    mdl = KaxanReference(no_restoring(**ZERO_DAMPING), crb="thesis_E1")
    assert kinetic_energy_drift(mdl) > 1e-2


# --- PIDs (fmus/KaxanROV.md) -----------------------------------------------------------------------------
@pytest.mark.slow
def test_heading_hold_takes_short_way_across_pi():
    p = rm.make_parameters({"psi_start": math.radians(-179)})
    res = simulate(KaxanReference(p), {"heading_ref": math.radians(179), "heading_hold": True},
                   10.0, 0.1)
    assert res["V3"][0] < -4.9                  # e = ssa(358 deg) = -2 deg -> negative thrust
    psi = np.degrees(np.unwrap(res["psi"]))
    assert psi.min() > -185 and psi.max() < -178
    # settles into the +-0.5 deg dead-band limit cycle around 179 deg (|V3| < 0.75 V gives no thrust)
    assert np.abs(np.degrees(ssa(res["psi"][50:] - math.radians(179)))).max() < 0.5


def test_pid_bumpless_transfer_and_anti_windup():
    # hold off, operator V4 = 0.5 V (inside the dead band: the ROV stays put), depth error 0.02 m:
    # the integrator tracks so that u_pid -> 0.5 V; switching the hold on then starts near 0.5 V
    mdl = KaxanReference(no_restoring())
    u_off = {"V4_cmd": 0.5, "depth_ref": 0.02}
    res = simulate(mdl, [u_off] * 10 + [{**u_off, "depth_hold": True}] * 2, 6.0, 0.5)
    assert res["V4"][10] == 0.5
    y_on = mdl.outputs(5.0, res["states"][10], {**u_off, "depth_hold": True})
    assert y_on["V4"] == pytest.approx(0.5, abs=1e-3)   # output at the switch-on instant
    # depth: large error saturates the output; conditional integration keeps I from winding up
    p = rm.make_parameters({"depth_Ki": 5.0})
    res = simulate(KaxanReference(p), {"depth_ref": 50.0, "depth_hold": True}, 3.0, 0.5)
    assert np.all(res["V4"] == 5.0)
    assert np.abs(res["states"][:, rm.I_DEPTH]).max() == 0.0


@pytest.mark.slow
def test_depth_step_thesis_test_mode_reference():
    res = simulate_fixed_step(KaxanReference(), {"V1_cmd": 2.5, "V2_cmd": 2.5, "depth_ref": 5.0,
                                                 "heading_ref": 0.0, "depth_hold": True,
                                                 "heading_hold": True}, 30.0, 0.01)
    z = res["z"]
    assert z.max() < 5.0 * 1.25 and abs(z[-1] - 5.0) < 0.1
    assert np.abs(np.degrees(res["psi"])).max() < 2.0
    assert np.abs(np.column_stack([res[f"V{i}"] for i in range(1, 5)])).max() <= 5.0


# --- integrators and API ------------------------------------------------------------------------
@pytest.mark.slow
def test_rk4_stepper_agrees_with_dop853():
    p = rm.make_parameters({"xG": 0.01, "zG": 0.03})
    mdl = KaxanReference(p)
    rng = np.random.default_rng(3)
    inputs = [{"V1_cmd": float(rng.uniform(-5, 5)), "V2_cmd": float(rng.uniform(-5, 5)),
               "V3_cmd": float(rng.uniform(-5, 5)), "V4_cmd": float(rng.uniform(-5, 5)),
               "current_speed": 0.3, "current_beta": 0.5} for _ in range(5)]
    ref = simulate(mdl, [u for u in inputs for _ in range(100)], 5.0, 0.01)
    fix = simulate_fixed_step(mdl, [u for u in inputs for _ in range(100)], 5.0, 0.01, substeps=1)
    for name in ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r"):
        assert np.abs(fix[name] - ref[name]).max() < 1e-6 * max(1.0, np.abs(ref[name]).max()), name
    st = RK4Stepper(mdl, 0.01)
    st.do_step(inputs[0])
    assert st.t == pytest.approx(0.01) and set(st.outputs()) == set(rm.OUTPUT_NAMES)
    st.reset()
    assert st.t == 0.0 and np.all(st.x == mdl.initial_state())


def test_thruster_lag_first_order():
    p = surge_only(**{"thruster_T": 0.4})
    res = simulate(KaxanReference(p), {"V1_cmd": 3.0}, 2.0, 0.1)
    F_static = rm.p5_520(3.0)
    np.testing.assert_allclose(res["F1"], F_static * (1 - np.exp(-res["time"] / 0.4)), rtol=1e-9)


def test_bad_input_names_are_reported():
    with pytest.raises(KeyError, match="X_udott"):
        rm.make_parameters({"X_udott": 1.0})
    with pytest.raises(KeyError, match="V5_cmd"):
        simulate(KaxanReference(), {"V5_cmd": 1.0}, 1.0, 0.5)
    with pytest.raises(ValueError, match="multiple"):
        simulate(KaxanReference(), {}, 1.0, 0.3)
    with pytest.raises(ValueError, match="pid_Tf"):
        KaxanReference({"pid_Tf": 0.0})
