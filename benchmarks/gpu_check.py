"""CUDA correctness and GPU timings in one go, written to OUT as a log and one JSON per card.

Sections (`--sections`, in this order; each is skipped once `--budget` seconds have passed, and
the JSON is rewritten after each, so a cut-off run keeps what it measured):
  smoke    the fused loop on CUDA in a child process with a time limit (a tiny plan and a 1M
           lattice wave at the most blocks): where it hangs or fails, the other sections run the
           captured loop (WAVEWARP_FUSED=0), so one visit still measures something
  tests    the CUDA tests: every test case with a CUDA id (kernels, lazy, captured, fused, batched)
  profile  GPU time per kernel in each phase of the T-maze (--profile-scenario) and of one wave on
           the bench's 1M-cell kNN sheet (--profile-cells), eager with CUDA events, beside the work
           counters of each kernel's stage (benchmarks/gpu_profile.py); on the CPU a dry run with
           host clocks
  compare  CPU vs CUDA on tiny, t-maze and three-targets with noise off in every phase
  fused    on CUDA, the fused step loop against the captured loop: the same spikes, and each
           phase's time under both
  runs     `wavewarp run t-maze --no-record` on CUDA twice (the second with a warm kernel cache)
           and once on the CPU, with phase times
  query    one planning query on an explored network (`wavewarp compare t-maze --device cuda`)
  loops    the T-maze's phases under the captured loop and the fused loop at each of --loop-blocks
  floor    an empty step (a quiet 1M-cell sheet) under each loop, one captured launch over 1M
  blocks   the fused loop's block count on a 1024 x 1024 lattice wave, beside the captured loop
  scaling  the bench's kNN sheets (noise off), with scipy Dijkstra over the same graphs on this
           machine's CPU, and the captured loop at the largest of them for the ratio
  big      the 10M-cell sheet: build (host seconds and peak memory), wave, peak device memory
  capacity `wavewarp experiment capacity` on CUDA at --capacity-cells and --capacity-environments
           (not run unless named), each (cells, k) line kept as it is printed
  batch    T-maze plans (exploration, wave, five starts) at --batch-sizes seeds, each size as one
           batch of networks (benchmarks/batch_members.py) in a child process with a time limit:
           {"networks", "wall_s", "launch_s", ...} each; the first size also one plan after
           another, for the ratio (not run unless named)
Runs on a CPU-only machine too (the CUDA parts are skipped), so it can be debugged there;
`--device cpu` runs the device sections on the CPU where there is a GPU.

  python benchmarks/gpu_check.py --out $OUT [--sections tests,compare,...] [--sizes 65536,262144,1048576]
  python benchmarks/gpu_check.py --out /tmp/p --sections profile --device cpu \
      --profile-scenario tests/data/tiny.toml --profile-cells 4096      (a dry run of the profile)
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import re
import subprocess
import sys
import tempfile
import threading
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


class Log:
    def __init__(self, out: Path):
        self.path = out / "log.txt"

    def __call__(self, *msg) -> None:
        line = " ".join(str(m) for m in msg)
        print(line, flush=True)
        with open(self.path, "a") as f:
            f.write(line + "\n")


def noise_off(scenario):
    p = scenario.params.replace(explore={"noise": False}, wave={"noise": False}, navigate={"noise": False})
    return dataclasses.replace(scenario, params=p)


SUMMARY_LINE = re.compile(r"^=*\s*((\d+ \w+(, )?)+|no tests ran) in \d+(\.\d+)?s\b")
"""pytest's summary line: "2 failed, 82 passed, 705 deselected in 67.24s", ====-framed without -q."""


