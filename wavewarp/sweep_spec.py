"""A sweep's spec (TOML) and its points: the product of every axis and the seeds, each point a
fully validated scenario, checked before any task starts.

    scenario = "t-maze"             # a built-in name, or a path relative to the spec
    device = "cpu"                  # optional
    seeds = [1, 2]
    metrics = ["wave.fired_fraction", "trials.path_length:mean", "trials.reached:fraction"]
    [axes]                          # any field of params.py, as "group.field"
    "navigate.drive" = [20.0, 24.0, 28.0]                            # a grid of values
    "stdp.amplitude_causal" = { low = 0.5, high = 0.8, samples = 4 } # random samples in a range

Nothing here imports Warp, so a finished sweep can be checked without starting it.
"""

from __future__ import annotations

import dataclasses
import difflib
import hashlib
import json
import tomllib
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .model.params import EXPLORATION_GROUPS, GROUPS, ModelParameters
from .world.scenario import Scenario, ScenarioError, base_of, builtin_names, builtin_text, scenario_from_data

SPEC_KEYS = ("scenario", "device", "seeds", "metrics", "axes")
AGGREGATES = ("mean", "min", "max", "fraction")
SWEEP_POINT_LIMIT = 100_000


class SweepError(ValueError):
    """A bad sweep spec; its message is one line that names the file and the key."""


@dataclass(frozen=True)
class Point:
    values: tuple[tuple[str, object], ...]
    """(axis, value) in the spec's axis order."""
    seed: int

    @property
    def key(self) -> str:
        """A stable identity of the point, for resuming."""
        return json.dumps([[a, v] for a, v in self.values] + [["seed", self.seed]])

    @property
    def label(self) -> str:
        """The point as a reader names it in a message: `navigate.drive = 20.0, seed 7`."""
        return ", ".join([f"{a} = {json.dumps(v)}" for a, v in self.values] + [f"seed {self.seed}"])


@dataclass(frozen=True)
class SweepSpec:
    source: str
    scenario_text: str
    scenario_source: str
    device: str
    seeds: tuple[int, ...]
    metrics: tuple[str, ...]
    axes: tuple[tuple[str, tuple], ...]

    @property
    def axis_names(self) -> list[str]:
        return [a for a, _ in self.axes]

    def points(self) -> list[Point]:
        grids = [values for _, values in self.axes]
        combos = np.array(np.meshgrid(*[np.arange(len(g)) for g in grids], indexing="ij")).reshape(len(grids), -1).T \
            if grids else np.zeros((1, 0), int)
        out = []
        for combo in combos:
            values = tuple((name, grids[k][i]) for k, (name, i) in enumerate(zip(self.axis_names, combo)))
            out.extend(Point(values, s) for s in self.seeds)
        return out

    def scenario(self, point: Point) -> Scenario:
        """The point's scenario, validated as any scenario file (ScenarioError on a bad value)."""
        data = tomllib.loads(self.scenario_text)
        for axis, value in point.values:
            group, field = axis.split(".", 1)
            data.setdefault(group, {})[field] = value
        data["seed"] = point.seed
        return scenario_from_data(data, f"{self.source}: point ({point.label})", self.scenario_text,
                                  base=base_of(self.scenario_source))

    def exploration_key(self, scenario: Scenario) -> str:
        """What an explored network depends on: arena, seed, and the exploration's parameters."""
        p = scenario.params
        parts = [self.scenario_text, scenario.seed, *(repr(getattr(p, g)) for g in EXPLORATION_GROUPS),
                 p.synapse.inputs_per_cell, p.synapse.weight, scenario.target_positions.tolist()]
        grid = getattr(scenario.arena, "grid", None)
        if grid is not None:  # a map file is not in the scenario's text: key its cells too
            placing = repr((grid.shape, grid.resolution, tuple(grid.origin))).encode()
            parts.append(hashlib.sha256(np.packbits(grid.free).tobytes() + placing).hexdigest())
        return hashlib.sha256(repr(parts).encode()).hexdigest()[:16]


def _fail(source: str, key: str, problem: str):
    raise SweepError(f"{source}: {key + ': ' if key else ''}{problem}")


def _axis_values(source: str, name: str, value) -> tuple:
    key = f"axes.{name}"
    if isinstance(value, list):
        if not value:
            _fail(source, key, "is empty: give at least one value")
        return tuple(value)
    if isinstance(value, dict):
        extra = set(value) - {"low", "high", "samples"}
        if extra or not {"low", "high", "samples"} <= set(value):
            _fail(source, key, "a range needs exactly low, high and samples")
        low, high, n = value["low"], value["high"], value["samples"]
        if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in (low, high)) or not low < high:
            _fail(source, key, "low and high must be numbers with low < high")
        if not isinstance(n, int) or isinstance(n, bool) or not 1 <= n <= 10_000:
            _fail(source, key, "samples must be an integer from 1 to 10000")
        rng = np.random.default_rng(zlib.crc32(name.encode()))  # the same samples on every rerun
        return tuple(float(v) for v in rng.uniform(low, high, n))
    _fail(source, key, "must be a list of values or a table {low, high, samples}")


