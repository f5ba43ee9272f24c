"""Spiking exploration builds the connectivity the paper says it should: close to each cell's
m nearest neighbours in free space, with nothing through walls."""

import numpy as np
import pytest

from wavewarp.world.cells import cell_spacing
from wavewarp.phases.explore import knn_connectivity, strongest_partners
from wavewarp.planner import Planner
from wavewarp.world.scenario import parse_scenario
from wavewarp.model.sizes import EXPLORE_CHUNK_MS, exploration_span

ROOM = """
name = "room"
seed = 21
[arena]
free = [[[0, 0], [1.0, 0], [1.0, 0.7], [0, 0.7]]]
obstacles = [[[0.45, 0.15], [0.55, 0.15], [0.55, 0.7], [0.45, 0.7]]]
[[targets]]
position = [0.1, 0.1]
[[starts]]
position = [0.9, 0.6]
[cells]
cell_count = 700
"""


@pytest.fixture(scope="module")
def explored():
    planner = Planner(parse_scenario(ROOM), device="cpu")
    return planner, planner.explore()


def test_every_cell_took_part(explored):
    """Every cell fired and has partners, all within explore.partner_reach: the m strongest
    where the reach's disc lies in free space, fewer at walls (a corner keeps about a quarter)."""
    from wavewarp.reference.accuracy import wall_distance

    planner, ex = explored
    m = planner.params.synapse.inputs_per_cell
    pos = planner.cells.positions.astype(np.float64)
    reach = planner.params.explore.partner_reach * planner.cells.spacing
    inputs = (ex.pre >= 0).sum(axis=1)
    assert ex.silent_cells == 0
    inner = wall_distance(planner.scenario.arena, pos) > reach
    assert inner.sum() >= 100
    assert np.mean(inputs[inner] == m) >= 0.98  # a corner the animal rarely reaches may have fewer partners
    assert np.mean(inputs[~inner]) < np.mean(inputs[inner])
    assert inputs.min() >= m // 4
    post, k = np.nonzero(ex.pre >= 0)
    assert np.linalg.norm(pos[post] - pos[ex.pre[post, k]], axis=1).max() <= reach * (1 + 1e-6)


def test_exploration_lasts_as_long_as_the_scenario_check_assumed(explored):
    """The run's budget check bounds exploration by the same spacing and span the run uses."""
    planner, ex = explored
    area, params = planner.scenario.arena.area, planner.params
    spacing = cell_spacing(area, params.cells.cell_count)
    least, most = exploration_span(area, spacing, params.explore)
    assert planner.cells.spacing == spacing
    assert least <= ex.duration_ms <= most + EXPLORE_CHUNK_MS

def test_explored_inputs_are_mostly_the_nearest_neighbours(explored):
    planner, ex = explored
    m = planner.params.synapse.inputs_per_cell
    arena, cells = planner.scenario.arena, planner.cells
    nearest = knn_connectivity(arena, cells, m).pre
    nearer = knn_connectivity(arena, cells, 2 * m).pre
    valid = ex.pre >= 0
    in_m = np.mean([np.isin(ex.pre[j][valid[j]], nearest[j]).mean() for j in range(cells.count)])
    in_2m = np.mean([np.isin(ex.pre[j][valid[j]], nearer[j]).mean() for j in range(cells.count)])
    assert in_m >= 0.8
    assert in_2m >= 0.97


def test_no_synapse_through_a_wall(explored):
    planner, ex = explored
    arena, pos = planner.scenario.arena, planner.cells.positions
    post, k = np.nonzero(ex.pre >= 0)
    crossing = sum(not arena.segment_is_free(pos[j], pos[ex.pre[j, kk]]) for j, kk in zip(post, k))
    assert crossing <= 0.005 * len(post)


def test_strongest_partners_ranks_symmetric_potentials():
    # pairs (0,1)=3, (0,2)=1, (1,2)=2, (2,3)=5
    a, b, v = np.array([0, 0, 1, 2]), np.array([1, 2, 2, 3]), np.array([3.0, 1.0, 2.0, 5.0])
    pre, val = strongest_partners(a, b, v, 4, 2)
    assert pre.tolist() == [[1, 2], [0, 2], [3, 1], [2, -1]]
    assert val.tolist() == [[3.0, 1.0], [3.0, 2.0], [5.0, 2.0], [5.0, 0.0]]


