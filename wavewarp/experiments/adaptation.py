"""`wavewarp experiment adaptation`: what the adaptation choices that go beyond the paper buy:
the jump i_Ca scaled by 1/15 while exploring and navigating (against the full jump), and a
rested sheet at the start of navigation (against the wave's adaptation carried into it)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the CLI lists experiments without starting Warp
    from .common import Study

DEFAULT_SCENARIO = "t-maze"


def add_arguments(p) -> None:
    pass


def check_arguments(args) -> None:
    pass


def partner_distance(study: Study) -> float:
    """Mean distance from a cell to its explored partners, cell spacings: the graph's reach."""
    pre = study.planner.exploration.pre
    pos = study.cells.positions
    post = np.repeat(np.arange(len(pre)), pre.shape[1]).reshape(pre.shape)
    ok = pre >= 0
    return float(np.linalg.norm(pos[pre[ok]] - pos[post[ok]], axis=1).mean() / study.cells.spacing)


def _row(study: Study, name: str, **groups) -> dict:
    study.use(**groups)
    result = study.wave()
    score = study.wave_score(result)
    nav = study.navigate()
    return {"condition": name, "svf_angle_median_deg": score.angle_median, "success": nav.success,
            "path_ratio_median": nav.path_ratio_median, "path_ratio_worst": nav.path_ratio_worst,
            "partner_distance_spacings": partner_distance(study),
            "explore_spikes": int(study.planner.exploration.spike_count)}


def run(study: Study, args) -> dict:
    from .common import Study

    rows = [
        _row(study, "defaults"),
        _row(study, "navigate_unscaled", navigate={"adaptation_scale": 1.0}),
        _row(study, "carry_wave_adaptation", navigate={"carry_adaptation": True}),
    ]
    unscaled = dataclasses.replace(study.scenario, params=study.base.replace(explore={"adaptation_scale": 1.0}))
    rows.append(_row(Study(unscaled, device=study.planner.device, seed=study.planner.seed, quiet=args.quiet),
                     "explore_unscaled"))
    return {"scenario": study.scenario.name, "adaptation_scale": {"explore": study.base.explore.adaptation_scale,
                                                                  "navigate": study.base.navigate.adaptation_scale},
            "rows": rows}


def summary(result: dict) -> str:
    return "\n".join(f"{r['condition']}: success {r['success']:.2f}, SVF median {r['svf_angle_median_deg']:.1f} deg, "
                     f"worst path {r['path_ratio_worst']:.3f}, partners at {r['partner_distance_spacings']:.2f} h"
                     for r in result["rows"])


def figure(result: dict, path: Path) -> None:
    from ..outputs.drawing import pyplot, save

    plt = pyplot()
    rows = result["rows"]
    names = [r["condition"].replace("_", "\n") for r in rows]
    fig, axes = plt.subplots(1, 3, figsize=(10, 3))
    for ax, key, label in zip(axes, ("success", "path_ratio_worst", "svf_angle_median_deg"),
                              ("navigation success", "worst path / geodesic", "SVF median angle error (deg)")):
        ax.bar(range(len(rows)), [r[key] for r in rows], color="#1f4e9c")
        ax.set_xticks(range(len(rows)), names, fontsize=7)
        ax.set_ylabel(label)
    fig.tight_layout()
    save(fig, path)
