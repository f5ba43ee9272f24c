"""Reading the spike log: which event a thread handles, and its cell."""

import warp as wp

from .neuron import SpikeLog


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
