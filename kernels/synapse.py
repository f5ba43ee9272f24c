"""Event-driven synapses for a step: one thread per synapse of the step's spikes (Eq. 3 and 7-8).

`propagate_spikes` is a grid-stride loop over three kinds of work item, read from the spike log
on the device, so it needs no spike count from the host and has no per-step capacity:
- each outgoing synapse of a spike of this step: the weight goes to the target's summed current
  (arriving next step), the input becomes active, reverse STDP on the presynaptic spike, and the
  postsynaptic rule too when the target fired in the same step (this thread then owns the
  synapse, so the two rules apply in order);
- each incoming synapse of a spike of this step, while plastic: the postsynaptic rule;
- each outgoing synapse of a spike `active_steps` ago with no newer spike: the input expires.
An input counts as active (H(i_j) = 1 in Eq. 3) for `active_steps` steps after its most recent
spike, which is i_j above exp(-T_active / tau_syn) of one jump.
"""

import warp as wp

from .fixed_point import to_fixed
from .state import ActiveSet, CellState, SpikeLog, event_cell, push_active, step_event_range, trace_now
from .stdp import StdpParams, on_post_spike, on_pre_spike

wp.set_module_options({"enable_backward": False})


@wp.struct
class Synapses:
    """Incoming synapses grouped by target: synapse s ends on cell s // inputs_per_cell."""

    pre: wp.array(dtype=wp.int32)  # [N*m] presynaptic cell, -1 for an empty slot
    w: wp.array(dtype=float)  # [N*m] weight, nA per unit of synaptic current
    inputs_per_cell: int  # m
    out_start: wp.array(dtype=wp.int32)  # [N+1] outgoing synapses of cell i: out_synapse[out_start[i]:out_start[i+1]]
    out_synapse: wp.array(dtype=wp.int32)  # synapse indices grouped by presynaptic cell
    max_out_degree: int


@wp.struct
class Transmission:
    active_steps: int  # steps an input stays active after its latest spike
    deliver_since: int  # first step whose spikes were delivered (only those expire)
    plastic: int  # 1: apply STDP (polarity != 0)


