"""The paper's two mazes, end to end on the real pipeline (spiking exploration, spiking wave,
spike-driven navigation) with the default noise, scored against an independent geodesic
reference.

The two-bifurcation maze runs here at the default 4000 cells rather than its scenario's 6000
(which it sets for the SVF's margin under issue 15's 10 deg): at its seed 4000 cells meet every
bound of this module (SVF median 9.75 deg, 12.6 at walls, worst path 1.023) in about half the
time; 3000 cells no longer do (SVF median 10.4 deg). The scenario as it is, 6000 cells, is the
`long` twin, two-bifurcation-6000.
"""

import dataclasses

import numpy as np
import pytest

from wavewarp.reference.accuracy import plan_accuracy
from wavewarp.reference.evaluation import score_path, score_wave
from wavewarp.reference.geodesic import geodesic_field
from wavewarp.planner import Planner
from wavewarp.world.scenario import load_scenario

MAZES = ["t-maze", "two-bifurcation", pytest.param("two-bifurcation-6000", marks=pytest.mark.long)]
CELLS = {"two-bifurcation": 4000}
"""Cell counts that differ from the scenario's (see the module's docstring)."""


@pytest.fixture(scope="module", params=MAZES)
def run(request):
    scenario = load_scenario(request.param.removesuffix("-6000"))
    if request.param in CELLS:
        scenario = dataclasses.replace(scenario, params=scenario.params.replace(
            cells={"cell_count": CELLS[request.param]}))
    planner = Planner(scenario, device="cpu")
    result = planner.run()
    field = geodesic_field(scenario.arena, scenario.target_positions)
    return scenario, planner, result, field


def test_noisy_front_reaches_the_sheet_from_the_target_alone(run):
    """The default wave is noisy (i_ns on): still >= 95 % of the cells fire in the front, and no
    cluster of noise spikes starts a front of its own."""
    scenario, planner, result, _ = run
    assert scenario.params.wave.noise is True and scenario.params.neuron.noise_std > 0
    assert result.wave.fired_fraction >= 0.95
    assert result.front.extra_sources == 0 and not result.front.extinct.any()


def test_noise_free_wave_fires_every_cell_exactly_once(run):
    """A perfect wave needs noise off, so this test switches it off explicitly."""
    scenario, planner, _, _ = run
    planner.set_parameters(scenario.params.replace(wave={"noise": False}))
    try:
        wave = planner.wave()
    finally:
        planner.set_parameters(scenario.params)
    # both mazes are one connected region, so every cell is reachable from the target
    assert np.all(wave.spike_total == 1), np.bincount(wave.spike_total)


def test_first_spike_time_follows_geodesic_distance(run):
    _, planner, result, field = run
    s = score_wave(planner.cells.positions, result.wave.first_spike_ms, result.wave.spike_total, result.svf, field,
                   6 * planner.cells.spacing)
    assert s.pearson_r >= 0.98


def test_svf_points_along_the_geodesic_towards_the_target(run):
    _, planner, result, field = run
    s = score_wave(planner.cells.positions, result.wave.first_spike_ms, result.wave.spike_total, result.svf, field,
                   6 * planner.cells.spacing)
    assert s.angle_median <= 20.0


def test_navigation_reaches_the_target_by_a_short_path(run):
    scenario, planner, result, field = run
    assert len(result.trials) >= 5
    for t in result.trials:
        assert t.outcome == "reached"
        assert t.trial.reached_target == 0
        score = score_path(scenario.arena, t.trial.trajectory, scenario.target_positions[0], field)
        assert score.length_ratio <= 1.15, (t.trial.start, score)
        assert score.outside <= 0.5 * planner.cells.spacing


def test_accuracy_against_issue_15s_targets(run):
    """Issue 15's targets on the paper's mazes: the SVF within 10 deg of the geodesic direction
    over the sheet and 20 deg within 2 spacings of walls (medians), r >= 0.99, and paths short
    (<= 1.05 x the geodesic here). The scenarios give 8.7 and 9.1 deg over the sheet, 12.4 and
    13.7 at walls, and worst paths of 1.016 and 1.026 (T-maze; two-bifurcation maze at its 6000
    cells, where the default 4000 gave 9.75, 12.6 and 1.023)."""
    _, _, result, _ = run
    acc = plan_accuracy(result)
    assert acc["svf_angle_wall_median_deg"] <= 20.0
    assert acc["svf_angle_median_deg"] <= 10.0
    assert acc["first_spike_r"] >= 0.99
    assert max(acc["path_ratio"]) <= 1.05


def test_two_bifurcation_agent_takes_the_upper_branch(run):
    scenario, _, result, _ = run
    if scenario.name != "two-bifurcation":
        pytest.skip("only for the two-bifurcation maze")
    for t in result.trials:
        y = t.trial.trajectory[:, 1]
        assert y.max() > 0.74, "never entered the upper corridor"
        assert y.min() > 0.26, "entered the lower corridor"
