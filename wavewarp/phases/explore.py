"""Phase 1, exploration (d = +1): the animal wanders, co-active cells become partners.

The recurrent synapses are silent while the animal explores (the paper's network starts fully
connected with every connection silent), so cells fire from their receptive fields, noise and
inhibition alone. Each spike pair (i, j) adds exp(-|t_i - t_j| / tau_e) to the pair's potential;
afterwards every cell receives equal synapses from its m partners of largest potential.
Two options depart from that: `explore.partner_reach` leaves out partners farther than a
reach (a cell at a wall has no neighbours on one side, so its m strongest reach farther along
the wall than an interior cell's), and `explore.weight_exponent` sets each weight from the
potential instead of equal.

`knn_connectivity` is the named shortcut: the m nearest neighbours in line of sight.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import warp as wp
from scipy.spatial import cKDTree

from .. import kernels as K
from ..world.arena import Arena
from ..world.cells import PlaceCells
from ..errors import PlanningError
from ..model.kernel_params import PhaseSettings
from ..model.sheet import Sheet
from ..model.sizes import EXPLORE_CHUNK_MS, exploration_span, knn_candidates, pair_table_capacity, pair_window_steps
from ..model.stepper import Coactivity
from ..model.params import ModelParameters
from .wander import Walker


@dataclass
class Exploration:
    pre: np.ndarray
    """[N, m] int32 inputs of each cell (-1: empty slot)."""
    potential: np.ndarray
    """[N, m] float co-activity potential of each chosen input (1.0 for kNN)."""
    path: np.ndarray | None
    """[S, 2] the animal's positions per step, or None for kNN."""
    spike_count: int
    pair_count: int
    duration_ms: float
    silent_cells: int = 0
    """Cells that never fired while exploring (they get no synapses)."""
    environment: np.ndarray | None = None
    """[N, slots] int8 environment each input was learnt in (-1: empty slot); None: one
    environment (wavewarp/phases/explore_environments.py)."""

    def inputs_in(self, k: int) -> np.ndarray:
        """[N, slots] the inputs learnt in environment k, the others -1."""
        if self.environment is None:
            return self.pre if k == 0 else np.full_like(self.pre, -1)
        return np.where(self.environment == k, self.pre, -1).astype(self.pre.dtype)


def exploration_duration(arena: Arena, cells: PlaceCells, params: ModelParameters) -> float:
    """Model time for a 6-spacing-wide strip along the path to sweep the free area `coverage`
    times, ms."""
    return exploration_span(arena.area, cells.spacing, params.explore)[0]


def explore(
    sheet: Sheet,
    arena: Arena,
    cells: PlaceCells,
    params: ModelParameters,
    rng: np.random.Generator,
    progress: Callable[[int, int], None] | None = None,
    homes: np.ndarray | None = None,
) -> Exploration:
    """Run the exploration until the path reaches `coverage`, then on (up to `max_coverage`)
    while some cell has never fired or more than `sparse_fraction` of the cells have fired fewer
    than `min_spikes` times: long straight runs enter narrow dead ends rarely, and a cell that
    never fired gets no synapses.

    The animal explores each connected region of free space that holds one of `homes` (the
    targets: the places it found while exploring), in turn, for a share of the time in
    proportion to the region's cells, starting at a random cell there. Cells of other regions
    stay silent and get no synapses, so no wave reaches them and starts there are unreachable.
    """
    table = new_pair_table(sheet.device, cells.count)
    w = walk(sheet, arena, cells, params, rng, table, progress, homes)
    lo, hi, values = within_partner_reach(read_pairs(table, cells.count), cells, params)
    pre, potential = strongest_partners(lo, hi, values, cells.count, params.synapse.inputs_per_cell)
    return Exploration(pre, potential, w.path, w.spikes, len(values), w.duration_ms, w.silent_cells)


def new_pair_table(device, cell_count: int) -> K.PairTable:
    """An empty co-activity table for `cell_count` cells (`sizes.pair_table_capacity` slots)."""
    with wp.ScopedDevice(device):
        table = K.PairTable()
        capacity = pair_table_capacity(cell_count)
        table.keys = wp.full(capacity, -1, dtype=wp.int64)
        table.values = wp.zeros(capacity, dtype=wp.int64)
        table.mask = capacity - 1
        table.cell_count = cell_count
        table.overflow = wp.zeros(1, dtype=wp.int32)
    return table