def pytest_counts(text: str) -> dict:
    """Passed, failed (failures and errors) and skipped from pytest's summary line, the last
    such line wherever it is: plugins may print after it (a pytest-benchmark warning did)."""
    summary = ""
    for line in text.splitlines():
        if SUMMARY_LINE.match(line.strip()):
            summary = line.strip()
    counts = {k: int(v) for v, k in re.findall(r"(\d+) (passed|failed|skipped|errors?)\b", summary)}
    return {"passed": counts.get("passed", 0),
            "failed": counts.get("failed", 0) + counts.get("error", 0) + counts.get("errors", 0),
            "skipped": counts.get("skipped", 0), "summary": summary}


def run_tests(log: Log, cuda: bool, timeout: float = 300.0) -> dict:
    if not cuda:
        return {"passed": 0, "failed": 0, "skipped": 0, "note": "no CUDA device"}
    cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-k", "cuda or test_cuda", "tests"]
    try:
        proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=timeout)
        text = proc.stdout + proc.stderr
    except subprocess.TimeoutExpired as e:
        text = (e.stdout or b"").decode() if isinstance(e.stdout, bytes) else (e.stdout or "")
        text += f"\nthe CUDA tests did not finish in {timeout} s"
    (Path(log.path).parent / "pytest.txt").write_text(text)
    res = pytest_counts(text)
    failed_ids = [line.split()[1] for line in text.splitlines() if line.startswith(("FAILED ", "ERROR ")) and
                  len(line.split()) > 1]
    if failed_ids:
        res["failed_ids"] = failed_ids
    log("tests:", res)
    if not res["summary"]:
        log("tests: no pytest summary line in the output; its tail:", *text.strip().splitlines()[-5:])
    return res


def profile(log: Log, device: str, scenario: str, cells: int, steps: int | None) -> dict:
    """GPU time per kernel and the work counters beside it (benchmarks/gpu_profile.py)."""
    from benchmarks.gpu_profile import profile as run_profile

    return run_profile(device, scenario, cells, steps, echo=log)


SMOKE = """
import sys, time
sys.path.insert(0, {root!r})
from benchmarks.gpu_check import lattice_wave, noise_off
from wavewarp.planner import Planner
from wavewarp.world.scenario import load_scenario
t = time.perf_counter()
result = Planner(noise_off(load_scenario({tiny!r})), device="cuda:0").run()
print("tiny", [trial.outcome for trial in result.trials], round(time.perf_counter() - t, 2), flush=True)
row = lattice_wave("cuda:0", 1024, True, repeats=1)
print("lattice", row["blocks"], row["steps"], row["fired_fraction"], round(row["wave_s"], 3), flush=True)
"""


def fused_smoke(log: Log, cuda: bool, timeout: float = 150.0) -> dict:
    """The fused loop in a child process: a grid barrier that cannot hold hangs rather than
    fails, and a hung kernel cannot be stopped from inside the process that launched it."""
    if not cuda:
        return {"ok": True, "note": "no CUDA device"}
    code = SMOKE.format(root=str(ROOT), tiny=str(ROOT / "tests" / "data" / "tiny.toml"))
    t = time.perf_counter()
    try:
        proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                              timeout=timeout)
        ok, text = proc.returncode == 0, proc.stdout + proc.stderr[-2000:]
    except subprocess.TimeoutExpired as e:
        out = e.stdout.decode() if isinstance(e.stdout, bytes) else (e.stdout or "")
        ok, text = False, out + f"\nhung: no end in {timeout:.0f} s"
    res = {"ok": ok, "seconds": time.perf_counter() - t, "output": text.strip()[-1500:]}
    if not ok:
        import wavewarp.model.stepper as S

        os.environ["WAVEWARP_FUSED"] = "0"
        S.FUSED_BY_DEFAULT.update(cuda=False)
        res["fallback"] = "captured"
    log("smoke:", json.dumps(res))
    return res


def same_fraction(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.mean((a == b) | (np.isnan(a) & np.isnan(b))))


