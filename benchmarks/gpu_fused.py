"""The fused step loop (`run_steps`) on CUDA against the captured loop, in one go: identical
spikes on tiny, t-maze and three-targets, then wave and empty-step timings on lattice sheets for
several block counts, then the T-maze run end to end. Prints a short table last.

  python benchmarks/gpu_fused.py [--sides 256,512,1024,2048] [--skip-runs]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def same_plans(name: str, device: str) -> dict:
    from wavewarp.planner import Planner
    from wavewarp.scenario import load_scenario
    import wavewarp.model.stepper as S

    sc = load_scenario(str(ROOT / name) if name.endswith(".toml") else name)
    out = {}
    for fused in (False, True):
        S.FUSED_BY_DEFAULT["cuda"] = S.FUSED_BY_DEFAULT["cpu"] = fused
        t = time.perf_counter()
        r = Planner(sc, device=device).run()
        out[fused] = (r, time.perf_counter() - t)
    S.FUSED_BY_DEFAULT.update(cpu=False, cuda=True)
    (a, ta), (b, tb) = out[False], out[True]
    res = {
        "scenario": name,
        "same_connectivity": bool(np.array_equal(a.exploration.pre, b.exploration.pre)),
        "same_first_spikes": bool(np.array_equal(a.wave.first_spike_ms, b.wave.first_spike_ms, equal_nan=True)),
        "same_spike_totals": bool(np.array_equal(a.wave.spike_total, b.wave.spike_total)),
        "same_svf": bool(np.array_equal(a.svf, b.svf)),
        "same_trajectories": all(np.array_equal(x.trial.trajectory, y.trial.trajectory) for x, y in zip(a.trials, b.trials)),
        "outcomes": [t.outcome for t in b.trials],
        "captured_phase_s": a.phase_seconds, "fused_phase_s": b.phase_seconds,
        "captured_s": ta, "fused_s": tb,
    }
    print("same:", json.dumps(res), flush=True)
    return res


def lattice_wave(side: int, device: str, fused: bool, blocks: int | None = None, repeats: int = 2) -> dict:
    import warp as wp

    from benchmarks.lattice_wave import lattice
    from wavewarp.world.cells import PlaceCells
    from wavewarp.params import ModelParameters
    from wavewarp.model.sheet import Sheet
    from wavewarp.phases.wave import run_wave

    params = ModelParameters().replace(wave={"max_duration": 10.0 * side, "noise": False})
    pos, pre = lattice(side)
    sheet = Sheet(pos, params, device, 1, 1.0, inputs_per_cell=pre.shape[1])
    sheet.stepper.fused = fused
    sheet.stepper.fused_blocks = blocks
    sheet.set_synapses(pre, np.where(pre >= 0, params.synapse.weight, 0.0))
    explored = sheet.weights()
    best, res = float("inf"), None
    for _ in range(repeats):
        sheet.set_weights(explored)
        wp.synchronize_device(device)
        t = time.perf_counter()
        res = run_wave(sheet, PlaceCells(pos, 1.0), np.array([[0.0, 0.0]]), params, keep_weights=False, block=1 << 20)
        wp.synchronize_device(device)
        best = min(best, time.perf_counter() - t)
    row = {"side": side, "cells": side * side, "fused": fused, "blocks": sheet.stepper.blocks_for_fused() if fused else None,
           "steps": res.steps, "wave_s": best, "us_per_step": 1e6 * best / res.steps, "fired": res.fired_fraction,
           "first_spike": res.first_spike_ms}
    print("wave:", {k: v for k, v in row.items() if k != "first_spike"}, flush=True)
    return row


def empty_step(device: str, fused: bool, n: int = 1 << 20, blocks: int | None = None) -> float:
    import warp as wp

    from wavewarp.model.kernel_params import PhaseSettings
    from wavewarp.params import ModelParameters
    from wavewarp.model.sheet import Sheet

    side = int(np.sqrt(n))
    pos = np.stack(np.meshgrid(np.arange(side), np.arange(side)), -1).reshape(-1, 2).astype(np.float32) / side
    sheet = Sheet(pos, ModelParameters(), device, 1, 1.0 / side)
    sheet.stepper.fused = fused
    sheet.stepper.fused_blocks = blocks
    m = sheet.inputs_per_cell
    sheet.set_synapses(np.full((n, m), -1, np.int32), np.zeros((n, m), np.float32))
    sheet.begin_phase(PhaseSettings("empty"))
    sheet.run(100)
    wp.synchronize_device(device)
    t = time.perf_counter()
    steps = sheet.run(20000, block=20000)
    wp.synchronize_device(device)
    us = (time.perf_counter() - t) / steps * 1e6
    print(f"empty step fused={fused} blocks={blocks}: {us:.2f} us", flush=True)
    return us


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sides", default="256,512,1024,2048")
    ap.add_argument("--blocks", default="1,8,33,66,132,264")
    ap.add_argument("--skip-runs", action="store_true")
    ap.add_argument("--skip-same", action="store_true")
    ap.add_argument("--out", type=Path, default=Path("."))
    args = ap.parse_args()
    import warp as wp

    from wavewarp.model.device import init_warp

    init_warp()
    device = "cuda:0" if wp.is_cuda_available() else "cpu"
    print("device:", wp.get_device(device).name, "sm", getattr(wp.get_device(device), "sm_count", 0), flush=True)
    report: dict = {"card": wp.get_device(device).name}
    lattice_wave(64, device, True)  # compile
    lattice_wave(64, device, False)
    report["empty"] = {"captured": empty_step(device, False), "fused": empty_step(device, True),
                       "fused_1_block": empty_step(device, True, blocks=1)}
    rows = []
    for side in [int(s) for s in args.sides.split(",")]:
        cap = lattice_wave(side, device, False) if side <= 1024 else None
        fus = lattice_wave(side, device, True)
        if cap is not None:
            fus["same_first_spikes_as_captured"] = bool(np.array_equal(cap["first_spike"], fus["first_spike"], equal_nan=True))
            print("  same first spikes as captured:", fus["same_first_spikes_as_captured"], flush=True)
            rows.append({k: v for k, v in cap.items() if k != "first_spike"})
        rows.append({k: v for k, v in fus.items() if k != "first_spike"})
    for b in [int(x) for x in args.blocks.split(",")]:
        rows.append({k: v for k, v in lattice_wave(1024, device, True, blocks=b, repeats=1).items() if k != "first_spike"})
    report["waves"] = rows
    if not args.skip_same:
        report["same"] = [same_plans(n, device) for n in ("tests/data/tiny.toml", "t-maze", "three-targets")]
    if not args.skip_runs:
        runs = []
        for k in range(2):
            t = time.perf_counter()
            proc = subprocess.run([sys.executable, "-m", "wavewarp", "run", "t-maze", "--device", device, "--no-record",
                                   "--quiet", "--out", str(args.out / f"run{k}")], cwd=ROOT, capture_output=True, text=True)
            wall = time.perf_counter() - t
            s = json.loads((args.out / f"run{k}" / "summary.json").read_text()) if (args.out / f"run{k}" / "summary.json").exists() else {}
            runs.append({"wall_s": wall, "rc": proc.returncode, "phase_seconds": s.get("phase_seconds"),
                         "outcomes": [t["outcome"] for t in s.get("trials", [])], "stderr": proc.stderr[-300:]})
            print("t-maze run:", runs[-1], flush=True)
        report["t_maze_runs"] = runs
    (args.out / "fused.json").write_text(json.dumps(report, indent=1, default=str))


if __name__ == "__main__":
    main()
