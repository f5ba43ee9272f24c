"""The Python API: explore a network once, then plan on it as often as needed.

    net = wavewarp.build("t-maze", device="cpu", seed=1)    # explores once
    plan = net.plan(targets=[[0.1, 0.9]], starts=[[0.5, 0.1]])
    plan.trajectories, plan.svf, plan.first_spike_ms, plan.outcomes
    net.save("net.npz"); net = wavewarp.load("net.npz")
    wavewarp.build("two-environments").plan(environment="infinity")   # one of several environments

Every plan starts from the explored weights, restored exactly, and a plan's noise is keyed to
its own trials and their step counts, so plans do not depend on their order. `save` keeps the
place-field centres, the synapses, the explored weights and the scenario (its TOML: arena and
parameters), so a network explored once serves later processes.
"""

from __future__ import annotations

import dataclasses
import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .world.cells import PlaceCells
from .world.cost import CostMap
from .world.cost_image import cost_raster
from .phases.explore import Exploration
from .world.map_arena import MapArena
from .world.maps import OccupancyGrid
from .model.params import EXPLORATION_GROUPS
from .planner import Planner
from .phases.results import PlanResult
from .world.changes import World, checked_obstacle, parse_changes
from .world.scenario import Scenario, Target, load_scenario, not_free_text, parse_costs, parse_scenario
from .model.spikes import SpikeCollector, SpikeMonitor

FORMAT = 1
"""Version of the .npz layout that `save` writes (a network of several environments adds
`layout_positions`, `layout_spacing` and `environment`; one environment is written as before;
a map's network holds `map_free`, `map_resolution`, `map_origin`, `map_source` and `map_units`,
the last added later: a file without it reads as a map of unnamed units, and a ROS map's
`map_unknown`, its pixels of unknown occupancy, added later still: a file without it tells
unknown pixels from occupied ones no more)."""


@dataclass
class Plan:
    """What one plan found: the wave's field and the trials from each start."""

    result: PlanResult
    spikes: dict[str, np.ndarray] | None = None
    """With `plan(spikes=True)`: every spike's `cell`, `time_ms`, `phase` and `trial` (see
    wavewarp/model/spikes.py), as a spike monitor gives them."""
    network: "PlanningNetwork | None" = None
    """The network that made the plan (for `replan`)."""
    request: dict | None = None
    """The arguments of the `plan` call that made it."""

    def replan(self, obstacles=None, remove=None, at_ms: float = 0.0) -> "Plan":
        """The same plan, with the world changing at `at_ms` of navigation: `obstacles` (polygons)
        appear, the obstacles named in `remove` go ("obstacles[K]" of the arena, or a change's
        name), and a new wave runs from the targets while the trials wait. Plans do not depend on
        their order, so the result equals this plan until `at_ms`; its changes come after this
        plan's own."""
        if self.network is None:
            raise ValueError("this plan was not made by PlanningNetwork.plan")
        request = dict(self.request or {})
        tables = change_tables(self.result.scenario.changes)
        tables += [{"time": float(at_ms), "polygon": np.asarray(p, float).tolist(), "name": f"replan[{len(tables) + k}]"}
                   for k, p in enumerate(obstacles or [])]
        tables += [{"time": float(at_ms), "remove": str(name)} for name in (remove or [])]
        request["changes"] = tables
        return self.network.plan(**request)

    @property
    def rehearsals(self) -> list:
        """With `navigate.mode = "rehearse"`: each start's Rehearsal (`points`, the clump's centre
        every sample; `outcome`; `time_ms`; `reached_target`), None where it did not rehearse."""
        return [t.trial.rehearsal for t in self.result.trials]

    @property
    def changes(self) -> list:
        """What each change of the world did during navigation (ChangeReport: silenced cells,
        disabled synapses, the new wave's model and wall time, each agent's place and geodesic)."""
        return self.result.changes

    @property
    def spike_monitor(self) -> SpikeMonitor:
        """The plan's spikes as a SpikeMonitor (`i`, `t`, `spike_trains()`, `rate()`); needs
        `plan(spikes=True)`."""
        if self.spikes is None:
            raise ValueError("this plan kept no spikes: plan(spikes=True)")
        return SpikeMonitor(self.spikes, len(self.result.cells.positions))

    @property
    def trajectories(self) -> list[np.ndarray]:
        """[T, 2] path of the agent from each start, arena units."""
        return [t.trial.trajectory for t in self.result.trials]

    @property
    def outcomes(self) -> list[str]:
        """'reached', 'timeout' or 'unreachable', for each start."""
        return [t.outcome for t in self.result.trials]

    @property
    def reached_targets(self) -> list[int | None]:
        return [t.trial.reached_target for t in self.result.trials]

    @property
    def svf(self) -> np.ndarray:
        """[N, 2] the synaptic vector field (Eq. 9) at the place-field centres."""
        return self.result.svf

    @property
    def first_spike_ms(self) -> np.ndarray:
        """[N] first spike of each cell after the wave began, ms (NaN: never fired)."""
        return self.result.wave.first_spike_ms

    @property
    def basin(self) -> np.ndarray:
        """[N] target whose front reached each cell first (-1: none)."""
        return self.result.basin


