"""Eq. 3 bookkeeping: the summed synaptic current sum_j w_j i_j and the count of active inputs of a
postsynaptic cell, with presynaptic spikes forced at known steps and fixed weights (d = 0).

A presynaptic spike in step p is felt from step p + 1 on: its current i_j is 1 at step p + 1 and
decays by exp(-dt / tau_syn) per step after. An input counts as active (H(i_j) in Eq. 3) at step n
when its latest spike p < n satisfies n - p <= active_steps.
"""

import math

import numpy as np
import pytest

from sheet_helpers import SpikeRecorder, make_params, make_sheet, quiet_phase, random_trains, run_forced, schedule_from_trains

N_PRE = 5
POST = (5, 6)
N_CELLS = 7
M = 6
PRE = np.full((N_CELLS, M), -1, np.int32)
PRE[5, [0, 2, 3, 5]] = [0, 1, 2, 3]  # an empty slot between inputs
PRE[6, [1, 2, 4]] = [4, 2, 3]  # cells 2 and 3 project to both targets


def _trains(rng, n_steps, active_steps):
    """Edge cases of the active window first, then random spikes."""
    a = active_steps
    trains = [
        [20, 20 + a, 20 + 2 * a + 1],  # respike exactly at the window's end, then one step after
        [30, 30 + a + 1],  # one step after the window closed: inactive for a step
        [40, 40 + a - 1, 52 + a],  # respike inside the window
        [60],  # a single spike that expires
        [25, 37, 49],  # a burst
    ]
    start = max(max(t) for t in trains) + 12
    tail = random_trains(rng, N_PRE, n_steps, rate=0.012, min_gap=12, start=start)
    return [t + x for t, x in zip(trains, tail)] + [[] for _ in POST]


def _reference(trains, weights, n_steps, decay, active_steps):
    """S[n, j] = sum_j w_j i_j and A[n, j] = active inputs, as seen by step n's neuron update."""
    S = np.zeros((n_steps, N_CELLS))
    A = np.zeros((n_steps, N_CELLS), np.int64)
    for j in POST:
        for k in range(M):
            i = PRE[j, k]
            if i < 0:
                continue
            t = np.array(trains[i], np.int64)
            for n in range(n_steps):
                before = t[t < n]
                S[n, j] += weights[j, k] * np.sum(decay ** (n - 1 - before))
                if len(before) and n - before.max() <= active_steps:
                    A[n, j] += 1
    return S, A


def _run(device, params, trains, weights, n_steps, phase, bias):
    sheet = make_sheet(N_CELLS, params, device)
    sheet.set_synapses(PRE, weights)
    sheet.begin_phase(phase)
    rec = SpikeRecorder(sheet)
    syn_sum, active, u = [], [], []
    active_before = [sheet.active_inputs.numpy().copy()]

    def observe(n, count):
        syn_sum.append(sheet.syn_sum.numpy().astype(np.float64))
        active.append(sheet.active_inputs.numpy().copy())
        u.append(sheet.u.numpy().astype(np.float64))

    run_forced(sheet, schedule_from_trains(trains), n_steps, bias=bias, after_step=observe)
    assert rec.trains(N_CELLS) == trains, "spikes differ from the forced ones (or a target fired)"
    # the count step n's neuron update used is the one left by step n - 1
    active_seen = np.array(active_before + active[:-1])
    return sheet, np.array(syn_sum), active_seen, np.array(u)


@pytest.mark.parametrize("active_fraction", [0.5, 0.1])
def test_summed_current_and_active_inputs_match_reference(device, active_fraction):
    rng = np.random.default_rng(2)
    params = make_params(inputs_per_cell=M, synapse={"active_fraction": active_fraction})
    n_steps = 900
    probe = make_sheet(N_CELLS, params, device)
    a = probe.active_steps
    assert a == round(params.synapse.tau_syn * math.log(1 / active_fraction) / params.neuron.dt)
    trains = _trains(rng, n_steps, a)
    weights = np.where(PRE >= 0, rng.uniform(0.2, 1.0, PRE.shape), 0.0).astype(np.float32)
    bias = np.zeros(N_CELLS, np.float32)
    bias[list(POST)] = -200.0  # targets stay far below threshold whatever they receive
    decay = math.exp(-params.neuron.dt / params.synapse.tau_syn)
    _, syn_sum, active, _ = _run(device, params, trains, weights, n_steps, quiet_phase(), bias)
    S, A = _reference(trains, weights, n_steps, decay, a)
    assert S[:, POST].max() > 1.0 and A[:, POST].max() >= 3  # several inputs overlap
    np.testing.assert_allclose(syn_sum[:, POST], S[:, POST], rtol=1e-5, atol=1e-6)
    np.testing.assert_array_equal(active[:, POST], A[:, POST])
    np.testing.assert_array_equal(active[:, :N_PRE], 0)  # cells without inputs
    np.testing.assert_array_equal(syn_sum[:, :N_PRE], 0.0)
    # at the end of the run every input has expired or is still counted, never negative
    assert active.min() >= 0


def _expected_membrane(S, A, params, gain, summation):
    nrn, syn = params.neuron, params.synapse
    md = math.exp(-nrn.dt / nrn.tau_m)
    u, out = 0.0, np.zeros(S.shape)
    for j in POST:
        u = 0.0
        for n in range(S.shape[0]):
            if summation == "linear":
                i_syn = syn.a_syn * gain * S[n, j]
            else:
                i_syn = syn.a_syn * gain * math.tanh(syn.b_syn * A[n, j]) * S[n, j]
            u_inf = nrn.u_rest + nrn.resistance * i_syn
            u = u_inf + (u - u_inf) * md
            out[n, j] = u
    return out


