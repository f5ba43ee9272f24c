"""The exploring animal's path: a noisy straight line at constant speed whose heading decorrelates
over a persistence length, with specular bounces off walls (Experimental Procedures)."""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from .arena import Arena


def wall_normals(arena: Arena) -> np.ndarray:
    """[ny, nx, 2] unit vectors pointing away from the nearest wall, on the fine raster."""
    r = arena.fine_raster
    dist = ndimage.distance_transform_edt(np.pad(r.mask, 1))[1:-1, 1:-1]
    gy, gx = np.gradient(dist)
    g = np.stack([gx, gy], axis=-1)
    norm = np.linalg.norm(g, axis=-1, keepdims=True)
    return np.where(norm > 0, g / np.maximum(norm, 1e-12), 0.0)


def wander(
    arena: Arena,
    start: np.ndarray,
    speed: float,
    persistence: float,
    duration: float,
    dt: float,
    rng: np.random.Generator,
) -> np.ndarray:
    """Positions every dt (ms) for `duration` ms, moving `speed` arena units per ms.

    The heading takes Gaussian turns with variance 2 ds / persistence per path length ds, so
    <cos(turn)> decays as exp(-s / persistence). A step that would leave free space reflects the
    heading about the local wall normal.
    """
    r = arena.fine_raster
    normals = wall_normals(arena)
    steps = int(np.ceil(duration / dt))
    ds = speed * dt
    turn_std = np.sqrt(2.0 * ds / persistence)
    turns = rng.normal(0.0, turn_std, size=steps)
    out = np.empty((steps, 2))
    x = np.asarray(start, dtype=float).copy()
    heading = rng.uniform(0.0, 2.0 * np.pi)
    v = np.array([np.cos(heading), np.sin(heading)])
    ny, nx = r.mask.shape
    for k in range(steps):
        c, s = np.cos(turns[k]), np.sin(turns[k])
        v = np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])
        nxt = x + ds * v
        if not _free(r, nxt, nx, ny):
            iy, ix = _cell(r, x, nx, ny)
            n = normals[iy, ix]
            if n @ n == 0.0:
                n = -v
            if v @ n < 0.0:
                v = v - 2.0 * (v @ n) * n
            nxt = x + ds * v
            if not _free(r, nxt, nx, ny):
                v = n.copy() if n @ n > 0 else -v
                nxt = x + ds * v
                if not _free(r, nxt, nx, ny):
                    nxt = x
        x = nxt
        out[k] = x
    return out


def _cell(r, x, nx, ny):
    ix = min(max(int((x[0] - r.origin[0]) / r.cell), 0), nx - 1)
    iy = min(max(int((x[1] - r.origin[1]) / r.cell), 0), ny - 1)
    return iy, ix


def _free(r, x, nx, ny) -> bool:
    ix = int(np.floor((x[0] - r.origin[0]) / r.cell))
    iy = int(np.floor((x[1] - r.origin[1]) / r.cell))
    return 0 <= ix < nx and 0 <= iy < ny and bool(r.mask[iy, ix])
