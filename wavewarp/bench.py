"""`wavewarp bench`: wall time of the wave and of navigation on open square sheets of growing size.

Each size builds a square arena with N place cells and the line-of-sight kNN connectivity
(exploration is not timed here: its cost is set by the model time it needs), sends one wave from
a corner with noise off, then runs one navigation trial for a fixed model time. Times exclude
kernel compilation (a warm-up wave on the smallest sheet runs first). Every number printed is
measured in this run, on the device named.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import warp as wp

from .arena import Arena
from .cells import PlaceCells, place_cells
from .device import init_warp, resolve_device
from .explore import knn_connectivity
from .navigate import Navigator
from .sheet import Sheet
from .params import ModelParameters
from .wave import run_wave


@dataclass
class BenchRow:
    device: str
    cells: int
    synapses: int
    wave_steps: int
    wave_seconds: float
    wave_spikes: int
    nav_steps: int
    nav_seconds: float
    fired_fraction: float

    @property
    def wave_us_per_step(self) -> float:
        return 1e6 * self.wave_seconds / max(1, self.wave_steps)

    @property
    def nav_us_per_step(self) -> float:
        return 1e6 * self.nav_seconds / max(1, self.nav_steps)


def square_sheet(n: int, device: str, seed: int = 0) -> tuple[Arena, PlaceCells, Sheet, ModelParameters]:
    params = ModelParameters().replace(cells={"cell_count": n}, navigate={"time_limit": 200.0})
    arena = Arena.from_lists([[[0, 0], [1, 0], [1, 1], [0, 1]]])
    rng = np.random.default_rng(seed)
    cells = place_cells(arena, params.cells, rng)
    sheet = Sheet(cells.positions, params, device, seed, cells.spacing)
    ex = knn_connectivity(arena, cells, params.synapse.inputs_per_cell)
    sheet.set_synapses(ex.pre, np.where(ex.pre >= 0, params.synapse.weight, 0.0))
    return arena, cells, sheet, params


def bench_size(n: int, device: str, navigate: bool = True) -> BenchRow:
    arena, cells, sheet, params = square_sheet(n, device)
    target = np.array([[0.05, 0.05]])
    wp.synchronize_device(device)
    t0 = time.perf_counter()
    step0 = sheet.step_index
    head0 = sheet.spikes_so_far
    res = run_wave(sheet, cells, target, params)
    wp.synchronize_device(device)
    t1 = time.perf_counter()
    wave_steps = sheet.step_index - step0
    spikes = sheet.spikes_so_far - head0
    nav_steps, nav_seconds = 0, 0.0
    if navigate:
        nav = Navigator(sheet, arena, cells, target, params)
        s0 = sheet.step_index
        t2 = time.perf_counter()
        nav.run(np.array([0.9, 0.9]))
        wp.synchronize_device(device)
        nav_seconds = time.perf_counter() - t2
        nav_steps = sheet.step_index - s0
    return BenchRow(device, cells.count, int(sheet.synapses.pre.shape[0]), wave_steps, t1 - t0, spikes, nav_steps,
                    nav_seconds, res.fired_fraction)


def run_bench(device: str, sizes: list[int], navigate: bool = True, echo=print) -> list[BenchRow]:
    init_warp()
    device = resolve_device(device)
    bench_size(min(sizes), device, navigate)  # compile and warm up
    rows = []
    echo(f"{'device':<8} {'cells':>9} {'wave steps':>10} {'wave s':>8} {'us/step':>8} {'spikes':>9} "
         f"{'fired':>6} {'nav us/step':>11}")
    for n in sizes:
        r = bench_size(n, device, navigate)
        rows.append(r)
        echo(f"{r.device:<8} {r.cells:>9} {r.wave_steps:>10} {r.wave_seconds:>8.3f} {r.wave_us_per_step:>8.1f} "
             f"{r.wave_spikes:>9} {r.fired_fraction:>6.3f} {r.nav_us_per_step:>11.1f}")
    return rows
