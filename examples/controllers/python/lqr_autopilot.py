"""An LQR autopilot for the KAXAN, written in Python and exported as an FMU with pythonfmu.

Build and fly it (README.md, "Controllers")::

    pythonfmu build -f examples/controllers/python/lqr_autopilot.py --dest out/
    kaxan run --controller out/LqrAutopilot.fmu --test --headless --speed 0

A genuinely different controller from the thesis' PIDs: each loop is a linear-quadratic regulator
with integral action, designed on the linearised heave and yaw equations of eq. 2.18, in force
units, and the thruster curve is inverted so that the regulator's force is what the thruster gives:

    heave:  (m - Z_wdot) w' = Z_w w + F4              x = [int e, e, w],   e = z - Z_d
    yaw:    (I_z - N_rdot) r' = N_r r + r3x F3        x = [int e, e, r],   e = wrap(psi - psi_d)
    F = -K x,  K = R^-1 B' P  (P: the continuous algebraic Riccati equation, scipy)
    V = F^-1(F): the Tecnadyne 540's datasheet curve (thesis tables 3.19, 3.20) read backwards

The vehicle's numbers are parameters (defaults: KaxanROV.fmu's, Data.Kaxan), so the same file
controls another KAXAN build.  pythonfmu computes the outputs in ``do_step``: the vehicle gets
the voltages one communication step after the measurements they answer.
"""
from __future__ import annotations

import math

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Real

# Tecnadyne 540 (thrusters 3 and 4): datasheet voltage [V] -> thrust magnitude [N], thesis
# tables 3.19 (forward) and 3.20 (backward); the KAXAN reads it 0.75 V further out (its
# thrusters 3 and 4 have no dead band: fmus/KaxanROV.md, thrusterN_deadband = 0)
FORWARD = ((0.75, 0.0), (1.0, 0.9412), (1.5, 3.26376), (2.0, 6.81636), (2.25, 11.33768), (2.5, 15.9317),
           (2.75, 20.26045), (3.0, 24.52044), (3.14, 27.00411), (3.25, 31.50578), (3.37, 36.08408),
           (3.5, 38.41843), (3.62, 40.68596), (3.75, 44.48222), (3.89, 50.26699), (4.0, 56.33078),
           (4.12, 63.02336), (4.25, 65.25945), (4.38, 66.72333), (4.5, 74.08791), (4.75, 87.65383),
           (4.87, 94.26977), (5.0, 101.5799))
BACKWARD = ((0.75, 0.0), (1.0, 0.99482), (1.5, 3.35334), (1.74, 4.66995), (2.0, 6.86561), (2.13, 9.16918),
            (2.25, 10.04627), (2.5, 12.41853), (2.63, 13.76064), (2.75, 15.95042), (2.87, 18.33641),
            (3.0, 22.24111), (3.25, 31.37301), (3.5, 40.60303), (3.75, 49.55637), (3.88, 54.23024),
            (4.0, 60.93495), (4.13, 66.72333), (4.25, 69.8), (4.38, 72.13497), (4.5, 78.66113),
            (4.64, 85.69352), (4.75, 87.98925), (4.87, 88.96444))
DEAD_BAND = 0.75      # V, the datasheet's
V_MAX = 5.0


def inverse_thrust(force: float, dead_band: float) -> float:
    """The voltage at which a 540 with dead band ``dead_band`` gives ``force`` [N]: the datasheet
    curve read backwards (linear between its points), clipped to +-5 V."""
    table = FORWARD if force >= 0 else BACKWARD
    wanted = abs(force)
    if wanted <= 0.0:
        return 0.0
    volts = table[-1][0]
    for (v0, f0), (v1, f1) in zip(table, table[1:]):
        if wanted <= f1:
            volts = v0 + (v1 - v0) * (wanted - f0) / (f1 - f0)
            break
    volts -= DEAD_BAND - dead_band        # the vehicle reads the curve that much further out
    return math.copysign(min(max(volts, dead_band), V_MAX), force)


def lqr(a: list, b: list, q: list, r: float) -> list:
    """K of u = -K x for x' = A x + B u minimising the integral of x'Qx + r u^2."""
    import numpy as np
    from scipy.linalg import solve_continuous_are

    A, B = np.array(a, dtype=float), np.array(b, dtype=float).reshape(-1, 1)
    P = solve_continuous_are(A, B, np.diag(q), np.array([[r]]))
    return list((B.T @ P / r).ravel())


