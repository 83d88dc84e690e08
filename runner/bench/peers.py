"""Python peers of KaxanROV.fmu for ``kaxan bench``: what a user after speed would write instead.

Both compute the right-hand side of :mod:`kaxan.runner.thesis.reference_model` (thesis eq. 2.18
with the thrusters, the two PIDs, contact, faults and external loads, fmus/KaxanROV.md)::

    peer = NumbaRK4(KaxanReference.from_fmu("fmus/KaxanROV.fmu"), inputs)   # numba absent: ImportError
    Y = peer.run(2500, 0.01)          # (2500, 2): z and psi after each 10 ms RK4 step, one call
    peer.check(reference_trajectory)  # max |z - z_ref|, |psi - psi_ref|

    t, Y = solve_ivp_peer(model, inputs, 2500, 0.01)    # scipy RK45 (Dormand-Prince), rtol 1e-6

``NumbaRK4`` is the strongest form: the model in scalar code compiled by numba (``njit``, no
allocation inside the loop) and the whole fixed-step RK4 loop in one compiled call, the way the
FMU's batch path (kaxan_fmi2Record) steps a sweep run. The thruster curves are the reference
module's own functions compiled by numba; the rest follows ``KaxanReference._evaluate`` line by
line (the bench compares the two trajectories, tests/test_bench.py does too). The solve_ivp
peer integrates the reference's numpy ``rhs`` with RK45, the Dormand-Prince 5(4) pair the FMU
uses, at the FMU's tolerance, over the whole horizon (inputs constant).
"""
from __future__ import annotations

import math
import types

import numpy as np

from ..thesis import reference_model as ref

# index of each input in the array the compiled model reads (reference_model.INPUT_NAMES order)
U = {name: i for i, name in enumerate(ref.INPUT_NAMES)}
# scalar parameters, packed into one array
SCALARS = ("W", "B", "depth", "k", "c_bed", "mu_bed", "platform", "c_leg", "mu_leg",
           "half_length", "half_beam", "depth_Kp", "depth_Ki", "depth_Kd", "heading_Kp",
           "heading_Ki", "heading_Kd", "pid_Tf", "pid_Ttrack", "pid_umax", "pid_antiwindup",
           "thruster_T")
S = {name: i for i, name in enumerate(SCALARS)}
# the same indices as module constants (U_depth_ref, S_pid_Tf, ...): numba compiles them in
globals().update({f"U_{name}": i for name, i in U.items()})
globals().update({f"S_{name}": i for name, i in S.items()})


def numba_available() -> bool:
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


def _jit_reference(names: tuple[str, ...]):
    """numba-compiled copies of reference_model's scalar helpers (thruster curves, sat, ...),
    each calling the compiled copies of the others: the same code, compiled."""
    import numba

    compiled: dict = {}
    namespace = dict(vars(ref))
    for name in names:                    # in dependency order
        f = getattr(ref, name)
        copy = types.FunctionType(f.__code__, namespace, name, f.__defaults__, f.__closure__)
        compiled[name] = numba.njit(cache=False)(copy)
        namespace[name] = compiled[name]
    return compiled


_COMPILED: dict = {}