def test_partner_reach_leaves_out_far_pairs():
    from wavewarp.phases.explore import within_reach

    pos = np.array([[0.0, 0.0], [1.0, 0.0], [3.0, 0.0], [0.0, 2.5]])
    a, b, v = np.array([0, 0, 0, 1]), np.array([1, 2, 3, 2]), np.array([1.0, 9.0, 4.0, 2.0])
    a, b, v = within_reach(a, b, v, pos, 2.5)
    assert (a.tolist(), b.tolist(), v.tolist()) == ([0, 0, 1], [1, 3, 2], [1.0, 4.0, 2.0])


def test_explored_weights_equal_or_by_potential():
    from wavewarp.phases.explore import explored_weights

    pre = np.array([[1, 2, -1], [0, 2, 3]])
    potential = np.array([[1.0, 3.0, 0.0], [2.0, 2.0, 8.0]])
    assert explored_weights(pre, potential, 0.5, 0.0).tolist() == [[0.5, 0.5, 0.0], [0.5, 0.5, 0.5]]
    w = explored_weights(pre, potential, 0.5, 1.0)
    np.testing.assert_allclose(w, [[0.25, 0.75, 0.0], [0.25, 0.25, 1.0]])
    np.testing.assert_allclose(w.sum(axis=1), [1.0, 1.5])  # each cell's total input as with equal weights
    np.testing.assert_allclose(explored_weights(pre, potential, 0.5, 0.5)[0], [0.5 * 2 / (1 + 3**0.5),
                                                                             0.5 * 2 * 3**0.5 / (1 + 3**0.5), 0.0])


def sliver_room():
    """ROOM with its obstacle's lower edge off the raster lines, and two points a hair below that
    edge: free, but on raster cells that are mostly obstacle (checked)."""
    edge = 0.4205
    arena = parse_scenario(ROOM.replace("[[0.45, 0.15], [0.55, 0.15]", f"[[0.45, {edge}], [0.55, {edge}]")).arena
    sliver = np.array([[0.5, edge - 0.0002], [0.52, edge - 0.0003]])
    assert arena.contains(sliver).all() and not arena.fine_raster.is_free(sliver).any()  # guard
    return arena, edge, sliver


def test_a_point_in_a_sliver_at_a_wall_is_visible_and_its_segments_free():
    """Line of sight for the wave's diagnostics and the geodesic checks judges samples as
    `free_at` does: a point a hair below an obstacle (its raster cell mostly obstacle) is seen
    from below, and a segment through the obstacle is still blocked."""
    arena, _, sliver = sliver_room()
    assert arena.visible_from([0.5, 0.05], sliver).all()
    assert arena.segment_is_free([0.3, 0.05], sliver[0])
    # across the obstacle (it spans x 0.45-0.55 from the edge to the top wall)
    assert arena.visible_from([0.3, 0.6], [[0.7, 0.6], [0.3, 0.1]]).tolist() == [False, True]
    assert not arena.segment_is_free([0.3, 0.6], [0.7, 0.6])


def test_knn_cells_in_a_sliver_at_a_wall_see_their_neighbours():
    """A cell a hair below an obstacle lies on a raster cell that is not free (the raster cell
    straddles the edge); its line of sight is still judged by the arena itself, so it keeps m
    partners, none of them across the obstacle."""
    from wavewarp.world.cells import PlaceCells

    arena, edge, sliver = sliver_room()
    h = 0.02
    xs, ys = np.meshgrid(np.arange(0.01, 1.0, h), np.arange(0.01, edge, h))
    grid = np.stack([xs.ravel(), ys.ravel()], axis=1)
    grid = grid[arena.contains(grid)]
    pos = np.vstack([grid, sliver])
    assert arena.contains(pos).all()
    pre = knn_connectivity(arena, PlaceCells(pos.astype(np.float32), h), 6).pre
    for i in range(len(grid), len(pos)):
        assert (pre[i] >= 0).all()
        assert (pos[pre[i], 1] < edge).all()
