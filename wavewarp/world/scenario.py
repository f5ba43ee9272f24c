"""Scenarios are data: a TOML file with the arena, targets, starts and parameter overrides.

Every problem becomes one `ScenarioError` whose text names the file, the key and the problem,
so the CLI can print it on one line and exit with status 2. This module is the loader: it walks
the TOML (keys, tables, types) and applies the rules of `wavewarp.world.validation` (numbers, polygons,
the arena, parameter ranges, run budgets, connected regions). No other exception leaves
`parse_scenario` or `load_scenario`, whatever the input bytes.

Keys (docs/scenarios.md has a full example):
  name, description, seed
  [arena] free = [polygon, ...], obstacles = [polygon, ...]   (polygon = [[x, y], ...])
     or   map = "FILE" (a .map or ROS .yaml, relative to the scenario file), resolution = R,
          cost = "IMAGE" (optional grey cost per map cell, wavewarp/world/cost_image.py), cost_max = F
  [[targets]] position = [x, y], reward = R (optional)
  [[starts]]  position = [x, y]
     on a map, a target or start may give pixel = [column, row] instead of position (row 0 at
     the top of the image): the centre of that pixel
  or, for several environments stored in one network (paper Fig. 7-8), instead of the three:
  [[environments]] name = "A", [environments.arena] ..., [[environments.targets]] ...,
                   [[environments.starts]] ...  (the same keys, per environment; no costs)
  [[costs]]   polygon = [[x, y], ...], factor = C   (cost per unit length there; wavewarp/world/cost.py)
  [neuron] [synapse] [stdp] [inhibition] [oscillation] [cells] [explore] [wave] [navigate]:
      overrides of the fields of the same-named groups in wavewarp.model.params, over the
      defaults for one environment or for several (`default_parameters` there)

What an accepted scenario guarantees is listed in `wavewarp.world.validation`. Starts whose connected
region of free space holds no target are not an error: `Scenario.warnings()` names them, and the
run reports them as unreachable.

A plain [arena] file is one environment, named "arena"; `Scenario.arena`, `targets` and `starts`
are always those of the active environment (the first, unless `in_environment` chose another).
"""

from __future__ import annotations

import dataclasses
import difflib
import tomllib
from dataclasses import dataclass
from functools import cached_property
from importlib import resources
from pathlib import Path

import numpy as np

from .arena import Arena
from .cells import MapDensity, map_density, placed_count
from .changes import WorldChange, parse_changes
from .cost import CostMap, CostRegion
from .cost_image import parse_cost_image
from .map_arena import MapArena
from .maps import read_map
from ..model.params import GROUPS, AppliedDefaults, CostParameters, ModelParameters, complete_defaults, default_parameters
from ..model.ranges import ranges_of
from .record_options import RecordOptions
from .scenario_tables import check_keys, checked_parameters, group_overrides, require, require_list
from .validation import (RANGES, ScenarioError, check_budget, check_cells_fit, check_vertex_total,
                         finite_number, point, polygon, type_name)

__all__ = ["Environment", "Scenario", "ScenarioError", "Target", "builtin_names", "builtin_text", "load_scenario", "parse_scenario",
           "scenario_from_data"]

TOP_KEYS = ("name", "description", "seed", "arena", "targets", "starts", "costs", "environments", *GROUPS, "record",
            "changes")
ENVIRONMENT_KEYS = ("name", "arena", "targets", "starts")
SINGLE_ENVIRONMENT = "arena"
"""The name of the one environment of a plain [arena] scenario."""
ENVIRONMENT_LIMIT = 32
"""Environments of one scenario: each is explored in turn, and each adds its synapses."""
ENVIRONMENT_NAME_CHARACTERS = frozenset("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-")
"""An environment's name keys arrays of svf.npz and entities of the recording: plain characters."""
FILE_LIMIT = 1_000_000
"""Bytes (characters) of a scenario file."""
CELL_LIMIT = RANGES[("cells", "cell_count")].hi
"""Place cells a map may ask for (the range of cells.cell_count)."""
TARGET_LIMIT = 256
START_LIMIT = 1000
COST_LIMIT = 256
@dataclass(frozen=True)
class Target:
    position: np.ndarray
    reward: float | None = None


