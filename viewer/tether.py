"""The umbilical drawn in the scene: a tube through its points, a float at the surface end.

Usage::

    positions, normals = tube_mesh(points)        # points: (n, 3) NED, surface end first
    # unindexed triangles, as kaxan.viewer.objloader.Mesh; the scene writes them to a dynamic VBO

The tube follows the polyline of the stream's points (``StateMessage.tether``: the surface end,
the cable's nodes, the vehicle's attachment point).  Its radius, :data:`TUBE_RADIUS`, is larger
than the KAXAN's 16 mm umbilical (``Data.Umbilical``): at the orbit view's scale (1.5 m half
height, llvmpipe's half-resolution rendering) a true-size tube is a pixel wide.  Each ring is
perpendicular to the mean direction of its two segments and carries the previous ring's
orientation along (parallel transport), so the tube neither pinches at a bend nor twists.
"""
from __future__ import annotations

import numpy as np

TUBE_RADIUS = 0.03          # m (the real cable: 0.008 m; see the module docstring)
TUBE_SIDES = 8
TETHER_COLOUR = (1.0, 0.42, 0.05)     # the orange of an ROV umbilical's jacket
FLOAT_RADIUS = 0.25         # m: the float marking the surface end
FLOAT_COLOUR = (1.0, 0.85, 0.1)


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > 1e-12, n, 1.0)


def tube_mesh(points, radius: float = TUBE_RADIUS, sides: int = TUBE_SIDES):
    """(positions, normals) float32 arrays of shape (6 (n-1) sides, 3): the tube's triangles
    (counter-clockwise seen from outside).  Consecutive equal points are dropped; fewer than
    two distinct points give empty arrays."""
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    if len(p) >= 2:
        keep = np.concatenate([[True], np.linalg.norm(np.diff(p, axis=0), axis=1) > 1e-9])
        p = p[keep]
    if len(p) < 2:
        empty = np.zeros((0, 3), dtype="f4")
        return empty, empty
    seg = _unit(np.diff(p, axis=0))                         # (n-1, 3)
    tangent = np.empty_like(p)
    tangent[0], tangent[-1] = seg[0], seg[-1]
    if len(p) > 2:
        tangent[1:-1] = _unit(seg[:-1] + seg[1:])
        flat = np.linalg.norm(seg[:-1] + seg[1:], axis=1) < 1e-9   # a full reversal: use the segment
        tangent[1:-1][flat] = seg[1:][flat]
    # the first ring's axis: any direction perpendicular to the first tangent
    trial = np.array([0.0, 0.0, 1.0]) if abs(tangent[0][2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    u = _unit(np.cross(tangent[0], trial))
    rings_u, rings_v = [], []
    for t in tangent:
        u = _unit(u - np.dot(u, t) * t)                     # carried along, kept perpendicular
        if np.linalg.norm(u) < 0.5:                          # degenerate: start again
            trial = np.array([0.0, 0.0, 1.0]) if abs(t[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
            u = _unit(np.cross(t, trial))
        rings_u.append(u)
        rings_v.append(np.cross(t, u))
    angles = 2 * np.pi * np.arange(sides) / sides
    c, s = np.cos(angles), np.sin(angles)
    normal = (np.array(rings_u)[:, None, :] * c[None, :, None]
              + np.array(rings_v)[:, None, :] * s[None, :, None])       # (n, sides, 3)
    ring = p[:, None, :] + radius * normal
    j = np.arange(sides)
    k = (j + 1) % sides
    # two triangles per quad between ring i and i+1 (orientation: outward with v = t x u)
    a, b = ring[:-1][:, j], ring[:-1][:, k]
    c_, d = ring[1:][:, k], ring[1:][:, j]
    na, nb, nc, nd = normal[:-1][:, j], normal[:-1][:, k], normal[1:][:, k], normal[1:][:, j]
    positions = np.stack([a, b, c_, a, c_, d], axis=2).reshape(-1, 3)
    normals = np.stack([na, nb, nc, na, nc, nd], axis=2).reshape(-1, 3)
    return positions.astype("f4"), normals.astype("f4")