def _metric(source: str, m) -> str:
    if not isinstance(m, str) or not m or len(m) > 200:
        _fail(source, "metrics", f"{m!r} is not a metric path")
    path, _, agg = m.partition(":")
    parts = path.split(".")
    if not all(parts):
        _fail(source, "metrics", f"'{m}' is not a path into summary.json")
    if parts[0] == "trials":
        if len(parts) != 2 or agg not in AGGREGATES:
            _fail(source, "metrics", f"'{m}': a field of every trial takes one of :{', :'.join(AGGREGATES)}")
    elif agg:
        _fail(source, "metrics", f"'{m}': only trials.* metrics take an aggregate")
    return m


def load_spec(path: str | Path) -> SweepSpec:
    """The spec in `path`, and every point of it validated; SweepError (one line) otherwise."""
    path = Path(path)
    source = str(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as e:
        _fail(source, "", f"cannot read: {e.strerror or e}")
    except (tomllib.TOMLDecodeError, UnicodeDecodeError, ValueError) as e:
        _fail(source, "", f"invalid TOML: {e}")
    for key in data:
        if key not in SPEC_KEYS:
            _fail(source, key, f"unknown key; expected one of {', '.join(SPEC_KEYS)}")
    name = data.get("scenario")
    if not isinstance(name, str) or not name:
        _fail(source, "scenario", "missing: a built-in name or a path relative to the spec")
    if name in builtin_names():
        text, scenario_source = builtin_text(name), f"<built-in {name}>"
    else:
        file = (path.parent / name)
        try:
            text, scenario_source = file.read_text(encoding="utf-8"), str(file)
        except (OSError, UnicodeDecodeError):
            _fail(source, "scenario", f"'{name}' is neither a built-in scenario nor a readable file beside the spec")
    device = data.get("device", "cpu")
    if device not in ("cpu", "cuda") and not (isinstance(device, str) and device.startswith("cuda:")):
        _fail(source, "device", "must be cpu, cuda or cuda:N")
    seeds = data.get("seeds")
    if not isinstance(seeds, list) or not seeds or not all(
            isinstance(s, int) and not isinstance(s, bool) and 0 <= s < 2**63 for s in seeds):
        _fail(source, "seeds", "must be a non-empty list of non-negative integers")
    metrics = data.get("metrics")
    if not isinstance(metrics, list) or not metrics:
        _fail(source, "metrics", "must be a non-empty list of paths into summary.json")
    axes_table = data.get("axes", {})
    if not isinstance(axes_table, dict):
        _fail(source, "axes", "must be a table of \"group.field\" = values")
    axes = []
    for axis, value in axes_table.items():
        group, dot, field = axis.partition(".")
        if not dot or group not in GROUPS or not field:
            _fail(source, f"axes.{axis}", f"must name a parameter as group.field, with group one of {', '.join(GROUPS)}")
        fields = [f.name for f in dataclasses.fields(getattr(ModelParameters(), group))]
        if field not in fields:
            near = difflib.get_close_matches(field[:100], fields, n=1)
            hint = f"; did you mean '{group}.{near[0]}'?" if near else f"; [{group}] has {', '.join(fields)}"
            _fail(source, f"axes.{axis}", f"no parameter '{field}' in [{group}]{hint}")
        axes.append((axis, _axis_values(source, axis, value)))
    spec = SweepSpec(source, text, scenario_source, device, tuple(dict.fromkeys(seeds)),
                     tuple(_metric(source, m) for m in metrics), tuple(axes))
    points = spec.points()
    if len(points) > SWEEP_POINT_LIMIT:
        _fail(source, "axes", f"{len(points)} points; at most {SWEEP_POINT_LIMIT}")
    for p in points:  # every point is a valid scenario before any task starts
        try:
            spec.scenario(p)
        except ScenarioError as e:
            raise SweepError(str(e)) from None
    return spec


def metric_value(summary: dict, metric: str):
    """A metric's value in a run's summary.json."""
    path, _, agg = metric.partition(":")
    parts = path.split(".")
    if parts[0] == "trials":
        field = parts[1]
        if field == "reached":
            values = [t["outcome"] == "reached" for t in summary["trials"]]
        else:
            values = [t.get(field) for t in summary["trials"]]
        values = [v for v in values if v is not None]
        if not values:
            return None
        arr = np.asarray(values, dtype=float)
        return float({"mean": np.mean, "min": np.min, "max": np.max, "fraction": np.mean}[agg](arr))
    value = summary
    for part in parts:
        if not isinstance(value, dict) or part not in value:
            raise KeyError(f"metric '{metric}': summary.json has no '{part}'")
        value = value[part]
    return value
