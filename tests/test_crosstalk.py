"""Crosstalk spikes against a brute-force count over every pair of spikes."""

import numpy as np
import pytest

from wavewarp.phases.crosstalk import crosstalk_spikes


def brute_force(positions, cell, ms, spacing, radius=5.0, window=2.0):
    xy = positions[cell]
    lone = 0
    for s in range(len(cell)):
        near = ((cell != cell[s]) & (np.abs(ms - ms[s]) <= window)
                & (np.sum((xy - xy[s]) ** 2, axis=1) <= (radius * spacing) ** 2))
        lone += not near.any()
    return lone


@pytest.mark.parametrize("seed, spikes", [(0, 1), (1, 7), (2, 300), (3, 2000)])
def test_the_count_is_that_of_every_pair(seed, spikes):
    """Dense and sparse spikes alike, repeated spikes of one cell included (they never count as
    another cell), and crowds larger than the first query's 8 neighbours."""
    rng = np.random.default_rng(seed)
    positions = rng.uniform(0, 1, (400, 2))
    cell = rng.integers(0, 400, spikes)
    cell[: spikes // 4] = cell[0]  # one cell firing often, close in time
    ms = rng.uniform(0, 40 if spikes > 100 else 400, spikes)
    expected = brute_force(positions, cell, ms, 0.02)
    assert crosstalk_spikes(positions, cell, ms, 0.02) == expected
    if spikes > 100:
        assert 0 < expected < spikes  # both kinds present, so the test can tell them apart


def test_spikes_at_the_edge_of_the_window_and_the_disc_are_near():
    """A lattice front whose neighbours fire exactly 2 ms apart, and pairs exactly 5 spacings
    apart: both edges belong to the neighbourhood, as in the brute-force count."""
    side = 30
    positions = np.stack(np.meshgrid(np.arange(side), np.arange(side)), -1).reshape(-1, 2).astype(float)
    cell = np.arange(len(positions))
    ms = np.linalg.norm(positions, axis=1) * 2.0
    assert crosstalk_spikes(positions, cell, ms, 1.0) == brute_force(positions, cell, ms, 1.0) == 0
    pair = np.array([[0.0, 0.0], [5.0, 0.0], [50.0, 0.0]])
    assert crosstalk_spikes(pair, np.arange(3), np.zeros(3), 1.0) == brute_force(pair, np.arange(3), np.zeros(3), 1.0) == 1
