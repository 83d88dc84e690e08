"""kaxan.runner.common.metrics against closed-form step responses.

References are analytic (first/second-order step responses) or found by an
independent root finder (scipy.optimize.brentq on the closed form), never by
the code under test.
"""
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from kaxan.runner.common import metrics

DT = 1e-3  # the thesis' 1 kHz logging (§4, §5)


# ----------------------------------------------------------------- signals
def first_order(A=5.0, tau=2.0, T=25.0, dt=DT):
    """y = A (1 - exp(-t/tau)): a depth step to Z_d = A from 0."""
    t = np.arange(0.0, T + dt / 2, dt)
    return t, A * (1.0 - np.exp(-t / tau))


def second_order(zeta=0.3, wn=2.0, T=20.0, dt=DT, y0=0.0, step=1.0):
    """Underdamped unit-step response of wn^2 / (s^2 + 2 zeta wn s + wn^2)."""
    t = np.arange(0.0, T + dt / 2, dt)
    return t, y0 + step * _so(t, zeta, wn)


def _so(t, zeta, wn):
    wd = wn * math.sqrt(1 - zeta ** 2)
    s = zeta * wn
    return 1.0 - np.exp(-s * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta ** 2) * np.sin(wd * t))


def heading_dip(sp=5.0, depth=0.2, tau=0.5, T=10.0, dt=DT):
    """psi starts at psi_d and dips by `depth` at t = tau, then returns (chapter 5 shape)."""
    t = np.arange(0.0, T + dt / 2, dt)
    return t, sp - depth * (t / tau) * np.exp(1.0 - t / tau)


# ----------------------------------------------------------------- first order
def test_first_order_rise_times():
    tau = 2.0
    t, y = first_order(tau=tau)
    assert metrics.rise_time(t, y, 5.0, method="10-90") == pytest.approx(tau * math.log(9), abs=1e-5)
    assert metrics.rise_time(t, y, 5.0, method="5-95") == pytest.approx(tau * math.log(19), abs=1e-5)
    # an exponential never reaches the set-point: 0-100 % rise time undefined
    assert math.isnan(metrics.rise_time(t, y, 5.0))
    assert metrics.rise_time(t, y, 5.0, never="end") == pytest.approx(25.0)
    assert metrics.rise_time(t, y, 5.0, never=-1.0) == -1.0
    # custom fractions: t(f) = -tau ln(1 - f)
    assert metrics.rise_time(t, y, 5.0, method=(0.0, 0.5)) == pytest.approx(tau * math.log(2), abs=1e-5)


def test_first_order_settling_overshoot_integrals():
    A, tau, T = 5.0, 2.0, 25.0
    t, y = first_order(A, tau, T)
    assert metrics.settling_time(t, y, A) == pytest.approx(tau * math.log(20), abs=1e-5)
    assert metrics.settling_time(t, y, A, band=0.02) == pytest.approx(tau * math.log(50), abs=1e-5)
    # signed: the peak stays short of the set-point by A exp(-T/tau)
    assert metrics.overshoot(t, y, A) == pytest.approx(-100 * math.exp(-T / tau), rel=1e-6)
    assert metrics.undershoot(t, y, A) == pytest.approx(-100.0)
    assert metrics.iae(t, y, A) == pytest.approx(A * tau * (1 - math.exp(-T / tau)), rel=1e-6)
    assert metrics.ise(t, y, A) == pytest.approx(A ** 2 * tau / 2 * (1 - math.exp(-2 * T / tau)), rel=1e-6)
    assert metrics.last_value(t, y) == pytest.approx(A * (1 - math.exp(-T / tau)))
    # |e| = A exp(-t/tau) <= tol  ->  t = tau ln(A/tol)
    tol = 0.005
    assert metrics.no_error_time(t, y, A, tol=tol) == pytest.approx(tau * math.log(A / tol), abs=1e-5)


def test_never_settles_gives_nan_or_end():
    t, y = first_order(tau=20.0, T=5.0)
    assert math.isnan(metrics.settling_time(t, y, 5.0))
    assert metrics.settling_time(t, y, 5.0, never="end") == pytest.approx(5.0)
    assert math.isnan(metrics.no_error_time(t, y, 5.0))


