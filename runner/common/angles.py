"""Angles as a pilot reads them: wrapped, never 389 degrees.

* :func:`wrap_pi` -- an angle [rad] in (-pi, pi] (the heading error the PID uses, fmus/KaxanROV.md)
* :func:`compass_deg` -- a heading [rad] as a compass reading in [0, 360) degrees
* :func:`relative_deg` -- b - a in (-180, 180] degrees (e.g. a bearing relative to the bow)
"""
from __future__ import annotations

import math

TWO_PI = 2.0 * math.pi


def wrap_pi(angle: float) -> float:
    """``angle`` [rad] wrapped into (-pi, pi]."""
    a = math.fmod(angle + math.pi, TWO_PI)
    if a <= 0.0:
        a += TWO_PI
    return a - math.pi


def compass_deg(angle: float) -> float:
    """Heading [rad] -> compass degrees in [0, 360) (0 = north, 90 = east, NED)."""
    d = math.degrees(angle) % 360.0
    return 0.0 if d >= 359.9999999 else d


def relative_deg(a: float, b: float) -> float:
    """b - a [rad] as degrees in (-180, 180]."""
    return math.degrees(wrap_pi(b - a))


def bearing(from_x: float, from_y: float, to_x: float, to_y: float) -> float:
    """NED bearing [rad] from one point to another (0 = north, pi/2 = east)."""
    return math.atan2(to_y - from_y, to_x - from_x)
