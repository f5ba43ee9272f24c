"""Many independent networks in one launch: one thread block a member, each running `run_steps`.

A batch member is a whole network with its own arrays (cells, synapses, weights, spike log, pair
table, agent, clock and stop condition) and its own per-phase constants. `Member` bundles exactly
the arguments one `run_steps` launch takes, and `run_members` gives block b the arguments of
member b: every block runs the single network's step loop (`run_steps_body`) unchanged, with its
barrier the block's own. Nothing in a block reads or writes another member's arrays, so a member
gets the spikes it gets alone; a member whose stop condition holds ends its loop while the other
blocks go on, and the launch ends when every member's block of steps is done.

Members may differ in cell count, parameters (every one that a phase passes as data: all of
them, since none is a compile-time constant) and phase: a member exploring and one sending its
wave share a launch. What they share is the launch's threads per block.
"""

import warp as wp

from .coactivity import PairTable
from .inhibition import Inhibition
from .navigation import Agent, FreeSpace
from .neuron import Drive, NeuronParams
from .options import MODULE_OPTIONS
from .run_steps import make_run_steps, run_steps_body
from .state import ActiveSet, CellState, SpikeLog, Trials
from .stdp import StdpParams
from .step import Control
from .synapse import Synapses, Transmission

wp.set_module_options(MODULE_OPTIONS)


@wp.struct
class Member:
    """The arguments of one network's `run_steps` launch, less its block count (one)."""

    p: NeuronParams
    drive: Drive
    cells: CellState
    trials: Trials
    act: ActiveSet
    clock: wp.array(dtype=wp.int32)
    cell_position: wp.array(dtype=wp.vec2)
    log: SpikeLog
    health: wp.array(dtype=wp.int32)
    ctl: Control
    syn: Synapses
    sp: StdpParams
    tr: Transmission
    exciter_on: wp.array(dtype=wp.int32)
    exciter_off: wp.array(dtype=wp.int32)
    transmit: int
    decay: int
    lanes: int
    table: PairTable
    window_steps: int
    amount_by_lag: wp.array(dtype=wp.int64)
    since: int
    coactivity: int
    inh: Inhibition
    agent: Agent
    space: FreeSpace
    barrier: wp.array(dtype=wp.int32)


def make_run_members(block_dim: int):
    """`run_members` for blocks of `block_dim` threads, in a module of its own. A member's block
    needs no other block resident (its barrier is the block's own), so the grid may hold any
    number of members. The module is compiled with the options of the single network's
    `run_steps` module (floating-point contraction, fast math, determinism, ...): the same step
    loop compiled otherwise could round otherwise, and a member would no longer get the spikes
    it gets alone."""
    single = make_run_steps(block_dim, 1)
    options = {k: v for k, v in single.module.options.items() if k != "block_dim"}  # the launch sets it

    def run_members(members: wp.array(dtype=Member)):
        block, lane = wp.tid()
        m = members[block]
        run_steps_body(m.p, m.drive, m.cells, m.trials, m.act, m.clock, m.cell_position, m.log, m.health, m.ctl,
                       m.syn, m.sp, m.tr, m.exciter_on, m.exciter_off, m.transmit, m.decay, m.lanes, m.table,
                       m.window_steps, m.amount_by_lag, m.since, m.coactivity, m.inh, m.agent, m.space, m.barrier,
                       1, lane, wp.block_dim())

    return wp.kernel(run_members, enable_backward=False, module="unique", name=f"run_members_{block_dim}",
                     module_options=options)
