"""The lazy (active-set) wave against the dense reference that integrates every cell every step.

A quiet cell changes only by exact decays, which the lazy path applies in closed form when input
next reaches it; x * decay^k may differ from k multiplications in the last bits, so the issue's
tolerance applies: the same spike step for >= 99.9 % of cells, none more than one step apart,
and weights to 1e-6 wherever pre- and postsynaptic spike steps agree.
"""

from pathlib import Path

import numpy as np
import pytest

from wavewarp.world.cells import place_cells
from wavewarp.phases.explore import knn_connectivity
from wavewarp.world.scenario import load_scenario
from wavewarp.model.sheet import Sheet
from wavewarp.phases.wave import run_wave

from conftest import DEVICES


def _wave(name: str, lazy: bool, device: str):
    sc = load_scenario(name)
    params = sc.params.replace(wave={"lazy": lazy, "noise": False})
    cells = place_cells(sc.arena, params.cells, np.random.default_rng(sc.seed))
    sheet = Sheet(cells.positions, params, device, sc.seed, cells.spacing)
    pre = knn_connectivity(sc.arena, cells, params.synapse.inputs_per_cell).pre
    sheet.set_synapses(pre, np.where(pre >= 0, params.synapse.weight, 0.0))
    res = run_wave(sheet, cells, sc.target_positions, params)
    return res, pre, sheet.stepper.lazy


@pytest.fixture(scope="module", params=["t-maze", "three-targets"])
def name(request):
    return request.param


@pytest.fixture(scope="module", params=DEVICES)
def both(request, name):
    return {lazy: _wave(name, lazy, request.param) for lazy in (False, True)}


def test_the_lazy_path_ran_and_the_dense_did_not(both):
    assert both[True][2] is True and both[False][2] is False


def test_same_spike_steps(both):
    dense, lazy = both[False][0], both[True][0]
    assert dense.fired_fraction == 1.0  # guard: the whole sheet took part
    a, b = dense.first_spike_ms, lazy.first_spike_ms
    same = (a == b) | (np.isnan(a) & np.isnan(b))
    assert same.mean() >= 0.999
    assert np.nanmax(np.abs(a - b)) <= 0.2 + 1e-9  # at most one step of dt = 0.2 ms
    np.testing.assert_array_equal(dense.spike_total, lazy.spike_total)


def test_same_weights_where_spike_steps_agree(both):
    (dense, pre, _), (lazy, _, _) = both[False], both[True]
    t_d, t_l = dense.first_spike_ms, lazy.first_spike_ms
    agree_cell = (t_d == t_l)
    post = np.repeat(np.arange(len(pre)), pre.shape[1]).reshape(pre.shape)
    ok = (pre >= 0) & agree_cell[post] & agree_cell[np.maximum(pre, 0)]
    assert ok.sum() > 0.99 * (pre >= 0).sum()
    changed = np.abs(dense.weights_after - dense.weights_before) > 1e-3
    assert changed[ok].mean() > 0.5  # guard: STDP really rewrote these synapses
    np.testing.assert_allclose(lazy.weights_after[ok], dense.weights_after[ok], rtol=0, atol=1e-6)


def test_same_svf(both):
    dense, lazy = both[False][0], both[True][0]
    np.testing.assert_allclose(lazy.svf, dense.svf, atol=1e-5)


def test_inputs_expire_when_the_active_window_is_longer_than_512_steps():
    """At dt = 0.1 ms an input stays active for 576 steps: the spike log's step ring must reach
    back that far, or inputs would never expire."""
    from wavewarp.model.kernel_params import active_steps
    from wavewarp.model.stepper import StopRule

    sc = load_scenario(str(Path(__file__).parent / "data" / "tiny.toml"))
    params = sc.params.replace(neuron={"dt": 0.1}, wave={"noise": False, "quiet_after": 70.0})
    assert active_steps(params) > 512
    cells = place_cells(sc.arena, params.cells, np.random.default_rng(sc.seed))
    sheet = Sheet(cells.positions, params, "cpu", sc.seed, cells.spacing)
    pre = knn_connectivity(sc.arena, cells, params.synapse.inputs_per_cell).pre
    sheet.set_synapses(pre, np.where(pre >= 0, params.synapse.weight, 0.0))
    res = run_wave(sheet, cells, sc.target_positions, params)
    assert res.fired_fraction == 1.0
    sheet.run(active_steps(params) + 10, rule=StopRule())  # every input's window closes
    assert int(sheet.active_inputs.numpy().max()) == 0


def _fire_twice(lazy: bool, device: str):
    """A wave from the centre of a square, a quiet spell longer than any input stays active (the
    lazy path then skips every cell), and the centre's cells excited once more: they fire a
    second time, reading their own traces after the closed-form catch-up."""
    from wavewarp.world.arena import Arena
    from wavewarp.model.kernel_params import PhaseSettings
    from wavewarp.params import ModelParameters

    square = Arena.from_lists([[[0, 0], [1, 0], [1, 1], [0, 1]]])
    params = ModelParameters().replace(cells={"cell_count": 400})
    cells = place_cells(square, params.cells, np.random.default_rng(3))
    sheet = Sheet(cells.positions, params, device, 3, cells.spacing)
    pre = knn_connectivity(square, cells, params.synapse.inputs_per_cell).pre
    sheet.set_synapses(pre, np.where(pre >= 0, params.synapse.weight, 0.0))
    centre = np.linalg.norm(cells.positions - 0.5, axis=1) < 2.5 * cells.spacing
    sheet.reset()
    s = sheet.step_index
    sheet.set_exciters(np.where(centre, 10.0, 0.0), np.full(cells.count, s + 1), np.full(cells.count, s + 11))
    sheet.begin_phase(PhaseSettings("wave", polarity=-1.0, lazy=lazy))
    sheet.run(1000)
    quiet = int(sheet.state.active.count.numpy().sum()) == 0
    s = sheet.step_index
    sheet.set_exciters(np.where(centre, 1000.0, 0.0), np.full(cells.count, s + 1), np.full(cells.count, s + 4))
    sheet.run(200)
    c = sheet.state.cells
    state = {k: getattr(c, k).numpy() for k in ("u", "ca", "syn_sum", "syn_trace", "stdp_trace", "spike_total",
                                                 "last_spike_step")}
    return state, sheet.weights(), centre, quiet, sheet.stepper.lazy


@pytest.mark.parametrize("device", DEVICES)
def test_a_cell_fires_again_after_its_quiet_catch_up(device):
    (dense, w_dense, centre, _, lazy_ran_dense), (lazy, w_lazy, _, quiet, lazy_ran) = (
        _fire_twice(False, device), _fire_twice(True, device))
    assert lazy_ran and not lazy_ran_dense and quiet  # guard: the lazy path skipped every cell meanwhile
    assert (dense["spike_total"] >= 1).all() and (dense["spike_total"][centre] == 2).all()
    np.testing.assert_array_equal(dense["spike_total"], lazy["spike_total"])
    np.testing.assert_array_equal(dense["last_spike_step"], lazy["last_spike_step"])
    for k in ("u", "ca", "syn_sum", "syn_trace", "stdp_trace"):
        np.testing.assert_allclose(lazy[k], dense[k], rtol=1e-4, atol=1e-7, err_msg=k)
    assert dense["stdp_trace"][centre].min() > 0.1  # guard: the first spike's trace still counts
    np.testing.assert_allclose(w_lazy, w_dense, rtol=0, atol=1e-6)
