"""Seabed and platform-leg contact and the fault inputs of KaxanROV.fmu (issue 14).

Each fault is checked twice: against the numpy reference (runner/thesis/reference_model.py,
extended the same way from fmus/KaxanROV.md) and against what it must do physically (a
sensor bias shifts the held depth by the bias, a reversed thruster pushes the other way, ...).
Contact is checked for what a trainee will do with it: land, rest on the bottom for minutes at
the 16 ms normal-mode step, and fly into a platform leg.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from kaxan.runner.thesis import reference_model as rm
from kaxan.runner.thesis.reference_model import KaxanReference, simulate
from runner_helpers import FmuRunner, inputs_at, kaxan_fmu_path, output_arrays

FMU_PATH = kaxan_fmu_path()
NORMAL_STEP = 0.016                  # thesis sec. 3.6.5 normal mode
LEG = (14.0, 2.0, 0.6)               # first leg of the default platform: centre (20, 8) + (-6, -6)


@pytest.fixture(scope="module")
def fmu():
    if not FMU_PATH.exists():
        pytest.skip(f"{FMU_PATH} does not exist yet (build it with `kaxan build`)")
    runner = FmuRunner(FMU_PATH)
    yield runner
    runner.session.close()


def closed_loop(fmu: FmuRunner, params: dict, stop_time: float, step: float, controller):
    """Run the FMU with inputs chosen each step by ``controller(k, outputs) -> dict`` (the
    runner's situation: react to what the model did); returns arrays per output name."""
    n = int(round(stop_time / step))
    start = {name: (bool(v) if fmu.vars[name].type == "Boolean" else float(v))
             for name, v in params.items() if name in fmu.vars}
    u = inputs_at(controller(0, None), 0)
    fmu.session.reset({**start, **u})
    rows = [fmu.read_outputs()]
    for k in range(n):
        y = dict(zip(rm.OUTPUT_NAMES, rows[-1]))
        u = inputs_at(controller(k, y), 0)
        fmu.set_inputs([u[name] for name in rm.INPUT_NAMES])
        fmu.session.step(step)
        rows.append(fmu.read_outputs())
    return output_arrays(rows, step)


def kinetic_energy(model: KaxanReference, res: dict) -> np.ndarray:
    nu = np.column_stack([res[n] for n in rm.NU_NAMES])
    return 0.5 * np.einsum("ti,ij,tj->t", nu, model.M, nu)


# ---------------------------------------------------------------------------------------------
# faults: FMU == independent reference, and the physical effect
# ---------------------------------------------------------------------------------------------
FAULT_CASES = {
    # name: (parameters, inputs per 0.02 s step (list: last one held), stop time of the FMU run;
    # the reference follows the first REFERENCE_TIME seconds)
    "efficiency": ({}, [{"V1_cmd": 3.0, "V2_cmd": 3.0, "thruster1_efficiency": 0.5}], 6.0),
    "reversed": ({}, [{"V1_cmd": 3.0, "V2_cmd": 3.0, "thruster2_reversed": True}], 6.0),
    "stuck": ({}, [{"V1_cmd": 4.0, "V2_cmd": 1.0, "heading_hold": True}] * 100
              + [{"V1_cmd": 4.0, "V2_cmd": 1.0, "heading_hold": True, "thruster3_stuck": True}], 6.0),
    "depth_bias": ({}, [{"depth_hold": True, "depth_ref": 3.0, "depth_bias": 0.5}], 20.0),
    "heading_bias": ({}, [{"heading_hold": True, "heading_ref": 0.0,
                           "heading_bias": math.radians(10.0)}], 40.0),
    "external_loads": ({}, [{"attach_Fx": -20.0, "attach_Fz": 15.0, "tau_ext_Y": 8.0,
                             "tau_ext_N": -3.0, "depth_hold": True, "depth_ref": 2.0}], 6.0),
}


REFERENCE_TIME = 4.0


@pytest.fixture(scope="module")
def fault_runs(fmu):
    runs = {}
    for name, (params, inputs, stop) in FAULT_CASES.items():
        p = {**fmu.defaults, **params}
        runs[name] = (fmu.run(p, inputs, stop, 0.02),
                      simulate(KaxanReference(p), inputs, REFERENCE_TIME, 0.02, rtol=1e-9, atol=1e-9))
    return runs


@pytest.mark.slow
@pytest.mark.parametrize("name", list(FAULT_CASES))
def test_fault_response_matches_the_reference(fault_runs, name):
    res, ref = fault_runs[name]
    n = len(ref["time"])
    for out in (rm.ETA_NAMES + rm.NU_NAMES + ("F1", "F2", "F3", "F4", "V1", "V2", "V3", "V4")
                + rm.ATTACHMENT_NAMES):
        scale = max(np.abs(ref[out]).max(), 1e-2)
        assert np.abs(res[out][:n] - ref[out]).max() / scale < 2e-4, (name, out)


@pytest.mark.slow
def test_efficiency_scales_the_thrust(fault_runs):
    res, _ = fault_runs["efficiency"]
    assert res["F1"][-1] == pytest.approx(0.5 * rm.thrust_520(3.0), rel=1e-9)
    assert res["F2"][-1] == pytest.approx(rm.thrust_520(3.0), rel=1e-9)
    # thesis matrix_f_2_tau row 6: N = 0.175 F1 - 0.215 F2, so the weaker port thruster turns
    # the bow to port faster than the healthy pair does
    assert res["tau_N"][-1] == pytest.approx(0.175 * res["F1"][-1] - 0.215 * res["F2"][-1], rel=1e-9)
    assert res["r"][-1] < 0.0


@pytest.mark.slow
def test_reversed_thruster_pushes_the_other_way(fault_runs):
    res, _ = fault_runs["reversed"]
    assert res["V2"][-1] == pytest.approx(-3.0)
    assert res["F2"][-1] == pytest.approx(rm.thrust_520(-3.0), rel=1e-9)
    assert res["F2"][-1] < 0.0 < res["F1"][-1]


@pytest.mark.slow
def test_stuck_thruster_keeps_its_last_command(fault_runs):
    res, _ = fault_runs["stuck"]
    t = res["time"]
    before = res["V3"][(t > 1.9) & (t <= 2.0)]
    after = res["V3"][t > 2.1]
    assert np.ptp(res["V3"][(t > 0.5) & (t <= 2.0)]) > 0.05      # the heading PID was working
    assert np.ptp(after) < 1e-6                                   # then the thruster froze
    assert after[0] == pytest.approx(before[-1], abs=0.05)        # at about its last command


@pytest.mark.slow
def test_depth_bias_is_seen_by_the_pid_not_by_the_plant(fault_runs):
    res, _ = fault_runs["depth_bias"]
    # the PID holds the biased measurement z + 0.5 at 3 m, so the vehicle sits at 2.5 m
    assert res["z"][-1] == pytest.approx(2.5, abs=0.02)


@pytest.mark.slow
def test_heading_bias_turns_the_held_heading(fault_runs):
    res, _ = fault_runs["heading_bias"]
    # within the heading hold's accuracy with thruster 3's dead band (the reference agrees exactly)
    assert math.degrees(res["psi"][-1]) == pytest.approx(-10.0, abs=0.5)


# ---------------------------------------------------------------------------------------------
# seabed
# ---------------------------------------------------------------------------------------------
SEABED = 6.0


def test_landing_at_0_2_m_s_settles_without_bouncing_or_gaining_energy(fmu):
    """Descend at 0.2 m/s (the pilot holds the heave speed with V4), cut the vertical thrust at
    the first contact: the vehicle must not bounce away (restitution < 0.1), penetrate only
    millimetres and never have more kinetic plus contact energy than it landed with."""
    p = {**fmu.defaults, "seabed_depth": SEABED, "z_start": SEABED - 3.0}
    touched = []
    integral = [0.0]

    def pilot(k, y):                       # a PI pilot holding the sink rate at 0.2 m/s
        if y is not None and y["seabed_contact"] > 0.5 and not touched:
            touched.append(k)
        if touched:
            return {"V4_cmd": 0.0}
        error = 0.2 - (0.0 if y is None else y["w"])
        integral[0] += 5.0 * error * NORMAL_STEP
        return {"V4_cmd": float(np.clip(integral[0] + 20.0 * error, 0.0, 5.0))}

    res = closed_loop(fmu, p, 40.0, NORMAL_STEP, pilot)
    k = touched[0]                                             # outputs k: first contact seen
    w_touch = res["w"][k - 1]
    assert 0.19 < w_touch < 0.21, w_touch                      # it was a 0.2 m/s landing
    after = slice(k, None)
    penetration = -res["altitude"][after].min()
    rebound = -res["w"][after].min()                           # upward speed after touch-down
    print(f"landing at {w_touch:.3f} m/s: penetration {penetration * 1e3:.2f} mm, "
          f"rebound {rebound:.4f} m/s, highest {res['altitude'][after].max() * 1e3:.2f} mm")
    assert penetration < 0.005                                 # < 5 mm
    assert rebound < 0.1 * w_touch                             # restitution < 0.1: no bounce away
    model = KaxanReference(p)
    stiffness = p["contact_stiffness"]
    spring = 4 * 0.5 * stiffness * np.maximum(-res["altitude"], 0.0) ** 2   # four lower corners
    energy = kinetic_energy(model, res) + spring
    assert energy[after].max() <= energy[k] * (1 + 1e-6)
    assert abs(res["w"][-1]) < 1e-3 and res["altitude"][-1] > -0.001


def test_resting_on_the_bottom_is_stable_for_300_s_at_16_ms(fmu):
    """Depth hold asks for 1 m below the seabed: the PID saturates at +5 V and presses the
    vehicle on the bottom for 300 s; it must stay put (no creeping, no oscillation)."""
    p = {**fmu.defaults, "seabed_depth": SEABED, "z_start": SEABED - 0.3}
    inputs = {"depth_hold": True, "depth_ref": SEABED + 1.0, "heading_hold": True}
    res = fmu.run(p, inputs, 300.0, NORMAL_STEP)
    rest = res["time"] > 60.0
    penetration = -res["altitude"][rest]
    print(f"resting under {res['seabed_force'][rest].mean():.1f} N: penetration "
          f"{penetration.mean() * 1e3:.3f} mm, drift {np.ptp(res['x'][rest]) * 1e3:.3f} mm")
    assert res["V4"][rest].min() == pytest.approx(5.0)          # pressed at full thrust
    assert 0.0 < penetration.min() and penetration.max() < 0.001   # < 1 mm under 94 N
    # the contact holds heave, roll and pitch still; the heading PID may nudge the vehicle
    # when its integral pushes thruster 3 through the dead band, and regularised friction lets
    # that sideways load creep, by millimetres
    for name in ("w", "p", "q"):
        assert np.abs(res[name][rest]).max() < 1e-5, name
    assert np.ptp(res["x"][rest]) < 2e-3 and np.ptp(res["y"][rest]) < 2e-3


def test_diving_into_the_seabed_at_full_thrust_does_not_go_through(fmu):
    p = {**fmu.defaults, "seabed_depth": SEABED}
    res = fmu.run(p, {"depth_hold": True, "depth_ref": 20.0}, 30.0, NORMAL_STEP)
    k = int(np.argmax(res["seabed_contact"] > 0.5))
    print(f"impact at {res['w'][k - 1]:.2f} m/s: penetration {-res['altitude'].min() * 1e3:.1f} mm")
    assert res["w"][k - 1] > 0.9                                # a hard, fast impact
    assert -res["altitude"].min() < 0.02                        # < 2 cm
    assert res["z"].max() < SEABED - 0.25 + 0.02                # the box stays above the bottom


@pytest.mark.slow
def test_seabed_landing_matches_the_reference(fmu):
    p = {**fmu.defaults, "seabed_depth": SEABED, "z_start": SEABED - 0.5,
         "seabed_slope": 0.15, "seabed_slope_direction": 0.5, "seabed_friction": 0.0}
    inputs = [{"V4_cmd": 3.0}] * 100 + [{"V4_cmd": 1.0}]
    res = fmu.run(p, inputs, 5.0, 0.02)
    ref = simulate(KaxanReference(p), inputs, 5.0, 0.02, rtol=1e-9, atol=1e-9)
    assert res["seabed_contact"].max() == 1.0
    for out in ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "altitude", "seabed_force"):
        scale = max(np.abs(ref[out]).max(), 1e-2)
        assert np.abs(res[out] - ref[out]).max() / scale < 1e-3, out
    # frictionless and pressed on a slope, the vehicle slides downhill (north-east here)
    assert res["x"][-1] > 0.05 and res["y"][-1] > 0.02


