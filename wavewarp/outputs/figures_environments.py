"""The paper's figures of several environments in one network, from a run's outputs:

  fig7   for each environment's wave, its first spikes in a 2 ms window early in the wave and the
         directions of its Δw SVF, each drawn at the cells' centres in every environment (Fig.
         7A-D): a front and a field towards the target in the wave's own environment, scattered
         spikes and disordered arrows in the others. Arrows are unit length (a sample of the
         cells): drawn elsewhere, Eq. 9 reaches to far cells and its arrows are ~10 times longer,
         so one scale, as in the paper, would hide the own environment's field.
  fig8   the trajectories of each environment's trials in that environment (Fig. 8).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .drawing import SOURCE, SPIKE, draw_arena, pyplot, save, scale_bar, trajectory_axes
from .run_dir import arena_from_summary

ACTIVITY_AT = 0.3
"""Fig. 7A's moment: this fraction of the way from the wave's start to its last first spike."""
ACTIVITY_WINDOW_MS = 2.0
"""Spikes within this window around that moment (the paper's 0.002 s)."""
ARROWS = 400
"""Cells whose SVF direction a panel draws, at most (an even sample)."""


def environments_of(summary: dict) -> list[dict]:
    """summary.json's environments, each with its arena."""
    return [dict(e, arena_obj=arena_from_summary(e)) for e in summary.get("environments", [])]


def wave_arrays(z, summary: dict) -> dict[str, dict]:
    """Per wave (by environment name): its first-spike times and its SVF in every environment's
    coordinates, from svf.npz."""
    names = [e["name"] for e in summary["environments"]]
    first = names[0]
    out = {first: {"first_spike_ms": z["first_spike_ms"],
                   "vectors": {n: z[f"vectors_env_{n}"] for n in names}}}
    for name in names[1:]:
        key = f"wave_{name}_first_spike_ms"
        if key in z.files:
            out[name] = {"first_spike_ms": z[key], "vectors": {n: z[f"wave_{name}_vectors_env_{n}"] for n in names}}
    return out


def fig7(summary: dict, z, path: Path) -> None:
    """Rows: for each wave, its activity and its SVF; columns: every environment's coordinates."""
    plt = pyplot()
    envs = environments_of(summary)
    waves = wave_arrays(z, summary)
    rows = [(w, kind) for w in waves for kind in ("activity", "svf")]
    fig, axes = plt.subplots(len(rows), len(envs), figsize=(3.6 * len(envs), 3.4 * len(rows)), squeeze=False,
                             constrained_layout=True)
    letters = "ABCDEFGHIJKLMNOP"
    for r, (wave, kind) in enumerate(rows):
        data = waves[wave]
        first = data["first_spike_ms"]
        fired = np.isfinite(first)
        end = float(np.nanmax(first)) if fired.any() else 1.0
        now = ACTIVITY_AT * end
        active = fired & (np.abs(first - now) <= 0.5 * ACTIVITY_WINDOW_MS)
        for c, env in enumerate(envs):
            ax = axes[r, c]
            pos = z[f"positions_env_{env['name']}"]
            h = env["cell_spacing"]
            draw_arena(ax, env["arena_obj"])
            if c:
                ax.set_ylabel("")
            if r < len(rows) - 1:
                ax.set_xlabel("")
            if kind == "activity":
                ax.scatter(*pos[active].T, s=6, c=SPIKE, lw=0)
                what = f"first spikes at {now:.0f} ± {0.5 * ACTIVITY_WINDOW_MS:g} ms"
            else:
                vec = data["vectors"][env["name"]]
                length = np.linalg.norm(vec, axis=1)
                some = np.flatnonzero(length > 0)[::max(1, int(np.count_nonzero(length > 0) / ARROWS))]
                unit = vec[some] / length[some, None]
                ax.quiver(*pos[some].T, *unit.T, angles="xy", scale_units="xy", scale=1.0 / (3.0 * h), width=0.0035,
                          color="k")
                coherence = next(e for e in envs if e["name"] == wave)["svf_coherence"].get(env["name"])
                what = f"SVF, local coherence {coherence:.2f}" if coherence is not None else "SVF"
            if env["name"] == wave:
                ax.scatter(*np.atleast_2d(env["targets"]).T, s=80, facecolors="none", edgecolors=SOURCE, lw=2)
            ax.set_title(f"{letters[r]}: wave in '{wave}', drawn in '{env['name']}'\n{what}", fontsize=8)
            scale_bar(ax, h)
    save(fig, path)


def fig8(summary: dict, path: Path) -> None:
    """One panel per environment: its trials' trajectories, starts and target."""
    plt = pyplot()
    envs = environments_of(summary)
    fig, axes = plt.subplots(1, len(envs), figsize=(4.2 * len(envs), 4.2), squeeze=False, constrained_layout=True)
    for ax, env in zip(axes[0], envs):
        trials = [t for t in summary["trials"] if t.get("environment") == env["name"]]
        trajectory_axes(ax, env["arena_obj"], trials, env["targets"], env["cell_spacing"])
        reached = sum(t.get("outcome") == "reached" for t in trials)
        ax.set_title(f"'{env['name']}': {reached} of {len(trials)} trials reached the target", fontsize=9)
    save(fig, path)


def render_environments(run_dir: Path, out: Path, fmt: str) -> list[Path]:
    """Fig. 7 and Fig. 8 of a run of several environments (none for one environment)."""
    import json

    summary = json.loads((run_dir / "summary.json").read_text())
    if len(summary.get("environments", [])) < 2:
        return []
    with np.load(run_dir / "svf.npz") as z:
        fig7(summary, z, out / f"fig7.{fmt}")
    fig8(summary, out / f"fig8.{fmt}")
    return [out / f"fig7.{fmt}", out / f"fig8.{fmt}"]
