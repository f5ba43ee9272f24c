"""The default parameters on arenas generated here (a pillared room, a corridor maze, a square
spiral corridor), scored against the geodesic reference: the planner must not depend on the
built-in mazes."""

import numpy as np
import pytest

from wavewarp.reference.accuracy import plan_accuracy
from wavewarp.world.arena_generators import scenario_text
from wavewarp.reference.generated_arenas import corridor_maze, room_with_pillars, square_spiral
from wavewarp.reference.evaluation import score_path
from wavewarp.reference.geodesic import geodesic_field
from wavewarp.planner import Planner
from wavewarp.world.scenario import parse_scenario

CASES = {
    "pillars": lambda: room_with_pillars(seed=5),
    "corridors": lambda: corridor_maze(seed=3),
    "spiral": lambda: square_spiral(),
}


@pytest.fixture(scope="module", params=sorted(CASES))
def run(request):
    arena, target, starts = CASES[request.param]()
    scenario = parse_scenario(scenario_text(request.param, arena, target, starts, seed=9), request.param)
    planner = Planner(scenario, device="cpu")
    return scenario, planner, planner.run()


def test_wave_and_svf_follow_the_geodesic(run):
    from wavewarp.reference.evaluation import score_wave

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


ACCURACY = {
    # Issue 15's targets: paths <= 1.08 x the geodesic in corridors 8-12 spacings wide (the corridor
    # maze and the spiral) and <= 1.05 x in open rooms; r >= 0.99. What the defaults give here
    # (4000 cells): worst paths corridors 1.035, spiral 1.045, pillars 1.034, all met; SVF medians
    # 9.2, 11.6 and 11.0 deg, at walls 12.3, 14.8 and 17.5. The path bounds are the targets, the
    # SVF bounds those measures with a margin, so the tests hold what was reached
    # (benchmarks/RESULTS.md).
    "corridors": {"path": 1.08, "median": 11.0, "wall": 15.0},
    "spiral": {"path": 1.08, "median": 13.5, "wall": 18.0},
    "pillars": {"path": 1.05, "median": 13.0, "wall": 20.0},
}

def test_accuracy_as_summary_json_reports_it(run):
    scenario, planner, result = run
    bound = ACCURACY[scenario.name]
    acc = plan_accuracy(result)
    assert all(r is not None for r in acc["path_ratio"])  # every start reached
    assert max(acc["path_ratio"]) <= bound["path"], acc["path_ratio"]
    assert acc["first_spike_r"] >= 0.99
    assert acc["svf_angle_median_deg"] <= bound["median"]
    assert acc["svf_angle_wall_median_deg"] <= bound["wall"]
