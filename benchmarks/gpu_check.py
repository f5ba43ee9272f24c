"""CUDA correctness and GPU timings in one go, written to OUT as a log and one JSON.

1. the CUDA tests: tests/test_cuda.py and every test case with a CUDA id (kernel tests, the
   lazy, captured and batched paths);
2. CPU vs CUDA on tiny, t-maze and three-targets with noise off in every phase: exploration's
   agreement on its own, then the wave and navigation on identical connectivity (CUDA gets the
   CPU's explored synapses), CUDA run-to-run identity, batched navigation against single trials;
3. the full `wavewarp run t-maze --no-record` on each device, with phase times;
4. wave scaling on CUDA (noise off), the floor (an empty captured step, one captured launch over
   1M elements), peak device memory, and scipy Dijkstra over the same graphs on this CPU.
Runs on a CPU-only machine too (the CUDA parts are skipped), so it can be debugged there.

  python benchmarks/gpu_check.py --out $OUT [--sizes 65536,262144,1048576] [--skip-tests]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import re
import subprocess
import sys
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


def run_tests(log: Log, cuda: bool) -> dict:
    if not cuda:
        return {"passed": 0, "failed": 0, "skipped": 0, "note": "no CUDA device"}
    cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-k", "cuda or test_cuda", "tests"]
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    text = proc.stdout + proc.stderr
    (Path(log.path).parent / "pytest.txt").write_text(text)
    counts = {k: int(v) for v, k in re.findall(r"(\d+) (passed|failed|skipped|errors?)", text.splitlines()[-1] if text else "")}
    res = {"passed": counts.get("passed", 0), "failed": counts.get("failed", 0) + counts.get("error", 0)
           + counts.get("errors", 0), "skipped": counts.get("skipped", 0)}
    log("tests:", res, "|", text.strip().splitlines()[-1] if text.strip() else "")
    if res["failed"]:
        log("\n".join(line for line in text.splitlines() if line.startswith(("FAILED", "ERROR"))))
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


def full_run(log: Log, device: str, out: Path) -> dict:
    run_dir = out / f"run-{device.replace(':', '')}"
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


def floor(log: Log, device: str) -> dict:
    """An empty captured step (a quiet 1M-cell sheet, lazy: three launches and the loop's own
    cost) and one captured launch over 1M elements."""
    import warp as wp

    from wavewarp.model.kernel_params import PhaseSettings
    from wavewarp.model.params import ModelParameters
    from wavewarp.model.sheet import Sheet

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
    side = int(np.sqrt(n))
    pos = np.stack(np.meshgrid(np.arange(side), np.arange(side)), -1).reshape(-1, 2).astype(np.float32) / side
    sheet = Sheet(pos, ModelParameters(), device, 1, 1.0 / side)
    m = sheet.inputs_per_cell
    sheet.set_synapses(np.full((n, m), -1, np.int32), np.zeros((n, m), np.float32))
    sheet.begin_phase(PhaseSettings("empty"))
    sheet.run(100)
    wp.synchronize_device(device)
    t = time.perf_counter()
    steps = sheet.run(20000, block=20000)
    wp.synchronize_device(device)
    empty = (time.perf_counter() - t) / steps * 1e6
    res = {"empty_step": empty, "launch_1m": launch_1m}
    log("floor us:", res)
    return res


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", type=Path, default=Path(os.environ.get("OUT", "gpu-out")))
    ap.add_argument("--sizes", default="65536,262144,1048576")
    ap.add_argument("--cpu-sizes", default="4000,64000")
    ap.add_argument("--compare", default="tests/data/tiny.toml,t-maze,three-targets")
    ap.add_argument("--skip-tests", action="store_true")
    ap.add_argument("--skip-compare", action="store_true")
    ap.add_argument("--skip-runs", action="store_true")
    ap.add_argument("--commit", default=None, help="the commit under test (where the copy has no git history)")
    args = ap.parse_args()
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    log = Log(out)
    import warp as wp

    from wavewarp.bench import dijkstra_seconds, run_bench
    from wavewarp.model.device import init_warp

    init_warp()
    cuda = wp.is_cuda_available()
    commit = args.commit or subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True,
                                           text=True).stdout.strip()
    card = wp.get_device("cuda:0").name if cuda else "cpu"
    result = {"card": card, "commit": commit, "warp": wp.config.version,
              "date": datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M")}
    log("card", card, "commit", commit, "warp", wp.config.version)
    if not args.skip_tests:
        result["tests"] = run_tests(log, cuda)
    dev = "cuda:0" if cuda else "cpu"
    if cuda and not args.skip_compare:
        result["compare"] = []
        for name in args.compare.split(","):
            try:
                result["compare"].append(compare(log, name, dev))
            except Exception as e:  # keep going: the timings below are still worth having
                log("compare failed:", name, repr(e))
    if not args.skip_runs:
        result["t_maze_runs"] = [full_run(log, d, out) for d in ([dev, "cpu"] if cuda else ["cpu"])]
    result["floor_us"] = floor(log, dev)
    sizes = [int(s) for s in (args.sizes if cuda else args.cpu_sizes).split(",")]
    holder: dict = {}

    def keep(row, data):
        holder[row.cells] = data

    rows = run_bench(dev, sizes, navigate=True, echo=log, on_row=keep)
    for r in rows:
        d = holder[r.cells]
        r.dijkstra_s = min(dijkstra_seconds(d["positions"], d["pre"], d["exciters"]) for _ in range(3))
        log(f"dijkstra {r.cells}: {r.dijkstra_s:.3f} s on this CPU; wave {r.wave_s:.4f} s "
            f"({r.dijkstra_s / r.wave_s:.1f}x faster than Dijkstra)")
    result["results"] = [dataclasses.asdict(r) for r in rows]
    (out / "results.json").write_text(json.dumps(result, indent=1))
    log("done")


if __name__ == "__main__":
    main()
