"""Several targets (paper Fig. 4): one wave from all of them splits the sheet into basins,
and rewards move the basins' boundaries."""

import dataclasses

import numpy as np
import pytest

from wavewarp.phases.basins import label_basins, reward_delays
from wavewarp.reference.evaluation import expected_basins, score_path
from wavewarp.reference.geodesic import geodesic_field
from wavewarp.planner import Planner
from wavewarp.world.scenario import load_scenario
from wavewarp.phases.wave import WaveResult


CELLS = {"rewards": 1500}
"""Cell counts that differ from the scenario's: the rewards hall (2.0 x 0.4) at 1500 cells is still
about 17 spacings across, and meets this module's bounds there (basins 0.977 against 0.95, every
start to its best target, paths well inside 1.15 x the geodesic) in a fifth of the time. The
scenario's own 4000 cells are the `long` twin, rewards-4000."""


@pytest.fixture(scope="module", params=["three-targets", "rewards", pytest.param("rewards-4000", marks=pytest.mark.long)])
def run(request):
    scenario = load_scenario(request.param.removesuffix("-4000"))
    if request.param in CELLS:
        scenario = dataclasses.replace(scenario, params=scenario.params.replace(
            cells={"cell_count": CELLS[request.param]}))
    planner = Planner(scenario, device="cpu")
    return scenario, planner, planner.run()


def test_the_wave_still_fires_every_cell_once(run):
    _, _, result = run
    assert np.all(result.wave.spike_total == 1)


def test_basins_match_the_best_target(run):
    scenario, planner, result = run
    want = expected_basins(scenario.arena, planner.cells.positions, scenario.target_positions, scenario.rewards,
                           scenario.params.wave.reward_cost)
    agreement = np.mean(result.basin == want)
    assert agreement >= (0.97 if np.ptp(scenario.rewards) == 0 else 0.95)


def test_each_start_goes_to_its_best_target_by_a_short_path(run):
    scenario, _, result = run
    targets = scenario.target_positions
    head_start = (scenario.rewards.max() - scenario.rewards) / scenario.params.wave.reward_cost
    fields = [geodesic_field(scenario.arena, t[None]) for t in targets]
    for t in result.trials:
        value = [f.at(t.trial.start[None])[0] + h for f, h in zip(fields, head_start)]
        best = int(np.argmin(value))
        assert t.trial.reached_target == best, (t.trial.start, value)
        score = score_path(scenario.arena, t.trial.trajectory, targets[best], fields[best])
        assert score.length_ratio <= 1.15


def test_a_reward_pulls_a_start_past_the_nearer_target(run):
    scenario, _, result = run
    if scenario.name != "rewards":
        pytest.skip("only for the rewards scenario")
    start = result.trials[0].trial.start
    d = [geodesic_field(scenario.arena, t[None]).at(start[None])[0] for t in scenario.target_positions]
    low = int(np.argmin(scenario.rewards))
    assert np.argmin(d) == low  # nearer to the poorer target...
    assert result.trials[0].trial.reached_target == int(np.argmax(scenario.rewards))  # ...but goes to the richer


def test_reward_delays_are_quantised_steps():
    d = reward_delays(np.array([1.0, 0.4, 1.0]), cost=1.0, speed=0.0087, dt=0.2)
    assert d[0] == 0.0 and d[2] == 0.0
    assert d[1] == pytest.approx(0.2 * round(0.6 / 0.0087 / 0.2))
    assert np.allclose(d / 0.2, np.round(d / 0.2))


def _wave(first):
    return WaveResult(first_spike_ms=np.asarray(first, float), spike_total=np.ones(len(first), int),
                      weights_before=None, weights_after=None, adaptation=None, duration_ms=0.0,
                      source_cells=[np.array([0]), np.array([5])], start_ms=np.array([0.0, 0.0]), exciter_ms=2.0)


def test_labels_follow_causal_inputs_not_geometry():
    # chains 0 -> 1 -> 2 -> 3 from source A (cell 0) and 5 -> 4 -> 3 from source B (cell 5)
    pre = np.array([[-1, -1], [0, -1], [1, -1], [2, 4], [5, -1], [-1, -1]])
    basin = label_basins(pre, _wave([1.0, 3.0, 5.0, 7.0, 3.0, 1.0]), active_ms=10.0)
    assert basin[[0, 1, 2]].tolist() == [0, 0, 0] and basin[[4, 5]].tolist() == [1, 1]
    assert basin[3] == 1  # one input from each side: the earlier one (B's, at 3 ms) wins the tie
    assert label_basins(pre, _wave([1.0, 2.0, 2.5, 7.0, 3.0, 1.0]), active_ms=10.0)[3] == 0
    # an input that fired longer ago than the active window did not help fire the cell
    assert label_basins(pre, _wave([1.0, 3.0, 5.0, 7.0, 1.5, 1.0]), active_ms=4.0)[3] == 0
    # a cell nobody fired into stays unlabelled
    assert label_basins(pre, _wave([1.0, 3.0, 5.0, 7.0, np.nan, np.nan]), active_ms=10.0)[4] == -1
