"""STDP (Eq. 7-8) on forced spike trains against a float64 reimplementation.

For the synapse i -> j (pre i, post j) every pair of a presynaptic spike in step a and a
postsynaptic spike in step b changes the weight by
    d * A_causal * exp(-(b - a) dt / tau)        if a <= b (s = 0 belongs to the causal branch),
   -d * A_anticausal * exp(-(a - b) dt / tau)    if a > b,
and the weight is kept >= w_min after each update. Updates are applied at the spike that closes
the pair: within a step first the presynaptic-spike updates, then the postsynaptic-spike ones.
"""

import math

import numpy as np
import pytest

from sheet_helpers import (
    SpikeRecorder,
    make_params,
    make_sheet,
    quiet_phase,
    random_trains,
    run_forced,
    schedule_from_trains,
)

N_CELLS = 8
M = 4


def _network(rng, n=N_CELLS, m=M):
    """Random inputs, distinct, no self-synapse, about a quarter of the slots empty."""
    pre = np.full((n, m), -1, np.int32)
    for j in range(n):
        others = [i for i in range(n) if i != j]
        k = m if j % 3 == 0 else int(rng.integers(1, m + 1))
        chosen = rng.choice(others, size=k, replace=False)
        slots = rng.choice(m, size=k, replace=False)
        pre[j, slots] = chosen
    return pre


