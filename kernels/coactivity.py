"""Exploration: spike-pair co-activity accumulated per candidate synapse in a hash table.

Every spike pairs with the spikes of other cells in the preceding `window_steps` (and earlier
in the same step's list), adding exp(-|t_i - t_j| / tau) to the unordered pair (i, j). Only pairs
that actually fired together get an entry, so memory follows co-activity, never N^2.
Amounts are fixed point, so the table's contents do not depend on thread order, and they are
read from a table of exp(-lag / tau) per lag in steps made on the host, so they do not depend on
the device's exp either: CPU and CUDA build the same table from the same spikes.
"""

import warp as wp

from .options import MODULE_OPTIONS
from .state import SpikeLog, event_cell, step_event_range
from .work import COACTIVITY, WorkCounters, add_work

wp.set_module_options(MODULE_OPTIONS)

EMPTY = wp.constant(wp.int64(-1))


@wp.struct
class PairTable:
    keys: wp.array(dtype=wp.int64)  # [capacity] lo * cell_count + hi, or -1 when empty
    values: wp.array(dtype=wp.int64)  # [capacity] fixed-point co-activity
    mask: wp.int64  # capacity - 1 (capacity is a power of two)
    cell_count: int
    overflow: wp.array(dtype=wp.int32)  # [1] insertions that found no free slot


@wp.func
def slot_of(key: wp.int64, mask: wp.int64):
    h = wp.uint64(key) * wp.uint64(11400714819323198485)  # Fibonacci hashing
    return wp.int64(h >> wp.uint64(29)) & mask


@wp.func
def pair_table_add(t: PairTable, key: wp.int64, amount: wp.int64):
    """Add `amount` to `key`'s entry (made on first use); returns the probes it took, each a
    compare-and-swap, after which one add (the amount, or the overflow count) follows."""
    h = slot_of(key, t.mask)
    probes = wp.int64(0)
    while probes <= t.mask:
        old = wp.atomic_cas(t.keys, int(h), EMPTY, key)
        if old == EMPTY or old == key:
            wp.atomic_add(t.values, int(h), amount)
            return int(probes) + 1
        h = (h + wp.int64(1)) & t.mask
        probes += wp.int64(1)
    wp.atomic_add(t.overflow, 0, 1)
    return int(probes)


@wp.func
def coactivity_share(
    step: int,
    log: SpikeLog,
    table: PairTable,
    window_steps: int,
    amount_by_lag: wp.array(dtype=wp.int64),
    since: int,
    tid: int,
    threads: int,
    work: WorkCounters,
):
    """Thread `tid`'s share of step `step`'s spikes, out of `threads`: each pairs with the
    window's earlier spikes."""
    first, count = step_event_range(log, step, step)
    oldest = wp.max(step - window_steps, since)  # spikes of this phase only
    window_first = log.step_start[oldest % log.ring_steps]
    n_scanned = int(0)  # work counted (kernels/work.py)
    n_probes = int(0)
    n_atomics = int(0)
    n_bytes = wp.int64(0)
    for k in range(tid, count, threads):
        me = first + wp.int64(k)
        i = event_cell(log, me)
        n_bytes += wp.int64(4)
        e = window_first
        while e < me:
            j = event_cell(log, e)
            n_scanned += 1
            n_bytes += wp.int64(4)
            if j != i:
                lag = step - log.step[int(e % wp.int64(log.capacity))]
                lo = wp.min(i, j)
                hi = wp.max(i, j)
                key = wp.int64(lo) * wp.int64(table.cell_count) + wp.int64(hi)
                probes = pair_table_add(table, key, amount_by_lag[lag])
                n_probes += probes
                n_atomics += probes + 1
                n_bytes += wp.int64(12 + 16 * probes + 16)
            e += wp.int64(1)
    add_work(work, step, COACTIVITY, 0, 0, n_atomics, n_bytes, n_scanned, n_probes)


@wp.kernel
def accumulate_coactivity(
    clock: wp.array(dtype=wp.int32),
    log: SpikeLog,
    table: PairTable,
    window_steps: int,
    amount_by_lag: wp.array(dtype=wp.int64),
    since: int,
    live: wp.array(dtype=wp.int32),
    threads: int,
    work: WorkCounters,
):
    """One step's pairs as its own launch."""
    if live[0] == 0:
        return  # the run ended earlier in this captured block
    coactivity_share(clock[0], log, table, window_steps, amount_by_lag, since, wp.tid(), threads, work)
