"""The run directory: summary.json, svf.npz, spikes.npz, network.npz (and recording.rrd from the
recorder).

Files are written under a temporary name and renamed when complete. Other tools read these
names and shapes (see shared/tools/check_run.py): keep them, and add rather than rename. Every
key is defined in docs/output-contract.md.

Several environments add to both without changing a key: the top-level keys are those of the
first environment's wave (its `arena`, `targets`, `wave`, and in svf.npz `positions`, `vectors`,
...), `trials` lists the trials of every environment in turn (each names its `environment`), and
`environments` in summary.json has one entry per environment (`name`, `svf_coherence`,
`crosstalk_spikes`, ...). svf.npz holds `positions_env_<name>` and `vectors_env_<name>`: the
first wave's Δw SVF at every environment's centres (and, with several environments,
`vectors_own_env_<name>`: over only the synapses learnt there); the waves in the other
environments are under `wave_<name>_vectors_env_<name>` and `wave_<name>_first_spike_ms`.
"""

from __future__ import annotations

import dataclasses
import io
import json
from pathlib import Path

import numpy as np

from ..reference.accuracy import plan_accuracy
from ..phases.results import PlanResult
from .atomic import atomic_write_bytes
from .provenance import versions

OUTPUT_NAMES = ("summary.json", "svf.npz", "recording.rrd", "spikes.npz", "network.npz")
NETWORK_NAME = "network.npz"
"""The explored network of a run (`wavewarp run`; `--record network=false` leaves it out)."""
SCHEMA_VERSION = 5
"""Raised whenever a key of summary.json or svf.npz changes meaning or is added (1: before it was
recorded; 3 added `network`, `arena.units` and `wave.unlabelled_cells`; 4 added `changes` and
`trials[].rehearsal`; 5 made `wave.never_reached` the cells that never fired, added
`wave.fired_without_basin` and `accuracy.path_geodesic`, and measures `accuracy.path_ratio`
against the world each trial navigated)."""


