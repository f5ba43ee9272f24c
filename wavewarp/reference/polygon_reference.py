"""The exact shortest path between two points of a polygon arena, independent of the network
and of any raster: Dijkstra on the visibility graph of free space's reflex corners.

A shortest path among polygons is a chain of straight segments that bends only at reflex
corners of free space (where more than half of a small circle around the corner is free). Those
lie at polygon vertices and, where free polygons overlap, at crossings of their edges. Each
corner is nudged a hair into free space. A segment is free when every piece between its crossings
with the polygons' edges has a free midpoint. Maps have their own exact reference, `wavewarp.reference.grid_reference`.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from ..world.arena import Arena

PROBES = 32
"""Points on a small circle around a candidate corner that tell a reflex corner from others."""


def _edges(arena: Arena) -> tuple[np.ndarray, np.ndarray]:
    polys = (*arena.free, *arena.obstacles)
    return np.concatenate(polys), np.concatenate([np.roll(p, -1, axis=0) for p in polys])


def _crossings(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """[K, 2] points where two edges a[i]-b[i] and a[j]-b[j] cross (endpoints included)."""
    d = b - a
    i, j = np.triu_indices(len(a), k=1)
    den = d[i, 0] * d[j, 1] - d[i, 1] * d[j, 0]
    ok = np.abs(den) > 1e-15
    i, j, den = i[ok], j[ok], den[ok]
    w = a[j] - a[i]
    s = (w[:, 0] * d[j, 1] - w[:, 1] * d[j, 0]) / den
    t = (w[:, 0] * d[i, 1] - w[:, 1] * d[i, 0]) / den
    inside = (s >= -1e-12) & (s <= 1 + 1e-12) & (t >= -1e-12) & (t <= 1 + 1e-12)
    return a[i[inside]] + s[inside, None] * d[i[inside]]


def boundary_segments(arena: Arena) -> tuple[np.ndarray, np.ndarray]:
    """([S, 2], [S, 2]) the walls: the pieces of the polygons' edges with free space on one side
    only. Each edge is cut where other edges cross it; an edge of a free polygon that runs inside
    another free polygon, or along a wall shared with an obstacle, is no wall."""
    a, b = _edges(arena)
    d = b - a
    cuts = []
    for i in range(len(a)):
        den = d[i, 0] * d[:, 1] - d[i, 1] * d[:, 0]
        w = a - a[i]
        with np.errstate(divide="ignore", invalid="ignore"):
            s = (w[:, 0] * d[:, 1] - w[:, 1] * d[:, 0]) / den
            t = (w[:, 0] * d[i, 1] - w[:, 1] * d[i, 0]) / den
        crossing = (np.abs(den) > 1e-15) & (t >= 0) & (t <= 1) & (s > 0) & (s < 1)
        # collinear overlaps: where the other edge's ends fall on this one
        length2 = max(float(d[i] @ d[i]), 1e-300)
        along = []
        for end in (a, b):
            u = ((end - a[i]) @ d[i]) / length2
            off = np.abs((end - a[i]) @ np.array([-d[i, 1], d[i, 0]])) / np.sqrt(length2)
            along.append(u[(off < 1e-12) & (u > 0) & (u < 1)])
        cuts.append(np.unique(np.concatenate([[0.0, 1.0], s[crossing], *along])))
    lo = np.concatenate([c[:-1] for c in cuts])
    hi = np.concatenate([c[1:] for c in cuts])
    edge = np.concatenate([np.full(len(c) - 1, i) for i, c in enumerate(cuts)])
    keep = hi - lo > 1e-12
    lo, hi, edge = lo[keep], hi[keep], edge[keep]
    start, end = a[edge] + lo[:, None] * d[edge], a[edge] + hi[:, None] * d[edge]
    mid = 0.5 * (start + end)
    normal = np.stack([-d[edge, 1], d[edge, 0]], axis=1)
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-300)
    eps = 1e-7 * arena.size
    wall = arena.contains(mid + eps * normal) != arena.contains(mid - eps * normal)
    return start[wall], end[wall]


class PolygonGeodesic:
    """Exact shortest paths in the free space of a polygon arena."""

    def __init__(self, arena: Arena):
        self.arena = arena
        self.corners = self._reflex_corners()
        v = len(self.corners)
        i, j = np.triu_indices(v, k=1)
        ok = self.segments_free(self.corners[i], self.corners[j]) if v > 1 else np.zeros(0, bool)
        i, j = i[ok], j[ok]
        w = np.linalg.norm(self.corners[i] - self.corners[j], axis=1)
        self.edges = (np.concatenate([i, j]), np.concatenate([j, i]), np.concatenate([w, w]))

    def _reflex_corners(self) -> np.ndarray:
        a, b = _edges(self.arena)
        candidates = np.unique(np.round(np.vstack([a, _crossings(a, b)]), 12), axis=0)
        radius = 1e-6 * self.arena.size
        angles = np.linspace(0.0, 2 * np.pi, PROBES, endpoint=False)
        ring = np.stack([np.cos(angles), np.sin(angles)], axis=1)
        free = self.arena.contains((candidates[:, None, :] + radius * ring[None]).reshape(-1, 2))
        free = free.reshape(len(candidates), PROBES)
        reflex = free.sum(axis=1) > PROBES // 2
        inward = (free[reflex, :, None] * ring[None]).sum(axis=1)
        inward /= np.maximum(np.linalg.norm(inward, axis=1, keepdims=True), 1e-300)
        return candidates[reflex] + 10 * radius * inward

    def segments_free(self, a: np.ndarray, b: np.ndarray, chunk: int = 1 << 18) -> np.ndarray:
        """For segments a[k]-b[k], whether each stays in free space: it is cut where it crosses
        any polygon edge, and the midpoint of every piece must be free (between two crossings
        a piece is wholly in or out)."""
        a, b = np.atleast_2d(np.asarray(a, float)), np.atleast_2d(np.asarray(b, float))
        ea, eb = _edges(self.arena)
        e = eb - ea
        out = np.ones(len(a), dtype=bool)
        rows = max(1, chunk // max(1, len(ea)))
        for s0 in range(0, len(a), rows):
            p, d = a[s0:s0 + rows, None, :], (b - a)[s0:s0 + rows, None, :]
            den = d[..., 0] * e[None, :, 1] - d[..., 1] * e[None, :, 0]
            w = ea[None] - p
            with np.errstate(divide="ignore", invalid="ignore"):
                t = (w[..., 0] * e[None, :, 1] - w[..., 1] * e[None, :, 0]) / den
                u = (w[..., 0] * d[..., 1] - w[..., 1] * d[..., 0]) / den
            cut = (np.abs(den) > 1e-300) & (t > 0) & (t < 1) & (u >= 0) & (u <= 1)
            t = np.sort(np.where(cut, t, 1.0), axis=1)
            t = np.concatenate([np.zeros((len(t), 1)), t, np.ones((len(t), 1))], axis=1)
            mid = 0.5 * (t[:, :-1] + t[:, 1:])
            real = (t[:, 1:] - t[:, :-1]) > 1e-12
            pts = p + mid[..., None] * d
            free = self.arena.contains(pts.reshape(-1, 2)).reshape(mid.shape)
            out[s0:s0 + rows] = np.all(free | ~real, axis=1)
        return out

    def distance(self, a, b) -> float:
        """Length of the shortest free path from a to b (inf: not connected)."""
        p, q = np.asarray(a, float), np.asarray(b, float)
        if self.segments_free(p[None], q[None])[0]:
            return float(np.linalg.norm(q - p))
        v = len(self.corners)
        rows, cols, weights = (list(x) for x in self.edges)
        for node, point in ((v, p), (v + 1, q)):
            k = np.flatnonzero(self.segments_free(np.repeat(point[None], v, axis=0), self.corners)) if v else []
            d = np.linalg.norm(self.corners[k] - point, axis=1)
            rows += [node] * len(k) + list(k)
            cols += list(k) + [node] * len(k)
            weights += list(d) + list(d)
        graph = coo_matrix((weights, (rows, cols)), shape=(v + 2, v + 2)).tocsr()
        return float(dijkstra(graph, indices=v)[v + 1])
