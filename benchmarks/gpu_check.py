"""CUDA correctness and GPU timings in one go (for a machine with an NVIDIA GPU).

1. the kernel tests' CUDA cases (pytest -k cuda);
2. CPU vs CUDA on the same scenarios with noise off everywhere: identical first-spike steps,
   same target from every start; and CUDA run-to-run determinism;
3. `wavewarp bench` on CUDA and on the CPU, same sizes where the CPU is quick enough;
4. the full T-maze run on each device.
Writes a log and a JSON of every number to OUT (default ./gpu-out).

  python benchmarks/gpu_check.py --out $OUT [--sizes 2000,8000,...] [--skip-tests]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def log(out: Path, *msg) -> None:
    line = " ".join(str(m) for m in msg)
    print(line, flush=True)
    with open(out / "log.txt", "a") as f:
        f.write(line + "\n")


def noise_off(scenario):
    p = scenario.params.replace(explore={"noise": False}, wave={"noise": False}, navigate={"noise": False})
    return dataclasses.replace(scenario, params=p)


def compare_devices(out: Path, name: str) -> dict:
    from wavewarp.planner import Planner
    from wavewarp.scenario import load_scenario

    sc = noise_off(load_scenario(str(ROOT / name) if name.endswith(".toml") else name))
    runs = {}
    for dev in ("cpu", "cuda:0", "cuda:0"):
        t = time.perf_counter()
        r = Planner(sc, device=dev).run()
        key = dev if dev not in runs else dev + "#2"
        runs[key] = (r, time.perf_counter() - t)
    cpu, cuda, cuda2 = runs["cpu"][0], runs["cuda:0"][0], runs["cuda:0#2"][0]
    same_pre = float(np.mean(cpu.exploration.pre == cuda.exploration.pre))
    a, b = cpu.wave.first_spike_ms, cuda.wave.first_spike_ms
    same_first = float(np.mean((a == b) | (np.isnan(a) & np.isnan(b))))
    targets = [(t.trial.reached_target, u.trial.reached_target) for t, u in zip(cpu.trials, cuda.trials)]
    det = bool(
        np.array_equal(cuda.exploration.pre, cuda2.exploration.pre)
        and np.array_equal(cuda.wave.first_spike_ms, cuda2.wave.first_spike_ms, equal_nan=True)
        and all(np.array_equal(x.trial.trajectory, y.trial.trajectory) for x, y in zip(cuda.trials, cuda2.trials))
    )
    res = {
        "scenario": name,
        "same_connectivity_fraction": same_pre,
        "same_first_spike_fraction": same_first,
        "targets_cpu_cuda": targets,
        "same_targets": all(x == y for x, y in targets),
        "cuda_run_to_run_identical": det,
        "seconds": {k: v[1] for k, v in runs.items()},
    }
    log(out, json.dumps(res))
    return res


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", type=Path, default=Path(os.environ.get("OUT", "gpu-out")))
    ap.add_argument("--sizes", default="2000,8000,32000,128000,512000,1000000")
    ap.add_argument("--cpu-sizes", default="2000,8000,32000")
    ap.add_argument("--skip-tests", action="store_true")
    ap.add_argument("--skip-compare", action="store_true")
    ap.add_argument("--compare", default="tests/data/tiny.toml,t-maze", help="scenarios for CPU vs CUDA")
    args = ap.parse_args()
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    results: dict = {}
    import warp as wp

    from wavewarp.device import init_warp

    init_warp()
    log(out, "warp", wp.config.version, "devices", [str(d) for d in wp.get_cuda_devices()])
    if wp.is_cuda_available():
        d = wp.get_device("cuda:0")
        log(out, "cuda:0", d.name, "arch", d.arch)
        results["device"] = d.name
    if not args.skip_tests:
        t = time.perf_counter()
        proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-k", "cuda", "tests/test_neuron.py",
                               "tests/test_stdp.py", "tests/test_synapse.py", "tests/test_inhibition.py"],
                              cwd=ROOT, capture_output=True, text=True)
        log(out, "pytest cuda cases:", proc.stdout.strip().splitlines()[-1] if proc.stdout.strip() else proc.stderr[-2000:])
        if proc.returncode:
            log(out, proc.stdout[-4000:])
        results["pytest_cuda_rc"] = proc.returncode
        results["pytest_seconds"] = time.perf_counter() - t
    if not wp.is_cuda_available():
        log(out, "no CUDA device: running the CPU parts only")
        args.skip_compare = True
        sizes_devices = (("cpu", [int(s) for s in args.cpu_sizes.split(",")]),)
    else:
        sizes_devices = (("cuda:0", [int(s) for s in args.sizes.split(",")]),
                         ("cpu", [int(s) for s in args.cpu_sizes.split(",")]))
    if not args.skip_compare:
        results["compare"] = []
        for name in args.compare.split(","):
            try:
                results["compare"].append(compare_devices(out, name))
            except Exception as e:  # keep going: the timings below are still worth having
                log(out, "compare failed:", name, repr(e))
    from wavewarp.bench import run_bench

    results["bench"] = {}
    for dev, sz in sizes_devices:
        rows = run_bench(dev, sz, echo=lambda s: log(out, s))
        results["bench"][dev] = [r.__dict__ | {"wave_us_per_step": r.wave_us_per_step, "nav_us_per_step": r.nav_us_per_step}
                                 for r in rows]
    (out / "results.json").write_text(json.dumps(results, indent=1))
    log(out, "done")


if __name__ == "__main__":
    main()
