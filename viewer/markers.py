"""Exercise markers drawn in the scene: gates, buoys over targets, the landing pad, the home post.

Usage::

    markers = markers_of(scenario)              # from the scenario's [exercise] objectives
    for mesh, colour in marker_meshes(markers, seabed_depth=20.0): ...

A marker is a small dict in NED metres: ``{"kind": "gate", x, y, z, heading [rad], width,
height}``, ``{"kind": "buoy", x, y, z}`` (a target in mid-water: a ball on a line from the
seabed), ``{"kind": "pad", x, y}`` (a landing target on the seabed), ``{"kind": "ring", x, y,
r_min, r_max, z}`` (a stand-off band round a point).  Meshes are unindexed triangles with
normals (:class:`kaxan.viewer.objloader.Mesh`).

Contact marks (:func:`contact_meshes`): where the ROV touched, from the runner's status
(``marks``: [t, obstacle, x, y, z]): a red disc on the sand for the seabed, a red ball on the
leg's surface for a platform leg.
"""
from __future__ import annotations

import math

import numpy as np

from .objloader import Mesh

GATE_COLOUR = (0.1, 0.9, 0.3)
BUOY_COLOUR = (1.0, 0.45, 0.0)
PAD_COLOUR = (0.95, 0.95, 0.95)
RING_COLOUR = (0.2, 0.7, 1.0)
TOUCH_COLOUR = (1.0, 0.2, 0.08)
TOUCH_RADIUS = 0.45     # m, the mark a touch leaves on the seabed (about the ROV's half length)
BAR = 0.08          # m, gate frame and line thickness


def _quad(a, b, c, d, n):
    return [a, b, c, a, c, d], [n] * 6


