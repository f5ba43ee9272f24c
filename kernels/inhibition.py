"""Global inhibition (Eq. 4-6) and the end of a step: one thread for the whole sheet."""

import warp as wp

from .neuron import SpikeLog

wp.set_module_options({"enable_backward": False})


@wp.struct
class Inhibition:
    drive: wp.array(dtype=float)  # [1] i_e of Eq. 4 (spikes, decaying)
    current: wp.array(dtype=float)  # [1] i_inh of Eq. 6 seen by every cell next step, nA
    decay: float  # exp(-dt / tau_e)
    increment: float  # a_e, added to i_e per spike
    threshold: float  # I_e0
    gain: float  # a_inh times the proportionality of Eq. 5, nA per unit above threshold


@wp.kernel
def end_step(clock: wp.array(dtype=wp.int32), log: SpikeLog, inh: Inhibition):
    step = clock[0]
    head = log.head[0]
    count = head - log.step_start[step % log.ring_steps]
    if count > wp.int64(log.step_capacity):
        log.overflow[0] = 1
    i_e = inh.drive[0] * inh.decay + inh.increment * float(count)  # Eq. 4
    inh.drive[0] = i_e
    inh.current[0] = inh.gain * wp.max(i_e - inh.threshold, 0.0)  # Eq. 5-6
    log.step_start[(step + 1) % log.ring_steps] = head
    clock[0] = step + 1
