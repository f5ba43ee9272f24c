"""Run time with and without the Rerun recording, same scenario, same process, warm kernels.

  python benchmarks/recording_overhead.py [SCENARIO] [--repeat 2]
Prints each run's wall time, the ratio, and the recording's size.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from wavewarp.planner import Planner
from wavewarp.outputs.recorder import NullRecorder, RerunRecorder
from wavewarp.world.scenario import load_scenario


def timed(scenario, recorder) -> float:
    t = time.perf_counter()
    Planner(scenario, device="cpu", recorder=recorder).run()
    recorder.close()
    return time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("scenario", nargs="?", default="t-maze")
    ap.add_argument("--repeat", type=int, default=2)
    args = ap.parse_args()
    sc = load_scenario(args.scenario)
    timed(load_scenario(str(Path(__file__).resolve().parents[1] / "tests" / "data" / "tiny.toml")), NullRecorder())
    bare, rec, size = [], [], 0
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.repeat):
            bare.append(timed(sc, NullRecorder()))
            path = Path(tmp) / f"r{k}.rrd"
            rec.append(timed(sc, RerunRecorder(path)))
            size = path.stat().st_size
            print(f"run {k}: without recording {bare[-1]:.2f} s, with {rec[-1]:.2f} s", flush=True)
    print(f"{args.scenario}: best without {min(bare):.2f} s, best with {min(rec):.2f} s, "
          f"ratio {min(rec) / min(bare):.3f}, recording {size / 1e6:.1f} MB")


if __name__ == "__main__":
    main()
