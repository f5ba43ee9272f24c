"""A batch of independent networks whose fused blocks of steps advance together, in one launch.

Each member is a callable that does what a single run does (build a planner, explore, send a
wave, navigate), with its own `Network`, `SheetState`s and `Stepper`s. The members run in turn,
one at a time, each in a thread of its own that is only a place to wait: a member runs its
host code until a stepper of it is about to launch its fused block of steps, or until it is
done, and then hands over to the next. Once every unfinished member waits at a launch, one
`run_members` launch (kernels/batch.py) runs all their blocks, block b of the grid the block of
member b, and each member goes on from there as after its own launch.

Why a member keeps its whole host code, rather than the batch driving the phases: a member then
runs the very code a single run does, in the same order, with the same blocks of steps; only
where its launch goes differs. What a member reads back after a block (its clock, its spike
log, its health, its stop) is its own, so its results equal those of the run alone by
construction, and `tests/test_members.py` checks that they do, bit for bit. A member whose run
raises (a numerical blow-up, an interrupt) ends with that error as its result, and the others
go on; a wave that sweeps or dies is in the member's own health, as alone. Only one member's
host code runs at any time, so the host side is as serial as one run after another and shares
Warp's global state (the default device, the kernel cache) as one run does.

What a member may differ in: seed, parameters, scenario, cell count and phase (one exploring
while another sends its wave). What the members of one launch share: the device and the
threads per block. Launches that are not fused blocks (eager steps, captured loops, the SVF and
the set-up kernels) run from the member's own code, alone, as in a single run. On the CPU,
where a launch runs its blocks one after another, `Batch(cpu_threads=N)` splits a round's
members over N launches that run at once.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import warp as wp

from ..kernels.batch import Member, make_run_members

_local = threading.local()

_KERNELS: dict[int, wp.Kernel] = {}


def run_members_kernel(block_dim: int) -> wp.Kernel:
    """The `run_members` variant for blocks of `block_dim` threads (one module each, made once)."""
    if block_dim not in _KERNELS:
        _KERNELS[block_dim] = make_run_members(block_dim)
    return _KERNELS[block_dim]


def current_member() -> _Member | None:
    """The batch member whose code runs in this thread (None: not in a batch)."""
    return getattr(_local, "member", None)


@dataclass
class Outcome:
    """What one member's callable gave: its value, or the exception it raised."""

    value: Any = None
    error: BaseException | None = None

    @property
    def ok(self) -> bool:
        return self.error is None


class _Member:
    def __init__(self, batch: Batch, index: int, task: Callable[[], Any]):
        self.batch = batch
        self.index = index
        self.task = task
        self.resume = threading.Semaphore(0)
        self.stepper = None
        """The stepper waiting at a fused launch (None: running, or finished)."""
        self.finished = False
        self.outcome = Outcome()
        self.launches = 0
        """Fused blocks of steps this member has run in shared launches."""


def member_struct(stepper) -> Member:
    """The `Member` of a stepper's fused launch: its `run_steps` arguments. It is made once per
    phase and stop rule and kept on the stepper: a single launch packs the same list of
    arguments afresh each time, and nothing changes a struct of that list in place within a
    phase but the stop rule's fields of `Control` (`Stepper._set_stop`), which are in the key."""
    key = (stepper._fused_inputs, stepper._stop_key)
    cached = getattr(stepper, "_member_struct", None)
    if cached is not None and cached[0] is key[0] and cached[1] == key[1]:
        return cached[2]
    names = list(Member.vars.keys())
    args = key[0]
    if len(args) != len(names):
        raise ValueError(f"a stepper's fused launch takes {len(args)} arguments, a batch member {len(names)}")
    m = Member()
    for name, value in zip(names, args):
        setattr(m, name, value)
    stepper._member_struct = (key[0], key[1], m)
    return m


def pack_members(structs: list, device) -> tuple[wp.array, wp.array]:
    """([B] Member on `device`, its host copy): the structs' bytes, copied as they are (numpy's
    conversion of the struct's ctypes layout would cost milliseconds a launch). The caller keeps
    the host copy as long as the device one: the copy to a CUDA device is asynchronous."""
    size = ctypes.sizeof(Member.ctype)
    d = wp.get_device(device)
    host = wp.empty(len(structs), dtype=Member, device="cpu", pinned=d.is_cuda)
    for k, s in enumerate(structs):
        ctypes.memmove(host.ptr + k * size, ctypes.addressof(s._ctype), size)
    if not d.is_cuda:
        return host, host
    out = wp.empty(len(structs), dtype=Member, device=d)
    wp.copy(out, host)
    return out, host


M_ARENA_MAX = -8
"""glibc's mallopt parameter for the most malloc arenas (malloc.h)."""


@contextlib.contextmanager
def one_malloc_arena():
    """glibc gives each new thread a malloc arena of its own, which starts cold: every array a
    member's host code allocates first faults its pages in (~0.3 s of system time over 8 small
    T-maze members, 5 % of their run). The member threads never run at once, so they can share
    the main arena without contending. For the length of the block, then the default again
    (where the C library is not glibc, nothing changes)."""
    try:
        libc = ctypes.CDLL(None)
        mallopt = libc.mallopt
        if not hasattr(libc, "gnu_get_libc_version"):
            raise AttributeError
    except (OSError, AttributeError):
        yield
        return
    mallopt(M_ARENA_MAX, 1)
    try:
        yield
    finally:
        mallopt(M_ARENA_MAX, 0)  # 0: glibc's own limit (by the core count)


