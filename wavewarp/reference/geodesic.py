"""Geodesic distances in free space, independent of the network: Dijkstra on a fine raster.

Moves go to every cell within an 11 x 11 neighbourhood whose straight segment stays free (the
coprime offsets: 96 directions, at most 11.3 degrees apart), so the grid metric overestimates a
straight line by at most 1 / cos(5.7 deg) - 1 = 0.5 %. Used as the reference for wave timing,
SVF directions and path lengths.

Building the move graph costs far more than searching it, so `raster_graph` builds it once per
arena and raster, and `geodesic_field(..., graph=)` searches it from any sources. With a cost
factor per point (`raster_graph(..., cost=)`), a move's length is weighted by the mean factor
along its segment: the distance is then a path's cost, the reference for cost regions.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import gcd

import numpy as np
from scipy.sparse import coo_matrix, csr_matrix
from scipy.sparse.csgraph import dijkstra

from ..world.arena import Arena, Raster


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
    predecessor: np.ndarray | None = None
    """[ny, nx] flat raster index of the previous cell on the shortest path from the sources,
    -1 at a cell joined to a source directly (and where unreachable or not free)."""
    sources: np.ndarray | None = None
    """[K, 2] the source points, arena units."""

    def _best_cell(self, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """For each point, the shortest distance through one of its 3 x 3 raster cells plus the
        straight hop, and that cell's flat index (-1 where none is finite)."""
        iy, ix = self.raster.index(pts)
        ny, nx = self.distance.shape
        best = np.full(len(pts), np.inf)
        cell = np.full(len(pts), -1, dtype=np.int64)
        c = self.raster.cell
        for oy in (-1, 0, 1):
            for ox in (-1, 0, 1):
                jy, jx = iy + oy, ix + ox
                ok = (jx >= 0) & (jy >= 0) & (jx < nx) & (jy < ny)
                d = np.full(len(pts), np.inf)
                cy, cx = jy[ok], jx[ok]
                centre = self.raster.origin + (np.stack([cx, cy], axis=1) + 0.5) * c
                d[ok] = self.distance[cy, cx] + np.linalg.norm(pts[ok] - centre, axis=1)
                better = d < best
                cell[better] = (jy * nx + jx)[better]
                best = np.minimum(best, d)
        return best, cell

    def at(self, points: np.ndarray) -> np.ndarray:
        """Distance at arbitrary free points: the best nearby raster node plus the straight hop."""
        return self._best_cell(np.atleast_2d(np.asarray(points, dtype=float)))[0]

    def path(self, point) -> np.ndarray | None:
        """[P, 2] the shortest path from `point` to the nearest source: the hop to the best
        nearby raster cell, the cells' centres back along the search, the hop to the source.
        None where the point is unreachable (or the field was made without predecessors)."""
        p = np.asarray(point, dtype=float)
        d, cell = self._best_cell(p[None])
        if self.predecessor is None or not np.isfinite(d[0]):
            return None
        ny, nx = self.distance.shape
        chain = [int(cell[0])]
        while self.predecessor.ravel()[chain[-1]] >= 0:
            chain.append(int(self.predecessor.ravel()[chain[-1]]))
        iy, ix = np.divmod(np.asarray(chain), nx)
        centres = self.raster.origin + (np.stack([ix, iy], axis=1) + 0.5) * self.raster.cell
        last = centres[-1]
        source = self.sources[np.argmin(np.linalg.norm(self.sources - last, axis=1))]
        return np.vstack([p, centres, source])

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


@dataclass
class RasterGraph:
    """The moves between free raster cells, with one spare node (the last) for the sources."""

    raster: Raster
    index: np.ndarray
    """[ny, nx] node of each free raster cell, -1 where not free."""
    free: np.ndarray
    """[n] flat raster index of each node."""
    graph: csr_matrix
    """[n + 1, n + 1] move lengths, arena units."""


def raster_graph(arena: Arena, cell: float | None = None, cost=None) -> RasterGraph:
    """The move graph of `arena` on a raster of `cell` (default: 400 cells along its longest side);
    `cost(points) -> factors` weights each move by the mean factor along it (trapezoid rule over
    the raster cells its segment crosses)."""
    raster = arena.raster(cell if cell is not None else arena.size / 400.0)
    mask = raster.mask
    ny, nx = mask.shape
    factor = None if cost is None else np.asarray(cost(raster.centers().reshape(-1, 2)), float).reshape(ny, nx)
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
        along = np.zeros(len(fx))  # sum of the cost factor at the segment's inner points
        for s in range(1, steps):  # the segment must stay in free cells
            px = np.floor(fx + 0.5 + dx * s / steps).astype(np.int64)
            py = np.floor(fy + 0.5 + dy * s / steps).astype(np.int64)
            inb = (px >= 0) & (py >= 0) & (px < nx) & (py < ny)
            ok &= inb
            ok[ok] = mask[py[ok], px[ok]]
            if factor is not None:
                along[ok] += factor[py[ok], px[ok]]
        src = index[fy[ok], fx[ok]]
        dst = index[ty[ok], tx[ok]]
        rows.append(src)
        cols.append(dst)
        length = np.full(len(src), np.hypot(dx, dy) * raster.cell)
        if factor is not None:
            ends = 0.5 * (factor[fy[ok], fx[ok]] + factor[ty[ok], tx[ok]])
            length = length * (ends + along[ok]) / steps
        weights.append(length)
    n = len(free)
    graph = coo_matrix((np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))), shape=(n + 1, n + 1))
    return RasterGraph(raster, index, free, graph.tocsr())


def geodesic_field(arena: Arena, sources: np.ndarray, cell: float | None = None,
                   offsets: np.ndarray | None = None, graph: RasterGraph | None = None, cost=None) -> GeodesicField:
    """Distance from the nearest of `sources` (optionally with a head start `offsets` each:
    the field is min_k (offset_k + geodesic_k)); `graph` reuses a `raster_graph` of `arena`
    (then `cell` and `cost` are its own); `cost` as for `raster_graph` (the hops off the raster,
    at most a cell and a half, stay unweighted)."""
    g = graph if graph is not None else raster_graph(arena, cell, cost)
    raster, mask, index, free = g.raster, g.raster.mask, g.index, g.free
    ny, nx = mask.shape
    n = len(free)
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
    extra = coo_matrix((extra_w, (extra_r, extra_c)), shape=(n + 1, n + 1)).tocsr()
    dist, pred = dijkstra(g.graph + extra, directed=True, indices=n, return_predecessors=True)
    field = np.full(mask.shape, np.inf)
    field.ravel()[free] = dist[:n]
    before = np.full(mask.shape, -1, dtype=np.int64)
    inner = (pred[:n] >= 0) & (pred[:n] < n)  # -9999: unreachable, n: the virtual source node
    before.ravel()[free[inner]] = free[pred[:n][inner]]
    return GeodesicField(raster, field, before, sources)