@dataclass(frozen=True)
class Environment:
    """One arena with its own targets and starts; every cell has a place field in each."""

    name: str
    arena: Arena
    targets: tuple[Target, ...]
    starts: tuple[np.ndarray, ...]

    @property
    def target_positions(self) -> np.ndarray:
        return np.array([t.position for t in self.targets])


@dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    seed: int
    arena: Arena
    targets: tuple[Target, ...]
    starts: tuple[np.ndarray, ...]
    params: ModelParameters
    source: str
    record: RecordOptions = RecordOptions()
    """What a recording of this scenario holds ([record])."""
    text: str = ""
    """The TOML the scenario was read from."""
    cell_note: str = ""
    """How the place cells of a map were counted (empty for polygons); the run prints it."""
    costs: CostMap = CostMap()
    """Costly regions ([[costs]]): applied to the explored weights before every plan."""
    environments: tuple[Environment, ...] = ()
    """Every environment the network stores, in the scenario's order (one for a plain [arena])."""
    active: int = 0
    """Index of the environment that `arena`, `targets` and `starts` are taken from."""
    defaults: AppliedDefaults = AppliedDefaults()
    """Which defaults `params` started from: one environment's, or several environments' (the
    fields of those in use), before the scenario's own tables."""
    changes: tuple[WorldChange, ...] = ()
    """[[changes]]: obstacles that appear or go during navigation (wavewarp/world/changes.py)."""

    @property
    def environment_names(self) -> list[str]:
        return [e.name for e in self.environments]

    @cached_property
    def placed_cell_count(self) -> int:
        """The place cells a run of this scenario places (cells.cell_count sets the grid's spacing;
        in one environment its points in free space are the cells, near that count)."""
        return placed_count([e.arena for e in self.environments] or [self.arena], self.params.cells)

    def environment_index(self, which: int | str | None) -> int:
        """The index of an environment given by name or index (None: the active one)."""
        if which is None:
            return self.active
        if isinstance(which, str):
            names = self.environment_names
            if which not in names:
                raise ValueError(f"no environment named {which!r}; the scenario has {', '.join(names)}")
            return names.index(which)
        if not 0 <= int(which) < len(self.environments):
            raise ValueError(f"environment {which} out of range: the scenario has {len(self.environments)}")
        return int(which)

    def in_environment(self, which: int | str) -> "Scenario":
        """The same scenario with environment `which` active: its arena, targets and starts."""
        k = self.environment_index(which)
        e = self.environments[k]
        return dataclasses.replace(self, arena=e.arena, targets=e.targets, starts=e.starts, active=k)

    @property
    def target_positions(self) -> np.ndarray:
        return np.array([t.position for t in self.targets])

    @property
    def rewards(self) -> np.ndarray:
        """Rewards with unspecified ones equal to the largest given (all equal by default)."""
        given = [t.reward for t in self.targets if t.reward is not None]
        default = max(given) if given else 1.0
        return np.array([default if t.reward is None else t.reward for t in self.targets], dtype=float)

    @cached_property
    def regions(self) -> tuple[np.ndarray, np.ndarray]:
        """Connected region of free space (on the arena's fine raster) of each target and each
        start: ([targets], [starts]) labels 1..R."""
        return self.arena.region_of(self.target_positions), self.arena.region_of(np.array(self.starts))

    def unreachable_starts(self) -> list[int]:
        """Indices of the starts whose connected region of free space holds no target."""
        targets, starts = self.regions
        return [int(k) for k in np.flatnonzero(~np.isin(starts, targets))]

    def warnings(self) -> list[str]:
        """One-line notes about a valid scenario that will not run as its author may expect."""
        if len(self.environments) > 1:
            return [f"environments[{e}].{w}" for e in range(len(self.environments))
                    for w in self.in_environment(e)._own_warnings()]
        return self._own_warnings()

    def _own_warnings(self) -> list[str]:
        return [f"starts[{k}] is not connected to any target (it will be reported as unreachable)"
                for k in self.unreachable_starts()]


