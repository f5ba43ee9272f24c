"""Place cells: centres on a regular grid in free space with Gaussian jitter (Experimental
Procedures), and the sheet's length scale h, the spacing of that grid."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .arena import Arena
from .params import PlaceCellParameters


@dataclass(frozen=True)
class PlaceCells:
    positions: np.ndarray
    """[N, 2] float32 place-field centres, arena units."""
    spacing: float
    """h, the grid spacing, arena units: sqrt(free area / requested cell count)."""

    @property
    def count(self) -> int:
        return len(self.positions)


def place_cells(arena: Arena, params: PlaceCellParameters, rng: np.random.Generator) -> PlaceCells:
    h = float(np.sqrt(arena.area / params.cell_count))
    x0, y0, x1, y1 = arena.bounds
    xs = np.arange(x0 + 0.5 * h, x1, h)
    ys = np.arange(y0 + 0.5 * h, y1, h)
    grid = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
    grid = grid[arena.contains(grid)]
    if len(grid) < 2:
        raise ValueError("free space holds fewer than two place cells; make the arena larger")
    points = grid.copy()
    pending = np.arange(len(grid))
    for _ in range(10):  # redraw jitter that left free space; keep the grid point after that
        trial = grid[pending] + rng.normal(0.0, params.jitter * h, size=(len(pending), 2))
        ok = arena.contains(trial)
        points[pending[ok]] = trial[ok]
        pending = pending[~ok]
        if len(pending) == 0:
            break
    return PlaceCells(points.astype(np.float32), h)
