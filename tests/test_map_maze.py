"""Planning on a maze map against the exact any-angle geodesic: random start/target pairs, every
reachable one reached on a path at most 1.15 x the geodesic that stays in free space, and pairs in
the sealed-off component reported unreachable. Each wave's first spikes follow the geodesic
distance from its target (r >= 0.99) round the maze's bends.

The suite runs a 2 x 3-room maze of the built-in small maze's make (6-cell corridors, 2-cell walls,
a sealed-off block; `map_generators.maze`) at that scenario's density and wave; the built-in 4 x 4
maze itself is the `long` twin. One network is explored once per maze; the pairs share their
targets, so each plan is one wave and one batch of trials.
"""

import numpy as np
import pytest

import wavewarp
from wavewarp.reference.accuracy import Reference, first_spike_r, reference
from wavewarp.reference.grid_reference import GridGeodesic, distance_outside
from wavewarp.world.map_generators import maze as make_maze
from wavewarp.world.maps import write_movingai
from wavewarp.world.scenario import builtin_folder, parse_scenario

TARGETS = 5
STARTS_PER_TARGET = 4  # three in the target's component, one in the sealed one
MAZES = {
    # (the map's maker, None for scenarios/maps/maze-small.map; a point of its sealed-off block; a
    # point of its main part)
    # 2 x 3 rooms, the lower right one sealed off: 264 free map cells (2640 place cells at
    # maze-small's 10 per map cell, against 7680 for the built-in 4 x 4), and seed 1 winds the
    # main part through an S of three bends, so the front still turns corner after corner
    "small": (lambda: make_maze(2, 3, corridor=6, wall=2, loops=0.2, seed=1, sealed=(1, 2, 2, 3)), [20.5, 5.5],
              [3.5, 14.5]),
    "built-in": (None, [20.5, 5.5], [3.5, 30.5]),  # maze-small.toml's sealed rooms and target
}


def free_points(arena, rng, count, region):
    """`count` random cell centres of the map's free cells in `region`."""
    rows, cols = np.nonzero(arena.grid.free)
    pts = np.stack([cols + 0.5, arena.grid.free.shape[0] - 1 - rows + 0.5], axis=1) * arena.resolution + arena.origin
    pts = pts[arena.region_of(pts) == region]
    return pts[rng.choice(len(pts), size=count, replace=False)]


def explored_maze(name, folder):
    """(arena, geodesic, net, pairs) on the maze `name` of MAZES (its map written to `folder`), with
    the built-in maze-small scenario's cells, wave and agent."""
    make, sealed_point, home = MAZES[name]
    params = (builtin_folder() / "maze-small.toml").read_text()
    params = params[params.index("[cells]"):]
    map_base, map_file = builtin_folder(), "maps/maze-small.map"
    if make is not None:
        write_movingai(folder / "maze.map", make())
        map_base, map_file = folder, "maze.map"
    head = f'seed = 3\n[arena]\nmap = "{map_file}"\n'
    base = parse_scenario(f'name = "maze"\n{head}[[targets]]\nposition = {home}\n[[starts]]\nposition = [3.5, 3.5]\n'
                          + params, f"<maze {name}>", base=map_base)
    arena = base.arena
    main, sealed = arena.region_of(base.target_positions)[0], arena.region_of([sealed_point])[0]
    assert main != sealed
    rng = np.random.default_rng(4)
    geodesic = GridGeodesic(arena)
    targets = free_points(arena, rng, TARGETS, main)
    pairs = []
    for t in targets:
        starts = []
        while len(starts) < STARTS_PER_TARGET - 1:  # starts at least 6 cells away along the maze
            s = free_points(arena, rng, 1, main)[0]
            if geodesic.distance(s, t) >= 6.0:
                starts.append(s)
        starts.append(free_points(arena, rng, 1, sealed)[0])
        pairs.append((t, np.array(starts)))
    # explore both components: the scenario's targets are the homes the animal explores from
    homes = "".join(f"[[targets]]\nposition = [{t[0]}, {t[1]}]\n" for t in [*targets, sealed_point])
    text = f'name = "maze-pairs"\n{head}{homes}[[starts]]\nposition = [3.5, 3.5]\n' + params
    scenario = parse_scenario(text, "<maze pairs>", base=map_base)
    net = wavewarp.build(scenario, device="cpu")
    return arena, geodesic, net, pairs


def check_random_pairs(maze):
    arena, geodesic, net, pairs = maze
    reachable, ratios, outside, r = 0, [], [], []
    fields = reference(arena, [t for t, _ in pairs], net.spacing).per_target  # one raster graph for all
    for (target, starts), field in zip(pairs, fields):
        plan = net.plan(targets=[target], starts=starts)
        r.append(first_spike_r(Reference([field], field), net.positions.astype(float), plan.first_spike_ms))
        for s, outcome, path in zip(starts, plan.outcomes, plan.trajectories):
            g = geodesic.distance(s, target)
            if not np.isfinite(g):
                assert outcome == "unreachable", (s, target)
                continue
            reachable += 1
            assert outcome == "reached", (s, target, outcome)
            length = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
            ratios.append(length / g)
            outside.append(np.mean(distance_outside(arena, path) > 0.5 * arena.resolution))
    print(f"\nmaze pairs: {len(net.positions)} cells, {reachable} reachable, path / geodesic max {max(ratios):.3f} "
          f"mean {np.mean(ratios):.3f}, samples outside free space max {max(outside):.2%}, "
          f"first-spike r {min(r):.4f}-{max(r):.4f}")
    assert reachable == TARGETS * (STARTS_PER_TARGET - 1) and len(pairs) * STARTS_PER_TARGET >= 20
    assert max(ratios) <= 1.15
    assert max(outside) < 0.02
    assert min(r) >= 0.99


def test_random_pairs_on_the_maze(tmp_path):
    check_random_pairs(explored_maze("small", tmp_path))


@pytest.mark.long
def test_random_pairs_on_the_built_in_maze(tmp_path):
    check_random_pairs(explored_maze("built-in", tmp_path))