def builtin_names() -> list[str]:
    root = resources.files("wavewarp.scenarios")
    return sorted(p.name[: -len(".toml")] for p in root.iterdir() if p.name.endswith(".toml"))


def builtin_text(name: str) -> str:
    return resources.files("wavewarp.scenarios").joinpath(f"{name}.toml").read_text(encoding="utf-8")


def builtin_folder() -> Path:
    """Where built-in scenarios live: their maps are named relative to it."""
    return Path(str(resources.files("wavewarp.scenarios")))


def base_of(source: str) -> Path:
    """The folder a scenario's map paths are relative to: the scenario file's, the built-in
    scenarios' for a built-in one, or the working folder for a scenario that is not a file."""
    if source.startswith("<built-in "):
        return builtin_folder()
    return Path(source).parent if source and not source.startswith("<") else Path(".")


def load_scenario(spec: str | Path | None = None) -> Scenario:
    """A scenario from a path, or a built-in one by name (default: the T-maze)."""
    spec = "t-maze" if spec is None else str(spec)
    path = Path(spec)
    try:
        is_path = path.suffix == ".toml" or path.exists()
        if is_path:
            if not path.is_file():
                raise ScenarioError(spec, "", "no such scenario file")
            size = path.stat().st_size
            if size > FILE_LIMIT:
                raise ScenarioError(spec, "", f"too large for a scenario file ({size} bytes; at most {FILE_LIMIT})")
            raw = path.read_bytes()
    except OSError as e:
        raise ScenarioError(spec, "", f"cannot read: {e.strerror or e}") from None
    if is_path:
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as e:
            raise ScenarioError(spec, "", f"not UTF-8 text (byte {e.start})") from None
        return parse_scenario(text, spec, base=path.parent)
    if spec in builtin_names():
        return parse_scenario(builtin_text(spec), f"<built-in {spec}>", base=builtin_folder())
    near = difflib.get_close_matches(spec, builtin_names(), n=1)
    hint = f"; did you mean '{near[0]}'?" if near else f"; built-in scenarios: {', '.join(builtin_names())}"
    raise ScenarioError(spec, "", "no such file or built-in scenario" + hint)


def parse_scenario(text: str, source: str = "<string>", base: Path | None = None,
                   arena: MapArena | None = None, cost_image=None) -> Scenario:
    """The scenario in TOML `text`, fully validated; any problem is a ScenarioError. A map is
    read relative to `base` (default: the folder of `source`), unless `arena` gives it (a saved
    network keeps its map), and so is its cost image, unless `cost_image` gives it."""
    try:
        scenario = _parse(text, source, base, arena, cost_image)
        scenario.warnings()  # the regions of every environment, computed now so that it cannot fail later
        return scenario
    except ScenarioError:
        raise
    except RecursionError:
        raise ScenarioError(source, "", "nested too deeply") from None
    except Exception as e:  # a safety net: a bug in validation is still one line, never a traceback
        raise ScenarioError(source, "", f"unexpected problem while validating ({type(e).__name__}: {e}); "
                                        "please report it") from None


def _parse(text: str, source: str, base: Path | None, arena: MapArena | None, cost_image) -> Scenario:
    if len(text) > FILE_LIMIT:
        raise ScenarioError(source, "", f"too large for a scenario ({len(text)} characters; at most {FILE_LIMIT})")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ScenarioError(source, "", f"invalid TOML: {e}") from None
    except RecursionError:
        raise ScenarioError(source, "", "invalid TOML: nested too deeply") from None
    except ValueError as e:  # tomllib lets Python's limit on integer digits through
        problem = "a number has too many digits" if "digits" in str(e) else str(e)
        raise ScenarioError(source, "", f"invalid TOML: {problem}") from None
    return scenario_from_data(data, source, text, base=base, arena=arena, cost_image=cost_image)


