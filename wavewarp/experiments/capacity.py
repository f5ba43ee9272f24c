"""`wavewarp experiment capacity`: how many environments a network of N cells holds, past the
paper's two. For each cell count N and each k, a network stores k random environments (rooms and
mazes, `capacity_arenas`), a wave runs in each in turn, and its trials follow. Reported per
(N, k): navigation success, the median SVF angle error in the active environment, the SVF's
local coherence there and in the other environments, the crosstalk spikes of a wave, and the
waves' health problems (wavewarp/phases/health.py).

Each network has the parameters a scenario of k environments and N cells gets: the defaults for
one environment or for several (wavewarp/model/params.py; with several, the adaptation jump
follows the synapse slots and the wave's inhibition the crosstalk, so both follow k and N),
under the parameter tables of the experiment's scenario (default: two-environments, which has
only its cell count, replaced by N).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # the CLI lists experiments without starting Warp
    from .common import Study

DEFAULT_SCENARIO = "two-environments"
EXPLORES_SCENARIO = False
"""This experiment builds its own networks; the scenario gives their parameters only."""
SUCCESS_LINE = 0.9
"""The capacity of N cells: the most environments at which navigation success stays at least this."""


def add_arguments(p) -> None:
    p.add_argument("--cells", default="2000,4000,8000,16000",
                   help="comma-separated cell counts (default: 2000,4000,8000,16000)")
    p.add_argument("--environments", default="1..4", metavar="K",
                   help="environment counts: 1..K, or a comma-separated list (default: 1..4)")
    p.add_argument("--knn", action="store_true",
                   help='explore by the kNN shortcut (explore.connectivity = "knn"): much faster, for a quick table')


def parse_counts(text: str) -> list[int]:
    text = text.strip()
    if ".." in text:
        lo, hi = (int(v) for v in text.split("..", 1))
        return list(range(lo, hi + 1))
    return [int(v) for v in text.split(",") if v.strip()]


def check_arguments(args) -> None:
    try:
        args.cell_values = [int(v) for v in args.cells.split(",") if v.strip()]
        args.environment_values = parse_counts(args.environments)
    except ValueError:
        raise ValueError("--cells takes comma-separated integers, --environments 1..K or integers") from None
    if not args.cell_values or any(not 100 <= n <= 2_000_000 for n in args.cell_values):
        raise ValueError("--cells must be between 100 and 2000000")
    if not args.environment_values or any(not 1 <= k <= 32 for k in args.environment_values):
        raise ValueError("--environments must be between 1 and 32")


def scenario_of(study: Study, cells: int, k: int, knn: bool):
    """A scenario of k generated environments and `cells` cells, with the study scenario's own
    parameter tables."""
    import tomllib

    from ..model.params import GROUPS
    from ..world.scenario import scenario_from_data
    from .capacity_arenas import environment_tables

    own = tomllib.loads(study.scenario.text) if study.scenario.text else {}
    tables = {g: dict(own[g]) for g in GROUPS if isinstance(own.get(g), dict)}
    tables.setdefault("cells", {})["cell_count"] = cells
    if knn:
        tables.setdefault("explore", {})["connectivity"] = "knn"
    arenas = environment_tables(k, study.scenario.seed)  # the same arenas whatever --seed says
    return scenario_from_data({"name": f"capacity-{cells}-{k}", "seed": study.seed, "environments": arenas, **tables},
                              f"<capacity {cells} cells, {k}>")


def score_plan(plan) -> dict:
    """One environment's wave and trials: SVF angle error, coherences, crosstalk, success."""
    from ..reference.evaluation import score_path, score_wave
    from ..reference.geodesic import geodesic_field

    sc = plan.scenario
    field = geodesic_field(sc.arena, sc.target_positions)
    wave = score_wave(plan.cells.positions, plan.wave.first_spike_ms, plan.wave.spike_total, plan.svf, field,
                      3.0 * plan.cells.spacing)
    ratios = [score_path(sc.arena, o.trial.trajectory, sc.target_positions[o.trial.reached_target]).length_ratio
              for o in plan.trials if o.outcome == "reached"]
    others = [v for name, v in plan.svf_coherence.items() if name != plan.environment]
    return {
        "environment": plan.environment,
        "reached": sum(o.outcome == "reached" for o in plan.trials),
        "trials": len(plan.trials),
        "path_ratio_median": float(np.median(ratios)) if ratios else math.nan,
        "svf_angle_median_deg": wave.angle_median,
        "first_spike_r": wave.pearson_r,
        "coherence_own": plan.svf_coherence[plan.environment],
        "coherence_other": float(np.mean(others)) if others else math.nan,
        "crosstalk_spikes": plan.crosstalk_spikes,
        "fired_fraction": wave.fired_fraction,
        "outcomes": [o.outcome for o in plan.trials],
        "health": [p.kind for p in plan.health],
    }


