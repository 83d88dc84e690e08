"""Step-response metrics of the thesis, chapters 4 and 5, as pure numpy functions.

Usage::

    from kaxan.runner.common import metrics
    tr = metrics.rise_time(t, z, setpoint=5.0)            # thesis Table 4.1 "Rise Time"
    ts = metrics.settling_time(t, z, setpoint=5.0)        # +-5 % band, §4 / §5
    os = metrics.overshoot(t, z, setpoint=5.0)            # percent, signed

Every metric takes ``(t, y, setpoint, y0=None, ...)``: sample times ``t`` [s]
(strictly increasing), the response ``y``, the desired value ``setpoint`` (a
number, in the units of ``y``) and the initial value ``y0`` (default ``y[0]``).
Times are measured from ``t[0]``.  Crossing times are linearly interpolated
between samples (``interpolate=False`` gives the first sample at/after the
crossing, as a 1 kHz log read by eye would).

Conventions transcribed from the thesis (they differ from some textbooks):

* percentages are of the *desired value* |setpoint| -- §4 and §5: "an error
  band of +-5 % of the desired value"; Table 5.1 reports an undershoot of
  -4.0088 % for psi_d = 5 deg, i.e. psi dipped to 4.80 deg although the step
  size psi_d - psi(0) is zero.  ``reference="step"`` normalises by
  |setpoint - y0| instead (textbook).
* overshoot and undershoot are *signed*: Table 4.2 lists -2.33e-5 % for a
  response whose peak stays just below Z_d.
* the rise time is the 0-100 % rise time (first time y reaches the
  set-point): Table 4.2 lists rise times *longer* than settling times
  (K_d = 30: 6.79 s vs 6.41 s), possible only when the rise time waits for y
  to reach Z_d itself while the 5 % band is entered earlier.  The 10-90 % and
  5-95 % rise times (or any fractions) are options.
* a time that is never reached within the record is ``nan`` by default;
  ``never="end"`` returns the record length instead, which is what the
  thesis prints (25.1 s in Tables 4.2/4.3 for "did not rise/settle").
* the stationary error is mean(last 100 samples) - setpoint (Table 5.1:
  psi ends below psi_d -> negative).  Note: this is y - setpoint, the
  opposite sign of the control error e = setpoint - y used by the PID.
"""
from __future__ import annotations

import math
from typing import Callable

import numpy as np

__all__ = [
    "rise_time", "settling_time", "overshoot", "undershoot", "rebound", "stationary_error",
    "no_error_time", "last_value", "iae", "ise", "control_effort",
    "METRICS", "RISE_TIME_METHODS", "compute",
]

#: named rise-time definitions: (low, high) fractions of the step setpoint - y0
RISE_TIME_METHODS: dict[str, tuple[float, float]] = {
    "0-100": (0.0, 1.0),
    "10-90": (0.1, 0.9),
    "5-95": (0.05, 0.95),
}
DEFAULT_RISE_TIME = "0-100"


# --------------------------------------------------------------------------- helpers
def _as_arrays(t, y) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.ndim != 1 or y.ndim != 1:
        raise ValueError(f"t and y must be 1-D arrays, got shapes {t.shape} and {y.shape}")
    if t.size != y.size:
        raise ValueError(f"t and y differ in length: {t.size} samples of t, {y.size} of y")
    if t.size == 0:
        raise ValueError("empty signal: t and y have no samples")
    if t.size > 1 and not np.all(np.diff(t) > 0):
        raise ValueError("t must be strictly increasing")
    if not np.all(np.isfinite(y)):
        raise ValueError("y contains NaN or infinite values (diverged run?)")
    return t, y


