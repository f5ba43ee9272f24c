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
from .options import MODULE_OPTIONS
from .state import ActiveSet, CellState, SpikeLog, event_cell, list_slot, step_event_range, trial_of
from .stdp import StdpParams, on_post_spike, on_pre_spike
from .step import Control
from .work import DECAY, PROPAGATE, WorkCounters, add_work

wp.set_module_options(MODULE_OPTIONS)


@wp.struct
class Synapses:
    """Incoming synapses grouped by target: synapse s ends on cell s // inputs_per_cell."""

    pre: wp.array(dtype=wp.int32)  # [N*m] presynaptic cell, -1 for an empty slot
    w: wp.array(dtype=float)  # [N*m] weight, nA per unit of synaptic current
    w_explored: wp.array(dtype=float)  # [N*m] the weights exploration made: each wave starts from them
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
def decayed(x: float, last_update: int, step: int, decay: float, lazy: int):
    """A spike trace at `step`, decayed from its last update if the cell is quiet (lazy path
    only; in the dense path every cell is up to date)."""
    if lazy != 0 and x != 0.0:
        k = step - last_update
        if k > 0:
            return x * wp.pow(decay, float(k))
    return x


@wp.func
def propagate_share(
    step: int,
    log: SpikeLog,
    syn: Synapses,
    cells: CellState,
    act: ActiveSet,
    sp: StdpParams,
    tr: Transmission,
    ctl: Control,
    exciter_on: wp.array(dtype=wp.int32),
    exciter_off: wp.array(dtype=wp.int32),
    tid: int,
    threads: int,
    lanes: int,
):
    """Thread `tid`'s share of step `step`'s synapse work, out of `threads`: `lanes` threads share
    each spike, one synapse each; groups of lanes stride over the spikes. On the CPU a single
    thread (one lane) walks them all."""
    lane = tid % lanes
    group = tid / lanes
    groups = threads / lanes
    n = cells.cell_count
    inv_n = wp.float64(1.0) / wp.float64(n)
    m = syn.inputs_per_cell
    lazy = act.enabled
    n_synapses = int(0)  # work counted (kernels/work.py)
    n_spikes = int(0)
    n_pushes = int(0)
    n_atomics = int(0)
    n_bytes = wp.int64(0)
    if lazy != 0:
        # the active set's bookkeeping, spread over threads: integration is done with the lists
        # of this step, and cells whose exciter is on next step are listed for it
        if tid < act.lists:
            act.count[(step % 2) * act.lists + tid] = 0
            n_bytes += wp.int64(4)
        nxt_step = step + 1
        if nxt_step >= ctl.exciter_window[0] and nxt_step < ctl.exciter_window[1]:
            for e in range(tid, ctl.exciter_count[0], threads):
                c = ctl.exciter_cells[e]
                n_bytes += wp.int64(12)
                if nxt_step >= exciter_on[c] and nxt_step < exciter_off[c]:
                    n_atomics += 1
                    n_bytes += wp.int64(8)
                    if wp.atomic_cas(act.flag, c, 0, 1) == 0:
                        list_slot(act, c, nxt_step % 2)
                        n_pushes += 1
                        n_atomics += 1
                        n_bytes += wp.int64(12)
    first, count = step_event_range(log, step, step)
    for k in range(group, count, groups):
        c = event_cell(log, first + wp.int64(k))
        base = trial_of(c, n, inv_n) * n
        start = syn.out_start[c - base]
        degree = syn.out_start[c - base + 1] - start
        newly_active = step - cells.prev_spike_step[c] > tr.active_steps
        y_pre = cells.syn_trace[c] * sp.syn_decay + 1.0  # i_j next step, this spike included
        z_pre = cells.stdp_trace[c] + 1.0
        if lane == 0:
            n_spikes += 1
            n_bytes += wp.int64(24)
        for slot in range(lane, degree, lanes):
            # delivery (Eq. 3) and the presynaptic rule, plus the postsynaptic one when the target
            # fired in the same step: this thread then owns the synapse and applies both in order
            s = syn.out_synapse[start + slot]
            post = base + s / m
            w0 = syn.w[s]
            arrival = to_fixed(w0)
            n_synapses += 1
            n_atomics += 1
            n_bytes += wp.int64(24)
            if newly_active:
                wp.atomic_add(cells.active_inputs, post, 1)
                n_atomics += 1
                n_bytes += wp.int64(8)
            if tr.plastic != 0:
                n_bytes += wp.int64(16)
                z_post = decayed(cells.stdp_trace[post], cells.last_update[post], step, sp.stdp_decay, lazy)
                w1 = on_pre_spike(sp.polarity, sp.amplitude_anticausal, sp.w_min, w0, z_post)
                arrival += to_fixed((w1 - w0) * y_pre)
                if cells.last_spike_step[post] == step:
                    w2 = on_post_spike(sp.polarity, sp.amplitude_causal, sp.w_min, w1, z_pre)
                    arrival += to_fixed((w2 - w1) * y_pre)
                    w1 = w2
                syn.w[s] = w1
            wp.atomic_add(cells.syn_arrival, post, arrival)
            if lazy != 0:
                n_atomics += 1
                n_bytes += wp.int64(8)
                if wp.atomic_cas(act.flag, post, 0, 1) == 0:
                    list_slot(act, post, (step + 1) % 2)
                    n_pushes += 1
                    n_atomics += 1
                    n_bytes += wp.int64(12)
        if tr.plastic != 0:
            for r in range(lane, m, lanes):
                # the postsynaptic rule on c's inputs whose presynaptic cell did not fire now
                s = (c - base) * m + r
                pre = syn.pre[s]
                n_synapses += 1
                n_bytes += wp.int64(4)
                if pre >= 0:
                    pc = base + pre
                    n_bytes += wp.int64(4)
                    if cells.last_spike_step[pc] != step:
                        n_bytes += wp.int64(20)
                        last = cells.last_update[pc]
                        w0 = syn.w[s]
                        w1 = on_post_spike(sp.polarity, sp.amplitude_causal, sp.w_min, w0,
                                           decayed(cells.stdp_trace[pc], last, step, sp.stdp_decay, lazy))
                        syn.w[s] = w1
                        y_next = decayed(cells.syn_trace[pc], last, step, sp.syn_decay, lazy) * sp.syn_decay
                        if y_next > 0.0:
                            wp.atomic_add(cells.syn_arrival, c, to_fixed((w1 - w0) * y_next))
                            n_atomics += 1
                            n_bytes += wp.int64(16)
    old = step - tr.active_steps
    if old >= tr.deliver_since:
        # inputs whose active window closes now, unless a newer spike keeps them active
        first_old, count_old = step_event_range(log, old, step)
        for k in range(group, count_old, groups):
            c = event_cell(log, first_old + wp.int64(k))
            if lane == 0:
                n_spikes += 1
                n_bytes += wp.int64(8)
            if cells.last_spike_step[c] == old:
                base = trial_of(c, n, inv_n) * n
                start = syn.out_start[c - base]
                degree = syn.out_start[c - base + 1] - start
                if lane == 0:
                    n_bytes += wp.int64(8)
                for slot in range(lane, degree, lanes):
                    wp.atomic_add(cells.active_inputs, base + syn.out_synapse[start + slot] / m, -1)
                    n_synapses += 1
                    n_atomics += 1
                    n_bytes += wp.int64(12)
    add_work(ctl.work, step, PROPAGATE, 0, n_synapses, n_atomics, n_bytes, n_spikes, n_pushes)


