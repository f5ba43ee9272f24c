"""`wavewarp experiment reliability`: the paper's Fig. 6. The same wave K times, identical
initial conditions, different noise, with and without the background oscillation; lower
`variability` (1 - mean pairwise correlation of the population rate profiles) is more reliable.
Each wave's health is reported too: a sheet that fires all at once is reproducible for the wrong
reason (wavewarp/phases/health.py)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the CLI lists experiments without starting Warp
    from .common import Study

DEFAULT_SCENARIO = "oscillation"


def add_arguments(p) -> None:
    p.add_argument("--trials", type=int, default=4, help="waves per condition (default: 4)")
    p.add_argument("--bin-ms", type=float, default=0.5, help="width of a rate-profile bin, ms (default: 0.5)")
    p.add_argument("--amplitude", type=float, default=None,
                   help="oscillation amplitude when on, nA (default: the scenario's)")


def check_arguments(args) -> None:
    """Bad options fail before the exploration, not after it."""
    if not 2 <= args.trials <= 1000:
        raise ValueError("--trials must be between 2 and 1000: variability compares trials")
    if not 0.0 < args.bin_ms <= 2.5:
        raise ValueError("--bin-ms must be in (0, 2.5]: a 400 Hz period is 2.5 ms")
    if args.amplitude is not None and not 0.0 < args.amplitude <= 1e3:
        raise ValueError("--amplitude must be in (0, 1000] nA")


def summary(result: dict) -> str:
    v = result["variability"]
    return f"variability: oscillation on {v['oscillation_on']:.3f}, off {v['oscillation_off']:.3f}"


def run(study: Study, args) -> dict:
    from .common import rate_profile, variability

    osc = study.base.oscillation
    amplitude = osc.amplitude if args.amplitude is None else args.amplitude
    if amplitude <= 0.0:
        raise ValueError(f"{study.scenario.name} has no oscillation: give --amplitude")
    conditions = {"oscillation_on": amplitude, "oscillation_off": 0.0}
    waves, health = {}, {}
    for name, amp in conditions.items():
        study.use(oscillation={"amplitude": amp}, wave={"noise": True})
        waves[name], health[name] = [], []
        for k in range(args.trials):
            waves[name].append(study.wave(noise_key=k + 1))
            health[name].append([p.kind for p in study.planner.health])
    duration = max(r.duration_ms for runs in waves.values() for r in runs)
    profiles = {name: np.stack([rate_profile(r.spike_ms, args.bin_ms, duration) for r in runs])
                for name, runs in waves.items()}
    return {
        "scenario": study.scenario.name,
        "trials": args.trials,
        "bin_ms": args.bin_ms,
        "oscillation": {"amplitude_nA": amplitude, "frequency_hz": osc.frequency},
        "noise_std_nA": study.base.neuron.noise_std,
        "variability": {name: variability(p) for name, p in profiles.items()},
        "measure": "1 - mean pairwise Pearson correlation of the trials' population rate profiles",
        "fired_fraction": {name: [float(r.fired_fraction) for r in runs] for name, runs in waves.items()},
        "health": health,
        "profiles": {name: p.tolist() for name, p in profiles.items()},
    }


def figure(result: dict, path: Path) -> None:
    """Overlaid rate profiles, without (blue) and with (red) the oscillation, as in Fig. 6."""
    from ..outputs.drawing import pyplot, save

    plt = pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(7, 4.2), sharex=True)
    for ax, (name, color) in zip(axes, (("oscillation_off", "#1f4e9c"), ("oscillation_on", "#e0201b"))):
        profiles = np.asarray(result["profiles"][name])
        t = np.arange(profiles.shape[1]) * result["bin_ms"]
        for p in profiles:
            ax.plot(t, p / (result["bin_ms"] / 1000.0), color=color, lw=0.8, alpha=0.7)
        ax.set_ylabel("spikes / s")
        ax.set_title(f"{name.replace('_', ' ')}: variability {result['variability'][name]:.3f}", fontsize=9)
    axes[-1].set_xlabel("time since the wave began (ms)")
    save(fig, path)