def compare(log: Log, name: str, cuda: str) -> dict:
    from wavewarp.phases.navigate import Navigator
    from wavewarp.planner import Planner
    from wavewarp.world.scenario import load_scenario

    sc = noise_off(load_scenario(str(ROOT / name) if name.endswith(".toml") else name))
    t = time.perf_counter()
    cpu = Planner(sc, device="cpu").run()
    cpu_s = time.perf_counter() - t

    def on_cuda():
        p = Planner(sc, device=cuda)
        ex = p.explore()
        p.exploration = cpu.exploration  # identical connectivity for the wave
        p.sheet.set_synapses(cpu.exploration.pre, np.where(cpu.exploration.pre >= 0, sc.params.synapse.weight, 0.0))
        p.wave()
        trials = p.navigate()
        nav = Navigator(p.sheet, sc.arena, p.cells, sc.target_positions, sc.params)
        return p, ex, trials, nav

    t = time.perf_counter()
    g1, ex1, trials1, nav = on_cuda()
    cuda_s = time.perf_counter() - t
    g2, ex2, trials2, _ = on_cuda()
    starts = np.asarray(sc.starts, float)
    batch = nav.run_batch(starts, keys=list(range(len(starts))))
    single = [nav.run(s, key=k) for k, s in enumerate(starts)]
    batch_equal = all(np.array_equal(a.trajectory, b.trajectory) for a, b in zip(batch, single))
    targets = [(a.trial.reached_target, b.trial.reached_target) for a, b in zip(cpu.trials, trials1)]
    identical = bool(
        np.array_equal(ex1.pre, ex2.pre)
        and np.array_equal(g1.wave_result.first_spike_ms, g2.wave_result.first_spike_ms, equal_nan=True)
        and np.array_equal(g1.svf, g2.svf)
        and all(np.array_equal(a.trial.trajectory, b.trial.trajectory) for a, b in zip(trials1, trials2)))
    res = {
        "scenario": name,
        "same_first_spike_fraction": same_fraction(cpu.wave.first_spike_ms, g1.wave_result.first_spike_ms),
        "same_targets": all(a == b for a, b in targets),
        "targets_cpu_cuda": targets,
        "same_connectivity_fraction": float(np.mean(cpu.exploration.pre == ex1.pre)),
        "cuda_run_to_run_identical": identical,
        "batched_equals_single": bool(batch_equal),
        "svf_max_abs_difference": float(np.abs(cpu.svf - g1.svf).max()),
        "seconds": {"cpu": cpu_s, "cuda": cuda_s},
    }
    log("compare:", json.dumps(res))
    return res


def full_run(log: Log, device: str, out: Path, index: int = 0) -> dict:
    run_dir = out / f"run{index}-{device.replace(':', '')}"
    t = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "wavewarp", "run", "t-maze", "--device", device, "--no-record",
                           "--quiet", "--out", str(run_dir)], cwd=ROOT, capture_output=True, text=True)
    wall = time.perf_counter() - t
    res = {"device": device, "wall_s": wall, "rc": proc.returncode}
    if (run_dir / "summary.json").exists():
        s = json.loads((run_dir / "summary.json").read_text())
        res["phase_seconds"] = s.get("phase_seconds")
        res["outcomes"] = [t["outcome"] for t in s["trials"]]
    log("t-maze run:", json.dumps(res), proc.stderr[-500:] if proc.returncode > 3 else "")
    return res


def quiet_sheet(device: str, fused: bool, blocks: int | None = None, n: int = 1 << 20):
    """A 1M-cell sheet with no synapses and no drive: a step of it is the loop's own cost."""
    from wavewarp.model.params import ModelParameters
    from wavewarp.model.sheet import Sheet

    side = int(np.sqrt(n))
    pos = np.stack(np.meshgrid(np.arange(side), np.arange(side)), -1).reshape(-1, 2).astype(np.float32) / side
    sheet = Sheet(pos, ModelParameters(), device, 1, 1.0 / side)
    sheet.stepper.fused, sheet.stepper.fused_blocks = fused, blocks
    m = sheet.inputs_per_cell
    sheet.set_synapses(np.full((n, m), -1, np.int32), np.zeros((n, m), np.float32))
    return sheet