def read_pairs(table: K.PairTable, cell_count: int, clear: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The table's pairs (lo, hi) and their potentials; `clear` empties it for the next walk."""
    if int(table.overflow.numpy()[0]):
        raise PlanningError("the exploration's pair table overflowed: lower cells.cell_count or explore.coverage")
    keys = table.keys.numpy()
    used = keys >= 0
    keys = keys[used]
    values = table.values.numpy()[used].astype(np.float64) / 2.0**32
    if clear:
        table.keys.fill_(-1)
        table.values.zero_()
    lo, hi = np.divmod(keys, cell_count)
    return lo, hi, values


@dataclass
class Walk:
    """One exploration walk through an arena."""

    path: np.ndarray
    """[S, 2] the animal's position at every step."""
    spikes: int
    duration_ms: float
    silent_cells: int
    """Cells of the explored regions that never fired."""


def walk(sheet: Sheet, arena: Arena, cells: PlaceCells, params: ModelParameters, rng: np.random.Generator,
         table: K.PairTable, progress: Callable[[int, int], None] | None = None, homes: np.ndarray | None = None,
         done_ms: float = 0.0, planned_ms: float = 0.0) -> Walk:
    """The animal's walk through the regions of `arena` that hold `homes` (see `explore`), its
    spike pairs added to `table`. The sheet's cells have their centres at `cells.positions`.
    `progress(ms, total)` hears the model time explored, `done_ms` after earlier walks, of at
    least `done_ms + planned_ms` (this walk's own plan when 0)."""
    e = params.explore
    dt = params.neuron.dt
    minimum, maximum = exploration_span(arena.area, cells.spacing, e)
    planned_ms = planned_ms or minimum
    cell_region = arena.region_of(cells.positions)
    homes = cells.positions[:1] if homes is None else np.atleast_2d(homes)
    regions = [r for r in np.unique(arena.region_of(homes)) if np.any(cell_region == r)]
    explored = np.isin(cell_region, regions)
    coarse = 1.0  # ms between path points; the path is interpolated to every step

    chunk_ms = EXPLORE_CHUNK_MS
    steps = int(round(chunk_ms / dt))
    with wp.ScopedDevice(sheet.device):
        path_dev = wp.zeros(steps, dtype=wp.vec2)  # one buffer for the whole phase, refilled per chunk
    sheet.reset()
    phase = PhaseSettings(
        name="explore",
        polarity=1.0,
        noise=e.noise,
        inhibition=e.inhibition,
        transmit=False,
        adaptation_scale=e.adaptation_scale,
        bump_amplitude=e.drive,
        bump_sigma=params.cells.field_sigma,
        bump_on_path=True,
    )
    window_steps = pair_window_steps(params)
    sheet.begin_phase(phase, center=path_dev, coactivity=Coactivity.of(table, window_steps, dt, e.pair_tau, sheet.device))

    def under_explored(fired: np.ndarray) -> bool:
        """Some cell never fired, or too many fired fewer than `min_spikes` times."""
        return fired.min() == 0 or np.mean(fired < e.min_spikes) > e.sparse_fraction

    paths = []
    elapsed = 0.0
    spikes = 0
    for region in regions:
        mine = cell_region == region
        share = mine.sum() / explored.sum()
        candidates = np.flatnonzero(mine)
        start = cells.positions[candidates[rng.integers(len(candidates))]]
        walker = Walker(arena, start, e.speed * cells.spacing, e.persistence * arena.size, coarse, rng)
        last = np.asarray(start, dtype=float)
        spent = 0.0
        while spent < share * minimum or (spent < share * maximum and under_explored(sheet.spike_total.numpy()[mine])):
            coarse_path = np.vstack([last, walker.walk(chunk_ms)])
            t = np.arange(steps) * dt
            t_coarse = np.arange(len(coarse_path)) * coarse
            path = np.stack([np.interp(t, t_coarse, coarse_path[:, k]) for k in range(2)], axis=1)
            last = coarse_path[-1]
            paths.append(path)
            path_dev.assign(path.astype(np.float32))
            head = sheet.spikes_so_far
            sheet.run(steps, block=steps // 4)
            spikes += sheet.spikes_so_far - head
            spent += chunk_ms
            elapsed += chunk_ms
            if progress is not None:  # model time explored of the time planned
                progress(done_ms + elapsed, done_ms + max(planned_ms, elapsed))
    sheet.check_health()
    silent = int(np.sum(sheet.spike_total.numpy()[explored] == 0))
    return Walk(np.concatenate(paths), spikes, elapsed, silent)


def strongest_partners(a: np.ndarray, b: np.ndarray, value: np.ndarray, n: int, m: int):
    """For symmetric pair potentials (a, b, value), each cell's m partners of largest value
    (ties by lower index), as [n, m] index and value arrays padded with -1 / 0."""
    post = np.concatenate([a, b])
    pre = np.concatenate([b, a])
    val = np.concatenate([value, value])
    order = np.lexsort((pre, -val, post))
    post, pre, val = post[order], pre[order], val[order]
    first = np.searchsorted(post, np.arange(n))
    rank = np.arange(len(post)) - first[post]
    keep = rank < m
    out_pre = np.full((n, m), -1, dtype=np.int32)
    out_val = np.zeros((n, m), dtype=np.float64)
    out_pre[post[keep], rank[keep]] = pre[keep]
    out_val[post[keep], rank[keep]] = val[keep]
    return out_pre, out_val


def within_partner_reach(pairs: tuple[np.ndarray, np.ndarray, np.ndarray], cells: PlaceCells,
                         params: ModelParameters) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The pairs (lo, hi, value) that `explore.partner_reach` allows (all of them when it is 0)."""
    reach = params.explore.partner_reach
    return within_reach(*pairs, cells.positions, reach * cells.spacing) if reach > 0 else pairs


def within_reach(a: np.ndarray, b: np.ndarray, value: np.ndarray, positions: np.ndarray, reach: float):
    """The pairs whose place-field centres lie within `reach` of each other."""
    near = np.linalg.norm(positions[a].astype(np.float64) - positions[b], axis=1) <= reach
    return a[near], b[near], value[near]


def explored_weights(pre: np.ndarray, potential: np.ndarray, weight: float, exponent: float) -> np.ndarray:
    """[N, m] weights of the explored synapses: `weight` each (exponent 0, the paper), or in
    proportion to potential ** exponent with the mean of each cell's inputs `weight`, so a
    cell's total input is the same either way."""
    used = pre >= 0
    if exponent == 0:
        return np.where(used, weight, 0.0)
    share = np.where(used, np.maximum(potential, 0.0) ** exponent, 0.0)
    mean = share.sum(axis=1, keepdims=True) / np.maximum(used.sum(axis=1, keepdims=True), 1)
    return np.where(used & (mean > 0), weight * share / np.where(mean > 0, mean, 1.0), np.where(used, weight, 0.0))


def knn_connectivity(arena: Arena, cells: PlaceCells, m: int, chunk: int = 1 << 14) -> Exploration:
    """Shortcut: each cell's m nearest neighbours with a straight line of sight in free space.

    Candidates come from a k-d tree; each candidate segment is sampled every half raster cell
    (vectorised in chunks of cells) and dropped if a sample is not free (`Arena.free_at`). In a
    convex arena every segment is free: the m nearest are the inputs, with no test."""
    n = cells.count
    pos = cells.positions.astype(np.float64)
    if getattr(arena, "is_convex", False):
        _, idx = cKDTree(pos).query(pos, k=min(n, m + 1), workers=-1)
        pre = np.full((n, m), -1, dtype=np.int32)
        pre[:, :idx.shape[1] - 1] = idx[:, 1:]
        return Exploration(pre, (pre >= 0).astype(np.float64), None, 0, 0, 0.0)
    k = min(n, knn_candidates(m))
    _, idx = cKDTree(pos).query(pos, k=k, workers=-1)
    idx = idx[:, 1:]
    raster = arena.fine_raster
    pre = np.full((n, m), -1, dtype=np.int32)
    for start in range(0, n, chunk):
        rows = np.arange(start, min(n, start + chunk))
        a = pos[rows][:, None, :]
        b = pos[idx[rows]]
        samples = max(2, int(np.ceil(np.linalg.norm(b - a, axis=-1).max() / (0.5 * raster.cell))) + 1)
        visible = np.ones(b.shape[:2], dtype=bool)
        for t in np.linspace(0.0, 1.0, samples):
            visible &= arena.free_at(a + t * (b - a), raster)
        rank = np.cumsum(visible, axis=1) - 1
        keep = visible & (rank < m)
        r, c = np.nonzero(keep)
        pre[rows[r], rank[r, c]] = idx[rows[r], c]
    return Exploration(pre, (pre >= 0).astype(np.float64), None, 0, 0, 0.0)