# ---------------------------------------------------------------------------------------------
# platform legs
# ---------------------------------------------------------------------------------------------
def test_hitting_a_leg_at_0_5_m_s_stops_the_rov_without_tunnelling(fmu):
    """Accelerate towards the first leg with the bow on it (the pilot steers the heading set-point
    at the leg), coast the last few centimetres, hit it at about 0.5 m/s (16 ms steps): the
    vehicle stops, rebounds slowly, penetrates a few centimetres at most, never gets past it."""
    leg_x, leg_y, radius = LEG
    p = {**fmu.defaults, "platform": 1.0, "x_start": leg_x - 3.2, "y_start": leg_y,
         "z_start": 5.0}
    state = {"coast": False}

    def pilot(k, y):
        if y is not None and y["structure_clearance"] < 0.03:
            state["coast"] = True
        v = 0.0 if state["coast"] else 5.0 if k < 60 else 3.05
        aim = 0.0 if y is None else math.atan2(leg_y - y["y"], leg_x - y["x"])
        return {"V1_cmd": v, "V2_cmd": v, "depth_hold": True, "depth_ref": 5.0,
                "heading_hold": True, "heading_ref": aim}

    res = closed_loop(fmu, p, 14.0, NORMAL_STEP, pilot)
    k = int(np.argmax(res["structure_contact"] > 0.5))
    u_hit = res["u"][k - 1]
    t_hit = res["time"][k]
    print(f"leg hit at {u_hit:.3f} m/s: penetration {-res['structure_clearance'].min() * 1e3:.1f} mm")
    assert 0.45 < u_hit < 0.6, u_hit
    assert -res["structure_clearance"].min() < 0.05
    # never through the leg: its axis stays at least radius + half beam (the box outline's
    # nearest extent) from the vehicle's centre
    assert np.hypot(leg_x - res["x"], leg_y - res["y"]).min() > radius + 0.325 - 0.05
    after = res["u"][res["time"] > t_hit + 0.5]
    assert after.max() < 0.02                                   # no longer moving on
    assert -after.min() < 0.15 * u_hit                          # rebound: restitution < 0.15


