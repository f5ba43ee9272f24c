"""GPU time per kernel, with the work counters (kernels/work.py) beside it, per phase.

`profile` (gpu_check.py's `profile` section) runs a whole plan (the T-maze: explore, wave,
navigate) and one wave on the bench's kNN sheet (1M cells) twice each:
- timed: every stepper eager (the captured loop's launches, one step at a time), each step's
  launches queued behind a short spin kernel so that they run back to back, with CUDA events
  between them: GPU time per kernel, without the host's launch gaps. At most `steps` steps of a
  phase are timed; the rest of it runs under the default loop. On the CPU (a dry run) host
  clocks time each launch, which runs synchronously there.
- counted: the default loop with the work counters on (the same spikes as without).
Each kernel's row gets its stage's counters per step, and the bytes it moved per µs of its time.

  python benchmarks/gpu_profile.py [--side 1024] [--quick] [--dense] [--device cuda:0]
      the lattice wave under several loop settings, then its GPU time per kernel
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import warp as wp  # noqa: E402

import wavewarp.model.stepper as S  # noqa: E402
from benchmarks.lattice_wave import lattice  # noqa: E402
from wavewarp.model.device import init_warp  # noqa: E402
from wavewarp.model.params import ModelParameters  # noqa: E402
from wavewarp.model.sheet import Sheet  # noqa: E402
from wavewarp.model.work import WorkTally  # noqa: E402
from wavewarp.phases.wave import run_wave  # noqa: E402
from wavewarp.world.cells import PlaceCells  # noqa: E402

STAGE_OF_KERNEL = {"integrate_cells": "integrate", "propagate_spikes": "propagate", "decay_weights": "decay",
                   "accumulate_coactivity": "coactivity", "end_step": "end"}
"""The counters' stage (wavewarp/model/work.py) of each kernel of a step."""
SPIN_US = 100.0
"""GPU time the spin before each timed step lasts: longer than the host takes to queue the step."""
CYCLES_PER_US = 2000.0
"""Clock cycles of a multiprocessor per µs (H100 and H200 boost near 2 GHz; a slower clock spins longer)."""


class KernelTimer:
    """Times every launch of the eager steps of the steppers it is attached to, by phase."""

    def __init__(self, device: str, steps: int | None = None, spin_us: float = SPIN_US):
        self.cuda = wp.get_device(device).is_cuda
        self.device = device
        self.limit = steps
        """Steps of a phase (per stepper) to time; the rest run under the default loop."""
        self.ms: dict[tuple[str, str], float] = defaultdict(float)
        self.steps: dict[str, int] = defaultdict(int)
        self._pending: list[tuple[str, list[str], list]] = []
        self._pool: list[list] = []
        self._spin = None
        self.spin_error: str | None = None
        """Why there is no spin (its kernel did not build): the times then include launch gaps."""
        if self.cuda:
            from benchmarks.profile_kernels import spin

            try:
                self._spin = wp.launch(spin, dim=1, inputs=[wp.int64(int(spin_us * CYCLES_PER_US))], device=device,
                                       record_cmd=True)
            except Exception as e:  # keep timing, with the gaps, rather than nothing
                self.spin_error = repr(e)
        self._stream = wp.get_stream(device) if self.cuda else None

    def attach(self, stepper: S.Stepper) -> None:
        """Time `stepper` from its next phase on."""
        begin = stepper.begin_phase
        timed_in_phase = [0]
        default_graph_mode = stepper.graph_mode

        def timed_step() -> None:
            if self.limit is not None and timed_in_phase[0] >= self.limit:
                del stepper._launch_step  # the rest of the phase untimed, from the next run on fused
                stepper.graph_mode = default_graph_mode
                stepper._launch_step()
                return
            timed_in_phase[0] += 1
            self._time_step(stepper)

        def begin_phase(phase, **kw):
            self.flush()
            timed_in_phase[0] = 0
            stepper.graph_mode = False
            stepper._launch_step = timed_step
            return begin(phase, **kw)

        stepper.begin_phase = begin_phase
        stepper._profile_detach = lambda: (self.flush(), stepper.__dict__.pop("begin_phase", None),
                                           stepper.__dict__.pop("_launch_step", None),
                                           setattr(stepper, "graph_mode", default_graph_mode))

    @staticmethod
    def detach(stepper: S.Stepper) -> None:
        stepper._profile_detach()

    def _time_step(self, stepper: S.Stepper) -> None:
        launches = list(stepper._launches) + [stepper._end]
        names = [launch.kernel.key for launch in launches]
        phase = stepper.phase.name
        self.steps[phase] += 1
        if not self.cuda:
            t = time.perf_counter()
            for name, launch in zip(names, launches):
                launch.launch()
                now = time.perf_counter()
                self.ms[(phase, name)] += 1e3 * (now - t)
                t = now
            return
        events = self._pool.pop() if self._pool else []
        while len(events) < len(launches) + 1:
            events.append(wp.Event(device=self.device, enable_timing=True))
        if self._spin is not None:
            self._spin.launch()
        self._stream.record_event(events[0])
        for k, launch in enumerate(launches):
            launch.launch()
            self._stream.record_event(events[k + 1])
        self._pending.append((phase, names, events))
        if len(self._pending) >= 512:
            self.flush()

    def flush(self) -> None:
        if not self._pending:
            return
        wp.synchronize_device(self.device)
        for phase, names, events in self._pending:
            for k, name in enumerate(names):
                self.ms[(phase, name)] += wp.get_event_elapsed_time(events[k], events[k + 1])
            self._pool.append(events)
        self._pending.clear()

    def us_per_step(self) -> dict[str, dict[str, float]]:
        self.flush()
        out: dict[str, dict[str, float]] = {}
        for (phase, name), ms in sorted(self.ms.items()):
            out.setdefault(phase, {})[name] = 1e3 * ms / max(1, self.steps[phase])
        return out