def empty_step_us(device: str, fused: bool, blocks: int | None = None) -> float:
    import warp as wp

    from wavewarp.model.kernel_params import PhaseSettings

    sheet = quiet_sheet(device, fused, blocks)
    sheet.begin_phase(PhaseSettings("empty"))
    sheet.run(100)
    wp.synchronize_device(device)
    t = time.perf_counter()
    steps = sheet.run(20000, block=20000)
    wp.synchronize_device(device)
    return (time.perf_counter() - t) / steps * 1e6


def floor(log: Log, device: str) -> dict:
    """An empty step (a quiet 1M-cell sheet, lazy) under the captured loop (three launches and
    the loop's condition) and the fused one (its barriers), and one captured launch over 1M."""
    import warp as wp

    from benchmarks.floor_kernels import touch

    n = 1 << 20
    a = wp.zeros(n, dtype=float, device=device)
    cmd = wp.launch(touch, dim=n, inputs=[a], device=device, record_cmd=True)
    with wp.ScopedCapture(device=device) as cap:
        for _ in range(100):
            cmd.launch()
    wp.capture_launch(cap.graph)
    wp.synchronize_device(device)
    t = time.perf_counter()
    for _ in range(10):
        wp.capture_launch(cap.graph)
    wp.synchronize_device(device)
    launch_1m = (time.perf_counter() - t) / 1000 * 1e6
    res = {"empty_step": empty_step_us(device, True), "empty_step_captured": empty_step_us(device, False),
           "empty_step_fused_one_block": empty_step_us(device, True, 1), "launch_1m": launch_1m}
    log("floor us:", res)
    return res


def fused_against_captured(log: Log, name: str, device: str) -> dict:
    """The whole plan on CUDA under each loop: every spike (cell, step, phase, trial) the same."""
    import wavewarp.model.stepper as S
    from wavewarp.planner import Planner
    from wavewarp.world.scenario import load_scenario

    sc = noise_off(load_scenario(str(ROOT / name) if name.endswith(".toml") else name))
    runs, before = {}, dict(S.FUSED_BY_DEFAULT)
    for fused in (False, True):
        S.FUSED_BY_DEFAULT.update(cpu=fused, cuda=fused)
        planner = Planner(sc, device=device, spikes=True)
        result = planner.run()
        runs[fused] = (result, planner.spikes.arrays())
    S.FUSED_BY_DEFAULT.update(before)
    (a, sa), (b, sb) = runs[False], runs[True]
    res = {"scenario": name, "spikes": int(len(sa["cell"])),
           "same_spikes": all(np.array_equal(sa[k], sb[k]) for k in ("cell", "time_ms", "phase", "trial")),
           "same_connectivity": bool(np.array_equal(a.exploration.pre, b.exploration.pre)),
           "same_trajectories": all(np.array_equal(x.trial.trajectory, y.trial.trajectory)
                                    for x, y in zip(a.trials, b.trials)),
           "outcomes": [t.outcome for t in b.trials],
           "captured_phase_seconds": a.phase_seconds, "fused_phase_seconds": b.phase_seconds}
    log("fused vs captured:", json.dumps(res))
    return res


