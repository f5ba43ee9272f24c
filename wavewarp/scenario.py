"""Scenarios are data: a TOML file with the arena, targets, starts and parameter overrides.

Every problem becomes one `ScenarioError` whose text names the file, the key and the problem,
so the CLI can print it on one line and exit with status 2. This module is the loader: it walks
the TOML (keys, tables, types) and applies the rules of `wavewarp.validation` (numbers, polygons,
the arena, parameter ranges, run budgets, connected regions). No other exception leaves
`parse_scenario` or `load_scenario`, whatever the input bytes.

Keys (see README for a full example):
  name, description, seed
  [arena] free = [polygon, ...], obstacles = [polygon, ...]   (polygon = [[x, y], ...])
     or   map = "FILE" (a .map or ROS .yaml, relative to the scenario file), resolution = R,
          cost = "IMAGE" (optional grey cost per map cell, wavewarp/cost_image.py), cost_max = F
  [[targets]] position = [x, y], reward = R (optional)
  [[starts]]  position = [x, y]
  [[costs]]   polygon = [[x, y], ...], factor = C   (cost per unit length there; wavewarp/cost.py)
  [neuron] [synapse] [stdp] [inhibition] [oscillation] [cells] [explore] [wave] [navigate]:
      overrides of the fields of the same-named groups in wavewarp.params

What an accepted scenario guarantees is listed in `wavewarp.validation`. Starts whose connected
region of free space holds no target are not an error: `Scenario.warnings()` names them, and the
run reports them as unreachable.
"""

from __future__ import annotations

import dataclasses
import difflib
import tomllib
import typing
from dataclasses import dataclass
from functools import cached_property
from importlib import resources
from pathlib import Path

import numpy as np

from .arena import Arena
from .cells import map_density
from .cost import CostMap, CostRegion
from .cost_image import parse_cost_image
from .map_arena import MapArena
from .maps import read_map
from .params import GROUPS, CostParameters, ModelParameters
from .ranges import ranges_of
from .recorder import RecordOptions
from .validation import (CHOICES, RANGES, ScenarioError, check_budget, check_cells_fit, check_consistency,
                         check_vertex_total, finite_number, point, polygon, type_name)

__all__ = ["Scenario", "ScenarioError", "Target", "builtin_names", "builtin_text", "load_scenario", "parse_scenario",
           "scenario_from_data"]

TOP_KEYS = ("name", "description", "seed", "arena", "targets", "starts", "costs", *GROUPS, "record")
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
        scenario.regions  # computed now, so that warnings() cannot fail later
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
    arena = parse_arena(require(data, "arena", dict, source), source, base, arena)
    if arena.area <= 0 and isinstance(arena, MapArena):
        raise ScenarioError(source, "arena.map", "the map has no free cell")
    if arena.area <= 0:
        raise ScenarioError(source, "arena", "free space is empty (obstacles cover every free polygon, "
                                             "or it is too thin to resolve)")
    targets = [parse_target(t, i, source) for i, t in enumerate(require_list(data, "targets", "", source, limit=TARGET_LIMIT))]
    starts = [parse_start(s, i, source) for i, s in enumerate(require_list(data, "starts", "", source, limit=START_LIMIT))]
    image, image_name = None, ""
    if isinstance(arena, MapArena) and "cost" in data["arena"]:
        image, image_name = (cost_image, str(data["arena"]["cost"])) if cost_image is not None else \
            parse_cost_image(data["arena"], arena, source, base)
    costs = CostMap(parse_costs(require_list(data, "costs", "", source, optional=True, limit=COST_LIMIT), source),
                    image, image_name)
    for label, pts in (("targets", [t.position for t in targets]), ("starts", starts)):
        inside = arena.contains(np.array(pts))
        for i, ok in enumerate(inside):
            if not ok:
                where = ""
                if isinstance(arena, MapArena):
                    row, col = (int(v[0]) for v in arena.cell_of(pts[i]))
                    where = f" (map row {row}, column {col}: {'blocked' if arena.on_map(row, col) else 'off the map'})"
                raise ScenarioError(source, f"{label}[{i}].position", f"{pts[i].tolist()} is not in free space{where}")

    params = ModelParameters()
    overrides = {}
    for group in GROUPS:
        if group in data:
            overrides[group] = group_overrides(data[group], group, getattr(params, group), source)
    params = params.replace(**overrides)
    check_consistency(params, source)
    cell_note = ""
    if isinstance(arena, MapArena):
        density = map_density(arena, params.cells.per_map_cell, params.cells.cell_count,
                              "cell_count" in overrides.get("cells", {}))
        if "cell_count" in overrides.get("cells", {}) and params.cells.per_map_cell > 0:
            raise ScenarioError(source, "cells.per_map_cell", "give cells.cell_count or cells.per_map_cell, not both")
        if not 2 <= density.cell_count <= CELL_LIMIT:
            raise ScenarioError(source, "arena.map", f"{density.note}; at most {CELL_LIMIT} place cells fit the "
                                "budget: use a coarser map or set cells.per_map_cell lower")
        params = params.replace(cells={"cell_count": density.cell_count})
        cell_note = density.note
    check_cells_fit(arena, params.cells.cell_count, source)
    record = RecordOptions()
    if "record" in data:
        record = dataclasses.replace(record, **group_overrides(data["record"], "record", record, source))
    scenario = Scenario(name, description, seed, arena, tuple(targets), tuple(starts), params, source, record, text,
                        cell_note, costs)
    try:
        check_budget(params, arena, len(starts), bool(np.ptp(scenario.rewards) > 0), source)
    except ScenarioError as e:
        if not cell_note or e.key != "cells.cell_count":
            raise
        raise ScenarioError(source, "arena.map", f"{cell_note}; {e.problem}") from None
    return scenario


