"""What every figure draws with: the colours, matplotlib without a display, the arena's free
space and walls, costly regions, a scale bar, a legend below the axes, a panel of trajectories,
and saving under a temporary name. The figures of a run (wavewarp/outputs/figures.py, of several
environments wavewarp/outputs/figures_environments.py), of a comparison and of the experiments draw
with these."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..world.arena import Arena

FREE = "#eeeeee"
WALL = "#555555"
SPIKE = "#e0201b"
SOURCE = "#00c8e6"
TRAJ = "#1f4e9c"
OUTCOME_STYLE = {"reached": ("#1f4e9c", "-"), "timeout": ("#d9822b", ":"), "unreachable": ("#888888", ":")}
START = "#f2c500"
COST = "#e8b27a"
COST_EDGE = "#8a4b12"
BASIN_COLORS = ("#4c72b0", "#dd8452", "#55a868", "#c44e52", "#8172b3", "#937860", "#da8bc3", "#8c8c8c")


def pyplot():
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
    ax.tick_params(labelsize=7)
    unit = unit_label(getattr(arena, "units", None))
    ax.set_xlabel(f"x ({unit})", fontsize=7)
    ax.set_ylabel(f"y ({unit})", fontsize=7)


def unit_label(units: str | None) -> str:
    """An axis's unit: "m" on a ROS map, "map cells" on a Moving AI map, else "arena units"."""
    return {"m": "m", "cells": "map cells"}.get(units or "", "arena units")


def draw_costs(ax, costs) -> None:
    """Costly polygons (summary.json's arena.costs), hatched, each labelled with its factor."""
    from matplotlib.patches import Polygon

    for k, c in enumerate(c for c in costs if "polygon" in c):
        ax.add_patch(Polygon(c["polygon"], closed=True, facecolor=COST, edgecolor=COST_EDGE, alpha=0.35, hatch="//",
                             lw=0.8, zorder=0.6, label="costly regions" if k == 0 else None))
        ax.text(*np.mean(c["polygon"], axis=0), f"x{c['factor']:g}", fontsize=7, ha="center", va="center",
                color=COST_EDGE, zorder=0.7)


CHANGE = "#7a1fa2"


def change_spans(changes, arena=None) -> list[dict]:
    """The obstacles of summary.json's `changes`, each with when it was there: `polygon`, `name`,
    `added_ms` (None: the arena's own) and `removed_ms` (None: still there at the end)."""
    spans: list[dict] = []
    own = list(getattr(arena, "obstacles", ()) or ())
    for c in changes or ():
        if c.get("kind") == "add":
            spans.append({"polygon": np.asarray(c["polygon"], float), "name": c["name"], "added_ms": c["time_ms"],
                          "removed_ms": None})
        elif c.get("kind") == "remove":
            open_spans = [s for s in spans if s["name"] == c["name"] and s["removed_ms"] is None]
            if open_spans:
                open_spans[-1]["removed_ms"] = c["time_ms"]
            elif c["name"].startswith("obstacles[") and c["name"][10:-1].isdigit() and int(c["name"][10:-1]) < len(own):
                spans.append({"polygon": np.asarray(own[int(c["name"][10:-1])], float), "name": c["name"],
                              "added_ms": None, "removed_ms": c["time_ms"]})
    return spans


def span_label(span: dict) -> str:
    """When an obstacle of a change was there, in model time of navigation."""
    a, r = span["added_ms"], span["removed_ms"]
    if a is None:
        return f"{span['name']} removed at {r:g} ms"
    return f"{span['name']}: {a:g}-{r:g} ms" if r is not None else f"{span['name']} from {a:g} ms"


def draw_changes(ax, changes, arena=None) -> None:
    """The world's changes during navigation (summary.json's `changes`): each added obstacle
    filled and hatched, labelled with the time it appeared (and went), an obstacle of the arena
    that was removed outlined with the time it went, and where each agent under way stood at
    each change, so a path's turn shows its cause."""
    from matplotlib.patches import Polygon

    for s in change_spans(changes, arena):
        added = s["added_ms"] is not None
        ax.add_patch(Polygon(s["polygon"], closed=True, facecolor=CHANGE if added else "none", edgecolor=CHANGE,
                             alpha=0.55 if added else 0.9, hatch="xx" if added else None, ls="-" if added else "--",
                             lw=1.0, zorder=1.5, label=span_label(s)))
    at = [a["position"] for c in changes or () for a in c.get("agents", []) if not a.get("finished")]
    if at:
        ax.scatter(*np.asarray(at, float).T, marker="x", s=30, c=CHANGE, lw=1.2, zorder=3.5,
                   label="agents at a change")


def scale_bar(ax, spacing: float | None) -> None:
    """A bar of 10 cell spacings in the lower right corner."""
    if not spacing:
        return
    from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar

    ax.add_artist(AnchoredSizeBar(ax.transData, 10 * spacing, "10 h", "lower right", pad=0.3, frameon=False,
                                  size_vertical=0.12 * spacing, fontproperties={"size": 7}))


def save(fig, path: Path) -> None:
    """Write the figure (format from the suffix, resolution from matplotlib's savefig.dpi) under
    a temporary name, then rename: no truncated file under `path`."""
    tmp = path.with_name(path.name + ".partial")
    fig.savefig(tmp, bbox_inches="tight", format=path.suffix.lstrip(".") or "png")
    os.replace(tmp, path)
    pyplot().close(fig)


def trajectory_axes(ax, arena, trials, targets, spacing=None, costs=(), changes=()):
    """The trials' paths coloured by outcome, starts labelled S0, S1, ... and targets T0, T1, ...,
    over the arena with its costly regions and the changes of the world (`draw_changes`)."""
    draw_arena(ax, arena)
    draw_costs(ax, costs)
    draw_changes(ax, changes, arena)
    seen = set()
    for k, t in enumerate(trials):
        traj = np.asarray(t["trajectory"])
        outcome = t.get("outcome") or ("reached" if t.get("reached_target") is not None else "timeout")
        color, style = OUTCOME_STYLE.get(outcome, OUTCOME_STYLE["timeout"])
        ax.plot(*traj.T, style, color=color, lw=1.3, label=outcome if outcome not in seen else None, zorder=2)
        seen.add(outcome)
    starts = np.array([t["start"] for t in trials]) if trials else np.zeros((0, 2))
    if len(starts):
        ax.scatter(*starts.T, s=70, c=START, edgecolors="k", lw=0.6, zorder=3, label="starts S0, S1, ...")
        for k, s in enumerate(starts):  # the label sits on its own marker, on top of every path
            ax.text(*s, f"S{k}", fontsize=5, ha="center", va="center", zorder=4)
    tg = np.atleast_2d(targets)
    ax.scatter(*tg.T, s=90, facecolors="none", edgecolors=SOURCE, lw=2, zorder=3, label="targets T0, T1, ...")
    for k, p in enumerate(tg):
        ax.text(*p, f"T{k}", fontsize=5, ha="center", va="center", color="#006b7a", zorder=4)
    scale_bar(ax, spacing)


def legend_below(fig, ax, ncol: int = 3) -> None:
    """The axes' legend just under its tick labels and x label, clear of both."""
    from matplotlib.transforms import offset_copy

    fig.legend(*ax.get_legend_handles_labels(), loc="upper center", bbox_to_anchor=(0.5, 0.0), ncol=ncol,
               fontsize=7, frameon=False, bbox_transform=offset_copy(ax.transAxes, fig, y=-26, units="points"))
