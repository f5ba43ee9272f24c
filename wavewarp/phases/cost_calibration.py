"""The front's speed against the strength of its synapses: what cost regions are calibrated by.

A band across an open room (15 cell spacings wide, the room explored as any scenario is) has the
weights of the synapses onto its cells scaled by s; a wave from a target beside it crosses it.
The front's speed in the band is the slope of x against first-spike time over the band's middle
(its edges, where the front adjusts, left out), relative to the same slope at s = 1. Weaker
synapses bring each cell to threshold later, so the front slows, until too few active inputs
reach threshold before they expire and the front dies. A front is weakest where it starts from
a point inside a costly region (a target there), so survival is tested on the whole room scaled
by s, a wave from its target: the table stops at the weakest scale at which every seed's front,
with the wave's noise off (noise only helps a weak front), still reached every cell the unscaled
front reached. (A band fed by a strong front from outside survives weaker scales.)

The default parameters' table lives in `params.CostParameters.front_speed`; `speed_table`
measures it anew for a scenario that changes what the front depends on. A measurement runs the
phases on planners its caller makes (`make_planner`, the planner's own class), so this module
needs nothing above the phases.
"""

from __future__ import annotations

import dataclasses
from functools import lru_cache

import numpy as np

from ..world.cost import SpeedTable
from ..errors import PlanningError
from ..model.params import CostParameters, ModelParameters

SCALES = (1.0, 0.9, 0.8, 0.7, 0.6, 0.55, 0.5, 0.45, 0.4, 0.35, 0.3)
"""Weight scales tried, strongest first."""
SEEDS = (1, 2, 3)
CELLS = 1000
"""Place cells of the calibration room: 40 x 25 spacings, room for the front to settle."""
SURVIVAL = 0.999
"""Fraction of the unscaled front's cells a scaled front must reach."""
ROOM = """name = "front-speed calibration"
seed = 1
[arena]
free = [[[0.0, 0.0], [1.6, 0.0], [1.6, 1.0], [0.0, 1.0]]]
[[targets]]
position = [1.45, 0.5]
[[starts]]
position = [0.15, 0.5]
"""
BAND = (0.45, 1.05)
"""x range of the band whose synapses are scaled, arena units (15 spacings at 1000 cells)."""
WINDOW = (0.55, 0.95, 0.25)
"""x range and half-height about y = 0.5 of the cells whose first spikes give the speed."""


def front_params(params: ModelParameters) -> ModelParameters:
    """The parameters the front's relative speed depends on (navigation's and the cell count
    set to their defaults)."""
    d = ModelParameters()
    return dataclasses.replace(params, navigate=d.navigate,
                               cells=dataclasses.replace(params.cells, cell_count=d.cells.cell_count,
                                                         per_map_cell=d.cells.per_map_cell))


def speed_table(params: ModelParameters, device: str = "cpu", make_planner=None) -> SpeedTable:
    """The table for `params`: the stored one at the default parameters, else measured on
    planners from `make_planner` (see `measure`; once per parameter set in a process)."""
    key = front_params(params)
    if key == ModelParameters():
        stored = CostParameters().front_speed
        return SpeedTable(tuple(s for s, _ in stored), tuple(v for _, v in stored))
    if make_planner is None:
        raise ValueError("these parameters change the front's speed: measuring it needs make_planner")
    return _measured(key, device, make_planner)


@lru_cache(maxsize=8)
def _measured(params: ModelParameters, device: str, make_planner) -> SpeedTable:
    return measure(params, device=device, make_planner=make_planner).table()


@dataclasses.dataclass
class Calibration:
    scales: tuple[float, ...]
    speed: np.ndarray
    """[seeds, scales] front speed relative to scale 1, with the parameters' own wave noise."""
    reached: np.ndarray
    """[seeds, scales] fraction of the unscaled front's cells reached with the wave's noise off."""

    def table(self) -> SpeedTable:
        ok = (self.reached >= SURVIVAL).all(axis=0) & np.isfinite(self.speed).all(axis=0)
        last = int(np.argmin(ok)) if not ok.all() else len(ok)
        if last < 2:
            raise PlanningError("the front does not survive weakened synapses with these parameters: no cost can "
                                "be expressed")
        mean = np.minimum.accumulate(self.speed[:, :last].mean(axis=0))  # monotone, as the model is
        return SpeedTable(tuple(float(s) for s in self.scales[:last]), tuple(float(v) for v in mean))


def measure(params: ModelParameters, scales=SCALES, seeds=SEEDS, device: str = "cpu", *,
            make_planner) -> Calibration:
    """Front speed in the band and survival on the whole room at each weight scale, for each
    seed; scales after the first at which some front died are not tried. `make_planner(scenario,
    device=, seed=)` makes the planner of a seed (`wavewarp.planner.Planner`): its `explore()`,
    `wave()`, `set_parameters()`, `cells` and `sheet` are what is used."""
    from ..world.scenario import parse_scenario

    sc = dataclasses.replace(parse_scenario(ROOM, "<front-speed calibration>"),
                             params=params.replace(cells={"cell_count": CELLS, "per_map_cell": 0.0}))
    quiet = sc.params.replace(wave={"noise": False})
    speed = np.full((len(seeds), len(scales)), np.nan)
    reached = np.zeros((len(seeds), len(scales)))
    planners = []
    for seed in seeds:
        planners.append(make_planner(sc, device=device, seed=seed))
        planners[-1].explore()
    bases = [p.sheet.weights() for p in planners]
    for j, s in enumerate(scales):
        for i, planner in enumerate(planners):
            x, y = planner.cells.positions.T
            planner.sheet.network.set_explored_weights(bases[i] * s)
            planner.set_parameters(quiet)
            reached[i, j] = planner.wave().fired_fraction
            band = (x >= BAND[0]) & (x < BAND[1])
            planner.sheet.network.set_explored_weights(bases[i] * np.where(band, s, 1.0)[:, None])
            planner.set_parameters(sc.params)
            t = planner.wave().first_spike_ms
            window = (x >= WINDOW[0]) & (x < WINDOW[1]) & (np.abs(y - 0.5) < WINDOW[2]) & np.isfinite(t)
            if window.sum() >= 10:
                speed[i, j] = -1.0 / np.polyfit(x[window], t[window], 1)[0]  # the front runs towards -x
        reached[:, j] /= reached[:, 0]
        if not (reached[:, j] >= SURVIVAL).all():
            break
    speed /= speed[:, :1]
    return Calibration(tuple(scales), speed, reached)