def box(lo, hi, rot=None, at=(0.0, 0.0, 0.0)):
    """Triangles of an axis-aligned box [lo, hi], then rotated by `rot` (3x3) and moved to `at`."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    pts, nrm = [], []
    for axis in range(3):
        for side in (-1, 1):
            n = np.zeros(3)
            n[axis] = side
            u, w = [a for a in range(3) if a != axis]
            corners = []
            for du, dw in ((0, 0), (1, 0), (1, 1), (0, 1)):
                p = np.where(side > 0, hi, lo).astype(float).copy()
                p[axis] = hi[axis] if side > 0 else lo[axis]
                p[u] = hi[u] if du else lo[u]
                p[w] = hi[w] if dw else lo[w]
                corners.append(p)
            if np.dot(np.cross(corners[1] - corners[0], corners[2] - corners[0]), n) < 0:
                corners = corners[::-1]
            q, qn = _quad(*corners, n)
            pts += q
            nrm += qn
    return _place(pts, nrm, rot, at)


def _place(pts, nrm, rot, at):
    p = np.asarray(pts, float)
    n = np.asarray(nrm, float)
    if rot is not None:
        p, n = p @ rot.T, n @ rot.T
    return p + np.asarray(at, float), n


def cylinder(center, radius, height, segments=16):
    """Vertical (NED z) cylinder, sides only, centred on `center`."""
    cx, cy, cz = center
    pts, nrm = [], []
    for k in range(segments):
        a0, a1 = 2 * math.pi * k / segments, 2 * math.pi * (k + 1) / segments
        n0 = np.array([math.cos(a0), math.sin(a0), 0.0])
        n1 = np.array([math.cos(a1), math.sin(a1), 0.0])
        p = [np.array([cx, cy, cz - height / 2]) + radius * n0, np.array([cx, cy, cz - height / 2]) + radius * n1,
             np.array([cx, cy, cz + height / 2]) + radius * n1, np.array([cx, cy, cz + height / 2]) + radius * n0]
        pts += [p[0], p[2], p[1], p[0], p[3], p[2]]
        nrm += [n0, n1, n1, n0, n0, n1]
    return np.asarray(pts), np.asarray(nrm)


def sphere(center, radius, rings=8, segments=12):
    pts, nrm = [], []
    c = np.asarray(center, float)

    def v(i, j):
        th, ph = math.pi * i / rings, 2 * math.pi * j / segments
        return np.array([math.sin(th) * math.cos(ph), math.sin(th) * math.sin(ph), math.cos(th)])

    for i in range(rings):
        for j in range(segments):
            a, b, cc, d = v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1)
            for tri in ((a, b, cc), (a, cc, d)):
                for q in tri:
                    pts.append(c + radius * q)
                    nrm.append(q)
    return np.asarray(pts), np.asarray(nrm)


def disc(center, radius, segments=24, up=True):
    """A flat disc in the horizontal plane at `center`, facing up (NED -z) when `up`."""
    cx, cy, cz = center
    n = np.array([0.0, 0.0, -1.0 if up else 1.0])
    pts, nrm = [], []
    for k in range(segments):
        a0, a1 = 2 * math.pi * k / segments, 2 * math.pi * (k + 1) / segments
        tri = [np.array([cx, cy, cz]), np.array([cx + radius * math.cos(a0), cy + radius * math.sin(a0), cz]),
               np.array([cx + radius * math.cos(a1), cy + radius * math.sin(a1), cz])]
        pts += tri[::-1] if up else tri      # counter-clockwise seen from the side the normal points to
        nrm += [n] * 3
    return np.asarray(pts), np.asarray(nrm)


def contact_meshes(marks, seabed_depth: float) -> list[tuple[Mesh, tuple]]:
    """One mesh for the marks of the touches (module docstring); [] without marks."""
    parts = []
    for mark in marks:
        try:
            _, name, x, y, z = mark
            x, y, z = float(x), float(y), float(z)
        except (TypeError, ValueError):
            continue
        if not all(math.isfinite(v) and abs(v) < 1e5 for v in (x, y, z)):
            continue
        if name == "seabed":
            parts.append(disc((x, y, seabed_depth - 0.015), TOUCH_RADIUS))
        else:
            parts.append(sphere((x, y, z), 0.18))
    return [(_merge(parts), TOUCH_COLOUR)] if parts else []


def _rot_z(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _merge(parts) -> Mesh:
    return Mesh(np.vstack([p for p, _ in parts]).astype("f4"), np.vstack([n for _, n in parts]).astype("f4"))


def marker_meshes(markers, seabed_depth: float) -> list[tuple[Mesh, tuple]]:
    out = []
    for m in markers:
        kind = m["kind"]
        if kind == "gate":
            hw, hh, b = m["width"] / 2, m["height"] / 2, BAR
            rot = _rot_z(m["heading"])      # gate frame in its own axes: x = passage, y = across
            at = (m["x"], m["y"], m["z"])
            parts = [box((-b, -hw - b, -hh - b), (b, -hw, hh + b), rot, at),
                     box((-b, hw, -hh - b), (b, hw + b, hh + b), rot, at),
                     box((-b, -hw, -hh - b), (b, hw, -hh), rot, at),
                     box((-b, -hw, hh), (b, hw, hh + b), rot, at)]
            out.append((_merge(parts), GATE_COLOUR))
        elif kind == "buoy":
            z = m["z"]
            line = cylinder((m["x"], m["y"], (z + seabed_depth) / 2), 0.02, max(seabed_depth - z, 0.01), 6)
            out.append((_merge([sphere((m["x"], m["y"], z), 0.25), line]), BUOY_COLOUR))
        elif kind == "pad":
            z = seabed_depth - 0.02
            r = m.get("radius", 1.0)
            parts = [box((-r, -BAR * 1.5, -0.02), (r, BAR * 1.5, 0.0), None, (m["x"], m["y"], z)),
                     box((-BAR * 1.5, -r, -0.02), (BAR * 1.5, r, 0.0), None, (m["x"], m["y"], z))]
            for k in range(24):                        # a ring of short bars at the radius
                a = 2 * math.pi * k / 24
                parts.append(box((-0.12, -0.03, -0.02), (0.12, 0.03, 0.0), _rot_z(a + math.pi / 2),
                                 (m["x"] + r * math.cos(a), m["y"] + r * math.sin(a), z)))
            out.append((_merge(parts), PAD_COLOUR))
        elif kind == "ring":
            parts = []
            for r in (m["r_min"], m["r_max"]):
                for k in range(36):
                    a = 2 * math.pi * k / 36
                    parts.append(box((-0.15, -0.015, -0.015), (0.15, 0.015, 0.015), _rot_z(a + math.pi / 2),
                                     (m["x"] + r * math.cos(a), m["y"] + r * math.sin(a), m["z"])))
            out.append((_merge(parts), RING_COLOUR))
    return out


def markers_of(scenario) -> list[dict]:
    """The markers of a scenario's exercise objectives (none for a plain scenario)."""
    ex = scenario.exercise
    if ex is None:
        return []
    out = []
    z_start = scenario.initial.get("z_start", 0.0)
    for o in ex.objectives:
        v = o.values
        if o.type == "gates":
            out += [{"kind": "gate", "x": g.x, "y": g.y, "z": g.z, "heading": g.heading, "width": g.width,
                     "height": g.height} for g in o.gates]
        elif o.type == "station_keep":
            out.append({"kind": "buoy", "x": v["x"], "y": v["y"], "z": v["z"] - 0.6})
        elif o.type == "reach":
            if ex.navigation:                # else the trainee finds the place (by sonar)
                out.append({"kind": "buoy", "x": v["x"], "y": v["y"], "z": v.get("z", z_start) - 0.6})
        elif o.type == "land":
            out.append({"kind": "pad", "x": v["x"], "y": v["y"], "radius": v["radius"]})
        elif o.type == "circle":
            out.append({"kind": "ring", "x": v["x"], "y": v["y"], "r_min": v["standoff_min"],
                        "r_max": v["standoff_max"], "z": z_start + 0.6})
    return out