@wp.func
def trial_base(c: int, n: int):
    """Slot of cell 0 of c's trial (an integer division only in batches)."""
    base = int(0)
    if c >= n:
        base = (c // n) * n
    return base


@wp.func
def deliver(syn: Synapses, cells: CellState, act: ActiveSet, sp: StdpParams, tr: Transmission,
            step: int, c: int, slot: int):
    n = cells.cell_count
    base = trial_base(c, n)
    i = c - base
    start = syn.out_start[i]
    if slot >= syn.out_start[i + 1] - start:
        return
    s = syn.out_synapse[start + slot]
    post = base + s // syn.inputs_per_cell
    w0 = syn.w[s]
    arrival = to_fixed(w0)
    if step - cells.prev_spike_step[c] > tr.active_steps:
        wp.atomic_add(cells.active_inputs, post, 1)
    if tr.plastic != 0:
        y_pre = cells.syn_trace[c] * sp.syn_decay + 1.0  # i_j next step, this spike included
        w1 = on_pre_spike(sp, w0, trace_now(act, cells.stdp_trace, cells.last_update, post, step, sp.stdp_decay))
        arrival += to_fixed((w1 - w0) * y_pre)
        if cells.last_spike_step[post] == step:
            w2 = on_post_spike(sp, w1, cells.stdp_trace[c] + 1.0)
            arrival += to_fixed((w2 - w1) * y_pre)
            w1 = w2
        syn.w[s] = w1
    wp.atomic_add(cells.syn_arrival, post, arrival)
    push_active(act, post, step)


@wp.func
def learn_on_post(syn: Synapses, cells: CellState, act: ActiveSet, sp: StdpParams, step: int, c: int, r: int):
    n = cells.cell_count
    base = trial_base(c, n)
    s = (c - base) * syn.inputs_per_cell + r
    pre = syn.pre[s]
    if pre < 0:
        return
    pc = base + pre
    if cells.last_spike_step[pc] == step:
        return  # the presynaptic spike's thread applies both rules
    w0 = syn.w[s]
    w1 = on_post_spike(sp, w0, trace_now(act, cells.stdp_trace, cells.last_update, pc, step, sp.stdp_decay))
    syn.w[s] = w1
    y_next = trace_now(act, cells.syn_trace, cells.last_update, pc, step, sp.syn_decay) * sp.syn_decay
    if y_next > 0.0:
        wp.atomic_add(cells.syn_arrival, c, to_fixed((w1 - w0) * y_next))


@wp.func
def expire(syn: Synapses, cells: CellState, old: int, c: int, slot: int):
    if cells.last_spike_step[c] != old:
        return  # a newer spike keeps the input active
    n = cells.cell_count
    base = trial_base(c, n)
    i = c - base
    start = syn.out_start[i]
    if slot >= syn.out_start[i + 1] - start:
        return
    post = base + syn.out_synapse[start + slot] // syn.inputs_per_cell
    wp.atomic_add(cells.active_inputs, post, -1)


@wp.kernel
def propagate_spikes(
    clock: wp.array(dtype=wp.int32),
    log: SpikeLog,
    syn: Synapses,
    cells: CellState,
    act: ActiveSet,
    sp: StdpParams,
    tr: Transmission,
    threads: int,
):
    tid = wp.tid()
    step = clock[0]
    first, count = step_event_range(log, step, step)
    d = syn.max_out_degree
    m = syn.inputs_per_cell
    n_out = count * d
    n_in = int(0)
    if tr.plastic != 0:
        n_in = count * m
    old = step - tr.active_steps
    first_old = wp.int64(0)
    count_old = int(0)
    if old >= tr.deliver_since:
        first_old, count_old = step_event_range(log, old, step)
    if threads == 1:
        # one CPU thread: walk each spike's synapses directly (no index arithmetic per item)
        for k in range(count):
            c = event_cell(log, first + wp.int64(k))
            base = trial_base(c, cells.cell_count)
            degree = syn.out_start[c - base + 1] - syn.out_start[c - base]
            for slot in range(degree):
                deliver(syn, cells, act, sp, tr, step, c, slot)
            if tr.plastic != 0:
                for r in range(m):
                    learn_on_post(syn, cells, act, sp, step, c, r)
        for k in range(count_old):
            c = event_cell(log, first_old + wp.int64(k))
            if cells.last_spike_step[c] == old:
                base = trial_base(c, cells.cell_count)
                degree = syn.out_start[c - base + 1] - syn.out_start[c - base]
                for slot in range(degree):
                    expire(syn, cells, old, c, slot)
        return
    total = n_out + n_in + count_old * d
    for e in range(tid, total, threads):
        if e < n_out:
            k = e // d
            deliver(syn, cells, act, sp, tr, step, event_cell(log, first + wp.int64(k)), e - k * d)
        elif e < n_out + n_in:
            f = e - n_out
            k = f // m
            learn_on_post(syn, cells, act, sp, step, event_cell(log, first + wp.int64(k)), f - k * m)
        else:
            f = e - n_out - n_in
            k = f // d
            expire(syn, cells, old, event_cell(log, first_old + wp.int64(k)), f - k * d)


@wp.kernel
def decay_weights(
    clock: wp.array(dtype=wp.int32),
    syn: Synapses,
    cells: CellState,
    sp: StdpParams,
):
    """The activity-independent term a of Eq. 7, every synapse every step (only when a != 0)."""
    s = wp.tid()
    pre = syn.pre[s]
    if pre >= 0:
        step = clock[0]
        i_pre = cells.syn_trace[pre] * sp.syn_decay
        if cells.last_spike_step[pre] == step:
            i_pre += 1.0
        post = s // syn.inputs_per_cell
        old = syn.w[s]
        new = wp.max(old + sp.decay_per_step, sp.w_min)
        syn.w[s] = new
        if i_pre > 0.0:
            wp.atomic_add(cells.syn_arrival, post, to_fixed((new - old) * i_pre))