def scenario_from_data(data: dict, source: str, text: str = "", base: Path | None = None,
                       arena: MapArena | None = None, cost_image=None) -> Scenario:
    """The scenario in a decoded TOML table, fully validated (a sweep's points come this way, with
    their parameters set in `data`). `base`, `arena` and `cost_image` as for `parse_scenario`."""
    check_keys(data, TOP_KEYS, "", source)
    name = require(data, "name", str, source)
    if not name.strip():
        raise ScenarioError(source, "name", "must not be empty")
    if len(name) > 100 or not name.isprintable() or "/" in name or "\\" in name or name.strip() in (".", ".."):
        raise ScenarioError(source, "name", "must be a plain name that can name a folder (at most 100 printable "
                                            "characters, no '/' or '\\', not '.' or '..')")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise ScenarioError(source, "description", f"must be a string, not {type_name(description)}")
    seed = require(data, "seed", int, source)
    if not 0 <= seed < 2**63:
        raise ScenarioError(source, "seed", "must be a non-negative integer below 2^63")

    base = base_of(source) if base is None else base
    environments = parse_environments(data, source, base, arena)
    costs = parse_cost_map(data, environments[0].arena, source, base, cost_image)

    params, overrides = checked_parameters(default_parameters(len(environments)),
                                           {g: data[g] for g in GROUPS if g in data}, source)
    wheres = environment_keys(data, len(environments))
    params, densities = count_cells(environments, wheres, params, overrides, source)
    params, defaults = complete_defaults(params, len(environments), overrides)
    for e, where in zip(environments, wheres):
        check_cells_fit(e.arena, params.cells.cell_count, source, where=where)
    cell_note = cell_notes(densities, environments, params)
    record = RecordOptions()
    if "record" in data:
        record = dataclasses.replace(record, **group_overrides(data["record"], "record", record, source))
    first = environments[0]
    changes = ()
    if "changes" in data:
        if len(environments) > 1:
            raise ScenarioError(source, "changes", "changes of the world need a plain [arena], not [[environments]]")
        changes = parse_changes(data["changes"], first.arena, first.target_positions, params.navigate.time_limit,
                                source)
        if changes and params.navigate.mode == "rehearse":
            raise ScenarioError(source, "changes", "a rehearsal (navigate.mode = \"rehearse\") takes no changes of the "
                                                   "world")
    scenario = Scenario(name, description, seed, first.arena, first.targets, first.starts, params, source, record,
                        text, cell_note, costs=costs, environments=tuple(environments), defaults=defaults,
                        changes=changes)
    try:
        check_budget(params, [e.arena for e in environments], sum(len(e.starts) for e in environments),
                     any(np.ptp(scenario.in_environment(k).rewards) > 0 for k in range(len(environments))), source,
                     waves=len(environments) + len(changes) + refresh_waves(params))
    except ScenarioError as e:
        if not cell_note or e.key != "cells.cell_count":
            raise
        raise ScenarioError(source, at(wheres[0], "arena.map") if len(wheres) == 1 else "cells.cell_count",
                            f"{cell_note}; {e.problem}") from None
    return scenario


def refresh_waves(params: ModelParameters) -> int:
    """The waves `navigate.refresh_every` sends during trials of `navigate.time_limit` (the
    budget check's count, before any wave: a far start's longer limit, which only its wave can
    tell, may send more)."""
    return refresh_count(params.navigate.time_limit, params.navigate.refresh_every)


