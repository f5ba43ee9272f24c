"""Random environments for the capacity experiment: rooms with pillars and corridor mazes, each
with a target and starts far from it along free space, as [[environments]] tables of a scenario.

Environment k of a seed is always the same, so a network storing k + 1 environments holds the
same first k as one storing k.
"""

from __future__ import annotations

import numpy as np

from ..world.arena import Arena
from ..world.arena_generators import corridors, place_pillars, rect, spanning_tree
from ..reference.generated_arenas import target_and_starts

STARTS = 3
"""Starts of each environment."""


def room(rng: np.random.Generator) -> tuple[list, list]:
    """A 1.4 x 1.0 room with 2-4 pillars that keep a gap between them and to the walls."""
    want = int(rng.integers(2, 5))
    obstacles = place_pillars(rng, want, 1.4, 1.0, size=(0.1, 0.3), margin=0.18, gap=0.1, tries=200)
    return [rect(0.0, 0.0, 1.4, 1.0)], obstacles


def maze(rng: np.random.Generator, cols: int = 4, rows: int = 3, pitch: float = 0.4, corridor: float = 0.16):
    """Corridors `corridor` wide along a random spanning tree of a cols x rows grid of junctions."""
    half = corridor / 2
    return corridors(spanning_tree(rng, cols, rows), pitch, half, 3 * half), []


def environment_tables(count: int, seed: int) -> list[dict]:
    """`count` [[environments]] tables: rooms and mazes in turn, environment k from seed + k."""
    tables = []
    for k in range(count):
        rng = np.random.default_rng([seed, k])
        kind = "room" if k % 2 == 0 else "maze"
        free, obstacles = room(rng) if kind == "room" else maze(rng)
        target, starts = target_and_starts(Arena.from_lists(free, obstacles), rng, STARTS)
        tables.append({
            "name": f"{kind}{k}",
            "arena": {"free": free, "obstacles": obstacles},
            "targets": [{"position": [float(v) for v in target]}],
            "starts": [{"position": [float(v) for v in s]} for s in starts],
        })
    return tables
