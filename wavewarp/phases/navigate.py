"""Phase 3, navigation (d = 0): tonic input at the agent's position; each spike pulls the agent
towards its cell's place-field centre (Eq. 10), the agent moves with inertia and damping (Eq. 11).

Every start runs as its own trial of one batch over the same weights, in one launch per kernel
per step: one wave serves every start, as the paper says. A trial's noise depends only on its key
and its own step count, so a trial gives the same trajectory alone or in any batch.
A trial ends when the agent is within the goal radius of a target, or at the time limit, when it
is a timeout with `reached_target = None`, never a success.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import warp as wp

from .. import kernels as K
from ..world.arena import Arena
from ..world.cells import PlaceCells
from ..model.kernel_params import PhaseSettings
from ..model.params import ModelParameters
from ..model.sheet import Sheet
from ..model.state import SheetState
from ..model.stepper import StopRule, Stepper


@dataclass
class Trial:
    start: np.ndarray
    reached_target: int | None
    time_ms: float
    trajectory: np.ndarray
    """[T, 2] positions sampled every `sample_every` ms, ending at the final position."""
    spike_count: int

    @property
    def path_length(self) -> float:
        return float(np.linalg.norm(np.diff(self.trajectory, axis=0), axis=1).sum())


class Navigator:
    """Runs batches of trials on a sheet's network after its wave."""

    def __init__(self, sheet: Sheet, arena: Arena, cells: PlaceCells, targets: np.ndarray, params: ModelParameters):
        self.sheet = sheet
        self.params = params
        nav = params.navigate
        dt = params.neuron.dt
        self.sample_steps = max(1, int(round(nav.sample_every / dt)))
        self.max_steps = int(nav.time_limit / dt)
        self.targets = np.asarray(targets, np.float32).reshape(-1, 2)
        self.goal_radius = nav.goal_reach(cells.spacing)
        raster = arena.raster(cells.spacing / 4.0)
        with wp.ScopedDevice(sheet.device):
            space = K.FreeSpace()
            space.free = wp.array(raster.mask.astype(np.uint8), dtype=wp.uint8)
            space.origin = wp.vec2(*raster.origin.astype(np.float32))
            space.inv_cell = 1.0 / raster.cell
        self.space = space
        self.phase = PhaseSettings(
            name="navigate",
            polarity=0.0,
            noise=nav.noise,
            inhibition=nav.inhibition,
            synaptic_gain=nav.synaptic_gain,
            adaptation_scale=nav.adaptation_scale,
            bump_amplitude=nav.drive,
            bump_sigma=nav.drive_sigma,
        )

    def _agent(self, starts: np.ndarray) -> K.Agent:
        nav, dt, b = self.params.navigate, self.params.neuron.dt, len(starts)
        samples = self.max_steps // self.sample_steps + 2
        with wp.ScopedDevice(self.sheet.device):
            a = K.Agent()
            a.enabled = 1
            a.position = wp.array(starts.astype(np.float32), dtype=wp.vec2)
            a.velocity = wp.zeros(b, dtype=wp.vec2)
            a.kick_per_spike = nav.force_gain * dt
            a.damping_decay = math.exp(-nav.damping * dt)
            a.step_ms = dt
            a.targets = wp.array(self.targets, dtype=wp.vec2)
            a.goal_radius2 = self.goal_radius ** 2
            a.status = wp.array(np.tile(np.array([-1, -1], np.int32), b), dtype=wp.int32)
            a.trajectory = wp.zeros(b * samples, dtype=wp.vec2)
            a.samples = samples
            a.sample_steps = self.sample_steps
            a.time_limit_steps = self.max_steps
        return a

    def run(self, start, progress: Callable[[int, int], None] | None = None, key: int = 0) -> Trial:
        """One trial from `start` (a batch of one)."""
        return self.run_batch([start], progress=progress, keys=[key])[0]

    def run_batch(self, starts: Sequence, progress: Callable[..., None] | None = None,
                  keys: Sequence[int] | None = None) -> list[Trial]:
        """All `starts` at once, trial k with noise key keys[k] (default: k). `progress(finished,
        trials, step)` hears once per block of steps."""
        sheet = self.sheet
        starts = np.asarray(starts, np.float64).reshape(-1, 2)
        b = len(starts)
        keys = np.arange(b) if keys is None else np.asarray(keys)
        state = SheetState(sheet.network, batch=b)
        stepper = Stepper(sheet.network, state, sheet.stepper.stop_check)
        stepper.graph_mode = sheet.graph_mode
        n = sheet.cell_count
        sink = sheet.spike_sink
        if sink is not None:  # cells of the sheet, and the start each spike's trial belongs to
            key_of = np.asarray(keys)
            if getattr(sink, "wants_trials", False):
                stepper.spike_sink = lambda slots, steps: sink(slots % n, steps, key_of[slots // n])
            else:
                stepper.spike_sink = lambda slots, steps: sink(slots % n, steps)
        stepper.set_clock(sheet.step_index)
        stepper.reset(keys)
        if self.params.navigate.carry_adaptation:  # the wave's i_Ca, in every trial's copy of the sheet
            state.cells.ca.assign(np.tile(sheet.ca.numpy(), b))
        agent = self._agent(starts)
        stepper.begin_phase(self.phase, center=agent.position, agent=(agent, self.space))
        if progress is not None:  # trials finished of the batch, at the step reached
            stepper.observers.append(
                lambda now: progress(int(np.count_nonzero(state.trials.done.numpy())), b, now))
        steps = stepper.run(self.max_steps + 1, block=1000, rule=StopRule(all_trials_done=True))
        stepper.drain()
        stepper.check_health()
        sheet.stepper.set_clock(stepper.step_index)
        status = agent.status.numpy().reshape(b, 2)
        traj = agent.trajectory.numpy().reshape(b, agent.samples, 2).astype(np.float64)
        final = agent.position.numpy().astype(np.float64)
        slot_spikes = state.cells.spike_total.numpy().reshape(b, n).sum(axis=1)
        trials = []
        dt = self.params.neuron.dt
        for k in range(b):
            reached = int(status[k, 0]) if status[k, 0] >= 0 else None
            end_step = int(status[k, 1]) + 1 if status[k, 1] >= 0 else steps
            samples = (end_step - 1) // self.sample_steps + 1
            path = np.vstack([starts[k][None], traj[k, :samples], final[k][None]])
            trials.append(Trial(starts[k].copy(), reached, end_step * dt, path, int(slot_spikes[k])))
        return trials


@dataclass
class Navigation:
    trials: list[Trial]
    """One trial per start, in the order given."""
    sample_steps: int
    """Steps between trajectory samples."""


def navigate(sheet: Sheet, arena: Arena, cells: PlaceCells, targets: np.ndarray, params: ModelParameters,
             starts: Sequence, keys: Sequence[int] | None = None,
             progress: Callable[[int, int], None] | None = None) -> Navigation:
    """Phase 3: every start as one trial of a batch over the sheet's weights (trial k's noise is
    keyed to keys[k], default k)."""
    nav = Navigator(sheet, arena, cells, targets, params)
    return Navigation(nav.run_batch(starts, progress, keys), nav.sample_steps)
