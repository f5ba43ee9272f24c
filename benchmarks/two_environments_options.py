"""Parameters of `two-environments` against what the issue of several environments asks: every
start reached within 1.2 geodesics, the SVF's angle in the active environment, its local
coherence in the inactive one, and the cells a wave without noise leaves silent.

    python benchmarks/two_environments_options.py '{"stdp": {"amplitude_anticausal": 0.25}}' \
        [--seed S] [--device cuda]

The argument is a JSON object of parameter groups laid over the scenario's own (`{}`: as it
is); `--seed` replaces the scenario's seed (1). One network is explored with them; a wave without noise runs in each environment, then a
plan (wave and trials, noise as the scenario has it) in each. Prints one line per measurement.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys

import numpy as np


def main(argv: list[str]) -> int:
    from wavewarp.reference.evaluation import plan_svf_angle, score_path
    from wavewarp.experiments.accuracy import with_overrides
    from wavewarp.reference.geodesic import geodesic_field
    from wavewarp.planner import Planner
    from wavewarp.world.scenario import load_scenario

    parser = argparse.ArgumentParser(description="two-environments' parameters against what the issue of "
                                                 "several environments asks")
    parser.add_argument("overrides", nargs="?", default="{}", help="JSON object of parameter groups")
    parser.add_argument("--seed", type=int, help="replaces the scenario's seed")
    parser.add_argument("--device", default="cpu", help="cpu, cuda or cuda:N")
    args = parser.parse_args(argv)
    try:
        overrides = json.loads(args.overrides)
    except json.JSONDecodeError as e:
        parser.error(f"overrides: not JSON ({e})")
    if not isinstance(overrides, dict):
        parser.error("overrides: expected a JSON object of parameter groups")
    if args.seed is not None and not 0 <= args.seed < 2**63:
        parser.error("--seed must be a non-negative integer below 2^63")
    try:  # checked as the scenario file's own values are
        sc = with_overrides(load_scenario("two-environments"), overrides)
        sc = dataclasses.replace(sc, seed=sc.seed if args.seed is None else args.seed)
        planner = Planner(sc, device=args.device)
    except ValueError as e:  # an unknown group or field, a value out of range, a bad device
        parser.error(str(e))
    planner.explore()
    base, ex = planner.params, planner.exploration
    planner.set_parameters(base.replace(wave={"noise": False}))
    for k, name in enumerate(sc.environment_names):
        planner.use_environment(name)
        wave = planner.wave()
        reachable = (ex.inputs_in(k) >= 0).any(axis=1)
        silent = np.count_nonzero((wave.spike_total == 0) & reachable)
        print(f"{name} noise off: most spikes of a cell {wave.spike_total.max()}, "
              f"silent {silent} of {reachable.sum()} cells with inputs")
    planner.set_parameters(base)
    result = planner.plan()
    for plan in result.plans:
        s = plan.scenario
        field = geodesic_field(s.arena, s.target_positions)
        paths = [round(score_path(s.arena, o.trial.trajectory, s.target_positions[o.trial.reached_target])
                       .length_ratio, 3) if o.outcome == "reached" else o.outcome for o in plan.trials]
        coherence = {n: round(v, 2) for n, v in plan.svf_coherence.items()}
        own = {n: round(v, 2) for n, v in plan.svf_coherence_own_synapses.items()}
        print(f"{plan.environment}: paths {paths}, SVF angle {plan_svf_angle(plan, plan.svf, field=field):.1f} "
              f"(own synapses {plan_svf_angle(plan, plan.svf_own_synapses[plan.environment], field=field):.1f}), coherence {coherence} "
              f"(own synapses {own}), crosstalk spikes {plan.crosstalk_spikes}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
