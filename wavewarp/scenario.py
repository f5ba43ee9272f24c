"""Scenarios are data: a TOML file with the arena, targets, starts and parameter overrides.

Every problem becomes one `ScenarioError` whose text names the file, the key and the problem,
so the CLI can print it on one line and exit with status 2. Validation lives here (keys, types,
parameter ranges, run budgets) and in `wavewarp.validation` (numbers, polygons, the arena, its
connected regions); no other exception leaves `parse_scenario` or `load_scenario`.

Keys (see README for a full example):
  name, description, seed
  [arena] free = [polygon, ...], obstacles = [polygon, ...]   (polygon = [[x, y], ...])
  [[targets]] position = [x, y], reward = R (optional)
  [[starts]]  position = [x, y]
  [neuron] [synapse] [stdp] [inhibition] [oscillation] [cells] [explore] [wave] [navigate]:
      overrides of the fields of the same-named groups in wavewarp.params

What an accepted scenario guarantees, beyond types and the ranges in RANGES: the run takes at most
STEP_LIMIT steps of dt in all (the step counters are 32-bit) and at most WORK_LIMIT cell-steps,
keeps at most TRAJECTORY_LIMIT trajectory samples, and its arena satisfies the guarantees listed
in `wavewarp.validation`. Starts whose connected region of free space holds no target are not an
error: `Scenario.warnings()` names them, and the run reports them as unreachable.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import tomllib
import typing
from dataclasses import dataclass
from functools import cached_property
from importlib import resources
from pathlib import Path
from typing import NamedTuple

import numpy as np

from .arena import Arena
from .params import GROUPS, ModelParameters
from .validation import (ScenarioError, check_cells_fit, check_vertex_total, finite_number, point, polygon,
                         region_labels, regions_of, type_name)

__all__ = ["Scenario", "ScenarioError", "Target", "builtin_names", "builtin_text", "load_scenario", "parse_scenario"]

TOP_KEYS = ("name", "description", "seed", "arena", "targets", "starts", *GROUPS)
CHOICES = {
    ("synapse", "summation"): ("supralinear", "linear"),
    ("explore", "connectivity"): ("spiking", "knn"),
}

FILE_LIMIT = 1_000_000
"""Bytes (characters) of a scenario file."""
TARGET_LIMIT = 256
START_LIMIT = 1000
STEP_LIMIT = 200_000_000
"""Steps of dt over the whole run (explore, wave, every trial): 40,000 s of model time at the
default dt, well inside the 32-bit step counters."""
WORK_LIMIT = 1e12
"""Cells x steps over the whole run: about a day on one CPU core, minutes on a GPU. The default
2000-cell run is ~1.3e9."""
TRAJECTORY_LIMIT = 10_000_000
"""Trajectory samples of all trials together (each is a point in summary.json)."""
WINDOW_LIMIT = 100_000
"""Steps of the spike-history ring (active synaptic window, exploration pair window)."""


class Range(NamedTuple):
    """Accepted values of a parameter: lo..hi, each end open or closed; `note` says why or in
    what unit, `text` replaces the default message."""

    lo: float
    hi: float
    lo_open: bool = False
    hi_open: bool = False
    note: str = ""
    text: str = ""

    def problem(self, v) -> str | None:
        low = v < self.lo or (self.lo_open and v == self.lo)
        high = v > self.hi or (self.hi_open and v == self.hi)
        if not (low or high):
            return None
        if self.text:
            return self.text
        if low:
            if self.lo == 0:
                return "must be positive" if self.lo_open else "must not be negative"
            return f"must be {'above' if self.lo_open else 'at least'} {self.lo:g}"
        return f"must be {'below' if self.hi_open else 'at most'} {self.hi:g}" + (f" ({self.note})" if self.note else "")


def positive(hi: float, note: str = "") -> Range:
    return Range(0.0, hi, True, False, note)


def non_negative(hi: float, note: str = "") -> Range:
    return Range(0.0, hi, False, False, note)


TIME = 1e6  # ms: the largest time constant accepted (1000 s)
RANGES: dict[tuple[str, str], Range] = {
    # neuron (ms, nF, MOhm, mV, nA)
    ("neuron", "dt"): Range(0.001, 1.0, note="ms"),
    ("neuron", "capacitance"): positive(1e3),
    ("neuron", "resistance"): positive(1e4),
    ("neuron", "u_rest"): Range(-1000.0, 1000.0),
    ("neuron", "threshold"): Range(-1000.0, 1000.0),
    ("neuron", "u_reset"): Range(-1000.0, 1000.0),
    ("neuron", "refractory"): non_negative(1000.0, "ms"),
    ("neuron", "tau_ca"): positive(TIME, "ms"),
    ("neuron", "ca_increment"): non_negative(1e4, "nA"),
    ("neuron", "noise_std"): non_negative(1e3, "nA"),
    # synapse
    ("synapse", "tau_syn"): positive(TIME, "ms"),
    ("synapse", "inputs_per_cell"): Range(1, 256, text="must be between 1 and 256"),
    ("synapse", "weight"): non_negative(1e3, "nA"),
    ("synapse", "a_syn"): non_negative(1e3),
    ("synapse", "b_syn"): non_negative(1e3),
    ("synapse", "active_fraction"): Range(1e-6, 1.0, hi_open=True,
                                          text="must be between 0 and 1 (exclusive), and at least 1e-06"),
    # stdp
    ("stdp", "amplitude_causal"): non_negative(1e3, "nA"),
    ("stdp", "amplitude_anticausal"): non_negative(1e3, "nA"),
    ("stdp", "tau"): positive(TIME, "ms"),
    ("stdp", "decay"): Range(-1e3, 0.0, text="must be <= 0 and >= -1000 (Eq. 7: activity-independent decay, nA per ms)"),
    ("stdp", "w_min"): non_negative(1e3, "nA"),
    # inhibition
    ("inhibition", "tau"): positive(TIME, "ms"),
    ("inhibition", "increment"): non_negative(1e3),
    ("inhibition", "threshold"): non_negative(1e6),
    ("inhibition", "gain"): non_negative(1e3, "nA per unit of i_e"),
    # oscillation
    ("oscillation", "amplitude"): non_negative(1e3, "nA"),
    ("oscillation", "frequency"): positive(1e5, "Hz"),
    # cells (lengths in cell spacings)
    ("cells", "cell_count"): Range(2, 2_000_000, text="must be between 2 and 2000000"),
    ("cells", "jitter"): non_negative(10.0, "cell spacings"),
    ("cells", "field_sigma"): positive(20.0, "cell spacings"),
    # explore
    ("explore", "speed"): positive(100.0, "cell spacings per ms"),
    ("explore", "persistence"): positive(1e3, "arena sizes"),
    ("explore", "coverage"): positive(1000.0),
    ("explore", "max_coverage"): positive(1000.0),
    ("explore", "min_spikes"): non_negative(1000),
    ("explore", "drive"): non_negative(1e4, "nA"),
    ("explore", "adaptation_scale"): non_negative(100.0),
    ("explore", "pair_tau"): positive(1e3, "ms"),
    ("explore", "pair_window"): positive(1e3),
    # wave
    ("wave", "exciter_radius"): positive(1e3, "cell spacings"),
    ("wave", "exciter_current"): non_negative(1e4, "nA"),
    ("wave", "exciter_duration"): positive(1e4, "ms"),
    ("wave", "max_duration"): positive(60_000.0, "ms: a minute of model time"),
    ("wave", "quiet_after"): positive(60_000.0, "ms"),
    ("wave", "reward_cost"): positive(1e6),
    # navigate
    ("navigate", "drive"): non_negative(1e4, "nA"),
    ("navigate", "drive_sigma"): positive(100.0, "cell spacings"),
    ("navigate", "synaptic_gain"): non_negative(100.0),
    ("navigate", "adaptation_scale"): non_negative(100.0),
    ("navigate", "force_gain"): non_negative(1e3, "per ms per spike"),
    ("navigate", "damping"): non_negative(1e3, "per ms"),
    ("navigate", "goal_radius"): positive(1e3, "cell spacings"),
    ("navigate", "time_limit"): positive(600_000.0, "ms: ten minutes of model time"),
    ("navigate", "sample_every"): positive(5.0, "ms: the output contract asks for a trajectory point every 5 ms or less"),
}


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

    @cached_property
    def regions(self) -> tuple[np.ndarray, np.ndarray]:
        """Connected region of free space (on the arena's fine raster) of each target and each
        start: ([targets], [starts]) labels 1..R."""
        raster = self.arena.fine_raster
        labels = region_labels(raster)
        return regions_of(raster, labels, self.target_positions), regions_of(raster, labels, np.array(self.starts))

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
        return parse_scenario(text, spec)
    if spec in builtin_names():
        return parse_scenario(builtin_text(spec), f"<built-in {spec}>")
    near = difflib.get_close_matches(spec, builtin_names(), n=1)
    hint = f"; did you mean '{near[0]}'?" if near else f"; built-in scenarios: {', '.join(builtin_names())}"
    raise ScenarioError(spec, "", "no such file or built-in scenario" + hint)


def parse_scenario(text: str, source: str = "<string>") -> Scenario:
    """The scenario in TOML `text`, fully validated; any problem is a ScenarioError."""
    try:
        scenario = _parse(text, source)
        scenario.regions  # computed now, so that warnings() cannot fail later
        return scenario
    except ScenarioError:
        raise
    except RecursionError:
        raise ScenarioError(source, "", "nested too deeply") from None
    except Exception as e:  # a safety net: a bug in validation is still one line, never a traceback
        raise ScenarioError(source, "", f"unexpected problem while validating ({type(e).__name__}: {e}); "
                                        "please report it") from None


def _parse(text: str, source: str) -> Scenario:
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

    arena = parse_arena(require(data, "arena", dict, source), source)
    if arena.area <= 0:
        raise ScenarioError(source, "arena", "free space is empty (obstacles cover every free polygon, "
                                             "or it is too thin to resolve)")
    targets = [parse_target(t, i, source) for i, t in enumerate(require_list(data, "targets", "", source, limit=TARGET_LIMIT))]
    starts = [parse_start(s, i, source) for i, s in enumerate(require_list(data, "starts", "", source, limit=START_LIMIT))]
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
    check_cells_fit(arena, params.cells.cell_count, source)
    rewards = {t.reward if t.reward is not None else "max" for t in targets}
    check_budget(params, len(starts), len(rewards) > 1, source)
    return Scenario(name, description, seed, arena, tuple(targets), tuple(starts), params, source)


def parse_arena(table: dict, source: str) -> Arena:
    check_keys(table, ("free", "obstacles"), "arena", source)
    free = require_list(table, "free", "arena", source)
    obstacles = require_list(table, "obstacles", "arena", source, optional=True)
    raw = [p for p in free + obstacles if isinstance(p, list)]
    check_vertex_total(raw, source, closing=len(raw))  # before any work on a huge list
    free = [polygon(p, f"arena.free[{i}]", source) for i, p in enumerate(free)]
    obstacles = [polygon(p, f"arena.obstacles[{i}]", source) for i, p in enumerate(obstacles)]
    check_vertex_total(free + obstacles, source)
    return Arena.from_lists(free, obstacles)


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


def check_consistency(p: ModelParameters, source: str) -> None:
    """Ranges that involve more than one parameter."""
    dt = p.neuron.dt
    taus = {"neuron.tau_m": p.neuron.tau_m, "synapse.tau_syn": p.synapse.tau_syn, "stdp.tau": p.stdp.tau,
            "inhibition.tau": p.inhibition.tau}
    if p.explore.connectivity == "spiking":
        taus["explore.pair_tau"] = p.explore.pair_tau
    fastest = min(taus.values())
    if dt > 0.1 * fastest:
        which = min(taus, key=taus.get)
        raise ScenarioError(source, "neuron.dt", f"{dt} ms is too large for the fastest time constant ({which} = "
                            f"{fastest:g} ms); use dt <= {0.1 * fastest:g}")
    if p.oscillation.amplitude > 0 and dt > 1000.0 / p.oscillation.frequency / 8:
        raise ScenarioError(source, "neuron.dt", "too large to resolve the oscillation (need 8 steps per period)")
    if p.neuron.threshold <= max(p.neuron.u_rest, p.neuron.u_reset):
        raise ScenarioError(source, "neuron.threshold", f"must be above u_rest ({p.neuron.u_rest:g} mV) and u_reset "
                            f"({p.neuron.u_reset:g} mV), or every cell fires at every chance")
    if p.stdp.amplitude_causal <= p.stdp.amplitude_anticausal:
        raise ScenarioError(source, "stdp.amplitude_causal", "the paper requires A_ji > A_ij (amplitude_causal > amplitude_anticausal)")
    active_steps = p.synapse.tau_syn * -math.log(p.synapse.active_fraction) / dt
    if active_steps > WINDOW_LIMIT:
        raise ScenarioError(source, "synapse.tau_syn", f"the active window tau_syn * ln(1 / active_fraction) is "
                            f"{active_steps:.3g} steps of dt, too long for the spike log (at most {WINDOW_LIMIT})")
    if p.explore.pair_window * p.explore.pair_tau / dt > WINDOW_LIMIT:
        raise ScenarioError(source, "explore.pair_window", "window too long for the spike log")
    if p.explore.max_coverage < p.explore.coverage:
        raise ScenarioError(source, "explore.max_coverage", f"must be at least explore.coverage ({p.explore.coverage:g})")


SPIKING_CELL_LIMIT = 250_000
"""Spiking exploration keeps a co-activity hash table of 256 slots per cell, 16 bytes a slot."""
NEIGHBOUR_SLOT_LIMIT = 200_000_000
"""Cells x (3 m + 1): the k-d tree query of kNN connectivity, 16 bytes a slot."""


def check_budget(p: ModelParameters, starts: int, probe_wave: bool, source: str) -> None:
    """Bounds on the whole run: model steps, cell-steps, memory, trajectory samples."""
    dt, n, e = p.neuron.dt, p.cells.cell_count, p.explore
    m = p.synapse.inputs_per_cell
    if n * (3 * m + 1) > NEIGHBOUR_SLOT_LIMIT:
        raise ScenarioError(source, "cells.cell_count", f"{n} cells with {m} inputs each need too much memory for "
                            f"their synapses and neighbours (cells x (3 x inputs_per_cell + 1) at most "
                            f"{NEIGHBOUR_SLOT_LIMIT:.0e})")
    spiking = e.connectivity == "spiking"
    if spiking and n > SPIKING_CELL_LIMIT:
        raise ScenarioError(source, "cells.cell_count", f"spiking exploration of {n} cells needs a co-activity table of "
                            f"{16 * 256 * n / 1e9:.3g} GB; at most {SPIKING_CELL_LIMIT} cells, or explore.connectivity = \"knn\"")
    # model time of each phase, ms: exploration sweeps the area `coverage` times (up to
    # `max_coverage`) at `speed`, in chunks of 2 s; the wave is bounded by max_duration (twice with
    # a probe wave for unequal rewards); each trial by time_limit
    explore_ms = max(e.coverage, e.max_coverage) * n / (6.0 * e.speed) + 2000.0 if spiking else 0.0
    wave_ms = p.wave.max_duration * (2 if probe_wave else 1)
    navigate_ms = p.navigate.time_limit * starts
    steps = (explore_ms + wave_ms + navigate_ms) / dt
    if steps > STEP_LIMIT:
        phases = {"explore.max_coverage": explore_ms, "wave.max_duration": wave_ms, "navigate.time_limit": navigate_ms}
        key = max(phases, key=phases.get)
        raise ScenarioError(source, key, f"the run could take {steps:.3g} steps of dt = {dt:g} ms (exploration "
                            f"{explore_ms:.3g} ms, wave {wave_ms:.3g} ms, {starts} trial(s) {navigate_ms:.3g} ms of "
                            f"model time); at most {STEP_LIMIT:.0e} steps")
    work = n * steps
    if work > WORK_LIMIT:
        hint = ', or explore.connectivity = "knn"' if spiking else ""
        raise ScenarioError(source, "cells.cell_count", f"{n} cells x {steps:.3g} steps = {work:.3g} cell-steps, more than "
                            f"a run may take ({WORK_LIMIT:.0e}, about a day on one CPU core); use fewer cells or "
                            f"shorter phases{hint}")
    samples = starts * p.navigate.time_limit / max(p.navigate.sample_every, dt)
    if samples > TRAJECTORY_LIMIT:
        raise ScenarioError(source, "navigate.sample_every", f"{starts} trial(s) of up to {p.navigate.time_limit:g} ms "
                            f"sampled every {p.navigate.sample_every:g} ms make {samples:.3g} trajectory points; at "
                            f"most {TRAJECTORY_LIMIT:.0e}")
