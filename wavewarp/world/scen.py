"""Moving AI scenario files (.scen), read and checked: the problems of each line, the map it
names and the scenario of a map.

A .scen file is `version 1` and then one line per problem, tab-separated: bucket, map, map width,
map height, start x, start y, goal x, goal y, optimal length. x is the column and y the row
(row 0 first in the map file), so a cell's centre is ((x + 0.5) res, (H - 0.5 - y) res) in the
map convention of `wavewarp.world.map_arena`. The map is named relative to the .scen file (or found
beside it by its file name, as the benchmark's own paths assume another root). The optimal
length is the benchmark's octile distance (8-connected moves, no corner cutting) in cells.
Running every line of a file is wavewarp/scen_run.py's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .map_arena import MapArena
from .maps import read_bytes
from .validation import ScenarioError, one_line

LINE_LIMIT = 100_000


@dataclass(frozen=True)
class ScenLine:
    number: int
    """Line number in the file (from 1)."""
    bucket: int
    map_name: str
    size: tuple[int, int]
    """(width, height) the line says the map has."""
    start: tuple[int, int]
    """(x, y) = (column, row)."""
    goal: tuple[int, int]
    optimal: float
    """The benchmark's octile distance, in cells."""


def read_scen(path: Path, bucket: int | None = None) -> list[ScenLine]:
    """The lines of a .scen file (only bucket `bucket`, if given); problems are ScenarioErrors."""
    source = str(path)
    try:
        text = read_bytes(Path(path)).decode("utf-8")
    except UnicodeDecodeError as e:
        raise ScenarioError(source, "", f"not UTF-8 text (byte {e.start})") from None
    lines = text.splitlines()
    if not lines or lines[0].split()[:1] != ["version"]:
        raise ScenarioError(source, "line 1", "missing header: expected 'version 1'")
    out = []
    for n, raw in enumerate(lines[1:], 2):
        if not raw.strip():
            continue
        if len(out) >= LINE_LIMIT:
            raise ScenarioError(source, f"line {n}", f"more than {LINE_LIMIT} problems")
        f = raw.split("\t") if "\t" in raw else raw.split()
        if len(f) != 9:
            raise ScenarioError(source, f"line {n}", f"expected 9 fields (bucket, map, width, height, start x, start y, "
                                                     f"goal x, goal y, optimal length), found {len(f)}")
        try:
            ints = [int(f[0])] + [int(v) for v in f[2:8]]
            optimal = float(f[8])
        except ValueError:
            raise ScenarioError(source, f"line {n}", f"not a number in '{one_line(raw, 80)}'") from None
        if not math.isfinite(optimal) or optimal < 0 or min(ints[1:]) < 0:
            raise ScenarioError(source, f"line {n}", "sizes, coordinates and the optimal length must not be negative")
        line = ScenLine(n, ints[0], f[1].strip(), (ints[1], ints[2]), (ints[3], ints[4]), (ints[5], ints[6]), optimal)
        if bucket is None or line.bucket == bucket:
            out.append(line)
    if not out:
        raise ScenarioError(source, "", "no problem to run" + (f" in bucket {bucket}" if bucket is not None else ""))
    return out


def find_map(scen: Path, name: str) -> Path:
    """The map a line names: relative to the .scen file, or by its file name beside it."""
    for p in (scen.parent / name, scen.parent / Path(name).name):
        if p.is_file():
            return p
    raise ScenarioError(str(scen), "map", f"no such map: {name} (looked beside {scen.name} too)")


def cell_centre(arena: MapArena, xy: tuple[int, int]) -> np.ndarray:
    h = arena.grid.free.shape[0]
    return arena.origin + (np.array([xy[0] + 0.5, h - 0.5 - xy[1]])) * arena.resolution


def check_lines(scen: Path, arena: MapArena, lines: list[ScenLine]) -> None:
    h, w = arena.grid.free.shape
    for ln in lines:
        if ln.size != (w, h):
            raise ScenarioError(str(scen), f"line {ln.number}", f"says the map is {ln.size[0]} x {ln.size[1]}; "
                                                                 f"{ln.map_name} is {w} x {h}")
        for what, (x, y) in (("start", ln.start), ("goal", ln.goal)):
            if not (0 <= x < w and 0 <= y < h) or not arena.grid.free[y, x]:
                raise ScenarioError(str(scen), f"line {ln.number}", f"{what} ({x}, {y}) is not a free cell")


def scenario_for(map_path: Path, lines: list[ScenLine], seed: int, arena: MapArena):
    """A scenario on the map with default parameters: one target in each connected region that
    holds a goal (the regions the animal explores) and the first line's start."""
    from .scenario import scenario_from_data

    goals = np.array([cell_centre(arena, ln.goal) for ln in lines])
    _, first = np.unique(arena.region_of(goals), return_index=True)
    start = cell_centre(arena, lines[0].start)
    data = {"name": map_path.stem, "seed": seed, "arena": {"map": str(map_path)},
            "targets": [{"position": goals[k].tolist()} for k in sorted(first)],
            "starts": [{"position": start.tolist()}]}
    return scenario_from_data(data, str(map_path), arena=arena)
