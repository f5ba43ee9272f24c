"""Replanning when the world changes (beyond the paper): what a new obstacle does to the sheet.

No new exploration runs. At a change:
- the cells whose place-field centres lie inside an obstacle added since exploration are
  silenced (`Network.silence_cells`: held at reset, they never fire);
- the synapses whose straight segment, from the presynaptic cell's centre to the postsynaptic
  one's, meets such an obstacle are taken out (`Network.disable_synapses`: no current, no STDP);
- the agent's free space is the changed world's, with every raster cell that an added polygon
  touches blocked, so no agent position lies inside it; an agent that stands inside one when it
  appears is moved to the nearest free cell.
A removed obstacle gives its cells and synapses back if it was added by a change. An obstacle of
the arena itself that is removed frees space that exploration never saw: no place cell lies
there and no synapse crosses it, so the agent may stand there but no wave reaches it, and plans
keep going round (`wavewarp.world.changes.World`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import warp as wp

from .. import kernels as K
from ..world.arena import Raster, points_in_polygon
from ..world.changes import World, WorldChange, touches


def silenced_cells(positions: np.ndarray, polygons: list[np.ndarray]) -> np.ndarray:
    """[N] True where a cell's centre lies inside one of `polygons`."""
    out = np.zeros(len(positions), bool)
    for p in polygons:
        out |= points_in_polygon(np.asarray(positions, float), p)
    return out


def _orient(ax, ay, bx, by, cx, cy):
    return np.sign((bx - ax) * (cy - ay) - (by - ay) * (cx - ax))


