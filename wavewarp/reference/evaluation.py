"""Scores of a plan against the geodesic reference: wave timing, SVF directions, path lengths.

These numbers are what the tests assert and what `benchmarks/calibrate.py` optimises; each one
compares the spiking network's output with an independent computation on the same arena.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..world.arena import Arena
from .geodesic import GeodesicField, geodesic_field


@dataclass
class WaveScore:
    pearson_r: float
    """Correlation of first-spike time with geodesic distance from the nearest source."""
    speed: float
    """Front speed from the regression slope, arena units per ms."""
    angle_median: float
    angle_p90: float
    """SVF angle error against the geodesic direction towards the source, degrees, over cells
    more than `min_distance` from every source."""
    fired_fraction: float
    multiple_spike_cells: int


def angle_errors(vectors: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Angle in degrees between each vector and its reference direction (NaN where either is 0)."""
    nv = np.linalg.norm(vectors, axis=1)
    nr = np.linalg.norm(reference, axis=1)
    ok = (nv > 0) & (nr > 0)
    out = np.full(len(vectors), np.nan)
    c = np.sum(vectors[ok] * reference[ok], axis=1) / (nv[ok] * nr[ok])
    out[ok] = np.degrees(np.arccos(np.clip(c, -1.0, 1.0)))
    return out


def score_wave(positions: np.ndarray, first_spike_ms: np.ndarray, spike_total: np.ndarray, svf: np.ndarray,
               field: GeodesicField, min_distance: float) -> WaveScore:
    d = field.at(positions)
    ok = np.isfinite(first_spike_ms) & np.isfinite(d)
    r = float(np.corrcoef(d[ok], first_spike_ms[ok])[0, 1]) if ok.sum() > 2 else float("nan")
    slope = np.polyfit(d[ok], first_spike_ms[ok], 1)[0] if ok.sum() > 2 else float("nan")
    away = np.isfinite(d) & (d > min_distance)
    err = angle_errors(svf[away], field.direction(positions[away]))
    err = err[np.isfinite(err)]
    return WaveScore(
        pearson_r=r,
        speed=float(1.0 / slope) if slope and np.isfinite(slope) else float("nan"),
        angle_median=float(np.median(err)) if len(err) else float("nan"),
        angle_p90=float(np.percentile(err, 90)) if len(err) else float("nan"),
        fired_fraction=float(np.mean(spike_total > 0)),
        multiple_spike_cells=int(np.sum(spike_total > 1)),
    )


def plan_svf_angle(plan, vectors: np.ndarray, beyond_spacings: float = 6.0,
                   field: GeodesicField | None = None) -> float:
    """Median angle error of `vectors` (an SVF at the plan's cells) against the geodesic
    direction to the plan's targets, beyond `beyond_spacings` spacings from them: how the tests
    of several environments score each environment's wave. `field`: the plan's geodesic field,
    if made already (else it is made here)."""
    sc = plan.scenario
    field = field if field is not None else geodesic_field(sc.arena, sc.target_positions)
    return score_wave(plan.cells.positions, plan.wave.first_spike_ms, plan.wave.spike_total, vectors, field,
                      beyond_spacings * plan.cells.spacing).angle_median


@dataclass
class PathScore:
    geodesic: float
    length_ratio: float
    """Trajectory length over the geodesic shortest path from start to the target reached."""
    outside: float
    """Largest distance (arena units) of a trajectory point from free space, 0 if always inside."""


def distance_outside(arena: Arena, points: np.ndarray) -> np.ndarray:
    """0 for free points, else an upper bound on the distance to free space (fine raster)."""
    pts = np.atleast_2d(points)
    inside = arena.contains(pts)
    out = np.zeros(len(pts))
    if inside.all():
        return out
    r = arena.fine_raster
    free = r.centers()[r.mask]
    from scipy.spatial import cKDTree

    dist, _ = cKDTree(free).query(pts[~inside])
    out[~inside] = dist + 0.5 * np.sqrt(2) * r.cell
    return out


def score_path(arena: Arena, trajectory: np.ndarray, target: np.ndarray, field: GeodesicField | None = None) -> PathScore:
    field = field or geodesic_field(arena, np.atleast_2d(target))
    g = float(field.at(trajectory[:1])[0])
    length = float(np.linalg.norm(np.diff(trajectory, axis=0), axis=1).sum())
    return PathScore(g, length / g if g > 0 else float("inf"), float(distance_outside(arena, trajectory).max()))


def expected_basins(arena: Arena, positions: np.ndarray, targets: np.ndarray, rewards: np.ndarray | None = None,
                    cost: float = 1.0) -> np.ndarray:
    """The target each cell should belong to: argmin_k geodesic_k - (R_k - R_max) / C (paper:
    maximise R_k - C * path length); -1 where no target is reachable."""
    targets = np.atleast_2d(targets)
    rewards = np.zeros(len(targets)) if rewards is None else np.asarray(rewards, float)
    costs = np.stack([geodesic_field(arena, t[None]).at(positions) for t in targets], axis=1)
    costs = costs + (rewards.max() - rewards)[None, :] / cost
    out = np.argmin(costs, axis=1)
    out[~np.isfinite(costs.min(axis=1))] = -1
    return out