def wrap(angle: float) -> float:
    return math.atan2(math.sin(angle), math.cos(angle))


class LqrAutopilot(Fmi2Slave):
    author = "a student of the KAXAN simulator"
    description = "Depth and heading LQR with integral action and thruster-curve inversion"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        # the vehicle (KaxanROV.fmu's defaults) and the design weights
        self.m, self.Z_wdot, self.Z_w = 108.0, -83.58, -85.65
        self.Iz, self.N_rdot, self.N_r, self.r3x = 3.391, -2.0, -28.75, 0.135
        self.thruster_deadband = 0.0
        self.q_depth_int, self.q_depth, self.q_w, self.r_depth = 40.0, 400.0, 100.0, 1e-3
        self.q_heading_int, self.q_heading, self.q_r, self.r_heading = 2000.0, 3000.0, 10.0, 1e-2
        for name in ("m", "Z_wdot", "Z_w", "Iz", "N_rdot", "N_r", "r3x", "thruster_deadband", "q_depth_int",
                     "q_depth", "q_w", "r_depth", "q_heading_int", "q_heading", "q_r", "r_heading"):
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.tunable))
        # the interface (KaxanROV.Control.Interfaces.Controller): measurements and set-points in
        self.z = self.psi = self.w = self.r = 0.0
        self.depth_ref = self.heading_ref = 0.0
        self.depth_hold = self.heading_hold = False
        self.V1_pad = self.V2_pad = self.V3_pad = self.V4_pad = 0.0
        for name in ("z", "psi", "w", "r", "depth_ref", "heading_ref", "V1_pad", "V2_pad", "V3_pad", "V4_pad"):
            self.register_variable(Real(name, causality=Fmi2Causality.input))
        for name in ("depth_hold", "heading_hold"):     # FMI: a Boolean is never continuous
            self.register_variable(Boolean(name, causality=Fmi2Causality.input,
                                           variability=Fmi2Variability.discrete))
        self.V1_cmd = self.V2_cmd = self.V3_cmd = self.V4_cmd = 0.0
        for name in ("V1_cmd", "V2_cmd", "V3_cmd", "V4_cmd"):
            self.register_variable(Real(name, causality=Fmi2Causality.output))
        self._gains = None
        self._depth_int = self._heading_int = 0.0

    def _design(self):
        M, I = self.m - self.Z_wdot, self.Iz - self.N_rdot
        depth = lqr([[0, 1, 0], [0, 0, 1], [0, 0, self.Z_w / M]], [0, 0, 1 / M],
                    [self.q_depth_int, self.q_depth, self.q_w], self.r_depth)
        heading = lqr([[0, 1, 0], [0, 0, 1], [0, 0, self.N_r / I]], [0, 0, self.r3x / I],
                      [self.q_heading_int, self.q_heading, self.q_r], self.r_heading)
        return depth, heading

    def do_step(self, current_time: float, step_size: float) -> bool:
        if self._gains is None:
            self._gains = self._design()
        (ki_z, ke_z, kw), (ki_h, ke_h, kr) = self._gains
        max_force = FORWARD[-1][1]
        self.V1_cmd, self.V2_cmd = self.V1_pad, self.V2_pad
        if self.depth_hold:
            e = self.z - self.depth_ref
            force = -(ki_z * self._depth_int + ke_z * e + kw * self.w)
            if abs(force) < max_force or force * e > 0:      # anti-windup: hold the integral while saturated
                self._depth_int += e * step_size
            self.V4_cmd = inverse_thrust(force, self.thruster_deadband)
        else:
            self._depth_int, self.V4_cmd = 0.0, self.V4_pad
        if self.heading_hold:
            e = wrap(self.psi - self.heading_ref)
            force = -(ki_h * self._heading_int + ke_h * e + kr * self.r)
            if abs(force) < max_force or force * e > 0:
                self._heading_int += e * step_size
            self.V3_cmd = inverse_thrust(force, self.thruster_deadband)
        else:
            self._heading_int, self.V3_cmd = 0.0, self.V3_pad
        return True
