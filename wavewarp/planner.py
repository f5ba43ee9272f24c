"""The three phases on one scenario: explore -> wave -> navigate, with timing for each.

`Planner` holds the sheet between phases, so a caller (the CLI, a test, a notebook) can run them
one at a time, inspect the network, or run the wave again from other targets.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field

import numpy as np

from .cells import PlaceCells, place_cells
from .device import init_warp, resolve_device
from .basins import front_speed, label_basins, reward_delays
from .cost import CostMap, costed_weights
from .cost_calibration import speed_table
from .explore import Exploration, exploration_duration, explore, explored_weights, knn_connectivity
from .front import FrontDiagnostics, wave_front
from .navigate import Trial, navigate
from . import interrupt
from .errors import PlanningError
from .sheet import Sheet
from .progress import Progress
from .recorder import NullRecorder
from .params import GROUPS, ModelParameters
from .provenance import versions
from .scenario import Scenario
from .spikes import SpikeCollector, SpikeFanout
from .wave import WaveResult, run_wave


@dataclass
class TrialOutcome:
    trial: Trial
    outcome: str
    """'reached', 'timeout', or 'unreachable' (the wave never reached the start)."""


@dataclass
class PlanResult:
    scenario: Scenario
    device: str
    seed: int
    cells: PlaceCells
    exploration: Exploration
    wave: WaveResult
    svf: np.ndarray
    trials: list[TrialOutcome]
    phase_seconds: dict[str, float] = field(default_factory=dict)
    synapse_count: int = 0
    basin: np.ndarray | None = None
    """[N] target whose front reached each cell first (-1: none)."""
    wave_speed: float = float("nan")
    """Front speed measured on the sheet, arena units per ms."""
    probe_speed: float | None = None
    """Speed measured by the probe wave that set the reward delays (None: equal rewards)."""
    probe_spikes: int = 0
    front: FrontDiagnostics | None = None
    """Extra sources and extinct cells of the wave (wavewarp/front.py)."""


FIXED_ONCE_BUILT = (("neuron", "dt"), ("synapse", "inputs_per_cell"), ("synapse", "tau_syn"),
                    ("synapse", "active_fraction"), ("explore", "pair_tau"), ("explore", "pair_window"))
"""Parameters that size the sheet's arrays (synapse slots, the spike log's step ring)."""


class Planner:
    def __init__(self, scenario: Scenario, device: str = "cpu", seed: int | None = None, recorder=None,
                 progress: Progress | None = None, cells: PlaceCells | None = None, spikes: bool = False):
        """`cells` gives the place cells of a saved network instead of placing new ones;
        `spikes` keeps every spike (`self.spikes`, a SpikeCollector)."""
        init_warp()
        self.scenario = scenario
        self.params = scenario.params
        self.device = resolve_device(device)
        self.seed = scenario.seed if seed is None else int(seed)
        self.rng = np.random.default_rng(self.seed)
        self.recorder = recorder or NullRecorder()
        self.progress = progress or Progress(enabled=False)
        self.phase_seconds: dict[str, float] = {}
        self.cells = place_cells(scenario.arena, self.params.cells, self.rng) if cells is None else cells
        self.sheet = Sheet(self.cells.positions, self.params, self.device, self.seed, self.cells.spacing,
                           stop_check=interrupt.check)
        if scenario.arena.sight_raster is not None:  # walls of a map are real for the receptive fields
            self.sheet.network.set_sight(scenario.arena.sight_raster)
        self.recorder.begin(scenario.arena, self.cells, scenario.target_positions, np.array(scenario.starts),
                            self.params.neuron.dt)
        self.recorder.costs([r.polygon for r in scenario.costs.regions], [r.factor for r in scenario.costs.regions])
        self.recorder.describe(f"{scenario.name} (seed {self.seed}, {self.device})", {
            "scenario": {"name": scenario.name, "description": scenario.description, "source": scenario.source,
                         "seed": self.seed, "device": self.device, "cells": self.cells.count},
            "versions": {k: v for k, v in versions(self.device).items() if v is not None},
            **{f"parameters.{group}": dataclasses.asdict(getattr(self.params, group)) for group in GROUPS},
        })
        self.spikes = SpikeCollector(self.params.neuron.dt) if spikes else None
        recording = self.recorder.spikes if self.recorder.wants_spikes else None
        if recording is not None or self.spikes is not None:
            self.sheet.spike_sink = SpikeFanout(recording, self.spikes)
        self.exploration: Exploration | None = None
        self.explored_weights: np.ndarray | None = None
        """[N, m] the weights exploration made, before any cost."""
        self.costs = CostMap()
        """The costs the explored weights carry now (`set_costs`)."""
        self.wave_result: WaveResult | None = None
        self.front: FrontDiagnostics | None = None

    def set_parameters(self, params: ModelParameters) -> None:
        """Plan with other parameters on the same sheet and synapses (an experiment's sweep). The
        sheet's array sizes and the placed cells stay, so what sets them must not change."""
        for group, name in FIXED_ONCE_BUILT:
            old, new = getattr(getattr(self.params, group), name), getattr(getattr(params, group), name)
            if old != new:
                raise ValueError(f"{group}.{name} is fixed once the sheet is built ({old} -> {new})")
        if params.cells != self.params.cells:
            raise ValueError("the [cells] parameters are fixed once the cells are placed")
        self.params = params
        self.scenario = dataclasses.replace(self.scenario, params=params)
        self.sheet.params = self.sheet.network.params = self.sheet.stepper.params = params
        if self.costs:  # the calibration follows the parameters
            self.set_costs(self.costs)

    def _tick(self):
        """Progress of a phase: done of total in the phase's own units, and its model time."""
        dt = self.params.neuron.dt
        step0 = self.sheet.step_index

        def tick(done, total, step=None):
            now = self.sheet.step_index if step is None else step
            self.progress.update(done, total, model_s=f"{(now - step0) * dt / 1000:.2f}")
        return tick

    def _phase(self, name: str, total: float = 0.0, unit: str = "it") -> None:
        self.sheet.drain()
        if self.spikes is not None:
            self.spikes.phase = name
        self.recorder.phase(name, self.sheet.step_index)
        self.progress.begin(name, total, unit)

    def explore(self) -> Exploration:
        t = time.perf_counter()
        self._phase("explore", exploration_duration(self.scenario.arena, self.cells, self.params), "ms")
        if self.params.explore.connectivity == "knn":
            ex = knn_connectivity(self.scenario.arena, self.cells, self.params.synapse.inputs_per_cell)
        else:
            ex = explore(self.sheet, self.scenario.arena, self.cells, self.params, self.rng, self._tick(),
                         homes=self.scenario.target_positions)
        self.install(ex, explored_weights(ex.pre, ex.potential, self.params.synapse.weight,
                                          self.params.explore.weight_exponent))
        self.sheet.drain()
        self.progress.end(f"({ex.spike_count} spikes, {ex.pair_count} pairs)")
        self.phase_seconds["explore"] = time.perf_counter() - t
        return ex

    def install(self, ex: Exploration, weights: np.ndarray) -> None:
        """Take an exploration's synapses and weights (made here, or saved); the scenario's costs
        go on top of them."""
        self.exploration = ex
        self.explored_weights = np.asarray(weights, np.float32)
        self.sheet.set_synapses(ex.pre, self.explored_weights)
        self.set_costs(self.scenario.costs)

    def set_costs(self, costs: CostMap) -> None:
        """Weaken the synapses onto the cells of costly regions (wavewarp/cost.py). The result is
        the state every wave starts from, so plans under the same costs agree in any order."""
        weights = self.explored_weights
        if costs:
            weights = costed_weights(weights, self.cells.positions, costs, speed_table(self.params, self.device))
        self.sheet.network.set_explored_weights(weights)
        self.costs = costs

    def _speed(self, wave: WaveResult, source: int) -> float:
        target = self.scenario.target_positions[source]
        visible = self.scenario.arena.visible_from(target, self.cells.positions)
        return front_speed(self.cells, wave, source, visible)

    def wave(self, start_ms: np.ndarray | None = None, noise_key: int = 0) -> WaveResult:
        """Send the wave from every target. With unequal rewards a probe wave (no plasticity)
        from the best target first measures the front's speed v, and target k starts
        (R_max - R_k) / (C v) later. Every wave starts from the explored weights, restored
        exactly, so a wave does not build on an earlier one's plasticity; `noise_key` picks its
        noise (the same key, the same noise)."""
        t = time.perf_counter()
        self.sheet.network.restore_explored_weights()
        reachable = int(np.count_nonzero((self.exploration.pre >= 0).any(axis=1)))
        self._phase("wave", reachable, "cells")
        targets = self.scenario.target_positions
        rewards = self.scenario.rewards
        best = int(np.argmax(rewards))
        self.probe_speed = None
        self.probe_spikes = 0
        if start_ms is None and np.ptp(rewards) > 0:
            probe = run_wave(self.sheet, self.cells, targets[best:best + 1], self.params, plastic=False,
                             noise_key=noise_key)
            self.probe_speed = self._speed(probe, 0)
            self.probe_spikes = int(probe.spike_total.sum())
            start_ms = reward_delays(rewards, self.params.wave.reward_cost, self.probe_speed, self.params.neuron.dt)
            # a front that would start after the wave's time limit never starts: its target is
            # worth less than any path to the others
            start_ms = np.minimum(start_ms, self.params.wave.max_duration)
        every = int(round(self.recorder.options.adaptation_every_ms / self.params.neuron.dt))
        if every > 0:
            def sample(step: int) -> None:
                self.recorder.adaptation(step, self.sheet.ca.numpy())
            self.sheet.observers.append(sample)
        try:
            res = run_wave(self.sheet, self.cells, targets, self.params, start_ms, self._tick(), reachable=reachable,
                           block=every if every > 0 else 2000, noise_key=noise_key, keep_spikes=True)
        finally:
            if every > 0:
                self.sheet.observers.remove(sample)
        self.sheet.drain()
        self.recorder.adaptation(self.sheet.step_index, res.adaptation)
        self.recorder.wave_done(self.sheet.step_index, res.first_spike_ms)
        self.progress.end(f"({res.fired_fraction:.1%} of cells fired, {res.duration_ms:.0f} ms)")
        self.phase_seconds["wave"] = time.perf_counter() - t
        self.wave_result = res
        self.basin = label_basins(self.exploration.pre, res, self.params.synapse.active_ms)
        try:
            self.wave_speed = self._speed(res, best)
        except PlanningError:
            self.wave_speed = float("nan")  # only reported; nothing depends on it
        self.front = wave_front(res, self.cells, self.scenario.arena, targets, self.wave_speed, self.exploration.pre)
        self.svf = res.svf
        self.recorder.svf(self.sheet.step_index, self.cells.positions, self.svf)
        self.recorder.basins(self.sheet.step_index, self.cells.positions, self.basin, self.exploration.pre)
        return res

    def start_reached_by_wave(self, start) -> bool:
        """The wave reached a start if one of the cells nearest to it fired."""
        d = np.linalg.norm(self.cells.positions - np.asarray(start, np.float32), axis=1)
        near = np.argsort(d)[:5]
        return bool(np.isfinite(self.wave_result.first_spike_ms[near]).any())

    def navigate(self) -> list[TrialOutcome]:
        """Every start reached by the wave navigates at once, as one batch of trials (trial k's
        noise is keyed to k, so it does not depend on which other starts run with it)."""
        t = time.perf_counter()
        starts = [np.asarray(s, float) for s in self.scenario.starts]
        reachable = [k for k, s in enumerate(starts) if self.start_reached_by_wave(s)]
        self._phase("navigate", len(reachable), "trials")
        first_step = self.sheet.step_index
        trials = {}
        sample_steps = 1
        if reachable:
            ran = navigate(self.sheet, self.scenario.arena, self.cells, self.scenario.target_positions, self.params,
                           [starts[k] for k in reachable], keys=reachable, progress=self._tick())
            trials = dict(zip(reachable, ran.trials))
            sample_steps = ran.sample_steps
        out = []
        for k, s in enumerate(starts):
            if k not in trials:
                out.append(TrialOutcome(Trial(s, None, 0.0, np.vstack([s, s]), 0), "unreachable"))
                continue
            trial = trials[k]
            self.recorder.trial(k, first_step, sample_steps,
                                trial.trajectory[1:-1] if len(trial.trajectory) > 2 else trial.trajectory)
            out.append(TrialOutcome(trial, "reached" if trial.reached_target is not None else "timeout"))
        self.sheet.drain()
        summary = ", ".join(f"start {k}: {o.outcome}" for k, o in enumerate(out))
        self.progress.end(f"({summary})")
        self.phase_seconds["navigate"] = time.perf_counter() - t
        return out

    def run(self) -> PlanResult:
        self.explore()
        return self.plan()

    def plan(self) -> PlanResult:
        """Wave and navigation on the explored network (explore() or an installed exploration)."""
        self.wave()
        trials = self.navigate()
        return PlanResult(
            scenario=self.scenario,
            device=self.device,
            seed=self.seed,
            cells=self.cells,
            exploration=self.exploration,
            wave=self.wave_result,
            svf=self.svf,
            trials=trials,
            phase_seconds=dict(self.phase_seconds),
            synapse_count=int((self.exploration.pre >= 0).sum()),
            basin=self.basin,
            wave_speed=self.wave_speed,
            probe_speed=self.probe_speed,
            probe_spikes=self.probe_spikes,
            front=self.front,
        )