def finite_or_null(value):
    """`value` with every NaN or infinite float (and numpy scalar) made None, recursively: JSON
    has no NaN, so a quantity that could not be measured is written as null."""
    if isinstance(value, dict):
        return {k: finite_or_null(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite_or_null(v) for v in value]
    if isinstance(value, (float, np.floating)):
        return float(value) if np.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    return value


def json_bytes(doc, indent: int = 1) -> bytes:
    """A JSON file's bytes, strict: not-a-number values become null (see `finite_or_null`)."""
    return (json.dumps(finite_or_null(doc), indent=indent, allow_nan=False) + "\n").encode()


def clear_outputs(out_dir: Path, keep: tuple[Path, ...] = ()) -> None:
    """Remove the outputs of an earlier run, so a directory never mixes two runs; a file in
    `keep` stays (the network a run plans on, when it is the earlier run's network.npz)."""
    kept = {p.resolve() for p in keep}
    for name in OUTPUT_NAMES:
        for p in (out_dir / name, out_dir / (name + ".partial")):
            if p.resolve() not in kept:
                p.unlink(missing_ok=True)


def arena_dict(arena) -> dict:
    """The arena as summary.json holds it: polygons, or a map's rows under "map"."""
    return arena.as_dict()


def arena_from_summary(summary: dict):
    """The arena a run was made in, from its summary.json (None for a summary without one)."""
    from ..world.arena import Arena

    a = summary.get("arena")
    if a is not None and "map" in a:
        from ..world.map_arena import MapArena

        return MapArena.from_dict(a["map"], a.get("units"))
    return None if a is None else Arena.from_lists(a["free"], a["obstacles"])


def same_arena(a, b) -> bool:
    if hasattr(a, "same_as") or hasattr(b, "same_as"):
        return hasattr(a, "same_as") and a.same_as(b)
    return len(a.free) == len(b.free) and len(a.obstacles) == len(b.obstacles) and all(
        p.shape == q.shape and np.allclose(p, q, rtol=0, atol=1e-9)
        for p, q in zip(a.free + a.obstacles, b.free + b.obstacles))


def arena_summary(plan: PlanResult) -> dict:
    """summary.json's `arena`: its polygons or map, and the costly regions the run used."""
    return {**arena_dict(plan.scenario.arena), "costs": cost_dicts(plan)}


def cost_dicts(plan: PlanResult) -> list[dict]:
    """The costly regions a run used, each with the weight scale its factor mapped to (by the
    plan's own speed table)."""
    sc, table = plan.scenario, plan.speed_table
    if not sc.costs:
        return []
    return [{**d, "weight_scale": float(table.weight_scale(d["factor"] if "factor" in d else d["max_factor"]))}
            for d in sc.costs.as_dict()]
def environment_dict(plan: PlanResult, accuracy: dict) -> dict:
    """One entry of summary.json's `environments`: the wave in that environment, how much of it
    leaked into the others (wavewarp/phases/crosstalk.py), and its `accuracy` (as the top level's)."""
    sc = plan.scenario
    return {
        "name": plan.environment,
        "arena": arena_summary(plan),
        "cell_spacing": plan.cells.spacing,
        "targets": point_lists(t.position for t in sc.targets),
        "starts": point_lists(sc.starts),
        "svf_coherence": {name: _number(v) for name, v in plan.svf_coherence.items()},
        "svf_coherence_own_synapses": {name: _number(v) for name, v in plan.svf_coherence_own_synapses.items()},
        "crosstalk_spikes": int(plan.crosstalk_spikes),
        "wave_spike_count": int(plan.wave.spike_total.sum()),
        "wave_fired_fraction": plan.wave.fired_fraction,
        "reached": sum(t.outcome == "reached" for t in plan.trials),
        "trials": len(plan.trials),
        "accuracy": accuracy,
    }


def point_lists(points) -> list[list[float]]:
    """Points as JSON lists of floats."""
    return [[float(v) for v in p] for p in points]


def _number(v: float) -> float | None:
    """A float for JSON: None for NaN (no field to measure)."""
    return None if v is None or not np.isfinite(v) else float(v)


def summary_dict(result: PlanResult, network: str | None = None) -> dict:
    """summary.json of a plan; `network` names the run's network file in the run directory
    (None: none was written)."""
    accuracies = [plan_accuracy(p) for p in result.plans]  # each environment's wave, trials and geometry
    w = result.wave
    sc = result.scenario
    fired = np.isfinite(w.first_spike_ms)
    trials = []
    for t in result.trials:
        tr = t.trial
        traj = np.round(tr.trajectory.astype(np.float64), 7)  # the length is that of the trajectory as written
        trials.append({
            "start": [float(v) for v in tr.start],
            "reached_target": tr.reached_target,
            "outcome": t.outcome,
            "path_length": float(np.linalg.norm(np.diff(traj, axis=0), axis=1).sum()),
            "time_s": tr.time_ms / 1000.0,
            "spike_count": tr.spike_count,
            "trajectory": traj.tolist(),
            "environment": t.environment,
            "rehearsal": rehearsal_dict(tr.rehearsal),
        })
    return {
        "schema_version": SCHEMA_VERSION,
        "name": sc.name,
        "description": sc.description,
        "source": sc.source,
        "source_text": sc.text,
        "seed": result.seed,
        "device": result.device,
        "cell_count": result.cells.count,
        "cell_spacing": result.cells.spacing,
        "synapse_count": result.synapse_count,
        "arena": arena_summary(result),
        "targets": point_lists(t.position for t in sc.targets),
        "starts": point_lists(s for p in result.plans for s in p.scenario.starts),
        "rewards": sc.rewards.tolist(),
        "exploration": {
            "connectivity": sc.params.explore.connectivity,
            "duration_ms": result.exploration.duration_ms,
            "spike_count": result.exploration.spike_count,
            "pair_count": result.exploration.pair_count,
        },
        "wave": {
            "fired_fraction": w.fired_fraction,
            "multiple_spike_cells": w.multiple_spike_cells,
            "duration_ms": w.duration_ms,
            "last_first_spike_ms": float(np.nanmax(w.first_spike_ms)) if fired.any() else None,
            "start_ms": [float(v) for v in w.start_ms],
            "spike_count": int(w.spike_total.sum()),
            "probe_speed": result.probe_speed,
            "probe_spike_count": result.probe_spikes,
            "speed": result.wave_speed,
            "speed_cells_per_ms": result.wave_speed / result.cells.spacing,
            "basin_sizes": np.bincount(result.basin + 1, minlength=len(sc.targets) + 1)[1:].tolist(),
            "unlabelled_cells": int(np.sum(result.basin < 0)),
            "never_reached": int(np.sum(~fired)),
            "fired_without_basin": int(np.sum(fired & (result.basin < 0))),
            "extra_sources": result.front.extra_sources,
            "extinct_cells": result.front.extinct_cells,
            "health": health_dict(result),
        },
        "phase_seconds": result.phase_seconds,
        "network": network,
        "trials": trials,
        "accuracy": accuracies[0],
        "environments": [environment_dict(p, a) for p, a in zip(result.plans, accuracies)],
        "parameters": {**dataclasses.asdict(sc.params), "defaults": sc.defaults.as_dict()},
        "versions": versions(result.device),
        "changes": change_dicts(result),
    }


def health_dict(result: PlanResult) -> dict:
    """summary.json's `wave.health`: whether every environment's wave was healthy, and each
    problem seen (wavewarp/phases/health.py), naming its environment (null for one)."""
    problems = result.health_problems()
    return {"healthy": not problems, "problems": problems}


def rehearsal_dict(r) -> dict | None:
    """A trial's `rehearsal` (navigate.mode = "rehearse"; None when the agent moved): the clump's
    centre every sample (`points`), `outcome` (reached, dissolved, stalled or timeout),
    `reached_target`, `time_s` and `path_length`."""
    if r is None:
        return None
    pts = np.round(r.points.astype(np.float64), 7)
    return {"points": pts.tolist(), "outcome": r.outcome, "reached_target": r.reached_target,
            "time_s": r.time_ms / 1000.0, "path_length": float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())}


