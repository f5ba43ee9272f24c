"""Pieces of arenas made by code, for testing the planner on geometry it was not tuned on:
rectangles, pillars placed at random in a room, corridors along a random spanning tree; and
`scenario_text`, which writes an arena with its target and starts as a scenario. The generated
arenas themselves, with a target and starts placed by geodesic distance, are in
wavewarp/reference/generated_arenas.py."""

from __future__ import annotations

import numpy as np

from .arena import Arena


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
