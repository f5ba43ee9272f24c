"""`wavewarp bench`: build, wave + STDP + SVF, and batched navigation on open square sheets of
growing size, timed apart, optionally beside Brian2 and a scipy Dijkstra on the same graph.

Each size builds a square arena with N place cells and the line-of-sight kNN connectivity
(exploration is not timed: its cost is set by the model time it needs), sends one wave from a
corner with noise off (the bench sets `wave.max_duration` so that the largest sheets finish),
then navigates a batch of starts for a fixed model time. Times exclude kernel compilation (a
warm-up on the smallest sheet runs first). Every number is measured in this run, on the device
named; the baselines run on this machine's CPU.
"""

from __future__ import annotations

import dataclasses
import json
import math
import resource
import time
from dataclasses import asdict, dataclass

import numpy as np
import warp as wp

from .world.arena import Arena
from .world.cells import PlaceCells, place_cells
from .model.device import init_warp, resolve_device
from .phases.explore import knn_connectivity
from .phases.navigate import Navigator
from .model.params import ModelParameters
from .model.sheet import Sheet
from .model.work import WorkTally
from .phases.wave import run_wave
from .phases.wave_agreement import compare_waves, wave_record

TARGET = np.array([[0.02, 0.02]])
NAV_STARTS = np.array([[0.9, 0.9], [0.5, 0.9], [0.9, 0.5], [0.5, 0.5]])
NAV_MS = 200.0


@dataclass
class BenchRow:
    device: str
    cells: int
    synapses: int
    steps: int
    """Simulated steps of the wave."""
    fired_fraction: float
    wave_s: float
    """Wave + STDP + SVF, with the copies of the SVF and first-spike times to the host."""
    us_per_step: float
    navigate_s: float
    navigate_steps: int
    navigate_trials: int
    build_s: float
    synaptic_events_per_s: float
    """Spike deliveries (spikes x out-degree) of the wave per second of wave_s."""
    peak_host_mb: float
    peak_device_mb: float | None
    work_per_step: dict | None = None
    """Means over the wave's steps of what a step touched: cells_integrated, synapses_visited,
    atomics, bytes_moved (kernels/work.py's counters and byte model), from one more wave with
    counting on after the timed ones."""
    work_by_stage: dict | None = None
    """The same means by kernel stage (integrate, propagate, decay, end), with each stage's events."""
    brian2_cpp_wave_s: float | None = None
    brian2_cpp_compile_s: float | None = None
    brian2_cython_wave_s: float | None = None
    dijkstra_s: float | None = None
    brian2_same_first_spike_fraction: float | None = None
    """Cells whose first-spike steps in Brian2 (C++ standalone, as it runs the model) and in
    wavewarp are at most one step apart."""
    brian2_identical_first_spike_fraction: float | None = None
    """Cells whose first-spike steps are identical, Brian2 as it runs the model."""
    brian2_corrected_identical_first_spike_fraction: float | None = None
    """The same with Brian2 correcting the current at each weight change, as wavewarp does."""
    brian2_every_cell_once: bool | None = None
    """Every cell fired exactly once in both waves."""
    brian2_dw_correlation: float | None = None
    """Pearson correlation of every synapse's weight change, Brian2 against wavewarp."""
    brian2_svf_angle_median_deg: float | None = None
    """Median angle between the two SVFs (Eq. 9 of each side's weight change), degrees."""


def bench_params(n: int, overrides: dict | None = None) -> ModelParameters:
    """The bench's parameters: noise off in the wave, a limit long enough for a corner wave, then
    `overrides` ({group: {field: value}}, checked by the caller) on top; n cells whatever they say."""
    side_ms = 2.0 * math.sqrt(2.0 * n) / 0.4  # the diagonal at a front speed of >= 0.4 spacings/ms
    groups = {"wave": {"noise": False, "max_duration": side_ms + 200.0}, "navigate": {"time_limit": NAV_MS},
              "explore": {"connectivity": "knn"}}
    for group, values in (overrides or {}).items():
        groups[group] = {**groups.get(group, {}), **values}
    groups["cells"] = {**groups.get("cells", {}), "cell_count": n}
    return ModelParameters().replace(**groups)


def build_sheet(n: int, device: str, seed: int = 0, overrides: dict | None = None
                ) -> tuple[Arena, PlaceCells, Sheet, ModelParameters, np.ndarray]:
    params = bench_params(n, overrides)
    arena = Arena.from_lists([[[0, 0], [1, 0], [1, 1], [0, 1]]])
    cells = place_cells(arena, params.cells, np.random.default_rng(seed))
    sheet = Sheet(cells.positions, params, device, seed, cells.spacing)
    pre = knn_connectivity(arena, cells, params.synapse.inputs_per_cell).pre
    sheet.set_synapses(pre, np.where(pre >= 0, params.synapse.weight, 0.0))
    return arena, cells, sheet, params, pre


