"""Batched navigation: every start in one launch gives each start the trajectory it gets alone.

Noise is on (as navigation has it by default), and a trial's noise is keyed to its own key and
step count, so neither the batch slot nor the other trials may change anything."""

import numpy as np
import pytest

from wavewarp.world.arena import Arena
from wavewarp.world.cells import place_cells
from wavewarp.phases.explore import knn_connectivity
from wavewarp.phases.navigate import Navigator
from wavewarp.model.params import ModelParameters
from wavewarp.model.sheet import Sheet
from wavewarp.phases.wave import run_wave

from conftest import DEVICES

ARENA = Arena.from_lists([[[0, 0], [1, 0], [1, 0.3], [0.3, 0.3], [0.3, 0.8], [0, 0.8]]])
TARGET = np.array([[0.15, 0.7]])
STARTS = np.array([[0.9, 0.15], [0.6, 0.2], [0.15, 0.2]])


@pytest.fixture(scope="module", params=DEVICES)
def navigator(request):
    params = ModelParameters().replace(cells={"cell_count": 400}, navigate={"time_limit": 1200.0})
    assert params.navigate.noise
    cells = place_cells(ARENA, params.cells, np.random.default_rng(4))
    sheet = Sheet(cells.positions, params, request.param, 4, cells.spacing)
    pre = knn_connectivity(ARENA, cells, params.synapse.inputs_per_cell).pre
    sheet.set_synapses(pre, np.where(pre >= 0, params.synapse.weight, 0.0))
    run_wave(sheet, cells, TARGET, params)
    return Navigator(sheet, ARENA, cells, TARGET, params)


def test_batched_trials_equal_single_trials(navigator):
    batch = navigator.run_batch(STARTS, keys=[0, 1, 2])
    alone = [navigator.run(s, key=k) for k, s in enumerate(STARTS)]
    assert sum(t.reached_target is not None for t in batch) >= 2  # guard: real trials, not timeouts
    for b, a in zip(batch, alone):
        assert b.reached_target == a.reached_target
        assert b.time_ms == a.time_ms
        assert b.spike_count == a.spike_count
        np.testing.assert_array_equal(b.trajectory, a.trajectory)


def test_a_trial_does_not_depend_on_its_slot(navigator):
    forward = navigator.run_batch(STARTS, keys=[0, 1, 2])
    backward = navigator.run_batch(STARTS[::-1], keys=[2, 1, 0])
    for f, b in zip(forward, backward[::-1]):
        np.testing.assert_array_equal(f.trajectory, b.trajectory)


def test_the_noise_key_matters(navigator):
    """Guard: two keys give different trajectories, so the equalities above are not vacuous."""
    a = navigator.run(STARTS[0], key=0)
    b = navigator.run(STARTS[0], key=7)
    assert len(a.trajectory) != len(b.trajectory) or not np.array_equal(a.trajectory, b.trajectory)
