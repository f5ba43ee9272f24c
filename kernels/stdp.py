"""Spike-timing-dependent plasticity (Eq. 7-8), one synapse per thread, driven by the spikes of a step.

With exponential windows the integrals of Eq. 7 are per-cell spike traces z (sum of
exp(-(t - t^f)/tau) over earlier spikes), so a spike only touches its own synapses:
- presynaptic spike of i: w_ji += d * (-A_ij) * z_j   (postsynaptic spikes strictly earlier);
- postsynaptic spike of j: w_ji += d * (+A_ji) * z_i  (presynaptic spikes earlier or in the same
  step: s = 0 belongs to the a_ji branch of Eq. 8).
The activity-independent term a of Eq. 7 is `decay_weights`. Weights stay >= w_min.

Eq. 3 sums w_j(t) i_j(t) with the weight of the moment, so every change dw also changes the
target's summed current by dw * i_j, where i_j is the presynaptic cell's synaptic trace as the
target will see it next step (including a spike in this step). That correction goes through the
same fixed-point arrival buffer as spike delivery.
"""

import warp as wp

from .events import event_cell, step_event_range
from .fixed_point import to_fixed
from .neuron import SpikeLog
from .synapse import Synapses

wp.set_module_options({"enable_backward": False})


@wp.struct
class StdpParams:
    polarity: float  # d in Eq. 7: +1 explore, -1 wave, 0 navigate
    amplitude_causal: float  # A_ji: pre before (or with) post
    amplitude_anticausal: float  # A_ij: post before pre
    w_min: float
    decay_per_step: float  # a * dt of Eq. 7 (<= 0)
    syn_decay: float  # exp(-dt / tau_syn), to carry the current correction to the next step


@wp.func
def current_next_step(p: StdpParams, syn_trace: float, spiked_now: bool):
    y = syn_trace * p.syn_decay
    if spiked_now:
        y += 1.0
    return y


@wp.func
def change_weight(syn: Synapses, s: int, post: int, dw: float, i_pre: float, w_min: float, syn_arrival: wp.array(dtype=wp.int64)):
    old = syn.w[s]
    new = wp.max(old + dw, w_min)
    syn.w[s] = new
    if i_pre > 0.0:
        wp.atomic_add(syn_arrival, post, to_fixed((new - old) * i_pre))


@wp.kernel
def stdp_on_pre(
    clock: wp.array(dtype=wp.int32),
    log: SpikeLog,
    syn: Synapses,
    max_out_degree: int,
    p: StdpParams,
    stdp_trace: wp.array(dtype=float),
    syn_trace: wp.array(dtype=float),
    syn_arrival: wp.array(dtype=wp.int64),
):
    t = wp.tid()
    k = t // max_out_degree
    slot = t - k * max_out_degree
    step = clock[0]
    first, count = step_event_range(log, step, step)
    if k >= count:
        return
    pre = event_cell(log, first + wp.int64(k))
    start = syn.out_start[pre]
    if slot >= syn.out_start[pre + 1] - start:
        return
    s = syn.out_synapse[start + slot]
    post = s // syn.inputs_per_cell
    dw = -p.polarity * p.amplitude_anticausal * stdp_trace[post]
    change_weight(syn, s, post, dw, current_next_step(p, syn_trace[pre], True), p.w_min, syn_arrival)


@wp.kernel
def stdp_on_post(
    clock: wp.array(dtype=wp.int32),
    log: SpikeLog,
    syn: Synapses,
    p: StdpParams,
    stdp_trace: wp.array(dtype=float),
    syn_trace: wp.array(dtype=float),
    last_spike_step: wp.array(dtype=wp.int32),
    syn_arrival: wp.array(dtype=wp.int64),
):
    t = wp.tid()
    m = syn.inputs_per_cell
    k = t // m
    step = clock[0]
    first, count = step_event_range(log, step, step)
    if k >= count:
        return
    post = event_cell(log, first + wp.int64(k))
    s = post * m + (t - k * m)
    pre = syn.pre[s]
    if pre < 0:
        return
    spiked_now = last_spike_step[pre] == step
    z = stdp_trace[pre]
    if spiked_now:
        z += 1.0
    dw = p.polarity * p.amplitude_causal * z
    change_weight(syn, s, post, dw, current_next_step(p, syn_trace[pre], spiked_now), p.w_min, syn_arrival)


@wp.kernel
def decay_weights(
    clock: wp.array(dtype=wp.int32),
    syn: Synapses,
    p: StdpParams,
    syn_trace: wp.array(dtype=float),
    last_spike_step: wp.array(dtype=wp.int32),
    syn_arrival: wp.array(dtype=wp.int64),
):
    s = wp.tid()
    pre = syn.pre[s]
    if pre >= 0:
        i_pre = current_next_step(p, syn_trace[pre], last_spike_step[pre] == clock[0])
        change_weight(syn, s, s // syn.inputs_per_cell, p.decay_per_step, i_pre, p.w_min, syn_arrival)
