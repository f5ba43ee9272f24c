"""Figures in the style of the paper, from a run's outputs (summary.json, svf.npz); png by
default, pdf or svg on request. Axes are in the arena's units (summary.json's `arena.units`: metres
on a ROS map, map cells on a Moving AI map), with a scale bar in cell spacings.

  wavefront     spikes within 1 ms of four moments of the wave (Fig. 2A-B)
  first_spike   the wave as a map: each cell's first-spike time (Fig. 3 style)
  adaptation    i_Ca left by the wave, brighter = less excitable (Fig. 2C-D)
  svf           the synaptic vector field, grid-averaged, with a per-cell inset (Fig. 3A-D)
  trajectories  the agent's paths from every start, coloured by outcome (Fig. 3E-F)
  basins        which target's front reached each cell, when there are several (Fig. 4)
  overview      SVF and trajectories side by side
Costly regions (summary.json's arena.costs) are drawn hatched in first_spike, trajectories and
overview. The world's changes during navigation (summary.json's `changes`) are drawn where the
trajectories are (trajectories, overview, basins): each added obstacle labelled with the model
time it appeared, and where each agent stood then; the wave's figures show the first wave, before
any change.
  fig7, fig8    with several environments: each wave and its SVF in every environment's
                coordinates, and each environment's trajectories (wavewarp/outputs/figures_environments.py);
                the figures above then show the first environment and its trials
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..world.arena import Arena
from .drawing import (BASIN_COLORS, SOURCE, SPIKE, draw_arena, draw_changes, draw_costs, legend_below, pyplot, save,
                      scale_bar, trajectory_axes)
from .figures_environments import render_environments

def wavefront(arena, positions, first_spike_ms, sources, path: Path, panels: int = 4, spacing=None) -> None:
    plt = pyplot()
    fired = np.isfinite(first_spike_ms)
    end = float(np.nanmax(first_spike_ms)) if fired.any() else 1.0
    times = np.linspace(0.15, 0.9, panels) * end
    fig, axes = plt.subplots(1, panels, figsize=(3.2 * panels, 3.4))
    src = np.zeros(len(positions), bool)
    src[np.concatenate(sources)] = True
    for k, (ax, t) in enumerate(zip(np.atleast_1d(axes), times)):
        draw_arena(ax, arena)
        if k:
            ax.set_ylabel("")
        ax.scatter(*positions[src].T, s=10, c=SOURCE, lw=0, label="exciter cells")
        now = fired & (np.abs(first_spike_ms - t) <= 1.0)
        ax.scatter(*positions[now].T, s=6, c=SPIKE, lw=0, label="spikes within 1 ms")
        ax.set_title(f"t = {t:.0f} ms", fontsize=9)
        scale_bar(ax, spacing)
    legend_below(fig, np.atleast_1d(axes)[0], ncol=2)
    save(fig, path)


def first_spike(arena, positions, first_spike_ms, targets, path: Path, spacing=None, costs=()) -> None:
    """The wave as a map: first-spike time of every cell (grey: never fired)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    draw_arena(ax, arena)
    draw_costs(ax, costs)
    fired = np.isfinite(first_spike_ms)
    if (~fired).any():
        ax.scatter(*positions[~fired].T, s=9, c="#999999", lw=0, label="never fired")
    sc = ax.scatter(*positions[fired].T, c=first_spike_ms[fired], s=9, cmap="viridis", lw=0)
    bar = fig.colorbar(sc, ax=ax, shrink=0.8)
    bar.set_label("first spike after the wave began (ms)", fontsize=8)
    bar.ax.tick_params(labelsize=7)
    ax.scatter(*np.atleast_2d(targets).T, s=80, facecolors="none", edgecolors=SOURCE, lw=2, label="targets")
    legend_below(fig, ax, ncol=2)
    ax.set_title("the wave: first-spike time of each cell", fontsize=9)
    scale_bar(ax, spacing)
    save(fig, path)


def adaptation(arena, positions, ca, path: Path, spacing=None) -> None:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    draw_arena(ax, arena)
    sc = ax.scatter(*positions.T, c=ca, s=9, cmap="gray", lw=0)
    bar = fig.colorbar(sc, ax=ax, shrink=0.8)
    bar.set_label("adaptation current i_Ca (nA)", fontsize=8)
    bar.ax.tick_params(labelsize=7)
    ax.set_title("adaptation after the wave (brighter: less excitable)", fontsize=9)
    scale_bar(ax, spacing)
    save(fig, path)


