"""Minimal Wavefront OBJ loader (thesis §3.2.6, §3.2.7), returning triangles with normals.

Usage::

    mesh = load_obj("viewer/assets/rov_frame.obj")
    mesh.positions, mesh.normals      # (n, 3) float32 arrays, 3 rows per triangle

Like the thesis' ``load_obj.cs`` it reads ``v`` vertices, ``vn`` normals and
``f`` faces written as ``v``, ``v/vt``, ``v//vn`` or ``v/vt/vn`` (1-based,
negative indices count from the end); polygons with more than three corners
are split into a triangle fan.  A corner without a normal gets its face's
normal.  Texture coordinates, materials, groups and smoothing commands are
read past.  Malformed lines raise :class:`ObjError` naming file and line.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np


class ObjError(ValueError):
    """A Wavefront file the loader cannot read."""


@dataclass
class Mesh:
    """Unindexed triangles: positions and per-corner normals, both (3 * n_triangles, 3)."""

    positions: np.ndarray
    normals: np.ndarray

    @property
    def triangles(self) -> int:
        return len(self.positions) // 3

    def interleaved(self) -> np.ndarray:
        """float32 rows (x, y, z, nx, ny, nz) for a vertex buffer."""
        return np.hstack([self.positions, self.normals]).astype("f4")


def _index(token: str, count: int, where: str) -> int:
    i = int(token)
    if i < 0:
        i += count
    else:
        i -= 1
    if not 0 <= i < count:
        raise ObjError(f"{where}: index {token} out of range (have {count})")
    return i


def parse_obj(text: str, name: str = "<obj>") -> Mesh:
    """Parse OBJ text; see the module docstring for what is understood."""
    verts: list[tuple[float, float, float]] = []
    norms: list[tuple[float, float, float]] = []
    pos_out: list = []
    nrm_out: list = []
    for lineno, raw in enumerate(text.splitlines(), 1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        key, *rest = line.split()
        where = f"{name}:{lineno}"
        try:
            if key == "v":
                verts.append(tuple(float(a) for a in rest[:3]))
                if len(rest) < 3:
                    raise ObjError(f"{where}: vertex needs 3 coordinates")
            elif key == "vn":
                if len(rest) < 3:
                    raise ObjError(f"{where}: normal needs 3 components")
                norms.append(tuple(float(a) for a in rest[:3]))
            elif key == "f":
                if len(rest) < 3:
                    raise ObjError(f"{where}: face needs at least 3 corners")
                corners = []
                for tok in rest:
                    parts = tok.split("/")
                    vi = _index(parts[0], len(verts), where)
                    ni = _index(parts[2], len(norms), where) if len(parts) > 2 and parts[2] else None
                    corners.append((vi, ni))
                p = np.array([verts[vi] for vi, _ in corners])
                face_n = np.cross(p[1] - p[0], p[2] - p[0])
                for k in range(2, len(p)):  # largest-area fan normal is good enough for planar faces
                    c = np.cross(p[k - 1] - p[0], p[k] - p[0])
                    if np.linalg.norm(c) > np.linalg.norm(face_n):
                        face_n = c
                ln = np.linalg.norm(face_n)
                face_n = face_n / ln if ln > 0 else np.array([0.0, 0.0, -1.0])
                for k in range(1, len(corners) - 1):
                    for vi, ni in (corners[0], corners[k], corners[k + 1]):
                        pos_out.append(verts[vi])
                        nrm_out.append(norms[ni] if ni is not None else face_n)
            # vt, o, g, s, usemtl, mtllib, l, p: not needed for the viewer
        except ValueError as exc:
            if isinstance(exc, ObjError):
                raise
            raise ObjError(f"{where}: {exc}") from None
    if not pos_out:
        raise ObjError(f"{name}: no faces")
    positions = np.asarray(pos_out, dtype="f4")
    normals = np.asarray(nrm_out, dtype="f4")
    lengths = np.linalg.norm(normals, axis=1, keepdims=True)
    normals = np.where(lengths > 0, normals / np.maximum(lengths, 1e-12), normals)
    return Mesh(positions, normals.astype("f4"))


def load_obj(path) -> Mesh:
    """Read and parse an OBJ file."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ObjError(f"cannot read model {path}: {exc.strerror}") from None
    return parse_obj(text, str(path))