def _scalar(name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {v}")
    return v


def _never(t: np.ndarray, never) -> float:
    if isinstance(never, str):
        if never == "nan":
            return math.nan
        if never == "end":
            return float(t[-1] - t[0])
        raise ValueError(f"never must be 'nan', 'end' or a number, got {never!r}")
    return float(never)


def _reference(setpoint: float, y0: float, reference: str) -> float:
    if reference == "setpoint":
        ref = abs(setpoint)
    elif reference == "step":
        ref = abs(setpoint - y0)
    else:
        raise ValueError(f"reference must be 'setpoint' or 'step', got {reference!r}")
    if ref == 0.0:
        raise ValueError(f"percentage of a zero reference ({reference} = 0); "
                         "use reference='step' or 'setpoint' with a non-zero value")
    return ref


def _direction(setpoint: float, y0: float) -> float:
    """+1 for an upward step (or no step: 'over' means above), -1 downward."""
    return -1.0 if setpoint < y0 else 1.0


def _first_crossing(t, y, level: float, direction: float, interpolate: bool) -> float | None:
    """Time (absolute) at which direction*(y - level) first becomes >= 0, or None."""
    s = direction * (y - level)
    idx = np.flatnonzero(s >= 0.0)
    if idx.size == 0:
        return None
    i = int(idx[0])
    if i == 0 or not interpolate:
        return float(t[i])
    # s[i-1] < 0 <= s[i]: linear interpolation of the zero crossing
    frac = -s[i - 1] / (s[i] - s[i - 1])
    return float(t[i - 1] + frac * (t[i] - t[i - 1]))


def _band_entry(t, err, tol: float, interpolate: bool) -> float | None:
    """Absolute time after which |err| <= tol for the rest of the record, or None."""
    outside = np.abs(err) > tol
    if outside[-1]:
        return None
    idx = np.flatnonzero(outside)
    if idx.size == 0:
        return float(t[0])
    k = int(idx[-1])  # last sample outside; k + 1 is inside
    if not interpolate:
        return float(t[k + 1])
    level = tol if err[k] > 0 else -tol
    frac = (err[k] - level) / (err[k] - err[k + 1])
    return float(t[k] + frac * (t[k + 1] - t[k]))


# --------------------------------------------------------------------------- metrics
def rise_time(t, y, setpoint, y0=None, *, method: str | tuple[float, float] = DEFAULT_RISE_TIME,
              interpolate: bool = True, never="nan") -> float:
    """Rise time [s] of a step response (thesis §4, Tables 4.1-4.4 "Rise Time").

    With fractions (lo, hi) of the step Δ = setpoint - y0, the rise time is
    t_hi - t_lo, where t_f is the first time y has covered the fraction f of Δ
    (y - y0 >= f Δ for an upward step).  ``method``:

    * ``"0-100"`` (default, the thesis' definition, see the module docstring):
      time from t[0] until y first reaches the set-point;
    * ``"10-90"``, ``"5-95"``: the textbook rise times;
    * a tuple ``(lo, hi)`` with 0 <= lo < hi.

    For lo = 0 the start is t[0] (not the first sample where y moves).
    Returns ``never`` ('nan' -> NaN, 'end' -> record length, or a number) if y
    does not reach the upper fraction; NaN if there is no step (setpoint == y0).
    """
    t, y = _as_arrays(t, y)
    sp = _scalar("setpoint", setpoint)
    y0 = float(y[0]) if y0 is None else _scalar("y0", y0)
    if isinstance(method, str):
        try:
            lo, hi = RISE_TIME_METHODS[method]
        except KeyError:
            raise ValueError(f"unknown rise-time method {method!r}; choose one of "
                             f"{sorted(RISE_TIME_METHODS)} or a (low, high) tuple") from None
    else:
        lo, hi = (float(v) for v in method)
    if not 0.0 <= lo < hi:
        raise ValueError(f"rise-time fractions must satisfy 0 <= low < high, got ({lo}, {hi})")
    step = sp - y0
    if step == 0.0:
        return math.nan
    d = _direction(sp, y0)
    t_hi = _first_crossing(t, y, y0 + hi * step, d, interpolate)
    if t_hi is None:
        return _never(t, never)
    t_lo = float(t[0]) if lo == 0.0 else _first_crossing(t, y, y0 + lo * step, d, interpolate)
    return t_hi - t_lo


def settling_time(t, y, setpoint, y0=None, *, band: float = 0.05, reference: str = "setpoint",
                  interpolate: bool = True, never="nan") -> float:
    """Settling time [s]: "the moment when the response is contained inside an
    error band of +-5 % of the desired value" (thesis §4 and §5 considerations).

    The band is |y - setpoint| <= band * |setpoint| (``reference="step"``:
    band * |setpoint - y0|); the result is the time, from t[0], after which y
    stays inside the band until the end of the record.  0 if y never leaves
    it (Table 5.1: "settling time ... 0 for all the cases"); ``never`` if the
    last sample is outside.
    """
    t, y = _as_arrays(t, y)
    sp = _scalar("setpoint", setpoint)
    y0 = float(y[0]) if y0 is None else _scalar("y0", y0)
    tol = float(band) * _reference(sp, y0, reference)
    entry = _band_entry(t, y - sp, tol, interpolate)
    return _never(t, never) if entry is None else entry - float(t[0])


def overshoot(t, y, setpoint, y0=None, *, reference: str = "setpoint") -> float:
    """Overshoot [%]: 100 (y_peak - setpoint) / |setpoint| in the direction of
    the step (thesis Tables 4.1-4.4 "Overshot", 5.2-5.3).

    Signed: negative when the peak stays short of the set-point (Table 4.2,
    K_d = 100: -2.33e-5 %).  For a downward step (setpoint < y0) the peak is
    the minimum and the sign is flipped so that going past the set-point is
    positive.  With no step (setpoint == y0, chapter 5) "over" means above.
    """
    return _excursion(t, y, setpoint, y0, reference, np.max)


def undershoot(t, y, setpoint, y0=None, *, reference: str = "setpoint") -> float:
    """Undershoot [%]: 100 (y_min - setpoint) / |setpoint|, the excursion to the
    side *opposite* to the step (thesis §5, Tables 5.1-5.3 "Undershot").

    Signed and normally negative: Table 5.1, K_p = 250, psi_d = psi(0) = 5 deg:
    -4.0088 %, i.e. psi dipped to 4.80 deg.  For an upward step from y0 below
    the set-point this is (y0 - setpoint)/|setpoint| at least (e.g. -100 %
    for a depth step from 0), as the thesis definition implies; for a
    downward step the sign is flipped like :func:`overshoot`.
    """
    return _excursion(t, y, setpoint, y0, reference, np.min)


def rebound(t, y, setpoint, y0=None, *, reference: str = "setpoint") -> float:
    """Rebound [%]: 100 (y_dip - setpoint) / |setpoint|, where y_dip is the extreme of the
    swing back after the (over)shoot peak, i.e. the extreme of the direction-reversed
    response after the first maximum in the direction of the step.

    Signed like :func:`undershoot` (normally negative: the response swings back below the
    set-point).  Whether it passes -5 % decides whether the settling time is the entry into
    the band after the peak or the return after the swing back (thesis Table 4.1: 9.59 s
    for K_p >= 65, 11.0-11.4 s for K_p = 20-60).  NaN if nothing follows the peak.
    """
    t, y = _as_arrays(t, y)
    sp = _scalar("setpoint", setpoint)
    y0 = float(y[0]) if y0 is None else _scalar("y0", y0)
    d = _direction(sp, y0)
    s = d * y
    peak = int(np.argmax(s))
    if peak == s.size - 1:
        return math.nan
    return 100.0 * (float(np.min(s[peak:])) - d * sp) / _reference(sp, y0, reference)


def _excursion(t, y, setpoint, y0, reference: str, extreme) -> float:
    """100 (extreme(d y) - d setpoint) / reference, d = +1 for an upward step, -1 downward."""
    t, y = _as_arrays(t, y)
    sp = _scalar("setpoint", setpoint)
    y0 = float(y[0]) if y0 is None else _scalar("y0", y0)
    d = _direction(sp, y0)
    return 100.0 * (float(extreme(d * y)) - d * sp) / _reference(sp, y0, reference)


def stationary_error(t, y, setpoint, y0=None, *, n: int = 100) -> float:
    """Stationary error: mean of the last ``n`` samples minus the set-point
    (thesis §5: "The mean between the last 100 values of the response and the
    desired value was taken as Stationary Error"), in the units of y.

    Sign y - setpoint (Table 5.1: psi settles below psi_d -> negative).  At the
    thesis' 1 kHz logging 100 samples are the last 0.1 s; with another
    communication step pass ``n`` accordingly.  Fewer samples than n -> all.
    """
    t, y = _as_arrays(t, y)
    sp = _scalar("setpoint", setpoint)
    n = int(n)
    if n < 1:
        raise ValueError(f"n must be >= 1, got {n}")
    return float(np.mean(y[-n:]) - sp)


def no_error_time(t, y, setpoint, y0=None, *, tol: float = 0.005, interpolate: bool = True,
                  never="nan") -> float:
    """"No error" time [s] (thesis §5, Tables 5.2-5.3 "No error (Sec)"): the
    time, from t[0], after which "the response during the rest of the sample is
    contained inside an error band of +-0.005 deg of the desired value", i.e.
    |y - setpoint| <= tol (absolute, units of y: pass y in degrees).

    ``never`` (default NaN: the blank cells of Tables 5.1/5.2) if the band is
    not held until the end of the record.
    """
    t, y = _as_arrays(t, y)
    sp = _scalar("setpoint", setpoint)
    tol = _scalar("tol", tol)
    if tol < 0:
        raise ValueError(f"tol must be >= 0, got {tol}")
    entry = _band_entry(t, y - sp, tol, interpolate)
    return _never(t, never) if entry is None else entry - float(t[0])


def last_value(t, y, setpoint=None, y0=None) -> float:
    """Last sample of y (thesis Tables 5.2-5.3 "Last")."""
    t, y = _as_arrays(t, y)
    return float(y[-1])


def _trapezoid(t: np.ndarray, f: np.ndarray) -> float:
    if t.size < 2:
        return 0.0
    return float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(t)))