def loop_choice(log: Log, device: str, blocks: list[int], name: str = "t-maze") -> list[dict]:
    """Each phase of a plan (a shortened exploration, the wave, every start navigated) under the
    captured loop and under the fused loop at each block count, every stepper of the plan alike:
    the seconds each phase takes, and whether the spikes are those of the captured loop. The
    rule that picks a loop and a block count for a sheet (stepper.blocks_for_fused) is read off
    this table."""
    import wavewarp.model.stepper as S
    from wavewarp.planner import Planner
    from wavewarp.world.scenario import load_scenario

    sc = load_scenario(name)
    sc = dataclasses.replace(sc, params=sc.params.replace(explore={"coverage": 1.5, "max_coverage": 1.5}))
    rows, reference = [], None
    for loop in [None, *blocks]:  # None: the captured loop

        def choose(stepper, loop=loop):
            stepper.fused = loop is not None
            stepper.fused_blocks = loop

        S.NEW_STEPPER_HOOKS.append(choose)
        try:
            planner = Planner(sc, device=device, spikes=True)
            result = planner.run()
        finally:
            S.NEW_STEPPER_HOOKS.remove(choose)
        spikes = planner.spikes.arrays()
        if reference is None:
            reference = spikes
        row = {"loop": "captured" if loop is None else "fused", "blocks": loop,
               "slots": {"explore": planner.cells.count, "navigate": planner.cells.count * len(result.trials)},
               "phase_seconds": {k: round(v, 4) for k, v in result.phase_seconds.items()},
               "same_spikes_as_captured": all(np.array_equal(reference[k], spikes[k]) for k in ("cell", "time_ms")),
               "outcomes": [t.outcome for t in result.trials]}
        log("loop choice:", json.dumps(row))
        rows.append(row)
    return rows


def planning_query(log: Log, device: str, out: Path) -> dict:
    """`wavewarp compare t-maze`: the wave and spiking navigation of one query, per plan."""
    t = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "wavewarp", "compare", "t-maze", "--device", device, "--out",
                           str(out / "compare-t-maze")], cwd=ROOT, capture_output=True, text=True)
    res = {"device": device, "rc": proc.returncode, "wall_s": time.perf_counter() - t}
    path = out / "compare-t-maze" / "compare.json"
    if path.exists():
        doc = json.loads(path.read_text())
        res["summary"] = doc["summary"]
        res["wavewarp_plan_seconds"] = [r["plan_seconds"] for r in doc["rows"] if r["method"] == "wavewarp"]
    log("query:", json.dumps(res), proc.stderr[-400:] if proc.returncode else "")
    return res


def lattice_wave(device: str, side: int, fused: bool, blocks: int | None = None, repeats: int = 2) -> dict:
    """A wave from a corner of a side x side lattice sheet (built in seconds), best of `repeats`."""
    import warp as wp

    from benchmarks.lattice_wave import lattice
    from wavewarp.model.params import ModelParameters
    from wavewarp.model.sheet import Sheet
    from wavewarp.phases.wave import run_wave
    from wavewarp.world.cells import PlaceCells

    params = ModelParameters().replace(wave={"max_duration": 10.0 * side, "noise": False})
    pos, pre = lattice(side)
    sheet = Sheet(pos, params, device, 1, 1.0, inputs_per_cell=pre.shape[1])
    sheet.stepper.fused, sheet.stepper.fused_blocks = fused, blocks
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
    return {"cells": side * side, "loop": "fused" if fused else "captured",
            "blocks": sheet.stepper.blocks_for_fused() if fused else None, "steps": res.steps, "wave_s": best,
            "us_per_step": 1e6 * best / res.steps, "fired_fraction": res.fired_fraction, "_first": res.first_spike_ms}


def block_sweep(log: Log, device: str, blocks: list[int], side: int = 1024) -> list[dict]:
    rows = [lattice_wave(device, side, False)]
    for b in [None] + blocks:
        rows.append(lattice_wave(device, side, True, b, repeats=1 if b is not None else 2))
    reference = rows[0]["_first"]
    for r in rows:
        r["same_first_spikes_as_captured"] = bool(np.array_equal(r.pop("_first"), reference, equal_nan=True))
    log("blocks:", json.dumps(rows))
    return rows


def loop_name(device: str) -> str:
    """The step loop a new stepper on `device` runs by default."""
    import wavewarp.model.stepper as S

    return "fused" if S.FUSED_BY_DEFAULT["cuda" if device.startswith("cuda") else "cpu"] else "captured"


