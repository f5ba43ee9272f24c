"""Random environments for the capacity experiment: rooms with pillars and corridor mazes, each
with a target and starts far from it along free space, as [[environments]] tables of a scenario.

Environment k of a seed is always the same, so a network storing k + 1 environments holds the
same first k as one storing k.
"""

from __future__ import annotations

import numpy as np

from ..arena import Arena
from ..geodesic import geodesic_field

STARTS = 3
"""Starts of each environment."""


def rect(x0, y0, x1, y1) -> list:
    return [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]


def room(rng: np.random.Generator) -> tuple[list, list]:
    """A 1.4 x 1.0 room with 2-4 pillars that keep a gap between them and to the walls."""
    obstacles: list = []
    want = int(rng.integers(2, 5))
    for _ in range(200):
        if len(obstacles) == want:
            break
        w, h = rng.uniform(0.1, 0.3, size=2)
        x, y = rng.uniform(0.18, 1.4 - 0.18 - w), rng.uniform(0.18, 1.0 - 0.18 - h)
        box = (x - 0.1, y - 0.1, x + w + 0.1, y + h + 0.1)
        if all(box[2] < o[0][0] or box[0] > o[1][0] or box[3] < o[0][1] or box[1] > o[2][1] for o in obstacles):
            obstacles.append(rect(x, y, x + w, y + h))
    return [rect(0.0, 0.0, 1.4, 1.0)], obstacles


def maze(rng: np.random.Generator, cols: int = 4, rows: int = 3, pitch: float = 0.4, corridor: float = 0.16):
    """Corridors `corridor` wide along a random spanning tree of a cols x rows grid of junctions."""
    seen, edges, stack = {(0, 0)}, [], [(0, 0)]
    while stack:
        c = stack[-1]
        options = [(c[0] + dx, c[1] + dy) for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1))
                   if 0 <= c[0] + dx < cols and 0 <= c[1] + dy < rows and (c[0] + dx, c[1] + dy) not in seen]
        if not options:
            stack.pop()
            continue
        nxt = options[int(rng.integers(len(options)))]
        seen.add(nxt)
        edges.append((c, nxt))
        stack.append(nxt)
    half = corridor / 2
    free = []
    for a, b in edges:
        (x0, y0), (x1, y1) = sorted([a, b])
        free.append(rect(x0 * pitch + half, y0 * pitch + half, x1 * pitch + 3 * half, y1 * pitch + 3 * half))
    return free, []


def target_and_starts(arena: Arena, rng: np.random.Generator, starts: int = STARTS):
    """A target away from walls, and starts at least 60 % of the farthest geodesic from it."""
    r = arena.fine_raster
    free = r.centers()[r.mask]
    ring = 0.05 * np.array([[np.cos(a), np.sin(a)] for a in np.linspace(0, 2 * np.pi, 8, endpoint=False)])
    free = free[np.all([arena.contains(free + d) for d in ring], axis=0)]
    target = free[rng.integers(len(free))]
    d = geodesic_field(arena, target[None]).at(free)
    far = free[np.isfinite(d) & (d > 0.6 * np.nanmax(np.where(np.isfinite(d), d, np.nan)))]
    return target, far[rng.choice(len(far), size=min(starts, len(far)), replace=False)]


def environment_tables(count: int, seed: int) -> list[dict]:
    """`count` [[environments]] tables: rooms and mazes in turn, environment k from seed + k."""
    tables = []
    for k in range(count):
        rng = np.random.default_rng([seed, k])
        kind = "room" if k % 2 == 0 else "maze"
        free, obstacles = room(rng) if kind == "room" else maze(rng)
        target, starts = target_and_starts(Arena.from_lists(free, obstacles), rng)
        tables.append({
            "name": f"{kind}{k}",
            "arena": {"free": free, "obstacles": obstacles},
            "targets": [{"position": [float(v) for v in target]}],
            "starts": [{"position": [float(v) for v in s]} for s in starts],
        })
    return tables
