"""Work counters: what each step's kernels touch, counted on the device when asked.

Counting is off unless the host turns it on (`WorkCounters.enabled`); it never writes the
model's state, so a run's results are bit-identical with it on or off. Each thread counts its
share of a step in registers and adds the totals once, at the end of its share, into
`counts[step % rows, stage * QUANTITIES + quantity]`; with `rows` at least the steps of a run
the host reads every step apart, with one row it reads the run's totals.

Stages: INTEGRATE (integrate_cells), PROPAGATE (propagate_spikes), DECAY (decay_weights),
COACTIVITY (accumulate_coactivity), END (end_step); quantities, per stage:
  CELLS     cells integrated (INTEGRATE only: the slots that ran Eq. 1-3; a finished trial's
            slots are read but skipped and not counted)
  SYNAPSES  synapse slots visited: PROPAGATE each outgoing synapse of a spike of the step, the
            m input slots of each spike while plastic (the postsynaptic rule), each outgoing
            synapse of a spike whose input expires now; DECAY every slot of the table
  ATOMICS   every wp.atomic_add and wp.atomic_cas the stage executes (each probe of the pair
            table is one compare-and-swap); the counting's own adds are not counted
  BYTES     the byte model below
  EVENTS    INTEGRATE spikes; PROPAGATE spikes read from the log (this step's and the expiring
            step's); DECAY weights changed; COACTIVITY earlier spikes scanned in the window (the
            pairs looked at); END trials
  EXTRA     INTEGRATE catch-ups of quiet cells; PROPAGATE pushes onto the active set;
            COACTIVITY probes of the pair table

Byte model: each element a counted item loads counts once (4 bytes for an int32 or float32, 8
for an int64 or vec2), each element it stores once more, and an atomic counts its element twice
(load and store), whether or not a cache would serve it. Per-step scalars (the clock, the log's
head and step ring, the stop rule's fields) are left out, except in END, whose work they are.
The raster reads of the line-of-sight test (a sensory bump with `sight_gate`) are left out.
Per item:
  INTEGRATE  a thread's first slot of a trial  12: done, steps, inhibition; +4 the noise key
             with noise; +8 the bump's centre with a bump (per thread, so more threads read more)
             a cell integrated  24: u, ca, refractory loaded and stored
             lazy               +4 its slot from the active set (read for skipped slots too),
                                +8 last_update loaded and stored, +4 active_inputs, and +12 a
                                push onto the next list (its count atomically, the slot stored)
                                or +4 its flag cleared; +4 each sub-list's count
             a catch-up         +40: u, ca, syn_sum, syn_trace, stdp_trace loaded and stored
             synaptic phase     +44: syn_sum (4+4), syn_arrival (8+8), syn_trace (4+4),
                                stdp_trace (4+4), last_spike_step (4); +8 active_inputs and
                                Eq. 3's gain when the summed current is not 0 (supralinear)
             a bump             +8 the cell's position
             exciters on        +8 the exciter's on and off steps, +4 its amplitude when on
             silenced cells     +4 the cell's flag (when not refractory)
             a blow-up          +8 the health flag's compare-and-swap
             a spike            +52: prev_spike_step, last_spike_step (load and store),
                                spike_total (load and store), the log's cell and step, the
                                log's head (atomic, 16), the trial's spike count (atomic, 8);
                                +12 a first spike (first_spike_step, the trial's first spikes
                                atomic); +48 a pull on the agent (the centre and the position,
                                two atomic fixed-point adds of 16)
  PROPAGATE  a spike of the step  24: its log entry, out_start (2), prev_spike_step, syn_trace,
                                stdp_trace
             a delivery           24: out_synapse, w, syn_arrival (atomic, 16); +8 active_inputs
                                (atomic) when the input becomes active; plastic +16 the target's
                                stdp_trace, last_update, last_spike_step and the weight stored;
                                lazy +8 the target's flag (compare-and-swap), +12 a push
             a postsynaptic visit 4: pre; +4 the input's last_spike_step; +20 when the rule
                                applies (last_update, w loaded and stored, stdp_trace,
                                syn_trace); +16 the current's correction (atomic)
             an expiring spike    8: its log entry, last_spike_step; +8 out_start when it expires
             an expiry            12: out_synapse, active_inputs (atomic)
             lazy bookkeeping     4 a sub-list's count cleared; an exciter listed 12 (its cell,
                                on and off steps), +8 its flag's compare-and-swap, +12 a push
  DECAY      a slot               4: pre; +8 w and w_explored of a used slot; +4 the weight
                                stored when it changed, then per trial +8 the presynaptic
                                syn_trace and last_spike_step, +16 the correction (atomic)
  COACTIVITY a spike              4: its log entry
             a window entry       4: its cell; +12 its step and exp(-lag / tau) for another cell;
                                per probe 16 (a compare-and-swap of an int64 key), +16 the
                                amount added (atomic; the overflow count, when no slot is
                                free, is counted alike)
  END        a trial              16: steps (load and store), done, first spikes stored, spike
                                count stored; +16 when running: inhibition drive (load and
                                store), current, the step's spikes; an agent +64 (position,
                                velocity loaded and stored, the force loaded and cleared) and 8
                                a target, +12 the end of a trial (done stored, the count of
                                finished trials atomic)
             the step             56: the log's head and two ring slots, the ring slot stored,
                                the stop rule's step, the front, the block's count (load and
                                store), the clock and the flags stored
"""

import warp as wp

from .options import MODULE_OPTIONS

wp.set_module_options(MODULE_OPTIONS)

INTEGRATE = wp.constant(0)
PROPAGATE = wp.constant(1)
DECAY = wp.constant(2)
COACTIVITY = wp.constant(3)
END = wp.constant(4)
STAGES = wp.constant(5)

CELLS = wp.constant(0)
SYNAPSES = wp.constant(1)
ATOMICS = wp.constant(2)
BYTES = wp.constant(3)
EVENTS = wp.constant(4)
EXTRA = wp.constant(5)
QUANTITIES = wp.constant(6)
COLUMNS = STAGES * QUANTITIES


@wp.struct
class WorkCounters:
    enabled: int  # 1: count (the kernels read nothing else of this struct otherwise)
    rows: int  # rows of counts: a step adds into row step % rows
    counts: wp.array2d(dtype=wp.int64)  # [rows, STAGES * QUANTITIES]


@wp.func
def add_work(work: WorkCounters, step: int, stage: int, cells: int, synapses: int, atomics: int,
             nbytes: wp.int64, events: int, extra: int):
    """A thread's counts of its share of one stage of `step`, added once."""
    if work.enabled != 0:
        row = step % work.rows
        base = stage * QUANTITIES
        if cells != 0:
            wp.atomic_add(work.counts, row, base + CELLS, wp.int64(cells))
        if synapses != 0:
            wp.atomic_add(work.counts, row, base + SYNAPSES, wp.int64(synapses))
        if atomics != 0:
            wp.atomic_add(work.counts, row, base + ATOMICS, wp.int64(atomics))
        if nbytes != wp.int64(0):
            wp.atomic_add(work.counts, row, base + BYTES, nbytes)
        if events != 0:
            wp.atomic_add(work.counts, row, base + EVENTS, wp.int64(events))
        if extra != 0:
            wp.atomic_add(work.counts, row, base + EXTRA, wp.int64(extra))