@contextlib.contextmanager
def every_new_stepper(hook):
    """`hook(stepper)` on every stepper made inside the block (the plan's sheet and navigation)."""
    S.NEW_STEPPER_HOOKS.append(hook)
    try:
        yield
    finally:
        S.NEW_STEPPER_HOOKS.remove(hook)


def merge(timer: KernelTimer, tally: WorkTally) -> dict[str, dict]:
    """Per phase: steps (counted), steps timed, the four means per step, and per kernel its GPU
    µs a step beside its stage's counters a step."""
    times = timer.us_per_step()
    out = {}
    for phase in tally.phases() + [p for p in times if p not in tally.counts]:
        stages = tally.per_step_by_stage(phase)
        kernels = {}
        for name, us in times.get(phase, {}).items():
            row = {"us_per_step": us, **stages.get(STAGE_OF_KERNEL.get(name, ""), {})}
            if us > 0 and "bytes" in row:
                row["gb_per_s"] = row["bytes"] / (us * 1e3)
            kernels[name] = row
        out[phase] = {"steps": tally.steps.get(phase, 0), "timed_steps": timer.steps.get(phase, 0),
                      "work_per_step": tally.per_step(phase), "kernels": kernels,
                      "us_per_step": sum(r["us_per_step"] for r in kernels.values())}
    return out


def profile_plan(device: str, scenario: str, steps: int | None) -> dict:
    """The plan of `scenario` timed, then counted; both must give the same plan."""
    from wavewarp.planner import Planner
    from wavewarp.world.scenario import load_scenario

    sc = load_scenario(scenario)
    timer = KernelTimer(device, steps)
    if timer.spin_error:
        print("profile: no spin kernel, the times include launch gaps:", timer.spin_error)
    t = time.perf_counter()
    with every_new_stepper(timer.attach):
        timed = Planner(sc, device=device).run()
    timed_s = time.perf_counter() - t
    tally = WorkTally()
    t = time.perf_counter()
    with every_new_stepper(lambda st: st.count_work(tally)):
        counted = Planner(sc, device=device).run()
    counted_s = time.perf_counter() - t
    same = bool(np.array_equal(timed.wave.first_spike_ms, counted.wave.first_spike_ms, equal_nan=True)
                and all(np.array_equal(a.trial.trajectory, b.trial.trajectory)
                        for a, b in zip(timed.trials, counted.trials)))
    return {"scenario": scenario, "phases": merge(timer, tally), "same_plan_timed_and_counted": same,
            "spin_error": timer.spin_error,
            "timed_run_s": timed_s, "counted_run_s": counted_s, "counted_phase_seconds": counted.phase_seconds}


