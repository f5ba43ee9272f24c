"""`wavewarp experiment refresh`: forgetting (Eq. 7's decay a < 0) against a timed refresh.

The paper's Discussion: short-lived weight changes avoid interference between goals, and a field
needed for longer "can be rapidly refreshed by initiating another wavefront from the same
targets". For each decay rate (`stdp.decay`, nA per ms: every weight relaxes at that rate
towards the one exploration made, while the wave runs and while the agent moves) the scenario's
starts navigate after one wave, without and with a new wave every `--refresh-every` ms
(`navigate.refresh_every`). Reported per (decay, refresh): success, the median and worst path
ratio (reached trials), the mean trial time, the waves sent, and how much of the field was left
at the end (the summed |w - w_explored|, over the same right after the first wave).
"""

from __future__ import annotations

import math
from pathlib import Path

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the CLI lists experiments without starting Warp
    from .common import Study

DEFAULT_SCENARIO = "t-maze"


def add_arguments(p) -> None:
    p.add_argument("--decays", default="0,-0.0001,-0.0003,-0.001",
                   help="Eq. 7's a, nA per ms, each <= 0 (default: 0,-0.0001,-0.0003,-0.001)")
    p.add_argument("--refresh-every", type=float, default=500.0,
                   help="ms between the refreshing waves (default: 500)")
    p.add_argument("--time-limit", type=float, default=8000.0, help="ms every trial may take, however far its start (navigate.time_per_spacing is 0; default: 8000)")


def check_arguments(args) -> None:
    from .noise import number_list

    args.decay_values = number_list(args.decays, "--decays", 0.0, lo=-1.0)
    if not 0 < args.refresh_every <= 600_000 or not 0 < args.time_limit <= 600_000:
        raise ValueError("--refresh-every and --time-limit must be in (0, 600000] ms")


def run(study: Study, args) -> dict:
    import numpy as np

    rows = []
    pl = study.planner
    for decay in args.decay_values:
        for refresh in (0.0, args.refresh_every):
            study.use(stdp={"decay": decay}, navigate={"time_limit": args.time_limit, "time_per_spacing": 0.0,
                                                        "refresh_every": refresh})
            study.wave()
            explored = pl.sheet.network.synapses.w_explored.numpy()
            field = float(np.abs(pl.sheet.network.synapses.w.numpy() - explored).sum())
            score = study.navigate()
            left = float(np.abs(pl.sheet.network.synapses.w.numpy() - explored).sum())
            trials = pl.changes
            rows.append({"decay": decay, "refresh_every_ms": refresh, "success": score.success,
                         "path_ratio_median": None if math.isnan(score.path_ratio_median) else score.path_ratio_median,
                         "path_ratio_worst": None if math.isnan(score.path_ratio_worst) else score.path_ratio_worst,
                         "refresh_waves": len(trials),
                         "refresh_wave_ms": float(np.mean([r.wave_ms for r in trials])) if trials else None,
                         "field_after_wave": field, "field_left_at_end": left,
                         "field_left_fraction": left / field if field > 0 else None})
    return {"scenario": study.scenario.name, "refresh_every_ms": args.refresh_every, "time_limit_ms": args.time_limit,
            "rows": rows}


def summary(result: dict) -> str:
    from .common import shown

    lines = []
    for r in result["rows"]:
        ratio, worst = shown(r["path_ratio_median"], ".3f"), shown(r["path_ratio_worst"], ".3f")
        refresh = f"refresh every {r['refresh_every_ms']:g} ms ({r['refresh_waves']} waves)" if r["refresh_every_ms"] \
            else "no refresh"
        lines.append(f"decay {r['decay']:g} nA/ms, {refresh}: success {r['success']:.2f}, path median {ratio}, "
                     f"worst {worst}")
    return "\n".join(lines)


def figure(result: dict, path: Path) -> None:
    from ..outputs.drawing import pyplot, save

    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(8, 3.2))
    for refresh, color, label in ((0.0, "#c0392b", "no refresh"),
                                  (result["refresh_every_ms"], "#1f4e9c", f"refresh every {result['refresh_every_ms']:g} ms")):
        rows = sorted((r for r in result["rows"] if r["refresh_every_ms"] == refresh), key=lambda r: -r["decay"])
        x = [-r["decay"] for r in rows]
        axes[0].plot(x, [r["success"] for r in rows], "o-", color=color, label=label)
        axes[1].plot(x, [math.nan if r["path_ratio_median"] is None else r["path_ratio_median"] for r in rows], "o-",
                     color=color, label=label)
    for ax, label in zip(axes, ("navigation success", "median path / geodesic")):
        ax.set_xlabel("decay rate |a| (nA / ms)")
        ax.set_ylabel(label)
        ax.set_xscale("symlog", linthresh=1e-4)
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    save(fig, path)