class Batch:
    """Runs callables as the members of one batch (see the module's docstring)."""

    def __init__(self, cpu_threads: int | None = 1, device: str | None = None):
        """`cpu_threads`: on the CPU, the waiting members are split into this many launches that
        run at once, one an OS thread (None: one a core this process may use). A CPU launch runs
        its blocks one after another on one thread, so this is what lets a batch use more than
        one core. The default is one launch: on the 2-core VM of benchmarks/RESULTS.md, shared
        with other work, two took 8-30 % longer than one (its two cores are not two cores' worth);
        on CUDA every member is in one launch whatever this says. `device`: a CUDA device whose
        context each member's thread makes current before its code runs (CUDA contexts are
        current per OS thread; Warp's own calls name theirs, other CUDA code may not)."""
        self.device = device
        self.cpu_threads = max(1, int(cpu_threads if cpu_threads is not None else len(os.sched_getaffinity(0))
                                      if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1))
        self._back = threading.Semaphore(0)
        self.launches = 0
        """Kernel launches made (on CUDA one a round of the batch; on the CPU up to `cpu_threads`)."""
        self.members: list[_Member] = []
        self._packed: dict[tuple, tuple] = {}
        """(device, block_dim, part) -> (the structs, their packed array, its host copy): remade
        when one changes."""
        self._loaded: set[tuple] = set()
        """(device, block_dim) whose run_members module is loaded: launches at once only after."""
        self._pool = None
        self.launch_seconds = 0.0
        """Wall time of the shared launches, to the end of their work on the device."""

    def run(self, tasks: Sequence[Callable[[], Any]],
            on_done: Callable[[int, Outcome], None] | None = None) -> list[Outcome]:
        """Run every task as a member; returns each one's Outcome, in order. `on_done(k, outcome)`
        hears of each member as it finishes (a progress bar, a results table)."""
        if current_member() is not None:
            raise RuntimeError("a batch cannot run inside a member of another batch")
        self._on_done = on_done
        self.members = [_Member(self, k, t) for k, t in enumerate(tasks)]
        with one_malloc_arena():
            return self._run_members()

    def _run_members(self) -> list[Outcome]:
        threads = [threading.Thread(target=self._body, args=(m,), daemon=True, name=f"wavewarp-member-{m.index}")
                   for m in self.members]
        for t in threads:
            t.start()
        reported = set()
        while True:
            for m in self.members:
                if not m.finished and m.stepper is None:
                    m.resume.release()  # run it until it waits at a launch or is done
                    self._back.acquire()
                if m.finished and m.index not in reported:
                    reported.add(m.index)
                    if self._on_done is not None:
                        self._on_done(m.index, m.outcome)
            waiting = [m for m in self.members if not m.finished and m.stepper is not None]
            if not waiting:
                break
            self._launch(waiting)
            for m in waiting:
                m.stepper = None
        for t in threads:
            t.join()
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None
        return [m.outcome for m in self.members]

    def _body(self, m: _Member) -> None:
        m.resume.acquire()
        _local.member = m
        try:
            if self.device is not None and wp.get_device(self.device).is_cuda:
                wp.get_device(self.device).make_current()
            m.outcome = Outcome(value=m.task())
        except BaseException as e:  # noqa: BLE001 - the member's failure is its result
            m.outcome = Outcome(error=e)
        finally:
            m.finished = True
            m.stepper = None
            self._back.release()

    def wait_launch(self, m: _Member, stepper) -> None:
        """Called in member m's thread in place of its stepper's fused launch: returns once the
        shared launch has run the block."""
        m.stepper = stepper
        self._back.release()
        m.resume.acquire()

    def _launch(self, waiting: list[_Member]) -> None:
        groups: dict[tuple, list] = {}
        for m in waiting:
            s = m.stepper
            groups.setdefault((s.device.alias, s.fused_block_dim), []).append(m)
        for (device, block_dim), group in groups.items():
            started = time.perf_counter()
            kernel = run_members_kernel(block_dim)
            parts = 1 if wp.get_device(device).is_cuda else min(self.cpu_threads, len(group))
            bounds = [len(group) * k // parts for k in range(parts + 1)]
            launches = []
            for k in range(parts):
                part = group[bounds[k]:bounds[k + 1]]
                structs = [member_struct(m.stepper) for m in part]
                known = self._packed.get((device, block_dim, k))
                if known is None or len(known[0]) != len(structs) or any(a is not b for a, b in zip(known[0], structs)):
                    known = (structs, *pack_members(structs, device))
                    self._packed[(device, block_dim, k)] = known
                launches.append((len(part), known[1]))

            def launch(count, members, kernel=kernel, device=device, block_dim=block_dim):
                wp.launch_tiled(kernel, dim=[count], inputs=[members], block_dim=block_dim, device=device)
            if len(launches) > 1 and (device, block_dim) in self._loaded:
                # CPU launches release the GIL while they run, and no two members share an array
                if self._pool is None:
                    self._pool = ThreadPoolExecutor(max_workers=self.cpu_threads - 1,
                                                    thread_name_prefix="wavewarp-launch")
                futures = [self._pool.submit(launch, *a) for a in launches[1:]]
                launch(*launches[0])
                for f in futures:
                    f.result()
            else:  # the first launch loads the module, which must not happen twice at once
                for a in launches:
                    launch(*a)
                self._loaded.add((device, block_dim))
            if wp.get_device(device).is_cuda:  # each member reads its clock next, which waits anyway
                wp.synchronize_device(device)
            self.launch_seconds += time.perf_counter() - started
            for m in group:
                m.launches += 1
            self.launches += len(launches)


def run_batch(tasks: Sequence[Callable[[], Any]], on_done: Callable[[int, Outcome], None] | None = None,
              cpu_threads: int | None = 1, device: str | None = None) -> list[Outcome]:
    """Run `tasks` as one batch of independent networks (see `Batch`)."""
    return Batch(cpu_threads, device).run(tasks, on_done)
