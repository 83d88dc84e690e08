"""Angles as a pilot reads them: wrapped, never 389 degrees.

* :func:`wrap_pi` -- an angle [rad] in (-pi, pi] (the heading error the PID uses, fmus/KaxanROV.md)
* :func:`compass_deg` -- a heading [rad] as a compass reading in [0, 360) degrees
* :func:`compass_text` / :func:`compass_reading` -- the three digits a pilot reads, ``000`` ..
  ``359``, of a heading [rad] / a compass angle [deg]: every heading, set-point, bearing and
  current direction the HUD, the events and the consoles print goes through them (rounding
  359.5 .. 360 reads ``000``, never ``360``)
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


def compass_reading(degrees: float) -> str:
    """A compass angle [deg] as the three digits a pilot reads: ``000`` .. ``359`` (whole
    degrees, 359.5 .. 360 and -0.5 .. 0 read ``000``); ``---`` for no number."""
    if degrees is None or not math.isfinite(degrees):
        return "---"
    return f"{int(math.floor(degrees + 0.5)) % 360:03d}"     # half up (round() would give 2.5 -> 002)


def compass_text(angle: float) -> str:
    """A heading [rad] as the three digits a pilot reads (:func:`compass_reading`)."""
    if angle is None or not math.isfinite(angle):
        return "---"
    return compass_reading(math.degrees(angle))


def relative_deg(a: float, b: float) -> float:
    """b - a [rad] as degrees in (-180, 180]."""
    return math.degrees(wrap_pi(b - a))


def bearing(from_x: float, from_y: float, to_x: float, to_y: float) -> float:
    """NED bearing [rad] from one point to another (0 = north, pi/2 = east)."""
    return math.atan2(to_y - from_y, to_x - from_x)