def run(study: Study, args) -> dict:
    from ..planner import Planner
    from ..outputs.progress import Progress

    rows = []
    for cells in args.cell_values:
        for k in args.environment_values:
            sc = scenario_of(study, cells, k, args.knn)
            planner = Planner(sc, device=study.device, progress=Progress(enabled=not study.quiet))
            result = planner.run()
            plans = [score_plan(p) for p in result.plans]
            reached, trials = sum(p["reached"] for p in plans), sum(p["trials"] for p in plans)
            rows.append({
                "cells": cells, "environments": k, "synapse_slots": int(result.exploration.pre.shape[1]),
                "success": reached / max(1, trials),
                "svf_angle_median_deg": float(np.nanmedian([p["svf_angle_median_deg"] for p in plans])),
                "coherence_own": float(np.nanmean([p["coherence_own"] for p in plans])),
                "coherence_other": float(np.nanmean([p["coherence_other"] for p in plans])) if k > 1 else math.nan,
                "crosstalk_spikes": float(np.mean([p["crosstalk_spikes"] for p in plans])),
                "defaults": sc.defaults.name,
                "inhibition_gain": sc.params.wave.inhibition_gain,
                "per_environment": plans,
            })
            if not study.quiet:
                r = rows[-1]
                health = sorted({h for p in plans for h in p["health"]})
                print(f"capacity: {cells} cells, {k} environment(s): success {r['success']:.0%}, SVF angle "
                      f"{r['svf_angle_median_deg']:.1f} deg, coherence own {r['coherence_own']:.2f} other "
                      f"{r['coherence_other']:.2f}, crosstalk {r['crosstalk_spikes']:.0f} spikes"
                      + (f", waves: {', '.join(health)}" if health else ""), flush=True)
    return {
        "scenario": study.scenario.name,
        "partners": study.base.explore.partners,
        "cells": args.cell_values,
        "environments": args.environment_values,
        "connectivity": "knn" if args.knn else study.base.explore.connectivity,
        "success_line": SUCCESS_LINE,
        "capacity": capacity(rows),
        "rows": rows,
    }


def capacity(rows: list[dict]) -> dict[str, int]:
    """For each cell count, the largest k whose success, and that of every smaller k, is at
    least SUCCESS_LINE (0: not even one environment)."""
    out = {}
    for cells in sorted({r["cells"] for r in rows}):
        best = 0
        for r in sorted((r for r in rows if r["cells"] == cells), key=lambda r: r["environments"]):
            if r["success"] < SUCCESS_LINE:
                break
            best = r["environments"]
        out[str(cells)] = best
    return out


def summary(result: dict) -> str:
    return "capacity (environments with success >= 90 %): " + ", ".join(
        f"{n} cells: {k}" for n, k in result["capacity"].items())


def figure(result: dict, path: Path) -> None:
    """Navigation success against the number of environments, one line per cell count."""
    from ..outputs.drawing import pyplot, save

    plt = pyplot()
    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.6), constrained_layout=True)
    for cells in sorted({r["cells"] for r in result["rows"]}):
        rows = sorted((r for r in result["rows"] if r["cells"] == cells), key=lambda r: r["environments"])
        k = [r["environments"] for r in rows]
        a.plot(k, [r["success"] for r in rows], "o-", label=f"{cells} cells")
        b.plot(k, [r["svf_angle_median_deg"] for r in rows], "o-", label=f"{cells} cells")
    a.axhline(result["success_line"], color="0.6", lw=0.8, ls=":")
    a.set_ylim(-0.05, 1.05)
    a.set_xlabel("environments stored")
    a.set_ylabel("navigation success")
    a.set_title(f"capacity ({result['partners']}, {result['connectivity']})", fontsize=9)
    b.set_xlabel("environments stored")
    b.set_ylabel("median SVF angle error (deg)")
    b.set_title("SVF in the active environment", fontsize=9)
    a.legend(fontsize=7)
    save(fig, path)
