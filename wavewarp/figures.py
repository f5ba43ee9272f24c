"""PNG figures in the style of the paper, from a run's outputs (summary.json, svf.npz).

  wavefront.png     spikes within 1 ms of four moments of the wave (Fig. 2A-B)
  adaptation.png    i_Ca left by the wave, brighter = less excitable (Fig. 2C-D)
  svf.png           the synaptic vector field with an inset (Fig. 3A-D)
  trajectories.png  the agent's paths from every start (Fig. 3E-F)
  basins.png        which target's front reached each cell, when there are several (Fig. 4)
  overview.png      SVF and trajectories side by side
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .arena import Arena

FREE = "#eeeeee"
WALL = "#555555"
SPIKE = "#e0201b"
SOURCE = "#00c8e6"
TRAJ = "#1f4e9c"
BASIN_COLORS = ("#4c72b0", "#dd8452", "#55a868", "#c44e52", "#8172b3", "#937860", "#da8bc3", "#8c8c8c")


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def draw_arena(ax, arena: Arena) -> None:
    """Free space in light grey with its walls, drawn from the raster so overlapping free
    polygons show no inner edges."""
    from matplotlib.colors import ListedColormap

    r = arena.fine_raster
    ny, nx = r.mask.shape
    x0, y0 = r.origin
    extent = (x0, x0 + nx * r.cell, y0, y0 + ny * r.cell)
    ax.imshow(r.mask, origin="lower", extent=extent, cmap=ListedColormap(["white", FREE]), interpolation="nearest",
              zorder=0)
    xs = x0 + (np.arange(-1, nx + 1) + 0.5) * r.cell
    ys = y0 + (np.arange(-1, ny + 1) + 0.5) * r.cell
    ax.contour(xs, ys, np.pad(r.mask, 1).astype(float), levels=[0.5], colors=WALL, linewidths=0.8, zorder=0.5)
    bx0, by0, bx1, by1 = arena.bounds
    pad = 0.03 * arena.size
    ax.set_xlim(bx0 - pad, bx1 + pad)
    ax.set_ylim(by0 - pad, by1 + pad)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])


def save(fig, path: Path) -> None:
    """Write the figure (format from the suffix, resolution from matplotlib's savefig.dpi) under
    a temporary name, then rename: no truncated file under `path`."""
    tmp = path.with_name(path.name + ".partial")
    fig.savefig(tmp, bbox_inches="tight", format=path.suffix.lstrip(".") or "png")
    os.replace(tmp, path)
    _pyplot().close(fig)


def wavefront(arena, positions, first_spike_ms, sources, path: Path, panels: int = 4) -> None:
    plt = _pyplot()
    fired = np.isfinite(first_spike_ms)
    end = float(np.nanmax(first_spike_ms)) if fired.any() else 1.0
    times = np.linspace(0.15, 0.9, panels) * end
    fig, axes = plt.subplots(1, panels, figsize=(3.2 * panels, 3.2))
    for ax, t in zip(np.atleast_1d(axes), times):
        draw_arena(ax, arena)
        src = np.zeros(len(positions), bool)
        src[np.concatenate(sources)] = True
        ax.scatter(*positions[src].T, s=10, c=SOURCE, lw=0)
        now = fired & (np.abs(first_spike_ms - t) <= 1.0)
        ax.scatter(*positions[now].T, s=6, c=SPIKE, lw=0)
        ax.set_title(f"t = {t:.0f} ms", fontsize=9)
    save(fig, path)


def adaptation(arena, positions, ca, path: Path) -> None:
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(5, 4))
    draw_arena(ax, arena)
    sc = ax.scatter(*positions.T, c=ca, s=9, cmap="gray", lw=0)
    fig.colorbar(sc, ax=ax, shrink=0.8, label="adaptation current i_Ca (nA)")
    ax.set_title("adaptation after the wave (brighter: less excitable)", fontsize=9)
    save(fig, path)


def _inset_box(arena: Arena, focus: np.ndarray, spacing: float) -> tuple[float, float, float, float]:
    half = 10 * spacing
    return focus[0] - half, focus[0] + half, focus[1] - half, focus[1] + half


def svf(arena, positions, vectors, targets, path: Path, focus=None, spacing: float | None = None) -> None:
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 5))
    _svf_axes(ax, arena, positions, vectors, targets)
    scale = _arrow_scale(vectors)
    if focus is not None and spacing:
        x0, x1, y0, y1 = _inset_box(arena, np.asarray(focus), spacing)
        ins = ax.inset_axes([1.02, 0.05, 0.45, 0.45])
        draw_arena(ins, arena)
        sel = (positions[:, 0] > x0) & (positions[:, 0] < x1) & (positions[:, 1] > y0) & (positions[:, 1] < y1)
        ins.quiver(*positions[sel].T, *vectors[sel].T, angles="xy", scale_units="xy", scale=scale / (x1 - x0) * 0.6,
                   width=0.006, color="k")
        ins.set_xlim(x0, x1)
        ins.set_ylim(y0, y1)
        ax.indicate_inset_zoom(ins, edgecolor="0.3")
    ax.set_title("synaptic vector field (Eq. 9)", fontsize=9)
    save(fig, path)


def _arrow_scale(vectors) -> float:
    """One arrow length for a figure: 40 times the 90th percentile of the SVF's lengths."""
    return np.percentile(np.linalg.norm(vectors, axis=1), 90) * 40 if len(vectors) else 1.0


def _svf_axes(ax, arena, positions, vectors, targets, shown=700):
    draw_arena(ax, arena)
    scale = _arrow_scale(vectors)
    pick = np.random.default_rng(0).permutation(len(positions))[:shown]
    ax.quiver(*positions[pick].T, *vectors[pick].T, angles="xy", scale_units="xy", scale=scale / arena.size * 1.5,
              width=0.0025, color="k")
    ax.scatter(*np.atleast_2d(targets).T, s=80, facecolors="none", edgecolors=SOURCE, lw=2)


def _trajectory_axes(ax, arena, trials, targets):
    draw_arena(ax, arena)
    for k, t in enumerate(trials):
        traj = np.asarray(t["trajectory"])
        style = "-" if t.get("reached_target") is not None else ":"
        ax.plot(*traj.T, style, color=TRAJ, lw=1.2)
        ax.annotate(f"S{k}", traj[0], fontsize=8, color=TRAJ, xytext=(3, 3), textcoords="offset points")
    for k, tg in enumerate(np.atleast_2d(targets)):
        ax.scatter(*tg, s=80, facecolors="none", edgecolors=SOURCE, lw=2)
        ax.annotate(f"T{k}", tg, fontsize=8, xytext=(4, -10), textcoords="offset points")


def overview(arena, positions, vectors, trials, targets, path: Path, title: str = "") -> None:
    plt = _pyplot()
    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.6))
    _svf_axes(a, arena, positions, vectors, targets, shown=500)
    a.set_title(f"{title}: synaptic vector field" if title else "synaptic vector field", fontsize=9)
    _trajectory_axes(b, arena, trials, targets)
    b.set_title("spike-driven trajectories", fontsize=9)
    save(fig, path)