def _inset_box(arena: Arena, focus: np.ndarray, spacing: float) -> tuple[float, float, float, float]:
    half = 10 * spacing
    return focus[0] - half, focus[0] + half, focus[1] - half, focus[1] + half


def svf(arena, positions, vectors, targets, path: Path, focus=None, spacing: float | None = None) -> None:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 5))
    _svf_axes(ax, arena, positions, vectors, targets, spacing)
    if focus is not None and spacing:
        x0, x1, y0, y1 = _inset_box(arena, np.asarray(focus), spacing)
        ins = ax.inset_axes([1.02, 0.05, 0.45, 0.45])
        draw_arena(ins, arena)
        ins.set_xlabel("")
        ins.set_ylabel("")
        sel = (positions[:, 0] > x0) & (positions[:, 0] < x1) & (positions[:, 1] > y0) & (positions[:, 1] < y1)
        scale = _arrow_scale(vectors[sel]) / 40 * 20 / (x1 - x0)  # the 90th percentile arrow: 1/20 of the inset
        ins.quiver(*positions[sel].T, *vectors[sel].T, angles="xy", scale_units="xy", scale=scale,
                   width=0.006, color="k")
        ins.set_xlim(x0, x1)
        ins.set_ylim(y0, y1)
        ins.set_title("every cell's arrow", fontsize=7)
        ax.indicate_inset_zoom(ins, edgecolor="0.3")
    ax.set_title("synaptic vector field (Eq. 9), averaged on a grid", fontsize=9)
    save(fig, path)


def _arrow_scale(vectors) -> float:
    """One arrow length for a figure: 40 times the 90th percentile of the SVF's lengths."""
    return np.percentile(np.linalg.norm(vectors, axis=1), 90) * 40 if len(vectors) else 1.0


def grid_average(arena: Arena, positions: np.ndarray, vectors: np.ndarray, bins: int = 24):
    """The field averaged over the cells of each square of a grid with `bins` squares along the
    arena's longer side: (centres, mean vectors) of the squares that hold cells."""
    x0, y0, x1, y1 = arena.bounds
    size = max(x1 - x0, y1 - y0) / bins
    ix = np.floor((positions[:, 0] - x0) / size).astype(int)
    iy = np.floor((positions[:, 1] - y0) / size).astype(int)
    key = iy * (bins + 1) + ix
    keys, inverse, counts = np.unique(key, return_inverse=True, return_counts=True)
    centres = np.stack([np.bincount(inverse, positions[:, d]) / counts for d in range(2)], axis=1)
    means = np.stack([np.bincount(inverse, vectors[:, d]) / counts for d in range(2)], axis=1)
    keep = counts >= 2
    return centres[keep], means[keep], size


def _svf_axes(ax, arena, positions, vectors, targets, spacing=None, costs=()):
    draw_arena(ax, arena)
    draw_costs(ax, costs)
    centres, means, size = grid_average(arena, positions, vectors)
    lengths = np.linalg.norm(means, axis=1)
    scale = (np.percentile(lengths, 90) if len(lengths) else 1.0) / (0.8 * size)  # a long arrow: 0.8 squares
    ax.quiver(*centres.T, *means.T, angles="xy", scale_units="xy", scale=scale or 1.0, width=0.004, color="k")
    ax.scatter(*np.atleast_2d(targets).T, s=80, facecolors="none", edgecolors=SOURCE, lw=2, label="targets")
    scale_bar(ax, spacing)


def overview(arena, positions, vectors, trials, targets, path: Path, title: str = "", spacing=None,
             costs=(), changes=()) -> None:
    plt = pyplot()
    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 4.2))
    _svf_axes(a, arena, positions, vectors, targets, spacing, costs)
    a.set_title(f"{title}: synaptic vector field" if title else "synaptic vector field", fontsize=9)
    trajectory_axes(b, arena, trials, targets, spacing, costs, changes)
    legend_below(fig, b)
    b.set_title("spike-driven trajectories", fontsize=9)
    save(fig, path)


def trajectories(arena, trials: list[dict], targets, path: Path, spacing=None, costs=(), changes=()) -> None:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 5.2))
    trajectory_axes(ax, arena, trials, targets, spacing, costs, changes)
    legend_below(fig, ax)
    ax.set_title("trajectories (Eq. 10-11)", fontsize=9)
    save(fig, path)


