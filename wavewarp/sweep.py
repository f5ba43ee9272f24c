"""`wavewarp sweep`: every point of a spec as one task, on a local process pool, on Ray, or as the
members of batches of networks in this process (the batch engine, the default for a CUDA spec),
with results streamed into DIR/results.csv (and results.parquet where pyarrow is installed).

- Resumable: points already in the table with status ok are skipped. The table is rewritten
  whole for each finished point (a temporary file, fsync'd, then renamed over it), so however
  the sweep ends it holds whole rows only, and a point in flight at the stop is absent.
- Stoppable: on SIGINT or SIGTERM (wavewarp.interrupt) the driver stops starting points, keeps
  the ones that finished, and ends the rest: the local engine kills its workers, Ray cancels
  the outstanding tasks and shuts down a local instance the sweep started (a cluster it only
  connected to is left running). Ray joins a cluster only when asked (`--address`, RAY_ADDRESS),
  never one that an old session folder names (wavewarp/sweep_ray.py). Local workers die with the driver however it ends, SIGKILL
  included (wavewarp.lifeline).
- A failed point is recorded with its one-line error (status failed) and retried at most
  `retries` times; it does not stop the sweep. A run that reaches no target is an outcome (ok).
  Each point has one row: a rerun that tries a failed point again replaces its row.
- No wasted work: a finished sweep starts no worker and no Warp; points that differ only in wave
  or navigation parameters share one explored network (DIR/networks/, keyed by scenario, seed
  and the parameters exploration depends on; two such points that start at the same moment
  may both explore, and the later save wins, unchanged).
The same task function runs under every engine.
"""

from __future__ import annotations

import csv
import io
import os
import signal
import sys
import time
from pathlib import Path

from .sweep_spec import Point, SweepSpec

FIXED_COLUMNS = ("status", "error", "wall_s", "device", "version")


def columns(spec: SweepSpec) -> list[str]:
    return [*spec.axis_names, "seed", *spec.metrics, *FIXED_COLUMNS]


def cell_text(value) -> str:
    return "" if value is None else (repr(value) if isinstance(value, float) else str(value))


def row_key(spec: SweepSpec, row: dict) -> tuple:
    return tuple(row[a] for a in spec.axis_names) + (row["seed"],)


def point_key(spec: SweepSpec, point: Point) -> tuple:
    return tuple(cell_text(v) for _, v in point.values) + (str(point.seed),)


def read_table(path: Path, spec: SweepSpec) -> list[dict]:
    """The rows of an earlier run; a torn last line (a table appended to line by line, as
    earlier versions wrote it) is dropped."""
    if not path.exists():
        return []
    text = path.read_text(encoding="utf-8")
    lines = text.splitlines(keepends=True)
    if lines and not lines[-1].endswith("\n"):
        lines = lines[:-1]
    rows = list(csv.DictReader(io.StringIO("".join(lines))))
    names = columns(spec)
    if rows and list(rows[0].keys()) != names:
        raise ValueError(f"{path} holds another sweep's table (columns {list(rows[0].keys())}); use another --out")
    return [r for r in rows if None not in r.values() and len(r) == len(names)]


def missing_points(spec: SweepSpec, rows: list[dict]) -> list[Point]:
    """The points of the spec without a row of status ok."""
    done = {row_key(spec, r) for r in rows if r["status"] == "ok"}
    return [p for p in spec.points() if point_key(spec, p) not in done]


class Table:
    """results.csv, rewritten whole and renamed into place for each finished point."""

    def __init__(self, path: Path, spec: SweepSpec):
        self.path = path
        self.names = columns(spec)
        rows = {self._key(r): r for r in read_table(path, spec)}  # the last row of a point: tables of
        self.rows = list(rows.values())                            # earlier versions held a failed one twice
        self._write()  # without a torn tail

    def add(self, row: dict) -> None:
        """The point's row, in place of any earlier row of the same point (a failed one that a
        rerun tried again): one row per point."""
        new = {k: cell_text(row.get(k)) for k in self.names}
        key = self._key(new)
        self.rows[:] = [r for r in self.rows if self._key(r) != key] + [new]  # in place: callers hold the list
        self._write()

    def _key(self, row: dict) -> tuple:
        return tuple(row[k] for k in self.names[:self.names.index("seed") + 1])

    def _write(self) -> None:
        from .outputs.atomic import atomic_write_bytes

        buf = io.StringIO(newline="")
        w = csv.DictWriter(buf, self.names)
        w.writeheader()
        w.writerows(self.rows)
        atomic_write_bytes(self.path, buf.getvalue().encode("utf-8"))