def segments_meet_polygon(a: np.ndarray, b: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """[S] whether each segment a[k]-b[k] meets `polygon`: an end inside it, or an edge crossed
    or touched."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    out = points_in_polygon(a, polygon) | points_in_polygon(b, polygon)
    for p, q in zip(polygon, np.roll(polygon, -1, axis=0)):
        o1 = _orient(a[:, 0], a[:, 1], b[:, 0], b[:, 1], p[0], p[1])
        o2 = _orient(a[:, 0], a[:, 1], b[:, 0], b[:, 1], q[0], q[1])
        o3 = _orient(p[0], p[1], q[0], q[1], a[:, 0], a[:, 1])
        o4 = _orient(p[0], p[1], q[0], q[1], b[:, 0], b[:, 1])
        out |= (o1 != o2) & (o3 != o4)
    return out


def crossing_synapses(positions: np.ndarray, pre: np.ndarray, polygons: list[np.ndarray]) -> np.ndarray:
    """[N, m] True where synapse pre[j, k] -> j has a straight segment that meets one of `polygons`."""
    n, m = pre.shape
    out = np.zeros((n, m), bool)
    rows, cols = np.nonzero(pre >= 0)
    if not len(rows) or not polygons:
        return out
    pos = np.asarray(positions, float)
    a, b = pos[pre[rows, cols]], pos[rows]
    hit = np.zeros(len(rows), bool)
    for p in polygons:
        lo, hi = p.min(axis=0), p.max(axis=0)
        near = ~((np.maximum(a[:, 0], b[:, 0]) < lo[0]) | (np.minimum(a[:, 0], b[:, 0]) > hi[0]) |
                 (np.maximum(a[:, 1], b[:, 1]) < lo[1]) | (np.minimum(a[:, 1], b[:, 1]) > hi[1]))
        k = np.flatnonzero(near & ~hit)
        hit[k] = segments_meet_polygon(a[k], b[k], p)
    out[rows[hit], cols[hit]] = True
    return out


def agent_raster(world: World, cell: float) -> Raster:
    """Where the agent may stand in `world`: its arena's raster of `cell`, with every raster cell
    that an added polygon touches blocked."""
    r = world.arena().raster(cell)
    if not world.polygons:
        return r
    centers = r.centers().reshape(-1, 2)
    mask = r.mask.reshape(-1).copy()
    for p in world.polygons:
        mask &= ~touches(p, centers, 0.5 * r.cell)
    return Raster(mask.reshape(r.mask.shape), r.origin, r.cell)


def free_space(raster: Raster, device) -> K.FreeSpace:
    """The agent's raster as the kernels read it."""
    with wp.ScopedDevice(device):
        space = K.FreeSpace()
        space.free = wp.array(raster.mask.astype(np.uint8), dtype=wp.uint8)
        space.origin = wp.vec2(*np.asarray(raster.origin, np.float32))
        space.inv_cell = 1.0 / raster.cell
    return space


def nearest_free(raster: Raster, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(points, moved): each point that is not free on `raster` moved to the nearest free cell's
    centre."""
    from scipy import ndimage

    pts = np.array(points, np.float64, copy=True)
    free = raster.is_free(pts)
    if free.all() or not raster.mask.any():
        return pts, ~free
    _, (iy, ix) = ndimage.distance_transform_edt(~raster.mask, return_indices=True)
    gy, gx = raster.index(pts[~free])
    gy = np.clip(gy, 0, raster.mask.shape[0] - 1)
    gx = np.clip(gx, 0, raster.mask.shape[1] - 1)
    cy, cx = iy[gy, gx], ix[gy, gx]
    pts[~free] = raster.origin + (np.stack([cx, cy], axis=1) + 0.5) * raster.cell
    return pts, ~free


def install_world(network, positions: np.ndarray, pre: np.ndarray, world: World) -> tuple[int, int]:
    """Silence the cells and disable the synapses of `world`'s added obstacles (and give back
    those of removed ones); returns (silenced cells, disabled synapses)."""
    polygons = world.polygons
    silent = silenced_cells(positions, polygons)
    crossing = crossing_synapses(positions, pre, polygons)
    network.silence_cells(silent if silent.any() else None)
    network.disable_synapses(crossing if crossing.any() else None)
    return int(silent.sum()), int(crossing.sum())


@dataclass
class AgentAtChange:
    """One trial when the world changed."""

    position: list[float]
    """Where the agent stood (after any displacement out of a new obstacle), arena units."""
    finished: bool
    """The trial had ended before the change."""
    displaced: float = 0.0
    """How far the change moved the agent out of a new obstacle, arena units (0: it was free)."""
    sample: int = 0
    """Index into the trial's trajectory of its first point after the change."""
    geodesic: float | None = None
    """The exact geodesic from `position` to the nearest target in the changed world (None:
    unreachable there, or the trial had ended)."""


@dataclass
class ChangeReport:
    """What one change did, and the wave that followed it."""

    change: WorldChange | None
    """None: a timed refresh (a wave from the same targets, the world as it was)."""
    time_ms: float
    """Model time of navigation at the change, ms."""
    step: int = 0
    """The sheet's step when the change came (the new wave's first step)."""
    silenced_cells: int = 0
    disabled_synapses: int = 0
    wave_ms: float = 0.0
    """Model time of the new wave, ms (its steps times dt)."""
    wave_front_ms: float = 0.0
    """From the exciters' onset to the last cell's first spike, ms."""
    wave_seconds: float = 0.0
    """Wall time of the new wave with its SVF, s."""
    wave_fired_fraction: float = 0.0
    world_seconds: float = 0.0
    """Wall time of setting the sheet and the agents' free space up for the change, s."""
    agents: list[AgentAtChange] = field(default_factory=list)
    """One per trial of the batch, in its order."""
    trials: list[int] = field(default_factory=list)
    """The start index of each of `agents`."""
    wave_result: object = None
    """The new wave's WaveResult (its first spikes and SVF)."""
    reference: object = None
    """The exact geodesic of the world after the change (`reference.accuracy.exact_geodesic`;
    set by `Replanning.measure`): each trial's path ratio is measured in the world it was in."""

    def as_dict(self) -> dict:
        c = {"kind": "refresh", "name": None, "polygon": None} if self.change is None else self.change.as_dict()
        return {**c, "time_ms": self.time_ms, "step": self.step, "silenced_cells": self.silenced_cells,
                "disabled_synapses": self.disabled_synapses,
                "setup_s": self.world_seconds,
                "wave": {"model_ms": self.wave_ms, "front_ms": self.wave_front_ms, "wall_s": self.wave_seconds,
                         "fired_fraction": self.wave_fired_fraction},
                "agents": [{"trial": k, "position": a.position, "finished": a.finished, "displaced": a.displaced,
                            "geodesic": a.geodesic} for k, a in zip(self.trials, self.agents)]}