def _kernel():
    """The compiled model and RK4 loop (built once per process)."""
    if _COMPILED:
        return _COMPILED["loop"]
    import numba

    c = _jit_reference(("sat", "smooth_step", "p5_520", "_t520_backward", "_t540_forward",
                        "_t540_backward", "thrust_520", "thrust_540", "curve_voltage"))
    sat, smooth_step, curve_voltage = c["sat"], c["smooth_step"], c["curve_voltage"]
    thrust_520, thrust_540 = c["thrust_520"], c["thrust_540"]
    V_SAT, WINDUP, HOLD = ref.V_SATURATION, ref.WINDUP_BAND, ref.FAULT_HOLD_TIME
    RAMP, SLIP2 = ref.CONTACT_RAMP, ref.SLIP_VELOCITY ** 2
    njit = numba.njit(cache=False, fastmath=False)

    @njit
    def pid(e, y, I, y_f, hold, V_cmd, Kp, Ki, Kd, s):
        Tf, Ttrack, umax = s[S_pid_Tf], s[S_pid_Ttrack], s[S_pid_umax]
        dy_f = (y - y_f) / Tf
        D_term = -Kd * dy_f
        u_pid = Kp * e + I + D_term
        if hold:
            V = sat(u_pid, umax)
            hold_weight = 0.0
            if s[S_pid_antiwindup] != 0.0 and e > 0.0:
                hold_weight = smooth_step((u_pid - umax) / WINDUP)
            elif s[S_pid_antiwindup] != 0.0 and e < 0.0:
                hold_weight = smooth_step((-u_pid - umax) / WINDUP)
            dI = Ki * e * (1.0 - hold_weight)
            if Ki == 0.0:
                dI -= I / Ttrack
        else:
            V = sat(V_cmd, V_SAT)
            dI = (V - u_pid) / Ttrack
        return V, dI, dy_f

    @njit
    def penalty(pen, rate, k, c):
        if pen <= 0.0:
            return 0.0
        return max(0.0, k * pen + c * min(1.0, pen / RAMP) * rate)

    @njit
    def add_load(tau, R, f0, f1, f2, r0, r1, r2, body):
        """tau += [fb; r x fb] for a force f (NED when not body, then fb = R^T f)."""
        if body:
            b0, b1, b2 = f0, f1, f2
        else:
            b0 = R[0, 0] * f0 + R[1, 0] * f1 + R[2, 0] * f2
            b1 = R[0, 1] * f0 + R[1, 1] * f1 + R[2, 1] * f2
            b2 = R[0, 2] * f0 + R[1, 2] * f1 + R[2, 2] * f2
        tau[0] += b0
        tau[1] += b1
        tau[2] += b2
        tau[3] += r1 * b2 - r2 * b1
        tau[4] += r2 * b0 - r0 * b2
        tau[5] += r0 * b1 - r1 * b0

    @njit
    def kirchhoff(M, nu, out, sign):
        """out += sign * C(nu) nu of the Kirchhoff form of M (reference _kirchhoff_times)."""
        a = np.empty(6)
        for i in range(6):
            acc = 0.0
            for j in range(6):
                acc += M[i, j] * nu[j]
            a[i] = acc
        a1, a2, a3, b1, b2, b3 = a[0], a[1], a[2], a[3], a[4], a[5]
        u, v, w, p, q, r = nu[0], nu[1], nu[2], nu[3], nu[4], nu[5]
        out[0] += sign * (a3 * q - a2 * r)
        out[1] += sign * (a1 * r - a3 * p)
        out[2] += sign * (a2 * p - a1 * q)
        out[3] += sign * (a3 * v - a2 * w + b3 * q - b2 * r)
        out[4] += sign * (a1 * w - a3 * u + b1 * r - b3 * p)
        out[5] += sign * (a2 * u - a1 * v + b2 * p - b1 * q)

    @njit
    def rhs(x, u, s, Minv, MRB, MA, Dl, Dq, rG, rB, Balloc, corners, normal, legs, radii, att,
            dead, dx, work):
        R = work[0:9].reshape(3, 3)
        tau = work[9:15]
        load = work[15:21]
        nu_r = work[21:27]
        F = work[27:31]
        cmd = work[31:35]
        phi, theta, psi_ = x[3], x[4], x[5]
        cphi, sphi, cth, sth = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta)
        cpsi, spsi = math.cos(psi_), math.sin(psi_)
        R[0, 0] = cpsi * cth
        R[0, 1] = -spsi * cphi + cpsi * sth * sphi
        R[0, 2] = spsi * sphi + cpsi * cphi * sth
        R[1, 0] = spsi * cth
        R[1, 1] = cpsi * cphi + sphi * sth * spsi
        R[1, 2] = -cpsi * sphi + sth * spsi * cphi
        R[2, 0] = -sth
        R[2, 1] = cth * sphi
        R[2, 2] = cth * cphi
        # PIDs: depth -> thruster 4, heading -> thruster 3, on the biased sensors
        z = x[2] + u[U_depth_bias]
        psi = x[5] + u[U_heading_bias]
        e_z = u[U_depth_ref] - z
        a = u[U_heading_ref] - psi
        e_psi = math.atan2(math.sin(a), math.cos(a))
        for i in range(4):
            cmd[i] = u[i]
        cmd[3], dI_z, dyf_z = pid(e_z, z, x[16], x[17], u[U_depth_hold] > 0.5, u[3],
                                  s[S_depth_Kp], s[S_depth_Ki], s[S_depth_Kd], s)
        cmd[2], dI_psi, dyf_psi = pid(e_psi, psi, x[18], x[19], u[U_heading_hold] > 0.5, u[2],
                                      s[S_heading_Kp], s[S_heading_Ki], s[S_heading_Kd], s)
        # faults on the command path, static thrust, lag, efficiency
        T = s[S_thruster_T]
        for i in range(4):
            stuck = u[U_thruster1_stuck + i] > 0.5
            dx[20 + i] = 0.0 if stuck else (cmd[i] - x[20 + i]) / HOLD
            v = x[20 + i] if stuck else cmd[i]
            if u[U_thruster1_reversed + i] > 0.5:
                v = -v
            V = sat(v, V_SAT)
            cv = curve_voltage(V, dead[i])
            Fs = thrust_520(cv) if i < 2 else thrust_540(cv)
            if T > 0.0:
                dx[12 + i] = (Fs - x[12 + i]) / T
                F[i] = x[12 + i]
            else:
                dx[12 + i] = 0.0
                F[i] = Fs
            F[i] = u[U_thruster1_efficiency + i] * F[i]
        for i in range(6):
            acc = 0.0
            for j in range(4):
                acc += Balloc[i, j] * F[j]
            tau[i] = acc
            load[i] = 0.0
        # seabed: the corners below the plane (reference seabed_loads)
        k = s[S_k]
        for i in range(corners.shape[0]):
            r0, r1, r2 = corners[i, 0], corners[i, 1], corners[i, 2]
            p0 = x[0] + R[0, 0] * r0 + R[0, 1] * r1 + R[0, 2] * r2
            p1 = x[1] + R[1, 0] * r0 + R[1, 1] * r1 + R[1, 2] * r2
            p2 = x[2] + R[2, 0] * r0 + R[2, 1] * r1 + R[2, 2] * r2 - s[S_depth]
            pen = p0 * normal[0] + p1 * normal[1] + p2 * normal[2]
            if pen > 0.0:
                w0 = x[6] + x[10] * r2 - x[11] * r1
                w1 = x[7] + x[11] * r0 - x[9] * r2
                w2 = x[8] + x[9] * r1 - x[10] * r0
                v0 = R[0, 0] * w0 + R[0, 1] * w1 + R[0, 2] * w2
                v1 = R[1, 0] * w0 + R[1, 1] * w1 + R[1, 2] * w2
                v2 = R[2, 0] * w0 + R[2, 1] * w1 + R[2, 2] * w2
                vn = v0 * normal[0] + v1 * normal[1] + v2 * normal[2]
                fn = penalty(pen, vn, k, s[S_c_bed])
                if fn > 0.0:
                    t0, t1, t2 = v0 - vn * normal[0], v1 - vn * normal[1], v2 - vn * normal[2]
                    g = -s[S_mu_bed] * fn / math.sqrt(t0 * t0 + t1 * t1 + t2 * t2 + SLIP2)
                    add_load(load, R, -fn * normal[0] + g * t0, -fn * normal[1] + g * t1,
                             -fn * normal[2] + g * t2, r0, r1, r2, False)
        # platform legs (reference cylinder_loads)
        if s[S_platform] > 0.5:
            hl, hb = s[S_half_length], s[S_half_beam]
            for j in range(legs.shape[0]):
                d0, d1 = legs[j, 0] - x[0], legs[j, 1] - x[1]
                a0 = R[0, 0] * d0 + R[1, 0] * d1
                a1 = R[0, 1] * d0 + R[1, 1] * d1
                a2 = R[0, 2] * d0 + R[1, 2] * d1
                f = a2 / R[2, 2]
                a0, a1 = a0 - f * R[2, 0], a1 - f * R[2, 1]
                c0, c1 = min(hl, max(-hl, a0)), min(hb, max(-hb, a1))
                s0, s1 = a0 - c0, a1 - c1
                rho = math.sqrt(s0 * s0 + s1 * s1 + 1e-12)
                n0, n1 = s0 / rho, s1 / rho
                w0 = x[6] - x[11] * c1
                w1 = x[7] + x[11] * c0
                w2 = x[8] + x[9] * c1 - x[10] * c0
                vn = w0 * n0 + w1 * n1
                fn = penalty(radii[j] - rho, vn, k, s[S_c_leg])
                if fn > 0.0:
                    t0, t1, t2 = w0 - vn * n0, w1 - vn * n1, w2
                    g = -s[S_mu_leg] * fn / math.sqrt(t0 * t0 + t1 * t1 + t2 * t2 + SLIP2)
                    add_load(load, R, -fn * n0 + g * t0, -fn * n1 + g * t1, g * t2, c0, c1, 0.0, True)
        # external loads: a NED force at the attachment point, body-frame loads
        add_load(load, R, u[U_attach_Fx], u[U_attach_Fy], u[U_attach_Fz],
                 att[0], att[1], att[2], False)
        for i in range(6):
            load[i] += u[U_tau_ext_X + i]
        # relative velocity, eq. 2.19
        Vc, al, be = u[U_current_speed], u[U_current_alpha], u[U_current_beta]
        e0, e1, e2 = Vc * math.cos(al) * math.cos(be), Vc * math.sin(be), Vc * math.sin(al) * math.cos(be)
        for i in range(6):
            nu_r[i] = x[6 + i]
        nu_r[0] -= R[0, 0] * e0 + R[1, 0] * e1 + R[2, 0] * e2
        nu_r[1] -= R[0, 1] * e0 + R[1, 1] * e1 + R[2, 1] * e2
        nu_r[2] -= R[0, 2] * e0 + R[1, 2] * e1 + R[2, 2] * e2
        # eq. 2.18: nu_dot = M^-1 (tau + loads - C_RB nu - C_A nu_r - D nu_r - g)
        for i in range(6):
            tau[i] += load[i] - (Dl[i] + Dq[i] * abs(nu_r[i])) * nu_r[i]
        kirchhoff(MRB, x[6:12], tau, -1.0)
        kirchhoff(MA, nu_r, tau, -1.0)
        W, B = s[S_W], s[S_B]
        tau[0] -= (W - B) * sth
        tau[1] -= -(W - B) * cth * sphi
        tau[2] -= -(W - B) * cth * cphi
        tau[3] -= -(rG[1] * W - rB[1] * B) * cth * cphi + (rG[2] * W - rB[2] * B) * cth * sphi
        tau[4] -= (rG[2] * W - rB[2] * B) * sth + (rG[0] * W - rB[0] * B) * cth * cphi
        tau[5] -= -(rG[0] * W - rB[0] * B) * cth * sphi - (rG[1] * W - rB[1] * B) * sth
        for i in range(6):
            acc = 0.0
            for j in range(6):
                acc += Minv[i, j] * tau[j]
            dx[6 + i] = acc
        # eq. 2.9
        for i in range(3):
            dx[i] = R[i, 0] * x[6] + R[i, 1] * x[7] + R[i, 2] * x[8]
        tth = math.tan(theta)
        dx[3] = x[9] + sphi * tth * x[10] + cphi * tth * x[11]
        dx[4] = cphi * x[10] - sphi * x[11]
        dx[5] = sphi / cth * x[10] + cphi / cth * x[11]
        dx[16], dx[17], dx[18], dx[19] = dI_z, dyf_z, dI_psi, dyf_psi

    @njit
    def loop(x, u, s, Minv, MRB, MA, Dl, Dq, rG, rB, Balloc, corners, normal, legs, radii, att,
             dead, h, n, out):
        """n classical RK4 steps of h from x (updated in place); z and psi after each in out."""
        k1, k2, k3, k4 = np.empty(24), np.empty(24), np.empty(24), np.empty(24)
        xs, work = np.empty(24), np.empty(40)
        for step in range(n):
            rhs(x, u, s, Minv, MRB, MA, Dl, Dq, rG, rB, Balloc, corners, normal, legs, radii, att, dead, k1, work)
            for i in range(24):
                xs[i] = x[i] + 0.5 * h * k1[i]
            rhs(xs, u, s, Minv, MRB, MA, Dl, Dq, rG, rB, Balloc, corners, normal, legs, radii, att, dead, k2, work)
            for i in range(24):
                xs[i] = x[i] + 0.5 * h * k2[i]
            rhs(xs, u, s, Minv, MRB, MA, Dl, Dq, rG, rB, Balloc, corners, normal, legs, radii, att, dead, k3, work)
            for i in range(24):
                xs[i] = x[i] + h * k3[i]
            rhs(xs, u, s, Minv, MRB, MA, Dl, Dq, rG, rB, Balloc, corners, normal, legs, radii, att, dead, k4, work)
            for i in range(24):
                x[i] = x[i] + (h / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            out[step, 0] = x[2]
            out[step, 1] = x[5]

    _COMPILED["loop"] = loop
    return loop


class NumbaRK4:
    """The reference model as numba-compiled scalar code, stepped by a compiled RK4 loop."""

    def __init__(self, model: ref.KaxanReference, inputs: dict):
        self.loop = _kernel()                   # ImportError without numba
        p = model.params
        full = ref._inputs_at(inputs, 0, 0.0)
        self.u = np.array([float(full[name]) for name in ref.INPUT_NAMES])
        scalars = {"W": model.W, "B": model.B_buoy, "depth": p["seabed_depth"],
                   "k": p["contact_stiffness"], "c_bed": p["seabed_damping"],
                   "mu_bed": p["seabed_friction"], "platform": float(model.platform),
                   "c_leg": p["structure_damping"], "mu_leg": p["structure_friction"],
                   "half_length": ref.BOX[0] / 2, "half_beam": ref.BOX[1] / 2,
                   **{name: float(p[name]) for name in SCALARS[11:]}}
        self.s = np.array([scalars[name] for name in SCALARS])
        self.arrays = (model.Minv, model._MRB, model._MA, model.D_lin, model.D_quad, model.r_G,
                       model.r_B, model.B, model.corners, model.seabed_normal, model.leg_axes,
                       model.leg_radii, model.attachment,
                       np.array([p[f"thruster{i}_deadband"] for i in range(1, 5)]))
        self.arrays = tuple(np.ascontiguousarray(a, dtype=np.float64) for a in self.arrays)
        self.x0 = model.initial_state()
        self.run(1, 0.01)                       # compile now, not inside a timed run

    def run(self, n: int, h: float) -> np.ndarray:
        """n steps of h from the initial state: (n, 2) array of z and psi after each step."""
        x = self.x0.copy()
        out = np.empty((n, 2))
        Minv, MRB, MA, Dl, Dq, rG, rB, Balloc, corners, normal, legs, radii, att, dead = self.arrays
        self.loop(x, self.u, self.s, Minv, MRB, MA, Dl, Dq, rG, rB, Balloc, corners, normal, legs,
                  radii, att, dead, float(h), int(n), out)
        self.x = x
        return out


def reference_rk4(model: ref.KaxanReference, inputs: dict, n: int, h: float) -> np.ndarray:
    """The numpy reference stepped by its own RK4Stepper: (n, 2) z and psi after each step."""
    stepper = ref.RK4Stepper(model, step_size=h)
    out = np.empty((n, 2))
    for k in range(n):
        x = stepper.do_step(inputs if k == 0 else None)
        out[k] = x[2], x[5]
    return out


def solve_ivp_peer(model: ref.KaxanReference, inputs: dict, n: int, h: float,
                   rtol: float = 1e-6, atol: float = 1e-6) -> np.ndarray:
    """scipy.integrate.solve_ivp (RK45, Dormand-Prince 5(4)) of the reference rhs over n*h with the
    inputs held: (n, 2) z and psi at the communication points h, 2h, ..."""
    from scipy.integrate import solve_ivp

    u = ref._inputs_at(inputs, 0, 0.0)
    t_eval = h * np.arange(1, n + 1)
    sol = solve_ivp(model.rhs, (0.0, n * h), model.initial_state(), method="RK45", rtol=rtol,
                    atol=atol, t_eval=t_eval, args=(u,))
    if not sol.success:
        raise RuntimeError(f"solve_ivp failed: {sol.message}")
    return np.column_stack([sol.y[2], sol.y[5]])