def run_point(spec: SweepSpec, point: Point, cache_dir: str) -> dict:
    """One task: the point's scenario explored (or its cached network loaded), then planned; the
    row of the table. Runs in a worker process, under either engine."""
    t = time.perf_counter()
    row = {name: value for name, value in point.values} | {"seed": point.seed}
    from .version import __version__

    row.update(device=spec.device, version=__version__)
    try:
        from .api import PlanningNetwork, load
        from .outputs.run_dir import summary_dict
        from .planner import Planner
        from .sweep_spec import metric_value

        scenario = spec.scenario(point)
        network = Path(cache_dir) / f"{spec.exploration_key(scenario)}.npz"
        if network.exists():
            net = load(network, device=spec.device, scenario=scenario, check=False)  # the key says it matches
        else:
            planner = Planner(scenario, device=spec.device)
            planner.explore()
            net = PlanningNetwork(planner)
            network.parent.mkdir(parents=True, exist_ok=True)
            net.save(network)
        summary = summary_dict(net.plan().result)
        for m in spec.metrics:
            row[m] = metric_value(summary, m)
        row.update(status="ok", error="")
    except Exception as e:  # a failed point is a row, never the end of the sweep
        message = " ".join(f"{type(e).__name__}: {e}".split())[:300]
        row.update(status="failed", error=message)
    row["wall_s"] = time.perf_counter() - t
    return row


def _start_worker(driver_pid: int) -> None:
    """A local worker leaves SIGINT and SIGTERM to the driver, which stops it itself (a terminal's
    Ctrl-C and a scheduler's SIGTERM often reach the whole process group: a worker that died of
    one would read as a failed point), and dies with the driver however it ends."""
    from . import lifeline

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    lifeline.bind_to_parent(driver_pid)


def failed_row(point: Point, error: BaseException) -> dict:
    row = {name: value for name, value in point.values} | {"seed": point.seed}
    return row | {"status": "failed", "error": " ".join(f"{type(error).__name__}: {error}".split())[:300]}


class LocalEngine:
    """A process pool on this machine (spawned workers: each starts Warp once). It is started
    from the main thread, which lives as long as the driver (wavewarp.lifeline says why)."""

    def __init__(self, workers: int):
        self.workers = workers
        self._start()

    def _start(self) -> None:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        self.pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=multiprocessing.get_context("spawn"),
                                        initializer=_start_worker, initargs=(os.getpid(),))

    def submit(self, *args):
        return self.pool.submit(run_point, *args)

    def wait(self, pending: set, timeout: float = 0.5):
        """Finished tasks as (future, row or the exception that ended the task); [] after `timeout` s."""
        from concurrent.futures import FIRST_COMPLETED, wait
        from concurrent.futures.process import BrokenProcessPool

        done, _ = wait(pending, timeout=timeout, return_when=FIRST_COMPLETED)
        out = []
        for f in done:
            try:
                out.append((f, f.result()))
            except BrokenProcessPool as e:  # a worker died: its tasks fail, a new pool takes the rest
                out.append((f, e))
            except Exception as e:
                out.append((f, e))
        if any(isinstance(r, BrokenProcessPool) for _, r in out):
            self.pool.shutdown(wait=False, cancel_futures=True)
            self._start()
        return out

    def stop(self, pending: set) -> None:
        """End now: the workers are killed, so the points they ran are absent from the table."""
        workers = list(getattr(self.pool, "_processes", {}).values())
        for p in workers:
            p.kill()
        self.pool.shutdown(wait=False, cancel_futures=True)
        for p in workers:
            p.join(timeout=5)

    def close(self) -> None:
        self.pool.shutdown(wait=True)


