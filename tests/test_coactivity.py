"""Exploration's co-activity table on forced spike trains against a float64 reference.

Every unordered pair of spikes of two different cells at most `window` steps apart adds
exp(-lag dt / tau_e) (lag in whole steps) to the pair's potential, in fixed point with 2^32
units per 1.0. The reference rounds each term from float64, so the table must match it exactly,
on every device: nothing in the sum may depend on the device's exp or on thread order.
"""

import itertools

import numpy as np
import pytest

from sheet_helpers import SpikeRecorder, make_params, make_sheet, quiet_phase, random_trains, run_forced, schedule_from_trains
from wavewarp.phases.explore import new_pair_table, read_pairs
from wavewarp.model.sizes import pair_window_steps
from wavewarp.model.stepper import Coactivity

N_CELLS = 7


def reference_potentials(trains: list[list[int]], window: int, dt: float, tau: float) -> dict[tuple[int, int], int]:
    events = [(c, s) for c, t in enumerate(trains) for s in t]
    out: dict[tuple[int, int], int] = {}
    for (i, si), (j, sj) in itertools.combinations(events, 2):
        lag = abs(si - sj)
        if i != j and lag <= window:
            key = (min(i, j), max(i, j))
            out[key] = out.get(key, 0) + int(np.rint(np.exp(-lag * dt / tau) * 2.0**32))
    return out


@pytest.mark.parametrize("seed", [0, 1])
def test_pair_potentials_match_the_float64_pair_sum(device, seed):
    """Over more steps than the spike log's ring holds, after an earlier phase whose spikes must
    not pair with this one's."""
    params = make_params()
    dt, tau = params.neuron.dt, params.explore.pair_tau
    window = pair_window_steps(params)
    rng = np.random.default_rng(seed)
    before, n_steps = 100, 1200
    # trains as dense as the refractory period allows, so that pairs fall at every lag of the
    # window; cells 0-2 also fire together once (same-step pairs)
    trains = random_trains(rng, N_CELLS, before + n_steps, rate=0.08, min_gap=12)
    together = before + n_steps // 2
    for c in (0, 1, 2):
        trains[c] = sorted({x for x in trains[c] if abs(x - together) >= 12} | {together})
    sheet = make_sheet(N_CELLS, params, device)
    assert sheet.state.log.ring_steps < n_steps  # guard: the ring wraps during the phase
    rec = SpikeRecorder(sheet)
    schedule = schedule_from_trains(trains)
    sheet.begin_phase(quiet_phase(transmit=False))  # the earlier phase: no pair table
    run_forced(sheet, schedule, before)
    table = new_pair_table(sheet.device, N_CELLS)
    sheet.begin_phase(quiet_phase(polarity=1.0, transmit=False),
                      coactivity=Coactivity.of(table, window, dt, tau, sheet.device))
    run_forced(sheet, schedule, n_steps)
    assert rec.trains(N_CELLS) == trains, "forced spikes did not happen exactly as scheduled"
    lo, hi, value = read_pairs(table, N_CELLS)
    got = {(int(a), int(b)): int(v) for a, b, v in zip(lo, hi, np.rint(value * 2.0**32).astype(np.int64))}
    want = reference_potentials([[s for s in t if s >= before] for t in trains], window, dt, tau)
    assert len(want) == N_CELLS * (N_CELLS - 1) // 2  # every pair met
    assert got == want


def test_a_table_of_the_wrong_length_is_refused():
    params = make_params()
    window = pair_window_steps(params)
    table = new_pair_table("cpu", N_CELLS)
    good = Coactivity.of(table, window, params.neuron.dt, params.explore.pair_tau, "cpu")
    with pytest.raises(ValueError, match="lags"):
        Coactivity(table, window + 1, good.amount_by_lag)
