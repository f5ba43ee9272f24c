"""The paper's two environments in one network (Fig. 7-8): a wave in each, navigation in each,
and what the other environment's synapses change. One network, explored once for the module."""

import numpy as np
import pytest

from wavewarp.reference.evaluation import plan_svf_angle, score_path
from wavewarp.reference.geodesic import geodesic_field
from wavewarp.planner import Planner
from wavewarp.world.scenario import load_scenario

SCENARIO = load_scenario("two-environments")


@pytest.fixture(scope="module")
def planner():
    p = Planner(SCENARIO)
    p.explore()
    return p


@pytest.fixture(scope="module")
def result(planner):
    return planner.plan()


def test_the_scenario_is_the_papers_two_environments():
    assert SCENARIO.environment_names == ["A", "infinity"]
    assert 2000 <= SCENARIO.params.cells.cell_count <= 4000
    assert all(len(e.targets) == 1 and len(e.starts) == 3 for e in SCENARIO.environments)


def test_every_start_of_each_environment_reaches_its_target_within_1_2_geodesics(result):
    assert [p.environment for p in result.plans] == ["A", "infinity"]
    assert [t.environment for t in result.trials] == ["A"] * 3 + ["infinity"] * 3
    for plan in result.plans:
        sc = plan.scenario
        for o in plan.trials:
            assert o.outcome == "reached", (plan.environment, o.trial.start)
            score = score_path(sc.arena, o.trial.trajectory, sc.target_positions[o.trial.reached_target])
            assert score.length_ratio <= 1.2, (plan.environment, o.trial.start, score.length_ratio)


def test_the_svf_points_to_the_target_in_the_active_environment(result):
    for plan in result.plans:
        field = geodesic_field(plan.scenario.arena, plan.scenario.target_positions)
        # the field of the synapses learnt in this environment, and Eq. 9 over every synapse
        for vectors in (plan.svf_own_synapses[plan.environment], plan.svf):
            assert plan_svf_angle(plan, vectors, field=field) <= 25.0, plan.environment
        assert plan.svf_coherence[plan.environment] >= 0.8
        assert plan.svf_coherence_own_synapses[plan.environment] >= 0.8


def test_the_svf_looks_random_in_the_inactive_environment(result):
    """Fig. 7B right: the same synapse changes drawn at the centres of the other environment have
    no order there (random directions give ~0.3), over every synapse (Eq. 9 as summary.json's
    svf_coherence has it) and over that environment's own synapses."""
    for plan in result.plans:
        for fields in (plan.svf_coherence, plan.svf_coherence_own_synapses):
            for name, coherence in fields.items():
                if name != plan.environment:
                    assert coherence <= 0.4, (plan.environment, name, coherence)


def test_without_noise_the_wave_fires_every_reachable_cell_of_its_environment_once(planner):
    base = planner.params
    planner.set_parameters(base.replace(wave={"noise": False}))
    waves = {}
    try:
        for name in SCENARIO.environment_names:
            planner.use_environment(name)
            waves[name] = planner.wave()
    finally:
        planner.set_parameters(base)
        planner.use_environment(0)
    for k, (name, wave) in enumerate(waves.items()):
        reachable = (planner.exploration.inputs_in(k) >= 0).any(axis=1)
        assert reachable.mean() > 0.99
        # the other environment's synapses make no cell fire twice, and leave none silent, not
        # even the corner cells with 16-31 partners (the median cell has 51-56)
        assert np.all(wave.spike_total[reachable] == 1), (name, np.bincount(wave.spike_total[reachable]))