class RayEngine:
    """Tasks on a Ray cluster (`address`, or RAY_ADDRESS), or on a local Ray instance of the
    sweep's own, never on one found by chance (wavewarp/sweep_ray.py); a CUDA point asks for a GPU."""

    def __init__(self, address: str | None, device: str, echo=print):
        from .sweep_ray import ray_target

        try:
            import ray
        except ImportError:
            raise RuntimeError("--engine ray needs Ray: pip install '.[ray]'") from None
        self.ray = ray
        self.connected_here = not ray.is_initialized()
        """Whether this sweep called ray.init (and so calls ray.shutdown). Where that started a
        local instance shutdown ends it; where it connected to a cluster, shutdown leaves it
        running."""
        if self.connected_here:
            target = ray_target(address)
            echo(target.message)
            handlers = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
            env = os.environ.pop("RAY_ADDRESS", None) if address else None  # Ray reads it before its argument
            try:
                ray.init(address=target.address, ignore_reinit_error=True, log_to_driver=False)
            finally:
                if env is not None:
                    os.environ["RAY_ADDRESS"] = env
            for s, h in handlers.items():  # ray.init sets a SIGTERM handler of its own (sys.exit)
                signal.signal(s, h)
        gpus = 1 if device.startswith("cuda") else 0
        self.remote = ray.remote(num_cpus=1, num_gpus=gpus)(run_point)

    def submit(self, *args):
        return self.remote.remote(*args)

    def wait(self, pending: set, timeout: float = 0.5):
        done, _ = self.ray.wait(list(pending), num_returns=1, timeout=timeout)
        out = []
        for ref in done:
            try:
                out.append((ref, self.ray.get(ref)))
            except Exception as e:  # a task or its worker failed
                out.append((ref, e))
        return out

    def stop(self, pending: set) -> None:
        """Cancel the outstanding tasks (their workers are ended), then close."""
        for ref in pending:
            self.ray.cancel(ref, force=True)
        self.close()

    def close(self) -> None:
        if self.connected_here:
            self.ray.shutdown()


class _Point:
    """A point handed to the batch engine, until its batch runs."""


class BatchEngine:
    """The points as the members of batches of networks in this process (wavewarp/model/batch.py):
    the same task function as the other engines, each point's fused steps in shared launches
    with the other points of its batch. `wait` runs every point submitted since the last batch
    as one batch, to its end, and hands back their rows; a stop (SIGINT, SIGTERM) reaches every
    member at its next block of steps, and the points it stopped are left out, for a rerun."""

    def __init__(self, batch: int, device: str):
        self.capacity = batch
        """Points in one batch: the driver submits at most this many before it waits."""
        self.device = device
        self._queued: list = []

    def submit(self, *args):
        token = _Point()
        self._queued.append((token, args))
        return token

    def wait(self, pending: set, timeout: float = 0.5):
        from . import interrupt
        from .model.batch import run_batch

        todo = [(t, a) for t, a in self._queued if t in pending]
        self._queued = [(t, a) for t, a in self._queued if t not in pending]
        if not todo:
            return []
        outcomes = run_batch([lambda a=a: run_point(*a) for _, a in todo], device=self.device)
        stopped = interrupt.requested()
        out = []
        for (token, _), o in zip(todo, outcomes):
            row = o.value if o.ok else o.error
            if stopped and (not o.ok or row.get("status") != "ok"):
                continue  # ended by the stop, not by its own failure: absent from the table
            out.append((token, row))
        return out

    def stop(self, pending: set) -> None:
        self._queued = []

    def close(self) -> None:
        self._queued = []


def run_sweep(spec: SweepSpec, out: Path, engine: str = "local", address: str | None = None, workers: int = 1,
              retries: int = 1, progress: bool | None = None, echo=print, batch: int | None = None
              ) -> tuple[list[dict], bool]:
    """Every point not yet in the table; returns (rows, interrupted). SIGINT and SIGTERM stop it
    (wavewarp.interrupt): the points that finished are kept, the rest are left for a rerun."""
    from . import interrupt

    out.mkdir(parents=True, exist_ok=True)
    table = Table(out / "results.csv", spec)
    todo = missing_points(spec, table.rows)
    echo(f"{len(spec.points())} points, {len(spec.points()) - len(todo)} already done, {len(todo)} to run")
    if not todo:
        return table.rows, False
    with interrupt.handling():
        return table.rows, _run(spec, table, todo, out, engine, address, workers, retries, progress, batch, echo)