@wp.func
def decay_share(step: int, syn: Synapses, cells: CellState, sp: StdpParams, tid: int, threads: int,
                work: WorkCounters):
    """The activity-independent term a of Eq. 7, every synapse every step (only when a != 0): a
    weight relaxes at the constant rate |a| towards the one exploration made, never past it, so
    forgetting undoes a wave's changes instead of erasing the explored graph. The weight is shared
    by every trial of a batch, so each trial's summed current follows the change by its own
    presynaptic trace. Thread `tid` takes every `threads`-th synapse."""
    n = cells.cell_count
    batch = cells.u.shape[0] / n
    n_synapses = int(0)  # work counted (kernels/work.py)
    n_changed = int(0)
    n_atomics = int(0)
    n_bytes = wp.int64(0)
    for s in range(tid, syn.pre.shape[0], threads):
        pre = syn.pre[s]
        n_synapses += 1
        n_bytes += wp.int64(4)
        if pre >= 0:
            old = syn.w[s]
            rest = syn.w_explored[s]
            n_bytes += wp.int64(8)
            new = old
            if old > rest:
                new = wp.max(old + sp.decay_per_step, rest)
            elif old < rest:
                new = wp.min(old - sp.decay_per_step, rest)
            if new != old:
                syn.w[s] = new
                n_changed += 1
                n_bytes += wp.int64(4)
                post = s // syn.inputs_per_cell
                for b in range(batch):
                    c = b * n + pre
                    i_pre = cells.syn_trace[c] * sp.syn_decay
                    n_bytes += wp.int64(8)
                    if cells.last_spike_step[c] == step:
                        i_pre += 1.0
                    if i_pre > 0.0:
                        wp.atomic_add(cells.syn_arrival, b * n + post, to_fixed((new - old) * i_pre))
                        n_atomics += 1
                        n_bytes += wp.int64(16)
    add_work(work, step, DECAY, 0, n_synapses, n_atomics, n_bytes, n_changed, 0)


@wp.kernel
def propagate_spikes(
    clock: wp.array(dtype=wp.int32),
    log: SpikeLog,
    syn: Synapses,
    cells: CellState,
    act: ActiveSet,
    sp: StdpParams,
    tr: Transmission,
    ctl: Control,
    exciter_on: wp.array(dtype=wp.int32),
    exciter_off: wp.array(dtype=wp.int32),
    threads: int,
    lanes: int,
):
    """One step's synapse work as its own launch."""
    if ctl.live[0] == 0:
        return  # the run ended earlier in this captured block
    propagate_share(clock[0], log, syn, cells, act, sp, tr, ctl, exciter_on, exciter_off, wp.tid(), threads, lanes)


@wp.kernel
def decay_weights(clock: wp.array(dtype=wp.int32), syn: Synapses, cells: CellState, sp: StdpParams,
                  live: wp.array(dtype=wp.int32), work: WorkCounters):
    """Eq. 7's decay term as its own launch, one thread per synapse."""
    if live[0] == 0:
        return  # the run ended earlier in this captured block: no step, so no decay
    decay_share(clock[0], syn, cells, sp, wp.tid(), syn.pre.shape[0], work)
