"""Spike-timing-dependent plasticity (Eq. 7-8), applied by the synapse threads of a step's spikes.

With exponential windows the integrals of Eq. 7 are per-cell spike traces z (sum of
exp(-(t - t^f)/tau) over earlier spikes), so a spike only touches its own synapses:
- presynaptic spike of i: w_ji += d * (-A_ij) * z_j   (postsynaptic spikes strictly earlier);
- postsynaptic spike of j: w_ji += d * (+A_ji) * z_i  (presynaptic spikes earlier or in the same
  step: s = 0 belongs to the a_ji branch of Eq. 8).
When i and j fire in the same step, the presynaptic rule applies first, then the postsynaptic
one. The activity-independent term a of Eq. 7 is `decay_weights`. Weights stay >= w_min.

Eq. 3 sums w_j(t) i_j(t) with the weight of the moment, so every change dw also changes the
target's summed current by dw * i_j, where i_j is the presynaptic cell's synaptic trace as the
target will see it next step (including a spike in this step).
"""

import warp as wp

from .options import MODULE_OPTIONS

wp.set_module_options(MODULE_OPTIONS)


@wp.struct
class StdpParams:
    polarity: float  # d in Eq. 7: +1 explore, -1 wave, 0 navigate
    amplitude_causal: float  # A_ji: pre before (or with) post
    amplitude_anticausal: float  # A_ij: post before pre
    w_min: float
    decay_per_step: float  # a * dt of Eq. 7 (<= 0)
    syn_decay: float  # exp(-dt / tau_syn), to carry the current correction to the next step
    stdp_decay: float  # exp(-dt / tau_stdp), to read the trace of a quiet cell


@wp.func
def on_pre_spike(polarity: float, amplitude_anticausal: float, w_min: float, w: float, z_post: float):
    """Eq. 7-8 for a presynaptic spike: the anti-causal branch, post spikes strictly earlier."""
    return wp.max(w - polarity * amplitude_anticausal * z_post, w_min)


@wp.func
def on_post_spike(polarity: float, amplitude_causal: float, w_min: float, w: float, z_pre: float):
    """Eq. 7-8 for a postsynaptic spike: the causal branch, pre spikes earlier or in this step."""
    return wp.max(w + polarity * amplitude_causal * z_pre, w_min)
