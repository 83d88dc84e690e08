"""What the pages' templates use to show numbers, times and trends (Jinja2 filters)."""
from __future__ import annotations

import datetime as dt
import math

from markupsafe import Markup, escape

from ..records.store import trend


def when(value) -> str:
    """A stored time in the server's local zone, to the minute: ``2026-05-04 14:03``."""
    if value is None:
        return "—"
    if isinstance(value, str):
        value = dt.datetime.fromisoformat(value)
    if isinstance(value, (int, float)):
        value = dt.datetime.fromtimestamp(value, dt.timezone.utc)
    return value.astimezone().strftime("%Y-%m-%d %H:%M")


def points(value, max_points=None) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "—"
    return f"{value:.1f}" + (f" / {max_points:.0f}" if max_points else "")


def seconds(value) -> str:
    if value is None:
        return "—"
    m, s = divmod(int(round(value)), 60)
    return f"{m}:{s:02d}"


def trend_mark(scores) -> Markup:
    """An arrow and the points per attempt over the latest attempts (records.store.trend)."""
    slope = trend(list(scores))
    if slope is None:
        return Markup('<span class="trend flat" title="one attempt: no trend yet">·</span>')
    if slope > 1.0:
        cls, arrow = "up", "▲"
    elif slope < -1.0:
        cls, arrow = "down", "▼"
    else:
        cls, arrow = "flat", "▶"
    return Markup(f'<span class="trend {cls}" title="{slope:+.1f} points per attempt over the last '
                  f'{min(len(scores), 5)}">{arrow} {slope:+.1f}</span>')


def sparkline(scores, max_points: float = 100.0, width: int = 80, height: int = 18) -> Markup:
    """The attempts' scores in time order as a small inline SVG (a failed attempt is 0)."""
    ys = [float(s) for s in scores][-20:]
    if len(ys) < 2:               # one attempt: no line to draw
        return Markup("")
    top = max(max_points, max(ys), 1.0)
    n = len(ys)
    xs = [width / 2] if n == 1 else [i * (width - 4) / (n - 1) + 2 for i in range(n)]
    pts = " ".join(f"{x:.1f},{height - 2 - y / top * (height - 4):.1f}" for x, y in zip(xs, ys))
    dots = "".join(f'<circle cx="{x:.1f}" cy="{height - 2 - y / top * (height - 4):.1f}" r="1.8"/>'
                   for x, y in zip(xs, ys))
    label = escape(", ".join(f"{y:.0f}" for y in ys))
    return Markup(f'<svg class="spark" width="{width}" height="{height}" viewBox="0 0 {width} {height}" '
                  f'role="img" aria-label="scores {label}"><title>scores: {label}</title>'
                  f'<polyline points="{pts}"/>{dots}</svg>')


def setup(templates) -> None:
    env = templates.env
    env.filters.update(when=when, points=points, seconds=seconds, trend_mark=trend_mark, sparkline=sparkline)
