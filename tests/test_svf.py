"""The SVF kernel (Eq. 9 on the device) against the float64 numpy field computed from the
weights copied to the host, for the weight change and for the full weights."""

import numpy as np
import pytest

from wavewarp.world.arena import Arena
from wavewarp.world.cells import place_cells
from wavewarp.phases.explore import knn_connectivity
from wavewarp.model.params import ModelParameters
from wavewarp.model.sheet import Sheet
from wavewarp.phases.svf import synaptic_vector_field
from wavewarp.phases.wave import run_wave

from conftest import DEVICES

ARENA = Arena.from_lists([[[0, 0], [1, 0], [1, 0.3], [0.3, 0.3], [0.3, 0.8], [0, 0.8]]])


@pytest.fixture(scope="module", params=DEVICES)
def wave(request):
    params = ModelParameters().replace(cells={"cell_count": 400})
    cells = place_cells(ARENA, params.cells, np.random.default_rng(2))
    sheet = Sheet(cells.positions, params, request.param, 2, cells.spacing)
    pre = knn_connectivity(ARENA, cells, params.synapse.inputs_per_cell).pre
    sheet.set_synapses(pre, np.where(pre >= 0, params.synapse.weight, 0.0))
    return cells, pre, run_wave(sheet, cells, np.array([[0.15, 0.7]]), params)


def test_device_svf_of_the_change_matches_numpy(wave):
    cells, pre, res = wave
    ref = synaptic_vector_field(cells.positions, pre, res.weights_after, res.weights_before, mode="change")
    assert np.abs(ref).max() > 0.1 * cells.spacing  # guard: a real field
    np.testing.assert_allclose(res.svf, ref, rtol=0, atol=1e-6 * cells.spacing)


def test_device_svf_of_the_weights_matches_numpy(wave):
    cells, pre, res = wave
    ref = synaptic_vector_field(cells.positions, pre, res.weights_after, mode="weights")
    np.testing.assert_allclose(res.svf_weights, ref, rtol=0, atol=1e-6 * cells.spacing)
    assert not np.allclose(res.svf_weights, res.svf)  # the two fields differ (the baseline weight)
