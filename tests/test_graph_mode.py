"""Graph mode (captured blocks of fixed-size launches, CUDA's default) gives exactly the
results of eager stepping (the CPU's default): here both run on the CPU."""

import numpy as np
import pytest

from wavewarp.arena import Arena
from wavewarp.cells import place_cells
from wavewarp.device import init_warp
from wavewarp.explore import knn_connectivity
from wavewarp.navigate import Navigator
from wavewarp.network import Sheet
from wavewarp.params import ModelParameters
from wavewarp.wave import run_wave

ARENA = Arena.from_lists([[[0, 0], [1, 0], [1, 0.3], [0.3, 0.3], [0.3, 0.8], [0, 0.8]]])


def build(graph: bool, params: ModelParameters):
    init_warp()
    rng = np.random.default_rng(4)
    cells = place_cells(ARENA, params.cells, rng)
    sheet = Sheet(cells.positions, params, "cpu", 4, cells.spacing)
    sheet.graph_mode = graph
    sheet.step_capacity = 256
    pre = knn_connectivity(ARENA, cells, params.synapse.inputs_per_cell).pre
    sheet.set_synapses(pre, np.where(pre >= 0, params.synapse.weight, 0.0))
    return cells, sheet


@pytest.fixture(scope="module")
def both():
    params = ModelParameters().replace(cells={"cell_count": 400}, navigate={"noise": False, "time_limit": 1500.0})
    out = {}
    for graph in (False, True):
        cells, sheet = build(graph, params)
        wave = run_wave(sheet, cells, np.array([[0.15, 0.7]]), params)
        sheet.step_index = sheet.step_index  # the trial below starts wherever the wave ended
        nav = Navigator(sheet, ARENA, cells, np.array([[0.15, 0.7]]), params)
        out[graph] = (wave, nav.run(np.array([0.9, 0.15])), sheet)
    return out


def test_same_wave(both):
    (we, _, _), (wg, _, _) = both[False], both[True]
    np.testing.assert_array_equal(we.first_spike_ms, wg.first_spike_ms)
    np.testing.assert_array_equal(we.weights_after, wg.weights_after)
    np.testing.assert_array_equal(we.spike_total, wg.spike_total)


def test_same_trial(both):
    (_, te, _), (_, tg, _) = both[False], both[True]
    assert te.reached_target == tg.reached_target == 0
    np.testing.assert_array_equal(te.trajectory, tg.trajectory)
    assert te.time_ms == tg.time_ms


def test_graph_mode_refuses_to_drop_spikes():
    params = ModelParameters().replace(cells={"cell_count": 400})
    cells, sheet = build(True, params)
    sheet.step_capacity = 2  # the exciters alone fire more than two cells in a step
    with pytest.raises(RuntimeError, match="spikes in one step"):
        run_wave(sheet, cells, np.array([[0.15, 0.7]]), params)