def scaling(log: Log, device: str, sizes: list[int]) -> list[dict]:
    """The bench's rows under the default loop, Dijkstra beside each, and the captured loop at the
    largest size (same machine, same run) for the ratio."""
    import wavewarp.model.stepper as S
    from wavewarp.bench import bench_size, dijkstra_seconds, run_bench

    holder: dict = {}
    rows = run_bench(device, sizes, navigate=True, echo=log, on_row=lambda row, data: holder.update({row.cells: data}))
    out = []
    for r in rows:
        d = holder[r.cells]
        r.dijkstra_s = min(dijkstra_seconds(d["positions"], d["pre"], d["exciters"]) for _ in range(3))
        log(f"dijkstra {r.cells}: {r.dijkstra_s:.3f} s on this CPU; wave {r.wave_s:.4f} s "
            f"({r.dijkstra_s / r.wave_s:.1f}x faster than Dijkstra)")
        out.append({**dataclasses.asdict(r), "loop": loop_name(device)})
    S.FUSED_BY_DEFAULT["cuda"] = False
    try:
        row, _ = bench_size(max(sizes), device, navigate=False, repeats=2)
        out.append({**dataclasses.asdict(row), "loop": "captured"})
        log(f"captured loop at {row.cells}: wave {row.wave_s:.4f} s, {row.us_per_step:.1f} us a step")
    finally:
        S.FUSED_BY_DEFAULT["cuda"] = True
    return out


def big(log: Log, device: str, n: int) -> dict:
    """One wave on an n-cell kNN sheet (the bench's), with the build's host time and memory."""
    import resource

    from wavewarp.bench import bench_size

    row, _ = bench_size(n, device, navigate=False, repeats=1)
    res = {**dataclasses.asdict(row), "loop": loop_name(device),
           "peak_host_mb_after": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}
    log("big:", json.dumps(res))
    return res


def capacity(log: Log, cuda: bool, cells: str, environments: str, timeout: float, device: str = "cuda") -> dict:
    """The capacity experiment in a child process (it inherits the smoke test's fallback where
    `smoke` ran first in the same call): its printed lines are kept as they come, so a run cut
    off by the time limit keeps the rows it finished; the exit status and the output's tail say
    why one failed."""
    if not cuda:
        return {"rows": [], "note": "no CUDA device"}
    out = Path(log.path).parent / "capacity"
    cmd = [sys.executable, "-m", "wavewarp", "experiment", "capacity", "--device", device, "--cells", cells,
           "--environments", environments, "--out", str(out)]

    lines, tail, t = [], [], time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    watchdog = threading.Timer(timeout, proc.kill)  # also while the child prints nothing
    watchdog.start()
    try:
        for line in proc.stdout:
            tail = (tail + [line.rstrip()])[-20:]
            if line.startswith("capacity:"):
                lines.append(line.strip())
                log(line.strip(), f"({time.perf_counter() - t:.0f} s)")
    finally:
        proc.wait()
        timed_out = not watchdog.is_alive() and proc.returncode != 0
        watchdog.cancel()
    if timed_out:
        log(f"capacity: stopped after {timeout:.0f} s")
    elif proc.returncode != 0:
        log("capacity failed:", *tail[-5:])
    table = next(out.rglob("*.json"), None) if out.exists() else None
    return {"command": " ".join(cmd[1:]), "lines": lines, "seconds": time.perf_counter() - t,
            "returncode": proc.returncode, "timed_out": timed_out, "output_tail": tail,
            "result": json.loads(table.read_text()) if table else None}