def profile_wave(device: str, cells: int) -> dict:
    """One wave on the bench's kNN sheet of `cells` cells: timed, counted, and under the default
    loop (its wall time)."""
    from wavewarp.bench import TARGET, build_sheet, count_wave_work

    t = time.perf_counter()
    arena, place, sheet, params, pre = build_sheet(cells, device)
    build_s = time.perf_counter() - t
    explored = sheet.weights()
    timer = KernelTimer(device)
    timer.attach(sheet.stepper)
    res = run_wave(sheet, place, TARGET, params, keep_weights=False, block=1 << 20)
    KernelTimer.detach(sheet.stepper)
    first = res.first_spike_ms
    tally = count_wave_work(sheet, place, params, explored)
    sheet.set_weights(explored)
    wp.synchronize_device(device)
    t = time.perf_counter()
    plain = run_wave(sheet, place, TARGET, params, keep_weights=False, block=1 << 20)
    wp.synchronize_device(device)
    wave_s = time.perf_counter() - t
    return {"cells": place.count, "synapses": int((pre >= 0).sum()), "build_s": build_s, "steps": res.steps,
            "wave_s_default_loop": wave_s, "us_per_step_default_loop": 1e6 * wave_s / max(1, plain.steps),
            "same_first_spikes_timed_and_default": bool(np.array_equal(first, plain.first_spike_ms, equal_nan=True)),
            "phases": merge(timer, tally)}


def table(result: dict) -> list[str]:
    """One line per (run, phase, kernel): GPU µs a step, and its stage's counters a step."""
    lines = [f"{'run':<14} {'phase':<9} {'steps':>7} {'timed':>7} {'kernel':<22} {'us/step':>8} {'cells':>9} "
             f"{'synapses':>9} {'atomics':>9} {'kB':>9} {'GB/s':>7}"]

    def add(run: str, phases: dict) -> None:
        for phase, ph in phases.items():
            w = ph["work_per_step"]
            lines.append(f"{run:<14} {phase:<9} {ph['steps']:>7} {ph['timed_steps']:>7} {'(all)':<22} "
                         f"{ph['us_per_step']:>8.2f} {w['cells_integrated']:>9.0f} {w['synapses_visited']:>9.0f} "
                         f"{w['atomics']:>9.0f} {w['bytes_moved'] / 1e3:>9.1f} "
                         f"{w['bytes_moved'] / max(ph['us_per_step'], 1e-9) / 1e3:>7.2f}")
            for name, k in ph["kernels"].items():
                lines.append(f"{'':<14} {'':<9} {'':>7} {'':>7} {name:<22} {k['us_per_step']:>8.2f} "
                             f"{k.get('cells', 0):>9.0f} {k.get('synapses', 0):>9.0f} {k.get('atomics', 0):>9.0f} "
                             f"{k.get('bytes', 0) / 1e3:>9.1f} {k.get('gb_per_s', 0):>7.2f}")

    if "plan" in result:
        add(Path(result["plan"]["scenario"]).stem, result["plan"]["phases"])
    if "wave" in result:
        add(f"wave {result['wave']['cells']}", result["wave"]["phases"])
    return lines


def profile(device: str, scenario: str = "t-maze", cells: int = 1 << 20, steps: int | None = 20000,
            echo=print) -> dict:
    """The plan of `scenario` and one `cells`-cell wave, each timed per kernel and counted."""
    init_warp()
    result = {"device": str(wp.get_device(device)), "timed_steps_per_phase": steps,
              "timing": "cuda events, launches queued behind a spin" if wp.get_device(device).is_cuda
              else "host clock around each launch (CPU: a dry run)"}
    result["plan"] = profile_plan(device, scenario, steps)
    if cells:
        result["wave"] = profile_wave(device, cells)
    for line in table(result):
        echo(line)
    return result


# ---- the lattice wave under several loop settings ----------------------------------------------
LAZY = True


def wave(side: int, device: str, graph: bool = True, timer: KernelTimer | None = None):
    params = ModelParameters().replace(wave={"max_duration": 10.0 * side, "lazy": LAZY, "noise": False})
    pos, pre = lattice(side)
    sheet = Sheet(pos, params, device, 1, 1.0, inputs_per_cell=pre.shape[1])
    sheet.graph_mode = graph
    sheet.set_synapses(pre, np.where(pre >= 0, params.synapse.weight, 0.0))
    if timer is not None:
        timer.attach(sheet.stepper)
    wp.synchronize_device(device)
    t = time.perf_counter()
    res = run_wave(sheet, PlaceCells(pos, 1.0), np.array([[0.0, 0.0]]), params, keep_weights=False, block=1 << 20)
    wp.synchronize_device(device)
    return time.perf_counter() - t, res


def per_kernel(side: int, device: str) -> None:
    """Eager steps with events around each launch: GPU time per kernel of the lattice wave."""
    timer = KernelTimer(device)
    _, res = wave(side, device, graph=False, timer=timer)
    times = timer.us_per_step().get("wave", {})
    print(f"per kernel, GPU us per step over {res.steps} steps:", {k: round(v, 2) for k, v in times.items()})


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
    per_kernel(args.side, args.device)


if __name__ == "__main__":
    main()
