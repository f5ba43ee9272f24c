"""Phase 3, navigation (d = 0): tonic input at the agent's position; each spike pulls the agent
towards its cell's place-field centre (Eq. 10), the agent moves with inertia and damping (Eq. 11).

A trial ends when the agent is within the goal radius of a target, or at the time limit, when it
is a timeout with `reached_target = None`, never a success.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import warp as wp

from . import kernels as K
from .arena import Arena
from .cells import PlaceCells
from .network import PhaseSettings, Sheet
from .params import ModelParameters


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
    """Device buffers for the agent; one `run` per start."""

    def __init__(self, sheet: Sheet, arena: Arena, cells: PlaceCells, targets: np.ndarray, params: ModelParameters):
        self.sheet = sheet
        self.params = params
        nav = params.navigate
        dt = params.neuron.dt
        self.sample_steps = max(1, int(round(nav.sample_every / dt)))
        self.max_steps = int(nav.time_limit / dt)
        raster = arena.raster(cells.spacing / 4.0)
        with wp.ScopedDevice(sheet.device):
            space = K.FreeSpace()
            space.free = wp.array(raster.mask.astype(np.uint8), dtype=wp.uint8)
            space.origin = wp.vec2(*raster.origin.astype(np.float32))
            space.inv_cell = 1.0 / raster.cell
            self.space = space
            agent = K.Agent()
            agent.position = wp.zeros(1, dtype=wp.vec2)
            agent.velocity = wp.zeros(1, dtype=wp.vec2)
            agent.kick_per_spike = nav.force_gain * dt
            agent.damping_decay = math.exp(-nav.damping * dt)
            agent.step_ms = dt
            agent.targets = wp.array(np.asarray(targets, np.float32).reshape(-1, 2), dtype=wp.vec2)
            agent.goal_radius2 = (nav.goal_radius * cells.spacing) ** 2
            agent.status = wp.zeros(2, dtype=wp.int32)
            agent.trajectory = wp.zeros(self.max_steps // self.sample_steps + 2, dtype=wp.vec2)
            agent.sample_steps = self.sample_steps
            agent.first_step = 0
            self.agent = agent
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

    def run(self, start, progress: Callable[[int, int], None] | None = None) -> Trial:
        sheet, agent = self.sheet, self.agent
        sheet.reset()
        start = np.asarray(start, np.float32)
        agent.position.assign(start.reshape(1, 2))
        agent.velocity.zero_()
        agent.status.assign(np.array([-1, -1], np.int32))
        agent.first_step = sheet.step_index
        sheet.begin_phase(self.phase, bump_center=agent.position)
        move = wp.launch(
            K.move_agent,
            dim=1,
            inputs=[sheet.clock, sheet.log, sheet.cell_position, agent, self.space],
            device=sheet.device,
            record_cmd=True,
        )
        sheet.add_step_launch(move)
        status = agent.status.numpy() if not sheet.device.is_cuda else None
        first = sheet.step_index

        def arrived() -> bool:
            done = sheet.step_index - first
            if progress is not None and done % 1000 == 0:
                progress(done, self.max_steps)
            s = status if status is not None else agent.status.numpy()
            return bool(s[0] >= 0)

        head = sheet.spikes_so_far
        steps = sheet.run(self.max_steps, until=arrived, block=200)
        spikes = sheet.spikes_so_far - head
        sheet.check_health()
        s = agent.status.numpy()
        reached = int(s[0]) if s[0] >= 0 else None
        end_step = int(s[1]) - agent.first_step + 1 if reached is not None else steps
        samples = (end_step - 1) // self.sample_steps + 1
        traj = agent.trajectory.numpy()[:samples].astype(np.float64)
        final = agent.position.numpy()[0].astype(np.float64)
        traj = np.vstack([start.astype(np.float64)[None], traj, final[None]])
        return Trial(start.astype(np.float64), reached, end_step * self.params.neuron.dt, traj, spikes)
