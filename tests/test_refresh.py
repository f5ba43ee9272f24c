"""Forgetting and refresh: Eq. 7's decay relaxes the shared weights towards the explored ones in
every trial of a batch alike, and `navigate.refresh_every` sends a new wave from the same
targets at its period, which makes the faded field anew."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from wavewarp.outputs.run_dir import summary_dict
from wavewarp.phases.navigate import navigate
from wavewarp.planner import Planner
from wavewarp.world.scenario import load_scenario

from conftest import DEVICES

TINY = Path(__file__).parent / "data" / "tiny.toml"


def tiny(device, **navigate):
    sc = load_scenario(TINY)
    p = sc.params.replace(explore={"connectivity": "knn"}, stdp={"decay": -0.002},
                          navigate={"time_limit": 1500.0, "time_per_spacing": 0.0, **navigate})
    planner = Planner(dataclasses.replace(sc, params=p), device=device)
    planner.explore()
    return planner


@pytest.mark.parametrize("device", DEVICES)
def test_forgetting_acts_on_every_trial_of_a_batch_alike(device):
    """Two trials with the same key in one batch see the same weights decay: their currents
    follow the shared weights alike, so they are the same trial twice."""
    planner = tiny(device)
    planner.wave()
    start = planner.scenario.starts[0]
    before = planner.sheet.weights()
    a, b = navigate(planner.sheet, planner.scenario.arena, planner.cells, planner.scenario.target_positions,
                    planner.params, [start, start], keys=[0, 0]).trials
    np.testing.assert_array_equal(a.trajectory, b.trajectory)
    assert a.spike_count == b.spike_count > 0
    after = planner.sheet.weights()
    explored = planner.sheet.network.synapses.w_explored.numpy().reshape(after.shape)
    assert np.abs(after - explored).sum() < 0.5 * np.abs(before - explored).sum()  # guard: it faded


def test_a_refresh_sends_a_wave_at_its_period_and_makes_the_field_anew():
    planner = tiny("cpu", refresh_every=300.0, time_limit=1000.0)
    plan = planner.plan_active()
    trials = plan.trials
    last = max(t.trial.time_ms for t in trials)
    assert len(plan.changes) == int(min(last, 999.9) // 300.0) >= 1
    for k, r in enumerate(plan.changes):
        assert r.change is None and r.time_ms == pytest.approx(300.0 * (k + 1))
        assert r.wave_result.fired_fraction > 0.9 and r.wave_ms > 0
    d = summary_dict(plan)
    assert [c["kind"] for c in d["changes"]] == ["refresh"] * len(plan.changes)
    # what is left of the field at the end: more with the refresh than without
    explored = planner.sheet.network.synapses.w_explored.numpy()
    with_refresh = np.abs(planner.sheet.network.synapses.w.numpy() - explored).sum()
    planner.set_parameters(planner.params.replace(navigate={"refresh_every": 0.0}))
    plain = planner.plan_active()
    assert not plain.changes
    without = np.abs(planner.sheet.network.synapses.w.numpy() - explored).sum()
    assert with_refresh > 2 * without


def test_refresh_waves_go_on_for_as_long_as_the_trials_do():
    """A far start's trials run past navigate.time_limit (navigate.time_per_spacing): the
    refreshes follow the limit the trials get, not the shorter one the scenario wrote."""
    from types import SimpleNamespace

    from wavewarp.model.params import ModelParameters
    from wavewarp.replanning import Replanning

    params = ModelParameters().replace(navigate={"refresh_every": 1000.0, "time_limit": 3000.0})
    planner = SimpleNamespace(params=params, scenario=SimpleNamespace(changes=()))
    every = int(round(1000.0 / params.neuron.dt))
    assert [e.trial_step for e in Replanning(planner, [0]).events(3000.0)] == [every, 2 * every, 3 * every]
    assert len(Replanning(planner, [0]).events(7500.0)) == 7
