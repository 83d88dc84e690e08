"""Independent pure-numpy reference of the KAXAN ROV model (thesis eq. 2.18, fmus/KaxanROV.md).

Usage::

    from kaxan.runner.thesis.reference_model import KaxanReference, RK4Stepper, simulate
    model = KaxanReference(parameters_from_fmu("fmus/KaxanROV.fmu"))
    res = simulate(model, {"V1_cmd": 2.5, "V2_cmd": 2.5}, stop_time=10.0, step_size=0.01)
    res["z"][-1]

    stepper = RK4Stepper(model, step_size=0.01, substeps=1)   # `kaxan bench` baseline
    for k in range(1000):
        stepper.do_step({"V1_cmd": 2.5})
    stepper.outputs()["x"]

This module is written from the thesis text (Cruz, "Training platform for the KAXAN ROV",
ch. 2, sec. 3.5, 3.6.3-3.6.5, appendix E) and the model description now in fmus/KaxanROV.md only, as the independent
reference the Modelica model (fmus/KaxanROV.fmu) is verified against, and as the speed baseline
of ``kaxan bench``.  Names follow Fossen's PythonVehicleSimulator (eta, nu, nu_r, tau, MRB, MA,
CRB, Smtrx, Rzyx, Tzyx, gvect, ssa, sat).  "Fossen (2011)" is the Handbook of Marine Craft
Hydrodynamics and Motion Control.

Model (thesis eq. 2.18, 2.9)::

    M nu_dot + C_RB(nu) nu + C_A(nu_r) nu_r + D(nu_r) nu_r + g(eta) = tau,   eta_dot = J(eta) nu

* M = M_RB + M_A, M_RB thesis eq. 2.11 with I_0 = diag(Ix, Iy, Iz), M_A = -diag(X_udot, ...)
  (thesis sec. 2.3.5).
* C_RB(nu), C_A(nu_r): Kirchhoff (skew-symmetric) parametrisation of M_RB and M_A
  (Fossen 2011, ch. 3.3 "Theorem 3.2" for C_RB and ch. 6.3 for C_A; thesis sec. 2.3.2 and the
  C_A matrix of sec. 2.3.5).
  The thesis appendix E.1 C_RB (not skew-symmetric) is available as :func:`CRB_thesis_E1`
  for the energy test only.
* D(nu_r) = -diag(X_u + X_uu |u_r|, ..., N_r + N_rr |r_r|) (thesis sec. 2.3.5).
* g(eta): general restoring vector, thesis eq. 2.16 in Fossen's vector form
  (see :func:`gvect` for the sign of the x_G term in row 5).
* nu_c = [J1(eta2)^T nu_c^E; 0] with nu_c^E = V_c [c(alpha)c(beta), s(beta), s(alpha)c(beta)]
  (thesis sec. 2.4, eq. 2.19), nu_r = nu - nu_c.
* tau = B F (thesis eq. 2.17), column i = [d_i; r_i x d_i].
* Thrusters: Tecnadyne 520 (1, 2) and 540 (3, 4), thesis eq. 3.13 and the sec. 3.5 Matlab
  code, with saturation to +-5 V, dead band |V| < 0.75 V and an optional first-order lag;
  a thruster with a narrower dead band d (``thrusterN_deadband``) reads the curve at
  V + sign(V)(0.75 - d), clamped to +-5 V (fmus/KaxanROV.md).
* Two PIDs (depth -> thruster 4, heading -> thruster 3) exactly as fmus/KaxanROV.md: derivative on the
  filtered measurement, conditional-integration anti-windup with its smooth switch (switched off
  by pid_antiwindup = 0, the thesis' plain integral), bumpless transfer, heading wrap.
* Contact (the thesis' future work, sec. 6.3; fmus/KaxanROV.md "Contact"): penalty forces of the
  bounding box's eight corners on an inclined seabed plane and of the box outline on vertical
  cylinders (the platform's legs), f_n = max(0, k d + c min(1, d/d_r) d_dot) with regularised
  Coulomb friction -mu f_n v_t / sqrt(|v_t|^2 + v_s^2).
* Faults (fmus/KaxanROV.md "Faults"): per-thruster efficiency (thrust x 0..1), stuck (keeps the
  command, a state following it with 20 ms while healthy), reversed (command x -1); depth and
  heading sensor biases seen by the PIDs only.

Readings of the thesis / fmus/KaxanROV.md where the text leaves room (the FMU agrees with all of them):

* M_RB is built from the block form of eq. 2.11; the printed matrix has +m x_G at (3, 5), the
  block form (and symmetry) gives -m x_G.
* Thruster lag states start at F = 0; with thruster_T = 0 the force is the static curve.
* With a hold on and Ki == 0 the bleed -I/pid_Ttrack applies in both anti-windup branches; with
  the hold off the tracking target is the saturated operator voltage clamp(V_cmd, -5, 5).

State vector layout (``KaxanReference.n_states`` = 24)::

    x[0:6]   eta = (x, y, z, phi, theta, psi)         NED position / Euler angles
    x[6:12]  nu  = (u, v, w, p, q, r)                 body velocities
    x[12:16] F1..F4  thruster forces (lag states; constant and unused when thruster_T == 0)
    x[16]    depth PID integrator I_z      x[17]  depth measurement filter  z_f
    x[18]    heading PID integrator I_psi  x[19]  heading measurement filter psi_f
    x[20:24] commands held by thrusters 1..4 when they are stuck (fault)
"""
from __future__ import annotations

import math
from typing import Callable, Mapping

import numpy as np

# ---------------------------------------------------------------------------------------------
# FMI names (fmus/KaxanROV.md, "Interface")
# ---------------------------------------------------------------------------------------------
FAULT_INPUTS = (tuple(f"thruster{i}_efficiency" for i in range(1, 5))
                + tuple(f"thruster{i}_stuck" for i in range(1, 5))
                + tuple(f"thruster{i}_reversed" for i in range(1, 5))
                + ("depth_bias", "heading_bias"))
EXTERNAL_INPUTS = ("attach_Fx", "attach_Fy", "attach_Fz",
                   "tau_ext_X", "tau_ext_Y", "tau_ext_Z", "tau_ext_K", "tau_ext_M", "tau_ext_N")
INPUT_NAMES = ("V1_cmd", "V2_cmd", "V3_cmd", "V4_cmd", "depth_ref", "heading_ref",
               "depth_hold", "heading_hold", "current_speed", "current_alpha", "current_beta"
               ) + FAULT_INPUTS + EXTERNAL_INPUTS
BOOLEAN_INPUTS = (("depth_hold", "heading_hold") + tuple(f"thruster{i}_stuck" for i in range(1, 5))
                  + tuple(f"thruster{i}_reversed" for i in range(1, 5)))
