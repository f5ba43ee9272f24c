"""A path read off the synaptic vector field without spikes: a readout of what the wave learned.

From the start, each step goes a fixed fraction of a cell spacing along the inverse-distance
average of the unit SVF vectors (Eq. 9) of the k nearest place-field centres. A step that
would leave free space keeps only the component along the wall (x or y) that stays free; one
that cannot move at all, a field that vanishes (no cell near the point was changed by the
wave) or a path that stops making headway (a sink of the field) ends as 'stuck'. The path is
'reached' once within the goal radius of the target and 'timeout' after `max_length`.

This is not the agent: the agent moves by the spikes of its cells (Eq. 10-11), with inertia,
noise and adaptation. Comparing the two separates what the field holds from what the
spiking readout makes of it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from ..world.arena import Raster


@dataclass
class SvfPath:
    path: np.ndarray
    """[P, 2] points from the start, arena units."""
    outcome: str
    """'reached', 'stuck', 'timeout', or 'unreachable' (no cell near the start was reached by
    the wave)."""


class SvfFollower:
    """Follows one plan's SVF on a raster of free space."""

    def __init__(self, positions: np.ndarray, svf: np.ndarray, first_spike_ms: np.ndarray, free: Raster,
                 spacing: float, neighbours: int = 4, step: float = 0.25):
        """`neighbours` cells are averaged; a step is `step` cell spacings."""
        self.positions = np.asarray(positions, dtype=np.float64)
        norm = np.linalg.norm(svf, axis=1, keepdims=True)
        self.unit = np.where(norm > 0, svf / np.maximum(norm, 1e-300), 0.0)
        self.fired = np.isfinite(first_spike_ms)
        self.tree = cKDTree(self.positions)
        self.free = free
        self.k = min(neighbours, len(self.positions))
        self.step = step * spacing

    def heading(self, x: np.ndarray) -> np.ndarray:
        """Unit direction of the field at `x` (zero where it vanishes)."""
        d, i = self.tree.query(x, k=self.k)
        d, i = np.atleast_1d(d), np.atleast_1d(i)
        w = 1.0 / np.maximum(d, 1e-9 * self.step)
        v = (w[:, None] * self.unit[i]).sum(axis=0)
        n = np.linalg.norm(v)
        return v / n if n > 1e-9 * w.sum() else np.zeros(2)

    def follow(self, start, target, goal_radius: float, max_length: float) -> SvfPath:
        x = np.asarray(start, dtype=np.float64)
        target = np.asarray(target, dtype=np.float64)
        _, near = self.tree.query(x, k=self.k)
        if not self.fired[np.atleast_1d(near)].any():
            return SvfPath(x[None].copy(), "unreachable")
        points = [x]
        window = 200  # steps over which a path must make some headway
        for k in range(int(np.ceil(max_length / self.step))):
            if np.linalg.norm(x - target) <= goal_radius:
                return SvfPath(np.array(points), "reached")
            v = self.heading(x)
            moved = self._free_step(x, v * self.step)
            if moved is None:
                return SvfPath(np.array(points), "stuck")
            x = moved
            points.append(x)
            if k >= window and np.linalg.norm(x - points[-1 - window]) < 0.1 * window * self.step:
                return SvfPath(np.array(points), "stuck")
        return SvfPath(np.array(points), "reached" if np.linalg.norm(x - target) <= goal_radius else "timeout")

    def _free_step(self, x: np.ndarray, dx: np.ndarray) -> np.ndarray | None:
        """x + dx, or its component along a wall (x or y) where that stays free and moves,
        as the agent slides (kernels/navigation.py); None where neither moves."""
        for d in (dx, np.array([dx[0], 0.0]), np.array([0.0, dx[1]])):
            if np.abs(d).max() > 0.1 * self.step and self.free.is_free((x + d)[None])[0]:
                return x + d
        return None
