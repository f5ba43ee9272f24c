"""`wavewarp experiment accuracy`: how close plans come to what the geometry allows, on the
built-in arenas and on generated ones (a spiral corridor, a room with pillars, a corridor maze):
per arena, summary.json's `accuracy` (first-spike r, SVF angle errors over the sheet and at
walls, path ratios), the same angles for Eq. 9 over the full weights, and each cell's error for
the figure (a map of the error, and the error against the distance to the nearest wall)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the CLI lists experiments without starting Warp
    from .common import Study

SEVERAL_SCENARIOS = True
"""The experiment runs on every scenario named (`wavewarp experiment accuracy A B C`)."""
DEFAULT_SCENARIO = ("t-maze", "two-bifurcation", "three-targets", "maze-small", "spiral", "pillars", "corridors")
WALL_BINS = (0.0, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 10.0)
"""Distance to the nearest wall, cell spacings: the bins of the error profile."""


def load_scenario(name: str):
    """A built-in or file scenario, or one of the generated arenas by its name."""
    from ..reference.generated_arenas import GENERATED, generated_scenario_text
    from ..world.scenario import ScenarioError, load_scenario as load, parse_scenario

    if name in GENERATED:
        return parse_scenario(generated_scenario_text(name), f"<generated {name}>")
    try:
        return load(name)
    except ScenarioError as e:
        raise ScenarioError(e.source, e.key, f"{e.problem}; generated arenas: {', '.join(GENERATED)}") from None


def add_arguments(p) -> None:
    p.add_argument("--set", action="append", default=[], metavar="GROUP.FIELD=VALUE",
                   help="change a parameter on every arena (repeatable), e.g. --set explore.partner_reach=3.2")


def check_arguments(args) -> None:
    """--set values parse as the scenario file's would (a bad one fails before any run)."""
    from ..world.scenario_tables import parse_set

    args.overrides = parse_set(args.set)


def with_overrides(scenario, overrides: dict):
    """The scenario with --set applied, checked as the scenario file's own values are."""
    import tomllib

    from ..world.scenario import base_of, scenario_from_data

    if not overrides:
        return scenario
    data = tomllib.loads(scenario.text)
    for group, values in overrides.items():
        table = data.setdefault(group, {})
        if not isinstance(table, dict):
            raise ValueError(f"--set {group}: not a parameter group")
        table.update(values)
    return scenario_from_data(data, scenario.source, scenario.text, base=base_of(scenario.source),
                              arena=scenario.arena if hasattr(scenario.arena, "grid") else None)


def arena_row(study: Study) -> dict:
    """One plan on the study's network, measured."""
    from ..reference.accuracy import WALL_BAND, measure_plan, svf_angles

    result = study.planner.plan()
    acc = measure_plan(result)
    h = study.cells.spacing
    positions = study.cells.positions.astype(np.float64)
    weights = svf_angles(acc.reference, positions, result.wave.svf_weights, h)
    at_wall = acc.wall_distance <= WALL_BAND * h
    ok = np.isfinite(weights)
    wall_h = acc.wall_distance / h
    profile = []
    for lo, hi in zip(WALL_BINS[:-1], WALL_BINS[1:]):
        pick = np.isfinite(acc.angle_deg) & (wall_h >= lo) & (wall_h < hi)
        profile.append({"from_h": lo, "to_h": hi, "cells": int(pick.sum()),
                        "median_deg": float(np.median(acc.angle_deg[pick])) if pick.any() else None})
    ratios = [r for r in acc.path_ratio if r is not None]
    return {
        "name": study.scenario.name,
        "cells": int(study.cells.count),
        "spacing": h,
        "arena": study.scenario.arena.as_dict(),
        "targets": study.scenario.target_positions.tolist(),
        "accuracy": acc.as_dict(),
        "reached": sum(o.outcome == "reached" for o in result.trials),
        "trials": len(result.trials),
        "path_ratio_worst": max(ratios) if ratios else None,
        "svf_weights_angle_median_deg": float(np.median(weights[ok])) if ok.any() else None,
        "svf_weights_angle_wall_median_deg": float(np.median(weights[ok & at_wall])) if (ok & at_wall).any() else None,
        "wall_profile": profile,
        "cell_x": np.round(positions[:, 0], 5).tolist(),
        "cell_y": np.round(positions[:, 1], 5).tolist(),
        "cell_angle_deg": [None if not np.isfinite(v) else round(float(v), 2) for v in acc.angle_deg],
        "cell_wall_h": np.round(wall_h, 3).tolist(),
        "run_seconds": dict(result.phase_seconds),
    }


