"""Free space: the union of `free` polygons minus `obstacles`, and its rasterisation.

Polygon tests are exact (even-odd ray casting); the raster serves everything that needs a
walk through space: wall contact for the agent, bounces of the exploring animal, connected
regions and the geodesic reference. `RasterQueries` holds what any free space answers from its
raster, so an occupancy map (`wavewarp.world.map_arena`) answers it the same way.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np


def points_in_polygon(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Even-odd test of each point (P x 2) against one polygon (K x 2, open or closed)."""
    x, y = points[:, 0:1], points[:, 1:2]
    a = polygon
    b = np.roll(polygon, -1, axis=0)
    ax, ay, bx, by = a[:, 0], a[:, 1], b[:, 0], b[:, 1]
    straddles = (ay > y) != (by > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = ax + (y - ay) * (bx - ax) / (by - ay)
    crossings = straddles & (x < x_cross)
    return (np.count_nonzero(crossings, axis=1) % 2) == 1


@dataclass(frozen=True)
class Raster:
    """Free space on a grid: mask[iy, ix] is True where the cell centre is free."""

    mask: np.ndarray
    origin: np.ndarray  # lower-left corner of cell (0, 0), arena units
    cell: float  # cell size, arena units

    def centers(self) -> np.ndarray:
        ny, nx = self.mask.shape
        xs = self.origin[0] + (np.arange(nx) + 0.5) * self.cell
        ys = self.origin[1] + (np.arange(ny) + 0.5) * self.cell
        gx, gy = np.meshgrid(xs, ys)
        return np.stack([gx, gy], axis=-1)

    def index(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        g = np.floor((np.asarray(points, dtype=float) - self.origin) / self.cell).astype(np.int64)
        return g[..., 1], g[..., 0]

    def is_free(self, points: np.ndarray) -> np.ndarray:
        iy, ix = self.index(points)
        ny, nx = self.mask.shape
        inside = (ix >= 0) & (iy >= 0) & (ix < nx) & (iy < ny)
        out = np.zeros(inside.shape, dtype=bool)
        out[inside] = self.mask[iy[inside], ix[inside]]
        return out


class RasterQueries:
    """Questions answered on the fine raster; a subclass gives `bounds`, `fine_raster`,
    `contains` and `area`."""

    region_structure = np.ones((3, 3), dtype=bool)
    """Neighbours that join raster cells into one connected region (8-connected)."""
    sight_raster = None
    """The raster on which a receptive field's line of sight is tested, or None: fields reach
    across walls (polygon arenas keep the paper's plain Gaussian fields)."""

    @property
    def size(self) -> float:
        """Largest dimension of the bounding box."""
        x0, y0, x1, y1 = self.bounds
        return max(x1 - x0, y1 - y0)

    @cached_property
    def region_labels(self) -> np.ndarray:
        """[ny, nx] connected region of each free raster cell (from 1; 0: not free)."""
        from scipy import ndimage

        labels, _ = ndimage.label(self.fine_raster.mask, structure=self.region_structure)
        return labels

    def region_of(self, points) -> np.ndarray:
        """Region label of each point; a free point on a raster cell that is not free (a sliver
        at a wall) takes the label of the nearest free cell."""
        from scipy import ndimage

        r = self.fine_raster
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        iy, ix = r.index(pts)
        ny, nx = r.mask.shape
        iy, ix = np.clip(iy, 0, ny - 1), np.clip(ix, 0, nx - 1)
        labels = self.region_labels
        out = labels[iy, ix]
        if (out == 0).any():
            _, (ny_idx, nx_idx) = ndimage.distance_transform_edt(labels == 0, return_indices=True)
            miss = out == 0
            out[miss] = labels[ny_idx[iy[miss], ix[miss]], nx_idx[iy[miss], ix[miss]]]
        return out

    def free_at(self, points: np.ndarray, raster: Raster | None = None) -> np.ndarray:
        """Whether each point lies in free space: the raster, and where it says blocked the
        arena's own `contains`, so that a point in a sliver of free space at a wall (its raster
        cell mostly obstacle) counts as free."""
        free = (raster or self.fine_raster).is_free(points)
        if not free.all():
            free[~free] = self.contains(points[~free])
        return free

    def visible_from(self, a, points, raster: Raster | None = None) -> np.ndarray:
        """For each point, whether the straight segment from `a` stays in free space (sampled
        as `free_at` judges it, so a point in a sliver at a wall can be seen)."""
        r = raster or self.fine_raster
        a = np.asarray(a, float)
        pts = np.atleast_2d(np.asarray(points, float))
        n = int(np.ceil(np.linalg.norm(pts - a, axis=1).max(initial=0.0) / (0.5 * r.cell))) + 2
        ok = np.ones(len(pts), dtype=bool)
        for t in np.linspace(0.0, 1.0, n):
            ok[ok] = self.free_at(a + t * (pts[ok] - a), r)
        return ok

    def segment_is_free(self, a, b, raster: Raster | None = None) -> bool:
        """True when the straight segment a-b stays in free space (sampled as `free_at` judges
        it)."""
        r = raster or self.fine_raster
        a, b = np.asarray(a, float), np.asarray(b, float)
        n = int(np.ceil(np.linalg.norm(b - a) / (0.5 * r.cell))) + 2
        t = np.linspace(0.0, 1.0, n)[:, None]
        return bool(self.free_at(a + t * (b - a), r).all())


@dataclass(frozen=True)
class Arena(RasterQueries):
    """Free space of a scenario, in arena units."""

    free: tuple[np.ndarray, ...]
    obstacles: tuple[np.ndarray, ...] = field(default_factory=tuple)
    units = None
    """Polygons are in units of the scenario's choosing, unnamed (a map's are named)."""

    @staticmethod
    def from_lists(free: list, obstacles: list | None = None) -> "Arena":
        def clean(poly):
            p = np.asarray(poly, dtype=float)
            if len(p) > 3 and np.allclose(p[0], p[-1]):
                p = p[:-1]
            return p

        return Arena(tuple(clean(p) for p in free), tuple(clean(p) for p in (obstacles or [])))

    @cached_property
    def bounds(self) -> tuple[float, float, float, float]:
        pts = np.concatenate(self.free)
        return float(pts[:, 0].min()), float(pts[:, 1].min()), float(pts[:, 0].max()), float(pts[:, 1].max())

    def contains(self, points) -> np.ndarray:
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        inside = np.zeros(len(pts), dtype=bool)
        for poly in self.free:
            inside |= points_in_polygon(pts, poly)
        for poly in self.obstacles:
            inside &= ~points_in_polygon(pts, poly)
        return inside

    def raster(self, cell: float) -> Raster:
        x0, y0, x1, y1 = self.bounds
        nx = max(1, int(np.ceil((x1 - x0) / cell)))
        ny = max(1, int(np.ceil((y1 - y0) / cell)))
        origin = np.array([x0, y0])
        r = Raster(np.zeros((ny, nx), dtype=bool), origin, cell)
        centers = r.centers().reshape(-1, 2)
        mask = np.zeros(len(centers), dtype=bool)
        for start in range(0, len(centers), 1 << 16):
            mask[start : start + (1 << 16)] = self.contains(centers[start : start + (1 << 16)])
        return Raster(mask.reshape(ny, nx), origin, cell)

    @cached_property
    def is_convex(self) -> bool:
        """One convex free polygon and no obstacles: every segment between two free points is
        then free, so line-of-sight tests can be skipped."""
        if len(self.free) != 1 or self.obstacles:
            return False
        p = self.free[0]
        edges = np.roll(p, -1, axis=0) - p
        turns = edges[:, 0] * np.roll(edges, -1, axis=0)[:, 1] - edges[:, 1] * np.roll(edges, -1, axis=0)[:, 0]
        return bool(np.all(turns >= -1e-12) or np.all(turns <= 1e-12))

    @cached_property
    def fine_raster(self) -> Raster:
        """About 600 cells along the longest side: area, regions and bounces."""
        return self.raster(self.size / 600.0)

    @cached_property
    def area(self) -> float:
        r = self.fine_raster
        return float(r.mask.sum()) * r.cell**2

    def outline(self) -> list[np.ndarray]:
        """Closed polylines of the walls, for a recording."""
        return [np.vstack([p, p[:1]]) for p in (*self.free, *self.obstacles)]

    def as_dict(self) -> dict:
        """The arena as summary.json holds it: its polygons."""
        return {"free": [p.tolist() for p in self.free], "obstacles": [p.tolist() for p in self.obstacles],
                "units": None}