def peak_device_mb(device: str) -> float | None:
    if not device.startswith("cuda"):
        return None
    try:
        return wp.get_mempool_used_mem_high(device) / 2**20
    except Exception:  # older Warp or no mempool
        return None


def bench_size(n: int, device: str, navigate: bool = True, repeats: int = 3,
               overrides: dict | None = None, agreement: bool = False) -> tuple[BenchRow, dict]:
    """One size: the build once, the best of `repeats` waves (each from the explored weights),
    then one batch of navigation trials. `agreement` also reads the last wave's record (weights,
    membranes, currents: `wave_agreement.WaveRecord`) into the sheet's data, for Brian2."""
    t0 = time.perf_counter()
    arena, cells, sheet, params, pre = build_sheet(n, device, overrides=overrides)
    wp.synchronize_device(device)
    build_s = time.perf_counter() - t0
    explored = sheet.weights()
    wave_s = math.inf
    for _ in range(repeats):
        sheet.set_weights(explored)
        wp.synchronize_device(device)
        t1 = time.perf_counter()
        res = run_wave(sheet, cells, TARGET, params, keep_weights=False, block=1 << 20)
        wp.synchronize_device(device)
        wave_s = min(wave_s, time.perf_counter() - t1)
    work = count_wave_work(sheet, cells, params, explored)
    record = None
    if agreement:
        record = wave_record(dataclasses.replace(res, weights_before=explored, weights_after=sheet.weights()),
                             params.neuron.dt, sheet)
    degree = np.bincount(pre[pre >= 0], minlength=cells.count)
    events = float(np.sum(res.spike_total * degree))
    nav_s, nav_steps, trials = 0.0, 0, 0
    if navigate:
        nav = Navigator(sheet, arena, cells, TARGET, params)
        s0 = sheet.step_index
        t2 = time.perf_counter()
        nav.run_batch(NAV_STARTS)
        wp.synchronize_device(device)
        nav_s = time.perf_counter() - t2
        nav_steps, trials = sheet.step_index - s0, len(NAV_STARTS)
    row = BenchRow(
        device=str(wp.get_device(device)), cells=cells.count, synapses=int((pre >= 0).sum()), steps=res.steps,
        fired_fraction=res.fired_fraction, wave_s=wave_s, us_per_step=1e6 * wave_s / max(1, res.steps),
        navigate_s=nav_s, navigate_steps=nav_steps, navigate_trials=trials, build_s=build_s,
        synaptic_events_per_s=events / wave_s, peak_host_mb=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        peak_device_mb=peak_device_mb(device), work_per_step=work.per_step("wave"),
        work_by_stage=work.per_step_by_stage("wave"))
    sheet_data = {"positions": cells.positions, "pre": pre, "weight": params.synapse.weight,
                  "exciters": res.source_cells[0], "duration_ms": res.steps * params.neuron.dt,
                  "first_spike_ms": res.first_spike_ms, "params": params, "explored": explored,
                  "record": record, "result": res}
    return row, sheet_data


def count_wave_work(sheet: Sheet, cells: PlaceCells, params: ModelParameters, explored: np.ndarray) -> WorkTally:
    """One untimed wave from the explored weights with the work counters on (the same spikes as
    without). The sheet's weights are left as the wave made them, as after a timed one."""
    tally = WorkTally()
    sheet.set_weights(explored)
    sheet.stepper.count_work(tally)
    try:
        run_wave(sheet, cells, TARGET, params, keep_weights=False, block=1 << 20)
    finally:
        sheet.stepper.count_work(None)
    return tally


def dijkstra_seconds(positions: np.ndarray, pre: np.ndarray, sources: np.ndarray) -> float:
    """One scipy Dijkstra from the exciter cells over the synapse graph (edge length: distance
    between centres); the time of the call alone."""
    from scipy.sparse.csgraph import dijkstra

    from .reference.synapse_graph import synapse_graph

    graph = synapse_graph(positions, pre)
    t = time.perf_counter()
    dijkstra(graph, directed=True, indices=sources, min_only=True)
    return time.perf_counter() - t


