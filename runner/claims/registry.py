"""Every published claim: its id (the marker in the docs), what it measures and how.

Ids: ``model.*`` (the FMU against the numpy reference), ``msd.*`` (thesis §3.4), ``t41 .. t53``
(the thesis' controller tables, sweeps/RESULTS.md), ``t44.*`` (Table 4.4), ``data.*`` (the
FMU's parameter defaults, Data.Kaxan), ``pitch.*`` and ``tether.*``.
"""
from __future__ import annotations

from . import Claim
from . import measurements as m


def _kd(lo=None, hi=None):
    return lambda r: (lo is None or r["depth_Kd"] >= lo) and (hi is None or r["depth_Kd"] <= hi)


def _ki(hi):
    return lambda r: not r["pid_antiwindup"] and r["depth_Ki"] <= hi


_nonzero_ki = lambda r: r["heading_Ki"] >= 100       # noqa: E731 - K_i = 0, 50 have not converged

CLAIMS: list[Claim] = [
    # -- the model ---------------------------------------------------------------------------
    Claim("model.parity", lambda f: m.parity(f, holds=False), kind="bound", slow=True,
          what="max relative error of the FMU vs the numpy reference, random cases without holds"),
    Claim("model.parity_holds", lambda f: m.parity(f, holds=True), kind="bound", slow=True,
          what="max relative error of the states, random cases with the depth/heading holds"),
    Claim("model.parity_volts", lambda f: 1e3 * m.parity_volts(f), kind="bound", slow=True,
          what="max |V_fmu - V_ref| [mV] of the PID voltages, random cases with the holds"),
    Claim("model.energy_drift", m.energy_drift, kind="bound", slow=True,
          what="kinetic energy drift |T/T0 - 1| of the FMU over 100 s, undamped and unrestored"),
    Claim("msd.open", lambda f: m.msd_error(f, ("open",)), kind="bound",
          what="max |MassSpringDamper.fmu - exact|, open loop, tables 3.1-3.3"),
    Claim("msd.closed", lambda f: m.msd_error(f, ("P", "PI", "PID")), kind="bound",
          what="max |MassSpringDamper.fmu - exact|, P, PI and PID, tables 3.4-3.15"),
    Claim("msd.csharp_pid", lambda f: m.msd_thesis_off("3.15", "csharp"),
          what="Table 3.15 (PID force): the thesis' C# solution's max |error| against the exact one [N]"),
    Claim("msd.simulink_pid", lambda f: m.msd_thesis_off("3.15", "simulink"),
          what="Table 3.15 (PID force): the thesis' Simulink solution's max |error| [N]"),
    Claim("thrusters.datasheet_l2", lambda f: m.datasheet_fit_l2(f),
          what="L2 error of the FMU's Tecnadyne 520 curve against the datasheet (thesis Table 3.16) [N]"),
    # -- Table 4.1 (P) -----------------------------------------------------------------------
    Claim("t41.settling", lambda f: m.max_abs_diff(f, "table_4_1", "settling_time"), kind="bound",
          slow=True, what="Table 4.1: max |settling - thesis| [s] over every K_p"),
    Claim("t41.step", lambda f: m.value_at(f, "table_4_1", "settling_time", "depth_Kp", 60)
          - m.value_at(f, "table_4_1", "settling_time", "depth_Kp", 65), slow=True,
          what="Table 4.1: settling(K_p = 60) - settling(K_p = 65) [s]"),
    Claim("t41.rise_early_min", lambda f: m.early(f, "table_4_1", "rise_time", "min"), slow=True,
          what="Table 4.1: least (thesis - ours) rise time [s]"),
    Claim("t41.rise_early_max", lambda f: m.early(f, "table_4_1", "rise_time", "max"), slow=True,
          what="Table 4.1: largest (thesis - ours) rise time [s]"),
    Claim("t41.overshoot", lambda f: m.max_abs_diff(f, "table_4_1", "overshoot"), kind="bound",
          slow=True, what="Table 4.1: max |overshoot - thesis| [%-points]"),
    # -- Table 4.2 (PD) ----------------------------------------------------------------------
    Claim("t42.rise_to50", lambda f: m.max_abs_diff(f, "table_4_2", "rise_time", _kd(hi=50)),
          kind="bound", slow=True, what="Table 4.2, K_d <= 50: max |rise - thesis| [s]"),
    Claim("t42.settling_to50", lambda f: m.max_abs_diff(f, "table_4_2", "settling_time", _kd(hi=50)),
          kind="bound", slow=True, what="Table 4.2, K_d <= 50: max |settling - thesis| [s]"),
    Claim("t42.overshoot_to50", lambda f: m.max_abs_diff(f, "table_4_2", "overshoot", _kd(hi=50)),
          kind="bound", slow=True, what="Table 4.2, K_d <= 50: max |overshoot - thesis| [%-points]"),
    Claim("t42.settling_from70", lambda f: m.max_abs_diff(f, "table_4_2", "settling_time", _kd(lo=70)),
          kind="bound", slow=True, what="Table 4.2, K_d >= 70: max |settling - thesis| [s]"),
    Claim("t42.rise70", lambda f: m.value_at(f, "table_4_2", "rise_time", "depth_Kd", 70), slow=True,
          what="Table 4.2: rise time at K_d = 70 [s]"),
    Claim("t42.rise70_thesis", lambda f: m.value_at(f, "table_4_2", "rise_time", "depth_Kd", 70,
                                                    thesis=True), slow=True,
          what="Table 4.2: the thesis' rise time at K_d = 70 [s]"),
    Claim("t42.overshoot_from70", lambda f: max(r["overshoot"] for r in m.rows(f, "table_4_2", _kd(lo=70))),
          slow=True, what="Table 4.2, K_d >= 70: the largest overshoot [%]"),
    Claim("t42.rise80", lambda f: m.value_at(f, "table_4_2", "rise_time", "depth_Kd", 80), slow=True,
          what="Table 4.2: rise time at K_d = 80 [s]"),
    Claim("t42.rise100", lambda f: m.value_at(f, "table_4_2", "rise_time", "depth_Kd", 100), slow=True,
          what="Table 4.2: rise time at K_d = 100 [s]"),
    Claim("t42.rise80_thesis", lambda f: m.value_at(f, "table_4_2", "rise_time", "depth_Kd", 80,
                                                    thesis=True), slow=True,
          what="Table 4.2: the thesis' rise time at K_d = 80 [s]"),
    Claim("t42.bg5_overshoot_from70",
          lambda f: max(r["overshoot"] for r in m.variant(f, "table_4_2", (("zB", -0.05),)) if r["depth_Kd"] >= 70),
          slow=True, what="Table 4.2 with BG = 5 cm (z_B = -0.05 m), K_d >= 70: the largest overshoot [%]"),
    Claim("t42.still_rise80",
          lambda f: next(r["rise_time"] for r in m.variant(f, "table_4_2", (("V1_cmd", 0.0), ("V2_cmd", 0.0)))
                         if r["depth_Kd"] == 80), slow=True,
          what="Table 4.2 with V1 = V2 = 0: rise time at K_d = 80 [s] (25 = the run's length: never)"),
    Claim("t42.still_rise100",
          lambda f: next(r["rise_time"] for r in m.variant(f, "table_4_2", (("V1_cmd", 0.0), ("V2_cmd", 0.0)))
                         if r["depth_Kd"] == 100), slow=True,
          what="Table 4.2 with V1 = V2 = 0: rise time at K_d = 100 [s] (25 = the run's length: never)"),
    Claim("t42.still_overshoot_from70",
          lambda f: max(r["overshoot"] for r in m.variant(f, "table_4_2", (("V1_cmd", 0.0), ("V2_cmd", 0.0)))
                        if r["depth_Kd"] >= 70), slow=True,
          what="Table 4.2 with V1 = V2 = 0, K_d >= 70: the largest overshoot [%]"),
    # -- Table 4.3 (PID, the thesis' plain integral) -----------------------------------------
    Claim("t43.overshoot_to1", lambda f: m.max_abs_diff(f, "table_4_3", "overshoot", _ki(1)), kind="bound",
          slow=True, what="Table 4.3 (pid_antiwindup = false), K_i <= 1: max |overshoot - thesis| [%-points]"),
    Claim("t43.overshoot5", lambda f: abs(m.value_at(f, "table_4_3", "overshoot", "depth_Ki", 5, m.antiwindup_off)
                                          - m.value_at(f, "table_4_3", "overshoot", "depth_Ki", 5,
                                                       m.antiwindup_off, thesis=True)),
          slow=True, what="Table 4.3 (plain integral): |overshoot - thesis| at K_i = 5 [%-points]"),
    Claim("t43.settling", lambda f: m.max_abs_diff(f, "table_4_3", "settling_time", m.antiwindup_off),
          kind="bound", slow=True, what="Table 4.3 (plain integral): max |settling - thesis| [s]"),
    Claim("t43.settling02", lambda f: m.value_at(f, "table_4_3", "settling_time", "depth_Ki", 0.2,
                                                 m.antiwindup_off), slow=True,
          what="Table 4.3 (plain integral): settling time at K_i = 0.2 [s]"),
    Claim("t43.settling1", lambda f: m.value_at(f, "table_4_3", "settling_time", "depth_Ki", 1,
                                                m.antiwindup_off), slow=True,
          what="Table 4.3 (plain integral): settling time at K_i = 1 [s]"),
    Claim("t43.rise_early_min", lambda f: m.early(f, "table_4_3", "rise_time", "min", m.antiwindup_off),
          slow=True, what="Table 4.3 (plain integral): least (thesis - ours) rise time [s]"),
    Claim("t43.rise_early_max", lambda f: m.early(f, "table_4_3", "rise_time", "max", m.antiwindup_off),
          slow=True, what="Table 4.3 (plain integral): largest (thesis - ours) rise time [s]"),
    # -- Table 4.4 (old vs new) --------------------------------------------------------------
    Claim("t44.mean_rise", lambda f: m.table44_mean(f, "rise_time"), slow=True,
          what="Table 4.4: mean |rise - thesis| [s]"),
    Claim("t44.mean_settling", lambda f: m.table44_mean(f, "settling_time"), slow=True,
          what="Table 4.4: mean |settling - thesis| [s]"),
    Claim("t44.mean_overshoot", lambda f: m.table44_mean(f, "overshoot"), slow=True,
          what="Table 4.4: mean |overshoot - thesis| [%-points]"),
    Claim("t44.old1_overshoot", lambda f: m.table44_diff(f, "old", 1.0, "overshoot"), slow=True,
          what="Table 4.4: old gains, Z_d = 1 m: overshoot - thesis [%-points]"),
    Claim("t44.deep_min", lambda f: min(m.table44_diff(f, c, 20.0, k) for c in ("old", "new")
                                        for k in ("rise_time", "settling_time")), slow=True,
          what="Table 4.4, Z_d = 20 m: the least (ours - thesis) of rise and settling [s]"),
    Claim("t44.deep_max", lambda f: max(m.table44_diff(f, c, 20.0, k) for c in ("old", "new")
                                        for k in ("rise_time", "settling_time")), slow=True,
          what="Table 4.4, Z_d = 20 m: the largest (ours - thesis) of rise and settling [s]"),
    Claim("t44.new3_overshoot", lambda f: m.table44_value(f, "new", 3.0, "overshoot"), slow=True,
          what="Table 4.4: new gains, Z_d = 3 m: overshoot [%]"),
    Claim("t44.new3_overshoot_thesis", lambda f: m.table44_value(f, "new", 3.0, "overshoot", thesis=True),
          slow=True, what="Table 4.4: new gains, Z_d = 3 m: the thesis' overshoot [%]"),
    Claim("t44.new3_settling", lambda f: m.table44_value(f, "new", 3.0, "settling_time"), slow=True,
          what="Table 4.4: new gains, Z_d = 3 m: settling time [s]"),
    Claim("t44.new3_settling_thesis", lambda f: m.table44_value(f, "new", 3.0, "settling_time", thesis=True),
          slow=True, what="Table 4.4: new gains, Z_d = 3 m: the thesis' settling time [s]"),
    # -- Tables 5.1-5.3 (heading) ------------------------------------------------------------
    Claim("t51.undershoot", lambda f: m.max_rel_diff_percent(f, "table_5_1", "undershoot"), kind="bound",
          slow=True, what="Table 5.1: max |undershoot / thesis - 1| [%] over every K_p"),
    Claim("t51.stationary_below", lambda f: 100.0 * (
              1.0 - m.value_at(f, "table_5_1", "stationary_error", "heading_Kp", 100)
              / m.value_at(f, "table_5_1", "stationary_error", "heading_Kp", 100, thesis=True)),
          slow=True, what="Table 5.1, K_p = 100: how far the stationary error lies below the thesis' [%]"),
    Claim("t51.stationary100", lambda f: -m.value_at(f, "table_5_1", "stationary_error", "heading_Kp", 100),
          slow=True, what="Table 5.1, K_p = 100: |stationary error| [deg]"),
    Claim("t51.stationary100_thesis", lambda f: -m.value_at(f, "table_5_1", "stationary_error", "heading_Kp",
                                                            100, thesis=True),
          slow=True, what="Table 5.1, K_p = 100: the thesis' |stationary error| [deg]"),
    Claim("t5.overshoot", lambda f: max(m.max_abs_diff(f, t, "overshoot") for t in ("table_5_2", "table_5_3")),
          kind="bound", slow=True, what="Tables 5.2 and 5.3: max |overshoot - thesis| [%-points]"),
    Claim("t5.no_error", lambda f: max(m.max_abs_diff(f, t, "no_error_time") for t in ("table_5_2", "table_5_3")),
          kind="bound", slow=True, what="Tables 5.2 and 5.3: max |'no error' time - thesis| [s]"),
    Claim("t52.no_error", lambda f: m.max_abs_diff(f, "table_5_2", "no_error_time"), kind="bound", slow=True,
          what="Table 5.2: max |'no error' time - thesis| [s]"),
    Claim("t53.no_error", lambda f: m.max_abs_diff(f, "table_5_3", "no_error_time"), kind="bound", slow=True,
          what="Table 5.3: max |'no error' time - thesis| [s]"),
    Claim("t52.undershoot", lambda f: m.max_rel_diff_percent(f, "table_5_2", "undershoot"), kind="bound",
          slow=True, what="Table 5.2: max |undershoot / thesis - 1| [%]"),
    Claim("t53.undershoot", lambda f: m.max_rel_diff_percent(f, "table_5_3", "undershoot"), kind="bound",
          slow=True, what="Table 5.3: max |undershoot / thesis - 1| [%]"),
    Claim("t5.stationary", lambda f: max(
              max(abs(r["stationary_error"]) for r in m.rows(f, "table_5_2", _nonzero_ki)),
              max(abs(r["stationary_error"]) for r in m.rows(f, "table_5_3"))),
          kind="bound", slow=True, what="Tables 5.2 (K_i >= 100) and 5.3: max |stationary error| [deg]"),
    # -- the steady pitch at full ahead (what z_B sets) --------------------------------------
    Claim("pitch.full_ahead", lambda f: m.full_ahead_pitch_deg(f),
          what="pitch [deg, nose down] after 60 s at full ahead with depth hold at 5 m"),
    Claim("pitch.full_ahead_bg5", lambda f: m.full_ahead_pitch_deg(f, -0.05),
          what="the same with BG = 5 cm (z_B = -0.05 m)"),
    # -- the sweeps' dense recording (sweeps/README.md) ---------------------------------------
    Claim("sweep.dense_evaluations", lambda f: m.recording(f)["dense_evaluations"], slow=True,
          what="model evaluations per 10 ms sample, dense recorder, state outputs (z, psi)"),
    Claim("sweep.dense_settled_evaluations", lambda f: m.recording(f)["dense_settled_evaluations"], slow=True,
          what="model evaluations per 10 ms sample, dense recorder, with an output that needs a settle (V4)"),
    Claim("sweep.stepped_evaluations", lambda f: m.recording(f)["stepped_evaluations"], slow=True,
          what="model evaluations per 10 ms sample, stepped at every sample"),
    Claim("sweep.dense_dz", lambda f: m.recording(f)["dense_vs_tight_dz"], slow=True,
          what="25 s test mode: max |z_dense - z(tolerance 1e-10)| [m]"),
    Claim("sweep.stepped_dz", lambda f: m.recording(f)["stepped_vs_tight_dz"], slow=True,
          what="25 s test mode: max |z_stepped - z(tolerance 1e-10)| [m]"),
    # -- the tethered system in libcosim and in our master -----------------------------------
    Claim("system.worst_fraction", lambda f: 100.0 * m.libcosim_vs_master(f)["worst_fraction"], kind="bound",
          slow=True, what="30 s full ahead: libcosim vs the fmpy master, the worst difference [% of its allowance]"),
    Claim("system.worst_diff", lambda f: m.libcosim_vs_master(f)["worst_diff"], slow=True,
          what="30 s full ahead: libcosim vs the fmpy master, the worst variable's difference"),
    Claim("system.tension", lambda f: m.libcosim_vs_master(f)["tension_rov"], slow=True,
          what="30 s full ahead: libcosim vs the fmpy master, the tension at the ROV [N]"),
    Claim("system.vehicle_x", lambda f: m.libcosim_vs_master(f)["vehicle_x"], kind="bound", slow=True,
          what="30 s full ahead: libcosim vs the fmpy master, the vehicle's x [m]"),
    # -- the tethered system against its converged trajectory ---------------------------------
    Claim("system.error_position", lambda f: m.tethered_system(f)["system_error_position_mm"], slow=True,
          what="shipped FMUs at 10 ms vs the converged manoeuvre: the vehicle's position [mm]"),
    Claim("system.error_tension", lambda f: m.tethered_system(f)["system_error_tension_n"], slow=True,
          what="shipped FMUs at 10 ms vs the converged manoeuvre: the tensions [N]"),
    Claim("system.coupling_position", lambda f: m.tethered_system(f)["system_coupling_position_mm"], slow=True,
          what="exact FMUs at 10 ms vs the converged manoeuvre: position [mm]"),
    Claim("system.coupling_tension", lambda f: m.tethered_system(f)["system_coupling_tension_n"], slow=True,
          what="exact FMUs at 10 ms vs the converged manoeuvre: tensions [N]"),
    Claim("system.held_position", lambda f: m.tethered_system(f)["system_held_error_position_mm"], slow=True,
          what="shipped FMUs, tether inputs held, vs the converged manoeuvre: position [mm]"),
    Claim("system.held_tension", lambda f: m.tethered_system(f)["system_held_error_tension_n"], slow=True,
          what="shipped FMUs, tether inputs held, vs the converged manoeuvre: tensions [N]"),
    Claim("system.integration_position", lambda f: m.tethered_system(f)["system_integration_position_mm"], slow=True,
          what="shipped vs exact FMUs, both at 10 ms: position [mm]"),
    Claim("system.integration_tension", lambda f: m.tethered_system(f)["system_integration_tension_n"], slow=True,
          what="shipped vs exact FMUs, both at 10 ms: tensions [N]"),
    Claim("system.integration_ratio", lambda f: m.tethered_system(f)["system_integration_over_coupling"], slow=True,
          what="the integrator's error over the coupling's (the larger of position and tension)"),
    Claim("system.error_ratio", lambda f: m.tethered_system(f)["system_error_over_coupling"], slow=True,
          what="the shipped error over the coupling's (bench bound 1.1)"),
    Claim("system.ramped_evaluations", lambda f: m.tethered_system(f)["ramped_evaluations"], slow=True,
          what="Tether.fmu model evaluations per 10 ms Gauss-Seidel step, inputs ramped (first 10 s)"),
    Claim("system.held_evaluations", lambda f: m.tethered_system(f)["held_evaluations"], slow=True,
          what="Tether.fmu model evaluations per 10 ms Gauss-Seidel step, inputs held (first 10 s)"),
    # -- the thesis' PIDs as a controller FMU (fmus/KaxanAutopilot.md) ------------------------
    Claim("autopilot.test_mode_dz", lambda f: 100.0 * m.autopilot_test_mode(f)["dz"], kind="bound",
          what="test mode: max |z_autopilot - z_built-in| [cm]"),
    Claim("autopilot.test_mode_dpsi", lambda f: m.autopilot_test_mode(f)["dpsi"], kind="bound",
          what="test mode: max |psi_autopilot - psi_built-in| [deg]"),
    Claim("autopilot.test_mode_overshoot", lambda f: m.autopilot_test_mode(f)["overshoot"],
          what="test mode: the 5 m step's overshoot with the autopilot [%]"),
    Claim("autopilot.builtin_overshoot", lambda f: m.autopilot_test_mode(f)["builtin_overshoot"],
          what="test mode: the 5 m step's overshoot with the built-in holds [%]"),
    Claim("autopilot.t44_rise", lambda f: m.autopilot_vs_builtin(f, "rise_time"), slow=True,
          what="Table 4.4 at 1 ms: mean |rise(autopilot) - rise(built-in)| [s]"),
    Claim("autopilot.t44_overshoot", lambda f: m.autopilot_vs_builtin(f, "overshoot"), slow=True,
          what="Table 4.4 at 1 ms: mean |overshoot(autopilot) - overshoot(built-in)| [%-points]"),
    Claim("autopilot.t44_overshoot_max", lambda f: m.autopilot_vs_builtin(f, "overshoot", "max"), kind="bound",
          slow=True, what="Table 4.4 at 1 ms: max |overshoot(autopilot) - overshoot(built-in)| [%-points]"),
    Claim("autopilot.t44_new3_overshoot", lambda f: m.autopilot_row(f, "new", 3.0, "overshoot"), slow=True,
          what="Table 4.4 at 1 ms, new gains, Z_d = 3 m: the autopilot's overshoot [%]"),
    Claim("autopilot.t44_new3_settling", lambda f: m.autopilot_row(f, "new", 3.0, "settling_time"), slow=True,
          what="Table 4.4 at 1 ms, new gains, Z_d = 3 m: the autopilot's settling time [s]"),
    # -- the umbilical -----------------------------------------------------------------------
    Claim("tether.catenary", lambda f: m.tether(f, "node_error") * 100.0, kind="bound", slow=True,
          what="hanging Tether.fmu (30 m, n = 10): its nodes' largest distance from the elastic catenary [cm]"),
    Claim("tether.tension", lambda f: 100.0 * max(m.tether(f, "tension_top_rel"), m.tether(f, "tension_rov_rel")),
          kind="bound", slow=True, what="hanging Tether.fmu: end tensions vs the catenary's at the end "
                                        "segments' middles [%]"),
]
# -- the parameter defaults the README tabulates (Data.Kaxan as built into the FMU) -------------
for _name in ("Ix", "Iy", "Iz", "X_udot", "K_pdot", "M_qdot", "N_rdot", "X_uu", "Y_vv", "K_pp", "M_qq",
              "N_rr", "X_u", "Y_v", "N_r", "K_p", "M_q", "Z_wdot", "Z_w", "Z_ww", "zB",
              "thruster1_deadband", "thruster2_deadband", "thruster3_deadband", "thruster4_deadband"):
    CLAIMS.append(Claim(f"data.{_name}", lambda f, n=_name: m.default(f, n),
                        what=f"the FMU's default {_name} (Data.Kaxan)"))
CLAIMS.append(Claim("data.Iz_minus_N_rdot", lambda f: m.default(f, "Iz") - m.default(f, "N_rdot"),
                    what="the FMU's I_z - N_rdot (what tables 5.1-5.3 identify)"))

BY_ID = {c.id: c for c in CLAIMS}
assert len(BY_ID) == len(CLAIMS), "claim ids are unique"
