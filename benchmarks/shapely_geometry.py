"""Would shapely do the polygon geometry better? Times and compares, on today's arenas:

- point in free space: `Arena.contains` (numpy even-odd, free polygons minus obstacles) against
  shapely 2's vectorised `contains_xy` on the union, over every centre of the fine raster;
- a polygon's check: `validation.self_intersection` against `LinearRing.is_simple`;
- distance to the walls: `accuracy.wall_distance` over `boundary_segments` against
  `shapely.distance` to the boundary of free space, for 4000 free points.

shapely is not a dependency of wavewarp: `pip install shapely` first.

  python benchmarks/shapely_geometry.py
"""

from __future__ import annotations

import time

import numpy as np

try:
    import shapely
except ImportError as e:
    raise SystemExit("this comparison needs shapely: pip install shapely") from e

from wavewarp.reference.accuracy import wall_distance
from wavewarp.reference.generated_arenas import GENERATED
from wavewarp.reference.polygon_reference import boundary_segments
from wavewarp.world.scenario import load_scenario
from wavewarp.world.validation import self_intersection


def best(f, repeats=5):
    """(fastest wall time of `repeats` calls, the last result)."""
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t)
    return min(times), out


def free_space(arena):
    """The arena's free space as one prepared shapely geometry."""
    free = shapely.union_all([shapely.Polygon(p) for p in arena.free])
    if arena.obstacles:
        free = free.difference(shapely.union_all([shapely.Polygon(p) for p in arena.obstacles]))
    shapely.prepare(free)
    return free


def main() -> None:
    arenas = {n: load_scenario(n).arena for n in ("t-maze", "two-bifurcation", "three-targets", "rewards")}
    arenas.update({n: make()[0] for n, make in GENERATED.items()})
    print("| arena | raster points | contains ms | shapely ms | agree | self_intersection µs | is_simple µs "
          "| wall_distance ms | shapely ms | max diff |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, arena in arenas.items():
        r = arena.fine_raster
        pts = r.centers().reshape(-1, 2)
        t_np, inside = best(lambda: arena.contains(pts))
        free = free_space(arena)
        t_sh, inside_sh = best(lambda: shapely.contains_xy(free, pts[:, 0], pts[:, 1]))
        polygons = [*arena.free, *arena.obstacles]
        t_si, _ = best(lambda: [self_intersection(np.asarray(p)) for p in polygons], 20)
        t_simple, _ = best(lambda: [shapely.LinearRing(p).is_simple for p in polygons], 20)
        cells = pts[r.mask.reshape(-1)]
        cells = cells[np.random.default_rng(0).choice(len(cells), 4000, replace=False)]
        t_wd, d = best(lambda: (boundary_segments(arena), wall_distance(arena, cells))[1])
        t_shd, d_sh = best(lambda: shapely.distance(free_space(arena).boundary, shapely.points(cells)))
        print(f"| {name} | {len(pts)} | {t_np * 1e3:.1f} | {t_sh * 1e3:.1f} | {np.mean(inside == inside_sh):.4f} "
              f"| {t_si * 1e6:.0f} | {t_simple * 1e6:.0f} | {t_wd * 1e3:.1f} | {t_shd * 1e3:.1f} "
              f"| {np.abs(d - d_sh).max():.1e} |")


if __name__ == "__main__":
    main()
