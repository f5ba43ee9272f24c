"""Same scenario, seed and device: the same spikes and the same trajectories, bit for bit."""

from pathlib import Path

import numpy as np

from wavewarp.planner import Planner
from wavewarp.world.scenario import load_scenario

TINY = Path(__file__).parent / "data" / "tiny.toml"


def run(seed=None):
    return Planner(load_scenario(TINY), device="cpu", seed=seed).run()


def test_same_seed_same_run():
    a, b = run(), run()
    np.testing.assert_array_equal(a.exploration.pre, b.exploration.pre)
    np.testing.assert_array_equal(a.wave.first_spike_ms, b.wave.first_spike_ms)
    np.testing.assert_array_equal(a.wave.weights_after, b.wave.weights_after)
    for ta, tb in zip(a.trials, b.trials):
        np.testing.assert_array_equal(ta.trial.trajectory, tb.trial.trajectory)


def test_another_seed_another_run():
    a, b = run(1), run(2)
    assert not np.array_equal(a.cells.positions, b.cells.positions)
    assert not np.array_equal(a.trials[0].trial.trajectory, b.trials[0].trial.trajectory)
