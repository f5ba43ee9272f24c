"""The device structs every step kernel shares: per-cell state, per-trial state, the spike log
and the active set, with the small helpers that read and write them.

Cells are addressed by *slot* c = b * cell_count + i: cell i of trial b. A phase runs one trial
(explore, wave) or a batch of trials over the same weights (navigation, repeated trials).
"""

import warp as wp

from .options import MODULE_OPTIONS

wp.set_module_options(MODULE_OPTIONS)


@wp.struct
class CellState:
    """What changes per cell slot; units as in wavewarp/model/state.py."""

    u: wp.array(dtype=float)  # membrane potential, mV
    ca: wp.array(dtype=float)  # adaptation current i_Ca, nA
    refractory: wp.array(dtype=wp.int32)  # steps left at reset
    syn_sum: wp.array(dtype=float)  # sum_j w_j i_j of Eq. 3, nA
    syn_arrival: wp.array(dtype=wp.int64)  # fixed point, added to syn_sum next step
    active_inputs: wp.array(dtype=wp.int32)  # inputs with H(i_j) = 1 in Eq. 3
    syn_trace: wp.array(dtype=float)  # i_j this cell's synapses carry, per unit weight
    stdp_trace: wp.array(dtype=float)  # sum exp(-lag / tau_stdp) over earlier spikes (Eq. 7)
    last_spike_step: wp.array(dtype=wp.int32)
    prev_spike_step: wp.array(dtype=wp.int32)
    first_spike_step: wp.array(dtype=wp.int32)  # -1: not yet
    spike_total: wp.array(dtype=wp.int32)
    last_update: wp.array(dtype=wp.int32)  # step of the cell's latest integration
    cell_count: int  # N, cells per trial


@wp.struct
class Trials:
    """Per-trial state of a batch: each trial has its own noise, clock, inhibition and force."""

    count: int  # B
    key: wp.array(dtype=wp.int32)  # [B] noise key: a trial's noise depends on it, not on its slot
    steps: wp.array(dtype=wp.int32)  # [B] steps this trial has run (its own clock)
    done: wp.array(dtype=wp.int32)  # [B] 1: finished, its cells are frozen
    spikes: wp.array(dtype=wp.int32)  # [B] spikes of the current step
    first_spikes: wp.array(dtype=wp.int32)  # [B] cells that fired for the first time this step
    inhibition_drive: wp.array(dtype=float)  # [B] i_e of Eq. 4
    inhibition_current: wp.array(dtype=float)  # [B] i_inh of Eq. 6, felt by every cell next step
    force: wp.array(dtype=wp.int64)  # [2B] fixed-point sum of (x_j - x_a) over this step's spikes


@wp.struct
class SpikeLog:
    """Ring of spike events; `head[0]` counts every spike ever appended.

    `step_start[s % ring_steps]` holds the head at the start of step s, so the spikes of a recent
    step s are the events [step_start[s], step_start[s + 1]) (the current step ends at `head`).
    """

    cell: wp.array(dtype=wp.int32)  # cell slot
    step: wp.array(dtype=wp.int32)
    head: wp.array(dtype=wp.int64)
    capacity: int
    step_start: wp.array(dtype=wp.int64)
    ring_steps: int
    overflow: wp.array(dtype=wp.int32)  # [1] set when events still needed were overwritten


@wp.struct
class ActiveSet:
    """Cell slots to integrate next step, when a phase lets quiet cells be updated lazily.

    Kernels of step n read the lists of parity n % 2 and push into those of parity (n + 1) % 2.
    Each parity has `lists` sub-lists (a power of two); slot c always goes to sub-list
    c % lists, so each holds at most `sub_capacity` slots and pushes spread over `lists`
    counters instead of contending for one. `flag[c]` is 1 while c is listed for the next step,
    so a cell is pushed once."""

    enabled: int
    lists: int
    sub_capacity: int  # ceil(B * N / lists)
    cells: wp.array(dtype=wp.int32)  # [2 * lists * sub_capacity]
    count: wp.array(dtype=wp.int32)  # [2 * lists]
    flag: wp.array(dtype=wp.int32)  # [B * N]


@wp.func
def append_spike(log: SpikeLog, cell: int, step: int):
    slot = wp.atomic_add(log.head, 0, wp.int64(1))
    k = int(slot % wp.int64(log.capacity))
    log.cell[k] = cell
    log.step[k] = step


@wp.func
def step_event_range(log: SpikeLog, step: int, current_step: int):
    """First event and event count of a recent `step` (the current step ends at the log head)."""
    first = log.step_start[step % log.ring_steps]
    last = log.head[0]
    if step < current_step:
        last = log.step_start[(step + 1) % log.ring_steps]
    return first, int(last - first)


@wp.func
def event_cell(log: SpikeLog, event: wp.int64):
    return log.cell[int(event % wp.int64(log.capacity))]


@wp.func
def list_slot(act: ActiveSet, c: int, parity: int):
    """Append slot c to its sub-list of `parity` (the caller makes sure it is not listed yet)."""
    r = parity * act.lists + (c & (act.lists - 1))
    act.cells[r * act.sub_capacity + wp.atomic_add(act.count, r, 1)] = c


@wp.func
def trial_of(c: int, n: int, inv_n: wp.float64):
    """Trial b of slot c = b n + i without an integer division: a float64 estimate, corrected."""
    b = int(0)
    if c >= n:
        b = int(wp.float64(c) * inv_n)
        if b * n > c:
            b -= 1
        elif (b + 1) * n <= c:
            b += 1
    return b