def batch_sizes(log: Log, cuda: bool, sizes: str, timeout: float, deadline: float, device: str = "cuda") -> list[dict]:
    """One batch of T-maze plans at each size (1, 8, 32, 128 seeds by default), each in a child
    process stopped after `timeout` s; the smallest also runs one plan after another (its
    `sequential_s`), so wall_s(n) / sequential_s(1) is the cost of n plans against one. A size
    that fails or runs out of time is kept with its exit status and output's tail, and the larger
    sizes are not tried; none starts after `deadline` (a perf_counter time), and none runs past it."""
    if not cuda:
        return []
    rows = []
    for k, n in enumerate(int(v) for v in sizes.split(",")):
        left = deadline - time.perf_counter()
        if left < 30:
            log(f"batch: {n} networks skipped, the budget is spent")
            break
        cmd = [sys.executable, "benchmarks/batch_members.py", "--members", str(n), "--full", "--device", device]
        if k:
            cmd.append("--no-sequential")
        t = time.perf_counter()
        try:
            proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=min(timeout, left))
            text, code = proc.stdout + proc.stderr, proc.returncode
        except subprocess.TimeoutExpired as e:
            text = (e.stdout.decode() if isinstance(e.stdout, bytes) else e.stdout or "") + \
                f"\nstopped after {min(timeout, left):.0f} s"
            code = None
        found = [json.loads(line) for line in text.splitlines() if line.startswith("{")]
        if code == 0 and found:
            rows.append(found[-1])
            log("batch:", json.dumps(found[-1]))
            continue
        rows.append({"networks": n, "wall_s": None, "returncode": code, "seconds": time.perf_counter() - t,
                     "output_tail": text.strip().splitlines()[-8:]})
        log("batch failed at", n, "networks:", *rows[-1]["output_tail"][-3:])
        break
    return rows


SECTIONS = ("smoke", "tests", "profile", "compare", "fused", "runs", "query", "loops", "floor", "blocks", "scaling",
            "big")
