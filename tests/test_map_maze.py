"""Planning on the built-in small maze against the exact any-angle geodesic: random start/target
pairs, every reachable one reached on a path at most 1.15 x the geodesic that stays in free
space, and pairs in the sealed-off component reported unreachable. Each wave's first spikes
follow the geodesic distance from its target (r >= 0.99) round the maze's many bends.

One network is explored once; the pairs share their targets, so each plan is one wave and one
batch of trials.
"""

import numpy as np
import pytest

import wavewarp
from wavewarp.reference.accuracy import Reference, first_spike_r, reference
from wavewarp.reference.grid_reference import GridGeodesic, distance_outside
from wavewarp.world.scenario import builtin_folder, parse_scenario

TARGETS = 5
STARTS_PER_TARGET = 4  # three in the target's component, one in the sealed one
SEALED = [20.5, 5.5]  # a point of the maze's sealed-off block


def free_points(arena, rng, count, region):
    """`count` random cell centres of the map's free cells in `region`."""
    rows, cols = np.nonzero(arena.grid.free)
    pts = np.stack([cols + 0.5, arena.grid.free.shape[0] - 1 - rows + 0.5], axis=1) * arena.resolution + arena.origin
    pts = pts[arena.region_of(pts) == region]
    return pts[rng.choice(len(pts), size=count, replace=False)]


@pytest.fixture(scope="module")
def maze():
    base = parse_scenario((builtin_folder() / "maze-small.toml").read_text(), "<built-in maze-small>",
                          base=builtin_folder())
    arena = base.arena
    main, sealed = arena.region_of(base.target_positions)[0], arena.region_of([SEALED])[0]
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
    homes = "".join(f"[[targets]]\nposition = [{t[0]}, {t[1]}]\n" for t in [*targets, SEALED])
    text = (f'name = "maze-pairs"\nseed = 3\n[arena]\nmap = "maps/maze-small.map"\n{homes}'
            "[[starts]]\nposition = [3.5, 3.5]\n" + base.text[base.text.index("[cells]"):])
    scenario = parse_scenario(text, "<maze pairs>", base=builtin_folder())
    net = wavewarp.build(scenario, device="cpu")
    return arena, geodesic, net, pairs


def test_random_pairs_on_the_maze(maze):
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
    print(f"\nmaze pairs: {reachable} reachable, path / geodesic max {max(ratios):.3f} mean {np.mean(ratios):.3f}, "
          f"samples outside free space max {max(outside):.2%}, first-spike r {min(r):.4f}-{max(r):.4f}")
    assert reachable == TARGETS * (STARTS_PER_TARGET - 1) and len(pairs) * STARTS_PER_TARGET >= 20
    assert max(ratios) <= 1.15
    assert max(outside) < 0.02
    assert min(r) >= 0.99