def change_dicts(result: PlanResult) -> list[dict]:
    """summary.json's `changes`: each change of the world during navigation (or timed refresh),
    the new wave's model and wall time (and its share of the exploration's wall time), and for
    each trial that was under way its place, the exact geodesic from there in the changed world,
    and the path it took from there: `path_after` (with the hop from the goal radius to the
    target, as `accuracy.path_ratio`) and `ratio` = path_after / geodesic."""
    out = []
    by_start = {k: t for k, t in enumerate(result.trials)}
    targets = result.scenario.target_positions
    explore_s = result.exploration_seconds
    for report in result.changes:
        d = report.as_dict()
        d["wave"]["fraction_of_exploration"] = report.wave_seconds / explore_s if explore_s else None
        for a, agent in zip(d["agents"], report.agents):
            t = by_start[a["trial"]].trial
            if agent.finished or t.reached_target is None:
                a["path_after"] = a["ratio"] = None
                continue
            rest = np.vstack([np.asarray(agent.position)[None], t.trajectory[agent.sample:],
                              targets[t.reached_target][None]])
            length = float(np.linalg.norm(np.diff(rest, axis=0), axis=1).sum())
            a["path_after"] = length
            a["ratio"] = length / agent.geodesic if agent.geodesic else None
        out.append(d)
    return out


def write_spikes(out_dir: Path, arrays: dict, cell_count: int, rate_bin_ms: float = 1.0) -> None:
    """spikes.npz: every spike's `cell`, `time_ms`, `phase` (into `phase_names`) and `trial`, and
    the population rate `rate_t_ms` / `rate_hz` (mean per cell, bins of `rate_bin_ms`)."""
    from ..model.spikes import population_rate

    t, hz = population_rate(arrays["time_ms"], cell_count, rate_bin_ms)
    buf = io.BytesIO()
    np.savez(buf, schema_version=np.int64(SCHEMA_VERSION), rate_t_ms=t, rate_hz=hz, rate_bin_ms=np.float64(rate_bin_ms),
             **arrays)
    atomic_write_bytes(out_dir / "spikes.npz", buf.getvalue())


def write_outputs(out_dir: Path, result: PlanResult, network: str | None = None) -> dict:
    """summary.json and svf.npz of a plan; `network` as for `summary_dict`. Returns the summary,
    so a caller reports what the file says without reading it back."""
    out_dir.mkdir(parents=True, exist_ok=True)
    summary = summary_dict(result, network)
    atomic_write_bytes(out_dir / "summary.json", json_bytes(summary))
    buf = io.BytesIO()
    arrays = {
        "positions": result.cells.positions.astype(np.float64),
        "vectors": result.svf.astype(np.float64),
        "vectors_weights": result.wave.svf_weights.astype(np.float64),
        "first_spike_ms": result.wave.first_spike_ms.astype(np.float64),
        "adaptation_nA": result.wave.adaptation.astype(np.float64),
        "spike_count": result.wave.spike_total.astype(np.int32),
        "basin": result.basin.astype(np.int64),
        "extinct": result.front.extinct,
        "extra_sources": np.column_stack([result.front.source_xy, result.front.source_ms,
                                          result.front.source_spikes]).astype(np.float64).reshape(-1, 4),
        "schema_version": np.int64(SCHEMA_VERSION),
    }
    arrays.update(environment_arrays(result))
    np.savez(buf, **arrays)
    atomic_write_bytes(out_dir / "svf.npz", buf.getvalue())
    return summary


def environment_arrays(result: PlanResult) -> dict[str, np.ndarray]:
    """svf.npz's arrays per environment: every environment's centres, the first wave's SVF at
    them, and the later waves' SVF and first-spike times."""
    arrays = {}
    for name, positions in result.positions_by_environment.items():
        arrays[f"positions_env_{name}"] = np.asarray(positions, np.float64)
        arrays[f"vectors_env_{name}"] = np.asarray(result.svf_by_environment[name], np.float64)
        if len(result.positions_by_environment) > 1:
            arrays[f"vectors_own_env_{name}"] = np.asarray(result.svf_own_synapses[name], np.float64)
    for plan in result.plans[1:]:
        arrays[f"wave_{plan.environment}_first_spike_ms"] = plan.wave.first_spike_ms.astype(np.float64)
        for name, vectors in plan.svf_by_environment.items():
            arrays[f"wave_{plan.environment}_vectors_env_{name}"] = np.asarray(vectors, np.float64)
    return arrays
