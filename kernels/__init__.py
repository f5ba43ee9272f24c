"""Warp kernels of wavewarp: one neuron per thread, one synapse per thread for plasticity.

Imported only as `wavewarp.kernels`; nothing here imports the host package.
"""

from .coactivity import PairTable, accumulate_coactivity
from .inhibition import Inhibition, end_step
from .navigation import Agent, FreeSpace, move_agent
from .neuron import Drive, NeuronParams, SpikeLog, integrate_neurons
from .stdp import StdpParams, decay_weights, stdp_on_post, stdp_on_pre
from .synapse import Synapses, deliver_spikes, expire_spikes

__all__ = [
    "Agent",
    "Drive",
    "FreeSpace",
    "Inhibition",
    "NeuronParams",
    "PairTable",
    "SpikeLog",
    "StdpParams",
    "Synapses",
    "accumulate_coactivity",
    "decay_weights",
    "deliver_spikes",
    "end_step",
    "expire_spikes",
    "integrate_neurons",
    "move_agent",
    "stdp_on_post",
    "stdp_on_pre",
]
