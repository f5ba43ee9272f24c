"""A map's cost image (`[arena] cost = "FILE"`): one grey pixel per map cell, placed as the map.

A pixel of grey value v (0-255; a colour pixel's mean, a 16-bit one scaled) has cost factor
1 + (F - 1) (255 - v) / 255: white is free ground, black the dearest, F = `[arena] cost_max`
(default: the largest factor the front can carry). The image must have the map's rows and
columns; its first row is the top of the map, as in the map file.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .arena import Raster
from .maps import read_image
from ..model.params import CostParameters
from ..model.ranges import ranges_of
from .validation import ScenarioError, finite_number

FACTOR = ranges_of(CostParameters)["factor"]


def grey_to_factor(grey: np.ndarray, max_factor: float) -> np.ndarray:
    """Cost factor of each grey value 0-255."""
    return 1.0 + (max_factor - 1.0) * (255.0 - np.asarray(grey, float)) / 255.0


def parse_cost_image(table: dict, arena, source: str, base: Path) -> tuple[Raster, str]:
    """The factors of the image that `table["cost"]` names (relative to `base`), as a raster over
    the map's cells, and the name as given."""
    name = table["cost"]
    if not isinstance(name, str) or not name.strip():
        raise ScenarioError(source, "arena.cost", "must name a cost image (a PGM or PNG, one pixel per map cell)")
    top = FACTOR.hi
    if "cost_max" in table:
        top = finite_number(table["cost_max"], "arena.cost_max", source)
        problem = FACTOR.problem(top)
        if problem:
            raise ScenarioError(source, "arena.cost_max", problem)
    path = Path(name) if Path(name).is_absolute() else base / name
    if not path.is_file():
        raise ScenarioError(source, "arena.cost", f"no such cost image: {path}")
    grey = read_image(path)
    if grey.shape != arena.grid.free.shape:
        h, w = arena.grid.free.shape
        raise ScenarioError(source, "arena.cost", f"the image is {grey.shape[0]} x {grey.shape[1]} pixels; the map "
                                                  f"has {h} rows of {w} cells")
    return cost_raster(grey_to_factor(grey, top), arena), name


def cost_raster(factors: np.ndarray, arena) -> Raster:
    """[H, W] factors in file order (first row on top) as a raster over the map's cells."""
    return Raster(np.ascontiguousarray(np.asarray(factors, float)[::-1]), arena.origin.copy(), arena.resolution)
