"""How close a plan comes to what the geometry allows: summary.json's `accuracy`.

Each number compares the network's output with the geodesic reference (`wavewarp.reference.geodesic`),
which knows nothing of the network: the correlation of first-spike time with geodesic
distance, the SVF's angle error against the geodesic direction (over the sheet and along the
walls), and each trial's path length over the geodesic from its start, in the world it navigated
(where the world changed under a trial, leg by leg between the changes).

The field of distances and directions is one Dijkstra search per target on a raster of a third
of a cell spacing (rewards give lesser targets their head start, as the wave does); path ratios
use the exact geodesic between two points (visibility among reflex corners). Both cost a small
part of the run; `seconds` says how much.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .evaluation import angle_errors
from .geodesic import GeodesicField, geodesic_field, raster_graph

TARGET_CLEARANCE = 3.0
"""Cells within this many spacings (geodesic) of a target are left out of the SVF scores: the
exciters drive them, and the direction to a point source is undefined at it."""
WALL_BAND = 2.0
"""Cells within this many spacings of a wall are the `wall` cells."""
RASTER_PER_SPACING = 3
"""Reference raster cells per cell spacing (the search's metric is within 0.5 % of Euclidean)."""


@dataclass
class Reference:
    """The geodesic distance from each target, and from the best of them."""

    per_target: list[GeodesicField]
    nearest: GeodesicField
    """min_k (head start_k + distance_k): the field the wave's fronts race on."""

    def clearance(self, points: np.ndarray) -> np.ndarray:
        """Geodesic distance from each point to its nearest target, ignoring head starts."""
        return np.min([f.at(points) for f in self.per_target], axis=0)


def reference(arena, targets: np.ndarray, spacing: float, head_start: np.ndarray | None = None) -> Reference:
    """One raster graph of `arena`, searched once from each target."""
    targets = np.atleast_2d(np.asarray(targets, float))
    head_start = np.zeros(len(targets)) if head_start is None else np.asarray(head_start, float)
    graph = raster_graph(arena, spacing / RASTER_PER_SPACING)
    fields = [geodesic_field(arena, t[None], graph=graph) for t in targets]
    best = np.min([off + f.distance for f, off in zip(fields, head_start)], axis=0)
    return Reference(fields, GeodesicField(graph.raster, best))


def wall_segments(arena) -> tuple[np.ndarray, np.ndarray]:
    """([S, 2], [S, 2]) ends of every wall segment: the polygons' edges where free space lies on
    one side only (`polygon_reference.boundary_segments`), or a map's outline (the edges between
    free and blocked cells, the map's border included)."""
    if hasattr(arena, "mask"):
        segs = arena.outline()
        ends = np.array(segs, float).reshape(-1, 2, 2)
        return ends[:, 0], ends[:, 1]
    from .polygon_reference import boundary_segments

    return boundary_segments(arena)


def wall_distance(arena, points: np.ndarray, chunk: int = 1 << 22) -> np.ndarray:
    """Exact distance of each point to the nearest wall segment."""
    pts = np.atleast_2d(np.asarray(points, float))
    a, b = wall_segments(arena)
    ab = b - a
    length2 = np.maximum((ab * ab).sum(axis=1), 1e-300)
    out = np.empty(len(pts))
    rows = max(1, chunk // max(1, len(a)))
    for s in range(0, len(pts), rows):
        p = pts[s:s + rows, None, :]
        t = np.clip(((p - a[None]) * ab[None]).sum(axis=-1) / length2[None], 0.0, 1.0)
        out[s:s + rows] = np.linalg.norm(p - (a[None] + t[..., None] * ab[None]), axis=-1).min(axis=1)
    return out


def svf_angles(ref: Reference, positions: np.ndarray, vectors: np.ndarray, spacing: float) -> np.ndarray:
    """[N] angle of each cell's SVF vector from the geodesic direction to its best target,
    degrees; NaN near a target, where unreachable, or where the vector is zero."""
    out = np.full(len(positions), np.nan)
    away = np.isfinite(ref.nearest.at(positions)) & (ref.clearance(positions) > TARGET_CLEARANCE * spacing)
    out[away] = angle_errors(vectors[away], ref.nearest.direction(positions[away]))
    return out


def first_spike_r(ref: Reference, positions: np.ndarray, first_spike_ms: np.ndarray) -> float:
    d = ref.nearest.at(positions)
    ok = np.isfinite(d) & np.isfinite(first_spike_ms)
    return float(np.corrcoef(d[ok], first_spike_ms[ok])[0, 1]) if ok.sum() > 2 else float("nan")


def exact_geodesic(arena):
    """The exact shortest-path reference of the arena: visibility among reflex corners, of the
    polygons (`wavewarp.reference.polygon_reference`) or of a map's cells (`wavewarp.reference.grid_reference`)."""
    if hasattr(arena, "mask"):
        from .grid_reference import GridGeodesic

        return GridGeodesic(arena)
    from .polygon_reference import PolygonGeodesic

    return PolygonGeodesic(arena)


def path_ratios(arena, targets: np.ndarray, trials: list[tuple[np.ndarray, int | None]],
                legs: list[list[tuple[np.ndarray, object]]] | None = None) -> list[float | None]:
    """For each trial (trajectory, target reached or None): its length with the straight hop
    from where it stopped (within the goal radius) to the target, over its geodesic
    (`path_geodesics`); None where no target was reached."""
    return [None if g is None else length / g for length, g in
            zip(hop_lengths(targets, trials), path_geodesics(arena, targets, trials, legs))]


def hop_lengths(targets: np.ndarray, trials) -> list[float | None]:
    """Each reached trial's path length with the hop from where it stopped to its target."""
    return [None if reached is None else float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum() +
                                               np.linalg.norm(path[-1] - targets[reached]))
            for path, reached in trials]


def path_geodesics(arena, targets: np.ndarray, trials: list[tuple[np.ndarray, int | None]],
                   legs: list[list[tuple[np.ndarray, object]]] | None = None) -> list[float | None]:
    """The shortest length each reached trial could have driven in the world it navigated: the
    exact geodesic from its start to its target in `arena`, or, where the world changed under
    it (`legs[k]`: where the agent stood at each change, and the exact geodesic of the world
    after it), the sum over the legs between changes, each in the world of that leg. None where
    no target was reached or the geodesic is not finite."""
    exact = exact_geodesic(arena) if any(reached is not None for _, reached in trials) else None
    out = []
    for k, (path, reached) in enumerate(trials):
        if reached is None:
            out.append(None)
            continue
        here, world, g = path[0], exact, 0.0
        for point, after in (legs[k] if legs else []):
            g += world.distance(here, point)
            here, world = np.asarray(point, float), after
        g += world.distance(here, targets[reached])
        out.append(float(g) if np.isfinite(g) and g > 0 else None)
    return out


def change_legs(result) -> list[list[tuple[np.ndarray, object]]]:
    """Per trial of `result`: (where its agent stood, the exact geodesic of the world after) at
    each change of the world that came while it was under way. Timed refreshes leave the world
    as it was, so they start no leg."""
    legs: list[list] = [[] for _ in result.trials]
    for report in result.changes:
        if report.change is None or report.reference is None:
            continue
        for k, agent in zip(report.trials, report.agents):
            if not agent.finished and k < len(legs):
                legs[k].append((np.asarray(agent.position, float), report.reference))
    return legs


def _number(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


@dataclass
class Accuracy:
    """One plan measured against the reference, cell by cell and as summary.json reports it."""

    reference: Reference
    angle_deg: np.ndarray
    """[N] SVF angle error of each cell, degrees (NaN: not scored, see `svf_angles`)."""
    wall_distance: np.ndarray
    """[N] distance of each cell to the nearest wall, arena units."""
    spacing: float
    first_spike_r: float
    path_ratio: list[float | None]
    seconds: float
    path_geodesic: list[float | None] | None = None
    """Each reached trial's geodesic in the world it navigated (`path_geodesics`), arena units."""

    def as_dict(self) -> dict:
        """summary.json's `accuracy`."""
        scored = np.isfinite(self.angle_deg)
        wall = scored & (self.wall_distance <= WALL_BAND * self.spacing)

        def pct(mask, q):
            return _number(np.percentile(self.angle_deg[mask], q)) if mask.any() else None

        return {
            "first_spike_r": _number(self.first_spike_r),
            "svf_angle_median_deg": pct(scored, 50),
            "svf_angle_p90_deg": pct(scored, 90),
            "svf_angle_wall_median_deg": pct(wall, 50),
            "path_ratio": self.path_ratio,
            "path_geodesic": self.path_geodesic,
            "svf_cells": int(scored.sum()),
            "svf_wall_cells": int(wall.sum()),
            "reference_cell": float(self.reference.nearest.raster.cell),
            "seconds": self.seconds,
        }


def measure(arena, positions: np.ndarray, spacing: float, first_spike_ms: np.ndarray, vectors: np.ndarray,
            targets: np.ndarray, trials: list[tuple[np.ndarray, int | None]],
            head_start: np.ndarray | None = None, legs: list | None = None) -> Accuracy:
    """One plan's accuracy (see the module docstring); `trials` are (trajectory, target
    reached or None), `legs` the changes of the world under each (`change_legs`)."""
    t = time.perf_counter()
    targets = np.atleast_2d(np.asarray(targets, float))
    ref = reference(arena, targets, spacing, head_start)
    geodesics = path_geodesics(arena, targets, trials, legs)
    ratios = [None if g is None else length / g for length, g in zip(hop_lengths(targets, trials), geodesics)]
    return Accuracy(ref, svf_angles(ref, positions, vectors, spacing), wall_distance(arena, positions), spacing,
                    first_spike_r(ref, positions, first_spike_ms), ratios, time.perf_counter() - t, geodesics)


def path_of(trial) -> np.ndarray:
    """The path a trial is judged by: the agent's trajectory, or a rehearsal's rehearsed path."""
    rehearsal = getattr(trial, "rehearsal", None)
    return trial.trajectory if rehearsal is None else rehearsal.points


def measure_plan(result) -> Accuracy:
    """The accuracy of a PlanResult, from its SVF (Eq. 9 over the wave's change), first spikes
    and trials (the trajectories as summary.json writes them)."""
    sc = result.scenario
    head_start = (sc.rewards.max() - sc.rewards) / sc.params.wave.reward_cost
    trials = [(np.round(path_of(o.trial).astype(np.float64), 7), o.trial.reached_target) for o in result.trials]
    return measure(sc.arena, result.cells.positions.astype(np.float64), result.cells.spacing,
                   result.wave.first_spike_ms, result.svf, sc.target_positions, trials, head_start,
                   change_legs(result))


def plan_accuracy(result) -> dict:
    """summary.json's `accuracy` of a PlanResult."""
    return measure_plan(result).as_dict()
