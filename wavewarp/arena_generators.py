"""Arenas made by code, for testing the planner on geometry it was not tuned on: a room with
pillars, a maze of corridors, a square spiral corridor. Each returns the arena, a target and
starts far from it; `scenario_text` writes them as a scenario, and `GENERATED` names the ones
the tests and the `accuracy` experiment use."""

from __future__ import annotations

import numpy as np

from .arena import Arena
from .geodesic import geodesic_field


def rect(x0, y0, x1, y1) -> list:
    return [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]


def place_pillars(rng: np.random.Generator, count: int, width: float, height: float, size=(0.08, 0.3),
            margin: float = 0.15, gap: float = 0.08, tries: int | None = None) -> list:
    """Up to `count` rectangular pillars of sides in `size`, at least `margin` from the room's
    walls and `gap` from each other, placed at random (all of them, or those found in `tries`)."""
    obstacles: list = []
    attempt = 0
    while len(obstacles) < count and (tries is None or attempt < tries):
        attempt += 1
        w, h = rng.uniform(size[0], size[1], size=2)
        x, y = rng.uniform(margin, width - margin - w), rng.uniform(margin, height - margin - h)
        box = (x - gap, y - gap, x + w + gap, y + h + gap)
        if all(box[2] < o[0][0] or box[0] > o[1][0] or box[3] < o[0][1] or box[1] > o[2][1] for o in obstacles):
            obstacles.append(rect(x, y, x + w, y + h))
    return obstacles


def room_with_pillars(seed: int, width=1.6, height=1.0, pillars=4):
    """A room with non-overlapping rectangular pillars, a target and starts far from it."""
    rng = np.random.default_rng(seed)
    obstacles = place_pillars(rng, pillars, width, height)
    arena = Arena.from_lists([rect(0, 0, width, height)], obstacles)
    return arena, *target_and_starts(arena, rng)


def spanning_tree(rng: np.random.Generator, cols: int, rows: int) -> list:
    """The edges of a random spanning tree of a cols x rows grid (depth first from (0, 0))."""
    seen, edges, stack = {(0, 0)}, [], [(0, 0)]
    while stack:
        c = stack[-1]
        nxt = [(c[0] + dx, c[1] + dy) for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1))
               if 0 <= c[0] + dx < cols and 0 <= c[1] + dy < rows and (c[0] + dx, c[1] + dy) not in seen]
        if not nxt:
            stack.pop()
            continue
        n = nxt[rng.integers(len(nxt))]
        seen.add(n)
        edges.append((c, n))
        stack.append(n)
    return edges


def corridors(edges: list, pitch: float, lo: float, hi: float) -> list:
    """One rectangle per edge of junctions `pitch` apart, from lo to hi beyond its junctions."""
    free = []
    for (a, b) in edges:
        (x0, y0), (x1, y1) = sorted([a, b])
        free.append(rect(x0 * pitch + lo, y0 * pitch + lo, x1 * pitch + hi, y1 * pitch + hi))
    return free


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


def scenario_text(name: str, arena: Arena, target, starts, seed: int) -> str:
    def poly(p):
        return "[" + ", ".join(f"[{x:.4f}, {y:.4f}]" for x, y in p) + "]"

    lines = [f'name = "{name}"', f"seed = {seed}", "[arena]",
             "free = [" + ", ".join(poly(p) for p in arena.free) + "]"]
    if arena.obstacles:
        lines.append("obstacles = [" + ", ".join(poly(p) for p in arena.obstacles) + "]")
    lines += ["[[targets]]", f"position = [{target[0]:.4f}, {target[1]:.4f}]"]
    for s in starts:
        lines += ["[[starts]]", f"position = [{s[0]:.4f}, {s[1]:.4f}]"]
    return "\n".join(lines) + "\n"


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
