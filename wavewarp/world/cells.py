"""Place cells: centres on a regular grid in free space with Gaussian jitter (Experimental
Procedures), and the sheet's length scale h, the spacing of that grid.

With several environments every cell has one centre in each, "assigned randomly" (paper,
Experimental Procedures): each environment's jittered grid holds exactly the shared cell count,
at a spacing set by its own area, and an independent random permutation deals its points to the
cells, so a cell's centres in two environments are unrelated."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .arena import Arena
from ..model.params import PlaceCellParameters


@dataclass(frozen=True)
class PlaceCells:
    positions: np.ndarray
    """[N, 2] float32 place-field centres, arena units."""
    spacing: float
    """h, the grid spacing, arena units: sqrt(free area / requested cell count)."""

    @property
    def count(self) -> int:
        return len(self.positions)


def cell_spacing(area: float, cell_count: int) -> float:
    """h = sqrt(free area / cell count), arena units: the sheet's length scale."""
    return float(np.sqrt(area / cell_count))


def grid_axes(bounds, h: float) -> tuple[np.ndarray, np.ndarray]:
    """x and y of the square grid the cells start from: every h across the bounding box, from
    half a spacing inside it."""
    x0, y0, x1, y1 = bounds
    return np.arange(x0 + 0.5 * h, x1, h), np.arange(y0 + 0.5 * h, y1, h)


def grid_shape(bounds, h: float) -> tuple[int, int]:
    """The lengths of `grid_axes` (numpy's arange length, ceil((stop - start) / step)) without
    building them, so that a grid too large to build can be refused by its size."""
    x0, y0, x1, y1 = bounds
    return max(0, math.ceil((x1 - (x0 + 0.5 * h)) / h)), max(0, math.ceil((y1 - (y0 + 0.5 * h)) / h))


def place_cells(arena: Arena, params: PlaceCellParameters, rng: np.random.Generator) -> PlaceCells:
    h = cell_spacing(arena.area, params.cell_count)
    grid = free_grid(arena, h)
    if len(grid) < 2:
        raise ValueError("free space holds fewer than two place cells; make the arena larger")
    return PlaceCells(jittered(arena, grid, params.jitter * h, rng), h)


def free_grid(arena: Arena, h: float) -> np.ndarray:
    """[P, 2] the points of the grid of spacing h that lie in free space, judged as float32
    (the precision the cells keep), so that a point just inside an edge does not round onto it."""
    xs, ys = grid_axes(arena.bounds, h)
    grid = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
    return grid[arena.contains(grid.astype(np.float32))]


def jittered(arena: Arena, grid: np.ndarray, sigma: float, rng: np.random.Generator) -> np.ndarray:
    """[P, 2] float32 grid points moved by Gaussian jitter of `sigma`; a jitter that leaves free
    space is drawn again (up to ten times), then the grid point is kept."""
    points = grid.copy()
    pending = np.arange(len(grid))
    for _ in range(10):
        trial = grid[pending] + rng.normal(0.0, sigma, size=(len(pending), 2))
        ok = arena.contains(trial.astype(np.float32))
        points[pending[ok]] = trial[ok]
        pending = pending[~ok]
        if len(pending) == 0:
            break
    return points.astype(np.float32)


def exact_grid(arena: Arena, count: int) -> tuple[np.ndarray, float]:
    """A grid with exactly `count` points in free space, and its spacing: the largest spacing
    (by bisection, to 1e-6 of it) whose grid holds at least `count` points, less the few extra
    points, dropped evenly along the grid's order so no region loses a block of cells."""
    hi = cell_spacing(arena.area, count) * 1.5
    lo = hi / 3.0
    while len(free_grid(arena, lo)) < count:  # an arena of thin corridors may need a finer grid
        lo *= 0.5
        if lo < 1e-9 * arena.size:
            raise ValueError(f"free space holds fewer than {count} place cells on any grid")
    while hi - lo > 1e-6 * hi:
        mid = 0.5 * (lo + hi)
        if len(free_grid(arena, mid)) >= count:
            lo = mid
        else:
            hi = mid
    grid = free_grid(arena, lo)
    keep = np.round(np.linspace(0, len(grid) - 1, count)).astype(int)
    return grid[keep], lo


def environment_cells(arenas: list[Arena], params: PlaceCellParameters, rng: np.random.Generator) -> list[PlaceCells]:
    """The place-field centres of the cells in each environment. One environment is placed as
    `place_cells` places it; several get exactly `cell_count` centres each (`exact_grid`,
    jittered), dealt to the cells by an independent permutation per environment."""
    if len(arenas) == 1:
        return [place_cells(arenas[0], params, rng)]
    out = []
    for arena in arenas:
        grid, h = exact_grid(arena, params.cell_count)
        points = jittered(arena, grid, params.jitter * h, rng)
        out.append(PlaceCells(points[rng.permutation(len(points))], h))
    return out


def placed_count(arenas: list[Arena], params: PlaceCellParameters) -> int:
    """How many place cells `environment_cells` places: in one arena the points of the grid of
    spacing sqrt(area / cells.cell_count) that lie in free space (near cells.cell_count, rarely
    equal to it), in each of several exactly cells.cell_count."""
    if len(arenas) == 1:
        return len(free_grid(arenas[0], cell_spacing(arenas[0].area, params.cell_count)))
    return params.cell_count


@dataclass(frozen=True)
class MapDensity:
    """How many place cells an [arena] map gets, and why (the run prints `note`)."""

    cell_count: int
    """cells.cell_count: the grid's spacing is sqrt(free area / cell_count)."""
    why: str
    free_cells: int
    narrowest: int
    """Width in map cells of the narrowest opening."""
    spacing: float
    """h, map cells."""

    def note(self, placed: int | None = None) -> str:
        """What the run prints: the cells `placed` (default: cell_count), per free map cell, the
        spacing, how many lie across the narrowest opening, and why."""
        n = self.cell_count if placed is None else placed
        h = self.spacing
        across = math.floor(self.narrowest / h + 1e-9) if h > 0 else 0
        return (f"{n} place cells on {self.free_cells} free map cells ({n / max(self.free_cells, 1):.3g} per cell, "
                f"spacing {h:.3g} map cells, {across} across the narrowest opening): {self.why}")


def map_density(arena, per_map_cell: float, cell_count: int, count_given: bool) -> MapDensity:
    """The place cells of a map: `per_map_cell` per free cell where it is set, else `cell_count`
    where the scenario gave it, else enough that the grid spacing h is at most half the
    narrowest opening (so at least 2 cells lie across it) and at least `cell_count` cells.

    Any interval of length w holds at least floor(w / h) points of a grid of spacing h, so
    h <= w / 2 puts two grid points across every opening of width w."""
    free_cells = int(arena.mask.sum())
    narrowest = arena.narrowest_opening()
    if per_map_cell > 0:
        count, why = math.ceil(per_map_cell * free_cells), f"cells.per_map_cell = {per_map_cell:g}"
    elif count_given:
        count, why = cell_count, f"cells.cell_count = {cell_count}"
    else:
        count = max(math.ceil(4.0 * free_cells / max(narrowest, 1) ** 2), cell_count)
        why = f"at least 2 across the narrowest opening ({narrowest} map cell{'s' if narrowest != 1 else ''}) " \
              f"and at least {cell_count} in all"
    h = math.sqrt(arena.area / max(count, 1)) / arena.resolution
    return MapDensity(count, why, free_cells, narrowest, h)
