"""Cost regions: ground that is dearer to cross, expressed as weaker synapses onto its cells.

The paper's outlook is that the front's travel time encodes a path's cost. Here a region of cost
factor c >= 1 (a polygon of a scenario's [[costs]], or a grey level of a map's cost image) scales
the weights of the synapses onto the place cells inside it by s(c), chosen so that the front
there runs at 1 / c of its speed on free ground: the first spike then comes at the cost-weighted
geodesic distance divided by the free-ground speed, and the SVF, still made by STDP from the
front's spikes, points along the cheapest path. s(c) inverts a measured table of front speed
against weight scale (`CostParameters.front_speed`, `wavewarp.phases.cost_calibration`). A synapse is
scaled by its target's factor, because a front enters a cell through the synapses onto it.

Costs are applied to the weights exploration made, never to exploration itself, so a network
explored once can be planned on under any costs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .arena import Raster, points_in_polygon
from ..errors import PlanningError


@dataclass(frozen=True, eq=False)
class CostRegion:
    polygon: np.ndarray
    """[K, 2] vertices, arena units."""
    factor: float
    """Cost per unit length inside, relative to free ground (>= 1)."""


@dataclass(frozen=True, eq=False)
class CostMap:
    """The cost factor of every point: the largest of the regions and the image that hold it, 1
    elsewhere."""

    regions: tuple[CostRegion, ...] = ()
    image: Raster | None = None
    """Cost factor per raster cell (a Raster whose `mask` holds factors, not booleans), or None."""
    image_source: str = ""
    """The cost image's file, as the scenario named it."""

    def __bool__(self) -> bool:
        return bool(self.regions) or self.image is not None

    def factor_at(self, points) -> np.ndarray:
        """[P] cost factor at each point."""
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        out = np.ones(len(pts))
        for r in self.regions:
            out = np.where(points_in_polygon(pts, r.polygon), np.maximum(out, r.factor), out)
        if self.image is not None:
            out = np.maximum(out, image_factor(self.image, pts))
        return out

    def path_cost(self, path, step: float | None = None) -> float:
        """Integral of the cost factor along a polyline, arena units: its length where all is free."""
        p = np.asarray(path, dtype=float)
        seg = np.diff(p, axis=0)
        length = np.linalg.norm(seg, axis=1)
        if not self or length.sum() == 0:
            return float(length.sum())
        step = step or length.sum() / 4000.0
        pieces = np.maximum(1, np.ceil(length / step).astype(int))
        k = np.repeat(np.arange(len(seg)), pieces)
        t = (np.arange(pieces.sum()) - np.repeat(np.cumsum(pieces) - pieces, pieces) + 0.5) / np.repeat(pieces, pieces)
        mid = p[k] + t[:, None] * seg[k]  # the midpoint of each piece
        return float(np.sum(self.factor_at(mid) * length[k] / pieces[k]))

    def as_dict(self) -> list[dict]:
        """The costs as summary.json holds them under `arena.costs`."""
        out: list[dict] = [{"polygon": r.polygon.tolist(), "factor": float(r.factor)} for r in self.regions]
        if self.image is not None:
            out.append({"image": self.image_source, "max_factor": float(self.image.mask.max())})
        return out


def image_factor(image: Raster, points: np.ndarray) -> np.ndarray:
    """The image's factor at each point (1 off the image)."""
    iy, ix = image.index(points)
    ny, nx = image.mask.shape
    inside = (ix >= 0) & (iy >= 0) & (ix < nx) & (iy < ny)
    out = np.ones(len(points))
    out[inside] = image.mask[iy[inside], ix[inside]]
    return out


@dataclass(frozen=True)
class SpeedTable:
    """Front speed on a uniform sheet against the scale of every weight, relative to scale 1."""

    scale: tuple[float, ...]
    """Weight scales, from 1 down to the weakest at which the front still reached every cell."""
    speed: tuple[float, ...]
    """v(scale) / v(1), falling with the scale."""

    @property
    def max_factor(self) -> float:
        """The dearest cost the front can express: 1 / the slowest speed in the table."""
        return 1.0 / self.speed[-1]

    def weight_scale(self, factor) -> np.ndarray:
        """s with v(s) / v(1) = 1 / factor, linear between the table's points in the factor."""
        f = np.asarray(factor, dtype=float)
        if np.any(f > self.max_factor * (1 + 1e-9)):
            raise PlanningError(f"a cost factor of {float(f.max()):.3g} needs a front slower than the weakest weights "
                                f"carry (the largest factor is {self.max_factor:.3g} with these parameters)")
        return np.interp(f, 1.0 / np.asarray(self.speed), np.asarray(self.scale))


def weight_scales(costs: CostMap, positions: np.ndarray, table: SpeedTable) -> np.ndarray:
    """[N] the scale of the synapses onto each cell."""
    return table.weight_scale(costs.factor_at(positions)) if costs else np.ones(len(positions))


def costed_weights(weights: np.ndarray, positions: np.ndarray, costs: CostMap, table: SpeedTable) -> np.ndarray:
    """[N, m] the explored weights with each cell's inputs scaled by its region's s(c)."""
    return (weights * weight_scales(costs, positions, table)[:, None]).astype(np.float32)