def _run(spec, table, todo, out, engine, address, workers, retries, progress, batch=None, echo=print) -> bool:
    """The points of `todo` into `table`; True when a signal stopped them."""
    from tqdm.auto import tqdm

    from . import interrupt

    if engine == "batch":
        runner = BatchEngine(batch or 16, spec.device)
    else:
        runner = LocalEngine(workers) if engine == "local" else RayEngine(address, spec.device, echo)
    limit = getattr(runner, "capacity", max(1, workers) * 2)
    bar = tqdm(total=len(todo), desc="sweep", unit="point", disable=not (sys.stderr.isatty() if progress is None
                                                                        else progress))
    attempts: dict = {}
    pending: dict = {}
    queue = list(todo)
    cache = str(out / "networks")
    finished = False

    def record(results) -> None:
        for future, row in results:
            p = pending.pop(future)
            if isinstance(row, BaseException):
                row = failed_row(p, row) | {"wall_s": None, "device": spec.device, "version": None}
            if row["status"] == "failed" and attempts[p] <= retries:
                queue.insert(0, p)  # retried before the rest (or, after a stop, left for a rerun)
                continue
            table.add(row)
            bar.update(1)

    try:
        while (queue or pending) and not interrupt.requested():
            while queue and len(pending) < limit:
                p = queue.pop(0)
                attempts[p] = attempts.get(p, 0) + 1
                pending[runner.submit(spec, p, cache)] = p
            record(runner.wait(set(pending)))
        while pending and (results := runner.wait(set(pending), timeout=0)):  # stopped: what finished is kept
            record(results)
        finished = not interrupt.requested()
    finally:
        bar.close()
        if finished:
            runner.close()
        else:
            runner.stop(set(pending))
    return not finished


def write_parquet(out: Path) -> Path | None:
    """results.parquet beside results.csv, the same table, written whole (wavewarp/outputs/atomic.py):
    a stop mid-write leaves the earlier file or none, never a torn one. None without pyarrow."""
    try:
        import pyarrow as pa
        import pyarrow.csv as pacsv
        import pyarrow.parquet as pq
    except ImportError:
        return None
    from .outputs import atomic

    sink = pa.BufferOutputStream()
    pq.write_table(pacsv.read_csv(out / "results.csv"), sink)
    atomic.atomic_write_bytes(out / "results.parquet", sink.getvalue().to_pybytes())
    return out / "results.parquet"


def _number(text: str) -> float | None:
    try:
        return float(text)
    except (TypeError, ValueError):
        return None


def summarize(spec: SweepSpec, rows: list[dict], out: Path, echo=print) -> None:
    """A table of each metric's mean per axis value, and DIR/sweep.png: each numeric metric
    against each axis (text axes as categories)."""
    import numpy as np

    ok = [r for r in rows if r["status"] == "ok"]
    echo(f"{len(ok)} points ok, {len(rows) - len(ok)} failed")
    for axis in spec.axis_names:
        values = sorted({r[axis] for r in ok}, key=lambda v: (_number(v) is None, _number(v) or 0.0, v))
        for value in values:
            sel = [r for r in ok if r[axis] == value]
            means = []
            for m in spec.metrics:
                vals = [x for x in (_number(r[m]) for r in sel) if x is not None]
                means.append(f"{m}={np.mean(vals):.4g}" if vals else f"{m}=-")
            echo(f"  {axis} = {value}: " + ", ".join(means))
    if not ok or not spec.axis_names:
        return
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(spec.metrics), len(spec.axis_names), squeeze=False,
                             figsize=(3.2 * len(spec.axis_names), 2.6 * len(spec.metrics)))
    for i, m in enumerate(spec.metrics):
        for j, axis in enumerate(spec.axis_names):
            ax = axes[i][j]
            categories = sorted({r[axis] for r in ok})
            numeric = all(_number(c) is not None for c in categories)
            pts = [((_number(r[axis]) if numeric else categories.index(r[axis])), _number(r[m])) for r in ok]
            pts = [p for p in pts if p[1] is not None]
            if pts:
                ax.plot(*zip(*pts), "o", ms=4)
            if not numeric:
                ax.set_xticks(range(len(categories)), categories, fontsize=7)
            ax.set_xlabel(axis, fontsize=8)
            ax.set_ylabel(m, fontsize=8)
            ax.tick_params(labelsize=7)
    fig.tight_layout()
    fig.savefig(out / "sweep.png", dpi=110)
    plt.close(fig)