def trajectories(arena, trials: list[dict], targets, path: Path) -> None:
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 5))
    _trajectory_axes(ax, arena, trials, targets)
    ax.set_title("trajectories (Eq. 10-11)", fontsize=9)
    save(fig, path)


def basins(arena, positions, basin, targets, path: Path, trials: list[dict] | None = None) -> None:
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 5))
    draw_arena(ax, arena)
    for k in range(len(np.atleast_2d(targets))):
        sel = basin == k
        ax.scatter(*positions[sel].T, s=8, c=BASIN_COLORS[k % len(BASIN_COLORS)], lw=0, label=f"T{k}")
    none = basin < 0
    if none.any():
        ax.scatter(*positions[none].T, s=8, c="k", lw=0, label="never reached")
    ax.scatter(*np.atleast_2d(targets).T, s=80, facecolors="none", edgecolors="k", lw=2)
    for t in trials or []:
        ax.plot(*np.asarray(t["trajectory"]).T, "-", color="k", lw=1.2)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.set_title("basins: the target whose front arrived first, and the trajectories", fontsize=9)
    save(fig, path)


def render_run(arena: Arena, run_dir: Path, out: Path, sources: list[np.ndarray] | None = None,
               dpi: int = 110, fmt: str = "png") -> list[Path]:
    """All figures for the outputs in `run_dir`, as `fmt` files; returns the files written."""
    with _pyplot().rc_context({"savefig.dpi": dpi}):
        return _render_run(arena, run_dir, out, sources, fmt)


def _render_run(arena: Arena, run_dir: Path, out: Path, sources, fmt: str) -> list[Path]:
    import json

    out.mkdir(parents=True, exist_ok=True)
    summary = json.loads((run_dir / "summary.json").read_text())
    z = np.load(run_dir / "svf.npz")
    pos, vec, first = z["positions"], z["vectors"], z["first_spike_ms"]
    targets = np.array(summary["targets"])
    spacing = summary.get("cell_spacing")
    if sources is None:
        sources = [np.flatnonzero(np.linalg.norm(pos - t, axis=1) <= 2.5 * (spacing or 0.01)) for t in targets]
    written = []
    wavefront(arena, pos, first, sources, out / f"wavefront.{fmt}")
    written.append(out / f"wavefront.{fmt}")
    if "adaptation_nA" in z.files:
        adaptation(arena, pos, z["adaptation_nA"], out / f"adaptation.{fmt}")
        written.append(out / f"adaptation.{fmt}")
    starts = [t["start"] for t in summary["trials"]]
    svf(arena, pos, vec, targets, out / f"svf.{fmt}", focus=starts[0] if starts else None, spacing=spacing)
    written.append(out / f"svf.{fmt}")
    trajectories(arena, summary["trials"], targets, out / f"trajectories.{fmt}")
    written.append(out / f"trajectories.{fmt}")
    overview(arena, pos, vec, summary["trials"], targets, out / f"overview.{fmt}", title=summary["name"])
    written.append(out / f"overview.{fmt}")
    if "basin" in z.files and len(targets) > 1:
        basins(arena, pos, z["basin"], targets, out / f"basins.{fmt}", summary["trials"])
        written.append(out / f"basins.{fmt}")
    return written
