"""Exact references on an occupancy map, independent of the network: which segments stay in free
space, the any-angle geodesic between two points, and how far a point lies outside free space.

Free space is the union of the free cells, where two cells that touch only at a corner are not
joined (a "pinch" is a wall of zero width). A shortest path in such a polygonal domain is a
chain of straight segments that bends only at reflex corners of free space: lattice points with
three free cells around them. So the geodesic is Dijkstra on the visibility graph of those
corners, with the start and the target added; a segment is tested exactly, cell by cell, from
its crossings with the grid lines.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from ..world.map_arena import MapArena

EPS = 1e-9


def segments_free(mask: np.ndarray, a: np.ndarray, b: np.ndarray, chunk: int = 4096) -> np.ndarray:
    """For segments a[k]-b[k] in cell units (mask[iy, ix] free, row 0 at the bottom), whether each
    stays in free space: every stretch between grid-line crossings lies in a free cell (on a
    grid line: beside one), and no crossing is a pinch between two diagonal free cells."""
    a = np.atleast_2d(np.asarray(a, float))
    b = np.atleast_2d(np.asarray(b, float))
    out = np.zeros(len(a), dtype=bool)
    for s in range(0, len(a), chunk):
        out[s:s + chunk] = _segments_free(mask, a[s:s + chunk], b[s:s + chunk])
    return out


def _free_at(mask: np.ndarray, ix: np.ndarray, iy: np.ndarray) -> np.ndarray:
    ny, nx = mask.shape
    ok = (ix >= 0) & (iy >= 0) & (ix < nx) & (iy < ny)
    out = np.zeros(ix.shape, dtype=bool)
    out[ok] = mask[iy[ok], ix[ok]]
    return out


def _crossings(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """[S, L] segment parameters t in (0, 1) where p + t (q - p) meets an integer (inf: none)."""
    lo = np.floor(np.minimum(p, q) + EPS) + 1.0
    hi = np.ceil(np.maximum(p, q) - EPS) - 1.0
    count = np.maximum(hi - lo + 1.0, 0.0).astype(np.int64)
    width = int(count.max(initial=0))
    k = lo[:, None] + np.arange(width)[None, :]
    d = (q - p)[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (k - p[:, None]) / d
    t[np.arange(width)[None, :] >= count[:, None]] = np.inf
    return t


def _segments_free(mask: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    d = b - a
    t = np.concatenate([np.zeros((len(a), 1)), _crossings(a[:, 0], b[:, 0]), _crossings(a[:, 1], b[:, 1]),
                        np.ones((len(a), 1))], axis=1)
    t.sort(axis=1)
    real_t = np.isfinite(t)
    t = np.where(real_t, t, 1.0)  # past the end: an empty stretch
    ok = np.ones(len(a), dtype=bool)
    # every stretch between consecutive crossings: its midpoint's cell must be free
    t0, t1 = t[:, :-1], t[:, 1:]
    real = t1 - t0 > EPS
    mid = (0.5 * (t0 + t1))[..., None] * d[:, None, :] + a[:, None, :]
    mx, my = mid[..., 0], mid[..., 1]
    on_x = np.abs(mx - np.rint(mx)) < EPS  # running along a vertical grid line
    on_y = np.abs(my - np.rint(my)) < EPS
    fx, fy = np.floor(mx).astype(np.int64), np.floor(my).astype(np.int64)
    inside = _free_at(mask, fx, fy)
    rx, ry = np.rint(mx).astype(np.int64), np.rint(my).astype(np.int64)
    beside_x = _free_at(mask, rx - 1, fy) | _free_at(mask, rx, fy)
    beside_y = _free_at(mask, fx, ry - 1) | _free_at(mask, fx, ry)
    good = np.where(on_x, beside_x, np.where(on_y, beside_y, inside))
    ok &= np.all(good | ~real, axis=1)
    # every crossing at a lattice point: not a pinch
    inner = real_t & (t > EPS) & (t < 1.0 - EPS)
    pts = t[..., None] * d[:, None, :] + a[:, None, :]
    px, py = pts[..., 0], pts[..., 1]
    lattice = inner & (np.abs(px - np.rint(px)) < EPS) & (np.abs(py - np.rint(py)) < EPS)
    if lattice.any():
        X, Y = np.rint(px).astype(np.int64), np.rint(py).astype(np.int64)
        f00, f10 = _free_at(mask, X - 1, Y - 1), _free_at(mask, X, Y - 1)
        f01, f11 = _free_at(mask, X - 1, Y), _free_at(mask, X, Y)
        pinch = (f00 & f11 & ~f01 & ~f10) | (f01 & f10 & ~f00 & ~f11)
        ok &= ~np.any(lattice & pinch, axis=1)
    return ok


def surely_blocked(mask: np.ndarray, a: np.ndarray, b: np.ndarray, chunk: int = 1 << 20) -> np.ndarray:
    """For segments a[k]-b[k] in cell units, True where a point about every cell along it lies
    strictly inside a blocked cell (clear of its edges): a cheap test that never blocks a free
    segment, so the exact one need only look at the rest."""
    a, b = np.atleast_2d(np.asarray(a, float)), np.atleast_2d(np.asarray(b, float))
    n = np.ceil(np.abs(b - a).max(axis=1, initial=0.0)).astype(np.int64) + 2
    order = np.argsort(n)
    out = np.zeros(len(a), dtype=bool)
    start = 0
    while start < len(order):  # segments of similar length together, about `chunk` points a batch
        rows = order[start:start + max(1, chunk // int(n[order[start]]))]
        t = np.linspace(0.0, 1.0, int(n[rows].max()))
        p = a[rows, None, :] + t[None, :, None] * (b[rows] - a[rows])[:, None, :]
        cell = np.floor(p)
        frac = p - cell
        clear = np.all((frac > 1e-6) & (frac < 1 - 1e-6), axis=-1)
        blocked = ~_free_at(mask, cell[..., 0].astype(np.int64), cell[..., 1].astype(np.int64))
        out[rows] = np.any(clear & blocked, axis=1)
        start += len(rows)
    return out


def reflex_corners(mask: np.ndarray) -> np.ndarray:
    """[V, 2] lattice points (x, y in cell units) with exactly three free cells around them."""
    p = np.pad(mask, 1)
    count = p[:-1, :-1].astype(int) + p[:-1, 1:] + p[1:, :-1] + p[1:, 1:]
    y, x = np.nonzero(count == 3)
    return np.stack([x, y], axis=1).astype(float)


class GridGeodesic:
    """Exact any-angle shortest paths over the free cells of a map."""

    def __init__(self, arena: MapArena):
        self.arena = arena
        self.mask = arena.mask
        self.corners = reflex_corners(self.mask)
        v = len(self.corners)
        i, j = np.triu_indices(v, k=1)
        maybe = ~surely_blocked(self.mask, self.corners[i], self.corners[j]) if v > 1 else np.zeros(0, bool)
        i, j = i[maybe], j[maybe]
        ok = segments_free(self.mask, self.corners[i], self.corners[j]) if len(i) else np.zeros(0, bool)
        i, j = i[ok], j[ok]
        w = np.linalg.norm(self.corners[i] - self.corners[j], axis=1)
        self.edges = (np.concatenate([i, j]), np.concatenate([j, i]), np.concatenate([w, w]))

    def to_cells(self, points) -> np.ndarray:
        return (np.atleast_2d(np.asarray(points, float)) - self.arena.origin) / self.arena.resolution

    def distance(self, a, b) -> float:
        """Length of the shortest path from a to b in world units (inf: not connected)."""
        return self.shortest(a, b)[0]

    def path(self, a, b) -> np.ndarray:
        """[K, 2] the corners of a shortest path from a to b, world units (empty: not connected)."""
        return self.shortest(a, b)[1]

    def shortest(self, a, b) -> tuple[float, np.ndarray]:
        p, q = self.to_cells(a)[0], self.to_cells(b)[0]
        res, origin = self.arena.resolution, self.arena.origin
        if segments_free(self.mask, p[None], q[None])[0]:
            return float(np.linalg.norm(q - p)) * res, np.stack([p, q]) * res + origin
        v = len(self.corners)
        rows, cols, weights = (list(x) for x in self.edges)
        for node, point in ((v, p), (v + 1, q)):
            seen = segments_free(self.mask, np.repeat(point[None], v, axis=0), self.corners) if v else []
            k = np.flatnonzero(seen)
            dist = np.linalg.norm(self.corners[k] - point, axis=1)
            rows += [node] * len(k) + list(k)
            cols += list(k) + [node] * len(k)
            weights += list(dist) + list(dist)
        graph = coo_matrix((weights, (rows, cols)), shape=(v + 2, v + 2)).tocsr()
        dist, before = dijkstra(graph, indices=v, return_predecessors=True)
        if not np.isfinite(dist[v + 1]):
            return float("inf"), np.zeros((0, 2))
        chain, k = [], v + 1
        nodes = np.vstack([self.corners, p, q])
        while k >= 0:
            chain.append(nodes[k])
            k = before[k]
        return float(dist[v + 1]) * res, np.array(chain[::-1]) * res + origin


def distance_outside(arena: MapArena, points, reach: int = 2) -> np.ndarray:
    """Distance of each point from the nearest free cell, in world units (0 inside), exact up to
    `reach` cells; points further out get at least that."""
    pts = (np.atleast_2d(np.asarray(points, float)) - arena.origin) / arena.resolution
    cx, cy = np.floor(pts[:, 0]).astype(np.int64), np.floor(pts[:, 1]).astype(np.int64)
    best = np.full(len(pts), float(reach))
    for oy in range(-reach, reach + 1):
        for ox in range(-reach, reach + 1):
            ix, iy = cx + ox, cy + oy
            free = _free_at(arena.mask, ix, iy)
            gx = np.maximum(np.maximum(ix - pts[:, 0], pts[:, 0] - (ix + 1)), 0.0)
            gy = np.maximum(np.maximum(iy - pts[:, 1], pts[:, 1] - (iy + 1)), 0.0)
            best = np.where(free, np.minimum(best, np.hypot(gx, gy)), best)
    return best * arena.resolution
