"""Checks of scenario data that need geometry: numbers, points, polygons, the arena as a whole,
and the connected regions of free space. `wavewarp.scenario` is the loader that calls them.

Every problem is a `ScenarioError(source, key, problem)`, one line "FILE: KEY: PROBLEM".

What an accepted arena guarantees (so that no run can crash on it or allocate absurd memory):
  - every coordinate is finite and at most COORDINATE_LIMIT in magnitude;
  - every polygon has 3 to POLYGON_VERTEX_LIMIT distinct vertices, no repeated vertex, no edge
    that crosses or touches a non-adjacent edge, no edge that doubles back, and non-zero area;
    all polygons together have at most ARENA_VERTEX_LIMIT vertices;
  - free space is non-empty on the arena's raster and at least two place cells fit in it at the
    scenario's cell count; the grid the cells are placed on is at most GRID_POINT_LIMIT points and
    the polygon tests on it at most GRID_WORK_LIMIT point-vertex pairs; cell positions are well
    resolved in 32-bit floats.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage

COORDINATE_LIMIT = 1e6
"""Largest |x| or |y| of any vertex, target or start, arena units."""
POLYGON_VERTEX_LIMIT = 500
"""Vertices of one polygon. The arena's raster tests 65536 points at a time against all of a
polygon's vertices at once (~20 bytes a pair: 500 vertices ~ 0.7 GB)."""
ARENA_VERTEX_LIMIT = 1000
"""Vertices of all polygons together; rasterising free space costs ~10 us per vertex on a laptop
core, so 1000 vertices take ~10 s."""
GRID_POINT_LIMIT = 5_000_000
"""Points of the square grid place cells start from (cell count x bounding box / free area); the
navigation raster has 16 points per grid point and builds their float64 centres at once (~2.5 GB
at this limit)."""
GRID_WORK_LIMIT = 200_000_000
"""Grid points x vertices: placing cells tests every grid point against a polygon at once, and the
navigation raster has 16 points per grid point."""
FLOAT32_RESOLUTION = 1e-5
"""Cell spacing / largest |coordinate| must be at least this: positions are float32 (relative
precision 6e-8), so a cell is then placed to better than 1 % of the spacing."""


class ScenarioError(ValueError):
    """A problem with a scenario file, already phrased for the user."""

    def __init__(self, source: str, key: str, problem: str):
        source, key, problem = one_line(source, 300), one_line(key, 120), one_line(problem, 400)
        self.source, self.key, self.problem = source, key, problem
        super().__init__(f"{source}: {key}: {problem}" if key else f"{source}: {problem}")


def one_line(text, limit: int) -> str:
    """`text` with control characters escaped, shortened in the middle past `limit` characters."""
    text = "".join(c if c.isprintable() else ascii(c)[1:-1] for c in str(text))
    if len(text) > limit:
        text = text[: limit // 2 - 2] + " ... " + text[-(limit // 2 - 3):]
    return text


def type_name(v) -> str:
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string", list: "a list",
            dict: "a table"}.get(type(v), type(v).__name__)