def change_tables(changes) -> list[dict]:
    """WorldChanges as the [[changes]] tables that give them."""
    return [{"time": c.time_ms, "polygon": c.polygon.tolist(), "name": c.name} if c.polygon is not None else
            {"time": c.time_ms, "remove": c.name} for c in changes]


class PlanningNetwork:
    """An explored sheet on a device, ready to plan."""

    def __init__(self, planner: Planner):
        self._planner = planner
        self.scenario = planner.scenario
        self.explored_weights = planner.explored_weights
        """[N, m] the weights exploration made; every plan starts from them, with its costs."""

    @property
    def positions(self) -> np.ndarray:
        """[N, 2] place-field centres in the first environment, arena units."""
        return self._planner.layouts[0].positions

    @property
    def environments(self) -> dict[str, np.ndarray]:
        """[N, 2] the cells' place-field centres in each environment, by name."""
        return {e.name: c.positions for e, c in zip(self.scenario.environments, self._planner.layouts)}

    @property
    def spacing(self) -> float:
        """h, the spacing of the place-cell grid, arena units."""
        return self._planner.cells.spacing

    @property
    def synapses(self) -> np.ndarray:
        """[N, m] presynaptic cell of each input slot (-1: empty)."""
        return self._planner.exploration.pre

    @property
    def device(self) -> str:
        return self._planner.device

    @property
    def seed(self) -> int:
        return self._planner.seed

    def plan(self, targets=None, starts=None, rewards=None, spikes: bool = False, costs=None,
             environment: int | str | None = None, obstacles=None, changes=None) -> Plan:
        """A wave from `targets` (default: the scenario's) and navigation from `starts` (default:
        the scenario's); `rewards` gives each target's reward (default: all equal); `spikes`
        keeps every spike of the plan; `costs` replaces the scenario's costly regions, as a
        CostMap or as [[costs]] tables would give them: [{"polygon": [[x, y], ...], "factor": c}].
        `environment` (a name or an index) chooses where the wave and the trials run in a
        network of several environments; by default a plan with the scenario's targets and
        starts runs in each environment in turn (as `wavewarp run`), and one given targets or
        starts runs in the first. `obstacles` (polygons, [[x, y], ...] each) are obstacles from the
        plan's start, beyond the arena's: no new exploration, their cells silenced and the synapses
        across them disabled (wavewarp/phases/replan.py). `changes` replaces the scenario's
        [[changes]], tables as a scenario gives them ({"time": ms, "polygon": [...]} or {"time": ms,
        "remove": NAME}); see also `Plan.replan`."""
        request = dict(targets=targets, starts=starts, rewards=rewards, spikes=spikes, costs=costs,
                       environment=environment, obstacles=obstacles, changes=changes)
        plan = self._plan_request(targets, starts, rewards, spikes, costs, environment, obstacles, changes)
        plan.network, plan.request = self, request
        return plan

    def _plan_request(self, targets, starts, rewards, spikes, costs, environment, obstacles, changes) -> Plan:
        full = self.scenario
        chosen_costs = full.costs if costs is None else costs if isinstance(costs, CostMap) else CostMap(
            parse_costs(list(costs), "<plan costs>"))
        if chosen_costs and len(full.environments) > 1:
            raise ValueError("costly regions need a network of one environment")
        if (environment is None and targets is None and starts is None and rewards is None and costs is None and
                obstacles is None and changes is None):
            return self._plan(None, full, spikes)
        sc = full.in_environment(0 if environment is None else full.environment_index(environment))
        if targets is None:
            chosen = sc.targets
        else:
            positions = np.atleast_2d(np.asarray(targets, float))
            given = [None] * len(positions) if rewards is None else list(rewards)
            if len(given) != len(positions):
                raise ValueError(f"{len(given)} rewards for {len(positions)} targets")
            chosen = tuple(Target(p, r) for p, r in zip(positions, given))
        chosen_starts = sc.starts if starts is None else tuple(np.atleast_2d(np.asarray(starts, float)))
        target_points = np.array([t.position for t in chosen])
        walls = tuple(checked_obstacle(np.asarray(p, float).tolist(), f"obstacles[{k}]", sc.arena, target_points,
                                       "<plan obstacles>") for k, p in enumerate(obstacles or []))
        if walls and len(full.environments) > 1:
            raise ValueError("obstacles need a network of one environment")
        world = World(sc.arena).with_obstacles(walls)
        for what, points in (("target", target_points), ("start", chosen_starts)):
            outside = [k for k, p in enumerate(points) if not world.arena().contains(np.asarray(p)[None])[0]]
            if outside:
                raise ValueError(f"{what} {outside[0]}: {not_free_text(world.arena(), points[outside[0]])}")
        chosen_changes = sc.changes
        if changes is not None:
            if len(full.environments) > 1:
                raise ValueError("changes of the world need a network of one environment")
            chosen_changes = parse_changes(list(changes), sc.arena, target_points, sc.params.navigate.time_limit,
                                           "<plan changes>", start=world)
        planner = self._planner
        if chosen_costs is not planner.costs:
            planner.set_costs(chosen_costs)
        planner.obstacles = walls
        try:
            return self._plan(dataclasses.replace(sc, targets=chosen, starts=chosen_starts, costs=chosen_costs,
                                                  changes=chosen_changes), full, spikes)
        finally:
            planner.obstacles = ()

    def _plan(self, chosen: Scenario | None, full: Scenario, spikes: bool) -> Plan:
        """Plan in `chosen`'s active environment with its targets and starts, or in every
        environment (None)."""
        planner = self._planner
        collector = SpikeCollector(planner.params.neuron.dt) if spikes else None
        planner.spikes, planner.sheet.spike_sink = collector, collector
        try:
            if chosen is None:
                result = planner.plan()
            else:
                planner.use_environment(chosen.active)
                planner.scenario = chosen
                result = planner.plan_active()
            return Plan(result, collector.arrays() if collector is not None else None)
        finally:
            planner.scenario = full
            planner.use_environment(0)
            planner.spikes = planner.sheet.spike_sink = None

    def save(self, path: str | Path) -> None:
        """Write the explored network to a .npz file (written whole, then renamed)."""
        from .outputs.run_dir import atomic_write_bytes

        ex = self._planner.exploration
        buf = io.BytesIO()
        arena = self.scenario.arena
        grid = {}
        if isinstance(arena, MapArena):  # the map travels with the network, and its cost image
            grid = dict(map_free=arena.grid.free, map_resolution=np.float64(arena.resolution),
                        map_origin=np.array(arena.grid.origin, float), map_source=np.array(arena.source),
                        map_units=np.array(arena.units or ""))
            if arena.grid.unknown is not None:  # a ROS map's unknown pixels, told apart in messages
                grid["map_unknown"] = np.asarray(arena.grid.unknown, bool)
            if self.scenario.costs.image is not None:
                grid["cost_factors"] = self.scenario.costs.image.mask[::-1]
        layouts = self._planner.layouts
        if len(layouts) > 1:  # every environment's centres, and where each synapse was learnt
            if any(isinstance(e.arena, MapArena) for e in self.scenario.environments):
                raise ValueError("a network of several environments on maps cannot be saved yet")
            grid = dict(layout_positions=np.stack([c.positions for c in layouts]),
                        layout_spacing=np.array([c.spacing for c in layouts], float), environment=ex.environment)
        np.savez(buf, format=np.int64(FORMAT), scenario=np.array(self.scenario.text), seed=np.int64(self.seed), **grid,
                 positions=self.positions, spacing=np.float64(layouts[0].spacing), pre=ex.pre,
                 potential=ex.potential, weights=self.explored_weights,
                 exploration=np.array([ex.spike_count, ex.pair_count, ex.duration_ms, ex.silent_cells], float))
        atomic_write_bytes(Path(path), buf.getvalue())