def run(studies, args) -> dict:
    """`studies`: one Study per scenario, explored as it is reached."""
    rows = [arena_row(study) for study in studies]
    return {"overrides": getattr(args, "overrides", {}), "arenas": rows}


def summary(result: dict) -> str:
    lines = ["arena: r, SVF median / p90 / wall median (deg), full-weights median / wall, reached, worst path"]
    for a in result["arenas"]:
        acc = a["accuracy"]

        def f(v, spec):
            return "-" if v is None else format(v, spec)
        lines.append(f"{a['name']}: r {f(acc['first_spike_r'], '.4f')}, SVF {f(acc['svf_angle_median_deg'], '.1f')} / "
                     f"{f(acc['svf_angle_p90_deg'], '.1f')} / {f(acc['svf_angle_wall_median_deg'], '.1f')}, weights "
                     f"{f(a['svf_weights_angle_median_deg'], '.1f')} / "
                     f"{f(a['svf_weights_angle_wall_median_deg'], '.1f')}, "
                     f"reached {a['reached']}/{a['trials']}, worst path {f(a['path_ratio_worst'], '.3f')}")
    return "\n".join(lines)


def figure(result: dict, path: Path) -> None:
    """Per arena, the SVF angle error of each cell as a map, and the median error against the
    distance to the nearest wall (all arenas on one axis)."""
    from ..outputs.drawing import draw_arena, pyplot, save
    from ..outputs.run_dir import arena_from_summary

    plt = pyplot()
    arenas = result["arenas"]
    cols = min(4, len(arenas) + 1)
    rows = -(-(len(arenas) + 1) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.6 * cols, 3.0 * rows + 0.6), squeeze=False, layout="constrained")
    axes = axes.ravel()
    image = None
    for ax, a in zip(axes, arenas):
        draw_arena(ax, arena_from_summary(a))
        err = np.array([np.nan if v is None else v for v in a["cell_angle_deg"]], float)
        ok = np.isfinite(err)
        image = ax.scatter(np.asarray(a["cell_x"])[ok], np.asarray(a["cell_y"])[ok], c=np.clip(err[ok], 0, 60), s=3,
                           cmap="magma_r", vmin=0, vmax=60, zorder=2)
        ax.scatter(*np.atleast_2d(a["targets"]).T, s=60, facecolors="none", edgecolors="#00c8e6", lw=1.5, zorder=3)
        acc = a["accuracy"]
        ax.set_title(f"{a['name']}: median {acc['svf_angle_median_deg']:.1f}°, walls "
                     f"{acc['svf_angle_wall_median_deg']:.1f}°", fontsize=8)
    ax = axes[len(arenas)]
    for a in arenas:
        centre = [0.5 * (b["from_h"] + b["to_h"]) for b in a["wall_profile"] if b["median_deg"] is not None]
        value = [b["median_deg"] for b in a["wall_profile"] if b["median_deg"] is not None]
        ax.plot(centre, value, "o-", ms=3, lw=1, label=a["name"])
    ax.set_xlabel("distance to the nearest wall (cell spacings)", fontsize=8)
    ax.set_ylabel("median SVF angle error (deg)", fontsize=8)
    ax.legend(fontsize=6)
    ax.tick_params(labelsize=7)
    for extra in axes[len(arenas) + 1:]:
        extra.axis("off")
    if image is not None:
        bar = fig.colorbar(image, ax=list(axes), location="bottom", shrink=0.4, aspect=40)
        bar.set_label("SVF angle error (deg)", fontsize=8)
        bar.ax.tick_params(labelsize=7)
    save(fig, path)
