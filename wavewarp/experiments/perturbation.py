"""`wavewarp experiment perturbation`: anti- against pro-STDP under pushes and noise.

The paper's Discussion: anti-STDP's field lines converge towards the source, so noise and
external forces are attenuated while following; pro-STDP's field, followed with reversed motor
commands (`wave.stdp_sign = "pro"`), diverges, so errors grow. For each sign one wave makes the
field; the starts then navigate, each `--repeats` times with trial keys of its own, under pushes
of each amplitude (Eq. 11's F_ext: `navigate.push_*`, a direction drawn per trial and push from
the seed) and each level of background noise during navigation. Reported per (sign, noise,
amplitude): success, the median path ratio (path over the geodesic, reached trials), and the
distance from the unperturbed path (the mean distance of a trajectory's points from the same
start's trajectory without push or noise, in cell spacings). `halving` gives, per noise level,
the smallest amplitude at which pro's success fell to half its unpushed success or less, and
anti's success there.
"""

from __future__ import annotations

import math
from pathlib import Path

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the CLI lists experiments without starting Warp
    from .common import Study

DEFAULT_SCENARIO = "t-maze"
SIGNS = ("anti", "pro")


def add_arguments(p) -> None:
    p.add_argument("--amplitudes", default="0,0.0005,0.001,0.002,0.004",
                   help="push amplitudes, cell spacings per ms^2 (default: 0,0.0005,0.001,0.002,0.004)")
    p.add_argument("--noise-levels", default="0,1.75",
                   help="sd of the background noise while navigating, nA (default: 0,1.75; the wave keeps the "
                        "scenario's)")
    p.add_argument("--repeats", type=int, default=2, help="trials per start and condition (default: 2)")
    p.add_argument("--push-every", type=float, default=400.0, help="ms from one push to the next (default: 400)")
    p.add_argument("--push-duration", type=float, default=20.0, help="ms a push lasts (default: 20)")
    p.add_argument("--time-limit", type=float, default=8000.0, help="ms every trial may take, however far its start (navigate.time_per_spacing is 0; default: 8000)")


def check_arguments(args) -> None:
    from .noise import number_list

    args.amplitude_values = number_list(args.amplitudes, "--amplitudes", 1.0)
    args.noise_values = number_list(args.noise_levels, "--noise-levels", 100.0)
    if not 1 <= args.repeats <= 100:
        raise ValueError("--repeats must be between 1 and 100")
    if not args.push_duration > 0 or args.push_every < 0 or not 0 < args.time_limit <= 600_000:
        raise ValueError("--push-duration must be positive, --push-every not negative, --time-limit in (0, 600000]")


def path_distance(trajectory, reference) -> float:
    """Mean distance of the points of `trajectory` from the polyline `reference`."""
    import numpy as np

    from ..world.changes import segment_distance

    ref = np.asarray(reference, float)
    if len(ref) < 2:
        ref = np.vstack([ref, ref])
    return float(segment_distance(np.asarray(trajectory, float), ref[:-1], ref[1:]).mean())


def _trials(study: Study, repeats: int):
    """Every start `repeats` times, with noise and push keys of their own."""
    import numpy as np

    from ..phases.navigate import navigate

    pl = study.planner
    starts = [np.asarray(s, float) for s in study.scenario.starts]
    reached = [k for k, s in enumerate(starts) if pl.start_reached_by_wave(s)]
    runs = [(k, r) for r in range(repeats) for k in reached]
    ran = navigate(pl.sheet, pl.scenario.arena, pl.cells, study.scenario.target_positions, pl.params,
                   [starts[k] for k, _ in runs], keys=[k + 1000 * r for k, r in runs])
    return runs, ran.trials, len(starts) * repeats