"""The default sections; `capacity` and `batch` run only when named."""


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", type=Path, default=Path(os.environ.get("OUT", "gpu-out")))
    ap.add_argument("--sections", default=",".join(SECTIONS))
    ap.add_argument("--sizes", default="65536,262144,1048576")
    ap.add_argument("--device", default=None, help="the device sections' device (default: cuda:0 where there is one)")
    ap.add_argument("--profile-scenario", default="t-maze", help="the plan the profile section times per phase")
    ap.add_argument("--profile-cells", type=int, default=1 << 20, help="cells of the profile's kNN wave (0: none)")
    ap.add_argument("--profile-steps", type=int, default=20000,
                    help="steps of a phase the profile times (the rest run under the default loop; 0: all)")
    ap.add_argument("--big", type=int, default=10_000_000, help="cells of the big sheet")
    ap.add_argument("--blocks", default="1,8,33,66,132,264")
    ap.add_argument("--loop-blocks", default="1,2,4,8,16,32,64", help="the fused loop's block counts of `loops`")
    ap.add_argument("--loop-scenario", default="t-maze", help="the plan of `loops` (its exploration shortened)")
    ap.add_argument("--compare", default="tests/data/tiny.toml,t-maze,three-targets")
    ap.add_argument("--run-devices", default="cuda,cuda,cpu",
                    help="devices of the `runs` section's T-maze runs, in order (cuda: the GPU, where there is one)")
    ap.add_argument("--capacity-cells", default="16000")
    ap.add_argument("--capacity-environments", default="1..4")
    ap.add_argument("--capacity-timeout", type=float, default=400.0, help="seconds the capacity run may take")
    ap.add_argument("--batch-sizes", default="1,8,32,128", help="networks in each batch of the `batch` section")
    ap.add_argument("--batch-timeout", type=float, default=240.0, help="seconds one batch size may take")
    ap.add_argument("--tests-timeout", type=float, default=300.0, help="seconds the `tests` section's pytest may take")
    ap.add_argument("--budget", type=float, default=540.0, help="seconds after which no new section starts")
    ap.add_argument("--commit", default=None, help="the commit under test (where the copy has no git history)")
    ap.add_argument("--name", default=None, help="the JSON's file name (default YYYYMMDD-HHMM-<card>.json)")
    args = ap.parse_args()
    os.environ.pop("WAVEWARP_EXPLORED_CACHE", None)  # every section times (and counts) real explorations
    began = time.perf_counter()
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    log = Log(out)
    scratch = Path(tempfile.mkdtemp(prefix="gpu-check-"))
    """Run directories and the comparison's files: OUT keeps only the log and the JSON."""
    import warp as wp

    from wavewarp.model.device import init_warp

    init_warp()
    dev = args.device or ("cuda:0" if wp.is_cuda_available() else "cpu")
    cuda = wp.is_cuda_available() and dev.startswith("cuda")
    commit = args.commit or subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True,
                                           text=True).stdout.strip()
    card = wp.get_device(dev).name if cuda else "cpu"
    stamp = datetime.now(timezone.utc)
    short = re.sub(r"[^a-z0-9]+", "-", card.lower().replace("nvidia", "")).strip("-").split("-")[0] or "cpu"
    path = out / (args.name or f"{stamp:%Y%m%d-%H%M}-{short}.json")
    result = {"card": card, "commit": commit, "warp": wp.config.version, "date": f"{stamp:%Y-%m-%d %H:%M}",
              "sm_count": getattr(wp.get_device(dev), "sm_count", 0)}
    log("card", card, "commit", commit, "warp", wp.config.version, "->", path.name)
    sizes = [int(x) for x in args.sizes.split(",")]
    work = {
        "smoke": lambda: fused_smoke(log, cuda),
        "tests": lambda: run_tests(log, cuda, args.tests_timeout),
        "profile": lambda: profile(log, dev, args.profile_scenario, args.profile_cells, args.profile_steps or None),
        "compare": lambda: [compare(log, name, dev) for name in args.compare.split(",")] if cuda else [],
        "fused": lambda: [fused_against_captured(log, name, dev) for name in args.compare.split(",")],
        "runs": lambda: [full_run(log, dev if d == "cuda" else d, scratch, k) for k, d in
                         enumerate(args.run_devices.split(",")) if cuda or d == "cpu"],
        "query": lambda: planning_query(log, dev, scratch),
        "loops": lambda: loop_choice(log, dev, [int(b) for b in args.loop_blocks.split(",")], args.loop_scenario),
        "floor": lambda: floor(log, dev),
        "blocks": lambda: block_sweep(log, dev, [int(b) for b in args.blocks.split(",")]),
        "scaling": lambda: scaling(log, dev, sizes),
        "big": lambda: big(log, dev, args.big),
        "capacity": lambda: capacity(log, cuda, args.capacity_cells, args.capacity_environments,
                                     args.capacity_timeout),
        "batch": lambda: batch_sizes(log, cuda, args.batch_sizes, args.batch_timeout, began + args.budget + 45),
    }
    keys = {"smoke": "fused_smoke", "tests": "tests", "profile": "profile", "compare": "compare",
            "fused": "fused_vs_captured", "runs": "t_maze_runs", "query": "query", "loops": "loop_choice",
            "floor": "floor_us", "blocks": "block_sweep", "scaling": "results", "big": "big", "capacity": "capacity",
            "batch": "batch"}
    for section in args.sections.split(","):
        if time.perf_counter() - began > args.budget:
            log(f"{section}: skipped, the budget of {args.budget:.0f} s is spent")
            continue
        if section in ("fused", "blocks", "loops") and result.get("fused_smoke", {}).get("fallback"):
            log(f"{section}: skipped, the fused loop did not pass the smoke test")
            continue
        t = time.perf_counter()
        try:
            result[keys[section]] = work[section]()
        except Exception as e:  # keep going: the other sections are still worth having
            log(f"{section} failed:", repr(e))
            result.setdefault("failed", {})[section] = repr(e)
        result.setdefault("section_seconds", {})[section] = time.perf_counter() - t
        path.write_text(json.dumps(result, indent=1, default=str))
    if "big" in result and "results" in result:
        result["results"].append(result["big"])
    path.write_text(json.dumps(result, indent=1, default=str))
    log("done in", f"{time.perf_counter() - began:.0f} s")


if __name__ == "__main__":
    main()
