"""A scenario to start from on one's own map: `wavewarp init --map office.yaml [--out office.toml]`.

The template names the map in its [arena] table, relative to the scenario file, and holds one
target and one start, each commented with its pixel and its world position. Both lie in the
largest connected region of free space, away from walls (at least half the largest clearance
there), and far apart along the free space: of those places, the two ends of a double sweep of
grid distances (8 moves, no corner cut), which for most maps is the farthest pair or near it.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from .world.map_arena import MapArena
from .world.maps import read_map
from .world.scenario import Scenario, parse_scenario

UNIT_WORDS = {"m": "metres", "cells": "map cells"}
"""How the template names a map's world unit."""


def grid_distances(free: np.ndarray, source: tuple[int, int]) -> np.ndarray:
    """[H, W] length of the shortest path of 4- and diagonal moves over free cells from
    `source` (row, column), a diagonal only where both cells beside it are free; inf where none
    reaches."""
    h, w = free.shape
    index = np.full(free.shape, -1, dtype=np.int64)
    index[free] = np.arange(int(free.sum()))
    rows, cols, lengths = [], [], []
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        r, c = np.nonzero(free)
        tr, tc = r + dr, c + dc
        ok = (tr < h) & (tc >= 0) & (tc < w)
        r, c, tr, tc = r[ok], c[ok], tr[ok], tc[ok]
        ok = free[tr, tc]
        if dr and dc:
            ok &= free[tr, c] & free[r, tc]
        rows.append(index[r[ok], c[ok]])
        cols.append(index[tr[ok], tc[ok]])
        lengths.append(np.full(int(ok.sum()), np.hypot(dr, dc)))
    n = int(free.sum())
    graph = coo_matrix((np.concatenate(lengths), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)).tocsr()
    out = np.full(free.shape, np.inf)
    out[free] = dijkstra(graph, directed=False, indices=int(index[source]))
    return out


def far_pixels(arena: MapArena) -> tuple[tuple[int, int], tuple[int, int]]:
    """Two pixels (column, row) for a target and a start: see the module docstring."""
    free = arena.grid.free
    labels, count = ndimage.label(free, structure=arena.region_structure)
    if count == 0:
        raise ValueError("the map has no free cell")
    largest = labels == 1 + int(np.argmax(np.bincount(labels.ravel())[1:]))
    if largest.sum() < 2:
        raise ValueError("the map has no two free cells side by side")
    clearance = ndimage.distance_transform_edt(np.pad(largest, 1))[1:-1, 1:-1]
    places = largest & (clearance >= 0.5 * clearance.max())
    if places.sum() < 2:
        places = largest

    def farthest(d: np.ndarray) -> tuple[int, int]:
        d = np.where(places & np.isfinite(d), d, -1.0)
        return tuple(int(v) for v in np.unravel_index(int(np.argmax(d)), d.shape))

    first = tuple(int(v) for v in np.argwhere(places)[0])
    a = farthest(grid_distances(largest, first))
    b = farthest(grid_distances(largest, a))
    if a == b:
        raise ValueError("the map's free space is too small for a target and a start apart")
    return (b[1], b[0]), (a[1], a[0])


def template_text(map_path: Path, out: Path) -> str:
    """The TOML of a scenario for the map at `map_path`, to be written to `out` (the map is named
    relative to it). A bad map is a ScenarioError; a map without room for two points a ValueError."""
    grid = read_map(map_path)
    arena = MapArena(grid, str(map_path))
    target, start = far_pixels(arena)
    try:
        name = Path(os.path.relpath(map_path.resolve(), out.resolve().parent)).as_posix()
    except ValueError:  # another drive
        name = map_path.resolve().as_posix()
    h, w = grid.shape
    unit = UNIT_WORDS.get(grid.units or "", "world units")
    short = {"m": " m", "cells": " map cells"}.get(grid.units or "", "")
    x0, y0 = grid.origin

    def point(pixel: tuple[int, int]) -> str:
        x, y = arena.pixel_position(*pixel)
        lines = (f"position = [{x:.6g}, {y:.6g}]", f"# pixel = [{pixel[0]}, {pixel[1]}]")
        width = max(len(line) for line in lines) + 2
        return (f"{lines[0]:<{width}}# {unit}: the centre of pixel [{pixel[0]}, {pixel[1]}]\n"
                f"{lines[1]:<{width}}# the same point in pixels, instead of position")

    title = map_path.stem.strip() or "map"
    if grid.units == "cells":  # a Moving AI map: a pixel is a map cell, the unit of length
        size, image = f"{w} x {h} map cells, a map cell the unit of length", "map (the file's first row)"
    else:
        size = f"{w} x {h} pixels, {grid.resolution:g}{short} a pixel, origin [{x0:g}, {y0:g}]{short}"
        image = "image, as an image viewer counts them"
    return f'''# A scenario for {map_path.name}: {size}.
# Move the target and the start where you want them, then:
#   wavewarp check {out.name}     (prints every point as a position and as a pixel)
#   wavewarp run {out.name} --out runs/{title}
# A point is position = [x, y] in {unit}, or pixel = [column, row] with row 0 at the top of the
# {image}: one of the two, not both. Add [[starts]] for more starts.
name = {json.dumps(title)}
description = {json.dumps(map_path.name + ", from wavewarp init")}
seed = 1

[arena]
map = {json.dumps(name)}

[[targets]]
{point(target)}

[[starts]]
{point(start)}

# [navigate]
# goal_distance = {4 * grid.resolution:g}    # in {unit}: a trial has reached the target this close (default: 3 cell spacings)
'''


def write_template(map_path: Path, out: Path) -> Scenario:
    """Write the template of `map_path` to `out` and return it as a scenario, checked as `wavewarp
    check` would check it before anything is written."""
    text = template_text(map_path, out)
    scenario = parse_scenario(text, str(out), base=out.resolve().parent)
    out.write_text(text, encoding="utf-8")
    return scenario
