"""The changing state of a sheet: every array a step reads or writes, for a batch of trials.

Cells are addressed by slot c = b * N + i (cell i of trial b). One trial serves exploration and
the wave; navigation runs every start as its own trial over the same weights, in one launch.
"""

from __future__ import annotations

import numpy as np
import warp as wp

from .. import kernels as K
from .network import Network
from .sizes import next_power_of_two, pair_window_steps

NEVER = -(1 << 30)
"""Spike step of a cell that has not fired."""


def ring_steps_for(params) -> int:
    """Steps of spike history the log's step ring keeps: more than the longest look-back of any
    kernel (an input's active window, exploration's pair window), at least 512."""
    from .kernel_params import active_steps

    return next_power_of_two(max(512, active_steps(params) + 2, pair_window_steps(params) + 2))


class SheetState:
    """Device arrays of one batch of trials over a `Network`."""

    def __init__(self, network: Network, batch: int = 1, ring_steps: int | None = None,
                 log_capacity: int | None = None, active_lists: int | None = None):
        self.network = network
        self.batch = int(batch)
        n = network.cell_count
        slots = self.batch * n
        self.slot_count = slots
        cap = log_capacity or next_power_of_two(max(1 << 19, 8 * slots))
        ring_steps = ring_steps or ring_steps_for(network.params)
        with wp.ScopedDevice(network.device):
            c = K.CellState()
            c.u = wp.zeros(slots, dtype=float)  # mV
            c.ca = wp.zeros(slots, dtype=float)  # nA, i_Ca of Eq. 2
            c.refractory = wp.zeros(slots, dtype=wp.int32)  # steps left
            c.syn_sum = wp.zeros(slots, dtype=float)  # nA, sum_j w_j i_j of Eq. 3
            c.syn_arrival = wp.zeros(slots, dtype=wp.int64)  # fixed point 2^-32 nA, added next step
            c.active_inputs = wp.zeros(slots, dtype=wp.int32)  # inputs with H(i_j) = 1
            c.syn_trace = wp.zeros(slots, dtype=float)  # i_j per unit weight, dimensionless
            c.stdp_trace = wp.zeros(slots, dtype=float)  # Eq. 7 trace, dimensionless
            c.last_spike_step = wp.zeros(slots, dtype=wp.int32)  # step (NEVER: none)
            c.prev_spike_step = wp.zeros(slots, dtype=wp.int32)  # step (NEVER: none)
            c.first_spike_step = wp.zeros(slots, dtype=wp.int32)  # step since reset (-1: none)
            c.spike_total = wp.zeros(slots, dtype=wp.int32)  # spikes since reset
            c.last_update = wp.zeros(slots, dtype=wp.int32)  # step of the latest integration
            c.cell_count = n
            self.cells = c
            t = K.Trials()
            t.count = self.batch
            t.key = wp.zeros(self.batch, dtype=wp.int32)  # noise key of each trial
            t.steps = wp.zeros(self.batch, dtype=wp.int32)  # steps each trial has run
            t.done = wp.zeros(self.batch, dtype=wp.int32)  # 1: finished (frozen)
            t.spikes = wp.zeros(self.batch, dtype=wp.int32)  # spikes of the current step
            t.first_spikes = wp.zeros(self.batch, dtype=wp.int32)  # first spikes of the current step
            t.inhibition_drive = wp.zeros(self.batch, dtype=float)  # i_e of Eq. 4
            t.inhibition_current = wp.zeros(self.batch, dtype=float)  # nA, i_inh of Eq. 6
            t.force = wp.zeros(2 * self.batch, dtype=wp.int64)  # fixed point, Eq. 10
            self.trials = t
            self.clock = wp.zeros(1, dtype=wp.int32)
            """[1] the global step."""
            self.health = wp.zeros(1, dtype=wp.int32)
            """[1] 1 + first step with a non-finite or runaway membrane (0: healthy)."""
            log = K.SpikeLog()
            log.cell = wp.zeros(cap, dtype=wp.int32)
            log.step = wp.zeros(cap, dtype=wp.int32)
            log.head = wp.zeros(1, dtype=wp.int64)
            log.capacity = cap
            log.step_start = wp.zeros(ring_steps, dtype=wp.int64)
            log.ring_steps = ring_steps
            log.overflow = wp.zeros(1, dtype=wp.int32)
            self.log = log
            lists = active_lists or (64 if network.device.is_cuda else 1)
            a = K.ActiveSet()
            a.enabled = 0
            a.lists = lists
            a.sub_capacity = -(-slots // lists)
            a.cells = wp.zeros(2 * lists * a.sub_capacity, dtype=wp.int32)
            a.count = wp.zeros(2 * lists, dtype=wp.int32)
            a.flag = wp.zeros(slots, dtype=wp.int32)
            self.active = a
            self.exciter_amplitude = wp.zeros(n, dtype=float)
            """[N] nA of each cell's exciter."""
            self.exciter_on = wp.zeros(n, dtype=wp.int32)
            """[N] first global step the exciter is on."""
            self.exciter_off = wp.zeros(n, dtype=wp.int32)
            """[N] first global step it is off again."""
        self.reset(0)

    def reset(self, step: int, keys: np.ndarray | None = None) -> None:
        """Every cell at rest, no spikes remembered, each trial's clock at 0; weights, the global
        clock and the spike log's contents are kept. `keys` sets each trial's noise key."""
        p = self.network.params.neuron
        c = self.cells
        c.u.fill_(p.u_rest)
        for a in (c.ca, c.syn_sum, c.syn_trace, c.stdp_trace, c.refractory, c.syn_arrival, c.active_inputs,
                  c.spike_total):
            a.zero_()
        c.last_spike_step.fill_(NEVER)
        c.prev_spike_step.fill_(NEVER)
        c.first_spike_step.fill_(-1)
        c.last_update.fill_(step - 1)
        t = self.trials
        for a in (t.steps, t.done, t.spikes, t.first_spikes, t.inhibition_drive, t.inhibition_current, t.force):
            a.zero_()
        if keys is not None:
            t.key.assign(np.asarray(keys, np.int32))
        self.active.count.zero_()
        self.active.flag.zero_()
        self.log.overflow.zero_()
        self.exciter_on.zero_()
        self.exciter_off.zero_()

    def set_exciters(self, amplitude: np.ndarray, on_step: np.ndarray, off_step: np.ndarray) -> None:
        self.exciter_amplitude.assign(np.asarray(amplitude, np.float32))
        self.exciter_on.assign(np.asarray(on_step, np.int32))
        self.exciter_off.assign(np.asarray(off_step, np.int32))
