"""`wavewarp experiment noise`: front diagnostics and navigation success against the noise level
(Fig. 5), for both noise models (the background current i_ns and injected spikes) and for
supralinear (Eq. 3) and linear summation at matched front speed.

The background level is one parameter for the wave and navigation alike. Injected spikes go into
the wave alone (navigation then runs with the default background noise): a forced spike far from
the agent pulls it as hard as its distance (Eq. 10), and inhibition cannot stop a forced spike,
so injected spikes while navigating measure the motor model, not the SVF (the paper: "the major
noise issues concern setting up the SVF")."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the CLI lists experiments without starting Warp
    from .common import Study

DEFAULT_SCENARIO = "t-maze"
SUMMATIONS = ("supralinear", "linear")


def add_arguments(p) -> None:
    p.add_argument("--levels", default="0,1,1.5,1.75,2,2.25,2.5,3",
                   help="standard deviations of i_ns to try, nA (default: 0,1,1.5,1.75,2,2.25,2.5,3)")
    p.add_argument("--rates", default="0,0.1,0.2,0.5,1,2,5",
                   help="injected-spike rates per cell to try, Hz, with i_ns off (default: 0,0.1,0.2,0.5,1,2,5)")
    p.add_argument("--repeats", type=int, default=1, help="noise seeds per point (default: 1)")


def number_list(text: str, flag: str, hi: float, lo: float = 0.0) -> list[float]:
    """The comma-separated numbers of option `flag`, each in [lo, hi]; ValueError otherwise."""
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ValueError(f"{flag} must be comma-separated numbers, not {text!r}") from None
    if not values or any(not lo <= v <= hi for v in values):
        raise ValueError(f"{flag} must be numbers between {lo:g} and {hi:g}")
    return values


def check_arguments(args) -> None:
    args.level_values = number_list(args.levels, "--levels", 1e3)
    args.rate_values = number_list(args.rates, "--rates", 1e3)
    if not 1 <= args.repeats <= 100:
        raise ValueError("--repeats must be between 1 and 100")


def matched_linear_gain(study: Study, tolerance: float = 0.05) -> tuple[float, float, float]:
    """a_syn of linear summation whose noise-free front speed is within `tolerance` of the
    supralinear one (bisection on the speed, which grows with the gain). Returns (gain,
    supralinear speed, linear speed)."""
    study.use(wave={"noise": False})
    target = study.wave_score(study.wave()).speed

    def speed(gain: float) -> float:
        study.use(wave={"noise": False}, synapse={"summation": "linear", "a_syn": gain})
        r = study.wave()
        return study.wave_score(r).speed if r.fired_fraction > 0.5 else 0.0

    lo, hi = 0.05, 1.0
    while speed(hi) < target and hi < 64:
        lo, hi = hi, hi * 2
    gain, got = hi, speed(hi)
    for _ in range(12):
        if abs(got - target) <= tolerance * target:
            break
        gain = 0.5 * (lo + hi)
        got = speed(gain)
        lo, hi = (gain, hi) if got < target else (lo, gain)
    return gain, target, got


def run(study: Study, args) -> dict:
    from .common import front_report

    gain, speed_supra, speed_linear = matched_linear_gain(study)
    summation = {"supralinear": {}, "linear": {"summation": "linear", "a_syn": gain}}
    points = []
    for name in SUMMATIONS:
        models = [("background", level, {"noise_std": level, "injected_spike_rate": 0.0}) for level in args.level_values]
        models += [("injected", rate, {"noise_std": 0.0, "injected_spike_rate": rate}) for rate in args.rate_values]
        for model, level, neuron in models:
            for repeat in range(args.repeats):
                study.use(synapse=summation[name], neuron=neuron, wave={"noise": True}, navigate={"noise": True})
                result = study.wave(noise_key=repeat + 1)
                if model == "injected":  # forced spikes anywhere would drag the agent (Eq. 10): wave only
                    study.use(synapse=summation[name])
                nav = study.navigate()
                points.append({"summation": name, "model": model, "level": level, "repeat": repeat,
                               **front_report(study, result), "success": nav.success,
                               "path_ratio_worst": nav.path_ratio_worst})
    return {
        "scenario": study.scenario.name,
        "linear_gain": gain,
        "front_speed": {"supralinear": speed_supra, "linear": speed_linear},
        "units": {"background": "nA (standard deviation of i_ns)", "injected": "Hz per cell, in the wave"},
        "points": points,
        "breakdown": breakdown(points),
    }


def breakdown(points: list[dict], success: float = 0.9) -> dict:
    """Per summation and noise model: the lowest level at which navigation success fell below
    `success` (None: it never did in the levels tried)."""
    out = {}
    for name in SUMMATIONS:
        for model in ("background", "injected"):
            levels = sorted({p["level"] for p in points if p["summation"] == name and p["model"] == model})
            failed = [lv for lv in levels
                      if np.mean([p["success"] for p in points if p["summation"] == name and p["model"] == model
                                  and p["level"] == lv]) < success]
            out[f"{name}_{model}"] = failed[0] if failed else None
    return out


def summary(result: dict) -> str:
    b = result["breakdown"]
    return "success < 90 % from: " + ", ".join(f"{k} {'never' if v is None else v}" for k, v in b.items())


def figure(result: dict, path: Path) -> None:
    """Success and extra sources against the noise level, one panel per noise model."""
    from ..outputs.drawing import pyplot, save

    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(8, 5.5), sharex="col")
    colors = {"supralinear": "#e0201b", "linear": "#1f4e9c"}
    for col, model in enumerate(("background", "injected")):
        for name in SUMMATIONS:
            pts = [p for p in result["points"] if p["summation"] == name and p["model"] == model]
            levels = sorted({p["level"] for p in pts})
            mean = lambda key: [np.mean([p[key] for p in pts if p["level"] == lv]) for lv in levels]  # noqa: E731
            axes[0, col].plot(levels, mean("success"), "o-", color=colors[name], label=name)
            axes[1, col].plot(levels, mean("extra_sources"), "o-", color=colors[name], label=name)
        axes[0, col].set_title(f"{model} noise", fontsize=9)
        axes[0, col].set_ylim(-0.05, 1.05)
        axes[1, col].set_xlabel(result["units"][model])
    axes[0, 0].set_ylabel("navigation success")
    axes[1, 0].set_ylabel("extra sources")
    axes[0, 0].legend(fontsize=8, frameon=False)
    save(fig, path)
