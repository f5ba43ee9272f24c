"""The wave inhibition's window for one capacity network: which multiples of the default gain
(wavewarp/model/params.py, derived_defaults) keep every environment's wave healthy.

One exploration of the capacity experiment's network of N cells and k environments (the same
arenas and defaults as `wavewarp experiment capacity`), then a wave in each environment at each
factor of the default wave.inhibition_gain; no trials. A too low gain lets the crosstalk start
fronts of its own (extra sources, a swept sheet), a too high one kills the front (died): the
defaults should sit inside the window at every N and k.

  python benchmarks/inhibition_window.py --cells 16000 --environments 4 --factors 0.6,0.8,1,1.25 [--device cuda]
"""

from __future__ import annotations

import argparse
import json
import time
from types import SimpleNamespace


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cells", type=int, default=16000)
    ap.add_argument("--environments", type=int, default=4)
    ap.add_argument("--factors", default="0.6,0.8,1,1.25")
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--seed", type=int, default=None, help="default: the two-environments scenario's, as capacity uses")
    args = ap.parse_args()

    from wavewarp.experiments.capacity import scenario_of
    from wavewarp.planner import Planner
    from wavewarp.world.scenario import load_scenario

    base_scenario = load_scenario("two-environments")
    study = SimpleNamespace(scenario=base_scenario, seed=base_scenario.seed if args.seed is None else args.seed)
    sc = scenario_of(study, args.cells, args.environments, knn=False)
    planner = Planner(sc, device=args.device)
    t = time.perf_counter()
    planner.explore()
    base = planner.params
    print(json.dumps({"cells": args.cells, "environments": args.environments, "device": args.device,
                      "default_gain": base.wave.inhibition_gain, "explore_s": round(time.perf_counter() - t)}), flush=True)
    for factor in (float(f) for f in args.factors.split(",")):
        planner.set_parameters(base.replace(wave={"inhibition_gain": base.wave.inhibition_gain * factor}))
        for k in range(args.environments):
            planner.use_environment(k)
            res = planner.wave()
            print(json.dumps({"factor": factor, "environment": planner.environment.name,
                              "fired_fraction": round(float(res.fired_fraction), 4),
                              "health": [p.kind for p in planner.health]}), flush=True)


if __name__ == "__main__":
    main()