@pytest.mark.parametrize("summation", ["supralinear", "linear"])
@pytest.mark.parametrize("gain", [1.0, 1.5])
def test_membrane_follows_dendritic_summation(device, summation, gain):
    """The target's membrane integrates i_syn = a_syn g tanh(b_syn #active) sum w i (Eq. 3) or,
    with summation = "linear", i_syn = a_syn g sum w i (g: the phase's synaptic gain)."""
    rng = np.random.default_rng(4)
    params = make_params(inputs_per_cell=M, synapse={"summation": summation, "a_syn": 0.7, "b_syn": 0.45,
                                                      "active_fraction": 0.5})
    n_steps = 900
    probe = make_sheet(N_CELLS, params, device)
    trains = _trains(rng, n_steps, probe.active_steps)
    weights = np.where(PRE >= 0, rng.uniform(0.03, 0.07, PRE.shape), 0.0).astype(np.float32)
    decay = math.exp(-params.neuron.dt / params.synapse.tau_syn)
    S, A = _reference(trains, weights, n_steps, decay, probe.active_steps)
    u_ref = _expected_membrane(S, A, params, gain, summation)
    other = _expected_membrane(S, A, params, gain, "linear" if summation == "supralinear" else "supralinear")
    assert u_ref[:, POST].max() > 1.0  # a visible response ...
    assert u_ref[:, POST].max() < params.neuron.threshold - 1.0  # ... that stays subthreshold
    assert np.abs(other - u_ref).max() > 0.3  # the two summation rules are told apart
    _, syn_sum, _, u = _run(device, params, trains, weights, n_steps, quiet_phase(synaptic_gain=gain), 0.0)
    np.testing.assert_allclose(u[:, POST], u_ref[:, POST], rtol=1e-4, atol=1e-4)


def test_transmit_off_delivers_nothing(device):
    rng = np.random.default_rng(6)
    params = make_params(inputs_per_cell=M)
    trains = _trains(rng, 300, make_sheet(N_CELLS, params, device).active_steps)
    trains = [[s for s in t if s < 300] for t in trains]
    weights = np.where(PRE >= 0, 0.5, 0.0).astype(np.float32)
    sheet, syn_sum, active, u = _run(device, params, trains, weights, 300, quiet_phase(transmit=False), 0.0)
    assert np.all(syn_sum == 0.0) and np.all(active == 0) and np.all(u[:, POST] == 0.0)


def test_reset_clears_synaptic_state_and_bookkeeping_restarts(device):
    """After Sheet.reset mid-run (inputs still active), new spikes are counted from zero."""
    rng = np.random.default_rng(8)
    params = make_params(inputs_per_cell=M, synapse={"active_fraction": 0.5})
    weights = np.where(PRE >= 0, rng.uniform(0.2, 1.0, PRE.shape), 0.0).astype(np.float32)
    sheet = make_sheet(N_CELLS, params, device)
    a = sheet.active_steps
    sheet.set_synapses(PRE, weights)
    sheet.begin_phase(quiet_phase())
    bias = np.zeros(N_CELLS, np.float32)
    bias[list(POST)] = -200.0
    run_forced(sheet, {10: [0, 1, 2], 30: [3, 4]}, 50, bias=bias)
    assert sheet.active_inputs.numpy()[5] == 4
    sheet.reset()
    assert np.all(sheet.syn_sum.numpy() == 0.0) and np.all(sheet.active_inputs.numpy() == 0)
    start = sheet.step_index
    trains = [[start + 5], [start + 5 + a], [], [start + 20], []]  # cell 1 fires at the old window's end
    n_steps = 3 * a
    syn_sum, active = [], []
    before = sheet.active_inputs.numpy().copy()
    seen = []

    def observe(n, count):
        nonlocal before
        seen.append(before)
        before = sheet.active_inputs.numpy().copy()
        syn_sum.append(sheet.syn_sum.numpy().astype(np.float64))

    run_forced(sheet, schedule_from_trains(trains), n_steps, bias=bias, after_step=observe)
    shifted = [[s - start for s in t] for t in trains] + [[], []]
    decay = math.exp(-params.neuron.dt / params.synapse.tau_syn)
    S, A = _reference(shifted, weights, n_steps, decay, a)
    np.testing.assert_allclose(np.array(syn_sum)[:, POST], S[:, POST], rtol=1e-5, atol=1e-6)
    np.testing.assert_array_equal(np.array(seen)[:, POST], A[:, POST])


def test_active_inputs_survive_a_phase_switch_of_transmit(device):
    params = make_params(inputs_per_cell=2, synapse={"active_fraction": 0.5})
    pre = np.array([[-1, -1], [0, -1]], np.int32)
    w = np.array([[0.0, 0.0], [0.1, 0.0]], np.float32)
    # a spike fired with transmit off, expiring after transmit is switched on
    sheet = make_sheet(2, params, device)
    sheet.set_synapses(pre, w)
    sheet.begin_phase(quiet_phase(transmit=False))
    run_forced(sheet, {5: [0]}, 20)
    sheet.begin_phase(quiet_phase(transmit=True))
    run_forced(sheet, {}, sheet.active_steps + 10)
    off_then_on = int(sheet.active_inputs.numpy()[1])
    # a spike delivered with transmit on, whose window closes while transmit is off
    sheet = make_sheet(2, params, device)
    sheet.set_synapses(pre, w)
    sheet.begin_phase(quiet_phase(transmit=True))
    run_forced(sheet, {5: [0]}, 20)
    sheet.begin_phase(quiet_phase(transmit=False))
    run_forced(sheet, {}, sheet.active_steps + 10)
    sheet.begin_phase(quiet_phase(transmit=True))
    run_forced(sheet, {}, 10)
    on_then_off = int(sheet.active_inputs.numpy()[1])
    assert (off_then_on, on_then_off) == (0, 0)
