"""Where the exploration of an office ROS map goes: the map of issue 32 (120 x 80 pixels at
0.05 m, two rooms off a corridor; `wavewarp.world.map_generators.office`), with the scenario
`wavewarp init` writes for it (the default density), explored under cProfile.

  python benchmarks/map_profile.py [--device cpu] [--top 12] [--variants]

Prints the exploration's wall time, its steps and the time per step; the heaviest functions of
the profile; the time in the step loop's replays (the kernels, run on one CPU thread) against the
host's work beside them (the walker's path, the pair table read into synapses); and the share of
each launch of a step, timed launch by launch over a short exploration (eager, explore.coverage
= 1). `--variants` explores again with the sight gate off and with exploration noise off, to
attribute their cost (neither is a setting to run with).
"""

from __future__ import annotations

import argparse
import cProfile
import dataclasses
import pstats
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import warp as wp  # noqa: E402

from wavewarp.model.device import init_warp  # noqa: E402
from wavewarp.planner import Planner  # noqa: E402
from wavewarp.template import template_text  # noqa: E402
from wavewarp.world.map_generators import office  # noqa: E402
from wavewarp.world.maps import write_ros  # noqa: E402
from wavewarp.world.scenario import Scenario, parse_scenario  # noqa: E402

HOST_PARTS = {
    "walker's path (Python loop)": ("wander.py", "walk"),
    "pair table read": ("explore.py", "read_pairs"),
    "partners and weights": ("explore.py", "strongest_partners"),
    "partner reach": ("explore.py", "within_partner_reach"),
    "synapses installed": ("planner.py", "install"),
    "regions of the cells": ("arena.py", "region_of"),
}
"""Host work of an exploration by (file, function): inclusive time of each."""


def office_scenario(folder: Path) -> Scenario:
    """The office map written as a ROS map into `folder`, and the template scenario for it."""
    free, unknown = office()
    write_ros(folder / "office.yaml", free, 0.05, (0.0, 0.0), unknown)
    text = template_text(folder / "office.yaml", folder / "office.toml")
    return parse_scenario(text, str(folder / "office.toml"), base=folder)


def cumulative(stats: pstats.Stats, file: str, name: str) -> float:
    return sum(v[3] for k, v in stats.stats.items() if k[0].endswith(file) and k[2] == name)


def explored(sc: Scenario, device: str, sight: bool = True, profile: bool = True):
    """Wall time of one exploration, its steps, and its profile (None without `profile`)."""
    planner = Planner(sc, device=device)
    if not sight:
        planner.sheet.network.sight = None
        planner.sheet.network.environment_sight[0] = None
    prof = cProfile.Profile() if profile else None
    wp.synchronize_device(device)
    t = time.perf_counter()
    if prof is not None:
        prof.enable()
    planner.explore()
    wp.synchronize_device(device)
    if prof is not None:
        prof.disable()
    return time.perf_counter() - t, planner, prof


def kernel_shares(sc: Scenario, device: str) -> tuple[dict[str, float], int]:
    """Seconds in each launch of a step over a short eager exploration (coverage 1), and steps."""
    short = dataclasses.replace(sc, params=sc.params.replace(explore={"coverage": 1.0, "max_coverage": 1.0}))
    planner = Planner(short, device=device)
    planner.sheet.graph_mode = False
    st = planner.sheet.stepper
    totals: dict[str, float] = defaultdict(float)

    def timed_step():
        for launch in [*st._launches, st._end]:
            t = time.perf_counter()
            launch.launch()
            wp.synchronize_device(device)
            totals[launch.kernel.key] += time.perf_counter() - t

    st._launch_step = timed_step
    planner.explore()
    return dict(totals), planner.sheet.step_index


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--top", type=int, default=12)
    ap.add_argument("--variants", action="store_true", help="also explore with the sight gate off and noise off")
    args = ap.parse_args()
    init_warp()
    with tempfile.TemporaryDirectory() as tmp:
        sc = office_scenario(Path(tmp))
    print(f"office map: {sc.cell_note}", flush=True)
    Planner(dataclasses.replace(sc, params=sc.params.replace(explore={"coverage": 0.1, "max_coverage": 0.1})),
            device=args.device).explore()  # compile and load the kernels
    wall, planner, prof = explored(sc, args.device)
    steps = planner.sheet.step_index
    ex = planner.exploration
    n = planner.cells.count
    print(f"explore: {wall:.2f} s wall, {n} cells, {ex.duration_ms / 1000:.1f} s model time, {steps} steps, "
          f"{wall / steps * 1e6:.1f} us a step ({wall / steps / n * 1e9:.1f} ns a cell-step), "
          f"{ex.spike_count} spikes, {ex.pair_count} pairs", flush=True)
    stats = pstats.Stats(prof)
    replay = sum(v[2] for k, v in stats.stats.items() if k[2] in ("capture_launch", "launch") and "context" in k[0])
    print(f"  step loop replays (kernels): {replay:.2f} s ({replay / wall:.0%})")
    host = 0.0
    for label, (file, name) in HOST_PARTS.items():
        s = cumulative(stats, file, name)
        host += s
        print(f"  {label}: {s:.2f} s ({s / wall:.0%})")
    print(f"  the rest (numpy reads between blocks, interpolation, progress): {wall - replay - host:.2f} s "
          f"({(wall - replay - host) / wall:.0%})")
    print(f"heaviest functions by own time (of {wall:.2f} s):")
    stats.sort_stats("tottime").print_stats(args.top)
    totals, short_steps = kernel_shares(sc, args.device)
    whole = sum(totals.values())
    print(f"per launch, eager over {short_steps} steps (coverage 1; each with its launch and sync overhead):")
    for key, s in sorted(totals.items(), key=lambda kv: -kv[1]):
        print(f"  {key}: {s / short_steps * 1e6:.1f} us a step ({s / whole:.0%})")
    if args.variants:
        for label, variant, sight in (("sight gate off", sc, False),
                                      ("exploration noise off", dataclasses.replace(
                                          sc, params=sc.params.replace(explore={"noise": False})), True)):
            w, p, _ = explored(variant, args.device, sight=sight, profile=False)
            print(f"{label}: {w:.2f} s wall, {p.sheet.step_index} steps, {w / p.sheet.step_index * 1e6:.1f} us a step",
                  flush=True)


if __name__ == "__main__":
    main()
