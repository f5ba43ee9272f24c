"""Options of the wave and of navigation, scored against the geodesic on explored networks.

Each arena is explored once per seed; every option then plans (wave and navigation) on the same
synapses, so options that change only the `synapse` Eq. 3 terms, `stdp`, `wave` or `navigate`
groups are compared on identical networks. What `wavewarp experiment accuracy ... --seed S --set
KEY=VALUE` gives for such an option is the same row (the exploration does not depend on them).

    python benchmarks/accuracy_options.py --seeds 1 2 3 --out FILE.jsonl \
        --option base --option 'tau30:stdp.tau=30' --option 'a:stdp.amplitude_causal=0.4,stdp.amplitude_anticausal=0.3'

One JSON line per arena, seed and option, appended to FILE as it is measured.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

DEFAULT_ARENAS = ("t-maze", "two-bifurcation", "spiral", "pillars", "corridors")


def parse_option(text: str) -> tuple[str, dict]:
    """'NAME' (the defaults) or 'NAME:group.field=value,group.field=value', each item read as
    `--set` reads it (`scenario_tables.parse_set`)."""
    from wavewarp.world.scenario_tables import parse_set

    name, _, body = text.partition(":")
    return name, parse_set([item for item in body.split(",") if item])


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--arenas", nargs="+", default=list(DEFAULT_ARENAS))
    p.add_argument("--seeds", nargs="+", type=int, default=[1, 2, 3])
    p.add_argument("--option", action="append", default=[], help="NAME[:group.field=value,...] (repeatable)")
    p.add_argument("--out", required=True)
    args = p.parse_args(argv)
    options = [parse_option(o) for o in (args.option or ["base"])]

    from wavewarp.experiments.accuracy import arena_row, load_scenario
    from wavewarp.experiments.common import Study

    with open(args.out, "a") as out:
        for name in args.arenas:
            scenario = load_scenario(name)
            for seed in args.seeds:
                t = time.perf_counter()
                study = Study(scenario, seed=seed, quiet=True)
                explored = time.perf_counter() - t
                for label, groups in options:
                    t = time.perf_counter()
                    study.use(**groups)
                    kept = {}
                    plan = study.planner.plan

                    def plan_kept():
                        kept["result"] = plan()
                        return kept["result"]
                    study.planner.plan = plan_kept
                    try:
                        row = arena_row(study)
                    except Exception as e:  # a variant that cannot run is a result too
                        row = {"error": f"{type(e).__name__}: {e}"}
                    finally:
                        study.planner.plan = plan
                    trials = kept["result"].trials if "result" in kept else []
                    acc = row.get("accuracy", {})
                    rec = {"arena": name, "seed": seed, "option": label, "set": groups,
                           "r": acc.get("first_spike_r"), "svf_median": acc.get("svf_angle_median_deg"),
                           "svf_p90": acc.get("svf_angle_p90_deg"), "svf_wall": acc.get("svf_angle_wall_median_deg"),
                           "weights_median": row.get("svf_weights_angle_median_deg"),
                           "weights_wall": row.get("svf_weights_angle_wall_median_deg"),
                           "reached": row.get("reached"), "trials": row.get("trials"),
                           "path_ratio": acc.get("path_ratio"), "worst": row.get("path_ratio_worst"),
                           "trial_ms": [round(o.trial.time_ms, 1) for o in trials],
                           "outcomes": [o.outcome for o in trials], "error": row.get("error"), "explore_s": round(explored, 2),
                           "plan_s": round(time.perf_counter() - t, 2)}
                    out.write(json.dumps(rec) + "\n")
                    out.flush()
                    print(f"{name} s{seed} {label}: r {rec['r']}, svf {rec['svf_median']}, "
                          f"worst {rec['worst']}, reached {rec['reached']}/{rec['trials']} ({rec['plan_s']} s)",
                          file=sys.stderr, flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
