"""`wavewarp compare`: path length and planning time of wavewarp beside classical planners,
on one arena and one list of queries (wavewarp/reference/queries.py).

Methods, in the order they are reported:

  wavewarp          the agent's trajectory: a wave from the target, then navigation by spikes
                    (Eq. 10-11). Time per plan: the wave and the navigation.
  svf-readout       a path that follows the same wave's synaptic vector field without spikes
                    (wavewarp/phases/svf_path.py): a readout of the learned field, not the agent.
                    Time per plan: the wave and the readout.
  synapse-dijkstra  Dijkstra on the learned synapse graph (wavewarp/reference/synapse_graph.py). Time per
                    plan: the search from the target's cell and the path walked back.
  geodesic          the any-angle shortest path in free space, by Dijkstra on a fine raster
                    with 96 move directions (wavewarp/reference/geodesic.py), independent of the
                    network. Time per plan: the search from the target and the path.

Every ratio is a path's length over the exact geodesic between the query's start and target
(visibility among the reflex corners, `reference.accuracy.exact_geodesic`), the reference a
run's `accuracy.path_ratio` uses, so the same start gets the same ratio in both; the raster
geodesic's own ratio is then its error, at most 0.5 % long (a little below 1 where its raster
cuts a corner).

What each method pays once per map is reported apart (`prepare_seconds`): exploration for
both wavewarp methods, the graph and its nearest-cell index for synapse-dijkstra, the raster's
move graph for geodesic. The wavewarp methods end within the goal radius of the target; their
path is completed by the straight hop to the target, so every method's path runs from the
start to the target. A path that did not reach the target has no length and no ratio.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from .api import PlanningNetwork
from .reference.accuracy import exact_geodesic
from .reference.geodesic import geodesic_field, raster_graph
from .reference.queries import Query, random_queries, scenario_queries
from .phases.svf_path import SvfFollower
from .reference.synapse_graph import graph_path, synapse_graph

METHODS = ("wavewarp", "svf-readout", "synapse-dijkstra", "geodesic")

ROW_KEYS = ("query", "kind", "method", "start", "target", "path_length", "ratio", "geodesic_length", "plan_seconds",
            "reached", "outcome")
"""Keys of each row of compare.json."""

SUMMARY_KEYS = ("queries", "reached", "unreachable", "median_ratio", "worst_ratio", "median_plan_seconds",
                "prepare_seconds")
"""Keys of each method's summary in compare.json."""


REFERENCE = "exact geodesic"
"""What every ratio is over (compare.json's `reference`): the exact geodesic, as a run's
`accuracy.path_ratio`."""


def path_length(path: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())


@dataclass
class QueryResult:
    query: Query
    rows: list[dict]
    paths: dict[str, np.ndarray | None] = field(default_factory=dict)
    """The path of each method (None: it found none)."""


class Comparison:
    """Every method of the module docstring, prepared once for one explored network."""

    def __init__(self, net: PlanningNetwork, explore_seconds: float | None, geodesic_cell: float | None = None):
        """`explore_seconds`: what exploring this network cost (None: it was loaded, not explored
        here); `geodesic_cell`: the reference raster's cell (default: 1/400 of the arena)."""
        self.net = net
        sc = net.scenario
        self.goal_radius = sc.params.navigate.goal_reach(net.spacing)
        self.max_length = sc.arena.area / net.spacing  # a strip one spacing wide over all free space
        self.prepare_seconds: dict[str, float | None] = {"wavewarp": explore_seconds, "svf-readout": explore_seconds}
        t = time.perf_counter()
        self.synapse_graph = synapse_graph(net.positions, net.synapses)
        self.tree = cKDTree(net.positions)
        self.prepare_seconds["synapse-dijkstra"] = time.perf_counter() - t
        t = time.perf_counter()
        self.raster_graph = raster_graph(sc.arena, geodesic_cell)
        self.prepare_seconds["geodesic"] = time.perf_counter() - t
        self.exact = exact_geodesic(sc.arena)
        """The reference every ratio is over (the module docstring)."""

    def run(self, index: int, q: Query) -> QueryResult:
        """One query by every method."""
        paths, outcomes, seconds = {}, {}, {}
        t = time.perf_counter()
        reference = geodesic_field(self.net.scenario.arena, q.target[None], graph=self.raster_graph)
        paths["geodesic"] = reference.path(q.start)
        seconds["geodesic"] = time.perf_counter() - t
        outcomes["geodesic"] = "unreachable" if paths["geodesic"] is None else "reached"
        geodesic = self.exact.distance(q.start, q.target) if paths["geodesic"] is not None else float("inf")

        t = time.perf_counter()
        (_, s_cell), (_, t_cell) = self.tree.query(q.start), self.tree.query(q.target)
        paths["synapse-dijkstra"] = graph_path(self.synapse_graph, self.net.positions, int(s_cell), int(t_cell),
                                               q.start, q.target)
        seconds["synapse-dijkstra"] = time.perf_counter() - t
        outcomes["synapse-dijkstra"] = "unreachable" if paths["synapse-dijkstra"] is None else "reached"

        plan = self.net.plan(targets=[q.target], starts=[q.start])
        wave_s = plan.result.phase_seconds["wave"]
        seconds["wavewarp"] = wave_s + plan.result.phase_seconds["navigate"]
        outcomes["wavewarp"] = plan.outcomes[0]
        paths["wavewarp"] = plan.trajectories[0]

        t = time.perf_counter()
        follower = SvfFollower(self.net.positions, plan.svf, plan.first_spike_ms, self.net.scenario.arena.fine_raster,
                               self.net.spacing)
        readout = follower.follow(q.start, q.target, self.goal_radius, self.max_length)
        seconds["svf-readout"] = wave_s + time.perf_counter() - t
        outcomes["svf-readout"] = readout.outcome
        paths["svf-readout"] = readout.path

        for m in ("wavewarp", "svf-readout"):  # the hop from the goal radius to the target
            paths[m] = np.vstack([paths[m], q.target]) if outcomes[m] == "reached" else None
        rows = []
        for m in METHODS:
            length = path_length(paths[m]) if paths[m] is not None else None
            ratio = length / geodesic if length is not None and np.isfinite(geodesic) and geodesic > 0 else None
            rows.append({"query": index, "kind": q.kind, "method": m, "start": [float(v) for v in q.start],
                         "target": [float(v) for v in q.target], "path_length": length, "ratio": ratio,
                         "geodesic_length": geodesic if np.isfinite(geodesic) else None,
                         "plan_seconds": seconds[m], "reached": outcomes[m] == "reached", "outcome": outcomes[m]})
        if outcomes["wavewarp"] != "reached":  # keep the trajectory for the figure, marked by its outcome
            paths["wavewarp"] = plan.trajectories[0]
        if outcomes["svf-readout"] != "reached":
            paths["svf-readout"] = readout.path
        return QueryResult(q, rows, paths)


