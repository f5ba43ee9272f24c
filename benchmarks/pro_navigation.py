"""The agent that follows a pro-STDP field with the reversed pull, under navigation settings to
choose between: each start's outcome, model time and path length, without noise.

    python benchmarks/pro_navigation.py '[{}, {"pro_damping": 0.03, "pro_drive_sigma": 1.5}]' \
        [--scenario t-maze] [--cells 4000] [--sign pro] [--device cpu]

The argument is a JSON list of `[navigate]` overrides, one plan each, on one network (kNN
synapses, so exploration is not what is measured) and one wave per plan (noise off in the wave
and in navigation). `{}` is the defaults; `{"pro_damping": 0.03, "pro_drive_sigma": 1.5}` gives
the pro agent the anti agent's damping and drive width.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys


def main(argv: list[str]) -> int:
    from wavewarp.planner import Planner
    from wavewarp.world.scenario import load_scenario

    parser = argparse.ArgumentParser(description="pro-STDP navigation under settings to choose between")
    parser.add_argument("settings", help="JSON list of [navigate] overrides")
    parser.add_argument("--scenario", default="t-maze")
    parser.add_argument("--cells", type=int, default=4000)
    parser.add_argument("--sign", choices=("anti", "pro"), default="pro")
    parser.add_argument("--time-limit", type=float, default=6000.0)
    parser.add_argument("--device", default="cpu")
    args = parser.parse_args(argv)
    sc = load_scenario(args.scenario)
    base = sc.params.replace(explore={"connectivity": "knn"}, cells={"cell_count": args.cells},
                             wave={"noise": False, "stdp_sign": args.sign},
                             navigate={"noise": False, "time_limit": args.time_limit})
    planner = Planner(dataclasses.replace(sc, params=base), device=args.device)
    planner.explore()
    for nav in json.loads(args.settings):
        planner.set_parameters(base.replace(navigate={"noise": False, "time_limit": args.time_limit, **nav}))
        plan = planner.plan()
        trials = [(t.outcome, round(t.trial.time_ms), round(t.trial.path_length, 3)) for t in plan.trials]
        reached = sum(t.outcome == "reached" for t in plan.trials)
        print(f"{args.sign} {json.dumps(nav)}: {reached}/{len(trials)} reached {trials}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
