"""The default parameters on arenas generated here (pillared rooms, corridor mazes), scored
against the geodesic reference: the planner must not depend on the built-in mazes."""

import numpy as np
import pytest

from wavewarp.arena_generators import corridor_maze, room_with_pillars, scenario_text
from wavewarp.evaluation import score_path
from wavewarp.geodesic import geodesic_field
from wavewarp.planner import Planner
from wavewarp.scenario import parse_scenario

CASES = {
    "pillars": lambda: room_with_pillars(seed=5),
    "corridors": lambda: corridor_maze(seed=3),
}


@pytest.fixture(scope="module", params=sorted(CASES))
def run(request):
    arena, target, starts = CASES[request.param]()
    scenario = parse_scenario(scenario_text(request.param, arena, target, starts, seed=9), request.param)
    planner = Planner(scenario, device="cpu")
    return scenario, planner, planner.run()


def test_wave_and_svf_follow_the_geodesic(run):
    from wavewarp.evaluation import score_wave

    scenario, planner, result = run
    field = geodesic_field(scenario.arena, scenario.target_positions)
    s = score_wave(planner.cells.positions, result.wave.first_spike_ms, result.wave.spike_total, result.svf, field,
                   6 * planner.cells.spacing)
    # the default wave is noisy: >= 95 % of the cells fire in the front, none from a noise cluster
    assert s.fired_fraction >= 0.95 and result.front.extra_sources == 0
    assert s.pearson_r >= 0.98
    assert s.angle_median <= 20.0


def test_every_start_reaches_the_target_by_a_short_path(run):
    scenario, planner, result = run
    field = geodesic_field(scenario.arena, scenario.target_positions)
    for t in result.trials:
        assert t.outcome == "reached", t.trial.start
        score = score_path(scenario.arena, t.trial.trajectory, scenario.target_positions[0], field)
        assert score.length_ratio <= 1.15, (t.trial.start, score.length_ratio)
        assert score.outside <= 0.5 * planner.cells.spacing
