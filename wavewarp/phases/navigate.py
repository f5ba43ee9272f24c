"""Phase 3, navigation (d = 0): tonic input at the agent's position; each spike pulls the agent
towards its cell's place-field centre (Eq. 10), the agent moves with inertia and damping (Eq. 11).

Every start runs as its own trial of one batch over the same weights, in one launch per kernel
per step: one wave serves every start, as the paper says. A trial's noise depends only on its key
and its own step count, so a trial gives the same trajectory alone or in any batch.
A trial ends when the agent is within the goal radius of a target, or at the time limit, when it
is a timeout with `reached_target = None`, never a success.

Beyond the paper: `Event`s stop the batch at set steps (a change of the world, a refreshing
wave: wavewarp/replanning.py), after which the trials go on from where the agents stand; under
pro-STDP the agent follows the reversed pull (`force_sign`); and in a rehearsal
(`navigate.mode = "rehearse"`) no agent moves while the clump of activity that a cue started is
read out as the rehearsed path (`Rehearsal`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import warp as wp

from .. import kernels as K
from ..kernels.navigation import DISSOLVED
from ..world.arena import Arena, Raster
from ..world.cells import PlaceCells
from ..model.kernel_params import PhaseSettings
from ..model.params import ModelParameters
from ..model.sheet import Sheet
from ..model.state import SheetState
from ..model.stepper import StopRule, Stepper
from .replan import free_space


def force_sign(params: ModelParameters) -> float:
    """+1: the agent follows the spikes' pull (Eq. 10) over an anti-STDP field; -1: the reversed
    pull over a pro-STDP field, whose vectors point away from the targets (the paper: "merely by
    reversing the sign of all motor commands")."""
    return -1.0 if params.wave.stdp_sign == "pro" else 1.0


@dataclass
class Pause:
    """The batch of trials stopped at an event: what the event's action may read and change."""

    trial_step: int
    """Steps every trial of the batch has run."""
    position: np.ndarray
    """[B, 2] where each agent stands (an action may move them: `move`)."""
    done: np.ndarray
    """[B] True where the trial has ended."""
    sample_steps: int
    agent: K.Agent

    def move(self, positions: np.ndarray) -> None:
        self.position = np.asarray(positions, np.float64)
        self.agent.position.assign(self.position.astype(np.float32))


@dataclass
class Event:
    """At `trial_step` of every trial, the batch stops and `action(pause)` runs (a change of the
    world, a new wave); it returns the agent's free space from then on, or None (unchanged).
    The trials then go on from where each agent stands, with its velocity, on a rested sheet."""

    trial_step: int
    action: Callable[[Pause], K.FreeSpace | None]


@dataclass
class Rehearsal:
    """A rehearsed path: the centre of the clump of activity, read out every `sample_every` ms."""

    points: np.ndarray
    """[T, 2] the clump's centre (the population vector of recent spikes), from the start."""
    outcome: str
    """'reached' (within the goal radius of a target), 'dissolved' (the clump died out), 'stalled'
    (alive, but its centre stopped short of a target) or 'timeout' (alive and moving at the limit)."""
    time_ms: float
    """Model time the rehearsal took."""
    reached_target: int | None = None

    @property
    def path_length(self) -> float:
        return float(np.linalg.norm(np.diff(self.points, axis=0), axis=1).sum())


@dataclass
class Trial:
    start: np.ndarray
    reached_target: int | None
    time_ms: float
    trajectory: np.ndarray
    """[T, 2] positions sampled every `sample_every` ms, ending at the final position."""
    spike_count: int
    rehearsal: Rehearsal | None = None
    """`navigate.mode = "rehearse"`: the rehearsed path (the agent stood still)."""

    @property
    def path_length(self) -> float:
        return float(np.linalg.norm(np.diff(self.trajectory, axis=0), axis=1).sum())


class Navigator:
    """Runs batches of trials on a sheet's network after its wave."""

    def __init__(self, sheet: Sheet, arena: Arena, cells: PlaceCells, targets: np.ndarray, params: ModelParameters,
                 raster: Raster | None = None):
        """`raster`: where the agent may stand, instead of `arena`'s raster of a quarter spacing."""
        self.sheet = sheet
        self.params = params
        nav = params.navigate
        dt = params.neuron.dt
        self.sample_steps = max(1, int(round(nav.sample_every / dt)))
        self.rehearse = nav.mode == "rehearse"
        self.cue_steps = max(1, int(round(nav.rehearse_cue_ms / dt)))
        self.max_steps = int((nav.rehearse_time_limit if self.rehearse else nav.time_limit) / dt)
        self.targets = np.asarray(targets, np.float32).reshape(-1, 2)
        self.goal_radius = nav.goal_reach(cells.spacing)
        self.spacing = cells.spacing
        self.raster_cell = cells.spacing / 4.0
        self.space = free_space(arena.raster(self.raster_cell) if raster is None else raster, sheet.device)
        self.phase = PhaseSettings(
            name="navigate",
            polarity=0.0,
            noise=nav.noise,
            inhibition=nav.inhibition,
            synaptic_gain=nav.synaptic_gain,
            adaptation_scale=nav.adaptation_scale,
            bump_amplitude=nav.drive,
            bump_sigma=nav.pro_drive_sigma if force_sign(params) < 0 else nav.drive_sigma,
        )
        if self.rehearse:  # a cue that ends, a stronger recurrent drive, a weaker inhibition
            self.phase = dataclasses.replace(
                self.phase, name="rehearse", bump_sigma=nav.drive_sigma, synaptic_gain=nav.rehearse_synaptic_gain,
                inhibition_gain=nav.rehearse_inhibition_gain, bump_steps=self.cue_steps)

    def _agent(self, starts: np.ndarray) -> K.Agent:
        nav, dt, b = self.params.navigate, self.params.neuron.dt, len(starts)
        pro = force_sign(self.params) < 0
        samples = self.max_steps // self.sample_steps + 2
        with wp.ScopedDevice(self.sheet.device):
            a = K.Agent()
            a.enabled = 1
            a.position = wp.array(starts.astype(np.float32), dtype=wp.vec2)
            a.velocity = wp.zeros(b, dtype=wp.vec2)
            a.kick_per_spike = nav.force_gain * dt * force_sign(self.params)
            a.damping_decay = math.exp(-(nav.pro_damping if pro else nav.damping) * dt)
            a.step_ms = dt
            a.targets = wp.array(self.targets, dtype=wp.vec2)
            a.goal_radius2 = self.goal_radius ** 2
            a.status = wp.array(np.tile(np.array([-1, -1], np.int32), b), dtype=wp.int32)
            a.trajectory = wp.zeros(b * samples, dtype=wp.vec2)
            a.samples = samples
            a.sample_steps = self.sample_steps
            a.time_limit_steps = self.max_steps
            a.push_kick = nav.push_amplitude * self.spacing * dt
            a.push_start = int(round(nav.push_at / dt))
            a.push_every = int(round(nav.push_every / dt))
            a.push_steps = max(1, int(round(min(nav.push_duration, nav.push_every or nav.push_duration) / dt)))
            a.push_angle = math.radians(nav.push_direction) if nav.push_direction >= 0 else -1.0
            a.push_seed = self.sheet.seed
            a.mode = 1 if self.rehearse else 0
            a.anchor = wp.array(starts.astype(np.float32), dtype=wp.vec2)
            a.readout = wp.zeros(3 * b, dtype=float)
            a.readout_decay = math.exp(-dt / nav.rehearse_readout_ms)
            a.cue_steps = self.cue_steps
            a.dissolve_level = nav.rehearse_dissolve
        return a

    def run(self, start, progress: Callable[[int, int], None] | None = None, key: int = 0) -> Trial:
        """One trial from `start` (a batch of one)."""
        return self.run_batch([start], progress=progress, keys=[key])[0]

    def run_batch(self, starts: Sequence, progress: Callable[..., None] | None = None,
                  keys: Sequence[int] | None = None, events: Sequence[Event] = ()) -> list[Trial]:
        """All `starts` at once, trial k with noise key keys[k] (default: k). `progress(finished,
        trials, step)` hears once per block of steps. At each of `events` (in order of their step)
        the batch stops, the event acts, and the unfinished trials go on: each trial's clock,
        noise stream, trajectory and time limit continue, the sheet starts rested (as at a
        trial's start) and its step clock goes on after whatever the action ran on the sheet."""
        sheet = self.sheet
        starts = np.asarray(starts, np.float64).reshape(-1, 2)
        b = len(starts)
        keys = np.arange(b) if keys is None else np.asarray(keys)
        state = SheetState(sheet.network, batch=b)
        stepper = Stepper(sheet.network, state, sheet.stepper.stop_check)
        stepper.graph_mode = sheet.graph_mode
        stepper.count_work(sheet.stepper.work_tally, sheet.stepper.work_rows)
        n = sheet.cell_count
        sink = sheet.spike_sink
        if sink is not None:  # cells of the sheet, and the start each spike's trial belongs to
            key_of = np.asarray(keys)
            if getattr(sink, "wants_trials", False):
                stepper.spike_sink = lambda slots, steps: sink(slots % n, steps, key_of[slots // n])
            else:
                stepper.spike_sink = lambda slots, steps: sink(slots % n, steps)
        agent = self._agent(starts)
        if progress is not None:  # trials finished of the batch, at the step reached
            stepper.observers.append(
                lambda now: progress(int(np.count_nonzero(state.trials.done.numpy())), b, now))
        if self.rehearse and events:
            raise ValueError("a rehearsal takes no events: its clump would not outlive the rested sheet after one")
        pending = sorted(events, key=lambda e: e.trial_step)
        space = self.space
        steps = 0
        slot_spikes = np.zeros(b, np.int64)
        while True:
            done = agent.status.numpy().reshape(b, 2)[:, 1] >= 0
            stepper.set_clock(sheet.step_index)
            stepper.reset(keys)
            if self.params.navigate.carry_adaptation:  # the wave's i_Ca, in every trial's copy of the sheet
                state.cells.ca.assign(np.tile(sheet.ca.numpy(), b))
            if steps:  # the trials go on: their clocks, and which have ended
                state.trials.steps.fill_(steps)
                state.trials.done.assign(done.astype(np.int32))
            stepper.begin_phase(self.phase, center=agent.anchor if self.rehearse else agent.position,
                                agent=(agent, space))
            stepper.ctl.finished_total.fill_(int(done.sum()))
            until = self.max_steps + 1
            if pending and pending[0].trial_step < until:
                until = pending[0].trial_step
            steps += stepper.run(until - steps, block=1000, rule=StopRule(all_trials_done=True))
            stepper.drain()
            stepper.check_health()
            sheet.stepper.set_clock(stepper.step_index)
            slot_spikes += state.cells.spike_total.numpy().reshape(b, n).sum(axis=1)
            if not pending or steps < until or steps > self.max_steps:
                break
            event = pending.pop(0)
            pause = Pause(steps, agent.position.numpy().astype(np.float64),
                          agent.status.numpy().reshape(b, 2)[:, 1] >= 0, self.sample_steps, agent)
            if pause.done.all():
                break
            space = event.action(pause) or space
        status = agent.status.numpy().reshape(b, 2)
        traj = agent.trajectory.numpy().reshape(b, agent.samples, 2).astype(np.float64)
        final = agent.position.numpy().astype(np.float64)
        trials = []
        dt = self.params.neuron.dt
        for k in range(b):
            reached = int(status[k, 0]) if status[k, 0] >= 0 else None
            end_step = int(status[k, 1]) + 1 if status[k, 1] >= 0 else steps
            samples = (end_step - 1) // self.sample_steps + 1
            path = np.vstack([starts[k][None], traj[k, :samples], final[k][None]])
            if not self.rehearse:
                trials.append(Trial(starts[k].copy(), reached, end_step * dt, path, int(slot_spikes[k])))
                continue
            outcome = "reached" if reached is not None else "dissolved" if status[k, 0] == DISSOLVED else \
                self._stalled_or_timeout(path)
            still = np.repeat(starts[k][None], len(path), axis=0)  # the agent stood still, sampled as it moves
            trials.append(Trial(starts[k].copy(), reached, end_step * dt, still, int(slot_spikes[k]),
                                Rehearsal(path, outcome, end_step * dt, reached)))
        return trials

    def _stalled_or_timeout(self, path: np.ndarray) -> str:
        """A rehearsal alive at its time limit: `stalled` if its centre moved less than a spacing
        over the last `rehearse_stall_ms`, else `timeout`."""
        back = max(1, int(round(self.params.navigate.rehearse_stall_ms / (self.sample_steps * self.params.neuron.dt))))
        recent = path[-min(len(path), back + 1):]
        return "stalled" if np.linalg.norm(recent[-1] - recent[0]) < self.spacing else "timeout"


@dataclass
class Navigation:
    trials: list[Trial]
    """One trial per start, in the order given."""
    sample_steps: int
    """Steps between trajectory samples."""


def navigate(sheet: Sheet, arena: Arena, cells: PlaceCells, targets: np.ndarray, params: ModelParameters,
             starts: Sequence, keys: Sequence[int] | None = None,
             progress: Callable[[int, int], None] | None = None, events: Sequence[Event] = (),
             raster: Raster | None = None) -> Navigation:
    """Phase 3: every start as one trial of a batch over the sheet's weights (trial k's noise is
    keyed to keys[k], default k), stopping at `events`; `raster` as for `Navigator`."""
    nav = Navigator(sheet, arena, cells, targets, params, raster)
    return Navigation(nav.run_batch(starts, progress, keys, events), nav.sample_steps)