def load_baselines():
    """benchmarks/baselines.py of a source checkout (the baselines are not part of the package):
    the one beside the package, else the one under the current folder."""
    import importlib.util
    from pathlib import Path

    here = Path(__file__).resolve().parents[1] / "benchmarks" / "baselines.py"
    path = next((p for p in (here, Path.cwd() / "benchmarks" / "baselines.py") if p.exists()), None)
    if path is None:
        raise RuntimeError("--baselines runs from a source checkout (benchmarks/baselines.py not found)")
    spec = importlib.util.spec_from_file_location("wavewarp_baselines", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    if not module.brian2_available():
        raise RuntimeError("--baselines needs Brian2: pip install '.[bench]'")
    return module


def brian2_columns(base, row: BenchRow, data: dict, repeats: int = 3) -> None:
    """Brian2 on the sheet of `data` (bench_size's, with `agreement`): C++ standalone and cython
    timed, best of `repeats`; the C++ waves, as Brian2 runs the model and with the current
    corrected as wavewarp does, compared with wavewarp's (`wave_agreement`). Both C++ waves come
    from one build of the sheet's project, its correction switched off and on at run time."""
    args = (data["result"], data["pre"], data["explored"], data["params"])
    (plain, cpp), (corrected, _) = base.brian2_waves(*args, "cpp_standalone", runs=[(False, repeats), (True, 1)])
    row.brian2_cpp_wave_s, row.brian2_cpp_compile_s = cpp["run_s"], cpp["compile_s"]
    row.brian2_cython_wave_s = base.brian2_wave(*args, "cython", repeats=repeats)[1]["run_s"]
    ag = compare_waves(data["record"], plain, data["positions"], data["pre"])
    exact = compare_waves(data["record"], corrected, data["positions"], data["pre"])
    row.brian2_same_first_spike_fraction = ag.same_first_spike_fraction
    row.brian2_identical_first_spike_fraction = ag.identical_first_spike_fraction
    row.brian2_corrected_identical_first_spike_fraction = exact.identical_first_spike_fraction
    row.brian2_every_cell_once = min(ag.single_spike_a, ag.single_spike_b, exact.single_spike_b) == 1.0
    row.brian2_dw_correlation = ag.dw_correlation
    row.brian2_svf_angle_median_deg = ag.svf_angle_median_deg


def fitted_exponent(rows: list[BenchRow], low: int = 0, high: int = 1 << 62) -> float | None:
    use = [r for r in rows if low <= r.cells <= high]
    if len(use) < 2:
        return None
    x = np.log([r.cells for r in use])
    y = np.log([r.wave_s for r in use])
    return float(np.polyfit(x, y, 1)[0])


def run_bench(device: str, sizes: list[int], navigate: bool = True, baselines: bool = False,
              json_path: str | None = None, echo=print, on_row=None, overrides: dict | None = None) -> list[BenchRow]:
    """Bench every size; `on_row(row, sheet_data)` sees each size's network (for other baselines);
    `overrides` changes parameters as `wavewarp bench --set` does."""
    init_warp()
    device = resolve_device(device)
    bench_size(min(sizes), device, navigate, repeats=1, overrides=overrides)  # compile and warm up
    base = load_baselines() if baselines else None
    rows = []
    echo(f"{'device':<8} {'cells':>9} {'steps':>6} {'wave s':>8} {'us/step':>8} {'fired':>6} {'nav s':>7} "
         f"{'build s':>7} {'Mev/s':>7} {'brian2 cpp':>10} {'cython':>8} {'dijkstra':>8}")
    for n in sizes:
        row, data = bench_size(n, device, navigate, overrides=overrides, agreement=base is not None)
        if base is not None:
            row.dijkstra_s = min(dijkstra_seconds(data["positions"], data["pre"], data["exciters"]) for _ in range(3))
            brian2_columns(base, row, data)
        rows.append(row)
        if on_row is not None:
            on_row(row, data)

        def fmt(x):
            return f"{x:.3f}" if x is not None else "-"
        echo(f"{row.device:<8} {row.cells:>9} {row.steps:>6} {row.wave_s:>8.3f} {row.us_per_step:>8.1f} "
             f"{row.fired_fraction:>6.3f} {row.navigate_s:>7.3f} {row.build_s:>7.2f} "
             f"{row.synaptic_events_per_s / 1e6:>7.2f} {fmt(row.brian2_cpp_wave_s):>10} "
             f"{fmt(row.brian2_cython_wave_s):>8} {fmt(row.dijkstra_s):>8}")
        if row.work_per_step is not None:
            w = row.work_per_step
            echo(f"{'':<8} work per step: {w['cells_integrated']:.0f} cells integrated, {w['synapses_visited']:.0f} "
                 f"synapses visited, {w['atomics']:.0f} atomics, {w['bytes_moved'] / 1e3:.1f} kB")
        if row.brian2_dw_correlation is not None:
            echo(f"{'':<8} agreement with Brian2: first spike within a step "
                 f"{row.brian2_same_first_spike_fraction:.4f}, "
                 f"identical {row.brian2_identical_first_spike_fraction:.4f} (current corrected "
                 f"{row.brian2_corrected_identical_first_spike_fraction:.4f}), every cell once "
                 f"{row.brian2_every_cell_once}, dw r {row.brian2_dw_correlation:.6f}, SVF angle median "
                 f"{row.brian2_svf_angle_median_deg:.2e} deg")
    exponent = fitted_exponent(rows)
    if exponent is not None:
        echo(f"wave time grows as N^{exponent:.2f} over {rows[0].cells}-{rows[-1].cells} cells")
    if json_path:
        out = {"results": [asdict(r) for r in rows], "wave_exponent": exponent, "overrides": overrides or {}}
        with open(json_path, "w") as f:
            json.dump(out, f, indent=1)
    return rows
