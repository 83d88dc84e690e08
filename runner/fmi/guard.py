"""A guard on the magnitudes of an FMU's outputs: a run that blows up stops with a message.

Usage::

    guard = StateGuard(OUTPUTS)                 # limits of KAXAN_LIMITS for these names
    problem = guard.check(values)               # None, or "p = 1.2e+03 rad/s beyond +-100"

The check is two passes over the values in C (``sum``, then the largest |value| / limit; only
near or beyond a limit ``max``/``min`` per limit), about 1 us, so the runner makes it after
every step.  NaN and infinity always fail it.

The limits (:data:`KAXAN_LIMITS`) are two or more orders of magnitude beyond anything the
KAXAN ROV can do (about 1 m/s, a few deg/s, thrusters of +-5 V and tens of N): a state past
them is a model that diverged (e.g. a near-zero inertia with no damping), not a manoeuvre,
and stepping on would only crawl (the FMU's error-controlled integrator takes ever smaller
substeps) towards NaN.  Names without a limit are only checked to be finite.
"""
from __future__ import annotations

import math
import operator
import sys

_NEARLY_ONE = 1.0 - 1e-12

#: name -> (limit on |value|, unit)
KAXAN_LIMITS: dict[str, tuple[float, str]] = {
    **{n: (1e6, "m") for n in ("x", "y", "z")},
    **{n: (1e3, "rad") for n in ("phi", "theta")},
    "psi": (1e6, "rad"),                               # a long run may spin on and on
    **{n: (1e2, "m/s") for n in ("u", "v", "w")},
    **{n: (1e2, "rad/s") for n in ("p", "q", "r")},
    **{n: (1e4, "m/s2") for n in ("u_dot", "v_dot", "w_dot")},
    **{n: (1e4, "rad/s2") for n in ("p_dot", "q_dot", "r_dot")},
    **{n: (1e6, "N") for n in ("tau_X", "tau_Y", "tau_Z", "F1", "F2", "F3", "F4")},
    **{n: (1e6, "N.m") for n in ("tau_K", "tau_M", "tau_N")},
    **{n: (1e3, "V") for n in ("V1", "V2", "V3", "V4")},
}


class StateGuard:
    """Limits for ``names`` (from ``limits``, default :data:`KAXAN_LIMITS`); see module docstring."""

    def __init__(self, names, limits: dict[str, tuple[float, str]] | None = None):
        limits = KAXAN_LIMITS if limits is None else limits
        self.names = tuple(names)
        self.limits = tuple(limits.get(n, (math.inf, ""))[0] for n in self.names)
        self.units = tuple(limits.get(n, (math.inf, ""))[1] for n in self.names)
        self._le = operator.le
        # the fast path: the values of one limit at a time, their max and min (C loops, no call
        # per value); NaN and infinity are caught first by the sum, which they spoil
        groups: dict[float, list[int]] = {}
        for i, lim in enumerate(self.limits):
            if lim != math.inf:
                groups.setdefault(lim, []).append(i)
        self._groups = tuple((operator.itemgetter(*idx) if len(idx) > 1 else _one(idx[0]), lim)
                             for lim, idx in groups.items())
        #: |value| / limit of every value in one pass in C (a third of the groups' cost), below
        #: 1 - 1e-12: the quotients' rounding (an ulp or two) cannot pass a value beyond its
        #: limit; one that close to it is left to the exact comparisons
        self._inverse = tuple(0.0 if lim == math.inf else 1.0 / lim for lim in self.limits)
        self._mul = operator.mul
        self._limit_array = None          # first_failing's limits (numpy, made at its first call)

    def check(self, values) -> str | None:
        """None when every |value| <= its limit (and is finite); else what is wrong."""
        if math.isfinite(sum(values)):
            if max(map(abs, map(self._mul, values, self._inverse)), default=0.0) < _NEARLY_ONE:
                return None
            for group, lim in self._groups:
                g = group(values)
                if max(g) > lim or min(g) < -lim:
                    break
            else:
                return None
        # (the sum overflowed, or a value is past its limit, NaN or infinite: an infinite value
        # of a name without a limit passes |v| <= inf, hence isfinite)
        if all(map(self._le, map(abs, values), self.limits)) and all(map(math.isfinite, values)):
            return None
        bad = []
        for name, v, lim, unit in zip(self.names, values, self.limits, self.units):
            if not math.isfinite(v):
                bad.append(f"{name} = {v}")
            elif abs(v) > lim:
                bad.append(f"{name} = {v:.3g} {unit} beyond +-{lim:g}".rstrip())
        return ", ".join(bad[:4]) + (f" (and {len(bad) - 4} more)" if len(bad) > 4 else "")


    def first_failing(self, rows) -> tuple[int, str] | None:
        """The first of ``rows`` (each as :meth:`check` takes it, or a 2-D array) that fails,
        with what is wrong; None when all pass.  One pass in numpy over them all (the live
        loop's blocks of steps): |value| <= limit fails NaN, and infinity too, an unlimited
        name being held to the largest finite float."""
        import numpy as np

        if self._limit_array is None:
            self._limit_array = np.array([min(lim, sys.float_info.max) for lim in self.limits])
        values = np.asarray(rows, dtype=float)
        good = np.less_equal(np.abs(values), self._limit_array).all(axis=1)
        if good.all():
            return None
        i = int(np.argmin(good))
        row = rows[i]
        return i, self.check(row.tolist() if isinstance(row, np.ndarray) else row)


def _one(i: int):
    """itemgetter of one index, as a 1-tuple (itemgetter(i) gives the bare value)."""
    return lambda values: (values[i],)
