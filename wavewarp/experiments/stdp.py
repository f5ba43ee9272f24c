"""`wavewarp experiment stdp`: navigation success, SVF angle error and path ratio as the STDP
amplitudes shrink from the defaults towards a few per cent of the explored weight."""

from __future__ import annotations

from pathlib import Path

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the CLI lists experiments without starting Warp
    from .common import Study

DEFAULT_SCENARIO = "t-maze"


def add_arguments(p) -> None:
    p.add_argument("--scales", default="1,0.5,0.25,0.15,0.1,0.075,0.05",
                   help="factors on both STDP amplitudes (default: 1,0.5,0.25,0.15,0.1,0.075,0.05)")


def check_arguments(args) -> None:
    try:
        args.scale_values = [float(v) for v in args.scales.split(",") if v.strip()]
    except ValueError:
        raise ValueError(f"--scales must be comma-separated numbers, not {args.scales!r}") from None
    if not args.scale_values or any(not 0.0 < v <= 10.0 for v in args.scale_values):
        raise ValueError("--scales must be numbers in (0, 10]")


def run(study: Study, args) -> dict:
    st, weight = study.base.stdp, study.base.synapse.weight
    rows = []
    for scale in args.scale_values:
        causal, anticausal = st.amplitude_causal * scale, st.amplitude_anticausal * scale
        study.use(stdp={"amplitude_causal": causal, "amplitude_anticausal": anticausal})
        result = study.wave()
        score = study.wave_score(result)
        nav = study.navigate()
        rows.append({"scale": scale, "amplitude_causal": causal, "amplitude_anticausal": anticausal,
                     "causal_fraction_of_weight": causal / weight, "svf_angle_median_deg": score.angle_median,
                     "svf_angle_p90_deg": score.angle_p90, "success": nav.success,
                     "path_ratio_median": nav.path_ratio_median, "path_ratio_worst": nav.path_ratio_worst})
    working = [r for r in rows if r["success"] >= 1.0]
    return {"scenario": study.scenario.name, "weight": weight, "rows": rows,
            "smallest_working_fraction": min((r["causal_fraction_of_weight"] for r in working), default=None)}


def summary(result: dict) -> str:
    lines = [f"A_ji/w {r['causal_fraction_of_weight']:.3f}: success {r['success']:.2f}, SVF median "
             f"{r['svf_angle_median_deg']:.1f} deg, worst path {r['path_ratio_worst']:.3f}" for r in result["rows"]]
    return "\n".join(lines)


def figure(result: dict, path: Path) -> None:
    from ..outputs.drawing import pyplot, save

    plt = pyplot()
    rows = result["rows"]
    x = [r["causal_fraction_of_weight"] for r in rows]
    fig, axes = plt.subplots(1, 3, figsize=(10, 3))
    for ax, key, label in zip(axes, ("success", "svf_angle_median_deg", "path_ratio_worst"),
                              ("navigation success", "SVF median angle error (deg)", "worst path / geodesic")):
        ax.plot(x, [r[key] for r in rows], "o-", color="#1f4e9c")
        ax.set_xscale("log")
        ax.set_xlabel("A_ji / explored weight")
        ax.set_ylabel(label)
    fig.tight_layout()
    save(fig, path)