def build(scenario: Scenario | str | Path | None = None, device: str = "cpu", seed: int | None = None) -> PlanningNetwork:
    """Place the cells of a scenario (a Scenario, a .toml path or a built-in name) and explore."""
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    planner = Planner(sc, device=device, seed=seed)
    planner.explore()
    return PlanningNetwork(planner)


class NetworkMismatch(ValueError):
    """A saved network was explored in another arena, or with other exploration parameters."""




def _saved_scenario(z, path) -> Scenario:
    if int(z["format"]) != FORMAT:
        raise ValueError(f"{path}: network file format {int(z['format'])}, this version reads {FORMAT}")
    arena = image = None
    if "map_free" in z:
        units = (str(z["map_units"]) or None) if "map_units" in z else None  # older files: unnamed
        unknown = z["map_unknown"].astype(bool) if "map_unknown" in z else None  # older files: not told apart
        arena = MapArena(OccupancyGrid(z["map_free"].astype(bool), float(z["map_resolution"]),
                                       tuple(float(v) for v in z["map_origin"]), units, unknown), str(z["map_source"]))
    if "cost_factors" in z:
        image = cost_raster(z["cost_factors"], arena)
    return parse_scenario(str(z["scenario"]), f"<network {path}>", arena=arena, cost_image=image)