CONTACT_NAMES = ("altitude", "seabed_force", "seabed_contact",
                 "structure_clearance", "structure_force", "structure_contact")
ATTACHMENT_NAMES = ("attach_x", "attach_y", "attach_z", "attach_vx", "attach_vy", "attach_vz")
ETA_NAMES = ("x", "y", "z", "phi", "theta", "psi")
NU_NAMES = ("u", "v", "w", "p", "q", "r")
NU_DOT_NAMES = tuple(n + "_dot" for n in NU_NAMES)
TAU_NAMES = ("tau_X", "tau_Y", "tau_Z", "tau_K", "tau_M", "tau_N")
OUTPUT_NAMES = (ETA_NAMES + NU_NAMES + NU_DOT_NAMES + TAU_NAMES
                + ("F1", "F2", "F3", "F4", "V1", "V2", "V3", "V4") + CONTACT_NAMES + ATTACHMENT_NAMES)

# Default parameter values.  The thesis does not print KAXAN's numeric hydrodynamic
# parameters (it only says they were "already calculated at the institute"), so the
# physical values below are plausible placeholders for a 108 kg, 1.1 x 0.65 x 0.5 m box-like
# vehicle (thesis sec. 2.5).  For verification always use the FMU's own defaults:
# ``parameters_from_fmu("fmus/KaxanROV.fmu")``.  PID gains are the thesis defaults
# (sec. 3.6.1: depth Kp=65 Ki=0 Kd=30, heading Kp=250 Ki=300 Kd=50); thruster positions are
# the values that reproduce matrix_f_2_tau (sec. 3.6.3).
DEFAULT_PARAMETERS: dict[str, float] = {
    "m": 108.0, "Ix": 6.05, "Iy": 13.1, "Iz": 14.7,
    "xG": 0.0, "yG": 0.0, "zG": 0.0, "xB": 0.0, "yB": 0.0, "zB": -0.05,
    "rho": 1025.0, "volume": 108.0 / 1025.0, "g": 9.81,
    "X_udot": -30.0, "Y_vdot": -60.0, "Z_wdot": -80.0,
    "K_pdot": -3.0, "M_qdot": -6.0, "N_rdot": -6.0,
    "X_u": -20.0, "Y_v": -40.0, "Z_w": -50.0, "K_p": -10.0, "M_q": -15.0, "N_r": -15.0,
    "X_uu": -50.0, "Y_vv": -100.0, "Z_ww": -120.0, "K_pp": -5.0, "M_qq": -10.0, "N_rr": -10.0,
    "depth_Kp": 65.0, "depth_Ki": 0.0, "depth_Kd": 30.0,
    "heading_Kp": 250.0, "heading_Ki": 300.0, "heading_Kd": 50.0,
    "pid_Tf": 0.05, "pid_Ttrack": 0.5, "pid_umax": 5.0, "pid_antiwindup": 1.0, "thruster_T": 0.0,
    "thruster1_deadband": 0.75, "thruster2_deadband": 0.75,
    "thruster3_deadband": 0.75, "thruster4_deadband": 0.75,
    "x_start": 0.0, "y_start": 0.0, "z_start": 0.0,
    "phi_start": 0.0, "theta_start": 0.0, "psi_start": 0.0,
    "r1x": -0.45, "r1y": -0.175, "r1z": -0.1,
    "r2x": -0.45, "r2y": 0.215, "r2z": -0.1,
    "r3x": 0.135, "r3y": 0.0, "r3z": 0.07,
    "r4x": -0.022, "r4y": 0.02, "r4z": 0.0,
    # contact: bounding box 1.1 x 0.65 x 0.5 m (thesis sec. 2.5) against the seabed and legs
    "seabed_depth": 30.0, "seabed_slope": 0.0, "seabed_slope_direction": 0.0,
    "platform": 0.0, "platform_x": 20.0, "platform_y": 8.0,
    **{f"leg_x[{j}]": dx for j, dx in enumerate((-6.0, 6.0, 6.0, -6.0), start=1)},
    **{f"leg_y[{j}]": dy for j, dy in enumerate((-6.0, -6.0, 6.0, 6.0), start=1)},
    **{f"leg_radius[{j}]": 0.6 for j in range(1, 5)},
    "contact_stiffness": 5e4, "seabed_damping": 6000.0, "structure_damping": 12000.0,
    "seabed_friction": 0.5, "structure_friction": 0.3,
    # external loads: an umbilical's attachment point, body frame (fmus/KaxanROV.md)
    "attach_rx": -0.3, "attach_ry": 0.0, "attach_rz": -0.25,
}
BOX = (1.1, 0.65, 0.5)          # [m] length, beam, height of the bounding box (thesis sec. 2.5)
CONTACT_RAMP = 2e-4             # [m] penetration over which the contact damping engages
SLIP_VELOCITY = 0.02            # [m/s] friction regularisation
FAULT_HOLD_TIME = 0.02          # [s] a healthy thruster's held command follows the command
NO_STRUCTURE = 1e6              # [m] structure_clearance without the platform
PARAMETER_NAMES = tuple(DEFAULT_PARAMETERS)

DEFAULT_INPUTS: dict[str, float] = {name: 0.0 for name in INPUT_NAMES}
DEFAULT_INPUTS.update({f"thruster{i}_efficiency": 1.0 for i in range(1, 5)})

