"""Captured blocks of steps (a `wp.capture_while` replay of the three launches) give exactly the results
of eager stepping, launch by launch, on each device."""

import numpy as np
import pytest

from wavewarp.world.arena import Arena
from wavewarp.world.cells import place_cells
from wavewarp.model.device import init_warp
from wavewarp.phases.explore import knn_connectivity
from wavewarp.phases.navigate import Navigator
from wavewarp.model.params import ModelParameters
from wavewarp.model.sheet import Sheet
from wavewarp.phases.wave import run_wave

from conftest import DEVICES

ARENA = Arena.from_lists([[[0, 0], [1, 0], [1, 0.3], [0.3, 0.3], [0.3, 0.8], [0, 0.8]]])
TARGET = np.array([[0.15, 0.7]])


def build(graph: bool, params: ModelParameters, arena=ARENA, device="cpu"):
    init_warp()
    cells = place_cells(arena, params.cells, np.random.default_rng(4))
    sheet = Sheet(cells.positions, params, device, 4, cells.spacing)
    sheet.graph_mode = graph
    sheet.stepper.fused = False  # the captured loop (tests/test_fused.py has the fused one)
    pre = knn_connectivity(arena, cells, params.synapse.inputs_per_cell).pre
    sheet.set_synapses(pre, np.where(pre >= 0, params.synapse.weight, 0.0))
    return cells, sheet


@pytest.fixture(scope="module", params=DEVICES)
def both(request):
    params = ModelParameters().replace(cells={"cell_count": 400}, navigate={"time_limit": 1500.0})
    out = {}
    for graph in (False, True):
        cells, sheet = build(graph, params, device=request.param)
        wave = run_wave(sheet, cells, TARGET, params, block=37)  # blocks that end mid-wave
        nav = Navigator(sheet, ARENA, cells, TARGET, params)
        trials = nav.run_batch(np.array([[0.9, 0.15], [0.5, 0.2]]))
        out[graph] = (wave, trials, sheet)
    return out


def test_same_wave(both):
    (we, _, se), (wg, _, sg) = both[False], both[True]
    np.testing.assert_array_equal(we.first_spike_ms, wg.first_spike_ms)
    np.testing.assert_array_equal(we.weights_after, wg.weights_after)
    np.testing.assert_array_equal(we.spike_total, wg.spike_total)
    np.testing.assert_array_equal(we.svf, wg.svf)
    assert se.step_index == sg.step_index  # the device-side stop ended both at the same step


def test_same_trials(both):
    (_, te, _), (_, tg, _) = both[False], both[True]
    assert [t.reached_target for t in te] == [t.reached_target for t in tg] == [0, 0]
    for a, b in zip(te, tg):
        np.testing.assert_array_equal(a.trajectory, b.trajectory)
        assert a.time_ms == b.time_ms


def test_a_step_with_thousands_of_spikes(device):
    """Every cell of a 3000-cell sheet is excited in the same step: the event kernels read the
    count on the device and loop over it, so no per-step capacity exists to exceed (the former
    graph mode stopped at 1024 spikes a step)."""
    params = ModelParameters().replace(cells={"cell_count": 3000}, wave={"exciter_radius": 100.0, "noise": False})
    results = {}
    for graph in (False, True):
        cells, sheet = build(graph, params, Arena.from_lists([[[0, 0], [1, 0], [1, 1], [0, 1]]]), device)
        res = run_wave(sheet, cells, np.array([[0.5, 0.5]]), params)
        results[graph] = res, cells
    (eager, cells), (graph, _) = results[False], results[True]
    assert np.sum(eager.first_spike_ms == np.nanmin(eager.first_spike_ms)) == cells.count > 1024
    np.testing.assert_array_equal(eager.first_spike_ms, graph.first_spike_ms)
    np.testing.assert_array_equal(eager.weights_after, graph.weights_after)
    assert np.abs(eager.weights_after - eager.weights_before).max() > 0.01  # STDP acted on the burst


def test_the_cuda_layout_emulated_on_the_cpu():
    """CUDA's launch layout (many grid-stride threads, lanes sharing a spike's synapses, an
    active set split in sub-lists, several steps per captured loop iteration) run on the CPU:
    the same results as the CPU's layout, so CI guards the paths that only CUDA takes."""
    params = ModelParameters().replace(cells={"cell_count": 400}, navigate={"time_limit": 600.0}, wave={"noise": False})
    runs = []
    for emulate in (False, True):
        init_warp()
        cells = place_cells(ARENA, params.cells, np.random.default_rng(4))
        sheet = Sheet(cells.positions, params, "cpu", 4, cells.spacing, active_lists=8 if emulate else None)
        sheet.stepper.fused = False
        if emulate:
            st = sheet.stepper
            st.threads, st.active_threads, st.lanes, st.steps_per_iteration = 64, 32, 4, 3
            assert sheet.state.active.lists == 8
        pre = knn_connectivity(ARENA, cells, params.synapse.inputs_per_cell).pre
        sheet.set_synapses(pre, np.where(pre >= 0, params.synapse.weight, 0.0))
        wave = run_wave(sheet, cells, TARGET, params, block=41)
        assert sheet.stepper.lazy  # guard: the active set was in use
        runs.append((wave, sheet.step_index))
    (a, steps_a), (b, steps_b) = runs
    assert a.fired_fraction == 1.0
    np.testing.assert_array_equal(a.first_spike_ms, b.first_spike_ms)
    np.testing.assert_array_equal(a.weights_after, b.weights_after)
    assert steps_a == steps_b  # the device-side stop fires at the same step mid-iteration
