"""What the experiments share: one explored network, variants of its parameters, and the
scores each experiment reports (wave diagnostics, navigation success, SVF error, path ratio)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..reference.evaluation import score_path, score_wave
from ..reference.geodesic import GeodesicField, geodesic_field
from ..planner import Planner
from ..outputs.progress import Progress
from ..outputs.run_dir import json_bytes
from ..world.scenario import Scenario


class Study:
    """A scenario explored once; every trial of an experiment plans on it with some parameters."""

    def __init__(self, scenario: Scenario, device: str = "cpu", seed: int | None = None, quiet: bool = False,
                 explore: bool = True):
        """`explore=False`: an experiment that builds its own networks from the scenario's
        parameters (no planner)."""
        self.scenario = scenario
        self.base = scenario.params
        self.device = device
        self.seed = scenario.seed if seed is None else int(seed)
        self.quiet = quiet
        self._fields: dict[int, GeodesicField] = {}
        if not explore:
            return
        self.planner = Planner(scenario, device=device, seed=seed, progress=Progress(enabled=not quiet))
        self.planner.explore()
        self.cells = self.planner.cells

    def use(self, **groups: dict) -> None:
        """Plan with the base parameters changed as ModelParameters.replace(**groups) would."""
        self.planner.set_parameters(self.base.replace(**groups))

    def field(self, target: int | None = None) -> GeodesicField:
        """Geodesic distance from one target (None: the nearest of all)."""
        key = -1 if target is None else target
        if key not in self._fields:
            targets = self.scenario.target_positions
            self._fields[key] = geodesic_field(self.scenario.arena, targets if target is None else targets[target:target + 1])
        return self._fields[key]

    def wave(self, noise_key: int = 0):
        """One wave from the scenario's targets, with every spike kept (`spike_cell`,
        `spike_ms`) and its front diagnosed (`self.planner.front`)."""
        return self.planner.wave(noise_key=noise_key)

    def navigate(self) -> "NavigationScore":
        trials = self.planner.navigate()
        return score_navigation(self, trials)

    def wave_score(self, result):
        return score_wave(self.cells.positions, result.first_spike_ms, result.spike_total, result.svf,
                          self.field(), 3.0 * self.cells.spacing)


def front_report(study: Study, result) -> dict:
    """The front diagnostics of the latest wave, as summary.json's `wave` reports them."""
    front = study.planner.front
    return {"extra_sources": front.extra_sources, "extinct_cells": int(front.extinct.sum()),
            "multiple_spike_cells": result.multiple_spike_cells, "fired_fraction": result.fired_fraction}


@dataclass
class NavigationScore:
    success: float
    """Fraction of the starts whose trial reached a target."""
    path_ratio_median: float
    path_ratio_worst: float
    """Trajectory length over the geodesic from start to the target reached (reached trials)."""


def score_navigation(study: Study, trials) -> NavigationScore:
    targets = study.scenario.target_positions
    ratios = [score_path(study.scenario.arena, o.trial.trajectory, targets[o.trial.reached_target],
                         study.field(o.trial.reached_target)).length_ratio
              for o in trials if o.outcome == "reached"]
    return NavigationScore(success=sum(o.outcome == "reached" for o in trials) / max(1, len(trials)),
                           path_ratio_median=float(np.median(ratios)) if ratios else math.nan,
                           path_ratio_worst=float(max(ratios)) if ratios else math.nan)


def rate_profile(times_ms: np.ndarray, bin_ms: float, duration_ms: float) -> np.ndarray:
    """Spikes per bin from 0 to `duration_ms` (the population rate profile of Fig. 6)."""
    from ..model.spikes import binned_spikes

    return binned_spikes(times_ms, bin_ms, duration_ms)[1].astype(float)


def variability(profiles: np.ndarray) -> float:
    """1 - the mean pairwise Pearson correlation of the trials' rate profiles: 0 when every
    trial has the same profile, ~1 when they are unrelated."""
    k = len(profiles)
    if k < 2:
        return math.nan
    c = np.corrcoef(profiles)
    return float(1.0 - c[np.triu_indices(k, 1)].mean())


def shown(value, spec: str) -> str:
    """`value` formatted by `spec`, or "-" where it is None (not measured): a summary's cell."""
    return "-" if value is None else format(value, spec)


def write_json(out: Path, name: str, payload: dict) -> Path:
    out.mkdir(parents=True, exist_ok=True)
    path = out / name
    tmp = path.with_suffix(".json.tmp")
    tmp.write_bytes(json_bytes(payload, indent=2))
    tmp.replace(path)
    return path