def _trains(rng, n_steps, rate=0.05):
    trains = random_trains(rng, N_CELLS, n_steps, rate=rate, min_gap=12)
    # coincident pre and post spikes (s = 0): cells 0, 1 and 2 fire together a few times
    extra = [n_steps // 4, n_steps // 2]
    for s in extra:
        for c in (0, 1, 2):
            trains[c] = sorted({x for x in trains[c] if abs(x - s) >= 12} | {s})
    return trains


def _pair_reference(pre, w0, trains, d, stdp, dt):
    """Sum over all pre/post spike pairs (no clipping)."""
    w = w0.astype(np.float64).copy()
    for j in range(pre.shape[0]):
        for k in range(pre.shape[1]):
            i = pre[j, k]
            if i < 0:
                continue
            for a in trains[i]:
                for b in trains[j]:
                    if a <= b:
                        w[j, k] += d * stdp.amplitude_causal * math.exp(-(b - a) * dt / stdp.tau)
                    else:
                        w[j, k] += -d * stdp.amplitude_anticausal * math.exp(-(a - b) * dt / stdp.tau)
    return w


def _event_reference(pre, w0, trains, d, stdp, dt, n_steps):
    """Step by step with clipping at w_min: presynaptic-spike updates, then postsynaptic ones,
    then the activity-independent term a dt of Eq. 7 on every synapse, which moves a weight by
    |a| dt towards w0 (the explored weight) and stops there.
    Returns the final weights and how many updates were clipped (at w_min, or at w0 by a)."""
    w = w0.astype(np.float64).copy()
    spikes = [set(t) for t in trains]
    clipped = 0
    for n in range(n_steps):
        for j in range(pre.shape[0]):
            for k in range(pre.shape[1]):
                i = pre[j, k]
                if i < 0:
                    continue
                if n in spikes[i]:  # pre spike: post spikes strictly earlier
                    dw = -d * stdp.amplitude_anticausal * sum(
                        math.exp(-(n - b) * dt / stdp.tau) for b in trains[j] if b < n)
                    if w[j, k] + dw < stdp.w_min:
                        clipped += 1
                    w[j, k] = max(w[j, k] + dw, stdp.w_min)
        for j in range(pre.shape[0]):
            if n not in spikes[j]:
                continue
            for k in range(pre.shape[1]):
                i = pre[j, k]
                if i < 0:
                    continue
                dw = d * stdp.amplitude_causal * sum(
                    math.exp(-(n - a) * dt / stdp.tau) for a in trains[i] if a <= n)
                if w[j, k] + dw < stdp.w_min:
                    clipped += 1
                w[j, k] = max(w[j, k] + dw, stdp.w_min)
        if stdp.decay != 0.0:
            valid = pre >= 0
            gap = w[valid] - w0[valid]
            step = abs(stdp.decay) * dt
            clipped += int(np.count_nonzero((gap != 0.0) & (np.abs(gap) <= step)))
            w[valid] = w0[valid] + np.sign(gap) * np.maximum(np.abs(gap) - step, 0.0)
    return w, clipped


def _run(device, pre, w0, trains, n_steps, polarity, params, observe=None):
    sheet = make_sheet(N_CELLS, params, device)
    sheet.set_synapses(pre, w0)
    # synaptic_gain 0: spikes reach the synaptic state but cannot fire anything unintended
    sheet.begin_phase(quiet_phase(polarity=polarity, synaptic_gain=0.0))
    rec = SpikeRecorder(sheet)
    run_forced(sheet, schedule_from_trains(trains), n_steps, after_step=observe and (lambda n, c: observe(sheet, n)))
    assert rec.trains(N_CELLS) == trains, "forced spikes did not happen exactly as scheduled"
    return sheet


CASE_STDP = {"amplitude_causal": 0.3, "amplitude_anticausal": 0.2, "tau": 25.0}
"""Amplitudes and a window the cases below were built for: with these, the weights of the first
keep w_min out of play, and the decay of the second relaxes some synapses all the way back (the
defaults' larger amplitudes and longer window change weights too much for either)."""


@pytest.mark.parametrize("polarity", [-1.0, 1.0])
@pytest.mark.parametrize("seed", [0, 1])
def test_stdp_matches_pair_sum_reference(device, polarity, seed):
    rng = np.random.default_rng(seed)
    n_steps = 500
    pre = _network(rng)
    trains = _trains(rng, n_steps, rate=0.015)
    params = make_params(inputs_per_cell=M, stdp=CASE_STDP)
    w0 = rng.uniform(4.0, 6.0, size=pre.shape).astype(np.float32)
    w0[pre < 0] = 0.0
    ref = _pair_reference(pre, w0, trains, polarity, params.stdp, params.neuron.dt)
    ref_event, clipped = _event_reference(pre, w0, trains, polarity, params.stdp, params.neuron.dt, n_steps)
    assert clipped == 0 and ref[pre >= 0].min() > 0.0  # the initial weights keep w_min out of play
    np.testing.assert_allclose(ref_event, ref, rtol=1e-12, atol=1e-12)
    assert np.abs(ref - w0).max() > 0.5  # the trains do change the weights
    sheet = _run(device, pre, w0, trains, n_steps, polarity, params)
    w = sheet.weights()
    np.testing.assert_allclose(w - w0, ref - w0, rtol=1e-5, atol=1e-5)
    np.testing.assert_array_equal(w[pre < 0], 0.0)


@pytest.mark.parametrize("polarity", [-1.0, 1.0])
def test_stdp_clipping_at_w_min_matches_event_reference(device, polarity):
    rng = np.random.default_rng(5)
    n_steps = 500
    pre = _network(rng)
    trains = _trains(rng, n_steps)
    params = make_params(inputs_per_cell=M, stdp={"w_min": 0.05, "amplitude_causal": 0.35,
                                                   "amplitude_anticausal": 0.25, "tau": 15.0})
    w0 = rng.uniform(0.05, 0.6, size=pre.shape).astype(np.float32)
    w0[pre < 0] = 0.0
    ref, clipped = _event_reference(pre, w0, trains, polarity, params.stdp, params.neuron.dt, n_steps)
    assert clipped >= 3  # the bound is exercised
    sheet = _run(device, pre, w0, trains, n_steps, polarity, params)
    w = sheet.weights()
    np.testing.assert_allclose(w[pre >= 0], ref[pre >= 0], rtol=1e-5, atol=1e-5)
    assert np.all(w[pre >= 0] >= np.float32(0.05))


@pytest.mark.parametrize("polarity", [-1.0, 1.0])
def test_activity_independent_decay_a(device, polarity):
    """Eq. 7's term a < 0: every synapse moves |a| dt per step (after the step's STDP) back towards
    its explored weight, and stops there: forgetting undoes plasticity, not exploration."""
    rng = np.random.default_rng(7)
    n_steps = 500
    pre = _network(rng)
    trains = _trains(rng, n_steps, rate=0.015)
    params = make_params(inputs_per_cell=M, stdp={**CASE_STDP, "decay": -0.004, "w_min": 0.02})
    w0 = rng.uniform(0.3, 1.5, size=pre.shape).astype(np.float32)
    w0[pre < 0] = 0.0
    ref, clipped = _event_reference(pre, w0, trains, polarity, params.stdp, params.neuron.dt, n_steps)
    assert clipped > 0
    sheet = _run(device, pre, w0, trains, n_steps, polarity, params)
    w = sheet.weights()
    np.testing.assert_allclose(w[pre >= 0], ref[pre >= 0], rtol=1e-5, atol=2e-5)
    np.testing.assert_array_equal(w[pre < 0], 0.0)  # empty slots are left alone
    back = (pre >= 0) & (ref == w0)  # relaxed all the way back in the reference
    assert polarity > 0 or back.any()
    np.testing.assert_array_equal(w[back], w0[back])


def test_polarity_zero_leaves_weights_unchanged(device):
    rng = np.random.default_rng(3)
    n_steps = 400
    pre = _network(rng)
    trains = _trains(rng, n_steps)
    params = make_params(inputs_per_cell=M)
    w0 = rng.uniform(0.1, 1.0, size=pre.shape).astype(np.float32)
    sheet = _run(device, pre, w0, trains, n_steps, 0.0, params)
    np.testing.assert_array_equal(sheet.weights(), w0)


@pytest.mark.parametrize("polarity,a", [(-1.0, 0.0), (1.0, 0.0), (-1.0, -0.002)])
def test_weight_changes_reach_the_summed_synaptic_current(device, polarity, a):
    """Eq. 3 sums w_j(t) i_j(t) with the weight of the moment: after plasticity, each cell's
    syn_sum at step n equals sum_k w_k (weights after step n - 1) * i_pre(k)(n), where
    i(n) = sum over presynaptic spikes p < n of exp(-(n - 1 - p) dt / tau_syn)."""
    rng = np.random.default_rng(11)
    n_steps = 400
    pre = _network(rng)
    trains = _trains(rng, n_steps)
    # tau_stdp != tau_syn, so the synaptic and STDP traces cannot be confused
    params = make_params(inputs_per_cell=M, stdp={"decay": a, "tau": 15.0})
    w0 = rng.uniform(1.0, 2.0, size=pre.shape).astype(np.float32)
    decay = math.exp(-params.neuron.dt / params.synapse.tau_syn)
    weights_after, syn_sum = [], []

    def observe(sheet, n):
        weights_after.append(sheet.weights().astype(np.float64))
        syn_sum.append(sheet.syn_sum.numpy().astype(np.float64))

    sheet = _run(device, pre, w0, trains, n_steps, polarity, params, observe)
    assert np.abs(sheet.weights() - w0).max() > 0.3
    trains_arr = [np.array(t) for t in trains]
    worst = 0.0
    for n in range(1, n_steps):
        i_now = np.array([np.sum(decay ** (n - 1 - t[t < n])) for t in trains_arr])
        i_slot = np.where(pre >= 0, i_now[np.maximum(pre, 0)], 0.0)
        expected = np.sum(weights_after[n - 1] * i_slot, axis=1)
        worst = max(worst, np.max(np.abs(syn_sum[n] - expected) / (1.0 + np.abs(expected))))
    assert worst < 1e-5