# ----------------------------------------------------------------- second order
@pytest.mark.parametrize("zeta,wn", [(0.3, 2.0), (0.5, 1.0), (0.15, 3.0)])
def test_second_order_overshoot_and_rise(zeta, wn):
    t, y = second_order(zeta, wn)
    wd = wn * math.sqrt(1 - zeta ** 2)
    Mp = 100 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta ** 2))
    assert metrics.overshoot(t, y, 1.0) == pytest.approx(Mp, abs=1e-4)
    # first time y = 1: wd t + acos(zeta) = pi
    assert metrics.rise_time(t, y, 1.0) == pytest.approx((math.pi - math.acos(zeta)) / wd, abs=1e-6)
    assert metrics.rise_time(t, y, 1.0, method="0-100") == metrics.rise_time(t, y, 1.0)


def _settling_reference(zeta, wn, band):
    """Independent settling time: y's extrema are at t_k = k pi / wd with
    |y - 1| = exp(-zeta wn t_k); take the last k above the band and find the
    band crossing after it with brentq."""
    wd = wn * math.sqrt(1 - zeta ** 2)
    s = zeta * wn
    k = 1
    while math.exp(-s * (k + 1) * math.pi / wd) > band:
        k += 1
    t_k = k * math.pi / wd
    t_zero = ((k + 1) * math.pi - math.acos(zeta)) / wd  # next crossing of y = 1
    return brentq(lambda x: abs(_so(np.array([x]), zeta, wn)[0] - 1.0) - band, t_k, t_zero, xtol=1e-12)


@pytest.mark.parametrize("zeta,wn", [(0.3, 2.0), (0.5, 1.0), (0.15, 3.0)])
def test_second_order_settling(zeta, wn):
    t, y = second_order(zeta, wn, T=40.0)
    ref = _settling_reference(zeta, wn, 0.05)
    assert metrics.settling_time(t, y, 1.0) == pytest.approx(ref, abs=1e-5)
    assert metrics.settling_time(t, y, 1.0, band=0.02) == pytest.approx(
        _settling_reference(zeta, wn, 0.02), abs=1e-5)


def test_thesis_convention_rise_longer_than_settling():
    """Table 4.2, K_d = 30: rise 6.79 s > settling 6.41 s with 4 % overshoot.
    With the 0-100 % rise time a response overshooting by < 5 % enters the
    band before it reaches the set-point; reproduce that ordering."""
    zeta = 0.72  # overshoot exp(-pi zeta / sqrt(1-zeta^2)) = 3.8 %
    t, y = second_order(zeta, 1.0, T=30.0)
    os_ = metrics.overshoot(t, y, 1.0)
    assert 0 < os_ < 5
    assert metrics.settling_time(t, y, 1.0) < metrics.rise_time(t, y, 1.0)


def test_downward_step():
    """z from 5 m up to 2 m: overshoot is going past 2 m upward (smaller z)."""
    zeta, wn = 0.3, 2.0
    t, y = second_order(zeta, wn, y0=5.0, step=-3.0)
    Mp = math.exp(-math.pi * zeta / math.sqrt(1 - zeta ** 2))
    assert metrics.overshoot(t, y, 2.0, reference="step") == pytest.approx(100 * Mp, abs=1e-4)
    assert metrics.overshoot(t, y, 2.0) == pytest.approx(100 * Mp * 3.0 / 2.0, abs=1e-4)
    wd = wn * math.sqrt(1 - zeta ** 2)
    assert metrics.rise_time(t, y, 2.0) == pytest.approx((math.pi - math.acos(zeta)) / wd, abs=1e-6)
    # first order down: |y - 2| = 3 exp(-t)
    t = np.arange(0, 10 + DT / 2, DT)
    y = 2.0 + 3.0 * np.exp(-t)
    assert metrics.rise_time(t, y, 2.0, method="10-90") == pytest.approx(math.log(9), abs=1e-5)
    assert metrics.settling_time(t, y, 2.0, reference="step") == pytest.approx(math.log(20), abs=1e-5)
    assert metrics.settling_time(t, y, 2.0) == pytest.approx(math.log(30), abs=1e-5)


# ----------------------------------------------------------------- chapter 5 shapes
def test_heading_dip_undershoot_no_error():
    """psi(0) = psi_d = 5 deg, a dip to 4.8 deg at t = tau: Table 5.1 style."""
    sp, depth, tau = 5.0, 0.2, 0.5
    t, y = heading_dip(sp, depth, tau)
    assert metrics.undershoot(t, y, sp) == pytest.approx(-100 * depth / sp, abs=1e-6)  # -4 %
    assert metrics.overshoot(t, y, sp) == pytest.approx(0.0, abs=1e-12)
    assert metrics.settling_time(t, y, sp) == 0.0  # never leaves +-5 % (0.25 deg)
    ref = brentq(lambda x: depth * (x / tau) * math.exp(1 - x / tau) - 0.005, tau, 20 * tau, xtol=1e-12)
    assert metrics.no_error_time(t, y, sp) == pytest.approx(ref, abs=1e-5)
    with pytest.raises(ValueError, match="zero reference"):
        metrics.overshoot(t, y, sp, reference="step")
    # no step -> rise time undefined
    assert math.isnan(metrics.rise_time(t, y, sp))


