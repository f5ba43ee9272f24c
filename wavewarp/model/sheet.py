"""A sheet: a `Network`, one `SheetState` and a `Stepper`, behind one object.

Explore and wave use it as it is; navigation builds a batched state over the same network.
The attributes forward to the parts, so a test or a notebook can read `sheet.u` or step it.
"""

from __future__ import annotations

import numpy as np

from .kernel_params import PhaseSettings, active_steps
from .network import Network
from .params import ModelParameters
from .state import SheetState
from .stepper import Stepper

_STATE_ARRAYS = ("u", "ca", "refractory", "syn_sum", "syn_arrival", "active_inputs", "syn_trace", "stdp_trace",
                 "last_spike_step", "prev_spike_step", "first_spike_step", "spike_total", "last_update")


class Sheet:
    """Network + state (one trial) + stepper."""

    def __init__(self, positions: np.ndarray, params: ModelParameters, device: str, seed: int, spacing: float,
                 stop_check=None, active_lists: int | None = None, inputs_per_cell: int | None = None):
        self.params = params
        self.network = Network(positions, params, device, seed, spacing, inputs_per_cell)
        self.state = SheetState(self.network, active_lists=active_lists)
        self.stepper = Stepper(self.network, self.state, stop_check)
        self.active_steps = active_steps(params)

    # ---- the fixed network ---------------------------------------------------------------------
    device = property(lambda self: self.network.device)
    cell_count = property(lambda self: self.network.cell_count)
    inputs_per_cell = property(lambda self: self.network.inputs_per_cell)
    spacing = property(lambda self: self.network.spacing)
    seed = property(lambda self: self.network.seed)
    cell_position = property(lambda self: self.network.cell_position)
    synapses = property(lambda self: self.network.synapses)

    def set_synapses(self, pre: np.ndarray, weights: np.ndarray) -> None:
        self.network.set_synapses(pre, weights)

    def use_environment(self, k: int) -> None:
        self.network.use_environment(k)

    def weights(self) -> np.ndarray:
        return self.network.weights()

    def set_weights(self, weights: np.ndarray) -> None:
        self.network.set_weights(weights)

    # ---- the state -----------------------------------------------------------------------------
    def __getattr__(self, name: str):
        if name in _STATE_ARRAYS:
            return getattr(self.state.cells, name)
        raise AttributeError(name)

    inhibition_drive = property(lambda self: self.state.trials.inhibition_drive)
    inhibition_current = property(lambda self: self.state.trials.inhibition_current)
    clock = property(lambda self: self.state.clock)
    log = property(lambda self: self.state.log)

    def reset(self, keys: np.ndarray | None = None) -> None:
        """Every cell at rest, no spikes remembered, exciters off; weights and the clock are kept.
        `keys` sets the noise key of each trial (default 0)."""
        self.stepper.reset(keys)

    def set_exciters(self, amplitude: np.ndarray, on_step: np.ndarray, off_step: np.ndarray) -> None:
        self.state.set_exciters(amplitude, on_step, off_step)
        self.stepper.exciters_changed()

    # ---- stepping ------------------------------------------------------------------------------
    def begin_phase(self, phase: PhaseSettings, **kw) -> None:
        self.stepper.begin_phase(phase, **kw)

    def step(self) -> int:
        return self.stepper.step()

    def run(self, max_steps: int, **kw) -> int:
        return self.stepper.run(max_steps, **kw)

    step_index = property(lambda self: self.stepper.step_index)
    spikes_so_far = property(lambda self: self.stepper.spikes_so_far)
    observers = property(lambda self: self.stepper.observers)

    @property
    def spike_sink(self):
        return self.stepper.spike_sink

    @spike_sink.setter
    def spike_sink(self, sink) -> None:
        self.stepper.spike_sink = sink

    @property
    def graph_mode(self) -> bool:
        return self.stepper.graph_mode

    @graph_mode.setter
    def graph_mode(self, on: bool) -> None:
        self.stepper.graph_mode = on

    def drain(self) -> None:
        self.stepper.drain()

    def check_health(self) -> None:
        self.stepper.check_health()

    def last_activity_step(self) -> int:
        return self.stepper.last_activity_step()

    def last_front_step(self) -> int:
        return self.stepper.last_front_step()
