"""A batch of networks against the same networks one after another: wall time, and whether
every member's plan is the one it makes alone.

Each member is a whole plan (exploration, wave, navigation of every start) of the T-maze at its
own seed, by default shrunk to a small sheet with a short exploration so that a CPU run takes a
minute or two. The kernels are compiled (and the run_members module loaded) before either timing.

  python benchmarks/batch_members.py --members 8 --cells 600 --coverage 1.5 --repeats 3 --threads 1,cores
  python benchmarks/batch_members.py --members 1,8,32,128 --full --device cuda --no-sequential

Prints one JSON line per batch size: {"networks", "wall_s" (the last batch way), "sequential_s",
"batch_threads_1_s", "batch_threads_cores_s" and their "_cpu_s" (process CPU), "equal", ...}.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import resource
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def members(n: int, cells: int | None, coverage: float | None, scenario: str = "t-maze", first_seed: int = 1) -> list:
    from wavewarp.scenario import load_scenario

    sc = load_scenario(scenario)
    groups = {}
    if cells:
        groups["cells"] = {"cell_count": int(cells)}
    if coverage:
        groups["explore"] = {"coverage": float(coverage), "max_coverage": float(coverage)}
    if groups:
        sc = dataclasses.replace(sc, params=sc.params.replace(**groups))
    return [{"scenario": sc, "seed": first_seed + k} for k in range(n)]


def one_after_another(specs: list, device: str) -> tuple[float, list]:
    import wavewarp

    t = time.perf_counter()
    plans = [wavewarp.build(s["scenario"], device=device, seed=s["seed"]).plan() for s in specs]
    return time.perf_counter() - t, plans


LAST_BATCH: dict = {}
"""The latest batch's launches and launch seconds (the device's share of its wall time)."""


def batched(specs: list, device: str, cpu_threads: int | None = 1) -> tuple[float, list]:
    """`wavewarp.run_many(specs)`, its Batch at hand for the launch statistics."""
    from wavewarp.many import member_plan, member_scenario
    from wavewarp.model.batch import Batch

    t = time.perf_counter()
    batch = Batch(cpu_threads, device)
    outcomes = batch.run([member_plan(*member_scenario(s), device) for s in specs])
    wall = time.perf_counter() - t
    LAST_BATCH.update(launches=batch.launches, launch_s=round(batch.launch_seconds, 3),
                      rounds=max((m.launches for m in batch.members), default=0))
    return wall, [o.value if o.ok else o.error for o in outcomes]


def process_seconds() -> float:
    """CPU time of this process so far (every thread, user and system)."""
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def timed(f, *args) -> tuple[float, float, object]:
    """(wall s, process CPU s, value) of f(*args)."""
    c = process_seconds()
    wall, value = f(*args)
    return wall, process_seconds() - c, value


def same_plans(a: list, b: list) -> bool:
    for p, q in zip(a, b):
        if isinstance(p, BaseException) or isinstance(q, BaseException):
            return False
        if not (np.array_equal(p.svf, q.svf) and np.array_equal(p.first_spike_ms, q.first_spike_ms, equal_nan=True)
                and p.outcomes == q.outcomes and all(np.array_equal(x, y) for x, y in zip(p.trajectories, q.trajectories))):
            return False
    return True


def measure(n: int, cells: int | None, coverage: float | None, device: str, sequential: bool = True,
            repeats: int = 1, threads: tuple = (1,)) -> dict:
    """The best of `repeats` of each way, taken in turns (a machine shared with other work
    slows either at random): one after another, and the batch at each of `threads` CPU
    threads (None: one a core; on CUDA ignored). Wall and process CPU seconds each."""
    specs = members(n, cells, coverage)
    row = {"networks": n, "device": device, "cells": cells, "coverage": coverage, "repeats": repeats}
    ways = ([("sequential", lambda: one_after_another(specs, device))] if sequential else []) + [
        (f"batch_threads_{t or 'cores'}", lambda t=t: batched(specs, device, t)) for t in threads]
    times = {name: [] for name, _ in ways}
    results = {}
    for _ in range(repeats):
        for name, f in ways:
            wall, cpu, results[name] = timed(f)
            times[name].append((round(wall, 3), round(cpu, 3)))
    for name, seen in times.items():
        row[f"{name}_s"] = min(w for w, _ in seen)
        row[f"{name}_cpu_s"] = min(c for _, c in seen)
        row[f"{name}_all"] = seen
    first = ways[-1][0]
    row["wall_s"] = row[f"{first}_s"]
    row.update(LAST_BATCH)
    plans = results[first]
    row["failed"] = sum(isinstance(p, BaseException) for p in plans)
    row["reached"] = sum(o == "reached" for p in plans if not isinstance(p, BaseException) for o in p.outcomes)
    if sequential:
        row["equal"] = all(same_plans(results["sequential"], results[name]) for name, _ in ways[1:])
    return row


def warm_up(device: str) -> None:
    """Compile every kernel both ways take (a tiny member alone and in a batch)."""
    import wavewarp

    tiny = members(1, 200, 0.3)
    one_after_another(tiny, device)
    wavewarp.run_many(tiny, device=device)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--members", default="8", help="batch sizes, comma-separated")
    ap.add_argument("--cells", type=int, default=600)
    ap.add_argument("--coverage", type=float, default=1.5)
    ap.add_argument("--full", action="store_true", help="the T-maze as it is (3,969 cells, its own exploration)")
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--no-sequential", action="store_true", help="time only the batch")
    ap.add_argument("--repeats", type=int, default=1, help="take the best of this many runs of each way")
    ap.add_argument("--threads", default="1", help="CPU threads of the batch, comma-separated ('cores': one a core)")
    args = ap.parse_args()
    from wavewarp.model.device import resolve_device

    device = resolve_device(args.device)
    cells, coverage = (None, None) if args.full else (args.cells, args.coverage)
    warm_up(device)
    for n in (int(v) for v in args.members.split(",")):
        threads = tuple(None if t == "cores" else int(t) for t in args.threads.split(","))
        print(json.dumps(measure(n, cells, coverage, device, not args.no_sequential, args.repeats, threads)), flush=True)


if __name__ == "__main__":
    main()