def parse_arena(table: dict, source: str, base: Path | None = None, given: MapArena | None = None):
    """The arena of an [arena] table: polygons, or a map file (or `given`, the map it names)."""
    if "map" in table:
        return parse_map(table, source, base or Path("."), given)
    check_keys(table, ("free", "obstacles"), "arena", source)
    free = require_list(table, "free", "arena", source)
    obstacles = require_list(table, "obstacles", "arena", source, optional=True)
    raw = [p for p in free + obstacles if isinstance(p, list)]
    check_vertex_total(raw, source, closing=len(raw))  # before any work on a huge list
    free = [polygon(p, f"arena.free[{i}]", source) for i, p in enumerate(free)]
    obstacles = [polygon(p, f"arena.obstacles[{i}]", source) for i, p in enumerate(obstacles)]
    check_vertex_total(free + obstacles, source)
    return Arena.from_lists(free, obstacles)


def parse_map(table: dict, source: str, base: Path, given: MapArena | None) -> MapArena:
    check_keys(table, ("map", "resolution", "cost", "cost_max"), "arena", source)
    name = require(table, "map", str, source, "arena")
    resolution = None
    if "resolution" in table:
        resolution = finite_number(table["resolution"], "arena.resolution", source, limit=1e6)
        if resolution <= 0:
            raise ScenarioError(source, "arena.resolution", "must be positive (world units per map cell)")
    if given is not None:
        return given
    if not name.strip():
        raise ScenarioError(source, "arena.map", "must name a map file")
    path = Path(name) if Path(name).is_absolute() else base / name
    if not path.is_file():
        raise ScenarioError(source, "arena.map", f"no such map file: {path}")
    return MapArena(read_map(path, resolution), name)


def parse_target(t, i: int, source: str) -> Target:
    key = f"targets[{i}]"
    if not isinstance(t, dict):
        raise ScenarioError(source, key, "must be a table with a position")
    check_keys(t, ("position", "reward"), key, source)
    pos = point(require(t, "position", list, source, key), f"{key}.position", source)
    reward = t.get("reward")
    if reward is not None:
        reward = finite_number(reward, f"{key}.reward", source, limit=1e6)
        if reward < 0:
            raise ScenarioError(source, f"{key}.reward", "must not be negative")
    return Target(pos, reward)


def parse_start(s, i: int, source: str) -> np.ndarray:
    key = f"starts[{i}]"
    if not isinstance(s, dict):
        raise ScenarioError(source, key, "must be a table with a position")
    check_keys(s, ("position",), key, source)
    return point(require(s, "position", list, source, key), f"{key}.position", source)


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


# ---- helpers -----------------------------------------------------------------------------------
def check_keys(table: dict, allowed, where: str, source: str) -> None:
    for key in table:
        if key not in allowed:
            near = difflib.get_close_matches(str(key)[:100], list(allowed), n=1)
            hint = f"; did you mean '{near[0]}'?" if near else ""
            raise ScenarioError(source, f"{where}.{key}" if where else str(key), "unknown key" + hint)


def require(table: dict, key: str, kind: type, source: str, where: str = ""):
    full = f"{where}.{key}" if where else key
    if key not in table:
        raise ScenarioError(source, full, "missing")
    v = table[key]
    if kind is int and (isinstance(v, bool) or not isinstance(v, int)):
        raise ScenarioError(source, full, f"must be an integer, not {type_name(v)}")
    if kind is not int and not isinstance(v, kind):
        raise ScenarioError(source, full, f"must be {type_name(kind())}, not {type_name(v)}")
    return v


def require_list(table: dict, key: str, where: str, source: str, optional: bool = False,
                 limit: int | None = None) -> list:
    full = f"{where}.{key}" if where else key
    if key not in table:
        if optional:
            return []
        raise ScenarioError(source, full, "missing")
    v = table[key]
    if not isinstance(v, list):
        raise ScenarioError(source, full, f"must be a list, not {type_name(v)}")
    if not v and not optional:
        raise ScenarioError(source, full, "must not be empty")
    if limit is not None and len(v) > limit:
        raise ScenarioError(source, full, f"has {len(v)} entries; at most {limit} are allowed")
    return v


def group_overrides(table, group: str, defaults, source: str) -> dict:
    if not isinstance(table, dict):
        raise ScenarioError(source, group, f"must be a table of parameters, not {type_name(table)}")
    fields = {f.name: f for f in dataclasses.fields(defaults)}
    check_keys(table, tuple(fields), group, source)
    hints = typing.get_type_hints(type(defaults))
    out = {}
    for key, value in table.items():
        full = f"{group}.{key}"
        kind = hints[key]
        if kind is bool:
            if not isinstance(value, bool):
                raise ScenarioError(source, full, f"must be true or false, not {type_name(value)}")
        elif kind is int:
            if isinstance(value, bool) or not isinstance(value, int):
                raise ScenarioError(source, full, f"must be an integer, not {type_name(value)}")
        elif kind is float:
            value = finite_number(value, full, source)
        elif kind is str:
            if not isinstance(value, str):
                raise ScenarioError(source, full, f"must be a string, not {type_name(value)}")
            allowed = CHOICES.get((group, key))
            if allowed and value not in allowed:
                raise ScenarioError(source, full, f"must be one of {', '.join(allowed)}, not '{value}'")
        accepted = RANGES.get((group, key))
        if accepted is not None:
            problem = accepted.problem(value)
            if problem:
                raise ScenarioError(source, full, problem)
        out[key] = value
    return out
