"""How much one environment's wave leaks into the others (paper Fig. 7): the SVF's local
coherence in a set of coordinates, and the wave's isolated spikes.

- local coherence: the mean, over cells with a non-zero vector, of the resultant length of the
  unit vectors of a cell and its 8 nearest neighbours (among those cells, in the coordinates
  given). A smooth field gives ~1; random directions give E|mean of 9 unit vectors| ~ 0.3. In
  the wave's own environment the Δw field points to the target; drawn at the centres of another
  environment the same synapse changes have no spatial order (Fig. 7B right).
- crosstalk spikes: spikes of the wave more than 5 spacings, in its own environment, from every
  spike of another cell within ±2 ms: solitary spikes away from the front (Fig. 7A left),
  driven by the other environments' synapses or by noise.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

NEIGHBOURS = 8
"""Neighbours of each cell in the local coherence, besides the cell itself."""
CROSSTALK_RADIUS = 5.0
"""A crosstalk spike has no spike of another cell within this many spacings..."""
CROSSTALK_WINDOW_MS = 2.0
"""...and within this many ms either side."""


def local_coherence(positions: np.ndarray, vectors: np.ndarray, neighbours: int = NEIGHBOURS) -> float:
    """Mean resultant length of the unit vectors of each cell and its nearest neighbours, over
    the cells with non-zero vectors (NaN if fewer than neighbours + 1 have one)."""
    length = np.linalg.norm(vectors, axis=1)
    keep = length > 0
    if keep.sum() < neighbours + 1:
        return float("nan")
    pos = np.asarray(positions, np.float64)[keep]
    unit = vectors[keep] / length[keep, None]
    _, idx = cKDTree(pos).query(pos, k=neighbours + 1)
    return float(np.linalg.norm(unit[idx].mean(axis=1), axis=1).mean())


def crosstalk_spikes(positions: np.ndarray, spike_cell: np.ndarray, spike_ms: np.ndarray, spacing: float,
                     radius: float = CROSSTALK_RADIUS, window_ms: float = CROSSTALK_WINDOW_MS) -> int:
    """Spikes with no spike of another cell within `radius` spacings and `window_ms`.

    Each spike's nearest spikes in the box of those half-widths (time and place scaled to 1) are
    checked for another cell inside the disc; only spikes whose k nearest all lie in the box
    without one ask for more (k x 4), so a front's spikes, which have neighbours at once, cost
    one vectorised query."""
    n = len(spike_cell)
    if n == 0:
        return 0
    r = radius * spacing
    cell = np.asarray(spike_cell)
    xy = np.asarray(positions, np.float64)[cell]
    ms = np.asarray(spike_ms, np.float64)
    scaled = np.column_stack([xy / r, ms / window_ms])
    tree = cKDTree(scaled)
    lone = np.ones(n, bool)
    pending = np.arange(n)
    k = 8
    while len(pending):
        k = min(k, n)
        # the bound is strict, and the window and the disc include their edges: query a hair
        # wider, then check both exactly
        _, idx = tree.query(scaled[pending], k=k, p=np.inf, distance_upper_bound=1.0 + 1e-9)
        idx = idx.reshape(len(pending), k)
        in_box = idx < n  # missing neighbours come back as index n
        nb = np.where(in_box, idx, 0)
        hit = (in_box & (cell[nb] != cell[pending, None])
               & (np.abs(ms[nb] - ms[pending, None]) <= window_ms)
               & (np.sum((xy[nb] - xy[pending, None]) ** 2, axis=2) <= r * r)).any(axis=1)
        lone[pending[hit]] = False
        if k == n:
            break
        pending = pending[~hit & in_box[:, -1]]  # k candidates, none a hit: there may be more
        k *= 4
    return int(lone.sum())