def iae(t, y, setpoint, y0=None) -> float:
    """Integral of the absolute error, IAE = ∫ |setpoint - y| dt over the
    record (trapezoidal rule).  ``setpoint`` may be a number or an array
    of len(t) (time-varying reference)."""
    t, y = _as_arrays(t, y)
    e = np.broadcast_to(np.asarray(setpoint, dtype=float), y.shape) - y
    return _trapezoid(t, np.abs(e))


def ise(t, y, setpoint, y0=None) -> float:
    """Integral of the squared error, ISE = ∫ (setpoint - y)^2 dt (trapezoidal
    rule); ``setpoint`` a number or an array of len(t)."""
    t, y = _as_arrays(t, y)
    e = np.broadcast_to(np.asarray(setpoint, dtype=float), y.shape) - y
    return _trapezoid(t, e * e)


def control_effort(t, u, setpoint=None, y0=None, *, norm: str = "abs") -> float:
    """Control effort of the actuator signal u (e.g. the applied thruster
    voltage V4 of the depth loop): ``norm="abs"`` ∫ |u| dt [V s] (default),
    ``"square"`` ∫ u^2 dt [V^2 s].  ``setpoint``/``y0`` are accepted for a
    uniform signature and ignored."""
    t, u = _as_arrays(t, u)
    if norm == "abs":
        return _trapezoid(t, np.abs(u))
    if norm == "square":
        return _trapezoid(t, u * u)
    raise ValueError(f"norm must be 'abs' or 'square', got {norm!r}")


#: name -> function; every function accepts (t, y, setpoint, y0, **options)
METRICS: dict[str, Callable[..., float]] = {
    "rise_time": rise_time,
    "settling_time": settling_time,
    "overshoot": overshoot,
    "undershoot": undershoot,
    "rebound": rebound,
    "stationary_error": stationary_error,
    "no_error_time": no_error_time,
    "last_value": last_value,
    "iae": iae,
    "ise": ise,
    "control_effort": control_effort,
}


def compute(name: str, t, y, setpoint=None, y0=None, **options) -> float:
    """Look a metric up by name and evaluate it; unknown name -> ValueError."""
    try:
        fn = METRICS[name]
    except KeyError:
        raise ValueError(f"unknown metric {name!r}; known: {', '.join(METRICS)}") from None
    return fn(t, y, setpoint, y0, **options)