def summarize(rows: list[dict], prepare_seconds: dict[str, float | None]) -> dict[str, dict]:
    """Per method: queries, reached, unreachable, median and worst ratio over the reached
    queries, median time per plan, and the once-per-map cost."""
    out = {}
    for m in METHODS:
        mine = [r for r in rows if r["method"] == m]
        ratios = [r["ratio"] for r in mine if r["ratio"] is not None]
        times = [r["plan_seconds"] for r in mine]
        out[m] = {
            "queries": len(mine),
            "reached": sum(r["reached"] for r in mine),
            "unreachable": sum(r["outcome"] == "unreachable" for r in mine),
            "median_ratio": float(np.median(ratios)) if ratios else None,
            "worst_ratio": float(np.max(ratios)) if ratios else None,
            "median_plan_seconds": float(np.median(times)) if times else None,
            "prepare_seconds": prepare_seconds.get(m),
        }
    return out


def table(summary: dict[str, dict]) -> str:
    """The summary as a few lines of text."""
    def fmt(x, spec):
        return "-" if x is None else format(x, spec)

    lines = [f"ratio: path length over the {REFERENCE} (as a run's accuracy.path_ratio); seconds are wall time",
             f"{'method':<17} {'reached':>8} {'median ratio':>12} {'worst ratio':>11} {'wall s/plan':>11} "
             f"{'wall s once':>11}"]
    for m, s in summary.items():
        lines.append(f"{m:<17} {s['reached']:>4}/{s['queries']:<3} {fmt(s['median_ratio'], '.3f'):>12} "
                     f"{fmt(s['worst_ratio'], '.3f'):>11} {fmt(s['median_plan_seconds'], '.4f'):>11} "
                     f"{fmt(s['prepare_seconds'], '.2f'):>11}")
    return "\n".join(lines)


def run_compare(net: PlanningNetwork, explore_seconds: float | None, out: Path, pairs: int = 0, seed: int = 0,
                geodesic_cell: float | None = None, echo=print) -> dict:
    """Every query (the scenario's, then `pairs` random ones) by every method; writes
    out/compare.json and out/compare.png and returns what the JSON holds."""
    from .outputs.compare_figure import compare_figure
    from .outputs.run_dir import atomic_write_bytes, json_bytes

    sc = net.scenario
    comparison = Comparison(net, explore_seconds, geodesic_cell)
    queries = scenario_queries(sc, comparison.raster_graph) + random_queries(sc, pairs, seed, net.spacing)
    results = []
    for k, q in enumerate(queries):
        results.append(comparison.run(k, q))
        mine = {r["method"]: r for r in results[-1].rows}
        echo(f"  query {k} ({q.kind}): " + ", ".join(
            f"{m} {'-' if mine[m]['ratio'] is None else format(mine[m]['ratio'], '.3f')}" for m in METHODS))
    rows = [r for res in results for r in res.rows]
    doc = {
        "scenario": sc.name, "source": sc.source, "device": net.device, "seed": net.seed,
        "cells": int(len(net.positions)), "synapses": int((net.synapses >= 0).sum()), "spacing": net.spacing,
        "goal_radius": comparison.goal_radius, "geodesic_cell": comparison.raster_graph.raster.cell,
        "pairs": pairs, "pair_seed": seed, "methods": list(METHODS), "reference": REFERENCE,
        "prepare_seconds": comparison.prepare_seconds,
        "summary": summarize(rows, comparison.prepare_seconds), "rows": rows,
    }
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(out / "compare.json", json_bytes(doc, indent=2))
    compare_figure(sc.arena, [r for r in results if r.query.kind == "scenario"], rows, out / "compare.png",
                   title=sc.name)
    return doc


def compared_network(scenario, device: str, seed: int | None, network: Path | None = None,
                     progress=None) -> tuple[PlanningNetwork, float | None]:
    """The network to compare on and what exploring it cost: explored here, or loaded from a
    file saved by `wavewarp explore` (None: its cost was paid elsewhere). A loaded network must
    match the scenario's arena, seed and exploration parameters (else NetworkMismatch)."""
    from .api import check_network, load
    from .planner import Planner
    from .outputs.progress import Progress

    if network is not None:
        check_network(network, scenario, scenario.seed if seed is None else seed)
        return load(network, device=device, scenario=scenario, check=False), None
    planner = Planner(scenario, device=device, seed=seed, progress=progress)
    planner.explore()
    planner.progress = Progress(enabled=False)  # one line per query instead of a bar per phase
    return PlanningNetwork(planner), planner.phase_seconds["explore"]
