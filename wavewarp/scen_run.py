"""A Moving AI scenario file (.scen) run whole: one network per map, one plan per line, each
path judged against the line's optimal length (the file is read by wavewarp/world/scen.py).
`wavewarp run --scen FILE.scen` writes the rows to scen.json and scen.csv."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from . import api
from .outputs.run_dir import atomic_write_bytes
from .world.map_arena import MapArena
from .world.maps import read_map
from .world.scen import ScenLine, cell_centre, check_lines, find_map, read_scen, scenario_for


def run_scen(scen: Path, bucket: int | None, out: Path, device: str, seed: int, echo=print) -> list[dict]:
    """Every line of `scen` (of `bucket`): a network per map, explored once, and a plan per line.
    Writes out/scen.json and out/scen.csv; returns the rows."""
    lines = read_scen(scen, bucket)
    by_map: dict[str, list[ScenLine]] = {}
    for ln in lines:
        by_map.setdefault(ln.map_name, []).append(ln)
    plans = []
    for name, group in by_map.items():  # every map is checked before any exploration starts
        path = find_map(scen, name)
        arena = MapArena(read_map(path), name)
        check_lines(scen, arena, group)
        plans.append((path, arena, group, scenario_for(path, group, seed, arena)))
    rows = []
    for path, arena, group, scenario in plans:
        echo(f"{path.name}: {scenario.cell_note}")
        net = api.build(scenario, device=device, seed=seed)
        for ln in group:
            start, goal = cell_centre(arena, ln.start), cell_centre(arena, ln.goal)
            plan = net.plan(targets=[goal], starts=[start])
            traj = plan.trajectories[0]
            length = float(np.linalg.norm(np.diff(traj, axis=0), axis=1).sum())
            optimal = ln.optimal * arena.resolution
            row = {"line": ln.number, "bucket": ln.bucket, "map": ln.map_name, "start": list(ln.start),
                   "goal": list(ln.goal), "optimal": optimal, "outcome": plan.outcomes[0], "path_length": length,
                   "ratio": length / optimal if optimal > 0 and plan.outcomes[0] == "reached" else None,
                   "time_s": plan.result.trials[0].trial.time_ms / 1000.0}
            rows.append(row)
            ratio = f"{row['ratio']:.3f} x optimal" if row["ratio"] is not None else ""
            echo(f"  line {ln.number} (bucket {ln.bucket}): {row['outcome']:<11} path {length:.2f} {ratio}")
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(out / "scen.json", json.dumps({"scen": str(scen), "bucket": bucket, "seed": seed,
                                                      "device": device, "lines": rows}, indent=1).encode())
    head = ["line", "bucket", "map", "start_x", "start_y", "goal_x", "goal_y", "optimal", "outcome", "path_length",
            "ratio"]
    csv = [",".join(head)] + [",".join(str(v) for v in (r["line"], r["bucket"], r["map"], *r["start"], *r["goal"],
                                                        r["optimal"], r["outcome"], r["path_length"],
                                                        "" if r["ratio"] is None else r["ratio"])) for r in rows]
    atomic_write_bytes(out / "scen.csv", ("\n".join(csv) + "\n").encode())
    return rows
