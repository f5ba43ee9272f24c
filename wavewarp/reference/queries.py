"""What `wavewarp compare` asks: start/target pairs, each solved alike by every method.

Every query has one start and one target, so every planner solves the same problem. The
scenario's queries send each of its starts to its best target: the one of least geodesic
length plus reward cost, (R_max - R_k) / C as the wave's reward delays price it, so with equal
rewards the nearest. Random queries are pairs of points drawn in the part of free space the
network explored (the connected regions holding the scenario's targets), at least a cell
spacing from every wall and apart by at least a fifth of the arena's size; a seed picks them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from .geodesic import RasterGraph, geodesic_field
from ..world.scenario import Scenario


class QueryError(ValueError):
    """The queries asked for cannot be drawn in this arena."""


@dataclass(frozen=True)
class Query:
    start: np.ndarray
    target: np.ndarray
    kind: str
    """'scenario' or 'random'."""


def scenario_queries(scenario: Scenario, graph: RasterGraph) -> list[Query]:
    """Each start of the scenario to its best target (see the module docstring)."""
    targets = scenario.target_positions
    rewards = scenario.rewards
    starts = np.array(scenario.starts, dtype=float).reshape(-1, 2)
    cost = np.stack([geodesic_field(scenario.arena, t[None], graph=graph).at(starts) for t in targets], axis=1)
    cost = cost + (rewards.max() - rewards)[None, :] / scenario.params.wave.reward_cost
    best = np.argmin(cost, axis=1)  # where no target is reachable, the first: every method says so
    return [Query(s, targets[k].astype(float), "scenario") for s, k in zip(starts, best)]


def random_queries(scenario: Scenario, count: int, seed: int, spacing: float) -> list[Query]:
    """`count` random pairs in the explored free space (see the module docstring)."""
    if count <= 0:
        return []
    arena = scenario.arena
    r = arena.fine_raster
    clearance = ndimage.distance_transform_edt(np.pad(r.mask, 1))[1:-1, 1:-1] * r.cell  # the edge is a wall too
    explored = np.isin(arena.region_labels, np.unique(arena.region_of(scenario.target_positions)))
    ok = r.mask & explored & (clearance > spacing + r.cell)
    points = r.centers()[ok]
    points = points[arena.contains(points)]
    if len(points) < 2:
        raise QueryError(f"{scenario.source}: no free space a cell spacing from the walls to draw random pairs in")
    rng = np.random.default_rng(seed)
    apart = 0.2 * arena.size
    out = []
    for _ in range(100 * count):
        if len(out) == count:
            break
        a, b = points[rng.choice(len(points), size=2, replace=False)]
        if np.linalg.norm(a - b) >= apart:
            out.append(Query(a, b, "random"))
    if len(out) < count:
        raise QueryError(f"{scenario.source}: found only {len(out)} random pairs {apart:.3g} apart")
    return out
