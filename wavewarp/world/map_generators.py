"""The built-in maps, written by this module: a maze, rooms joined by doors, and a small maze
for the tests. `python -m wavewarp.world.map_generators DIR` writes them as Moving AI .map files.

Every choice comes from `random.Random(seed).random()`, whose stream Python keeps the same
across versions, so the committed files can be compared with a fresh build.
"""

from __future__ import annotations

import random
import sys
from pathlib import Path

import numpy as np

from .maps import write_movingai


def pick(rng: random.Random, n: int) -> int:
    return min(int(rng.random() * n), n - 1)


def maze(rows: int, cols: int, corridor: int, wall: int, loops: float, seed: int,
         sealed: tuple[int, int, int, int] | None = None) -> np.ndarray:
    """[H, W] free cells of a maze of rows x cols rooms `corridor` cells wide with walls `wall`
    thick: a depth-first spanning tree, plus a share `loops` of the remaining inner walls opened
    so that routes differ. `sealed` = (r0, c0, r1, c1) keeps that block of rooms apart: a second
    component with its own tree."""
    rng = random.Random(seed)
    pitch = corridor + wall
    free = np.zeros((rows * pitch + wall, cols * pitch + wall), dtype=bool)

    def inside(r, c):
        return sealed is not None and sealed[0] <= r < sealed[2] and sealed[1] <= c < sealed[3]

    def room(r, c):
        y, x = wall + r * pitch, wall + c * pitch
        free[y:y + corridor, x:x + corridor] = True

    def door(r, c, r2, c2):
        y, x = wall + min(r, r2) * pitch, wall + min(c, c2) * pitch
        if r != r2:
            free[y + corridor:y + pitch, x:x + corridor] = True
        else:
            free[y:y + corridor, x + corridor:x + pitch] = True

    seen = np.zeros((rows, cols), dtype=bool)
    for start in ((0, 0), (sealed[0], sealed[1]) if sealed else None):
        if start is None:
            continue
        part = inside(*start)
        stack = [start]
        seen[start] = True
        room(*start)
        while stack:
            r, c = stack[-1]
            nxt = [(r + dr, c + dc) for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1))
                   if 0 <= r + dr < rows and 0 <= c + dc < cols and not seen[r + dr, c + dc]
                   and inside(r + dr, c + dc) == part]
            if not nxt:
                stack.pop()
                continue
            r2, c2 = nxt[pick(rng, len(nxt))]
            seen[r2, c2] = True
            room(r2, c2)
            door(r, c, r2, c2)
            stack.append((r2, c2))
    for r in range(rows):
        for c in range(cols):
            for r2, c2 in ((r + 1, c), (r, c + 1)):
                if r2 < rows and c2 < cols and inside(r, c) == inside(r2, c2) and rng.random() < loops:
                    door(r, c, r2, c2)
    return free


def rooms(rows: int, cols: int, size: int, wall: int, door: int, pillars: int, seed: int) -> np.ndarray:
    """[H, W] free cells of rows x cols rooms `size` cells wide, walls `wall` thick, joined by doors
    `door` wide (a spanning tree of doors plus some more), each room with up to `pillars` square
    pillars that leave at least a door's width around them."""
    rng = random.Random(seed)
    pitch = size + wall
    free = np.zeros((rows * pitch + wall, cols * pitch + wall), dtype=bool)
    for r in range(rows):
        for c in range(cols):
            y, x = wall + r * pitch, wall + c * pitch
            free[y:y + size, x:x + size] = True
            for _ in range(pillars):
                side = door + pick(rng, door)
                span = size - 2 * door - side
                if span > 0:
                    py, px = y + door + pick(rng, span), x + door + pick(rng, span)
                    near = free[py - door:py + side + door, px - door:px + side + door]
                    if near.all():  # no pillar within a door's width of a wall or another pillar
                        free[py:py + side, px:px + side] = False
    links = [((r, c), (r + 1, c)) for r in range(rows - 1) for c in range(cols)] + \
        [((r, c), (r, c + 1)) for r in range(rows) for c in range(cols - 1)]
    group = {(r, c): (r, c) for r in range(rows) for c in range(cols)}

    def root(k):
        while group[k] != k:
            k = group[k]
        return k

    order = sorted(links, key=lambda _: rng.random())
    for (a, b) in order:  # a spanning tree of doors first, then one in three of the rest
        joined = root(a) != root(b)
        if joined or rng.random() < 1 / 3:
            group[root(a)] = root(b)
            (r, c), (r2, c2) = a, b
            at = (size - door) // 4 + pick(rng, (size - door) // 2)
            y, x = wall + r * pitch, wall + c * pitch
            if r2 != r:
                free[y + size:y + pitch, x + at:x + at + door] = True
            else:
                free[y + at:y + at + door, x + size:x + pitch] = True
    return free


def office(width: int = 120, height: int = 80, wall: int = 2, door: int = 16) -> tuple[np.ndarray, np.ndarray]:
    """([H, W] free, [H, W] unknown) pixels of an office as a ROS map shows it: two rooms off a
    corridor along the bottom, a table in the left room, walls `wall` pixels thick, and unknown
    space (never seen by the scanner) outside the outer walls. Not a built-in map: the tests
    and benchmarks/map_profile.py write it as a ROS map (`write_ros`) at 0.05 m a pixel."""
    free = np.zeros((height, width), dtype=bool)
    unknown = np.ones((height, width), dtype=bool)
    edge = 2  # unknown pixels round the outside
    unknown[edge:height - edge, edge:width - edge] = False
    top, left, bottom, right = edge + wall, edge + wall, height - edge - wall, width - edge - wall
    corridor = (bottom - top) // 4
    split = (left + right) // 2
    free[top:bottom, left:right] = True
    free[bottom - corridor - wall:bottom - corridor, left:right] = False  # rooms | corridor
    free[top:bottom - corridor, split - wall // 2:split + wall - wall // 2] = False  # room | room
    for x in (split - wall - door - 4, split + wall + 4):  # a door from each room, near the middle
        free[bottom - corridor - wall:bottom - corridor, x:x + door] = True
    ty, tx = top + (bottom - corridor - top) // 3, left + (split - left) // 4
    free[ty:ty + 12, tx:tx + 16] = False  # a table
    return free, unknown


BUILT_IN = {
    "maze.map": lambda: maze(15, 15, corridor=16, wall=4, loops=0.08, seed=12),
    "rooms.map": lambda: rooms(4, 4, size=64, wall=4, door=20, pillars=3, seed=7),
    "maze-small.map": lambda: maze(4, 4, corridor=6, wall=2, loops=0.2, seed=5, sealed=(3, 2, 4, 4)),
}
"""File name -> the free cells it holds, row 0 first (the top)."""


def main(argv: list[str]) -> int:
    folder = Path(argv[0] if argv else "scenarios/maps")
    folder.mkdir(parents=True, exist_ok=True)
    for name, make in BUILT_IN.items():
        free = make()
        write_movingai(folder / name, free)
        print(f"{folder / name}: {free.shape[0]} x {free.shape[1]}, {int(free.sum())} free cells")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