def check_network(path: str | Path, scenario: Scenario, seed: int) -> None:
    """Raise NetworkMismatch unless the network in `path` was explored as `scenario` would be."""
    from .outputs.run_dir import same_arena

    with np.load(path) as z:
        saved = _saved_scenario(z, path)
        saved_seed = int(z["seed"])
    if len(saved.environments) != len(scenario.environments) or not all(
            same_arena(a.arena, b.arena) for a, b in zip(saved.environments, scenario.environments)):
        raise NetworkMismatch(f"{path}: explored in another arena than {scenario.source}'s")
    for group in EXPLORATION_GROUPS:
        if getattr(saved.params, group) != getattr(scenario.params, group):
            raise NetworkMismatch(f"{path}: explored with other [{group}] parameters than {scenario.source}")
    s, t = saved.params.synapse, scenario.params.synapse
    if (s.inputs_per_cell, s.weight) != (t.inputs_per_cell, t.weight):
        raise NetworkMismatch(f"{path}: explored with other synapse.inputs_per_cell or synapse.weight")
    if saved_seed != seed:
        raise NetworkMismatch(f"{path}: explored with seed {saved_seed}, the run asks for {seed}")


def install_network(planner: Planner, path: str | Path) -> None:
    """Give `planner` the saved exploration of `path` (its cells must be the saved ones)."""
    with np.load(path) as z:
        spikes, pairs, duration, silent = z["exploration"]
        planner.install(Exploration(z["pre"], z["potential"], None, int(spikes), int(pairs), float(duration),
                                    int(silent), z["environment"] if "environment" in z else None), z["weights"])


def saved_cells(path: str | Path) -> PlaceCells | list[PlaceCells]:
    """The place cells of a saved network: one PlaceCells, or one per environment."""
    with np.load(path) as z:
        if "layout_positions" in z:
            return [PlaceCells(p.astype(np.float32), float(h)) for p, h in zip(z["layout_positions"], z["layout_spacing"])]
        return PlaceCells(z["positions"].astype(np.float32), float(z["spacing"]))


def load(path: str | Path, device: str = "cpu", scenario: Scenario | None = None,
         check: bool = True) -> PlanningNetwork:
    """A network saved by `PlanningNetwork.save`, on `device`, without exploring again. With
    `scenario`, plans use its targets, starts and wave and navigation parameters; it must match
    the network's arena, seed and exploration parameters (else NetworkMismatch), unless the
    caller knows it does (`check=False`: a cache keyed by exactly those)."""
    with np.load(path) as z:
        saved = _saved_scenario(z, path)
        seed = int(z["seed"])
    if scenario is not None and check:
        check_network(path, scenario, seed)
    planner = Planner(scenario or saved, device=device, seed=seed, cells=saved_cells(path))
    install_network(planner, path)
    return PlanningNetwork(planner)