# Thruster directions d_i (fixed), eq. 2.17.
THRUSTER_DIRECTIONS = np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0],
                                [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
V_SATURATION = 5.0   # [V] control voltage range of both Tecnadyne models (sec. 3.5.1)
WINDUP_BAND = 0.05   # [V] past the PID limit over which the anti-windup hold fades in (fmus/KaxanROV.md)
V_DEADBAND = 0.75    # [V] below this |V| the thrusters give no thrust (tables 3.16-3.20)

# State indices
N_STATES = 24
ETA = slice(0, 6)
NU = slice(6, 12)
FORCES = slice(12, 16)
I_DEPTH, YF_DEPTH, I_HEADING, YF_HEADING = 16, 17, 18, 19
HELD = slice(20, 24)


# ---------------------------------------------------------------------------------------------
# Parameters
# ---------------------------------------------------------------------------------------------
def make_parameters(overrides: Mapping[str, float] | None = None,
                    base: Mapping[str, float] | None = None) -> dict[str, float]:
    """Return a full parameter dict: ``base`` (default DEFAULT_PARAMETERS) updated by overrides.

    Raises KeyError naming any override that is not a KaxanROV.fmu parameter name.
    """
    params = dict(DEFAULT_PARAMETERS if base is None else base)
    for name in DEFAULT_PARAMETERS:
        params.setdefault(name, DEFAULT_PARAMETERS[name])
    for name, value in (overrides or {}).items():
        if name not in DEFAULT_PARAMETERS:
            raise KeyError(f"unknown KAXAN parameter {name!r} (known: {', '.join(PARAMETER_NAMES)})")
        params[name] = float(value)
    return params


def parameters_from_fmu(filename: str, overrides: Mapping[str, float] | None = None
                        ) -> dict[str, float]:
    """Read the parameter start values of an FMU (fmpy.read_model_description) for the KaxanROV.fmu parameter names.

    Names the FMU does not declare keep DEFAULT_PARAMETERS; ``overrides`` are applied last.
    """
    from fmpy import read_model_description

    md = read_model_description(filename)
    base = dict(DEFAULT_PARAMETERS)
    for var in md.modelVariables:
        if var.name in base and var.start is not None:
            start = {"true": 1.0, "false": 0.0}.get(str(var.start), var.start)  # Boolean starts
            try:
                base[var.name] = float(start)
            except ValueError as exc:
                raise ValueError(f"{filename}: parameter {var.name} has non-numeric start "
                                 f"{var.start!r}") from exc
    return make_parameters(overrides, base)


# ---------------------------------------------------------------------------------------------
# Kinematics and matrix helpers (Fossen's names)
# ---------------------------------------------------------------------------------------------
def Smtrx(a) -> np.ndarray:
    """S = Smtrx(a): skew-symmetric cross-product matrix, S(a) b = a x b (thesis eq. 2.12)."""
    return np.array([[0.0, -a[2], a[1]],
                     [a[2], 0.0, -a[0]],
                     [-a[1], a[0], 0.0]])


def Rzyx(phi: float, theta: float, psi: float) -> np.ndarray:
    """R = Rzyx(phi, theta, psi): J1(eta2) body -> NED rotation (thesis eq. 2.4)."""
    cphi, sphi = math.cos(phi), math.sin(phi)
    cth, sth = math.cos(theta), math.sin(theta)
    cpsi, spsi = math.cos(psi), math.sin(psi)
    return np.array([
        [cpsi * cth, -spsi * cphi + cpsi * sth * sphi, spsi * sphi + cpsi * cphi * sth],
        [spsi * cth, cpsi * cphi + sphi * sth * spsi, -cpsi * sphi + sth * spsi * cphi],
        [-sth, cth * sphi, cth * cphi]])


def Tzyx(phi: float, theta: float) -> np.ndarray:
    """T = Tzyx(phi, theta): J2(eta2), Euler-angle rates from body rates (thesis eq. 2.8).

    Singular at theta = +-90 deg (thesis sec. 2.2); raises ValueError there.
    """
    cth = math.cos(theta)
    if abs(cth) < 1e-9:
        raise ValueError(f"Tzyx: theta = {theta} rad is the Euler-angle singularity (eq. 2.8)")
    cphi, sphi, tth = math.cos(phi), math.sin(phi), math.tan(theta)
    return np.array([[1.0, sphi * tth, cphi * tth],
                     [0.0, cphi, -sphi],
                     [0.0, sphi / cth, cphi / cth]])


def Jeta(eta) -> np.ndarray:
    """J = Jeta(eta): 6x6 block-diagonal diag(J1, J2) of thesis eq. 2.9."""
    J = np.zeros((6, 6))
    J[0:3, 0:3] = Rzyx(eta[3], eta[4], eta[5])
    J[3:6, 3:6] = Tzyx(eta[3], eta[4])
    return J


def ssa(angle):
    """ssa(angle): smallest signed angle atan2(sin a, cos a), in [-pi, pi] (heading wrap)."""
    return np.arctan2(np.sin(angle), np.cos(angle)) if np.ndim(angle) else \
        math.atan2(math.sin(angle), math.cos(angle))


def sat(x: float, x_max: float) -> float:
    """sat(x, x_max): clamp x to [-x_max, x_max]."""
    return -x_max if x < -x_max else (x_max if x > x_max else x)


def smooth_step(x: float) -> float:
    """0 for x <= 0, 1 for x >= 1, the C1 cubic 3x^2 - 2x^3 in between."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    return x * x * (3.0 - 2.0 * x)


def m2c(M: np.ndarray, nu) -> np.ndarray:
    """C = m2c(M, nu): Kirchhoff skew-symmetric Coriolis-centripetal matrix of a 6x6 inertia M.

    C = [[0, -S(M11 nu1 + M12 nu2)], [-S(M11 nu1 + M12 nu2), -S(M21 nu1 + M22 nu2)]]
    (Fossen 2011 ch. 3.3 for M_RB, ch. 6.3 for M_A; thesis sec. 2.3.2).  C = -C^T, so
    nu^T C nu = 0 for every nu (no energy is created or destroyed by Coriolis forces).
    """
    M = 0.5 * (M + M.T)
    nu1, nu2 = np.asarray(nu[0:3], float), np.asarray(nu[3:6], float)
    a = M[0:3, 0:3] @ nu1 + M[0:3, 3:6] @ nu2
    b = M[3:6, 0:3] @ nu1 + M[3:6, 3:6] @ nu2
    C = np.zeros((6, 6))
    C[0:3, 3:6] = -Smtrx(a)
    C[3:6, 0:3] = -Smtrx(a)
    C[3:6, 3:6] = -Smtrx(b)
    return C


def _kirchhoff_times(M_sym: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """m2c(M, nu) @ nu without forming the matrix (M_sym symmetric):

    with [a; b] = M nu:  C(nu) nu = [-(a x nu2); -(a x nu1) - (b x nu2)].
    """
    a1, a2, a3, b1, b2, b3 = (M_sym @ nu).tolist()
    u, v, w, p, q, r = nu.tolist()
    return np.array([a3 * q - a2 * r, a1 * r - a3 * p, a2 * p - a1 * q,
                     a3 * v - a2 * w + b3 * q - b2 * r,
                     a1 * w - a3 * u + b1 * r - b3 * p,
                     a2 * u - a1 * v + b2 * p - b1 * q])


def CRB_thesis_E1(nu, m: float, Ix: float, Iy: float, Iz: float) -> np.ndarray:
    """C_RB exactly as printed in thesis appendix E.1 (fill_matrix_c), r_G = 0.

    Its lower-right block is symmetric, not skew-symmetric (Fossen's is -S(I0 nu2)), so it
    does not conserve kinetic energy; used only by the energy-balance test to show that.
    (The listing's ``-m*Ww`` is read as ``-m*ww``.)
    """
    u, v, w, p, q, r = (float(c) for c in nu)
    return np.array([[0, 0, 0, 0, m * w, -m * v],
                     [0, 0, 0, -m * w, 0, m * u],
                     [0, 0, 0, m * v, -m * u, 0],
                     [0, m * w, -m * v, 0, -Iz * r, -Iy * q],
                     [-m * w, 0, m * u, -Iz * r, 0, -Ix * p],
                     [m * v, -m * u, 0, -Iy * q, -Ix * p, 0]], dtype=float)


def gvect(W: float, B: float, theta: float, phi: float, r_bg, r_bb) -> np.ndarray:
    """g = gvect(W, B, theta, phi, r_bg, r_bb): restoring forces and moments (thesis eq. 2.16).

    Vector form g = -[f_G + f_B; r_G x f_G + r_B x f_B] with f_G = J1^T [0, 0, W] and
    f_B = -J1^T [0, 0, B] (buoyancy points up, NED z down; Fossen 2011 ch. 4.1).  This equals the
    printed eq. 2.16 in rows 1-4 and 6; in row 5 it gives
    ``(zG W - zB B) s(theta) + (xG W - xB B) c(theta) c(phi)`` (the printed eq. 2.16 has a minus
    before the x term; the thesis' own W = B special case just below eq. 2.16, and Fossen,
    have the plus used here).
    """
    sth, cth = math.sin(theta), math.cos(theta)
    sphi, cphi = math.sin(phi), math.cos(phi)
    xg, yg, zg = r_bg
    xb, yb, zb = r_bb
    return np.array([
        (W - B) * sth,
        -(W - B) * cth * sphi,
        -(W - B) * cth * cphi,
        -(yg * W - yb * B) * cth * cphi + (zg * W - zb * B) * cth * sphi,
        (zg * W - zb * B) * sth + (xg * W - xb * B) * cth * cphi,
        -(xg * W - xb * B) * cth * sphi - (yg * W - yb * B) * sth])


def current_velocity_ned(V_c: float, alpha: float, beta: float) -> np.ndarray:
    """nu_c^E = V_c [cos(alpha) cos(beta), sin(beta), sin(alpha) cos(beta)] (thesis sec. 2.4)."""
    return V_c * np.array([math.cos(alpha) * math.cos(beta), math.sin(beta),
                           math.sin(alpha) * math.cos(beta)])


def allocation_matrix(positions, directions=THRUSTER_DIRECTIONS) -> np.ndarray:
    """B = allocation_matrix(r, d): 6x4 thrust allocation of thesis eq. 2.17, column i = [d_i; r_i x d_i]."""
    r = np.asarray(positions, float).reshape(4, 3)
    d = np.asarray(directions, float).reshape(4, 3)
    return np.vstack([d.T, np.cross(r, d).T])


# ---------------------------------------------------------------------------------------------
# Thrusters (thesis sec. 3.5)
# ---------------------------------------------------------------------------------------------
P5_520 = (0.3529, -4.8631, 25.1635, -53.5595, 50.0067, -16.4616)   # eq. 3.13, highest power first


def p5_520(v: float) -> float:
    """Thesis eq. 3.13: Tecnadyne 520 forward thrust [N] for control voltage v [V] (Horner form)."""
    f = 0.0
    for c in P5_520:
        f = f * v + c
    return f


def _t520_backward(v: float) -> float:
    """Thesis sec. 3.5.1 Matlab code (520 backward) on v = -V >= 0.75; returns sal >= 0."""
    if v < 1.77:
        return 2.17783 * (v - .75)
    if v < 2:
        return 4.91053 * (v - 1.77) + 2.22819
    if v < 2.14:
        return 9.99579 * (v - 2) + 3.34228
    if v <= 2.39:
        return 4.70093
    if v < 2.87:
        return 18.05209 * (v - 2.39) + 4.70093
    if v <= 3.12:
        return 13.38271
    if v < 4.36:
        return 17.89215 * (v - 3.12) + 13.38271
    return 34.29212 * (v - 4.36) + 35.62382


def _t540_forward(v: float) -> float:
    """Thesis sec. 3.5.2 Matlab code (540 forward) on v = V >= 0.75."""
    if v < 1.5:
        return 4.35168 * (v - .75)
    if v < 2:
        return 7.10521 * (v - 1.5) + 3.26376
    if v < 3.14:
        return 17.75749 * (v - 2) + 6.81636
    if v < 3.37:
        return 38.63767 * (v - 3.14) + 27.00411
    if v < 3.62:
        return 18.29152 * (v - 3.37) + 36.08408
    if v < 3.75:
        return 29.99730 * (v - 3.62) + 40.68596
    if v < 3.89:
        return 41.16006 * (v - 3.75) + 44.48222
    if v < 4.12:
        return 54.51030 * (v - 3.89) + 50.26699
    if v < 4.25:
        return 17.82614 * (v - 4.12) + 63.02336
    if v < 4.38:
        return 11.42990 * (v - 4.25) + 65.25945
    return 56.22027 * (v - 4.38) + 66.72333


def _t540_backward(v: float) -> float:
    """Thesis sec. 3.5.2 Matlab code (540 backward) on v = -V >= 0.75; returns sal >= 0."""
    if v < 1.74:
        return 4.69764 * (v - .75)
    if v < 2:
        return 8.58034 * (v - 1.74) + 4.66995
    if v < 2.13:
        return 17.29162 * (v - 2) + 6.86561
    if v < 2.63:
        return 9.23392 * (v - 2.13) + 9.16918
    if v < 2.87:
        return 18.84497 * (v - 2.63) + 13.76064
    if v < 3.88:
        return 35.60973 * (v - 2.87) + 18.33641
    if v < 4.13:
        return 50.75553 * (v - 3.88) + 54.23024
    if v < 4.38:
        return 21.64278 * (v - 4.13) + 66.72333
    if v < 4.64:
        return 52.36117 * (v - 4.38) + 72.13497
    return 13.96002 * (v - 4.64) + 85.69352


def thrust_520(V: float) -> float:
    """F = thrust_520(V): Tecnadyne 520 static thrust [N] for an applied voltage V [V].

    |V| < 0.75 -> 0 (dead band); V >= 0.75 -> eq. 3.13; V <= -0.75 -> -(sec. 3.5.1 code on -V).
    The caller saturates V to +-5 V first (see :func:`thrust_static`).
    """
    if V >= V_DEADBAND:
        return p5_520(V)
    if V <= -V_DEADBAND:
        return -_t520_backward(-V)
    return 0.0


def thrust_540(V: float) -> float:
    """F = thrust_540(V): Tecnadyne 540 static thrust [N] (sec. 3.5.2 forward/backward code, dead band)."""
    if V >= V_DEADBAND:
        return _t540_forward(V)
    if V <= -V_DEADBAND:
        return -_t540_backward(-V)
    return 0.0


THRUSTER_CURVES: tuple[Callable[[float], float], ...] = (thrust_520, thrust_520,
                                                         thrust_540, thrust_540)


def curve_voltage(V: float, dead_band: float = V_DEADBAND) -> float:
    """Voltage at which the datasheet curve is read for a thruster whose dead band is
    ``dead_band`` (fmus/KaxanROV.md, ``thrusterN_deadband``): 0 inside the dead band, else the
    curve shifted by V_DEADBAND - dead_band towards 0 V, clamped to the curve's +-5 V."""
    if abs(V) < dead_band:
        return 0.0
    return sat(V + math.copysign(V_DEADBAND - dead_band, V), V_SATURATION)


def thrust_static(i: int, V_cmd: float, dead_band: float = V_DEADBAND) -> float:
    """F_i = thrust_static(i, V_cmd): thruster i (0..3) thrust after +-5 V saturation, for a
    dead band ``dead_band`` (default: the datasheet's 0.75 V)."""
    return THRUSTER_CURVES[i](curve_voltage(sat(V_cmd, V_SATURATION), dead_band))


def thrust_curve(model: str, V) -> np.ndarray:
    """Vectorised thrust curve, model '520' or '540', voltages V already saturated or not."""
    f = {"520": thrust_520, "540": thrust_540}.get(str(model))
    if f is None:
        raise ValueError(f"thrust_curve: unknown thruster model {model!r} (use '520' or '540')")
    return np.array([f(sat(float(v), V_SATURATION)) for v in np.ravel(V)]).reshape(np.shape(V))


# ---------------------------------------------------------------------------------------------
# Contact (penalty forces, event-free)
# ---------------------------------------------------------------------------------------------
def box_corners(length: float, beam: float, height: float) -> np.ndarray:
    """(8, 3) corners of a box centred on the body origin, body frame."""
    return np.array([[sx * length / 2, sy * beam / 2, sz * height / 2]
                     for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])


def penalty_force(penetration: float, rate: float, k: float, c: float) -> float:
    """f_n = max(0, k d + c min(1, d/d_r) d_dot) for d > 0, else 0 (continuous at d = 0)."""
    if penetration <= 0.0:
        return 0.0
    return max(0.0, k * penetration + c * min(1.0, penetration / CONTACT_RAMP) * rate)


def friction_force(fn: float, v_t: np.ndarray, mu: float) -> np.ndarray:
    """Regularised Coulomb friction -mu f_n v_t / sqrt(|v_t|^2 + v_s^2)."""
    return -mu * fn * v_t / math.sqrt(float(v_t @ v_t) + SLIP_VELOCITY ** 2)


def seabed_loads(eta, nu, R, corners, depth, normal, k, c, mu):
    """(tau[6] body frame, altitude, sum of normal forces) of the box corners on the seabed plane
    through (0, 0, depth) with unit normal ``normal`` pointing into the ground (NED)."""
    points = np.asarray(eta[0:3]) + corners @ R.T                   # NED, one row per corner
    penetration = (points - np.array([0.0, 0.0, depth])) @ normal
    altitude = float(-penetration.max() / normal[2])
    tau = np.zeros(6)
    total = 0.0
    for i in np.flatnonzero(penetration > 0.0):                     # only corners in the ground
        r = corners[i]
        v = R @ (nu[0:3] + np.cross(nu[3:6], r))
        fn = penalty_force(float(penetration[i]), float(v @ normal), k, c)
        if fn > 0.0:
            v_t = v - (v @ normal) * normal
            fb = R.T @ (-fn * normal + friction_force(fn, v_t, mu))
            tau[0:3] += fb
            tau[3:6] += np.cross(r, fb)
            total += fn
    return tau, altitude, total


def cylinder_loads(eta, nu, R, half_length, half_beam, axes, radii, k, c, mu):
    """(tau[6], clearance, sum of normal forces) of vertical cylinders (axes (n, 2) NED x, y)
    against the outline of the box, taken in the body mid plane."""
    tau = np.zeros(6)
    total, clearance = 0.0, math.inf
    vertical = R[2, :]                                  # NED z in the body frame
    for (ax, ay), radius in zip(axes, radii):
        a = R.T @ np.array([ax - eta[0], ay - eta[1], 0.0])
        a = a - (a[2] / vertical[2]) * vertical         # along the axis to body z = 0
        cpt = np.array([min(half_length, max(-half_length, a[0])),
                        min(half_beam, max(-half_beam, a[1])), 0.0])
        s = a[0:2] - cpt[0:2]
        rho = math.sqrt(float(s @ s) + 1e-12)
        clearance = min(clearance, rho - radius)
        n = np.array([s[0] / rho, s[1] / rho, 0.0])
        vb = nu[0:3] + np.cross(nu[3:6], cpt)
        fn = penalty_force(radius - rho, float(vb @ n), k, c)
        if fn > 0.0:
            fb = -fn * n + friction_force(fn, vb - (vb @ n) * n, mu)
            tau[0:3] += fb
            tau[3:6] += np.cross(cpt, fb)
            total += fn
    return tau, clearance, total


# ---------------------------------------------------------------------------------------------
# The model
# ---------------------------------------------------------------------------------------------
_FAULT_NAMES = tuple((f"thruster{i}_stuck", f"thruster{i}_reversed", f"thruster{i}_efficiency")
                     for i in range(1, 5))


def _bool(value) -> bool:
    return bool(value > 0.5) if isinstance(value, (int, float, np.floating)) else bool(value)


class KaxanReference:
    """model = KaxanReference(params=None, crb="fossen"): KAXAN ROV, thesis eq. 2.18 as in fmus/KaxanROV.md.

    params: dict keyed by the FMI parameter names (missing names take DEFAULT_PARAMETERS);
    crb: "fossen" (Kirchhoff C_RB from M_RB, the model of fmus/KaxanROV.md) or "thesis_E1" (the
    appendix E.1 matrix, for the energy test only).
    Inputs are dicts keyed by the FMI input names; missing inputs default to 0 / false.
    """

    n_states = N_STATES

    def __init__(self, params: Mapping[str, float] | None = None, crb: str = "fossen"):
        p = make_parameters(params)
        if crb not in ("fossen", "thesis_E1"):
            raise ValueError(f"KaxanReference: crb must be 'fossen' or 'thesis_E1', not {crb!r}")
        for name in ("pid_Tf", "pid_Ttrack"):
            if not p[name] > 0.0:
                raise ValueError(f"KaxanReference: parameter {name} must be > 0, got {p[name]}")
        for i in range(1, 5):
            if not 0.0 <= p[f"thruster{i}_deadband"] <= V_DEADBAND:
                raise ValueError(f"KaxanReference: thruster{i}_deadband must be in [0, "
                                 f"{V_DEADBAND}], got {p[f'thruster{i}_deadband']}")
        if p["thruster_T"] < 0.0:
            raise ValueError(f"KaxanReference: thruster_T must be >= 0, got {p['thruster_T']}")
        self.params = p
        self.crb = crb
        m = p["m"]
        self.r_G = np.array([p["xG"], p["yG"], p["zG"]])
        self.r_B = np.array([p["xB"], p["yB"], p["zB"]])
        # M_RB, thesis eq. 2.11 (I_0 = diag(Ix, Iy, Iz), products of inertia 0)
        MRB = np.zeros((6, 6))
        MRB[0:3, 0:3] = m * np.eye(3)
        MRB[0:3, 3:6] = -m * Smtrx(self.r_G)
        MRB[3:6, 0:3] = m * Smtrx(self.r_G)
        MRB[3:6, 3:6] = np.diag([p["Ix"], p["Iy"], p["Iz"]])
        self.MRB = MRB
        # M_A, thesis sec. 2.3.5 (SNAME signs: derivatives negative -> M_A positive)
        self.MA = -np.diag([p["X_udot"], p["Y_vdot"], p["Z_wdot"],
                            p["K_pdot"], p["M_qdot"], p["N_rdot"]])
        self.M = self.MRB + self.MA
        self._MRB = 0.5 * (self.MRB + self.MRB.T)
        self._MA = 0.5 * (self.MA + self.MA.T)
        self.Minv = np.linalg.inv(self.M)
        self.D_lin = -np.array([p["X_u"], p["Y_v"], p["Z_w"], p["K_p"], p["M_q"], p["N_r"]])
        self.D_quad = -np.array([p["X_uu"], p["Y_vv"], p["Z_ww"], p["K_pp"], p["M_qq"], p["N_rr"]])
        self.W = m * p["g"]
        self.B_buoy = p["rho"] * p["g"] * p["volume"]
        self.thruster_positions = np.array([[p[f"r{i}{c}"] for c in "xyz"] for i in range(1, 5)])
        self.B = allocation_matrix(self.thruster_positions)
        self.corners = box_corners(*BOX)
        s, d = p["seabed_slope"], p["seabed_slope_direction"]
        self.seabed_normal = np.array([-math.sin(s) * math.cos(d), -math.sin(s) * math.sin(d), math.cos(s)])
        self.platform = _bool(p["platform"])
        self.leg_axes = np.array([[p["platform_x"] + p[f"leg_x[{j}]"], p["platform_y"] + p[f"leg_y[{j}]"]]
                                  for j in range(1, 5)])
        self.leg_radii = np.array([p[f"leg_radius[{j}]"] for j in range(1, 5)])
        self.attachment = np.array([p["attach_rx"], p["attach_ry"], p["attach_rz"]])

    @classmethod
    def from_fmu(cls, filename: str, overrides: Mapping[str, float] | None = None,
                 crb: str = "fossen") -> "KaxanReference":
        """model = KaxanReference.from_fmu("fmus/KaxanROV.fmu", {"thruster_T": 0.2}):
        parameters = the FMU's start values (parameters_from_fmu) updated by overrides."""
        return cls(parameters_from_fmu(filename, overrides), crb=crb)

    # -- model pieces --------------------------------------------------------------------------
    def CRB(self, nu) -> np.ndarray:
        """C_RB(nu): Kirchhoff form of M_RB, or thesis E.1 if crb == 'thesis_E1'."""
        if self.crb == "thesis_E1":
            p = self.params
            return CRB_thesis_E1(nu, p["m"], p["Ix"], p["Iy"], p["Iz"])
        return m2c(self.MRB, nu)

    def _coriolis_rb(self, nu) -> np.ndarray:
        """C_RB(nu) nu (vector form of m2c(MRB, nu) @ nu, or the thesis E.1 matrix)."""
        if self.crb == "thesis_E1":
            return self.CRB(nu) @ nu
        return _kirchhoff_times(self._MRB, nu)

    def CA(self, nu_r) -> np.ndarray:
        """C_A(nu_r): Kirchhoff form of M_A (thesis sec. 2.3.5 matrix)."""
        return m2c(self.MA, nu_r)

    def D(self, nu_r) -> np.ndarray:
        """D(nu_r) = -diag(X_u + X_uu|u_r|, ..., N_r + N_rr|r_r|) (thesis sec. 2.3.5)."""
        return np.diag(self.D_lin + self.D_quad * np.abs(nu_r))

    def g(self, eta) -> np.ndarray:
        """g(eta), thesis eq. 2.16 (see gvect)."""
        return gvect(self.W, self.B_buoy, eta[4], eta[3], self.r_G, self.r_B)

    def nu_c(self, eta, inputs: Mapping) -> np.ndarray:
        """Body-frame current velocity nu_c = [J1(eta2)^T nu_c^E; 0] (thesis eq. 2.19)."""
        nu_c_E = current_velocity_ned(float(inputs.get("current_speed", 0.0)),
                                      float(inputs.get("current_alpha", 0.0)),
                                      float(inputs.get("current_beta", 0.0)))
        out = np.zeros(6)
        out[0:3] = Rzyx(eta[3], eta[4], eta[5]).T @ nu_c_E
        return out

    def initial_state(self) -> np.ndarray:
        """x0: eta = (x_start..psi_start), nu = 0, F = 0, I = 0, y_f = y(0)."""
        p = self.params
        x0 = np.zeros(N_STATES)
        x0[ETA] = [p["x_start"], p["y_start"], p["z_start"],
                   p["phi_start"], p["theta_start"], p["psi_start"]]
        x0[YF_DEPTH] = p["z_start"]
        x0[YF_HEADING] = p["psi_start"]
        return x0

    def contact(self, eta, nu, R) -> tuple[np.ndarray, dict[str, float]]:
        """Seabed and platform-leg loads (body frame) and the contact outputs."""
        p = self.params
        k = p["contact_stiffness"]
        tau, altitude, f_bed = seabed_loads(eta, nu, R, self.corners, p["seabed_depth"],
                                            self.seabed_normal, k, p["seabed_damping"],
                                            p["seabed_friction"])
        out = {"altitude": altitude, "seabed_force": f_bed, "seabed_contact": float(f_bed > 0.0),
               "structure_clearance": NO_STRUCTURE, "structure_force": 0.0, "structure_contact": 0.0}
        if self.platform:
            tau_legs, clearance, f_legs = cylinder_loads(
                eta, nu, R, BOX[0] / 2, BOX[1] / 2, self.leg_axes, self.leg_radii, k,
                p["structure_damping"], p["structure_friction"])
            tau = tau + tau_legs
            out.update(structure_clearance=clearance, structure_force=f_legs,
                       structure_contact=float(f_legs > 0.0))
        return tau, out

    def _pid(self, prefix: str, e: float, y: float, I: float, y_f: float, hold: bool,
             V_cmd: float) -> tuple[float, float, float]:
        """One PID of fmus/KaxanROV.md: returns (applied voltage, dI/dt, dy_f/dt)."""
        p = self.params
        Kp, Ki, Kd = p[prefix + "_Kp"], p[prefix + "_Ki"], p[prefix + "_Kd"]
        Tf, Ttrack, umax = p["pid_Tf"], p["pid_Ttrack"], p["pid_umax"]
        dy_f = (y - y_f) / Tf
        D_term = -Kd * dy_f
        u_pid = Kp * e + I + D_term
        if hold:
            V = sat(u_pid, umax)
            hold_weight = 0.0                             # conditional integration, smooth:
            if p["pid_antiwindup"] and e > 0.0:           # fades out over WINDUP_BAND past the limit
                hold_weight = smooth_step((u_pid - umax) / WINDUP_BAND)
            elif p["pid_antiwindup"] and e < 0.0:
                hold_weight = smooth_step((-u_pid - umax) / WINDUP_BAND)
            dI = Ki * e * (1.0 - hold_weight)
            if Ki == 0.0:
                dI -= I / Ttrack                          # transfer bias bleeds off
        else:
            V = sat(V_cmd, V_SATURATION)
            dI = (V - u_pid) / Ttrack                     # bumpless-transfer tracking
        return V, dI, dy_f

    def _evaluate(self, t: float, x, inputs: Mapping):
        """Everything rhs() and outputs() need: (dx, outputs dict pieces)."""
        p = self.params
        x = np.asarray(x, float)
        eta, nu = x[ETA], x[NU]
        V_cmd = [float(inputs.get(f"V{i}_cmd", 0.0)) for i in range(1, 5)]
        cmd = list(V_cmd)
        # PIDs: depth -> thruster 4, heading -> thruster 3; they see the biased sensors
        z = eta[2] + float(inputs.get("depth_bias", 0.0))
        psi = eta[5] + float(inputs.get("heading_bias", 0.0))
        e_z = float(inputs.get("depth_ref", 0.0)) - z
        e_psi = ssa(float(inputs.get("heading_ref", 0.0)) - psi)
        cmd[3], dI_z, dyf_z = self._pid("depth", e_z, z, x[I_DEPTH], x[YF_DEPTH],
                                        _bool(inputs.get("depth_hold", False)), V_cmd[3])
        cmd[2], dI_psi, dyf_psi = self._pid("heading", e_psi, psi, x[I_HEADING], x[YF_HEADING],
                                            _bool(inputs.get("heading_hold", False)), V_cmd[2])
        # faults on the command path: stuck keeps the held command, reversed flips the sign
        held = x[HELD]
        d_held = np.zeros(4)
        V = [0.0] * 4
        efficiency = np.ones(4)
        for i, (stuck_name, reversed_name, efficiency_name) in enumerate(_FAULT_NAMES):
            stuck = _bool(inputs.get(stuck_name, False))
            if not stuck:
                d_held[i] = (cmd[i] - held[i]) / FAULT_HOLD_TIME
            v = held[i] if stuck else cmd[i]
            if _bool(inputs.get(reversed_name, False)):
                v = -v
            V[i] = sat(v, V_SATURATION)
            efficiency[i] = float(inputs.get(efficiency_name, 1.0))
        F_static = np.array([THRUSTER_CURVES[i](curve_voltage(V[i], p[f"thruster{i + 1}_deadband"]))
                             for i in range(4)])
        T = p["thruster_T"]
        if T > 0.0:
            F = x[FORCES]
            dF = (F_static - F) / T
        else:
            F = F_static
            dF = np.zeros(4)
        F = efficiency * F
        tau = self.B @ F
        R = Rzyx(eta[3], eta[4], eta[5])
        tau_contact, contact = self.contact(eta, nu, R)
        # external loads: a NED force at the attachment point, and body-frame loads
        f_b = R.T @ np.array([float(inputs.get(n, 0.0)) for n in EXTERNAL_INPUTS[0:3]])
        tau_contact = tau_contact + np.concatenate([f_b, np.cross(self.attachment, f_b)])
        tau_contact = tau_contact + np.array([float(inputs.get(n, 0.0)) for n in EXTERNAL_INPUTS[3:]])
        contact["attach_x"], contact["attach_y"], contact["attach_z"] = eta[0:3] + R @ self.attachment
        (contact["attach_vx"], contact["attach_vy"],
         contact["attach_vz"]) = R @ (nu[0:3] + np.cross(nu[3:6], self.attachment))
        nu_c_E = current_velocity_ned(float(inputs.get("current_speed", 0.0)),
                                      float(inputs.get("current_alpha", 0.0)),
                                      float(inputs.get("current_beta", 0.0)))
        nu_r = nu.copy()
        nu_r[0:3] -= R.T @ nu_c_E                                   # eq. 2.19
        nu_dot = self.Minv @ (tau + tau_contact - self._coriolis_rb(nu) - _kirchhoff_times(self._MA, nu_r)
                              - (self.D_lin + self.D_quad * np.abs(nu_r)) * nu_r
                              - self.g(eta))                          # eq. 3.16
        eta_dot = np.concatenate([R @ nu[0:3], Tzyx(eta[3], eta[4]) @ nu[3:6]])   # eq. 2.9
        dx = np.empty(N_STATES)
        dx[ETA] = eta_dot
        dx[NU] = nu_dot
        dx[FORCES] = dF
        dx[I_DEPTH], dx[YF_DEPTH] = dI_z, dyf_z
        dx[I_HEADING], dx[YF_HEADING] = dI_psi, dyf_psi
        dx[HELD] = d_held
        return dx, nu_dot, tau, F, V, contact

    def rhs(self, t: float, x, inputs: Mapping) -> np.ndarray:
        """dx = rhs(t, x, inputs): state derivative (eq. 3.16 for nu_dot, eq. 2.9 for eta_dot)."""
        return self._evaluate(t, x, inputs)[0]

    def outputs(self, t: float, x, inputs: Mapping) -> dict[str, float]:
        """y = outputs(t, x, inputs): dict with every FMI output name of KaxanROV.fmu."""
        x = np.asarray(x, float)
        _, nu_dot, tau, F, V, contact = self._evaluate(t, x, inputs)
        y = dict(zip(ETA_NAMES, x[ETA].tolist()))
        y.update(zip(NU_NAMES, x[NU].tolist()))
        y.update(zip(NU_DOT_NAMES, nu_dot.tolist()))
        y.update(zip(TAU_NAMES, tau.tolist()))
        y.update({f"F{i + 1}": float(F[i]) for i in range(4)})
        y.update({f"V{i + 1}": float(V[i]) for i in range(4)})
        y.update(contact)
        return y

    def kinetic_energy(self, nu) -> float:
        """T = 1/2 nu^T M nu (M = M_RB + M_A)."""
        nu = np.asarray(nu, float)
        return 0.5 * float(nu @ self.M @ nu)


# ---------------------------------------------------------------------------------------------
# Integration helpers
# ---------------------------------------------------------------------------------------------
InputsLike = Mapping | Callable[[int, float], Mapping] | list


def _inputs_at(inputs: InputsLike, k: int, t: float) -> dict:
    if callable(inputs):
        u = inputs(k, t)
    elif isinstance(inputs, (list, tuple)):
        u = inputs[min(k, len(inputs) - 1)]
    else:
        u = inputs
    unknown = set(u) - set(INPUT_NAMES)
    if unknown:
        raise KeyError(f"unknown KAXAN input(s) {sorted(unknown)} (known: {', '.join(INPUT_NAMES)})")
    full = dict(DEFAULT_INPUTS)
    full.update(u)
    return full


def _n_steps(stop_time: float, step_size: float) -> int:
    if not step_size > 0.0:
        raise ValueError(f"step_size must be > 0, got {step_size}")
    n = int(round(stop_time / step_size))
    if n < 1 or abs(n * step_size - stop_time) > 1e-9 * max(1.0, stop_time):
        raise ValueError(f"stop_time {stop_time} is not a positive multiple of step_size {step_size}")
    return n


def _record(model: KaxanReference, t: float, x, u, rows: list, states: list) -> None:
    rows.append(model.outputs(t, x, u))
    states.append(np.array(x, float))


def _pack(times, rows, states) -> dict[str, np.ndarray]:
    res = {"time": np.asarray(times)}
    for name in OUTPUT_NAMES:
        res[name] = np.array([r[name] for r in rows])
    res["states"] = np.array(states)
    return res


def simulate(model: KaxanReference, inputs: InputsLike, stop_time: float, step_size: float,
             x0=None, rtol: float = 1e-11, atol: float = 1e-11,
             method: str = "DOP853") -> dict[str, np.ndarray]:
    """res = simulate(model, inputs, stop_time, step_size): accurate reference trajectory.

    Integrates with scipy.integrate.solve_ivp (DOP853, tight rtol/atol) over communication
    steps t_k = k*step_size with piecewise-constant inputs, like an FMI co-simulation master:
    ``inputs`` is a dict (constant), a list of dicts (entry k used on [t_k, t_k+1), the last
    entry repeated) or a callable ``inputs(k, t_k) -> dict``.  Outputs at t_k+1 are evaluated
    with the inputs of step k (what fmi2GetReal returns after fmi2DoStep).
    Returns {"time": (N+1,), <each FMI output name>: (N+1,), "states": (N+1, 24)}.
    """
    from scipy.integrate import solve_ivp

    n = _n_steps(stop_time, step_size)
    x = model.initial_state() if x0 is None else np.array(x0, float)
    times, rows, states = [0.0], [], []
    u = _inputs_at(inputs, 0, 0.0)
    _record(model, 0.0, x, u, rows, states)
    for k in range(n):
        t0, t1 = k * step_size, (k + 1) * step_size
        u = _inputs_at(inputs, k, t0)
        sol = solve_ivp(model.rhs, (t0, t1), x, method=method, rtol=rtol, atol=atol, args=(u,))
        if not sol.success:
            raise RuntimeError(f"simulate: solve_ivp failed on [{t0}, {t1}]: {sol.message}")
        x = sol.y[:, -1]
        times.append(t1)
        _record(model, t1, x, u, rows, states)
    return _pack(times, rows, states)


class RK4Stepper:
    """stepper = RK4Stepper(model, step_size=0.01, substeps=1): fixed-step pure-numpy RK4.

    The ``kaxan bench`` baseline: "an equivalent pure numpy implementation of eq. 2.18 stepped
    the same way" (10 ms communication steps, inputs held constant over a step).
    ``do_step(inputs)`` advances t by step_size with ``substeps`` classical RK4 steps;
    ``outputs()`` returns the FMI outputs at the current time with the last inputs;
    ``reset(x0=None)`` goes back to t = 0.  Attributes: t, x (state, layout in module doc).
    """

    def __init__(self, model: KaxanReference, step_size: float = 0.01, substeps: int = 1):
        if not step_size > 0.0:
            raise ValueError(f"RK4Stepper: step_size must be > 0, got {step_size}")
        if int(substeps) < 1:
            raise ValueError(f"RK4Stepper: substeps must be >= 1, got {substeps}")
        self.model = model
        self.step_size = float(step_size)
        self.substeps = int(substeps)
        self.reset()

    def reset(self, x0=None) -> None:
        self.t = 0.0
        self.k = 0
        self.x = self.model.initial_state() if x0 is None else np.array(x0, float)
        self.inputs = dict(DEFAULT_INPUTS)

    def do_step(self, inputs: Mapping | None = None) -> np.ndarray:
        """Advance one communication step with inputs held constant; returns the new state."""
        if inputs is not None:
            self.inputs = _inputs_at(inputs, 0, self.t)
        f, u = self.model.rhs, self.inputs
        h = self.step_size / self.substeps
        t, x = self.t, self.x
        for _ in range(self.substeps):
            k1 = f(t, x, u)
            k2 = f(t + 0.5 * h, x + 0.5 * h * k1, u)
            k3 = f(t + 0.5 * h, x + 0.5 * h * k2, u)
            k4 = f(t + h, x + h * k3, u)
            x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            t += h
        self.k += 1
        self.t = self.k * self.step_size
        self.x = x
        return x

    def outputs(self) -> dict[str, float]:
        return self.model.outputs(self.t, self.x, self.inputs)


def simulate_fixed_step(model: KaxanReference, inputs: InputsLike, stop_time: float,
                        step_size: float = 0.01, substeps: int = 1) -> dict[str, np.ndarray]:
    """res = simulate_fixed_step(model, inputs, stop_time, step_size=0.01, substeps=1).

    Same inputs convention and result layout as :func:`simulate`, integrated by RK4Stepper.
    """
    n = _n_steps(stop_time, step_size)
    stepper = RK4Stepper(model, step_size, substeps)
    times, rows, states = [0.0], [], []
    _record(model, 0.0, stepper.x, _inputs_at(inputs, 0, 0.0), rows, states)
    for k in range(n):
        u = _inputs_at(inputs, k, k * step_size)
        stepper.do_step(u)
        times.append(stepper.t)
        _record(model, stepper.t, stepper.x, u, rows, states)
    return _pack(times, rows, states)