def run(study: Study, args) -> dict:
    import numpy as np

    from ..reference.evaluation import score_path

    h = study.cells.spacing
    targets = study.scenario.target_positions
    rows = []
    for sign in SIGNS:
        wave = {"stdp_sign": sign}
        nav = {"time_limit": args.time_limit, "time_per_spacing": 0.0, "push_every": args.push_every, "push_duration": args.push_duration,
               "push_at": min(args.push_every or 300.0, 300.0)}
        study.use(wave=wave, navigate=nav)
        study.wave()
        study.use(wave=wave, navigate={**nav, "noise": False})
        runs, trials, total = _trials(study, 1)
        reference = {k: t.trajectory for (k, _), t in zip(runs, trials)}
        for level in args.noise_values:
            for amplitude in args.amplitude_values:
                study.use(wave=wave, neuron={"noise_std": level},
                          navigate={**nav, "noise": level > 0, "push_amplitude": amplitude})
                runs, trials, total = _trials(study, args.repeats)
                ok = [t for t in trials if t.reached_target is not None]
                ratios = [score_path(study.scenario.arena, t.trajectory, targets[t.reached_target],
                                     study.field(t.reached_target)).length_ratio for t in ok]
                apart = [path_distance(t.trajectory, reference[k]) / h for (k, _), t in zip(runs, trials)]
                rows.append({"sign": sign, "noise_std": level, "push_amplitude": amplitude,
                             "trials": total, "success": len(ok) / max(1, total),
                             "path_ratio_median": float(np.median(ratios)) if ratios else None,
                             "path_ratio_worst": float(max(ratios)) if ratios else None,
                             "distance_from_unperturbed": float(np.mean(apart)) if apart else None,
                             "distance_from_unperturbed_max": float(max(apart)) if apart else None})
    return {"scenario": study.scenario.name, "cell_spacing": h, "push_every_ms": args.push_every,
            "push_duration_ms": args.push_duration, "repeats": args.repeats, "rows": rows,
            "halving": halving(rows)}


def halving(rows: list[dict]) -> list[dict]:
    """Per noise level: the smallest push at which pro's success is at most half its success
    without a push, with anti's success at that push (None where pro never halved)."""
    out = []
    for level in sorted({r["noise_std"] for r in rows}):
        pro = sorted((r for r in rows if r["sign"] == "pro" and r["noise_std"] == level),
                     key=lambda r: r["push_amplitude"])
        anti = {r["push_amplitude"]: r["success"] for r in rows if r["sign"] == "anti" and r["noise_std"] == level}
        base = pro[0]["success"] if pro else 0.0
        hit = next((r for r in pro if r["push_amplitude"] > 0 and r["success"] <= 0.5 * base), None) if base else None
        out.append({"noise_std": level, "pro_unpushed_success": base,
                    "push_amplitude": None if hit is None else hit["push_amplitude"],
                    "pro_success": None if hit is None else hit["success"],
                    "anti_success": None if hit is None else anti.get(hit["push_amplitude"])})
    return out


def summary(result: dict) -> str:
    from .common import shown

    lines = []
    for r in result["rows"]:
        ratio, dist = shown(r["path_ratio_median"], ".3f"), shown(r["distance_from_unperturbed"], ".2f")
        lines.append(f"{r['sign']:<4} noise {r['noise_std']:g} nA, push {r['push_amplitude']:g} h/ms^2: success "
                     f"{r['success']:.2f}, path {ratio}, {dist} spacings from the unperturbed path")
    for h in result["halving"]:
        if h["push_amplitude"] is None:
            lines.append(f"noise {h['noise_std']:g} nA: pro's success never halved (unpushed {h['pro_unpushed_success']:.2f})")
        else:
            lines.append(f"noise {h['noise_std']:g} nA: pro halved at {h['push_amplitude']:g} h/ms^2 "
                         f"({h['pro_success']:.2f}), anti {h['anti_success']:.2f} there")
    return "\n".join(lines)


def figure(result: dict, path: Path) -> None:
    from ..outputs.drawing import pyplot, save

    plt = pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.2))
    colors = {"anti": "#1f4e9c", "pro": "#c0392b"}
    levels = sorted({r["noise_std"] for r in result["rows"]})
    for sign in SIGNS:
        for j, level in enumerate(levels):
            rows = sorted((r for r in result["rows"] if r["sign"] == sign and r["noise_std"] == level),
                          key=lambda r: r["push_amplitude"])
            x = [r["push_amplitude"] for r in rows]
            style = "o-" if j == 0 else ("s--" if j == 1 else "^:")
            for ax, key in zip(axes, ("success", "path_ratio_median", "distance_from_unperturbed")):
                y = [math.nan if r[key] is None else r[key] for r in rows]
                ax.plot(x, y, style, color=colors[sign], label=f"{sign}, noise {level:g} nA")
    for ax, label in zip(axes, ("navigation success", "median path / geodesic",
                                "distance from the unperturbed path (h)")):
        ax.set_xlabel("push amplitude (h / ms^2)")
        ax.set_ylabel(label)
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    save(fig, path)
