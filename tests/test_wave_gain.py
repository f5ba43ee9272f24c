"""The wave's own synaptic gain and adaptation jump (`wave.synaptic_gain`, `wave.adaptation_scale`).

They scale Eq. 3's a_syn and the i_Ca jump in the wave phase alone: a wave with gain g must be
the wave of a sheet whose a_syn is g times larger, the front must cross the sheet sooner, the
larger jump must still leave every cell one spike, and navigation must keep its own settings.
"""

import numpy as np
import pytest

from wavewarp.world.cells import place_cells
from wavewarp.phases.explore import knn_connectivity
from wavewarp.world.scenario import load_scenario
from wavewarp.model.sheet import Sheet
from wavewarp.phases.wave import run_wave


def _wave(params, sc, cells, pre):
    sheet = Sheet(cells.positions, params, "cpu", sc.seed, cells.spacing)
    sheet.set_synapses(pre, np.where(pre >= 0, params.synapse.weight, 0.0))
    return run_wave(sheet, cells, sc.target_positions, params)


@pytest.fixture(scope="module")
def t_maze():
    sc = load_scenario("t-maze")
    params = sc.params.replace(wave={"noise": False})
    cells = place_cells(sc.arena, params.cells, np.random.default_rng(sc.seed))
    pre = knn_connectivity(sc.arena, cells, params.synapse.inputs_per_cell).pre
    return sc, params, cells, pre


@pytest.fixture(scope="module")
def waves(t_maze):
    sc, params, cells, pre = t_maze
    jump = params.neuron.ca_increment
    return {
        "default": _wave(params, sc, cells, pre),
        "gain": _wave(params.replace(wave={"synaptic_gain": 2.0, "adaptation_scale": 2.5}), sc, cells, pre),
        "a_syn": _wave(params.replace(synapse={"a_syn": 2.0 * params.synapse.a_syn},
                                      neuron={"ca_increment": 2.5 * jump}), sc, cells, pre),
    }


def test_wave_gain_is_eq3_gain_in_the_wave_alone(waves):
    gain, a_syn = waves["gain"], waves["a_syn"]
    np.testing.assert_array_equal(gain.first_spike_ms, a_syn.first_spike_ms)
    np.testing.assert_array_equal(gain.spike_total, a_syn.spike_total)


def test_a_stronger_wave_crosses_sooner_with_one_spike_a_cell(waves):
    slow, fast = waves["default"], waves["gain"]
    assert slow.fired_fraction == 1.0 and fast.fired_fraction == 1.0
    assert fast.spike_total.max() == 1
    far = slow.first_spike_ms > np.nanpercentile(slow.first_spike_ms, 90)
    # the farthest cells: the front's time per spacing falls by at least a quarter
    assert np.nanmedian(fast.first_spike_ms[far]) < 0.75 * np.nanmedian(slow.first_spike_ms[far])
    # and the order of arrival is kept: a faster front, not a different one
    ok = np.isfinite(slow.first_spike_ms)
    assert np.corrcoef(slow.first_spike_ms[ok], fast.first_spike_ms[ok])[0, 1] > 0.99


def test_navigation_keeps_its_own_gain_and_jump(t_maze):
    """The wave's settings stay in the wave: the navigation phase takes navigate's."""
    from wavewarp.phases.navigate import Navigator

    sc, params, cells, pre = t_maze
    strong = params.replace(wave={"synaptic_gain": 2.0, "adaptation_scale": 2.5})
    sheet = Sheet(cells.positions, strong, "cpu", sc.seed, cells.spacing)
    sheet.set_synapses(pre, np.where(pre >= 0, strong.synapse.weight, 0.0))
    phase = Navigator(sheet, sc.arena, cells, sc.target_positions, strong).phase
    assert phase.synaptic_gain == strong.navigate.synaptic_gain == 1.0
    assert phase.adaptation_scale == strong.navigate.adaptation_scale
