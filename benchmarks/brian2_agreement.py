"""wavewarp's wave against Brian2's on built-in scenarios: the figures of
`tests/test_brian2_agreement.py` (which runs tiny.toml and the T-maze), for any scenario and
Brian2 target, with the difference by design and the mutation test spelled out.

    python benchmarks/brian2_agreement.py [SCENARIO ...] [--target numpy|cython|cpp_standalone] [--mutations]

For each scenario (default: t-maze three-targets) one line for Brian2 as it runs the model and
one with the current corrected as wavewarp corrects it; with --mutations, one line per change
of `wave_agreement.mutations`, with the targets it misses. Noise off, the bench's kNN synapses.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.util
import json
import time
from pathlib import Path

import numpy as np

from wavewarp.model.device import init_warp
from wavewarp.phases.explore import knn_connectivity
from wavewarp.phases.wave_agreement import agreement_failures, checked_wave, compare_waves, mutations
from wavewarp.world.cells import place_cells
from wavewarp.world.scenario import load_scenario

spec = importlib.util.spec_from_file_location("wavewarp_baselines", Path(__file__).with_name("baselines.py"))
baselines = importlib.util.module_from_spec(spec)
spec.loader.exec_module(baselines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenarios", nargs="*", default=["t-maze", "three-targets"])
    ap.add_argument("--target", default="numpy", choices=baselines.TARGETS)
    ap.add_argument("--mutations", action="store_true")
    args = ap.parse_args()
    init_warp()
    for name in args.scenarios:
        sc = load_scenario(name)
        params = sc.params.replace(wave={"noise": False})
        cells = place_cells(sc.arena, params.cells, np.random.default_rng(sc.seed))
        pre = knn_connectivity(sc.arena, cells, params.synapse.inputs_per_cell).pre
        t = time.perf_counter()
        res, rec = checked_wave(cells, pre, params, sc.target_positions, sc.seed)
        wave_s = time.perf_counter() - t
        brian2 = {}
        for corrected in (False, True):
            t = time.perf_counter()
            brian2[corrected], out = baselines.brian2_wave(res, pre, res.weights_before, params, args.target,
                                                           correct_current=corrected)
            ag = compare_waves(rec, brian2[corrected], cells.positions, pre)
            print(json.dumps({"scenario": name, "cells": cells.count, "steps": res.steps, "target": args.target,
                              "correct_current": corrected, "wavewarp_wave_s": round(wave_s, 3),
                              "brian2_run_s": out["run_s"], "brian2_process_s": round(time.perf_counter() - t, 2),
                              **dataclasses.asdict(ag), "failures": agreement_failures(ag, exact=corrected)}))
        if args.mutations:
            for mutation, mutated in mutations(params).items():
                _, m = checked_wave(cells, pre, mutated, sc.target_positions, sc.seed)
                fails = {str(c): agreement_failures(compare_waves(m, brian2[c], cells.positions, pre), exact=c)
                         for c in (False, True)}
                print(json.dumps({"scenario": name, "mutation": mutation, "failures": fails}))


if __name__ == "__main__":
    main()