def test_stationary_error_last_100_samples():
    dt, T = 0.01, 5.0
    t = np.arange(0.0, T + dt / 2, dt)
    y = 4.8 + 0.001 * t
    # mean of a ramp over the last 100 samples = its value at their mid time
    t_mid = np.mean(t[-100:])
    assert t_mid == pytest.approx(T - 99 * dt / 2)
    assert metrics.stationary_error(t, y, 5.0) == pytest.approx(4.8 + 0.001 * t_mid - 5.0, abs=1e-12)
    assert metrics.stationary_error(t, y, 5.0, n=1) == pytest.approx(4.8 + 0.001 * T - 5.0)
    assert metrics.stationary_error(t[:10], y[:10], 5.0) == pytest.approx(np.mean(y[:10]) - 5.0)


def test_control_effort():
    t = np.linspace(0.0, 2 * math.pi, 20001)
    u = 3.0 * np.sin(t)
    assert metrics.control_effort(t, u) == pytest.approx(12.0, rel=1e-6)        # ∫|3 sin| = 12
    assert metrics.control_effort(t, u, norm="square") == pytest.approx(9 * math.pi, rel=1e-6)
    assert metrics.compute("control_effort", t, np.full_like(t, -2.0)) == pytest.approx(4 * math.pi)


def test_interpolation_on_coarse_grid():
    """At a 0.05 s step the interpolated crossing stays close; without
    interpolation the first sample at/after the crossing is returned."""
    tau = 2.0
    t, y = first_order(tau=tau, T=20.0, dt=0.05)
    exact = tau * math.log(20)
    ts = metrics.settling_time(t, y, 5.0)
    assert ts == pytest.approx(exact, abs=2e-3)
    ts_sample = metrics.settling_time(t, y, 5.0, interpolate=False)
    assert exact <= ts_sample < exact + 0.05
    assert ts_sample == pytest.approx(t[np.searchsorted(t, exact)])


def test_times_relative_to_start():
    t, y = first_order(tau=2.0, T=20.0)
    assert metrics.settling_time(t + 100.0, y, 5.0) == pytest.approx(2.0 * math.log(20), abs=1e-5)


def test_bad_input_is_named():
    t, y = first_order(T=1.0)
    with pytest.raises(ValueError, match="differ in length"):
        metrics.rise_time(t, y[:-1], 5.0)
    with pytest.raises(ValueError, match="strictly increasing"):
        metrics.rise_time(t[::-1], y, 5.0)
    bad = y.copy()
    bad[3] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        metrics.overshoot(t, bad, 5.0)
    with pytest.raises(ValueError, match="unknown rise-time method"):
        metrics.rise_time(t, y, 5.0, method="20-80")
    with pytest.raises(ValueError, match="setpoint must be a number"):
        metrics.settling_time(t, y, None)
    with pytest.raises(ValueError, match="unknown metric"):
        metrics.compute("peak_time", t, y, 5.0)
    with pytest.raises(ValueError, match="empty"):
        metrics.iae([], [], 0.0)


def test_rebound_is_the_swing_back_of_a_second_order_step():
    """y = 1 - e^(-zeta w t)(cos(wd t) + zeta/sqrt(1-zeta^2) sin(wd t)): peak overshoot
    M = exp(-pi zeta/sqrt(1-zeta^2)), the swing back after it reaches 1 - M^2 (analytic)."""
    zeta, w = 0.3, 2.0
    wd = w * math.sqrt(1 - zeta ** 2)
    t = np.linspace(0.0, 20.0, 200001)
    y = 1 - np.exp(-zeta * w * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta ** 2) * np.sin(wd * t))
    M = math.exp(-math.pi * zeta / math.sqrt(1 - zeta ** 2))
    assert metrics.rebound(t, y, 1.0) == pytest.approx(-100 * M ** 2, abs=1e-6)
    assert metrics.overshoot(t, y, 1.0) == pytest.approx(100 * M, abs=1e-6)
    # downward step: mirrored; a response that only rises has nothing after its peak
    assert metrics.rebound(t, 2.0 - y, 1.0, y0=2.0) == pytest.approx(-100 * M ** 2, abs=1e-6)
    assert math.isnan(metrics.rebound(t, 1 - np.exp(-t), 1.0))
