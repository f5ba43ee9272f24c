"""The exploring animal's path: a noisy straight line at constant speed whose heading decorrelates
over a persistence length, with specular bounces off walls (Experimental Procedures)."""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from ..world.arena import Arena


def wall_normals(arena: Arena) -> np.ndarray:
    """[ny, nx, 2] unit vectors pointing away from the nearest wall, on the fine raster."""
    r = arena.fine_raster
    dist = ndimage.distance_transform_edt(np.pad(r.mask, 1))[1:-1, 1:-1]
    gy, gx = np.gradient(dist)
    g = np.stack([gx, gy], axis=-1)
    norm = np.linalg.norm(g, axis=-1, keepdims=True)
    return np.where(norm > 0, g / np.maximum(norm, 1e-12), 0.0)


class Walker:
    """The animal: `walk(duration)` returns its next positions, one every `dt` ms.

    The heading takes Gaussian turns with variance 2 ds / persistence per path length ds, so
    <cos(turn)> decays as exp(-s / persistence). A step that would leave free space reflects the
    heading about the local wall normal.
    """

    def __init__(self, arena: Arena, start, speed: float, persistence: float, dt: float, rng: np.random.Generator):
        self.raster = arena.fine_raster
        self.normals = wall_normals(arena)
        self.ds = speed * dt
        self.dt = dt
        self.turn_std = np.sqrt(2.0 * self.ds / persistence)
        self.rng = rng
        self.x = np.asarray(start, dtype=float).copy()
        heading = rng.uniform(0.0, 2.0 * np.pi)
        self.v = np.array([np.cos(heading), np.sin(heading)])

    def walk(self, duration: float) -> np.ndarray:
        steps = int(round(duration / self.dt))
        turns = self.rng.normal(0.0, self.turn_std, size=steps)
        out = np.empty((steps, 2))
        x, v, ds = self.x, self.v, self.ds
        for k in range(steps):
            c, s = np.cos(turns[k]), np.sin(turns[k])
            v = np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])
            nxt = x + ds * v
            if not self._free(nxt):
                n = self.normals[self._cell(x)]
                if n @ n == 0.0:
                    n = -v
                if v @ n < 0.0:
                    v = v - 2.0 * (v @ n) * n
                nxt = x + ds * v
                if not self._free(nxt):
                    v = n.copy()
                    nxt = x + ds * v
                    if not self._free(nxt):
                        nxt = x
            x = nxt
            out[k] = x
        self.x, self.v = x, v
        return out

    def _cell(self, x):
        r = self.raster
        ny, nx = r.mask.shape
        ix = min(max(int((x[0] - r.origin[0]) / r.cell), 0), nx - 1)
        iy = min(max(int((x[1] - r.origin[1]) / r.cell), 0), ny - 1)
        return iy, ix

    def _free(self, x) -> bool:
        r = self.raster
        ny, nx = r.mask.shape
        ix = int(np.floor((x[0] - r.origin[0]) / r.cell))
        iy = int(np.floor((x[1] - r.origin[1]) / r.cell))
        return 0 <= ix < nx and 0 <= iy < ny and bool(r.mask[iy, ix])
