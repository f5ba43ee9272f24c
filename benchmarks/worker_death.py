"""Which mechanism ends a process pool's workers when their driver is killed with SIGKILL?

Each trial starts a driver (this file with --driver): a spawn-context ProcessPoolExecutor of two
workers, bound to the driver by one mechanism, each worker busy with one load. Once both workers
have started their task the driver is sent SIGKILL, and every worker and multiprocessing's
resource tracker is watched (psutil, every 10 ms) until it is gone or `--limit` seconds pass;
what is left is then killed by its pid.

Mechanisms: none; pdeathsig (prctl(PR_SET_PDEATHSIG, SIGKILL), wavewarp.lifeline's choice on
Linux); ppid (a thread polling os.getppid() every 0.2 s, its fallback elsewhere); pipe (a thread
blocked reading a pipe whose only write end the driver holds).
Loads: idle (no task), python (a pure-Python loop), gil (big-integer products: seconds in C
holding the GIL), warp (the tiny scenario explored again and again: Warp CPU kernels).

  python -m benchmarks.worker_death [--trials 5] [--json benchmarks/results/FILE.json]
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

MECHANISMS = ("none", "pdeathsig", "ppid", "pipe")
LOADS = ("idle", "python", "gil", "warp")
ROOT = Path(__file__).resolve().parents[1]
TINY = ROOT / "tests" / "data" / "tiny.toml"


# ---- in the workers -------------------------------------------------------------------------
def bind(mechanism: str, parent_pid: int, reader) -> None:
    from wavewarp import lifeline

    if mechanism == "pdeathsig":
        assert lifeline.set_parent_death_signal()
    elif mechanism == "ppid":
        lifeline.watch_parent(parent_pid)
    elif mechanism == "pipe":
        import threading

        def watch():
            try:
                reader.recv()
            except EOFError:
                os.kill(os.getpid(), signal.SIGKILL)

        threading.Thread(target=watch, daemon=True).start()


def task(load: str, flag_dir: str) -> None:
    if load == "warp":  # Warp started before the flag, so the kill lands in the kernels
        from wavewarp.planner import Planner
        from wavewarp.world.scenario import load_scenario

        scenario = load_scenario(str(TINY))
        Planner(scenario).explore()
    Path(flag_dir, f"started-{os.getpid()}").touch()
    end = time.time() + 120
    while time.time() < end:
        if load == "python":
            x = 0
            for i in range(10**6):
                x += i
        elif load == "gil":
            x = pow(7, 3_000_000)
            for _ in range(20):
                x * x  # about 2 s a product, the GIL held throughout
        elif load == "warp":
            Planner(scenario).explore()


def pid_of(_=None) -> int:
    time.sleep(0.5)  # both workers start: the pool spawns a second one for the second task
    return os.getpid()


# ---- the driver -----------------------------------------------------------------------------
def driver(mechanism: str, load: str, flag_dir: str) -> None:
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor
    from multiprocessing import resource_tracker

    ctx = multiprocessing.get_context("spawn")
    reader, writer = ctx.Pipe(duplex=False)
    pool = ProcessPoolExecutor(2, mp_context=ctx, initializer=bind, initargs=(mechanism, os.getpid(), reader))
    [f.result() for f in [pool.submit(pid_of) for _ in range(2)]]
    workers = sorted(pool._processes)
    tracker = resource_tracker._resource_tracker._pid
    print(json.dumps({"workers": workers, "tracker": tracker}), flush=True)
    if load != "idle":
        for _ in workers:
            pool.submit(task, load, flag_dir)
    else:
        for w in workers:
            Path(flag_dir, f"started-{w}").touch()
    time.sleep(3600)
    writer.close()


# ---- the measurement ------------------------------------------------------------------------
def gone(pid: int) -> bool:
    import psutil

    try:
        return psutil.Process(pid).status() == psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return True


def trial(mechanism: str, load: str, limit: float) -> dict:
    with tempfile.TemporaryDirectory() as flags:
        proc = subprocess.Popen([sys.executable, "-m", "benchmarks.worker_death", "--driver", mechanism, load, flags],
                                stdout=subprocess.PIPE, text=True, cwd=ROOT)
        pids = json.loads(proc.stdout.readline())
        deadline = time.time() + 300
        while len(list(Path(flags).glob("started-*"))) < len(pids["workers"]):
            if time.time() > deadline:
                raise RuntimeError(f"{mechanism}/{load}: the workers never started their task")
            time.sleep(0.05)
    time.sleep(0.5)  # well inside the load
    watched = {**{f"worker{k}": p for k, p in enumerate(pids["workers"])}, "tracker": pids["tracker"]}
    t0 = time.perf_counter()
    proc.kill()
    proc.wait()
    left = dict(watched)
    ended: dict[str, float | None] = {}
    while left and time.perf_counter() - t0 < limit:
        for name, pid in list(left.items()):
            if gone(pid):
                ended[name] = time.perf_counter() - t0
                del left[name]
        time.sleep(0.01)
    for name, pid in left.items():  # survivors: ended here, by their pid
        ended[name] = None
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    return ended


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--driver", nargs=3, help=argparse.SUPPRESS)
    parser.add_argument("--trials", type=int, default=5)
    parser.add_argument("--limit", type=float, default=8.0, help="seconds to wait for the workers to end")
    parser.add_argument("--mechanisms", default=",".join(MECHANISMS))
    parser.add_argument("--loads", default=",".join(LOADS))
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    if args.driver:
        return driver(*args.driver)
    rows = []
    print(f"{'mechanism':<10} {'load':<7} workers ended (s, worst of each trial; - = alive at {args.limit:g} s)"
          f"   tracker ended (s)")
    for mechanism in args.mechanisms.split(","):
        for load in args.loads.split(","):
            trials = [trial(mechanism, load, args.limit) for _ in range(args.trials)]
            rows.append({"mechanism": mechanism, "load": load, "trials": trials})
            worst = [None if any(v is None for k, v in t.items() if k != "tracker")
                     else max(v for k, v in t.items() if k != "tracker") for t in trials]
            tracker = [t["tracker"] for t in trials]
            show = lambda xs: " ".join("-" if x is None else f"{x:.2f}" for x in xs)  # noqa: E731
            print(f"{mechanism:<10} {load:<7} {show(worst):<40} {show(tracker)}", flush=True)
    if args.json:
        args.json.write_text(json.dumps({"python": sys.version.split()[0], "platform": sys.platform,
                                         "limit_s": args.limit, "rows": rows}, indent=1) + "\n")


if __name__ == "__main__":
    main()
