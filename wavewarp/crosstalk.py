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
    """Spikes with no spike of another cell within `radius` spacings and `window_ms`."""
    if len(spike_cell) == 0:
        return 0
    r = radius * spacing
    xy = np.asarray(positions, np.float64)[spike_cell]
    # candidates in a box (Chebyshev distance 1 in scaled units), then the exact disc
    scaled = np.column_stack([xy / r, np.asarray(spike_ms, np.float64) / window_ms])
    near = cKDTree(scaled).query_ball_point(scaled, 1.0, p=np.inf)
    count = 0
    for s, others in enumerate(near):
        others = np.asarray(others)
        others = others[spike_cell[others] != spike_cell[s]]
        if not len(others) or not np.any(np.sum((xy[others] - xy[s]) ** 2, axis=1) <= r * r):
            count += 1
    return count
