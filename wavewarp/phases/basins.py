"""Several targets: which front reached each cell, and how fast fronts move.

Basins come from the spikes, not from geometry: a cell driven by target k's exciter during its
window belongs to k; any other cell takes the majority label of its causal inputs, the inputs
that fired before it within the active window of Eq. 3 (the ones that made it fire). Cells are
labelled in the order they fired, so labels follow the fronts as they spread.
"""

from __future__ import annotations

import numpy as np

from ..world.cells import PlaceCells
from ..errors import PlanningError
from .wave import WaveResult


def label_basins(pre: np.ndarray, wave: WaveResult, active_ms: float) -> np.ndarray:
    """[N] index of the target whose front reached each cell first; -1 where none did."""
    first = wave.first_spike_ms
    n = len(first)
    basin = np.full(n, -1, dtype=np.int64)
    for k, cells in enumerate(wave.source_cells):
        t = first[cells]
        on = wave.start_ms[k]
        driven = np.isfinite(t) & (t > on) & (t <= on + wave.exciter_ms + 1e-9)
        fresh = cells[driven & (basin[cells] < 0)]
        basin[fresh] = k
    fired = np.flatnonzero(np.isfinite(first))
    order = fired[np.argsort(first[fired], kind="stable")]
    targets = len(wave.source_cells)
    for j in order:
        if basin[j] >= 0:
            continue
        ins = pre[j][pre[j] >= 0]
        lag = first[j] - first[ins]
        causal = ins[(lag > 0) & (lag <= active_ms)]
        labels = basin[causal]
        labels = labels[labels >= 0]
        if len(labels):
            counts = np.bincount(labels, minlength=targets)
            best = np.flatnonzero(counts == counts.max())
            if len(best) > 1:  # a tie: the label whose inputs fired earliest on average
                mean_t = [first[causal[basin[causal] == b]].mean() for b in best]
                best = best[[int(np.argmin(mean_t))]]
            basin[j] = int(best[0])
    return basin


def front_speed(cells: PlaceCells, wave: WaveResult, source: int, visible: np.ndarray) -> float:
    """Speed of the front from `source`, arena units per ms: the slope of straight-line distance
    from the target against first-spike time, over cells in line of sight of the target
    (`visible`) between 3 and 25 spacings away."""
    first = wave.first_spike_ms
    centre = cells.positions[wave.source_cells[source]].mean(axis=0)
    d = np.linalg.norm(cells.positions - centre, axis=1)
    use = visible & np.isfinite(first) & (d > 3 * cells.spacing) & (d < 25 * cells.spacing)
    if use.sum() < 10 or np.ptp(first[use]) <= 0:
        raise PlanningError(f"cannot measure the front's speed: too few cells fired in line of sight of target "
                            f"{source} (more cells.cell_count, or fewer obstacles next to it)")
    slope = float(np.polyfit(first[use], d[use], 1)[0])
    if not np.isfinite(slope) or slope <= 0:
        raise PlanningError(f"cannot measure the front's speed from target {source}: the front did not spread")
    return slope


def reward_delays(rewards: np.ndarray, cost: float, speed: float, dt: float) -> np.ndarray:
    """Onset of each target's front, ms: (R_max - R_k) / (C v), rounded to whole steps."""
    if not (speed > 0 and cost > 0):
        raise PlanningError("reward delays need a positive front speed and reward cost")
    delay = (np.max(rewards) - np.asarray(rewards, float)) / (cost * speed)
    return np.round(delay / dt) * dt
