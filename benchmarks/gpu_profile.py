"""GPU time per kernel of a wave step, and the wave's wall time for several loop settings, on a
square lattice sheet (built in seconds, unlike the kNN sheet). For tuning on a GPU machine.

  python benchmarks/gpu_profile.py [--side 1024] [--device cuda:0]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import warp as wp  # noqa: E402

import wavewarp.model.stepper as S  # noqa: E402
from benchmarks.lattice_wave import lattice  # noqa: E402
from wavewarp.world.cells import PlaceCells  # noqa: E402
from wavewarp.model.device import init_warp  # noqa: E402
from wavewarp.model.params import ModelParameters  # noqa: E402
from wavewarp.model.sheet import Sheet  # noqa: E402
from wavewarp.phases.wave import run_wave  # noqa: E402


LAZY = True


def wave(side: int, device: str, graph: bool = True, timer=None):
    params = ModelParameters().replace(wave={"max_duration": 10.0 * side, "lazy": LAZY, "noise": False})
    pos, pre = lattice(side)
    sheet = Sheet(pos, params, device, 1, 1.0)
    sheet.graph_mode = graph
    sheet.set_synapses(pre, np.where(pre >= 0, params.synapse.weight, 0.0))
    if timer is not None:
        timer(sheet)
    wp.synchronize_device(device)
    t = time.perf_counter()
    res = run_wave(sheet, PlaceCells(pos, 1.0), np.array([[0.0, 0.0]]), params, keep_weights=False, block=1 << 20)
    wp.synchronize_device(device)
    return time.perf_counter() - t, res


def per_kernel(side: int, device: str) -> None:
    """Eager steps with CUDA events around each launch: GPU time, not launch overhead."""
    totals: dict[int, float] = {}
    flushes = []

    def install(sheet):
        st = sheet.stepper
        events = []

        def timed_step():
            launches = st._launches + [st._end]
            ev = [wp.Event(device=device, enable_timing=True) for _ in range(len(launches) + 1)]
            wp.record_event(ev[0])
            for k, launch in enumerate(launches):
                launch.launch()
                wp.record_event(ev[k + 1])
            events.append(ev)
            if len(events) >= 64:
                flush()

        def flush():
            wp.synchronize_device(device)
            for ev in events:
                for k in range(len(ev) - 1):
                    totals[k] = totals.get(k, 0.0) + wp.get_event_elapsed_time(ev[k], ev[k + 1])
            events.clear()
        st._launch_step = timed_step
        flushes.append(flush)

    took, res = wave(side, device, graph=False, timer=install)
    flushes[0]()
    names = ["integrate_cells", "propagate_spikes", "end_step"]
    print(f"per kernel, GPU ms per step over {res.steps} steps:",
          {names[k] if k < 3 else k: round(v / res.steps * 1000, 2) for k, v in totals.items()}, "(us)")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--side", type=int, default=1024)
    ap.add_argument("--device", default="cuda:0")
    ap.add_argument("--quick", action="store_true", help="the default settings only, then the kernel times")
    ap.add_argument("--dense", action="store_true", help="integrate every cell every step (wave.lazy = false)")
    args = ap.parse_args()
    global LAZY
    LAZY = not args.dense
    init_warp()
    wave(64, args.device)  # compile
    if args.quick:
        best = min(wave(args.side, args.device)[0] for _ in range(2))
        res = wave(args.side, args.device)[1]
        print(f"{'dense' if args.dense else 'lazy'}: wave {best * 1e3:.1f} ms, {res.steps} steps, "
              f"{best / res.steps * 1e6:.2f} us/step, fired {res.fired_fraction:.4f}", flush=True)
        if wp.get_device(args.device).is_cuda:
            per_kernel(args.side, args.device)
        return
    for unroll, threads in ((1, 1 << 18), (4, 1 << 16), (4, 1 << 18), (4, 1 << 20), (8, 1 << 18)):
        S.CUDA_UNROLL, S.CUDA_ACTIVE_THREADS = unroll, threads
        runs = [wave(args.side, args.device) for _ in range(3)]
        best = min(r[0] for r in runs)
        res = runs[-1][1]
        print(f"unroll {unroll} active threads {threads}: wave {best * 1e3:.1f} ms, {res.steps} steps, "
              f"{best / res.steps * 1e6:.2f} us/step, fired {res.fired_fraction:.4f}", flush=True)
    S.CUDA_ACTIVE_THREADS = 1 << 18
    S.CUDA_UNROLL = 4
    if wp.get_device(args.device).is_cuda:
        per_kernel(args.side, args.device)


if __name__ == "__main__":
    main()
