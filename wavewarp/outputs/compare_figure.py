"""The figure of `wavewarp compare`: the scenario's queries drawn on the arena by every method,
and each method's path ratio and time per plan over all queries."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .drawing import SOURCE, START, draw_arena, legend_below, pyplot, save

STYLE = {
    "wavewarp": ("#1f4e9c", "-", 1.4, "wavewarp (spikes)"),
    "svf-readout": ("#55a868", "--", 1.2, "SVF readout (no spikes)"),
    "synapse-dijkstra": ("#dd8452", "-.", 1.2, "Dijkstra, synapse graph"),
    "geodesic": ("#222222", ":", 1.2, "geodesic (fine raster)"),
}
"""Colour, line style, width and label of each method."""


def _strip(ax, rows: list[dict], key: str, methods: list[str]) -> None:
    """Each query's value as a dot per method, the median as a bar."""
    rng = np.random.default_rng(0)  # the jitter only spreads the dots
    for x, m in enumerate(methods):
        values = np.array([r[key] for r in rows if r["method"] == m and r[key] is not None], float)
        if not len(values):
            continue
        ax.scatter(x + rng.uniform(-0.15, 0.15, len(values)), values, s=12, color=STYLE[m][0], lw=0, alpha=0.8)
        ax.plot([x - 0.3, x + 0.3], [np.median(values)] * 2, color="k", lw=1.5)
    ax.set_xticks(range(len(methods)))
    ax.set_xticklabels([STYLE[m][3].split(" (")[0].replace(", ", "\n") for m in methods], fontsize=7)
    ax.tick_params(labelsize=7)


def compare_figure(arena, shown: list, rows: list[dict], path: Path, title: str = "") -> None:
    """`shown`: QueryResults whose paths are drawn; `rows`: every query's rows."""
    plt = pyplot()
    fig = plt.figure(figsize=(10, 4.6))
    grid = fig.add_gridspec(2, 2, width_ratios=(1.5, 1), hspace=0.45, wspace=0.25)
    ax = fig.add_subplot(grid[:, 0])
    draw_arena(ax, arena)
    seen = set()
    for res in shown:
        for m in STYLE:
            p = res.paths.get(m)
            if p is None or len(np.unique(p, axis=0)) < 2:  # no path, or the start alone
                continue
            colour, style, width, label = STYLE[m]
            reached = next(r["reached"] for r in res.rows if r["method"] == m)
            if not reached:
                style, label = ":", f"{label}, not reached"
            ax.plot(*p.T, color=colour, ls=style, lw=width, label=None if label in seen else label, zorder=2)
            seen.add(label)
    if shown:
        ax.scatter(*np.array([r.query.start for r in shown]).T, s=30, c=START, edgecolors="k", lw=0.5, zorder=3,
                   label="starts")
        ax.scatter(*np.unique(np.array([r.query.target for r in shown]), axis=0).T, s=80, facecolors="none",
                   edgecolors=SOURCE, lw=2, zorder=3, label="targets")
    ax.set_title(f"{title}: the scenario's queries" if title else "the scenario's queries", fontsize=9)
    legend_below(fig, ax, ncol=3)
    methods = list(STYLE)
    ratio = fig.add_subplot(grid[0, 1])
    _strip(ratio, rows, "ratio", methods)
    ratio.axhline(1.0, color="#999999", lw=0.8, zorder=0)
    ratio.set_ylabel("path / geodesic", fontsize=7)
    ratio.set_title("path length over the geodesic (reached queries)", fontsize=8)
    seconds = fig.add_subplot(grid[1, 1])
    _strip(seconds, rows, "plan_seconds", methods)
    seconds.set_yscale("log")
    seconds.set_ylabel("seconds", fontsize=7)
    seconds.set_title("time per plan (wall clock)", fontsize=8)
    save(fig, path)