def refresh_count(time_limit: float, refresh_every: float) -> int:
    """The refresh waves of trials `time_limit` ms long, one every `refresh_every` ms (0: none)."""
    return int(time_limit // refresh_every) if refresh_every > 0 else 0


def at(where: str, key: str) -> str:
    """A key inside the table at `where` ("" is the top level)."""
    return f"{where}.{key}" if where else key


def environment_keys(data: dict, count: int) -> list[str]:
    """Where each environment's keys live: "" for a plain [arena], else "environments[k]"."""
    return [f"environments[{k}]" for k in range(count)] if "environments" in data else [""]


ONE_ENVIRONMENT_COSTS = "costly regions need a plain [arena], not [[environments]]"


def parse_environments(data: dict, source: str, base: Path, given: MapArena | None) -> list[Environment]:
    """The environments of a scenario: its [[environments]], or the one of [arena], [[targets]]
    and [[starts]]."""
    if "environments" not in data:
        return [parse_environment(data, "", SINGLE_ENVIRONMENT, source, base, given)]
    for key in ("arena", "targets", "starts"):
        if key in data:
            raise ScenarioError(source, key, "give [arena], [[targets]] and [[starts]], or [[environments]], not both")
    entries = require_list(data, "environments", "", source, limit=ENVIRONMENT_LIMIT)
    environments = []
    for k, entry in enumerate(entries):
        where = f"environments[{k}]"
        if not isinstance(entry, dict):
            raise ScenarioError(source, where, "must be a table with a name, an arena, targets and starts")
        if "costs" in entry:
            raise ScenarioError(source, f"{where}.costs", ONE_ENVIRONMENT_COSTS)
        check_keys(entry, ENVIRONMENT_KEYS, where, source)
        name = require(entry, "name", str, source, where)
        if not 1 <= len(name) <= 40 or not set(name) <= ENVIRONMENT_NAME_CHARACTERS:
            raise ScenarioError(source, f"{where}.name", "must be 1 to 40 letters, digits, '_' or '-' (it names "
                                                         "arrays of svf.npz and views of the recording)")
        if name in [e.name for e in environments]:
            raise ScenarioError(source, f"{where}.name", f"'{name}' names an earlier environment too")
        environments.append(parse_environment(entry, where, name, source, base, given if len(entries) == 1 else None))
    return environments


def parse_environment(table: dict, where: str, name: str, source: str, base: Path,
                      given: MapArena | None) -> Environment:
    """One environment: the arena, targets and starts in `table` (the scenario's top level, or an
    [[environments]] entry at `where`), each point checked to lie in free space."""
    arena = parse_arena(require(table, "arena", dict, source, where), source, base, given, where)
    if arena.area <= 0 and isinstance(arena, MapArena):
        raise ScenarioError(source, at(where, "arena.map"), "the map has no free cell")
    if arena.area <= 0:
        raise ScenarioError(source, at(where, "arena"), "free space is empty (obstacles cover every free polygon, "
                                                        "or it is too thin to resolve)")
    targets = [parse_target(t, i, source, where, arena)
               for i, t in enumerate(require_list(table, "targets", where, source, limit=TARGET_LIMIT))]
    starts = [parse_start(s, i, source, where, arena)
              for i, s in enumerate(require_list(table, "starts", where, source, limit=START_LIMIT))]
    for label, pts in (("targets", [t.position for t in targets]), ("starts", starts)):
        inside = arena.contains(np.array(pts))
        for i, ok in enumerate(inside):
            if not ok:
                raise ScenarioError(source, at(where, f"{label}[{i}].position"), not_free_text(arena, pts[i]))
    return Environment(name, arena, tuple(targets), tuple(starts))


def not_free_text(arena, p) -> str:
    """Why a point is not a place to plan from or to: outside the arena's bounds, or inside them
    but not in free space (on a map, with the map cell and its state)."""
    p = np.asarray(p, float)
    if isinstance(arena, MapArena):  # the arena is the map's image, its blocked border included
        col, row = arena.pixel_of(p)
        state = arena.grid.state(row, col)
        if state == "off the map":
            h, w = arena.grid.shape
            (x0, y0), res = arena.origin, arena.resolution
            return (f"{p.tolist()} is outside the arena: off the {w} x {h} map (x {x0:g} to {x0 + w * res:g}, "
                    f"y {y0:g} to {y0 + h * res:g})")
        return f"{p.tolist()} is not in free space (map row {row}, column {col}: {state})"
    x0, y0, x1, y1 = arena.bounds
    if not (x0 <= p[0] <= x1 and y0 <= p[1] <= y1):
        return f"{p.tolist()} is outside the arena (x {x0:g} to {x1:g}, y {y0:g} to {y1:g})"
    return f"{p.tolist()} is not in free space"


def count_cells(environments: list[Environment], wheres: list[str], params: ModelParameters, overrides: dict,
                source: str) -> tuple[ModelParameters, list[tuple[str, MapDensity]]]:
    """The shared cell count, and how it was chosen: a map's density rule (the largest count over
    the environments on maps) or cells.cell_count; with each map environment's density."""
    given = "cell_count" in overrides.get("cells", {})
    if given and params.cells.per_map_cell > 0 and any(isinstance(e.arena, MapArena) for e in environments):
        raise ScenarioError(source, "cells.per_map_cell", "give cells.cell_count or cells.per_map_cell, not both")
    densities = []
    for e, where in zip(environments, wheres):
        if not isinstance(e.arena, MapArena):
            continue
        density = map_density(e.arena, params.cells.per_map_cell, params.cells.cell_count, given)
        if not 2 <= density.cell_count <= CELL_LIMIT:
            raise ScenarioError(source, at(where, "arena.map"),
                                f"{density.note()}; at most {CELL_LIMIT} place cells fit the budget: use a coarser "
                                "map or set cells.per_map_cell lower")
        densities.append((e.name, density))
    if not densities:
        return params, []
    return params.replace(cells={"cell_count": max(d.cell_count for _, d in densities)}), densities


def cell_notes(densities: list[tuple[str, MapDensity]], environments: list[Environment],
               params: ModelParameters) -> str:
    """How the place cells of the maps were counted (empty without a map), with the count the
    run places: one map's grid points in free space, or exactly the shared count in each of
    several environments."""
    if len(environments) == 1:
        return densities[0][1].note(placed_count([environments[0].arena], params.cells)) if densities else ""
    return "; ".join(f"{name}: {d.note()}" for name, d in densities)


def parse_arena(table: dict, source: str, base: Path | None = None, given: MapArena | None = None,
                where: str = ""):
    """The arena of an [arena] table: polygons, or a map file (or `given`, the map it names)."""
    key = at(where, "arena")
    for cost_key in ("cost", "cost_max"):
        if cost_key in table and where:
            raise ScenarioError(source, f"{key}.{cost_key}", ONE_ENVIRONMENT_COSTS)
    if "map" in table:
        return parse_map(table, source, base or Path("."), given, key)
    check_keys(table, ("free", "obstacles"), key, source)
    free = require_list(table, "free", key, source)
    obstacles = require_list(table, "obstacles", key, source, optional=True)
    raw = [p for p in free + obstacles if isinstance(p, list)]
    check_vertex_total(raw, source, closing=len(raw), key=key)  # before any work on a huge list
    free = [polygon(p, f"{key}.free[{i}]", source) for i, p in enumerate(free)]
    obstacles = [polygon(p, f"{key}.obstacles[{i}]", source) for i, p in enumerate(obstacles)]
    check_vertex_total(free + obstacles, source, key=key)
    return Arena.from_lists(free, obstacles)


def parse_map(table: dict, source: str, base: Path, given: MapArena | None, key: str = "arena") -> MapArena:
    check_keys(table, ("map", "resolution") + (("cost", "cost_max") if key == "arena" else ()), key, source)
    name = require(table, "map", str, source, key)
    resolution = None
    if "resolution" in table:
        resolution = finite_number(table["resolution"], f"{key}.resolution", source, limit=1e6)
        if resolution <= 0:
            raise ScenarioError(source, f"{key}.resolution", "must be positive (world units per map cell)")
    if given is not None:
        return given
    if not name.strip():
        raise ScenarioError(source, f"{key}.map", "must name a map file")
    path = Path(name) if Path(name).is_absolute() else base / name
    if not path.is_file():
        raise ScenarioError(source, f"{key}.map", f"no such map file: {path}")
    return MapArena(read_map(path, resolution), name)


def parse_target(t, i: int, source: str, where: str = "", arena=None) -> Target:
    key = at(where, f"targets[{i}]")
    if not isinstance(t, dict):
        raise ScenarioError(source, key, "must be a table with a position")
    check_keys(t, ("position", "pixel", "reward"), key, source)
    pos = parse_place(t, key, arena, source)
    reward = t.get("reward")
    if reward is not None:
        reward = finite_number(reward, f"{key}.reward", source, limit=1e6)
        if reward < 0:
            raise ScenarioError(source, f"{key}.reward", "must not be negative")
    return Target(pos, reward)


def parse_start(s, i: int, source: str, where: str = "", arena=None) -> np.ndarray:
    key = at(where, f"starts[{i}]")
    if not isinstance(s, dict):
        raise ScenarioError(source, key, "must be a table with a position")
    check_keys(s, ("position", "pixel"), key, source)
    return parse_place(s, key, arena, source)


def parse_place(table: dict, key: str, arena, source: str) -> np.ndarray:
    """The world position of a target or start: `position = [x, y]`, or on a map `pixel =
    [column, row]` (row 0 at the top of the image, as image viewers count), the centre of that
    pixel. A pixel must lie in the image and be free; the message names the pixel, its world
    position and its map cell."""
    if "pixel" in table and "position" in table:
        raise ScenarioError(source, key, "give position or pixel, not both")
    if "pixel" not in table:
        if "position" not in table:
            raise ScenarioError(source, f"{key}.position", "missing (or, on a map, pixel = [column, row])")
        return point(table["position"], f"{key}.position", source)
    if not isinstance(arena, MapArena):
        raise ScenarioError(source, f"{key}.pixel", "a pixel needs an [arena] map; give position = [x, y]")
    v = table["pixel"]
    if not isinstance(v, list) or len(v) != 2 or not all(isinstance(c, int) and not isinstance(c, bool) for c in v):
        raise ScenarioError(source, f"{key}.pixel", "must be [column, row], two whole numbers of pixels")
    col, row = v
    h, w = arena.grid.shape
    if not (abs(col) <= 1 << 30 and abs(row) <= 1 << 30):
        raise ScenarioError(source, f"{key}.pixel", f"{v} is outside the {w} x {h} image")
    pos = arena.pixel_position(col, row)
    state = arena.grid.state(row, col)
    if state != "free":
        where = f"outside the {w} x {h} image" if state == "off the map" else "not in free space"
        raise ScenarioError(source, f"{key}.pixel", f"{v} is {where} (world {arena.world_text(pos)}, "
                                                    f"map row {row}, column {col}: {state})")
    return pos


def parse_cost_map(data: dict, arena, source: str, base: Path, cost_image) -> CostMap:
    """The costly regions of a one-environment scenario: [[costs]] and a map's cost image. Costs
    shape one environment's explored weights, so a scenario of several environments has none."""
    if "environments" in data:
        if "costs" in data:
            raise ScenarioError(source, "costs", ONE_ENVIRONMENT_COSTS)
        return CostMap()
    image, image_name = None, ""
    if isinstance(arena, MapArena) and "cost" in data["arena"]:
        image, image_name = (cost_image, str(data["arena"]["cost"])) if cost_image is not None else \
            parse_cost_image(data["arena"], arena, source, base)
    return CostMap(parse_costs(require_list(data, "costs", "", source, optional=True, limit=COST_LIMIT), source),
                   image, image_name)


def parse_costs(entries: list, source: str) -> tuple[CostRegion, ...]:
    """[[costs]] tables: a polygon (validated as the arena's are) and its cost factor."""
    raw = [e.get("polygon") for e in entries if isinstance(e, dict) and isinstance(e.get("polygon"), list)]
    check_vertex_total(raw, source, closing=len(raw))
    accepted = ranges_of(CostParameters)["factor"]
    out = []
    for i, e in enumerate(entries):
        key = f"costs[{i}]"
        if not isinstance(e, dict):
            raise ScenarioError(source, key, "must be a table with a polygon and a factor")
        check_keys(e, ("polygon", "factor"), key, source)
        poly = polygon(require(e, "polygon", list, source, key), f"{key}.polygon", source)
        if "factor" not in e:
            raise ScenarioError(source, f"{key}.factor", "missing")
        factor = finite_number(e["factor"], f"{key}.factor", source)
        problem = accepted.problem(factor)
        if problem:
            raise ScenarioError(source, f"{key}.factor", problem)
        out.append(CostRegion(poly, factor))
    return tuple(out)
