"""Scenarios are data: a TOML file with the arena, targets, starts and parameter overrides.

Every problem becomes one `ScenarioError` whose text names the file, the key and the problem,
so the CLI can print it on one line and exit with status 2. Validation lives here and only here.

Keys (see README for a full example):
  name, description, seed
  [arena] free = [polygon, ...], obstacles = [polygon, ...]   (polygon = [[x, y], ...])
  [[targets]] position = [x, y], reward = R (optional)
  [[starts]]  position = [x, y]
  [neuron] [synapse] [stdp] [inhibition] [oscillation] [cells] [explore] [wave] [navigate]:
      overrides of the fields of the same-named groups in wavewarp.params
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import tomllib
import typing
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from .arena import Arena
from .params import GROUPS, ModelParameters

TOP_KEYS = ("name", "description", "seed", "arena", "targets", "starts", *GROUPS)
CHOICES = {
    ("synapse", "summation"): ("supralinear", "linear"),
    ("explore", "connectivity"): ("spiking", "knn"),
}
POSITIVE = {
    ("neuron", "dt"), ("neuron", "capacitance"), ("neuron", "resistance"), ("neuron", "tau_ca"),
    ("synapse", "tau_syn"), ("synapse", "inputs_per_cell"), ("stdp", "tau"), ("inhibition", "tau"),
    ("cells", "cell_count"), ("cells", "field_sigma"), ("explore", "speed"), ("explore", "persistence"),
    ("explore", "coverage"), ("explore", "max_coverage"), ("explore", "pair_tau"), ("explore", "pair_window"), ("wave", "exciter_radius"),
    ("wave", "exciter_duration"), ("wave", "max_duration"), ("wave", "quiet_after"), ("wave", "reward_cost"),
    ("navigate", "drive_sigma"), ("navigate", "goal_radius"), ("navigate", "time_limit"),
    ("navigate", "sample_every"), ("oscillation", "frequency"),
}
NON_NEGATIVE = {
    ("neuron", "refractory"), ("neuron", "ca_increment"), ("neuron", "noise_std"), ("synapse", "weight"),
    ("synapse", "a_syn"), ("synapse", "b_syn"), ("stdp", "amplitude_causal"), ("stdp", "amplitude_anticausal"),
    ("stdp", "w_min"), ("inhibition", "increment"), ("inhibition", "threshold"), ("inhibition", "gain"),
    ("cells", "jitter"), ("explore", "drive"), ("explore", "min_spikes"), ("wave", "exciter_current"), ("navigate", "drive"),
    ("navigate", "synaptic_gain"), ("navigate", "adaptation_scale"), ("navigate", "force_gain"),
    ("navigate", "damping"), ("oscillation", "amplitude"),
}
LIMITS = {("cells", "cell_count"): (2, 2_000_000), ("synapse", "inputs_per_cell"): (1, 256)}


class ScenarioError(ValueError):
    """A problem with a scenario file, already phrased for the user."""

    def __init__(self, source: str, key: str, problem: str):
        self.source, self.key, self.problem = source, key, problem
        super().__init__(f"{source}: {key}: {problem}" if key else f"{source}: {problem}")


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

    @property
    def target_positions(self) -> np.ndarray:
        return np.array([t.position for t in self.targets])

    @property
    def rewards(self) -> np.ndarray:
        """Rewards with unspecified ones equal to the largest given (all equal by default)."""
        given = [t.reward for t in self.targets if t.reward is not None]
        default = max(given) if given else 1.0
        return np.array([default if t.reward is None else t.reward for t in self.targets], dtype=float)


def builtin_names() -> list[str]:
    root = resources.files("wavewarp.scenarios")
    return sorted(p.name[: -len(".toml")] for p in root.iterdir() if p.name.endswith(".toml"))


def builtin_text(name: str) -> str:
    return resources.files("wavewarp.scenarios").joinpath(f"{name}.toml").read_text(encoding="utf-8")


def load_scenario(spec: str | Path | None = None) -> Scenario:
    """A scenario from a path, or a built-in one by name (default: the T-maze)."""
    spec = "t-maze" if spec is None else str(spec)
    path = Path(spec)
    if path.suffix == ".toml" or path.exists():
        if not path.is_file():
            raise ScenarioError(spec, "", "no such scenario file")
        try:
            raw = path.read_bytes()
        except OSError as e:
            raise ScenarioError(spec, "", f"cannot read: {e.strerror}") from None
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as e:
            raise ScenarioError(spec, "", f"not UTF-8 text (byte {e.start})") from None
        return parse_scenario(text, spec)
    if spec in builtin_names():
        return parse_scenario(builtin_text(spec), f"<built-in {spec}>")
    near = difflib.get_close_matches(spec, builtin_names(), n=1)
    hint = f"; did you mean '{near[0]}'?" if near else f"; built-in scenarios: {', '.join(builtin_names())}"
    raise ScenarioError(spec, "", "no such file or built-in scenario" + hint)


def parse_scenario(text: str, source: str = "<string>") -> Scenario:
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ScenarioError(source, "", f"invalid TOML: {e}") from None
    check_keys(data, TOP_KEYS, "", source)
    name = require(data, "name", str, source)
    if not name.strip():
        raise ScenarioError(source, "name", "must not be empty")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise ScenarioError(source, "description", f"must be a string, not {type_name(description)}")
    seed = require(data, "seed", int, source)
    if not 0 <= seed < 2**63:
        raise ScenarioError(source, "seed", "must be a non-negative integer below 2^63")

    arena_tab = require(data, "arena", dict, source)
    check_keys(arena_tab, ("free", "obstacles"), "arena", source)
    free = [polygon(p, f"arena.free[{i}]", source) for i, p in enumerate(require_list(arena_tab, "free", "arena", source))]
    obstacles = [
        polygon(p, f"arena.obstacles[{i}]", source)
        for i, p in enumerate(require_list(arena_tab, "obstacles", "arena", source, optional=True))
    ]
    arena = Arena.from_lists(free, obstacles)
    if arena.area <= 0:
        raise ScenarioError(source, "arena", "free space is empty (obstacles cover every free polygon)")

    targets = []
    for i, t in enumerate(require_list(data, "targets", "", source)):
        key = f"targets[{i}]"
        if not isinstance(t, dict):
            raise ScenarioError(source, key, "must be a table with a position")
        check_keys(t, ("position", "reward"), key, source)
        pos = point(require(t, "position", list, source, key), f"{key}.position", source)
        reward = t.get("reward")
        if reward is not None:
            reward = finite_number(reward, f"{key}.reward", source)
            if reward < 0:
                raise ScenarioError(source, f"{key}.reward", "must not be negative")
        targets.append(Target(pos, reward))
    starts = []
    for i, s in enumerate(require_list(data, "starts", "", source)):
        key = f"starts[{i}]"
        if not isinstance(s, dict):
            raise ScenarioError(source, key, "must be a table with a position")
        check_keys(s, ("position",), key, source)
        starts.append(point(require(s, "position", list, source, key), f"{key}.position", source))
    for label, pts in (("targets", [t.position for t in targets]), ("starts", starts)):
        inside = arena.contains(np.array(pts))
        for i, ok in enumerate(inside):
            if not ok:
                raise ScenarioError(source, f"{label}[{i}].position", f"{pts[i].tolist()} is not in free space")

    params = ModelParameters()
    overrides = {}
    for group in GROUPS:
        if group in data:
            overrides[group] = group_overrides(data[group], group, getattr(params, group), source)
    params = params.replace(**overrides)
    check_consistency(params, source)
    return Scenario(name, description, seed, arena, tuple(targets), tuple(starts), params, source)


# ---- helpers -----------------------------------------------------------------------------------
def type_name(v) -> str:
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string", list: "a list",
            dict: "a table"}.get(type(v), type(v).__name__)


def check_keys(table: dict, allowed, where: str, source: str) -> None:
    for key in table:
        if key not in allowed:
            near = difflib.get_close_matches(str(key), list(allowed), n=1)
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


def require_list(table: dict, key: str, where: str, source: str, optional: bool = False) -> list:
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
    return v


def finite_number(v, key: str, source: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ScenarioError(source, key, f"must be a number, not {type_name(v)}")
    v = float(v)
    if not math.isfinite(v) or abs(v) > 1e12:
        raise ScenarioError(source, key, "must be a finite number of sensible size")
    return v


def point(v, key: str, source: str) -> np.ndarray:
    if not isinstance(v, list) or len(v) != 2:
        raise ScenarioError(source, key, "must be a pair [x, y]")
    return np.array([finite_number(c, f"{key}[{i}]", source) for i, c in enumerate(v)])


def polygon(v, key: str, source: str) -> np.ndarray:
    if not isinstance(v, list):
        raise ScenarioError(source, key, f"must be a list of [x, y] vertices, not {type_name(v)}")
    pts = np.array([point(p, f"{key}[{i}]", source) for i, p in enumerate(v)]).reshape(-1, 2)
    if len(pts) > 3 and np.allclose(pts[0], pts[-1]):
        pts = pts[:-1]
    if len(pts) < 3:
        raise ScenarioError(source, key, "needs at least 3 distinct vertices")
    if np.any(np.all(np.isclose(pts, np.roll(pts, -1, axis=0)), axis=1)):
        raise ScenarioError(source, key, "has repeated consecutive vertices")
    crossing = self_intersection(pts)
    if crossing is not None:
        raise ScenarioError(source, key, f"intersects itself (edges {crossing[0]} and {crossing[1]})")
    x, y = pts[:, 0], pts[:, 1]
    area = 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
    extent = np.ptp(pts, axis=0).max()
    if area <= 1e-9 * max(extent, 1e-300) ** 2:
        raise ScenarioError(source, key, "is degenerate (zero area)")
    return pts


def self_intersection(pts: np.ndarray) -> tuple[int, int] | None:
    """First pair of non-adjacent edges that cross, or None."""
    n = len(pts)
    a = pts
    b = np.roll(pts, -1, axis=0)

    def orient(p, q, r):
        return np.sign((q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1]) - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0]))

    for i in range(n):
        j = np.arange(i + 1, n)
        j = j[(j != i + 1) & ~((i == 0) & (j == n - 1))]
        if len(j) == 0:
            continue
        o1 = orient(a[i], b[i], a[j])
        o2 = orient(a[i], b[i], b[j])
        o3 = orient(a[j], b[j], a[i][None])
        o4 = orient(a[j], b[j], b[i][None])
        hit = (o1 * o2 < 0) & (o3 * o4 < 0)
        if hit.any():
            return i, int(j[np.argmax(hit)])
    return None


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
        if (group, key) in POSITIVE and value <= 0:
            raise ScenarioError(source, full, "must be positive")
        if (group, key) in NON_NEGATIVE and value < 0:
            raise ScenarioError(source, full, "must not be negative")
        lo_hi = LIMITS.get((group, key))
        if lo_hi and not lo_hi[0] <= value <= lo_hi[1]:
            raise ScenarioError(source, full, f"must be between {lo_hi[0]} and {lo_hi[1]}")
        out[key] = value
    return out


def check_consistency(p: ModelParameters, source: str) -> None:
    """Ranges that involve more than one parameter."""
    dt = p.neuron.dt
    fastest = min(p.neuron.tau_m, p.synapse.tau_syn, p.stdp.tau, p.inhibition.tau)
    if dt > 0.1 * fastest:
        raise ScenarioError(source, "neuron.dt", f"{dt} ms is too large for the fastest time constant ({fastest} ms); use dt <= {0.1 * fastest:g}")
    if p.oscillation.amplitude > 0 and dt > 1000.0 / p.oscillation.frequency / 8:
        raise ScenarioError(source, "neuron.dt", "too large to resolve the oscillation (need 8 steps per period)")
    if not 0.0 < p.synapse.active_fraction < 1.0:
        raise ScenarioError(source, "synapse.active_fraction", "must be between 0 and 1 (exclusive)")
    if p.stdp.amplitude_causal <= p.stdp.amplitude_anticausal:
        raise ScenarioError(source, "stdp.amplitude_causal", "the paper requires A_ji > A_ij (amplitude_causal > amplitude_anticausal)")
    if p.stdp.decay > 0:
        raise ScenarioError(source, "stdp.decay", "must be <= 0 (Eq. 7: activity-independent decay)")
    if p.explore.pair_window * p.explore.pair_tau / dt > 100_000:
        raise ScenarioError(source, "explore.pair_window", "window too long for the spike log")
