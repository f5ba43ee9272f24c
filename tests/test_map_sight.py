"""Walls are real for the animal: with the sensory drive gated by line of sight, exploration
learns no synapse through a thin wall; without the gate it learns many. A synapse runs through
the wall when the way round between its cells is much longer than the straight line."""

import numpy as np
import pytest

from wavewarp.reference.grid_reference import GridGeodesic, segments_free
from wavewarp.world.maps import write_movingai
from wavewarp.planner import Planner
from wavewarp.world.scenario import load_scenario

# two rooms under one 1-cell wall, joined by a door at the right end
ROWS = ["@@@@@@@@@@@@@@", "@............@", "@............@", "@............@", "@@@@@@@@@@@..@",
        "@............@", "@............@", "@............@", "@@@@@@@@@@@@@@"]


@pytest.fixture(scope="module")
def scenario(tmp_path_factory):
    # jitter 0.25 spacings: with the default's more regular grid no centre lies close enough to
    # the wall for a synapse through it even without the gate, and the test would show nothing
    folder = tmp_path_factory.mktemp("sight")
    write_movingai(folder / "rooms.map", np.array([[c == "." for c in r] for r in ROWS]))
    (folder / "s.toml").write_text('name = "rooms"\nseed = 2\n[arena]\nmap = "rooms.map"\n'
                                   "[[targets]]\nposition = [1.5, 7.5]\n[[starts]]\nposition = [1.5, 1.5]\n"
                                   "[cells]\nper_map_cell = 4.0\njitter = 0.25\n[explore]\ncoverage = 8.0\nmax_coverage = 8.0\n")
    return load_scenario(folder / "s.toml")


def through_walls(scenario, gate: bool) -> tuple[int, int]:
    planner = Planner(scenario)
    if not gate:
        planner.sheet.network.sight = None
    ex = planner.explore()
    post, slot = np.nonzero(ex.pre >= 0)
    pre = ex.pre[post, slot]
    pos = planner.cells.positions.astype(float)
    a = scenario.arena
    seen = segments_free(a.mask, (pos[pre] - a.origin) / a.resolution, (pos[post] - a.origin) / a.resolution)
    geodesic = GridGeodesic(a)
    hidden = np.flatnonzero(~seen)
    way_round = np.array([geodesic.distance(pos[pre[k]], pos[post[k]]) for k in hidden])
    straight = np.linalg.norm(pos[pre[hidden]] - pos[post[hidden]], axis=1)
    return int(np.sum(way_round > 2.0 * straight + 1.0)), len(pre)


def test_no_synapse_through_a_wall(scenario):
    gated, total = through_walls(scenario, gate=True)
    open_, _ = through_walls(scenario, gate=False)
    assert total > 3000
    assert open_ >= 10  # without the gate the wall is no wall for the fields (partner_reach alone leaves ~20)
    assert gated == 0
