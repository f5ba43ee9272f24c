"""Explored networks kept on disk, so that a scenario explored once is not explored again.

Exploration is most of a plan's time (tens of seconds for the T-maze on a CPU core), and a test
suite, a notebook or a robot on a fixed map explores the same network again and again. With
`WAVEWARP_EXPLORED_CACHE=DIR` set, `Planner.explore` keeps what a spiking exploration leaves
behind in DIR and takes it from there the next time:
- the key is everything an exploration depends on: the code (a hash of every source file of the
  package and its kernels, so a change to either explores afresh), the versions of Warp and
  numpy, the device, the seed, every parameter group but the wave's and navigation's, the
  network's line-of-sight gate, and each environment's arena, homes (the targets) and place cells;
- an entry holds the synapses, their potentials and weights, the exploration's statistics and
  path, every spike it fired and the step its clock reached, so a planner that takes an entry is
  left as exploring would have left it: the same spikes to its spike sinks, the same clock, the
  same plans after it, bit for bit (only the phase's wall time differs);
- an entry is written whole and then renamed, under a lock per key, so processes that explore
  the same key at once (test workers) wait for the first instead of exploring it twice (threads
  of one process do not wait for each other: the later one explores without the cache).
The kNN shortcut (`explore.connectivity = "knn"`) is cheap and never cached.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import io
import os
import threading
from functools import lru_cache
from pathlib import Path

import numpy as np

from .outputs.atomic import atomic_write_bytes
from .phases.explore import Exploration

ENV_VAR = "WAVEWARP_EXPLORED_CACHE"
"""The folder of the cache; unset or empty: no cache."""
FORMAT = 1
"""Layout of an entry; part of the key, so entries of another layout are never read."""
NOT_EXPLORATION = ("wave", "navigate")
"""Parameter groups that an exploration never reads; every other group is part of the key."""
SPIKE_CHUNK = 1 << 16
"""Spikes handed to a spike sink at once when an entry is taken (as the step loop drains them)."""


def cached_explorations() -> ExploredCache | None:
    """The cache named by the environment (`WAVEWARP_EXPLORED_CACHE`), or None when it is off."""
    folder = os.environ.get(ENV_VAR, "").strip()
    return ExploredCache(folder) if folder else None


def source_roots() -> tuple[Path, ...]:
    """The folders whose Python files are the code an exploration runs: the package and its
    kernels (one folder in a wheel, two in a checkout)."""
    import wavewarp.kernels

    roots = {Path(__file__).resolve().parent, Path(wavewarp.kernels.__file__).resolve().parent}
    return tuple(sorted(roots))


def code_version(roots: tuple[Path, ...]) -> str:
    """A hash of every .py file under `roots`, by relative path and content."""
    h = hashlib.sha256()
    for root in roots:
        for path in sorted(Path(root).rglob("*.py")):
            h.update(str(path.relative_to(root)).encode())
            h.update(b"\0")
            h.update(path.read_bytes())
            h.update(b"\0")
    return h.hexdigest()


@lru_cache(maxsize=1)
def _installed_code_version() -> str:
    return code_version(source_roots())


def _arena_bytes(arena) -> bytes:
    """The geometry an exploration walks in: a map's raster, or a polygon arena's outlines."""
    grid = getattr(arena, "grid", None)
    if grid is not None:
        return b"map" + np.ascontiguousarray(grid.free).tobytes() + np.asarray(
            [grid.resolution, *grid.origin], np.float64).tobytes()
    parts = [b"polygons"]
    for kind, polygons in (("free", arena.free), ("obstacles", arena.obstacles)):
        parts.append(kind.encode())
        parts += [np.ascontiguousarray(p, np.float64).tobytes() + b"|" for p in polygons]
    return b"".join(parts)


def exploration_key(planner, code: str | None = None) -> str:
    """The key of the exploration `planner.explore()` would run (see the module docstring)."""
    import warp

    h = hashlib.sha256()

    def add(label: str, data: bytes) -> None:
        h.update(label.encode() + b"=" + data + b"\n")

    add("format", str(FORMAT).encode())
    add("code", (code or _installed_code_version()).encode())
    add("versions", f"warp {warp.config.version} numpy {np.__version__}".encode())
    add("device", str(planner.device).encode())
    add("seed", str(planner.seed).encode())
    for f in dataclasses.fields(planner.params):
        if f.name not in NOT_EXPLORATION:
            add(f"params.{f.name}", repr(getattr(planner.params, f.name)).encode())
    network = planner.sheet.network  # the sensory drive's line-of-sight gate, now and per environment
    add("sight", repr([network.sight is not None] + [s is not None for s in network.environment_sight]).encode())
    for env, layout in zip(planner.scenario.environments, planner.layouts):
        add("arena", _arena_bytes(env.arena))
        add("homes", np.ascontiguousarray(env.target_positions, np.float64).tobytes())
        add("cells", np.ascontiguousarray(layout.positions).tobytes() + str(float(layout.spacing)).encode())
    return h.hexdigest()[:32]


@dataclasses.dataclass
class Entry:
    """What an exploration leaves behind (see the module docstring)."""

    exploration: Exploration
    weights: np.ndarray
    end_step: int
    spike_cells: np.ndarray
    spike_steps: np.ndarray


_HELD: set[str] = set()
"""Keys whose lock a thread of this process holds."""
_HELD_GUARD = threading.Lock()


class ExploredCache:
    """Entries of explored networks in one folder, one file per key."""

    def __init__(self, folder: str | os.PathLike):
        self.folder = Path(folder)

    def path(self, key: str) -> Path:
        return self.folder / f"{key}.npz"

    @contextlib.contextmanager
    def lock(self, key: str):
        """Held while a key is looked up and, on a miss, explored and stored; yields True. Another
        process waits for it; another thread of this process does not (yields False: explore
        without the cache), since the holder may be waiting for that very thread (the members of
        a batch of networks share their launches, wavewarp/model/batch.py)."""
        import fcntl

        with _HELD_GUARD:
            if key in _HELD:
                mine = False
            else:
                _HELD.add(key)
                mine = True
        if not mine:
            yield False
            return
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            with open(self.folder / f"{key}.lock", "a") as f:
                fcntl.flock(f, fcntl.LOCK_EX)
                try:
                    yield True
                finally:
                    fcntl.flock(f, fcntl.LOCK_UN)
        finally:
            with _HELD_GUARD:
                _HELD.discard(key)

    def load(self, key: str) -> Entry | None:
        path = self.path(key)
        if not path.exists():
            return None
        with np.load(path) as z:
            spikes, pairs, duration, silent = z["stats"]
            ex = Exploration(z["pre"], z["potential"], z["path"] if "path" in z else None, int(spikes), int(pairs),
                             float(duration), int(silent), z["environment"] if "environment" in z else None)
            return Entry(ex, z["weights"], int(z["end_step"]), z["spike_cells"], z["spike_steps"])

    def store(self, key: str, entry: Entry) -> None:
        ex = entry.exploration
        optional = {k: v for k, v in (("path", ex.path), ("environment", ex.environment)) if v is not None}
        buf = io.BytesIO()
        np.savez(buf, pre=ex.pre, potential=ex.potential, weights=entry.weights,
                 stats=np.array([ex.spike_count, ex.pair_count, ex.duration_ms, ex.silent_cells], np.float64),
                 end_step=np.int64(entry.end_step), spike_cells=entry.spike_cells, spike_steps=entry.spike_steps,
                 **optional)
        self.folder.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(self.path(key), buf.getvalue())


def replay_spikes(sink, cells: np.ndarray, steps: np.ndarray) -> None:
    """Hand an entry's spikes to a spike sink in the step loop's order and chunk size."""
    if sink is None:
        return
    for start in range(0, len(cells), SPIKE_CHUNK):
        sink(cells[start:start + SPIKE_CHUNK], steps[start:start + SPIKE_CHUNK])
