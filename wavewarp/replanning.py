"""The events of a navigation, on the planner's sheet: changes of the world (a scenario's
[[changes]]) and timed refreshes (`navigate.refresh_every`).

At each event the batch of trials stops (`wavewarp.phases.navigate.Event`). A change sets the
sheet up for the changed world (`Planner.set_world`: cells inside a new obstacle silenced, the
synapses across it disabled), gives the agents the changed free space and moves one that stands
inside a new obstacle out of it; then, for a change and a refresh alike, a new wave runs from the
targets, from the explored weights, while the trials wait, and the trials go on from where the
agents stand. Each event leaves a `ChangeReport`; after navigation `measure` adds the exact
geodesic from each agent's place to the nearest target in the world of that moment.
"""

from __future__ import annotations

import time

import numpy as np

from .phases.navigate import Event, Pause
from .phases.replan import AgentAtChange, ChangeReport, agent_raster, free_space, nearest_free
from .phases.wave import WaveResult, run_wave
from .world.changes import World, WorldChange
from .world.scenario import refresh_count

REPLAN_NOISE_KEY = 1 << 20
"""Noise key of the first wave sent during navigation (the next ones count up): apart from the
plan's own waves, which use small keys."""


class Replanning:
    """The events of one navigation, the reports they leave, and the sheet's steps their waves
    took."""

    def __init__(self, planner, trial_index: list[int]):
        """`trial_index`: the start index of each trial of the batch, in its order."""
        self.planner = planner
        self.trial_index = list(trial_index)
        self.reports: list[ChangeReport] = []
        self.wave_steps: list[tuple[int, int]] = []
        """(trial step, the sheet's steps the event's wave took), for the recording's clock."""

    def events(self, time_limit: float) -> list[Event]:
        """Each of the scenario's changes of the world, and a wave every `navigate.refresh_every`
        ms up to the trials' `time_limit` (the moving agent's only; the limit a far start
        extends, Planner.trial_time_limit, not navigate.time_limit alone)."""
        pl = self.planner
        dt, nav = pl.params.neuron.dt, pl.params.navigate
        events = [Event(int(round(c.time_ms / dt)), self._action(c)) for c in pl.scenario.changes]
        every = int(round(nav.refresh_every / dt))
        if every > 0 and nav.mode == "move":
            count = refresh_count(time_limit, nav.refresh_every)
            events += [Event(k * every, self._action(None)) for k in range(1, count + 1)]
        return events

    def _action(self, change: WorldChange | None):
        """The event of one change (None: a refresh)."""
        def act(pause: Pause):
            pl = self.planner
            report = ChangeReport(change, pause.trial_step * pl.params.neuron.dt, pl.sheet.step_index)
            t = time.perf_counter()
            space = None
            was = pause.position.copy()
            moved_to, moved = was, np.zeros(len(was), bool)
            if change is not None:
                pl.set_world((pl.world or World(pl.scenario.arena)).after(change))
                net = pl.sheet.network
                report.silenced_cells = net.silenced_count
                report.disabled_synapses = 0 if net.disabled is None else int(net.disabled.sum())
                raster = agent_raster(pl.world, pl.cells.spacing / 4.0)
                moved_to, moved = nearest_free(raster, was)
                moved &= ~pause.done
                if moved.any():
                    pause.move(np.where(moved[:, None], moved_to, was))
                space = free_space(raster, pl.sheet.device)
                pl.recorder.obstacles(pl.sheet.step_index, pl.world.polygons)
            sample = (pause.trial_step - 1) // pause.sample_steps + 2
            report.agents = [AgentAtChange([float(v) for v in pause.position[k]], bool(pause.done[k]),
                                           float(np.linalg.norm(moved_to[k] - was[k])) if moved[k] else 0.0, sample)
                             for k in range(len(was))]
            report.trials = list(self.trial_index)
            report.world_seconds = time.perf_counter() - t
            before = pl.sheet.step_index
            self.wave(report)
            self.wave_steps.append((pause.trial_step, pl.sheet.step_index - before))
            self.reports.append(report)
            if pl.on_change is not None:
                pl.on_change(report)
            return space
        return act

    def wave(self, report: ChangeReport) -> WaveResult:
        """A new wave from the targets, from the explored weights, on the sheet as the world is
        now (the trials wait); `report` gets its model and wall time."""
        pl = self.planner
        if pl.spikes is not None:
            pl.spikes.phase = "wave"
        pl.recorder.phase("wave", pl.sheet.step_index)
        t = time.perf_counter()
        pl.sheet.network.restore_explored_weights()
        res = run_wave(pl.sheet, pl.cells, pl.scenario.target_positions, pl.params,
                       start_ms=pl.wave_result.start_ms if pl.wave_result is not None else None,
                       keep_weights=False, noise_key=REPLAN_NOISE_KEY + len(self.reports))
        report.wave_seconds = time.perf_counter() - t
        report.wave_ms = res.steps * pl.params.neuron.dt
        report.wave_front_ms = res.duration_ms
        report.wave_fired_fraction = res.fired_fraction
        report.wave_result = res
        pl.sheet.drain()
        pl.recorder.wave_done(pl.sheet.step_index, res.first_spike_ms)
        pl.recorder.svf(pl.sheet.step_index, pl.cells.positions, res.svf)
        if pl.spikes is not None:
            pl.spikes.phase = "navigate"
        pl.recorder.phase("navigate", pl.sheet.step_index)
        return res

    def measure(self, world: World) -> None:
        """The exact geodesic from each agent's place at each event to the nearest target, in the
        world after it (`world`: the world navigation began in)."""
        from .reference.accuracy import exact_geodesic

        targets = self.planner.scenario.target_positions
        exact = None  # a refresh leaves the world as it was: its geodesic is built once per world
        for report in self.reports:
            if report.change is not None:
                world, exact = world.after(report.change), None
            if exact is None:
                exact = exact_geodesic(world.arena())
            report.reference = exact
            for a in report.agents:
                if not a.finished:
                    d = min(exact.distance(np.asarray(a.position), t) for t in targets)
                    a.geodesic = float(d) if np.isfinite(d) else None

    def sample_steps(self, first_step: int, count: int, every: int) -> np.ndarray | None:
        """The sheet's step of each of a trial's `count` samples, taken `every` steps from
        `first_step`, after the waves sent before it (None: no wave was sent)."""
        if not self.wave_steps:
            return None
        at = np.arange(count) * every
        return first_step + at + sum(np.where(at >= when, took, 0) for when, took in self.wave_steps)
