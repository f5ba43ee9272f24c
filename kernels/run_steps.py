"""Many steps in one launch: the step's three launches as phases of one persistent kernel.

`run_steps` loops over steps on the device until the phase's stop condition holds or the host's
block of steps is used up (`Control.running`), with a barrier where a launch boundary was:
  integrate_share            (integrate_cells)
  -- barrier --
  propagate_share            (propagate_spikes)        coactivity_share  (accumulate_coactivity)
  [-- barrier -- decay_share (decay_weights), only with Eq. 7's a != 0]
  end_share                  (end_step)
  -- barrier --
end_share runs beside propagate_share: it reads only what integration wrote (the step's spike
count, force and first spikes), and nothing of the step's synapse work reads what it writes.
Every thread keeps the step number in a register, so no phase reads the clock it advances.

With one thread block the barrier is the block's own (`__syncthreads`, or Warp's CPU fibers with
`wp.config.enable_cpu_blocks`); with several it is a grid barrier on a counter, which is safe
only while every block is resident at once: the host launches at most as many blocks as the
kernel's launch bounds guarantee to fit (one or two a multiprocessor).
"""

import warp as wp

from .coactivity import PairTable, coactivity_share
from .inhibition import Inhibition
from .navigation import Agent, FreeSpace
from .neuron import Drive, NeuronParams, integrate_share
from .options import MODULE_OPTIONS
from .state import ActiveSet, CellState, SpikeLog, Trials
from .stdp import StdpParams
from .step import Control, end_share
from .synapse import Synapses, Transmission, decay_share, propagate_share

wp.set_module_options(MODULE_OPTIONS)


@wp.func_native("""
#if defined(__CUDA_ARCH__)
__syncthreads();
if (blocks > 1) {
    if (threadIdx.x == 0) {
        // arrivals only grow (the host zeroes the counter before each launch): this block's
        // barrier is complete once the count reaches the next multiple of the block count
        __threadfence();
        int arrival = atomicAdd((int*)barrier.data, 1);
        int target = (arrival / blocks + 1) * blocks;
        volatile int* count = (volatile int*)barrier.data;
        while (*count < target) {
        }
        __threadfence();
    }
    __syncthreads();
}
#else
WP_TILE_SYNC();
#endif
""")
def step_barrier(barrier: wp.array(dtype=wp.int32), blocks: int): ...


@wp.func
def run_steps_body(
    p: NeuronParams,
    drive: Drive,
    cells: CellState,
    trials: Trials,
    act: ActiveSet,
    clock: wp.array(dtype=wp.int32),
    cell_position: wp.array(dtype=wp.vec2),
    log: SpikeLog,
    health: wp.array(dtype=wp.int32),
    ctl: Control,
    syn: Synapses,
    sp: StdpParams,
    tr: Transmission,
    exciter_on: wp.array(dtype=wp.int32),
    exciter_off: wp.array(dtype=wp.int32),
    transmit: int,
    decay: int,
    lanes: int,
    table: PairTable,
    window_steps: int,
    amount_by_lag: wp.array(dtype=wp.int64),
    since: int,
    coactivity: int,
    inh: Inhibition,
    agent: Agent,
    space: FreeSpace,
    barrier: wp.array(dtype=wp.int32),
    blocks: int,
    tid: int,
    threads: int,
):
    step = clock[0]
    while ctl.running[0] != 0:
        integrate_share(p, drive, cells, trials, act, step, cell_position, log, health, tid, threads, ctl.work)
        step_barrier(barrier, blocks)
        if transmit != 0:
            propagate_share(step, log, syn, cells, act, sp, tr, ctl, exciter_on, exciter_off, tid, threads, lanes)
            if decay != 0:  # decay reads every weight the spikes' synapses have just changed
                step_barrier(barrier, blocks)
                decay_share(step, syn, cells, sp, tid, threads, ctl.work)
        if coactivity != 0:
            coactivity_share(step, log, table, window_steps, amount_by_lag, since, tid, threads, ctl.work)
        end_share(step, clock, log, trials, inh, agent, space, ctl, tid, threads)
        step_barrier(barrier, blocks)
        step += 1


def make_run_steps(block_dim: int, blocks_per_sm: int):
    """`run_steps` for blocks of `block_dim` threads, at least `blocks_per_sm` of which fit on a
    multiprocessor (CUDA launch bounds), each variant in a module of its own."""

    def run_steps(
        p: NeuronParams,
        drive: Drive,
        cells: CellState,
        trials: Trials,
        act: ActiveSet,
        clock: wp.array(dtype=wp.int32),
        cell_position: wp.array(dtype=wp.vec2),
        log: SpikeLog,
        health: wp.array(dtype=wp.int32),
        ctl: Control,
        syn: Synapses,
        sp: StdpParams,
        tr: Transmission,
        exciter_on: wp.array(dtype=wp.int32),
        exciter_off: wp.array(dtype=wp.int32),
        transmit: int,
        decay: int,
        lanes: int,
        table: PairTable,
        window_steps: int,
        amount_by_lag: wp.array(dtype=wp.int64),
        since: int,
        coactivity: int,
        inh: Inhibition,
        agent: Agent,
        space: FreeSpace,
        barrier: wp.array(dtype=wp.int32),
        blocks: int,
    ):
        block, lane = wp.tid()
        width = wp.block_dim()
        run_steps_body(p, drive, cells, trials, act, clock, cell_position, log, health, ctl, syn, sp, tr,
                       exciter_on, exciter_off, transmit, decay, lanes, table, window_steps, amount_by_lag,
                       since, coactivity, inh, agent, space, barrier, blocks, block * width + lane,
                       blocks * width)

    return wp.kernel(run_steps, enable_backward=False, launch_bounds=(block_dim, blocks_per_sm),
                     module="unique", module_options=dict(MODULE_OPTIONS),
                     name=f"run_steps_{block_dim}_{blocks_per_sm}")
