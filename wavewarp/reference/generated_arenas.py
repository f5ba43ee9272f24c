"""The generated arenas of the tests and the `accuracy` experiment: a room with pillars, a maze
of corridors, a square spiral corridor (from the pieces in wavewarp/world/arena_generators.py). Each
returns the arena, a target and starts far from it, placed by geodesic distance; `GENERATED`
names them."""

from __future__ import annotations

import numpy as np

from ..world.arena import Arena
from ..world.arena_generators import corridors, place_pillars, rect, scenario_text, spanning_tree
from .geodesic import geodesic_field


def room_with_pillars(seed: int, width=1.6, height=1.0, pillars=4):
    """A room with non-overlapping rectangular pillars, a target and starts far from it."""
    rng = np.random.default_rng(seed)
    obstacles = place_pillars(rng, pillars, width, height)
    arena = Arena.from_lists([rect(0, 0, width, height)], obstacles)
    return arena, *target_and_starts(arena, rng)


def corridor_maze(seed: int, cols=4, rows=3, cell=0.4, corridor=0.16):
    """Corridors along a random spanning tree of a cols x rows grid of junctions."""
    rng = np.random.default_rng(seed)
    half = corridor / 2
    arena = Arena.from_lists(corridors(spanning_tree(rng, cols, rows), cell, -half, half))
    return arena, *target_and_starts(arena, rng)


def square_spiral(segments=6, corridor=0.16, wall=0.08, first=2):
    """A square spiral corridor, `corridor` wide with walls `wall` thick between its turns: its
    centreline runs `first`, `first`, `first` + 1, ... pitches (one pitch = corridor + wall)
    east, north, west, south in turn. The target is at the inner end; the starts lie along the
    outer third."""
    pitch, half = corridor + wall, corridor / 2
    points = [np.zeros(2)]
    for k in range(segments):
        heading = np.array([(1, 0), (0, 1), (-1, 0), (0, -1)][k % 4], float)
        points.append(points[-1] + heading * pitch * (first + k // 2))
    free = []
    for a, b in zip(points[:-1], points[1:]):
        lo, hi = np.minimum(a, b) - half, np.maximum(a, b) + half
        free.append(rect(lo[0], lo[1], hi[0], hi[1]))
    arena = Arena.from_lists(free)
    inward = points[-1] - points[-2]
    end = points[-1] - inward / np.linalg.norm(inward) * corridor
    starts = [end, 0.5 * (points[-2] + points[-1]), points[-2]]
    target = points[0] + (points[1] - points[0]) / np.linalg.norm(points[1] - points[0]) * corridor
    return arena, target, np.array(starts)


def target_and_starts(arena: Arena, rng: np.random.Generator, starts: int = 3):
    """A target away from walls (its 8 neighbours at 0.05 free too), and starts at least 60 % of
    the farthest geodesic from it, reachable."""
    r = arena.fine_raster
    free = r.centers()[r.mask]
    ring = 0.05 * np.array([[np.cos(a), np.sin(a)] for a in np.linspace(0, 2 * np.pi, 8, endpoint=False)])
    free = free[np.all([arena.contains(free + d) for d in ring], axis=0)]
    target = free[rng.integers(len(free))]
    d = geodesic_field(arena, target[None]).at(free)
    reachable = np.isfinite(d)
    far = free[reachable & (d > 0.6 * np.max(d[reachable]))]
    return target, far[rng.choice(len(far), size=min(starts, len(far)), replace=False)]


GENERATED = {
    "spiral": lambda: square_spiral(),
    "pillars": lambda: room_with_pillars(seed=5),
    "corridors": lambda: corridor_maze(seed=3),
}
"""The generated arenas of the tests and the `accuracy` experiment, by name (scenario seed 9)."""
GENERATED_SEED = 9


def generated_scenario_text(name: str) -> str:
    """The scenario of one of `GENERATED`."""
    arena, target, starts = GENERATED[name]()
    return scenario_text(name, arena, target, starts, GENERATED_SEED)