def finite_number(v, key: str, source: str, limit: float = 1e12) -> float:
    """A TOML integer or float as a float, finite and at most `limit` in magnitude."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ScenarioError(source, key, f"must be a number, not {type_name(v)}")
    try:
        f = float(v)
    except OverflowError:  # an integer beyond the range of a float
        f = math.inf
    if not math.isfinite(f) or abs(f) > limit:
        raise ScenarioError(source, key, f"must be a finite number of sensible size (|value| <= {limit:g})")
    return f


def point(v, key: str, source: str) -> np.ndarray:
    if not isinstance(v, list) or len(v) != 2:
        raise ScenarioError(source, key, "must be a pair [x, y]")
    return np.array([finite_number(c, f"{key}[{i}]", source, COORDINATE_LIMIT) for i, c in enumerate(v)])


# ---- polygons ----------------------------------------------------------------------------------
def polygon(v, key: str, source: str) -> np.ndarray:
    """[K, 2] vertices of a simple polygon (open: a closing vertex equal to the first is dropped)."""
    if not isinstance(v, list):
        raise ScenarioError(source, key, f"must be a list of [x, y] vertices, not {type_name(v)}")
    if len(v) > POLYGON_VERTEX_LIMIT + 1:
        raise ScenarioError(source, key, f"has {len(v)} vertices; at most {POLYGON_VERTEX_LIMIT} are allowed")
    pts = np.array([point(p, f"{key}[{i}]", source) for i, p in enumerate(v)]).reshape(-1, 2)
    if len(pts) > 3 and np.allclose(pts[0], pts[-1]):
        pts = pts[:-1]
    if len(pts) < 3:
        raise ScenarioError(source, key, "needs at least 3 distinct vertices")
    if len(pts) > POLYGON_VERTEX_LIMIT:
        raise ScenarioError(source, key, f"has {len(pts)} vertices; at most {POLYGON_VERTEX_LIMIT} are allowed")
    extent = float(np.ptp(pts, axis=0).max())
    if extent == 0.0:
        raise ScenarioError(source, key, "is degenerate (zero area)")
    # the same closeness as Arena.from_lists uses to drop a closing vertex, for every pair
    close = np.all(np.isclose(pts[:, None, :], pts[None, :, :]), axis=-1)
    np.fill_diagonal(close, False)
    if close.any():
        i, j = (int(k) for k in np.argwhere(close)[0])
        if j - i == 1 or (i == 0 and j == len(pts) - 1):
            raise ScenarioError(source, key, "has repeated consecutive vertices")
        raise ScenarioError(source, key, f"repeats a vertex (vertices {i} and {j}), so it touches itself")
    crossing = self_intersection(pts)
    if crossing is not None:
        raise ScenarioError(source, key, f"intersects itself (edges {crossing[0]} and {crossing[1]})")
    x, y = pts[:, 0], pts[:, 1]
    area = 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
    if area <= 1e-9 * extent**2:
        raise ScenarioError(source, key, "is degenerate (zero area)")
    back = doubling_back(pts)
    if back is not None:
        raise ScenarioError(source, key, f"doubles back on itself at vertex {back}")
    return pts


def _cross(ux, uy, vx, vy):
    return ux * vy - uy * vx


def doubling_back(pts: np.ndarray) -> int | None:
    """A vertex where the boundary turns straight back along the edge it came in on, or None."""
    a = pts - np.roll(pts, 1, axis=0)  # edge into each vertex
    b = np.roll(pts, -1, axis=0) - pts  # edge out of it
    cross = _cross(a[:, 0], a[:, 1], b[:, 0], b[:, 1])
    dot = np.einsum("ij,ij->i", a, b)
    scale = np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1)
    bad = (np.abs(cross) <= 1e-12 * scale) & (dot < 0)
    return int(np.argmax(bad)) if bad.any() else None


def self_intersection(pts: np.ndarray) -> tuple[int, int] | None:
    """First pair of non-adjacent edges (i, j) that cross or touch, or None. Edge i runs from
    vertex i to vertex i + 1."""
    n = len(pts)
    if n < 4:
        return None
    a = pts
    b = np.roll(pts, -1, axis=0)
    i, j = np.triu_indices(n, k=2)
    keep = ~((i == 0) & (j == n - 1))
    i, j = i[keep], j[keep]
    p, q, r, s = a[i], b[i], a[j], b[j]

    def orient(u, v, w):
        return np.sign(_cross(v[:, 0] - u[:, 0], v[:, 1] - u[:, 1], w[:, 0] - u[:, 0], w[:, 1] - u[:, 1]))

    def on_segment(u, v, w):  # w collinear with u-v: inside its bounding box?
        return ((np.minimum(u[:, 0], v[:, 0]) <= w[:, 0]) & (w[:, 0] <= np.maximum(u[:, 0], v[:, 0]))
                & (np.minimum(u[:, 1], v[:, 1]) <= w[:, 1]) & (w[:, 1] <= np.maximum(u[:, 1], v[:, 1])))

    o1, o2, o3, o4 = orient(p, q, r), orient(p, q, s), orient(r, s, p), orient(r, s, q)
    hit = (o1 * o2 <= 0) & (o3 * o4 <= 0)
    # o = 0 means collinear: it is a contact only where the point lies on the other segment
    collinear = (o1 == 0) & (o2 == 0)
    hit &= ~collinear | (on_segment(p, q, r) | on_segment(p, q, s) | on_segment(r, s, p) | on_segment(r, s, q))
    for o, u, v, w in ((o1, p, q, r), (o2, p, q, s), (o3, r, s, p), (o4, r, s, q)):
        hit &= ~((o == 0) & ~collinear) | on_segment(u, v, w)
    if hit.any():
        k = int(np.argmax(hit))
        return int(i[k]), int(j[k])
    return None


# ---- the arena as a whole ------------------------------------------------------------------------
def check_vertex_total(polygons: list, source: str, closing: int = 0) -> None:
    """All polygons together have at most ARENA_VERTEX_LIMIT vertices (plus `closing`: raw lists
    may repeat their first vertex at the end)."""
    total = sum(len(p) for p in polygons)
    if total > ARENA_VERTEX_LIMIT + closing:
        raise ScenarioError(source, "arena", f"has {total} vertices in all; at most {ARENA_VERTEX_LIMIT} are allowed")


def check_cells_fit(arena, cell_count: int, source: str) -> float:
    """Check that place cells can be laid out: a grid of bounded size, at least two grid points in
    free space, positions resolved in float32. Returns the spacing h."""
    if not arena.area > 0:
        raise ScenarioError(source, "arena", "free space is empty (obstacles cover every free polygon, "
                                             "or it is too thin to resolve)")
    x0, y0, x1, y1 = arena.bounds
    h = float(np.sqrt(arena.area / cell_count))
    nx = max(0, math.ceil((x1 - (x0 + 0.5 * h)) / h))
    ny = max(0, math.ceil((y1 - (y0 + 0.5 * h)) / h))
    grid = nx * ny
    if grid > GRID_POINT_LIMIT:
        fill = arena.area / max((x1 - x0) * (y1 - y0), 1e-300)
        raise ScenarioError(source, "cells.cell_count", f"free space fills {fill:.2%} of the arena's bounding box, so "
                            f"{cell_count} cells need a grid of {grid:.3g} points (at most {GRID_POINT_LIMIT:.0e}); "
                            "use fewer cells or a tighter arena")
    vertices = sum(len(p) for p in arena.free) + sum(len(p) for p in arena.obstacles)
    if grid * vertices > GRID_WORK_LIMIT:
        raise ScenarioError(source, "cells.cell_count", f"{cell_count} cells on a {grid:.3g}-point grid against "
                            f"{vertices} vertices is too much polygon work (at most {GRID_WORK_LIMIT:.0e} tests); "
                            "use fewer cells or fewer vertices")
    largest = max(float(np.abs(np.concatenate(arena.free)).max()), 1e-300)
    if h < FLOAT32_RESOLUTION * largest:
        raise ScenarioError(source, "arena", f"cells {h:.3g} apart at coordinates up to {largest:.3g} are too close "
                            "for 32-bit positions; move the arena nearer the origin or use fewer cells")
    if free_grid_points(arena, h, nx, ny, need=2) < 2:
        raise ScenarioError(source, "cells.cell_count", f"free space holds fewer than 2 place cells at {cell_count} "
                            "cells; use more cells or a larger arena")
    return h


def free_grid_points(arena, h: float, nx: int, ny: int, need: int) -> int:
    """How many (up to `need`) points of the cell grid lie in free space by the exact test.

    Candidates are the grid points nearest to the centres of free raster cells (and their
    neighbours), so the cost is bounded by the raster, not by the grid."""
    if nx == 0 or ny == 0:
        return 0
    r = arena.fine_raster
    x0, y0 = arena.bounds[:2]
    xs = np.arange(x0 + 0.5 * h, arena.bounds[2], h)
    ys = np.arange(y0 + 0.5 * h, arena.bounds[3], h)
    if len(xs) == 0 or len(ys) == 0:
        return 0
    near = ndimage.binary_dilation(r.mask, iterations=1) & ~r.mask
    found = 0
    for mask in (r.mask, near):
        iy, ix = np.nonzero(mask)
        if len(iy) == 0:
            continue
        cx = r.origin[0] + (ix + 0.5) * r.cell
        cy = r.origin[1] + (iy + 0.5) * r.cell
        gx = np.clip(np.rint((cx - xs[0]) / h), 0, len(xs) - 1).astype(np.int64)
        gy = np.clip(np.rint((cy - ys[0]) / h), 0, len(ys) - 1).astype(np.int64)
        flat = np.unique(gy * len(xs) + gx)
        for start in range(0, len(flat), 4096):
            chunk = flat[start : start + 4096]
            pts = np.stack([xs[chunk % len(xs)], ys[chunk // len(xs)]], axis=1)
            found += int(arena.contains(pts).sum())
            if found >= need:
                return found
    return found


# ---- connected regions -------------------------------------------------------------------------
def region_labels(raster) -> np.ndarray:
    """[ny, nx] connected regions of free raster cells (edge-connected), 1..R; 0 where not free."""
    labels, _ = ndimage.label(raster.mask)
    return labels


def regions_of(raster, labels: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Region of each point: its raster cell's, or the nearest free cell's where the point's own
    cell centre is not free (a point in free space next to a wall)."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(pts) == 0 or not labels.any():
        return np.zeros(len(pts), dtype=np.int64)
    ny, nx = labels.shape
    iy, ix = raster.index(pts)
    iy, ix = np.clip(iy, 0, ny - 1), np.clip(ix, 0, nx - 1)
    out = labels[iy, ix].astype(np.int64)
    if (out == 0).any():
        _, (ny_idx, nx_idx) = ndimage.distance_transform_edt(labels == 0, return_indices=True)
        bad = out == 0
        out[bad] = labels[ny_idx[iy[bad], ix[bad]], nx_idx[iy[bad], ix[bad]]]
    return out
