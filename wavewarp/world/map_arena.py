"""Free space from an occupancy grid, kept as a raster: no cell becomes a polygon, so a 512 x 512
map costs what its raster costs.

The convention (also in the README): the cell in column c of the r-th map row (r = 0 first in
the file, H rows) covers x in [c, c + 1) * res and y in [H - 1 - r, H - r) * res, shifted by the
map's origin (a ROS map's YAML origin; 0 for a Moving AI map). Free space is the union of the
free cells; two free cells that touch only at a corner are not joined (Moving AI's octile moves
do not cut corners either), so regions are 4-connected.

Every raster of a map subdivides its cells exactly (k x k raster cells per map cell), so a
raster never blurs a wall.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .arena import Raster, RasterQueries
from .maps import OccupancyGrid

RASTER_CELL_LIMIT = 1 << 24
"""Cells of any raster made from a map: a finer one subdivides its cells less."""
FINE_SIDE = 600
"""The fine raster subdivides map cells until its longest side has about this many cells."""


@dataclass(frozen=True, eq=False)
class MapArena(RasterQueries):
    """Free space of a scenario whose [arena] is a map."""

    grid: OccupancyGrid
    source: str = ""
    """The map file, as the scenario named it (for messages and summaries)."""

    free = ()
    """No polygons: code that draws or counts polygons sees none."""
    obstacles = ()
    region_structure = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]], dtype=bool)

    @property
    def resolution(self) -> float:
        return self.grid.resolution

    @property
    def origin(self) -> np.ndarray:
        return np.asarray(self.grid.origin, dtype=float)

    @property
    def units(self) -> str | None:
        """What a world unit is: "m" (ROS), "cells" (Moving AI), None (unnamed)."""
        return self.grid.units

    def pixel_position(self, col: int, row: int) -> np.ndarray:
        """World position of the centre of the pixel (map cell) in column `col` of row `row`,
        row 0 at the top of the image: origin + ((col + 0.5) res, (H - 0.5 - row) res)."""
        h = self.grid.free.shape[0]
        return self.origin + np.array([col + 0.5, h - 0.5 - row]) * self.resolution

    def world_text(self, point) -> str:
        """A world point as messages write it: "[x, y] m" (or "map cells", or no unit)."""
        x, y = (float(v) for v in np.asarray(point, float).reshape(2))
        return f"[{x:.6g}, {y:.6g}]" + {"m": " m", "cells": " map cells"}.get(self.units or "", "")

    def place_text(self, point) -> str:
        """A world point in both forms: "position [x, y] m = pixel [column, row]"."""
        col, row = self.pixel_of(point)
        return f"position {self.world_text(point)} = pixel [{col}, {row}]"

    def pixel_of(self, point) -> tuple[int, int]:
        """[column, row] of the pixel (map cell) that holds a world point."""
        row, col = self.cell_of(point)
        return int(col[0]), int(row[0])

    @cached_property
    def mask(self) -> np.ndarray:
        """[H, W] free cells with row 0 at the bottom (y grows with the row index)."""
        return np.ascontiguousarray(self.grid.free[::-1])

    @cached_property
    def bounds(self) -> tuple[float, float, float, float]:
        """The bounding box of the free cells."""
        rows = np.flatnonzero(self.mask.any(axis=1))
        cols = np.flatnonzero(self.mask.any(axis=0))
        if len(rows) == 0:
            x, y = self.origin
            return float(x), float(y), float(x), float(y)
        res = self.resolution
        x0, y0 = self.origin
        return (float(x0 + cols[0] * res), float(y0 + rows[0] * res), float(x0 + (cols[-1] + 1) * res),
                float(y0 + (rows[-1] + 1) * res))

    @cached_property
    def area(self) -> float:
        return float(self.mask.sum()) * self.resolution**2

    def cell_of(self, points) -> tuple[np.ndarray, np.ndarray]:
        """(row in the file, column) of the map cell of each point."""
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        g = np.floor((pts - self.origin) / self.resolution).astype(np.int64)
        return self.mask.shape[0] - 1 - g[:, 1], g[:, 0]

    def contains(self, points) -> np.ndarray:
        row, col = self.cell_of(points)
        h, w = self.mask.shape
        inside = (row >= 0) & (col >= 0) & (row < h) & (col < w)
        out = np.zeros(len(row), dtype=bool)
        out[inside] = self.grid.free[row[inside], col[inside]]
        return out

    def subdivided(self, k: int) -> Raster:
        """The map with each cell split into k x k raster cells."""
        mask = self.mask if k == 1 else np.repeat(np.repeat(self.mask, k, axis=0), k, axis=1)
        return Raster(mask, self.origin.copy(), self.resolution / k)

    def max_subdivision(self) -> int:
        return max(1, math.isqrt(RASTER_CELL_LIMIT // self.mask.size))

    def raster(self, cell: float) -> Raster:
        """The raster nearest to `cell` that splits map cells exactly (never coarser than the map)."""
        k = int(np.clip(round(self.resolution / cell), 1, self.max_subdivision()))
        return self.subdivided(k)

    @cached_property
    def fine_raster(self) -> Raster:
        k = int(np.clip(math.ceil(FINE_SIDE / max(self.mask.shape)), 1, self.max_subdivision()))
        return self.subdivided(k)

    @cached_property
    def sight_raster(self) -> Raster:
        """The map itself: a receptive field does not reach through a blocked cell."""
        return self.subdivided(1)

    def narrowest_opening(self) -> int:
        """Width in cells of the narrowest free run along a row or a column (a corridor, a door,
        a notch): the smallest of each free cell's horizontal and vertical run lengths."""
        free = self.mask
        if not free.any():
            return 0
        return int(min(run_lengths(free).min(initial=free.shape[1]), run_lengths(free.T).min(initial=free.shape[0])))

    def outline(self) -> list[np.ndarray]:
        """The walls as segments, one per run of cell edges between free and blocked cells."""
        res, (x0, y0) = self.resolution, self.origin
        padded = np.pad(self.mask, 1)
        out = []
        for axis in (0, 1):
            edge = padded[1:, :] != padded[:-1, :] if axis == 0 else padded[:, 1:] != padded[:, :-1]
            lines = edge if axis == 0 else edge.T
            for i, line in enumerate(lines):  # i: the grid line (y for axis 0, x for axis 1)
                d = np.diff(np.concatenate([[0], line.astype(np.int8), [0]]))
                for a, b in zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1)):
                    # the run covers padded indices a..b-1, i.e. map cells a-1..b-2
                    s, e = (a - 1) * res, (b - 1) * res
                    seg = [[x0 + s, y0 + i * res], [x0 + e, y0 + i * res]] if axis == 0 else \
                        [[x0 + i * res, y0 + s], [x0 + i * res, y0 + e]]
                    out.append(np.array(seg))
        return out

    def as_dict(self) -> dict:
        """The arena as summary.json holds it: the map's rows ('.' free, '@' blocked) and placing."""
        rows = ["".join(".@"[0 if f else 1] for f in row) for row in self.grid.free]
        return {"free": [], "obstacles": [], "units": self.units,
                "map": {"source": self.source, "resolution": self.resolution,
                        "origin": [float(v) for v in self.grid.origin], "rows": rows}}

    @staticmethod
    def from_dict(d: dict, units: str | None = None) -> "MapArena":
        """The arena of summary.json's `arena.map` (`units`: its `arena.units`)."""
        rows = d["rows"]
        free = np.array([[c == "." for c in row] for row in rows], dtype=bool).reshape(len(rows), -1)
        return MapArena(OccupancyGrid(free, float(d["resolution"]), tuple(d["origin"]), units), d.get("source", ""))

    def same_as(self, other) -> bool:
        g, h = self.grid, getattr(other, "grid", None)
        return h is not None and g.free.shape == h.free.shape and bool((g.free == h.free).all()) and \
            g.resolution == h.resolution and tuple(g.origin) == tuple(h.origin)


def run_lengths(free: np.ndarray) -> np.ndarray:
    """Lengths of the runs of True along each row of `free`."""
    padded = np.pad(free.astype(np.int8), ((0, 0), (1, 1)))
    d = np.diff(padded, axis=1)
    starts = np.flatnonzero(d.ravel() == 1)
    ends = np.flatnonzero(d.ravel() == -1)
    return ends - starts
