"""Warp kernels of wavewarp: one neuron per thread, one synapse per thread for plasticity.

A step is three launches: `integrate_cells` (Eq. 1-3, 6), then `propagate_spikes` (Eq. 3, 7-8)
or `accumulate_coactivity` (exploration), then `end_step` (Eq. 4-6, 10-11, the clock and the
stop condition). Imported only as `wavewarp.kernels`; nothing here imports the host package.
"""

from .coactivity import PairTable, accumulate_coactivity
from .inhibition import Inhibition
from .navigation import Agent, FreeSpace
from .neuron import Drive, NeuronParams, catch_up_cells, integrate_cells
from .noise import BOX_MULLER, UNIFORM4
from .sight import in_sight
from .state import ActiveSet, CellState, SpikeLog, Trials
from .step import Control, end_step
from .stdp import StdpParams
from .svf import accumulate_svf, finish_svf
from .synapse import Synapses, Transmission, decay_weights, propagate_spikes
from .work import WorkCounters

__all__ = [
    "BOX_MULLER",
    "UNIFORM4",
    "ActiveSet",
    "Agent",
    "CellState",
    "Control",
    "Drive",
    "FreeSpace",
    "Inhibition",
    "NeuronParams",
    "PairTable",
    "SpikeLog",
    "StdpParams",
    "Synapses",
    "Transmission",
    "Trials",
    "WorkCounters",
    "accumulate_coactivity",
    "accumulate_svf",
    "catch_up_cells",
    "decay_weights",
    "end_step",
    "finish_svf",
    "in_sight",
    "integrate_cells",
    "propagate_spikes",
]
