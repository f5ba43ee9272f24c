"""`wavewarp experiment rehearsal`: the rehearsed path against the moving agent's, and without the SVF.

One wave from the scenario's targets; then from every start (1) the agent moves (`navigate.mode
= "move"`), (2) it rehearses (`"rehearse"`: a cue at the start, a clump that goes on by itself,
its centre read out every sample), and (3) it rehearses on the explored weights, the wave's
changes undone (the SVF zeroed). Per start: each one's outcome and model time; the rehearsed
path's end (its distance from the target, in spacings), its median distance from the moving
agent's trajectory (spacings), and how far the clump got towards the target: the fall of the
geodesic distance to the target from the start to the clump's last centre (`net_towards`), and
the largest fall along the way (`max_towards`), in spacings.
"""

from __future__ import annotations

from pathlib import Path

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the CLI lists experiments without starting Warp
    from .common import Study

DEFAULT_SCENARIO = "t-maze"


def add_arguments(p) -> None:
    p.add_argument("--sign", choices=("anti", "pro"), default="anti", help="the wave's STDP sign (default: anti)")


def check_arguments(args) -> None:
    pass


def towards(study: Study, points, target: int) -> tuple[float, float]:
    """(net, largest) fall of the geodesic distance to `target` along `points`, in spacings."""
    import numpy as np

    d = study.field(target).at(np.asarray(points, float))
    d = np.where(np.isfinite(d), d, np.nan)
    h = study.cells.spacing
    return float((d[0] - d[-1]) / h), float(np.nanmax(d[0] - d) / h)


def run(study: Study, args) -> dict:
    import numpy as np

    from .perturbation import path_distance
    from ..world.changes import segment_distance

    h = study.cells.spacing
    target = study.scenario.target_positions
    study.use(wave={"stdp_sign": args.sign})
    study.wave()
    moving = study.planner.navigate()
    study.use(wave={"stdp_sign": args.sign}, navigate={"mode": "rehearse"})
    rehearsed = study.planner.navigate()
    study.planner.sheet.network.restore_explored_weights()  # the SVF zeroed: the weights before the wave
    zeroed = study.planner.navigate()
    rows = []
    for k, (m, r, z) in enumerate(zip(moving, rehearsed, zeroed)):
        rr, zr = r.trial.rehearsal, z.trial.rehearsal
        nearest = int(np.argmin([study.field(t).at(np.asarray(m.trial.start)[None])[0] for t in range(len(target))]))
        row = {"start": [float(v) for v in m.trial.start], "move_outcome": m.outcome,
               "move_time_ms": m.trial.time_ms, "move_path_length": m.trial.path_length}
        if rr is not None:
            pts = rr.points
            traj = m.trial.trajectory
            apart = segment_distance(pts, traj[:-1], traj[1:]) if len(traj) > 1 else np.linalg.norm(pts - traj[0], axis=1)
            row.update({"rehearse_outcome": rr.outcome, "rehearse_time_ms": rr.time_ms,
                        "rehearse_path_length": rr.path_length,
                        "rehearse_end_from_target": float(np.linalg.norm(pts[-1] - target[nearest]) / h),
                        "rehearse_from_moving_median": float(np.median(apart) / h),
                        "rehearse_from_moving_mean": path_distance(pts, traj) / h,
                        "rehearse_towards": towards(study, pts, nearest)[0]})
        if zr is not None:
            net, most = towards(study, zr.points, nearest)
            row.update({"zeroed_outcome": zr.outcome, "zeroed_time_ms": zr.time_ms, "zeroed_net_towards": net,
                        "zeroed_max_towards": most,
                        "zeroed_end_from_target": float(np.linalg.norm(zr.points[-1] - target[nearest]) / h)})
        rows.append(row)
    done = [r for r in rows if "rehearse_outcome" in r]
    return {
        "scenario": study.scenario.name, "sign": args.sign, "cell_spacing": h, "rows": rows,
        "outline": [np.asarray(p).tolist() for p in study.scenario.arena.outline()],
        "paths": {"moving": [o.trial.trajectory.tolist() for o in moving],
                  "rehearsed": [o.trial.rehearsal.points.tolist() for o in rehearsed],
                  "zeroed": [o.trial.rehearsal.points.tolist() for o in zeroed]},
        "all_reached": all(r["rehearse_outcome"] == "reached" for r in done),
        "worst_end_from_target": max((r["rehearse_end_from_target"] for r in done), default=None),
        "median_from_moving": float(np.median([r["rehearse_from_moving_median"] for r in done])) if done else None,
        "worst_median_from_moving": max((r["rehearse_from_moving_median"] for r in done), default=None),
        "faster_than_moving": all(r["rehearse_time_ms"] < r["move_time_ms"] for r in done),
        "zeroed_worst_net_towards": max((r["zeroed_net_towards"] for r in rows if "zeroed_net_towards" in r),
                                        default=None),
    }


def summary(result: dict) -> str:
    lines = []
    for k, r in enumerate(result["rows"]):
        lines.append(f"start {k}: move {r['move_outcome']} in {r['move_time_ms']:.0f} ms; rehearse "
                     f"{r.get('rehearse_outcome')} in {r.get('rehearse_time_ms', 0):.0f} ms, ends "
                     f"{r.get('rehearse_end_from_target', float('nan')):.1f} h from the target, median "
                     f"{r.get('rehearse_from_moving_median', float('nan')):.1f} h from the moving path; zeroed SVF "
                     f"{r.get('zeroed_outcome')}, {r.get('zeroed_net_towards', float('nan')):+.1f} h towards the target")
    return "\n".join(lines)


def figure(result: dict, path: Path) -> None:
    import numpy as np

    from ..outputs.drawing import pyplot, save

    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(9, 4.2))
    for ax, (title, keys) in zip(axes, (("moving agent and rehearsal", ("moving", "rehearsed")),
                                        ("rehearsal with the SVF zeroed", ("zeroed",)))):
        for line in result.get("outline", []):
            line = np.asarray(line)
            ax.plot(line[:, 0], line[:, 1], color="#999999", lw=0.8)
        for key, color in zip(keys, ("#1f4e9c", "#c2185b") if len(keys) == 2 else ("#777777",)):
            for k, p in enumerate(result["paths"][key]):
                p = np.asarray(p)
                ax.plot(p[:, 0], p[:, 1], color=color, lw=1.2, label=key if k == 0 else None)
                ax.plot(*p[0], "o", color="#e6b800", ms=4)
        ax.set_title(title, fontsize=9)
        ax.set_aspect("equal")
        ax.legend(fontsize=7)
    fig.tight_layout()
    save(fig, path)
