"""Event-driven synaptic transmission for Eq. 3: work proportional to the spikes of a step.

A presynaptic spike adds its weight to each target's summed current sum_j w_j i_j (arriving at
the next step) and marks the input active. An input counts as active (H(i_j) = 1 in Eq. 3) for
`active_steps` steps after its most recent spike, which is i_j above exp(-T_active / tau_syn) of
one jump; `expire_spikes` retires it when that window closes without a newer spike.
"""

import warp as wp

from .events import event_cell, step_event_range
from .fixed_point import to_fixed
from .neuron import SpikeLog

wp.set_module_options({"enable_backward": False})


@wp.struct
class Synapses:
    """Incoming synapses grouped by target: synapse s ends on cell s // inputs_per_cell."""

    pre: wp.array(dtype=wp.int32)  # [N*m] presynaptic cell, -1 for an empty slot
    w: wp.array(dtype=float)  # [N*m] weight, nA per unit of synaptic current
    inputs_per_cell: int  # m
    out_start: wp.array(dtype=wp.int32)  # [N+1] outgoing synapses of cell i: out_synapse[out_start[i]:out_start[i+1]]
    out_synapse: wp.array(dtype=wp.int32)  # synapse indices grouped by presynaptic cell


@wp.kernel
def deliver_spikes(
    clock: wp.array(dtype=wp.int32),
    log: SpikeLog,
    syn: Synapses,
    active_steps: int,
    prev_spike_step: wp.array(dtype=wp.int32),
    syn_arrival: wp.array(dtype=wp.int64),
    active_inputs: wp.array(dtype=wp.int32),
):
    k = wp.tid()
    step = clock[0]
    first, count = step_event_range(log, step, step)
    if k >= count:
        return
    cell = event_cell(log, first + wp.int64(k))
    newly_active = step - prev_spike_step[cell] > active_steps
    for e in range(syn.out_start[cell], syn.out_start[cell + 1]):
        s = syn.out_synapse[e]
        post = s // syn.inputs_per_cell
        wp.atomic_add(syn_arrival, post, to_fixed(syn.w[s]))
        if newly_active:
            wp.atomic_add(active_inputs, post, 1)


@wp.kernel
def expire_spikes(
    clock: wp.array(dtype=wp.int32),
    log: SpikeLog,
    syn: Synapses,
    active_steps: int,
    last_spike_step: wp.array(dtype=wp.int32),
    active_inputs: wp.array(dtype=wp.int32),
):
    k = wp.tid()
    step = clock[0]
    old = step - active_steps
    if old < 0:
        return
    first, count = step_event_range(log, old, step)
    if k >= count:
        return
    cell = event_cell(log, first + wp.int64(k))
    if last_spike_step[cell] != old:
        return  # a newer spike keeps the input active
    for e in range(syn.out_start[cell], syn.out_start[cell + 1]):
        post = syn.out_synapse[e] // syn.inputs_per_cell
        wp.atomic_add(active_inputs, post, -1)