def test_pushing_into_a_leg_does_not_tunnel(fmu):
    """Keep pushing at 0.6 m/s cruise thrust into the leg for 20 s: the vehicle may slide round
    the leg, but the leg never gets inside its outline."""
    leg_x, leg_y, radius = LEG
    p = {**fmu.defaults, "platform": 1.0, "x_start": leg_x - 2.0, "y_start": leg_y, "z_start": 5.0}
    inputs = {"V1_cmd": 3.5, "V2_cmd": 3.5, "depth_hold": True, "depth_ref": 5.0, "heading_hold": True}
    res = fmu.run(p, inputs, 20.0, NORMAL_STEP)
    assert (res["structure_contact"] > 0.5).sum() * NORMAL_STEP > 1.0   # pushed on it for > 1 s
    assert res["structure_clearance"].min() > -0.05
    assert np.hypot(leg_x - res["x"], leg_y - res["y"]).min() > radius + 0.325 - 0.05


def test_without_the_platform_the_legs_are_not_there(fmu):
    leg_x, leg_y, _ = LEG
    p = {**fmu.defaults, "x_start": leg_x - 2.0, "y_start": leg_y, "z_start": 5.0}
    res = fmu.run(p, {"V1_cmd": 4.0, "V2_cmd": 4.0, "heading_hold": True}, 10.0, 0.02)
    assert res["structure_force"].max() == 0.0 and res["structure_clearance"][-1] == 1e6
    assert res["x"][-1] > leg_x + 1.0                            # flew straight through


def test_external_surge_force_gives_the_drag_limited_speed(fmu):
    """A constant body-frame surge force X: the terminal speed solves X = -X_u u - X_uu u^2
    (thesis §2.3.3 damping), independently of how the load enters eq. 2.18."""
    p = fmu.defaults
    X = 20.0
    res = fmu.run(p, {"tau_ext_X": X, "depth_hold": True}, 60.0, 0.05)
    a, b = -p["X_uu"], -p["X_u"]
    u_terminal = (-b + math.sqrt(b * b + 4 * a * X)) / (2 * a)
    assert res["u"][-1] == pytest.approx(u_terminal, rel=1e-3)
