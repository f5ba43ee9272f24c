"""Exploration of several environments into one network: every cell keeps partners of each
environment (or the strongest of all), and those of environment k are its neighbours there."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from wavewarp.phases.explore_environments import choose_partners
from wavewarp.planner import Planner
from wavewarp.world.scenario import parse_scenario

TWO = parse_scenario((Path(__file__).parent / "data" / "two-rooms-envs.toml").read_text()
                     + "[cells]\ncell_count = 400\n[synapse]\ninputs_per_cell = 30\n")
"""400 cells with m = 30 of each environment: the several-environment defaults' 64 are more
co-active partners than a cell of so small a sheet finds (a median of 50)."""


def pairs(*rows):
    lo, hi, v = (np.array(c, dtype=float) for c in zip(*rows))
    return lo.astype(np.int64), hi.astype(np.int64), v


def test_partners_per_environment_keep_m_of_each():
    a = pairs((0, 1, 5.0), (0, 2, 4.0), (1, 2, 1.0))
    b = pairs((0, 3, 9.0), (1, 3, 2.0))
    pre, potential, env = choose_partners([a, b], 4, 1, "per_environment")
    assert pre.shape == (4, 2)
    assert pre[0].tolist() == [1, 3] and env[0].tolist() == [0, 1]
    assert pre[3].tolist() == [-1, 0] and env[3].tolist() == [-1, 1]
    assert potential[0].tolist() == [5.0, 9.0]


def test_partners_overall_sum_the_environments_and_keep_m():
    a = pairs((0, 1, 5.0), (0, 2, 4.0))
    b = pairs((0, 2, 3.0), (0, 3, 6.0))
    pre, potential, env = choose_partners([a, b], 4, 2, "overall")
    assert pre.shape == (4, 2)
    assert pre[0].tolist() == [2, 3] and potential[0].tolist() == [7.0, 6.0]  # 4 + 3 beats 6 and 5
    assert env[0].tolist() == [0, 1]  # the pair (0, 2) owes more to the first environment


@pytest.fixture(scope="module")
def explored():
    planner = Planner(TWO)
    return planner, planner.explore()


def test_each_environment_is_explored_and_its_inputs_are_neighbours_there(explored):
    planner, ex = explored
    m = TWO.params.synapse.inputs_per_cell
    assert ex.pre.shape == (400, 2 * m) and ex.silent_cells == 0
    post = np.repeat(np.arange(400), 2 * m).reshape(ex.pre.shape)
    for k, cells in enumerate(planner.layouts):
        mine = ex.environment == k
        count = mine.sum(axis=1)  # every cell has partners in both; cells at walls and corners
        assert count.min() >= 4 and np.median(count) == m  # are active with fewer
        d = np.linalg.norm(cells.positions[post[mine]] - cells.positions[ex.pre[mine]], axis=1) / cells.spacing
        other = planner.layouts[1 - k]
        far = np.linalg.norm(other.positions[post[mine]] - other.positions[ex.pre[mine]], axis=1) / other.spacing
        assert np.median(d) < 3.5 and np.median(far) > 3 * np.median(d)  # 400 cells: random pairs ~10 h apart


def test_one_network_holds_the_synapses_of_all_environments(explored):
    planner, ex = explored
    assert planner.sheet.network.synapse_count == int((ex.pre >= 0).sum())
    assert planner.sheet.network.environment_count == 2


def test_overall_keeps_m_slots_in_all():
    sc = dataclasses.replace(TWO, params=TWO.params.replace(explore={"partners": "overall", "connectivity": "knn"}))
    planner = Planner(sc)
    ex = planner.explore()
    m = sc.params.synapse.inputs_per_cell
    assert ex.pre.shape == (400, m)
    share = [(ex.environment == k).sum() / (ex.pre >= 0).sum() for k in range(2)]
    assert 0.3 < share[0] < 0.7  # the nearest of both environments, about half each


def test_a_wave_and_its_trials_run_in_the_environment_chosen(explored):
    planner, ex = explored
    planner.use_environment("B")
    b = planner.layouts[1]
    np.testing.assert_array_equal(planner.sheet.network.cell_position.numpy(), b.positions)
    assert planner.sheet.network.spacing == b.spacing
    result = planner.plan("B")
    target = TWO.environments[1].target_positions[0]
    sources = result.wave.source_cells[0]
    # the exciters drive the cells whose centres in B lie near B's target
    assert np.linalg.norm(b.positions[sources] - target, axis=1).max() <= 2.5 * b.spacing + 1e-6
    assert result.environment == "B" and [t.environment for t in result.trials] == ["B", "B"]
    assert [t.trial.start.tolist() for t in result.trials] == [s.tolist() for s in TWO.environments[1].starts]
    assert set(result.svf_by_environment) == {"A", "B"} and set(result.svf_coherence) == {"A", "B"}
    planner.use_environment(0)
    np.testing.assert_array_equal(planner.sheet.network.cell_position.numpy(), planner.layouts[0].positions)
