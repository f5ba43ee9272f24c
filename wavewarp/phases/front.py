"""Front diagnostics of one wave, after the paper's "Dealing with noise" (Fig. 5): noise makes
clusters of spurious spikes that start new waves where there is no target (extra sources), and
leaves places silent that the front should have reached (extinction).

When the targets' front reaches a place is read from the spikes. A constant-speed prediction,
start delay + geodesic distance / measured speed, mis-times even a clean front: the front's speed
depends on its shape, and on the built-in mazes a flat front far from the target runs 10-18 %
faster than the curved one near it, where `basins.front_speed` measures the speed (12 ms early
at the end of the T-maze's bar), so a clean wave would look early in places. So the front is
tracked, and the prediction stands in only where the tracked front never came:

- front spikes: the spikes of target k's exciter cells in its window (start_k, start_k +
  exciter], and every spike within RADIUS (2 spacings) of an earlier front spike and at most
  `lag` = RADIUS / speed + WINDOW_MS later (the time the measured front takes to cross that
  distance, plus the tolerance below: 6 ms at 0.5 spacings per ms; the largest gap in clean
  waves on the built-in and generated arenas was 5 ms). A spurious cluster ahead of the front
  has no front spike before it, so it is not tracked, nor the wave it starts until that wave
  meets the front;
- the front reaches cell c at the earliest front spike of any cell within RADIUS of c; where
  none came, at min_k (start_k + geodesic_k(c) / speed), and never if that is infinite too;
- a spike fires before the front when t <= that time - WINDOW_MS (2 ms);
- extra sources: spikes that fire before the front at more than CLEARANCE (5 spacings,
  straight line) from every target, linked when within RADIUS and WINDOW_MS of each other; each
  connected group of at least MIN_SPIKES (3) spikes is one extra source (a wave it starts is
  part of its group);
- extinct cells: cells that fired no spike in the wave although a front could reach them:
  a finite geodesic distance from some target, and reachable from a target's exciter cells
  along the synapses (pre -> post).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import breadth_first_order, connected_components
from scipy.spatial import cKDTree

from ..world.arena import Arena
from ..world.cells import PlaceCells
from ..reference.geodesic import RasterGraph, geodesic_field, raster_graph
from .wave import WaveResult

RADIUS = 2.0
"""Spikes this many spacings apart or closer are neighbours."""
WINDOW_MS = 2.0
"""Neighbours in time within this, ms; a spike this much before the front is early."""
MIN_SPIKES = 3
CLEARANCE = 5.0
"""Spikes within this many spacings of a target are never extra sources."""
_EPS = 1e-9


@dataclass(frozen=True)
class FrontDiagnostics:
    extra_sources: int | None
    """Groups of early spikes (None: the front's speed is unknown, so its timing is too)."""
    source_xy: np.ndarray
    """[K, 2] the first spike's place of each extra source, arena units."""
    source_ms: np.ndarray
    """[K] its time, ms after the wave began."""
    source_spikes: np.ndarray
    """[K] spikes in each extra source's group."""
    extinct: np.ndarray
    """[N] bool: reachable by a front, yet fired no spike."""
    reachable: np.ndarray
    """[N] bool: see the module docstring."""
    distance: np.ndarray | None = None
    """[N] geodesic distance of each cell from the nearest target, plus that target's start delay
    times the front's speed where it is known, arena units (inf: no free path)."""

    @property
    def extinct_cells(self) -> int:
        return int(self.extinct.sum())


def near_pairs(xy: np.ndarray, ms: np.ndarray, radius: float, window: float) -> np.ndarray:
    """[P, 2] index pairs i < j of events within `radius` in space and `window` in time."""
    if len(ms) < 2:
        return np.zeros((0, 2), np.int64)
    scaled = np.column_stack([xy / radius, ms / window])
    pairs = cKDTree(scaled).query_pairs(1.0 + _EPS, p=np.inf, output_type="ndarray")
    d = np.linalg.norm(xy[pairs[:, 0]] - xy[pairs[:, 1]], axis=1)
    return pairs[d <= radius * (1.0 + _EPS)]


def reached(src: np.ndarray, dst: np.ndarray, seeds: np.ndarray, n: int) -> np.ndarray:
    """[n] bool: nodes reached from `seeds` along the directed edges src -> dst."""
    src = np.concatenate([np.asarray(src, np.int64), np.full(len(seeds), n)])  # node n: before every seed
    dst = np.concatenate([np.asarray(dst, np.int64), seeds])
    graph = coo_matrix((np.ones(len(src)), (src, dst)), shape=(n + 1, n + 1)).tocsr()
    out = np.zeros(n + 1, bool)
    out[breadth_first_order(graph, n, directed=True, return_predecessors=False)] = True
    return out[:n]


def tracked_front(xy: np.ndarray, ms: np.ndarray, seeds: np.ndarray, radius: float, lag: float) -> np.ndarray:
    """[S] bool: spikes reached from `seeds` by steps of at most `radius` and (0, lag] ms."""
    p = near_pairs(xy, ms, radius, lag)
    later = ms[p[:, 1]] > ms[p[:, 0]] + _EPS
    earlier = ms[p[:, 0]] > ms[p[:, 1]] + _EPS
    return reached(np.concatenate([p[later, 0], p[earlier, 1]]), np.concatenate([p[later, 1], p[earlier, 0]]),
                   seeds, len(ms))


def graph_reach(pre: np.ndarray, sources: list[np.ndarray]) -> np.ndarray:
    """[N] bool: cells reached from any source cell along synapses pre -> post."""
    post, slot = np.nonzero(pre >= 0)
    seeds = np.unique(np.concatenate([np.asarray(s, np.int64) for s in sources] or [np.zeros(0, np.int64)]))
    return reached(pre[post, slot], post, seeds, len(pre))


def front_raster(arena: Arena, spacing: float) -> RasterGraph:
    """The raster graph the diagnostics search: a raster cell of half a spacing (at most 200
    along the arena) is enough, as the prediction is a fallback and extinction needs only
    whether the distance is finite. It depends on the arena and the cell spacing, not on the
    targets or the wave, so waves in one arena can share it (making it is most of the
    diagnostics' time)."""
    return raster_graph(arena, max(0.5 * spacing, arena.size / 200.0))


def front_diagnostics(*, spike_cell: np.ndarray, spike_ms: np.ndarray, positions: np.ndarray, spacing: float,
                      arena: Arena, targets: np.ndarray, start_ms: np.ndarray, exciter_ms: float,
                      sources: list[np.ndarray], speed: float, pre: np.ndarray | None = None,
                      graph: RasterGraph | None = None) -> FrontDiagnostics:
    """Extra sources and extinct cells of one wave (definitions in the module docstring).

    `spike_cell`, `spike_ms`: every spike of the wave, ms after it began (as `first_spike_ms`);
    `sources`: each target's exciter cells; `speed`: the measured front speed, arena units per
    ms (not finite: extra sources are not counted, None); `pre`: [N, m] synaptic inputs, -1
    none (None: reach by geodesic only); `graph`: `front_raster(arena, spacing)`, if made already."""
    positions = np.asarray(positions, np.float64)
    targets = np.atleast_2d(np.asarray(targets, np.float64))
    start_ms = np.asarray(start_ms, np.float64)
    cell = np.asarray(spike_cell, np.int64)
    ms = np.asarray(spike_ms, np.float64)
    known = bool(np.isfinite(speed) and speed > 0)
    field = geodesic_field(arena, targets, offsets=start_ms * speed if known else None,
                           graph=graph if graph is not None else front_raster(arena, spacing))
    distance = field.at(positions)
    reachable = np.isfinite(distance)
    if pre is not None:
        reachable &= graph_reach(np.asarray(pre), sources)
    fired = np.zeros(len(positions), bool)
    fired[cell] = True
    if not known:
        return FrontDiagnostics(None, np.zeros((0, 2)), np.zeros(0), np.zeros(0, np.int64), reachable & ~fired,
                                reachable, distance)
    radius = RADIUS * spacing
    arrival = front_arrival(cell, ms, positions, radius, sources, start_ms, exciter_ms, radius / speed + WINDOW_MS)
    arrival = np.where(np.isfinite(arrival), arrival, distance / speed)
    xy, onset_ms, size = early_groups(positions[cell], ms, arrival[cell], targets, spacing)
    return FrontDiagnostics(len(size), xy, onset_ms, size, reachable & ~fired, reachable, distance)


def front_arrival(cell: np.ndarray, ms: np.ndarray, positions: np.ndarray, radius: float, sources: list[np.ndarray],
                  start_ms: np.ndarray, exciter_ms: float, lag: float) -> np.ndarray:
    """[N] earliest tracked front spike within `radius` of each cell, ms (inf: none)."""
    n = len(positions)
    seed = np.zeros(len(ms), bool)
    for k, src in enumerate(sources):
        seed |= np.isin(cell, src) & (ms > start_ms[k] + _EPS) & (ms <= start_ms[k] + exciter_ms + _EPS)
    front = tracked_front(positions[cell], ms, np.flatnonzero(seed), radius, lag)
    first = np.full(n, np.inf)
    np.minimum.at(first, cell[front], ms[front])
    arrival = first.copy()
    pairs = cKDTree(positions).query_pairs(radius, output_type="ndarray")
    np.minimum.at(arrival, pairs[:, 0], first[pairs[:, 1]])
    np.minimum.at(arrival, pairs[:, 1], first[pairs[:, 0]])
    return arrival


def early_groups(xy: np.ndarray, ms: np.ndarray, arrival_ms: np.ndarray, targets: np.ndarray,
                 spacing: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Groups of >= MIN_SPIKES spikes that fire WINDOW_MS before `arrival_ms` (each spike's)
    beyond CLEARANCE of every target: the first spike's place and time and the group's size,
    in order of time."""
    clear = np.min(np.linalg.norm(xy[:, None, :] - targets[None], axis=2), axis=1) > CLEARANCE * spacing
    early = np.flatnonzero(clear & (ms <= arrival_ms - WINDOW_MS + _EPS))
    if len(early) < MIN_SPIKES:
        return np.zeros((0, 2)), np.zeros(0), np.zeros(0, np.int64)
    xy, ms = xy[early], ms[early]
    p = near_pairs(xy, ms, RADIUS * spacing, WINDOW_MS)
    links = coo_matrix((np.ones(len(p)), (p[:, 0], p[:, 1])), shape=(len(early), len(early)))
    _, group = connected_components(links, directed=False)
    size = np.bincount(group)
    by_time = np.lexsort((np.arange(len(ms)), ms))  # ties in the order the spikes were logged
    rank = np.empty(len(ms), np.int64)
    rank[by_time] = np.arange(len(ms))
    first = np.full(len(size), len(ms))
    np.minimum.at(first, group, rank)
    big = np.flatnonzero(size >= MIN_SPIKES)
    onset = by_time[first[big]]
    order = np.argsort(ms[onset], kind="stable")
    return xy[onset][order], ms[onset][order], size[big][order]


def wave_front(wave: WaveResult, cells: PlaceCells, arena: Arena, targets: np.ndarray, speed: float,
               pre: np.ndarray | None, graph: RasterGraph | None = None) -> FrontDiagnostics:
    """front_diagnostics of a wave run with `keep_spikes`."""
    if wave.spike_cell is None:
        raise ValueError("the wave kept no spikes: run it with keep_spikes=True")
    return front_diagnostics(spike_cell=wave.spike_cell, spike_ms=wave.spike_ms, positions=cells.positions,
                             spacing=cells.spacing, arena=arena, targets=targets, start_ms=wave.start_ms,
                             exciter_ms=wave.exciter_ms, sources=wave.source_cells, speed=speed, pre=pre,
                             graph=graph)
