"""Geodesic distances in free space, independent of the network: Dijkstra on a fine raster.

Moves go to every cell within an 11 x 11 neighbourhood whose straight segment stays free (the
coprime offsets: 96 directions, at most 11.3 degrees apart), so the grid metric overestimates a
straight line by at most 1 / cos(5.7 deg) - 1 = 0.5 %. Used as the reference for wave timing,
SVF directions and path lengths.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import gcd

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from .arena import Arena, Raster


def _moves(radius: int = 5) -> list[tuple[int, int]]:
    out = []
    for dy in range(-radius, radius + 1):
        for dx in range(-radius, radius + 1):
            if (dx, dy) != (0, 0) and gcd(abs(dx), abs(dy)) == 1:
                out.append((dx, dy))
    return out


@dataclass
class GeodesicField:
    raster: Raster
    distance: np.ndarray
    """[ny, nx] geodesic distance from the sources, inf where unreachable or not free."""

    def at(self, points: np.ndarray) -> np.ndarray:
        """Distance at arbitrary free points: the best nearby raster node plus the straight hop."""
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        iy, ix = self.raster.index(pts)
        ny, nx = self.distance.shape
        best = np.full(len(pts), np.inf)
        c = self.raster.cell
        for oy in (-1, 0, 1):
            for ox in (-1, 0, 1):
                jy, jx = iy + oy, ix + ox
                ok = (jx >= 0) & (jy >= 0) & (jx < nx) & (jy < ny)
                d = np.full(len(pts), np.inf)
                cy, cx = jy[ok], jx[ok]
                centre = self.raster.origin + (np.stack([cx, cy], axis=1) + 0.5) * c
                d[ok] = self.distance[cy, cx] + np.linalg.norm(pts[ok] - centre, axis=1)
                best = np.minimum(best, d)
        return best

    def direction(self, points: np.ndarray) -> np.ndarray:
        """Unit vectors of steepest descent of the distance (towards the nearest source)."""
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        h = self.raster.cell * 1.5
        dx = self.at(pts + [h, 0]) - self.at(pts - [h, 0])
        dy = self.at(pts + [0, h]) - self.at(pts - [0, h])
        # one-sided where a probe leaves free space
        here = self.at(pts)
        for axis, dd in ((0, dx), (1, dy)):
            off = np.zeros(2)
            off[axis] = h
            fwd = self.at(pts + off) - here
            bwd = here - self.at(pts - off)
            bad = ~np.isfinite(dd)
            dd[bad] = np.where(np.isfinite(fwd[bad]), 2 * fwd[bad], 2 * bwd[bad])
        g = -np.stack([dx, dy], axis=1)
        g[~np.isfinite(g)] = 0.0
        norm = np.linalg.norm(g, axis=1, keepdims=True)
        return np.where(norm > 0, g / np.maximum(norm, 1e-300), 0.0)


def geodesic_field(arena: Arena, sources: np.ndarray, cell: float | None = None,
                   offsets: np.ndarray | None = None) -> GeodesicField:
    """Distance from the nearest of `sources` (optionally with a head start `offsets` each:
    the field is min_k (offset_k + geodesic_k))."""
    raster = arena.raster(cell if cell is not None else arena.size / 400.0)
    mask = raster.mask
    ny, nx = mask.shape
    index = -np.ones(mask.shape, dtype=np.int64)
    free = np.flatnonzero(mask.ravel())
    index.ravel()[free] = np.arange(len(free))
    fy, fx = np.divmod(free, nx)
    rows, cols, weights = [], [], []
    for dx, dy in _moves():
        tx, ty = fx + dx, fy + dy
        ok = (tx >= 0) & (ty >= 0) & (tx < nx) & (ty < ny)
        ok[ok] = mask[ty[ok], tx[ok]]
        steps = max(abs(dx), abs(dy)) * 2
        for s in range(1, steps):  # the segment must stay in free cells
            px = np.floor(fx + 0.5 + dx * s / steps).astype(np.int64)
            py = np.floor(fy + 0.5 + dy * s / steps).astype(np.int64)
            inb = (px >= 0) & (py >= 0) & (px < nx) & (py < ny)
            ok &= inb
            ok[ok] = mask[py[ok], px[ok]]
        src = index[fy[ok], fx[ok]]
        dst = index[ty[ok], tx[ok]]
        rows.append(src)
        cols.append(dst)
        weights.append(np.full(len(src), np.hypot(dx, dy) * raster.cell))
    n = len(free)
    graph = coo_matrix((np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))), shape=(n + 1, n + 1))
    # a virtual node n joined to each source's cell by its offset plus the hop to the cell centre
    sources = np.atleast_2d(np.asarray(sources, dtype=float))
    offsets = np.zeros(len(sources)) if offsets is None else np.asarray(offsets, dtype=float)
    centres = raster.centers()
    extra_r, extra_c, extra_w = [], [], []
    for p, off in zip(sources, offsets):
        iy, ix = raster.index(p[None])
        iy, ix = int(iy[0]), int(ix[0])
        for oy in (-1, 0, 1):
            for ox in (-1, 0, 1):
                jy, jx = iy + oy, ix + ox
                if 0 <= jy < ny and 0 <= jx < nx and mask[jy, jx]:
                    extra_r.append(n)
                    extra_c.append(index[jy, jx])
                    extra_w.append(off + np.linalg.norm(centres[jy, jx] - p) + 1e-12)
    graph = graph.tocsr()
    extra = coo_matrix((extra_w, (extra_r, extra_c)), shape=(n + 1, n + 1)).tocsr()
    dist = dijkstra(graph + extra, directed=True, indices=n)
    field = np.full(mask.shape, np.inf)
    field.ravel()[free] = dist[:n]
    return GeodesicField(raster, field)
