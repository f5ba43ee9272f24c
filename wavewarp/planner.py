"""The three phases on one scenario: explore -> wave -> navigate, with timing for each.

`Planner` holds the sheet between phases, so a caller (the CLI, a test, a notebook) can run them
one at a time, inspect the network, or run the wave again from other targets.

A scenario of several environments is explored in each in turn, into one network; a wave and its
trials run in one environment at a time (`use_environment`), and `plan()` plans in each.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from .world.cells import PlaceCells, environment_cells
from .phases.crosstalk import crosstalk_spikes, local_coherence
from .model.device import init_warp, resolve_device
from .phases.basins import front_speed, label_basins, reward_delays
from .world.cost import CostMap, costed_weights
from .phases.cost_calibration import speed_table
from .phases.explore import Exploration, exploration_duration, explore, explored_weights, knn_connectivity
from .phases.explore_environments import Site, explore_environments, knn_environments
from .phases.front import FrontDiagnostics, front_raster, wave_front
from .phases.health import wave_health
from .phases.navigate import Trial, navigate
from .phases.replan import ChangeReport, agent_raster, install_world
from .replanning import Replanning
from .world.changes import World
from . import interrupt
from .errors import PlanningError
from .explored_cache import Entry as CacheEntry, cached_explorations, exploration_key, replay_spikes
from .model.sheet import Sheet
from .outputs.progress import Progress
from .outputs.recorder import NullRecorder
from .phases.results import PlanResult, TrialOutcome
from .model.params import GROUPS, TIME_LIMIT_MOST, ModelParameters
from .outputs.provenance import versions
from .world.scenario import SINGLE_ENVIRONMENT, Environment, Scenario
from .model.sizes import synapse_slots
from .model.spikes import SpikeCollector, SpikeFanout
from .phases.svf import device_svf, synaptic_vector_field
from .phases.wave import WaveResult, run_wave


FIXED_ONCE_BUILT = (("neuron", "dt"), ("synapse", "inputs_per_cell"), ("synapse", "tau_syn"),
                    ("synapse", "active_fraction"), ("explore", "pair_tau"), ("explore", "pair_window"),
                    ("explore", "partners"))
"""Parameters that size the sheet's arrays (synapse slots, the spike log's step ring)."""


class Planner:
    def __init__(self, scenario: Scenario, device: str = "cpu", seed: int | None = None, recorder=None,
                 progress: Progress | None = None, cells: PlaceCells | list[PlaceCells] | None = None,
                 spikes: bool = False):
        """`cells` gives the place cells of a saved network instead of placing new ones (one
        PlaceCells per environment); `spikes` keeps every spike (`self.spikes`, a SpikeCollector)."""
        init_warp()
        if not scenario.environments:
            scenario = dataclasses.replace(scenario, environments=(
                Environment(SINGLE_ENVIRONMENT, scenario.arena, scenario.targets, scenario.starts),))
        self.scenario = scenario.in_environment(0)
        """The scenario with the active environment's arena, targets and starts."""
        self.params = scenario.params
        self.device = resolve_device(device)
        self.seed = scenario.seed if seed is None else int(seed)
        self.rng = np.random.default_rng(self.seed)
        self.recorder = recorder or NullRecorder()
        self.progress = progress or Progress(enabled=False)
        self.phase_seconds: dict[str, float] = {}
        environments = scenario.environments
        if cells is None:
            cells = environment_cells([e.arena for e in environments], self.params.cells, self.rng)
        self.layouts: list[PlaceCells] = [cells] if isinstance(cells, PlaceCells) else list(cells)
        """The cells' place fields in each environment."""
        if len(self.layouts) != len(environments):
            raise ValueError(f"{len(self.layouts)} sets of place cells for {len(environments)} environments")
        self.active = 0
        """Index of the environment the next wave and trials run in."""
        first = self.layouts[0]
        slots = synapse_slots(self.params.synapse.inputs_per_cell, len(environments), self.params.explore.partners)
        self.sheet = Sheet(first.positions, self.params, self.device, self.seed, first.spacing,
                           stop_check=interrupt.check, inputs_per_cell=slots)
        for layout in self.layouts[1:]:
            self.sheet.network.add_environment(layout.positions, layout.spacing)
        for k, e in enumerate(environments):
            if e.arena.sight_raster is not None:  # walls of a map are real for the receptive fields
                self.sheet.use_environment(k)
                self.sheet.network.set_sight(e.arena.sight_raster)
        self.sheet.use_environment(0)
        several = len(environments) > 1
        for e, layout in list(zip(environments, self.layouts))[1:]:  # Fig. 7-8: each environment's view
            self.recorder.add_layout(e.name, e.arena, layout.positions, e.target_positions, np.array(e.starts))
        first_env = environments[0]
        self.recorder.begin(first_env.arena, self.layouts[0], first_env.target_positions, np.array(first_env.starts),
                            self.params.neuron.dt, layout=first_env.name if several else "arena")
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
        self.speed_table = None
        """The front-speed table those costs' factors were mapped by (None: no costs)."""
        self.wave_result: WaveResult | None = None
        self.front: FrontDiagnostics | None = None
        self.health: tuple = ()
        """The latest wave's problems (wavewarp/phases/health.py; empty: healthy)."""
        self._front_rasters: dict[tuple[int, float], tuple] = {}
        """(id(arena), spacing) -> (arena, front_raster): the diagnostics' graph, made once."""
        self.obstacles: tuple = ()
        """Polygons that are obstacles from the start of the next plan, beyond the arena's (the API's
        `plan(obstacles=)`): their cells are silenced and the synapses across them disabled."""
        self.world: World | None = None
        """The world the sheet is set up for now (None: the scenario's arena as explored)."""
        self.changes: list[ChangeReport] = []
        """What each change of the world during the latest navigation did, in order."""
        self.on_change = None
        """Called with each ChangeReport as soon as its wave has run (the CLI says it then)."""

    @property
    def cells(self) -> PlaceCells:
        """The place cells in the active environment."""
        return self.layouts[self.active]

    @property
    def environment(self) -> Environment:
        return self.scenario.environments[self.active]

    def use_environment(self, which: int | str) -> None:
        """Run the next wave and trials in environment `which` (a name or an index): its arena,
        targets, starts and the cells' centres there."""
        k = self.scenario.environment_index(which)
        self.active = k
        self.scenario = self.scenario.in_environment(k)
        self.sheet.use_environment(k)
        if len(self.scenario.environments) > 1:
            self.recorder.use_layout(self.scenario.environments[k].name)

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
        """Explore every environment (one, as the paper's single-environment runs, or each in
        turn into the same synapses) and install the synapses."""
        t = time.perf_counter()
        environments = self.scenario.environments
        total = sum(exploration_duration(e.arena, c, self.params) for e, c in zip(environments, self.layouts))
        self._phase("explore", total, "ms")
        knn = self.params.explore.connectivity == "knn"
        cache = None if knn else cached_explorations()
        if cache is None:
            ex, weights, note = *self._explore_now(knn), ""
        else:
            key = exploration_key(self)
            with cache.lock(key) as held:
                entry = cache.load(key) if held else None
                if not held:  # another thread of this process explores it now, perhaps waiting for this one
                    ex, weights, note = *self._explore_now(knn), ""
                elif entry is None:
                    entry = self._explore_keeping_spikes()
                    cache.store(key, entry)
                    note = ", kept in the explored cache"
                else:
                    self.sheet.stepper.set_clock(entry.end_step)
                    replay_spikes(self.sheet.spike_sink, entry.spike_cells, entry.spike_steps)
                    note = ", from the explored cache"
                if entry is not None:
                    ex, weights = entry.exploration, entry.weights
        if len(environments) > 1:
            self.sheet.use_environment(self.active)
        self.install(ex, weights)
        self.sheet.drain()
        self.progress.end(f"({ex.spike_count} spikes, {ex.pair_count} pairs{note})")
        self.phase_seconds["explore"] = time.perf_counter() - t
        return ex

    def _explore_now(self, knn: bool) -> tuple[Exploration, np.ndarray]:
        """Explore every environment (or take the kNN shortcut): the exploration and its weights."""
        environments = self.scenario.environments
        if len(environments) > 1:
            sites = [Site(e.arena, c, e.target_positions) for e, c in zip(environments, self.layouts)]
            ex = (knn_environments(sites, self.params) if knn else
                  explore_environments(self.sheet, sites, self.params, self.rng, self._tick()))
        elif knn:
            ex = knn_connectivity(self.scenario.arena, self.cells, self.params.synapse.inputs_per_cell)
        else:
            ex = explore(self.sheet, self.scenario.arena, self.cells, self.params, self.rng, self._tick(),
                         homes=self.scenario.target_positions)
        return ex, explored_weights(ex.pre, ex.potential, self.params.synapse.weight,
                                    self.params.explore.weight_exponent)

    def _explore_keeping_spikes(self) -> CacheEntry:
        """A spiking exploration as an explored-cache entry: its spikes are kept on the way to
        the planner's own spike sinks, and the step its clock reached."""
        sink = self.sheet.spike_sink
        kept = SpikeCollector(self.params.neuron.dt)
        self.sheet.spike_sink = SpikeFanout(sink, kept)
        try:
            ex, weights = self._explore_now(knn=False)
            self.sheet.drain()
        finally:
            self.sheet.spike_sink = sink
        cells, steps = kept.cells_and_steps()
        return CacheEntry(ex, weights, self.sheet.step_index, cells, steps.astype(np.int32))

    def install(self, ex: Exploration, weights: np.ndarray) -> None:
        """Take an exploration's synapses and weights (made here, or saved); the scenario's costs
        go on top of them."""
        self.exploration = ex
        self.explored_weights = np.asarray(weights, np.float32)
        self.sheet.set_synapses(ex.pre, self.explored_weights)
        self.set_costs(self.scenario.costs)

    def set_costs(self, costs: CostMap) -> None:
        """Weaken the synapses onto the cells of costly regions (wavewarp/world/cost.py). The result is
        the state every wave starts from, so plans under the same costs agree in any order."""
        weights = self.explored_weights
        self.speed_table = None
        if costs:
            self.speed_table = speed_table(self.params, self.device, make_planner=Planner)
            weights = costed_weights(weights, self.cells.positions, costs, self.speed_table)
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
        own = self.exploration.inputs_in(self.active)  # the synapses learnt in this environment
        reachable = int(np.count_nonzero((own >= 0).any(axis=1)))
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
        self.basin = label_basins(own, res, self.params.synapse.active_ms)
        try:
            self.wave_speed = self._speed(res, best)
        except PlanningError:
            self.wave_speed = float("nan")  # only reported; nothing depends on it
        self.front = wave_front(res, self.cells, self.scenario.arena, targets, self.wave_speed, own,
                                self._front_raster(self.scenario.arena))
        self.health = wave_health(res, self.front, self.cells.spacing, len(self.scenario.environments))
        self.svf = res.svf
        self._measure_crosstalk(res)
        self.recorder.svf(self.sheet.step_index, self.cells.positions, self.svf,
                          self.svf_by_environment if len(self.layouts) > 1 else None)
        self.recorder.basins(self.sheet.step_index, self.cells.positions, self.basin, own)
        return res

    def _measure_crosstalk(self, res: WaveResult) -> None:
        """The wave's SVF at every environment's centres, over every synapse and over each
        environment's own, their local coherence, and the crosstalk spikes (Fig. 7)."""
        names = self.scenario.environment_names
        self.svf_by_environment = self._svf_everywhere(res)
        self.svf_coherence = {name: local_coherence(self.layouts[k].positions, self.svf_by_environment[name])
                              for k, name in enumerate(names)}
        self.svf_own_synapses = {name: self.svf if len(names) == 1 else synaptic_vector_field(
            self.layouts[k].positions, self.exploration.inputs_in(k), res.weights_after, res.weights_before)
            for k, name in enumerate(names)}
        self.svf_coherence_own_synapses = {name: local_coherence(self.layouts[k].positions, self.svf_own_synapses[name])
                                           for k, name in enumerate(names)}
        self.crosstalk_spikes = crosstalk_spikes(self.cells.positions, res.spike_cell, res.spike_ms,
                                                 self.cells.spacing)

    def _front_raster(self, arena):
        """The front diagnostics' raster graph of `arena` at the active cells' spacing, made on
        the first wave there: it does not depend on the targets or the wave, and making it is
        most of the diagnostics' time. The entry holds the arena, so its id stays its own."""
        key = (id(arena), float(self.cells.spacing))
        if key not in self._front_rasters:
            self._front_rasters[key] = (arena, front_raster(arena, self.cells.spacing))
        return self._front_rasters[key][1]

    def _svf_everywhere(self, res: WaveResult) -> dict[str, np.ndarray]:
        """The wave's Δw SVF at every environment's centres: the same synapse changes, Eq. 9
        with the cells placed where they are in that environment (Fig. 7B right)."""
        names = self.scenario.environment_names
        out = {names[self.active]: res.svf}
        if len(names) > 1:
            import warp as wp

            before = wp.array(np.asarray(res.weights_before, np.float32).reshape(-1), dtype=float,
                              device=self.sheet.device)
            for k, name in enumerate(names):
                if k != self.active:
                    self.sheet.use_environment(k)
                    out[name] = device_svf(self.sheet.network, before)
            self.sheet.use_environment(self.active)
        return out

    def start_reached_by_wave(self, start) -> bool:
        """The wave reached a start if one of the cells nearest to it fired."""
        d = np.linalg.norm(self.cells.positions - np.asarray(start, np.float32), axis=1)
        near = np.argsort(d)[:5]
        return bool(np.isfinite(self.wave_result.first_spike_ms[near]).any())

    def trial_time_limit(self, starts) -> float:
        """The trials' time limit, ms: navigate.time_limit, or navigate.time_per_spacing per cell
        spacing of the farthest start's geodesic (the wave's front diagnostics' distance at the
        cell nearest to it) where that is more, up to the longest time_limit allowed."""
        nav = self.params.navigate
        distance = None if self.front is None else self.front.distance
        if nav.time_per_spacing <= 0 or distance is None or not starts:
            return nav.time_limit
        nearest = [int(np.argmin(np.linalg.norm(self.cells.positions - np.asarray(s, np.float32), axis=1)))
                   for s in starts]
        far = distance[nearest]
        far = float(far[np.isfinite(far)].max()) if np.isfinite(far).any() else 0.0
        return min(max(nav.time_limit, nav.time_per_spacing * far / self.cells.spacing), TIME_LIMIT_MOST)

    def navigate(self) -> list[TrialOutcome]:
        """Every start reached by the wave navigates at once, as one batch of trials (trial k's
        noise is keyed to k, so it does not depend on which other starts run with it). The
        scenario's [[changes]] stop the batch at their times: the world changes and a new wave
        runs from the targets, and the trials go on from where the agents stand;
        `navigate.refresh_every` sends such a wave at its period without a change
        (wavewarp/replanning.py)."""
        t = time.perf_counter()
        starts = [np.asarray(s, float) for s in self.scenario.starts]
        reachable = [k for k, s in enumerate(starts) if self.start_reached_by_wave(s)]
        self._phase("navigate", len(reachable), "trials")
        first_step = self.sheet.step_index
        trials = {}
        sample_steps = 1
        world = self.world or World(self.scenario.arena)
        replanning = Replanning(self, reachable)
        self.changes = replanning.reports
        if reachable:
            raster = agent_raster(world, self.cells.spacing / 4.0) if world.polygons else None
            limit = self.trial_time_limit([starts[k] for k in reachable])
            params = self.params.replace(navigate={"time_limit": limit})
            ran = navigate(self.sheet, self.scenario.arena, self.cells, self.scenario.target_positions, params,
                           [starts[k] for k in reachable], keys=reachable, progress=self._tick(),
                           events=replanning.events(limit), raster=raster)
            trials = dict(zip(reachable, ran.trials))
            sample_steps = ran.sample_steps
            replanning.measure(world)
        out = []
        name = self.environment.name
        for k, s in enumerate(starts):
            if k not in trials:
                out.append(TrialOutcome(Trial(s, None, 0.0, np.vstack([s, s]), 0), "unreachable", name))
                continue
            trial = trials[k]
            samples = trial.trajectory[1:-1] if len(trial.trajectory) > 2 else trial.trajectory
            self.recorder.trial(k, first_step, sample_steps, samples,
                                steps=replanning.sample_steps(first_step, len(samples), sample_steps))
            if trial.rehearsal is not None:  # no agent moved: the clump's outcome is the trial's
                self.recorder.rehearsal(k, first_step, sample_steps, trial.rehearsal.points)
                out.append(TrialOutcome(trial, trial.rehearsal.outcome, name))
                continue
            out.append(TrialOutcome(trial, "reached" if trial.reached_target is not None else "timeout", name))
        self.sheet.drain()
        summary = ", ".join(f"start {k}: {o.outcome}" for k, o in enumerate(out))
        self.progress.end(f"({summary})")
        self.phase_seconds["navigate"] = time.perf_counter() - t
        return out

    def set_world(self, world: World) -> None:
        """Set the sheet up for `world`: silence the cells inside its added obstacles and disable
        the synapses across them (and give back those of obstacles gone)."""
        net = self.sheet.network
        if world.polygons or net.silenced_count or net.disabled is not None:
            install_world(net, self.cells.positions, self.exploration.pre, world)
        self.world = world

    def run(self) -> PlanResult:
        self.explore()
        return self.plan()

    def plan(self, environment: int | str | None = None) -> PlanResult:
        """Wave and navigation on the explored network (explore() or an installed exploration),
        in `environment` (a name or an index), or in every environment in turn (None): the
        result is the first environment's plan, with all trials and every plan in
        `environment_plans`."""
        if environment is not None or len(self.scenario.environments) == 1:
            if environment is not None:
                self.use_environment(environment)
            return self.plan_active()
        plans = []
        for k in range(len(self.scenario.environments)):
            self.use_environment(k)
            plans.append(self.plan_active())
        self.use_environment(0)
        seconds = dict(plans[0].phase_seconds)  # exploration once, every wave and navigation
        for phase in ("wave", "navigate"):
            seconds[phase] = sum(p.phase_seconds.get(phase, 0.0) for p in plans)
        return dataclasses.replace(plans[0], trials=[t for p in plans for t in p.trials], phase_seconds=seconds,
                                   environment_plans=plans)

    def plan_active(self) -> PlanResult:
        """Wave and navigation in the active environment, from `self.scenario`'s targets to its
        starts (a caller may have set others there), in the scenario's arena with `obstacles`
        added; the scenario's [[changes]] come during navigation."""
        given = self.scenario
        world = World(given.arena).with_obstacles(self.obstacles)
        self.set_world(world)
        if world.changed:  # the plan is made, and measured, in the arena with the obstacles
            self.scenario = dataclasses.replace(given, arena=world.arena())
        try:
            return self._plan_in_world(world)
        finally:
            self.scenario = given

    def _plan_in_world(self, world: World) -> PlanResult:
        self.wave()
        self.world = world
        trials = self.navigate()
        names = self.scenario.environment_names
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
            speed_table=self.speed_table,
            synapse_count=int((self.exploration.pre >= 0).sum()),
            basin=self.basin,
            wave_speed=self.wave_speed,
            probe_speed=self.probe_speed,
            probe_spikes=self.probe_spikes,
            front=self.front,
            health=self.health,
            environment=self.environment.name,
            positions_by_environment={name: self.layouts[k].positions for k, name in enumerate(names)},
            svf_by_environment=self.svf_by_environment,
            svf_coherence=self.svf_coherence,
            svf_own_synapses=self.svf_own_synapses,
            svf_coherence_own_synapses=self.svf_coherence_own_synapses,
            crosstalk_spikes=self.crosstalk_spikes,
            changes=list(self.changes),
            exploration_seconds=self.phase_seconds.get("explore"),
        )
