"""Global inhibition (Eq. 4-6), one value per trial."""

import warp as wp

from .options import MODULE_OPTIONS
from .state import Trials

wp.set_module_options(MODULE_OPTIONS)


@wp.struct
class Inhibition:
    decay: float  # exp(-dt / tau_e)
    increment: float  # a_e, added to i_e per spike
    threshold: float  # I_e0
    gain: float  # a_inh times the proportionality of Eq. 5, nA per unit above threshold


@wp.func
def update_inhibition(inh: Inhibition, trials: Trials, b: int, spikes: int):
    i_e = trials.inhibition_drive[b] * inh.decay + inh.increment * float(spikes)  # Eq. 4
    trials.inhibition_drive[b] = i_e
    trials.inhibition_current[b] = inh.gain * wp.max(i_e - inh.threshold, 0.0)  # Eq. 5-6