def basins(arena, positions, basin, targets, path: Path, trials: list[dict] | None = None, spacing=None,
           first_spike_ms=None, changes=()) -> None:
    """Each cell coloured by its basin; of the cells in none, those that never fired (grey) and
    those that fired without a basin (`wave.fired_without_basin`, red crosses) apart."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 5))
    draw_arena(ax, arena)
    draw_changes(ax, changes, arena)
    for k in range(len(np.atleast_2d(targets))):
        sel = basin == k
        ax.scatter(*positions[sel].T, s=8, c=BASIN_COLORS[k % len(BASIN_COLORS)], lw=0, label=f"T{k}")
    fired = np.ones(len(basin), bool) if first_spike_ms is None else np.isfinite(first_spike_ms)
    never = (basin < 0) & ~fired
    if never.any():
        ax.scatter(*positions[never].T, s=8, c="#999999", lw=0, label=f"never fired ({never.sum()})")
    orphans = (basin < 0) & fired
    if orphans.any():
        ax.scatter(*positions[orphans].T, s=16, c=SPIKE, marker="x", lw=1.0,
                   label=f"fired without a basin ({orphans.sum()})" if first_spike_ms is not None else
                   f"in no basin ({orphans.sum()})")
    ax.scatter(*np.atleast_2d(targets).T, s=80, facecolors="none", edgecolors="k", lw=2, label="targets")
    for k, t in enumerate(trials or []):
        ax.plot(*np.asarray(t["trajectory"]).T, "-", color="k", lw=1.2, label="trajectories" if k == 0 else None)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    scale_bar(ax, spacing)
    ax.set_title("basins: the target whose front arrived first, and the trajectories", fontsize=9)
    save(fig, path)


def render_run(arena: Arena, run_dir: Path, out: Path, sources: list[np.ndarray] | None = None,
               dpi: int = 110, fmt: str = "png") -> list[Path]:
    """All figures for the outputs in `run_dir`, as `fmt` files; returns the files written."""
    with pyplot().rc_context({"savefig.dpi": dpi}):
        return _render_run(arena, run_dir, out, sources, fmt)


def _render_run(arena: Arena, run_dir: Path, out: Path, sources, fmt: str) -> list[Path]:
    import json

    out.mkdir(parents=True, exist_ok=True)
    summary = json.loads((run_dir / "summary.json").read_text())
    z = np.load(run_dir / "svf.npz")
    pos, vec, first = z["positions"], z["vectors"], z["first_spike_ms"]
    targets = np.array(summary["targets"])
    spacing = summary.get("cell_spacing")
    costs = summary.get("arena", {}).get("costs", [])
    environments = summary.get("environments", [])
    if len(environments) > 1:  # the first environment's figures show its own trials only
        summary = dict(summary, trials=[t for t in summary["trials"] if t.get("environment") == environments[0]["name"]])
    if sources is None:
        sources = [np.flatnonzero(np.linalg.norm(pos - t, axis=1) <= 2.5 * (spacing or 0.01)) for t in targets]
    written = []
    wavefront(arena, pos, first, sources, out / f"wavefront.{fmt}", spacing=spacing)
    written.append(out / f"wavefront.{fmt}")
    first_spike(arena, pos, first, targets, out / f"first_spike.{fmt}", spacing=spacing, costs=costs)
    written.append(out / f"first_spike.{fmt}")
    if "adaptation_nA" in z.files:
        adaptation(arena, pos, z["adaptation_nA"], out / f"adaptation.{fmt}", spacing=spacing)
        written.append(out / f"adaptation.{fmt}")
    starts = [t["start"] for t in summary["trials"]]
    svf(arena, pos, vec, targets, out / f"svf.{fmt}", focus=starts[0] if starts else None, spacing=spacing)
    written.append(out / f"svf.{fmt}")
    changes = summary.get("changes", [])
    trajectories(arena, summary["trials"], targets, out / f"trajectories.{fmt}", spacing=spacing, costs=costs,
                 changes=changes)
    written.append(out / f"trajectories.{fmt}")
    overview(arena, pos, vec, summary["trials"], targets, out / f"overview.{fmt}", title=summary["name"],
             spacing=spacing, costs=costs, changes=changes)
    written.append(out / f"overview.{fmt}")
    if "basin" in z.files and len(targets) > 1:
        basins(arena, pos, z["basin"], targets, out / f"basins.{fmt}", summary["trials"], spacing=spacing,
               first_spike_ms=first, changes=changes)
        written.append(out / f"basins.{fmt}")
    written += render_environments(run_dir, out, fmt)
    return written
