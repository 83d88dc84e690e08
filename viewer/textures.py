"""Procedural textures (thesis §3.2.3 sand.bmp, §3.2.4 sea.bmp), generated, never downloaded.

Usage::

    rgb = sand(256)     # (256, 256, 3) uint8, tiles seamlessly
    rgb = sea(256)

Both are sums of periodic value-noise octaves (lattice noise on a torus, so the
tile wraps without seams when the seabed repeats it), coloured with numpy.
"""
from __future__ import annotations

import numpy as np


def _periodic_noise(size: int, cells: int, rng: np.random.Generator) -> np.ndarray:
    """Smooth value noise in [0, 1] on a size x size torus with `cells` lattice cells."""
    lattice = rng.random((cells, cells))
    t = np.arange(size) * cells / size
    i0 = np.floor(t).astype(int)
    f = t - i0
    f = f * f * (3 - 2 * f)  # smoothstep
    i1 = (i0 + 1) % cells
    a = lattice[i0][:, i0] * (1 - f)[None, :] + lattice[i0][:, i1] * f[None, :]
    b = lattice[i1][:, i0] * (1 - f)[None, :] + lattice[i1][:, i1] * f[None, :]
    return a * (1 - f)[:, None] + b * f[:, None]


def fractal(size: int, seed: int, octaves=(4, 8, 16, 32, 64), gain: float = 0.55) -> np.ndarray:
    """Normalized sum of noise octaves in [0, 1]."""
    rng = np.random.default_rng(seed)
    total = np.zeros((size, size))
    amp, norm = 1.0, 0.0
    for cells in octaves:
        cells = min(cells, size)
        total += amp * _periodic_noise(size, cells, rng)
        norm += amp
        amp *= gain
    total /= norm
    return (total - total.min()) / max(total.max() - total.min(), 1e-9)


def sand(size: int = 256, seed: int = 7) -> np.ndarray:
    """Sea-bottom sand: warm beige with ripples and grain."""
    n = fractal(size, seed)
    y, x = np.mgrid[0:size, 0:size] / size
    ripples = 0.5 + 0.5 * np.sin(2 * np.pi * (6 * x + 2 * y + 0.6 * n))  # periodic: integer wave numbers
    grain = np.random.default_rng(seed + 1).random((size, size))
    shade = 0.55 + 0.25 * n + 0.12 * ripples + 0.08 * grain
    base = np.array([0.86, 0.76, 0.55])
    rgb = np.clip(shade[..., None] * base[None, None, :], 0, 1)
    return (rgb * 255).astype(np.uint8)


def sea(size: int = 256, seed: int = 11) -> np.ndarray:
    """Water surface seen from below: light blue-green with caustic-like streaks."""
    n = fractal(size, seed, octaves=(4, 8, 16, 32))
    caustic = 1.0 - np.abs(2 * fractal(size, seed + 5, octaves=(8, 16)) - 1)
    shade = 0.55 + 0.25 * n + 0.3 * caustic ** 4
    base = np.array([0.55, 0.80, 0.90])
    rgb = np.clip(shade[..., None] * base[None, None, :], 0, 1)
    return (rgb * 255).astype(np.uint8)


def save_png(rgb: np.ndarray, path) -> None:
    """Write a texture for inspection (Pillow)."""
    from PIL import Image
    Image.fromarray(rgb).save(path)
