"""Wave timing on square lattice sheets, CUDA against CPU in the same run, numpy only.

Cells sit on an n x n lattice (no jitter) and each receives synapses from its 24 lattice
neighbours (the 5 x 5 block around it), built by index arithmetic, so the script needs
neither scipy nor a k-d tree and runs where only warp and numpy are installed. One wave with
noise off starts at a corner; the table gives wall time per step and the speed-up of CUDA (graph
mode) over the CPU (eager) for the sizes both ran.

  python benchmarks/lattice_wave.py [--sizes 2025,65536,262144,1048576] [--cpu-sizes 2025,65536]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from wavewarp.world.cells import PlaceCells  # noqa: E402
from wavewarp.model.device import init_warp  # noqa: E402
from wavewarp.model.sheet import Sheet  # noqa: E402
from wavewarp.model.params import ModelParameters  # noqa: E402
from wavewarp.phases.wave import run_wave  # noqa: E402


def lattice(side: int) -> tuple[np.ndarray, np.ndarray]:
    """Positions (unit spacing) and [N, 24] inputs: the 5 x 5 block around each cell."""
    iy, ix = np.divmod(np.arange(side * side), side)
    pos = np.stack([ix, iy], axis=1).astype(np.float32)
    offsets = [(dx, dy) for dy in range(-2, 3) for dx in range(-2, 3) if (dx, dy) != (0, 0)]
    pre = np.full((side * side, len(offsets)), -1, np.int32)
    for k, (dx, dy) in enumerate(offsets):
        jx, jy = ix + dx, iy + dy
        ok = (jx >= 0) & (jy >= 0) & (jx < side) & (jy < side)
        pre[ok, k] = (jy * side + jx)[ok]
    return pos, pre


def time_wave(side: int, device: str) -> dict:
    import warp as wp

    params = ModelParameters()
    pos, pre = lattice(side)
    cells = PlaceCells(pos, 1.0)
    sheet = Sheet(pos, params, device, 1, 1.0)
    sheet.set_synapses(pre, np.where(pre >= 0, params.synapse.weight, 0.0))
    wp.synchronize_device(device)
    t = time.perf_counter()
    s0 = sheet.step_index
    res = run_wave(sheet, cells, np.array([[0.0, 0.0]]), params.replace(wave={"max_duration": 10.0 * side, "noise": False}),
                   keep_weights=False, block=1 << 20)
    wp.synchronize_device(device)
    took = time.perf_counter() - t
    steps = sheet.step_index - s0
    return {"device": device, "cells": side * side, "steps": steps, "seconds": took, "us_per_step": 1e6 * took / steps,
            "fired": res.fired_fraction, "multiple": res.multiple_spike_cells,
            "last_first_spike_ms": float(np.nanmax(res.first_spike_ms))}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", default="2025,65536,262144,1048576")
    ap.add_argument("--cpu-sizes", default="2025,65536")
    args = ap.parse_args()
    init_warp()
    import warp as wp

    devices = ["cuda:0"] if wp.is_cuda_available() else []
    rows = []
    for device, sizes in [(d, args.sizes) for d in devices] + [("cpu", args.cpu_sizes)]:
        sides = [int(round(np.sqrt(int(s)))) for s in sizes.split(",")]
        time_wave(sides[0], device)  # compile, warm up
        for side in sides:
            r = time_wave(side, device)
            rows.append(r)
            print(f"{r['device']:<7} {r['cells']:>9} cells {r['steps']:>6} steps {r['seconds']:8.3f} s "
                  f"{r['us_per_step']:9.1f} us/step fired {r['fired']:.4f} multiple {r['multiple']} "
                  f"front {r['last_first_spike_ms']:.0f} ms", flush=True)
    cpu = {r["cells"]: r for r in rows if r["device"] == "cpu"}
    for r in rows:
        if r["device"] != "cpu" and r["cells"] in cpu:
            print(f"speed-up {r['device']} over cpu at {r['cells']} cells: {cpu[r['cells']]['seconds'] / r['seconds']:.1f}x")


if __name__ == "__main__":
    main()
